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

The search is over a finite candidate set (the database contexts in 1D and 2D, as in
the thesis) or, without candidates, hyperopt's TPE over the context box (thesis 3D:
100 evaluations). Candidates already demonstrated are not proposed again (a database
would answer with the same demonstration).
"""

from __future__ import annotations

import abc
from collections.abc import Mapping, Sequence
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import clone
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel

from lfd_agents._validation import check_fitted, seed_from
from lfd_agents.basis import ridge_weights
from lfd_agents.bayesian_promp import BayesianProMP, evenly_spread_rbf_basis
from lfd_agents.mixtures import condition_gaussian_mixture, gmm_log_pdf
from lfd_agents.protocol import BaseAgent, Modality, Result
from lfd_envs.records import Trajectory

# ------------------------------------------------------------------ strategies


class Strategy(abc.ABC):
    """A model of context -> trajectory and a score of where to ask next (higher = ask)."""

    #: Short name used in query info, histories and figures.
    name: ClassVar[str]
    #: True for strategies that ignore the score and pick uniformly.
    uniform: ClassVar[bool] = False

    @abc.abstractmethod
    def fit(self, C: NDArray[np.float64], Y: NDArray[np.float64], seed: int | None) -> None:
        """Learn from contexts (n, D^c) and trajectories (n, T, D)."""

    @abc.abstractmethod
    def predict(self, context: NDArray[np.float64]) -> NDArray[np.float64]:
        """The trajectory (T, D) at one context (D^c,)."""

    @abc.abstractmethod
    def score(self, contexts: NDArray[np.float64]) -> NDArray[np.float64]:
        """Acquisition value at contexts (m, D^c), shape (m,)."""


class _BayesianProMPStrategy(Strategy):
    """Strategies whose model is a :class:`BayesianProMP`."""

    def __init__(self, model: BayesianProMP | None = None) -> None:
        self.model = BayesianProMP() if model is None else model

    def fit(self, C: NDArray[np.float64], Y: NDArray[np.float64], seed: int | None) -> None:  # noqa: D102
        self.model_ = clone(self.model).set_params(random_state=seed).fit(C, Y)

    def predict(self, context: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        check_fitted(self, "model_")
        return self.model_.predict(context)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(model={self.model!r})"


class EpistemicEntropy(_BayesianProMPStrategy):
    """Ask where the entropy of the epistemic uncertainty is highest (Algorithm 5)."""

    name = "active"

    def score(self, contexts: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        check_fitted(self, "model_")
        return self.model_.epistemic_entropy(contexts)


class RandomContext(_BayesianProMPStrategy):
    """Ask at a uniformly random context; the same BayesianProMP model."""

    name = "random"
    uniform = True

    def score(self, contexts: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        return np.zeros(len(contexts))


class MinLikelihood(_BayesianProMPStrategy):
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
        self, *, length_scale: float = 1.0, output_variance: float = 0.01, noise: float = 1e-4
    ) -> None:
        self.length_scale = length_scale
        self.output_variance = output_variance
        self.noise = noise

    def fit(self, C: NDArray[np.float64], Y: NDArray[np.float64], seed: int | None) -> None:  # noqa: D102
        kernel = ConstantKernel(self.output_variance, "fixed") * RBF(self.length_scale, "fixed")
        self.shape_ = Y.shape[1:]
        self.gp_ = GaussianProcessRegressor(kernel, alpha=self.noise, optimizer=None).fit(
            C, Y.reshape(len(Y), -1)
        )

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

    def __repr__(self) -> str:
        return (
            f"GPVariance(length_scale={self.length_scale}, "
            f"output_variance={self.output_variance}, noise={self.noise})"
        )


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
    ) -> None:
        self.beta = beta
        self.n_basis = n_basis
        self.context_prior_std = context_prior_std
        self.weight_prior_std = weight_prior_std
        self.ridge = ridge

    def fit(self, C: NDArray[np.float64], Y: NDArray[np.float64], seed: int | None) -> None:
        """Replay the demonstrations in order through the incremental updates."""
        n, T, D = Y.shape
        self.n_context_, self.shape_ = C.shape[1], (T, D)
        self.basis_ = evenly_spread_rbf_basis(T, self.n_basis)
        joint = np.hstack([C, ridge_weights(self.basis_, Y, self.ridge)])
        prior = np.diag(
            np.concatenate(
                [
                    np.full(self.n_context_, self.context_prior_std**2),
                    np.full(joint.shape[1] - self.n_context_, self.weight_prior_std**2),
                ]
            )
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
        w = block[int(np.argmax(density))]
        T, D = self.shape_
        return (w.reshape(D, self.n_basis) @ self.basis_.T).T

    def score(self, contexts: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        check_fitted(self, "means_")
        return self._context_distances(contexts, list(self.means_), list(self.covariances_)).min(
            axis=1
        )

    def __repr__(self) -> str:
        return f"Conkey19(beta={self.beta})"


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
        Model and acquisition score (see the module docstring).
    context_low, context_high : array-like of shape (D^c,)
        The context box.
    candidates : array-like of shape (n, D^c), optional
        Contexts to choose from (grid search). Without them, TPE searches the box.
    n_evaluations : int, default 100
        TPE evaluations per request (thesis 3D: 100).
    columns : sequence of str, default ("tilt",)
        Recorded columns that make up the movement.
    duration : float, default 6.0
        Movement duration (s): demonstrations are resampled on ``[0, duration]``.
    n_samples : int, default 100
        Samples per movement ``T`` (linear interpolation, thesis 4.6.1).
    movement_low, movement_high : array-like of shape (D,), optional
        Predictions are clipped to these bounds (e.g. the tilt range of a task).
    random_state : int, numpy Generator or None
        Seeds random choices, TPE and the models.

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
        columns: Sequence[str] = ("tilt",),
        duration: float = 6.0,
        n_samples: int = 100,
        movement_low: ArrayLike | None = None,
        movement_high: ArrayLike | None = None,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        super().__init__(random_state=random_state)
        if not isinstance(strategy, Strategy):
            raise TypeError(f"strategy must be a Strategy, found {type(strategy).__name__}")
        self.strategy = strategy
        self.context_low = np.atleast_1d(np.asarray(context_low, dtype=np.float64))
        self.context_high = np.atleast_1d(np.asarray(context_high, dtype=np.float64))
        if self.context_low.shape != self.context_high.shape or np.any(
            ~(self.context_low < self.context_high)
        ):
            raise ValueError(
                f"context_low {self.context_low} must be below context_high {self.context_high}"
            )
        self.candidates = None if candidates is None else self._contexts(candidates, "candidates")
        if int(n_evaluations) < 1:
            raise ValueError(f"n_evaluations must be >= 1, found {n_evaluations}")
        self.n_evaluations = int(n_evaluations)
        self.columns = tuple(columns)
        if not duration > 0 or int(n_samples) < 2:
            raise ValueError(f"need duration > 0 and n_samples >= 2, found {duration}, {n_samples}")
        self.duration = float(duration)
        self.n_samples = int(n_samples)
        self.movement_low = movement_low
        self.movement_high = movement_high

    # -------------------------------------------------------------- data
    @property
    def time(self) -> NDArray[np.float64]:
        """Sample times of the movements (s)."""
        return np.linspace(0.0, self.duration, self.n_samples)

    def _contexts(self, value: ArrayLike, name: str) -> NDArray[np.float64]:
        array = np.asarray(value, dtype=np.float64)
        n_context = self.context_low.size
        if array.ndim == 1 and n_context == 1:
            array = array[:, None]
        if array.ndim != 2 or array.shape[1] != n_context or len(array) == 0:
            raise ValueError(f"{name} has shape {np.shape(value)}, expected (n >= 1, {n_context})")
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{name} contains NaN or inf")
        outside = np.any(
            (array < self.context_low - 1e-12) | (array > self.context_high + 1e-12), axis=1
        )
        if np.any(outside):
            raise ValueError(
                f"{name} has {int(outside.sum())} rows outside the context box "
                f"[{self.context_low.tolist()}, {self.context_high.tolist()}]"
            )
        return array

    def _check_result(self, result: Result) -> None:
        if result.modality is Modality.DEMONSTRATION and not result.trajectory.has(self.columns):
            raise ValueError(
                f"a demonstration lacks the movement columns {self.columns}; "
                f"it has {result.trajectory.columns}"
            )
        if result.context.shape != self.context_low.shape:
            raise ValueError(
                f"a result has context shape {result.context.shape}, expected "
                f"{self.context_low.shape}"
            )

    def demonstration_data(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Contexts (n, D^c) and resampled movements (n, T, D) of the demonstrations so far."""
        contexts, movements = [], []
        for result in self.results_:
            if result.modality is not Modality.DEMONSTRATION:
                continue
            movement = result.trajectory.select(self.columns).resample(self.time)
            contexts.append(result.context)
            movements.append(movement.values)
        n_context = self.context_low.size
        return (
            np.array(contexts, dtype=np.float64).reshape(-1, n_context),
            np.array(movements, dtype=np.float64).reshape(-1, self.n_samples, len(self.columns)),
        )

    # ----------------------------------------------------------- protocol
    def _learn(self, results: list[Result]) -> None:
        contexts, movements = self.demonstration_data()
        if len(contexts) >= 2:
            self.strategy.fit(contexts, movements, seed_from(self.random_state))
            self.fitted_ = True

    def _propose(
        self,
    ) -> tuple[Modality, NDArray[np.float64], None, Mapping[str, Any]]:
        name = self.strategy.name
        fitted = getattr(self, "fitted_", False)
        uniform = self.strategy.uniform or not fitted
        if self.candidates is not None:
            pool = self._open_candidates()
            if uniform:
                context = pool[int(self.rng_.integers(len(pool)))]
                return (
                    Modality.DEMONSTRATION,
                    context,
                    None,
                    {"strategy": name, "search": "uniform"},
                )
            scores = self.strategy.score(pool)
            best = int(np.argmax(scores))
            info = {"strategy": name, "search": "grid", "score": float(scores[best])}
            return Modality.DEMONSTRATION, pool[best], None, info
        if uniform:
            context = self.rng_.uniform(self.context_low, self.context_high)
            return Modality.DEMONSTRATION, context, None, {"strategy": name, "search": "uniform"}
        context, score = self._tpe()
        info = {"strategy": name, "search": "tpe", "score": score}
        return Modality.DEMONSTRATION, context, None, info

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

    def _tpe(self) -> tuple[NDArray[np.float64], float]:
        from hyperopt import STATUS_OK, Trials, fmin, hp, tpe

        names = [f"c{i}" for i in range(self.context_low.size)]
        space = [
            hp.uniform(n, lo, hi)
            for n, lo, hi in zip(names, self.context_low, self.context_high, strict=True)
        ]

        def loss(values: Sequence[float]) -> dict[str, Any]:
            score = float(self.strategy.score(np.asarray(values, dtype=np.float64)[None])[0])
            return {"loss": -score, "status": STATUS_OK}

        trials = Trials()
        best = fmin(
            loss,
            space,
            algo=tpe.suggest,
            max_evals=self.n_evaluations,
            trials=trials,
            rstate=np.random.default_rng(int(self.rng_.integers(2**31 - 1))),
            show_progressbar=False,
        )
        context = np.array([best[n] for n in names], dtype=np.float64)
        return context, -float(trials.best_trial["result"]["loss"])

    # ------------------------------------------------------------- predict
    def predict(self, context: ArrayLike) -> Trajectory:
        """The strategy's model's movement at ``context`` (clipped to the movement bounds)."""
        if not getattr(self, "fitted_", False):
            raise RuntimeError(
                "ActiveProMPAgent needs at least 2 demonstrations before it can predict"
            )
        c = np.atleast_1d(np.asarray(context, dtype=np.float64))
        if c.shape != self.context_low.shape or not np.all(np.isfinite(c)):
            raise ValueError(
                f"context must be {self.context_low.size} finite values, found {context!r}"
            )
        values = self.strategy.predict(c)
        if self.movement_low is not None or self.movement_high is not None:
            values = np.clip(values, self.movement_low, self.movement_high)
        return Trajectory(self.time, values, self.columns)
