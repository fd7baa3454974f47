"""When to stop asking (thesis 6.1.2, beyond it): statistics a learner can watch, and a rule.

A stopping rule may only read what the learner has: its own models. Two statistics are
recorded along a run by :class:`StoppingStatistics` (a
:class:`~lfd_agents.core.runner.RunCallback`):

``movement_change[n]``
    After the ``n``-th request (n = 1 .. requests): the mean over the watched contexts of
    the RMS difference between the movement the learner predicts now and the one it
    predicted before that demonstration (movement units). Any agent with ``predict``.
``expected_reduction[n]``
    Before the ``n``-th request: the reduction of the mean epistemic entropy over the
    watched contexts that the model expects from the request it chose (Eq. 5.3 with the
    most probable demonstration, the lookahead of
    :class:`~lfd_agents.learners.acquisitions.Acquisition`); NaN for a learner whose model
    has no entropy (Conkey19, chapter 5's skill agents).

:func:`stop_at` applies a threshold at the experiment's evaluation points (the rule is
checked every few requests, where the cost is known); :func:`choose_threshold` picks it
on development seeds by the median regret against each seed's best stopping point, and
:func:`stopping_table` reports demonstrations at stop and regret.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from sklearn.base import clone

from lfd_agents.core.history import History
from lfd_agents.core.protocol import Agent, Query, Result
from lfd_agents.core.runner import RunCallback
from lfd_agents.learners.acquisitions import Acquisition, model_entropy
from lfd_agents.learners.active import (
    ActiveProMPAgent,
    BayesianProMPStrategy,
    GPVariance,
    Strategy,
)

#: The statistics :class:`StoppingStatistics` records.
STATISTICS = ("movement_change", "expected_reduction")


def _model(agent: Agent) -> Strategy | None:
    """The agent's fitted model strategy with an entropy (None without one)."""
    strategy = getattr(agent, "strategy_", None)
    if isinstance(strategy, Acquisition):
        strategy = strategy.model_
    if isinstance(strategy, BayesianProMPStrategy | GPVariance):
        return strategy
    return None


class StoppingStatistics(RunCallback):
    """Records the stopping statistics of a run (module docstring) at ``contexts`` (m, D^c)."""

    def __init__(self, contexts: NDArray[np.float64]) -> None:
        self.contexts = np.asarray(contexts, dtype=np.float64)
        self.movement_change: list[float] = []
        self.expected_reduction: list[float] = []
        self._previous: NDArray[np.float64] | None = None

    def _predictions(self, agent: Agent) -> NDArray[np.float64]:
        return np.array([agent.predict(c).values for c in self.contexts])

    def on_run_start(self, agent: Agent, history: History) -> None:  # noqa: D102
        self._previous = self._predictions(agent)

    def on_query(self, agent: Agent, query: Query) -> None:  # noqa: D102
        model = _model(agent)
        if model is None or query.context is None or not isinstance(agent, ActiveProMPAgent):
            self.expected_reduction.append(float("nan"))
            return
        contexts, movements = agent.demonstration_data()
        before = float(np.mean(model_entropy(model, self.contexts)))
        guess = model.predict(np.asarray(query.context))
        refit = clone(model).fit(
            np.vstack([contexts, query.context]), np.concatenate([movements, guess[None]])
        )
        self.expected_reduction.append(before - float(np.mean(model_entropy(refit, self.contexts))))

    def on_result(self, agent: Agent, result: Result, history: History) -> bool:  # noqa: D102
        now = self._predictions(agent)
        assert self._previous is not None
        rms = np.sqrt(np.mean((now - self._previous) ** 2, axis=tuple(range(1, now.ndim))))
        self.movement_change.append(float(np.mean(rms)))
        self._previous = now
        return True

    def record(self) -> dict[str, list[float]]:
        """The statistics, one value per request."""
        return {
            "movement_change": list(self.movement_change),
            "expected_reduction": list(self.expected_reduction),
        }


def stop_at(statistic: Sequence[float], threshold: float, checkpoints: Sequence[int]) -> int:
    """The first checkpoint ``n >= 1`` whose statistic (after request ``n``) is below ``threshold``.

    ``statistic[n - 1]`` belongs to request ``n``; the last checkpoint when none is below
    (a NaN never is).
    """
    points = [int(n) for n in checkpoints if n >= 1]
    if not points:
        raise ValueError(f"checkpoints must include a point >= 1, found {list(checkpoints)}")
    values = np.asarray(statistic, dtype=np.float64)
    for n in points:
        if n > len(values):
            raise ValueError(f"checkpoint {n} is beyond the {len(values)} recorded requests")
        if values[n - 1] < threshold:
            return n
    return points[-1]


def stopping_outcomes(
    statistics: NDArray[np.float64],
    costs: NDArray[np.float64],
    eval_at: Sequence[int],
    threshold: float,
) -> tuple[NDArray[np.intp], NDArray[np.float64]]:
    """Per seed: demonstrations at stop and regret against its best checkpoint.

    ``statistics`` (seeds, requests), ``costs`` (seeds, len(eval_at)) the test cost at each
    evaluation point; the regret is ``cost at stop - min over the checkpoints >= 1``.
    """
    points = [n for n in eval_at if n >= 1]
    columns = [list(eval_at).index(n) for n in points]
    stops = np.array([stop_at(row, threshold, points) for row in statistics])
    at_stop = np.array([cost[list(eval_at).index(n)] for cost, n in zip(costs, stops, strict=True)])
    best = np.min(costs[:, columns], axis=1)
    return stops, at_stop - best


def choose_threshold(
    statistics: NDArray[np.float64], costs: NDArray[np.float64], eval_at: Sequence[int]
) -> float:
    """The threshold of least median regret on (development) seeds; ties: the earlier stop.

    Candidates: every finite recorded value (a threshold just above it) and 0 (never stop
    early).
    """
    values = np.unique(statistics[np.isfinite(statistics)])
    candidates = np.concatenate([[0.0], np.nextafter(values, np.inf)])
    best: tuple[float, float, float] | None = None
    for threshold in candidates:
        stops, regret = stopping_outcomes(statistics, costs, eval_at, float(threshold))
        key = (float(np.median(regret)), float(np.mean(stops)), float(threshold))
        if best is None or key[:2] < best[:2]:
            best = key
    assert best is not None
    return best[2]


def stopping_table(
    statistics: NDArray[np.float64],
    costs: NDArray[np.float64],
    eval_at: Sequence[int],
    threshold: float,
) -> dict[str, Any]:
    """Median demonstrations at stop, median and quartiles of the regret, at ``threshold``."""
    stops, regret = stopping_outcomes(statistics, costs, eval_at, threshold)
    return {
        "threshold": float(threshold),
        "median_stop": float(np.median(stops)),
        "stops": stops.tolist(),
        "median_regret": float(np.median(regret)),
        "q25_regret": float(np.percentile(regret, 25)),
        "q75_regret": float(np.percentile(regret, 75)),
        "regret_at_last": float(np.median(stopping_outcomes(statistics, costs, eval_at, 0.0)[1])),
    }
