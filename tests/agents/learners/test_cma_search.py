"""CMA-ES baselines: the contextual policy's map, the lockstep per-context searches, restarts,
checkpoints, and the runs of the RL comparison."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("cma")

from lfd_agents.learners.cma_search import ContextualCMA, PerContextCMA  # noqa: E402
from lfd_envs.context_box import ContextBox  # noqa: E402

BOX = ContextBox(np.array([0.0, -1.0]), np.array([2.0, 1.0]))
#: A target action linear in the unit context: the contextual policy's optimum, exactly.
THETA = np.random.default_rng(1).uniform(-0.4, 0.4, (6, 3))


def _target(contexts: np.ndarray) -> np.ndarray:
    return np.hstack([np.ones((len(contexts), 1)), BOX.to_unit(contexts)]) @ THETA.T


def _quadratic(actions: np.ndarray, contexts: np.ndarray) -> np.ndarray:
    return np.sum((actions - _target(contexts)) ** 2, axis=1)


def test_contextual_policy_is_linear_in_the_unit_context_and_clipped() -> None:
    search = ContextualCMA(6, BOX, 0.3)
    contexts = BOX.sample(np.random.default_rng(0), 5)
    np.testing.assert_allclose(search.actions(THETA.ravel(), contexts), _target(contexts))
    # Theta's first column is the action at the box's centre; zero is the demonstrations' mean.
    np.testing.assert_allclose(search.actions(THETA.ravel(), [[1.0, 0.0]])[0], THETA[:, 0])
    np.testing.assert_array_equal(search.mean_actions(contexts), np.zeros((5, 6)))
    assert np.all(np.abs(search.actions(10 * THETA.ravel(), contexts)) <= 1.0)
    with pytest.raises(ValueError, match="2 columns"):
        search.features(np.zeros((3, 3)))


def test_contextual_cma_learns_a_linear_optimum_from_common_contexts() -> None:
    """Scored on 4 fresh contexts per generation, the mean policy approaches the optimum at
    contexts it never saw; every candidate of a generation sees the same contexts."""
    search = ContextualCMA(6, BOX, 0.3, seed=0)
    rng = np.random.default_rng(0)
    seen: list[np.ndarray] = []

    def evaluate(actions: np.ndarray, contexts: np.ndarray) -> np.ndarray:
        seen.append(contexts)
        return _quadratic(actions, contexts)

    test = BOX.sample(np.random.default_rng(9), 50)
    start = _quadratic(search.mean_actions(test), test).mean()
    while search.rollouts < 3000:
        search.generation(evaluate, BOX.sample(rng, 4))
    end = _quadratic(search.mean_actions(test), test).mean()
    assert end < 0.05 * start
    population = len(seen[0]) // 4
    assert search.rollouts == sum(len(c) for c in seen) == search.generations * 4 * population
    np.testing.assert_array_equal(seen[0], np.tile(seen[0][:4], (population, 1)))


def test_per_context_searches_spend_their_budget_in_lockstep() -> None:
    contexts = BOX.sample(np.random.default_rng(2), 3)
    search = PerContextCMA(6, contexts, 0.3, budget_per_context=50, seed=1, popsize=8)
    calls = []

    def evaluate(actions: np.ndarray, contexts: np.ndarray) -> np.ndarray:
        calls.append(len(actions))
        return _quadratic(actions, contexts)

    start = _quadratic(search.mean_actions(), contexts)
    while not search.done:
        search.generation(evaluate)
    # 7 generations of 8 per context (the last one not cut), all contexts in one call each.
    np.testing.assert_array_equal(search.spent, [56, 56, 56])
    assert calls == [24] * 7 and search.rollouts == 168
    assert np.all(_quadratic(search.mean_actions(), contexts) < start)


def test_a_stopped_search_restarts_with_twice_the_population_from_its_best() -> None:
    """A flat fitness stops CMA-ES (cma's ``tolflatfitness``); the next ask restarts it."""
    search = PerContextCMA(4, BOX.sample(np.random.default_rng(0), 1), 0.3, 10_000, popsize=6)
    flat = search.searches[0]
    for _ in range(40):
        search.generation(lambda a, c: np.ones(len(a)))
        if search.restarts:
            break
    assert search.restarts == 1 and flat.es.popsize == 12
    # Equal fitnesses: the best is the first generation's first candidate, the new start.
    np.testing.assert_array_equal(flat.es.x0, flat.best_x)
    assert flat.es.sigma0 == 0.3


def test_searches_pickle_and_continue_identically() -> None:
    a = ContextualCMA(6, BOX, 0.3, seed=4, popsize=6)
    rng = np.random.default_rng(0)
    for _ in range(3):
        a.generation(_quadratic, BOX.sample(rng, 2))
    b = pickle.loads(pickle.dumps(a))
    contexts = BOX.sample(rng, 2)
    _, fa = a.generation(_quadratic, contexts)
    _, fb = b.generation(_quadratic, contexts)
    np.testing.assert_array_equal(fa, fb)
    np.testing.assert_array_equal(a.search.mean, b.search.mean)


def test_searches_draw_from_their_own_generators() -> None:
    """Samples depend on the seed alone: not on NumPy's global generator, which making a
    search leaves as it was (cma's default would draw from it and reseed it)."""

    def samples(interfere: bool) -> np.ndarray:
        search = PerContextCMA(6, BOX.sample(np.random.default_rng(0), 2), 0.3, 100, seed=5)
        out = []
        for _ in range(3):
            if interfere:
                np.random.seed(123)
                np.random.standard_normal(17)
            out.append(search.searches[0].ask())
            search.searches[0].tell(out[-1], np.arange(len(out[-1]), dtype=float))
        return np.array(out)

    np.random.seed(7)
    expected = np.random.get_state()[1].copy()
    ContextualCMA(6, BOX, 0.3, seed=1)
    np.testing.assert_array_equal(np.random.get_state()[1], expected)
    np.testing.assert_array_equal(samples(False), samples(True))
    # Different contexts' searches draw different samples.
    search = PerContextCMA(6, BOX.sample(np.random.default_rng(0), 2), 0.3, 100, seed=5)
    assert not np.array_equal(search.searches[0].ask(), search.searches[1].ask())


def test_validation() -> None:
    with pytest.raises(ValueError, match="sigma0"):
        ContextualCMA(6, BOX, 0.0)
    with pytest.raises(ValueError, match="sigma0"):
        PerContextCMA(6, [[1.0, 0.0]], float("nan"), 10)
    with pytest.raises(ValueError, match="contexts_per_generation"):
        ContextualCMA(6, BOX, 0.3, contexts_per_generation=0)
    with pytest.raises(ValueError, match="budget_per_context"):
        PerContextCMA(6, [[1.0, 0.0]], 0.3, 0)


def test_evaluate_movements_takes_one_movement_per_context() -> None:
    """A sequence of movements costs what the callable giving them costs; a wrong length is
    refused."""
    import gymnasium as gym

    import lfd_envs  # noqa: F401
    from lfd_envs.domains.throwing import evaluation_goals
    from lfd_envs.execution import evaluate_movements
    from lfd_envs.records import Trajectory

    env = gym.make("lfd/PandaThrowing-v1")
    env.reset(seed=0)
    task = env.unwrapped.task
    goals = evaluation_goals(2)[:2]
    time = np.asarray(task.movement_spec.time)
    rest = np.array(env.unwrapped.physics.arm_qpos())
    movements = [
        Trajectory(time, np.tile(rest + 0.05 * k, (time.size, 1)), task.movement_columns)
        for k in range(2)
    ]
    by_list = evaluate_movements(env, movements, goals, seed=3)
    it = iter(movements)
    np.testing.assert_array_equal(
        by_list, evaluate_movements(env, lambda c: next(it), goals, seed=3)
    )
    with pytest.raises(ValueError, match="1 movements for 2 contexts"):
        evaluate_movements(env, movements[:1], goals)


def test_cma_run_resumes_to_a_larger_budget_as_one_run(tmp_path: Path) -> None:
    """Per-context CMA-ES on quick throwing to 8 rollouts, resumed to 16 from its checkpoint:
    the same history as one run to 16 (the search state and the seeds are the checkpoint's)."""
    from lfd_agents.experiments.databases import ensure_database, load_database
    from lfd_agents.experiments.rl_comparison import methods as rc
    from lfd_envs.registration import task_bundle

    bundle = task_bundle("throwing")
    entry = ensure_database(bundle, quick=True, out=tmp_path)
    database = load_database(entry["path"], entry["digest"], root=tmp_path)
    setup = rc.comparison(bundle, database=database, quick=True)
    common = {"eval_every": 8, "n_demonstrations": 3, "popsize": 4}
    for method in rc.CMA_METHODS:
        checkpoint = tmp_path / method
        budget = 8 if method == "CMA-ES-per-context" else 16  # one generation each
        first = rc.run_cma(
            setup, method, 0, budget=budget, checkpoint=checkpoint, resume=True, **common
        )
        resumed = rc.run_cma(
            setup, method, 0, budget=2 * budget, checkpoint=checkpoint, resume=True, **common
        )
        straight = rc.run_cma(setup, method, 0, budget=2 * budget, **common)
        assert first.eval_n_executions.tolist() == [0, budget]
        assert resumed.eval_n_executions.tolist() == straight.eval_n_executions.tolist()
        np.testing.assert_array_equal(resumed.eval_costs, straight.eval_costs)
        assert straight.eval_n_executions[-1] == 2 * budget
