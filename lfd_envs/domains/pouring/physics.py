"""Named queries on the pouring scene: the pitcher's pose, where the balls are, the counts.

:class:`PouringPhysics` is the robot's :class:`~lfd_envs.physics.Physics` plus the queries
of this scene (as dm_control's domain ``Physics`` classes), with the scene's MuJoCo
indices resolved once per model. The task and the oracle read the world only through
these queries.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.domains.pouring.scene import (
    BALL_RADIUS,
    LIQUID_GEOMS,
    MAX_BALLS,
    MUG_BOTTOM,
    MUG_CENTRE,
    MUG_HEIGHT,
    MUG_RADIUS,
    PITCHER_HALF_WIDTH,
    PITCHER_HEIGHT,
    PITCHER_MOTION_SENSORS,
    STAND_HEIGHT,
    WALL,
)
from lfd_envs.physics import Physics

#: World height of the mug's floor and of its rim (m).
MUG_FLOOR = STAND_HEIGHT + MUG_BOTTOM
MUG_RIM = MUG_FLOOR + MUG_HEIGHT


class PouringPhysics(Physics):
    """A pouring scene's ``(model, data)`` with the pitcher and ball queries.

    Constructed as :class:`~lfd_envs.physics.Physics` (``model``, optional ``data``), from a model
    built by a :class:`~lfd_envs.domains.pouring.pitcher.PitcherTask`.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData | None = None) -> None:
        super().__init__(model, data)
        self.pitcher_body = model.body("pitcher").id
        self.pivot_site = model.site("pivot").id
        # The liquid worlds have no balls: every ball query is then empty.
        slots = MAX_BALLS if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "ball0") >= 0 else 0
        self.ball_geoms = np.array([model.geom(f"ball{i}").id for i in range(slots)], dtype=int)
        self.ball_bodies = np.array([model.body(f"ball{i}").id for i in range(slots)], dtype=int)
        self.ball_joints = np.array([model.body_jntadr[b] for b in self.ball_bodies], dtype=int)
        self.lid_geoms = [model.geom(f"pitcher_lid{k}").id for k in range(3)]
        self.funnel_geoms = [model.geom(f"pitcher_funnel{k}").id for k in range(4)]
        # The liquid's visuals, in the liquid worlds only.
        liquid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, LIQUID_GEOMS[0]) >= 0
        self.liquid_geoms = [model.geom(name).id for name in LIQUID_GEOMS] if liquid else []
        # The pitcher's motion sensors, in the liquid worlds only.
        self.motion_sensors = (
            [model.sensor(name).id for name, _ in PITCHER_MOTION_SENSORS] if liquid else []
        )

    # ---------------------------------------------------------------- pitcher
    def pitcher_pose(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Measured pouring-edge position (3,) and pitcher rotation (3, 3), world frame."""
        return (
            self.site_pos(self.pivot_site),
            self.data.xmat[self.pitcher_body].reshape(3, 3).copy(),
        )

    def pitcher_frame(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Origin (inner bottom centre, world) and rotation (world <- pitcher) of the pitcher."""
        return (
            self.data.xpos[self.pitcher_body].copy(),
            self.data.xmat[self.pitcher_body].reshape(3, 3).copy(),
        )

    def pitcher_motion_history(self) -> tuple[NDArray[np.float64], ...]:
        """The pitcher's motion at every physics step of the last period (liquid worlds).

        The rows of its motion sensors
        (:func:`~lfd_envs.domains.pouring.scene.add_pitcher_motion_sensors`), oldest
        first, each computed in its step from the state before the integration: what
        ``data.xmat``, ``data.xpos`` and ``mj_objectVelocity(mjOBJ_XBODY)`` read after
        that step (a test checks them equal).

        Returns
        -------
        times : ndarray of shape (n,)
            The states' simulation times (s).
        rotations : ndarray of shape (n, 3, 3)
            World <- pitcher.
        origins, velocities, omegas : ndarray of shape (n, 3)
            The frame's origin (m), its linear velocity (m/s) and the angular velocity
            (rad/s), world frame.
        """
        times, values = self.sensor_history(self.motion_sensors)
        rotations = values[:, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)  # axes: columns
        return times, rotations, values[:, 0:3], values[:, 12:15], values[:, 15:18]

    def pivot_velocity(self) -> NDArray[np.float64]:
        """Linear world velocity of the pouring edge (m/s), shape (3,)."""
        return self.site_jacobian(self.pivot_site)[:3] @ self.arm_qvel()

    # ------------------------------------------------------------------ balls
    def ball_positions(self, n_balls: int) -> NDArray[np.float64]:
        """World positions of the first ``n_balls`` balls (those in play), shape (n, 3)."""
        return self.data.xpos[self.ball_bodies[:n_balls]].copy()

    def in_pitcher(
        self, positions: ArrayLike, *, side_margin: float = 0.0, top_margin: float = 0.0
    ) -> NDArray[np.bool_]:
        """Which ``positions`` (n, 3) lie inside the pitcher's inner box, shape (n,).

        ``side_margin`` widens the box toward the spout only (the wall and a ball's
        radius: a ball in the notch is still in the pitcher), ``top_margin`` raises its
        top (a ball just above the rim).
        """
        origin, rotation = self.pitcher_frame()
        local = (np.asarray(positions, dtype=np.float64) - origin) @ rotation
        return (
            (np.abs(local[:, 0]) < PITCHER_HALF_WIDTH)
            & (np.abs(local[:, 1]) < PITCHER_HALF_WIDTH + side_margin)
            & (local[:, 2] > 0.0)
            & (local[:, 2] < PITCHER_HEIGHT + top_margin)
        )

    @staticmethod
    def in_mug(positions: ArrayLike) -> NDArray[np.bool_]:
        """Which ``positions`` (n, 3) lie inside the mug (within its radius, floor to rim)."""
        points = np.asarray(positions, dtype=np.float64)
        radial = np.linalg.norm(points[:, :2] - MUG_CENTRE, axis=1)
        return (radial < MUG_RADIUS) & (points[:, 2] > MUG_FLOOR) & (points[:, 2] < MUG_RIM)

    @staticmethod
    def above_mug(positions: ArrayLike, radius: float = 0.15) -> NDArray[np.bool_]:
        """Which ``positions`` (n, 3) are above the mug's rim within ``radius`` (m) of its axis."""
        points = np.asarray(positions, dtype=np.float64)
        radial = np.linalg.norm(points[:, :2] - MUG_CENTRE, axis=1)
        return (points[:, 2] > MUG_RIM) & (radial < radius)

    def count(self, n_balls: int) -> dict[str, int]:
        """Balls in the mug, left in the pitcher, spilled (in neither) and lost.

        The three first categories are computed from their own masks (the in-flight
        balls count as spilled until they land), so that ``in mug + left + spilled``
        equal to the balls in play is a real check of the masks. Lost: outside the world
        (below the floor, farther than 3 m, or non-finite); lost balls also count as
        spilled.
        """
        positions = self.ball_positions(n_balls)
        in_mug = self.in_mug(positions)
        in_pitcher = self.in_pitcher(positions)
        lost = (
            ~np.all(np.isfinite(positions), axis=1)
            | (positions[:, 2] < -0.05)
            | (np.linalg.norm(positions, axis=1) > 3.0)
        )
        return {
            "balls_in_mug": int(in_mug.sum()),
            "balls_left": int((in_pitcher & ~in_mug).sum()),
            "balls_spilled": int((~in_mug & ~in_pitcher).sum()),
            "balls_lost": int(lost.sum()),
        }

    def expected_in_mug(self, n_balls: int) -> int:
        """Balls in the mug plus those in the air above it (they will land in it).

        A ball in the spout notch or just above the rim still counts as in the pitcher.
        """
        positions = self.ball_positions(n_balls)
        in_pitcher = self.in_pitcher(
            positions, side_margin=WALL + BALL_RADIUS, top_margin=2 * BALL_RADIUS
        )
        airborne = ~in_pitcher & self.above_mug(positions)
        return int(self.in_mug(positions).sum()) + int(airborne.sum())

    def place_ball(self, index: int, position: ArrayLike) -> None:
        """Put ball ``index`` at a world position, at rest (slide or free joints)."""
        model, data = self.model, self.data
        joint = self.ball_joints[index]
        address = model.jnt_qposadr[joint]
        dof = model.jnt_dofadr[joint]
        if model.jnt_type[joint] == mujoco.mjtJoint.mjJNT_FREE:
            data.qpos[address : address + 3] = position
            data.qpos[address + 3 : address + 7] = [1.0, 0.0, 0.0, 0.0]
            data.qvel[dof : dof + 6] = 0.0
        else:
            data.qpos[address : address + 3] = (
                np.asarray(position) - model.body_pos[self.ball_bodies[index]]
            )
            data.qvel[dof : dof + 3] = 0.0

    # ----------------------------------------------------------------- liquid
    def show_liquid(self, level: float, depth: float, stream: NDArray[np.float64] | None) -> None:
        """Size and place the liquid's visuals (liquid worlds): its state as the scene shows it.

        Parameters
        ----------
        level : float
            Height (m) of the liquid in the upright pitcher.
        depth : float
            Depth (m) of the liquid in the mug.
        stream : ndarray of shape (n, 3) or None
            Points of the stream from the pouring edge to where it lands (world, m; the
            first and last are used), None when nothing flows.
        """
        model = self.model
        in_pitcher, in_mug, jet = self.liquid_geoms
        model.geom_size[in_pitcher, 2] = max(level / 2, 1e-4)
        model.geom_pos[in_pitcher, 2] = max(level / 2, 1e-4)
        model.geom_size[in_mug, 1] = max(depth / 2, 1e-4)
        model.geom_pos[in_mug, 2] = MUG_BOTTOM + max(depth / 2, 1e-4)
        if stream is None:
            model.geom_pos[jet] = (0.0, 0.0, -1.0)
            model.geom_size[jet, 1] = 1e-4
            return
        start, end = stream[0], stream[-1]
        axis = end - start
        length = float(np.linalg.norm(axis))
        model.geom_pos[jet] = (start + end) / 2
        model.geom_size[jet, 1] = max(length / 2, 1e-4)
        if length > 1e-9:
            quat = np.empty(4)
            mujoco.mju_quatZ2Vec(quat, axis / length)
            model.geom_quat[jet] = quat
