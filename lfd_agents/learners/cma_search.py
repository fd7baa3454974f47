"""CMA-ES baselines on the episodic action of :class:`~lfd_agents.learners.rl.EpisodicEnv`.

Black-box search over the same ProMP weights as the episodic PPO (``weights = mean +
scale * action``, ``action = 0`` the demonstrations' mean movement), with the ``cma``
package (the ``rl`` extra), in two forms:

* :class:`ContextualCMA`, a contextual policy: the action is linear in features of the
  context, ``action(c) = clip(Theta phi(c), -1, 1)`` with ``phi(c) = [1, u(c)]`` and
  ``u(c)`` the context mapped affinely from its box onto ``[-1, 1]`` (so ``Theta``'s
  first column is the action at the box's centre and ``Theta = 0`` is the
  demonstrations' mean at every context). Each candidate ``Theta`` is scored by its mean
  cost over ``contexts_per_generation`` contexts drawn from the task's context
  distribution per generation, the same contexts for the whole population (common random
  numbers: the ranking compares candidates, not contexts). Its dimension is ``(d + 1)``
  times the action's, so it uses separable CMA-ES (a diagonal covariance,
  ``CMA_diagonal``), whose learning rates suit a budget of tens of generations in
  hundreds of dimensions; full covariance learning needs of the order of ``n^2``
  evaluations.
* :class:`PerContextCMA`, one CMA-ES per test context on its own action, stepped in
  lockstep so that the candidates of every context run in one batched evaluation: an
  upper bound of what search can do at those contexts (no generalisation asked), its
  rollouts summed over the contexts.

Both start from ``action = 0`` with step size ``sigma0`` (in action units: one unit is
``spread`` standard deviations of the demonstrations' weights, so with ``spread = 2``,
``sigma0 = 0.5`` explores about one standard deviation of the demonstrations). When
CMA-ES stops before the budget (its own criteria: ``tolfun``, ``tolx``, a flat fitness,
...), it restarts IPOP-style: the population doubles and the search starts again from the
best solution found so far with ``sigma0``. Neither object holds an environment: the
caller's ``evaluate(actions, contexts) -> costs`` runs the rollouts (batched through
:func:`lfd_envs.execution.evaluate_movements`), so the search state pickles for checkpoints.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.context_box import ContextBox
from lfd_envs.validation import check_int

#: ``evaluate(actions (n, n_action), contexts (n, d)) -> costs (n,)``: one rollout each.
Evaluate = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]


class _Normal:
    """Standard normal samples ``randn(lam, n)`` from a generator of its own (picklable)."""

    def __init__(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)

    def __call__(self, *shape: int) -> NDArray[np.float64]:
        return self.rng.standard_normal(shape)


def _strategy(x0: NDArray[np.float64], sigma0: float, seed: int, **options: Any) -> Any:
    """A ``cma.CMAEvolutionStrategy`` that samples from its own generator.

    cma draws from NumPy's global generator by default and seeds it when a strategy is
    made: the samples would depend on whatever else uses it, and making a strategy would
    reseed everyone's. Here its ``randn`` option is a generator of its own (seeded
    ``seed``, saved in checkpoints with the strategy) and the global state is restored.
    """
    import cma

    state = np.random.get_state()
    try:
        settings = {"seed": int(seed) + 1, "verbose": -9, "randn": _Normal(int(seed)), **options}
        return cma.CMAEvolutionStrategy(x0, sigma0, settings)
    finally:
        np.random.set_state(state)


def _check_sigma(sigma0: float) -> float:
    if not (np.isfinite(sigma0) and sigma0 > 0):
        raise ValueError(f"sigma0 must be a positive number, found {sigma0!r}")
    return float(sigma0)


class _Restarting:
    """One CMA-ES with IPOP restarts from the best solution so far (see the module)."""

    def __init__(self, x0: NDArray[np.float64], sigma0: float, seed: int, **options: Any):
        self.sigma0, self.seed, self.options = sigma0, seed, options
        self.es = _strategy(x0, sigma0, seed, **options)
        self.restarts = 0
        self.best_x, self.best_f = np.array(x0, dtype=np.float64), np.inf

    def ask(self) -> NDArray[np.float64]:
        if self.es.stop():
            self.restarts += 1
            popsize = 2 * int(self.es.popsize)
            self.es = _strategy(
                self.best_x,
                self.sigma0,
                self.seed + 7919 * self.restarts,
                **{**self.options, "popsize": popsize},
            )
        return np.array(self.es.ask(), dtype=np.float64)

    def tell(self, x: NDArray[np.float64], f: NDArray[np.float64]) -> None:
        self.es.tell(list(x), list(map(float, f)))
        k = int(np.argmin(f))
        if f[k] < self.best_f:
            self.best_x, self.best_f = np.array(x[k]), float(f[k])

    @property
    def mean(self) -> NDArray[np.float64]:
        """The search distribution's mean (what the search would execute now)."""
        return np.array(self.es.mean, dtype=np.float64)


class ContextualCMA:
    """Separable CMA-ES on a policy linear in context features (see the module docstring).

    Parameters
    ----------
    n_action : int
        The episodic action's size.
    box : ContextBox
        The task's context box (the features' affine map).
    sigma0 : float
        Initial step size, in action units.
    contexts_per_generation : int, default 4
        Contexts each candidate is scored on per generation.
    seed : int, default 0
        Seeds CMA-ES's sampling.
    popsize : int, optional
        Population of the first run (cma's default ``4 + 3 ln n`` otherwise).
    """

    def __init__(
        self,
        n_action: int,
        box: ContextBox,
        sigma0: float,
        *,
        contexts_per_generation: int = 4,
        seed: int = 0,
        popsize: int | None = None,
    ) -> None:
        self.n_action = check_int(n_action, name="n_action", minimum=1)
        self.box = box
        self.contexts_per_generation = check_int(
            contexts_per_generation, name="contexts_per_generation", minimum=1
        )
        self.n_features = box.dims + 1
        options: dict[str, Any] = {"CMA_diagonal": True}
        if popsize is not None:
            options["popsize"] = check_int(popsize, name="popsize", minimum=2)
        x0 = np.zeros(self.n_action * self.n_features)
        self.search = _Restarting(x0, _check_sigma(sigma0), int(seed), **options)
        self.rollouts = 0
        self.generations = 0

    def features(self, contexts: ArrayLike) -> NDArray[np.float64]:
        """``phi(c) = [1, u(c)]`` per context, shape (n, d + 1)."""
        c = np.atleast_2d(np.asarray(contexts, dtype=np.float64))
        if c.shape[1] != self.box.dims:
            raise ValueError(f"contexts must have {self.box.dims} columns, found {c.shape}")
        return np.hstack([np.ones((len(c), 1)), self.box.to_unit(c)])

    def actions(self, theta: ArrayLike, contexts: ArrayLike) -> NDArray[np.float64]:
        """The policy ``theta``'s actions at ``contexts``, shape (n, n_action), in [-1, 1]."""
        matrix = np.asarray(theta, dtype=np.float64).reshape(self.n_action, self.n_features)
        return np.clip(self.features(contexts) @ matrix.T, -1.0, 1.0)

    def generation(
        self, evaluate: Evaluate, contexts: NDArray[np.float64]
    ) -> tuple[int, NDArray[np.float64]]:
        """One generation scored on ``contexts`` (m, d); returns its rollouts and fitnesses."""
        contexts = np.atleast_2d(np.asarray(contexts, dtype=np.float64))
        thetas = self.search.ask()
        actions = np.concatenate([self.actions(theta, contexts) for theta in thetas])
        costs = np.asarray(evaluate(actions, np.tile(contexts, (len(thetas), 1))))
        fitness = costs.reshape(len(thetas), len(contexts)).mean(axis=1)
        self.search.tell(thetas, fitness)
        self.rollouts += costs.size
        self.generations += 1
        return costs.size, fitness

    def mean_actions(self, contexts: ArrayLike) -> NDArray[np.float64]:
        """The actions of the search distribution's mean policy at ``contexts``."""
        return self.actions(self.search.mean, contexts)

    @property
    def restarts(self) -> int:
        """Restarts so far."""
        return self.search.restarts


class PerContextCMA:
    """One full CMA-ES per context, stepped in lockstep (see the module docstring).

    Parameters
    ----------
    n_action : int
        The episodic action's size.
    contexts : array-like of shape (n, d)
        The contexts searched (the test contexts).
    sigma0 : float
        Initial step size, in action units.
    budget_per_context : int
        Rollouts per context; a context's search stops at its first generation that
        reaches it (the last generation is not cut).
    seed : int, default 0
        Context ``k``'s search is seeded ``seed * 1000 + k``.
    popsize : int, optional
        Population of every context's first run (cma's default ``4 + 3 ln n`` otherwise).
    """

    def __init__(
        self,
        n_action: int,
        contexts: ArrayLike,
        sigma0: float,
        budget_per_context: int,
        *,
        seed: int = 0,
        popsize: int | None = None,
    ) -> None:
        self.n_action = check_int(n_action, name="n_action", minimum=1)
        self.contexts = np.atleast_2d(np.asarray(contexts, dtype=np.float64))
        self.budget_per_context = check_int(
            budget_per_context, name="budget_per_context", minimum=1
        )
        sigma = _check_sigma(sigma0)
        options = (
            {} if popsize is None else {"popsize": check_int(popsize, name="popsize", minimum=2)}
        )
        x0 = np.zeros(self.n_action)
        self.searches = [
            _Restarting(x0, sigma, int(seed) * 1000 + k, **options)
            for k in range(len(self.contexts))
        ]
        self.spent = np.zeros(len(self.contexts), dtype=np.int64)

    @property
    def rollouts(self) -> int:
        """Rollouts so far, summed over the contexts."""
        return int(self.spent.sum())

    @property
    def done(self) -> bool:
        """Whether every context's search has its budget."""
        return bool(np.all(self.spent >= self.budget_per_context))

    def generation(self, evaluate: Evaluate) -> int:
        """One generation of every context with budget left (one evaluation); its rollouts."""
        active = np.flatnonzero(self.spent < self.budget_per_context)
        asked = [self.searches[k].ask() for k in active]
        actions = np.concatenate(asked)
        contexts = np.concatenate(
            [
                np.repeat(self.contexts[k : k + 1], len(x), axis=0)
                for k, x in zip(active, asked, strict=True)
            ]
        )
        costs = np.asarray(evaluate(np.clip(actions, -1.0, 1.0), contexts))
        first = 0
        for k, x in zip(active, asked, strict=True):
            self.searches[k].tell(x, costs[first : first + len(x)])
            self.spent[k] += len(x)
            first += len(x)
        return int(costs.size)

    def mean_actions(self) -> NDArray[np.float64]:
        """Every context's search mean, shape (n, n_action), in [-1, 1]."""
        return np.clip(np.array([s.mean for s in self.searches]), -1.0, 1.0)

    @property
    def restarts(self) -> int:
        """Restarts so far, summed over the contexts."""
        return sum(s.restarts for s in self.searches)


__all__ = ["ContextualCMA", "Evaluate", "PerContextCMA"]
