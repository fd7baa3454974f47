"""A refused tell or add_results leaves the agent exactly as before, on every agent kind.

Also: results of another task (other movement columns, another context size) are refused
by name, and the same unasked Result object is not added twice.
"""

from __future__ import annotations

import enum
import hashlib
import importlib
import inspect
import pkgutil
import types
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import lfd_agents
from lfd_agents import BaseAgent, Modality, Query, Result
from lfd_agents.learners.active import STRATEGIES, ActiveProMPAgent, make_strategy
from lfd_agents.learners.arbitration import (
    ActiveImitationAgent,
    ArbitrationAgent,
    IntrinsicallyMotivatedAgent,
)
from lfd_agents.learners.rhythmic import FMPAgent, ProMPAgent
from lfd_agents.primitives.bayesian_promp import BayesianProMP
from lfd_agents.primitives.fmp import FourierMP
from lfd_agents.primitives.promp import ProMP
from lfd_envs.records import TCP_POSITION_COLUMNS, Rollout, Trajectory
from tests._toy_skill import skill_agent, skill_demonstration

# ------------------------------------------------------------------ digest


def _structure(value: Any, seen: set[int]) -> Any:
    """Everything an object holds, recursively, as comparable plain data (rng states too)."""
    if isinstance(value, np.random.Generator):
        return ("Generator", _structure(value.bit_generator.state, seen))
    if isinstance(value, np.ndarray):
        return ("ndarray", value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, (str, bytes, int, float, complex, type(None), enum.Enum, type)):
        return repr(value)
    if isinstance(value, np.generic):
        return repr(value)
    if isinstance(value, (dict, types.MappingProxyType)):
        return ("map", tuple(sorted((repr(k), _structure(v, seen)) for k, v in value.items())))
    if isinstance(value, (list, tuple)):
        return (type(value).__name__, tuple(_structure(v, seen) for v in value))
    if isinstance(value, (set, frozenset)):
        return ("set", tuple(sorted(repr(v) for v in value)))
    if id(value) in seen:  # a shared or cyclic reference: its content is digested once
        return ("seen", type(value).__name__)
    seen.add(id(value))
    state = getattr(value, "__dict__", None)
    if state is None:
        state = {name: getattr(value, name) for name in getattr(value, "__slots__", ())}
    return (type(value).__qualname__, _structure(state, seen))


def digest(agent: BaseAgent) -> str:
    """A deep digest of ``vars(agent)``: results, pending queries, models, rng state."""
    return hashlib.sha256(repr(_structure(agent, set())).encode()).hexdigest()


def test_digest_sees_a_change_deep_inside_and_in_the_rng() -> None:
    agent = _rhythmic(FMPAgent)
    agent.add_results([_wipe()])
    before = digest(agent)
    agent.rng_.uniform()
    assert digest(agent) != before
    agent = _rhythmic(FMPAgent)
    agent.add_results([_wipe()])
    agent.model_.means_[0, 0] += 1e-12
    assert digest(agent) != before


# ------------------------------------------------------------ every agent

TIME = np.linspace(0.0, 1.0, 30)
TILT_TIME = np.linspace(0.0, 1.0, 25)
#: Movement values this large make every model's fit refuse the data (|Y| < 1e150).
HUGE = 1e151


def _wipe(context: Any = (0.45, 0.0, 0.1), n: int = 300, query: Query | None = None) -> Result:
    """A toy wipe: tcp circles from ``context`` (``n`` samples at 20 Hz)."""
    t = np.arange(n) * 0.05
    circle = np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)]) * 0.05
    values = np.asarray(context) + circle - circle[0]
    trajectory = Trajectory(t, values, TCP_POSITION_COLUMNS, TCP_POSITION_COLUMNS)
    return Result(query, Rollout(context, trajectory, 0.0))


def _pour(context: Any, query: Query | None = None, scale: float = 1.0) -> Result:
    """A toy pour: the tilt rises to a height set by the context."""
    c = np.atleast_1d(np.asarray(context, dtype=np.float64))
    values = scale * (0.5 + c[0] - 0.3 * c[-1]) * np.sin(np.pi * TILT_TIME)[:, None]
    return Result(query, Rollout(c, Trajectory(TILT_TIME, values, ("tilt",), ("tilt",)), 0.0))


def _throw(goal: Any, query: Query | None = None, scale: float = 1.0) -> Result:
    """The toy throw of tests._toy_skill, answering ``query`` (an execution too)."""
    good = skill_demonstration(np.asarray(goal, dtype=np.float64), TIME)
    trajectory = good.trajectory
    values = trajectory.values * scale
    return Result(query, Rollout(goal, Trajectory(TIME, values, trajectory.columns), 0.0))


def _rhythmic(cls: type[BaseAgent]) -> Any:
    estimator = FourierMP(n_components=2) if cls is FMPAgent else ProMP(n_basis=8, n_components=2)
    return cls(estimator, n_steps=20, random_state=0)


def _active(strategy: str) -> Callable[[], ActiveProMPAgent]:
    def make() -> ActiveProMPAgent:
        params: dict[str, Any] = {}
        if strategy in ("active", "random", "min-lik"):
            params["model"] = BayesianProMP(n_basis=5, max_components=2)
        agent = ActiveProMPAgent(
            make_strategy(strategy, **params),
            context_low=[0.0, 0.0],
            context_high=[1.0, 1.0],
            candidates=np.stack(np.meshgrid(*[np.linspace(0, 1, 5)] * 2), -1).reshape(-1, 2),
            columns=("tilt",),
            random_state=0,
        )
        agent.add_results([_pour([0.2, 0.3])])
        return agent

    return make


def _skill(cls: type[BaseAgent]) -> Callable[[], Any]:
    def make() -> Any:
        agent = skill_agent(cls, TIME, n_basis=5, n_evaluations=3)
        agent.add_results([_throw([0.5, 0.2]), _throw([1.5, -0.3])])
        return agent

    return make


#: name -> (a fresh agent, answer(query, scale) -> Result, a valid unasked result).
#: ``scale = HUGE`` gives a result that passes the protocol's checks but that the
#: agent's model refuses to learn from.
KINDS: dict[str, tuple[Callable[[], Any], Callable[[Query, float], Result], Result]] = {
    "FMPAgent": (
        lambda: _rhythmic(FMPAgent),
        lambda q, s: _wipe(n=300 if s == 1.0 else 125, query=q),  # 1 window, too few
        _wipe(),
    ),
    "ProMPAgent": (
        lambda: _rhythmic(ProMPAgent),
        lambda q, s: _wipe(n=300 if s == 1.0 else 125, query=q),
        _wipe(),
    ),
    **{
        f"ActiveProMPAgent-{name}": (
            _active(name),
            lambda q, s: _pour(q.context, q, s),
            _pour([0.8, 0.7]),
        )
        for name in sorted(STRATEGIES)
    },
    **{
        cls.__name__: (_skill(cls), lambda q, s: _throw(q.context, q, s), _throw([1.0, 0.6]))
        for cls in (ActiveImitationAgent, IntrinsicallyMotivatedAgent, ArbitrationAgent)
    },
}


def _bad_unasked(name: str) -> Result:
    if name in ("FMPAgent", "ProMPAgent"):
        return _wipe(n=100)  # shorter than a window
    if name.startswith("ActiveProMPAgent"):
        return _pour([0.6, 0.5], scale=HUGE)
    return _throw([1.0, 0.1], scale=HUGE)


def test_every_agent_kind_of_the_package_is_covered() -> None:
    """Every concrete BaseAgent in lfd_agents is one of KINDS (add new agents there)."""
    found = set()
    for module in pkgutil.walk_packages(lfd_agents.__path__, "lfd_agents."):
        if ".experiments" in module.name or module.name.endswith("__main__"):
            continue
        for _, cls in inspect.getmembers(importlib.import_module(module.name), inspect.isclass):
            if issubclass(cls, BaseAgent) and not inspect.isabstract(cls):
                found.add(cls.__name__)
    # RhythmicAgent is the shared base of FMPAgent and ProMPAgent (it needs an estimator).
    covered = {name.split("-")[0] for name in KINDS} | {"RhythmicAgent"}
    assert found <= covered, f"agents not tested for transactions: {found - covered}"
    assert {"FMPAgent", "ArbitrationAgent", "ActiveProMPAgent"} <= found


@pytest.mark.parametrize("name", sorted(KINDS))
def test_a_refused_tell_leaves_the_agent_as_before_and_a_later_tell_learns_as_if_clean(
    name: str,
) -> None:
    make, answer, _ = KINDS[name]
    agent, clean = make(), make()
    query, clean_query = agent.ask(), clean.ask()
    before = digest(agent)
    with pytest.raises(ValueError, match=r"needs at least|must stay below 1e\+150"):
        agent.tell(answer(query, HUGE))
    assert digest(agent) == before
    assert agent.pending == (query,)
    agent.tell(answer(query, 1.0))
    clean.tell(answer(clean_query, 1.0))
    assert digest(agent) == digest(clean)
    assert agent.pending == () and len(agent.results_) == len(clean.results_)


@pytest.mark.parametrize("name", sorted(KINDS))
def test_a_refused_add_results_leaves_the_agent_as_before(name: str) -> None:
    make, _, good = KINDS[name]
    agent, clean = make(), make()
    before = digest(agent)
    with pytest.raises(ValueError, match=r"a window needs|must stay below 1e\+150"):
        agent.add_results([good, _bad_unasked(name)])  # one bad result: none is kept
    assert digest(agent) == before
    agent.add_results([good])
    clean.add_results([good])
    assert digest(agent) == digest(clean)


class Fragile(BaseAgent):
    """Draws from its generator, binds new attributes, then fails in _learn."""

    def __init__(self, error: type[BaseException]) -> None:
        super().__init__(random_state=0)
        self.error = error

    def _propose(self) -> Any:
        return Modality.DEMONSTRATION, None, None, {}

    def _learn(self, results: list[Result]) -> None:
        self.draw_ = self.rng_.uniform()
        self.learned_ = len(self.results_)
        raise self.error("learning failed")

    def predict(self, context: Any, *, extrapolate: bool = False) -> Trajectory:
        raise NotImplementedError


@pytest.mark.parametrize("error", [ValueError, KeyboardInterrupt])
def test_the_protocol_restores_attributes_and_generator_states_on_any_failure(
    error: type[BaseException],
) -> None:
    agent = Fragile(error)
    query = agent.ask()
    before = digest(agent)
    with pytest.raises(error, match="learning failed"):
        agent.tell(_wipe(query=query))
    with pytest.raises(error, match="learning failed"):
        agent.add_results([_wipe(), _wipe()])
    assert digest(agent) == before
    assert not hasattr(agent, "draw_") and agent.results_ == [] and agent.pending == (query,)
    assert agent.rng_.uniform() == np.random.default_rng(0).uniform()


# --------------------------------------------------------- another task


def _throwing_demonstration(goal: Any) -> Result:
    """A throwing demonstration's record: 7 joints (the movement) and the can."""
    joints = tuple(f"joint{k}" for k in range(1, 8))
    columns = (*joints, "can_x", "can_y", "can_z")
    values = np.zeros((TIME.size, len(columns)))
    return Result(None, Rollout(goal, Trajectory(TIME, values, columns, joints), 0.0))


@pytest.mark.parametrize(
    ("make", "result", "match"),
    [
        # A pouring agent of the experiments (tilt over a 2-D box) and a throwing demo
        # whose goal lies inside the pouring box.
        (
            _active("active"),
            _throwing_demonstration([0.5, 0.1]),
            r"lacks the movement columns \['tilt'\] of ActiveProMPAgent's task \(expected "
            r"\('tilt',\)\); it has \('joint1',",
        ),
        (
            _active("gp"),
            _pour([0.5]),
            r"context has shape \(1,\), expected \(2,\): ActiveProMPAgent's task has 2-D",
        ),
        (
            lambda: _rhythmic(FMPAgent),
            _throwing_demonstration([0.5, 0.1]),
            r"context has shape \(2,\), expected \(3,\): FMPAgent's task has 3-D contexts",
        ),
        (
            lambda: FMPAgent(columns=("joint1", "joint2", "joint3")),
            _throwing_demonstration([0.1, 0.2, 0.3]),
            r"the demonstration's movement is the columns \('joint1', .*'joint7'\), expected "
            r"\('joint1', 'joint2', 'joint3'\) of FMPAgent's task",
        ),
        (
            _skill(ArbitrationAgent),
            _throwing_demonstration([1.0, 0.1]),
            r"lacks the movement columns \['q1', 'q2'\] of ArbitrationAgent's task",
        ),
        (
            _skill(ActiveImitationAgent),
            Result(
                None,
                Rollout(
                    [1.0, 0.1],
                    Trajectory(
                        TIME,
                        np.zeros((TIME.size, 4)),
                        ("q1", "q2", "obj_x", "obj_y"),
                        ("q1", "obj_x"),
                    ),
                    0.0,
                ),
            ),
            r"movement is the columns \('q1', 'obj_x'\), expected \('q1', 'q2'\)",
        ),
    ],
)
def test_a_result_of_another_task_is_refused_by_name(
    make: Callable[[], BaseAgent], result: Result, match: str
) -> None:
    agent = make()
    before = digest(agent)
    with pytest.raises(ValueError, match=match):
        agent.add_results([result])
    assert digest(agent) == before


def test_an_agent_without_declared_columns_takes_the_first_demonstrations() -> None:
    """No columns declared: the first demonstration's movement columns become the task's."""
    agent = ActiveProMPAgent(make_strategy("random"), context_low=[0.0, -0.5],
                             context_high=[1.0, 0.5])  # fmt: skip
    before = digest(agent)
    with pytest.raises(ValueError, match=r"result 1 .*lacks the movement columns \['joint1', "
                       r".*'joint7'\] of ActiveProMPAgent's task"):  # fmt: skip
        agent.add_results([_throwing_demonstration([0.5, 0.1]), _pour([0.5, 0.2])])
    assert digest(agent) == before and not hasattr(agent, "columns_")
    agent.add_results([_pour([0.5, 0.2])])
    assert agent.columns_ == ("tilt",)
    with pytest.raises(ValueError, match=r"lacks the movement columns \['tilt'\]"):
        agent.add_results([_throwing_demonstration([0.5, 0.1])])


def test_an_agent_declaring_nothing_takes_the_first_results_context_size() -> None:
    agent = Fragile(ValueError)
    agent._learn = lambda results: None  # type: ignore[method-assign]
    agent.add_results([_wipe()])
    with pytest.raises(ValueError, match=r"context has shape \(2,\), expected \(3,\)"):
        agent.add_results([_throwing_demonstration([0.5, 0.1])])
    with pytest.raises(
        ValueError, match=r"lacks the movement columns \['tcp_x', 'tcp_y', 'tcp_z'\]"
    ):
        agent.add_results([_throwing_demonstration([0.5, 0.1, 0.2])])


# ----------------------------------------------------------- duplicates


def test_the_same_unasked_result_is_added_once() -> None:
    agent = _skill(ActiveImitationAgent)()
    result = _throw([1.0, 0.6])
    agent.add_results([result])
    before = digest(agent)
    with pytest.raises(ValueError, match=r"Cannot add result 0 \(no query\): this Result object "
                       "was added already"):  # fmt: skip
        agent.add_results([result])
    fresh = _throw([0.4, 0.1])
    with pytest.raises(ValueError, match=r"Cannot add result 1 \(no query\): this Result object"):
        agent.add_results([fresh, fresh])
    assert digest(agent) == before
    # An equal demonstration in another Result is another observation: kept.
    agent.add_results([_throw([1.0, 0.6])])
    assert len(agent.results_) == 4
