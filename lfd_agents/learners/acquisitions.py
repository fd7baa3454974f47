"""Acquisitions beside the thesis's maximum epistemic entropy, on any uncertain model.

Chapter 4 asks where the model's epistemic entropy is highest (Algorithm 5). Measured on
the liquid worlds, those requests sit on the faces of the context box, where many
contexts are infeasible and a demonstration says little. :class:`Acquisition` combines a
model strategy (:class:`~lfd_agents.learners.active.EpistemicEntropy` for the
BayesianProMP, by mode or mean, or :class:`~lfd_agents.learners.active.GPVariance`) with
one of these scores at a context ``c``:

``"uncertainty"``
    The model's entropy ``H(c)`` (nats): the epistemic entropy's lower bound (Eqs.
    4.12-4.14) for the BayesianProMP; the entropy ``D/2 log(2 pi e s^2(c))`` of the GP's
    predictive over the ``D`` trajectory values for the GP (one variance for all outputs).
``"density"``
    ``H(c) + beta log d(c)``, the information density of Settles and Craven (the thesis's
    Eq. 5.1, which adds ``beta p``, applied to chapter 4): ``d`` is a Gaussian kernel
    density of the test distribution's contexts (``contexts``, ``bandwidth`` in context
    units), so that a context far from where the skill is used counts less. In log form
    the weight is ``exp(H) d^beta``, an uncertainty volume times a density, whatever the
    entropy's offset.
``"lookahead"``
    The expected reduction of the mean entropy over ``contexts`` if ``c`` were
    demonstrated (Eqs. 5.2-5.3, the lookahead of Algorithm 8 applied to chapter 4): the
    model is refitted with the most probable demonstration at ``c`` (its prediction,
    the thesis's footnote II). Only the ``n_lookahead`` contexts of highest ``H`` of a call
    are refitted (the others score ``-inf``): a refit per context of a 400-point grid is
    too slow.
``"feasibility"``
    ``H(c) + log P(feasible | c)``: the probability that the teacher can satisfy ``c``,
    learnt from the teacher's own answers (a demonstration whose task cost, as the
    teacher gave it, is at most ``feasible_cost`` is a success): a kernel estimate with
    the ``bandwidth`` above and a uniform prior, ``(1 + sum_i k_i s_i) / (2 + sum_i k_i)``.
    No database flag is read.
``"random"``
    No score: the agent asks at a uniformly random context (as
    :class:`~lfd_agents.learners.active.RandomContext`, on any of the models).

The choices (``beta = 1``, a bandwidth of 0.1 context units, 8 lookahead refits, the
success threshold) are stated here before any run; the experiments of the chapter-4
study choose between the acquisitions on development seeds.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import logsumexp
from sklearn.base import clone

from lfd_agents._validation import check_fitted, check_params, seed_from
from lfd_agents.learners.active import (
    BayesianProMPStrategy,
    EpistemicEntropy,
    GPVariance,
    Strategy,
)

#: The scores an :class:`Acquisition` offers.
ACQUISITIONS = ("uncertainty", "density", "lookahead", "feasibility", "random")


def model_entropy(strategy: Strategy, contexts: NDArray[np.float64]) -> NDArray[np.float64]:
    """The fitted model strategy's entropy at contexts (m, D^c), nats, shape (m,).

    The BayesianProMP's epistemic entropy lower bound (any strategy on it), or the GP's
    Gaussian entropy of its ``D`` outputs, ``D / 2 log(2 pi e s^2)``.
    """
    if isinstance(strategy, BayesianProMPStrategy):  # EpistemicEntropy, RandomContext, ...
        check_fitted(strategy, "model_")
        return np.asarray(strategy.model_.epistemic_entropy(contexts), dtype=np.float64)
    if isinstance(strategy, GPVariance):
        variance = np.maximum(strategy.score(contexts), 1e-300)
        n_outputs = int(np.prod(strategy.shape_))
        return 0.5 * n_outputs * np.log(2 * np.pi * np.e * variance)
    raise TypeError(
        "an Acquisition needs an EpistemicEntropy or a GPVariance model, "
        f"found {type(strategy).__name__}"
    )


def kernel_log_density(
    points: NDArray[np.float64], centres: NDArray[np.float64], bandwidth: float
) -> NDArray[np.float64]:
    """Log of a Gaussian kernel density of ``centres`` (n, d) at ``points`` (m, d), (m,).

    ``(1/n) sum_i N(x; c_i, bandwidth^2 I)``, normalised (it integrates to 1 over R^d).
    """
    squared = np.sum((points[:, None, :] - centres[None, :, :]) ** 2, axis=2)
    d = centres.shape[1]
    log_kernel = -0.5 * squared / bandwidth**2 - 0.5 * d * np.log(2 * np.pi * bandwidth**2)
    return logsumexp(log_kernel, axis=1) - np.log(len(centres))


def feasible_probability(
    points: NDArray[np.float64],
    asked: NDArray[np.float64],
    success: NDArray[np.bool_],
    bandwidth: float,
) -> NDArray[np.float64]:
    """``P(feasible | c)`` at ``points`` (m, d) from answered contexts ``asked`` (n, d).

    The kernel-weighted share of successes with one success and one failure as a prior:
    ``(1 + sum_i k_i s_i) / (2 + sum_i k_i)``, ``k_i = exp(-|c - c_i|^2 / (2 bandwidth^2))``;
    1/2 far from every answer, shape (m,).
    """
    squared = np.sum((points[:, None, :] - asked[None, :, :]) ** 2, axis=2)
    kernel = np.exp(-0.5 * squared / bandwidth**2)
    return (1.0 + kernel @ success.astype(float)) / (2.0 + kernel.sum(axis=1))


class Acquisition(Strategy):
    """A model strategy with another acquisition score (the module docstring).

    Parameters
    ----------
    model : Strategy
        :class:`~lfd_agents.learners.active.EpistemicEntropy` (its ``model`` a
        :class:`~lfd_agents.BayesianProMP` predicting by mode or mean) or
        :class:`~lfd_agents.learners.active.GPVariance`; cloned at every fit.
    acquisition : {"uncertainty", "density", "lookahead", "feasibility", "random"}
    contexts : array-like of shape (m, D^c), optional
        The test distribution's contexts: the density's centres and the contexts the
        lookahead integrates over. Needed by "density" and "lookahead".
    beta : float, default 1.0
        Weight of the log density ("density").
    bandwidth : float, default 0.1
        Kernel width in context units ("density", "feasibility").
    n_lookahead : int, default 8
        Contexts refitted per call ("lookahead").
    feasible_cost : float, default 1.0
        A demonstration is a success when its task cost is at most this ("feasibility";
        in the task's cost unit: 1 unit of the liquid worlds, twice the oracle's
        tolerance).
    random_state : int, numpy Generator or None
        Seeds the model's fit.
    """

    def __init__(
        self,
        model: Strategy,
        acquisition: str = "uncertainty",
        *,
        contexts: ArrayLike | None = None,
        beta: float = 1.0,
        bandwidth: float = 0.1,
        n_lookahead: int = 8,
        feasible_cost: float = 1.0,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        self.model = model
        self.acquisition = acquisition
        self.contexts = contexts
        self.beta = beta
        self.bandwidth = bandwidth
        self.n_lookahead = n_lookahead
        self.feasible_cost = feasible_cost
        self.random_state = random_state

    @property
    def name(self) -> str:  # type: ignore[override]
        """``<model name>-<acquisition>``, e.g. ``"active-density"``."""
        return f"{self.model.name}-{self.acquisition}"

    @property
    def uniform(self) -> bool:  # type: ignore[override]
        """The "random" acquisition asks uniformly (the agent's own search)."""
        return self.acquisition == "random"

    def _check(self) -> NDArray[np.float64] | None:
        check_params(
            self,
            counts=("n_lookahead",),
            positive=("bandwidth",),
            nonnegative=("beta",),
        )
        if self.acquisition not in ACQUISITIONS:
            raise ValueError(
                f"Acquisition: acquisition must be one of {ACQUISITIONS}, "
                f"found {self.acquisition!r}"
            )
        if not isinstance(self.model, (EpistemicEntropy, GPVariance)):
            raise TypeError(
                "Acquisition: model must be an EpistemicEntropy or a GPVariance, "
                f"found {type(self.model).__name__}"
            )
        if self.contexts is None:
            if self.acquisition in ("density", "lookahead"):
                raise ValueError(
                    f"Acquisition: the {self.acquisition!r} acquisition needs contexts "
                    "(the test distribution's, shape (m, D^c))"
                )
            return None
        contexts = np.asarray(self.contexts, dtype=np.float64)
        if contexts.ndim != 2 or len(contexts) == 0 or not np.all(np.isfinite(contexts)):
            raise ValueError(
                f"Acquisition: contexts must be a finite (m, D^c) array, found shape "
                f"{contexts.shape}"
            )
        return contexts

    def _fit_model(self, C: NDArray[np.float64], Y: NDArray[np.float64]) -> Strategy:
        model = clone(self.model)
        return model.set_params(random_state=self.seed_).fit(C, Y)

    def fit(
        self, C: NDArray[np.float64], Y: NDArray[np.float64], costs: ArrayLike | None = None
    ) -> Acquisition:
        """Fit the model; keep the data the acquisition reads (the teacher's costs)."""
        self.contexts_ = self._check()
        self.seed_ = seed_from(self.random_state)
        self.model_ = self._fit_model(C, Y)
        self.C_, self.Y_ = np.asarray(C, dtype=np.float64), np.asarray(Y, dtype=np.float64)
        if self.acquisition == "feasibility":
            if costs is None:
                raise ValueError(
                    "Acquisition: the 'feasibility' acquisition needs the teacher's costs "
                    "(fit(C, Y, costs=...))"
                )
            found = np.asarray(costs, dtype=np.float64)
            if found.shape != (len(self.C_),):
                raise ValueError(f"costs has shape {found.shape}, expected ({len(self.C_)},)")
            self.success_ = ~(found > self.feasible_cost)  # NaN: no evidence of failure
        return self

    def predict(self, context: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        check_fitted(self, "model_")
        return self.model_.predict(context)

    def score(self, contexts: NDArray[np.float64]) -> NDArray[np.float64]:  # noqa: D102
        check_fitted(self, "model_")
        points = np.atleast_2d(np.asarray(contexts, dtype=np.float64))
        if self.acquisition == "random":
            return np.zeros(len(points))
        entropy = model_entropy(self.model_, points)
        if self.acquisition == "uncertainty":
            return entropy
        if self.acquisition == "density":
            assert self.contexts_ is not None
            log_density = kernel_log_density(points, self.contexts_, float(self.bandwidth))
            return entropy + float(self.beta) * log_density
        if self.acquisition == "feasibility":
            probability = feasible_probability(points, self.C_, self.success_, self.bandwidth)
            return entropy + np.log(probability)
        return self._lookahead(points, entropy)

    def expected_entropy(self, model: Strategy) -> float:
        """The mean entropy of a fitted ``model`` over :attr:`contexts` (Eq. 5.2)."""
        assert self.contexts_ is not None
        return float(np.mean(model_entropy(model, self.contexts_)))

    def _lookahead(
        self, points: NDArray[np.float64], entropy: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """Expected entropy reduction (Eq. 5.3) at the ``n_lookahead`` most uncertain points."""
        out = np.full(len(points), -np.inf)
        before = self.expected_entropy(self.model_)
        for k in np.argsort(-entropy, kind="stable")[: int(self.n_lookahead)]:
            guess = self.model_.predict(points[k])
            refit = self._fit_model(
                np.vstack([self.C_, points[k][None]]), np.concatenate([self.Y_, guess[None]])
            )
            out[k] = before - self.expected_entropy(refit)
        return out
