"""Active learning of contextual ProMPs (thesis chapter 4, Algorithm 5) and its baselines.

:class:`ActiveProMPAgent` asks the teacher for a demonstration at the context a
:class:`Strategy` scores highest, learns the strategy's model from every
demonstration, and predicts the model's movement at a context. A strategy is a model
of context -> movement plus an acquisition score:

* :class:`EpistemicEntropy` (ours): a :class:`~lfd_agents.BayesianProMP`; the score is
  the lower bound of the entropy of the epistemic part of the conditional (Eqs.
  4.9-4.14).
* :class:`RandomContext`: the same model, a uniformly random context.
* :class:`GPVariance` (an adaptation of Maeda et al. 2017): a Gaussian process from
  context to trajectory, squared-exponential kernel of length scale 1 and output
  variance 0.1^2 (the thesis's values); the score is the predictive variance.
* :class:`Conkey19` (an adaptation of Conkey and Hermans 2019): an incrementally grown
  GMM over ``[context, weights]``; the score is the Mahalanobis distance of the
  context to the nearest component's context marginal.
* :class:`MinLikelihood`: the BayesianProMP; the score is minus the log-density of
  its context marginal.

The search (:func:`lfd_agents.maths.search.maximise`) is over a finite candidate set (the
database contexts in 1D and 2D, as in the thesis) or, without candidates, hyperopt's TPE
over the context box (thesis 3D: 100 evaluations). Candidates already demonstrated are
not proposed again (a database would answer with the same demonstration).

Strategies are estimators in sklearn's manner: their hyperparameters (``random_state``
included) are set in the constructor, and the agent fits a clone of its strategy whose
``random_state`` it fills from its own when the strategy leaves it at None.
"""

from __future__ import annotations

import abc
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator, clone
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel

from lfd_agents._validation import (
    InvalidParameterError,
    check_fitted,
    check_params,
    check_trajectories,
    seed_from,
)
from lfd_agents.core.protocol import BaseAgent, Modality, Result
from lfd_agents.maths.mixtures import condition_gaussian_mixture, gmm_log_pdf
from lfd_agents.maths.search import Method, SearchSpace, maximise
from lfd_agents.primitives.basis import (
    evenly_spread_rbf_basis,
    ridge_weights,
    trajectories_from_weights,
)
from lfd_agents.primitives.bayesian_promp import BayesianProMP, joint_covariance_prior
from lfd_envs.context_box import ContextBox
from lfd_envs.records import Trajectory

# ------------------------------------------------------------------ strategies


class Strategy(BaseEstimator, abc.ABC):
    """A model of context -> trajectory and a score of where to ask next (higher = ask).

    An estimator: hyperparameters, ``random_state`` among them, in the constructor;
    :meth:`fit` learns and returns ``self``.
    """

    #: Short name used in query info, histories and figures.
    name: ClassVar[str]
    #: True for strategies that ignore the score and pick uniformly.
    uniform: ClassVar[bool] = False

    @abc.abstractmethod
    def fit(
        self, C: NDArray[np.float64], Y: NDArray[np.float64], costs: ArrayLike | None = None
    ) -> Strategy:
        """Learn from contexts (n, D^c) and trajectories (n, T, D).

        ``costs`` (n,): the task cost each demonstration achieved when the teacher gave it
        (:attr:`Result.task_cost`); only acquisitions that learn from the teacher's own
        answers read it (:class:`~lfd_agents.learners.acquisitions.Acquisition`).
        """

    @abc.abstractmethod
    def predict(self, context: NDArray[np.float64]) -> NDArray[np.float64]:
        """The trajectory (T, D) at one context (D^c,)."""

    @abc.abstractmethod
    def score(self, contexts: NDArray[np.float64]) -> NDArray[np.float64]:
        """Acquisition value at contexts (m, D^c), shape (m,)."""


class BayesianProMPStrategy(Strategy):
    """Strategies whose model is a :class:`BayesianProMP` (its defaults when None)."""

    def __init__(
        self,
        model: BayesianProMP | None = None,
        *,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        self.model = model
        self.random_state = random_state

    def fit(  # noqa: D102
        self, C: NDArray[np.float64], Y: NDArray[np.float64], costs: ArrayLike | None = None
    ) -> Strategy:
        model = BayesianProMP() if self.model is None else self.model
        self.model_ = clone(model).set_params(random_state=self.random_state).fit(C, Y)
        return self

    def predict(self, context: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        check_fitted(self, "model_")
        return self.model_.predict(context)


class EpistemicEntropy(BayesianProMPStrategy):
    """Ask where the entropy of the epistemic uncertainty is highest (Algorithm 5)."""

    name = "active"

    def score(self, contexts: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        check_fitted(self, "model_")
        return self.model_.epistemic_entropy(contexts)


class RandomContext(BayesianProMPStrategy):
    """Ask at a uniformly random context; the same BayesianProMP model."""

    name = "random"
    uniform = True

    def score(self, contexts: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        return np.zeros(len(contexts))


class MinLikelihood(BayesianProMPStrategy):
    """Ask where the BayesianProMP's context marginal is least likely."""

    name = "min-lik"

    def score(self, contexts: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        check_fitted(self, "model_")
        return -self.model_.context_log_density(contexts)


class GPVariance(Strategy):
    """A GP from context to the flattened trajectory; ask where its variance is largest.

    Parameters
    ----------
    length_scale : float, default 1.0
    output_variance : float, default 0.01
        The squared-exponential kernel's (thesis: 1 and 0.1^2, fixed).
    noise : float, default 1e-4
        Observation noise variance added to the kernel's diagonal (sklearn's
        ``alpha``): a standard deviation of 0.01 in the trajectory's units, so that
        nearby noisy demonstrations do not make the interpolation ill-conditioned
        (the thesis does not give it).
    """

    name = "gp"

    def __init__(
        self,
        *,
        length_scale: float = 1.0,
        output_variance: float = 0.01,
        noise: float = 1e-4,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        self.length_scale = length_scale
        self.output_variance = output_variance
        self.noise = noise
        self.random_state = random_state  # unused: the GP is deterministic

    def fit(  # noqa: D102
        self, C: NDArray[np.float64], Y: NDArray[np.float64], costs: ArrayLike | None = None
    ) -> Strategy:
        check_params(self, positive=("length_scale", "output_variance"), nonnegative=("noise",))
        Y = check_trajectories(Y, owner="GPVariance")
        kernel = ConstantKernel(self.output_variance, "fixed") * RBF(self.length_scale, "fixed")
        self.shape_ = Y.shape[1:]
        self.gp_ = GaussianProcessRegressor(kernel, alpha=self.noise, optimizer=None).fit(
            C, Y.reshape(len(Y), -1)
        )
        return self

    def predict(self, context: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        check_fitted(self, "gp_")
        mean = self.gp_.predict(np.atleast_2d(context))
        return np.asarray(mean).reshape(self.shape_)

    def score(self, contexts: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        check_fitted(self, "gp_")
        _, std = self.gp_.predict(contexts, return_std=True)
        std = np.asarray(std)
        # One kernel for every output: the variance is the same for all of them.
        return (std if std.ndim == 1 else std.mean(axis=1)) ** 2


class Conkey19(Strategy):
    """An incremental GMM over ``[c, w]``; ask farthest from every component's context.

    The adaptation of Conkey and Hermans (2019) described in thesis 4.6: the GMM
    lives in the joint space of contexts and ProMP weights (20 RBFs per dimension,
    as our model) and is grown incrementally (the IGMM updates of Engel and Heinen
    2010, in the exact running-covariance form): a demonstration whose context lies
    more than ``beta`` standard deviations (Mahalanobis distance of the context
    marginal) from every component starts a new
    component at it, with the covariance prior (standard deviations
    ``context_prior_std`` and ``weight_prior_std``, the same as our model's); otherwise
    every component moves toward it in proportion to its responsibility. The score of
    a context is its Mahalanobis distance to the nearest component's context marginal;
    the prediction is the mode (among component locations) of the GMM conditioned on
    the context. The novelty test uses the context marginal (our reading: in the
    joint 20+-dimensional space almost every demonstration would be "novel").
    """

    name = "conkey19"

    def __init__(
        self,
        *,
        beta: float = 3.0,
        n_basis: int = 20,
        context_prior_std: float = 0.1,
        weight_prior_std: float = 1.0,
        ridge: float = 1e-6,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        self.beta = beta
        self.n_basis = n_basis
        self.context_prior_std = context_prior_std
        self.weight_prior_std = weight_prior_std
        self.ridge = ridge
        self.random_state = random_state  # unused: the incremental updates are deterministic

    def fit(
        self, C: NDArray[np.float64], Y: NDArray[np.float64], costs: ArrayLike | None = None
    ) -> Strategy:
        """Replay the demonstrations in order through the incremental updates."""
        check_params(
            self,
            counts=("n_basis",),
            positive=("beta", "context_prior_std", "weight_prior_std"),
            nonnegative=("ridge",),
        )
        Y = check_trajectories(Y, owner="Conkey19")
        n, T, D = Y.shape
        self.n_context_, self.shape_ = C.shape[1], (T, D)
        self.basis_ = evenly_spread_rbf_basis(T, self.n_basis)
        joint = np.hstack([C, ridge_weights(self.basis_, Y, self.ridge)])
        prior = joint_covariance_prior(
            self.n_context_,
            joint.shape[1] - self.n_context_,
            self.context_prior_std,
            self.weight_prior_std,
        )
        means: list[NDArray[np.float64]] = []
        covs: list[NDArray[np.float64]] = []
        mass: list[float] = []
        for x in joint:
            if (
                not means
                or np.min(self._context_distances(x[None, : self.n_context_], means, covs))
                > self.beta
            ):
                means.append(x.copy())
                covs.append(prior.copy())
                mass.append(1.0)
                continue
            log_p = np.array(
                [
                    np.log(s) + gmm_log_pdf(x[None], [1.0], [m], [c])[0]
                    for m, c, s in zip(means, covs, mass, strict=True)
                ]
            )
            responsibility = np.exp(log_p - np.logaddexp.reduce(log_p))
            for j, r in enumerate(responsibility):
                mass[j] += r
                omega = r / mass[j]
                error = x - means[j]
                # Exact running weighted mean and covariance (stays positive definite).
                means[j] = means[j] + omega * error
                covs[j] = (1 - omega) * (covs[j] + omega * np.outer(error, error))
        self.means_ = np.array(means)
        self.covariances_ = np.array(covs)
        self.weights_ = np.array(mass) / np.sum(mass)
        return self

    def _context_distances(
        self,
        contexts: NDArray[np.float64],
        means: Sequence[NDArray[np.float64]],
        covs: Sequence[NDArray[np.float64]],
    ) -> NDArray[np.float64]:
        """Mahalanobis distances (m, K) of contexts to every component's context marginal."""
        dc = self.n_context_
        out = np.empty((len(contexts), len(means)))
        for k, (m, c) in enumerate(zip(means, covs, strict=True)):
            diff = contexts - m[:dc]
            out[:, k] = np.sqrt(np.einsum("ni,ni->n", diff, np.linalg.solve(c[:dc, :dc], diff.T).T))
        return out

    def predict(self, context: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        check_fitted(self, "means_")
        dc = self.n_context_
        selection = np.eye(self.means_.shape[1])[:dc]
        weights, means, covs = condition_gaussian_mixture(
            self.weights_, self.means_, self.covariances_, selection, np.atleast_1d(context)
        )
        # The conditioned context block is degenerate: evaluate on the weight block.
        block = means[:, dc:]
        density = gmm_log_pdf(
            block, weights, block, covs[:, dc:, dc:] + 1e-12 * np.eye(block.shape[1])
        )
        return trajectories_from_weights(self.basis_, block[int(np.argmax(density))])

    def score(self, contexts: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        check_fitted(self, "means_")
        return self._context_distances(contexts, list(self.means_), list(self.covariances_)).min(
            axis=1
        )


#: Strategy classes by name (the names used by the experiments).
STRATEGIES: dict[str, type[Strategy]] = {
    cls.name: cls for cls in (EpistemicEntropy, RandomContext, GPVariance, Conkey19, MinLikelihood)
}


def make_strategy(name: str, **params: Any) -> Strategy:
    """A strategy by name: one of :data:`STRATEGIES`."""
    if name not in STRATEGIES:
        raise ValueError(f"unknown strategy {name!r}; choose one of {sorted(STRATEGIES)}")
    return STRATEGIES[name](**params)


# ----------------------------------------------------------------------- agent


class ActiveProMPAgent(BaseAgent):
    """Requests demonstrations where a strategy scores highest (Algorithm 5).

    Parameters
    ----------
    strategy : Strategy
        Model and acquisition score (see the module docstring); cloned at every fit.
    context_low, context_high : array-like of shape (D^c,)
        The context box.
    candidates : array-like of shape (n, D^c), optional
        Contexts to choose from (grid search). Without them, TPE searches the box.
    n_evaluations : int, default 100
        TPE evaluations per request (thesis 3D: 100).
    columns : sequence of str, optional
        Recorded columns that make up the movement; by default the first demonstration's
        ``trajectory.movement_columns`` (every rollout of :func:`lfd_envs.execute` declares
        the task's), else all of its columns.
    duration : float, optional
        Movement duration (s): demonstrations are resampled on ``[0, duration]``; by
        default the span of the first demonstration's time stamps.
    n_samples : int, optional
        Samples per movement ``T`` (linear interpolation, thesis 4.6.1); by default the
        first demonstration's number of samples.
    movement_low, movement_high : array-like of shape (D,), optional
        Predictions are clipped to these bounds (e.g. a task's ``movement_spec``).
    random_state : int, numpy Generator or None
        Seeds random choices, TPE and, where it leaves its own at None, the strategy.

    The context box, the candidates and ``columns`` declare the agent's task and are
    checked at construction; the other hyperparameters are stored unchanged and
    validated when used (``ask``, ``tell``, ``add_results``, ``predict``), scikit-learn's
    way. Without ``columns`` the first demonstration's movement columns become the
    task's: later demonstrations declaring other movement columns are refused.

    Attributes
    ----------
    columns_ : tuple of str
    time_ : ndarray of shape (T,)
        Resolved from the parameters or the first demonstration (sklearn's way: defaults
        are resolved when data arrive).
    strategy_ : Strategy
        The fitted clone of ``strategy`` (after 2 demonstrations).

    Notes
    -----
    With fewer than two demonstrations no model can be fitted: the agent then asks at
    a uniformly random candidate (or context).
    """

    def __init__(
        self,
        strategy: Strategy,
        *,
        context_low: ArrayLike,
        context_high: ArrayLike,
        candidates: ArrayLike | None = None,
        n_evaluations: int = 100,
        columns: Sequence[str] | None = None,
        duration: float | None = None,
        n_samples: int | None = None,
        movement_low: ArrayLike | None = None,
        movement_high: ArrayLike | None = None,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        super().__init__(random_state=random_state)
        if not isinstance(strategy, Strategy):
            raise TypeError(f"strategy must be a Strategy, found {type(strategy).__name__}")
        self.strategy = strategy
        self.box = ContextBox(context_low, context_high, owner="ActiveProMPAgent")
        self.context_low, self.context_high = self.box.low, self.box.high
        self.candidates = (
            None
            if candidates is None
            else self.box.validate_many(candidates, name="candidates", min_rows=1, tolerance=1e-12)
        )
        self.n_evaluations = n_evaluations
        self.columns = None if columns is None else tuple(columns)
        self.duration = duration
        self.n_samples = n_samples
        self.movement_low = movement_low
        self.movement_high = movement_high

    def _validate_params(self) -> None:
        check_params(
            self,
            counts=("n_evaluations", "n_samples"),
            positive=("duration",),
            optional=("duration", "n_samples"),
        )
        if self.n_samples is not None and self.n_samples < 2:
            raise InvalidParameterError(
                f"ActiveProMPAgent: n_samples must be an integer >= 2, found {self.n_samples!r}"
            )

    # -------------------------------------------------------------- data
    @property
    def time(self) -> NDArray[np.float64]:
        """Sample times of the movements (s); known once the representation is resolved."""
        if not hasattr(self, "time_"):
            self._validate_params()
            if self.duration is None or self.n_samples is None:
                raise RuntimeError(
                    "ActiveProMPAgent's movement time is resolved from its first "
                    "demonstration; pass duration and n_samples to know it before"
                )
            return np.linspace(0.0, self.duration, self.n_samples)
        return self.time_

    def _representation(self, result: Result) -> tuple[tuple[str, ...], NDArray[np.float64]]:
        """The movement's columns and time: fixed already, or resolved from ``result``."""
        if hasattr(self, "time_"):
            return self.columns_, self.time_
        if self.columns is not None:
            columns = self.columns
        else:
            columns = result.trajectory.movement_columns or result.trajectory.columns
        stamps = result.trajectory.time
        duration = float(self.duration if self.duration is not None else stamps[-1] - stamps[0])
        n_samples = int(self.n_samples if self.n_samples is not None else stamps.size)
        return columns, np.linspace(0.0, duration, n_samples)

    @property
    def context_box(self) -> ContextBox:
        """The context box (demonstrations outside it are refused)."""
        return self.box

    @property
    def movement_columns(self) -> tuple[str, ...] | None:
        """``columns``, or the first demonstration's once resolved (None before)."""
        return getattr(self, "columns_", self.columns)

    def _check_result(self, result: Result) -> None:
        # The protocol checked the movement columns against the declared ones (or the
        # first demonstration's); the first demonstration fixes the representation
        # (undone with the rest of the call if the call fails).
        if result.modality is Modality.DEMONSTRATION and not hasattr(self, "time_"):
            columns, time = self._representation(result)
            if not result.trajectory.has(columns):
                raise ValueError(
                    f"a demonstration lacks the movement columns {columns}; "
                    f"it has {result.trajectory.columns}"
                )
            self.columns_, self.time_ = columns, time

    def demonstration_data(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Contexts (n, D^c) and resampled movements (n, T, D) of the demonstrations so far."""
        contexts, movements = [], []
        for result in self.results_:
            if result.modality is not Modality.DEMONSTRATION:
                continue
            movement = result.trajectory.select(self.columns_).resample(self.time_)
            contexts.append(result.context)
            movements.append(movement.values)
        n_context = self.box.dims
        n_columns = len(getattr(self, "columns_", ()))
        return (
            np.array(contexts, dtype=np.float64).reshape(-1, n_context),
            np.array(movements, dtype=np.float64).reshape(-1, len(self.time), n_columns),
        )

    # ----------------------------------------------------------- protocol
    def _learn(self, results: list[Result]) -> None:
        contexts, movements = self.demonstration_data()
        if len(contexts) >= 2:
            strategy = clone(self.strategy)
            if strategy.random_state is None:
                strategy.set_params(random_state=seed_from(self.random_state))
            costs = [r.task_cost for r in self.results_ if r.modality is Modality.DEMONSTRATION]
            self.strategy_ = strategy.fit(contexts, movements, costs=np.array(costs, dtype=float))

    @property
    def fitted(self) -> bool:
        """Whether a model has been fitted (2 demonstrations)."""
        return hasattr(self, "strategy_")

    def _propose(
        self,
    ) -> tuple[Modality, NDArray[np.float64], None, Mapping[str, Any]]:
        name = self.strategy.name
        uniform = self.strategy.uniform or not self.fitted
        score = None if uniform else self.strategy_.score
        method: Method
        if self.candidates is not None:
            method = "uniform" if uniform else "grid"
            found = maximise(
                score, method=method, rng=self.rng_, candidates=self._open_candidates()
            )
        else:
            method = "uniform" if uniform else "tpe"
            found = maximise(
                score,
                method=method,
                rng=self.rng_,
                space=SearchSpace.box(self.box),
                n_evaluations=int(self.n_evaluations),
            )
        info: dict[str, Any] = {"strategy": name, "search": method}
        if not uniform:
            info["score"] = found.score
        return Modality.DEMONSTRATION, found.point, None, info

    def _open_candidates(self) -> NDArray[np.float64]:
        assert self.candidates is not None
        asked = [q.context for q in self.pending] + [r.context for r in self.results_]
        if not asked:
            return self.candidates
        taken = np.array([a for a in asked if a is not None])
        distances = np.linalg.norm(self.candidates[:, None, :] - taken[None], axis=2)
        pool = self.candidates[distances.min(axis=1) > 1e-9]
        if len(pool) == 0:
            raise RuntimeError("every candidate context has been demonstrated already")
        return pool

    # ------------------------------------------------------------- predict
    def predict(self, context: ArrayLike, *, extrapolate: bool = False) -> Trajectory:
        """The strategy's model's movement at ``context`` (clipped to the movement bounds).

        ``context`` must lie in the context box unless ``extrapolate=True``.
        """
        if not self.fitted:
            raise RuntimeError(
                "ActiveProMPAgent needs at least 2 demonstrations before it can predict"
            )
        c = self._predict_context(context, extrapolate=extrapolate)
        values = self.strategy_.predict(c)
        if self.movement_low is not None or self.movement_high is not None:
            values = np.clip(values, self.movement_low, self.movement_high)
        return Trajectory(self.time_, values, self.columns_)
