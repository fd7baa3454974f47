"""The pouring teacher of thesis Section 4.6.1: a scripted closed-loop pourer.

It watches the liquid (the balls) and tilts back in time. At every control period it
estimates the balls that will end in the mug, those already in it plus those in the
air above the stand, measures the flow out of the pitcher over the last 0.2 s, and:

1. (3D only) carries the pitcher from the start pose to the pouring pose (its edge
   above the mug, upright) with a minimum-jerk move of 1.5 s;
2. tilts at 2 rad/s to 0.25 rad before the angle at which balls start to leave for this
   fill (a linear fit of measurements), at 0.5 rad/s from there until they do, then
   keeps the flow near 1.5 balls/s per ball still to pour (between 3 and 25 balls/s),
   tilting further while the flow is lower and holding the angle otherwise;
3. tilts back (2.5 rad/s, about joint 7's limit) once the estimate plus the balls that
   still leave after a tilt back (a fit of measured stops, :meth:`_Pourer.extra_after_stop`)
   reaches the goal, to the angle at which the flow started minus 0.5 rad and at least
   to 1.35 rad, below which nothing leaves through the spout notch. The main pour aims
   5 balls short of the target;
4. after 0.3 s it tops up: quickly back to just before the flow angle, then pours at
   3 balls/s and stops with the same anticipation;
5. stops pouring at 5.7 s in any case and holds; when the pitcher holds too little for
   the target (an infeasible context), it pours everything it can.

For 1D the thesis used teleoperated demonstrations; :class:`TeleoperationVariability`
adds a seeded human-like variability: a tilting speed (and flow) scaled by a factor in
[0.8, 1.2], a lead drawn from {lead, lead + 1} balls (stopping a little early, then
topping up in step 4), and a tremor of 0.01 rad RMS between 3 and 6 Hz on the commanded
tilt. 2D and 3D demonstrations are deterministic.

The demonstration is the *recorded* movement (tilt, or the 6-D pitcher pose), see
:func:`demonstration_movement`; the rollout's ``commanded`` holds the command stream.
"""

from __future__ import annotations

import abc
import dataclasses
import functools
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, cast

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.control.reference import Reference, minimum_jerk
from lfd_envs.domains.pouring.physics import PouringPhysics
from lfd_envs.domains.pouring.pitcher import DEMONSTRATION_SAMPLES, PitcherTask
from lfd_envs.domains.pouring.scene import MAX_TILT, MOVEMENT_DURATION, PIVOT_START
from lfd_envs.domains.pouring.task import GranularPouringTask
from lfd_envs.environment import LfdEnv, unwrap
from lfd_envs.execution import execute
from lfd_envs.records import Demonstration, Trajectory


def demonstration_movement(
    trajectory: Trajectory, columns: tuple[str, ...], n_samples: int = DEMONSTRATION_SAMPLES
) -> Trajectory:
    """The recorded movement resampled by linear interpolation to ``n_samples`` over 6 s."""
    return trajectory.select(columns).resample(np.linspace(0.0, MOVEMENT_DURATION, n_samples))


@dataclass(frozen=True)
class TeleoperationVariability:
    """Seeded human-like variability of the 1D teleoperated demonstrations."""

    speed_range: tuple[float, float] = (0.8, 1.2)
    lead_jitter: int = 1  # balls
    tremor: float = 0.01  # (rad) RMS
    tremor_band: tuple[float, float] = (3.0, 6.0)  # (Hz)

    def tremor_series(self, rng: np.random.Generator, time: ArrayLike) -> NDArray[np.float64]:
        """A tremor at ``time`` (s), :attr:`tremor` RMS.

        Six unit sinusoids of random frequencies in the band and random phases, scaled
        by ``tremor / sqrt(3)`` (their mean square is 3).
        """
        frequencies = rng.uniform(*self.tremor_band, 6)
        phases = rng.uniform(0.0, 2 * np.pi, 6)
        waves = np.sin(
            2 * np.pi * np.outer(np.asarray(time, dtype=np.float64), frequencies) + phases
        )
        return np.asarray(self.tremor / np.sqrt(3.0) * waves.sum(axis=1))


class CommandStream(abc.ABC):
    """A closed-loop pourer of a pitcher world, and what it commanded.

    The pourer of one demonstration: called once per control period (``pourer(env)``, the
    policy of :func:`~lfd_envs.execute`), it returns the period's segment
    (:meth:`_segment`), from the start pose (3D: first the approach to the pouring pose,
    :meth:`_approach`) to the tilts of :meth:`values`; :meth:`commanded` is then the
    command stream.

    Parameters
    ----------
    task : PitcherTask
        The task of the episode, reset already (the start pose depends on the grasp).
    """

    APPROACH = 1.5  # (s) 3D: move to the pouring pose

    def __init__(self, task: PitcherTask) -> None:
        self.task = task
        self.phase = "approach" if task.config.six_dof else "tilt"
        self.last_values = task.start_movement()
        self.commands: list[tuple[float, NDArray[np.float64]]] = []

    @abc.abstractmethod
    def __call__(self, env: LfdEnv) -> Reference:
        """The reference of the coming control period."""

    def values(self, tilt: float) -> NDArray[np.float64]:
        """The movement values of the pitcher at the pouring pose tilted by ``tilt`` (rad)."""
        if not self.task.config.six_dof:
            return np.array([tilt])
        return np.array([*PIVOT_START, 0.0, -tilt, 0.0])

    def _approach(self, env: LfdEnv, t0: float, t1: float) -> Reference:
        """3D: the period's part of the minimum-jerk move from the start to the pouring pose."""
        fraction = min(t1 / self.APPROACH, 1.0)
        start = self.task.start_movement()
        values = minimum_jerk(start, self.values(0.0), np.array([fraction]))[0]
        if fraction >= 1.0:
            self.phase = "tilt"
        return self._segment(env, values, t0, t1)

    def _segment(self, env: LfdEnv, values: NDArray[np.float64], t0: float, t1: float) -> Reference:
        reference = self.task.segment_reference(env.physics, self.last_values, values, t0, t1)
        if not self.commands:
            self.commands.append((t0, np.array(self.last_values, dtype=np.float64)))
        self.commands.append((t1, np.array(values, dtype=np.float64)))
        self.last_values = values
        return reference

    def commanded(self, columns: tuple[str, ...]) -> Trajectory:
        """The command stream so far: movement values at every control time stamp."""
        times = np.array([t for t, _ in self.commands])
        return Trajectory(times, np.array([v for _, v in self.commands]), columns)


def fit_stop_rule(stops: Sequence[Mapping[str, float]]) -> dict[str, float]:
    """Least squares ``extra = a flow + b left + c`` over measured stops.

    Parameters
    ----------
    stops : sequence of mappings
        Each with ``flow`` (balls/s when the pourer tilted back), ``left`` (balls in the
        pitcher then) and ``extra`` (balls that left it afterwards), as
        ``scripts/fit_pouring_stops.py`` measures them.

    Returns
    -------
    dict
        ``flow`` (a), ``left`` (b), ``constant`` (c) and ``residual_rms`` (balls).
    """
    if len(stops) < 3:
        raise ValueError(f"fitting three coefficients needs at least 3 stops, found {len(stops)}")
    design = np.array([[s["flow"], s["left"], 1.0] for s in stops], dtype=np.float64)
    extra = np.array([s["extra"] for s in stops], dtype=np.float64)
    coefficients, *_ = np.linalg.lstsq(design, extra, rcond=None)
    residual = extra - design @ coefficients
    return {
        "flow": float(coefficients[0]),
        "left": float(coefficients[1]),
        "constant": float(coefficients[2]),
        "residual_rms": float(np.sqrt(np.mean(residual**2))),
    }


#: The measured stops the teacher's stop rule is fitted to (``scripts/fit_pouring_stops.py``).
STOPS_FILE = Path(__file__).with_name("pouring_stops.json")


@functools.lru_cache(maxsize=1)
def stop_rule() -> dict[str, float]:
    """:func:`fit_stop_rule` of the stops in :data:`STOPS_FILE` (computed once)."""
    return fit_stop_rule(json.loads(STOPS_FILE.read_text())["stops"])


class _Pourer(CommandStream):
    """The closed-loop policy of one demonstration (see the module docstring)."""

    FAST_RATE = 2.0  # (rad/s) until the first ball leaves
    SLOW_RATE = 0.5  # (rad/s) while the flow is below the desired flow
    FLOW_GAIN = 1.5  # (1/s) desired flow per ball still to pour
    MIN_FLOW = 3.0  # (balls/s)
    MAX_FLOW = 25.0  # (balls/s)
    FLOW_WINDOW = 0.2  # (s) over which the flow is measured
    BACK_RATE = 2.5  # (rad/s) when tilting back (about joint 7's 2.61 rad/s limit)
    SHORTFALL = 5  # balls the main pour stops short of the target, topped up slowly
    SETTLE = 0.3  # (s) after a tilt back before the count is trusted
    BACK_MARGIN = 0.5  # (rad) below the angle at which the flow started
    SAFE_TILT = 1.35  # (rad) below it nothing leaves through the spout notch
    DEADLINE = 5.7  # (s) no pouring after this
    APPROACH_MARGIN = 0.25  # (rad) below the predicted flow angle, where tilting slows

    task: GranularPouringTask

    def __init__(
        self,
        task: GranularPouringTask,
        lead: int,
        speed: float,
        tremor: NDArray[np.float64] | None,
    ) -> None:
        super().__init__(task)
        self.lead = lead
        self.speed = speed
        self.tremor = tremor
        self.tilt = 0.0
        self.flow_angle: float | None = None
        self.settled_since: float | None = None
        self.step = 0
        self.poured: list[int] = []

    @staticmethod
    def expected_in_mug(env: LfdEnv) -> int:
        """Balls in the mug plus those in the air above it (they will land in it)."""
        task = cast(GranularPouringTask, env.task)
        return cast(PouringPhysics, env.physics).expected_in_mug(task.n_balls)

    @staticmethod
    def extra_after_stop(flow: float, left: int) -> float:
        """Balls that still leave after the tilt back, from the flow (balls/s) and the balls left.

        ``a flow + b left + c``, a least-squares fit (:func:`fit_stop_rule`) of the stops
        measured by ``scripts/fit_pouring_stops.py`` and shipped beside this module
        (``pouring_stops.json``: 20 stops, fills 0.5-1, after 10-40 balls).
        """
        fit = stop_rule()
        return fit["flow"] * flow + fit["left"] * left + fit["constant"]

    @staticmethod
    def predicted_flow_angle(n_balls: int) -> float:
        """Tilt (rad) at which the first balls leave the pitcher, by fill.

        A linear fit of measurements with a slow ramp (0.25 rad/s): 2.50 rad for 5 balls,
        2.04 for 40, 1.76 for 70, 1.60 for 100 (``scripts/bench_pouring_physics.py``
        prints the measurement).
        """
        return 2.5 - 0.009 * n_balls

    def __call__(self, env: LfdEnv) -> Reference:
        task = self.task
        dt = task.control_dt
        t0 = env.physics.time
        t1 = t0 + dt
        target = task.target
        if self.phase == "approach":
            return self._approach(env, t0, t1)
        expected = self.expected_in_mug(env)
        left = task.count(env.physics)["balls_left"]
        self.poured.append(task.n_balls - left)
        window = max(int(round(self.FLOW_WINDOW / dt)), 1)
        recent = self.poured[-window - 1 :]
        flow = (recent[-1] - recent[0]) / (dt * max(len(recent) - 1, 1))
        feasible_goal = min(target, task.n_balls)
        if t0 >= self.DEADLINE and self.phase in ("tilt", "pour", "resume", "return"):
            self.phase = "back"
        if self.phase in ("tilt", "return"):
            # Fast until just before the flow (first time: the angle at which balls start
            # to leave, predicted from the fill; later: the measured one), then slowly.
            if self.phase == "tilt":
                close = self.tilt >= self.predicted_flow_angle(task.n_balls) - self.APPROACH_MARGIN
            else:
                close = False
            self.tilt += (self.SLOW_RATE if close else self.FAST_RATE) * self.speed * dt
            if self.phase == "tilt" and task.n_balls - left > 0:
                self.flow_angle = self.tilt
                self.phase = "pour"
            elif (
                self.phase == "return"
                and self.flow_angle is not None
                and self.tilt >= self.flow_angle - 0.15
            ):
                self.phase = "resume"
        elif self.phase in ("pour", "resume"):
            # The desired flow shrinks with the balls still to pour (a proportional
            # controller on the count), so that the stop is precise.
            remaining = max(target - expected, 0)
            desired = (
                float(np.clip(self.FLOW_GAIN * remaining, self.MIN_FLOW, self.MAX_FLOW))
                * self.speed
            )
            if self.phase == "resume":
                desired = self.MIN_FLOW * self.speed
            if flow < desired:
                self.tilt += self.SLOW_RATE * self.speed * dt
            # Stop short on the main pour and top up slowly afterwards; anticipate the
            # balls that still leave after the tilt back (a fit of measurements).
            goal = (
                target
                if self.phase == "resume" or target <= self.SHORTFALL + 2
                else target - self.SHORTFALL
            )
            if (
                expected + self.extra_after_stop(flow, left) >= goal - self.lead
                and target <= task.n_balls
            ):
                self.phase = "back"
        elif self.phase == "back":
            flow_angle = self.flow_angle if self.flow_angle is not None else self.tilt
            stop = min(flow_angle - self.BACK_MARGIN, self.SAFE_TILT)
            self.tilt = max(self.tilt - self.BACK_RATE * dt, max(stop, 0.0))
            if self.tilt <= max(stop, 0.0) + 1e-9:
                self.phase = "hold"
                self.settled_since = t1
        elif self.phase == "hold":
            settled = self.settled_since is not None and t1 - self.settled_since > self.SETTLE
            if settled and expected < feasible_goal - 1 and left > 0 and t1 < self.DEADLINE - 0.7:
                self.phase = "return"
        if left == 0 and self.phase in ("tilt", "pour", "resume", "return"):
            self.phase = "hold"
            self.settled_since = t1
        self.tilt = float(np.clip(self.tilt, 0.0, MAX_TILT))
        command = self.tilt
        if self.tremor is not None:
            command += float(self.tremor[min(self.step, len(self.tremor) - 1)])
        self.step += 1
        return self._segment(env, self.values(float(np.clip(command, 0.0, MAX_TILT))), t0, t1)


class PitcherOracle:
    """The scripted closed-loop teacher of a pitcher world: one pourer per demonstration.

    Parameters
    ----------
    env : gymnasium.Env
        An environment of the world (:attr:`world`) the demonstrations are executed in.
    variability : TeleoperationVariability, optional
        Human-like variability; by default on for 1D (teleoperation in the thesis) and
        off for 2D and 3D (a scripted controller in the thesis).

    Raises
    ------
    TypeError
        If ``env`` is not an environment of :attr:`world`.
    """

    #: The task of the environments this teacher demonstrates in.
    world: ClassVar[type[PitcherTask]]

    def __init__(
        self, env: gym.Env[Any, Any], *, variability: TeleoperationVariability | None = None
    ) -> None:
        self.env = env
        task = unwrap(env).task
        if not isinstance(task, self.world):
            raise TypeError(
                f"{type(self).__name__} needs an environment of {self.world.__name__}, "
                f"found one of {type(task).__name__}"
            )
        if variability is None and task.config.context_dims == 1:
            variability = TeleoperationVariability()
        self.variability = variability

    def _control_times(self) -> NDArray[np.float64]:
        """The start times (s) of an episode's control periods, and two more."""
        base = unwrap(self.env)
        n = int(round(base.episode_duration / base.task.control_dt)) + 2
        return np.asarray(base.task.control_dt * np.arange(n), dtype=np.float64)

    def _pour(
        self, make_pourer: Callable[[], CommandStream], context: ArrayLike, info: dict[str, Any]
    ) -> Demonstration:
        """The recorded pour of a pourer made at the episode's start, ``info`` added."""
        base = unwrap(self.env)
        pourers: list[CommandStream] = []

        def policy(env: LfdEnv) -> Reference:
            # Made after the reset: the start pose and the fill are the episode's.
            if not pourers:
                pourers.append(make_pourer())
            return pourers[0](env)

        rollout = execute(base, policy, context=context)
        return dataclasses.replace(
            rollout,
            commanded=pourers[0].commanded(base.task.movement_columns),
            info={**rollout.info, **info},
        )


class PouringOracle(PitcherOracle):
    """Scripted closed-loop pouring teacher of ``lfd/PandaPouring{1,2,3}D-v0``.

    Parameters
    ----------
    env : gymnasium.Env
        The pouring environment the demonstrations are executed in.
    lead : int, default 0
        Balls before the target at which the pourer tilts back.
    variability : TeleoperationVariability, optional
        Human-like variability; by default on for 1D (teleoperation in the thesis) and
        off for 2D and 3D (a scripted controller in the thesis).
    """

    world = GranularPouringTask

    def __init__(
        self,
        env: gym.Env[Any, Any],
        *,
        lead: int = 0,
        variability: TeleoperationVariability | None = None,
    ) -> None:
        super().__init__(env, variability=variability)
        self.lead = lead

    def demonstrate(self, context: ArrayLike, rng: np.random.Generator) -> Demonstration:
        """A recorded pour at ``context``; ``info`` adds the oracle's ``lead`` and ``speed``."""
        task = cast(GranularPouringTask, unwrap(self.env).task)
        lead, speed, tremor = self.lead, 1.0, None
        if self.variability is not None:
            var = self.variability
            speed = float(rng.uniform(*var.speed_range))
            # Teleoperators stop a little early rather than overfill, then top up.
            lead = self.lead + int(rng.integers(0, var.lead_jitter + 1))
            tremor = var.tremor_series(rng, self._control_times())
        info = {"oracle_lead": lead, "oracle_speed": speed}
        return self._pour(lambda: _Pourer(task, lead, speed, tremor), context, info)
