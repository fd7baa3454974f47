"""A minimal example task: bring the tool centre point to a target position.

It is not registered as an environment; it shows how a task is written and lets
the generic environment, execution and runner tests exercise the base machinery
before (and independently of) the real tasks.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from lfd_envs.control.reference import Reference, Setpoints
from lfd_envs.physics import Physics
from lfd_envs.records import TCP_POSITION_COLUMNS, TCP_QUAT_COLUMNS, Trajectory
from lfd_envs.robot import HOME_QPOS, JOINT_LIMITS, VELOCITY_LIMITS, straight_down_quat
from lfd_envs.task import Context, ResetOptions, Task, observation_box

TARGET_LOW = np.array([0.35, -0.25, 0.15])  # (m) world
TARGET_HIGH = np.array([0.65, 0.25, 0.55])  # (m) world
MAX_STEP = 0.05  # (m) largest tcp displacement per env step (1 m/s at 20 Hz)


class ReachTask(Task):
    """Move the tcp from the home pose to a target position, tool pointing down.

    ## Context
    The target tcp position (x, y, z) in metres, in the box
    [0.35, 0.65] x [-0.25, 0.25] x [0.15, 0.55].

    ## Action Space
    ``Box(-1, 1, (3,))``: the change of the tcp set-point during one step, in units of
    0.05 m, tracked by the Cartesian impedance controller.

    ## Observation Space
    ``Box((23,), float32)``: tcp position (3, m), tcp linear velocity (3, m/s),
    target (3, m), joint angles (7, rad), joint velocities (7, rad/s).

    ## Rewards
    ``distance``: minus the tcp-target distance (m) after the step.

    ## Starting State
    The home posture at rest; the context does not change it.

    ## Episode End
    Truncated after 3 s (60 steps at 20 Hz). Task cost: the final distance (m).
    """

    name = "PandaReach"
    physics_dt = 0.002
    control_dt = 0.05
    episode_duration = 3.0
    controller = "task"
    worst_cost = 1.0

    def __init__(self) -> None:
        self._target = (TARGET_LOW + TARGET_HIGH) / 2
        self._quat = straight_down_quat()

    @property
    def context_space(self) -> spaces.Box:  # noqa: D102
        return spaces.Box(TARGET_LOW, TARGET_HIGH, dtype=np.float64)

    @property
    def observation_space(self) -> spaces.Box:  # noqa: D102
        return observation_box(
            (-2.0, 2.0, 3),
            (-10.0, 10.0, 3),
            (TARGET_LOW, TARGET_HIGH),
            (JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1]),
            (-3 * VELOCITY_LIMITS, 3 * VELOCITY_LIMITS),
        )

    @property
    def action_space(self) -> spaces.Box:  # noqa: D102
        return spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)

    def initialize_episode(
        self, physics: Physics, context: Context, rng: np.random.Generator, options: ResetOptions
    ) -> None:
        """Put the arm at home, the gripper closed, and remember the target."""
        self._target = np.array(context, dtype=np.float64)
        physics.set_arm_qpos(HOME_QPOS)
        physics.set_gripper(0.0)
        physics.forward()

    def action_reference(
        self, physics: Physics, action: NDArray[np.float64], start: Setpoints, t0: float, t1: float
    ) -> Reference:
        """Move the set-point linearly by ``action * MAX_STEP`` during the step."""
        begin = start.position[0]
        end = np.clip(begin + MAX_STEP * action, TARGET_LOW - 0.1, TARGET_HIGH + 0.1)
        values = np.array([[*begin, *self._quat], [*end, *self._quat]])
        trajectory = Trajectory(np.array([t0, t1]), values, TCP_POSITION_COLUMNS + TCP_QUAT_COLUMNS)
        return Reference(trajectory, interpolation="linear")

    def movement_reference(self, physics: Physics, movement: Trajectory) -> Reference:
        """Track the movement's tcp positions with the tool pointing down."""
        super().movement_reference(physics, movement)  # validates the columns
        return Reference(movement.select(TCP_POSITION_COLUMNS), default_quat=self._quat)

    def get_observation(self, physics: Physics) -> NDArray[np.float64]:  # noqa: D102
        return np.concatenate(
            [
                physics.tcp_pos(),
                physics.tcp_velocity()[:3],
                self._target,
                physics.arm_qpos(),
                physics.arm_qvel(),
            ]
        )

    def get_reward(self, physics: Physics) -> dict[str, float]:  # noqa: D102
        return {"distance": -float(np.linalg.norm(physics.tcp_pos() - self._target))}

    def task_cost(self, physics: Physics) -> float:  # noqa: D102
        return float(np.linalg.norm(physics.tcp_pos() - self._target))

    def outcome(self, physics: Physics) -> dict[str, Any]:  # noqa: D102
        final = physics.tcp_pos()
        return {
            "final_tcp": final.tolist(),
            "is_success": bool(np.linalg.norm(final - self._target) < 0.01),
        }
