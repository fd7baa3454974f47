"""The one trajectory-execution path used by oracles, agents and RL wrappers."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.context_box import ContextBox
from lfd_envs.control.reference import Reference
from lfd_envs.environment import LfdEnv, unwrap
from lfd_envs.records import Rollout, Trajectory

#: A closed-loop movement: called at every control period with the environment, it
#: returns the reference to track during that period.
Policy = Callable[[LfdEnv], Reference]


def execute(
    env: gym.Env[Any, Any],
    trajectory: Trajectory | Policy,
    context: ArrayLike | None = None,
    seed: int | None = None,
    *,
    options: dict[str, Any] | None = None,
) -> Rollout:
    """Reset ``env`` and track a whole movement with its controller; record what happened.

    Parameters
    ----------
    env : gymnasium.Env
        An lfd_envs environment (wrappers are looked through).
    trajectory : Trajectory or callable
        The movement, in the task's movement columns (``task.movement_columns``),
        time stamps relative to the episode start. Before its first sample the
        controller holds that sample; after its last sample it holds the last one
        until the episode ends (time limit or task termination). A callable is a
        closed-loop movement (a scripted teacher): ``policy(env)`` is called at every
        control period and returns the :class:`~lfd_envs.control.reference.Reference` to track.
    context : array-like, optional
        The episode's context; sampled from the env's ``np_random`` when omitted.
    seed : int, optional
        Passed to ``reset``.
    options : dict, optional
        Further ``reset`` options for the task.

    Returns
    -------
    Rollout
        The realised context; the recorded trajectory, one row per control period
        from time 0 (columns from ``task.record``); the task cost; ``info`` with the
        task's outcome terms, ``return`` (sum of rewards), ``sim_unstable``,
        ``tracking_rmse`` (m or rad, over the whole episode), ``n_steps``, ``terminated``
        and ``movement_columns`` (the task's, which a learner imitates); and
        ``commanded``, the movement itself.
    """
    base = unwrap(env)
    reset_options = dict(options or {})
    if context is not None:
        reset_options["context"] = context
    base.reset(seed=seed, options=reset_options)
    policy = None if isinstance(trajectory, Trajectory) else trajectory
    reference = (
        base.task.movement_reference(base.physics, trajectory)
        if isinstance(trajectory, Trajectory)
        else None
    )
    times = [base.physics.time]
    rows = [base.task.record(base.physics)]
    total_reward = 0.0
    squared_errors = []
    while True:
        _, reward, terminated, truncated, info = base.advance(
            policy(base) if policy is not None else reference  # type: ignore[arg-type]
        )
        total_reward += reward
        if info["sim_unstable"]:
            break
        squared_errors.append(info["tracking_error"] ** 2)
        times.append(base.physics.time)
        rows.append(base.task.record(base.physics))
        if terminated or truncated:
            break
    columns = tuple(rows[0])
    recorded = Trajectory(
        np.array(times), np.array([[row[c] for c in columns] for row in rows]), columns
    )
    outcome = {
        key: value
        for key, value in info.items()
        if key not in ("time", "tracking_error") and not key.startswith("reward_")
    }
    outcome.update(
        {
            "return": total_reward,
            "tracking_rmse": float(np.sqrt(np.mean(squared_errors)))
            if squared_errors
            else float("nan"),
            "n_steps": len(rows) - 1,
            "terminated": bool(terminated),
            "movement_columns": list(base.task.movement_columns),
        }
    )
    task_cost = outcome.pop("task_cost")
    return Rollout(
        context=base.context.copy(),
        trajectory=recorded,
        task_cost=task_cost,
        info=outcome,
        commanded=None if policy is not None else trajectory,  # type: ignore[arg-type]
    )


def evaluate_movements(
    env: gym.Env[Any, Any],
    movement_at: Callable[[NDArray[np.float64]], Trajectory | Policy],
    contexts: ArrayLike,
    *,
    seed: int = 0,
) -> NDArray[np.float64]:
    """Task cost of executing ``movement_at(c)`` at every context ``c``: the one evaluation.

    Learners (``agent.predict``), RL policies and scripted baselines are all evaluated
    through this function, so that their costs are comparable.

    Parameters
    ----------
    env : gymnasium.Env
        An lfd_envs environment.
    movement_at : callable
        ``movement_at(context)`` returns a Trajectory in the task's movement columns, or a
        closed-loop policy ``policy(env) -> Reference`` (as :func:`execute` accepts; e.g. a
        step-based RL policy through ``env.action_reference``).
    contexts : array-like of shape (n, n_context)
        Test contexts, validated against the env's context space.
    seed : int, default 0
        Reset seed of the ``k``-th context is ``seed + k`` (common random numbers).

    Returns
    -------
    ndarray of shape (n,)
    """
    base = unwrap(env)
    array = ContextBox.from_space(base.context_space, base.env_name).validate_many(contexts)
    costs = np.empty(len(array))
    for k, context in enumerate(array):
        rollout = execute(env, movement_at(context), context=context, seed=seed + k)
        costs[k] = rollout.task_cost
    return costs
