"""The one trajectory-execution path used by oracles, agents and RL wrappers."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import mujoco
import mujoco.rollout
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.context_box import ContextBox
from lfd_envs.control.joint import ServoSchedule
from lfd_envs.control.reference import Reference
from lfd_envs.environment import TIME_EPS, LfdEnv, unwrap
from lfd_envs.records import Rollout, Trajectory
from lfd_envs.task import Task
from lfd_envs.validation import check_int
from lfd_envs.vector import RolloutStepper

#: A closed-loop movement: called at every control period with the environment, it
#: returns the reference to track during that period.
Policy = Callable[[LfdEnv], Reference | ServoSchedule]


def execute(
    env: gym.Env[Any, Any],
    trajectory: Trajectory | Policy,
    context: ArrayLike | None = None,
    seed: int | None = None,
    *,
    options: dict[str, Any] | None = None,
    on_period: Callable[[LfdEnv], None] | None = None,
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
        control period and returns the :class:`~lfd_envs.control.reference.Reference` to track
        (or what :meth:`LfdEnv.action_reference` returns: for a joint-controlled task the
        period's :class:`~lfd_envs.control.joint.ServoSchedule`).
    context : array-like, optional
        The episode's context; sampled from the env's ``np_random`` when omitted.
    seed : int, optional
        Passed to ``reset``.
    options : dict, optional
        Further ``reset`` options for the task.
    on_period : callable, optional
        ``on_period(base_env)``, called after the reset and after every control period
        (e.g. to render a video's frames: :mod:`lfd_envs.video`); it must not change the
        simulation.

    Returns
    -------
    Rollout
        The realised context; the recorded trajectory, one row per control period
        from time 0 (``task.record_columns``, its ``movement_columns`` the task's, which a
        learner imitates); the task cost; ``info`` with the task's outcome terms,
        ``return`` (sum of rewards), ``sim_unstable``, ``tracking_rmse`` (m or rad, over
        the whole episode), ``n_steps`` and ``terminated``; and ``commanded``, the
        movement itself.
    """
    base = unwrap(env)
    if not isinstance(trajectory, Trajectory) and not callable(trajectory):
        raise TypeError(
            f"execute: trajectory must be a Trajectory (the movement, in the columns "
            f"{base.task.movement_columns}) or a callable policy(env) -> Reference, found "
            f"{type(trajectory).__name__}; wrap an array as Trajectory(time, values, columns)"
        )
    if options is not None and not isinstance(options, dict):
        raise TypeError(f"execute: options must be a dict of reset options, found {options!r:.60}")
    reset_options = dict(options or {})
    if context is not None:
        reset_options["context"] = context
    base.reset(seed=seed, options=reset_options)
    policy = None if isinstance(trajectory, Trajectory) else trajectory
    reference = base.movement_plan(trajectory) if isinstance(trajectory, Trajectory) else None
    times = [base.physics.time]
    rows = [base.task.record(base.physics)]
    columns = base.task.record_columns
    if on_period is not None:
        on_period(base)
    total_reward = 0.0
    squared_errors = []
    while True:
        # A closed-loop policy may read the observation; an open-loop movement does not.
        _, reward, terminated, truncated, info = base.advance(
            policy(base) if policy is not None else reference,  # type: ignore[arg-type]
            observe=policy is not None,
        )
        total_reward += reward
        if info["sim_unstable"]:
            break
        squared_errors.append(info["tracking_error"] ** 2)
        times.append(base.physics.time)
        rows.append(base.task.record(base.physics))
        if on_period is not None:
            on_period(base)
        if terminated or truncated:
            break
    recorded = Trajectory(np.array(times), np.array(rows), columns, base.task.movement_columns)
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
    movement_at: Callable[[NDArray[np.float64]], Trajectory | Policy]
    | Sequence[Trajectory | Policy],
    contexts: ArrayLike,
    *,
    seed: int = 0,
    n_threads: int = 1,
    rollout: bool | None = None,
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
        step-based RL policy through ``env.action_reference``). Or the movements
        themselves, one per context (a sequence of ``len(contexts)``): a search that
        tries several candidates at the same context (CMA-ES) evaluates them in one call.
    contexts : array-like of shape (n, n_context)
        Test contexts, validated against the env's context space.
    seed : int, default 0
        Reset seed of the ``k``-th context is ``seed + k`` (common random numbers).
    n_threads : int, default 1
        Threads of MuJoCo's rollouts.
    rollout : bool, optional
        Run the movements as open-loop rollouts in MuJoCo's C threads
        (``mujoco.rollout``). By default whenever they can be: every movement is a
        Trajectory and the task gives its episodes' controls ahead
        (:meth:`Task.open_loop_episode`, the joint-servo tasks). Otherwise, with
        ``n_threads > 1``, the movements run in batches of worlds (copies of the env),
        every control period of a batch at once on the machinery of the vector envs
        (:meth:`LfdEnv.period_loop` of every world, the physics of all in one
        :class:`~lfd_envs.vector.RolloutStepper`): the task's own Python per world, its
        physics in ``n_threads`` threads; closed-loop policies too. With ``n_threads=1``
        (or ``rollout=False`` and one thread) every movement runs through
        :func:`execute`. All paths give the same costs bit for bit (the models disable the
        solver's warm start, so a step depends on the state alone; tested per task).

    Returns
    -------
    ndarray of shape (n,)
    """
    base = unwrap(env)
    array = ContextBox.from_space(base.context_space, base.env_name).validate_many(contexts)
    threads = check_int(n_threads, name="n_threads", minimum=1)
    if callable(movement_at):
        movements = [movement_at(context) for context in array]
    else:
        movements = list(movement_at)
        if len(movements) != len(array):
            raise ValueError(
                f"evaluate_movements: {len(movements)} movements for {len(array)} contexts; "
                "give one movement per context (or a callable movement_at)"
            )
    if rollout is None:
        rollout = all(isinstance(m, Trajectory) for m in movements) and _rolls_out(base)
    if rollout:
        return _rollout_costs(base, movements, array, seed, threads)
    if threads > 1 and len(array) > 1:
        return _batched_costs(base, movements, array, seed, threads)
    costs = np.empty(len(array))
    for k, (context, movement) in enumerate(zip(array, movements, strict=True)):
        costs[k] = execute(env, movement, context=context, seed=seed + k).task_cost
    return costs


#: Control periods simulated per chunk of the threaded evaluation (0.1 s at 240 Hz).
ROLLOUT_CHUNK_S = 0.1


def _rolls_out(base: LfdEnv) -> bool:
    """Whether the task of ``base`` gives open-loop episodes (its method is overridden)."""
    return type(base.task).open_loop_episode is not Task.open_loop_episode


def _rollout_costs(
    base: LfdEnv,
    movements: list[Trajectory | Policy],
    contexts: NDArray[np.float64],
    seed: int,
    n_threads: int,
) -> NDArray[np.float64]:
    """The costs of open-loop movements rolled out in chunks by ``mujoco.rollout``."""
    model, task = base.model, base.task
    n_periods = int(np.ceil(base.episode_duration / task.control_dt - TIME_EPS)) + 1
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    states = np.empty((len(contexts), mujoco.mj_stateSize(model, spec)))
    controls = []
    control_spec = None
    for k, (context, movement) in enumerate(zip(contexts, movements, strict=True)):
        if not isinstance(movement, Trajectory):
            raise TypeError("rollouts need open-loop movements (Trajectory), found a policy")
        base.reset(seed=seed + k, options={"context": context})
        episode = task.open_loop_episode(base.physics, base.movement_plan(movement), n_periods)
        if episode is None:
            raise RuntimeError(f"{task.name} gives no open-loop episode: use rollout=False")
        controls.append(episode.controls)
        control_spec = episode.control_spec
        mujoco.mj_getState(model, base.data, states[k], spec)
    plan = np.stack(controls)
    monitor = task.rollout_monitor(model, contexts)
    datas = base.rollout_data(n_threads)
    steps = base.n_substeps
    chunk = max(1, int(round(ROLLOUT_CHUNK_S / task.control_dt)))
    active = np.arange(len(contexts))
    unstable = np.zeros(len(contexts), dtype=bool)
    for first in range(0, n_periods, chunk):
        periods = plan[active, first : first + chunk]
        control = np.repeat(periods, steps, axis=1)
        out, _ = mujoco.rollout.rollout(
            model, datas, states[active], control, control_spec=control_spec,
        )  # fmt: skip
        ended = np.zeros(len(active), dtype=bool)
        for j in range(periods.shape[1]):
            end_states = out[:, (j + 1) * steps - 1]
            alive = ~ended
            ended[alive] = monitor.update(active[alive], end_states[alive])
        # MuJoCo resets a diverging simulation (time goes back) or leaves NaN behind.
        expected = states[active, 0] + periods.shape[1] * steps * model.opt.timestep
        broken = ~np.all(np.isfinite(out), axis=(1, 2)) | (out[:, -1, 0] < expected - 1e-6)
        unstable[active[broken]] = True
        states[active] = out[:, -1]
        active = active[~(ended | broken)]
        if active.size == 0:
            break
    costs = monitor.costs()
    costs[unstable] = task.worst_cost
    return costs


#: Worlds per batch of the batched evaluation (per thread).
WORLDS_PER_THREAD = 8


def _batched_costs(
    base: LfdEnv,
    movements: list[Trajectory | Policy],
    contexts: NDArray[np.float64],
    seed: int,
    n_threads: int,
) -> NDArray[np.float64]:
    """The costs of :func:`execute` of every movement, run in batches of worlds.

    The worlds are copies of ``base`` (``copy.deepcopy``: any task, registered or not),
    kept on it for the next call. Each world is reset as :func:`execute` resets it
    (``seed + k``, the context) and advanced period by period as
    :meth:`LfdEnv.advance` advances it, the periods of the batch stepped together by a
    :class:`~lfd_envs.vector.RolloutStepper`.
    """
    size = min(len(contexts), WORLDS_PER_THREAD * n_threads)
    worlds = base.batch_worlds(size)
    stepper = RolloutStepper(base.model, n_threads)
    costs = np.empty(len(contexts))
    try:
        for first in range(0, len(contexts), size):
            rows = list(range(first, min(first + size, len(contexts))))
            plans: list[Any] = []
            for world, k in zip(worlds, rows, strict=False):
                world.reset(seed=seed + k, options={"context": contexts[k]})
                movement = movements[k]
                plans.append(
                    world.movement_plan(movement) if isinstance(movement, Trajectory) else None
                )
            active = list(range(len(rows)))
            while active:
                loops = []
                for j in active:
                    world, plan = worlds[j], plans[j]
                    policy = movements[rows[j]]
                    loops.append(world.period_loop(plan if plan is not None else policy(world)))  # type: ignore[operator]
                outcomes = stepper.run([worlds[j] for j in active], loops)
                still = []
                for j, outcome in zip(active, outcomes, strict=True):
                    _, _, terminated, truncated, info = worlds[j].finish_period(
                        outcome, observe=plans[j] is None
                    )
                    if terminated or truncated:
                        costs[rows[j]] = info["task_cost"]
                    else:
                        still.append(j)
                active = still
    finally:
        stepper.close()
    return costs
