"""Generated bad inputs for every env, agent, estimator and runner, and how each one ends.

Every *area* below is a function ``area(draw) -> Case``: it draws (with Hypothesis) a
target (an env id, an agent, an estimator) and a bad input of some *kind* (wrong shape,
NaN, inf, huge, string, dict, None, ragged, complex, unknown key, wrong call order) and
returns the call to try with the names a clear error must mention. :func:`classify`
runs it:

* ``clear``: a ``ValueError``, ``TypeError`` or ``RuntimeError`` (or Gymnasium's own
  ``ResetNeeded`` of ``gym.make``'s order check) whose message names the argument (one
  of ``Case.names``, case-insensitive);
* ``accept``: the call succeeded and the case says why that is documented (e.g. actions
  are clipped to the action space);
* ``other``: anything else (another exception type, a message that names nothing, a
  silent accept).

:func:`run_area` draws ``n`` cases of an area with a fixed Hypothesis seed
(``derandomize``), so the same cases come back on every machine. The tests
(``tests/fuzz/test_fuzz.py``) require no ``other``; ``python -m tests.fuzz.report`` writes
the counts per area.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.error import ResetNeeded
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import lfd_envs
from lfd_agents import ActiveProMPAgent, BayesianProMP, FourierMP, ProMP, Result, run
from lfd_agents.core.protocol import BaseAgent, Modality, Query
from lfd_agents.learners.active import EpistemicEntropy
from lfd_agents.learners.arbitration import (
    ActiveImitationAgent,
    ArbitrationAgent,
    IntrinsicallyMotivatedAgent,
)
from lfd_agents.learners.rhythmic import FMPAgent, ProMPAgent
from lfd_agents.primitives.movement_model import RobotObjectProMP
from lfd_envs import execute
from lfd_envs.records import Rollout, Trajectory
from tests._toy_skill import skill_agent
from tests._toy_skill import skill_demonstration as _toy_throw

Draw = Callable[[st.SearchStrategy[Any]], Any]

#: Kinds of bad array input every array argument is tried with.
ARRAY_KINDS = (
    "wrong-shape",
    "nan",
    "inf",
    "huge",
    "string",
    "dict",
    "none",
    "ragged",
    "complex",
    "object",
)


@dataclass(frozen=True)
class Case:
    """One bad input: ``call()`` and the names a clear error message must mention."""

    area: str
    target: str
    kind: str
    call: Callable[[], Any]
    names: tuple[str, ...]
    accept: str | None = None

    @property
    def label(self) -> str:
        return f"{self.area} / {self.target} / {self.kind}"


@dataclass(frozen=True)
class Outcome:
    """How a case ended: ``clear``, ``accept`` or ``other``, with the message."""

    case: Case
    verdict: str
    detail: str


def classify(case: Case) -> Outcome:
    """Run ``case`` and say how it ended (see the module docstring)."""
    try:
        case.call()
    except (ValueError, TypeError, RuntimeError, ResetNeeded) as error:
        message = str(error)
        if any(name.lower() in message.lower() for name in case.names):
            return Outcome(case, "clear", f"{type(error).__name__}: {message}")
        return Outcome(
            case, "other", f"names none of {case.names}: {type(error).__name__}: {message}"
        )
    except Exception as error:  # noqa: BLE001 (what is being classified)
        return Outcome(case, "other", f"{type(error).__name__}: {error}")
    if case.accept is not None:
        return Outcome(case, "accept", case.accept)
    return Outcome(case, "other", "accepted without a documented reason")


# ------------------------------------------------------------- bad values
def bad_array(draw: Draw, shape: tuple[int, ...], kind: str) -> Any:
    """A value of ``kind`` where an array of ``shape`` is expected."""
    size = int(np.prod(shape)) if shape else 1
    if kind == "wrong-shape":
        dims = draw(st.lists(st.integers(0, 4), min_size=0, max_size=3))
        if int(np.prod(dims)) == size:
            dims = [*dims, 2] if size else [3]
        return np.full(dims, 0.1)
    if kind in ("nan", "inf", "huge"):
        value = np.full(shape, 0.1) if shape else np.array(0.1)
        index = draw(st.integers(0, max(size - 1, 0)))
        sign = draw(st.sampled_from([-1.0, 1.0]))
        bad = {"nan": math.nan, "inf": sign * math.inf, "huge": sign * 1e200}[kind]
        value.reshape(-1)[index] = bad
        return value
    if kind == "string":
        return draw(st.text(max_size=6))
    if kind == "dict":
        return {draw(st.text(min_size=1, max_size=4)): 0.1}
    if kind == "none":
        return None
    if kind == "ragged":
        return [[0.1] * draw(st.integers(1, 3)), [0.1] * 4]
    if kind == "complex":
        return np.full(shape or (1,), 0.1 + 1.0j)
    if kind == "object":
        return np.array([object()] * max(size, 1), dtype=object).reshape(shape or (1,))
    raise AssertionError(kind)


def bad_number(draw: Draw, *, positive: bool = True, integer: bool = False) -> Any:
    """A bad value where a (positive, integer) number is expected."""
    options: list[Any] = [
        None,
        "5",
        [1.0],
        {"a": 1},
        math.nan,
        math.inf,
        -1.0,
        0.0 if positive else math.nan,
    ]
    if integer:
        options += [2.5, True]
    return draw(st.sampled_from(options))


# -------------------------------------------------------------- fixtures
@functools.cache
def env(env_id: str) -> gym.Env[Any, Any]:
    """One env per id, kept for the process (made without the time-limit checker)."""
    return gym.make(env_id, disable_env_checker=True)


@functools.cache
def fresh_env(env_id: str) -> gym.Env[Any, Any]:
    """An env that is never reset (for wrong call orders)."""
    return gym.make(env_id, disable_env_checker=True)


def env_ids() -> list[str]:
    return lfd_envs.registered_ids()


TIME = np.linspace(0.0, 1.0, 30)


def skill_demonstration(goal: np.ndarray, query: Query | None = None) -> Result:
    """A toy throw (:mod:`tests._toy_skill`) sampled at :data:`TIME`."""
    return _toy_throw(goal, TIME, query)


def tilt_demonstration(context: np.ndarray, query: Query | None = None) -> Result:
    """A toy pour: the tilt rises to a height set by the 1-D context."""
    values = (0.5 + context[0]) * np.sin(np.pi * TIME)[:, None]
    return Result(query, Rollout(context, Trajectory(TIME, values, ("tilt",)), 0.0))


def rhythmic_demonstration(context: np.ndarray) -> Result:
    """A toy wipe: circles of the tcp starting at ``context``."""
    t = np.arange(300) * 0.05
    circle = np.column_stack([np.cos(t), np.sin(t), np.zeros_like(t)]) * 0.05
    values = context + circle - circle[0]
    columns = ("tcp_x", "tcp_y", "tcp_z")
    return Result(None, Rollout(context, Trajectory(t, values, columns), 0.0))


def _skill_agent(cls: type[BaseAgent]) -> BaseAgent:
    return skill_agent(cls, TIME, n_basis=8, n_evaluations=5)


def _agent_makers() -> dict[str, tuple[Callable[[], BaseAgent], Callable[..., Result], int]]:
    """name -> (make a fitted agent, make a demonstration at a context, context size)."""

    def active() -> BaseAgent:
        agent = ActiveProMPAgent(
            EpistemicEntropy(model=BayesianProMP(n_basis=6, max_components=2)),
            context_low=[0.0],
            context_high=[1.0],
            n_evaluations=5,
            random_state=0,
        )
        agent.add_results([tilt_demonstration(np.array([c])) for c in (0.1, 0.5, 0.9)])
        return agent

    def skill(cls: type[BaseAgent]) -> Callable[[], BaseAgent]:
        def make() -> BaseAgent:
            agent = _skill_agent(cls)
            agent.add_results([skill_demonstration(np.array(g)) for g in ((0.5, 0), (1.5, 0.5))])
            return agent

        return make

    def rhythmic() -> BaseAgent:
        agent = ProMPAgent(ProMP(n_basis=10, n_components=1), random_state=0)
        agent.add_results([rhythmic_demonstration(np.array([0.45, 0.0, 0.1]))])
        return agent

    def fmp() -> BaseAgent:
        agent = FMPAgent(FourierMP(n_components=2), random_state=0)
        agent.add_results([rhythmic_demonstration(np.array([0.45, 0.0, 0.1]))])
        return agent

    return {
        "ActiveProMPAgent": (active, tilt_demonstration, 1),
        "ArbitrationAgent": (skill(ArbitrationAgent), skill_demonstration, 2),
        "FMPAgent": (fmp, lambda c, q=None: rhythmic_demonstration(c), 3),
        "ActiveImitationAgent": (skill(ActiveImitationAgent), skill_demonstration, 2),
        "IntrinsicallyMotivatedAgent": (
            skill(IntrinsicallyMotivatedAgent),
            skill_demonstration,
            2,
        ),
        "ProMPAgent": (rhythmic, lambda c, q=None: rhythmic_demonstration(c), 3),
    }


AGENTS = _agent_makers()


@functools.cache
def fitted_agent(name: str) -> BaseAgent:
    """A fitted agent of each kind, made once (cases that mutate it make their own)."""
    return AGENTS[name][0]()


def _good_context(name: str) -> np.ndarray:
    return {
        "ActiveProMPAgent": np.array([0.3]),
        "ActiveImitationAgent": np.array([1.0, 0.2]),
        "ArbitrationAgent": np.array([1.0, 0.2]),
        "IntrinsicallyMotivatedAgent": np.array([1.0, 0.2]),
        "ProMPAgent": np.array([0.45, 0.0, 0.1]),
        "FMPAgent": np.array([0.45, 0.0, 0.1]),
    }[name]


# ------------------------------------------------------------------ areas
def env_reset(draw: Draw) -> Case:
    """``reset(options=...)`` with a bad context, an unknown key, a bad duration."""
    env_id = draw(st.sampled_from(env_ids()))
    target = env(env_id)
    dims = target.unwrapped.context_space.shape
    what = draw(st.sampled_from(["context", "unknown-option", "episode_duration"]))
    if what == "context":
        kind = draw(st.sampled_from(ARRAY_KINDS))
        value = bad_array(draw, dims, kind)
        if kind == "none":
            return Case(
                "env.reset", env_id, "context=None",
                lambda: target.reset(options={"context": value}), ("context",),
                accept="documented: context None samples one from np_random",
            )  # fmt: skip
        return Case(
            "env.reset", env_id, f"context {kind}",
            lambda: target.reset(options={"context": value}), ("context",),
        )  # fmt: skip
    if what == "unknown-option":
        key = draw(st.text(min_size=1, max_size=8).filter(lambda k: k not in ("context", "ink")))
        key = key if key != "episode_duration" else key + "_"
        return Case(
            "env.reset", env_id, "unknown option",
            lambda: target.reset(options={key: 1.0}), ("option",),
        )  # fmt: skip
    value = bad_number(draw)
    return Case(
        "env.reset", env_id, f"episode_duration {value!r}",
        lambda: target.reset(options={"episode_duration": value}), ("episode_duration",),
    )  # fmt: skip


def env_step(draw: Draw) -> Case:
    """``step(action)`` with bad actions, or in the wrong order."""
    env_id = draw(st.sampled_from(env_ids()))
    what = draw(st.sampled_from([*ARRAY_KINDS, "before-reset", "after-end"]))
    if what == "before-reset":
        target = fresh_env(env_id)
        action = target.action_space.sample()
        return Case("env.step", env_id, what, lambda: target.step(action), ("reset",))
    target = env(env_id)
    base = target.unwrapped
    if what == "after-end":

        def after_end() -> None:
            base.reset(seed=0, options={"episode_duration": base.task.control_dt})
            base.step(np.zeros(base.action_space.shape))
            base.step(np.zeros(base.action_space.shape))

        return Case("env.step", env_id, what, after_end, ("reset",))
    value = bad_array(draw, base.action_space.shape, what)

    def step() -> None:
        base.reset(seed=0)
        base.step(value)

    accept = "documented: actions are clipped to the action space" if what == "huge" else None
    return Case("env.step", env_id, f"action {what}", step, ("action",), accept=accept)


def env_execute(draw: Draw) -> Case:
    """``execute(env, movement)`` with things that are not movements, or bad movements."""
    env_id = draw(st.sampled_from(env_ids()))
    target = env(env_id)
    task = target.unwrapped.task
    columns = task.movement_columns
    time = np.linspace(0.0, 1.0, 5)
    start = np.tile(_start_values(target), (5, 1))
    kinds = ["ndarray", "list", "string", "none", "dict", "missing", "beyond", "context"]
    what = draw(st.sampled_from(kinds))
    if what == "ndarray":
        movement: Any = start
    elif what == "list":
        movement = start.tolist()
    elif what == "string":
        movement = "movement"
    elif what == "none":
        movement = None
    elif what == "dict":
        movement = {c: start[:, k] for k, c in enumerate(columns)}
    elif what == "missing":
        movement = Trajectory(time, np.zeros((5, 1)), ("not_a_column",))
    elif what == "beyond":
        column = draw(st.integers(0, len(columns) - 1))
        values = start.copy()
        values[2, column] = draw(st.sampled_from([1e6, -1e6, 1e150]))
        movement = Trajectory(time, values, columns)
        return Case(
            "execute", env_id, "movement beyond its bounds",
            lambda: execute(target, movement, seed=0), (columns[column],),
        )  # fmt: skip
    else:
        kind = draw(st.sampled_from([k for k in ARRAY_KINDS if k != "none"]))
        context = bad_array(draw, target.unwrapped.context_space.shape, kind)
        movement = Trajectory(time, start, columns)
        return Case(
            "execute", env_id, f"context {kind}",
            lambda: execute(target, movement, context=context, seed=0), ("context",),
        )  # fmt: skip
    return Case(
        "execute", env_id, f"movement {what}",
        lambda: execute(target, movement, seed=0), ("trajectory", "movement", "columns"),
    )  # fmt: skip


def _start_values(target: gym.Env[Any, Any]) -> np.ndarray:
    """Movement values that hold the robot at its start (inside every bound)."""
    base = target.unwrapped
    base.reset(seed=0)
    task = base.task
    if hasattr(task, "start_movement"):
        return np.asarray(task.start_movement(), dtype=np.float64)
    spec = task.movement_spec
    if task.controller == "joint":
        return base.physics.arm_qpos().copy()
    values = base.physics.tcp_pos().copy()
    return values[: len(spec.columns)]


def agent_tell(draw: Draw) -> Case:
    """``tell`` / ``add_results`` with results that do not answer the query, or bad ones."""
    name = draw(st.sampled_from(sorted(AGENTS)))
    make, demonstrate, dims = AGENTS[name]
    what = draw(
        st.sampled_from(
            [
                "not-a-result",
                "no-query",
                "never-asked",
                "twice",
                "other-context",
                "nan-cost",
                "inf-cost",
                "outside-box",
                "other-trajectory",
            ]
        )
    )
    agent = make()
    context = _good_context(name)
    if what == "not-a-result":
        value = draw(st.sampled_from([None, "result", {"context": context}, 1.0]))
        return Case("agent.tell", name, what, lambda: agent.tell(value), ("Result",))
    if what == "no-query":
        return Case("agent.tell", name, what, lambda: agent.tell(demonstrate(context)), ("query",))
    if what == "never-asked":
        query = Query(999, Modality.DEMONSTRATION, context)
        return Case(
            "agent.tell", name, what, lambda: agent.tell(demonstrate(context, query)), ("query",)
        )
    if what == "outside-box":
        far = context + draw(st.sampled_from([10.0, -10.0, 1e6]))
        if name in ("ProMPAgent", "FMPAgent"):
            return Case(
                "agent.add_results", name, what,
                lambda: agent.add_results([demonstrate(far)]), ("context",),
                accept="documented: a rhythmic agent has no context box (any start is a context)",
            )  # fmt: skip
        return Case(
            "agent.add_results", name, what,
            lambda: agent.add_results([demonstrate(far)]), ("context", "box"),
        )  # fmt: skip
    if what == "other-trajectory" and name != "IntrinsicallyMotivatedAgent":
        what = "twice"
    query = agent.ask()
    asked = query.context if query.context is not None else context
    if what == "twice":

        def twice() -> None:
            result = _answer(demonstrate, query, asked)
            agent.tell(result)
            agent.tell(result)

        return Case("agent.tell", name, what, twice, ("query",))
    if what == "other-context":
        shift = draw(st.sampled_from([0.01, -0.01, 0.3]))
        result = _answer(demonstrate, query, asked + shift)
        accept = None
        if query.context is None:
            accept = "documented: the query let the env choose the context"
        return Case(
            "agent.tell", name, what, lambda: agent.tell(result), ("context",), accept=accept
        )
    if what in ("nan-cost", "inf-cost"):
        good = _answer(demonstrate, query, asked)
        cost = math.nan if what == "nan-cost" else math.inf
        result = Result(query, Rollout(good.context, good.trajectory, cost, good.info))
        return Case("agent.tell", name, what, lambda: agent.tell(result), ("task_cost",))
    # other-trajectory: an execution result whose movement is not the one asked for
    assert query.modality is Modality.EXECUTION and query.trajectory is not None
    good = _answer(demonstrate, query, asked)
    moved = query.trajectory.values + 0.1
    other = Trajectory(query.trajectory.time, moved, query.trajectory.columns)
    result = Result(query, Rollout(good.context, good.trajectory, 0.0, commanded=other))
    return Case("agent.tell", name, what, lambda: agent.tell(result), ("trajectory",))


def _answer(demonstrate: Callable[..., Result], query: Query, context: np.ndarray) -> Result:
    """What the runner would tell: a result carrying ``query`` at ``context``."""
    base = demonstrate(np.asarray(context, dtype=np.float64))
    commanded = query.trajectory if query.modality is Modality.EXECUTION else None
    return Result(
        query, Rollout(base.context, base.trajectory, base.task_cost, commanded=commanded)
    )


def agent_predict(draw: Draw) -> Case:
    """``predict(context)`` with bad contexts, outside the box, or before any data."""
    name = draw(st.sampled_from(sorted(AGENTS)))
    make, _, dims = AGENTS[name]
    what = draw(st.sampled_from([*ARRAY_KINDS, "before-fit", "outside-box-extrapolate"]))
    if what == "before-fit":
        agent = {
            "ActiveProMPAgent": lambda: ActiveProMPAgent(
                EpistemicEntropy(), context_low=[0.0], context_high=[1.0]
            ),
            "ActiveImitationAgent": lambda: _skill_agent(ActiveImitationAgent),
            "ArbitrationAgent": lambda: _skill_agent(ArbitrationAgent),
            "IntrinsicallyMotivatedAgent": lambda: _skill_agent(IntrinsicallyMotivatedAgent),
            "ProMPAgent": lambda: ProMPAgent(ProMP()),
            "FMPAgent": lambda: FMPAgent(FourierMP()),
        }[name]()
        return Case(
            "agent.predict", name, what,
            lambda: agent.predict(_good_context(name)), ("fit", "demonstration", "results"),
        )  # fmt: skip
    agent = fitted_agent(name)
    if what == "outside-box-extrapolate":
        far = _good_context(name) + 0.5
        return Case(
            "agent.predict", name, what,
            lambda: agent.predict(far, extrapolate=True), ("context",),
            accept="documented: extrapolate=True predicts outside the context box",
        )  # fmt: skip
    value = bad_array(draw, (dims,), what)
    # A skill agent's context is its goal (the box is the goal space G).
    return Case(
        "agent.predict", name, f"context {what}",
        lambda: agent.predict(value), ("context", "goal"),
    )  # fmt: skip


ESTIMATORS: dict[str, Callable[..., Any]] = {
    "FourierMP": lambda **kw: FourierMP(n_components=2, **kw),
    "ProMP": lambda **kw: ProMP(n_basis=8, n_components=1, **kw),
    "BayesianProMP": lambda **kw: BayesianProMP(n_basis=6, max_components=2, **kw),
    "RobotObjectProMP": lambda **kw: RobotObjectProMP(n_robot_dims=1, goal_dims=(0,), **kw),
}

#: A numeric parameter of each estimator that fuzzing sets to bad values.
PARAMETERS = {
    "FourierMP": ("n_components", "reg_covar", "max_iter"),
    "ProMP": ("n_basis", "n_components", "ridge"),
    "BayesianProMP": ("n_basis", "max_components", "ridge"),
    "RobotObjectProMP": ("n_basis", "max_components", "ridge"),
}


def _good_trajectories() -> np.ndarray:
    t = np.linspace(0.0, 1.0, 24, endpoint=False)
    return np.stack(
        [np.column_stack([np.sin(2 * np.pi * t + p), np.cos(2 * np.pi * t + p)]) for p in range(6)]
    )


def _fit(name: str, estimator: Any, Y: Any) -> Any:
    if name == "BayesianProMP":
        return estimator.fit(np.linspace(0.0, 1.0, 6)[:, None], Y)
    return estimator.fit(Y)


def estimator_fit(draw: Draw) -> Case:
    """``fit`` with bad demonstrations, bad parameters, or methods before ``fit``."""
    name = draw(st.sampled_from(sorted(ESTIMATORS)))
    what = draw(st.sampled_from(["Y", "Y", "parameter", "too-few", "short", "before-fit", "C"]))
    Y = _good_trajectories()
    if what == "Y":
        kind = draw(st.sampled_from(ARRAY_KINDS))
        value = bad_array(draw, Y.shape, kind)
        if kind == "wrong-shape":  # any (n, T >= 2, D >= 1) is a valid shape: break the rank
            dims = draw(st.sampled_from([(), (5,), (2, 0), (6, 4, 0), (6, 0, 2), (2, 3, 4, 2)]))
            value = np.full(dims, 0.1)
        return Case(
            "estimator.fit", name, f"Y {kind}",
            lambda: _fit(name, ESTIMATORS[name](), value), ("Y",),
        )  # fmt: skip
    if what == "parameter":
        parameter = draw(st.sampled_from(PARAMETERS[name]))
        integer = parameter.startswith(("n_", "max_"))
        value = bad_number(draw, positive=True, integer=integer)
        if parameter == "ridge" and value == 0.0:
            value = -1.0
        return Case(
            "estimator.fit", name, f"{parameter}={value!r}",
            lambda: _fit(name, ESTIMATORS[name](**{parameter: value}), Y), (parameter,),
        )  # fmt: skip
    if what == "too-few":
        return Case(
            "estimator.fit", name, what,
            lambda: _fit(name, ESTIMATORS[name](), Y[:1]), ("demonstrations",),
        )  # fmt: skip
    if what == "short":
        return Case(
            "estimator.fit", name, "T = 1",
            lambda: _fit(name, ESTIMATORS[name](), Y[:, :1]), ("samples", "T"),
        )  # fmt: skip
    if what == "C":
        if name != "BayesianProMP":
            return estimator_fit(draw)
        kind = draw(st.sampled_from([k for k in ARRAY_KINDS if k != "huge"]))
        C = bad_array(draw, (6, 1), kind)
        return Case(
            "estimator.fit", name, f"C {kind}",
            lambda: ESTIMATORS[name]().fit(C, Y), ("C",),
        )  # fmt: skip
    method = {
        "FourierMP": lambda e: e.sample(2),
        "ProMP": lambda e: e.sample(2),
        "BayesianProMP": lambda e: e.predict([0.5]),
        "RobotObjectProMP": lambda e: e.robot_weights_for_goal([0.5]),
    }[name]
    return Case(
        "estimator.order", name, what,
        lambda: method(ESTIMATORS[name]()), ("fit",),
    )  # fmt: skip


def runner_run(draw: Draw) -> Case:
    """``run`` with bad budgets, initial data, evaluation counts or test contexts."""
    env_id = "lfd/PandaThrowing-v1"
    target = env(env_id)
    oracle = target.unwrapped.oracle
    agent = _skill_agent(ActiveImitationAgent)
    what = draw(st.sampled_from(["budget", "initial", "evaluate_at", "test_contexts"]))
    if what == "budget":
        value = bad_number(draw, positive=False, integer=True)
        return Case(
            "runner.run", env_id, f"budget={value!r}",
            lambda: run(agent, target, oracle, value), ("budget",),
        )  # fmt: skip
    if what == "initial":
        bad = [-1, 2.5, "2", None, [[np.nan, 0.0]], [[5.0, 5.0]], [[0.5]]]
        value = draw(st.sampled_from(bad))
        return Case(
            "runner.run", env_id, f"initial={value!r}",
            lambda: run(agent, target, oracle, 0, initial=value), ("initial",),
        )  # fmt: skip
    if what == "evaluate_at":
        value = draw(st.sampled_from([[-1], [100], ["a"], 3]))
        return Case(
            "runner.run", env_id, f"evaluate_at={value!r}",
            lambda: run(agent, target, oracle, 1, evaluate_at=value), ("evaluate_at",),
        )  # fmt: skip
    kind = draw(st.sampled_from(ARRAY_KINDS))
    value = bad_array(draw, (3, 2), kind)
    if kind == "none":
        return Case(
            "runner.run", env_id, "test_contexts=None",
            lambda: run(agent, target, oracle, 0, test_contexts=value), ("test_contexts",),
            accept="documented: no test contexts, no evaluation",
        )  # fmt: skip
    return Case(
        "runner.run", env_id, f"test_contexts {kind}",
        lambda: run(agent, target, oracle, 0, test_contexts=value), ("test_contexts",),
    )  # fmt: skip


#: Every area: name -> case generator.
AREAS: dict[str, Callable[[Draw], Case]] = {
    "env.reset": env_reset,
    "env.step": env_step,
    "execute": env_execute,
    "agent.tell": agent_tell,
    "agent.predict": agent_predict,
    "estimator": estimator_fit,
    "runner": runner_run,
}


def run_area(area: str, n: int, seed_offset: int = 0) -> list[Outcome]:
    """Draw ``n`` cases of ``area`` (deterministically) and classify each."""
    outcomes: list[Outcome] = []

    @settings(
        max_examples=n,
        derandomize=True,
        database=None,
        deadline=None,
        phases=("generate",),
        suppress_health_check=list(HealthCheck),
    )
    @given(st.data())
    def probe(data: st.DataObject) -> None:
        outcomes.append(classify(AREAS[area](data.draw)))

    probe()
    return outcomes


def counts(outcomes: Sequence[Outcome]) -> dict[str, int]:
    """``tried``, ``clear``, ``accept``, ``other`` of some outcomes."""
    out = {"tried": len(outcomes), "clear": 0, "accept": 0, "other": 0}
    for outcome in outcomes:
        out[outcome.verdict] += 1
    return out


def others(outcomes: Sequence[Outcome]) -> Iterator[str]:
    """One line per outcome classified ``other``."""
    for outcome in outcomes:
        if outcome.verdict == "other":
            yield f"{outcome.case.label}: {outcome.detail}"
