"""ActiveProMPAgent and its strategies on the ask/tell protocol (thesis Algorithm 5)."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_agents import ActiveProMPAgent, Result
from lfd_agents.learners.active import STRATEGIES, Conkey19, GPVariance, make_strategy
from lfd_envs.domains.pouring import PouringDatabase
from lfd_envs.oracle import DatabaseOracle
from lfd_envs.records import Rollout, Trajectory

TIME = np.linspace(0.0, 6.0, 100)


def teacher(context: np.ndarray) -> Trajectory:
    """A smooth context -> tilt map standing in for the pouring teacher (2-D contexts)."""
    c = np.atleast_1d(context)
    peak = 2.4 - 0.6 * c[0] + 0.3 * c[-1]
    tilt = peak * np.sin(np.pi * TIME / 6.0) ** 2
    return Trajectory(TIME, tilt[:, None], ("tilt",))


def demo(context: np.ndarray, query=None) -> Result:
    return Result(query, Rollout(context, teacher(context), 0.0))


def agent_for(name: str, dims: int = 2, candidates: bool = True, seed: int = 0) -> ActiveProMPAgent:
    axis = np.linspace(0.05, 1.0, 8)
    grid = np.stack(np.meshgrid(*([axis] * dims), indexing="ij"), -1).reshape(-1, dims)
    return ActiveProMPAgent(
        make_strategy(name),
        context_low=np.full(dims, 0.05),
        context_high=np.ones(dims),
        candidates=grid if candidates else None,
        n_evaluations=15,
        columns=("tilt",),
        random_state=seed,
    )


def run_requests(agent: ActiveProMPAgent, initial: np.ndarray, n: int) -> np.ndarray:
    agent.add_results([demo(c) for c in initial])
    asked = []
    for _ in range(n):
        query = agent.ask()
        asked.append(query.context)
        agent.tell(demo(query.context, query))
    return np.array(asked)


@pytest.mark.parametrize("name", sorted(STRATEGIES))
@pytest.mark.parametrize("candidates", [True, False])
def test_strategies_stay_in_bounds_and_never_repeat_a_candidate(
    name: str, candidates: bool
) -> None:
    agent = agent_for(name, candidates=candidates)
    asked = run_requests(agent, np.array([[0.3, 0.4], [0.7, 0.6]]), 5)
    assert np.all(asked >= 0.05 - 1e-12) and np.all(asked <= 1.0 + 1e-12)
    if candidates:
        everything = np.vstack([[0.3, 0.4], [0.7, 0.6], asked])
        assert len(np.unique(everything.round(9), axis=0)) == len(everything)
        grid_values = np.linspace(0.05, 1.0, 8)
        assert np.all(np.isclose(asked[..., None], grid_values).any(axis=-1))
    prediction = agent.predict([0.5, 0.5])
    assert prediction.columns == ("tilt",) and prediction.values.shape == (100, 1)


@pytest.mark.parametrize("name", ["active", "gp", "conkey19", "min-lik"])
def test_informed_strategies_first_ask_far_from_the_data(name: str) -> None:
    agent = agent_for(name, dims=1)
    agent.add_results([demo(np.array([0.45])), demo(np.array([0.6]))])
    query = agent.ask()
    assert query.context is not None
    assert min(abs(query.context[0] - 0.05), abs(query.context[0] - 1.0)) < 1e-9
    assert query.info["strategy"] == name and query.info["search"] == "grid"


def test_tpe_search_finds_a_high_entropy_context() -> None:
    agent = agent_for("active", dims=1, candidates=False)
    agent.add_results([demo(np.array([0.45])), demo(np.array([0.6]))])
    query = agent.ask()
    grid = np.linspace(0.05, 1.0, 200)[:, None]
    entropy = agent.strategy_.model_.epistemic_entropy(grid)
    assert query.info["search"] == "tpe"
    assert query.info["score"] >= np.percentile(entropy, 80)


def test_same_seed_same_requests_and_predictions() -> None:
    initial = np.array([[0.2, 0.9], [0.8, 0.3]])
    runs = []
    for _ in range(2):
        agent = agent_for("random", seed=3)
        runs.append((run_requests(agent, initial, 4), agent.predict([0.4, 0.4]).values))
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])


def test_learned_movement_generalises_to_a_new_context() -> None:
    agent = agent_for("active")
    run_requests(agent, np.array([[0.3, 0.4], [0.7, 0.6]]), 8)
    target = teacher(np.array([0.5, 0.5])).values
    assert np.max(np.abs(agent.predict([0.5, 0.5]).values - target)) < 0.15


def test_gp_interpolates_its_demonstrations_and_variance_grows_away() -> None:
    contexts = np.array([[0.2], [0.5], [0.8]])
    movements = np.stack([teacher(c).values for c in contexts])
    exact = GPVariance(noise=1e-10, random_state=0).fit(contexts, movements)
    np.testing.assert_allclose(exact.predict(contexts[1]), movements[1], atol=1e-4)
    strategy = GPVariance(random_state=0).fit(contexts, movements)
    variance = strategy.score(np.array([[0.5], [0.65], [1.0], [3.0]]))
    assert variance[0] < variance[1] < variance[2] < variance[3] <= 0.01 + 1e-12


def test_conkey19_grows_a_component_only_for_novel_contexts() -> None:
    close = np.array([[0.50], [0.52], [0.54], [0.56]])
    far = np.array([[0.1], [0.5], [0.9]])
    for contexts, expected in ((close, 1), (far, 3)):
        strategy = Conkey19(random_state=0)
        strategy.fit(contexts, np.stack([teacher(c).values for c in contexts]))
        assert len(strategy.weights_) == expected
    assert strategy.score(np.array([[0.5]]))[0] == pytest.approx(0.0)
    assert strategy.score(np.array([[0.7]]))[0] == pytest.approx(2.0)  # 0.2 / prior std 0.1


def test_agent_validation() -> None:
    with pytest.raises(TypeError, match="strategy must be a Strategy"):
        ActiveProMPAgent("active", context_low=[0.0], context_high=[1.0])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="must be below"):
        ActiveProMPAgent(make_strategy("active"), context_low=[1.0], context_high=[0.0])
    with pytest.raises(ValueError, match="1 rows outside the context box"):
        ActiveProMPAgent(
            make_strategy("active"), context_low=[0.0], context_high=[1.0], candidates=[0.5, 1.5]
        )
    with pytest.raises(ValueError, match="unknown strategy 'nope'"):
        make_strategy("nope")
    agent = agent_for("active", dims=1)
    with pytest.raises(RuntimeError, match="at least 2 demonstrations"):
        agent.predict([0.5])
    first = agent.ask()  # no data yet: a uniform candidate
    assert first.info["search"] == "uniform"
    with pytest.raises(ValueError, match="lacks the movement columns"):
        agent.tell(
            Result(first, Rollout(first.context, Trajectory(TIME, np.zeros((100, 1)), ("x",)), 0))
        )
    assert agent.results_ == [] and agent.pending == (first,)  # nothing was stored
    agent.add_results([demo(np.array([0.2])), demo(np.array([0.9]))])
    with pytest.raises(ValueError, match=r"context has shape \(2,\), expected \(1,\)"):
        agent.predict([0.5, 0.5])
    stranger = agent_for("active", dims=1, seed=1)
    stranger.ask()
    with pytest.raises(ValueError, match="never asked"):
        agent.tell(demo(np.array([0.5]), query=stranger.ask()))


def test_database_oracle_answers_with_the_nearest_entry() -> None:
    contexts = np.array([[0.1], [0.5], [0.9]])
    database = PouringDatabase(
        dims=1,
        contexts=contexts,
        time=TIME,
        columns=("tilt",),
        movements=np.stack([teacher(c).values for c in contexts]),
        task_costs=np.array([3.0, 1.0, 0.0]),
        outcomes={"balls_in_mug": np.array([47, 49, 50])},
    )
    oracle = DatabaseOracle(database)
    demonstration = oracle.demonstrate([0.62], np.random.default_rng(0))
    np.testing.assert_array_equal(demonstration.context, [0.5])
    assert demonstration.info["database_index"] == 1
    assert demonstration.info["distance"] == pytest.approx(0.12)
    assert demonstration.info["balls_in_mug"] == 49
    assert demonstration.task_cost == 1.0
    with pytest.raises(ValueError, match="context must be 1 finite values"):
        oracle.demonstrate([np.nan], np.random.default_rng(0))


def test_movement_representation_is_resolved_from_the_first_demonstration() -> None:
    """Without columns, duration and samples the agent takes its first demonstration's."""
    agent = ActiveProMPAgent(make_strategy("random"), context_low=[0.0], context_high=[1.0])
    with pytest.raises(RuntimeError, match="resolved from its first demonstration"):
        _ = agent.time
    time = np.linspace(0.0, 3.0, 40)
    recorded = Trajectory(time, np.column_stack([time, -time]), ("tilt", "other"), ("tilt",))
    agent.add_results(
        [Result(None, Rollout([0.2], recorded, 0.0)), Result(None, Rollout([0.8], recorded, 0.0))]
    )
    assert agent.columns_ == ("tilt",)
    np.testing.assert_array_equal(agent.time, time)
    assert agent.predict([0.5]).columns == ("tilt",)
    assert agent.demonstration_data()[1].shape == (2, 40, 1)
