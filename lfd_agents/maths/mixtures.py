"""Gaussian (mixture) densities and conditioning, as pure functions.

Conditioning is written once for a *linear observation* ``y = H w + e`` with
``e ~ N(0, R)``: observing a subset of dimensions is ``H`` = a selection, a ProMP
via-point is ``H`` = rows of the basis. Every agent that conditions uses
:func:`condition_gaussian_mixture`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import cho_factor, cho_solve, solve_triangular
from scipy.special import logsumexp


def gaussian_log_pdf(x: ArrayLike, mean: ArrayLike, cov: ArrayLike) -> NDArray[np.float64]:
    """Log-density of ``N(mean, cov)`` at the rows of ``x``.

    Parameters
    ----------
    x : array-like of shape (n, d) or (d,)
    mean : array-like of shape (d,)
    cov : array-like of shape (d, d), symmetric positive definite

    Returns
    -------
    ndarray of shape (n,) (or a scalar array for a single point)
    """
    rows, single = as_points(x)
    mean = np.asarray(mean, dtype=np.float64)
    chol = np.linalg.cholesky(np.asarray(cov, dtype=np.float64))
    d = mean.size
    out = -0.5 * (
        squared_mahalanobis(rows, mean, chol) + cholesky_log_det(chol) + d * np.log(2 * np.pi)
    )
    return out[0] if single else out


def as_points(x: ArrayLike) -> tuple[NDArray[np.float64], bool]:
    """Points as rows: ``x`` (n, d) as it is, a single point (d,) as (1, d).

    Returns
    -------
    rows : ndarray of shape (n, d)
    single : bool
        Whether ``x`` was one point (a density then returns a scalar array).
    """
    array = np.asarray(x, dtype=np.float64)
    return np.atleast_2d(array), array.ndim == 1


def squared_mahalanobis(
    rows: NDArray[np.float64], mean: NDArray[np.float64], chol: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``(x - m)^T S^-1 (x - m)`` at every row ``x`` (n, d), from ``S``'s Cholesky factor.

    ``mean`` (d,); ``chol`` (d, d) the lower-triangular ``L`` of ``S = L L^T``. Returns (n,).
    """
    z = solve_triangular(chol, (rows - mean).T, lower=True)
    return np.sum(z**2, axis=0)


def cholesky_log_det(chol: ArrayLike) -> NDArray[np.float64]:
    """``log |S| = 2 sum_i log L_ii`` from the Cholesky factors ``L`` (..., d, d); shape (...)."""
    factor = np.asarray(chol, dtype=np.float64)
    return 2.0 * np.sum(np.log(np.diagonal(factor, axis1=-2, axis2=-1)), axis=-1)


def gmm_log_pdf(
    x: ArrayLike, weights: ArrayLike, means: ArrayLike, covariances: ArrayLike
) -> NDArray[np.float64]:
    """Log-density of a Gaussian mixture at the rows of ``x`` (log-sum-exp over components).

    ``weights`` (K,), ``means`` (K, d), ``covariances`` (K, d, d).
    """
    weights = np.asarray(weights, dtype=np.float64)
    per_component = np.stack(
        [
            np.log(w) + gaussian_log_pdf(x, m, c)
            for w, m, c in zip(weights, np.asarray(means), np.asarray(covariances), strict=True)
        ]
    )
    return logsumexp(per_component, axis=0)


def sample_gaussian_mixture(
    weights: ArrayLike,
    means: ArrayLike,
    covariances: ArrayLike,
    n: int,
    rng: np.random.Generator,
) -> NDArray[np.float64]:
    """``n`` draws from a Gaussian mixture: a component per draw, then its Gaussian.

    Parameters
    ----------
    weights : array-like of shape (K,)
    means : array-like of shape (K, d)
    covariances : array-like of shape (K, d, d)
    n : int
    rng : numpy Generator
        Draws the components first (one ``choice``), then each component's samples in
        the order of the components (Cholesky factorisation).

    Returns
    -------
    ndarray of shape (n, d)
    """
    weights = np.asarray(weights, dtype=np.float64)
    means = np.asarray(means, dtype=np.float64)
    covs = np.asarray(covariances, dtype=np.float64)
    components = rng.choice(weights.size, size=n, p=weights)
    out = np.empty((n, means.shape[1]))
    for k in np.unique(components):
        rows = components == k
        out[rows] = rng.multivariate_normal(
            means[k], covs[k], size=int(rows.sum()), method="cholesky"
        )
    return out


def condition_gaussian_mixture(
    weights: ArrayLike,
    means: ArrayLike,
    covariances: ArrayLike,
    observation: ArrayLike,
    value: ArrayLike,
    noise: ArrayLike | float = 0.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Posterior of a Gaussian mixture over ``w`` after observing ``y = H w + e``.

    Parameters
    ----------
    weights : array-like of shape (K,)
    means : array-like of shape (K, d)
    covariances : array-like of shape (K, d, d)
    observation : array-like of shape (m, d)
        ``H``.
    value : array-like of shape (m,)
        The observed ``y``.
    noise : float or array-like of shape (m, m), default 0
        ``R``, the observation noise covariance (a float means ``R = noise * I``).

    Returns
    -------
    weights, means, covariances
        Of the posterior mixture: ``w_k' ~ w_k N(y | H mu_k, H S_k H^T + R)`` and
        ``mu_k' = mu_k + G_k (y - H mu_k)``, ``S_k' = S_k - G_k H S_k`` with the gain
        ``G_k = S_k H^T (H S_k H^T + R)^-1``.
    """
    weights = np.asarray(weights, dtype=np.float64)
    means = np.asarray(means, dtype=np.float64)
    covs = np.asarray(covariances, dtype=np.float64)
    h = np.atleast_2d(np.asarray(observation, dtype=np.float64))
    y = np.atleast_1d(np.asarray(value, dtype=np.float64))
    if h.shape != (y.size, means.shape[1]):
        raise ValueError(f"observation has shape {h.shape}, expected ({y.size}, {means.shape[1]})")
    r = np.asarray(noise, dtype=np.float64)
    r = r * np.eye(y.size) if r.ndim == 0 else r
    new_means = np.empty_like(means)
    new_covs = np.empty_like(covs)
    log_weights = np.empty(weights.size)
    for k in range(weights.size):
        s_ht = covs[k] @ h.T
        innovation = h @ s_ht + r
        factor = cho_factor(0.5 * (innovation + innovation.T), lower=True)
        residual = y - h @ means[k]
        gain_t = cho_solve(factor, s_ht.T)  # (m, d) = (H S H^T + R)^-1 H S
        new_means[k] = means[k] + gain_t.T @ residual
        new_covs[k] = covs[k] - s_ht @ gain_t
        new_covs[k] = 0.5 * (new_covs[k] + new_covs[k].T)
        log_det = cholesky_log_det(factor[0])
        log_weights[k] = np.log(weights[k]) - 0.5 * (
            residual @ cho_solve(factor, residual) + log_det + y.size * np.log(2 * np.pi)
        )
    log_weights -= logsumexp(log_weights)
    return np.exp(log_weights), new_means, new_covs


def gaussian_entropy(covariances: ArrayLike) -> NDArray[np.float64]:
    """Differential entropy ``1/2 log |2 pi e S|`` of Gaussians with covariances (..., d, d)."""
    covs = np.asarray(covariances, dtype=np.float64)
    d = covs.shape[-1]
    log_det = cholesky_log_det(np.linalg.cholesky(covs))
    return 0.5 * (d * (1.0 + np.log(2 * np.pi)) + log_det)


def gmm_entropy_lower_bound(
    weights: ArrayLike, means: ArrayLike, covariances: ArrayLike, *, alpha: float = 0.5
) -> NDArray[np.float64]:
    """Closed-form lower bound of a Gaussian mixture's entropy (thesis Eqs. 4.13-4.14).

    Kolchinsky and Tracey (2017)::

        H >= sum_i pi_i H(p_i) - sum_i pi_i log sum_j pi_j exp(-C_alpha(p_i, p_j))

    with the Chernoff alpha-divergence ``C_alpha`` (Eq. 4.14); ``alpha = 1/2`` is the
    Bhattacharyya distance. ``H(p_i) = d/2 (1 + log 2 pi) + 1/2 log |S_i|``: the thesis's
    Eq. 4.13 prints ``K log 2 pi + K`` for this constant where the dimension ``d``
    belongs (the bound is otherwise wrong for ``K != d``). Computed in log space:
    log-determinants by Cholesky, log-sum-exp over ``j``. Components of zero weight
    drop out.

    Parameters
    ----------
    weights : array-like of shape (..., K)
    means : array-like of shape (..., K, d)
    covariances : array-like of shape (..., K, d, d)
        Leading dimensions are batch dimensions (e.g. many contexts at once).
    alpha : float in [0, 1], default 0.5

    Returns
    -------
    ndarray of shape (...)
    """
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must be in [0, 1], found {alpha}")
    w = np.asarray(weights, dtype=np.float64)
    mu = np.asarray(means, dtype=np.float64)
    covs = np.asarray(covariances, dtype=np.float64)
    if mu.shape[:-1] != w.shape or covs.shape != (*mu.shape, mu.shape[-1]):
        raise ValueError(
            f"inconsistent shapes: weights {w.shape}, means {mu.shape}, covariances "
            f"{covs.shape}; expected (..., K), (..., K, d), (..., K, d, d)"
        )
    d = mu.shape[-1]
    log_det = cholesky_log_det(np.linalg.cholesky(covs))  # (..., K)
    # Pairwise Chernoff distances (..., K_i, K_j).
    pair_cov = (1.0 - alpha) * covs[..., :, None, :, :] + alpha * covs[..., None, :, :, :]
    pair_chol = np.linalg.cholesky(pair_cov)
    delta = mu[..., :, None, :] - mu[..., None, :, :]
    z = np.linalg.solve(pair_chol, delta[..., None])[..., 0]
    pair_log_det = cholesky_log_det(pair_chol)
    chernoff = 0.5 * (1.0 - alpha) * alpha * np.sum(z**2, axis=-1) + 0.5 * (
        pair_log_det - (1.0 - alpha) * log_det[..., :, None] - alpha * log_det[..., None, :]
    )
    with np.errstate(divide="ignore"):
        log_w = np.log(w)
    inner = logsumexp(log_w[..., None, :] - chernoff, axis=-1)  # (..., K_i)
    component_entropy = 0.5 * (d * (1.0 + np.log(2 * np.pi)) + log_det)
    terms = np.where(w > 0, w * (component_entropy - inner), 0.0)
    return np.sum(terms, axis=-1)


class ScaledGaussianMixtureEntropy:
    """The entropy bound of Eqs. 4.13-4.14 for mixtures whose covariances are ``s_k S_k``.

    The moment-matched epistemic part of a conditional Student-t mixture has exactly
    this form: component ``k`` has the covariance ``s_k(c) S_k`` with a fixed matrix
    ``S_k`` (the Schur complement) and a scalar ``s_k(c) = Delta_k^2(c) / (nu'_k - 2)``
    that depends on the conditioning value. With ``S_i = L_i L_i^T`` and the eigen
    decomposition ``L_i^-1 S_j L_i^-T = U Lambda U^T`` of every ordered pair, computed
    once here, the pair matrix of the Chernoff distance is
    ``L_i U ((1 - alpha) s_i I + alpha s_j Lambda) U^T L_i^T``: its log-determinant and
    quadratic form cost O(d) per value after an O(d^2) projection, instead of a
    Cholesky factorisation (O(d^3)) per pair and value. The result equals
    :func:`gmm_entropy_lower_bound` of the explicit covariances (tested).

    Parameters
    ----------
    shapes : array-like of shape (K, d, d)
        The matrices ``S_k`` (symmetric positive definite).
    alpha : float in [0, 1], default 0.5
    """

    def __init__(self, shapes: ArrayLike, *, alpha: float = 0.5) -> None:
        if not 0.0 <= alpha <= 1.0:
            raise ValueError(f"alpha must be in [0, 1], found {alpha}")
        s = np.asarray(shapes, dtype=np.float64)
        if s.ndim != 3 or s.shape[1] != s.shape[2]:
            raise ValueError(f"shapes must have shape (K, d, d), found {s.shape}")
        self.alpha = float(alpha)
        self.n_components, self.n_features = s.shape[0], s.shape[1]
        chol = np.linalg.cholesky(0.5 * (s + np.swapaxes(s, 1, 2)))
        self.log_det = cholesky_log_det(chol)
        K, d = self.n_components, self.n_features
        self.eigenvalues = np.ones((K, K, d))
        self.projections = np.zeros((K, K, d, d))
        for i in range(K):
            inverse = solve_triangular(chol[i], np.eye(d), lower=True)  # L_i^-1
            for j in range(K):
                if i == j:
                    self.projections[i, j] = inverse
                    continue
                relative = inverse @ s[j] @ inverse.T
                values, vectors = np.linalg.eigh(0.5 * (relative + relative.T))
                self.eigenvalues[i, j] = values
                self.projections[i, j] = vectors.T @ inverse

    def __call__(
        self, weights: ArrayLike, means: ArrayLike, factors: ArrayLike
    ) -> NDArray[np.float64]:
        """The bound for ``m`` mixtures: weights (m, K), means (m, K, d), factors (m, K) > 0."""
        w = np.atleast_2d(np.asarray(weights, dtype=np.float64))
        mu = np.asarray(means, dtype=np.float64).reshape(
            w.shape[0], self.n_components, self.n_features
        )
        f = np.atleast_2d(np.asarray(factors, dtype=np.float64))
        if f.shape != w.shape or w.shape[1] != self.n_components:
            raise ValueError(
                f"weights {w.shape} and factors {f.shape} must both be (m, {self.n_components})"
            )
        if np.any(~(f > 0)):
            raise ValueError("factors must be > 0")
        a, d = self.alpha, self.n_features
        log_f = np.log(f)
        log_det_i = d * log_f + self.log_det  # (m, K): log |s_i S_i|
        delta = mu[:, :, None, :] - mu[:, None, :, :]  # (m, K_i, K_j, d)
        u = np.einsum("ijab,mijb->mija", self.projections, delta)
        pair = (1 - a) * f[:, :, None, None] + a * f[:, None, :, None] * self.eigenvalues[None]
        quadratic = np.sum(u**2 / pair, axis=-1)
        pair_log_det = self.log_det[None, :, None] + np.sum(np.log(pair), axis=-1)
        chernoff = 0.5 * (1 - a) * a * quadratic + 0.5 * (
            pair_log_det - (1 - a) * log_det_i[:, :, None] - a * log_det_i[:, None, :]
        )
        diagonal = np.arange(self.n_components)
        chernoff[:, diagonal, diagonal] = 0.0
        with np.errstate(divide="ignore"):
            log_w = np.log(w)
        inner = logsumexp(log_w[:, None, :] - chernoff, axis=-1)
        entropy = 0.5 * (d * (1.0 + np.log(2 * np.pi)) + log_det_i)
        return np.sum(np.where(w > 0, w * (entropy - inner), 0.0), axis=-1)
