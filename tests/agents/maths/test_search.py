"""The one search: grid, uniform and TPE maximisation."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_agents.maths.search import SearchSpace, maximise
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
