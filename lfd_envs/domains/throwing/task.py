"""Waste-throwing world of thesis chapter 5 (Section 5.5.1): put or throw a can on a goal.

The Panda stands on the floor holding a drinks can from above (the can hangs below the
fingers, its axis along the tool axis). In front of it a goal space G lies on the floor,
partly within reach (the can can be put down there) and partly beyond it (the can must
be thrown). The gripper opens at one fixed time step shared by every movement
(:data:`RELEASE_STEP`), so a movement is fully described by the 7 joint angles; the
recorded trajectory holds the 7 joint angles and the can's 3-D position, as in the
thesis, besides the tcp.

Holding: a **weld** equality between the hand and the can, switched off at the release
step (the fingers open at the same time, visually); the can never collides with the
robot, only with the floor. Contacts of the can are frictional with rolling friction
(``condim`` 6) so that a landing can rolls a little and stops, like a dented can on
carpet, instead of rolling away.

The world is read and changed through
:class:`~lfd_envs.domains.throwing.physics.ThrowingPhysics`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cached_property
from types import MappingProxyType
from typing import Any, cast

import mujoco
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from lfd_envs.context_box import ContextBox
from lfd_envs.control.joint import ServoSchedule, feedforward_of, servo_ctrl
from lfd_envs.control.reference import Reference, Setpoints, SetpointSchedule
from lfd_envs.control.tracking import ControllerSettings, TrackingOutcome
from lfd_envs.domains.throwing.physics import CAN, GOAL_SITE, GRASP, ThrowingPhysics
from lfd_envs.environment import TIME_EPS
from lfd_envs.physics import Physics
from lfd_envs.records import JOINT_COLUMNS, Trajectory
from lfd_envs.rendering import View
from lfd_envs.robot import JOINT_LIMITS, VELOCITY_LIMITS, panda
from lfd_envs.robot.panda import PandaHandles
from lfd_envs.task import (
    Context,
    MovementSpec,
    OpenLoopEpisode,
    ResetOptions,
    Task,
    observation_box,
)

CONTROL_RATE = 240.0  # (Hz) of the movement, as the thesis's database
N_MOVEMENT = 639  # samples of a movement (thesis T)
MOVEMENT_DURATION = (N_MOVEMENT - 1) / CONTROL_RATE  # (s) 2.658
RELEASE_STEP = 420  # the gripper opens at this sample of every movement (1.75 s)
RELEASE_TIME = RELEASE_STEP / CONTROL_RATE
EPISODE_DURATION = 5.0  # (s) longest episode: the movement, flight and roll
CAN_RADIUS = 0.033  # (m) a 330 ml drinks can
CAN_HALF_HEIGHT = 0.061  # (m)
CAN_MASS = 0.015  # (kg) empty aluminium
#: Can centre beyond the tcp along the tool axis (m): the fingers hold it near its top.
CAN_IN_TCP = 0.02
CAN_FRICTION = (1.0, 0.01, 0.003)  # sliding, torsional (m), rolling (m)
CAN_CONTYPE = 4  # collides with the world (conaffinity 1) only, never with the robot
CAN_CONAFFINITY = 1
GOAL_LOW = np.array([0.30, -0.35])  # (m) world x, y of the goal space G on the floor
GOAL_HIGH = np.array([1.30, 0.35])
#: Goals closer than this to the robot's axis can be reached by putting the can down
#: (the oracle places there and throws beyond).
PLACE_RADIUS = 0.70
REST_SPEED = 0.02  # (m/s) the can rests below this speed ...
REST_ANGULAR_SPEED = 0.3  # (rad/s) ... and this angular speed ...
REST_DURATION = 0.1  # (s) ... held this long ...
#: ... in a stable pose: the can's centre this close (m) to the height of an upright can
#: (its half height) or of one on its side (its radius). A can balanced on its rim
#: (centre 0.069 m high) can creep slower than the speeds above and fall seconds later.
POSE_TOLERANCE = 0.003
#: The can at sample T (the model's via-point) is the final position when it lies this
#: close to where the can comes to rest (m); else the can rolled on and the resting
#: position is scored.
AT_T_MATCH = 0.01
FLIGHT_THRESHOLD = 0.08  # (s) of free fall after release beyond which a movement threw
CAN_COLUMNS: tuple[str, ...] = ("can_x", "can_y", "can_z")
#: Start posture (rad): the arm in the x-z plane, the can held in front, 0.75 m high.
#: Chosen (by a grid search) so that every placing and throwing movement of the oracle
#: leaves it within 90 % of the joint velocity limits.
START_QPOS = np.array([0.0, -0.6, 0.0, -1.8, 0.0, 1.7, np.pi / 4])


class ThrowingTask(Task):
    """Bring a held can to a goal on the floor: put it down there, or throw it.

    The environment's documentation (spaces, rewards, episode end) is that of
    :func:`lfd_envs.domains.throwing.make_throwing`, the entry point of
    ``lfd/PandaThrowing-v1``.
    """

    name = "PandaThrowing"
    physics_type = ThrowingPhysics
    physics_dt = 1.0 / 480.0
    control_dt = 1.0 / CONTROL_RATE
    episode_duration = EPISODE_DURATION
    controller = "joint"
    worst_cost = 2.0
    default_camera = "task"
    #: ``task``: the arm, the can and the goal area from the front left, high enough to
    #: see the landing area whole; ``side``: the throw's arc; ``top``: the goal area.
    views = MappingProxyType(
        {
            "task": View((0.6, 0.0, 0.35), 1.8, -70.0, 30.0),
            "side": View((0.65, 0.0, 0.55), 2.6, -90.0, 6.0),
            "top": View((0.75, 0.0, 0.0), 2.3, 0.0, 90.0),
        }
    )
    scene_objects = MappingProxyType({"can": ("can",), "goal area": ("goal_space",)})

    def __init__(self) -> None:
        self.goal = (GOAL_LOW + GOAL_HIGH) / 2
        self._command = START_QPOS.copy()
        self._reset_state()

    def _reset_state(self) -> None:
        self.released = False
        self.release_time = float("nan")
        self.landing_time = float("nan")
        self.landing_position = np.full(3, np.nan)
        self.position_at_T = np.full(3, np.nan)
        self._rest_since = float("nan")  # (s) since when the released can rests
        self._previous_distance = 0.0

    # ----------------------------------------------------------------- spaces
    @property
    def context_space(self) -> spaces.Box:  # noqa: D102
        return spaces.Box(GOAL_LOW, GOAL_HIGH, dtype=np.float64)

    @property
    def observation_space(self) -> spaces.Box:  # noqa: D102
        return observation_box(
            (JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1]),
            (-3 * VELOCITY_LIMITS, 3 * VELOCITY_LIMITS),
            ([-3.0, -3.0, -0.5], [3.0, 3.0, 3.0]),
            (-20.0, 20.0, 3),
            (GOAL_LOW, GOAL_HIGH),
            ([0.0, 0.0], [EPISODE_DURATION / MOVEMENT_DURATION, 1.0]),
        )

    @property
    def action_space(self) -> spaces.Box:  # noqa: D102
        return spaces.Box(-1.0, 1.0, (7,), dtype=np.float32)

    @cached_property
    def movement_spec(self) -> MovementSpec:
        """The 7 joint angles within their limits (+-1 mrad), 639 samples at 240 Hz."""
        return MovementSpec(
            JOINT_COLUMNS,
            JOINT_LIMITS[:, 0],
            JOINT_LIMITS[:, 1],
            np.arange(N_MOVEMENT) / CONTROL_RATE,
            tolerance=1e-3,
        )

    # ------------------------------------------------------------------ scene
    def build_scene(self, spec: mujoco.MjSpec, robot: PandaHandles) -> None:
        """The can (free body, welded to the hand) and the goal area."""
        can = spec.worldbody.add_body(name=CAN, pos=[0.3, 0.0, 0.4])
        can.add_freejoint(name=CAN)
        can.add_geom(
            name=CAN,
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[CAN_RADIUS, CAN_HALF_HEIGHT, 0.0],
            mass=CAN_MASS,
            condim=6,
            friction=list(CAN_FRICTION),
            contype=CAN_CONTYPE,
            conaffinity=CAN_CONAFFINITY,
            rgba=[0.75, 0.1, 0.1, 1.0],
        )
        spec.add_equality(
            type=mujoco.mjtEq.mjEQ_WELD,
            name=GRASP,
            name1=robot.hand,
            name2=CAN,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            # anchor (3), pose of the can in the hand (pos 3, quat 4), torquescale, unused
            data=[0.0, 0.0, 0.0, 0.0, 0.0, panda.TCP_OFFSET + CAN_IN_TCP]
            + [1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
            solref=[0.005, 1.0],
        )
        centre = (GOAL_LOW + GOAL_HIGH) / 2
        half = (GOAL_HIGH - GOAL_LOW) / 2
        spec.worldbody.add_geom(
            name="goal_space",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[*half, 0.0005],
            pos=[*centre, 0.0005],
            contype=0,
            conaffinity=0,
            rgba=[0.6, 0.6, 0.6, 0.5],
        )
        spec.worldbody.add_site(
            name=GOAL_SITE,
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[0.03, 0.001, 0.0],
            pos=[*centre, 0.002],
            rgba=[0.1, 0.7, 0.2, 0.9],
        )

    def initialize_episode(
        self, physics: Physics, context: Context, rng: np.random.Generator, options: ResetOptions
    ) -> None:
        """Arm at the start posture holding the can (weld on, fingers closed on it)."""
        throwing = cast(ThrowingPhysics, physics)
        self.goal = np.array(context, dtype=np.float64)
        self._reset_state()
        self._command = START_QPOS.copy()
        throwing.show_goal(self.goal)
        throwing.set_arm_qpos(START_QPOS)
        throwing.set_gripper(CAN_RADIUS)
        throwing.set_grasp(True)
        axis = throwing.site_xmat(throwing.robot.tcp_site)[:, 2]
        throwing.place_can(throwing.tcp_pos() + CAN_IN_TCP * axis, throwing.tcp_quat())
        throwing.forward()
        self._previous_distance = throwing.floor_distance(self.goal)

    # ------------------------------------------------------------------- loop
    def controller_settings(self) -> ControllerSettings:
        """Stiffer joint PD than the default, for fast throws (acceleration fed forward)."""
        return _SETTINGS

    def movement_reference(self, physics: Physics, movement: Trajectory) -> Reference:
        """Track the joint angles (validated against the joint limits)."""
        values = self.movement_values(movement)
        if movement.columns == JOINT_COLUMNS:
            return Reference(movement)
        return Reference(Trajectory.trusted(movement.time, values, JOINT_COLUMNS))

    #: Its actions move a command of its own: the last set-point is not needed.
    action_uses_start = False
    #: Its hooks read the state (the landing runs its own collision detection).
    reads_step_data = False

    def action_reference(
        self,
        physics: Physics,
        action: NDArray[np.float64],
        start: Setpoints | None,
        t0: float,
        t1: float,
    ) -> ServoSchedule:
        """Move each joint's command toward its target at most at its velocity limit.

        The period's servo set-point of the linear move from the last command to the new
        one (:meth:`ServoSchedule.segment`: what :meth:`segment_reference` would give the
        joint controller, without building the reference); the commands stay inside the
        joint limits, as the action's range does.
        """
        begin = self._command
        target = _JOINT_CENTRE + _JOINT_HALF_RANGE * action
        limit = VELOCITY_LIMITS * (t1 - t0)
        # np.clip's values without its wrapper's cost (-limit <= limit).
        self._command = begin + np.minimum(np.maximum(target - begin, -limit), limit)
        steps = int(round(self.control_dt / self.physics_dt))
        return ServoSchedule.segment(physics, begin, self._command, t0, t1, steps)

    def movement_action(self, physics: Physics, value: NDArray[np.float64]) -> NDArray[np.float64]:
        """The normalised joint target of ``value`` (7 joint angles, rad)."""
        value = np.asarray(value, dtype=np.float64)
        return np.clip((value - _JOINT_CENTRE) / _JOINT_HALF_RANGE, -1.0, 1.0)

    def after_period(self, physics: Physics) -> None:
        """Release at the release time; watch for the landing and for rest (every 1/240 s).

        The release time is a control period's end (sample 420 of the movement), so the
        can is let go at the same instant as at the physics rate; the landing is seen
        within a period of the first floor contact.
        """
        throwing = cast(ThrowingPhysics, physics)
        if not self._release_and_landing(throwing):
            return
        data, dof = throwing.data, throwing.can_dof
        if can_rests(data.qvel[dof : dof + 6], float(data.qpos[throwing.can_qpos + 2])):
            if math.isnan(self._rest_since):
                self._rest_since = float(data.time)
        else:
            self._rest_since = math.nan

    def _release_and_landing(self, throwing: ThrowingPhysics) -> bool:
        """:meth:`after_period` up to the rest test; whether the can is watched for rest.

        The position at sample T, the release (the period of the release watches nothing
        else) and the landing; :class:`ThrowingBatch` shares it and batches the rest test.
        """
        t = throwing.time
        if t >= MOVEMENT_DURATION - 1e-9 and np.isnan(self.position_at_T[0]):
            self.position_at_T = throwing.can_state_position()
        if not self.released:
            if t >= RELEASE_TIME - 1e-9:
                throwing.set_grasp(False)
                throwing.command_gripper(panda.FINGER_STROKE)
                self.released = True
                self.release_time = t
            return False
        if np.isnan(self.landing_time) and throwing.can_touches_floor():
            self.landing_time = t
            self.landing_position = throwing.can_state_position()
        return True

    def period_batch(self, worlds: Any) -> ThrowingBatch:
        """The vector env's step of many worlds (:class:`ThrowingBatch`)."""
        return ThrowingBatch(worlds)

    # -------------------------------------------------------------- rollouts
    def open_loop_episode(
        self, physics: Physics, plan: ServoSchedule | SetpointSchedule, n_periods: int
    ) -> OpenLoopEpisode | None:
        """The servo set-points, the gripper and the grasp weld of every period.

        The weld is released and the gripper opened from the first period that starts at
        the release time, as :meth:`after_period` does at the end of the period before.
        """
        if not isinstance(plan, ServoSchedule):
            return None
        throwing = cast(ThrowingPhysics, physics)
        model, data = throwing.model, throwing.data
        spec = int(mujoco.mjtState.mjSTATE_CTRL | mujoco.mjtState.mjSTATE_EQ_ACTIVE)
        controls = np.empty((n_periods, model.nu + model.neq))
        controls[:, : model.nu] = data.ctrl
        controls[:, model.nu :] = data.eq_active
        starts = throwing.time + plan.period * np.arange(n_periods)
        controls[:, throwing.arm_u] = plan.ctrl[plan.indices(starts)]
        released = starts >= RELEASE_TIME - 1e-9
        controls[released, throwing.robot.gripper_actuator] = panda.FINGER_STROKE
        controls[released, model.nu + throwing.grasp_weld] = 0.0
        return OpenLoopEpisode(controls, spec)

    def rollout_monitor(self, model: mujoco.MjModel, contexts: NDArray[np.float64]) -> Any:
        """Release, rest and end of every episode of a batch, as :meth:`after_period`."""
        return _ThrowingMonitor(model, contexts, self)

    def at_rest(self, physics: Physics) -> bool:
        """Whether the released can has rested for :data:`REST_DURATION`."""
        since = self._rest_since
        return (
            self.released and not math.isnan(since) and physics.time - since >= REST_DURATION - 1e-9
        )

    def should_terminate(self, physics: Physics) -> bool:  # noqa: D102
        return physics.time >= MOVEMENT_DURATION - 1e-9 and self.at_rest(physics)

    # ---------------------------------------------------------------- outcome
    def final_position(self, physics: Physics) -> NDArray[np.float64]:
        """The scored can position (m): at sample T if it rests there, else where it rests.

        Thesis 5.3: the goal is the object's position at the movement's last sample T,
        ``tau^{obj, t=T}``, the via-point the model conditions on. A can that is still
        rolling at T ends elsewhere; then (more than :data:`AT_T_MATCH` from the
        resting position) the resting position is what the throw achieved.
        """
        resting = cast(ThrowingPhysics, physics).can_state_position()
        return final_position(self.position_at_T, resting)

    def get_observation(self, physics: Physics) -> NDArray[np.float64]:  # noqa: D102
        throwing = cast(ThrowingPhysics, physics)
        return np.concatenate(
            [
                throwing.arm_qpos(),
                throwing.arm_qvel(),
                throwing.can_position(),
                throwing.can_velocity()[:3],
                self.goal,
                [throwing.time / MOVEMENT_DURATION, float(self.released)],
            ]
        )

    def get_reward(self, physics: Physics) -> dict[str, float]:
        """Decrease of the can-goal distance on the floor during the step (m)."""
        distance = cast(ThrowingPhysics, physics).floor_distance(self.goal)
        progress = self._previous_distance - distance
        self._previous_distance = distance
        return {"progress": progress}

    def task_cost(self, physics: Physics) -> float:
        """Distance on the floor (m) between the goal and :meth:`final_position`."""
        return float(np.hypot(*(self.final_position(physics)[:2] - self.goal)))

    def outcome(self, physics: Physics) -> dict[str, Any]:
        """Where the can landed, was at T, rests, and which of them was scored."""
        flight = self.landing_time - self.release_time
        resting = cast(ThrowingPhysics, physics).can_state_position()
        final = self.final_position(physics)
        return {
            "final_position": final.tolist(),
            "final_rule": "at T" if np.array_equal(final, self.position_at_T) else "resting",
            "landing_position": self.landing_position.tolist(),
            "position_at_T": self.position_at_T.tolist(),
            "resting_position": resting.tolist(),
            "goal": self.goal.tolist(),
            "mode": "thrown" if not flight <= FLIGHT_THRESHOLD else "placed",
            "landing_time": self.landing_time,
            "flight_time": flight,
            "can_at_rest": self.at_rest(physics),
            "is_success": bool(self.task_cost(physics) < 0.05),
        }

    record_columns = (*Task.record_columns, *CAN_COLUMNS)

    def record(self, physics: Physics) -> NDArray[np.float64]:
        """Robot state and the can's position."""
        row = self.robot_record(physics, 3)
        row[11:] = cast(ThrowingPhysics, physics).can_position()
        return row


class _ThrowingMonitor:
    """The end and cost of rolled-out throwing episodes (the sequential episode's rules)."""

    def __init__(self, model: mujoco.MjModel, goals: NDArray[np.float64], task: ThrowingTask):
        n = len(goals)
        joint = model.joint(CAN)
        time_size = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_TIME)
        self._qpos = time_size + int(joint.qposadr[0])
        self._qvel = time_size + model.nq + int(joint.dofadr[0])
        self._goals = np.asarray(goals, dtype=np.float64)
        self._duration = task.episode_duration
        self._released = np.zeros(n, dtype=bool)
        self._rest_since = np.full(n, np.nan)
        self._at_T = np.full((n, 3), np.nan)
        self._costs = np.full(n, np.nan)

    def update(self, rows: NDArray[np.intp], states: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Release, then watch for rest; score the episodes that ended (see Task)."""
        time = states[:, 0]
        position = states[:, self._qpos : self._qpos + 3]
        crossing = (time >= MOVEMENT_DURATION - 1e-9) & np.isnan(self._at_T[rows, 0])
        self._at_T[rows[crossing]] = position[crossing]
        released = self._released[rows]
        newly = ~released & (time >= RELEASE_TIME - 1e-9)
        # As after_period: the period of the release watches nothing else.
        watching = released
        velocity = states[:, self._qvel : self._qvel + 6]
        since = rest_since_after(self._rest_since[rows], time, velocity, position[:, 2])
        self._rest_since[rows] = np.where(watching, since, self._rest_since[rows])
        self._released[rows] = released | newly
        ended = (time >= MOVEMENT_DURATION - 1e-9) & rested(
            self._released[rows], self._rest_since[rows], time
        )
        ended |= time >= self._duration - 1e-9
        final = final_position(self._at_T[rows], position)
        distance = np.hypot(*(final[..., :2] - self._goals[rows]).T)
        self._costs[rows] = np.where(ended, distance, self._costs[rows])
        return ended

    def costs(self) -> NDArray[np.float64]:
        """Distances (m) of the resting cans from their goals."""
        return self._costs.copy()


def final_position(at_T: NDArray[np.float64], resting: NDArray[np.float64]) -> NDArray[np.float64]:
    """The scored position(s): ``at_T`` where within :data:`AT_T_MATCH` of ``resting``.

    ``at_T`` and ``resting`` are (3,) or (n, 3); an unrecorded ``at_T`` (NaN) scores the
    resting position.
    """
    gap = np.linalg.norm(at_T - resting, axis=-1)
    close = np.nan_to_num(gap, nan=np.inf) < AT_T_MATCH
    return np.where(close[..., None], at_T, resting)


def can_rests(velocity: NDArray[np.float64], height: float) -> bool:
    """Whether one can rests: :func:`rest_since_after`'s rule for a single can, in floats.

    ``velocity`` (6,) is its linear and angular velocity, ``height`` its centre's height
    (m). The same arithmetic in the same order as the array form (a test checks that both
    decide alike), without numpy's cost per call: the single env's step runs it.
    """
    vx, vy, vz, wx, wy, wz = velocity.tolist()
    speed = math.sqrt(vx * vx + vy * vy + vz * vz)
    angular = math.sqrt(wx * wx + wy * wy + wz * wz)
    stable = min(abs(height - CAN_HALF_HEIGHT), abs(height - CAN_RADIUS)) < POSE_TOLERANCE
    return speed < REST_SPEED and angular < REST_ANGULAR_SPEED and stable


def rest_since_after(
    rest_since: NDArray[np.float64],
    time: float | NDArray[np.float64],
    velocity: NDArray[np.float64],
    height: NDArray[np.float64],
) -> NDArray[np.float64]:
    """Since when each can rests (NaN: it moves), updated with its state at ``time``.

    ``velocity`` (n, 6) is the can's linear and angular velocity, ``height`` (n,) its
    centre's height; it rests below :data:`REST_SPEED` and :data:`REST_ANGULAR_SPEED`
    in a stable pose (:data:`POSE_TOLERANCE`). Shared by the vector env's step and the
    threaded evaluation; the single env's :meth:`ThrowingTask.after_period` runs
    :func:`can_rests`, the same rule for one can.
    """
    speed = np.sqrt(np.sum(velocity[:, :3] ** 2, axis=1))
    angular = np.sqrt(np.sum(velocity[:, 3:] ** 2, axis=1))
    stable = (
        np.minimum(np.abs(height - CAN_HALF_HEIGHT), np.abs(height - CAN_RADIUS)) < POSE_TOLERANCE
    )
    resting = (speed < REST_SPEED) & (angular < REST_ANGULAR_SPEED) & stable
    return np.where(resting, np.where(np.isnan(rest_since), time, rest_since), np.nan)


def rested(
    released: NDArray[np.bool_], rest_since: NDArray[np.float64], time: float | NDArray[np.float64]
) -> NDArray[np.bool_]:
    """Whether each released can has rested for :data:`REST_DURATION` at ``time``."""
    with np.errstate(invalid="ignore"):
        return released & ~np.isnan(rest_since) & (time - rest_since >= REST_DURATION - 1e-9)


def evaluation_goals(n_per_side: int = 5) -> NDArray[np.float64]:
    """The thesis's evaluation grid: ``n x n`` goals evenly spread over G (corners included)."""
    return ContextBox(GOAL_LOW, GOAL_HIGH).grid(n_per_side)


#: Joint gains of the throwing task: stiffer than Franka's joint-impedance example so
#: that the recorded joint angles follow the commanded ones closely at throwing speeds.
_SETTINGS = ControllerSettings(
    joint_stiffness=np.array([1500.0, 1500.0, 1500.0, 1500.0, 600.0, 400.0, 100.0]),
    joint_damping=np.array([80.0, 80.0, 80.0, 80.0, 30.0, 25.0, 10.0]),
)
#: Centre and half range of every joint (rad): the step-based action's scale.
_JOINT_CENTRE = JOINT_LIMITS.mean(axis=1)
_JOINT_HALF_RANGE = np.diff(JOINT_LIMITS, axis=1)[:, 0] / 2

# ------------------------------------------------------------------ the vector env's step


class ThrowingBatch:
    """Step-based control periods of many throwing worlds at once.

    :meth:`ThrowingTask.period_batch`: for the worlds of an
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

    def __init__(self, worlds: Sequence[Any]) -> None:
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
        physics = cast(ThrowingPhysics, first.physics)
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
        self, rows: NDArray[np.intp], actions: NDArray[np.float64], stepper: Any
    ) -> tuple[
        NDArray[np.float32],
        NDArray[np.float64],
        NDArray[np.bool_],
        NDArray[np.bool_],
        list[dict[str, Any]],
    ]:
        """One control period of ``worlds[rows]`` with ``actions`` (len(rows), 7)."""
        worlds = [self.worlds[i] for i in rows]
        tasks = [cast(ThrowingTask, world.task) for world in worlds]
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
        target = _JOINT_CENTRE + _JOINT_HALF_RANGE * clipped
        limit = VELOCITY_LIMITS * span
        command = begin + np.clip(target - begin, -limit, limit)
        middle = (t0 + self._dt * (self._steps - 1) / 2)[:, None]
        step = command - begin
        position = begin + ((middle - t0[:, None]) / span) * step
        velocity = step / span
        feedforward = np.zeros_like(position)
        moving = np.any(velocity != 0.0, axis=1)
        zero = np.zeros(7)
        for row in np.flatnonzero(moving):
            feedforward[row] = feedforward_of(worlds[row].physics)(
                position[row], velocity[row], zero
            )
        ctrl = servo_ctrl(self._robot, position, velocity, feedforward)
        arm_q, arm_u = self._arm_q, self._arm_u
        squared = np.empty(n)
        for k, (task, data) in enumerate(zip(tasks, datas, strict=True)):
            task._command = command[k]
            error = position[k] - data.qpos[arm_q]
            squared[k] = float(error @ error)
            data.ctrl[arm_u] = ctrl[k]
        checked = stepper.step(worlds, self._steps)
        # The end of track() and the period's bookkeeping (a world the rollout stepped
        # and checked raised no warning and is finite: its stability is known).
        unstable: dict[int, str] = {}
        for k, world in enumerate(worlds):
            reason = None if checked[k] else world.physics.unstable_reason()
            if reason is not None:
                unstable[k] = reason
                continue
            mujoco.mj_kinematics(world.model, world.data)
            mujoco.mj_comPos(world.model, world.data)
            world._tracked = (
                ServoSchedule(t0[k], self._steps, self._steps * self._dt, ctrl[k : k + 1],
                              position[k : k + 1], None),
                float(datas[k].time),
            )  # fmt: skip
            world._setpoint = None
        stable = np.setdiff1d(np.arange(n), list(unstable))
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
        for k, reason in unstable.items():
            outcome = TrackingOutcome(reason, self._steps, np.nan)
            obs, rewards[k], terminated[k], truncated[k], infos[k] = worlds[k].finish_period(
                outcome
            )
            observations[k] = obs
        return observations, rewards, terminated, truncated, infos

    def _after_period(self, worlds: list[Any], tasks: list[ThrowingTask]) -> None:
        """:meth:`ThrowingTask.after_period` of every world, the rest test batched."""
        watching = [
            k
            for k, (world, task) in enumerate(zip(worlds, tasks, strict=True))
            if task._release_and_landing(cast(ThrowingPhysics, world.physics))
        ]
        if not watching:
            return
        qpos, dof = self._can_qpos, self._can_dof
        times = np.array([worlds[k].data.time for k in watching])
        velocity = np.stack([worlds[k].data.qvel[dof : dof + 6] for k in watching])
        height = np.array([worlds[k].data.qpos[qpos + 2] for k in watching])
        since = np.array([tasks[k]._rest_since for k in watching])
        since = rest_since_after(since, times, velocity, height)
        for j, k in enumerate(watching):
            tasks[k]._rest_since = float(since[j])

    def _finish(
        self,
        worlds: list[Any],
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
            row[22] = data.time / MOVEMENT_DURATION
            row[23] = float(task.released)
            xy[k] = data.xpos[body, :2]
        finite = np.all(np.isfinite(raw), axis=1)
        goals = raw[:, 20:22]
        distance = np.hypot(xy[:, 0] - goals[:, 0], xy[:, 1] - goals[:, 1])
        released = np.array([task.released for task in tasks])
        since = np.array([task._rest_since for task in tasks])
        now = np.array([world.data.time for world in worlds])
        resting = rested(released, since, now)
        # LfdEnv._observation's clip, of every world at once (its rows are the worlds').
        clipped = np.minimum(np.maximum(raw, self._obs_low), self._obs_high).astype(self._obs_dtype)
        for k, (world, task) in enumerate(zip(worlds, tasks, strict=True)):
            i = rows[k]
            if finite[k]:
                observation = clipped[k]
            else:
                last = world._last_obs
                observation = last if last is not None else np.zeros(self._n_obs, self._obs_dtype)
            world._last_obs = observation
            observations[i] = observation
            progress = task._previous_distance - float(distance[k])
            task._previous_distance = float(distance[k])
            rewards[i] = progress
            time = float(now[k])
            term = bool(time >= MOVEMENT_DURATION - 1e-9 and resting[k])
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
