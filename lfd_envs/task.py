"""The task interface: what a world asks of the robot, separate from how it is simulated.

A :class:`Task` (as in dm_control) adds its objects to the robot's scene, places
everything at the start of an episode from a *context*, defines observations,
actions, rewards and the task cost, and turns a learner's movement into a
controller reference. It never steps the physics: :class:`~lfd_envs.environment.LfdEnv`
owns the loop.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType
from typing import Any, NamedTuple, Protocol

import mujoco
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from lfd_envs.context_box import ContextBox
from lfd_envs.control.joint import ServoSchedule
from lfd_envs.control.reference import Reference, Setpoints, SetpointSchedule, Space
from lfd_envs.control.tracking import ControllerSettings
from lfd_envs.physics import Physics
from lfd_envs.records import GRIPPER_COLUMN, JOINT_COLUMNS, TCP_POSITION_COLUMNS, Trajectory
from lfd_envs.rendering import View
from lfd_envs.robot.panda import JOINT_LIMITS, TCP_WORKSPACE, PandaHandles

#: A context of a task: a point of its context space, shape (n_context,).
Context = NDArray[np.float64]
#: The ``reset`` options a task reads (keys of :attr:`Task.reset_options`).
ResetOptions = Mapping[str, Any]


@dataclass(frozen=True, eq=False)
class MovementSpec:
    """What a task's movement (the input of ``execute``) is made of.

    Attributes
    ----------
    columns : tuple of str
        The movement's columns, in order.
    low, high : ndarray of shape (len(columns),) or None
        The declared range of each column (None: unbounded); learners may clip their
        movements to it.
    time : ndarray of shape (T,) or None
        Sample times (s) of a demonstration's movement in the thesis's representation
        (e.g. 100 samples over the 6-s pour), None where the task has none.
    tolerance : float
        How far beyond ``[low, high]`` a movement is still accepted (a spline's overshoot).
    """

    columns: tuple[str, ...]
    low: NDArray[np.float64] | None = None
    high: NDArray[np.float64] | None = None
    time: NDArray[np.float64] | None = None
    tolerance: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "columns", tuple(self.columns))
        for name in ("low", "high", "time"):
            value = getattr(self, name)
            if value is not None:
                array = np.array(value, dtype=np.float64)
                array.setflags(write=False)
                object.__setattr__(self, name, array)
        n = len(self.columns)
        for name in ("low", "high"):
            value = getattr(self, name)
            if value is not None and value.shape != (n,):
                raise ValueError(f"{name} has shape {value.shape}, expected ({n},)")

    def check(self, movement: Trajectory, owner: str) -> NDArray[np.float64]:
        """The movement's values (T, len(columns)), after checking columns and range.

        Raises
        ------
        ValueError
            If a column is missing, or a value leaves ``[low - tolerance, high +
            tolerance]`` (naming the column and its range).
        """
        missing = [c for c in self.columns if c not in movement.columns]
        if missing:
            raise ValueError(
                f"the movement lacks columns {missing}; {owner} expects {self.columns}"
            )
        values = movement[list(self.columns)]
        if self.low is not None or self.high is not None:
            low = -np.inf if self.low is None else self.low - self.tolerance
            high = np.inf if self.high is None else self.high + self.tolerance
            outside = (values.min(axis=0) < low) | (values.max(axis=0) > high)
            bad = np.flatnonzero(outside)
            if bad.size:
                k = int(bad[0])
                lo = -np.inf if self.low is None else self.low[k]
                hi = np.inf if self.high is None else self.high[k]
                raise ValueError(
                    f"{self.columns[k]} of the movement leaves its range [{lo:.4f}, {hi:.4f}]"
                    + (f" (+-{self.tolerance:g} accepted)" if self.tolerance else "")
                    + f" for {owner}: found values in [{values[:, k].min():.4g}, "
                    f"{values[:, k].max():.4g}]"
                )
        return np.asarray(values)


#: One block of an observation: its bounds ``(low, high)`` (arrays of one length), or
#: ``(low, high, n)`` for ``n`` entries with the same scalar bounds.
ObservationBlock = tuple[ArrayLike, ArrayLike] | tuple[float, float, int]


def observation_box(*blocks: ObservationBlock) -> spaces.Box:
    """A float32 observation space declared block by block, in the observation's order.

    ``observation_box((joint_low, joint_high), (-5.0, 5.0, 3))`` is the joint angles
    followed by three values in [-5, 5].
    """
    lows: list[NDArray[np.float64]] = []
    highs: list[NDArray[np.float64]] = []
    for block in blocks:
        if len(block) == 3:
            n = int(block[2])
            lows.append(np.full(n, float(block[0])))
            highs.append(np.full(n, float(block[1])))
        else:
            lows.append(np.atleast_1d(np.asarray(block[0], dtype=np.float64)))
            highs.append(np.atleast_1d(np.asarray(block[1], dtype=np.float64)))
    low_array, high_array = np.concatenate(lows), np.concatenate(highs)
    return spaces.Box(low_array.astype(np.float32), high_array.astype(np.float32), dtype=np.float32)


class OpenLoopEpisode(NamedTuple):
    """An episode's controls ahead of time, for MuJoCo's threaded rollouts.

    ``controls`` (n_periods, n_control): one row per control period, in the layout of
    ``control_spec`` (an ``mjtState`` bit set such as ``CTRL | EQ_ACTIVE``), held for the
    period's physics steps.
    """

    controls: NDArray[np.float64]
    control_spec: int


class PeriodBatch(Protocol):
    """Step-based control periods of many worlds of one task at once (:meth:`Task.period_batch`)."""

    def step(
        self, rows: NDArray[np.intp], actions: NDArray[np.float64], stepper: Any
    ) -> tuple[NDArray[Any], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], list[dict]]:
        """One period of worlds ``rows`` with ``actions`` (len(rows), ...), physics by ``stepper``.

        Returns what ``step`` returns, one row (one info dict) per world of ``rows``.
        """
        ...


class RolloutMonitor(Protocol):
    """Watches a batch of rolled-out episodes for their end and scores them (see Task)."""

    def update(self, rows: NDArray[np.intp], states: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Episodes ``rows`` after one more control period; returns which ended there.

        ``states`` (len(rows), nstate) are their ``mjSTATE_FULLPHYSICS`` states.
        """
        ...

    def costs(self) -> NDArray[np.float64]:
        """The task cost of every episode (each at its end)."""
        ...


class Task(abc.ABC):
    """Base class of every task.

    Class attributes set the timing (subclasses override them):

    Attributes
    ----------
    name : str
        Used in error messages.
    physics_dt : float
        Physics time step (s); the torque controllers run at this rate.
    control_dt : float
        Duration of one env step (s); the rate at which movements are recorded.
    episode_duration : float
        Time limit of an episode (s); the episode is truncated there.
    controller : {"task", "joint"}
        Which controller tracks the task's movements.
    worst_cost : float
        Task cost reported when the simulation went unstable.
    default_camera : str
        Camera rendered unless the env is given another (``"task"`` where the task
        declares its views, else the robot's ``"front"``).
    views : mapping of str to View
        The task's named cameras (:class:`~lfd_envs.rendering.View`), added to the scene
        after :meth:`build_scene`: ``"task"`` framed on the task's objects and the arm,
        ``"side"`` and ``"top"``.
    scene_objects : mapping of str to tuple of str
        The task's objects a picture must show, each by the name prefixes of its geoms
        (e.g. ``{"mug": ("mug_",)}``): what the cameras are framed on, and what the render
        test checks each camera shows.
    physics_type : type of Physics
        The named queries the env builds on its model (a domain's :class:`Physics`
        subclass, e.g. with the positions of the task's objects).
    reset_options : tuple of str
        The ``reset`` options the task reads besides ``"context"`` and
        ``"episode_duration"`` (e.g. wiping's ``"ink"``); the env rejects any other.
    """

    name: str = "task"
    physics_dt: float = 0.002
    control_dt: float = 0.05
    episode_duration: float = 5.0
    controller: Space = "task"
    worst_cost: float = 1.0
    default_camera: str = "front"
    views: Mapping[str, View] = MappingProxyType({})
    scene_objects: Mapping[str, tuple[str, ...]] = MappingProxyType({})
    physics_type: type[Physics] = Physics
    reset_options: tuple[str, ...] = ()

    # ---------------------------------------------------------------- spaces
    @property
    @abc.abstractmethod
    def context_space(self) -> spaces.Box:
        """The valid contexts."""

    @property
    @abc.abstractmethod
    def observation_space(self) -> spaces.Box:
        """The observation space of the step-based interface."""

    @property
    @abc.abstractmethod
    def action_space(self) -> spaces.Box:
        """The action space of the step-based interface."""

    @property
    def context_box(self) -> ContextBox:
        """:attr:`context_space` as a :class:`~lfd_envs.context_box.ContextBox`."""
        return ContextBox.from_space(self.context_space, self.name)

    @cached_property
    def movement_spec(self) -> MovementSpec:
        """What the movement of :func:`~lfd_envs.execute` is made of (columns, range, time).

        The default: the controller's space, bounded by what the arm can reach: tcp
        positions inside :data:`~lfd_envs.robot.panda.TCP_WORKSPACE` (base at the origin),
        or joint angles inside the joint limits (1 mrad of spline overshoot accepted).
        """
        if self.controller == "task":
            return MovementSpec(TCP_POSITION_COLUMNS, TCP_WORKSPACE[:, 0], TCP_WORKSPACE[:, 1])
        return MovementSpec(JOINT_COLUMNS, JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1], tolerance=1e-3)

    @property
    def movement_columns(self) -> tuple[str, ...]:
        """Columns of the movement a learner outputs for :func:`~lfd_envs.execute`."""
        return self.movement_spec.columns

    def movement_values(self, movement: Trajectory) -> NDArray[np.float64]:
        """The values of ``movement``'s columns, checked by :attr:`movement_spec`."""
        return self.movement_spec.check(movement, self.name)

    # ----------------------------------------------------------------- scene
    def build_scene(self, spec: mujoco.MjSpec, robot: PandaHandles) -> None:  # noqa: B027
        """Add the task's objects to the robot's spec (nothing by default)."""

    @abc.abstractmethod
    def initialize_episode(
        self, physics: Physics, context: Context, rng: np.random.Generator, options: ResetOptions
    ) -> None:
        """Place robot and objects for ``context``; the state is then at rest at time 0.

        ``options`` are the ``reset`` options other than ``"context"`` and
        ``"episode_duration"``: only keys of :attr:`reset_options` (the env checks them).
        """

    # ------------------------------------------------------------------ loop
    def controller_settings(self) -> ControllerSettings:
        """Gains of the controllers tracking this task's references (defaults here).

        A joint-controlled task's gains become the servos of its model, built once.
        """
        return ControllerSettings()

    #: Whether :meth:`action_reference` reads its ``start`` (the last set-point tracked).
    #: The env evaluates that set-point (a spline and a slerp for a task-space reference)
    #: only for a task that does; a task whose actions move a command of its own sets it
    #: False and receives None.
    action_uses_start: bool = True

    @abc.abstractmethod
    def action_reference(
        self,
        physics: Physics,
        action: NDArray[np.float64],
        start: Setpoints | None,
        t0: float,
        t1: float,
    ) -> Reference | ServoSchedule:
        """The reference for one env step from ``t0`` to ``t1``.

        ``start`` is the last set-point tracked (length 1), so that actions can be
        relative to it (None where :attr:`action_uses_start` is False). A
        joint-controlled task may return the period's servo schedule itself
        (:meth:`~lfd_envs.control.joint.ServoSchedule.segment`).
        """

    def movement_action(self, physics: Physics, value: NDArray[np.float64]) -> NDArray[np.float64]:
        """The step-based action that commands the movement variables to ``value`` next.

        The inverse of :meth:`action_reference` for one control period: ``value`` holds
        the movement's columns (:attr:`movement_columns`) at the end of the next period,
        and the action, inside :attr:`action_space`, moves the task's command toward it
        (as far as the action's range and the rate limits allow). It lets a movement,
        e.g. an oracle's demonstration, be replayed through ``step`` (Minari export).
        """
        raise NotImplementedError(f"{self.name} has no step-based replay of movements")

    def movement_reference(self, physics: Physics, movement: Trajectory) -> Reference:
        """Turn a learner's movement (see :attr:`movement_columns`) into a controller reference.

        The default accepts controller-space trajectories directly.
        """
        self.movement_values(movement)
        return Reference(movement, default_quat=physics.tcp_quat())

    def segment_reference(
        self,
        physics: Physics,
        begin: ArrayLike,
        end: ArrayLike,
        t0: float,
        t1: float,
    ) -> Reference:
        """A linear move of the movement variables from ``begin`` to ``end`` over ``[t0, t1]``.

        The shared building block of step-based actions and closed-loop teachers: it
        goes through :meth:`movement_reference`, so the task's conversion to the
        controller applies.
        """
        values = np.vstack([np.atleast_1d(begin), np.atleast_1d(end)]).astype(np.float64)
        segment = Trajectory.trusted(
            np.array([t0, t1], dtype=np.float64), values, self.movement_columns
        )
        return self.movement_reference(physics, segment).linear()

    #: Whether the task's hooks read what a physics step leaves in ``data`` besides the
    #: state (``mjSTATE_FULLPHYSICS``): contacts, constraint forces, or positions and
    #: sensor values of the step's start. A vector env (:mod:`lfd_envs.vector`) then runs
    #: the last physics step of each run on the world's own data; a task whose hooks read
    #: the state alone (and what :func:`~lfd_envs.control.tracking.track` computes from it:
    #: the kinematics of the final state) sets it False, and the whole run goes to the
    #: rollout threads.
    reads_step_data: bool = True

    #: Physics steps between two calls of :meth:`after_substep` (1: every step); the
    #: steps in between run in one ``mj_step(nstep)`` call.
    substep_stride: int = 1

    def after_substep(self, physics: Physics) -> None:  # noqa: B027
        """Update task state after every :attr:`substep_stride` physics steps; nothing by default.

        Override it only where the task must act faster than the control period (e.g. erase
        ink under a pressed eraser), with the largest stride its fidelity allows: the steps
        between two calls run in C, the call itself in Python. Prefer :meth:`after_period`.
        """

    def after_period(self, physics: Physics) -> None:  # noqa: B027
        """Update task state after every control period (e.g. release, watch for rest)."""

    def before_render(self, physics: Physics) -> None:  # noqa: B027
        """Bring the scene's visuals up to date with the task's state; nothing by default.

        :meth:`LfdEnv.render <lfd_envs.environment.LfdEnv.render>` calls it before every
        frame, so that visuals of task state the physics does not hold (e.g. a modelled
        liquid's levels and stream, drawn by geoms that collide with nothing) cost nothing
        in an episode that is not rendered.
        """

    def period_batch(self, worlds: Sequence[Any]) -> PeriodBatch | None:
        """The step-based periods of many worlds of this task in numpy over the batch, or None.

        A vector env (:class:`~lfd_envs.vector.LfdVectorEnv`) asks the first world's task
        once; with None (the default) every world steps through its own
        :meth:`LfdEnv.period_loop <lfd_envs.environment.LfdEnv.period_loop>`. A task that
        gives a batch must give, for every world, the single env's step bit for bit (the
        vector env's tests check every id).
        """
        return None

    # -------------------------------------------------------------- rollouts
    def open_loop_episode(
        self, physics: Physics, plan: ServoSchedule | SetpointSchedule, n_periods: int
    ) -> OpenLoopEpisode | None:
        """The controls of an episode that tracks ``plan`` open loop, or None.

        A task whose control runs in MuJoCo's C (joint servos) and whose events during an
        episode are known ahead (e.g. a release at a fixed time) returns them, so that
        :func:`~lfd_envs.execution.evaluate_movements` can run many movements in C threads;
        the rollouts must reproduce :func:`~lfd_envs.execute` (a test checks each task).
        The default, None, keeps the sequential path. Called right after ``reset``.
        """
        return None

    def rollout_monitor(
        self, model: mujoco.MjModel, contexts: NDArray[np.float64]
    ) -> RolloutMonitor:
        """The watcher of a batch of open-loop rollouts at ``contexts`` (tasks that roll out)."""
        raise NotImplementedError(f"{self.name} does not evaluate by rollouts")

    @abc.abstractmethod
    def get_observation(self, physics: Physics) -> NDArray[np.float64]:
        """The observation (inside :attr:`observation_space`)."""

    @abc.abstractmethod
    def get_reward(self, physics: Physics) -> Mapping[str, float]:
        """Reward terms of the last env step; the reward is their sum."""

    @abc.abstractmethod
    def task_cost(self, physics: Physics) -> float:
        """Cost of the current outcome (lower is better), reported at the episode end."""

    def outcome(self, physics: Physics) -> dict[str, Any]:
        """Extra outcome terms reported in ``info`` at the episode end."""
        return {}

    def should_terminate(self, physics: Physics) -> bool:
        """Whether the episode is over before its time limit."""
        return False

    #: Columns of :meth:`record`: the robot's; subclasses append their objects'.
    record_columns: tuple[str, ...] = (*JOINT_COLUMNS, *TCP_POSITION_COLUMNS, GRIPPER_COLUMN)

    def record(self, physics: Physics) -> NDArray[np.float64]:
        """One row of the recorded trajectory, in the order of :attr:`record_columns`.

        The robot's joint angles, tcp position and gripper opening per finger; subclasses
        extend the row with :meth:`robot_record` and their objects' state.
        """
        return self.robot_record(physics)

    @staticmethod
    def robot_record(physics: Physics, extra: int = 0) -> NDArray[np.float64]:
        """The robot's part of a row (the first 11 values), with ``extra`` slots after it."""
        row = np.empty(11 + extra)
        row[:7] = physics.data.qpos[physics.arm_q]
        row[7:10] = physics.data.site_xpos[physics.robot.tcp_site]
        row[10] = physics.gripper_opening() / 2.0
        return row
