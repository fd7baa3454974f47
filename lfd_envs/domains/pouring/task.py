"""The pouring task (thesis Section 4.6.1): contexts, episodes, observations, rewards, cost.

:class:`PouringTask` places the robot and the balls for a context, turns a pitcher
movement (a tilt, or a 6-D pitcher pose) into a tcp reference, and scores the pour by the
balls in the mug. The scene is built by :mod:`~lfd_envs.domains.pouring.scene`; the
world is read through :class:`~lfd_envs.domains.pouring.physics.PouringPhysics`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from typing import Any, cast

import mujoco
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from lfd_envs.control.ik import solve_ik
from lfd_envs.control.impedance import ImpedanceGains
from lfd_envs.control.joint import joint_pd_torques
from lfd_envs.control.reference import Reference, Setpoints
from lfd_envs.control.tracking import ControllerSettings
from lfd_envs.domains.pouring import scene
from lfd_envs.domains.pouring.physics import PouringPhysics
from lfd_envs.domains.pouring.scene import (
    BALL_CONAFFINITY,
    BALL_CONTYPE,
    BALL_RADIUS,
    DEFAULT_GRASP,
    MAX_BALLS,
    MAX_TILT,
    MAX_TILT_RATE,
    MOVEMENT_DURATION,
    MUG_FULL,
    PITCHER_CONAFFINITY,
    PITCHER_CONTYPE,
    PITCHER_HALF_WIDTH,
    PITCHER_HEIGHT,
    PITCHER_IN_HAND,
    PITCHER_UPRIGHT,
    PIVOT_IN_PITCHER,
    POSE_COLUMNS,
    SETTLE_DURATION,
    START_OFFSET_3D,
    TILT_COLUMN,
    BallSettings,
    hand_from_pitcher,
    measured_tilt,
    parking_position,
    pitcher_in_hand,
    tilt_pose,
)
from lfd_envs.physics import Physics
from lfd_envs.records import TCP_POSITION_COLUMNS, TCP_QUAT_COLUMNS, Trajectory
from lfd_envs.robot import JOINT_LIMITS, panda
from lfd_envs.robot.panda import PandaHandles
from lfd_envs.rotations import (
    continuous_quats,
    euler_to_matrix,
    mat_to_quat,
    matrix_to_euler,
    nearest_euler,
)
from lfd_envs.task import MovementSpec, Task

#: ``|cos(pitch)|`` below which the recorded roll / yaw split follows the previous row's
#: (:meth:`PouringTask.recorded_euler`): within 0.57 degrees of gimbal lock, where a sample
#: swung roll and yaw by 0.32 rad in opposite directions (measured on a 1.9-rad 3D pour).
EULER_LOCK_ZONE = 0.01

#: The ball counts of :meth:`PouringTask.count`, in the order they are recorded.
COUNT_KEYS = ("balls_in_mug", "balls_left", "balls_spilled", "balls_lost")
#: Samples of a demonstration's movement after resampling (thesis: "aligned using linear
#: interpolation"); the ProMPs of chapter 4 use this length.
DEMONSTRATION_SAMPLES = 100
#: Tolerance (rad) on the tilt range: a spline through the samples may overshoot a little.
TILT_TOLERANCE = 0.2
#: Gains (N m/rad, N m s/rad) holding the arm still while the balls settle at reset.
SETTLE_STIFFNESS = 400.0
SETTLE_DAMPING = 40.0
#: IK seed near the pouring start pose (found by a random-restart search).
_POUR_POSTURE = np.array([0.8, 0.47, -0.44, -1.95, -1.15, 1.44, 0.01])


@dataclass(frozen=True)
class PouringConfig:
    """What distinguishes the three pouring environments."""

    name: str
    context_dims: int  # 1: pitcher fill; 2: + desired mug fill; 3: + grasp height
    six_dof: bool  # movement = 6-D pitcher pose (3D) or the tilt angle (1D, 2D)


CONFIGS = {
    1: PouringConfig("PandaPouring1D-v0", 1, False),
    2: PouringConfig("PandaPouring2D-v0", 2, False),
    3: PouringConfig("PandaPouring3D-v0", 3, True),
}


def settled_ball_positions(physics: PouringPhysics, n_balls: int) -> NDArray[np.float64]:
    """Positions (pitcher frame) of ``n_balls`` balls settled in the upright pitcher.

    The balls are dropped through the open top (the lid is disabled and a funnel
    above the walls enabled meanwhile) from a fixed jittered column of 3 x 3 per layer
    (seed 0, the same for every episode, so the outcome depends on the context and the
    movement only) and simulated for 0.6 s on a scratch copy of the state with the arm
    held still by the joint PD controller; a square lattice of 4 x 4 that exactly fits
    the pitcher would jam like a crystal and not flow.

    Raises
    ------
    RuntimeError
        If a ball did not settle inside the pitcher.
    """
    model = physics.model
    scratch = PouringPhysics(model)
    data = scratch.data
    data.qpos[:] = physics.data.qpos
    mujoco.mj_forward(model, data)
    origin, rotation = scratch.pitcher_frame()
    jitter = np.random.default_rng(0).uniform(-0.002, 0.002, (MAX_BALLS, 2))
    spacing = 0.026
    for i in range(n_balls):
        layer, rest = divmod(i, 9)
        row, column = divmod(rest, 3)
        local = np.array(
            [
                (column - 1) * spacing + jitter[i, 0],
                (row - 1) * spacing + jitter[i, 1],
                BALL_RADIUS + 0.002 + layer * 0.021,
            ]
        )
        scratch.place_ball(i, origin + rotation @ local)
    held = physics.arm_qpos()
    robot = physics.robot
    lids, funnel = scratch.lid_geoms, scratch.funnel_geoms
    model.geom_contype[lids] = 0  # the balls are poured in through the open top
    model.geom_conaffinity[lids] = 0
    model.geom_contype[funnel] = PITCHER_CONTYPE
    model.geom_conaffinity[funnel] = PITCHER_CONAFFINITY
    for _ in range(int(0.6 / model.opt.timestep)):
        mujoco.mj_step1(model, data)
        # Torques on the motors; where the model compensates gravity in C (gravcomp),
        # that part is already applied.
        data.ctrl[robot.arm_actuators] = (
            joint_pd_torques(model, data, held, stiffness=SETTLE_STIFFNESS, damping=SETTLE_DAMPING)
            - data.qfrc_gravcomp[robot.arm_dof]
        )
        mujoco.mj_step2(model, data)
    model.geom_contype[lids] = PITCHER_CONTYPE
    model.geom_conaffinity[lids] = PITCHER_CONAFFINITY
    model.geom_contype[funnel] = 0
    model.geom_conaffinity[funnel] = 0
    positions = scratch.ball_positions(n_balls)
    origin, rotation = scratch.pitcher_frame()
    local = (positions - origin) @ rotation
    inside = (
        (np.abs(local[:, :2]) < PITCHER_HALF_WIDTH).all(axis=1)
        & (local[:, 2] > 0)
        & (local[:, 2] < PITCHER_HEIGHT)
    )
    if not inside.all():
        raise RuntimeError(
            f"{(~inside).sum()} of {n_balls} balls did not settle inside the pitcher"
        )
    return local


#: Farthest the pitcher's pouring edge gets from the tcp (m): the pitcher's diagonal
#: plus the grasp offset, rounded up.
POSE_REACH = 0.3


class PouringTask(Task):
    """Pour balls from a held pitcher into a mug (see :mod:`lfd_envs.domains.pouring`).

    Parameters
    ----------
    context_dims : {1, 2, 3}
        Which of the three environments.
    ball_settings : BallSettings, optional
        How the balls are simulated (the measured defaults otherwise).
    """

    physics_type = PouringPhysics
    physics_dt = 0.004  # (s) default; see BallSettings
    control_dt = 0.04
    episode_duration = MOVEMENT_DURATION + SETTLE_DURATION
    controller = "task"
    worst_cost = float(MUG_FULL)
    default_camera = "pour_view"  # the mug in front of the pitcher (the robot's "front" hid it)

    def __init__(self, context_dims: int = 1, *, ball_settings: BallSettings | None = None) -> None:
        if context_dims not in CONFIGS:
            raise ValueError(f"context_dims must be 1, 2 or 3, found {context_dims}")
        if ball_settings is not None and not isinstance(ball_settings, BallSettings):
            raise TypeError(
                f"ball_settings must be a BallSettings, found {type(ball_settings).__name__}"
            )
        self.config = CONFIGS[context_dims]
        self.ball_settings = BallSettings() if ball_settings is None else ball_settings
        self.physics_dt = self.ball_settings.timestep
        self.name = self.config.name
        # The impedance terms are refreshed every 5 steps (20 ms): the pour is slow; the
        # tcp then stays within 0.15 mm of a refresh at every step
        # (scripts/bench_impedance_refresh.py).
        self._settings = ControllerSettings(
            impedance=ImpedanceGains(
                stiffness=np.array([2000.0, 2000.0, 2000.0, 200.0, 200.0, 200.0])
            ),
            dynamics_period=5,
        )
        self._grasp = DEFAULT_GRASP
        self._n_balls = 0
        self._target = MUG_FULL
        self._command = np.zeros(6)
        self._base_pose = np.zeros(6)
        self._previous_error = 0.0
        self._context_values = np.zeros(self.config.context_dims)
        self._start_q: dict[float, NDArray[np.float64]] = {}
        self._settle_cache: dict[tuple[int, float], NDArray[np.float64]] = {}
        self._counted: tuple[float, dict[str, int]] | None = None
        self._record_euler: NDArray[np.float64] | None = None

    # --------------------------------------------------------- episode state
    @property
    def n_balls(self) -> int:
        """Balls in play this episode (``round(100 * pitcher fill)``)."""
        return self._n_balls

    @property
    def target(self) -> int:
        """Balls wanted in the mug this episode."""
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
        low = np.concatenate(
            [
                [-1.5] * 3,
                [-np.pi] * 3,
                [-5.0] * 3,
                JOINT_LIMITS[:, 0],
                [0.0] * 4,
                self.context_space.low,
            ]
        )
        high = np.concatenate(
            [
                [1.5] * 3,
                [np.pi] * 3,
                [5.0] * 3,
                JOINT_LIMITS[:, 1],
                [2.0, 1.0, 1.0, 1.0],
                self.context_space.high,
            ]
        )
        return spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)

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

    # ------------------------------------------------------------------- scene
    def build_scene(self, spec: mujoco.MjSpec, robot: PandaHandles) -> None:
        """Stand, mug, pitcher (part of the hand) and the balls; solver settings."""
        scene.build_scene(spec, robot, self.ball_settings)

    # --------------------------------------------------------------- geometry
    def _movement_to_tcp(self, movement: NDArray[np.float64]) -> NDArray[np.float64]:
        """Rows of movement values -> rows of (tcp position, tcp quaternion)."""
        rows = []
        for values in np.atleast_2d(movement):
            if self.config.six_dof:
                pivot, rotation = values[:3], euler_to_matrix(*values[3:]) @ PITCHER_UPRIGHT
            else:
                pivot, rotation = tilt_pose(float(values[0]))
            position, hand_rotation = hand_from_pitcher(pivot, rotation, self._grasp)
            rows.append(np.concatenate([position, mat_to_quat(hand_rotation)]))
        out = np.array(rows)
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
        self,
        physics: Physics,
        context: NDArray[np.float64],
        rng: np.random.Generator,
        options: Mapping[str, Any],
    ) -> None:
        """Grasp (3D), place the hand at the start pose, fill the pitcher, park the rest."""
        pouring = cast(PouringPhysics, physics)
        model = pouring.model
        self._n_balls = int(round(MAX_BALLS * context[0]))
        self._target = (
            int(round(MUG_FULL * context[1])) if self.config.context_dims >= 2 else MUG_FULL
        )
        self._hold_pitcher(pouring, context)
        active = np.arange(MAX_BALLS) < self._n_balls
        model.geom_contype[pouring.ball_geoms] = np.where(active, BALL_CONTYPE, 0)
        model.geom_conaffinity[pouring.ball_geoms] = np.where(active, BALL_CONAFFINITY, 0)
        model.body_gravcomp[pouring.ball_bodies] = np.where(active, 0.0, 1.0)
        # Parked balls are invisible (they wait behind the robot, out of every contact).
        model.geom_rgba[pouring.ball_geoms, 3] = np.where(active, 1.0, 0.0)
        pouring.forward()
        local = self._settled_balls(pouring, self._n_balls)
        origin, rotation = pouring.pitcher_frame()
        for i in range(MAX_BALLS):
            inside = i < self._n_balls
            position = origin + rotation @ local[i] if inside else parking_position(i)
            pouring.place_ball(i, position)
        pouring.forward()
        self._start_commands(float(self._target))

    def _hold_pitcher(self, physics: PouringPhysics, context: NDArray[np.float64]) -> None:
        """The start of every episode, both worlds: the grasp (3D), the arm at its start."""
        self._counted = None
        self._record_euler = None
        self._grasp = float(context[2]) if self.config.context_dims >= 3 else DEFAULT_GRASP
        self._context_values = np.array(context, dtype=np.float64)
        physics.model.body_pos[physics.pitcher_body] = pitcher_in_hand(self._grasp)
        physics.set_arm_qpos(self._start_configuration(physics.model))
        physics.set_gripper(0.0)

    def _start_commands(self, error: float) -> None:
        """The commands at the start pose, and the cost ``error`` the reward starts from."""
        self._command = self.start_movement()
        self._previous_error = error
        self._base_pose = self.start_movement()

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

    def _settled_balls(self, physics: PouringPhysics, n_balls: int) -> NDArray[np.float64]:
        """:func:`settled_ball_positions`, cached per ball count and grasp height.

        The settling is simulated in the episode's own scene (the pitcher where this
        grasp puts it), so a cache keyed by the ball count alone made an episode depend on
        the grasp of the first episode with that count (3D); keyed by both, an episode
        depends on its own reset only.
        """
        key = (n_balls, self._grasp)
        cached = self._settle_cache.get(key)
        if cached is None:
            cached = self._settle_cache[key] = settled_ball_positions(physics, n_balls)
        return cached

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

    def action_reference(
        self, physics: Physics, action: NDArray[np.float64], start: Setpoints, t0: float, t1: float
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

    def movement_action(self, physics: Physics, value: NDArray[np.float64]) -> NDArray[np.float64]:
        """The action whose target is ``value`` (the tilt, or the 6-D pose of the 3D task)."""
        target = np.asarray(value, dtype=np.float64)
        if self.config.six_dof:
            offset = target - self._base_pose
            action = np.concatenate([offset[:3] / 0.15, offset[3:] / MAX_TILT])
        else:
            action = 2.0 * target / MAX_TILT - 1.0
        return np.clip(action, -1.0, 1.0)

    # ----------------------------------------------------------------- counting
    def ball_positions(self, physics: Physics) -> NDArray[np.float64]:
        """World positions of the balls in play, shape (n_balls, 3)."""
        return cast(PouringPhysics, physics).ball_positions(self._n_balls)

    def count(self, physics: Physics) -> dict[str, int]:
        """Balls in the mug, left in the pitcher, spilled, lost (:meth:`PouringPhysics.count`).

        Observation, reward and record of one control period read the same state: it is
        counted once per simulated instant (the cache is cleared at every reset).
        """
        if self._counted is not None and self._counted[0] == physics.data.time:
            return dict(self._counted[1])
        counts = cast(PouringPhysics, physics).count(self._n_balls)
        self._counted = (float(physics.data.time), counts)
        return dict(counts)

    def pitcher_pose(self, physics: Physics) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Measured pouring-edge position (3,) and pitcher rotation (3, 3)."""
        return cast(PouringPhysics, physics).pitcher_pose()

    # -------------------------------------------------------------------- loop
    def get_observation(self, physics: Physics) -> NDArray[np.float64]:  # noqa: D102
        pouring = cast(PouringPhysics, physics)
        pivot, rotation = pouring.pitcher_pose()
        counts = pouring.count(self._n_balls)
        return np.concatenate(
            [
                pivot,
                matrix_to_euler(rotation @ PITCHER_UPRIGHT.T),
                pouring.pivot_velocity(),
                pouring.arm_qpos(),
                [
                    counts["balls_in_mug"] / MUG_FULL,
                    counts["balls_left"] / MAX_BALLS,
                    counts["balls_spilled"] / MAX_BALLS,
                    self._target / MUG_FULL,
                ],
                self._context_values,
            ]
        )

    def get_reward(self, physics: Physics) -> dict[str, float]:
        """Decrease of ``|balls in mug - target| / 50`` during the step."""
        error = float(abs(self.count(physics)["balls_in_mug"] - self._target))
        progress = (self._previous_error - error) / MUG_FULL
        self._previous_error = error
        return {"progress": progress}

    def task_cost(self, physics: Physics) -> float:  # noqa: D102
        return float(abs(self.count(physics)["balls_in_mug"] - self._target))

    def outcome(self, physics: Physics) -> dict[str, Any]:  # noqa: D102
        counts = self.count(physics)
        return {
            **counts,
            "target": self._target,
            "balls_initial": self._n_balls,
            "is_success": bool(abs(counts["balls_in_mug"] - self._target) <= 2),
        }

    record_columns = (*Task.record_columns, TILT_COLUMN, *POSE_COLUMNS, *COUNT_KEYS)

    def record(self, physics: Physics) -> NDArray[np.float64]:
        """Robot state, the pitcher's tilt and 6-D pose, and the ball counts."""
        row = self.robot_record(physics, 7 + len(COUNT_KEYS))
        pivot, rotation = self.pitcher_pose(physics)
        row[11] = measured_tilt(rotation)
        row[12:15] = pivot
        row[15:18] = self.recorded_euler(rotation)
        counts = self.count(physics)
        row[18:] = [counts[key] for key in COUNT_KEYS]
        return row
