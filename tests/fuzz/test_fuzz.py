"""The fuzz suite: generated bad inputs over every env, agent, estimator and the runner.

Each bad input must end in a clear ``ValueError``/``TypeError``/``RuntimeError`` naming
the argument, or be a documented accept (see :mod:`tests.fuzz.cases`). The default run
draws up to 40 cases per area (Hypothesis stops earlier when an area has fewer distinct
cases); ``-m slow`` draws up to 400. ``python -m tests.fuzz.report`` prints the counts.
"""

from __future__ import annotations

import functools
import json

import pytest

from tests.fuzz import report
from tests.fuzz.cases import AREAS, Outcome, counts, others, run_area

N_DEFAULT = 40
N_SLOW = 400


@functools.cache
def outcomes(area: str, n: int) -> tuple[Outcome, ...]:
    return tuple(run_area(area, n))


@pytest.mark.parametrize("area", sorted(AREAS))
def test_bad_inputs_end_in_clear_errors(area: str) -> None:
    problems = list(others(outcomes(area, N_DEFAULT)))
    assert not problems, "\n".join(problems)


def test_the_default_run_tries_at_least_200_bad_inputs() -> None:
    tried = sum(counts(outcomes(area, N_DEFAULT))["tried"] for area in AREAS)
    assert tried >= 200


@pytest.mark.slow
@pytest.mark.parametrize("area", sorted(AREAS))
def test_many_bad_inputs_end_in_clear_errors(area: str) -> None:
    problems = list(others(outcomes(area, N_SLOW)))
    assert not problems, "\n".join(problems)


def test_the_reported_cases_get_clear_messages() -> None:
    """Each input that once reached numpy, or was accepted silently, and its message now."""
    import numpy as np

    from lfd_agents import FourierMP, run
    from lfd_agents.learners.arbitration import ActiveImitationAgent
    from lfd_envs import execute
    from tests.fuzz.cases import _good_trajectories, _skill_agent, env

    throwing = env("lfd/PandaThrowing-v1")
    base = throwing.unwrapped
    Y = _good_trajectories()
    expected = [
        (lambda: throwing.reset(options={"episode_duration": "5"}), TypeError, "episode_duration"),
        (lambda: throwing.reset(options={"episode_duration": None}), TypeError, "episode_duration"),
        (lambda: throwing.reset(options={"contxt": [0.5, 0]}), ValueError, "unknown reset options"),
        (lambda: base.step("abc"), TypeError, "action must be numbers"),
        (lambda: base.step({"a": 1}), TypeError, "action must be numbers"),
        (lambda: throwing.reset(options={"context": "ab"}), TypeError, "context must be numbers"),
        (lambda: throwing.reset(options={"context": {"a": 1}}), TypeError, "context must be"),
        (lambda: execute(throwing, np.zeros((10, 7))), TypeError, "must be a Trajectory"),
        (lambda: FourierMP().fit([Y[0], Y[1][:10]]), TypeError, "Y must be a rectangular array"),
        (
            lambda: run(_skill_agent(ActiveImitationAgent), throwing, base.oracle, None),
            TypeError,
            "budget must be an integer",
        ),
        (lambda: FourierMP(n_components=0).fit(Y), ValueError, "n_components must be >= 1"),
        (lambda: FourierMP(n_components=2).fit(Y * 1e200), ValueError, r"must stay below 1e\+150"),
    ]
    base.reset(seed=0)
    for call, error, message in expected:
        with pytest.raises(error, match=message):
            call()


def test_fuzz_report(tmp_path) -> None:
    summary = report.main(["--examples", "3", "--out", str(tmp_path)])
    assert summary == json.loads((tmp_path / "fuzz" / "summary.json").read_text())
    assert summary["total"]["tried"] == 3 * len(AREAS) and summary["total"]["other"] == 0
