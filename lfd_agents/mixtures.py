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
    x = np.asarray(x, dtype=np.float64)
    single = x.ndim == 1
    x = np.atleast_2d(x)
    mean = np.asarray(mean, dtype=np.float64)
    chol = np.linalg.cholesky(np.asarray(cov, dtype=np.float64))
    z = solve_triangular(chol, (x - mean).T, lower=True)
    log_det = 2.0 * np.sum(np.log(np.diag(chol)))
    d = mean.size
    out = -0.5 * (np.sum(z**2, axis=0) + log_det + d * np.log(2 * np.pi))
    return out[0] if single else out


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
        log_det = 2.0 * np.sum(np.log(np.diag(factor[0])))
        log_weights[k] = np.log(weights[k]) - 0.5 * (
            residual @ cho_solve(factor, residual) + log_det + y.size * np.log(2 * np.pi)
        )
    log_weights -= logsumexp(log_weights)
    return np.exp(log_weights), new_means, new_covs


def gaussian_entropy(covariances: ArrayLike) -> NDArray[np.float64]:
    """Differential entropy ``1/2 log |2 pi e S|`` of Gaussians with covariances (..., d, d)."""
    covs = np.asarray(covariances, dtype=np.float64)
    d = covs.shape[-1]
    chol = np.linalg.cholesky(covs)
    log_det = 2.0 * np.sum(np.log(np.diagonal(chol, axis1=-2, axis2=-1)), axis=-1)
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
    chol = np.linalg.cholesky(covs)
    log_det = 2.0 * np.sum(np.log(np.diagonal(chol, axis1=-2, axis2=-1)), axis=-1)  # (..., K)
    # Pairwise Chernoff distances (..., K_i, K_j).
    pair_cov = (1.0 - alpha) * covs[..., :, None, :, :] + alpha * covs[..., None, :, :, :]
    pair_chol = np.linalg.cholesky(pair_cov)
    delta = mu[..., :, None, :] - mu[..., None, :, :]
    z = np.linalg.solve(pair_chol, delta[..., None])[..., 0]
    pair_log_det = 2.0 * np.sum(np.log(np.diagonal(pair_chol, axis1=-2, axis2=-1)), axis=-1)
    chernoff = 0.5 * (1.0 - alpha) * alpha * np.sum(z**2, axis=-1) + 0.5 * (
        pair_log_det - (1.0 - alpha) * log_det[..., :, None] - alpha * log_det[..., None, :]
    )
    with np.errstate(divide="ignore"):
        log_w = np.log(w)
    inner = logsumexp(log_w[..., None, :] - chernoff, axis=-1)  # (..., K_i)
    component_entropy = 0.5 * (d * (1.0 + np.log(2 * np.pi)) + log_det)
    terms = np.where(w > 0, w * (component_entropy - inner), 0.0)
    return np.sum(terms, axis=-1)
