"""The stopping rule: statistics a learner can watch, the rule, the regret."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_agents import ActiveProMPAgent, Result
from lfd_agents.experiments.stopping import (
    StoppingStatistics,
    choose_threshold,
    stop_at,
    stopping_outcomes,
    stopping_table,
)
from lfd_agents.learners.acquisitions import model_entropy
from lfd_agents.learners.active import make_strategy
from lfd_envs.records import Rollout

from ..learners.test_active import teacher

EVAL_AT = [0, 5, 10, 15, 20]


def test_stop_at_is_the_first_checkpoint_below_the_threshold_else_the_last() -> None:
    statistic = np.array([9.0] * 4 + [0.5] + [9.0] * 4 + [0.1] + [9.0] * 10)  # requests 1..20
    assert stop_at(statistic, 1.0, EVAL_AT) == 5  # statistic[4] is request 5
    assert stop_at(statistic, 0.2, EVAL_AT) == 10
    assert stop_at(statistic, 0.01, EVAL_AT) == 20
    assert stop_at(np.full(20, np.nan), 1.0, EVAL_AT) == 20  # NaN is never below
    with pytest.raises(ValueError, match="beyond the 3 recorded requests"):
        stop_at(np.zeros(3), 1.0, EVAL_AT)
    with pytest.raises(ValueError, match="a point >= 1"):
        stop_at(np.zeros(3), 1.0, [0])


def test_regret_is_the_cost_at_stop_minus_each_seeds_best_checkpoint() -> None:
    costs = np.array([[9.0, 3.0, 1.0, 2.0, 4.0], [9.0, 2.0, 5.0, 5.0, 5.0]])
    statistics = np.ones((2, 20))
    statistics[0, 9] = 0.0  # seed 0 stops at 10 (its best); seed 1 at 20
    stops, regret = stopping_outcomes(statistics, costs, EVAL_AT, 0.5)
    np.testing.assert_array_equal(stops, [10, 20])
    np.testing.assert_array_equal(regret, [0.0, 3.0])
    table = stopping_table(statistics, costs, EVAL_AT, 0.5)
    assert table["median_stop"] == 15.0 and table["median_regret"] == 1.5
    assert table["regret_at_last"] == pytest.approx(np.median([3.0, 3.0]))


def test_the_chosen_threshold_has_the_least_median_regret_of_a_brute_force_grid() -> None:
    rng = np.random.default_rng(0)
    statistics = np.abs(rng.normal(size=(10, 20))).cumsum(axis=1)[:, ::-1] / 10  # decreasing
    costs = rng.uniform(1, 5, (10, 5))
    chosen = choose_threshold(statistics, costs, EVAL_AT)
    best = stopping_table(statistics, costs, EVAL_AT, chosen)["median_regret"]
    for threshold in np.linspace(0, statistics.max() * 1.1, 400):
        assert best <= stopping_table(statistics, costs, EVAL_AT, threshold)["median_regret"]


def test_the_statistics_are_the_prediction_change_and_the_expected_entropy_reduction() -> None:
    grid = np.stack(np.meshgrid(*[np.linspace(0.05, 1.0, 6)] * 2, indexing="ij"), -1).reshape(-1, 2)
    agent = ActiveProMPAgent(
        make_strategy("active"),
        context_low=np.full(2, 0.05),
        context_high=np.ones(2),
        candidates=grid,
        columns=("tilt",),
        random_state=0,
    )
    watch = StoppingStatistics(grid)

    def answer(c: np.ndarray, query=None) -> Result:
        return Result(query, Rollout(c, teacher(c), 0.0))

    agent.add_results([answer(c) for c in grid[[0, 35, 5]]])
    watch.on_run_start(agent, None)  # type: ignore[arg-type]
    before = np.array([agent.predict(c).values for c in grid])
    model = agent.strategy_
    query = agent.ask()
    watch.on_query(agent, query)
    # By hand: refit with the prediction at the query, the mean entropy over the grid.
    contexts, movements = agent.demonstration_data()
    guess = model.predict(query.context)
    from sklearn.base import clone

    refit = clone(model).fit(
        np.vstack([contexts, query.context]), np.concatenate([movements, guess[None]])
    )
    expected = np.mean(model_entropy(model, grid)) - np.mean(model_entropy(refit, grid))
    agent.tell(answer(query.context, query))
    watch.on_result(agent, agent.results_[-1], None)  # type: ignore[arg-type]
    after = np.array([agent.predict(c).values for c in grid])
    record = watch.record()
    assert record["expected_reduction"] == [pytest.approx(expected)]
    rms = np.sqrt(np.mean((after - before) ** 2, axis=(1, 2)))
    assert record["movement_change"] == [pytest.approx(np.mean(rms))]
    assert record["movement_change"][0] > 0
