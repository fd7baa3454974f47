"""Pouring a liquid (``lfd/PandaPouring{1,2,3}D-v1``): the v0 world with the balls replaced.

Same robot, pitcher, mug, contexts, movement variables, step and ``execute`` interfaces
as :class:`~lfd_envs.domains.pouring.task.PouringTask` (v0); the pitcher holds a liquid
(:class:`~lfd_envs.domains.pouring.liquid.PouringLiquid`, the reduced-order model: the
free surface of the box cut by a plane, the weir law over the spout notch, a ballistic
stream, a mug that overflows at its brim) advanced at every physics step from the
pitcher's measured pose and velocity. Units: 1 unit = 1/60 of the mug's brim volume, so
50 units = a full mug and 100 units = a full pitcher, as the thesis's balls.

Context ``c``: the pitcher holds ``100 c_0`` units; the target is ``50 c_1`` units (2D,
3D; a full mug in 1D); 3D also grasps at ``c_2``. Task cost: ``|in mug - target|`` in
units (continuous). ``info`` at the end: ``liquid_in_mug``, ``liquid_spilled``,
``liquid_left``, ``liquid_initial``, ``target``, ``shortfall`` (the unavoidable part of
the cost, ``max(0, target - initial)``) and ``is_success`` (within 1 unit).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, cast

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.domains.pouring import scene
from lfd_envs.domains.pouring.liquid import A_HALF, UNIT_M3, PouringLiquid
from lfd_envs.domains.pouring.physics import PouringPhysics
from lfd_envs.domains.pouring.scene import (
    LIQUID_GEOMS,
    MAX_BALLS,
    MUG_BOTTOM,
    MUG_CENTRE,
    MUG_FULL,
    MUG_RADIUS,
    PITCHER_UPRIGHT,
    POSE_COLUMNS,
    STAND_HEIGHT,
    TILT_COLUMN,
    measured_tilt,
)
from lfd_envs.domains.pouring.task import PouringTask
from lfd_envs.physics import Physics
from lfd_envs.robot.panda import PandaHandles
from lfd_envs.rotations import matrix_to_euler
from lfd_envs.task import Task

#: The liquid's amounts (units) in the records and the observation, in this order.
LIQUID_KEYS = ("liquid_in_mug", "liquid_left", "liquid_spilled")
#: A pour within this many units of its target is a success.
SUCCESS_UNITS = 1.0


def context_amounts(context: ArrayLike) -> tuple[float, float]:
    """The liquid in the pitcher and the target (units) of a context (1D, 2D or 3D).

    ``100 c_0`` in the pitcher; the target ``50 c_1`` (2D, 3D) or a full mug (1D). The
    unavoidable part of the cost is ``max(0, target - initial)``.
    """
    values = np.atleast_1d(np.asarray(context, dtype=np.float64))
    initial = float(MAX_BALLS * values[0])
    target = float(MUG_FULL * values[1]) if values.size >= 2 else float(MUG_FULL)
    return initial, target


class LiquidPouringTask(PouringTask):
    """Pour a liquid from the held pitcher into the mug (see the module docstring).

    Parameters
    ----------
    context_dims : {1, 2, 3}
    tau : float, default 0
        First-order lag (s) of the outflow (the liquid's inertia); 0: none.
    """

    def __init__(self, context_dims: int = 1, *, tau: float = 0.0) -> None:
        super().__init__(context_dims)
        self.name = self.config.name.replace("-v0", "-v1")
        floor = STAND_HEIGHT + MUG_BOTTOM
        self.liquid = PouringLiquid(tuple(MUG_CENTRE.tolist()), floor, tau=tau)
        self._units = 0.0
        self._liquid_target = float(MUG_FULL)
        self._velocity = np.zeros(6)
        self._geoms: tuple[int, int, int] | None = None

    # ------------------------------------------------------------- episode
    @property
    def target(self) -> float:  # type: ignore[override]
        """Units wanted in the mug this episode."""
        return self._liquid_target

    def build_scene(self, spec: mujoco.MjSpec, robot: PandaHandles) -> None:
        """The v0 scene without balls, with the liquid's visuals."""
        scene.build_scene(spec, robot, self.ball_settings, balls=False)

    def initialize_episode(
        self,
        physics: Physics,
        context: NDArray[np.float64],
        rng: np.random.Generator,
        options: Mapping[str, Any],
    ) -> None:
        """Grasp (3D), the hand at the start pose, ``100 c_0`` units in the pitcher."""
        pouring = cast(PouringPhysics, physics)
        model = pouring.model
        self._n_balls = 0
        self._units, self._liquid_target = context_amounts(context)
        self._target = int(round(self._liquid_target))
        self._hold_pitcher(pouring, context)
        pouring.forward()
        self.liquid.reset(self._units)
        in_pitcher, in_mug, stream = (model.geom(name).id for name in LIQUID_GEOMS)
        self._geoms = (in_pitcher, in_mug, stream)
        self._show_liquid(pouring)
        self._start_commands(float(self._liquid_target))

    # ------------------------------------------------------------------ loop
    def after_substep(self, physics: Physics) -> None:
        """Advance the liquid by one physics step from the pitcher's pose and velocity."""
        pouring = cast(PouringPhysics, physics)
        model, data = pouring.model, pouring.data
        body = pouring.pitcher_body
        # XBODY: the velocity of the body frame's origin (mjOBJ_BODY would be its centre of
        # mass), world orientation; (angular, linear).
        frame = mujoco.mjtObj.mjOBJ_XBODY
        mujoco.mj_objectVelocity(model, data, frame, body, self._velocity, 0)
        self.liquid.step(
            model.opt.timestep,
            data.xmat[body],
            data.xpos[body],
            self._velocity[3:],
            self._velocity[:3],
        )

    def after_period(self, physics: Physics) -> None:
        """Move the liquid's visuals to the liquid's state."""
        self._show_liquid(cast(PouringPhysics, physics))

    def _show_liquid(self, physics: PouringPhysics) -> None:
        """Sizes and poses of the three visual geoms from the liquid's state."""
        if self._geoms is None:
            return
        model = physics.model
        in_pitcher, in_mug, stream = self._geoms
        level = self.liquid.left * UNIT_M3 / (4 * A_HALF * A_HALF)  # upright height (m)
        model.geom_size[in_pitcher, 2] = max(level / 2, 1e-4)
        model.geom_pos[in_pitcher, 2] = max(level / 2, 1e-4)
        depth = self.liquid.in_mug * UNIT_M3 / (np.pi * MUG_RADIUS**2)
        model.geom_size[in_mug, 1] = max(depth / 2, 1e-4)
        model.geom_pos[in_mug, 2] = MUG_BOTTOM + max(depth / 2, 1e-4)
        points = self.liquid.stream_points(2) if self.liquid.stream_on else None
        if points is None:
            model.geom_pos[stream] = (0.0, 0.0, -1.0)
            model.geom_size[stream, 1] = 1e-4
            return
        start, end = points[0], points[-1]
        axis = end - start
        length = float(np.linalg.norm(axis))
        model.geom_pos[stream] = (start + end) / 2
        model.geom_size[stream, 1] = max(length / 2, 1e-4)
        if length > 1e-9:
            quat = np.empty(4)
            mujoco.mju_quatZ2Vec(quat, axis / length)
            model.geom_quat[stream] = quat

    # ------------------------------------------------------------- outcome
    def get_observation(self, physics: Physics) -> NDArray[np.float64]:
        """As v0, with the liquid's amounts (units / 50, / 100, / 100) for the ball counts."""
        pouring = cast(PouringPhysics, physics)
        pivot, rotation = pouring.pitcher_pose()
        liquid = self.liquid
        return np.concatenate(
            [
                pivot,
                matrix_to_euler(rotation @ PITCHER_UPRIGHT.T),
                pouring.pivot_velocity(),
                pouring.arm_qpos(),
                [
                    liquid.in_mug / MUG_FULL,
                    liquid.left / MAX_BALLS,
                    liquid.spilled / MAX_BALLS,
                    self._liquid_target / MUG_FULL,
                ],
                self._context_values,
            ]
        )

    def get_reward(self, physics: Physics) -> dict[str, float]:
        """Decrease of ``|in mug - target| / 50`` during the step."""
        error = abs(self.liquid.in_mug - self._liquid_target)
        progress = (self._previous_error - error) / MUG_FULL
        self._previous_error = error
        return {"progress": progress}

    def task_cost(self, physics: Physics) -> float:
        """``|in mug - target|`` (units)."""
        return float(abs(self.liquid.in_mug - self._liquid_target))

    def outcome(self, physics: Physics) -> dict[str, Any]:
        """The liquid's amounts, the target and the unavoidable shortfall (units)."""
        liquid = self.liquid
        return {
            "liquid_in_mug": liquid.in_mug,
            "liquid_spilled": liquid.spilled,
            "liquid_left": liquid.left,
            "liquid_initial": liquid.initial,
            "target": self._liquid_target,
            "shortfall": max(0.0, self._liquid_target - liquid.initial),
            "is_success": bool(abs(liquid.in_mug - self._liquid_target) <= SUCCESS_UNITS),
        }

    record_columns = (*Task.record_columns, TILT_COLUMN, *POSE_COLUMNS, *LIQUID_KEYS)

    def record(self, physics: Physics) -> NDArray[np.float64]:
        """Robot state, the pitcher's tilt and 6-D pose, and the liquid's amounts."""
        row = self.robot_record(physics, 7 + len(LIQUID_KEYS))
        pivot, rotation = self.pitcher_pose(physics)
        row[11] = measured_tilt(rotation)
        row[12:15] = pivot
        row[15:18] = self.recorded_euler(rotation)
        liquid = self.liquid
        row[18:] = [liquid.in_mug, liquid.left, liquid.spilled]
        return row
