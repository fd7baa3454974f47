"""The task interface: what a world asks of the robot, separate from how it is simulated.

A :class:`Task` (as in dm_control) adds its objects to the robot's scene, places
everything at the start of an episode from a *context*, defines observations,
actions, rewards and the task cost, and turns a learner's movement into a
controller reference. It never steps the physics: :class:`~lfd_envs.env.LfdEnv`
owns the loop.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from lfd_envs.physics import Physics
from lfd_envs.records import GRIPPER_COLUMN, JOINT_COLUMNS, TCP_POSITION_COLUMNS, Trajectory
from lfd_envs.reference import Reference, Setpoints, Space
from lfd_envs.robot.panda import PandaHandles
from lfd_envs.tracking import ControllerSettings


def validate_context(context: ArrayLike, space: spaces.Box, owner: str) -> NDArray[np.float64]:
    """Check a context against its space and return it as a float64 copy.

    Parameters
    ----------
    context : array-like
        The proposed context.
    space : gymnasium.spaces.Box
        The valid contexts.
    owner : str
        Name used in error messages (e.g. the env id).

    Raises
    ------
    ValueError
        Naming the expected shape and range when the context does not fit.
    """
    array = np.asarray(context, dtype=np.float64)
    if array.shape == () and space.shape == (1,):
        array = array.reshape(1)
    if array.shape != space.shape:
        raise ValueError(f"context has shape {array.shape}, expected {space.shape} for {owner}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"context must be finite, found {array} for {owner}")
    low, high = space.low.astype(np.float64), space.high.astype(np.float64)
    if np.any(array < low) or np.any(array > high):
        raise ValueError(
            f"context {array.tolist()} is outside the valid range "
            f"[{low.tolist()}, {high.tolist()}] for {owner}"
        )
    return array.copy()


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
        Camera rendered unless the env is given another.
    """

    name: str = "task"
    physics_dt: float = 0.002
    control_dt: float = 0.05
    episode_duration: float = 5.0
    controller: Space = "task"
    worst_cost: float = 1.0
    default_camera: str = "front"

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
    def movement_columns(self) -> tuple[str, ...]:
        """Columns of the movement a learner outputs for :func:`~lfd_envs.execute`."""
        return TCP_POSITION_COLUMNS if self.controller == "task" else JOINT_COLUMNS

    # ----------------------------------------------------------------- scene
    def build_scene(self, spec: mujoco.MjSpec, robot: PandaHandles) -> None:  # noqa: B027
        """Add the task's objects to the robot's spec (nothing by default)."""

    @abc.abstractmethod
    def initialize_episode(
        self,
        physics: Physics,
        context: NDArray[np.float64],
        rng: np.random.Generator,
        options: Mapping[str, Any],
    ) -> None:
        """Place robot and objects for ``context``; the state is then at rest at time 0.

        ``options`` are the ``reset`` options other than ``"context"``.
        """

    # ------------------------------------------------------------------ loop
    def controller_settings(self, physics: Physics) -> ControllerSettings:
        """Gains of the controllers tracking this task's references (defaults here)."""
        return ControllerSettings()

    @abc.abstractmethod
    def action_reference(
        self, physics: Physics, action: NDArray[np.float64], start: Setpoints, t0: float, t1: float
    ) -> Reference:
        """The reference for one env step from ``t0`` to ``t1``.

        ``start`` is the last set-point tracked (length 1), so that actions can be
        relative to it.
        """

    def movement_reference(self, physics: Physics, movement: Trajectory) -> Reference:
        """Turn a learner's movement (see :attr:`movement_columns`) into a controller reference.

        The default accepts controller-space trajectories directly.
        """
        missing = [c for c in self.movement_columns if c not in movement.columns]
        if missing:
            raise ValueError(
                f"the movement lacks columns {missing}; {self.name} expects {self.movement_columns}"
            )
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
        segment = Trajectory(np.array([t0, t1]), values, self.movement_columns)
        reference = self.movement_reference(physics, segment)
        return Reference(reference.trajectory, interpolation="linear")

    def after_substep(self, physics: Physics) -> None:  # noqa: B027
        """Update task state after every physics step (e.g. count particles); nothing by default."""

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

    def record(self, physics: Physics) -> dict[str, float]:
        """One row of the recorded trajectory: robot (and, in subclasses, object) state."""
        row = dict(zip(JOINT_COLUMNS, physics.arm_qpos().tolist(), strict=True))
        row.update(zip(TCP_POSITION_COLUMNS, physics.tcp_pos().tolist(), strict=True))
        row[GRIPPER_COLUMN] = physics.gripper_opening() / 2.0
        return row
