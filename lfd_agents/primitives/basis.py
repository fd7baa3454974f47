"""Basis functions of movement primitives, as pure functions (thesis chapters 2, 3 and 5).

Time is the sample index ``t = 0 .. T-1``. Every function returns plain arrays; the
estimators (:class:`~lfd_agents.primitives.fmp.FourierMP`,
:class:`~lfd_agents.primitives.promp.ProMP`) are thin layers on top.

Fourier basis (thesis 3.3-3.4)
------------------------------
``Psi`` is the DFT matrix (Eq. 3.2), ``Phi~ = Psi^H / T`` its inverse (Eq. 3.4), and
``A = [I, iI]`` the real expansion of Eq. (3.8), so that ``y = Phi~ A w`` with the real
weight vector ``w = [Re(w~), Im(w~)]`` of length ``2T``. For a *real* signal the
coefficients are conjugate-symmetric (``w~_k = conj(w~_{T-k})``) and the imaginary
parts at DC and Nyquist are identically zero, so half of ``w`` is redundant and a
Gaussian on ``w`` would have a singular covariance. :func:`real_fourier_basis`
keeps the independent half,

    v = [Re w~_0, Re w~_1 .. Re w~_H, Im w~_1 .. Im w~_{H'}]   (T values),

with ``H = floor(T / 2)`` and ``H' = ceil(T / 2) - 1``, and returns the real ``T x T``
matrix ``B`` with ``y = B v`` exactly (``B = Re(Phi~ A E)`` for the expansion ``E``
that rebuilds the conjugate half). :func:`fourier_weights` computes ``v`` with an FFT.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray


def _check_length(T: int) -> int:
    if int(T) != T or T < 2:
        raise ValueError(f"T must be an integer >= 2, found {T!r}")
    return int(T)


# --------------------------------------------------------------------- Fourier
def dft_matrix(T: int) -> NDArray[np.complex128]:
    """``Psi`` of Eq. (3.2): ``Psi[k, n] = exp(-2 i pi k n / T)``, shape (T, T)."""
    T = _check_length(T)
    k = np.arange(T)
    return np.exp(-2j * np.pi * np.outer(k, k) / T)


def inverse_dft_matrix(T: int) -> NDArray[np.complex128]:
    """``Phi~ = Psi^H / T`` of Eq. (3.4), shape (T, T): ``y = Phi~ w~``."""
    return dft_matrix(T).conj().T / T


def real_expansion(T: int) -> NDArray[np.complex128]:
    """``A = [I, iI]`` of Eq. (3.8), shape (T, 2T): ``w~ = A [Re w~, Im w~]``."""
    T = _check_length(T)
    return np.hstack([np.eye(T), 1j * np.eye(T)])


def fourier_basis(T: int) -> NDArray[np.complex128]:
    """``Phi = Phi~ A`` of Eq. (3.9), shape (T, 2T): ``y = Phi w`` for ``w = [Re w~, Im w~]``.

    (The thesis writes ``A Phi~``; the dimensions require ``Phi~ A``.)
    """
    return inverse_dft_matrix(T) @ real_expansion(T)


def n_independent(T: int) -> tuple[int, int]:
    """Number of independent real and imaginary parts of a real signal's DFT: (H + 1, H')."""
    T = _check_length(T)
    return T // 2 + 1, (T + 1) // 2 - 1


def independent_to_full(v: ArrayLike, T: int) -> NDArray[np.float64]:
    """Rebuild the full real expansion ``[Re w~, Im w~]`` (..., 2T) from ``v`` (..., T).

    Conjugate symmetry gives ``Re w~_{T-k} = Re w~_k`` and ``Im w~_{T-k} = -Im w~_k``.
    """
    v = np.asarray(v, dtype=np.float64)
    n_re, n_im = n_independent(T)
    if v.shape[-1] != T:
        raise ValueError(f"v has {v.shape[-1]} values in its last axis, expected T = {T}")
    re = np.zeros((*v.shape[:-1], T))
    im = np.zeros((*v.shape[:-1], T))
    re[..., :n_re] = v[..., :n_re]
    im[..., 1 : 1 + n_im] = v[..., n_re:]
    k = np.arange(1, T)
    mirror = T - k
    half = mirror > k
    re[..., mirror[half]] = re[..., k[half]]
    im[..., mirror[half]] = -im[..., k[half]]
    return np.concatenate([re, im], axis=-1)


def full_to_independent(w: ArrayLike, T: int) -> NDArray[np.float64]:
    """The independent half ``v`` (..., T) of a full real expansion ``w`` (..., 2T)."""
    w = np.asarray(w, dtype=np.float64)
    if w.shape[-1] != 2 * T:
        raise ValueError(f"w has {w.shape[-1]} values in its last axis, expected 2T = {2 * T}")
    n_re, n_im = n_independent(T)
    return np.concatenate([w[..., :n_re], w[..., T + 1 : T + 1 + n_im]], axis=-1)


def real_fourier_basis(T: int) -> NDArray[np.float64]:
    """``B`` (T, T), real and invertible, with ``y = B v`` for the independent half ``v``."""
    T = _check_length(T)
    expand = independent_to_full(np.eye(T), T)  # row j: expansion of the j-th unit vector
    return np.real(fourier_basis(T) @ expand.T)


def fourier_weights(y: ArrayLike) -> NDArray[np.float64]:
    """Independent Fourier weights ``v`` of real signals along the last axis.

    Parameters
    ----------
    y : array-like of shape (..., T)
        Real signals.

    Returns
    -------
    ndarray of shape (..., T)
        ``v`` with ``y = real_fourier_basis(T) @ v`` (Eq. 3.1 with the DFT of numpy).
    """
    y = np.asarray(y, dtype=np.float64)
    T = _check_length(y.shape[-1])
    coefficients = np.fft.rfft(y, axis=-1)  # w~_0 .. w~_H, same convention as Eq. (3.1)
    n_re, n_im = n_independent(T)
    return np.concatenate(
        [coefficients.real[..., :n_re], coefficients.imag[..., 1 : 1 + n_im]], axis=-1
    )


def shift_fourier_weights(v: ArrayLike, shift: float) -> NDArray[np.float64]:
    """Independent Fourier weights of the signal advanced by ``shift`` samples.

    For ``y = B v`` (:func:`real_fourier_basis`) of period ``T`` (the last axis of ``v``),
    the weights of ``y'(t) = y(t + shift)``: coefficient ``k`` times ``exp(2 pi i k shift /
    T)``. An integer shift is ``np.roll(y, -shift)`` exactly (to rounding); a fractional one
    interpolates the band-limited signal, except for the Nyquist term of an even ``T``
    (real only in the independent half), which keeps its real part.

    Parameters
    ----------
    v : array-like of shape (..., T)
    shift : float
        Samples (any real value; the signal is periodic).
    """
    v = np.asarray(v, dtype=np.float64)
    T = _check_length(v.shape[-1])
    n_re, n_im = n_independent(T)
    coefficients = v[..., :n_re].astype(np.complex128)
    coefficients[..., 1 : 1 + n_im] += 1j * v[..., n_re:]
    coefficients *= np.exp(2j * np.pi * np.arange(n_re) * float(shift) / T)
    return np.concatenate([coefficients.real, coefficients.imag[..., 1 : 1 + n_im]], axis=-1)


def shift_matrix(T: int, shift: float) -> NDArray[np.float64]:
    """``R`` (T, T) with ``shift_fourier_weights(v, shift) = R v`` (a rotation per frequency)."""
    return shift_fourier_weights(np.eye(_check_length(T)), shift).T


# ---------------------------------------------------------------- ProMP bases
#: Where :func:`rbf_basis` puts its centres by default (see there).
RbfMargin = Literal["widths", "literal"]
RBF_MARGINS: tuple[str, ...] = ("widths", "literal")


def rbf_basis(
    T: int,
    n_basis: int,
    *,
    width: float | None = None,
    centres: ArrayLike | None = None,
    margin: RbfMargin = "widths",
    times: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Normalised Gaussian RBFs ``Phi_m(t) = phi_m(t) / sum_n phi_n(t)``, shape (T, n_basis).

    ``phi_m(t) = exp(-(t - c_m)^2 / (2 h))``, time in samples, with by default (thesis
    chapter 5, footnote III) ``h = ((T - 1) / N)^2``: the width ``sigma = sqrt(h)`` is the
    spacing of N centres over the window.

    Centres, unless given: evenly spaced over the window widened by a margin of two
    widths on each side, from ``-2 sqrt(h)`` to ``T - 1 + 2 sqrt(h)`` (``margin="widths"``,
    the default). The footnote writes the margin as ``2h``; read literally
    (``margin="literal"``: centres from ``-2h`` to ``T + 2h``) it is in samples squared,
    452 for T = 639 and N = 30, so only 8 of the 30 centres fall inside the window, 84
    samples apart for a width of 21, and the basis cannot reconstruct a throw (a 1.3-m
    throw misses by 0.35 m, measured). The thesis asks that the basis reconstruct the
    demonstrations, and a margin of two widths is what does: we read ``h`` in the
    margin as the width ``sqrt(h)``.

    Parameters
    ----------
    T : int
        Samples of the window.
    n_basis : int
        Number of RBFs N.
    width : float, optional
        ``h`` (samples squared); ``((T - 1) / N)^2`` by default.
    centres : array-like of shape (n_basis,), optional
        Explicit centres (samples); then ``margin`` is not used.
    margin : {"widths", "literal"}, default "widths"
        The default centres' margin: two widths, or the footnote's literal ``2h``.
    times : array-like of shape (n,), optional
        Evaluate at these sample times instead of ``0 .. T-1`` (shape (n, n_basis)).
    """
    T = _check_length(T)
    if n_basis < 1:
        raise ValueError(f"n_basis must be >= 1, found {n_basis}")
    if margin not in RBF_MARGINS:
        raise ValueError(f"margin must be one of {RBF_MARGINS}, found {margin!r}")
    h = ((T - 1) / n_basis) ** 2 if width is None else float(width)
    if not h > 0:
        raise ValueError(f"width must be > 0, found {h}")
    if centres is not None:
        c = np.asarray(centres, float)
    elif margin == "widths":
        c = np.linspace(-2 * np.sqrt(h), T - 1 + 2 * np.sqrt(h), n_basis)
    else:
        c = np.linspace(-2 * h, T + 2 * h, n_basis)
    if c.shape != (n_basis,):
        raise ValueError(f"centres has shape {c.shape}, expected ({n_basis},)")
    t = (np.arange(T) if times is None else np.asarray(times, dtype=np.float64))[:, None]
    # Subtract the row maximum before exponentiating: far-away centres underflow.
    logits = -((t - c) ** 2) / (2 * h)
    phi = np.exp(logits - logits.max(axis=1, keepdims=True))
    return phi / phi.sum(axis=1, keepdims=True)


def evenly_spread_rbf_basis(T: int, n_basis: int) -> NDArray[np.float64]:
    """Thesis 4.6: ``n_basis`` normalised RBFs, centres evenly on ``0 .. T-1``, default width."""
    return rbf_basis(T, n_basis, centres=np.linspace(0.0, T - 1.0, n_basis))


def ridge_weights(basis: ArrayLike, Y: ArrayLike, ridge: float) -> NDArray[np.float64]:
    """Ridge-regression weights of trajectories ``Y`` (n, T, D) in ``basis`` (T, N).

    ``w_d = (Phi^T Phi + ridge I)^-1 Phi^T y_d`` for every dimension ``d``; returned
    dimension-major, shape (n, N D): the first ``N`` weights are dimension 0's.
    """
    phi = np.asarray(basis, dtype=np.float64)
    data = np.asarray(Y, dtype=np.float64)
    if data.ndim != 3 or data.shape[1] != phi.shape[0]:
        raise ValueError(f"Y has shape {data.shape}, expected (n, {phi.shape[0]}, D)")
    gram = phi.T @ phi + ridge * np.eye(phi.shape[1])
    projector = np.linalg.solve(gram, phi.T)  # (N, T)
    return np.einsum("bt,ntd->ndb", projector, data).reshape(data.shape[0], -1)


def trajectories_from_weights(basis: ArrayLike, w: ArrayLike) -> NDArray[np.float64]:
    """``y_d = Phi w_d`` for every dimension ``d``: the signals of dimension-major weights.

    Parameters
    ----------
    basis : array-like of shape (n_times, N)
        ``Phi`` at the sample times.
    w : array-like of shape (..., N D)
        Weights laid out as :func:`ridge_weights` returns them (dimension 0's ``N`` first).

    Returns
    -------
    ndarray of shape (..., n_times, D)
    """
    phi = np.asarray(basis, dtype=np.float64)
    weights = np.asarray(w, dtype=np.float64)
    n = phi.shape[1]
    if weights.shape[-1] % n:
        raise ValueError(
            f"w has {weights.shape[-1]} values in its last axis, not a multiple of the "
            f"{n} basis functions"
        )
    signals = weights.reshape(*weights.shape[:-1], weights.shape[-1] // n, n) @ phi.T
    return np.swapaxes(signals, -1, -2)


def von_mises_basis(
    T: int,
    n_basis: int = 20,
    *,
    frequency: float = 1.0,
    width: float = 1.0,
    times: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Normalised von Mises bases of Eq. (3.22), shape (len(times), n_basis).

    ``b_i(z) = exp(cos(2 pi f (z - c_i)) / h)`` with the phase ``z = t / T`` and the centres
    ``c_i = i / n_basis`` (uniform over one period of the window), normalised over ``i``.
    ``times`` (samples, default ``0 .. T-1``) may exceed ``T``: the bases are periodic.
    Large ``h`` makes the bases nearly cosines; ``h = 1`` (default) keeps a few harmonics.
    """
    T = _check_length(T)
    if not width > 0:
        raise ValueError(f"width must be > 0, found {width}")
    t = np.arange(T) if times is None else np.asarray(times, dtype=np.float64)
    z = t[:, None] / T
    c = np.arange(n_basis) / n_basis
    logits = np.cos(2 * np.pi * frequency * (z - c)) / width
    b = np.exp(logits - logits.max(axis=1, keepdims=True))
    return b / b.sum(axis=1, keepdims=True)


def multi_frequency_von_mises_basis(
    T: int,
    frequencies: Sequence[float] = (1, 2, 3, 4, 5),
    n_offsets: int = 20,
    *,
    width: float = 1.0,
    times: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """ProMP-VM-Mult (thesis 3.5.3): von Mises sets of several frequencies side by side.

    Returns shape (len(times), len(frequencies) * n_offsets); each set is normalised on
    its own, so the constant function lies in every set's span (ridge regression
    handles the redundancy).
    """
    return np.hstack(
        [von_mises_basis(T, n_offsets, frequency=f, width=width, times=times) for f in frequencies]
    )


def block_diagonal(basis: ArrayLike, n_dims: int) -> NDArray[np.float64]:
    """Eq. (3.21): ``basis`` (T, n) repeated ``n_dims`` times block-diagonally, (T D, n D).

    Rows are ordered by dimension then time (``y = [y^1; ...; y^D]``), as the weights.
    """
    basis = np.asarray(basis)
    return np.kron(np.eye(n_dims), basis)
