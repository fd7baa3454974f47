"""The three rhythmic datasets of thesis chapter 3 (polishing, 8-shape, wiping).

Each dataset is one long demonstration recorded from the simulated robot by the
:class:`~lfd_envs.domains.wiping.oracle.RhythmicOracle` (20 Hz tcp positions, the
*recorded* ones), cut as in thesis 3.5.1 into windows of T = 120 samples (6 s) with
a stride of 10 samples. The lead-in (approach and fade-in,
:data:`~lfd_envs.domains.wiping.oracle.LEAD_IN` s) is excluded from the windows.
Everything is regenerated deterministically from the seed.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from lfd_envs.database import DemonstrationDatabase
from lfd_envs.domains.wiping.oracle import DEFAULT_DURATIONS, KINDS, LEAD_IN, RhythmicOracle
from lfd_envs.domains.wiping.task import WipingTask
from lfd_envs.environment import LfdEnv, unwrap
from lfd_envs.records import TCP_POSITION_COLUMNS, Trajectory
from lfd_envs.signals import WINDOW_LENGTH, WINDOW_STRIDE, cut_windows


@dataclass(frozen=True)
class RhythmicDataset(DemonstrationDatabase):
    """One long rhythmic demonstration and its windows (files of kind ``"rhythmic-<kind>"``).

    As a :class:`~lfd_envs.database.DemonstrationDatabase` it holds one entry: the
    demonstration's start (its context) and its recording (the movement).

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

    file_kind = "rhythmic-"

    def __post_init__(self) -> None:
        self._freeze(("windows",))
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))

    @property
    def contexts(self) -> NDArray[np.float64]:
        """The demonstration's start (its context), shape (1, 3)."""
        return np.array([self.metadata["start"]], dtype=np.float64)

    @property
    def time(self) -> NDArray[np.float64]:
        """Sample times of the recording (s)."""
        return self.recording.time

    @property
    def columns(self) -> tuple[str, ...]:
        """Columns of the recording."""
        return self.recording.columns

    @property
    def movements(self) -> NDArray[np.float64]:
        """The recording, shape (1, n_samples, n_columns)."""
        return self.recording.values[None]

    @property
    def task_costs(self) -> NDArray[np.float64]:
        """The demonstration's task cost (ink left), shape (1,)."""
        return np.array([self.metadata["task_cost"]], dtype=np.float64)

    @property
    def positions(self) -> NDArray[np.float64]:
        """Recorded tcp positions after the lead-in, shape (n_samples, 3)."""
        keep = self.recording.time >= self.metadata.get("lead_in", LEAD_IN) - 1e-9
        return np.array(self.recording[list(TCP_POSITION_COLUMNS)][keep])

    def to_arrays(self) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
        """The arrays and metadata of the file (kind ``"rhythmic-<kind>"``)."""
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
        if self.recording.movement_columns is not None:
            metadata["movement_columns"] = list(self.recording.movement_columns)
        return arrays, metadata

    @classmethod
    def from_arrays(
        cls, arrays: dict[str, NDArray[Any]], metadata: dict[str, Any]
    ) -> RhythmicDataset:
        """The dataset of :meth:`to_arrays`'s output."""
        kind = str(metadata["kind"]).removeprefix("rhythmic-")
        columns = tuple(metadata.pop("columns"))
        movement = metadata.pop("movement_columns", None)
        recording = Trajectory(
            arrays["recording_time"],
            arrays["recording_values"],
            columns,
            None if movement is None else tuple(movement),
        )
        return cls(kind, recording, arrays["windows"], metadata)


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
        env = LfdEnv(WipingTask(), oracle=RhythmicOracle)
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
