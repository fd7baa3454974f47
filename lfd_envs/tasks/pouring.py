"""Pouring world of thesis chapter 4 (Section 4.6.1): rigid balls from a pitcher into a mug.

The Panda holds a square pitcher filled with up to 100 rigid balls standing for liquid
and pours them into a mug standing on a stand. A full mug holds 50 balls.

Holding: the pitcher is a rigid part of the hand (a child body: a weld, not a grasp
with friction), placed at the grasp height of the context.

Physics choices (each lever measured against MuJoCo's defaults by
``scripts/bench_pouring_physics.py``): frictionless ball contacts (``condim`` 1, a
liquid has little friction), balls with three slide joints instead of a free joint
(frictionless spheres never spin, so this loses nothing and halves the degrees of
freedom), balls of 1 cm radius, a 4 ms time step, the CG solver at 10 iterations,
and contact bits so that balls touch only each other, the containers and the stand
(never the robot). Balls not used by a context are parked out of the scene without
contacts and with gravity compensation. The pitcher has a lid with a spout notch
narrower than the mug, so that the stream goes into it; at reset the balls are
poured in and settled (see :meth:`PouringTask._settled_balls`).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from lfd_envs.controllers import ImpedanceGains, solve_ik
from lfd_envs.physics import Physics, mat_to_quat
from lfd_envs.records import TCP_POSITION_COLUMNS, TCP_QUAT_COLUMNS, Trajectory
from lfd_envs.reference import Reference, Setpoints
from lfd_envs.robot import JOINT_LIMITS, panda
from lfd_envs.robot.panda import PandaHandles
from lfd_envs.task import Task
from lfd_envs.tracking import ControllerSettings

BALL_RADIUS = 0.01  # (m)
BALL_MASS = 0.004  # (kg), a 1 cm sphere of water
MAX_BALLS = 100  # a full pitcher
MUG_FULL = 50  # balls in a full mug
#: Pitcher: inner half-width (m), inner height (m), wall thickness (m).
PITCHER_HALF_WIDTH = 0.042
PITCHER_HEIGHT = 0.15
WALL = 0.008
#: Where the pouring edge starts for 1D and 2D (world, m); the mug stands below it.
PIVOT_START = np.array([0.45, 0.05, 0.40])
#: Mug: inner radius and inner height (m); 12 wall segments and an 8 mm bottom. A "full"
#: mug holds 50 balls, filled below its brim (about 60 fit to the brim, measured).
MUG_RADIUS = 0.040
MUG_HEIGHT = 0.075
MUG_BOTTOM = 0.008
#: The pouring edge is PIVOT_INSIDE inside the mug's near rim (negative: outside) and
#: PIVOT_ABOVE above it; the stream leaves the spout toward the mug.
PIVOT_INSIDE = -0.01  # (m): just outside the rim, so the upright pitcher clears the mug
PIVOT_ABOVE = 0.03  # (m)
MUG_CENTRE = np.array([PIVOT_START[0] - MUG_RADIUS + PIVOT_INSIDE, PIVOT_START[1]])
STAND_HEIGHT = float(PIVOT_START[2] - PIVOT_ABOVE - MUG_HEIGHT - MUG_BOTTOM)  # (m) top of the stand
STAND_HALF_SIZE = np.array([MUG_RADIUS + WALL + 0.002, 0.08])
#: The 3D start: one hand pose for every grasp, the pitcher 10 cm beside the mug.
START_OFFSET_3D = np.array([0.10, 0.0, 0.0])
MAX_TILT = 2.8  # (rad) the pitcher's largest tilt
MAX_TILT_RATE = 1.5  # (rad/s) of step-based actions
MOVEMENT_DURATION = 6.0  # (s)
SETTLE_DURATION = 1.0  # (s) after the movement, before the balls are counted
#: Default grasp height (fraction of the pitcher's height from its base) for 1D and 2D.
DEFAULT_GRASP = 0.5

# Contact bits: world 1 (robot and world), robot 2, balls 4, pitcher 8 (balls only).
BALL_CONTYPE = 4
BALL_CONAFFINITY = 1 | 4 | 8
PITCHER_CONTYPE = 8
PITCHER_CONAFFINITY = 4

#: Pitcher axes (lateral, spout, up) in the hand frame (columns). While pouring the tool
#: points along world -y with its x axis down: a side grasp with the tool pointing
#: forward leaves the Panda at its joint limits, this one keeps about 0.8 rad of
#: margin over the whole pouring arc (measured with the IK).
PITCHER_IN_HAND = np.array([[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]])
#: World orientation of the upright pitcher: lateral = +y, spout toward the robot (-x).
PITCHER_UPRIGHT = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
#: The lid's spout notch at the pouring edge: width (lateral) and depth (m).
SPOUT_WIDTH = 0.05
SPOUT_DEPTH = 0.045
#: The pouring edge in the pitcher frame (origin at the inner bottom centre).
PIVOT_IN_PITCHER = np.array([0.0, PITCHER_HALF_WIDTH + WALL, PITCHER_HEIGHT])

TILT_COLUMN = "tilt"
POSE_COLUMNS: tuple[str, ...] = ("pivot_x", "pivot_y", "pivot_z", "roll", "pitch", "yaw")


def rotation_y(angle: float) -> NDArray[np.float64]:
    """Rotation matrix about world y."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def euler_to_matrix(roll: float, pitch: float, yaw: float) -> NDArray[np.float64]:
    """``Rz(yaw) Ry(pitch) Rx(roll)`` (extrinsic x-y-z angles, rad)."""
    cr, sr, cp, sp, cy, sy = (
        np.cos(roll),
        np.sin(roll),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(yaw),
        np.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def matrix_to_euler(matrix: ArrayLike) -> NDArray[np.float64]:
    """Inverse of :func:`euler_to_matrix` (pitch in (-pi/2, pi/2)): (roll, pitch, yaw)."""
    r = np.asarray(matrix, dtype=np.float64)
    pitch = np.arcsin(np.clip(-r[2, 0], -1.0, 1.0))
    return np.array([np.arctan2(r[2, 1], r[2, 2]), pitch, np.arctan2(r[1, 0], r[0, 0])])


def tilt_pose(tilt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Pouring-edge position and pitcher world rotation for a tilt (rad).

    The pouring edge stays at :data:`PIVOT_START`; the pitcher turns about the world
    y axis so that its spout (world -x) goes down: ``R = Ry(-tilt) R_upright``.
    """
    return PIVOT_START.copy(), rotation_y(-tilt) @ PITCHER_UPRIGHT


def measured_tilt(rotation: ArrayLike) -> float:
    """Tilt (rad) of a pitcher world rotation: the angle of its up axis toward the spout."""
    up = np.asarray(rotation, dtype=np.float64)[:, 2]
    return float(np.arctan2(-up[0], up[2]))


@dataclass(frozen=True)
class PouringPhysics:
    """Simulation settings of the balls (defaults: the measured choice, see the module docstring).

    ``scripts/bench_pouring_physics.py`` measures every lever against MuJoCo's defaults.
    """

    ball_joints: str = "slide"  # "slide" (3 translations) or "free"
    condim: int = 1  # 1: frictionless ball contacts; 3: with friction
    friction: float = 0.3  # used when condim > 1
    solver: str = "CG"  # "CG", "Newton" or "PGS"
    iterations: int = 10
    timestep: float = 0.004  # (s)
    #: (N s/m) linear drag on each ball (slide joints only). Off: measured, a drag of
    #: 0.04 (0.1 s for a 4 g ball) made the flow trickle on after a tilt back.
    drag: float = 0.0

    def __post_init__(self) -> None:
        if self.ball_joints not in ("slide", "free"):
            raise ValueError(f"ball_joints must be 'slide' or 'free', found {self.ball_joints!r}")
        if self.solver.upper() not in ("CG", "NEWTON", "PGS"):
            raise ValueError(f"solver must be 'CG', 'Newton' or 'PGS', found {self.solver!r}")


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


class PouringTask(Task):
    """Pour balls from a held pitcher into a mug.

    ## Scene
    A square pitcher (inner 8.4 x 8.4 x 15 cm) rigidly held by the hand, with up to 100
    balls of 1 cm radius; a mug (12-segment ring, inner radius 4 cm, height 6.6 cm:
    about 50 balls) on a stand 20 cm high in front of the robot.

    ## Context
    * 1D (``lfd/PandaPouring1D-v0``): pitcher fill ``c`` in [0.05, 1] (``round(100 c)``
      balls); target: a full mug (50 balls).
    * 2D: (pitcher fill, desired mug fill), both in [0.05, 1]; target
      ``round(50 * mug fill)``.
    * 3D: adds the grasp height in [0, 1] (fraction of the pitcher's height from its
      base at which the hand holds it); the hand starts from the same pose, so the
      pitcher does not.

    ## Movement (``execute``)
    1D/2D: column ``tilt`` (rad), the pitcher's tilt about its pouring edge, which
    stays above the mug. 3D: the 6-D pitcher pose ``pivot_x, pivot_y, pivot_z`` (m, the
    pouring edge) and ``roll, pitch, yaw`` (rad, extrinsic x-y-z of the pitcher frame,
    upright = 0; pouring is a negative pitch, about world y). Time stamps from 0; the movement lasts
    6 s, then the last pose is held for 1 s before the balls are counted. The robot
    realises it with the Cartesian impedance controller.

    ## Action Space
    1D/2D: ``Box(-1, 1, (1,))``, the next tilt target ``(a + 1) / 2 * 2.4`` rad, reached
    at most at 1.5 rad/s. 3D: ``Box(-1, 1, (6,))``, the next pitcher pose target within
    +-0.15 m of the start and angles within +-2.4 rad, at most 0.3 m/s and 1.5 rad/s.

    ## Observation Space
    ``Box(float32)``: pitcher pivot position (3) and Euler angles (3), pivot velocity
    (3), joint angles (7), balls in the mug / 50, left in the pitcher / 100, spilled /
    100, target / 50, and the context (1, 2 or 3 values).

    ## Rewards
    ``progress``: the decrease of ``|balls in mug - target| / 50`` during the step, so
    the return is ``(target - task_cost) / 50``.

    ## Episode End
    Truncated after 7 s. Task cost: ``|balls in mug - target|`` (the thesis's l2 norm on
    the count). ``info``: ``balls_in_mug``, ``balls_spilled``, ``balls_left``,
    ``target``, ``balls_lost`` (outside the world, always 0 in a sound simulation).

    ## Version History
    * v0: initial version.
    """

    physics_dt = 0.004  # (s) default; see PouringPhysics
    control_dt = 0.04
    episode_duration = MOVEMENT_DURATION + SETTLE_DURATION
    controller = "task"
    worst_cost = float(MUG_FULL)

    def __init__(self, context_dims: int = 1, *, physics: PouringPhysics | None = None) -> None:
        if context_dims not in CONFIGS:
            raise ValueError(f"context_dims must be 1, 2 or 3, found {context_dims}")
        self.config = CONFIGS[context_dims]
        self.ball_physics = PouringPhysics() if physics is None else physics
        self.physics_dt = self.ball_physics.timestep
        self.name = self.config.name
        # The impedance terms are refreshed every second step (8 ms): the pour is slow
        # and this saves a fifth of the wall time (scripts/bench_pouring_physics.py).
        self._settings = ControllerSettings(
            impedance=ImpedanceGains(
                stiffness=np.array([2000.0, 2000.0, 2000.0, 200.0, 200.0, 200.0])
            ),
            dynamics_period=2,
        )
        self.grasp = DEFAULT_GRASP
        self.n_balls = 0
        self.target = MUG_FULL
        self._command = np.zeros(6)
        self._previous_error = 0.0
        self._context_values = np.zeros(self.config.context_dims)
        self._start_q: NDArray[np.float64] | None = None
        self._settle_cache: dict[int, NDArray[np.float64]] = {}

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

    @property
    def movement_columns(self) -> tuple[str, ...]:  # noqa: D102
        return POSE_COLUMNS if self.config.six_dof else (TILT_COLUMN,)

    # ------------------------------------------------------------------- scene
    def build_scene(self, spec: mujoco.MjSpec, robot: PandaHandles) -> None:
        """Stand, mug, pitcher (part of the hand) and the balls; solver settings."""
        options = self.ball_physics
        spec.option.solver = getattr(mujoco.mjtSolver, f"mjSOL_{options.solver.upper()}")
        spec.option.iterations = options.iterations
        world = {"contype": panda.WORLD_CONTYPE, "conaffinity": panda.WORLD_CONAFFINITY}
        stand = spec.worldbody.add_body(name="stand", pos=[*MUG_CENTRE, STAND_HEIGHT / 2])
        stand.add_geom(
            name="stand",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[*STAND_HALF_SIZE, STAND_HEIGHT / 2],
            rgba=[0.55, 0.42, 0.3, 1.0],
            **world,
        )
        mug = spec.worldbody.add_body(name="mug", pos=[*MUG_CENTRE, STAND_HEIGHT])
        mug.add_geom(
            name="mug_bottom",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[MUG_RADIUS + WALL, 0.004, 0.0],
            pos=[0.0, 0.0, 0.004],
            rgba=[0.9, 0.3, 0.25, 1.0],
            **world,
        )
        segments = 12
        half_chord = (MUG_RADIUS + WALL) * np.tan(np.pi / segments)
        for k in range(segments):
            angle = 2 * np.pi * k / segments
            mug.add_geom(
                name=f"mug_wall{k}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[WALL / 2, half_chord, MUG_HEIGHT / 2],
                pos=[
                    (MUG_RADIUS + WALL / 2) * np.cos(angle),
                    (MUG_RADIUS + WALL / 2) * np.sin(angle),
                    0.008 + MUG_HEIGHT / 2,
                ],
                quat=[np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)],
                rgba=[0.9, 0.3, 0.25, 1.0],
                **world,
            )
        hand = spec.body(robot.hand)
        pitcher = hand.add_body(name="pitcher", pos=list(self._pitcher_in_hand(DEFAULT_GRASP)))
        pitcher.quat = list(mat_to_quat(PITCHER_IN_HAND))
        pitcher.mass = 0.35
        pitcher.ipos = [0.0, 0.0, PITCHER_HEIGHT / 2]
        pitcher.inertia = [1.0e-3, 1.0e-3, 6.0e-4]
        pitcher.explicitinertial = True
        a, h, t = PITCHER_HALF_WIDTH, PITCHER_HEIGHT, WALL
        glass = {
            "contype": PITCHER_CONTYPE,
            "conaffinity": PITCHER_CONAFFINITY,
            "rgba": [0.75, 0.85, 1.0, 0.45],
        }
        walls = [
            ([a + t, a + t, t / 2], [0.0, 0.0, -t / 2]),
            ([t / 2, a + t, h / 2], [a + t / 2, 0.0, h / 2]),
            ([t / 2, a + t, h / 2], [-(a + t / 2), 0.0, h / 2]),
            ([a, t / 2, h / 2], [0.0, a + t / 2, h / 2]),
            ([a, t / 2, h / 2], [0.0, -(a + t / 2), h / 2]),
        ]
        # A lid with a spout notch (SPOUT_WIDTH wide, SPOUT_DEPTH deep) at the pouring
        # edge: the stream is narrower than the mug, as with a real pitcher's spout.
        back = (2 * a - SPOUT_DEPTH) / 2
        side = (a - SPOUT_WIDTH / 2) / 2
        walls += [
            ([a, back, t / 2], [0.0, -a + back, h + t / 2]),
            ([side, SPOUT_DEPTH / 2, t / 2], [a - side, a - SPOUT_DEPTH / 2, h + t / 2]),
            ([side, SPOUT_DEPTH / 2, t / 2], [-(a - side), a - SPOUT_DEPTH / 2, h + t / 2]),
        ]
        for k, (size, pos) in enumerate(walls):
            name = f"pitcher_wall{k}" if k < 5 else f"pitcher_lid{k - 5}"
            pitcher.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=size, pos=pos, **glass)
        # A funnel above the open pitcher, solid only while the balls are poured in at reset.
        funnel = [
            ([t / 2, a + t, h / 2], [a + t / 2, 0.0, 1.5 * h]),
            ([t / 2, a + t, h / 2], [-(a + t / 2), 0.0, 1.5 * h]),
            ([a, t / 2, h / 2], [0.0, a + t / 2, 1.5 * h]),
            ([a, t / 2, h / 2], [0.0, -(a + t / 2), 1.5 * h]),
        ]
        for k, (size, pos) in enumerate(funnel):
            pitcher.add_geom(
                name=f"pitcher_funnel{k}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=size,
                pos=pos,
                contype=0,
                conaffinity=0,
                group=3,
                rgba=[0.0, 0.0, 0.0, 0.0],
            )
        pitcher.add_site(name="pivot", pos=list(PIVOT_IN_PITCHER), size=[0.004, 0, 0])
        for i in range(MAX_BALLS):
            ball = spec.worldbody.add_body(name=f"ball{i}", pos=list(self._parking(i)))
            if options.ball_joints == "free":
                ball.add_freejoint()
            else:
                for axis in ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]):
                    ball.add_joint(
                        type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis, damping=options.drag
                    )
            ball.add_geom(
                name=f"ball{i}",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[BALL_RADIUS, 0.0, 0.0],
                mass=BALL_MASS,
                condim=options.condim,
                friction=[options.friction, 0.005, 0.0001],
                contype=BALL_CONTYPE,
                conaffinity=BALL_CONAFFINITY,
                rgba=[0.2, 0.45, 0.95, 1.0],
            )
        spec.worldbody.add_camera(
            name="pour_view", pos=[1.0, -0.45, 0.55], xyaxes=[0.42, 0.91, 0.0, -0.3, 0.14, 0.94]
        )

    @staticmethod
    def _pitcher_in_hand(grasp: float) -> NDArray[np.float64]:
        """Pitcher frame origin in the hand frame for a grasp height (fraction from the base).

        The pads hold the pitcher's near wall at the tcp; its base is ``grasp * H``
        below the grasp point (hand x points down while pouring).
        """
        return np.array([grasp * PITCHER_HEIGHT, 0.0, panda.TCP_OFFSET + PITCHER_HALF_WIDTH + WALL])

    @staticmethod
    def _parking(index: int) -> NDArray[np.float64]:
        return np.array([-1.0 - 0.03 * (index % 10), -1.0 - 0.03 * (index // 10), 0.5])

    # --------------------------------------------------------------- geometry
    def _hand_from_pitcher(
        self, pivot: NDArray[np.float64], rotation: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Tcp position and rotation that put the pouring edge at ``pivot`` with ``rotation``."""
        # World pitcher rotation = R_hand @ PITCHER_IN_HAND, so R_hand = R P^T.
        hand_rotation = rotation @ PITCHER_IN_HAND.T
        pitcher_origin_in_hand = self._pitcher_in_hand(self.grasp)
        pivot_in_hand = pitcher_origin_in_hand + PITCHER_IN_HAND @ PIVOT_IN_PITCHER
        tcp_in_hand = np.array([0.0, 0.0, panda.TCP_OFFSET])
        hand_origin = pivot - hand_rotation @ pivot_in_hand
        return hand_origin + hand_rotation @ tcp_in_hand, hand_rotation

    def pitcher_pose(self, physics: Physics) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Measured pouring-edge position (3,) and pitcher rotation (3, 3)."""
        return physics.site_pos(self._pivot_site), physics.data.xmat[self._pitcher].reshape(
            3, 3
        ).copy()

    def _movement_to_tcp(self, movement: NDArray[np.float64]) -> NDArray[np.float64]:
        """Rows of movement values -> rows of (tcp position, tcp quaternion)."""
        rows = []
        for values in np.atleast_2d(movement):
            if self.config.six_dof:
                pivot, rotation = values[:3], euler_to_matrix(*values[3:]) @ PITCHER_UPRIGHT
            else:
                pivot, rotation = tilt_pose(float(values[0]))
            position, hand_rotation = self._hand_from_pitcher(pivot, rotation)
            rows.append(np.concatenate([position, mat_to_quat(hand_rotation)]))
        quats = np.array(rows)[:, 3:]
        for k in range(1, len(quats)):  # one hemisphere, so that interpolation is short
            if quats[k] @ quats[k - 1] < 0:
                quats[k] = -quats[k]
        out = np.array(rows)
        out[:, 3:] = quats
        return out

    def start_movement(self) -> NDArray[np.float64]:
        """Movement values of the starting pose (the hand's fixed start for this grasp)."""
        if not self.config.six_dof:
            return np.zeros(1)
        pivot, rotation = self._start_pitcher_pose()
        return np.concatenate([pivot, matrix_to_euler(rotation @ PITCHER_UPRIGHT.T)])

    def start_hand_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The common start pose of the tcp (position, rotation) for every context.

        1D/2D: the pitcher upright with its pouring edge at :data:`PIVOT_START`, held at
        the default grasp; 3D: the same hand pose moved by :data:`START_OFFSET_3D`, so the
        pitcher starts beside the mug whatever the grasp.
        """
        grasp, self.grasp = self.grasp, DEFAULT_GRASP
        tcp, hand_rotation = self._hand_from_pitcher(*tilt_pose(0.0))
        self.grasp = grasp
        if self.config.six_dof:
            tcp = tcp + START_OFFSET_3D
        return tcp, hand_rotation

    def _start_pitcher_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Pitcher pose (pouring edge, rotation) when the hand is at the start pose."""
        grasp = self.grasp
        tcp, hand_rotation = self.start_hand_pose()
        hand_origin = tcp - hand_rotation @ np.array([0.0, 0.0, panda.TCP_OFFSET])
        rotation = hand_rotation @ PITCHER_IN_HAND
        pivot = hand_origin + hand_rotation @ (
            self._pitcher_in_hand(grasp) + PITCHER_IN_HAND @ PIVOT_IN_PITCHER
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
        if options:
            raise ValueError(f"unknown reset options {sorted(options)} for {self.name}")
        model = physics.model
        self._pitcher = model.body("pitcher").id
        self._pivot_site = model.site("pivot").id
        self._ball_geoms = np.array([model.geom(f"ball{i}").id for i in range(MAX_BALLS)])
        self._ball_bodies = np.array([model.body(f"ball{i}").id for i in range(MAX_BALLS)])
        self._ball_joint = np.array([model.body_jntadr[b] for b in self._ball_bodies])
        self.n_balls = int(round(MAX_BALLS * context[0]))
        self.target = (
            int(round(MUG_FULL * context[1])) if self.config.context_dims >= 2 else MUG_FULL
        )
        self.grasp = float(context[2]) if self.config.context_dims >= 3 else DEFAULT_GRASP
        self._context_values = np.array(context, dtype=np.float64)
        model.body_pos[self._pitcher] = self._pitcher_in_hand(self.grasp)
        physics.set_arm_qpos(self._start_configuration(model))
        physics.set_gripper(0.0)
        active = np.arange(MAX_BALLS) < self.n_balls
        model.geom_contype[self._ball_geoms] = np.where(active, BALL_CONTYPE, 0)
        model.geom_conaffinity[self._ball_geoms] = np.where(active, BALL_CONAFFINITY, 0)
        model.body_gravcomp[self._ball_bodies] = np.where(active, 0.0, 1.0)
        physics.forward()
        local = self._settled_balls(physics, self.n_balls)
        origin = physics.data.xpos[self._pitcher]
        rotation = physics.data.xmat[self._pitcher].reshape(3, 3)
        for i in range(MAX_BALLS):
            position = origin + rotation @ local[i] if i < self.n_balls else self._parking(i)
            self._place_ball(model, physics.data, i, position)
        physics.forward()
        self._command = self.start_movement()
        self._previous_error = float(abs(0 - self.target))
        self._base_pose = self.start_movement()

    def _place_ball(
        self, model: mujoco.MjModel, data: mujoco.MjData, index: int, position: ArrayLike
    ) -> None:
        """Put ball ``index`` at a world position, at rest (slide or free joints)."""
        joint = self._ball_joint[index]
        address = model.jnt_qposadr[joint]
        dof = model.jnt_dofadr[joint]
        if model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_FREE:
            data.qpos[address : address + 3] = position
            data.qpos[address + 3 : address + 7] = [1.0, 0.0, 0.0, 0.0]
            data.qvel[dof : dof + 6] = 0.0
        else:
            data.qpos[address : address + 3] = (
                np.asarray(position) - model.body_pos[self._ball_bodies[index]]
            )
            data.qvel[dof : dof + 3] = 0.0

    def _settled_balls(self, physics: Physics, n_balls: int) -> NDArray[np.float64]:
        """Positions (pitcher frame) of ``n_balls`` balls settled in the upright pitcher.

        The balls are dropped through the open top (the lid is disabled and a funnel
        above the walls enabled meanwhile) from a fixed jittered column of 3 x 3 per
        layer (seed 0, the same for every episode, so the outcome depends on the context
        and the movement only) and simulated for
        0.6 s on a scratch copy of the state with the arm held still; a square lattice
        of 4 x 4 that exactly fits the pitcher would jam like a crystal and not flow.
        Cached per ball count.
        """
        cached = self._settle_cache.get(n_balls)
        if cached is not None:
            return cached
        model = physics.model
        data = mujoco.MjData(model)
        data.qpos[:] = physics.data.qpos
        mujoco.mj_forward(model, data)
        origin = data.xpos[self._pitcher].copy()
        rotation = data.xmat[self._pitcher].reshape(3, 3).copy()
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
            self._place_ball(model, data, i, origin + rotation @ local)
        held = physics.arm_qpos()
        robot = physics.robot
        lids = [model.geom(f"pitcher_lid{k}").id for k in range(3)]
        funnel = [model.geom(f"pitcher_funnel{k}").id for k in range(4)]
        model.geom_contype[lids] = 0  # the balls are poured in through the open top
        model.geom_conaffinity[lids] = 0
        model.geom_contype[funnel] = PITCHER_CONTYPE
        model.geom_conaffinity[funnel] = PITCHER_CONAFFINITY
        for _ in range(int(0.6 / model.opt.timestep)):
            mujoco.mj_step1(model, data)
            q = data.qpos[robot.arm_qpos]
            data.ctrl[robot.arm_actuators] = (
                data.qfrc_bias[robot.arm_dof] + 400.0 * (held - q) - 40.0 * data.qvel[robot.arm_dof]
            )
            mujoco.mj_step2(model, data)
        model.geom_contype[lids] = PITCHER_CONTYPE
        model.geom_conaffinity[lids] = PITCHER_CONAFFINITY
        model.geom_contype[funnel] = 0
        model.geom_conaffinity[funnel] = 0
        positions = data.xpos[self._ball_bodies[:n_balls]]
        origin = data.xpos[self._pitcher]
        rotation = data.xmat[self._pitcher].reshape(3, 3)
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
        self._settle_cache[n_balls] = local
        return local

    def _start_configuration(self, model: mujoco.MjModel) -> NDArray[np.float64]:
        """Joint angles of the start pose (IK, computed once per task)."""
        if self._start_q is None:
            tcp, hand_rotation = self.start_hand_pose()
            solution = solve_ik(model, tcp, mat_to_quat(hand_rotation), q_init=_POUR_POSTURE)
            if not solution.success:
                raise RuntimeError(f"no IK solution for the pouring start pose {tcp.tolist()}")
            self._start_q = solution.qpos
        return self._start_q.copy()

    def controller_settings(self, physics: Physics) -> ControllerSettings:  # noqa: D102
        return self._settings

    def movement_reference(self, physics: Physics, movement: Trajectory) -> Reference:
        """Convert the tilt (or the 6-D pitcher pose) into tcp poses, splined."""
        missing = [c for c in self.movement_columns if c not in movement.columns]
        if missing:
            raise ValueError(
                f"the movement lacks columns {missing}; {self.name} expects {self.movement_columns}"
            )
        values = movement[list(self.movement_columns)]
        if not self.config.six_dof and (np.any(values < -0.2) or np.any(values > MAX_TILT + 0.2)):
            raise ValueError(f"tilt must stay within [-0.2, {MAX_TILT + 0.2}] rad for {self.name}")
        poses = self._movement_to_tcp(values)
        return Reference(Trajectory(movement.time, poses, TCP_POSITION_COLUMNS + TCP_QUAT_COLUMNS))

    def action_reference(
        self, physics: Physics, action: NDArray[np.float64], start: Setpoints, t0: float, t1: float
    ) -> Reference:
        """Move the command toward the action's target at the rate limits, linearly."""
        dt = t1 - t0
        begin = self._command.copy()
        if self.config.six_dof:
            base = self._base_pose
            target = base + np.concatenate([0.15 * action[:3], MAX_TILT * action[3:]])
            limit = np.concatenate([[0.3 * dt] * 3, [MAX_TILT_RATE * dt] * 3])
        else:
            target = np.array([(action[0] + 1.0) / 2.0 * MAX_TILT])
            limit = np.array([MAX_TILT_RATE * dt])
        self._command = begin + np.clip(target - begin, -limit, limit)
        return self.segment_reference(physics, begin, self._command, t0, t1)

    # ----------------------------------------------------------------- counting
    def ball_positions(self, physics: Physics) -> NDArray[np.float64]:
        """World positions of the balls in play, shape (n_balls, 3)."""
        return physics.data.xpos[self._ball_bodies[: self.n_balls]].copy()

    def count(self, physics: Physics) -> dict[str, int]:
        """Balls in the mug, left in the pitcher, spilled (in neither) and lost.

        The three first categories are computed from their own masks (the in-flight
        balls count as spilled until they land), so that ``in mug + left + spilled``
        equal to the balls in play is a real check of the masks.

        In the mug: centre within the mug's inner radius and between its bottom and
        its rim. In the pitcher: inside its inner box (pitcher frame).
        Lost: outside the world (below the floor, farther than 3 m, or non-finite);
        lost balls also count as spilled.
        """
        positions = self.ball_positions(physics)
        mug_floor = STAND_HEIGHT + MUG_BOTTOM
        radial = np.linalg.norm(positions[:, :2] - MUG_CENTRE, axis=1)
        in_mug = (
            (radial < MUG_RADIUS)
            & (positions[:, 2] > mug_floor)
            & (positions[:, 2] < mug_floor + MUG_HEIGHT)
        )
        origin = physics.data.xpos[self._pitcher]
        rotation = physics.data.xmat[self._pitcher].reshape(3, 3)
        local = (positions - origin) @ rotation
        in_pitcher = (
            (np.abs(local[:, 0]) < PITCHER_HALF_WIDTH)
            & (np.abs(local[:, 1]) < PITCHER_HALF_WIDTH)
            & (local[:, 2] > 0.0)
            & (local[:, 2] < PITCHER_HEIGHT)
        )
        lost = (
            ~np.all(np.isfinite(positions), axis=1)
            | (positions[:, 2] < -0.05)
            | (np.linalg.norm(positions, axis=1) > 3.0)
        )
        left = in_pitcher & ~in_mug
        spilled = ~in_mug & ~in_pitcher
        return {
            "balls_in_mug": int(in_mug.sum()),
            "balls_left": int(left.sum()),
            "balls_spilled": int(spilled.sum()),
            "balls_lost": int(lost.sum()),
        }

    # -------------------------------------------------------------------- loop
    def get_observation(self, physics: Physics) -> NDArray[np.float64]:  # noqa: D102
        pivot, rotation = self.pitcher_pose(physics)
        jac = physics.site_jacobian(self._pivot_site)
        counts = self.count(physics)
        return np.concatenate(
            [
                pivot,
                matrix_to_euler(rotation @ PITCHER_UPRIGHT.T),
                jac[:3] @ physics.arm_qvel(),
                physics.arm_qpos(),
                [
                    counts["balls_in_mug"] / MUG_FULL,
                    counts["balls_left"] / MAX_BALLS,
                    counts["balls_spilled"] / MAX_BALLS,
                    self.target / MUG_FULL,
                ],
                self._context,
            ]
        )

    def get_reward(self, physics: Physics) -> dict[str, float]:
        """Decrease of ``|balls in mug - target| / 50`` during the step."""
        error = float(abs(self.count(physics)["balls_in_mug"] - self.target))
        progress = (self._previous_error - error) / MUG_FULL
        self._previous_error = error
        return {"progress": progress}

    def task_cost(self, physics: Physics) -> float:  # noqa: D102
        return float(abs(self.count(physics)["balls_in_mug"] - self.target))

    def outcome(self, physics: Physics) -> dict[str, Any]:  # noqa: D102
        counts = self.count(physics)
        return {
            **counts,
            "target": self.target,
            "balls_initial": self.n_balls,
            "is_success": bool(abs(counts["balls_in_mug"] - self.target) <= 2),
        }

    def record(self, physics: Physics) -> dict[str, float]:
        """Robot state, the pitcher's tilt and 6-D pose, and the ball counts."""
        row = super().record(physics)
        pivot, rotation = self.pitcher_pose(physics)
        euler = matrix_to_euler(rotation @ PITCHER_UPRIGHT.T)
        row[TILT_COLUMN] = measured_tilt(rotation)
        row.update(zip(POSE_COLUMNS, [*pivot, *euler], strict=True))
        row.update({k: float(v) for k, v in self.count(physics).items()})
        return row

    @property
    def _context(self) -> NDArray[np.float64]:
        return self._context_values


#: IK seed near the pouring start pose (found by a random-restart search).
_POUR_POSTURE = np.array([0.8, 0.47, -0.44, -1.95, -1.15, 1.44, 0.01])
