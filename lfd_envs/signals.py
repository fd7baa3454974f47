"""Signal windowing of long demonstrations (thesis 3.5.1): sliding windows and periods.

Rhythmic skills are demonstrated as one long recording; the learners of chapter 3
train on windows of it (:func:`cut_windows`, T = 120 samples with a stride of 10) or,
for the ProMP baselines, on aligned single periods (:func:`cut_periods`), found from
the fundamental frequency of the recording (:func:`fundamental_bin`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Window length (samples; 6 s at 20 Hz) and stride (samples) of thesis 3.5.1.
WINDOW_LENGTH = 120
WINDOW_STRIDE = 10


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
