"""Pouring a liquid (``lfd/PandaPouring{1,2,3}D-v1``): the v0 world with the balls replaced.

Same robot, pitcher, mug, contexts, movement variables, step and ``execute`` interfaces
as the granular world (:class:`~lfd_envs.domains.pouring.task.GranularPouringTask`, v0;
both are :class:`~lfd_envs.domains.pouring.pitcher.PitcherTask`); the pitcher holds a liquid
(:class:`~lfd_envs.domains.pouring.liquid.PouringLiquid`, the reduced-order model: the
free surface of the box cut by a plane, the weir law over the spout notch, a ballistic
stream, a mug that overflows at its brim) advanced once per control period from the
pitcher's measured pose and velocity at the period's middle (the pitcher's motion sensors
keep a period of samples). Units: 1 unit = 1/60 of the mug's brim volume, so
50 units = a full mug and 100 units = a full pitcher, as the thesis's balls.

Context ``c``: the pitcher holds ``100 c_0`` units; the target is ``50 c_1`` units (2D,
3D; a full mug in 1D); 3D also grasps at ``c_2``. Task cost: ``|in mug - target|`` in
units (continuous). ``info`` at the end: ``liquid_in_mug``, ``liquid_spilled``,
``liquid_left``, ``liquid_initial``, ``target``, ``shortfall`` (the unavoidable part of
the cost, ``max(0, target - initial)``) and ``is_success`` (within 1 unit).
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any, cast

import mujoco
import numpy as np
from numpy.typing import ArrayLike

from lfd_envs.domains.pouring import scene
from lfd_envs.domains.pouring.free_surface import A_HALF
from lfd_envs.domains.pouring.liquid import UNIT_M3, PouringLiquid
from lfd_envs.domains.pouring.physics import PouringPhysics
from lfd_envs.domains.pouring.pitcher import PitcherTask
from lfd_envs.domains.pouring.scene import (
    MAX_BALLS,
    MUG_BOTTOM,
    MUG_CENTRE,
    MUG_FULL,
    MUG_RADIUS,
    STAND_HEIGHT,
)
from lfd_envs.physics import Physics
from lfd_envs.robot.panda import PandaHandles
from lfd_envs.task import Context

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


class LiquidPouringTask(PitcherTask):
    """Pour a liquid from the held pitcher into the mug (see the module docstring).

    Parameters
    ----------
    context_dims : {1, 2, 3}
    tau : float, default 0
        First-order lag (s) of the outflow (the liquid's inertia); 0: none.
    """

    world_version = 1
    scene_objects = MappingProxyType(
        {
            "pitcher": ("pitcher_wall", "pitcher_lid"),
            "mug": ("mug_",),
            "stream": ("liquid_stream",),
        }
    )

    def __init__(self, context_dims: int = 1, *, tau: float = 0.0) -> None:
        super().__init__(context_dims)
        floor = STAND_HEIGHT + MUG_BOTTOM
        self.liquid = PouringLiquid(tuple(MUG_CENTRE.tolist()), floor, tau=tau)
        self._target = float(MUG_FULL)

    # ------------------------------------------------------------- episode
    def build_scene(self, spec: mujoco.MjSpec, robot: PandaHandles) -> None:
        """The pouring scene without balls, with the liquid's visuals; solver settings.

        Adds the pitcher's motion sensors, with a control period of samples.
        """
        pitcher, mug = scene.build_scene(spec, robot)
        scene.add_liquid_visuals(spec, pitcher, mug)
        # The pitcher's motion at each physics step of a control period: the liquid reads
        # the middle one.
        scene.add_pitcher_motion_sensors(spec, round(self.control_dt / self.physics_dt))

    def fill(self, physics: PouringPhysics, context: Context) -> None:
        """``100 c_0`` units in the pitcher, none in the mug, and the target (units).

        The amounts of :func:`context_amounts`.
        """
        initial, self._target = context_amounts(context)
        physics.forward()
        self.liquid.reset(initial)

    # ------------------------------------------------------------------ loop
    def after_period(self, physics: Physics) -> None:
        """Advance the liquid through the period in one step, from the pitcher's motion.

        The pitcher's pose and velocity at the period's middle (the row of its motion
        sensors at ``t0 + period / 2``: :meth:`PouringPhysics.pitcher_motion_history
        <lfd_envs.domains.pouring.physics.PouringPhysics.pitcher_motion_history>` holds
        the state of every step of the period) give one step of the period's length,
        the head at the middle too (:meth:`PouringLiquid.advance_period
        <lfd_envs.domains.pouring.liquid.PouringLiquid.advance_period>`): no Python per
        physics step, and the env runs the period's steps in ``mj_step(n)`` calls.
        """
        pouring = cast(PouringPhysics, physics)
        times, rotations, origins, velocities, omegas = pouring.pitcher_motion_history()
        middle = times.size // 2  # the state at t0 + n dt / 2 (n even; else just before)
        duration = times.size * pouring.timestep
        self.liquid.advance_period(
            duration, rotations[middle], origins[middle], velocities[middle], omegas[middle]
        )

    def before_render(self, physics: Physics) -> None:
        """The liquid's visuals from its state: the levels of its volumes and its stream.

        Drawn when a frame is (the geoms collide with nothing and weigh nothing), not
        after every period: 19 us of a 345-us step, measured.
        """
        liquid = self.liquid
        level = liquid.left * UNIT_M3 / (4 * A_HALF * A_HALF)  # upright height (m)
        depth = liquid.in_mug * UNIT_M3 / (np.pi * MUG_RADIUS**2)
        stream = liquid.stream_points(2) if liquid.stream_on else None
        cast(PouringPhysics, physics).show_liquid(level, depth, stream)

    # ------------------------------------------------------------- outcome
    def amounts(self, physics: PouringPhysics) -> tuple[float, float, float]:
        """Units in the mug, left in the pitcher and spilled."""
        liquid = self.liquid
        return liquid.in_mug, liquid.left, liquid.spilled

    def outcome(self, physics: Physics) -> dict[str, Any]:
        """The liquid's amounts, the target and the unavoidable shortfall (units)."""
        liquid = self.liquid
        return {
            "liquid_in_mug": liquid.in_mug,
            "liquid_spilled": liquid.spilled,
            "liquid_left": liquid.left,
            "liquid_initial": liquid.initial,
            "target": self._target,
            "shortfall": max(0.0, self._target - liquid.initial),
            "is_success": bool(abs(liquid.in_mug - self._target) <= SUCCESS_UNITS),
        }

    record_columns = (*PitcherTask.record_columns, *LIQUID_KEYS)
