"""The joint movement model of thesis chapter 5: one Bayesian GMM over robot and object.

A demonstration (or an execution) is a trajectory of the robot's joints and the
object's position, ``T`` samples; each of its ``D`` dimensions becomes ``N = 30``
ridge weights in the normalised RBFs of chapter 5's footnote III (width
``h = ((T - 1) / N)^2``, centres evenly spaced from ``-2h`` to ``T + 2h``). The
weights ``w = [w_robot, w_obj]`` are modelled by sklearn's ``BayesianGaussianMixture``
with the chapter's priors (diagonal covariance prior of standard deviation 0.1, mean
precision prior 1e-4, at most 5 components and fewer than the data points, sklearn's
defaults otherwise), whose posterior predictive is a Student-t mixture
(:func:`~lfd_agents.primitives.bayesian_promp.t_mixture_from_bgmm`). Two conditionals serve the
two learning modalities (thesis 5.4):

* ``p(w_robot | goal)``: the goal is a via-point of the object's trajectory at its last
  sample, ``goal = Phi_T w_obj`` (linear in the object weights, Section 5.3), for
  imitation (Algorithm 6) and for executing a goal;
* ``p(w_obj | w_robot)``: what a robot movement would do to the object, for
  intrinsically-motivated learning (Algorithm 7).

Both split into aleatoric and epistemic parts and have the closed-form entropy bound of
chapter 4, evaluated through a :class:`~lfd_agents.maths.student_t.LinearConditioner` and a
:class:`~lfd_agents.maths.mixtures.ScaledGaussianMixtureEntropy` built once per fit.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, clone
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture import BayesianGaussianMixture

from lfd_agents._validation import check_fitted, check_params, check_trajectories, seed_from
from lfd_agents.maths.mixtures import ScaledGaussianMixtureEntropy
from lfd_agents.maths.student_t import ConditionalTMixture, LinearConditioner, TMixture
from lfd_agents.primitives.basis import rbf_basis, ridge_weights, trajectories_from_weights
from lfd_agents.primitives.bayesian_promp import t_mixture_from_bgmm
from lfd_envs.validation import check_matrix


class RobotObjectProMP(BaseEstimator):
    """ProMP weights of robot and object trajectories with a Bayesian GMM (thesis 5.3).

    Parameters
    ----------
    n_robot_dims : int, default 7
        The first ``n_robot_dims`` trajectory dimensions are the robot's (joint angles);
        the others the object's.
    goal_dims : sequence of int, default (0, 1)
        Object dimensions (counted within the object's) that a goal fixes at the last
        sample: the can's final x and y.
    n_basis : int, default 30
        RBFs per dimension (:func:`~lfd_agents.primitives.basis.rbf_basis`, the footnote's width).
    rbf_margin : {"widths", "literal"}, default "widths"
        Centres' margin beyond the window: two widths (reconstructs the demonstrations),
        or the footnote's ``2h`` read literally (see
        :func:`~lfd_agents.primitives.basis.rbf_basis`).
    max_components : int, default 5
    weight_prior_std : float, default 0.1
    mean_precision_prior : float, default 1e-4
    ridge : float, default 1e-6
    goal_noise : float, default 1e-6
        Variance (units^2) of the goal via-point observation: a hard constraint up to
        numerical conditioning.
    min_component_mass : float, default 0.5
        See :mod:`lfd_agents.primitives.bayesian_promp`.
    bgmm_params : dict, optional
        Further ``BayesianGaussianMixture`` parameters.
    random_state : int, numpy Generator or None
    """

    def __init__(
        self,
        *,
        n_robot_dims: int = 7,
        goal_dims: Sequence[int] = (0, 1),
        n_basis: int = 30,
        rbf_margin: str = "widths",
        max_components: int = 5,
        weight_prior_std: float = 0.1,
        mean_precision_prior: float = 1e-4,
        ridge: float = 1e-6,
        goal_noise: float = 1e-6,
        min_component_mass: float = 0.5,
        bgmm_params: dict[str, Any] | None = None,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        self.n_robot_dims = n_robot_dims
        self.goal_dims = goal_dims
        self.n_basis = n_basis
        self.rbf_margin = rbf_margin
        self.max_components = max_components
        self.weight_prior_std = weight_prior_std
        self.mean_precision_prior = mean_precision_prior
        self.ridge = ridge
        self.goal_noise = goal_noise
        self.min_component_mass = min_component_mass
        self.bgmm_params = bgmm_params
        self.random_state = random_state

    # ----------------------------------------------------------------- fit
    def fit(self, Y: ArrayLike) -> RobotObjectProMP:
        """Learn from trajectories ``Y`` of shape (n, T, D) (robot dimensions first)."""
        check_params(
            self,
            counts=("n_basis", "max_components"),
            positive=("weight_prior_std", "mean_precision_prior"),
            nonnegative=("ridge", "goal_noise", "min_component_mass"),
        )
        data = check_trajectories(Y, owner="RobotObjectProMP", min_demos=2)
        n, T, D = data.shape
        if not 0 < self.n_robot_dims < D:
            raise ValueError(
                f"n_robot_dims must be in [1, {D - 1}] for trajectories of {D} dimensions, "
                f"found {self.n_robot_dims}"
            )
        self.n_samples_, self.n_dims_ = T, D
        self.basis_ = rbf_basis(T, self.n_basis, margin=self.rbf_margin)  # type: ignore[arg-type]
        return self.fit_weights(ridge_weights(self.basis_, data, self.ridge))

    def fit_weights(self, W: ArrayLike) -> RobotObjectProMP:
        """Learn from weight vectors (n, n_basis D) directly (after :meth:`fit` set the basis)."""
        check_fitted(self, "basis_")
        weights = np.asarray(W, dtype=np.float64)
        n_weights = self.n_basis * self.n_dims_
        if weights.ndim != 2 or weights.shape[1] != n_weights or len(weights) < 2:
            raise ValueError(f"W must have shape (n >= 2, {n_weights}), found {weights.shape}")
        if not np.all(np.isfinite(weights)):
            raise ValueError("W contains NaN or inf")
        goal_dims = np.asarray(self.goal_dims, dtype=np.intp)
        n_object = self.n_dims_ - self.n_robot_dims
        if goal_dims.ndim != 1 or np.any(goal_dims < 0) or np.any(goal_dims >= n_object):
            raise ValueError(f"goal_dims must index the {n_object} object dimensions")
        self.training_weights_ = weights
        params: dict[str, Any] = {
            "n_components": min(self.max_components, len(weights) - 1),
            "covariance_prior": self.weight_prior_std**2 * np.eye(n_weights),
            "mean_precision_prior": self.mean_precision_prior,
            "random_state": seed_from(self.random_state),
            **(self.bgmm_params or {}),
            "covariance_type": "full",
        }
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            self.bgmm_ = BayesianGaussianMixture(**params).fit(weights)
        self.mixture_, self.components_ = t_mixture_from_bgmm(
            self.bgmm_, min_component_mass=self.min_component_mass
        )
        self._goal: LinearConditioner | None = None
        self._object: LinearConditioner | None = None
        self._bounds: dict[str, ScaledGaussianMixtureEntropy] = {}
        return self

    def refit_with(self, w_new: ArrayLike) -> RobotObjectProMP:
        """A copy of this model refitted on its data plus the weight vectors ``w_new``."""
        check_fitted(self, "mixture_")
        extra = np.atleast_2d(np.asarray(w_new, dtype=np.float64))
        model = clone(self)
        model.n_samples_, model.n_dims_, model.basis_ = self.n_samples_, self.n_dims_, self.basis_
        return model.fit_weights(np.vstack([self.training_weights_, extra]))

    # -------------------------------------------------------------- indices
    @property
    def robot_indices(self) -> NDArray[np.intp]:
        """Positions of the robot weights in ``w``."""
        check_fitted(self, "basis_")
        return np.arange(self.n_robot_dims * self.n_basis)

    @property
    def object_indices(self) -> NDArray[np.intp]:
        """Positions of the object weights in ``w``."""
        check_fitted(self, "basis_")
        return np.arange(self.n_robot_dims * self.n_basis, self.n_dims_ * self.n_basis)

    def goal_observation(self) -> NDArray[np.float64]:
        """``H`` (n_goal, n_weights): the goal dimensions of the object at the last sample."""
        check_fitted(self, "basis_")
        h = np.zeros((len(self.goal_dims), self.n_dims_ * self.n_basis))
        last = self.basis_[-1]
        for row, dim in enumerate(self.goal_dims):
            start = (self.n_robot_dims + int(dim)) * self.n_basis
            h[row, start : start + self.n_basis] = last
        return h

    # ---------------------------------------------------------- conditionals
    def _goal_conditioner(self) -> LinearConditioner:
        check_fitted(self, "mixture_")
        if self._goal is None:
            self._goal = self.mixture_.conditioner(
                self.goal_observation(), self.goal_noise, keep=self.robot_indices
            )
        return self._goal

    def _object_conditioner(self) -> LinearConditioner:
        check_fitted(self, "mixture_")
        if self._object is None:
            self._object = self.mixture_.subset_conditioner(self.robot_indices)
        return self._object

    def condition_on_goal(self, goals: ArrayLike) -> ConditionalTMixture:
        """``p(w_robot | goal)`` at goals (n_goal,) or (m, n_goal)."""
        return self._goal_conditioner()(check_matrix(goals, len(self.goal_dims), name="goals"))

    def condition_on_robot(self, w_robot: ArrayLike) -> ConditionalTMixture:
        """``p(w_obj | w_robot)`` at robot weights (n_robot,) or (m, n_robot)."""
        return self._object_conditioner()(
            check_matrix(w_robot, self.robot_indices.size, name="w_robot")
        )

    def _entropy(self, key: str, conditional: ConditionalTMixture) -> NDArray[np.float64]:
        bound = self._bounds.get(key)
        if bound is None:
            bound = ScaledGaussianMixtureEntropy(conditional.schur)
            self._bounds[key] = bound
        return bound(conditional.weights, conditional.means, conditional.epistemic_factors())

    def goal_entropy(self, goals: ArrayLike) -> NDArray[np.float64]:
        """Epistemic entropy bound of ``p(w_robot | goal)`` at every goal (Algorithm 6)."""
        return self._entropy("goal", self.condition_on_goal(goals))

    def object_entropy(self, w_robot: ArrayLike) -> NDArray[np.float64]:
        """Epistemic entropy bound of ``p(w_obj | w_robot)`` (Algorithm 7)."""
        return self._entropy("object", self.condition_on_robot(w_robot))

    def expected_entropy(self, goals: ArrayLike) -> float:
        """Eq. 5.2: the mean of :meth:`goal_entropy` over ``goals`` (a grid of G)."""
        return float(np.mean(self.goal_entropy(goals)))

    def robot_marginal(self) -> TMixture:
        """``p(w_robot)``."""
        check_fitted(self, "mixture_")
        return self.mixture_.marginal(self.robot_indices)

    def goal_marginal(self) -> TMixture:
        """The model's distribution of goals, ``Phi_T w_obj`` (for Min-Lik)."""
        check_fitted(self, "mixture_")
        return self.mixture_.linear_map(self.goal_observation())

    # -------------------------------------------------------- predictions
    def robot_weights_for_goal(self, goal: ArrayLike) -> NDArray[np.float64]:
        """The MAP robot weights given a goal (mode among the component locations)."""
        return self.condition_on_goal(goal).at(0).mode()

    def full_weights_for_goal(self, goal: ArrayLike) -> NDArray[np.float64]:
        """The most probable ``w`` (robot and object) given a goal: a demonstration's guess."""
        check_fitted(self, "mixture_")
        rows = check_matrix(goal, len(self.goal_dims), name="goal")
        conditional = self.mixture_.condition_linear(self.goal_observation(), rows, self.goal_noise)
        return conditional.at(0).mode()

    def full_weights_for_robot(self, w_robot: ArrayLike) -> NDArray[np.float64]:
        """``[w_robot, MAP w_obj | w_robot]``: the most probable outcome of a robot movement."""
        robot = check_matrix(w_robot, self.robot_indices.size, name="w_robot")[0]
        objects = self.condition_on_robot(robot).at(0).mode()
        return np.concatenate([robot, objects])

    def trajectory(self, w: ArrayLike) -> NDArray[np.float64]:
        """``Phi w`` per dimension: full (n_basis D,) -> (T, D), robot-only -> (T, n_robot)."""
        check_fitted(self, "basis_")
        w = np.asarray(w, dtype=np.float64)
        if w.shape[-1] % self.n_basis:
            raise ValueError(f"w has {w.shape[-1]} values, not a multiple of {self.n_basis}")
        return trajectories_from_weights(self.basis_, w)

    def weights(self, Y: ArrayLike) -> NDArray[np.float64]:
        """Ridge weights of trajectories (n, T, D) in this model's basis."""
        check_fitted(self, "basis_")
        data = check_trajectories(Y, owner="RobotObjectProMP.weights")
        if data.shape[1:] != (self.n_samples_, self.n_dims_):
            raise ValueError(
                f"Y has shape {data.shape}, expected (n, {self.n_samples_}, {self.n_dims_})"
            )
        return ridge_weights(self.basis_, data, self.ridge)
