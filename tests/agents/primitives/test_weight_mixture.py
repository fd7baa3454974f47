"""What FourierMP and ProMP share: the position scale and the EM fit of the weight mixture."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from sklearn.exceptions import ConvergenceWarning

from lfd_agents import FourierMP, ProMP


def strokes(n: int = 8, T: int = 16, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, T)[None, :, None]
    return rng.uniform(0.5, 1.5, (n, 1, 1)) * np.sin(np.pi * t) + 0.01 * rng.normal(size=(n, T, 1))


def test_the_scale_is_the_standard_deviation_of_all_samples_or_1_for_constant_data() -> None:
    """Constant demonstrations have no spread: dividing by it would give NaN weights."""
    Y = strokes()
    assert ProMP(n_basis=4).fit(Y).scale_ == pytest.approx(np.std(Y), rel=1e-12)
    constant = np.full((3, 16, 1), 0.7)
    model = ProMP(n_basis=4).fit(constant)
    assert model.scale_ == 1.0
    np.testing.assert_allclose(model.trajectory_from_weights(model.means_[0]), 0.7, atol=1e-4)


def test_em_runs_at_most_max_iter_iterations() -> None:
    """One EM iteration cannot converge (sklearn's first change is infinite): it says so."""
    Y = strokes()
    for estimator in (ProMP(n_basis=4, n_components=2, max_iter=1, random_state=0),):
        with pytest.warns(ConvergenceWarning):
            estimator.fit(Y)
        assert estimator.converged_ is False
    fmp = FourierMP(n_components=2, max_iter=1, remap_samples=3, random_state=0)
    with pytest.warns(ConvergenceWarning):
        fmp.fit(Y)
    assert fmp.converged_ is False
    assert FourierMP(n_components=2, remap_samples=3, random_state=0).fit(Y).converged_ is True


def test_constant_demonstrations_far_from_zero_have_scale_1() -> None:
    """Rounding grows with the magnitude: 512.3 mm held still has a spread of 1e-13, not 0.

    ``np.std`` of a constant array of 512.3 is 1.1e-13 (half an ulp of the value). A
    tolerance that does not grow with the data's magnitude (or shrinks with it) takes
    that for a real spread and divides the weights by 1e-13; the scale must be 1 and the
    mean trajectory the constant itself.
    """
    constant = np.full((3, 16, 1), 512.3)
    assert np.std(constant) > 0  # the premise: rounding, not an exact zero
    for model in (ProMP(n_basis=4), FourierMP(n_components=1, remap_samples=3)):
        model.fit(constant)
        assert model.scale_ == 1.0
        np.testing.assert_allclose(model.trajectory_from_weights(model.means_[0]), 512.3, rtol=1e-4)


def test_fitting_emits_no_warning() -> None:
    """A well-posed fit is silent: no deprecated numpy or scikit-learn call, no EM warning.

    (``np.finfo(None)``, for example, warns since numpy 1.25 and is to become an error.)
    """
    Y = strokes()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ProMP(n_basis=4, n_components=2, random_state=0).fit(Y)
        FourierMP(n_components=2, remap_samples=3, random_state=0).fit(Y)
