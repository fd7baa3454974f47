"""ProMP: its hyperparameters, bases, weight distribution and errors (thesis 2.2, 3.5).

The bases are checked against their closed forms written here (normalised Gaussian RBFs,
normalised von Mises functions of Eq. 3.22), the single Gaussian against the
maximum-likelihood estimate of the training weights, conditioning against the via-point
it must pass through. Conditioning against brute force: ``test_fmp_promp.py``.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from lfd_agents import ProMP
from lfd_agents.primitives.promp import promp_vm, promp_vm_mixture, promp_vm_mult

T = 30

DEFAULTS = {
    "basis": "rbf",
    "n_basis": 20,
    "width": None,
    "frequency": 1.0,
    "frequencies": (1, 2, 3, 4, 5),
    "n_components": 1,
    "ridge": 1e-6,
    "reg_covar": 1e-4,
    "observation_noise": 1e-6,
    "max_iter": 200,
    "random_state": None,
}


def demonstrations(n: int = 6, D: int = 2, seed: int = 0) -> np.ndarray:
    """Smooth 2-D strokes of random amplitude and phase, shape (n, T, D)."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, T)[None, :, None]
    amplitude = rng.uniform(0.5, 1.5, (n, 1, D))
    phase = rng.uniform(0.0, 1.0, (n, 1, D))
    return amplitude * np.sin(np.pi * t + phase) + 0.01 * rng.normal(size=(n, T, D))


def rbf(times: np.ndarray, n: int, h: float) -> np.ndarray:
    """Normalised Gaussian RBFs, centres two widths beyond the window (chapter 5)."""
    centres = np.linspace(-2 * np.sqrt(h), T - 1 + 2 * np.sqrt(h), n)
    raw = np.exp(-((np.asarray(times)[:, None] - centres) ** 2) / (2 * h))
    return raw / raw.sum(axis=1, keepdims=True)


def von_mises(times: np.ndarray, n: int, f: float, h: float) -> np.ndarray:
    """Eq. 3.22: ``exp(cos(2 pi f (t / T - i / n)) / h)``, normalised over ``i``."""
    raw = np.exp(np.cos(2 * np.pi * f * (np.asarray(times)[:, None] / T - np.arange(n) / n)) / h)
    return raw / raw.sum(axis=1, keepdims=True)


# ------------------------------------------------------------- hyperparameters


def test_defaults_are_the_documented_ones_and_parameters_are_stored_unchanged() -> None:
    assert ProMP().get_params() == DEFAULTS
    chosen = {
        "basis": "von_mises",
        "n_basis": 7,
        "width": 0.3,
        "frequency": 2.0,
        "frequencies": (1, 3),
        "n_components": 2,
        "ridge": 1e-3,
        "reg_covar": 1e-2,
        "observation_noise": 1e-4,
        "max_iter": 17,
        "random_state": 5,
    }
    assert ProMP(**chosen).get_params() == chosen


def test_the_thesis_configurations() -> None:
    """ProMP-VM (one period, f = 1, 20 bases, one Gaussian), on windows, and VM-Mult."""
    assert promp_vm().get_params() == {**DEFAULTS, "basis": "von_mises"}
    assert promp_vm(n_basis=12, random_state=3).get_params() == {
        **DEFAULTS,
        "basis": "von_mises",
        "n_basis": 12,
        "random_state": 3,
    }
    assert promp_vm_mixture().get_params() == {
        **DEFAULTS,
        "basis": "von_mises",
        "frequency": 3.0,
        "n_components": 10,
    }
    assert promp_vm_mixture(frequency=2.0, n_components=4, random_state=1).get_params() == {
        **DEFAULTS,
        "basis": "von_mises",
        "frequency": 2.0,
        "n_components": 4,
        "random_state": 1,
    }
    assert promp_vm_mult().get_params() == {
        **DEFAULTS,
        "basis": "von_mises_multi",
        "n_components": 10,
    }
    assert promp_vm_mult(n_components=3, random_state=2).get_params() == {
        **DEFAULTS,
        "basis": "von_mises_multi",
        "n_components": 3,
        "random_state": 2,
    }


# --------------------------------------------------------------------- bases


def test_the_bases_follow_the_hyperparameters_at_any_times() -> None:
    Y = demonstrations()
    times = np.array([0.5, 7.25, 29.0, 41.5])
    default = ProMP(n_basis=6).fit(Y)  # RBFs, h = ((T - 1) / N)^2
    np.testing.assert_allclose(default.basis_, rbf(np.arange(T), 6, (29 / 6) ** 2), rtol=1e-12)
    narrow = ProMP(n_basis=6, width=4.0).fit(Y)
    np.testing.assert_allclose(narrow.basis_, rbf(np.arange(T), 6, 4.0), rtol=1e-12)
    np.testing.assert_allclose(narrow.basis_at(times), rbf(times, 6, 4.0), rtol=1e-12)
    vm = ProMP(basis="von_mises", n_basis=9, frequency=2.0, width=0.5).fit(Y)
    np.testing.assert_allclose(vm.basis_, von_mises(np.arange(T), 9, 2.0, 0.5), rtol=1e-12)
    np.testing.assert_allclose(vm.basis_at(times), von_mises(times, 9, 2.0, 0.5), rtol=1e-12)
    vm_default = ProMP(basis="von_mises", n_basis=9).fit(Y)  # h = 1 for von Mises bases
    np.testing.assert_allclose(vm_default.basis_, von_mises(np.arange(T), 9, 1.0, 1.0), rtol=1e-12)
    multi = ProMP(basis="von_mises_multi", n_basis=5, frequencies=(1, 3), width=0.5).fit(Y)
    expected = np.hstack([von_mises(times, 5, 1.0, 0.5), von_mises(times, 5, 3.0, 0.5)])
    assert multi.basis_.shape == (T, 10)
    np.testing.assert_allclose(multi.basis_at(times), expected, rtol=1e-12)
    np.testing.assert_allclose(multi.basis_, multi.basis_at(np.arange(T)), rtol=1e-12)


# ------------------------------------------------------------------ weights


def test_one_gaussian_is_the_maximum_likelihood_fit_of_the_weights() -> None:
    """Mean and *biased* covariance (divided by n, as EM's M-step) plus ``reg_covar I``."""
    Y = demonstrations(n=5)
    model = ProMP(n_basis=4, reg_covar=1e-3).fit(Y)
    w = model.training_weights_
    centred = w - w.mean(axis=0)
    np.testing.assert_allclose(model.mixture_weights_, [1.0])
    np.testing.assert_allclose(model.means_[0], w.mean(axis=0), rtol=1e-12)
    expected = centred.T @ centred / 5 + 1e-3 * np.eye(8)
    np.testing.assert_allclose(model.covariances_[0], expected, rtol=1e-10, atol=1e-14)
    assert model.converged_ is True
    # Two demonstrations are enough for one Gaussian.
    assert ProMP(n_basis=4).fit(Y[:2]).means_.shape == (1, 8)


def test_sampling_defaults_to_one_trajectory_and_is_seeded() -> None:
    model = ProMP(n_basis=5).fit(demonstrations())
    assert model.sample().shape == (1, T, 2)
    first = model.sample(3, random_state=4)
    np.testing.assert_array_equal(first, model.sample(3, random_state=4))
    assert not np.allclose(first, model.sample(3, random_state=5))


def test_generate_starts_at_the_start_position() -> None:
    """Conditioning on index 0: the first sample is the start (observation noise 1e-6)."""
    model = ProMP(n_basis=8).fit(demonstrations())
    start = np.array([0.9, -0.2])  # away from the demonstrations' starts
    trajectory = model.generate(start, 45)
    assert trajectory.shape == (45, 2)
    np.testing.assert_allclose(trajectory[0], start, atol=1e-3)
    assert model.generate(start, 1).shape == (1, 2)


def test_generate_follows_the_most_probable_component_given_the_start() -> None:
    """Two kinds of strokes, rising from 0 and falling from 2: the start picks the kind.

    From either start the generated trajectory is the mean stroke of that kind; one of the
    two kinds is not the mixture's component 0, so always taking the first component (or
    the least probable one) draws the other kind's shape through the start and fails.
    """
    rng = np.random.default_rng(0)
    t = np.linspace(0.0, 1.0, T)[None, :, None]
    rising = np.sin(np.pi * t) + 0.02 * rng.normal(size=(6, T, 1))
    falling = 2.0 - np.sin(np.pi * t) + 0.02 * rng.normal(size=(6, T, 1))
    model = ProMP(n_basis=8, n_components=2, random_state=0).fit(np.vstack([rising, falling]))
    for start, kind in ((0.0, rising), (2.0, falling)):
        trajectory = model.generate([start], T)
        # The strokes' noise is 0.02; the other kind is up to 2 away.
        np.testing.assert_allclose(trajectory, kind.mean(axis=0), atol=0.05)


# ------------------------------------------------------------------- errors


def test_errors_name_the_estimator_the_argument_and_the_expected_shape() -> None:
    Y = demonstrations(n=4)
    with pytest.raises(ValueError, match=r"^ProMP: n_basis must be >= 1, found 0$"):
        ProMP(n_basis=0).fit(Y)
    with pytest.raises(ValueError, match=r"^ProMP: ridge must be a finite number >= 0"):
        ProMP(ridge=-1.0).fit(Y)
    with pytest.raises(ValueError, match=r"^ProMP\.fit: Y contains NaN or inf$"):
        ProMP().fit(np.full((3, T, 2), np.nan))
    model = ProMP(n_basis=10).fit(Y)
    with pytest.raises(ValueError, match=r"^ProMP\.weights"):
        model.weights(np.zeros((2, T, 2, 1)))
    with pytest.raises(ValueError, match=r"^Y has shape \(2, 20, 2\), expected \(n, 30, 2\)$"):
        model.weights(np.zeros((2, 20, 2)))
    with pytest.raises(ValueError, match=r"^w has 7 values in its last axis, expected 20$"):
        model.trajectory_from_weights(np.zeros((2, 3, 7)))
    with pytest.raises(ValueError, match="^" + re.escape("ProMP.condition: y_partial has shape")):
        model.condition(np.zeros(3), [0])
    with pytest.raises(ValueError, match=r"^indices must have shape \(3,\), found \(2,\)$"):
        model.condition(np.zeros((3, 2)), [0, 1])
    for bad in (0, 2.5):
        with pytest.raises(ValueError, match=rf"^n_steps must be a positive integer, found {bad}$"):
            model.generate([0.0, 0.0], bad)
