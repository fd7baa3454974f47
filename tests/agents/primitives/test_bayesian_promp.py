"""Student-t mixtures, the BGMM predictive, the entropy bound and BayesianProMP.

Every formula is checked against independent evidence: scipy's multivariate t, a
hand-written Normal-Wishart posterior (Bishop 10.2), Monte Carlo estimates, the
Gaussian limit of the Student-t, and the algebraic properties of Fig. 4.3.
"""

from __future__ import annotations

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
from lfd_agents.primitives.bayesian_promp import t_mixture_from_bgmm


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
