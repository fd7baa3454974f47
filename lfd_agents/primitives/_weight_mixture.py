"""What the Fourier MP and the ProMP share: scaled positions, a Gaussian mixture over weights.

:class:`~lfd_agents.primitives.fmp.FourierMP` and :class:`~lfd_agents.primitives.promp.ProMP`
divide positions by one scale, the standard deviation of all demonstration samples
(``scale_``), so that their regularisation does not depend on the units of the data, and
model the weights of the scaled demonstrations with a Gaussian mixture fitted by EM with
K-means initialisation (thesis Eq. 3.10).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from sklearn.base import BaseEstimator
from sklearn.mixture import GaussianMixture

from lfd_agents._validation import check_fitted, seed_from
from lfd_agents.maths.mixtures import sample_gaussian_mixture


class WeightMixtureMP(BaseEstimator):
    """Base of the movement primitives with a Gaussian-mixture weight distribution.

    Not an estimator of its own: a subclass stores the hyperparameters ``n_components``,
    ``reg_covar``, ``max_iter`` and ``random_state`` in its ``__init__`` (scikit-learn's
    convention) and sets ``basis_`` when fitted.

    Attributes
    ----------
    scale_ : float
        Positions are divided by it (:meth:`_fit_scale`).
    mixture_weights_, means_, covariances_ : ndarray
        The weight distribution, shapes (M,), (M, n_weights), (M, n_weights, n_weights).
    converged_ : bool
        Whether EM converged.
    """

    n_components: int
    reg_covar: float
    max_iter: int
    random_state: int | np.random.Generator | None

    def _fit_scale(self, data: NDArray[np.float64]) -> float:
        """Set and return ``scale_``: the standard deviation of all samples (1 if constant).

        "Constant" is judged against rounding: the standard deviation of a constant array
        of 0.7 is 1e-16, not 0, and dividing by it would blow the weights up by 1e16.
        """
        data = np.asarray(data, dtype=float)
        spread = float(np.std(data))
        rounding = 64 * np.finfo(float).eps * max(1.0, float(np.max(np.abs(data), initial=0.0)))
        self.scale_ = spread if spread > rounding else 1.0
        return self.scale_

    def _fit_mixture(self, weights: NDArray[np.float64]) -> GaussianMixture:
        """Fit the mixture of ``weights`` (n, n_weights) by EM and keep its parameters."""
        mixture = GaussianMixture(
            n_components=self.n_components,
            covariance_type="full",
            reg_covar=self.reg_covar,
            max_iter=self.max_iter,
            init_params="kmeans",
            random_state=seed_from(self.random_state),
        ).fit(weights)
        self.mixture_weights_ = mixture.weights_
        self.means_ = mixture.means_
        self.covariances_ = mixture.covariances_
        self.converged_ = bool(mixture.converged_)
        return mixture

    def _sample_weights(
        self, n: int, random_state: int | np.random.Generator | None
    ) -> NDArray[np.float64]:
        """``n`` weight vectors drawn from the fitted mixture, shape (n, n_weights)."""
        check_fitted(self, "basis_")
        rng = np.random.default_rng(random_state)
        return sample_gaussian_mixture(
            self.mixture_weights_, self.means_, self.covariances_, n, rng
        )
