"""Bayesian ProMPs (thesis Section 4.3): a Bayesian GMM over contexts and ProMP weights.

Each demonstration's trajectory (T samples, D dimensions) becomes ``N`` ridge weights
per dimension in ``N`` evenly spread Gaussian RBFs of width ``h = ((T - 1) / N)^2``
(samples^2, thesis 4.6). The joint vector ``w~ = [c, w]`` is modelled by sklearn's
:class:`~sklearn.mixture.BayesianGaussianMixture` (variational inference), whose
posterior predictive is a mixture of Student-t distributions (Eq. 4.3); conditioning
it on the context gives the conditional over weights and its aleatoric and
epistemic parts (Eqs. 4.4-4.11), and the epistemic part's entropy is bounded in
closed form (Eqs. 4.12-4.14).

From sklearn's stored quantities to the thesis's (Bishop 2006, Section 10.2, with
``d`` = the joint dimension ``D^c + N D``)::

    N_k   = mean_precision_ - mean_precision_prior_   (effective demonstrations)
    beta_k = mean_precision_[k]
    m_k    = means_[k]
    nu_k   = degrees_of_freedom_[k]
    S_k^-1 (the inverse-Wishart scale, Bishop's W_k^-1) = nu_k * covariances_[k]
           (sklearn stores it divided by nu_k)
    pi^_k  = weights_[k]

so that the predictive component ``k`` is ``t(m_k, L^_k, nu^_k)`` with
``nu^_k = nu_k + 1 - d`` and scale ``L^_k = (1 + beta_k) / (nu^_k beta_k) * nu_k *
covariances_[k]`` (the thesis's Eq. 4.3 writes the same matrix in precision form).
``pi^_k = alpha_k / sum alpha`` holds for a Dirichlet-distribution prior; with
sklearn's default Dirichlet-*process* prior, ``weight_concentration_`` holds the two
Beta parameters of each stick and the predictive weights are the expected stick
lengths, which is what ``weights_`` stores, so ``weights_`` is used in both cases.

Choices where the thesis is silent:

* Components holding less than ``min_component_mass`` effective demonstrations (the
  variational fit keeps unused components at their prior with a tiny weight) are
  dropped from the predictive and the weights renormalised: with ``nu^_k`` close to
  1 their conditional has no finite covariance (``nu' <= 2``) and the moment matching
  of Eq. 4.12 is undefined.
* The context marginal of Eq. 4.5 uses the components' own ``nu^_k`` (a Student-t
  marginal keeps its degrees of freedom; the thesis writes ``nu_k^c``).
* ``predict`` returns, by default (``prediction="mode"``), the mode of the conditional
  mixture among its component locations (the location with the highest mixture
  density), the MAP trajectory; ``prediction="mean"`` returns the mixture's mean
  ``sum_k w_k(c) mu_k(c)`` (Eqs. 4.5, 4.7), which averages the components instead of
  picking one and moves smoothly with the context.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture import BayesianGaussianMixture

from lfd_agents._validation import check_fitted, check_params, check_trajectories, seed_from
from lfd_agents.maths.mixtures import ScaledGaussianMixtureEntropy
from lfd_agents.maths.student_t import ConditionalTMixture, TMixture
from lfd_agents.primitives.basis import (
    evenly_spread_rbf_basis,
    ridge_weights,
    trajectories_from_weights,
)
from lfd_envs.validation import as_float_array, check_matrix


def t_mixture_from_bgmm(
    bgmm: BayesianGaussianMixture, *, min_component_mass: float = 0.0
) -> tuple[TMixture, NDArray[np.intp]]:
    """The posterior predictive (Eq. 4.3) of a fitted ``BayesianGaussianMixture``.

    Only ``covariance_type="full"`` is supported. Components with fewer than
    ``min_component_mass`` effective samples are dropped (weights renormalised).

    Returns
    -------
    mixture : TMixture
    kept : ndarray of int
        Indices of the sklearn components kept.
    """
    check_fitted(bgmm, "means_")
    if bgmm.covariance_type != "full":
        raise ValueError(f"covariance_type must be 'full', found {bgmm.covariance_type!r}")
    d = bgmm.means_.shape[1]
    mass = bgmm.mean_precision_ - bgmm.mean_precision_prior_
    kept = np.flatnonzero(mass >= min_component_mass)
    if kept.size == 0:
        kept = np.array([int(np.argmax(mass))])
    beta = bgmm.mean_precision_[kept]
    nu = bgmm.degrees_of_freedom_[kept]
    dof = nu + 1.0 - d
    if np.any(dof <= 0):
        raise ValueError(
            f"predictive degrees of freedom must be > 0, found {dof}: "
            "degrees_of_freedom_prior must be > n_features - 1"
        )
    factor = (1.0 + beta) * nu / (dof * beta)
    scales = factor[:, None, None] * bgmm.covariances_[kept]
    weights = bgmm.weights_[kept] / bgmm.weights_[kept].sum()
    return TMixture(
        weights, bgmm.means_[kept], 0.5 * (scales + np.swapaxes(scales, 1, 2)), dof
    ), kept


def joint_covariance_prior(
    n_context: int, n_weights: int, context_prior_std: float, weight_prior_std: float
) -> NDArray[np.float64]:
    """The diagonal covariance prior over ``w~ = [c, w]`` (thesis 4.6), shape (d, d).

    ``context_prior_std^2`` on the ``n_context`` context dimensions, ``weight_prior_std^2``
    on the ``n_weights`` ProMP weights (``d = n_context + n_weights``).
    """
    return np.diag(
        np.concatenate(
            [np.full(n_context, context_prior_std**2), np.full(n_weights, weight_prior_std**2)]
        )
    )


#: What :meth:`BayesianProMP.predict` can return.
PREDICTIONS = ("mode", "mean")


class BayesianProMP(BaseEstimator):
    """Contextual ProMP learned with a Bayesian GMM (thesis chapter 4).

    Parameters
    ----------
    n_basis : int, default 20
        RBFs per dimension (thesis: 20).
    max_components : int, default 5
        At most this many Gaussians, and strictly fewer than the demonstrations.
    context_prior_std : float, default 0.1
        Standard deviation of the diagonal covariance prior on the context dimensions.
    weight_prior_std : float, default 1.0
        The same on the ProMP weights (the priors are in the data's units).
    ridge : float, default 1e-6
        Ridge factor of the weight regression.
    min_component_mass : float, default 0.5
        Components with fewer effective demonstrations are dropped (module docstring).
    prediction : {"mode", "mean"}, default "mode"
        What :meth:`predict` returns: the conditional mixture's mode among its component
        locations (the thesis's MAP trajectory), or its mean (module docstring).
    bgmm_params : dict, optional
        Overrides of ``BayesianGaussianMixture``'s parameters (the thesis uses
        sklearn's defaults otherwise; ``covariance_type`` is always "full").
    random_state : int, numpy Generator or None
        Seeds the BGMM's initialisation.

    Attributes
    ----------
    n_context_, n_samples_, n_dims_ : int
        ``D^c``, ``T`` and ``D``.
    basis_ : ndarray of shape (T, n_basis)
    training_contexts_ : ndarray of shape (n, D^c)
    training_weights_ : ndarray of shape (n, n_basis D)
        Ridge weights, dimension-major.
    bgmm_ : BayesianGaussianMixture
    mixture_ : TMixture
        The joint predictive over ``[c, w]``.
    components_ : ndarray of int
        sklearn components kept in ``mixture_``.
    converged_ : bool
    """

    def __init__(
        self,
        *,
        n_basis: int = 20,
        max_components: int = 5,
        context_prior_std: float = 0.1,
        weight_prior_std: float = 1.0,
        ridge: float = 1e-6,
        min_component_mass: float = 0.5,
        prediction: str = "mode",
        bgmm_params: dict[str, Any] | None = None,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        self.n_basis = n_basis
        self.max_components = max_components
        self.context_prior_std = context_prior_std
        self.weight_prior_std = weight_prior_std
        self.ridge = ridge
        self.min_component_mass = min_component_mass
        self.prediction = prediction
        self.bgmm_params = bgmm_params
        self.random_state = random_state

    # ----------------------------------------------------------------- fit
    def fit(self, C: ArrayLike, Y: ArrayLike) -> BayesianProMP:
        """Learn from contexts ``C`` (n, D^c) and trajectories ``Y`` (n, T, D)."""
        check_params(
            self,
            counts=("n_basis", "max_components"),
            positive=("context_prior_std", "weight_prior_std"),
            nonnegative=("ridge", "min_component_mass"),
        )
        if self.prediction not in PREDICTIONS:
            raise ValueError(
                f"BayesianProMP: prediction must be one of {PREDICTIONS}, found {self.prediction!r}"
            )
        data = check_trajectories(Y, owner="BayesianProMP", min_demos=2)
        c_array = as_float_array(C, name="C", owner="BayesianProMP")
        contexts = check_matrix(
            c_array[:, None] if c_array.ndim == 1 else c_array,
            name="C",
            owner="BayesianProMP",
            single_row=False,
        )
        if contexts.shape[0] != data.shape[0]:
            raise ValueError(
                f"C has {contexts.shape[0]} rows but Y has {data.shape[0]} demonstrations"
            )
        n, T, D = data.shape
        self.n_context_, self.n_samples_, self.n_dims_ = contexts.shape[1], T, D
        self.basis_ = evenly_spread_rbf_basis(T, self.n_basis)
        self.training_contexts_ = contexts
        self.training_weights_ = ridge_weights(self.basis_, data, self.ridge)
        joint = np.hstack([contexts, self.training_weights_])
        prior = joint_covariance_prior(
            self.n_context_,
            self.training_weights_.shape[1],
            self.context_prior_std,
            self.weight_prior_std,
        )
        params: dict[str, Any] = {
            "n_components": min(self.max_components, n - 1),
            "covariance_prior": prior,
            "random_state": seed_from(self.random_state),
            **(self.bgmm_params or {}),
            "covariance_type": "full",
        }
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.bgmm_ = BayesianGaussianMixture(**params).fit(joint)
        self.converged_ = bool(self.bgmm_.converged_)
        self.mixture_, self.components_ = t_mixture_from_bgmm(
            self.bgmm_, min_component_mass=self.min_component_mass
        )
        self._entropy_bounds: dict[float, ScaledGaussianMixtureEntropy] = {}
        self._context_conditioner = self.mixture_.subset_conditioner(np.arange(self.n_context_))
        return self

    # ------------------------------------------------------------ queries
    @property
    def context_indices(self) -> NDArray[np.intp]:
        """Indices of the context dimensions in the joint vector."""
        check_fitted(self, "mixture_")
        return np.arange(self.n_context_)

    def condition(self, contexts: ArrayLike) -> ConditionalTMixture:
        """Conditional predictive over weights at contexts (D^c,) or (m, D^c) (Eqs. 4.4-4.11)."""
        check_fitted(self, "mixture_")
        c = check_matrix(contexts, self.n_context_, name="contexts")
        return self._context_conditioner(c)

    def context_log_density(self, contexts: ArrayLike) -> NDArray[np.float64]:
        """Log-density of the predictive's context marginal at contexts (m,)."""
        check_fitted(self, "mixture_")
        c = check_matrix(contexts, self.n_context_, name="contexts")
        return self.mixture_.marginal(self.context_indices).log_pdf(c)

    def trajectory_from_weights(self, w: ArrayLike) -> NDArray[np.float64]:
        """``y = Phi w`` per dimension: (..., n_basis D) -> (..., T, D)."""
        check_fitted(self, "basis_")
        w = np.asarray(w, dtype=np.float64)
        if w.shape[-1] != self.n_basis * self.n_dims_:
            raise ValueError(
                f"w has {w.shape[-1]} values in its last axis, expected "
                f"{self.n_basis * self.n_dims_}"
            )
        return trajectories_from_weights(self.basis_, w)

    def map_weights(self, context: ArrayLike) -> NDArray[np.float64]:
        """The conditional mixture's mode among its component locations, (n_basis D,)."""
        return self.condition(context).at(0).mode()

    def mean_weights(self, context: ArrayLike) -> NDArray[np.float64]:
        """The conditional mixture's mean ``sum_k w_k(c) mu_k(c)``, (n_basis D,)."""
        conditional = self.condition(context)
        return conditional.weights[0] @ conditional.means[0]

    def predict(self, context: ArrayLike) -> NDArray[np.float64]:
        """The trajectory at one context, shape (T, D): the mode or the mean (``prediction``)."""
        check_fitted(self, "mixture_")
        c = check_matrix(context, self.n_context_, name="context")
        if c.shape[0] != 1:
            raise ValueError(f"predict takes one context, found {c.shape[0]}")
        weights = self.mean_weights(c[0]) if self.prediction == "mean" else self.map_weights(c[0])
        return self.trajectory_from_weights(weights)

    def epistemic_entropy(self, contexts: ArrayLike, *, alpha: float = 0.5) -> NDArray[np.float64]:
        """Lower bound of the entropy of the epistemic part at every context (Algorithm 5).

        Vectorised over the contexts (m, D^c): the moment-matched covariances are
        ``s_k(c) S_k`` with fixed ``S_k``, so the bound is evaluated by
        :class:`~lfd_agents.maths.mixtures.ScaledGaussianMixtureEntropy`, built once per fit.
        """
        check_fitted(self, "mixture_")
        c = check_matrix(contexts, self.n_context_, name="contexts")
        conditional = self._context_conditioner(c)
        bound = self._entropy_bounds.get(alpha)
        if bound is None:
            bound = ScaledGaussianMixtureEntropy(conditional.schur, alpha=alpha)
            self._entropy_bounds[alpha] = bound
        return bound(conditional.weights, conditional.means, conditional.epistemic_factors())
