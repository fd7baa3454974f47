"""Basis functions against closed forms and numpy's FFT."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfd_agents.primitives import basis


@settings(max_examples=40, deadline=None)
@given(st.integers(min_value=2, max_value=64), st.integers(min_value=0, max_value=2**16))
def test_fourier_mapping_round_trips_exactly(T: int, seed: int) -> None:
    y = np.random.default_rng(seed).normal(size=(3, T))
    v = basis.fourier_weights(y)
    B = basis.real_fourier_basis(T)
    np.testing.assert_allclose(v @ B.T, y, atol=1e-10)
    # The independent half rebuilds the full expansion of Eqs. (3.7)-(3.9) ...
    w = basis.independent_to_full(v, T)
    np.testing.assert_allclose(w[..., :T] + 1j * w[..., T:], np.fft.fft(y), atol=1e-9)
    np.testing.assert_allclose(np.real(basis.fourier_basis(T) @ w.T).T, y, atol=1e-10)
    np.testing.assert_allclose(basis.full_to_independent(w, T), v, atol=1e-12)
    # ... whose imaginary parts at DC (and Nyquist for even T) are identically zero.
    assert np.all(w[..., T] == 0)
    if T % 2 == 0:
        assert np.allclose(w[..., T + T // 2], 0, atol=1e-9)


def test_dft_matrices_match_equations_3_2_to_3_8() -> None:
    T = 12
    psi = basis.dft_matrix(T)
    y = np.random.default_rng(1).normal(size=T)
    np.testing.assert_allclose(psi @ y, np.fft.fft(y), atol=1e-12)
    np.testing.assert_allclose(basis.inverse_dft_matrix(T) @ (psi @ y), y, atol=1e-12)
    a = basis.real_expansion(T)
    w_tilde = psi @ y
    np.testing.assert_allclose(
        a @ np.concatenate([w_tilde.real, w_tilde.imag]), w_tilde, atol=1e-12
    )
    assert np.linalg.cond(basis.real_fourier_basis(T)) == pytest.approx(np.sqrt(2), rel=1e-9)


@pytest.mark.parametrize("margin", ["widths", "literal"])
def test_rbf_basis_follows_chapter_5_footnote(margin: str) -> None:
    T, N = 120, 20
    phi = basis.rbf_basis(T, N, margin=margin)
    np.testing.assert_allclose(phi.sum(axis=1), 1.0)
    h = ((T - 1) / N) ** 2
    if margin == "widths":  # the default: two widths sqrt(h) beyond each end
        centres = np.linspace(-2 * np.sqrt(h), T - 1 + 2 * np.sqrt(h), N)
    else:  # the footnote as written: 2h, in samples squared
        centres = np.linspace(-2 * h, T + 2 * h, N)
    raw = np.exp(-((np.arange(T)[:, None] - centres) ** 2) / (2 * h))
    np.testing.assert_allclose(phi, raw / raw.sum(axis=1, keepdims=True), rtol=1e-9)
    later = basis.rbf_basis(T, N, margin=margin, times=np.arange(T) + 0.5)
    assert later.shape == (T, N)


def test_the_default_rbf_basis_reconstructs_smooth_trajectories() -> None:
    """Chapter 5's basis (T = 639, N = 30): rank and reconstruction, default vs literal.

    A smooth throw-like signal (a quintic ramp and a swing) is fitted by ridge regression;
    the default basis has full rank 30 and reconstructs it to 1e-3 of its range, while
    the literal reading's centres leave 22 of 30 outside the window.
    """
    T, N = 639, 30
    t = np.linspace(0.0, 1.0, T)
    signal = 10 * t**3 - 15 * t**4 + 6 * t**5 + 0.3 * np.sin(3 * np.pi * t)
    errors, ranks = {}, {}
    for margin in ("widths", "literal"):
        phi = basis.rbf_basis(T, N, margin=margin)
        w = basis.ridge_weights(phi, signal[None, :, None], 1e-6)
        errors[margin] = np.abs(phi @ w[0] - signal).max()
        s = np.linalg.svd(phi, compute_uv=False)
        ranks[margin] = int(np.sum(s > 1e-6 * s[0]))
    assert ranks["widths"] == N and ranks["literal"] < N / 2
    assert errors["widths"] < 1e-3 * np.ptp(signal) < errors["literal"]


def test_von_mises_bases_equation_3_22_and_periodicity() -> None:
    T, n = 40, 20
    phi = basis.von_mises_basis(T, n, frequency=1.0, width=0.5)
    z = np.arange(T)[:, None] / T
    raw = np.exp(np.cos(2 * np.pi * (z - np.arange(n) / n)) / 0.5)
    np.testing.assert_allclose(phi, raw / raw.sum(axis=1, keepdims=True), rtol=1e-10)
    later = basis.von_mises_basis(T, n, width=0.5, times=np.arange(T) + T)
    np.testing.assert_allclose(later, phi, atol=1e-12)
    multi = basis.multi_frequency_von_mises_basis(120, (1, 2, 3, 4, 5), 20)
    assert multi.shape == (120, 100)


def test_block_diagonal_equation_3_21() -> None:
    b = np.arange(6.0).reshape(3, 2)
    block = basis.block_diagonal(b, 3)
    assert block.shape == (9, 6)
    np.testing.assert_array_equal(block[3:6, 2:4], b)
    assert np.all(block[:3, 2:] == 0)


def test_basis_errors() -> None:
    with pytest.raises(ValueError, match="T must be an integer >= 2"):
        basis.dft_matrix(1)
    with pytest.raises(ValueError, match="width must be > 0"):
        basis.rbf_basis(10, 3, width=0.0)
    with pytest.raises(ValueError, match="margin must be one of"):
        basis.rbf_basis(10, 3, margin="2h")


def test_trajectories_from_weights_inverts_ridge_weights_in_the_basis_span() -> None:
    """Signals in the span of the basis (dimension-major weights) come back from their weights."""
    rng = np.random.default_rng(0)
    phi = basis.evenly_spread_rbf_basis(50, 8)
    w = rng.normal(size=(3, 8 * 2))
    Y = basis.trajectories_from_weights(phi, w)
    assert Y.shape == (3, 50, 2)
    np.testing.assert_allclose(Y[1, :, 1], phi @ w[1, 8:], rtol=1e-12)
    np.testing.assert_allclose(basis.ridge_weights(phi, Y, 0.0), w, atol=1e-8)
    np.testing.assert_array_equal(basis.trajectories_from_weights(phi, w[0]), Y[0])
    with pytest.raises(ValueError, match="w has 7 values"):
        basis.trajectories_from_weights(phi, np.zeros(7))


def von_mises_closed_form(times: np.ndarray, T: int, n: int, f: float, h: float) -> np.ndarray:
    """Eq. (3.22) written out: ``exp(cos(2 pi f (t / T - i / n)) / h)`` normalised over ``i``."""
    z = np.asarray(times, dtype=np.float64)[:, None] / T
    raw = np.exp(np.cos(2 * np.pi * f * (z - np.arange(n) / n)) / h)
    return raw / raw.sum(axis=1, keepdims=True)


def test_von_mises_defaults_and_other_frequencies() -> None:
    """Defaults 20 bases, h = 1; ``f`` multiplies the phase (f = 1 cannot tell it from 1/f)."""
    T = 36
    np.testing.assert_allclose(
        basis.von_mises_basis(T), von_mises_closed_form(np.arange(T), T, 20, 1.0, 1.0), rtol=1e-12
    )
    times = np.array([0.0, 5.5, 40.25])
    np.testing.assert_allclose(
        basis.von_mises_basis(T, 7, frequency=3.0, width=0.4, times=times),
        von_mises_closed_form(times, T, 7, 3.0, 0.4),
        rtol=1e-12,
    )
    # float32 times are evaluated in float64 (a float32 phase is off by about 1e-7).
    times32 = np.array([3.3, 17.9], dtype=np.float32)
    np.testing.assert_allclose(
        basis.von_mises_basis(T, 7, times=times32),
        von_mises_closed_form(times32.astype(np.float64), T, 7, 1.0, 1.0),
        rtol=1e-12,
    )
    with pytest.raises(ValueError, match=r"^width must be > 0, found 0$"):
        basis.von_mises_basis(T, 7, width=0)


def test_narrow_von_mises_bases_tend_to_the_nearest_centres_without_overflow() -> None:
    """As ``h -> 0`` a basis row is one-hot at a centre and 1/2-1/2 midway between two.

    ``cos / h`` reaches 1e5 here: the exponent must be shifted by each row's own maximum
    (shifting by the global one underflows the rows midway to 0 / 0; adding it overflows).
    """
    T, n = 40, 20  # the centres i / 20 fall on the even samples
    with np.errstate(over="raise", invalid="raise"):
        phi = basis.von_mises_basis(T, n, width=1e-5)
    np.testing.assert_allclose(phi[::2], np.eye(n), atol=1e-12)
    midway = 0.5 * (np.eye(n) + np.roll(np.eye(n), 1, axis=1))
    np.testing.assert_allclose(phi[1::2], midway, atol=1e-12)


def test_multi_frequency_bases_are_the_single_frequency_sets_side_by_side() -> None:
    T = 36
    default = basis.multi_frequency_von_mises_basis(T, (1, 2))  # 20 offsets, h = 1
    expected = np.hstack([von_mises_closed_form(np.arange(T), T, 20, f, 1.0) for f in (1, 2)])
    np.testing.assert_allclose(default, expected, rtol=1e-12)
    times = np.array([1.5, 9.0, 50.0])
    chosen = basis.multi_frequency_von_mises_basis(T, (1, 3), 8, width=0.5, times=times)
    expected = np.hstack([von_mises_closed_form(times, T, 8, f, 0.5) for f in (1, 3)])
    np.testing.assert_allclose(chosen, expected, rtol=1e-12)


def test_the_independent_half_of_any_batch_shape() -> None:
    """Round trips for one vector and a (2, 3) batch; integers come back as floats."""
    T = 7
    v = np.random.default_rng(2).normal(size=(2, 3, T))
    w = basis.independent_to_full(v, T)
    np.testing.assert_allclose(basis.full_to_independent(w, T), v, rtol=1e-12)
    np.testing.assert_allclose(basis.full_to_independent(w[1, 2], T), v[1, 2], rtol=1e-12)
    integers = basis.full_to_independent(np.arange(2 * T), T)
    assert integers.dtype == np.float64
    np.testing.assert_array_equal(integers, [0, 1, 2, 3, 8, 9, 10])
    with pytest.raises(ValueError, match=r"^w has 5 values in its last axis, expected 2T = 8$"):
        basis.full_to_independent(np.zeros((2, 3, 5)), 4)


def test_fourier_weights_of_float32_signals_are_computed_in_float64() -> None:
    """A float32 FFT (numpy keeps the input's precision) would be off by about 1e-7."""
    y = np.random.default_rng(3).normal(size=(2, 12)).astype(np.float32)
    B = basis.real_fourier_basis(12)
    np.testing.assert_allclose(basis.fourier_weights(y) @ B.T, y.astype(np.float64), atol=1e-12)


def test_evenly_spread_rbfs_are_centred_on_the_window_with_the_default_width() -> None:
    """Thesis 4.6: N Gaussians with centres evenly from sample 0 to T - 1, ``h = ((T-1)/N)^2``.

    Written out from the thesis (``exp(-(t - c_m)^2 / 2h)``, normalised over ``m``); the
    chapter-5 centres (a margin beyond both ends) put the first centre at -2 sqrt(h)
    instead, and a basis whose first function peaks before the window fails here.
    """
    T, N = 50, 8
    h = ((T - 1) / N) ** 2
    t = np.arange(T)[:, None]
    raw = np.exp(-((t - np.linspace(0.0, T - 1.0, N)) ** 2) / (2 * h))
    phi = basis.evenly_spread_rbf_basis(T, N)
    np.testing.assert_allclose(phi, raw / raw.sum(axis=1, keepdims=True), rtol=1e-12)


def test_a_wrong_number_of_independent_values_is_named_with_t() -> None:
    """The message counts the values of the last axis (5), not of another axis (3)."""
    with pytest.raises(ValueError, match=r"^v has 5 values in its last axis, expected T = 4$"):
        basis.independent_to_full(np.zeros((2, 3, 5)), 4)


def test_one_rbf_is_the_constant_1_and_a_narrow_width_is_allowed() -> None:
    """``n_basis = 1`` is valid (a single normalised function is 1 everywhere); ``h < 1`` too.

    Checked against Gaussians written out at ``h = 0.5``: a check that rejects widths
    below one sample squared, or a single basis function, fails here.
    """
    np.testing.assert_allclose(basis.rbf_basis(10, 1), np.ones((10, 1)), rtol=1e-15)
    centres = np.array([1.0, 4.0, 8.0])
    raw = np.exp(-((np.arange(10)[:, None] - centres) ** 2) / (2 * 0.5))
    np.testing.assert_allclose(
        basis.rbf_basis(10, 3, width=0.5, centres=centres),
        raw / raw.sum(axis=1, keepdims=True),
        rtol=1e-12,
    )


def test_narrow_rbfs_tend_to_the_nearest_centres_without_underflow() -> None:
    """As ``h -> 0`` a row is one-hot at a centre and 1/2-1/2 midway between two centres.

    Midway the exponents are -5000 (``h = 1e-4``): shifting by each row's own maximum
    keeps them; shifting by the global maximum, or adding the maximum, underflows the
    row to 0 / 0.
    """
    centres = np.arange(0.0, 9.0, 2.0)  # the even samples of T = 9
    with np.errstate(under="ignore", invalid="raise", divide="raise"):
        phi = basis.rbf_basis(9, 5, width=1e-4, centres=centres)
    np.testing.assert_allclose(phi[::2], np.eye(5), atol=1e-12)
    midway = 0.5 * (np.eye(5)[:-1] + np.eye(5)[1:])
    np.testing.assert_allclose(phi[1::2], midway, atol=1e-12)


def test_rbf_and_ridge_errors_name_the_argument_and_the_expected_shape() -> None:
    with pytest.raises(ValueError, match=r"^n_basis must be >= 1, found 0$"):
        basis.rbf_basis(10, 0)
    with pytest.raises(ValueError, match=r"^centres has shape \(2,\), expected \(3,\)$"):
        basis.rbf_basis(10, 3, centres=[1.0, 2.0])
    phi = basis.evenly_spread_rbf_basis(50, 8)
    # A 2-D Y whose second axis has the right length, and a 3-D Y of the wrong length.
    for shape in ((3, 50), (2, 49, 1)):
        shown = str(shape).replace("(", r"\(").replace(")", r"\)")
        with pytest.raises(ValueError, match=rf"^Y has shape {shown}, expected \(n, 50, D\)$"):
            basis.ridge_weights(phi, np.zeros(shape), 0.0)


def test_ridge_weights_are_the_augmented_least_squares_solution() -> None:
    """``min |Phi w - y|^2 + ridge |w|^2`` is least squares of ``[Phi; sqrt(ridge) I]``.

    Solved by ``np.linalg.lstsq`` on the stacked system (a ridge of the wrong sign, or
    none, fails at ``ridge = 2``). A float32 basis gives the weights of its float64
    values (a float32 Gram matrix is off by about 1e-6).
    """
    rng = np.random.default_rng(4)
    phi = basis.evenly_spread_rbf_basis(30, 6)
    Y = rng.normal(size=(2, 30, 3))
    ridge = 2.0
    stacked = np.vstack([phi, np.sqrt(ridge) * np.eye(6)])
    expected = np.empty((2, 3, 6))
    for n in range(2):
        for d in range(3):
            target = np.concatenate([Y[n, :, d], np.zeros(6)])
            expected[n, d] = np.linalg.lstsq(stacked, target, rcond=None)[0]
    np.testing.assert_allclose(
        basis.ridge_weights(phi, Y, ridge), expected.reshape(2, 18), rtol=1e-10, atol=1e-12
    )
    phi32 = phi.astype(np.float32)
    np.testing.assert_allclose(
        basis.ridge_weights(phi32, Y, 1e-6),
        basis.ridge_weights(phi32.astype(np.float64), Y, 1e-6),
        rtol=1e-10,
        atol=1e-12,
    )


@pytest.mark.parametrize("T", [20, 21])
def test_shifting_fourier_weights_rolls_the_signal_and_rotates_each_frequency(T: int) -> None:
    """An integer shift is np.roll; shifts compose for odd T; R is orthogonal per frequency."""
    from lfd_agents.primitives.basis import (
        fourier_weights,
        real_fourier_basis,
        shift_fourier_weights,
        shift_matrix,
    )

    y = np.random.default_rng(4).normal(size=(3, T))
    v = fourier_weights(y)
    for shift in (0, 1, 7, -3, T + 2):
        np.testing.assert_allclose(
            shift_fourier_weights(v, shift), fourier_weights(np.roll(y, -shift, axis=-1)),
            atol=1e-12,
        )  # fmt: skip
    rotation = shift_matrix(T, 2.5)
    np.testing.assert_allclose(rotation @ v[0], shift_fourier_weights(v[0], 2.5), atol=1e-12)
    # Half a sample: the band-limited interpolation, between the two integer shifts.
    half = real_fourier_basis(T) @ shift_fourier_weights(v[0], 0.5)
    assert np.all(np.minimum(y[0], np.roll(y[0], -1)) - 3 < half)
    if T % 2:  # no Nyquist term: shifts compose exactly
        twice = shift_fourier_weights(shift_fourier_weights(v, 0.5), 0.5)
        np.testing.assert_allclose(twice, shift_fourier_weights(v, 1.0), atol=1e-12)
