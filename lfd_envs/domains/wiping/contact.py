"""The eraser's raw contact force at every physics step, over a demonstration of the teacher.

The task reads the eraser-board normal force only through its 10-ms pressure filter
(:meth:`~lfd_envs.domains.wiping.task.WipingTask.after_substep`), which hides how steady
the contact is underneath. These functions record the unfiltered force of every physics
step of a :class:`~lfd_envs.domains.wiping.oracle.RhythmicOracle` demonstration (from the
touch sensor's history, which holds exactly the per-step contact force), pick out the
steady parts of its strokes and summarise the force there (mean, spread, zero-force steps,
dominant frequency). ``scripts/diagnose_wiping_contact.py`` prints them;
``tests/envs/test_wiping.py`` bounds them.

Only public names that older versions of the package have too are used (``LfdEnv``,
``WipingTask``, ``RhythmicOracle``, ``WipingPhysics.touch_history``), so that the script
can measure an older checkout with this module.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.domains.wiping.oracle import LEAD_IN, RhythmicOracle
from lfd_envs.domains.wiping.physics import WipingPhysics
from lfd_envs.domains.wiping.task import WipingTask
from lfd_envs.environment import LfdEnv
from lfd_envs.physics import Physics
from lfd_envs.records import Demonstration

#: A stroke is steady where the tcp's speed along the long strokes (world y) is at least
#: this fraction of its largest value in the rhythm: for y = A sin(phi), |cos(phi)| >= 0.8,
#: the middle 40 % of every stroke (within 0.6 A of the pattern's centre).
STEADY_SPEED_FRACTION = 0.8
#: (Hz) the dominant frequency of the force is looked for above this, clear of the
#: rhythm (0.5 Hz strokes) and its first harmonics.
MIN_FREQUENCY = 5.0


@dataclass(frozen=True)
class ContactRecord:
    """The raw contact force of every physics step of one demonstration.

    Attributes
    ----------
    time : ndarray of shape (n_steps,)
        Time (s) of the state whose contacts the force is of, one per physics step.
    force : ndarray of shape (n_steps,)
        Eraser-board normal force (N), unfiltered.
    demonstration : Demonstration
        The recorded demonstration (20 Hz tcp positions, cost, outcome).
    """

    time: NDArray[np.float64]
    force: NDArray[np.float64]
    demonstration: Demonstration


@dataclass(frozen=True)
class ForceStatistics:
    """Summary of a contact force sampled at every physics step.

    Attributes
    ----------
    n_steps : int
        Number of samples.
    mean, std : float
        Mean and standard deviation (N).
    ratio : float
        ``std / mean`` (inf when the mean is 0).
    zero_fraction : float
        Share of the steps without any contact force.
    dominant_frequency : float
        (Hz) the frequency of the largest peak of the force's periodogram above
        :data:`MIN_FREQUENCY` (nan when the samples are too few to resolve it).
    mean_on_steps, mean_off_steps : float
        Mean length (physics steps) of the runs with and without force (0 when none).
    """

    n_steps: int
    mean: float
    std: float
    ratio: float
    zero_fraction: float
    dominant_frequency: float
    mean_on_steps: float
    mean_off_steps: float


def record_contact(
    context: ArrayLike,
    rng: np.random.Generator,
    *,
    duration: float = 4.0,
    task: WipingTask | None = None,
) -> ContactRecord:
    """Run one wiping demonstration of the teacher and record the contact force per step.

    Parameters
    ----------
    context : array-like of shape (3,)
        Initial tcp position (m).
    rng : numpy Generator
        The teacher's variability and the ink (as
        :meth:`~lfd_envs.domains.wiping.oracle.RhythmicOracle.demonstrate`).
    duration : float, default 4
        Seconds of rhythm after the lead-in of ``LEAD_IN`` s.
    task : WipingTask, optional
        The task to build the env of (a fresh ``WipingTask()`` by default); its
        ``after_substep`` is wrapped on this instance to read the touch history.

    Returns
    -------
    ContactRecord
    """
    task = WipingTask() if task is None else task
    times: list[NDArray[np.float64]] = []
    forces: list[NDArray[np.float64]] = []
    erase = task.after_substep
    last = -np.inf

    def recorded(physics: Physics) -> None:
        nonlocal last
        stamps, values = cast(WipingPhysics, physics).touch_history()
        fresh = stamps > last
        if fresh.any():
            last = float(stamps[-1])
            times.append(np.array(stamps[fresh]))
            forces.append(np.array(values[fresh]))
        erase(physics)

    task.after_substep = recorded  # type: ignore[method-assign]
    env = LfdEnv(task, oracle=RhythmicOracle)
    try:
        demonstration = env.oracle.demonstrate(context, rng, kind="wiping", duration=duration)
    finally:
        env.close()
    time, force = np.concatenate(times), np.concatenate(forces)
    keep = time >= 0.0  # a fresh MjData's history may hold placeholders before t = 0
    return ContactRecord(time[keep], force[keep], demonstration)


def steady_strokes(record: ContactRecord) -> list[slice]:
    """The steady middles of the demonstration's strokes, as slices of ``record``'s steps.

    Where the tcp's recorded speed along world y is at least
    :data:`STEADY_SPEED_FRACTION` of its largest value after the lead-in (the speed is
    the 20-Hz recording's central difference, interpolated to the physics steps); runs
    shorter than 0.1 s are left out.
    """
    trajectory = record.demonstration.trajectory
    t = np.asarray(trajectory.time)
    y = np.asarray(trajectory["tcp_y"], dtype=np.float64)
    speed = np.abs(np.interp(record.time, t, np.gradient(y, t)))
    rhythm = record.time >= LEAD_IN
    if not rhythm.any():
        return []
    steady = rhythm & (speed >= STEADY_SPEED_FRACTION * speed[rhythm].max())
    edges = np.flatnonzero(np.diff(np.concatenate([[0], steady.astype(np.int8), [0]])))
    dt = float(np.median(np.diff(record.time)))
    return [
        slice(int(a), int(b))
        for a, b in zip(edges[::2], edges[1::2], strict=True)
        if (b - a) * dt >= 0.1
    ]


def force_statistics(force: ArrayLike, dt: float) -> ForceStatistics:
    """Mean, spread, zero-force share, dominant frequency and runs of a per-step force.

    Parameters
    ----------
    force : array-like of shape (n_steps,)
        Normal force (N) at consecutive physics steps.
    dt : float
        Physics time step (s).
    """
    values = np.asarray(force, dtype=np.float64).ravel()
    mean, std = float(values.mean()), float(values.std())
    touching = values > 0.0
    frequencies = np.fft.rfftfreq(values.size, dt)
    power = np.abs(np.fft.rfft(values - mean)) ** 2
    above = frequencies >= MIN_FREQUENCY
    dominant = float(frequencies[above][np.argmax(power[above])]) if above.any() else np.nan
    edges = np.flatnonzero(np.diff(touching.astype(np.int8))) + 1
    runs = np.split(touching, edges)
    on = [run.size for run in runs if run[0]]
    off = [run.size for run in runs if not run[0]]
    return ForceStatistics(
        n_steps=int(values.size),
        mean=mean,
        std=std,
        ratio=std / mean if mean > 0 else float("inf"),
        zero_fraction=float(1.0 - touching.mean()),
        dominant_frequency=dominant,
        mean_on_steps=float(np.mean(on)) if on else 0.0,
        mean_off_steps=float(np.mean(off)) if off else 0.0,
    )


def stroke_statistics(record: ContactRecord) -> dict[str, Any]:
    """:func:`force_statistics` of every steady stroke, of all of them and of the rhythm.

    Returns
    -------
    dict
        ``strokes``: one :class:`ForceStatistics` per steady stroke (in time order),
        ``steady``: of their samples pooled, ``rhythm``: of every step after the lead-in.
    """
    dt = float(np.median(np.diff(record.time)))
    strokes = steady_strokes(record)
    pooled = np.concatenate([record.force[s] for s in strokes]) if strokes else np.zeros(0)
    return {
        "strokes": [force_statistics(record.force[s], dt) for s in strokes],
        "steady": force_statistics(pooled, dt) if pooled.size else None,
        "rhythm": force_statistics(record.force[record.time >= LEAD_IN], dt),
    }
