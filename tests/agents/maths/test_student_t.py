"""Student-t conditioning and the epistemic moment matching (Eqs. 4.4-4.12), independently.

One component in two dimensions has the textbook conditional (a Student-t with ``nu + 1``
degrees of freedom, the Schur complement scaled by ``(nu + Delta^2) / (nu + 1)``), written
here from scratch; Eq. 4.12's moment-matched covariance is checked against it and against
the covariance of samples drawn by scipy's ``multivariate_t`` (so a wrong ``nu / (nu - 2)``
factor, e.g. ``/ nu``, fails by a factor of 1.5 here).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy import stats

from lfd_agents.maths.mixtures import condition_gaussian_mixture
from lfd_agents.maths.student_t import TMixture, student_t_log_pdf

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


# ------------------------------------------------------------ densities, errors


def test_log_pdf_of_one_point_is_a_scalar_and_the_mixture_density_matches_scipy() -> None:
    x = np.array([[0.1, -0.5, 2.4], [1.0, 0.0, 1.0], [-0.7, -1.3, 2.9]])
    single = student_t_log_pdf(x[2], MEAN, SCALE, 4.5)
    assert np.ndim(single) == 0  # not an array of shape (1,)
    expected = stats.multivariate_t(MEAN, SCALE, df=4.5).logpdf(x[2])
    assert float(single) == pytest.approx(expected, rel=1e-12)
    # Two components, three points: the log-sum-exp runs over the components.
    mixture = TMixture([0.25, 0.75], [MEAN, -MEAN], [SCALE, 2 * SCALE], [4.5, 9.0])
    density = 0.25 * stats.multivariate_t(MEAN, SCALE, df=4.5).pdf(x) + 0.75 * stats.multivariate_t(
        -MEAN, 2 * SCALE, df=9.0
    ).pdf(x)
    np.testing.assert_allclose(mixture.log_pdf(x), np.log(density), rtol=1e-12)


def test_a_component_of_zero_weight_drops_out_silently() -> None:
    """``log 0 = -inf`` is expected there: no RuntimeWarning (the test run makes it an error)."""
    mixture = TMixture([0.0, 1.0], [MEAN, -MEAN], [SCALE, SCALE], [4.0, 6.0])
    x = np.array([[0.0, 0.0, 0.0], [1.0, -1.0, 0.5]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        log_pdf = mixture.log_pdf(x)
    np.testing.assert_allclose(log_pdf, student_t_log_pdf(x, -MEAN, SCALE, 6.0), rtol=1e-12)


def test_float32_scale_is_factorised_in_float64() -> None:
    """A float32 Cholesky factor would miss the float64 density by about 1e-7 relative."""
    x = np.array([[0.1, -0.5, 2.4]])
    scale32 = SCALE.astype(np.float32)
    np.testing.assert_allclose(
        student_t_log_pdf(x, MEAN, scale32, 3.0),
        student_t_log_pdf(x, MEAN, scale32.astype(np.float64), 3.0),
        rtol=1e-12,
    )


def test_student_t_log_pdf_names_its_bad_arguments() -> None:
    with pytest.raises(ValueError, match=r"^x has 2 columns, expected 3 \(the size of mean\)$"):
        student_t_log_pdf(np.zeros((4, 2)), MEAN, SCALE, 3.0)
    with pytest.raises(ValueError, match=r"^dof must be > 0, found 0$"):
        student_t_log_pdf(MEAN, MEAN, SCALE, 0)
    with pytest.raises(ValueError, match=r"^scale must be symmetric positive definite$"):
        student_t_log_pdf(MEAN, MEAN, -SCALE, 3.0)


# ----------------------------------------------------------- covariance, mode


def test_covariance_is_nu_over_nu_minus_2_times_the_scale_and_needs_nu_above_2() -> None:
    mixture = TMixture([0.5, 0.5], [MEAN, MEAN], [SCALE, SCALE], [2.5, 12.0])
    np.testing.assert_allclose(mixture.covariances(), [5 * SCALE, 1.2 * SCALE], rtol=1e-12)
    at_two = TMixture([1.0], [MEAN], [SCALE], [2.0])
    with pytest.raises(
        ValueError, match=r"^a Student-t has a covariance only for dof > 2, found \[2\.\]$"
    ):
        at_two.covariances()


def test_mode_is_the_component_location_of_highest_mixture_density() -> None:
    """Brute force with scipy: the second location is the denser one (a narrow, heavy peak)."""
    means = np.array([[0.0, 0.0], [3.0, 1.0]])
    scales = np.array([np.eye(2), 0.05 * np.eye(2)])
    mixture = TMixture([0.6, 0.4], means, scales, [5.0, 5.0])
    densities = [
        sum(
            w * stats.multivariate_t(m, s, df=5.0).pdf(point)
            for w, m, s in zip([0.6, 0.4], means, scales, strict=True)
        )
        for point in means
    ]
    assert int(np.argmax(densities)) == 1
    np.testing.assert_array_equal(mixture.mode(), means[1])


# ------------------------------------------------------------------ sampling


def test_sampling_follows_the_documented_construction() -> None:
    """``m + chol(L) z / sqrt(u / nu)``: components by one ``choice``, then ``z``, then ``u``.

    The stream is pinned (seeded experiments reproduce their numbers); one draw and a
    few draws are both checked (a component that draws exactly one sample is sampled too).
    """
    mixture = TMixture([1.0], [[2.0]], [[[0.25]]], [5.0])
    for n in (1, 4):
        draws = mixture.sample(n, np.random.default_rng(11))
        rng = np.random.default_rng(11)
        rng.choice(1, size=n, p=[1.0])
        z = 0.5 * rng.standard_normal((n, 1))
        u = rng.chisquare(5.0, size=n)
        np.testing.assert_allclose(draws, 2.0 + z / np.sqrt(u / 5.0)[:, None], rtol=1e-12)


def test_sampling_skips_components_that_draw_nothing() -> None:
    """Monte Carlo: with the first weight 0 every draw comes from the second component."""
    mixture = TMixture([0.0, 1.0], [[-4.0], [5.0]], [[[1.0]], [[0.5]]], [6.0, 6.0])
    draws = mixture.sample(20_000, np.random.default_rng(0))
    variance = 0.5 * 6.0 / 4.0
    assert draws.mean() == pytest.approx(5.0, abs=5 * np.sqrt(variance / 20_000))
    assert draws.var() == pytest.approx(variance, rel=0.1)


def test_sampling_a_scale_that_is_not_positive_definite_names_it() -> None:
    mixture = TMixture([1.0], [[0.0, 0.0]], [[[1.0, 2.0], [2.0, 1.0]]], [5.0])
    with pytest.raises(ValueError, match=r"^scales must be symmetric positive definite$"):
        mixture.sample(3, np.random.default_rng(0))


# ------------------------------------------------------------ the linear map


def test_linear_map_is_the_distribution_of_h_x() -> None:
    """A selection gives the marginal; a general ``H`` the moments of mapped samples."""
    mixture = TMixture([0.3, 0.7], [MEAN, -MEAN], [SCALE, 0.5 * SCALE], [6.0, 9.0])
    selected = mixture.linear_map([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    marginal = mixture.marginal([2, 0])
    for name in ("weights", "means", "scales", "dofs"):
        np.testing.assert_allclose(getattr(selected, name), getattr(marginal, name), rtol=1e-12)
    h = np.array([[1.0, -2.0, 0.5]])
    mapped = mixture.linear_map(h)
    samples = mixture.sample(100_000, np.random.default_rng(1)) @ h.T
    mean = mapped.weights @ mapped.means
    second = np.einsum("k,kij->ij", mapped.weights, mapped.covariances()) + np.einsum(
        "k,ki,kj->ij", mapped.weights, mapped.means, mapped.means
    )
    assert samples.mean() == pytest.approx(mean[0], abs=0.03)
    assert samples.var() == pytest.approx((second - np.outer(mean, mean))[0, 0], rel=0.05)
    with pytest.raises(ValueError, match=r"^observation has shape \(1, 2\), expected \(p, 3\)$"):
        mixture.linear_map([[1.0, 0.0]])


# --------------------------------------------------------------- epistemic part


def test_epistemic_factors_accept_three_conditional_degrees_of_freedom() -> None:
    """``nu' = 3 > 2``: ``s = Delta^2 / (nu' - 2) = Delta^2``; ``nu' = 2`` is refused in full."""
    conditional = TMixture(np.ones(1), MEAN[None], SCALE[None], np.array([2.0])).condition(
        [0], [1.4]
    )
    delta2 = (1.4 - MEAN[0]) ** 2 / SCALE[0, 0]
    np.testing.assert_allclose(conditional.epistemic_factors(), [[delta2]], rtol=1e-12)
    low = TMixture(np.ones(1), MEAN[None], SCALE[None], np.array([1.0])).condition([0], [1.0])
    with pytest.raises(
        ValueError,
        match=r"^moment matching needs conditional dof > 2, found \[2\.\]: components with "
        r"almost no data have too few degrees of freedom$",
    ):
        low.epistemic_factors()


# ------------------------------------------------------------- conditioning


def test_conditional_weights_are_the_prior_times_the_observation_density() -> None:
    """Eq. 4.5 by scipy: ``pi_k' ~ pi_k t(y | H m_k, H L_k H^T, nu_k)``, unequal dofs.

    With one dof per component the normalising constants (``Gamma``, ``(nu pi)^(p/2)``)
    differ between components and do not cancel.
    """
    means = np.array([MEAN, MEAN + [0.5, -0.4, 0.3]])
    scales = np.array([SCALE, 1.5 * SCALE])
    dofs = np.array([2.5, 30.0])
    mixture = TMixture([0.4, 0.6], means, scales, dofs)
    h = np.array([[1.0, 0.0, 0.0], [0.3, 1.0, -0.5]])
    y = np.array([[0.9, -1.5], [0.2, 0.4]])
    conditional = mixture.condition_linear(h, y)
    for j in range(2):
        prior = [
            w * stats.multivariate_t(h @ m, h @ s @ h.T, df=nu).pdf(y[j])
            for w, m, s, nu in zip([0.4, 0.6], means, scales, dofs, strict=True)
        ]
        np.testing.assert_allclose(conditional.weights[j], prior / np.sum(prior), rtol=1e-10)


def test_a_full_noise_matrix_tends_to_the_gaussian_rule_with_the_same_noise() -> None:
    """A correlated ``R``, not only its diagonal, enters the conditioning (nu -> inf)."""
    means, scales = np.array([MEAN, -MEAN]), np.array([SCALE, 0.7 * SCALE])
    h = np.array([[1.0, 0.0, 0.5], [0.0, 1.0, 0.0]])
    y, noise = np.array([0.2, -0.3]), np.array([[0.3, 0.2], [0.2, 0.4]])
    g_weights, g_means, g_covs = condition_gaussian_mixture([0.5, 0.5], means, scales, h, y, noise)
    conditional = TMixture([0.5, 0.5], means, scales, [1e9, 1e9]).condition_linear(h, y, noise)
    np.testing.assert_allclose(conditional.weights[0], g_weights, rtol=1e-6)
    np.testing.assert_allclose(conditional.means[0], g_means, atol=1e-9)
    np.testing.assert_allclose(conditional.scales()[0], g_covs, rtol=1e-6, atol=1e-9)


def test_conditioning_with_a_component_of_zero_weight_is_silent() -> None:
    mixture = TMixture([0.0, 1.0], [MEAN, -MEAN], [SCALE, SCALE], [4.0, 6.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        conditional = mixture.condition([0], [[0.3], [-0.2]])
    np.testing.assert_allclose(conditional.weights, [[0.0, 1.0], [0.0, 1.0]])


def test_indices_select_dimensions_and_bad_ones_are_named() -> None:
    mixture = TMixture([1.0], [MEAN], [SCALE], [5.0])
    # Indices in a float array with integer values select the same dimensions.
    as_floats = mixture.marginal(np.array([2.0, 0.0]))
    np.testing.assert_array_equal(as_floats.means, mixture.marginal([2, 0]).means)
    np.testing.assert_array_equal(as_floats.means, [[MEAN[2], MEAN[0]]])
    for bad in ([-1], [[0, 1]], [3]):
        with pytest.raises(ValueError, match=r"^indices must be in \[0, 3\), found "):
            mixture.marginal(bad)
    with pytest.raises(ValueError, match=r"^indices must be distinct, found \[0 0\]$"):
        mixture.marginal([0, 0])
    with pytest.raises(ValueError, match=r"^cannot condition on every dimension$"):
        mixture.condition([0, 1, 2], [0.0, 0.0, 0.0])


def test_conditioning_names_its_bad_arguments() -> None:
    mixture = TMixture([1.0], [MEAN], [SCALE], [5.0])
    with pytest.raises(ValueError, match=r"^observation has shape \(1, 3, 3\), expected \(p, 3\)$"):
        mixture.condition_linear(np.ones((1, 3, 3)), [0.0])
    with pytest.raises(ValueError, match=r"^observation has shape \(1, 2\), expected \(p, 3\)$"):
        mixture.condition_linear([[1.0, 0.0]], [0.0])
    with pytest.raises(
        ValueError, match=r"^noise has shape \(3, 3\), expected \(2, 2\) or a float$"
    ):
        mixture.condition_linear(np.eye(3)[:2], [0.0, 0.0], np.eye(3))
    with pytest.raises(
        ValueError, match=r"^values has shape \(4, 2\), expected \(1,\) or \(m, 1\)$"
    ):
        mixture.condition([0], np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"^values contains NaN or inf$"):
        mixture.condition([0], [np.inf])


# ------------------------------------------------------------- the mixture itself


def test_a_mixture_holds_read_only_float64_arrays_whatever_it_is_given() -> None:
    """Integer lists and float32 arrays become float64 (the annotations), frozen in place.

    A mixture that kept float32 would compute its log-gammas, log-weights and Cholesky
    factors in single precision: its density would then miss the float64 one of the
    same values by about 1e-7 relative, far above the 1e-12 checked here.
    """
    integers = TMixture([1], [[0, 1]], [[[2, 1], [1, 3]]], [5])
    for name in ("weights", "means", "scales", "dofs"):
        array = getattr(integers, name)
        assert array.dtype == np.float64, name
        assert not array.flags.writeable, name
        with pytest.raises(ValueError, match="read-only"):
            array[...] = 0.0
    parts32 = (
        np.array([0.3, 0.7], dtype=np.float32),
        np.array([MEAN, -MEAN], dtype=np.float32),
        np.array([SCALE, 0.6 * SCALE], dtype=np.float32),
        np.array([4.7, 9.3], dtype=np.float32),
    )
    single = TMixture(*parts32)
    double = TMixture(*(part.astype(np.float64) for part in parts32))
    x = np.array([[0.1, -0.5, 2.4], [1.0, 0.0, 1.0]])
    np.testing.assert_allclose(single.log_pdf(x), double.log_pdf(x), rtol=1e-12)
    conditional32, conditional64 = single.condition([0], [0.9]), double.condition([0], [0.9])
    np.testing.assert_allclose(conditional32.weights, conditional64.weights, rtol=1e-12)
    np.testing.assert_allclose(conditional32.scales(), conditional64.scales(), rtol=1e-12)
    draws32 = single.sample(5, np.random.default_rng(2))
    np.testing.assert_allclose(draws32, double.sample(5, np.random.default_rng(2)), rtol=1e-12)


def test_each_inconsistent_shape_is_refused_with_the_expected_shapes() -> None:
    """Two components in 3-D; one of weights, dofs or scales of the wrong size at a time."""
    good = {"weights": [0.5, 0.5], "means": [MEAN, -MEAN], "scales": [SCALE, SCALE]}
    good["dofs"] = [4.0, 6.0]
    bad = {"weights": [0.25, 0.25, 0.5], "dofs": [4.0], "scales": [SCALE]}
    for name, value in bad.items():
        with pytest.raises(
            ValueError,
            match=r"^inconsistent shapes: .*; expected \(K,\), \(K, d\), \(K, d, d\), \(K,\)$",
        ):
            TMixture(**{**good, name: value})


def test_weights_must_be_a_distribution_and_parameters_finite() -> None:
    """Weights summing to 1 with a negative one are refused; NaN or inf are named."""
    with pytest.raises(ValueError, match=r"^weights must be >= 0 and sum to 1, found "):
        TMixture([1.5, -0.5], [MEAN, -MEAN], [SCALE, SCALE], [4.0, 6.0])
    with pytest.raises(ValueError, match=r"^means contains NaN or inf$"):
        TMixture([1.0], [[0.0, np.nan, 1.0]], [SCALE], [4.0])
    with pytest.raises(ValueError, match=r"^scales contains NaN or inf$"):
        TMixture([1.0], [MEAN], [np.where(np.eye(3) > 0, np.inf, 0.0)], [4.0])


def test_a_conditioner_factorised_once_serves_every_value() -> None:
    """Reusing a conditioner equals conditioning afresh at each value, one or several at a
    time; it keeps ``H`` as given, in float64 (integer ``H`` too).
    """
    mixture = TMixture([0.3, 0.7], [MEAN, -MEAN], [SCALE, 0.5 * SCALE], [6.0, 9.0])
    h = [[1, 0, 2], [0, 1, -1]]
    conditioner = mixture.conditioner(h, 0.1, keep=[0, 2])
    assert conditioner.observation.dtype == np.float64
    np.testing.assert_array_equal(conditioner.observation, h)
    values = np.array([[0.2, -0.4], [1.5, 0.3], [-2.0, 1.0]])
    together = conditioner(values)
    for j, value in enumerate(values):
        alone = mixture.condition_linear(np.array(h, dtype=float), value, 0.1, keep=[0, 2])
        np.testing.assert_allclose(together.weights[j], alone.weights[0], rtol=1e-12)
        np.testing.assert_allclose(together.means[j], alone.means[0], rtol=1e-12)
        np.testing.assert_allclose(together.at(j).scales, alone.at(0).scales, rtol=1e-12)


def test_building_a_mixture_leaves_the_callers_arrays_alone() -> None:
    """The mixture freezes its own copies: the float64 arrays it was built from stay
    writable, and editing them afterwards does not change the mixture.
    """
    parts = [np.array([0.4, 0.6]), np.array([MEAN, -MEAN]), np.array([SCALE, SCALE])]
    parts.append(np.array([4.0, 6.0]))
    mixture = TMixture(*parts)
    for part in parts:
        assert part.flags.writeable
        part[...] = 0.5  # does not raise "assignment destination is read-only"
    np.testing.assert_array_equal(mixture.weights, [0.4, 0.6])
    np.testing.assert_array_equal(mixture.means, [MEAN, -MEAN])
    np.testing.assert_array_equal(mixture.scales, [SCALE, SCALE])
    np.testing.assert_array_equal(mixture.dofs, [4.0, 6.0])
