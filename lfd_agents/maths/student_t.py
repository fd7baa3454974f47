"""Multivariate Student-t (mixture) densities and their conditioning, as pure functions.

The posterior predictive of a Bayesian Gaussian mixture is a mixture of Student-t
distributions (thesis Eq. 4.3); conditioning it on the context gives the conditional
posterior predictive over ProMP weights (Eqs. 4.4-4.8), whose scale matrix splits
into an aleatoric and an epistemic part (Eqs. 4.9-4.11).

Conditioning is written once, for a *linear observation* ``y = H x`` of the mixture's
variable ``x`` (as :func:`lfd_agents.maths.mixtures.condition_gaussian_mixture` does for
Gaussians): observing the context dimensions is ``H`` = a selection, a ProMP via-point
through the basis is ``H`` = rows of ``Phi`` (thesis Section 5.3). For one component
``t(x | m, L, nu)`` the pair ``(H x, x)`` is jointly Student-t with the same degrees of
freedom, so the conditional is exactly (Bishop 2006, Section 2.3.7 and Eq. 4.8)::

    nu'   = nu + p                                     (p = the observed dimensions)
    m'    = m + L H^T G^-1 (y - H m),                  G = H L H^T
    L'    = (nu + Delta^2) / nu' * (L - L H^T G^-1 H L),  Delta^2 = (y - H m)^T G^-1 (y - H m)
    pi_k' ~ pi_k t(y | H m_k, G_k, nu_k)

An observation noise ``R`` (soft via-points) is added to ``G``; this is exact only if
the noise shares the component's latent precision scale (it becomes the Gaussian rule
as ``nu -> inf``) and is documented as such.

Conventions: a Student-t is parametrised by its location ``m``, its *scale* matrix
``L`` (the thesis's ``L^``, the inverse of Bishop's precision ``Lambda``) and its
degrees of freedom ``nu``; its covariance is ``nu / (nu - 2) L`` for ``nu > 2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import cho_factor, cho_solve, solve_triangular
from scipy.special import gammaln, logsumexp

from lfd_agents.maths.mixtures import as_points, cholesky_log_det, squared_mahalanobis


def _cholesky(matrix: NDArray[np.float64], name: str) -> NDArray[np.float64]:
    try:
        return np.asarray(np.linalg.cholesky(matrix), dtype=np.float64)
    except np.linalg.LinAlgError as error:
        raise ValueError(f"{name} must be symmetric positive definite") from error


def student_t_log_pdf(
    x: ArrayLike, mean: ArrayLike, scale: ArrayLike, dof: float
) -> NDArray[np.float64]:
    """Log-density of the multivariate Student-t ``t(mean, scale, dof)`` at the rows of ``x``.

    Parameters
    ----------
    x : array-like of shape (n, d) or (d,)
    mean : array-like of shape (d,)
    scale : array-like of shape (d, d), symmetric positive definite
    dof : float, > 0

    Returns
    -------
    ndarray of shape (n,) (or a scalar array for a single point)
    """
    rows, single = as_points(x)
    mean = np.asarray(mean, dtype=np.float64)
    d = mean.size
    if rows.shape[1] != d:
        raise ValueError(f"x has {rows.shape[1]} columns, expected {d} (the size of mean)")
    if not dof > 0:
        raise ValueError(f"dof must be > 0, found {dof}")
    chol = _cholesky(np.asarray(scale, dtype=np.float64), "scale")
    mahalanobis = squared_mahalanobis(rows, mean, chol)
    log_det = cholesky_log_det(chol)
    out = (
        gammaln((dof + d) / 2)
        - gammaln(dof / 2)
        - 0.5 * d * np.log(dof * np.pi)
        - 0.5 * log_det
        - 0.5 * (dof + d) * np.log1p(mahalanobis / dof)
    )
    return np.asarray(out[0] if single else out, dtype=np.float64)


@dataclass(frozen=True)
class TMixture:
    """A mixture of multivariate Student-t distributions.

    Attributes
    ----------
    weights : ndarray of shape (K,)
        Mixing coefficients (sum to 1).
    means : ndarray of shape (K, d)
    scales : ndarray of shape (K, d, d)
        Scale matrices (symmetric positive definite).
    dofs : ndarray of shape (K,)
        Degrees of freedom (> 0).
    """

    weights: NDArray[np.float64]
    means: NDArray[np.float64]
    scales: NDArray[np.float64]
    dofs: NDArray[np.float64]

    def __post_init__(self) -> None:
        # Copies (np.array): freezing below must not make the caller's arrays read-only.
        weights = np.atleast_1d(np.array(self.weights, dtype=np.float64))
        means = np.atleast_2d(np.array(self.means, dtype=np.float64))
        scales = np.array(self.scales, dtype=np.float64)
        dofs = np.atleast_1d(np.array(self.dofs, dtype=np.float64))
        K, d = means.shape
        if weights.shape != (K,) or dofs.shape != (K,) or scales.shape != (K, d, d):
            raise ValueError(
                f"inconsistent shapes: weights {weights.shape}, means {means.shape}, "
                f"scales {scales.shape}, dofs {dofs.shape}; expected (K,), (K, d), "
                "(K, d, d), (K,)"
            )
        if np.any(weights < 0) or not np.isclose(weights.sum(), 1.0):
            raise ValueError(f"weights must be >= 0 and sum to 1, found {weights}")
        if np.any(~(dofs > 0)):
            raise ValueError(f"dofs must be > 0, found {dofs}")
        for name, value in (("weights", weights), ("means", means), ("scales", scales)):
            if not np.all(np.isfinite(value)):
                raise ValueError(f"{name} contains NaN or inf")
        for array, name in ((weights, "weights"), (means, "means"), (scales, "scales")):
            array.setflags(write=False)
            object.__setattr__(self, name, array)
        dofs.setflags(write=False)
        object.__setattr__(self, "dofs", dofs)

    @property
    def n_components(self) -> int:
        """``K``."""
        return int(self.weights.size)

    @property
    def n_features(self) -> int:
        """``d``."""
        return int(self.means.shape[1])

    def log_pdf(self, x: ArrayLike) -> NDArray[np.float64]:
        """Log-density at the rows of ``x`` (n, d), by log-sum-exp over the components."""
        x = np.atleast_2d(np.asarray(x, dtype=np.float64))
        with np.errstate(divide="ignore"):
            log_w = np.log(self.weights)
        per_component = np.stack(
            [
                log_w[k] + student_t_log_pdf(x, self.means[k], self.scales[k], self.dofs[k])
                for k in range(self.n_components)
            ]
        )
        return logsumexp(per_component, axis=0)

    def marginal(self, indices: ArrayLike) -> TMixture:
        """The mixture of the dimensions ``indices`` (a Student-t keeps its dof)."""
        idx = self._indices(indices)
        return TMixture(self.weights, self.means[:, idx], self.scales[:, idx][:, :, idx], self.dofs)

    def covariances(self) -> NDArray[np.float64]:
        """Component covariances ``nu / (nu - 2) L`` (K, d, d); needs every ``nu > 2``."""
        if np.any(self.dofs <= 2):
            raise ValueError(f"a Student-t has a covariance only for dof > 2, found {self.dofs}")
        return (self.dofs / (self.dofs - 2))[:, None, None] * self.scales

    def sample(self, n: int, rng: np.random.Generator) -> NDArray[np.float64]:
        """``n`` samples (n, d): ``m + chol(L) z / sqrt(u / nu)`` with ``u ~ chi2(nu)``."""
        labels = rng.choice(self.n_components, size=n, p=self.weights)
        out = np.empty((n, self.n_features))
        for k in range(self.n_components):
            rows = np.flatnonzero(labels == k)
            if rows.size == 0:
                continue
            chol = _cholesky(self.scales[k], "scales")
            z = rng.standard_normal((rows.size, self.n_features)) @ chol.T
            u = rng.chisquare(self.dofs[k], size=rows.size)
            out[rows] = self.means[k] + z / np.sqrt(u / self.dofs[k])[:, None]
        return out

    def condition(self, indices: ArrayLike, values: ArrayLike) -> ConditionalTMixture:
        """The mixture of the other dimensions given ``x[indices] = values`` (Eqs. 4.4-4.8).

        ``values`` has shape (p,) or (m, p) for ``m`` conditioning values at once; the
        result always holds ``m`` (possibly 1) conditionals.
        """
        return self.subset_conditioner(indices)(values)

    def subset_conditioner(self, indices: ArrayLike) -> LinearConditioner:
        """:meth:`conditioner` for observing the dimensions ``indices`` (the others are kept)."""
        idx = self._indices(indices)
        keep = np.setdiff1d(np.arange(self.n_features), idx)
        if keep.size == 0:
            raise ValueError("cannot condition on every dimension")
        observation = np.zeros((idx.size, self.n_features))
        observation[np.arange(idx.size), idx] = 1.0
        return self.conditioner(observation, keep=keep)

    def condition_linear(
        self,
        observation: ArrayLike,
        values: ArrayLike,
        noise: ArrayLike | float = 0.0,
        *,
        keep: ArrayLike | None = None,
    ) -> ConditionalTMixture:
        """The mixture given the linear observation ``H x (+ e) = y`` (module docstring).

        Parameters
        ----------
        observation : array-like of shape (p, d)
            ``H``.
        values : array-like of shape (p,) or (m, p)
            ``y``, one row per conditioning value.
        noise : float or array-like of shape (p, p), default 0
            ``R`` added to ``H L H^T`` (a float means ``R = noise * I``).
        keep : array-like of int, optional
            Dimensions of ``x`` to return (default all).
        """
        return self.conditioner(observation, noise, keep=keep)(values)

    def conditioner(
        self,
        observation: ArrayLike,
        noise: ArrayLike | float = 0.0,
        *,
        keep: ArrayLike | None = None,
    ) -> LinearConditioner:
        """Conditioning on ``H x (+ e)`` factorised once, for repeated values."""
        kept = None if keep is None else self._indices(keep)
        return LinearConditioner(self, observation, noise, kept)

    def linear_map(self, observation: ArrayLike) -> TMixture:
        """The mixture of ``y = H x``: locations ``H m_k``, scales ``H L_k H^T``, same dofs."""
        h = np.atleast_2d(np.asarray(observation, dtype=np.float64))
        if h.shape[1] != self.n_features:
            raise ValueError(f"observation has shape {h.shape}, expected (p, {self.n_features})")
        scales = np.einsum("pi,kij,qj->kpq", h, self.scales, h)
        return TMixture(self.weights, self.means @ h.T, scales, self.dofs)

    def mode(self) -> NDArray[np.float64]:
        """The component location of highest mixture density (the MAP among them), (d,)."""
        return self.means[int(np.argmax(self.log_pdf(self.means)))].copy()

    def _indices(self, indices: ArrayLike) -> NDArray[np.intp]:
        idx = np.atleast_1d(np.asarray(indices, dtype=np.intp))
        if idx.ndim != 1 or np.any(idx < 0) or np.any(idx >= self.n_features):
            raise ValueError(f"indices must be in [0, {self.n_features}), found {idx}")
        if np.unique(idx).size != idx.size:
            raise ValueError(f"indices must be distinct, found {idx}")
        return idx


class LinearConditioner:
    """Conditioning of a :class:`TMixture` on ``H x (+ e) = y``, factorised once for many ``y``.

    Per component the gain ``(H L_k H^T + R)^-1 H L_k``, the Schur complement and the
    normalising terms do not depend on ``y``; calling the conditioner with values
    (p,) or (m, p) costs two small products per component.
    """

    def __init__(
        self,
        mixture: TMixture,
        observation: ArrayLike,
        noise: ArrayLike | float,
        keep: NDArray[np.intp] | None,
    ) -> None:
        h = np.atleast_2d(np.asarray(observation, dtype=np.float64))
        if h.ndim != 2 or h.shape[1] != mixture.n_features:
            raise ValueError(f"observation has shape {h.shape}, expected (p, {mixture.n_features})")
        p = h.shape[0]
        r = np.asarray(noise, dtype=np.float64)
        r = r * np.eye(p) if r.ndim == 0 else r
        if r.shape != (p, p):
            raise ValueError(f"noise has shape {r.shape}, expected ({p}, {p}) or a float")
        kept = np.arange(mixture.n_features) if keep is None else keep
        K = mixture.n_components
        self.mixture, self.observation, self.n_observed = mixture, h, p
        self.observed_means = mixture.means @ h.T  # (K, p)
        self.kept_means = mixture.means[:, kept]  # (K, d_kept)
        self.gains = np.empty((K, p, kept.size))  # G^-1 H L[:, kept]
        self.whiteners = np.empty((K, p, p))  # chol(G)^-1
        self.schur = np.empty((K, kept.size, kept.size))
        with np.errstate(divide="ignore"):
            log_prior = np.log(mixture.weights)
        self.log_constants = np.empty(K)
        for k in range(K):
            lk = mixture.scales[k]
            h_l = h @ lk[:, kept]
            gram = h @ lk @ h.T + r
            factor = cho_factor(0.5 * (gram + gram.T), lower=True)
            self.gains[k] = cho_solve(factor, h_l)
            schur_k = lk[np.ix_(kept, kept)] - h_l.T @ self.gains[k]
            self.schur[k] = 0.5 * (schur_k + schur_k.T)
            lower = np.tril(factor[0])
            self.whiteners[k] = solve_triangular(lower, np.eye(p), lower=True)
            nu = mixture.dofs[k]
            self.log_constants[k] = (
                log_prior[k]
                + gammaln((nu + p) / 2)
                - gammaln(nu / 2)
                - 0.5 * p * np.log(nu * np.pi)
                - np.sum(np.log(np.diag(lower)))
            )

    def __call__(self, values: ArrayLike) -> ConditionalTMixture:
        """The conditional mixtures at values (p,) or (m, p)."""
        p = self.n_observed
        y = np.asarray(values, dtype=np.float64)
        y = y.reshape(1, -1) if y.ndim <= 1 else y
        if y.ndim != 2 or y.shape[1] != p:
            raise ValueError(f"values has shape {np.shape(values)}, expected ({p},) or (m, {p})")
        if not np.all(np.isfinite(y)):
            raise ValueError("values contains NaN or inf")
        residual = y[:, None, :] - self.observed_means[None]  # (m, K, p)
        whitened = np.einsum("kqp,mkp->mkq", self.whiteners, residual)
        mahalanobis = np.sum(whitened**2, axis=-1)  # (m, K)
        means = self.kept_means[None] + np.einsum("mkp,kpd->mkd", residual, self.gains)
        dofs = self.mixture.dofs
        log_w = self.log_constants[None] - 0.5 * (dofs + p)[None] * np.log1p(mahalanobis / dofs)
        weights = np.exp(log_w - logsumexp(log_w, axis=1, keepdims=True))
        return ConditionalTMixture(weights, means, self.schur, dofs.copy(), dofs + p, mahalanobis)


@dataclass(frozen=True)
class ConditionalTMixture:
    """Conditional Student-t mixtures at ``m`` conditioning values, with the uncertainty split.

    For component ``k`` at value ``y_j`` the conditional is
    ``t(means[j, k], (nu_k + Delta^2_jk) / nu'_k * schur[k], nu'_k)``; its scale splits
    into the aleatoric part ``nu_k / nu'_k * schur[k]`` (Eq. 4.10, the same at every
    value) and the epistemic part ``Delta^2_jk / nu'_k * schur[k]`` (Eq. 4.11, growing
    quadratically away from the component).

    Attributes
    ----------
    weights : ndarray of shape (m, K)
        Conditional mixing coefficients (Eq. 4.5).
    means : ndarray of shape (m, K, d)
        Conditional locations (Eq. 4.7).
    schur : ndarray of shape (K, d, d)
        ``L^ww - L^wc (L^cc)^-1 L^cw`` (or its linear-observation analogue).
    dofs_prior : ndarray of shape (K,)
        ``nu_k`` of the joint components.
    dofs : ndarray of shape (K,)
        ``nu'_k = nu_k + p`` (Eq. 4.6).
    mahalanobis : ndarray of shape (m, K)
        ``Delta^2_jk`` of the observation under each component.
    """

    weights: NDArray[np.float64]
    means: NDArray[np.float64]
    schur: NDArray[np.float64]
    dofs_prior: NDArray[np.float64]
    dofs: NDArray[np.float64]
    mahalanobis: NDArray[np.float64]

    @property
    def n_values(self) -> int:
        """``m``."""
        return int(self.weights.shape[0])

    def at(self, j: int) -> TMixture:
        """The full conditional mixture at value ``j`` (Eq. 4.4)."""
        factor = (self.dofs_prior + self.mahalanobis[j]) / self.dofs
        return TMixture(
            self.weights[j], self.means[j], factor[:, None, None] * self.schur, self.dofs
        )

    def _scaled(self, factor: NDArray[np.float64]) -> NDArray[np.float64]:
        return factor[:, :, None, None] * self.schur[None]

    def scales(self) -> NDArray[np.float64]:
        """Scale matrices of Eq. 4.8, shape (m, K, d, d)."""
        return self._scaled((self.dofs_prior + self.mahalanobis) / self.dofs)

    def aleatoric(self) -> NDArray[np.float64]:
        """Aleatoric scale matrices of Eq. 4.10, shape (m, K, d, d)."""
        return self._scaled(np.broadcast_to(self.dofs_prior / self.dofs, self.mahalanobis.shape))

    def epistemic(self) -> NDArray[np.float64]:
        """Epistemic scale matrices of Eq. 4.11, shape (m, K, d, d)."""
        return self._scaled(self.mahalanobis / self.dofs)

    def epistemic_factors(self, floor: float = 1e-12) -> NDArray[np.float64]:
        """``s_jk`` with ``Sigma~_jk = s_jk * schur[k]`` (Eq. 4.12), shape (m, K)."""
        if np.any(self.dofs <= 2):
            raise ValueError(
                f"moment matching needs conditional dof > 2, found {self.dofs}: "
                "components with almost no data have too few degrees of freedom"
            )
        return np.maximum(self.mahalanobis, floor) / (self.dofs - 2)

    def epistemic_gmm(
        self, floor: float = 1e-12
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Moment-matched Gaussian mixture of the epistemic part (Eq. 4.12).

        ``Sigma~_k = nu' / (nu' - 2) * L^ep_k = Delta^2 / (nu' - 2) * schur_k``. It needs
        ``nu' > 2``; ``Delta^2`` is floored at ``floor`` so that a value exactly at a
        component's centre gives a finite (very low) entropy instead of ``-inf``.

        Returns
        -------
        weights (m, K), means (m, K, d), covariances (m, K, d, d)
        """
        return self.weights, self.means, self._scaled(self.epistemic_factors(floor))
