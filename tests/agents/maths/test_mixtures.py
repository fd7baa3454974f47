"""Gaussian (mixture) densities, conditioning, sampling and the entropy bound.

Each function is checked against independent evidence: scipy's multivariate normal
(densities, entropies, the evidence of a linear observation), the textbook properties of
exact conditioning (the posterior passes through a noise-free observation), the limits
of the Chernoff divergence at ``alpha = 0`` and ``1``, and invariances (a quadratic form
sees only the symmetric part of its matrix; the result does not depend on the dtype of
the inputs). Other tests of this module: ``tests/agents/primitives/test_fmp_promp.py``
and ``tests/agents/primitives/test_bayesian_promp.py``.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from lfd_agents.maths.mixtures import (
    ScaledGaussianMixtureEntropy,
    as_points,
    cholesky_log_det,
    condition_gaussian_mixture,
    gaussian_entropy,
    gaussian_log_pdf,
    gmm_entropy_lower_bound,
    gmm_log_pdf,
    sample_gaussian_mixture,
)

WEIGHTS = np.array([0.3, 0.7])
MEANS = np.array([[0.1, 1.3, -0.4], [2.2, -1.1, 0.6]])
COVS = np.array(
    [
        [[1.1, 0.3, -0.2], [0.3, 0.7, 0.1], [-0.2, 0.1, 0.9]],
        [[0.6, -0.1, 0.05], [-0.1, 1.4, 0.2], [0.05, 0.2, 0.5]],
    ]
)


def as_float32(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """The arrays in float32 (values that float32 cannot represent exactly, rounded)."""
    return tuple(np.asarray(a, dtype=np.float32) for a in arrays)


def widened(*arrays: np.ndarray) -> tuple[np.ndarray, ...]:
    """The same (float32-rounded) values in float64: what a float64 computation sees."""
    return tuple(np.asarray(a, dtype=np.float64) for a in arrays)


# ------------------------------------------------------------------ densities


def test_gaussian_log_pdf_matches_scipy_and_a_single_point_gives_a_scalar() -> None:
    x = np.array([[0.0, 0.5, 1.0], [-1.2, 2.0, 0.3]])
    expected = stats.multivariate_normal(MEANS[0], COVS[0]).logpdf(x)
    np.testing.assert_allclose(gaussian_log_pdf(x, MEANS[0], COVS[0]), expected, rtol=1e-12)
    single = gaussian_log_pdf(x[1], MEANS[0], COVS[0])
    assert np.ndim(single) == 0  # not an array of shape (1,)
    assert float(single) == pytest.approx(expected[1], rel=1e-12)


def test_gmm_log_pdf_matches_scipy_and_rejects_mismatched_components() -> None:
    x = np.array([[0.0, 0.5, 1.0], [-1.2, 2.0, 0.3]])
    expected = np.log(
        sum(
            w * stats.multivariate_normal(m, c).pdf(x)
            for w, m, c in zip(WEIGHTS, MEANS, COVS, strict=True)
        )
    )
    np.testing.assert_allclose(gmm_log_pdf(x, WEIGHTS, MEANS, COVS), expected, rtol=1e-12)
    # Three weights for two components: zip(strict=True) refuses instead of dropping one.
    with pytest.raises(ValueError):
        gmm_log_pdf(x, [0.2, 0.3, 0.5], MEANS, COVS)


def test_float32_inputs_are_computed_in_float64() -> None:
    """The functions convert their inputs to float64 first.

    With the float32 inputs kept as they are, a Cholesky factor, a logarithm or a
    difference would be computed in float32 and miss the float64 result of the same
    (rounded) values by about 1e-8 relative, far above the 1e-12 allowed here.
    """
    x = np.array([[0.0, 0.5, 1.0], [-1.2, 2.0, 0.3]])
    w32, m32, c32 = as_float32(WEIGHTS, MEANS, COVS)
    w64, m64, c64 = widened(w32, m32, c32)
    np.testing.assert_allclose(
        gaussian_log_pdf(x, m32[0], c32[0]), gaussian_log_pdf(x, m64[0], c64[0]), rtol=1e-12
    )
    np.testing.assert_allclose(
        gmm_log_pdf(x, w32, m32, c32), gmm_log_pdf(x, w64, m64, c64), rtol=1e-12
    )
    np.testing.assert_allclose(gaussian_entropy(c32), gaussian_entropy(c64), rtol=1e-12)
    np.testing.assert_allclose(
        gmm_entropy_lower_bound(w32, m32, c32),
        gmm_entropy_lower_bound(w64, m64, c64),
        rtol=1e-12,
    )
    h, y = np.array([[1.0, 0.5, 0.0]]), np.array([0.7])
    for got, want in zip(
        condition_gaussian_mixture(w32, m32, c32, h, y, 0.1),
        condition_gaussian_mixture(w64, m64, c64, h, y, 0.1),
        strict=True,
    ):
        assert got.dtype == np.float64
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
    draws32 = sample_gaussian_mixture(w32, m32, c32, 50, np.random.default_rng(0))
    draws64 = sample_gaussian_mixture(w64, m64, c64, 50, np.random.default_rng(0))
    np.testing.assert_allclose(draws32, draws64, rtol=1e-12, atol=1e-15)
    shapes32 = c32
    factors32 = np.array([[0.3, 1.7]], dtype=np.float32)
    means32 = m32[None] + np.float32(0.1)
    bound32 = ScaledGaussianMixtureEntropy(shapes32)(w32[None], means32, factors32)
    bound64 = ScaledGaussianMixtureEntropy(widened(shapes32)[0])(
        *widened(w32[None], means32, factors32)
    )
    np.testing.assert_allclose(bound32, bound64, rtol=1e-12)


def test_the_shared_helpers_return_float64_points_and_log_determinants() -> None:
    """``as_points`` and ``cholesky_log_det`` (also used by the Student-t) work in float64.

    Points come back as float64 rows whatever the input (an int or float32 array kept as
    it is would make every caller's arithmetic follow its dtype), and the log-determinant
    of a float32 factor is the float64 one of its values: a float32 logarithm misses it
    by about 1e-8 relative, far above the 1e-12 allowed.
    """
    rows, single = as_points([1, 2, 3])
    assert rows.dtype == np.float64 and rows.shape == (1, 3) and single
    rows, single = as_points(np.array([[0.1, 0.2], [0.3, 0.4]], dtype=np.float32))
    assert rows.dtype == np.float64 and not single
    np.testing.assert_array_equal(rows, np.array([[0.1, 0.2], [0.3, 0.4]], dtype=np.float32))
    (c32,) = as_float32(np.linalg.cholesky(COVS))
    (c64,) = widened(c32)
    log_det = cholesky_log_det(c32)
    assert log_det.dtype == np.float64
    expected = [np.linalg.slogdet(c @ c.T)[1] for c in c64]
    np.testing.assert_allclose(log_det, expected, rtol=1e-12)


# ------------------------------------------------------------------- sampling


def test_sampling_draws_the_components_then_cholesky_transformed_normals() -> None:
    """The documented stream: one ``choice`` of components, then ``mean + L z`` per component.

    With a diagonal covariance ``L = diag(sqrt(var))``: each coordinate is its own
    standard normal scaled. An eigen (SVD) factorisation orders the axes by variance
    (the larger first) and would swap the two coordinates' normals here.
    """
    mean, var = np.array([1.0, -2.0]), np.array([1.0, 4.0])
    draws = sample_gaussian_mixture(
        [1.0], mean[None], np.diag(var)[None], 6, np.random.default_rng(3)
    )
    rng = np.random.default_rng(3)
    rng.choice(1, size=6, p=[1.0])
    np.testing.assert_allclose(draws, mean + rng.standard_normal((6, 2)) * np.sqrt(var), rtol=1e-12)


# --------------------------------------------------------------- conditioning


def test_noise_free_conditioning_passes_through_the_observation() -> None:
    """Without noise (the default) the posterior of ``H w`` is the point ``y`` itself."""
    h = np.array([[1.0, 0.5, 0.0], [0.0, -1.0, 2.0]])
    y = np.array([0.4, -0.3])
    weights, means, covs = condition_gaussian_mixture(WEIGHTS, MEANS, COVS, h, y)
    np.testing.assert_allclose(means @ h.T, np.tile(y, (2, 1)), atol=1e-12)
    np.testing.assert_allclose(h @ covs @ h.T, np.zeros((2, 2, 2)), atol=1e-12)
    evidence = [
        w * stats.multivariate_normal(h @ m, h @ c @ h.T).pdf(y)
        for w, m, c in zip(WEIGHTS, MEANS, COVS, strict=True)
    ]
    np.testing.assert_allclose(weights, evidence / np.sum(evidence), rtol=1e-10)


def test_conditioning_with_a_full_noise_matrix_equals_the_joint_gaussian_rule() -> None:
    """A correlated noise ``R`` (not only its diagonal) enters the evidence and the gain.

    Brute force: the joint Gaussian of ``(w, y = H w + e)`` per component, conditioned
    with explicit inverses; the weights from scipy's density of ``y``.
    """
    h = np.array([[1.0, 0.5, 0.0], [0.0, -1.0, 2.0]])
    y = np.array([0.4, -0.3])
    noise = np.array([[0.3, 0.2], [0.2, 0.5]])
    weights, means, covs = condition_gaussian_mixture(WEIGHTS, MEANS, COVS, h, y, noise)
    evidence = []
    for k in range(2):
        s_yy = h @ COVS[k] @ h.T + noise
        s_wy = COVS[k] @ h.T
        gain = s_wy @ np.linalg.inv(s_yy)
        np.testing.assert_allclose(means[k], MEANS[k] + gain @ (y - h @ MEANS[k]), rtol=1e-10)
        np.testing.assert_allclose(covs[k], COVS[k] - gain @ s_wy.T, rtol=1e-10, atol=1e-12)
        evidence.append(WEIGHTS[k] * stats.multivariate_normal(h @ MEANS[k], s_yy).pdf(y))
    np.testing.assert_allclose(weights, evidence / np.sum(evidence), rtol=1e-10)


def test_integer_inputs_condition_like_floats() -> None:
    """Integer means and covariances: the posterior is still computed in floats.

    A posterior kept in the inputs' integer dtype would truncate the means (0.5 -> 0).
    """
    means, covs = np.array([[0, 0], [3, 1]]), np.array([2 * np.eye(2, dtype=int)] * 2)
    h, y = np.array([[1, 0]]), np.array([1])
    got = condition_gaussian_mixture([0.5, 0.5], means, covs, h, y, 2)
    want = condition_gaussian_mixture([0.5, 0.5], means * 1.0, covs * 1.0, h * 1.0, [1.0], 2.0)
    for a, b in zip(got, want, strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-12)
    np.testing.assert_allclose(got[1][0], [0.5, 0.0])  # half-way: prior and noise variance 2


def test_conditioning_rejects_an_observation_of_the_wrong_shape() -> None:
    with pytest.raises(ValueError, match=r"^observation has shape \(1, 2\), expected \(1, 3\)$"):
        condition_gaussian_mixture(WEIGHTS, MEANS, COVS, [[1.0, 0.0]], [0.5])


# ------------------------------------------------------------------- entropy


def test_gaussian_entropy_matches_scipy_in_any_batch_shape() -> None:
    rng = np.random.default_rng(0)
    a = rng.normal(size=(2, 3, 2, 2))
    covs = a @ np.swapaxes(a, -1, -2) + 0.5 * np.eye(2)
    expected = np.array([[stats.multivariate_normal(cov=c).entropy() for c in row] for row in covs])
    np.testing.assert_allclose(gaussian_entropy(covs), expected, rtol=1e-12)


@pytest.mark.parametrize("alpha", [0.0, 1.0])
def test_the_bound_at_alpha_0_and_1_is_the_mean_component_entropy(alpha: float) -> None:
    """``C_0 = C_1 = 0`` for every pair, so the bound is ``sum_i pi_i H(p_i)``.

    (The log of ``sum_j pi_j`` is 0.) Both ends are valid arguments (``[0, 1]``).
    """
    expected = WEIGHTS @ gaussian_entropy(COVS)
    bound = gmm_entropy_lower_bound(WEIGHTS, MEANS, COVS, alpha=alpha)
    assert bound == pytest.approx(expected, rel=1e-12)
    scaled = ScaledGaussianMixtureEntropy(COVS, alpha=alpha)(WEIGHTS, MEANS, [[1.0, 1.0]])
    assert scaled[0] == pytest.approx(expected, rel=1e-12)


def test_entropy_bounds_reject_bad_shapes_and_alphas() -> None:
    with pytest.raises(
        ValueError,
        match=r"^inconsistent shapes: weights \(3,\), means \(2, 3\), covariances \(2, 3, 3\); "
        r"expected \(\.\.\., K\), \(\.\.\., K, d\), \(\.\.\., K, d, d\)$",
    ):
        gmm_entropy_lower_bound(np.ones(3) / 3, MEANS, COVS)
    with pytest.raises(ValueError, match=r"^inconsistent shapes: .* covariances \(2, 3, 2\)"):
        gmm_entropy_lower_bound(WEIGHTS, MEANS, COVS[:, :, :2])
    with pytest.raises(ValueError, match=r"^alpha must be in \[0, 1\], found 1.5$"):
        ScaledGaussianMixtureEntropy(COVS, alpha=1.5)
    with pytest.raises(ValueError, match=r"^alpha must be in \[0, 1\], found -0.1$"):
        ScaledGaussianMixtureEntropy(COVS, alpha=-0.1)
    for shapes in (np.ones((2, 3)), np.ones((2, 3, 4))):
        with pytest.raises(ValueError, match=r"^shapes must have shape \(K, d, d\), found \("):
            ScaledGaussianMixtureEntropy(shapes)
    bound = ScaledGaussianMixtureEntropy(COVS)
    with pytest.raises(
        ValueError, match=r"^weights \(1, 2\) and factors \(1, 3\) must both be \(m, 2\)$"
    ):
        bound(WEIGHTS[None], MEANS[None], np.ones((1, 3)))
    with pytest.raises(ValueError, match=r"^factors must be > 0$"):
        bound(WEIGHTS[None], MEANS[None], [[1.0, -1.0]])


def test_scaled_bound_defaults_to_bhattacharyya_and_sees_only_the_symmetric_part() -> None:
    """``alpha = 1/2`` by default; a shape matrix enters through quadratic forms only.

    An asymmetric ``S + A`` (``A`` antisymmetric) gives the bound of ``S``: a
    factorisation that read one triangle of the unsymmetrised matrix would not.
    """
    factors = np.array([[0.4, 2.5]])
    means = MEANS[None]
    explicit = gmm_entropy_lower_bound(WEIGHTS, MEANS, factors[0, :, None, None] * COVS)
    assert ScaledGaussianMixtureEntropy(COVS)(WEIGHTS, means, factors)[0] == pytest.approx(
        explicit, rel=1e-10
    )
    skew = np.array([[0.0, 0.2, -0.1], [-0.2, 0.0, 0.3], [0.1, -0.3, 0.0]])
    asymmetric = ScaledGaussianMixtureEntropy(COVS + skew)(WEIGHTS, means, factors)
    assert asymmetric[0] == pytest.approx(explicit, rel=1e-10)
