"""The pouring teacher of the liquid worlds (``lfd/PandaPouring{1,2,3}D-v1``).

A closed-loop pourer like v0's (:mod:`lfd_envs.domains.pouring.oracle`), whose stop rule
comes from the liquid model instead of fits of measured ball counts. At every control
period it

1. (3D only) carries the pitcher from the start pose to the pouring pose (1.5 s,
   minimum jerk), as v0;
2. tilts at 2 rad/s to 0.15 rad before the tilt at which the liquid reaches the lip for
   this fill (:func:`~lfd_envs.domains.pouring.liquid.flow_start_tilt`, closed form),
   then at 0.5 rad/s while the outflow is below the desired flow (1.5 units/s per unit
   still to pour, between 3 and 25 units/s), holding the tilt otherwise;
3. tilts back (2.5 rad/s) to 0.3 rad below the flow-start tilt as soon as the units in
   the mug plus those that would still leave *if it tilted back now* reach the target.
   What still drains is computable: a copy of the liquid is advanced as the world
   advances it (a step per control period) along that tilt-back from the pitcher's
   measured pose, the stream landing in the mug or not,
   plus what flows during the coming control period, before the tilt back begins (the
   arm's lag behind the commanded tilt-back is one measured constant,
   :attr:`_LiquidPourer.PREDICTED_BACK_RATE`);
4. stops pouring at 5.7 s in any case; when the pitcher holds too little for the target
   (an infeasible context), it pours everything it can.

1D demonstrations carry v0's teleoperation variability
(:class:`~lfd_envs.domains.pouring.oracle.TeleoperationVariability`): a speed factor in
[0.8, 1.2] and a 0.01 rad tremor between 3 and 6 Hz; the lead jitter of v0 (stopping a
ball early, then topping up) is not used, since the model's stop rule needs no top-up.
"""

from __future__ import annotations

import copy
from typing import cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.control.reference import Reference
from lfd_envs.domains.pouring.liquid import PouringLiquid, flow_start_tilt
from lfd_envs.domains.pouring.liquid_task import LiquidPouringTask
from lfd_envs.domains.pouring.oracle import CommandStream, PitcherOracle
from lfd_envs.domains.pouring.physics import PouringPhysics
from lfd_envs.domains.pouring.scene import MAX_TILT, PIVOT_IN_PITCHER, measured_tilt
from lfd_envs.environment import LfdEnv, unwrap
from lfd_envs.records import Demonstration
from lfd_envs.rotations import rotation_y


def drain_after_tilt_back(
    liquid: PouringLiquid,
    rotation: NDArray[np.float64],
    origin: NDArray[np.float64],
    tilt: float,
    stop: float,
    rate: float,
    *,
    dt: float = 0.04,
    settle: float = 0.3,
    start_tilt: float | None = None,
) -> float:
    """Units that would still enter the mug if the pitcher tilted back now.

    A copy of ``liquid`` is advanced from the pitcher's pose (``rotation`` world <- pitcher,
    ``origin`` its frame origin, at ``tilt``) turned back about the pouring edge, world y,
    at ``rate`` rad/s from ``start_tilt`` (default ``tilt``) to ``stop``, then held for
    ``settle`` s: in periods of ``dt`` (the worlds' control period), each one step from
    its middle (:meth:`PouringLiquid.advance_period
    <lfd_envs.domains.pouring.liquid.PouringLiquid.advance_period>`), as the world
    advances its liquid.
    """
    ghost = copy.deepcopy(liquid)
    start = ghost.in_mug
    pivot = origin + rotation @ PIVOT_IN_PITCHER
    angle, elapsed = (tilt if start_tilt is None else start_tilt), 0.0
    while angle > stop or elapsed < settle:
        middle = max(angle - 0.5 * rate * dt, stop)
        turn = rotation_y(tilt - middle)  # Ry(-angle) R_up = Ry(tilt - angle) Ry(-tilt) R_up
        pose = turn @ rotation
        ghost.advance_period(dt, pose, pivot - pose @ PIVOT_IN_PITCHER)
        if angle > stop:
            angle = max(angle - rate * dt, stop)
        else:
            elapsed += dt
        if not ghost.stream_on and angle <= stop:
            break
    return ghost.in_mug - start


class _LiquidPourer(CommandStream):
    """The closed-loop policy of one demonstration (see the module docstring)."""

    task: LiquidPouringTask

    FAST_RATE = 2.0  # (rad/s) until just before the flow starts
    SLOW_RATE = 0.5  # (rad/s) while the flow is below the desired flow
    FLOW_GAIN = 1.5  # (1/s) desired flow per unit still to pour
    MIN_FLOW, MAX_FLOW = 3.0, 25.0  # (units/s)
    BACK_RATE = 2.5  # (rad/s) when tilting back (about joint 7's limit)
    #: (rad/s) the tilt-back rate the stop rule predicts the drain with. The arm follows
    #: the commanded 2.5 rad/s with the impedance controller's lag; predicting with 2.5
    #: left the pours +0.19 unit over their targets on average (1D, 2D and 3D; 1D: 90 %
    #: within 0.5 unit), with 1.0 rad/s -0.01 to +0.05, all within 0.5 unit
    #: (``scripts/liquid_oracle_report.py --predicted-back-rate 2.5``, and without).
    PREDICTED_BACK_RATE = 1.0
    BACK_MARGIN = 0.3  # (rad) below the flow-start tilt: nothing leaves there
    APPROACH_MARGIN = 0.15  # (rad) before the flow-start tilt, where tilting slows
    DEADLINE = 5.7  # (s) no pouring after this

    def __init__(
        self, task: LiquidPouringTask, speed: float, tremor: NDArray[np.float64] | None
    ) -> None:
        super().__init__(task)
        self.speed = speed
        self.tremor = tremor
        self.tilt = 0.0
        self.flow_tilt = flow_start_tilt(task.liquid.initial / 100.0)
        self.step = 0
        self.last_tremor = 0.0

    def __call__(self, env: LfdEnv) -> Reference:
        task, liquid = self.task, self.task.liquid
        dt = task.control_dt
        t0 = env.physics.time
        t1 = t0 + dt
        if self.phase == "approach":
            return self._approach(env, t0, t1)
        target = task.target
        stop = max(self.flow_tilt - self.BACK_MARGIN, 0.0)
        feasible = target <= liquid.initial
        if t0 >= self.DEADLINE and self.phase in ("tilt", "pour"):
            self.phase = "back"
        if self.phase in ("tilt", "pour"):
            if self.phase == "tilt":
                close = self.tilt >= self.flow_tilt - self.APPROACH_MARGIN
                self.tilt += (self.SLOW_RATE if close else self.FAST_RATE) * self.speed * dt
                if liquid.stream_on:
                    self.phase = "pour"
            else:
                remaining = max(target - liquid.in_mug, 0.0)
                desired = float(np.clip(self.FLOW_GAIN * remaining, self.MIN_FLOW, self.MAX_FLOW))
                if liquid.flow_rate < desired * self.speed:
                    self.tilt += self.SLOW_RATE * self.speed * dt
            if feasible and liquid.stream_on:
                origin, rotation = cast(PouringPhysics, env.physics).pitcher_frame()
                measured = measured_tilt(rotation)
                # The tilt back leaves from the intended tilt: without the hand's tremor
                # in the last command (1D; 0 otherwise).
                extra = drain_after_tilt_back(liquid, rotation, origin, measured, stop,
                                              self.PREDICTED_BACK_RATE,
                                              start_tilt=measured - self.last_tremor)  # fmt: skip
                # The tilt back starts at the end of the coming period: what flows
                # meanwhile (at the current rate) is poured too.
                if liquid.in_mug + liquid.flow_rate * liquid.capture * dt + extra >= target:
                    self.phase = "back"
        elif self.phase == "back":
            self.tilt = max(self.tilt - self.BACK_RATE * dt, stop)
            if self.tilt <= stop + 1e-9:
                self.phase = "hold"
        self.tilt = float(np.clip(self.tilt, 0.0, MAX_TILT))
        command = self.tilt
        if self.tremor is not None:
            self.last_tremor = float(self.tremor[min(self.step, len(self.tremor) - 1)])
            command += self.last_tremor
        self.step += 1
        return self._segment(env, self.values(float(np.clip(command, 0.0, MAX_TILT))), t0, t1)


class LiquidPouringOracle(PitcherOracle):
    """Scripted closed-loop pouring teacher of ``lfd/PandaPouring{1,2,3}D-v1``.

    Parameters
    ----------
    env : gymnasium.Env
        The liquid pouring environment the demonstrations are executed in.
    variability : TeleoperationVariability, optional
        Human-like variability (speed and tremor); by default on for 1D, off for 2D, 3D.
    """

    world = LiquidPouringTask

    def demonstrate(self, context: ArrayLike, rng: np.random.Generator) -> Demonstration:
        """A recorded pour at ``context``; ``info`` adds the oracle's ``speed``."""
        task = cast(LiquidPouringTask, unwrap(self.env).task)
        speed, tremor = 1.0, None
        if self.variability is not None:
            var = self.variability
            speed = float(rng.uniform(*var.speed_range))
            tremor = var.tremor_series(rng, self._control_times())
        info = {"oracle_speed": speed}
        return self._pour(lambda: _LiquidPourer(task, speed, tremor), context, info)
