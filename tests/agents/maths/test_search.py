"""The one search: grid, uniform and TPE maximisation."""

from __future__ import annotations

import logging

import numpy as np
import pytest

from lfd_agents.maths.search import SearchDimension, SearchSpace, maximise
from lfd_envs.context_box import ContextBox


def bump(points: np.ndarray) -> np.ndarray:
    return -np.sum((np.atleast_2d(points) - 0.3) ** 2, axis=1)


def test_grid_is_the_argmax_and_uniform_uses_the_generator() -> None:
    candidates = ContextBox([0.0, 0.0], [1.0, 1.0]).grid(11)
    found = maximise(bump, method="grid", rng=np.random.default_rng(0), candidates=candidates)
    np.testing.assert_allclose(found.point, [0.3, 0.3])
    assert found.score == pytest.approx(0.0)
    rng = np.random.default_rng(5)
    pick = maximise(None, method="uniform", rng=rng, candidates=candidates)
    assert np.isnan(pick.score)
    np.testing.assert_array_equal(pick.point, candidates[np.random.default_rng(5).integers(121)])


def test_tpe_beats_the_same_budget_of_uniform_samples_and_is_seeded() -> None:
    space = SearchSpace.box(ContextBox([0.0, 0.0], [1.0, 1.0]))
    tpe = [
        maximise(bump, method="tpe", rng=np.random.default_rng(s), space=space, n_evaluations=60)
        for s in range(3)
    ]
    uniform = [bump(np.random.default_rng(s).uniform(0, 1, (60, 2))).max() for s in range(3)]
    assert np.median([r.score for r in tpe]) > np.median(uniform)
    again = maximise(
        bump, method="tpe", rng=np.random.default_rng(0), space=space, n_evaluations=60
    )
    np.testing.assert_array_equal(again.point, tpe[0].point)
    normal = SearchSpace.normal([0.3, 0.3], [0.1, 0.1])
    near = maximise(
        bump, method="tpe", rng=np.random.default_rng(1), space=normal, n_evaluations=30
    )
    assert near.score > -0.01


def test_bad_searches_say_what_is_missing() -> None:
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="needs candidates"):
        maximise(bump, method="grid", rng=rng)
    with pytest.raises(ValueError, match="needs a SearchSpace"):
        maximise(bump, method="tpe", rng=rng)
    with pytest.raises(ValueError, match="uniform dimensions"):
        maximise(None, method="uniform", rng=rng, space=SearchSpace.normal([0.0], [1.0]))
    with pytest.raises(ValueError, match="std > 0"):
        SearchSpace.normal([0.0], [0.0])


def test_every_method_says_which_it_was_and_uniform_choices_have_no_score() -> None:
    rng = np.random.default_rng(0)
    candidates = np.array([[0.0, 0.0], [0.3, 0.3], [1.0, 1.0]])
    assert maximise(bump, method="grid", rng=rng, candidates=candidates).method == "grid"
    assert maximise(None, method="uniform", rng=rng, candidates=candidates).method == "uniform"
    space = SearchSpace.box(ContextBox([0.0, 0.0], [1.0, 1.0]))
    pick = maximise(None, method="uniform", rng=rng, space=space)
    assert pick.method == "uniform" and np.isnan(pick.score)
    found = maximise(bump, method="tpe", rng=rng, space=space, n_evaluations=1)
    assert found.method == "tpe" and found.score == pytest.approx(bump(found.point)[0])
    # One candidate is a valid grid.
    single = maximise(bump, method="grid", rng=rng, candidates=candidates[:1])
    np.testing.assert_array_equal(single.point, [0.0, 0.0])


def test_uniform_points_of_a_space_fill_its_box() -> None:
    """Monte Carlo: 400 draws stay inside [2, 2.5] x [-3, -1] and average to its centre."""
    space = SearchSpace.box(ContextBox([2.0, -3.0], [2.5, -1.0]))
    rng = np.random.default_rng(1)
    points = np.array(
        [maximise(None, method="uniform", rng=rng, space=space).point for _ in range(400)]
    )
    assert np.all((points >= [2.0, -3.0]) & (points <= [2.5, -1.0]))
    standard_error = np.array([0.5, 2.0]) / np.sqrt(12 * 400)
    np.testing.assert_array_less(np.abs(points.mean(axis=0) - [2.25, -2.0]), 4 * standard_error)


def test_tpe_runs_the_default_hundred_evaluations_silently(
    capsys: pytest.CaptureFixture[str], caplog: pytest.LogCaptureFixture
) -> None:
    """100 evaluations by default (the thesis's budget), no progress bar, no logged warning.

    hyperopt warns ("TPE is being used as the default algorithm", on stderr outside
    pytest) when it is not told its algorithm; a search that leaves it out fails here.
    """
    caplog.set_level(logging.WARNING)
    calls = []

    def counted(points: np.ndarray) -> np.ndarray:
        calls.append(len(points))
        return bump(points)

    space = SearchSpace.box(ContextBox([0.0], [1.0]))
    maximise(counted, method="tpe", rng=np.random.default_rng(0), space=space)
    assert calls == [1] * 100
    captured = capsys.readouterr()
    assert captured.err == "" and captured.out == ""
    assert [r.getMessage() for r in caplog.records if r.levelno >= logging.WARNING] == []


def test_search_spaces_and_dimensions_name_what_is_wrong() -> None:
    with pytest.raises(ValueError, match=r"^kind must be 'uniform' or 'normal', found 'beta'$"):
        SearchDimension("beta", 0.0, 1.0)  # type: ignore[arg-type]
    for first, second in ((0.0, np.inf), (np.nan, 1.0)):
        with pytest.raises(ValueError, match=r"^a uniform dimension needs finite parameters"):
            SearchDimension("uniform", first, second)
    with pytest.raises(ValueError, match=r"^a uniform dimension needs low < high, found "):
        SearchDimension("uniform", 1.0, 1.0)
    with pytest.raises(ValueError):  # two means, one std: zip(strict=True) refuses
        SearchSpace.normal([0.0, 1.0], [1.0])


def test_bad_searches_name_the_argument_and_the_fix() -> None:
    rng = np.random.default_rng(0)
    space = SearchSpace.box(ContextBox([0.0], [1.0]))
    with pytest.raises(ValueError, match=r"^a grid search needs candidates$"):
        maximise(bump, method="grid", rng=rng)
    with pytest.raises(ValueError, match=r"^a grid search needs a score$"):
        maximise(None, method="grid", rng=rng, candidates=[[0.0]])
    with pytest.raises(ValueError, match=r"^candidates has shape \(2,\), expected \(n, d\)$"):
        maximise(bump, method="grid", rng=rng, candidates=[0.3, 0.5])  # one row? two points?
    with pytest.raises(ValueError, match=r"^candidates needs at least 1 rows, found 0$"):
        maximise(bump, method="grid", rng=rng, candidates=np.zeros((0, 2)))
    with pytest.raises(ValueError, match=r"^a uniform choice needs a space of uniform dimensions$"):
        maximise(None, method="uniform", rng=rng, space=SearchSpace.normal([0.0], [1.0]))
    with pytest.raises(
        ValueError, match=r"^method must be 'grid', 'uniform' or 'tpe', found 'random'$"
    ):
        maximise(bump, method="random", rng=rng, space=space)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^a TPE search needs a score$"):
        maximise(None, method="tpe", rng=rng, space=space)
    with pytest.raises(ValueError, match=r"^n_evaluations must be >= 1, found 0$"):
        maximise(bump, method="tpe", rng=rng, space=space, n_evaluations=0)
