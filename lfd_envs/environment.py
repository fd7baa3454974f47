"""The Gymnasium environment that composes robot physics, a task and an oracle.

:class:`LfdEnv` owns the simulation loop. One env step lasts ``task.control_dt``
seconds, during which the torque controller (joint PD or Cartesian impedance, as
the task chooses) tracks a :class:`~lfd_envs.control.reference.Reference` at every physics
step. Step-based agents (RL) produce that reference one step at a time through
``task.action_reference``; whole movements go through :func:`lfd_envs.execute`,
which calls the same :meth:`LfdEnv.advance`, so both share one execution path.
"""

from __future__ import annotations

import copy
import functools
from collections.abc import Callable, Generator, Mapping
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.context_box import validate_context
from lfd_envs.control.impedance import release_impedance
from lfd_envs.control.joint import ServoSchedule, feedforward_of
from lfd_envs.control.reference import Reference, Setpoints, SetpointSchedule, hold
from lfd_envs.control.tracking import (
    TrackingOutcome,
    run_steps,
    track_servo_period,
    tracking_loop,
)
from lfd_envs.physics import Physics
from lfd_envs.records import Trajectory
from lfd_envs.rendering import RENDER_MODES, SceneRenderer, add_views, check_image_size
from lfd_envs.robot import make_panda_spec
from lfd_envs.task import Task
from lfd_envs.validation import as_float_array, check_positive

#: Slack (s) when comparing simulated time with the episode duration.
TIME_EPS = 1e-9


class LfdEnv(gym.Env[NDArray[Any], NDArray[Any]]):
    """A Panda task in MuJoCo.

    Parameters
    ----------
    task : Task
        What the robot has to do.
    oracle : callable, optional
        ``oracle(env) -> Oracle``; the teacher is then ``env.unwrapped.oracle``.
    render_mode : {"rgb_array", "depth_array", "human"}, optional
        See :mod:`lfd_envs.rendering`.
    width, height : int, default 480
        Size of rendered images (pixels): from 1 to the model's off-screen buffer (1280 x
        960 for the Panda scenes) in the off-screen modes, checked here (a ``ValueError``
        naming the valid range; a ``TypeError`` for bools and fractions).
    camera : str, optional
        Camera to render from; the task's ``default_camera`` by default.

    Attributes
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        The simulation.
    physics : Physics
        Named queries on ``model`` and ``data`` (of the task's ``physics_type``).
    context_space : gymnasium.spaces.Box
        The valid contexts.
    context : ndarray
        The context of the current episode.
    """

    metadata: dict[str, Any] = {"render_modes": list(RENDER_MODES), "render_fps": 20}

    def __init__(
        self,
        task: Task,
        *,
        oracle: Callable[[LfdEnv], Any] | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        camera: str | None = None,
    ) -> None:
        steps = task.control_dt / task.physics_dt
        if not task.control_dt > 0 or abs(steps - round(steps)) > 1e-6 or round(steps) < 1:
            raise ValueError(
                f"control_dt ({task.control_dt}) must be a positive multiple of "
                f"physics_dt ({task.physics_dt}) for {task.name}"
            )
        self.task = task
        settings = task.controller_settings()
        gains = (
            (settings.joint_stiffness, settings.joint_damping)
            if task.controller == "joint"
            else None
        )
        spec, handles = make_panda_spec(
            timestep=task.physics_dt, joint_gains=gains, impedance=task.controller == "task"
        )
        task.build_scene(spec, handles)
        add_views(spec, task.views)
        self.model: mujoco.MjModel = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.physics: Physics = task.physics_type(self.model, self.data)
        self.n_substeps = int(round(steps))
        self._settings = settings
        # Tasks that act at every physics step keep the per-step loop; others run a control
        # period's steps in one mj_step call.
        overrides = type(task).after_substep is not Task.after_substep
        self._on_substep = task.after_substep if overrides else None
        self.context_space: gym.spaces.Box = task.context_space
        self.observation_space: gym.spaces.Box = task.observation_space
        self.action_space: gym.spaces.Box = task.action_space
        self.metadata = {**type(self).metadata, "render_fps": int(round(1.0 / task.control_dt))}
        if render_mode is not None and render_mode not in RENDER_MODES:
            raise ValueError(
                f"render_mode must be one of {RENDER_MODES} or None, found {render_mode!r}"
            )
        # Checked in every mode: a bad size is refused here, not at the first render.
        check_image_size(
            self.model, width, height, offscreen=render_mode in ("rgb_array", "depth_array")
        )
        self.render_mode = render_mode
        self._renderer = (
            None
            if render_mode is None
            else SceneRenderer(
                self.model,
                render_mode,
                width=width,
                height=height,
                camera=task.default_camera if camera is None else camera,
            )
        )
        self.context: NDArray[np.float64] = np.asarray(
            self.context_space.sample(), dtype=np.float64
        )
        self._setpoint: Setpoints | None = None
        self._tracked: tuple[Reference | ServoSchedule | SetpointSchedule, float] | None = None
        self._rollout_data: list[mujoco.MjData] = []
        self._batch_worlds: list[LfdEnv] = []
        self._last_obs: NDArray[np.float64] | None = None
        self._episode_over = True
        #: The episode's initial ``qpos``, the base of the joint feed-forward (joint tasks).
        self._feedforward_base: NDArray[np.float64] | None = None
        self.episode_duration = float(task.episode_duration)
        self.oracle = None if oracle is None else oracle(self)

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore a copy (``copy.deepcopy``, ``pickle``) that continues the episode exactly.

        The joint feed-forward (:func:`~lfd_envs.control.joint.feedforward_of`) is kept
        per physics object, outside the env: the copy's new physics would get one based at
        the copy's state, not at the episode's start, and its torques would differ from the
        original's in the last bits. It is based at the episode's start again here, so that
        the copy's remaining episode equals the original's bit for bit.
        """
        self.__dict__.update(state)
        if self._feedforward_base is not None:
            feedforward_of(self.physics).set_base(self._feedforward_base)

    # ---------------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | None = None, options: Mapping[str, Any] | None = None
    ) -> tuple[NDArray[np.float64], dict[str, Any]]:
        """Start an episode.

        Parameters
        ----------
        seed : int, optional
            Seeds ``self.np_random`` (contexts and any randomisation of the task).
        options : mapping, optional
            ``{"context": c}`` sets the context (validated against
            :attr:`context_space`); without it a context is sampled from
            ``np_random``. ``{"episode_duration": s}`` changes this episode's time
            limit (s), e.g. for a teacher's long demonstration; the registered
            ``max_episode_steps`` of ``gym.make`` still applies to ``step``. Tasks
            read further options named in ``task.reset_options`` (wiping: ``"ink"``);
            any other key is a ``ValueError`` listing the valid ones.

        Returns
        -------
        observation, info
            ``info["context"]`` echoes the context.
        """
        super().reset(seed=seed)
        options = _checked_options(options, self.task, self.env_name)
        if options.get("context") is not None:
            context = validate_context(options["context"], self.context_space, self.env_name)
        else:
            space = self.context_space
            context = self.np_random.uniform(space.low, space.high).astype(np.float64)
        self.context = context
        duration = options.get("episode_duration", self.task.episode_duration)
        self.episode_duration = check_positive(
            duration, name="episode_duration (s)", owner=self.env_name
        )
        mujoco.mj_resetData(self.model, self.data)
        release_impedance(self.model)
        self.task.initialize_episode(self.physics, context, self.np_random, _task_options(options))
        self.data.time = 0.0
        mujoco.mj_forward(self.model, self.data)
        self.physics.reset_warnings()
        if self.task.controller == "joint":
            self._feedforward_base = self.data.qpos.copy()
            feedforward_of(self.physics).set_base(self._feedforward_base)
        self._setpoint, self._tracked = self._current_setpoint(), None
        self._episode_over = False
        observation = self._observation()
        if self.render_mode == "human":
            self.render()
        return observation, {"context": context.copy()}

    def step(
        self, action: ArrayLike
    ) -> tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]:
        """Advance by one control period with a step-based action (see the task's docs)."""
        if self._episode_over:
            raise RuntimeError("the episode is over (or was never started): call reset() first")
        return self.advance(self.action_reference(action))

    def action_reference(self, action: ArrayLike) -> Reference | ServoSchedule:
        """The reference of the next control period for a step-based ``action``.

        Validated (shape, finite) and clipped to the action space; :meth:`step` is
        ``advance(action_reference(action))``, and closed-loop policies given to
        :func:`~lfd_envs.execute` can return it, so that a step-based policy (e.g. an
        RL agent) runs through the same execution and evaluation path as movements.
        """
        action_array = as_float_array(action, name="action", owner=self.env_name)
        if action_array.shape != self.action_space.shape:
            raise ValueError(
                f"Action dimension mismatch. Expected {self.action_space.shape}, "
                f"found {action_array.shape}"
            )
        if not np.isfinite(action_array).all():
            raise ValueError(f"action must be finite, found {action_array}")
        space = self.action_space
        action_array = np.minimum(np.maximum(action_array, space.low), space.high)
        if self._setpoint is None and self._tracked is None:
            raise RuntimeError("call reset() first")
        t0 = self.physics.time
        start = self.last_setpoint if self.task.action_uses_start else None
        return self.task.action_reference(
            self.physics, action_array, start, t0, t0 + self.task.control_dt
        )

    @property
    def last_observation(self) -> NDArray[np.float64]:
        """The observation returned by the last ``reset`` or ``step`` (a copy)."""
        if self._last_obs is None:
            raise RuntimeError("call reset() first")
        return self._last_obs.copy()

    def render(self) -> NDArray[Any] | None:
        """Render the current state as ``render_mode`` says (None without a render mode)."""
        if self._renderer is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode to gym.make")
            return None
        self.task.before_render(self.physics)
        return self._renderer.render(self.data)

    def close(self) -> None:
        """Release rendering resources."""
        if self._renderer is not None:
            self._renderer.close()

    # ------------------------------------------------------- shared execution
    def advance(
        self, reference: Reference | ServoSchedule | SetpointSchedule, *, observe: bool = True
    ) -> tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]:
        """Track ``reference`` for one control period; the step of both interfaces.

        ``reference`` is a :class:`Reference` or, for a whole movement, the plan of
        :meth:`movement_plan`. ``observe=False`` skips the observation (the previous one
        is returned and :attr:`last_observation` is not updated): :func:`lfd_envs.execute`
        of an open-loop movement reads none.

        Returns
        -------
        observation, reward, terminated, truncated, info
            As :meth:`step`. ``info`` holds ``reward_<term>`` for every reward term,
            ``tracking_error`` (RMS over the period of the tracked position error, m
            or rad), ``sim_unstable`` and, at the episode end, ``task_cost`` and the
            task's outcome terms.
        """
        if self._episode_over:
            raise RuntimeError("the episode is over (or was never started): call reset() first")
        if (
            isinstance(reference, ServoSchedule)
            and reference.steps == self.n_substeps
            and self._on_substep is None
        ):
            # One servo set-point for the whole period: track()'s result without its
            # generators (a step-based action of a joint-controlled task).
            outcome = track_servo_period(self.physics, reference, self.n_substeps)
            return self.finish_period(self._end_period(reference, outcome), observe)
        return self.finish_period(run_steps(self.physics, self.period_loop(reference)), observe)

    def period_loop(
        self, reference: Reference | ServoSchedule | SetpointSchedule
    ) -> Generator[int, None, TrackingOutcome]:
        """The control period of :meth:`advance` up to its physics, as a tracking loop.

        A generator of :func:`~lfd_envs.control.tracking.tracking_loop`'s protocol: it
        yields the number of physics steps it needs run on :attr:`data` and returns the
        period's :class:`~lfd_envs.control.tracking.TrackingOutcome` after the task's
        :meth:`~lfd_envs.task.Task.after_period`. :meth:`advance` is
        ``finish_period(run_steps(physics, period_loop(reference)))``; a vector env runs
        the loops of many worlds together.
        """
        if isinstance(reference, Reference) and self.task.controller == "joint":
            # One period's servo set-point: also the start of the next step-based action.
            reference = ServoSchedule.build(
                self.physics, reference, self.physics.time, 1, self.n_substeps
            )
        outcome = yield from tracking_loop(
            self.physics,
            reference,
            self.n_substeps,
            settings=self._settings,
            on_substep=self._on_substep,
            substep_stride=self.task.substep_stride,
        )
        return self._end_period(reference, outcome)

    def _end_period(
        self, reference: Reference | ServoSchedule | SetpointSchedule, outcome: TrackingOutcome
    ) -> TrackingOutcome:
        """The task's :meth:`~lfd_envs.task.Task.after_period` of a stable period."""
        if outcome.unstable_reason is None:
            self.task.after_period(self.physics)
            # The set-point is computed only if a step-based action asks for it.
            self._tracked, self._setpoint = (reference, self.physics.time), None
        return outcome

    def finish_period(
        self, outcome: TrackingOutcome, observe: bool = True
    ) -> tuple[NDArray[np.float64], float, bool, bool, dict[str, Any]]:
        """What :meth:`advance` returns after the period's physics (see :meth:`period_loop`)."""
        unstable, tracking = outcome.unstable_reason, outcome.rms_error
        info: dict[str, Any] = {"time": self.physics.time, "sim_unstable": unstable is not None}
        if unstable is not None:
            observation = self._last_obs if self._last_obs is not None else self._observation()
            reward = 0.0
            terminated, truncated = False, True
            info["unstable_reason"] = unstable
            info["tracking_error"] = float("nan")
        else:
            observation = (
                self._observation() if observe or self._last_obs is None else self._last_obs
            )
            terms = self.task.get_reward(self.physics)
            reward = 0.0
            for name, value in terms.items():
                reward += value
                info[_reward_key(name)] = float(value)
            reward = float(reward)
            info["tracking_error"] = tracking
            terminated = bool(self.task.should_terminate(self.physics))
            truncated = self.physics.time >= self.episode_duration - TIME_EPS
        if terminated or truncated:
            self._episode_over = True
            if unstable is not None:
                info["task_cost"] = float(self.task.worst_cost)
            else:
                info["task_cost"] = float(self.task.task_cost(self.physics))
                info.update(self.task.outcome(self.physics))
        if self.render_mode == "human":
            self.render()
        return observation, reward, terminated, truncated, info

    @property
    def env_name(self) -> str:
        """The registered id if made by ``gym.make``, else the task's name (for messages)."""
        return self.spec.id if self.spec is not None else self.task.name

    @property
    def last_setpoint(self) -> Setpoints:
        """The set-point tracked at the end of the last control period (length 1)."""
        if self._setpoint is None:
            if self._tracked is None:
                raise RuntimeError("call reset() first")
            reference, time = self._tracked
            self._setpoint = (
                reference.setpoint(time)
                if isinstance(reference, (ServoSchedule, SetpointSchedule))
                else reference(np.array([time]))
            )
        return self._setpoint

    # ---------------------------------------------------------------- helpers
    def _current_setpoint(self) -> Setpoints:
        physics = self.physics
        gripper = float(self.data.ctrl[physics.robot.gripper_actuator])
        if self.task.controller == "joint":
            reference = hold("joint", physics.arm_qpos(), gripper=gripper)
        else:
            reference = hold("task", physics.tcp_pos(), quat=physics.tcp_quat(), gripper=gripper)
        return reference(np.array([physics.time]))

    def batch_worlds(self, n: int) -> list[LfdEnv]:
        """``n`` copies of this env (``copy.deepcopy``, made once and kept) for batched runs.

        :func:`~lfd_envs.execution.evaluate_movements` resets and steps them; they are
        independent of this env's episode.
        """
        while len(self._batch_worlds) < n:
            # Not copied: the other worlds, the scratch data and the renderer.
            memo: dict[int, Any] = {id(self._batch_worlds): [], id(self._rollout_data): []}
            memo[id(self._renderer)] = None
            self._batch_worlds.append(copy.deepcopy(self, memo))
        return self._batch_worlds[:n]

    def rollout_data(self, n_threads: int) -> list[mujoco.MjData]:
        """``n_threads`` scratch ``MjData`` of this env's model for ``mujoco.rollout`` (kept)."""
        while len(self._rollout_data) < n_threads:
            self._rollout_data.append(mujoco.MjData(self.model))
        return self._rollout_data[:n_threads]

    def movement_plan(self, movement: Trajectory) -> ServoSchedule | SetpointSchedule:
        """What :meth:`advance` tracks for a whole movement, prepared once per episode.

        The task's reference (:meth:`Task.movement_reference`) evaluated ahead for the rest
        of the episode: the servo set-points of every control period for a joint-controlled
        task (:class:`~lfd_envs.control.joint.ServoSchedule`), the set-points of every
        physics step otherwise (:class:`~lfd_envs.control.reference.SetpointSchedule`), so
        that a period evaluates no spline.
        """
        reference = self.task.movement_reference(self.physics, movement)
        remaining = self.episode_duration - self.physics.time
        periods = int(np.ceil(remaining / self.task.control_dt - TIME_EPS)) + 1
        if self.task.controller == "joint":
            return ServoSchedule.build(
                self.physics, reference, self.physics.time, periods, self.n_substeps
            )
        steps = periods * self.n_substeps
        return SetpointSchedule.build(reference, self.physics.time, steps, self.physics.timestep)

    def _observation(self) -> NDArray[np.float64]:
        observation = self.task.get_observation(self.physics)
        if type(observation) is not np.ndarray or observation.dtype != np.float64:
            observation = np.asarray(observation, dtype=np.float64)
        space = self.observation_space
        if observation.shape != space.shape:
            raise RuntimeError(
                f"{self.task.name}.get_observation returned shape {observation.shape}, "
                f"expected {space.shape}"
            )
        if not np.isfinite(observation).all():
            observation = (
                self._last_obs if self._last_obs is not None else np.zeros_like(observation)
            )
        # np.clip's values, without its wrapper's cost (the bounds are finite, low <= high).
        clipped = np.minimum(np.maximum(observation, space.low), space.high)
        observation = clipped.astype(space.dtype)
        self._last_obs = observation
        return observation.copy()


def unwrap(env: gym.Env[Any, Any]) -> LfdEnv:
    """The :class:`LfdEnv` inside ``env`` (wrappers are looked through).

    Raises
    ------
    TypeError
        If ``env`` is not an lfd_envs environment.
    """
    base = env.unwrapped
    if not isinstance(base, LfdEnv):
        raise TypeError(f"expected an lfd_envs environment, found {type(base).__name__}")
    return base


@functools.cache
def _reward_key(term: str) -> str:
    """``info``'s key of a reward term (made once per name: every step writes them)."""
    return f"reward_{term}"


def _checked_options(options: Any, task: Task, owner: str) -> dict[str, Any]:
    """``options`` as a dict whose keys are ``context``, ``episode_duration`` or the task's."""
    if options is None:
        return {}
    if not isinstance(options, Mapping):
        raise TypeError(f"{owner}: reset options must be a mapping, found {options!r:.60}")
    valid = ("context", "episode_duration", *task.reset_options)
    unknown = sorted(str(key) for key in options if key not in valid)
    if unknown:
        raise ValueError(
            f"{owner}: unknown reset options {unknown}; the valid options are {list(valid)}"
        )
    return dict(options)


def _task_options(options: Mapping[str, Any]) -> dict[str, Any]:
    """Options other than the context, forwarded to ``task.initialize_episode``."""
    return {
        key: value for key, value in options.items() if key not in ("context", "episode_duration")
    }
