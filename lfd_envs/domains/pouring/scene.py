"""The pouring scene (thesis Section 4.6.1): its constants, its geometry and its builder.

The Panda holds a square pitcher filled with up to 100 rigid balls standing for liquid
and pours them into a mug standing on a stand. A full mug holds 50 balls.

Holding: the pitcher is a rigid part of the hand (a child body: a weld, not a grasp
with friction), placed at the grasp height of the context.

Physics choices (:class:`BallSettings`; each lever measured against MuJoCo's defaults by
``scripts/bench_pouring_physics.py``): frictionless ball contacts (``condim`` 1, a
liquid has little friction), balls with three slide joints instead of a free joint
(frictionless spheres never spin, so this loses nothing and halves the degrees of
freedom), balls of 1 cm radius, a 4 ms time step, the CG solver at 10 iterations,
and contact bits so that balls touch only each other, the containers and the stand
(never the robot). Balls not used by a context are parked out of the scene without
contacts and with gravity compensation. The pitcher has a lid with a spout notch
narrower than the mug, so that the stream goes into it; at reset the balls are
poured in and settled (:func:`lfd_envs.domains.pouring.task.settled_ball_positions`).
The liquid worlds (v1) build the same scene without the balls, with the liquid's visuals.

Frames: the pitcher frame has its origin at the inner bottom centre, x lateral, y toward
the spout, z up; the pouring edge ("pivot") is the outer top edge of the spout wall.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.robot import panda
from lfd_envs.robot.panda import PandaHandles
from lfd_envs.rotations import mat_to_quat, rotation_y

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
#: (m) height of the stand's top.
STAND_HEIGHT = float(PIVOT_START[2] - PIVOT_ABOVE - MUG_HEIGHT - MUG_BOTTOM)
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


@dataclass(frozen=True)
class BallSettings:
    """How the balls and the solver are simulated (defaults: the measured choice, module docstring).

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


def hand_from_pitcher(
    pivot: NDArray[np.float64], rotation: NDArray[np.float64], grasp: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Tcp position and rotation that put the pouring edge at ``pivot`` with ``rotation``.

    ``grasp`` is the grasp height (fraction of the pitcher's height from its base).
    """
    # World pitcher rotation = R_hand @ PITCHER_IN_HAND, so R_hand = R P^T.
    hand_rotation = rotation @ PITCHER_IN_HAND.T
    pitcher_origin_in_hand = pitcher_in_hand(grasp)
    pivot_in_hand = pitcher_origin_in_hand + PITCHER_IN_HAND @ PIVOT_IN_PITCHER
    tcp_in_hand = np.array([0.0, 0.0, panda.TCP_OFFSET])
    hand_origin = pivot - hand_rotation @ pivot_in_hand
    return hand_origin + hand_rotation @ tcp_in_hand, hand_rotation


def build_scene(
    spec: mujoco.MjSpec, robot: PandaHandles, *, solver: str = "CG", iterations: int = 10
) -> tuple[mujoco.MjsBody, mujoco.MjsBody]:
    """Add the stand, the mug and the pitcher (a part of the hand).

    What the pitcher holds is added by the world: the balls (:func:`add_balls`) or the
    liquid's visuals (:func:`add_liquid_visuals`).

    Parameters
    ----------
    spec : mujoco.MjSpec
        The robot's spec (:func:`lfd_envs.robot.make_panda_spec`).
    robot : PandaHandles
        Its handles (the hand holds the pitcher).
    solver : {"CG", "Newton", "PGS"}, default "CG"
        MuJoCo's constraint solver (the measured choice of :class:`BallSettings`).
    iterations : int, default 10
        Its iterations.

    Returns
    -------
    pitcher, mug : mujoco.MjsBody
        The bodies of the pitcher and of the mug, for what the world adds to them.
    """
    spec.option.solver = getattr(mujoco.mjtSolver, f"mjSOL_{solver.upper()}")
    spec.option.iterations = iterations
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
    pitcher = hand.add_body(name="pitcher", pos=list(pitcher_in_hand(DEFAULT_GRASP)))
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
    return pitcher, mug


def add_balls(spec: mujoco.MjSpec, settings: BallSettings) -> None:
    """Add the :data:`MAX_BALLS` balls, parked (:func:`parking_position`), as ``settings`` say."""
    for i in range(MAX_BALLS):
        ball = spec.worldbody.add_body(name=f"ball{i}", pos=list(parking_position(i)))
        if settings.ball_joints == "free":
            ball.add_freejoint()
        else:
            for axis in ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]):
                ball.add_joint(type=mujoco.mjtJoint.mjJNT_SLIDE, axis=axis, damping=settings.drag)
        ball.add_geom(
            name=f"ball{i}",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[BALL_RADIUS, 0.0, 0.0],
            mass=BALL_MASS,
            condim=settings.condim,
            friction=[settings.friction, 0.005, 0.0001],
            contype=BALL_CONTYPE,
            conaffinity=BALL_CONAFFINITY,
            rgba=[0.2, 0.45, 0.95, 1.0],
        )


#: Names of the liquid's visual geoms (no collisions): the liquid in the pitcher (a box in
#: the pitcher frame), in the mug (a cylinder) and the stream (a capsule in the world).
LIQUID_GEOMS = ("liquid_pitcher", "liquid_mug", "liquid_stream")
LIQUID_RGBA = [0.25, 0.55, 0.95, 0.75]


#: The pitcher's motion sensors of the liquid worlds, in the order their values are read:
#: its frame's origin (world, m), the frame's x, y and z axes (the columns of ``xmat``),
#: and the origin's linear (m/s) and the body's angular (rad/s) world velocity.
PITCHER_MOTION_SENSORS = (
    ("pitcher_pos", mujoco.mjtSensor.mjSENS_FRAMEPOS),
    ("pitcher_xaxis", mujoco.mjtSensor.mjSENS_FRAMEXAXIS),
    ("pitcher_yaxis", mujoco.mjtSensor.mjSENS_FRAMEYAXIS),
    ("pitcher_zaxis", mujoco.mjtSensor.mjSENS_FRAMEZAXIS),
    ("pitcher_linvel", mujoco.mjtSensor.mjSENS_FRAMELINVEL),
    ("pitcher_angvel", mujoco.mjtSensor.mjSENS_FRAMEANGVEL),
)


def add_pitcher_motion_sensors(spec: mujoco.MjSpec, nsample: int) -> None:
    """The pitcher's pose and velocity at each of the last ``nsample`` physics steps.

    Sensors of :data:`PITCHER_MOTION_SENSORS` on the pitcher's body frame (``xbody``: its
    origin, the inner bottom centre, not its centre of mass), each with a history of
    ``nsample`` samples (one control period's physics steps): the liquid reads the
    period's middle row after it (:meth:`PouringPhysics.pitcher_motion_history`).
    """
    for name, kind in PITCHER_MOTION_SENSORS:
        spec.add_sensor(
            name=name,
            type=kind,
            objtype=mujoco.mjtObj.mjOBJ_XBODY,
            objname="pitcher",
            nsample=int(nsample),
        )


def add_liquid_visuals(spec: mujoco.MjSpec, pitcher: Any, mug: Any) -> None:
    """The liquid's three visual geoms; their sizes and poses follow the liquid's state."""
    visual = {"contype": 0, "conaffinity": 0, "group": 1, "rgba": LIQUID_RGBA, "mass": 0.0}
    pitcher.add_geom(
        name=LIQUID_GEOMS[0], type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[PITCHER_HALF_WIDTH, PITCHER_HALF_WIDTH, 1e-4], pos=[0.0, 0.0, 1e-4], **visual,
    )  # fmt: skip
    mug.add_geom(
        name=LIQUID_GEOMS[1], type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[MUG_RADIUS, 1e-4, 0.0], pos=[0.0, 0.0, MUG_BOTTOM + 1e-4], **visual,
    )  # fmt: skip
    spec.worldbody.add_geom(
        name=LIQUID_GEOMS[2], type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        size=[0.004, 1e-4, 0.0], pos=[0.0, 0.0, -1.0], **visual,
    )  # fmt: skip


def pitcher_in_hand(grasp: float) -> NDArray[np.float64]:
    """Pitcher frame origin in the hand frame for a grasp height (fraction from the base).

    The pads hold the pitcher's near wall at the tcp; its base is ``grasp * H``
    below the grasp point (hand x points down while pouring).
    """
    return np.array([grasp * PITCHER_HEIGHT, 0.0, panda.TCP_OFFSET + PITCHER_HALF_WIDTH + WALL])


def parking_position(index: int) -> NDArray[np.float64]:
    """Where unused ball ``index`` waits, out of the scene (m, world)."""
    return np.array([-1.0 - 0.03 * (index % 10), -1.0 - 0.03 * (index // 10), 0.5])
