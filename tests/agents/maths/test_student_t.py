"""Student-t conditioning and the epistemic moment matching (Eqs. 4.4-4.12), independently.

One component in two dimensions has the textbook conditional (a Student-t with ``nu + 1``
degrees of freedom, the Schur complement scaled by ``(nu + Delta^2) / (nu + 1)``), written
here from scratch; Eq. 4.12's moment-matched covariance is checked against it and against
the covariance of samples drawn by scipy's ``multivariate_t`` (so a wrong ``nu / (nu - 2)``
factor, e.g. ``/ nu``, fails by a factor of 1.5 here).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from lfd_agents.maths.student_t import TMixture

MEAN = np.array([0.4, -1.0, 2.0])  # (c, w1, w2)
SCALE = np.array([[0.5, 0.2, -0.1], [0.2, 0.9, 0.3], [-0.1, 0.3, 0.7]])


@pytest.mark.parametrize("nu", [3.0, 7.5])
@pytest.mark.parametrize("c", [0.4, 1.9, -2.2])
def test_one_component_conditional_is_the_textbook_student_t(nu: float, c: float) -> None:
    mixture = TMixture(np.ones(1), MEAN[None], SCALE[None], np.array([nu]))
    conditional = mixture.condition([0], [c])
    l_cc, l_cw, l_ww = SCALE[0, 0], SCALE[0, 1:], SCALE[1:, 1:]
    delta2 = (c - MEAN[0]) ** 2 / l_cc
    schur = l_ww - np.outer(l_cw, l_cw) / l_cc
    np.testing.assert_allclose(conditional.means[0, 0], MEAN[1:] + l_cw / l_cc * (c - MEAN[0]))
    np.testing.assert_allclose(conditional.mahalanobis[0, 0], delta2)
    np.testing.assert_allclose(conditional.dofs, [nu + 1])
    scale = (nu + delta2) / (nu + 1) * schur  # Eq. 4.8
    np.testing.assert_allclose(conditional.scales()[0, 0], scale)
    np.testing.assert_allclose(conditional.aleatoric()[0, 0], nu / (nu + 1) * schur)  # 4.10
    np.testing.assert_allclose(conditional.epistemic()[0, 0], delta2 / (nu + 1) * schur)  # 4.11
    weights, means, covariances = conditional.epistemic_gmm()
    np.testing.assert_allclose(weights, [[1.0]])
    # Eq. 4.12: the covariance of t(., L_ep, nu'), nu' / (nu' - 2) L_ep = Delta^2/(nu-1) schur.
    expected = max(delta2, 1e-12) / (nu - 1) * schur
    np.testing.assert_allclose(covariances[0, 0], expected, rtol=1e-12)


def test_moment_matching_equals_the_sample_covariance_of_the_epistemic_student_t() -> None:
    nu, c = 5.0, 2.5
    conditional = TMixture(np.ones(1), MEAN[None], SCALE[None], np.array([nu])).condition([0], [c])
    epistemic, dof = conditional.epistemic()[0, 0], conditional.dofs[0]
    samples = stats.multivariate_t(np.zeros(2), epistemic, df=dof).rvs(400_000, random_state=3)
    _, _, covariances = conditional.epistemic_gmm()
    # Monte Carlo error of a covariance entry: a few 1e-3 relative at 4e5 samples (dof 6).
    np.testing.assert_allclose(np.cov(samples.T), covariances[0, 0], rtol=0.03)


def test_moment_matching_needs_more_than_two_conditional_degrees_of_freedom() -> None:
    conditional = TMixture(np.ones(1), MEAN[None], SCALE[None], np.array([1.0])).condition(
        [0], [1.0]
    )
    assert conditional.dofs[0] == 2.0
    with pytest.raises(ValueError, match="conditional dof > 2"):
        conditional.epistemic_factors()
