"""Probabilistic movement primitives, the baselines of thesis chapter 3 (and Section 2.2).

:class:`ProMP` maps each demonstration to basis-function weights by ridge regression,
learns their distribution with one Gaussian or an ``M``-component mixture, and
conditions it on via-points (e.g. the initial position) by Gaussian (mixture)
conditioning (:func:`~lfd_agents.maths.mixtures.condition_gaussian_mixture`).

Configurations of the thesis (:func:`promp_vm`, :func:`promp_vm_mixture`,
:func:`promp_vm_mult`):

* ProMP-VM: aligned one-period data, 20 von Mises bases with ``f = 1``, one Gaussian;
* ProMP-VM with 10 Gaussians on the non-aligned ``T = 120`` windows (``f`` = the
  number of periods in the window);
* ProMP-VM-Mult: von Mises bases of ``f = 1 ... 5`` with 20 offsets each, 10 Gaussians.

As in :class:`~lfd_agents.primitives.fmp.FourierMP`, positions are divided by the standard
deviation of the demonstrations (``scale_``) so that ``ridge``, ``reg_covar`` and
``observation_noise`` are unit-free.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_agents._validation import check_fitted, check_params, check_positions, check_trajectories
from lfd_agents.maths.mixtures import condition_gaussian_mixture
from lfd_agents.primitives._weight_mixture import WeightMixtureMP
from lfd_agents.primitives.basis import (
    multi_frequency_von_mises_basis,
    rbf_basis,
    ridge_weights,
    trajectories_from_weights,
    von_mises_basis,
)

BasisName = Literal["rbf", "von_mises", "von_mises_multi"]


class ProMP(WeightMixtureMP):
    """ProMP with a Gaussian or Gaussian-mixture weight distribution.

    Parameters
    ----------
    basis : {"rbf", "von_mises", "von_mises_multi"}, default "rbf"
        Normalised Gaussian RBFs (:func:`~lfd_agents.primitives.basis.rbf_basis`), von Mises bases
        of one frequency (Eq. 3.22) or of several (ProMP-VM-Mult).
    n_basis : int, default 20
        Number of bases (per frequency for ``"von_mises_multi"``).
    width : float, optional
        RBF width ``h`` (samples^2; thesis default when None) or von Mises ``h``
        (default 1).
    frequency : float, default 1
        Periods per window of the ``"von_mises"`` bases.
    frequencies : sequence of float, default (1, 2, 3, 4, 5)
        Frequencies of the ``"von_mises_multi"`` bases.
    n_components : int, default 1
        1 for the classical single Gaussian; more for a mixture fitted by EM (K-means
        initialisation).
    ridge : float, default 1e-6
        Ridge factor of the weight regression (scaled units).
    reg_covar : float, default 1e-4
        Added to the covariance diagonals (scaled units: weights of normalised bases
        are positions, so 1e-4 is a floor of 1 % of the data's standard deviation, the
        same level as :class:`~lfd_agents.primitives.fmp.FourierMP`'s default).
    observation_noise : float, default 1e-6
        Variance of a conditioning observation (scaled units).
    max_iter : int, default 200
        EM iterations (mixtures).
    random_state : int, numpy Generator or None
        Seeds K-means/EM.

    Attributes
    ----------
    n_samples_, n_dims_ : int
        ``T`` and ``D``.
    scale_ : float
        Positions are divided by it internally.
    basis_ : ndarray of shape (T, n)
        The basis matrix ``Phi``.
    training_weights_ : ndarray of shape (n_demos, n D)
        Ridge weights of the demonstrations, dimension-major.
    mixture_weights_, means_, covariances_
        The weight distribution ((M,), (M, n D), (M, n D, n D)).
    """

    def __init__(
        self,
        *,
        basis: BasisName = "rbf",
        n_basis: int = 20,
        width: float | None = None,
        frequency: float = 1.0,
        frequencies: Sequence[float] = (1, 2, 3, 4, 5),
        n_components: int = 1,
        ridge: float = 1e-6,
        reg_covar: float = 1e-4,
        observation_noise: float = 1e-6,
        max_iter: int = 200,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        self.basis = basis
        self.n_basis = n_basis
        self.width = width
        self.frequency = frequency
        self.frequencies = frequencies
        self.n_components = n_components
        self.ridge = ridge
        self.reg_covar = reg_covar
        self.observation_noise = observation_noise
        self.max_iter = max_iter
        self.random_state = random_state

    # --------------------------------------------------------------- basis
    def basis_at(self, times: ArrayLike) -> NDArray[np.float64]:
        """The basis evaluated at sample times (may exceed ``T``: von Mises bases are periodic)."""
        check_fitted(self, "basis_")
        return self._basis(self.n_samples_, np.asarray(times, dtype=np.float64))

    def _basis(self, T: int, times: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        if self.basis == "rbf":
            return rbf_basis(T, self.n_basis, width=self.width, times=times)
        width = 1.0 if self.width is None else float(self.width)
        if self.basis == "von_mises":
            return von_mises_basis(
                T, self.n_basis, frequency=self.frequency, width=width, times=times
            )
        if self.basis == "von_mises_multi":
            return multi_frequency_von_mises_basis(
                T, self.frequencies, self.n_basis, width=width, times=times
            )
        raise ValueError(
            f"basis must be 'rbf', 'von_mises' or 'von_mises_multi', found {self.basis!r}"
        )

    # ----------------------------------------------------------------- fit
    def weights(self, Y: ArrayLike) -> NDArray[np.float64]:
        """Ridge weights of trajectories ``Y`` (n, T, D) in this model's basis, (n, n_basis D)."""
        check_fitted(self, "basis_")
        data = check_trajectories(Y, owner="ProMP.weights") / self.scale_
        if data.shape[1:] != (self.n_samples_, self.n_dims_):
            raise ValueError(
                f"Y has shape {data.shape}, expected (n, {self.n_samples_}, {self.n_dims_})"
            )
        return ridge_weights(self.basis_, data, self.ridge)

    def fit(self, Y: ArrayLike) -> ProMP:
        """Learn the weight distribution of demonstrations ``Y`` of shape (n_demos, T, D)."""
        check_params(
            self,
            counts=("n_basis", "n_components", "max_iter"),
            nonnegative=("ridge", "reg_covar", "observation_noise"),
        )
        data = check_trajectories(Y, owner="ProMP", min_demos=max(self.n_components, 2))
        _, T, D = data.shape
        self._fit_scale(data)
        self.n_samples_, self.n_dims_ = T, D
        self.basis_ = self._basis(T)
        self.training_weights_ = self.weights(data)
        if self.n_components == 1:
            mean = self.training_weights_.mean(axis=0)
            cov = np.cov(self.training_weights_, rowvar=False, bias=True)
            cov = np.atleast_2d(cov) + self.reg_covar * np.eye(mean.size)
            self.mixture_weights_ = np.ones(1)
            self.means_ = mean[None]
            self.covariances_ = cov[None]
            self.converged_ = True
        else:
            self._fit_mixture(self.training_weights_)
        return self

    # ---------------------------------------------------------- trajectories
    def trajectory_from_weights(
        self, w: ArrayLike, times: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """``y = Phi^D w`` at ``times`` (default ``0 .. T-1``): shape (..., n_times, D)."""
        check_fitted(self, "basis_")
        w = np.asarray(w, dtype=np.float64)
        n = self.basis_.shape[1]
        if w.shape[-1] != n * self.n_dims_:
            raise ValueError(
                f"w has {w.shape[-1]} values in its last axis, expected {n * self.n_dims_}"
            )
        phi = self.basis_ if times is None else self.basis_at(times)
        return self.scale_ * trajectories_from_weights(phi, w)

    def sample(
        self, n: int = 1, random_state: int | np.random.Generator | None = None
    ) -> NDArray[np.float64]:
        """``n`` trajectories drawn from the learned distribution, shape (n, T, D)."""
        return self.trajectory_from_weights(self._sample_weights(n, random_state))

    def condition(
        self, y_partial: ArrayLike, indices: ArrayLike
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The weight distribution given positions at time indices (Gaussian conditioning).

        Parameters
        ----------
        y_partial : array-like of shape (K, D) (or (D,))
            Via-points.
        indices : array-like of int, shape (K,)
            Their sample indices.

        Returns
        -------
        mixture_weights, means, covariances
            Of the conditional mixture over weights (scaled units).
        """
        check_fitted(self, "basis_")
        y = check_positions(y_partial, self.n_dims_, name="y_partial", owner="ProMP.condition")
        idx = np.atleast_1d(np.asarray(indices, dtype=np.float64))
        if idx.shape != (y.shape[0],):
            raise ValueError(f"indices must have shape ({y.shape[0]},), found {idx.shape}")
        observation = np.kron(np.eye(self.n_dims_), self.basis_at(idx))
        value = y.T.reshape(-1) / self.scale_
        return condition_gaussian_mixture(
            self.mixture_weights_,
            self.means_,
            self.covariances_,
            observation,
            value,
            self.observation_noise,
        )

    def generate(self, start: ArrayLike, n_steps: int) -> NDArray[np.float64]:
        """Condition on ``start`` at index 0; the most probable component's mean, (n_steps, D).

        Beyond ``T`` the basis is evaluated as is (periodic for von Mises bases).
        """
        if int(n_steps) != n_steps or n_steps < 1:
            raise ValueError(f"n_steps must be a positive integer, found {n_steps!r}")
        weights, means, _ = self.condition(start, [0])
        best = int(np.argmax(weights))
        return self.trajectory_from_weights(means[best], times=np.arange(n_steps))


def promp_vm(*, n_basis: int = 20, random_state: int | None = None) -> ProMP:
    """ProMP-VM (thesis 3.5.2): one period, ``f = 1``, 20 von Mises bases, one Gaussian."""
    return ProMP(
        basis="von_mises", n_basis=n_basis, frequency=1.0, n_components=1, random_state=random_state
    )


def promp_vm_mixture(
    *, frequency: float = 3.0, n_components: int = 10, random_state: int | None = None
) -> ProMP:
    """ProMP-VM on non-aligned windows (Fig. 3.6c): ``f`` periods per window, 10 Gaussians."""
    return ProMP(
        basis="von_mises",
        n_basis=20,
        frequency=frequency,
        n_components=n_components,
        random_state=random_state,
    )


def promp_vm_mult(*, n_components: int = 10, random_state: int | None = None) -> ProMP:
    """ProMP-VM-Mult (thesis 3.5.3): ``f = 1 ... 5`` with 20 offsets each, 10 Gaussians."""
    return ProMP(
        basis="von_mises_multi",
        n_basis=20,
        frequencies=(1, 2, 3, 4, 5),
        n_components=n_components,
        random_state=random_state,
    )
