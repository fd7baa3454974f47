"""The rhythmic teacher of thesis chapter 3: polishing, 8-shape drawing and wiping.

The oracle plays a human giving one long kinesthetic demonstration: it drives the
tcp with the impedance controller along an *intended* path, and the demonstration
is what the robot *recorded* (:func:`lfd_envs.execute`), as in thesis 3.5.1.

Intended paths (``kind``):

* ``"polishing"``: an ellipse in the board plane, in contact with the board; one
  frequency per coordinate (x = a cos phi, y = b sin phi).
* ``"eight"``: a 1:2 figure eight (u = A sin phi, v = A sin 2 phi) drawn in the air
  in a vertical plane at 45 deg to x, spanned by (1, 1, 1)/sqrt(3) and
  (1, 1, -2)/sqrt(6), so that every coordinate carries both frequencies.
* ``"wiping"``: a 1:2 figure eight on the board, in contact, sized so that the
  12 cm x 5 cm eraser sweeps the whole 20 cm x 40 cm ink area.

Human-like variability (:class:`HumanVariability`, all seeded by the ``rng`` given to
:meth:`RhythmicOracle.demonstrate`): slow drifts (sums of 4 sinusoids with periods
between 12 s and 60 s and random phases, normalised to [-1, 1]) of the period
(+-10 % around 2 s), of each amplitude (+-15 %), of the relative phase of the two
components (+-0.4 rad) and of the centre (+-2 cm in the pattern plane), plus tremor
(band-limited 6-9 Hz, 1 mm RMS per in-plane coordinate). Every demonstration starts
at the context (the initial tool position): a 2.5 s minimum-jerk approach to the
pattern centre, then the rhythm fades in over 1.5 s. The first ``LEAD_IN`` = 5 s
(approach, fade-in, 1 s of settling) are not part of the rhythmic data.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.control.reference import minimum_jerk
from lfd_envs.domains.wiping.task import BOARD_CENTER, CONTACT_HEIGHT
from lfd_envs.environment import unwrap
from lfd_envs.execution import execute
from lfd_envs.records import TCP_POSITION_COLUMNS, Demonstration, Trajectory

Kind = Literal["polishing", "eight", "wiping"]
KINDS: tuple[Kind, ...] = ("polishing", "eight", "wiping")
#: Duration (s) of each kind's demonstration in the thesis (3.5.2-3.5.4).
DEFAULT_DURATIONS: dict[str, float] = {"polishing": 180.0, "eight": 180.0, "wiping": 120.0}
APPROACH_TIME = 2.5  # (s) minimum-jerk move from the start position to the pattern centre
FADE_IN_TIME = 1.5  # (s) the rhythm's amplitude grows from 0 to 1
LEAD_IN = 5.0  # (s) approach + fade-in + settling, excluded from the rhythmic data
PATH_RATE = 100.0  # (Hz) sampling of the intended path handed to the controller


@dataclass(frozen=True)
class HumanVariability:
    """How the simulated teacher departs from a perfect rhythm (see the module docstring)."""

    period: float = 2.0  # (s)
    period_drift: float = 0.10  # relative
    amplitude_drift: float = 0.15  # relative
    phase_drift: float = 0.4  # (rad)
    centre_drift: float = 0.02  # (m)
    tremor: float = 0.001  # (m) RMS
    drift_periods: tuple[float, float] = (12.0, 60.0)  # (s)
    tremor_band: tuple[float, float] = (6.0, 9.0)  # (Hz)


_Components = tuple[NDArray[np.float64], NDArray[np.float64]]


@dataclass(frozen=True)
class Pattern:
    """A rhythmic pattern: two unit components in a plane, scaled and placed in the world."""

    centre: tuple[float, float, float]  # (m)
    amplitudes: tuple[float, float]  # (m) of the u and v components
    shape: Callable[
        [NDArray[np.float64], NDArray[np.float64]], tuple[NDArray[np.float64], NDArray[np.float64]]
    ]
    plane: tuple[tuple[float, float, float], tuple[float, float, float]]  # world axes of u and v
    in_contact: bool


def _ellipse(phase_u: NDArray[np.float64], phase_v: NDArray[np.float64]) -> _Components:
    return np.cos(phase_u), np.sin(phase_v)


def _eight(phase_u: NDArray[np.float64], phase_v: NDArray[np.float64]) -> _Components:
    return np.sin(phase_u), np.sin(2 * phase_v)


# Plane of the 8-shape: vertical, at 45 deg to x. With equal amplitudes, every
# coordinate carries both frequencies with comparable energy (25-67 % at 2f).
_EIGHT_U = (1 / np.sqrt(3), 1 / np.sqrt(3), 1 / np.sqrt(3))
_EIGHT_V = (1 / np.sqrt(6), 1 / np.sqrt(6), -2 / np.sqrt(6))

PATTERNS: dict[str, Pattern] = {
    # Ellipse of 12 cm x 20 cm on the board.
    "polishing": Pattern(
        (BOARD_CENTER[0], BOARD_CENTER[1], CONTACT_HEIGHT), (0.06, 0.10), _ellipse,
        ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)), True,
    ),
    # Figure eight of 24 cm x 24 cm in the air, centred 28 cm above the board.
    "eight": Pattern(
        (BOARD_CENTER[0], BOARD_CENTER[1], CONTACT_HEIGHT + 0.28), (0.12, 0.12), _eight,
        (_EIGHT_U, _EIGHT_V), False,
    ),
    # Figure eight on the board: +-18 cm along y (long strokes), +-6 cm along x.
    "wiping": Pattern(
        (BOARD_CENTER[0], BOARD_CENTER[1], CONTACT_HEIGHT), (0.18, 0.06), _eight,
        ((0.0, 1.0, 0.0), (1.0, 0.0, 0.0)), True,
    ),
}  # fmt: skip


def slow_drift(
    rng: np.random.Generator,
    time: NDArray[np.float64],
    periods: tuple[float, float],
    n_terms: int = 4,
) -> NDArray[np.float64]:
    """A smooth random signal in [-1, 1]: a normalised sum of sinusoids of slow periods.

    Parameters
    ----------
    rng : numpy Generator
        Source of the frequencies, amplitudes and phases.
    time : ndarray of shape (n,)
        Time stamps (s).
    periods : (float, float)
        Range of the sinusoids' periods (s).
    n_terms : int, default 4
        Number of sinusoids.

    Returns
    -------
    ndarray of shape (n,)
    """
    frequencies = 1.0 / rng.uniform(periods[0], periods[1], n_terms)
    weights = rng.uniform(0.5, 1.0, n_terms)
    phases = rng.uniform(0.0, 2 * np.pi, n_terms)
    signal = np.sin(2 * np.pi * np.outer(time, frequencies) + phases) @ weights
    return signal / weights.sum()


def tremor(
    rng: np.random.Generator, time: NDArray[np.float64], rms: float, band: tuple[float, float]
) -> NDArray[np.float64]:
    """Band-limited tremor of RMS ``rms`` (m): 8 sinusoids with frequencies in ``band`` (Hz)."""
    n_terms = 8
    frequencies = rng.uniform(band[0], band[1], n_terms)
    phases = rng.uniform(0.0, 2 * np.pi, n_terms)
    # Each unit sinusoid has mean square 1/2, so the sum of 8 has mean square 4.
    return rms / 2.0 * np.sin(2 * np.pi * np.outer(time, frequencies) + phases).sum(axis=1)


def intended_path(
    kind: str,
    duration: float,
    rng: np.random.Generator,
    *,
    start: ArrayLike | None = None,
    variability: HumanVariability | None = None,
    rate: float = PATH_RATE,
) -> Trajectory:
    """The teacher's intended tcp path: approach, fade-in, then ``duration`` s of rhythm.

    Parameters
    ----------
    kind : {"polishing", "eight", "wiping"}
        The pattern.
    duration : float
        Seconds of rhythm after the lead-in of :data:`LEAD_IN` s.
    rng : numpy Generator
        Source of the variability (and of the initial phase).
    start : array-like of shape (3,), optional
        Where the tcp starts; the path begins with an approach from there.
    variability : HumanVariability, optional
        Defaults to :class:`HumanVariability` ().
    rate : float, default 100
        Sampling rate of the returned path (Hz).

    Returns
    -------
    Trajectory
        Columns ``tcp_x, tcp_y, tcp_z`` from time 0 to ``LEAD_IN + duration``.
    """
    if kind not in PATTERNS:
        raise ValueError(f"kind must be one of {KINDS}, found {kind!r}")
    if not duration > 0:
        raise ValueError(f"duration must be > 0 s, found {duration}")
    pattern = PATTERNS[kind]
    var = HumanVariability() if variability is None else variability
    time = np.arange(0.0, LEAD_IN + duration + 0.5 / rate, 1.0 / rate)
    rhythm_start = APPROACH_TIME
    t = np.maximum(time - rhythm_start, 0.0)

    def drift() -> NDArray[np.float64]:
        return slow_drift(rng, time, var.drift_periods)

    period = var.period * (1.0 + var.period_drift * drift())
    phase = rng.uniform(0.0, 2 * np.pi) + 2 * np.pi * np.concatenate(
        [[0.0], np.cumsum(np.diff(time) / period[1:])]
    )
    phase_v = phase + var.phase_drift * drift()
    amplitude_u = pattern.amplitudes[0] * (1.0 + var.amplitude_drift * drift())
    amplitude_v = pattern.amplitudes[1] * (1.0 + var.amplitude_drift * drift())
    fade = minimum_jerk(np.zeros(1), np.ones(1), t / FADE_IN_TIME)[:, 0]
    unit_u, unit_v = pattern.shape(phase, phase_v)
    axis_u, axis_v = np.asarray(pattern.plane[0]), np.asarray(pattern.plane[1])
    # The components oscillate about their mean over a period, so fade in around it.
    offset_u, offset_v = (1.0, 0.0) if pattern.shape is _ellipse else (0.0, 0.0)
    u = fade * amplitude_u * (unit_u - offset_u * (1 - fade))
    v = fade * amplitude_v * (unit_v - offset_v)
    centre = (
        np.asarray(pattern.centre)
        + var.centre_drift * np.outer(drift(), axis_u)
        + var.centre_drift * np.outer(drift(), axis_v)
    )
    shake = np.outer(tremor(rng, time, var.tremor, var.tremor_band), axis_u) + np.outer(
        tremor(rng, time, var.tremor, var.tremor_band), axis_v
    )
    path = centre + np.outer(u, axis_u) + np.outer(v, axis_v) + fade[:, None] * shake
    if start is not None:
        start_point = np.asarray(start, dtype=np.float64)
        approach = minimum_jerk(start_point, path[time <= rhythm_start][-1], time / APPROACH_TIME)
        before = time <= rhythm_start
        path[before] = approach[before]
    return Trajectory(time, path, TCP_POSITION_COLUMNS)


class RhythmicOracle:
    """The kinesthetic teacher of ``lfd/PandaWiping-v0`` (see the module docstring).

    Parameters
    ----------
    env : gymnasium.Env
        A ``lfd/PandaWiping-v0`` environment; demonstrations are executed there.
    variability : HumanVariability, optional
        The teacher's variability.
    """

    def __init__(self, env: gym.Env[Any, Any], variability: HumanVariability | None = None) -> None:
        self.env = env
        self.variability = HumanVariability() if variability is None else variability

    def demonstrate(
        self,
        context: ArrayLike,
        rng: np.random.Generator,
        *,
        kind: str = "wiping",
        duration: float | None = None,
        ink: ArrayLike | None = None,
    ) -> Demonstration:
        """One long demonstration starting from the tool position ``context``.

        Parameters
        ----------
        context : array-like of shape (3,)
            Initial tcp position (inside the env's context space).
        rng : numpy Generator
            Drives the variability and the ink pattern (through the reset seed).
        kind : {"polishing", "eight", "wiping"}, default "wiping"
            The pattern.
        duration : float, optional
            Seconds of rhythm; the thesis's duration of ``kind`` by default
            (:data:`DEFAULT_DURATIONS`).
        ink : array-like of bool, shape (20, 40), optional
            Ink pattern; drawn from the reset seed otherwise.

        Returns
        -------
        Demonstration
            The recorded rollout (20 Hz, from time 0, lead-in included); ``info``
            adds ``kind``, ``lead_in`` (s) and the variability parameters.
        """
        if kind not in PATTERNS:
            raise ValueError(f"kind must be one of {KINDS}, found {kind!r}")
        seconds = DEFAULT_DURATIONS[kind] if duration is None else float(duration)
        base = unwrap(self.env)
        path = intended_path(kind, seconds, rng, start=context, variability=self.variability)
        options: dict[str, Any] = {"episode_duration": LEAD_IN + seconds}
        if ink is not None:
            options["ink"] = ink
        seed = int(rng.integers(2**31 - 1))
        rollout = execute(base, path, context=context, seed=seed, options=options)
        info = dict(rollout.info)
        info.update(
            {
                "kind": kind,
                "lead_in": LEAD_IN,
                "variability": dataclasses.asdict(self.variability),
                "reset_seed": seed,
            }
        )
        return dataclasses.replace(rollout, info=info)
