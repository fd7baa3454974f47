"""The three rhythmic datasets of thesis chapter 3 (polishing, 8-shape, wiping).

Each dataset is one long demonstration recorded from the simulated robot by the
:class:`~lfd_envs.oracles.rhythmic.RhythmicOracle` (20 Hz tcp positions, the
*recorded* ones), cut as in thesis 3.5.1 into windows of T = 120 samples (6 s) with
a stride of 10 samples. The lead-in (approach and fade-in,
:data:`~lfd_envs.oracles.rhythmic.LEAD_IN` s) is excluded from the windows.
Everything is regenerated deterministically from the seed.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.data.storage import load_arrays, save_arrays
from lfd_envs.env import unwrap
from lfd_envs.oracles.rhythmic import DEFAULT_DURATIONS, KINDS, LEAD_IN, RhythmicOracle
from lfd_envs.records import TCP_POSITION_COLUMNS, Trajectory

WINDOW_LENGTH = 120  # samples (6 s at 20 Hz), thesis 3.5.1
WINDOW_STRIDE = 10  # samples


def cut_windows(
    positions: ArrayLike, length: int = WINDOW_LENGTH, stride: int = WINDOW_STRIDE
) -> NDArray[np.float64]:
    """Sliding windows over a long demonstration (thesis 3.5.1).

    Parameters
    ----------
    positions : array-like of shape (n_samples, D)
        The demonstration.
    length, stride : int
        Window length and step, in samples.

    Returns
    -------
    ndarray of shape ((n_samples - length) // stride + 1, length, D)
        Copies, so that the windows do not alias the input.
    """
    data = np.asarray(positions, dtype=np.float64)
    if data.ndim != 2:
        raise ValueError(f"positions must have shape (n_samples, D), found {data.shape}")
    if length < 1 or stride < 1:
        raise ValueError(f"length and stride must be >= 1, found {length} and {stride}")
    if data.shape[0] < length:
        raise ValueError(f"a window needs {length} samples, the demonstration has {data.shape[0]}")
    starts = np.arange(0, data.shape[0] - length + 1, stride)
    return np.stack([data[s : s + length] for s in starts])


def fundamental_bin(power: ArrayLike, relative: float = 0.25) -> int:
    """The lowest non-zero frequency bin whose power is at least ``relative`` of the peak.

    Parameters
    ----------
    power : array-like of shape (n_bins,)
        Power spectrum (bin 0 = DC, ignored).
    relative : float, default 0.25
        Threshold relative to the strongest non-DC bin.
    """
    spectrum = np.asarray(power, dtype=np.float64)[1:]
    if spectrum.size == 0 or not np.any(spectrum > 0):
        raise ValueError("the signal has no non-constant component")
    return int(np.nonzero(spectrum >= relative * spectrum.max())[0][0]) + 1


def cut_periods(positions: ArrayLike, length: int = 40) -> NDArray[np.float64]:
    """Aligned one-period demonstrations, as the thesis prepares data for ProMP-VM (3.5.2).

    The fundamental frequency of the recording is found by FFT (:func:`fundamental_bin`:
    harmonics such as the 2f of an 8-shape can carry more power); the coordinate with the
    most power there is band-pass filtered around it (+-30 %, which follows a drifting
    period), and every upward zero crossing of the filtered signal starts a period.
    Each period is resampled to ``length`` samples by linear interpolation.

    Parameters
    ----------
    positions : array-like of shape (n_samples, D)
    length : int, default 40
        Samples per period after resampling (about one 2 s period at 20 Hz).

    Returns
    -------
    ndarray of shape (n_periods, length, D)
    """
    data = np.asarray(positions, dtype=np.float64)
    if data.ndim != 2 or data.shape[0] < 4:
        raise ValueError(f"positions must have shape (n_samples >= 4, D), found {data.shape}")
    centred = data - data.mean(axis=0)
    spectrum = np.fft.rfft(centred, axis=0)
    power = np.abs(spectrum) ** 2
    k0 = fundamental_bin(power.sum(axis=1))
    dim = int(np.argmax(power[k0]))
    # A band of +-30 % around the dominant frequency follows the drifting period.
    low, high = max(int(0.7 * k0), 1), int(np.ceil(1.3 * k0)) + 1
    band = np.zeros_like(spectrum[:, dim])
    band[low:high] = spectrum[low:high, dim]
    phase_signal = np.fft.irfft(band, n=data.shape[0])
    starts = np.nonzero((phase_signal[:-1] < 0) & (phase_signal[1:] >= 0))[0] + 1
    if starts.size < 2:
        raise ValueError("fewer than two periods found in the recording")
    periods = []
    for begin, end in zip(starts[:-1], starts[1:], strict=True):
        t = np.linspace(begin, end, length, endpoint=False)
        periods.append(
            np.column_stack(
                [np.interp(t, np.arange(data.shape[0]), data[:, d]) for d in range(data.shape[1])]
            )
        )
    return np.stack(periods)


@dataclass(frozen=True)
class RhythmicDataset:
    """One long rhythmic demonstration and its windows.

    Attributes
    ----------
    kind : str
        ``"polishing"``, ``"eight"`` or ``"wiping"``.
    recording : Trajectory
        Everything the robot recorded at 20 Hz from time 0 (lead-in included).
    windows : ndarray of shape (n_windows, 120, 3)
        Tcp-position windows after the lead-in (read-only).
    metadata : Mapping[str, Any]
        Seed, durations, window settings, start position, variability, outcome.
    """

    kind: str
    recording: Trajectory
    windows: NDArray[np.float64]
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        windows = np.array(self.windows, dtype=np.float64)
        windows.setflags(write=False)
        object.__setattr__(self, "windows", windows)
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))

    @property
    def positions(self) -> NDArray[np.float64]:
        """Recorded tcp positions after the lead-in, shape (n_samples, 3)."""
        keep = self.recording.time >= self.metadata.get("lead_in", LEAD_IN) - 1e-9
        return np.array(self.recording[list(TCP_POSITION_COLUMNS)][keep])

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the dataset as a compressed npz (see :mod:`lfd_envs.data.storage`)."""
        arrays = {
            "recording_time": np.asarray(self.recording.time),
            "recording_values": np.asarray(self.recording.values),
            "windows": np.asarray(self.windows),
        }
        metadata = {
            **self.metadata,
            "kind": f"rhythmic-{self.kind}",
            "columns": list(self.recording.columns),
        }
        return save_arrays(path, arrays, metadata)

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> RhythmicDataset:
        """Read a dataset written by :meth:`save`."""
        arrays, metadata = load_arrays(path)
        kind = str(metadata.get("kind", ""))
        if not kind.startswith("rhythmic-"):
            raise ValueError(f"{path} holds a {kind!r} dataset, expected a rhythmic one")
        columns = tuple(metadata.pop("columns"))
        recording = Trajectory(arrays["recording_time"], arrays["recording_values"], columns)
        return cls(kind.removeprefix("rhythmic-"), recording, arrays["windows"], metadata)


def make_rhythmic_dataset(
    kind: str,
    *,
    seed: int = 0,
    duration: float | None = None,
    length: int = WINDOW_LENGTH,
    stride: int = WINDOW_STRIDE,
    env: gym.Env[Any, Any] | None = None,
) -> RhythmicDataset:
    """Record one long demonstration of ``kind`` and cut it into windows.

    Parameters
    ----------
    kind : {"polishing", "eight", "wiping"}
        Which demonstration.
    seed : int, default 0
        Seeds the start position (drawn from the env's context space), the teacher's
        variability and the ink pattern. The same seed gives the same dataset.
    duration : float, optional
        Seconds of rhythm; the thesis's (3 min, 3 min, 2 min) by default.
    length, stride : int
        Window settings (samples).
    env : gymnasium.Env, optional
        A ``lfd/PandaWiping-v0`` env to record on; a new one by default.

    Returns
    -------
    RhythmicDataset
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, found {kind!r}")
    if env is None:
        from lfd_envs.envs import make_wiping

        env = make_wiping()
    base = unwrap(env)
    oracle = base.oracle if isinstance(base.oracle, RhythmicOracle) else RhythmicOracle(base)
    rng = np.random.default_rng(seed)
    space = base.context_space
    start = rng.uniform(space.low, space.high)
    seconds = DEFAULT_DURATIONS[kind] if duration is None else float(duration)
    demonstration = oracle.demonstrate(start, rng, kind=kind, duration=seconds)
    keep = demonstration.trajectory.time >= LEAD_IN - 1e-9
    positions = demonstration.trajectory[list(TCP_POSITION_COLUMNS)][keep]
    windows = cut_windows(positions, length, stride)
    metadata = {
        "seed": int(seed),
        "duration": seconds,
        "lead_in": LEAD_IN,
        "rate": 1.0 / base.task.control_dt,
        "window_length": int(length),
        "window_stride": int(stride),
        "start": start.tolist(),
        "task_cost": demonstration.task_cost,
        "outcome": {k: v for k, v in demonstration.info.items() if k != "variability"},
        "variability": demonstration.info["variability"],
    }
    return RhythmicDataset(kind, demonstration.trajectory, windows, metadata)
