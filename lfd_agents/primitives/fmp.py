"""Fourier movement primitives (thesis chapter 3).

:class:`FourierMP` represents a window of ``T`` samples of a ``D``-dimensional
signal by its Fourier weights (Eqs. 3.1-3.9), learns their distribution with a
Gaussian mixture fitted by EM with K-means initialisation (Eq. 3.10), maps partial
trajectories to the Fourier domain (Algorithm 3, Eqs. 3.15-3.17) and tracks a
Gaussian in the Fourier domain (Algorithm 4, Eqs. 3.18-3.19).

Choices where the thesis is silent, all documented on the class:

* Weights are the *independent half* of the real expansion (see
  :mod:`lfd_agents.primitives.basis`), ``T`` values per dimension, so that the mixture's
  covariances are well-posed; ``y = B v`` is exact. The DFT keeps the thesis's
  unnormalised convention (Eq. 3.1).
* Positions are divided by one scale, the standard deviation of all demonstration
  samples (``scale_``), before the transform, so that ``lam`` and ``reg_covar`` do
  not depend on the units of the data (metres or millimetres give the same model).
* Eq. (3.15) is solved in its equivalent Woodbury form
  ``w_j = mu_j + S_j B^T (B S_j B^T + lam I)^-1 (y - B mu_j)``, which needs no
  inverse of the (near-singular) covariance; Eq. (3.16) selects the component.
* The tracking gain of Eq. (3.18), ``dt beta diag(S^-1)``, is set per component to
  ``min(tracking_rate * max(diag S) / S_ii, 1)`` (``dt`` = one sample): the most
  variable weight converges at ``tracking_rate`` per sample, better-known weights
  faster, and no weight overshoots its target (a gain above 1 would oscillate).
* Tracking and generation estimate the phase of the observed start on the learned cycle
  (``phase="estimate"``, the default): the thesis maps the start into a window and tracks
  the chosen component's mean *at the phase its training windows happened to have*, so
  that a start between two window phases lags the cycle (measured on a noisy 8-shape of
  period 40 with windows of 120 taken every 10 samples: RMSE 0.52 to the clean cycle
  against 0.014 from a window's phase). With the estimate, each component's mean is
  advanced by the shift ``tau`` (a real number of samples: coefficient ``k`` times
  ``exp(2 pi i k tau / T)``, :func:`~lfd_agents.primitives.basis.shift_fourier_weights`,
  its covariance rotated alike) that best reproduces the observed samples; the component
  of least misfit is corrected by Eq. (3.15) and tracked. ``tau`` is searched over every
  integer shift, then refined within a sample (bounded Brent). ``phase="window"`` is the
  thesis's behaviour; symmetrised (discrete) movements always use it, their start being
  the window's start.
"""

from __future__ import annotations

from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize_scalar

from lfd_agents._validation import check_fitted, check_params, check_positions, check_trajectories
from lfd_agents.primitives._weight_mixture import WeightMixtureMP
from lfd_agents.primitives.basis import (
    fourier_weights,
    real_fourier_basis,
    shift_fourier_weights,
    shift_matrix,
    trajectories_from_weights,
)

Mode = Literal["mean", "sample"]
Phase = Literal["estimate", "window"]
#: What :attr:`FourierMP.phase` can be.
PHASES = ("estimate", "window")


class TrackResult(NamedTuple):
    """Output of :meth:`FourierMP.track`.

    ``positions`` (n, D) and ``covariances`` (n, D, D) at the window indices
    ``indices`` (n,); ``component`` is the tracked Gaussian, ``weights`` the final
    Fourier weights (T D,).
    """

    indices: NDArray[np.intp]
    positions: NDArray[np.float64]
    covariances: NDArray[np.float64]
    component: int
    weights: NDArray[np.float64]


class FourierMP(WeightMixtureMP):
    """Fourier movement primitive with a Gaussian-mixture weight distribution.

    Parameters
    ----------
    n_components : int, default 10
        Number of Gaussians ``M``.
    reg_covar : float, default 1e-2
        Added to the covariance diagonals, in the units of the scaled weights. White
        noise of standard deviation ``s`` (in units of ``scale_``) has a weight
        variance of ``T s^2 / 2``; 1e-2 is ``s`` of about 1 % for ``T = 120``. A floor at
        that level matters: with about 20 windows per Gaussian in 360 dimensions the
        sample covariance is rank-deficient, and a vanishing floor makes
        :meth:`map_partial` explain a start outside the data (e.g. above a board the
        demonstrations never left) with huge excursions along spuriously correlated
        directions (metres, measured) instead of a local correction.
    lam : float, default 1e-8
        Lagrange multiplier ``lambda`` of Eqs. (3.14)-(3.16).
    tracking_rate : float, default 0.05
        Convergence per sample of the most variable weight during tracking (see the
        module docstring).
    remap_samples : int, default 10
        ``K`` of thesis 3.5.4: long generations re-map the last ``K`` samples into a
        new window every ``T - K`` samples.
    phase : {"estimate", "window"}, default "estimate"
        How tracking and generation place the component on the cycle: at the estimated
        phase of the observed samples, or at the phase of its training windows (the
        thesis's; see the module docstring).
    symmetrize : bool, default False
        For discrete (point-to-point) motions: each demonstration ``y`` of length
        ``T`` is extended to the periodic signal ``[y, reversed(y)]`` of length ``2T``
        (footnote of 3.3.1); :meth:`sample` and :meth:`trajectory_from_weights` return
        the first ``T`` samples.
    max_iter : int, default 200
        EM iterations.
    random_state : int, numpy Generator or None
        Seeds K-means/EM.

    Attributes
    ----------
    n_samples_ : int
        Window length ``T`` of the (possibly symmetrised) signal.
    n_dims_ : int
        ``D``.
    basis_ : ndarray of shape (T, T)
        ``B`` with ``y = B v`` per dimension.
    scale_ : float
        Positions are divided by it before the transform (see the module docstring).
    training_weights_ : ndarray of shape (n_demos, T D)
        Fourier weights of the scaled demonstrations, dimension-major.
    mixture_weights_, means_, covariances_, precisions_
        The fitted mixture (shapes (M,), (M, T D), (M, T D, T D), (M, T D, T D)).
    converged_ : bool
        Whether EM converged.
    """

    def __init__(
        self,
        *,
        n_components: int = 10,
        reg_covar: float = 1e-2,
        lam: float = 1e-8,
        tracking_rate: float = 0.05,
        remap_samples: int = 10,
        phase: Phase = "estimate",
        symmetrize: bool = False,
        max_iter: int = 200,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        self.n_components = n_components
        self.reg_covar = reg_covar
        self.lam = lam
        self.tracking_rate = tracking_rate
        self.remap_samples = remap_samples
        self.phase = phase
        self.symmetrize = symmetrize
        self.max_iter = max_iter
        self.random_state = random_state

    # ------------------------------------------------------------------ fit
    def fit(self, Y: ArrayLike) -> FourierMP:
        """Learn the weight distribution of demonstrations ``Y`` of shape (n_demos, T, D)."""
        check_params(
            self,
            counts=("n_components", "max_iter", "remap_samples"),
            positive=("lam", "tracking_rate"),
            nonnegative=("reg_covar",),
        )
        if not 0 < self.tracking_rate <= 1:
            raise ValueError(f"tracking_rate must be in (0, 1], found {self.tracking_rate}")
        if self.phase not in PHASES:
            raise ValueError(f"FourierMP: phase must be one of {PHASES}, found {self.phase!r}")
        data = check_trajectories(Y, owner="FourierMP", min_demos=max(self.n_components, 2))
        if self.symmetrize:
            data = np.concatenate([data, data[:, ::-1]], axis=1)
        n_demos, T, D = data.shape
        data = data / self._fit_scale(data)
        if not 1 <= self.remap_samples < T:
            raise ValueError(
                f"FourierMP.fit: Y has T = {T} samples per trajectory, so remap_samples must be "
                f"in [1, T - 1] = [1, {T - 1}], found {self.remap_samples}"
            )
        self.n_samples_ = T
        self.n_dims_ = D
        self.basis_ = real_fourier_basis(T)
        self.training_weights_ = fourier_weights(data.transpose(0, 2, 1)).reshape(n_demos, D * T)
        mixture = self._fit_mixture(self.training_weights_)
        self.precisions_ = mixture.precisions_
        self.lower_bound_ = float(mixture.lower_bound_)
        return self

    # ------------------------------------------------------------ weights
    @property
    def output_length(self) -> int:
        """Samples returned by :meth:`sample`: ``T``, or ``T / 2`` when symmetrised."""
        check_fitted(self, "basis_")
        return self.n_samples_ // 2 if self.symmetrize else self.n_samples_

    def trajectory_from_weights(self, w: ArrayLike) -> NDArray[np.float64]:
        """Trajectories ``y = B^D w`` (Eq. 3.9 with Eq. 3.21).

        Parameters
        ----------
        w : array-like of shape (..., T D)

        Returns
        -------
        ndarray of shape (..., output_length, D)
        """
        check_fitted(self, "basis_")
        w = np.asarray(w, dtype=np.float64)
        T, D = self.n_samples_, self.n_dims_
        if w.shape[-1] != T * D:
            raise ValueError(f"w has {w.shape[-1]} values in its last axis, expected T D = {T * D}")
        signals = trajectories_from_weights(self.basis_, w)  # (..., T, D)
        return self.scale_ * signals[..., : self.output_length, :]

    def sample(
        self, n: int = 1, random_state: int | np.random.Generator | None = None
    ) -> NDArray[np.float64]:
        """``n`` trajectories drawn from the learned distribution, shape (n, output_length, D)."""
        return self.trajectory_from_weights(self._sample_weights(n, random_state))

    # --------------------------------------------------------- partial map
    def _observation_rows(self, indices: NDArray[np.intp]) -> NDArray[np.float64]:
        """``B^D`` restricted to the time ``indices``: (K D, T D), dimension-major."""
        rows = np.asarray(np.kron(np.eye(self.n_dims_), self.basis_[indices]), dtype=np.float64)
        return rows

    def map_partial(
        self, y_partial: ArrayLike, indices: ArrayLike
    ) -> tuple[NDArray[np.float64], int]:
        """Algorithm 3: Fourier weights that reproduce a partial trajectory.

        Parameters
        ----------
        y_partial : array-like of shape (K, D) (or (D,) for one point)
            Observed positions.
        indices : array-like of int, shape (K,)
            Their time indices in the window, any subset of ``0 .. T-1``.

        Returns
        -------
        weights : ndarray of shape (T D,)
            ``w_K`` of Eq. (3.17).
        component : int
            ``j*`` of Eq. (3.16).
        """
        y, idx = self._checked_partial(y_partial, indices, "FourierMP.map_partial")
        rows = self._observation_rows(idx)
        target = y.T.reshape(-1) / self.scale_  # dimension-major, as the rows
        best_cost, best = np.inf, (self.means_[0], 0)
        for j in range(self.n_components):
            s_bt = self.covariances_[j] @ rows.T
            innovation = rows @ s_bt + self.lam * np.eye(rows.shape[0])
            residual = target - rows @ self.means_[j]
            alpha = np.linalg.solve(innovation, residual)
            w = self.means_[j] + s_bt @ alpha
            misfit = target - rows @ w
            deviation = w - self.means_[j]
            cost = (
                misfit @ misfit
                - self.lam * np.log(self.mixture_weights_[j])
                + self.lam * deviation @ self.precisions_[j] @ deviation
            )
            if cost < best_cost:
                best_cost, best = cost, (w, j)
        return best[0], best[1]

    def _checked_partial(
        self, y_partial: ArrayLike, indices: ArrayLike, owner: str
    ) -> tuple[NDArray[np.float64], NDArray[np.intp]]:
        """Observed positions (K, D) and their window indices (K,), validated."""
        check_fitted(self, "basis_")
        y = check_positions(y_partial, self.n_dims_, name="y_partial", owner=owner)
        idx = np.atleast_1d(np.asarray(indices))
        if idx.shape != (y.shape[0],) or not np.issubdtype(idx.dtype, np.integer):
            raise ValueError(
                f"indices must be {y.shape[0]} integers, found {np.asarray(indices)!r}"
            )
        if np.any(idx < 0) or np.any(idx >= self.n_samples_):
            raise ValueError(
                f"indices must lie in [0, {self.n_samples_ - 1}], found {idx.tolist()}"
            )
        return y, idx

    # ------------------------------------------------------------- tracking
    def tracking_gains(self, component: int) -> NDArray[np.float64]:
        """Per-weight gains ``min(rate * max(diag S) / S_ii, 1)`` of the tracked Gaussian (T D,)."""
        check_fitted(self, "basis_")
        variances = np.diag(self.covariances_[component])
        return np.minimum(self.tracking_rate * variances.max() / variances, 1.0)

    def output_covariances(self, component: int, indices: ArrayLike) -> NDArray[np.float64]:
        """Eq. (3.19): ``B_t S_j B_t^T`` at every index ``t``, shape (n, D, D)."""
        check_fitted(self, "basis_")
        return self._output_covariances(self.covariances_[component], indices)

    def _output_covariances(
        self, covariance: NDArray[np.float64], indices: ArrayLike
    ) -> NDArray[np.float64]:
        idx = np.atleast_1d(np.asarray(indices))
        rows = self.basis_[idx]  # (n, T)
        T, D = self.n_samples_, self.n_dims_
        cov = covariance.reshape(D, T, D, T)
        # (B S B^T)[t, d, v] = sum_ij B[t, i] S[d, i, v, j] B[t, j], in position units.
        projected = np.einsum("divj,tj->tdvi", cov, rows)
        return self.scale_**2 * np.einsum("ti,tdvi->tdv", rows, projected)

    def track(
        self,
        y_partial: ArrayLike,
        indices: ArrayLike,
        *,
        mode: Mode = "mean",
        random_state: int | np.random.Generator | None = None,
    ) -> TrackResult:
        """Algorithm 4: map a partial trajectory, then track a Gaussian to the window's end.

        The tracked target is the mean of the component chosen by :meth:`map_partial`
        (``mode="mean"``) or a sample of it (``mode="sample"``). Returns the desired
        positions (Eq. 3.19) at every index after the last observed one.
        """
        if mode not in ("mean", "sample"):
            raise ValueError(f"mode must be 'mean' or 'sample', found {mode!r}")
        return self._track(
            y_partial, indices, mode=mode, random_state=random_state, covariances=True
        )

    def _track(
        self,
        y_partial: ArrayLike,
        indices: ArrayLike,
        *,
        mode: Mode,
        random_state: int | np.random.Generator | None,
        covariances: bool,
    ) -> TrackResult:
        if self.phase == "estimate" and not self.symmetrize:
            weights, component, target, covariance = self._map_phase(y_partial, indices)
        else:
            weights, component = self.map_partial(y_partial, indices)
            target, covariance = self.means_[component], self.covariances_[component]
        last = int(np.max(indices))
        if mode == "sample":
            rng = np.random.default_rng(random_state)
            target = rng.multivariate_normal(target, covariance, method="cholesky")
        variances = np.diag(covariance)
        gains = np.minimum(self.tracking_rate * variances.max() / variances, 1.0)
        steps = np.arange(last + 1, self.n_samples_)
        D, T = self.n_dims_, self.n_samples_
        positions = np.empty((steps.size, D))
        w = weights.copy()
        for n, t in enumerate(steps):
            w = w + gains * (target - w)
            positions[n] = w.reshape(D, T) @ self.basis_[t]
        positions *= self.scale_
        cov = (
            self._output_covariances(covariance, steps)
            if covariances
            else np.zeros((steps.size, D, D))
        )
        return TrackResult(steps, positions, cov, component, w)

    def shifted_component(
        self, component: int, shift: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """A component's mean (T D,) and covariance advanced by ``shift`` samples (scaled)."""
        check_fitted(self, "basis_")
        D, T = self.n_dims_, self.n_samples_
        rotation = shift_matrix(T, shift)
        mean = (self.means_[component].reshape(D, T) @ rotation.T).reshape(-1)
        block = np.kron(np.eye(D), rotation)
        return mean, block @ self.covariances_[component] @ block.T

    def estimate_phase(self, y_partial: ArrayLike, indices: ArrayLike) -> tuple[int, float]:
        """The component and shift (samples) whose mean best reproduces the observations.

        Every integer shift of every component's mean path is scored by the squared misfit
        at ``indices``; the best of each component is refined within one sample (bounded
        Brent on the fractional shift). Returns ``(component, shift)`` of least misfit.
        """
        y, idx = self._checked_partial(y_partial, indices, "FourierMP.estimate_phase")
        target = y / self.scale_
        T, D = self.n_samples_, self.n_dims_
        paths = np.einsum("ti,mdi->mtd", self.basis_, self.means_.reshape(-1, D, T))
        shifts = np.arange(T)
        best: tuple[float, int, float] | None = None
        for j in range(self.n_components):
            predicted = paths[j][(idx[None, :] + shifts[:, None]) % T]  # (T, K, D)
            costs = np.sum((predicted - target[None]) ** 2, axis=(1, 2))
            start = int(np.argmin(costs))
            rows = self.basis_[idx]
            mean = self.means_[j].reshape(D, T)

            def misfit(shift: float, rows: NDArray[np.float64] = rows, mean: Any = mean) -> float:
                moved = shift_fourier_weights(mean, shift)
                return float(np.sum((rows @ moved.T - target) ** 2))

            found = minimize_scalar(
                misfit, bounds=(start - 1.0, start + 1.0), method="bounded",
                options={"xatol": 1e-4},
            )  # fmt: skip
            shift, cost = float(found.x), float(found.fun)
            if cost > costs[start]:  # the integer shift was better (flat or noisy misfit)
                shift, cost = float(start), float(costs[start])
            if best is None or cost < best[0]:
                best = (cost, j, shift)
        assert best is not None
        return best[1], best[2]

    def _map_phase(
        self, y_partial: ArrayLike, indices: ArrayLike
    ) -> tuple[NDArray[np.float64], int, NDArray[np.float64], NDArray[np.float64]]:
        """Eq. (3.15) about the component advanced to the observations' phase."""
        y, idx = self._checked_partial(y_partial, indices, "FourierMP.track")
        component, shift = self.estimate_phase(y, idx)
        mean, covariance = self.shifted_component(component, shift)
        rows = self._observation_rows(idx)
        target = y.T.reshape(-1) / self.scale_
        s_bt = covariance @ rows.T
        innovation = rows @ s_bt + self.lam * np.eye(rows.shape[0])
        weights = mean + s_bt @ np.linalg.solve(innovation, target - rows @ mean)
        return weights, component, mean, covariance

    def generate(
        self,
        start: ArrayLike,
        n_steps: int,
        *,
        mode: Mode = "mean",
        random_state: int | np.random.Generator | None = None,
    ) -> NDArray[np.float64]:
        """A trajectory of any length from a start position (thesis 3.5.4).

        The first window is tracked from ``start`` at index 0; every ``T - K`` samples
        the last ``K = remap_samples`` samples are mapped into a new window (allowing a
        change of Gaussian) and tracked to its end.

        Returns
        -------
        ndarray of shape (n_steps, D)
            Starts with ``start`` itself.
        """
        check_fitted(self, "basis_")
        if int(n_steps) != n_steps or n_steps < 1:
            raise ValueError(f"n_steps must be a positive integer, found {n_steps!r}")
        first = check_positions(start, self.n_dims_, name="start", owner="FourierMP.generate")
        if first.shape[0] != 1:
            raise ValueError(f"FourierMP.generate: start must be one position ({self.n_dims_},)")
        rng = np.random.default_rng(random_state)
        K = self.remap_samples
        out = [first]
        total = 1
        result = self._track(first, [0], mode=mode, random_state=rng, covariances=False)
        out.append(result.positions)
        total += result.positions.shape[0]
        while total < n_steps:
            recent = np.concatenate(out)[-K:]
            result = self._track(
                recent, np.arange(K), mode=mode, random_state=rng, covariances=False
            )
            out.append(result.positions)
            total += result.positions.shape[0]
        return np.concatenate(out)[:n_steps]
