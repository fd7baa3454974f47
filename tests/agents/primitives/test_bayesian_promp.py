"""Student-t mixtures, the BGMM predictive, the entropy bound and BayesianProMP.

Every formula is checked against independent evidence: scipy's multivariate t, a
hand-written Normal-Wishart posterior (Bishop 10.2), Monte Carlo estimates, the
Gaussian limit of the Student-t, and the algebraic properties of Fig. 4.3.
"""

from __future__ import annotations

import copy
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import multivariate_t
from sklearn.exceptions import NotFittedError
from sklearn.mixture import BayesianGaussianMixture

from lfd_agents import BayesianProMP
from lfd_agents.experiments.pouring.uncertainty import (
    coin_entropies,
    toy_dataset,
    toy_uncertainties,
)
from lfd_agents.maths.mixtures import (
    ScaledGaussianMixtureEntropy,
    condition_gaussian_mixture,
    gaussian_entropy,
    gmm_entropy_lower_bound,
    gmm_log_pdf,
)
from lfd_agents.maths.student_t import TMixture, student_t_log_pdf
from lfd_agents.primitives.bayesian_promp import joint_covariance_prior, t_mixture_from_bgmm


def random_spd(rng: np.random.Generator, d: int, scale: float = 1.0) -> np.ndarray:
    a = rng.normal(size=(d, d))
    return scale * (a @ a.T / d + 0.5 * np.eye(d))


def random_t_mixture(rng: np.random.Generator, K: int = 2, d: int = 3) -> TMixture:
    weights = rng.dirichlet(np.ones(K) * 3)
    means = rng.normal(0, 2, (K, d))
    scales = np.array([random_spd(rng, d) for _ in range(K)])
    dofs = rng.uniform(5, 12, K)
    return TMixture(weights, means, scales, dofs)


# ------------------------------------------------------------------ densities


@given(seed=st.integers(0, 10_000), d=st.integers(1, 4), dof=st.floats(0.5, 50))
@settings(max_examples=30, deadline=None)
def test_student_t_log_pdf_matches_scipy(seed: int, d: int, dof: float) -> None:
    rng = np.random.default_rng(seed)
    mean, scale = rng.normal(size=d), random_spd(rng, d)
    x = rng.normal(size=(5, d)) * 3
    expected = multivariate_t(mean, scale, df=dof).logpdf(x)
    np.testing.assert_allclose(student_t_log_pdf(x, mean, scale, dof), expected, rtol=1e-10)


def test_t_mixture_log_pdf_integrates_to_one_and_sampling_matches_moments() -> None:
    rng = np.random.default_rng(0)
    mixture = TMixture([0.3, 0.7], [[-2.0], [1.5]], [[[0.5]], [[0.2]]], [4.0, 7.0])
    grid = np.linspace(-60, 60, 200_001)[:, None]
    mass = np.exp(mixture.log_pdf(grid)).sum() * (grid[1, 0] - grid[0, 0])
    assert mass == pytest.approx(1.0, abs=2e-3)  # heavy tails beyond +-60 hold ~1e-4
    samples = mixture.sample(400_000, rng)
    mean = 0.3 * -2.0 + 0.7 * 1.5
    second = 0.3 * (0.5 * 4 / 2 + 4.0) + 0.7 * (0.2 * 7 / 5 + 2.25)
    assert samples.mean() == pytest.approx(mean, abs=0.01)
    assert samples.var() == pytest.approx(second - mean**2, rel=0.03)


def test_invalid_mixtures_are_rejected() -> None:
    with pytest.raises(ValueError, match="sum to 1"):
        TMixture([0.5, 0.6], np.zeros((2, 1)), np.ones((2, 1, 1)), [3.0, 3.0])
    with pytest.raises(ValueError, match="inconsistent shapes"):
        TMixture([1.0], np.zeros((1, 2)), np.ones((1, 1, 1)), [3.0])
    with pytest.raises(ValueError, match="dofs must be > 0"):
        TMixture([1.0], np.zeros((1, 1)), np.ones((1, 1, 1)), [0.0])
    mixture = TMixture([1.0], np.zeros((1, 2)), np.eye(2)[None], [3.0])
    with pytest.raises(ValueError, match=r"indices must be in \[0, 2\)"):
        mixture.condition([2], [0.0])
    with pytest.raises(ValueError, match="cannot condition on every dimension"):
        mixture.condition([0, 1], [0.0, 0.0])
    with pytest.raises(ValueError, match="values contains NaN"):
        mixture.condition([0], [np.nan])


# ---------------------------------------------------------------- conditioning


def test_conditional_matches_monte_carlo() -> None:
    """Sample the joint, keep samples whose context is nearest c0, compare moments."""
    rng = np.random.default_rng(1)
    mixture = random_t_mixture(rng, K=2, d=3)
    c0 = np.array([mixture.means[0, 0] + 0.7])
    conditional = mixture.condition([0], c0)
    component = conditional.at(0)
    weights = component.weights
    means = component.means
    covs = component.covariances()
    mean = weights @ means
    cov = np.einsum("k,kij->ij", weights, covs + np.einsum("ki,kj->kij", means, means))
    cov -= np.outer(mean, mean)
    samples = mixture.sample(3_000_000, rng)
    near = samples[np.abs(samples[:, 0] - c0[0]) < 0.01][:, 1:]
    assert len(near) > 5_000
    standard_error = np.sqrt(np.diag(cov) / len(near))
    np.testing.assert_array_less(np.abs(near.mean(axis=0) - mean), 5 * standard_error + 0.01)
    np.testing.assert_allclose(np.cov(near, rowvar=False), cov, rtol=0.1, atol=0.03)


def test_conditioning_a_subset_equals_the_selection_observation() -> None:
    rng = np.random.default_rng(2)
    mixture = random_t_mixture(rng, K=3, d=4)
    values = rng.normal(size=(6, 2))
    subset = mixture.condition([0, 2], values)
    selection = np.zeros((2, 4))
    selection[0, 0] = selection[1, 2] = 1.0
    linear = mixture.condition_linear(selection, values, keep=[1, 3])
    for name in ("weights", "means", "schur", "dofs", "mahalanobis"):
        np.testing.assert_allclose(getattr(subset, name), getattr(linear, name), atol=1e-12)


def test_linear_conditioning_tends_to_the_gaussian_rule_for_large_dof() -> None:
    """Via-points through Phi: with nu -> inf the t rule is the Gaussian rule."""
    rng = np.random.default_rng(3)
    K, d = 2, 5
    weights, means = np.array([0.4, 0.6]), rng.normal(size=(K, d))
    covs = np.array([random_spd(rng, d) for _ in range(K)])
    h = rng.normal(size=(2, d))
    y = rng.normal(size=2)
    noise = 0.05 * np.eye(2)
    g_weights, g_means, g_covs = condition_gaussian_mixture(weights, means, covs, h, y, noise)
    mixture = TMixture(weights, means, covs, [1e9, 1e9])
    conditional = mixture.condition_linear(h, y, noise)
    np.testing.assert_allclose(conditional.weights[0], g_weights, rtol=1e-6)
    np.testing.assert_allclose(conditional.means[0], g_means, atol=1e-9)
    np.testing.assert_allclose(conditional.scales()[0], g_covs, rtol=1e-6, atol=1e-9)


def test_uncertainty_split_properties_of_fig_4_3() -> None:
    """Per component: aleatoric constant, epistemic quadratic in the distance, sum = Eq. 4.8."""
    rng = np.random.default_rng(4)
    mixture = random_t_mixture(rng, K=2, d=3)
    contexts = mixture.means[0, 0] + np.linspace(-3, 3, 13)[:, None]
    conditional = mixture.condition([0], contexts)
    aleatoric, epistemic = conditional.aleatoric(), conditional.epistemic()
    np.testing.assert_allclose(aleatoric, aleatoric[:1].repeat(len(contexts), 0), rtol=1e-12)
    np.testing.assert_allclose(aleatoric + epistemic, conditional.scales(), rtol=1e-12)
    # Epistemic of component 0 / (c - m_c)^2 is the same matrix at every context.
    distance2 = (contexts[:, 0] - mixture.means[0, 0]) ** 2
    away = distance2 > 1e-9
    ratio = epistemic[away, 0] / distance2[away, None, None]
    np.testing.assert_allclose(ratio, ratio[:1].repeat(away.sum(), 0), rtol=1e-9)
    assert np.allclose(epistemic[~away, 0], 0.0)


def test_toy_epistemic_is_zero_near_data_and_grows_away_while_aleatoric_follows_noise() -> None:
    x, y = toy_dataset()
    query = np.array([-2.5, 3.5, 8.0, 12.0, -8.0, -12.0])
    result = toy_uncertainties(x, y, query)
    epistemic, aleatoric = result["epistemic_std"], result["aleatoric_std"]
    assert epistemic[0] < 0.3 and epistemic[1] < 0.05  # inside the clusters
    assert epistemic[3] > epistemic[2] > 3 * epistemic[1]  # growing to the right
    assert epistemic[5] > epistemic[4] > 3 * epistemic[0]  # and to the left
    assert aleatoric[0] > 5 * aleatoric[1]  # noisy left cluster, precise right one
    assert result["entropy_total"][0] > result["entropy_total"][2]  # total favours noise
    assert result["entropy_epistemic"][2] > result["entropy_epistemic"][0]  # epistemic not


# ----------------------------------------------------------- BGMM predictive


def test_bgmm_predictive_equals_the_hand_written_normal_wishart_posterior() -> None:
    """One component: the variational posterior is exact (Bishop Eqs. 10.58-10.63, 10.81)."""
    rng = np.random.default_rng(5)
    data = rng.normal(size=(15, 3)) @ np.array([[1, 0, 0], [0.5, 1, 0], [0, 0.3, 0.2]])
    prior_cov = np.diag([0.01, 1.0, 1.0])
    bgmm = BayesianGaussianMixture(
        n_components=1, covariance_prior=prior_cov, reg_covar=0.0, random_state=0
    ).fit(data)
    mixture, kept = t_mixture_from_bgmm(bgmm)
    n, d = data.shape
    beta0, m0, nu0 = 1.0, data.mean(axis=0), d  # sklearn's defaults
    mean = data.mean(axis=0)
    scatter = (data - mean).T @ (data - mean)
    beta, nu = beta0 + n, nu0 + n
    m = (beta0 * m0 + n * mean) / beta
    w_inv = prior_cov + scatter + beta0 * n / beta * np.outer(mean - m0, mean - m0)
    dof = nu + 1 - d
    scale = (1 + beta) / (dof * beta) * w_inv  # inverse of Bishop's L_k
    assert kept.tolist() == [0]
    np.testing.assert_allclose(mixture.means[0], m, atol=1e-10)
    np.testing.assert_allclose(mixture.dofs, [dof])
    np.testing.assert_allclose(mixture.scales[0], scale, rtol=1e-8)


def test_bgmm_predictive_matches_sampling_the_posterior() -> None:
    """Monte Carlo of p(x | data) = E_q[N(x | mu, Lambda^-1)] against the t's covariance."""
    from scipy.stats import wishart

    rng = np.random.default_rng(6)
    data = rng.normal(size=(12, 2)) * [1.0, 0.3]
    bgmm = BayesianGaussianMixture(n_components=1, reg_covar=0.0, random_state=0).fit(data)
    mixture, _ = t_mixture_from_bgmm(bgmm)
    nu, beta = bgmm.degrees_of_freedom_[0], bgmm.mean_precision_[0]
    w = np.linalg.inv(nu * bgmm.covariances_[0])  # Bishop's W_k
    precisions = wishart(df=nu, scale=w).rvs(200_000, random_state=rng)
    covs = np.linalg.inv(precisions)
    # x = mu + e with mu ~ N(m, (beta Lambda)^-1), e ~ N(0, Lambda^-1): cov = (1 + 1/beta) Lambda^-1
    expected = (1 + 1 / beta) * covs.mean(axis=0)
    np.testing.assert_allclose(mixture.covariances()[0], expected, rtol=0.03)


# ------------------------------------------------------------------- entropy


@pytest.mark.parametrize("separation", [0.0, 1.0, 3.0])
def test_entropy_lower_bound_is_below_monte_carlo(separation: float) -> None:
    rng = np.random.default_rng(7)
    d, K = 3, 3
    weights = rng.dirichlet(np.ones(K))
    means = separation * rng.normal(size=(K, d))
    covs = np.array([random_spd(rng, d, 0.5) for _ in range(K)])
    labels = rng.choice(K, size=100_000, p=weights)
    chol = np.linalg.cholesky(covs)
    x = means[labels] + np.einsum("nij,nj->ni", chol[labels], rng.standard_normal((100_000, d)))
    log_p = gmm_log_pdf(x, weights, means, covs)
    monte_carlo, error = -log_p.mean(), 3 * log_p.std() / np.sqrt(len(x))
    assert gmm_entropy_lower_bound(weights, means, covs) <= monte_carlo + error


def test_entropy_lower_bound_is_tight_for_a_well_separated_mixture() -> None:
    rng = np.random.default_rng(8)
    weights = np.array([0.2, 0.5, 0.3])
    means = np.array([[0.0, 0.0], [20.0, 0.0], [0.0, 20.0]])
    covs = np.array([random_spd(rng, 2) for _ in range(3)])
    labels = rng.choice(3, size=100_000, p=weights)
    chol = np.linalg.cholesky(covs)
    x = means[labels] + np.einsum("nij,nj->ni", chol[labels], rng.standard_normal((100_000, 2)))
    monte_carlo = -gmm_log_pdf(x, weights, means, covs).mean()
    bound = gmm_entropy_lower_bound(weights, means, covs)
    assert bound <= monte_carlo + 0.02
    assert abs(bound - monte_carlo) <= 0.1 * abs(monte_carlo)
    # Far apart: sum of component entropies plus the entropy of the weights.
    exact = weights @ gaussian_entropy(covs) - weights @ np.log(weights)
    assert bound == pytest.approx(exact, abs=1e-6)


@pytest.mark.parametrize("alpha", [0.5, 0.2])
def test_scaled_entropy_bound_equals_the_explicit_one(alpha: float) -> None:
    rng = np.random.default_rng(10)
    K, d, m = 4, 12, 30
    shapes = np.array([random_spd(rng, d) for _ in range(K)])
    weights = rng.dirichlet(np.ones(K), m)
    weights[0, 1] = 0.0  # a component of zero weight drops out
    weights[0] /= weights[0].sum()
    means = rng.normal(size=(m, K, d))
    factors = rng.uniform(1e-3, 5.0, (m, K))
    bound = ScaledGaussianMixtureEntropy(shapes, alpha=alpha)
    explicit = gmm_entropy_lower_bound(
        weights, means, factors[:, :, None, None] * shapes[None], alpha=alpha
    )
    np.testing.assert_allclose(bound(weights, means, factors), explicit, rtol=1e-10, atol=1e-10)
    with pytest.raises(ValueError, match="factors must be > 0"):
        bound(weights, means, np.zeros((m, K)))


def test_entropy_of_one_gaussian_is_exact_and_batches_broadcast() -> None:
    rng = np.random.default_rng(9)
    covs = np.array([random_spd(rng, 4) for _ in range(6)])[:, None]
    means = rng.normal(size=(6, 1, 4))
    bound = gmm_entropy_lower_bound(np.ones((6, 1)), means, covs)
    np.testing.assert_allclose(bound, gaussian_entropy(covs[:, 0]), rtol=1e-12)
    with pytest.raises(ValueError, match="alpha must be in"):
        gmm_entropy_lower_bound(np.ones(1), means[0], covs[0], alpha=2.0)


def test_coin_example() -> None:
    entropies = coin_entropies()
    assert entropies["gold"] == pytest.approx(0.69, abs=0.005)
    assert entropies["silver"] == pytest.approx(0.64, abs=0.005)


# ------------------------------------------------------------- BayesianProMP


def linear_demonstrations(n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    contexts = rng.uniform(0.05, 1.0, (n, 1))
    t = np.linspace(0, 1, 100)
    trajectories = (1.0 + contexts) * np.sin(np.pi * t) + 0.005 * rng.normal(size=(n, 100))
    return contexts, trajectories[:, :, None]


def test_bayesian_promp_fits_predicts_and_follows_the_thesis_settings() -> None:
    contexts, trajectories = linear_demonstrations(12)
    model = BayesianProMP(random_state=0).fit(contexts, trajectories)
    assert model.bgmm_.n_components == 5
    assert model.basis_.shape == (100, 20)
    np.testing.assert_allclose(np.diag(model.bgmm_.covariance_prior)[:2], [0.01, 1.0])
    prediction = model.predict(contexts[0])
    assert prediction.shape == (100, 1)
    assert np.max(np.abs(prediction - trajectories[0])) < 0.05
    three = BayesianProMP().fit(contexts[:3], trajectories[:3])
    assert three.bgmm_.n_components == 2  # strictly fewer than the demonstrations
    assert (
        BayesianProMP(bgmm_params={"max_iter": 7}).fit(contexts, trajectories).bgmm_.max_iter == 7
    )


def test_epistemic_entropy_is_vectorised_and_lower_near_the_data() -> None:
    contexts, trajectories = linear_demonstrations(2)
    contexts = np.array([[0.4], [0.6]])
    model = BayesianProMP(random_state=0).fit(contexts, trajectories)
    grid = np.linspace(0.05, 1.0, 40)[:, None]
    entropy = model.epistemic_entropy(grid)
    one_by_one = np.array([model.epistemic_entropy(c)[0] for c in grid])
    np.testing.assert_allclose(entropy, one_by_one, rtol=1e-10)
    conditional = model.condition(grid)
    explicit = gmm_entropy_lower_bound(*conditional.epistemic_gmm())
    np.testing.assert_allclose(entropy, explicit, rtol=1e-10)
    assert entropy[0] > entropy[20] and entropy[-1] > entropy[20]  # far ends above the middle


def test_bayesian_promp_validation() -> None:
    contexts, trajectories = linear_demonstrations(4)
    with pytest.raises(ValueError, match="at least 2 demonstrations"):
        BayesianProMP().fit(contexts[:1], trajectories[:1])
    with pytest.raises(ValueError, match="C has 3 rows but Y has 4"):
        BayesianProMP().fit(contexts[:3], trajectories)
    with pytest.raises(ValueError, match="C contains NaN"):
        BayesianProMP().fit(np.full((4, 1), np.nan), trajectories)
    with pytest.raises(NotFittedError):
        BayesianProMP().epistemic_entropy([[0.5]])
    model = BayesianProMP().fit(contexts, trajectories)
    with pytest.raises(ValueError, match=r"contexts has shape \(2, 3\), expected \(n, 1\)"):
        model.epistemic_entropy(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="predict takes one context"):
        model.predict([[0.1], [0.2]])


# ------------------------------------------- BayesianProMP: interface and messages


def two_by_two_demonstrations(n: int = 8, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Contexts in 2-D, trajectories of 30 samples in 2-D (both sizes differ from 1)."""
    rng = np.random.default_rng(seed)
    contexts = rng.uniform(0.0, 1.0, (n, 2))
    t = np.linspace(0.0, 1.0, 30)
    first = (1.0 + contexts[:, :1]) * np.sin(np.pi * t)
    second = contexts[:, 1:] * np.cos(np.pi * t)
    noise = 0.005 * rng.normal(size=(n, 30, 2))
    return contexts, np.stack([first, second], axis=-1) + noise


@pytest.fixture(scope="module")
def planar() -> BayesianProMP:
    """D^c = 2, D = 2, N = 5: an error that mixes up the two sizes or the rows shows."""
    contexts, trajectories = two_by_two_demonstrations()
    return BayesianProMP(n_basis=5, random_state=0).fit(contexts, trajectories)


def test_bayesian_promp_defaults_are_the_documented_ones_and_parameters_are_stored() -> None:
    """The class docstring's defaults; every parameter is stored unchanged (sklearn)."""
    assert BayesianProMP().get_params() == {
        "n_basis": 20,
        "max_components": 5,
        "context_prior_std": 0.1,
        "weight_prior_std": 1.0,
        "ridge": 1e-6,
        "min_component_mass": 0.5,
        "prediction": "mode",
        "bgmm_params": None,
        "random_state": None,
    }
    chosen = {
        "n_basis": 7,
        "max_components": 3,
        "context_prior_std": 0.2,
        "weight_prior_std": 2.0,
        "ridge": 1e-3,
        "min_component_mass": 1.5,
        "prediction": "mean",
        "bgmm_params": {"max_iter": 9},
        "random_state": 5,
    }
    assert BayesianProMP(**chosen).get_params() == chosen


def test_bayesian_promp_parameters_are_checked_at_fit_and_named() -> None:
    """The project's rule: a ValueError naming the estimator, the parameter and the range."""
    contexts, trajectories = two_by_two_demonstrations(n=4)
    cases = [
        ({"n_basis": 0}, r"^BayesianProMP: n_basis must be >= 1, found 0$"),
        ({"max_components": 0}, r"^BayesianProMP: max_components must be >= 1, found 0$"),
        ({"context_prior_std": 0.0}, r"^BayesianProMP: context_prior_std must be a finite "),
        ({"weight_prior_std": -1.0}, r"^BayesianProMP: weight_prior_std must be a finite "),
        ({"ridge": -1e-3}, r"^BayesianProMP: ridge must be a finite number >= 0"),
        ({"min_component_mass": -0.5}, r"^BayesianProMP: min_component_mass must be a finite "),
        ({"prediction": "median"}, r"^BayesianProMP: prediction must be one of \('mode', 'mean'\)"),
    ]
    for params, message in cases:
        with pytest.raises(ValueError, match=message):
            BayesianProMP(**params).fit(contexts, trajectories)
    with pytest.raises(ValueError, match=r"^BayesianProMP\.fit: Y contains NaN or inf$"):
        BayesianProMP().fit(contexts, np.full((4, 30, 2), np.nan))
    with pytest.raises(TypeError, match=r"^BayesianProMP: C must be numbers"):
        BayesianProMP().fit("contexts", trajectories)


def test_queries_read_a_vector_of_one_context_dimension_as_rows() -> None:
    """With ``D^c = 1`` a vector (m,) is m contexts and a scalar one context.

    A check that ignored ``D^c`` would read the vector as one context of m dimensions
    (and refuse the scalar).
    """
    contexts, trajectories = linear_demonstrations(6)
    model = BayesianProMP(n_basis=5, random_state=0).fit(contexts, trajectories)
    grid = np.array([0.2, 0.5, 0.9])
    as_rows, as_vector = model.condition(grid[:, None]), model.condition(grid)
    np.testing.assert_array_equal(as_vector.weights, as_rows.weights)
    np.testing.assert_array_equal(as_vector.means, as_rows.means)
    np.testing.assert_array_equal(
        model.context_log_density(grid), model.context_log_density(grid[:, None])
    )
    np.testing.assert_array_equal(model.predict(0.5), model.predict([0.5]))


def test_queries_name_the_contexts_they_refuse(planar: BayesianProMP) -> None:
    """Three values for two context dimensions: refused by the query's own check."""
    with pytest.raises(ValueError, match=r"^contexts has shape \(3,\), expected \(n, 2\)"):
        planar.condition([0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match=r"^contexts has shape \(3,\), expected \(n, 2\)"):
        planar.context_log_density([0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match=r"^context has shape \(3,\), expected \(n, 2\)"):
        planar.predict([0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match=r"^predict takes one context, found 3$"):
        planar.predict(np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"^w has 7 values in its last axis, expected 10$"):
        planar.trajectory_from_weights(np.zeros((2, 3, 7)))
    # n_basis D = 10 values are accepted, any batch shape in front.
    assert planar.trajectory_from_weights(np.zeros((2, 3, 10))).shape == (2, 3, 30, 2)


def test_epistemic_entropy_uses_the_alpha_it_is_given(planar: BayesianProMP) -> None:
    """Eq. 4.14's Chernoff alpha is passed on, also after another alpha was cached.

    Reference: the explicit bound of the conditional's moment-matched mixture; the two
    alphas give different values here, so a bound built with the default alpha fails.
    """
    grid = np.array([[0.1, 0.9], [0.5, 0.5], [1.4, -0.3]])
    gmm = planar.condition(grid).epistemic_gmm()
    half, fifth = gmm_entropy_lower_bound(*gmm, alpha=0.5), gmm_entropy_lower_bound(*gmm, alpha=0.2)
    assert np.max(np.abs(half - fifth)) > 1e-3
    np.testing.assert_allclose(planar.epistemic_entropy(grid), half, rtol=1e-10)
    np.testing.assert_allclose(planar.epistemic_entropy(grid, alpha=0.2), fifth, rtol=1e-10)
    np.testing.assert_allclose(planar.epistemic_entropy(grid, alpha=0.5), half, rtol=1e-10)


# ------------------------------------------- the BGMM predictive: kept components


@pytest.fixture(scope="module")
def two_clusters() -> tuple[np.ndarray, BayesianGaussianMixture]:
    """10 points at 0 and 5 points at 1000 (2-D), three components: one holds no data."""
    rng = np.random.default_rng(0)
    data = np.vstack([rng.normal(size=(10, 2)), 1e3 + rng.normal(size=(5, 2))])
    # Seed 5: the big cluster is not component 0 and the covariances are not exactly
    # symmetric (both are checked where they matter).
    return data, BayesianGaussianMixture(n_components=3, random_state=5).fit(data)


def test_components_are_kept_by_their_number_of_effective_demonstrations(
    two_clusters: tuple[np.ndarray, BayesianGaussianMixture],
) -> None:
    """The component of the 10 points holds ~10 demonstrations, that of the 5 points ~5.

    Evidence: the labels sklearn predicts for the data (not the stored precisions). By
    default (0) every component is kept, the empty one too; 6 keeps the big cluster only
    (a mass counting the prior ``beta_0`` twice, 5 + 2, would keep both); above every
    mass the largest component is kept alone rather than none.
    """
    data, bgmm = two_clusters
    labels = bgmm.predict(data)
    big, small = labels[0], labels[-1]
    assert np.bincount(labels, minlength=3)[[big, small]].tolist() == [10, 5]
    assert big != 0  # the fallback must find the largest, not take the first
    mixture, kept = t_mixture_from_bgmm(bgmm)
    assert kept.tolist() == [0, 1, 2] and mixture.n_components == 3
    _, kept = t_mixture_from_bgmm(bgmm, min_component_mass=0.5)
    assert sorted(kept.tolist()) == sorted([big, small])
    only_big, kept = t_mixture_from_bgmm(bgmm, min_component_mass=6.0)
    assert kept.tolist() == [big]
    np.testing.assert_allclose(only_big.weights, [1.0])
    np.testing.assert_array_equal(only_big.means[0], bgmm.means_[big])
    fallback, kept = t_mixture_from_bgmm(bgmm, min_component_mass=100.0)
    assert kept.tolist() == [big]
    np.testing.assert_array_equal(fallback.means, only_big.means)


def test_a_component_with_exactly_the_minimum_mass_is_kept(
    two_clusters: tuple[np.ndarray, BayesianGaussianMixture],
) -> None:
    """Only components with *fewer* effective demonstrations are dropped (the docstring).

    The masses are set to whole numbers (they are 10, 5 and ~0 up to sklearn's
    regularisation) so that one equals the threshold exactly.
    """
    _, fitted = two_clusters
    bgmm = copy.deepcopy(fitted)
    labels = bgmm.predict(two_clusters[0])
    masses = np.full(3, 0.25)
    masses[labels[0]], masses[labels[-1]] = 10.0, 5.0
    bgmm.mean_precision_ = bgmm.mean_precision_prior_ + masses
    _, kept = t_mixture_from_bgmm(bgmm, min_component_mass=5.0)
    assert sorted(kept.tolist()) == sorted([labels[0], labels[-1]])


def test_predictive_degrees_of_freedom_follow_the_prior_and_must_be_positive(
    two_clusters: tuple[np.ndarray, BayesianGaussianMixture],
) -> None:
    """Eq. 4.3: ``nu^ = nu_0 + N_k + 1 - d``; sklearn's smallest prior leaves 0.5 for the
    empty component, which is valid (> 0); a posterior with ``nu^ = 0`` is refused.
    """
    data, fitted = two_clusters
    bgmm = BayesianGaussianMixture(
        n_components=3, degrees_of_freedom_prior=1.5, random_state=0
    ).fit(data)
    mixture, _ = t_mixture_from_bgmm(bgmm)
    counts = np.bincount(bgmm.predict(data), minlength=3)
    # N_k are the label counts up to the little mass the empty component takes (< 0.05).
    np.testing.assert_allclose(mixture.dofs, 1.5 + counts + 1 - 2, atol=0.05)
    assert mixture.dofs.min() < 1.0
    broken = copy.deepcopy(fitted)
    broken.degrees_of_freedom_ = np.full(3, 1.0)  # nu = d - 1: nu^ = 0
    with pytest.raises(
        ValueError,
        match=r"^predictive degrees of freedom must be > 0, found \[0\. 0\. 0\.\]: "
        r"degrees_of_freedom_prior must be > n_features - 1$",
    ):
        t_mixture_from_bgmm(broken)


def test_only_full_covariances_are_supported_and_scales_are_exactly_symmetric(
    two_clusters: tuple[np.ndarray, BayesianGaussianMixture],
) -> None:
    """sklearn's covariances are symmetric only to rounding; the predictive's scales exactly
    (the TMixture contract: symmetric positive definite).
    """
    data, bgmm = two_clusters
    assert not np.array_equal(bgmm.covariances_, np.swapaxes(bgmm.covariances_, 1, 2))
    mixture, _ = t_mixture_from_bgmm(bgmm)
    np.testing.assert_array_equal(mixture.scales, np.swapaxes(mixture.scales, 1, 2))
    diagonal = BayesianGaussianMixture(n_components=2, covariance_type="diag").fit(data)
    with pytest.raises(ValueError, match=r"^covariance_type must be 'full', found 'diag'$"):
        t_mixture_from_bgmm(diagonal)


def test_joint_covariance_prior_is_the_squared_standard_deviations() -> None:
    """Thesis 4.6: ``std^2`` on the diagonal, contexts first; a cube or a root fails."""
    np.testing.assert_allclose(
        joint_covariance_prior(2, 3, 0.1, 2.0), np.diag([0.01, 0.01, 4.0, 4.0, 4.0])
    )


# ------------------------------------------------ BayesianProMP.fit: what it hands on


def test_fit_is_sklearns_bgmm_of_the_joint_vector_with_the_given_seed() -> None:
    """Reference: sklearn's BGMM fitted by hand on ``[c, ridge weights]`` with the prior of
    thesis 4.6 and the same seed. Two EM iterations on structureless data: the result
    depends on the K-means initialisation, so an ignored seed gives other means.
    """
    rng = np.random.default_rng(1)
    contexts, trajectories = rng.uniform(0.0, 1.0, (20, 1)), rng.normal(size=(20, 30, 1))
    model = BayesianProMP(
        n_basis=4, weight_prior_std=2.0, random_state=3, bgmm_params={"max_iter": 2}
    ).fit(contexts, trajectories)
    basis = np.exp(-((np.arange(30)[:, None] - np.linspace(0, 29, 4)) ** 2) / (2 * (29 / 4) ** 2))
    basis /= basis.sum(axis=1, keepdims=True)
    weights = np.linalg.solve(basis.T @ basis + 1e-6 * np.eye(4), basis.T @ trajectories[..., 0].T)
    prior = np.diag([0.1**2] + [2.0**2] * 4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # two iterations do not converge
        reference = BayesianGaussianMixture(
            n_components=5, covariance_prior=prior, random_state=3, max_iter=2
        ).fit(np.hstack([contexts, weights.T]))
    np.testing.assert_allclose(model.bgmm_.covariance_prior, prior)
    np.testing.assert_allclose(model.bgmm_.means_, reference.means_, rtol=1e-6, atol=1e-9)
    np.testing.assert_array_equal(model.training_contexts_, contexts)
    other = BayesianProMP(n_basis=4, random_state=4, bgmm_params={"max_iter": 2})
    assert not np.allclose(other.fit(contexts, trajectories).bgmm_.means_, reference.means_)


def test_fit_silences_the_convergence_warning_and_reports_convergence() -> None:
    """Two EM iterations do not converge: sklearn warns, fit does not, ``converged_`` is
    False; the default fit converges and says so (a plain bool).
    """
    contexts, trajectories = linear_demonstrations(8)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        short = BayesianProMP(n_basis=5, random_state=0, bgmm_params={"max_iter": 2})
        assert short.fit(contexts, trajectories).converged_ is False
        full = BayesianProMP(n_basis=5, random_state=0).fit(contexts, trajectories)
    assert full.converged_ is True


def test_fit_drops_the_components_that_hold_no_demonstration() -> None:
    """``min_component_mass`` reaches the predictive: the kept components are the ones the
    training demonstrations are assigned to (sklearn's labels), 0 keeps all five.
    """
    contexts, trajectories = linear_demonstrations(12)
    model = BayesianProMP(random_state=0).fit(contexts, trajectories)
    joint = np.hstack([model.training_contexts_, model.training_weights_])
    assigned = np.unique(model.bgmm_.predict(joint))
    assert assigned.size < 5
    np.testing.assert_array_equal(model.components_, assigned)
    assert model.mixture_.n_components == assigned.size
    keep_all = BayesianProMP(random_state=0, min_component_mass=0.0).fit(contexts, trajectories)
    np.testing.assert_array_equal(keep_all.components_, np.arange(5))


def test_a_vector_of_contexts_is_one_context_dimension() -> None:
    """``C`` of shape (n,) is read as (n, 1): the same fit, not a refused shape."""
    contexts, trajectories = linear_demonstrations(6)
    as_vector = BayesianProMP(n_basis=5, random_state=0).fit(contexts[:, 0], trajectories)
    as_column = BayesianProMP(n_basis=5, random_state=0).fit(contexts, trajectories)
    assert as_vector.n_context_ == 1
    np.testing.assert_array_equal(as_vector.mixture_.means, as_column.mixture_.means)
    with pytest.raises(ValueError, match=r"^BayesianProMP: C contains NaN or inf"):
        BayesianProMP().fit(np.full((6, 1), np.nan), trajectories)
    with pytest.raises(ValueError, match=r"^BayesianProMP: C has shape \(6, 1, 1\), expected"):
        BayesianProMP().fit(np.zeros((6, 1, 1)), trajectories)


def test_fit_lets_other_warnings_of_the_bgmm_through(monkeypatch: pytest.MonkeyPatch) -> None:
    """Only the ConvergenceWarning is silenced: a BGMM whose fit also warns otherwise (a
    stand-in for, e.g., a numerical warning) still reaches the caller with that warning.
    Silencing every warning in the block would hide it.
    """

    class WarningBGMM(BayesianGaussianMixture):
        def fit(self, X: np.ndarray, y: None = None) -> WarningBGMM:
            warnings.warn("something else", UserWarning, stacklevel=2)
            return super().fit(X, y)

    monkeypatch.setattr("lfd_agents.primitives.bayesian_promp.BayesianGaussianMixture", WarningBGMM)
    contexts, trajectories = linear_demonstrations(6)
    with pytest.warns(UserWarning, match="^something else$"):
        BayesianProMP(n_basis=5, random_state=0).fit(contexts, trajectories)


def test_the_mean_prediction_is_the_conditional_mixtures_mean_by_monte_carlo() -> None:
    """``prediction="mean"``: the weights' mean under the conditional mixture (sampled).

    Independent evidence: 200000 samples of the conditional TMixture at a context between
    the components; their average matches ``mean_weights`` to the Monte Carlo error. The
    mode is one of the component locations, the mean in general none of them.
    """
    contexts, trajectories = two_by_two_demonstrations(n=8)
    model = BayesianProMP(n_basis=5, max_components=3, random_state=0, prediction="mean")
    model.fit(contexts, trajectories)
    context = contexts.mean(axis=0)
    conditional = model.condition(context).at(0)
    samples = conditional.sample(200_000, np.random.default_rng(1))
    mean = model.mean_weights(context)
    scale = samples.std(axis=0) / np.sqrt(len(samples))
    assert np.all(np.abs(samples.mean(axis=0) - mean) < 5 * scale + 1e-12)
    np.testing.assert_allclose(model.predict(context), model.trajectory_from_weights(mean))
    mode = model.set_params(prediction="mode").predict(context)
    np.testing.assert_allclose(mode, model.trajectory_from_weights(model.map_weights(context)))
    assert any(np.allclose(model.map_weights(context), m) for m in conditional.means)
