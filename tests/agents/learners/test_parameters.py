"""Agents' hyperparameters, scikit-learn's way: stored unchanged, validated when used.

And ``predict`` refuses contexts no model can evaluate (strings, magnitudes beyond any
workspace) by name.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

from lfd_agents._validation import InvalidParameterError
from lfd_agents.learners.active import ActiveProMPAgent, Conkey19, GPVariance, make_strategy
from lfd_agents.learners.arbitration import (
    ActiveImitationAgent,
    ArbitrationAgent,
    IntrinsicallyMotivatedAgent,
)
from lfd_agents.learners.rhythmic import FMPAgent, ProMPAgent
from tests._toy_skill import skill_agent, skill_demonstration

TIME = np.linspace(0.0, 1.0, 30)


def _skill(cls: type, **params: Any) -> Any:
    return skill_agent(cls, TIME, n_basis=5, n_evaluations=params.pop("n_evaluations", 3), **params)


def _active(strategy: Any = None, **params: Any) -> ActiveProMPAgent:
    return ActiveProMPAgent(
        make_strategy("random") if strategy is None else strategy,
        context_low=[0.0],
        context_high=[1.0],
        columns=("tilt",),
        **params,
    )


def _fit_strategy(strategy: Any) -> None:
    contexts = np.array([[0.2], [0.8]])
    strategy.fit(
        contexts, np.sin(np.linspace(0, 3, 20))[None, :, None] * (1 + contexts[:, :, None])
    )


def ARBITRATION(**params: Any) -> Any:  # noqa: N802 (named like the classes)
    return _skill(ArbitrationAgent, **params)


def IMITATION(**params: Any) -> Any:  # noqa: N802
    return _skill(ActiveImitationAgent, **params)


def INTRINSIC(**params: Any) -> Any:  # noqa: N802
    return _skill(IntrinsicallyMotivatedAgent, **params)


# (agent class, parameter, value, how it is used, the message)
CASES: list[tuple[Callable[..., Any], str, Any, str, str]] = [
    (
        FMPAgent,
        "mode",
        "bogus",
        "ask",
        r"FMPAgent: mode must be one of \('mean', 'sample'\), found 'bogus'",
    ),
    (FMPAgent, "window", 0, "ask", r"FMPAgent: window must be >= 1, found 0"),
    (ProMPAgent, "stride", 2.5, "ask", r"ProMPAgent: stride must be an integer >= 1, found 2.5"),
    (ProMPAgent, "n_steps", -3, "ask", r"ProMPAgent: n_steps must be >= 1, found -3"),
    (
        _active,
        "n_evaluations",
        2.7,
        "ask",
        r"ActiveProMPAgent: n_evaluations must be an integer >= 1, found 2.7",
    ),
    (_active, "n_evaluations", 0, "ask", r"ActiveProMPAgent: n_evaluations must be >= 1, found 0"),
    (
        _active,
        "duration",
        -1.0,
        "ask",
        r"ActiveProMPAgent: duration must be a finite number > 0, found -1.0",
    ),
    (
        _active,
        "n_samples",
        1,
        "ask",
        r"ActiveProMPAgent: n_samples must be an integer >= 2, found 1",
    ),
    (
        ARBITRATION,
        "n_evaluations",
        2.7,
        "ask",
        r"ArbitrationAgent: n_evaluations must be an integer >= 1, found 2.7",
    ),
    (
        ARBITRATION,
        "beta",
        -1,
        "ask",
        r"ArbitrationAgent: beta must be a finite number >= 0, found -1",
    ),
    (
        ARBITRATION,
        "p_intrinsic",
        1.5,
        "ask",
        r"ArbitrationAgent: p_intrinsic must be in \[0, 1\], found 1.5",
    ),
    (
        ARBITRATION,
        "choice",
        "sometimes",
        "ask",
        r"ArbitrationAgent: choice must be one of \('active', 'random'\), found 'sometimes'",
    ),
    (
        IMITATION,
        "entropy_grid",
        0,
        "add_results",
        r"ActiveImitationAgent: entropy_grid must be >= 1, found 0",
    ),
    (
        IMITATION,
        "imitation",
        "best",
        "add_results",
        r"ActiveImitationAgent: imitation must be one of \('active', 'random', 'min-lik'\), "
        r"found 'best'",
    ),
    (
        INTRINSIC,
        "intrinsic",
        "min-lik",
        "add_results",
        r"IntrinsicallyMotivatedAgent: intrinsic must be one of \('active', 'random'\), "
        r"found 'min-lik'",
    ),
    (Conkey19, "beta", -1.0, "fit", r"Conkey19: beta must be a finite number > 0, found -1.0"),
    (Conkey19, "n_basis", 0, "fit", r"Conkey19: n_basis must be >= 1, found 0"),
    (
        GPVariance,
        "length_scale",
        0.0,
        "fit",
        r"GPVariance: length_scale must be a finite number > 0, found 0.0",
    ),
    (
        GPVariance,
        "noise",
        -1e-4,
        "fit",
        r"GPVariance: noise must be a finite number >= 0, found -0.0001",
    ),
]


@pytest.mark.parametrize(
    ("make", "name", "value", "use", "match"),
    CASES,
    ids=[f"{getattr(c[0], '__name__', 'agent')}-{c[1]}={c[2]!r}" for c in CASES],
)
def test_hyperparameters_are_stored_unchanged_and_refused_when_used(
    make: Callable[..., Any], name: str, value: Any, use: str, match: str
) -> None:
    estimator = make(**{name: value})  # construction accepts it: nothing is used yet
    assert getattr(estimator, name) == value and type(getattr(estimator, name)) is type(value)
    call: Callable[[], Any] = {
        "ask": estimator.ask if hasattr(estimator, "ask") else None,
        "add_results": lambda: estimator.add_results(
            [skill_demonstration(np.array(g), TIME) for g in ([0.5, 0.2], [1.5, -0.3])]
        ),
        "fit": lambda: _fit_strategy(estimator),
    }[use]
    with pytest.raises(InvalidParameterError, match=f"^{match}$") as raised:
        call()
    assert isinstance(raised.value, ValueError) and isinstance(raised.value, TypeError)


def test_valid_hyperparameters_of_every_kind_are_accepted() -> None:
    """The same checks pass the defaults and the boundary values."""
    FMPAgent(mode="sample").ask()
    ProMPAgent(window=1, stride=1, n_steps=1).ask()
    _active(n_evaluations=1.0, duration=2.0, n_samples=2).ask()
    arbitration = _skill(ArbitrationAgent, beta=0.0, p_intrinsic=1.0, choice="random")
    arbitration.ask()
    _fit_strategy(Conkey19(beta=0.5, ridge=0.0))
    _fit_strategy(GPVariance(noise=0.0))


def _fitted_skill() -> Any:
    agent = _skill(ArbitrationAgent)
    agent.add_results([skill_demonstration(np.array(g), TIME) for g in ([0.5, 0.2], [1.5, -0.3])])
    return agent


def _fitted_active() -> Any:
    agent = _active()
    time = np.linspace(0.0, 1.0, 20)
    from lfd_agents import Result
    from lfd_envs.records import Rollout, Trajectory

    agent.add_results(
        [
            Result(None, Rollout([c], Trajectory(time, (1 + c) * np.sin(time), ("tilt",)), 0.0))
            for c in (0.2, 0.8)
        ]
    )
    return agent


def _fitted_fmp() -> Any:
    from lfd_agents import Result
    from lfd_agents.primitives.fmp import FourierMP
    from lfd_envs.records import TCP_POSITION_COLUMNS, Rollout, Trajectory

    t = np.arange(300) * 0.05
    circle = np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)]) * 0.05
    agent = FMPAgent(FourierMP(n_components=2), n_steps=10, random_state=0)
    recording = Trajectory(t, 0.4 + circle, TCP_POSITION_COLUMNS)
    agent.add_results([Result(None, Rollout(recording.values[0], recording, 0.0))])
    return agent


@pytest.mark.parametrize(
    ("make", "good"),
    [(_fitted_skill, [1.0, 0.1]), (_fitted_active, [0.5]), (_fitted_fmp, [0.4, 0.0, 0.1])],
    ids=["ArbitrationAgent", "ActiveProMPAgent", "FMPAgent"],
)
def test_predict_refuses_strings_and_contexts_beyond_any_workspace(
    make: Callable[[], Any], good: list[float]
) -> None:
    agent = make()
    with pytest.raises(TypeError, match=r"must be numbers .*found str"):
        agent.predict([str(v) for v in good])
    far = [1e200, *good[1:]]
    with pytest.raises(ValueError, match=r"predict: context \[1e\+200.* is beyond any workspace"):
        agent.predict(far, extrapolate=True)
    # Far outside the box but below the bound: a finite extrapolation.
    assert np.all(np.isfinite(agent.predict([9e5, *good[1:]], extrapolate=True).values))
