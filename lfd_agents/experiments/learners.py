"""The learners of the experiments, configured from a task's bundle.

One place that turns a task (:class:`~lfd_envs.bundle.TaskBundle`: its context box,
movement spec, object columns, teacher) into the thesis's learners, so that chapter 4's
pouring study, chapter 5's throwing study and the RL comparison build them alike:

* :func:`active_promp_agent`: chapter 4's Bayesian ProMP with a context strategy
  (Active, Random, GP, Conkey19, Min-Lik) over the task's contexts;
* :func:`skill_agent`: chapter 5's robot-object learners (active imitation, intrinsic
  motivation, arbitration) over the task's movement and object columns;
* :func:`make_learner`: a learner of the RL comparison from its
  :class:`~lfd_envs.bundle.LearnerSpec`, with its initial demonstrations and teacher.

Initial demonstrations come from a random stream per learner kind,
``default_rng([seed, salt])`` with the salts of :data:`INITIAL_STREAMS`, so that every
method of a seed starts from the same demonstrations.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from lfd_agents.core.protocol import Agent
from lfd_agents.learners.active import ActiveProMPAgent, Strategy, make_strategy
from lfd_agents.learners.arbitration import (
    ActiveImitationAgent,
    ArbitrationAgent,
    IntrinsicallyMotivatedAgent,
    SkillAgent,
)
from lfd_agents.learners.rhythmic import FMPAgent
from lfd_envs.bundle import TaskBundle
from lfd_envs.database import DemonstrationDatabase
from lfd_envs.oracle import FixedDurationOracle

#: Salt of the initial demonstrations' random stream of each learner kind (chapter 4's
#: learners draw from stream 4, chapter 5's from stream 5).
INITIAL_STREAMS = {"active-promp": 4, "active-imitation": 5}
#: Chapter 5's learners by kind.
SKILL_AGENTS: dict[str, type[SkillAgent]] = {
    "imitation": ActiveImitationAgent,
    "intrinsic": IntrinsicallyMotivatedAgent,
    "arbitration": ArbitrationAgent,
}
#: Learner kinds of :class:`~lfd_envs.bundle.LearnerSpec`.
LEARNER_KINDS = ("active-promp", "active-imitation", "fmp")


def _timed_spec(bundle: TaskBundle) -> Any:
    spec = bundle.movement_spec
    if spec.time is None:
        raise ValueError(
            f"{bundle.env_id} declares no movement time (movement_spec.time): the ProMP "
            "learners need the thesis's sample times"
        )
    return spec


def active_promp_agent(
    bundle: TaskBundle,
    strategy: str | Strategy,
    seed: int,
    *,
    candidates: ArrayLike | None = None,
    n_evaluations: int = 100,
) -> ActiveProMPAgent:
    """Chapter 4's learner with ``strategy`` (a strategy, or a name of ``make_strategy``).

    Over the task's context box, its movement columns resampled at the movement spec's
    times, predictions clipped to its range; requests among ``candidates`` (e.g. a
    database's contexts) or by TPE over the box with ``n_evaluations``.
    """
    spec = _timed_spec(bundle)
    box = bundle.context_box
    time = spec.time
    return ActiveProMPAgent(
        make_strategy(strategy) if isinstance(strategy, str) else strategy,
        context_low=np.array(box.low),
        context_high=np.array(box.high),
        candidates=candidates,
        n_evaluations=n_evaluations,
        columns=spec.columns,
        duration=float(time[-1] - time[0]),
        n_samples=time.size,
        movement_low=None if spec.low is None else np.array(spec.low),
        movement_high=None if spec.high is None else np.array(spec.high),
        random_state=seed,
    )


def skill_agent_kwargs(bundle: TaskBundle) -> dict[str, Any]:
    """The :class:`~lfd_agents.learners.arbitration.SkillAgent` settings of a task.

    The goal space (the context box), the trajectory columns (the movement's, then the
    task's object columns), the movement spec's times and the movement range the robot
    part is clipped to.
    """
    spec = _timed_spec(bundle)
    if spec.low is None or spec.high is None:
        raise ValueError(f"{bundle.env_id}'s movement spec has no range to clip to")
    box = bundle.context_box
    return {
        "goal_low": np.array(box.low),
        "goal_high": np.array(box.high),
        "columns": (*spec.columns, *bundle.object_columns),
        "n_robot_dims": len(spec.columns),
        "time": np.array(spec.time),
        "robot_low": np.array(spec.low),
        "robot_high": np.array(spec.high),
    }


def skill_agent(bundle: TaskBundle, kind: str, seed: int, **kwargs: Any) -> SkillAgent:
    """Chapter 5's learner ``kind`` in :data:`SKILL_AGENTS` for the task."""
    if kind not in SKILL_AGENTS:
        raise ValueError(f"kind must be one of {sorted(SKILL_AGENTS)}, found {kind!r}")
    return SKILL_AGENTS[kind](**skill_agent_kwargs(bundle), random_state=seed, **kwargs)


def make_learner(
    bundle: TaskBundle,
    label: str,
    seed: int,
    *,
    quick: bool = False,
    database: DemonstrationDatabase | None = None,
) -> tuple[Agent, Any, Any]:
    """The RL comparison's learner ``label`` of the task: ``(agent, initial, teacher)``.

    ``initial`` is the initial demonstrations' contexts (or their number, 0 for the FMP,
    which asks for its one long demonstration); ``teacher`` answers the agent's
    demonstration requests (the database's nearest entry, or the env's oracle).

    Raises
    ------
    ValueError
        If the task has no RL settings, no learner ``label``, or one of an unknown kind.
    """
    if bundle.rl is None:
        raise ValueError(f"the task {bundle.name!r} is not part of the RL comparison")
    if label not in bundle.rl.learners:
        raise ValueError(f"the task {bundle.name!r} has no learner {label!r}")
    spec = bundle.rl.learners[label]
    options = spec.settings(quick)
    teacher = bundle.teacher(database)
    if spec.kind == "active-promp":
        candidates = None if database is None else np.asarray(database.contexts)
        agent: Agent = active_promp_agent(
            bundle,
            options.get("strategy", "active"),
            seed,
            candidates=candidates,
            n_evaluations=int(options.get("n_evaluations", 100)),
        )
        initial = bundle.draw_contexts(2, seed, INITIAL_STREAMS[spec.kind], database)
        return agent, initial, teacher
    if spec.kind == "active-imitation":
        agent = skill_agent(bundle, "imitation", seed, **options)
        initial = bundle.draw_contexts(2, seed, INITIAL_STREAMS[spec.kind], database)
        return agent, initial, teacher
    if spec.kind == "fmp":
        task = bundle.task
        n_steps = int(round(task.episode_duration / task.control_dt))
        duration = options.get("demonstration_s")
        long_demo = teacher if duration is None else FixedDurationOracle(teacher, duration)
        return FMPAgent(n_steps=n_steps, random_state=seed), 0, long_demo
    raise ValueError(f"unknown learner kind {spec.kind!r}; the kinds are {LEARNER_KINDS}")


def learner_settings(bundle: TaskBundle, quick: bool) -> dict[str, Any]:
    """What the summaries report of the task's learners beyond their kinds (the FMP's demo)."""
    if bundle.rl is None:
        return {}
    out: dict[str, Any] = {}
    for spec in bundle.rl.learners.values():
        if spec.kind == "fmp":
            duration = spec.settings(quick).get("demonstration_s")
            out["fmp_demonstration_s"] = "oracle default" if duration is None else duration
    return out
