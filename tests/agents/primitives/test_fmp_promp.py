"""FourierMP and ProMP: the thesis's equations against brute force and their properties."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError

from lfd_agents import FourierMP, ProMP
from lfd_agents.maths.mixtures import (
    cholesky_log_det,
    condition_gaussian_mixture,
    gaussian_log_pdf,
    gmm_log_pdf,
    sample_gaussian_mixture,
)


def rhythmic_windows(n: int = 60, T: int = 60, seed: int = 0) -> np.ndarray:
    """Non-aligned windows of a 2-D ellipse with random phase, amplitude and noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(T)
    phase = rng.uniform(0, 2 * np.pi, n)[:, None]
    amplitude = rng.uniform(0.9, 1.1, (n, 1))
    x = 0.1 * amplitude * np.cos(2 * np.pi * 3 * t / T + phase)
    y = 0.2 * amplitude * np.sin(2 * np.pi * 3 * t / T + phase)
    data = np.stack([x, y], axis=-1) + 0.002 * rng.normal(size=(n, T, 2))
    return data


@pytest.fixture(scope="module")
def fmp() -> FourierMP:
    return FourierMP(n_components=4, random_state=0).fit(rhythmic_windows())


def test_fmp_reconstructs_its_training_windows_exactly(fmp: FourierMP) -> None:
    windows = rhythmic_windows()
    np.testing.assert_allclose(
        fmp.trajectory_from_weights(fmp.training_weights_), windows, atol=1e-10
    )
    assert fmp.training_weights_.shape == (60, 2 * 60)
    assert fmp.converged_


def test_map_partial_reproduces_any_partial_trajectory(fmp: FourierMP) -> None:
    windows = rhythmic_windows(seed=1)
    for indices in ([0], [0, 1, 2, 3, 4], [5, 17, 40], list(range(50, 60))):
        y = windows[3, indices]
        w, component = fmp.map_partial(y, indices)
        np.testing.assert_allclose(fmp.trajectory_from_weights(w)[indices], y, atol=1e-6)
        # The solution lies where the chosen Gaussian has high density: far more likely
        # there than the naive least-norm solution, and near the training weights' level.
        log_density = gaussian_log_pdf(w, fmp.means_[component], fmp.covariances_[component])
        train_levels = [
            gaussian_log_pdf(v, fmp.means_[component], fmp.covariances_[component])
            for v in fmp.training_weights_
        ]
        assert log_density > np.percentile(train_levels, 1) - 50.0
        rows = fmp._observation_rows(np.asarray(indices))
        naive = np.linalg.pinv(rows) @ (y.T.reshape(-1) / fmp.scale_)
        assert log_density > gaussian_log_pdf(
            naive, fmp.means_[component], fmp.covariances_[component]
        )


def test_map_partial_is_equation_3_15_solved_directly(fmp: FourierMP) -> None:
    y = rhythmic_windows(seed=2)[0, [0, 1]]
    w, component = fmp.map_partial(y, [0, 1])
    rows = fmp._observation_rows(np.array([0, 1]))
    target = y.T.reshape(-1) / fmp.scale_
    precision = np.linalg.inv(fmp.covariances_[component])
    lhs = rows.T @ rows + fmp.lam * precision
    rhs = rows.T @ target + fmp.lam * precision @ fmp.means_[component]
    np.testing.assert_allclose(w, np.linalg.solve(lhs, rhs), rtol=1e-5, atol=1e-6)


def test_tracking_converges_to_the_tracked_mean(fmp: FourierMP) -> None:
    start = np.array([0.3, -0.3])  # far outside the ellipse
    result = fmp.track(start, [0])
    assert result.positions.shape == (59, 2) and result.covariances.shape == (59, 2, 2)
    assert np.all(np.linalg.eigvalsh(result.covariances) > -1e-12)
    mean_path = fmp.trajectory_from_weights(fmp.means_[result.component])
    early = np.linalg.norm(result.positions[0] - mean_path[1])
    late = np.linalg.norm(result.positions[-1] - mean_path[-1])
    assert late < 0.2 * early
    # Iterating Eq. (3.18) longer converges to the mean weights themselves.
    w = result.weights
    gains = fmp.tracking_gains(result.component)
    for _ in range(2000):
        w = w + gains * (fmp.means_[result.component] - w)
    np.testing.assert_allclose(w, fmp.means_[result.component], atol=1e-6)


def test_generate_returns_to_the_limit_cycle_from_outside(fmp: FourierMP) -> None:
    points = rhythmic_windows().reshape(-1, 2)
    trajectory = fmp.generate([0.3, 0.3], 200)
    assert trajectory.shape == (200, 2)
    np.testing.assert_array_equal(trajectory[0], [0.3, 0.3])
    distance = np.min(np.linalg.norm(trajectory[-20:, None] - points[None], axis=-1), axis=1)
    assert distance.mean() < 0.01
    sampled = fmp.generate([0.3, 0.3], 200, mode="sample", random_state=1)
    again = fmp.generate([0.3, 0.3], 200, mode="sample", random_state=1)
    np.testing.assert_array_equal(sampled, again)
    assert not np.allclose(sampled, trajectory)


def test_symmetrised_fmp_for_discrete_motions() -> None:
    t = np.linspace(0, 1, 50)
    rng = np.random.default_rng(0)
    demos = np.stack([1 / (1 + np.exp(-20 * (t - rng.uniform(0.3, 0.7)))) for _ in range(12)])[
        :, :, None
    ]
    model = FourierMP(n_components=3, symmetrize=True, random_state=0).fit(demos)
    assert model.n_samples_ == 100 and model.output_length == 50
    np.testing.assert_allclose(
        model.trajectory_from_weights(model.training_weights_), demos, atol=1e-10
    )
    assert model.sample(4, random_state=0).shape == (4, 50, 1)


def test_estimator_conventions_and_errors() -> None:
    model = FourierMP(n_components=5, random_state=3)
    assert model.get_params()["n_components"] == 5
    with pytest.raises(NotFittedError, match="call fit"):
        model.sample(2)
    with pytest.raises(ValueError, match="needs at least 5 demonstrations, found 3"):
        model.fit(rhythmic_windows(n=3))
    with pytest.raises(ValueError, match=r"expects Y of shape \(n_demos, T, D\)"):
        model.fit(np.zeros((5, 4, 3, 2)))
    with pytest.raises(ValueError, match="contains NaN"):
        model.fit(np.full((6, 10, 2), np.nan))
    model.fit(rhythmic_windows())
    assert not hasattr(FourierMP(), "means_") and hasattr(model, "means_")
    with pytest.raises(ValueError, match=r"indices must lie in \[0, 59\]"):
        model.map_partial([0.0, 0.0], [60])
    with pytest.raises(ValueError, match=r"start has shape \(3,\), expected \(n, 2\)"):
        model.generate([0.0, 0.0, 0.0], 10)
    a = FourierMP(n_components=5, random_state=3).fit(rhythmic_windows()).sample(3, random_state=0)
    b = FourierMP(n_components=5, random_state=3).fit(rhythmic_windows()).sample(3, random_state=0)
    np.testing.assert_array_equal(a, b)
    gen = np.random.default_rng(0)
    FourierMP(n_components=2, random_state=gen).fit(rhythmic_windows())  # Generators accepted


def test_fmp_is_independent_of_the_data_units() -> None:
    windows = rhythmic_windows()
    metres = FourierMP(n_components=3, random_state=0).fit(windows)
    millimetres = FourierMP(n_components=3, random_state=0).fit(1000 * windows)
    start = np.array([0.25, 0.05])
    np.testing.assert_allclose(
        1000 * metres.generate(start, 80),
        millimetres.generate(1000 * start, 80),
        rtol=1e-6,
        atol=1e-6,
    )


# ------------------------------------------------------------------- ProMP


def test_promp_conditioning_equals_brute_force_gaussian_conditioning() -> None:
    windows = rhythmic_windows()
    promp = ProMP(basis="von_mises", n_basis=12, frequency=3, random_state=0).fit(windows)
    y0 = np.array([0.05, 0.1])
    weights, means, covs = promp.condition(y0, [0])
    # Brute force: the joint Gaussian of (w, y_0 = H w + e), conditioned by the
    # textbook formula with explicit inverses.
    h = np.kron(np.eye(2), promp.basis_at([0.0]))
    mu, sigma = promp.means_[0], promp.covariances_[0]
    r = promp.observation_noise * np.eye(2)
    s_yy = h @ sigma @ h.T + r
    s_wy = sigma @ h.T
    expected_mean = mu + s_wy @ np.linalg.inv(s_yy) @ (y0 / promp.scale_ - h @ mu)
    expected_cov = sigma - s_wy @ np.linalg.inv(s_yy) @ s_wy.T
    np.testing.assert_allclose(means[0], expected_mean, rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(covs[0], expected_cov, rtol=1e-6, atol=1e-9)
    assert weights[0] == pytest.approx(1.0)
    # The conditioned mean passes through the via-point.
    np.testing.assert_allclose(promp.trajectory_from_weights(means[0])[0], y0, atol=1e-3)


def test_mixture_conditioning_weights_follow_the_evidence() -> None:
    means = np.array([[0.0, 0.0], [5.0, 5.0]])
    covs = np.stack([np.eye(2), np.eye(2)])
    weights, new_means, _ = condition_gaussian_mixture(
        [0.5, 0.5], means, covs, np.array([[1.0, 0.0]]), [4.5], 0.1
    )
    assert weights[1] > 0.999
    # Monte Carlo: sample the joint, keep samples whose observation is near the value.
    rng = np.random.default_rng(0)
    comp = rng.random(400_000) < 0.5
    w = np.where(comp[:, None], rng.normal(0, 1, (400_000, 2)), rng.normal(5, 1, (400_000, 2)))
    obs = w[:, 0] + rng.normal(0, np.sqrt(0.1), 400_000)
    near = np.abs(obs - 4.5) < 0.02
    np.testing.assert_allclose(w[near].mean(axis=0), weights @ new_means, atol=0.05)
    assert gmm_log_pdf(np.zeros((1, 2)), [0.5, 0.5], means, covs)[0] == pytest.approx(
        np.log(0.5) + gaussian_log_pdf(np.zeros(2), means[0], covs[0]) + np.log1p(np.exp(-25)),
        rel=1e-9,
    )


def test_promp_bases_reconstruct_smooth_demonstrations() -> None:
    t = np.linspace(0, 1, 80)
    demos = np.stack([np.sin(np.pi * t * (1 + 0.1 * k)) for k in range(6)])[:, :, None]
    promp = ProMP(basis="rbf", n_basis=20).fit(demos)
    reconstruction = promp.trajectory_from_weights(promp.training_weights_)
    assert np.sqrt(np.mean((reconstruction - demos) ** 2)) < 0.01
    assert promp.sample(5, random_state=0).shape == (5, 80, 1)
    mixture = ProMP(basis="rbf", n_basis=10, n_components=2, random_state=0).fit(demos)
    assert mixture.means_.shape == (2, 10)
    with pytest.raises(ValueError, match="needs at least 3 demonstrations"):
        ProMP(n_components=3).fit(demos[:2])
    with pytest.raises(ValueError, match="basis must be"):
        ProMP(basis="fourier").fit(demos)  # type: ignore[arg-type]


def test_gaussian_mixture_samples_match_the_mixture_moments() -> None:
    """Monte Carlo: 200k draws give the mixture's mean and covariance within 1 %."""
    weights = np.array([0.3, 0.7])
    means = np.array([[0.0, 1.0], [2.0, -1.0]])
    covs = np.array([[[1.0, 0.3], [0.3, 0.5]], [[0.2, 0.0], [0.0, 0.4]]])
    draws = sample_gaussian_mixture(weights, means, covs, 200_000, np.random.default_rng(0))
    mean = weights @ means
    spread = means - mean
    cov = np.einsum("k,kij->ij", weights, covs) + np.einsum("k,ki,kj->ij", weights, spread, spread)
    np.testing.assert_allclose(draws.mean(axis=0), mean, atol=0.01)
    np.testing.assert_allclose(np.cov(draws, rowvar=False), cov, atol=0.01 * np.abs(cov).max())


def test_cholesky_log_det_is_the_log_determinant_and_batches() -> None:
    rng = np.random.default_rng(1)
    a = rng.normal(size=(3, 4, 4))
    s = a @ np.swapaxes(a, 1, 2) + np.eye(4)
    log_det = cholesky_log_det(np.linalg.cholesky(s))
    assert log_det.shape == (3,)
    np.testing.assert_allclose(log_det, np.linalg.slogdet(s)[1], rtol=1e-12)
