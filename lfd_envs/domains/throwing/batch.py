"""Step-based control periods of many throwing worlds at once (the native vector env's path).

:class:`ThrowingBatch` is :meth:`ThrowingTask.period_batch
<lfd_envs.domains.throwing.task.ThrowingTask.period_batch>`: for the worlds of an
:class:`~lfd_envs.vector.LfdVectorEnv` it does what :meth:`LfdEnv.step
<lfd_envs.environment.LfdEnv.step>` does for one, with the per-period maths as numpy over the
batch: the actions' commands and their servo set-points
(:meth:`ThrowingTask.action_reference`, :meth:`ServoSchedule.segment
<lfd_envs.control.joint.ServoSchedule.segment>`), the tracking error, the release and the
rest of the can (:meth:`ThrowingTask.after_period`), the observation, the reward and the
termination. What stays per world is MuJoCo's: the feed-forward's inverse dynamics, the
kinematics of the final state, the collision test of a can in flight, and the physics,
which runs in the vector env's :class:`~lfd_envs.vector.RolloutStepper`. The results equal
the single env's step bit for bit (``tests/envs/test_vector.py`` runs every id through
both); an unstable world, an episode's end and its outcome go through the single env's own
code.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from lfd_envs.control.joint import ServoSchedule, feedforward_of, servo_ctrl
from lfd_envs.control.tracking import TrackingOutcome
from lfd_envs.environment import TIME_EPS
from lfd_envs.robot import VELOCITY_LIMITS, panda

if TYPE_CHECKING:
    from lfd_envs.domains.throwing.physics import ThrowingPhysics
    from lfd_envs.domains.throwing.task import ThrowingTask
    from lfd_envs.environment import LfdEnv
    from lfd_envs.vector import RolloutStepper


class ThrowingBatch:
    """The step of many throwing worlds (see the module docstring)."""

    def __init__(self, worlds: Sequence[LfdEnv]) -> None:
        from lfd_envs.domains.throwing import task as throwing_task

        self._t = throwing_task
        self.worlds = list(worlds)
        first = self.worlds[0]
        space = first.action_space
        self._low, self._high = space.low, space.high
        obs_space = first.observation_space
        self._obs_low, self._obs_high, self._obs_dtype = (
            obs_space.low,
            obs_space.high,
            obs_space.dtype,
        )
        physics = cast("ThrowingPhysics", first.physics)
        self._arm_q, self._arm_v, self._arm_u = physics.arm_q, physics.arm_v, physics.arm_u
        self._can_body, self._can_qpos, self._can_dof = (
            physics.can_body,
            physics.can_qpos,
            physics.can_dof,
        )
        self._robot = physics.robot
        self._steps = first.n_substeps
        self._dt = float(first.model.opt.timestep)
        self._control_dt = first.task.control_dt
        self._n_obs = obs_space.shape[0]

    def step(
        self, rows: NDArray[np.intp], actions: NDArray[np.float64], stepper: RolloutStepper
    ) -> tuple[
        NDArray[np.float32],
        NDArray[np.float64],
        NDArray[np.bool_],
        NDArray[np.bool_],
        list[dict[str, Any]],
    ]:
        """One control period of ``worlds[rows]`` with ``actions`` (len(rows), 7)."""
        t = self._t
        worlds = [self.worlds[i] for i in rows]
        tasks = [cast("ThrowingTask", world.task) for world in worlds]
        datas = [world.data for world in worlds]
        n = len(worlds)
        if not np.all(np.isfinite(actions)):
            bad = rows[~np.all(np.isfinite(actions), axis=1)]
            raise ValueError(f"actions must be finite, found non-finite actions of worlds {bad}")
        clipped = np.minimum(np.maximum(actions, self._low), self._high)
        # ThrowingTask.action_reference, then ServoSchedule.segment, row by row.
        t0 = np.array([data.time for data in datas])
        t1 = t0 + self._control_dt
        span = (t1 - t0)[:, None]
        begin = np.stack([task._command for task in tasks])
        target = t._JOINT_CENTRE + t._JOINT_HALF_RANGE * clipped
        limit = VELOCITY_LIMITS * span
        command = begin + np.clip(target - begin, -limit, limit)
        middle = (t0 + self._dt * (self._steps - 1) / 2)[:, None]
        step = command - begin
        position = begin + ((middle - t0[:, None]) / span) * step
        velocity = step / span
        feedforward = np.zeros_like(position)
        moving = np.any(velocity != 0.0, axis=1)
        zero = np.zeros((1, 7))
        for k in np.flatnonzero(moving):
            feedforward[k] = feedforward_of(worlds[k].physics).batch(
                position[k : k + 1], velocity[k : k + 1], zero
            )[0]
        ctrl = servo_ctrl(self._robot, position, velocity, feedforward)
        arm_q, arm_u = self._arm_q, self._arm_u
        squared = np.empty(n)
        for k, (task, data) in enumerate(zip(tasks, datas, strict=True)):
            task._command = command[k]
            error = position[k] - data.qpos[arm_q]
            squared[k] = float(error @ error)
            data.ctrl[arm_u] = ctrl[k]
        stepper._step(worlds, self._steps)
        # The end of track() and the period's bookkeeping.
        unstable: list[int] = []
        for k, world in enumerate(worlds):
            reason = world.physics.unstable_reason()
            if reason is not None:
                unstable.append(k)
                continue
            mujoco.mj_kinematics(world.model, world.data)
            mujoco.mj_comPos(world.model, world.data)
            world._tracked = (
                ServoSchedule(t0[k], self._steps, self._steps * self._dt, ctrl[k : k + 1],
                              position[k : k + 1], None),
                float(datas[k].time),
            )  # fmt: skip
            world._setpoint = None
        stable = np.setdiff1d(np.arange(n), unstable)
        self._after_period([worlds[k] for k in stable], [tasks[k] for k in stable])
        observations = np.empty((n, self._n_obs), dtype=self._obs_dtype)
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        infos: list[dict[str, Any]] = [{} for _ in range(n)]
        if stable.size:
            self._finish(
                [worlds[k] for k in stable],
                [tasks[k] for k in stable],
                np.sqrt(squared[stable]),
                observations,
                rewards,
                terminated,
                truncated,
                infos,
                stable,
            )
        for k in unstable:
            outcome = TrackingOutcome(worlds[k].physics.unstable_reason(), self._steps, np.nan)
            obs, rewards[k], terminated[k], truncated[k], infos[k] = worlds[k].finish_period(
                outcome
            )
            observations[k] = obs
        return observations, rewards, terminated, truncated, infos

    def _after_period(self, worlds: list[LfdEnv], tasks: list[ThrowingTask]) -> None:
        """:meth:`ThrowingTask.after_period` of every world, the rest test batched."""
        t = self._t
        watching: list[int] = []
        for k, (world, task) in enumerate(zip(worlds, tasks, strict=True)):
            throwing = cast("ThrowingPhysics", world.physics)
            time = float(world.data.time)
            if time >= t.MOVEMENT_DURATION - 1e-9 and np.isnan(task.position_at_T[0]):
                task.position_at_T = throwing.can_state_position()
            if not task.released:
                if time >= t.RELEASE_TIME - 1e-9:
                    throwing.set_grasp(False)
                    throwing.command_gripper(panda.FINGER_STROKE)
                    task.released = True
                    task.release_time = time
                continue
            if np.isnan(task.landing_time) and throwing.can_touches_floor():
                task.landing_time = time
                task.landing_position = throwing.can_state_position()
            watching.append(k)
        if not watching:
            return
        qpos, dof = self._can_qpos, self._can_dof
        times = np.array([worlds[k].data.time for k in watching])
        velocity = np.stack([worlds[k].data.qvel[dof : dof + 6] for k in watching])
        height = np.array([worlds[k].data.qpos[qpos + 2] for k in watching])
        since = np.array([tasks[k]._rest_since for k in watching])
        since = t.rest_since_after(since, times, velocity, height)
        for j, k in enumerate(watching):
            tasks[k]._rest_since = float(since[j])

    def _finish(
        self,
        worlds: list[LfdEnv],
        tasks: list[ThrowingTask],
        tracking: NDArray[np.float64],
        observations: NDArray[np.float32],
        rewards: NDArray[np.float64],
        terminated: NDArray[np.bool_],
        truncated: NDArray[np.bool_],
        infos: list[dict[str, Any]],
        rows: NDArray[np.intp],
    ) -> None:
        """Observation, reward, termination and info of the stable worlds (LfdEnv.finish_period)."""
        t = self._t
        n = len(worlds)
        arm_q, arm_v, body, dof = self._arm_q, self._arm_v, self._can_body, self._can_dof
        raw = np.empty((n, self._n_obs))
        xy = np.empty((n, 2))
        for k, (world, task) in enumerate(zip(worlds, tasks, strict=True)):
            data = world.data
            row = raw[k]
            row[0:7] = data.qpos[arm_q]
            row[7:14] = data.qvel[arm_v]
            row[14:17] = data.xpos[body]
            row[17:20] = data.qvel[dof : dof + 3]
            row[20:22] = task.goal
            row[22] = data.time / t.MOVEMENT_DURATION
            row[23] = float(task.released)
            xy[k] = data.xpos[body, :2]
        finite = np.all(np.isfinite(raw), axis=1)
        goals = raw[:, 20:22]
        distance = np.hypot(xy[:, 0] - goals[:, 0], xy[:, 1] - goals[:, 1])
        released = np.array([task.released for task in tasks])
        since = np.array([task._rest_since for task in tasks])
        now = np.array([world.data.time for world in worlds])
        rested = t.rested(released, since, now)
        for k, (world, task) in enumerate(zip(worlds, tasks, strict=True)):
            i = rows[k]
            if finite[k]:
                observation = np.clip(raw[k], self._obs_low, self._obs_high).astype(self._obs_dtype)
            else:
                last = world._last_obs
                observation = last if last is not None else np.zeros(self._n_obs, self._obs_dtype)
            world._last_obs = observation
            observations[i] = observation
            progress = task._previous_distance - float(distance[k])
            task._previous_distance = float(distance[k])
            rewards[i] = progress
            time = float(now[k])
            term = bool(time >= t.MOVEMENT_DURATION - 1e-9 and rested[k])
            trunc = time >= world.episode_duration - TIME_EPS
            terminated[i], truncated[i] = term, trunc
            info: dict[str, Any] = {
                "time": time,
                "sim_unstable": False,
                "reward_progress": float(progress),
                "tracking_error": float(tracking[k]),
            }
            if term or trunc:
                world._episode_over = True
                info["task_cost"] = float(task.task_cost(world.physics))
                info.update(task.outcome(world.physics))
            infos[i] = info
