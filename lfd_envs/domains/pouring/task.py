"""The granular pouring world (``lfd/PandaPouring{1,2,3}D-v0``, thesis Section 4.6.1).

:class:`GranularPouringTask` is the thesis's world: the pitcher holds up to 100 rigid
balls standing for liquid, settled in it at reset, and the pour is scored by the balls in
the mug. What both pouring worlds share (contexts, movement, start pose, actions) is
:class:`~lfd_envs.domains.pouring.pitcher.PitcherTask`; the scene is built by
:mod:`~lfd_envs.domains.pouring.scene`; the world is read through
:class:`~lfd_envs.domains.pouring.physics.PouringPhysics`.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any, cast

import mujoco
import numpy as np
from numpy.typing import NDArray

from lfd_envs.control.joint import joint_pd_torques
from lfd_envs.domains.pouring import scene
from lfd_envs.domains.pouring.physics import PouringPhysics
from lfd_envs.domains.pouring.pitcher import PitcherTask
from lfd_envs.domains.pouring.scene import (
    BALL_CONAFFINITY,
    BALL_CONTYPE,
    BALL_RADIUS,
    MAX_BALLS,
    MUG_FULL,
    PITCHER_CONAFFINITY,
    PITCHER_CONTYPE,
    PITCHER_HALF_WIDTH,
    PITCHER_HEIGHT,
    BallSettings,
    parking_position,
)
from lfd_envs.physics import Physics
from lfd_envs.robot.panda import PandaHandles
from lfd_envs.task import Context

#: The ball counts of :meth:`GranularPouringTask.count`, in the order they are recorded.
COUNT_KEYS = ("balls_in_mug", "balls_left", "balls_spilled", "balls_lost")
#: Gains (N m/rad, N m s/rad) holding the arm still while the balls settle at reset.
SETTLE_STIFFNESS = 400.0
SETTLE_DAMPING = 40.0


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


class GranularPouringTask(PitcherTask):
    """Pour balls from a held pitcher into a mug (see :mod:`lfd_envs.domains.pouring`).

    Parameters
    ----------
    context_dims : {1, 2, 3}
        Which of the three environments.
    ball_settings : BallSettings, optional
        How the balls are simulated (the measured defaults otherwise).
    """

    world_version = 0
    scene_objects = MappingProxyType(
        {"pitcher": ("pitcher_wall", "pitcher_lid"), "mug": ("mug_",), "balls": ("ball",)}
    )

    def __init__(self, context_dims: int = 1, *, ball_settings: BallSettings | None = None) -> None:
        super().__init__(context_dims)
        if ball_settings is not None and not isinstance(ball_settings, BallSettings):
            raise TypeError(
                f"ball_settings must be a BallSettings, found {type(ball_settings).__name__}"
            )
        self.ball_settings = BallSettings() if ball_settings is None else ball_settings
        self.physics_dt = self.ball_settings.timestep
        self._n_balls = 0
        self._settle_cache: dict[tuple[int, float], NDArray[np.float64]] = {}
        self._counted: tuple[float, dict[str, int]] | None = None

    # --------------------------------------------------------- episode state
    @property
    def n_balls(self) -> int:
        """Balls in play this episode (``round(100 * pitcher fill)``)."""
        return self._n_balls

    @property
    def target(self) -> int:
        """Balls wanted in the mug this episode."""
        return int(self._target)

    # ------------------------------------------------------------------- scene
    def build_scene(self, spec: mujoco.MjSpec, robot: PandaHandles) -> None:
        """Stand, mug, pitcher (part of the hand) and the balls; solver settings."""
        settings = self.ball_settings
        scene.build_scene(spec, robot, solver=settings.solver, iterations=settings.iterations)
        scene.add_balls(spec, settings)

    # ----------------------------------------------------------------- episode
    def fill(self, physics: PouringPhysics, context: Context) -> None:
        """``round(100 c_0)`` balls settled in the pitcher, the others parked; the target."""
        model = physics.model
        self._counted = None
        self._n_balls = int(round(MAX_BALLS * context[0]))
        self._target = (
            int(round(MUG_FULL * context[1])) if self.config.context_dims >= 2 else MUG_FULL
        )
        active = np.arange(MAX_BALLS) < self._n_balls
        model.geom_contype[physics.ball_geoms] = np.where(active, BALL_CONTYPE, 0)
        model.geom_conaffinity[physics.ball_geoms] = np.where(active, BALL_CONAFFINITY, 0)
        model.body_gravcomp[physics.ball_bodies] = np.where(active, 0.0, 1.0)
        # Parked balls are invisible (they wait behind the robot, out of every contact).
        model.geom_rgba[physics.ball_geoms, 3] = np.where(active, 1.0, 0.0)
        physics.forward()
        local = self._settled_balls(physics, self._n_balls)
        origin, rotation = physics.pitcher_frame()
        for i in range(MAX_BALLS):
            inside = i < self._n_balls
            position = origin + rotation @ local[i] if inside else parking_position(i)
            physics.place_ball(i, position)
        physics.forward()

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

    def amounts(self, physics: PouringPhysics) -> tuple[float, float, float]:
        """Balls in the mug, left in the pitcher and spilled (:meth:`count`)."""
        counts = self.count(physics)
        return counts["balls_in_mug"], counts["balls_left"], counts["balls_spilled"]

    def recorded_amounts(self, physics: PouringPhysics) -> list[float]:
        """The ball counts, in the order of :data:`COUNT_KEYS`."""
        counts = self.count(physics)
        return [counts[key] for key in COUNT_KEYS]

    def outcome(self, physics: Physics) -> dict[str, Any]:  # noqa: D102
        counts = self.count(physics)
        return {
            **counts,
            "target": self._target,
            "balls_initial": self._n_balls,
            "is_success": bool(abs(counts["balls_in_mug"] - self._target) <= 2),
        }

    record_columns = (*PitcherTask.record_columns, *COUNT_KEYS)
