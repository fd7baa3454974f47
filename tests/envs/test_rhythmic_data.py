"""The rhythmic oracle and its datasets (thesis 3.5.1-3.5.4)."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_envs.domains.wiping.dataset import RhythmicDataset, make_rhythmic_dataset
from lfd_envs.domains.wiping.oracle import HumanVariability, intended_path, slow_drift
from lfd_envs.signals import cut_windows


@pytest.fixture(scope="module")
def wiping_dataset() -> RhythmicDataset:
    # The full 2-minute demonstration of the thesis (about 20 s to simulate).
    return make_rhythmic_dataset("wiping", seed=0)


def _spectrum(windows: np.ndarray) -> np.ndarray:
    centred = windows - windows.mean(axis=1, keepdims=True)
    return np.abs(np.fft.rfft(centred, axis=1)) ** 2


def _band_share(power: np.ndarray, k: int) -> np.ndarray:
    """Mean over windows of the energy share in bins k-1..k+1, per coordinate."""
    return (power[:, k - 1 : k + 2].sum(axis=1) / power.sum(axis=1)).mean(axis=0)


def test_wiping_demonstration_erases_at_least_99_percent(wiping_dataset: RhythmicDataset) -> None:
    assert wiping_dataset.metadata["duration"] == 120.0
    assert 1.0 - wiping_dataset.metadata["task_cost"] >= 0.99
    assert wiping_dataset.metadata["outcome"]["mean_contact_force"] > 5.0


def test_dataset_shapes(wiping_dataset: RhythmicDataset) -> None:
    # 2 min at 20 Hz after the lead-in: 2401 samples, windows of 120 every 10.
    assert wiping_dataset.positions.shape == (2401, 3)
    assert wiping_dataset.windows.shape == ((2401 - 120) // 10 + 1, 120, 3) == (229, 120, 3)
    np.testing.assert_allclose(np.diff(wiping_dataset.recording.time), 0.05, atol=1e-9)
    np.testing.assert_array_equal(wiping_dataset.windows[3], wiping_dataset.positions[30:150])
    assert not wiping_dataset.windows.flags.writeable


def test_windows_are_not_aligned(wiping_dataset: RhythmicDataset) -> None:
    power = _spectrum(wiping_dataset.windows)
    k0 = int(np.argmax(power[:, 1:, 1].mean(axis=0))) + 1  # fundamental of y, the long strokes
    assert k0 == 3  # a period of about 2 s in a 6 s window
    centred = wiping_dataset.windows - wiping_dataset.windows.mean(axis=1, keepdims=True)
    phases = np.sort(np.angle(np.fft.rfft(centred[:, :, 1], axis=1)[:, k0]))
    largest_gap = np.max(np.diff(np.concatenate([phases, phases[:1] + 2 * np.pi])))
    assert 2 * np.pi - largest_gap >= np.pi  # the phases span at least pi


def test_eight_has_two_frequencies_per_coordinate_and_polishing_one() -> None:
    eight = _spectrum(make_rhythmic_dataset("eight", seed=1, duration=30.0).windows)
    polishing = _spectrum(make_rhythmic_dataset("polishing", seed=1, duration=30.0).windows)
    for power in (eight, polishing):
        assert int(np.argmax(power[:, 1:, 0].mean(axis=0))) + 1 == 3
    # 8-shape: every coordinate has at least 15 % of its energy at f and at 2f.
    assert np.all(_band_share(eight, 3) > 0.15)
    assert np.all(_band_share(eight, 6) > 0.15)
    # Polishing: x and y are almost pure (> 90 % at f, < 3 % at 2f); z stays on the board.
    assert np.all(_band_share(polishing, 3)[:2] > 0.9)
    assert np.all(_band_share(polishing, 6)[:2] < 0.03)
    positions = make_rhythmic_dataset("polishing", seed=1, duration=10.0).positions
    assert np.ptp(positions[:, 2]) < 0.002


@pytest.mark.parametrize("kind", ["polishing", "eight", "wiping"])
def test_same_seed_same_dataset_and_round_trip(kind: str, tmp_path) -> None:
    a = make_rhythmic_dataset(kind, seed=3, duration=8.0)
    b = make_rhythmic_dataset(kind, seed=3, duration=8.0)
    np.testing.assert_array_equal(a.windows, b.windows)
    assert a.recording == b.recording
    assert a.windows.shape == (5, 120, 3)
    c = make_rhythmic_dataset(kind, seed=4, duration=8.0)
    assert not np.array_equal(a.windows, c.windows)
    loaded = RhythmicDataset.load(a.save(tmp_path / kind))
    np.testing.assert_array_equal(loaded.windows, a.windows)
    assert loaded.recording == a.recording
    assert loaded.kind == kind and loaded.metadata["seed"] == 3
    assert loaded.metadata["format_version"] == 1


def test_variability_drifts_stay_in_their_bands() -> None:
    rng = np.random.default_rng(0)
    time = np.arange(0, 180, 0.05)
    drift = slow_drift(rng, time, (12.0, 60.0))
    assert np.all(np.abs(drift) <= 1.0) and np.ptp(drift) > 0.5
    # Intended wiping path: amplitude of y within +-15 % (+ tremor) of 0.18 m.
    path = intended_path("wiping", 120.0, np.random.default_rng(1), variability=HumanVariability())
    y = path["tcp_y"][path.time > 6.0]
    assert 0.18 * 0.85 - 0.01 < np.max(np.abs(y)) < 0.18 * 1.15 + 0.03
    # No drift and no tremor: a perfect 2 s rhythm.
    still = HumanVariability(
        period_drift=0, amplitude_drift=0, phase_drift=0, centre_drift=0, tremor=0
    )
    perfect = intended_path("polishing", 10.0, np.random.default_rng(2), variability=still)
    t = perfect.time
    late = (t > 6.0) & (t < 12.0)
    shifted = np.interp(t[late] + 2.0, t, perfect["tcp_x"])
    np.testing.assert_allclose(perfect["tcp_x"][late], shifted, atol=1e-9)


def test_cut_windows_validates() -> None:
    with pytest.raises(ValueError, match="a window needs 120 samples, the demonstration has 50"):
        cut_windows(np.zeros((50, 3)))
    with pytest.raises(ValueError, match=r"shape \(n_samples, D\)"):
        cut_windows(np.zeros(200))
    with pytest.raises(ValueError, match="kind must be one of"):
        make_rhythmic_dataset("juggling")
