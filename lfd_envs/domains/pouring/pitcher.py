"""What the pouring worlds share (thesis Section 4.6.1): a held pitcher poured into a mug.

:class:`PitcherTask` is the common base of the granular world
(:class:`~lfd_envs.domains.pouring.task.GranularPouringTask`, ``-v0``: the
thesis's balls) and the liquid world
(:class:`~lfd_envs.domains.pouring.liquid_task.LiquidPouringTask`, ``-v1``). It holds the
contexts and the spaces, the movement (a tilt, or a 6-D pitcher pose) and its conversion
into a tcp reference, the start pose, the step-based actions, and the observation, reward,
task cost and record built from the amounts (in the mug, left, spilled) a world provides.
The world is read through :class:`~lfd_envs.domains.pouring.physics.PouringPhysics`.
"""

from __future__ import annotations

import abc
import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from types import MappingProxyType
from typing import ClassVar, cast

import mujoco
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from lfd_envs.control.ik import solve_ik
from lfd_envs.control.impedance import ImpedanceGains
from lfd_envs.control.reference import Reference, Setpoints
from lfd_envs.control.tracking import ControllerSettings
from lfd_envs.domains.pouring.physics import PouringPhysics
from lfd_envs.domains.pouring.scene import (
    DEFAULT_GRASP,
    MAX_BALLS,
    MAX_TILT,
    MAX_TILT_RATE,
    MOVEMENT_DURATION,
    MUG_FULL,
    PITCHER_IN_HAND,
    PITCHER_UPRIGHT,
    PIVOT_IN_PITCHER,
    PIVOT_START,
    POSE_COLUMNS,
    SETTLE_DURATION,
    START_OFFSET_3D,
    TILT_COLUMN,
    hand_from_pitcher,
    measured_tilt,
    pitcher_in_hand,
    tilt_pose,
)
from lfd_envs.physics import Physics
from lfd_envs.records import TCP_POSITION_COLUMNS, TCP_QUAT_COLUMNS, Trajectory
from lfd_envs.rendering import View
from lfd_envs.robot import JOINT_LIMITS, panda
from lfd_envs.rotations import (
    continuous_quats,
    mat_to_quat,
    matrix_to_euler,
    nearest_euler,
)
from lfd_envs.task import Context, MovementSpec, ResetOptions, Task, observation_box

#: ``|cos(pitch)|`` below which the recorded roll / yaw split follows the previous row's
#: (:meth:`PitcherTask.recorded_euler`): within 0.57 degrees of gimbal lock, where a sample
#: swung roll and yaw by 0.32 rad in opposite directions (measured on a 1.9-rad 3D pour).
EULER_LOCK_ZONE = 0.01
#: Samples of a demonstration's movement after resampling (thesis: "aligned using linear
#: interpolation"); the ProMPs of chapter 4 use this length.
DEMONSTRATION_SAMPLES = 100
#: Tolerance (rad) on the tilt range: a spline through the samples may overshoot a little.
TILT_TOLERANCE = 0.2
#: Farthest the pitcher's pouring edge gets from the tcp (m): the pitcher's diagonal
#: plus the grasp offset, rounded up.
POSE_REACH = 0.3
#: The hand's orientation while the pitcher stands upright, ``U P^T`` (w, x, y, z).
_HAND_UPRIGHT = mat_to_quat(PITCHER_UPRIGHT @ PITCHER_IN_HAND.T)


@functools.lru_cache(maxsize=256)
def _hand_offset(grasp: float) -> NDArray[np.float64]:
    """The tcp from the pouring edge (m) with the pitcher upright, for a grasp height.

    Cached per grasp (read-only): every control period of a step-based pour reads it.
    """
    hand = PITCHER_UPRIGHT @ PITCHER_IN_HAND.T
    pivot_in_hand = pitcher_in_hand(grasp) + PITCHER_IN_HAND @ PIVOT_IN_PITCHER
    offset = hand @ (np.array([0.0, 0.0, panda.TCP_OFFSET]) - pivot_in_hand)
    offset.setflags(write=False)
    return offset


#: IK seed near the pouring start pose (found by a random-restart search).
_POUR_POSTURE = np.array([0.8, 0.47, -0.44, -1.95, -1.15, 1.44, 0.01])


@dataclass(frozen=True)
class PouringConfig:
    """What distinguishes the pouring environments: the context dimensions and the world.

    Raises
    ------
    ValueError
        If ``context_dims`` is not 1, 2 or 3.
    """

    context_dims: int  # 1: pitcher fill; 2: + desired mug fill; 3: + grasp height
    version: int  # the world: 0, the granular (balls); 1, the liquid

    def __post_init__(self) -> None:
        if self.context_dims not in (1, 2, 3):
            raise ValueError(f"context_dims must be 1, 2 or 3, found {self.context_dims}")

    @property
    def six_dof(self) -> bool:
        """Whether the movement is the 6-D pitcher pose (3D), else the tilt angle (1D, 2D)."""
        return self.context_dims == 3

    @property
    def name(self) -> str:
        """The environment's name, e.g. ``"PandaPouring2D-v0"``."""
        return f"PandaPouring{self.context_dims}D-v{self.version}"


class PitcherTask(Task):
    """Pour from a held pitcher into a mug: what both pouring worlds share.

    A world (a subclass) sets :attr:`world_version`, builds its scene, fills the pitcher
    at reset (:meth:`fill`) and provides the amounts the observation, reward, task cost
    and record are built from (:meth:`amounts`, and :meth:`recorded_amounts` with the
    record columns it appends), and its outcome.

    Parameters
    ----------
    context_dims : {1, 2, 3}
        Which of the three environments of the world.
    """

    physics_type = PouringPhysics
    physics_dt = 0.004  # (s)
    control_dt = 0.04
    episode_duration = MOVEMENT_DURATION + SETTLE_DURATION
    controller = "task"
    worst_cost = float(MUG_FULL)
    default_camera = "task"
    #: The pitcher and the mug side by side (the robot's "front" camera looks through the
    #: pitcher at the mug): ``task`` close on both and the hand, ``side`` with the arm.
    views = MappingProxyType(
        {
            "task": View((0.48, 0.05, 0.37), 0.62, -70.0, 25.0),
            "side": View((0.33, 0.05, 0.36), 1.55, -90.0, 12.0),
            "top": View((0.33, 0.05, 0.2), 1.45, 0.0, 90.0),
        }
    )
    #: The world's version: the suffix ``-v<version>`` of its environments' ids.
    world_version: ClassVar[int]

    def __init__(self, context_dims: int = 1) -> None:
        self.config = PouringConfig(context_dims, self.world_version)
        self.name = self.config.name
        # The impedance terms are refreshed once per control period (10 steps, 40 ms),
        # the set-point ramping over it: the pour is slow; the tcp then stays within
        # 0.44 mm (RMS 0.18 mm) of a refresh at every physics step, and the liquid teacher
        # lands within 0.5 unit of its target as often as with a refresh every 5 steps
        # (python scripts/bench_impedance_refresh.py --fidelity).
        self._settings = ControllerSettings(
            impedance=ImpedanceGains(
                stiffness=np.array([2000.0, 2000.0, 2000.0, 200.0, 200.0, 200.0])
            ),
            dynamics_period=10,
        )
        self._grasp = DEFAULT_GRASP
        self._target: float = MUG_FULL
        self._command = np.zeros(6)
        self._base_pose = np.zeros(6)
        self._previous_error = 0.0
        self._context_values = np.zeros(self.config.context_dims)
        self._start_q: dict[float, NDArray[np.float64]] = {}
        self._record_euler: NDArray[np.float64] | None = None

    # --------------------------------------------------------- episode state
    @property
    def target(self) -> float:
        """The amount wanted in the mug this episode (balls or units)."""
        return self._target

    @property
    def grasp(self) -> float:
        """Grasp height this episode (fraction of the pitcher's height from its base)."""
        return self._grasp

    # ------------------------------------------------------------------ spaces
    @property
    def context_space(self) -> spaces.Box:  # noqa: D102
        low = np.array([0.05, 0.05, 0.0])[: self.config.context_dims]
        high = np.array([1.0, 1.0, 1.0])[: self.config.context_dims]
        return spaces.Box(low, high, dtype=np.float64)

    @property
    def observation_space(self) -> spaces.Box:  # noqa: D102
        context = self.context_space
        return observation_box(
            (-1.5, 1.5, 3),
            (-np.pi, np.pi, 3),
            (-5.0, 5.0, 3),
            (JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1]),
            ([0.0] * 4, [2.0, 1.0, 1.0, 1.0]),
            (context.low, context.high),
        )

    @property
    def action_space(self) -> spaces.Box:  # noqa: D102
        return spaces.Box(-1.0, 1.0, (6 if self.config.six_dof else 1,), dtype=np.float32)

    @cached_property
    def movement_spec(self) -> MovementSpec:
        """The tilt in [0, 2.8] rad (1D, 2D) or the 6-D pitcher pose (3D), 100 samples over 6 s.

        The tilt is accepted 0.2 rad beyond its range (a spline through the samples may
        overshoot). The 6-D pose is bounded by what the arm can hold: the pivot (the
        pouring edge, at most :data:`POSE_REACH` m from the tcp) inside the tcp workspace
        widened by that distance, the Euler angles within +-4 pi (two turns: continuous
        angles of a turning pitcher, and a learner's mixture of them, may pass +-2 pi;
        angles are not wrapped, since a learner interpolates them).
        """
        time = np.linspace(0.0, MOVEMENT_DURATION, DEMONSTRATION_SAMPLES)
        if not self.config.six_dof:
            return MovementSpec(
                (TILT_COLUMN,), np.zeros(1), np.full(1, MAX_TILT), time, TILT_TOLERANCE
            )
        low = np.concatenate([panda.TCP_WORKSPACE[:, 0] - POSE_REACH, np.full(3, -4 * np.pi)])
        high = np.concatenate([panda.TCP_WORKSPACE[:, 1] + POSE_REACH, np.full(3, 4 * np.pi)])
        return MovementSpec(POSE_COLUMNS, low, high, time)

    # --------------------------------------------------------------- geometry
    def _movement_to_tcp(self, movement: NDArray[np.float64]) -> NDArray[np.float64]:
        """Rows of movement values -> rows of (tcp position, tcp quaternion), in closed form.

        The pitcher's world rotation is ``E U`` (``U`` = :data:`PITCHER_UPRIGHT`; ``E`` =
        ``Ry(-tilt)``, or the 6-D pose's Euler rotation), so the hand's is ``E U P^T``
        (``P`` = :data:`PITCHER_IN_HAND`) and the tcp sits at the pouring edge plus ``E``
        times a fixed offset of the grasp: :func:`~lfd_envs.domains.pouring.scene.hand_from_pitcher`
        with MuJoCo's quaternion routines, the rotations composed rather than converted
        from matrices (a test checks both against it to 1e-12); the quaternions are
        continuous along the rows.
        """
        values = np.atleast_2d(movement)
        out = np.empty((values.shape[0], 7))
        offset, turn = _hand_offset(self._grasp), np.zeros(4)
        for row, value in zip(out, values, strict=True):
            if self.config.six_dof:
                mujoco.mju_euler2Quat(turn, value[3:], "XYZ")  # Rz(yaw) Ry(pitch) Rx(roll)
                pivot = value[:3]
            else:
                half = -0.5 * float(value[0])  # Ry(-tilt): the spout goes down
                turn[0], turn[2] = math.cos(half), math.sin(half)
                pivot = PIVOT_START
            position, quat = row[:3], row[3:]
            mujoco.mju_rotVecQuat(position, offset, turn)
            position += pivot
            mujoco.mju_mulQuat(quat, turn, _HAND_UPRIGHT)
        out[:, 3:] = continuous_quats(out[:, 3:])
        return out

    def start_movement(self) -> NDArray[np.float64]:
        """Movement values of the starting pose (the hand's fixed start for this grasp)."""
        if not self.config.six_dof:
            return np.zeros(1)
        pivot, rotation = self._start_pitcher_pose()
        return np.concatenate([pivot, matrix_to_euler(rotation @ PITCHER_UPRIGHT.T)])

    def start_hand_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The common start pose of the tcp (position, rotation) for every context.

        1D/2D: the pitcher upright with its pouring edge at ``PIVOT_START``, held at the
        default grasp; 3D: the same hand pose moved by ``START_OFFSET_3D``, so the pitcher
        starts beside the mug whatever the grasp.
        """
        tcp, hand_rotation = hand_from_pitcher(*tilt_pose(0.0), DEFAULT_GRASP)
        if self.config.six_dof:
            tcp = tcp + START_OFFSET_3D
        return tcp, hand_rotation

    def _start_pitcher_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Pitcher pose (pouring edge, rotation) when the hand is at the start pose."""
        tcp, hand_rotation = self.start_hand_pose()
        hand_origin = tcp - hand_rotation @ np.array([0.0, 0.0, panda.TCP_OFFSET])
        rotation = hand_rotation @ PITCHER_IN_HAND
        pivot = hand_origin + hand_rotation @ (
            pitcher_in_hand(self._grasp) + PITCHER_IN_HAND @ PIVOT_IN_PITCHER
        )
        return pivot, rotation

    # ----------------------------------------------------------------- episode
    def initialize_episode(
        self, physics: Physics, context: Context, rng: np.random.Generator, options: ResetOptions
    ) -> None:
        """Grasp (3D), place the hand at the start pose, fill the pitcher (:meth:`fill`)."""
        pouring = cast(PouringPhysics, physics)
        self._record_euler = None
        self._grasp = float(context[2]) if self.config.context_dims >= 3 else DEFAULT_GRASP
        self._context_values = np.array(context, dtype=np.float64)
        pouring.model.body_pos[pouring.pitcher_body] = pitcher_in_hand(self._grasp)
        pouring.set_arm_qpos(self._start_configuration(pouring.model))
        pouring.set_gripper(0.0)
        self.fill(pouring, context)
        # The commands start at the start pose, the reward from the cost of an empty mug.
        self._command = self.start_movement()
        self._previous_error = float(self._target)
        self._base_pose = self.start_movement()

    @abc.abstractmethod
    def fill(self, physics: PouringPhysics, context: Context) -> None:
        """Fill the pitcher for ``context`` (the hand holds it at the start pose).

        Sets the episode's amounts (:attr:`target` among them); the state is then at rest.
        """

    def recorded_euler(self, rotation: NDArray[np.float64]) -> NDArray[np.float64]:
        """The pitcher's Euler angles of a record row, continuous along the episode.

        :func:`~lfd_envs.rotations.matrix_to_euler` keeps the pitch in [-pi/2, pi/2], so a
        pitcher tilted past pi/2 (low fills) would jump by pi in roll and yaw within a
        demonstration, and a learner of the 6-D pose would average across the jump; each
        row is the equivalent triple nearest the previous row's
        (:func:`~lfd_envs.rotations.nearest_euler`), the first of an episode the standard
        one. The commanded pose (``[pivot, 0, -tilt, 0]``) is continuous too, so recorded
        and commanded angles agree past pi/2. Within :data:`EULER_LOCK_ZONE` of gimbal
        lock the split of roll and yaw, which the rotation hardly fixes there, follows the
        previous row's (a rotation error below 0.0025 times the split's change).
        """
        angles = matrix_to_euler(rotation @ PITCHER_UPRIGHT.T)
        if self._record_euler is not None:
            angles = nearest_euler(angles, self._record_euler, lock_zone=EULER_LOCK_ZONE)
        self._record_euler = angles
        return angles

    def _start_configuration(self, model: mujoco.MjModel) -> NDArray[np.float64]:
        """Joint angles of the start pose (IK), computed once per grasp height.

        The IK runs on the episode's model (the pitcher where the grasp puts it): cached
        once per task, the start depended in its last bits on the first episode's grasp,
        which the chaotic balls amplify (3D: 18 or 16 balls for one pour, measured).
        """
        cached = self._start_q.get(self._grasp)
        if cached is None:
            tcp, hand_rotation = self.start_hand_pose()
            solution = solve_ik(model, tcp, mat_to_quat(hand_rotation), q_init=_POUR_POSTURE)
            if not solution.success:
                raise RuntimeError(f"no IK solution for the pouring start pose {tcp.tolist()}")
            cached = self._start_q[self._grasp] = solution.qpos
        return cached.copy()

    # -------------------------------------------------------------------- loop
    def controller_settings(self) -> ControllerSettings:  # noqa: D102
        return self._settings

    def movement_reference(self, physics: Physics, movement: Trajectory) -> Reference:
        """Convert the tilt (or the 6-D pitcher pose) into tcp poses, splined."""
        values = self.movement_values(movement)
        poses = self._movement_to_tcp(values)
        return Reference(
            Trajectory.trusted(movement.time, poses, TCP_POSITION_COLUMNS + TCP_QUAT_COLUMNS)
        )

    #: Its actions move a command of its own: the last set-point is not needed.
    action_uses_start = False
    #: Its hooks read the state: positions (the kinematics of the period's end), the
    #: balls' coordinates, the liquid's sensor histories; never contacts.
    reads_step_data = False

    def action_reference(
        self,
        physics: Physics,
        action: NDArray[np.float64],
        start: Setpoints | None,
        t0: float,
        t1: float,
    ) -> Reference:
        """Move the command toward the action's target at the rate limits, linearly."""
        dt = t1 - t0
        begin = self._command.copy()
        if self.config.six_dof:
            target = self._base_pose + np.concatenate([0.15 * action[:3], MAX_TILT * action[3:]])
            limit = np.concatenate([[0.3 * dt] * 3, [MAX_TILT_RATE * dt] * 3])
        else:
            target = np.array([(action[0] + 1.0) / 2.0 * MAX_TILT])
            limit = np.array([MAX_TILT_RATE * dt])
        self._command = begin + np.clip(target - begin, -limit, limit)
        return self.segment_reference(physics, begin, self._command, t0, t1)

    def segment_reference(
        self,
        physics: Physics,
        begin: ArrayLike,
        end: ArrayLike,
        t0: float,
        t1: float,
    ) -> Reference:
        """:meth:`Task.segment_reference <lfd_envs.task.Task.segment_reference>` without a spline.

        The same reference, the two tcp poses converted at once and the segment built
        by :meth:`Reference.segment` (``begin`` and ``end`` are the task's own commands or
        its teacher's, inside the movement's range).
        """
        values = np.vstack([np.atleast_1d(begin), np.atleast_1d(end)]).astype(np.float64)
        poses = self._movement_to_tcp(values)
        return Reference.segment(t0, t1, poses[:, :3], poses[:, 3:])

    def movement_action(self, physics: Physics, value: NDArray[np.float64]) -> NDArray[np.float64]:
        """The action whose target is ``value`` (the tilt, or the 6-D pose of the 3D task)."""
        target = np.asarray(value, dtype=np.float64)
        if self.config.six_dof:
            offset = target - self._base_pose
            action = np.concatenate([offset[:3] / 0.15, offset[3:] / MAX_TILT])
        else:
            action = 2.0 * target / MAX_TILT - 1.0
        return np.clip(action, -1.0, 1.0)

    # ---------------------------------------------------------------- outcome
    def pitcher_pose(self, physics: Physics) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Measured pouring-edge position (3,) and pitcher rotation (3, 3)."""
        return cast(PouringPhysics, physics).pitcher_pose()

    @abc.abstractmethod
    def amounts(self, physics: PouringPhysics) -> tuple[float, float, float]:
        """The amounts (balls or units) in the mug, left in the pitcher and spilled."""

    def recorded_amounts(self, physics: PouringPhysics) -> Sequence[float]:
        """The amounts of a record row, after the pitcher's pose (:meth:`amounts` by default)."""
        return list(self.amounts(physics))

    def get_observation(self, physics: Physics) -> NDArray[np.float64]:  # noqa: D102
        pouring = cast(PouringPhysics, physics)
        pivot, rotation = pouring.pitcher_pose()
        in_mug, left, spilled = self.amounts(pouring)
        return np.concatenate(
            [
                pivot,
                matrix_to_euler(rotation @ PITCHER_UPRIGHT.T),
                pouring.pivot_velocity(),
                pouring.arm_qpos(),
                [
                    in_mug / MUG_FULL,
                    left / MAX_BALLS,
                    spilled / MAX_BALLS,
                    self._target / MUG_FULL,
                ],
                self._context_values,
            ]
        )

    def get_reward(self, physics: Physics) -> dict[str, float]:
        """Decrease of ``|in mug - target| / 50`` during the step."""
        error = self.task_cost(physics)
        progress = (self._previous_error - error) / MUG_FULL
        self._previous_error = error
        return {"progress": progress}

    def task_cost(self, physics: Physics) -> float:
        """``|in mug - target|`` (balls or units)."""
        in_mug, _, _ = self.amounts(cast(PouringPhysics, physics))
        return float(abs(in_mug - self._target))

    #: The robot's columns, then the pitcher's tilt and 6-D pose; a world appends its
    #: amounts (:meth:`recorded_amounts`).
    record_columns = (*Task.record_columns, TILT_COLUMN, *POSE_COLUMNS)

    def record(self, physics: Physics) -> NDArray[np.float64]:
        """Robot state, the pitcher's tilt and 6-D pose, and the world's amounts."""
        pouring = cast(PouringPhysics, physics)
        row = self.robot_record(pouring, len(self.record_columns) - len(Task.record_columns))
        pivot, rotation = pouring.pitcher_pose()
        row[11] = measured_tilt(rotation)
        row[12:15] = pivot
        row[15:18] = self.recorded_euler(rotation)
        row[18:] = self.recorded_amounts(pouring)
        return row
