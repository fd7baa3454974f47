"""What FourierMP and ProMP share: the position scale and the EM fit of the weight mixture."""

from __future__ import annotations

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
