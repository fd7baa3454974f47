"""The runner and its history, with a toy agent on the example reach task."""

from __future__ import annotations

import json

import numpy as np
import pytest

from lfd_agents import BaseAgent, History, Modality, run
from lfd_agents.core.runner import RunCallback, evaluate
from lfd_envs.records import TCP_POSITION_COLUMNS, Trajectory
from tests.conftest import make_reach_env


class NearestDemoAgent(BaseAgent):
    """Asks for demonstrations at random contexts (every third query executes its own
    prediction instead) and predicts by bending the nearest demonstration's tcp path
    onto the new target."""

    def __init__(self, low, high, *, execute_every: int = 3, random_state=None) -> None:
        super().__init__(random_state=random_state)
        self.low = np.asarray(low)
        self.high = np.asarray(high)
        self.execute_every = execute_every

    def _propose(self):
        context = self.rng_.uniform(self.low, self.high)
        n_asked = len(self.results_) + len(self.pending)
        if self.execute_every and self.n_demonstrations and (n_asked + 1) % self.execute_every == 0:
            return Modality.EXECUTION, context, self.predict(context), {"strategy": "self"}
        return Modality.DEMONSTRATION, context, None, {"strategy": "random"}

    def _learn(self, results):
        pass

    def predict(self, context):
        demos = [r for r in self.results_ if r.modality is Modality.DEMONSTRATION]
        nearest = min(demos, key=lambda r: np.linalg.norm(r.context - context))
        path = nearest.trajectory[list(TCP_POSITION_COLUMNS)]
        blend = np.linspace(0.0, 1.0, len(path))[:, None]
        bent = path + blend * (np.asarray(context) - path[-1])
        return Trajectory(nearest.trajectory.time, bent, TCP_POSITION_COLUMNS)


@pytest.fixture(scope="module")
def history_and_env():
    env = make_reach_env()
    space = env.context_space
    agent = NearestDemoAgent(space.low, space.high, random_state=0)
    test = np.array([[0.4, -0.1, 0.3], [0.55, 0.15, 0.25]])
    history = run(agent, env, env.oracle, budget=4, initial=2, test_contexts=test, seed=5)
    return history, env, agent


def test_run_records_every_result_and_evaluation(history_and_env) -> None:
    history, env, agent = history_and_env
    assert len(history.results) == 6 == len(agent.results_)
    assert [r.query_number for r in history.results] == [None, None, 0, 1, 2, 3]
    demo, execution = Modality.DEMONSTRATION, Modality.EXECUTION
    assert history.modalities == [demo, demo, execution, demo, demo, execution]
    np.testing.assert_array_equal(history.eval_n_results, [2, 3, 4, 5, 6])
    np.testing.assert_array_equal(history.eval_n_demonstrations, [2, 2, 3, 4, 4])
    np.testing.assert_array_equal(history.eval_n_executions, [0, 1, 1, 1, 2])
    assert history.eval_costs.shape == (5, 2)
    # Bending a demonstration of a nearby target onto the test target works well enough.
    assert history.mean_eval_costs[-1] < 0.02
    assert history.metadata["env"] == "PandaReach" and history.metadata["seed"] == 5
    assert history.results[2].query_info["strategy"] == "self"
    assert history.results[3].query_info["strategy"] == "random"


def test_evaluation_is_one_function_shared_with_the_runner(history_and_env) -> None:
    history, env, agent = history_and_env
    costs = evaluate(agent, env, history.test_contexts, seed=10_000)
    np.testing.assert_array_equal(costs, history.eval_costs[-1])


def test_same_seed_same_history() -> None:
    def once() -> History:
        env = make_reach_env()
        agent = NearestDemoAgent(env.context_space.low, env.context_space.high, random_state=1)
        return run(
            agent, env, env.oracle, budget=2, initial=1, test_contexts=[[0.5, 0.0, 0.3]], seed=2
        )

    a, b = once(), once()
    np.testing.assert_array_equal(a.eval_costs, b.eval_costs)
    np.testing.assert_array_equal(a.result_contexts, b.result_contexts)
    assert all(x.trajectory == y.trajectory for x, y in zip(a.results, b.results, strict=True))


def test_history_round_trips_and_detects_a_mismatched_pair(history_and_env, tmp_path) -> None:
    history, *_ = history_and_env
    npz, js = history.save(tmp_path / "run")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "run.json",
        "run.npz",
    ]  # no temp files left
    loaded = History.load(tmp_path / "run")
    np.testing.assert_array_equal(loaded.eval_costs, history.eval_costs)
    np.testing.assert_array_equal(loaded.test_contexts, history.test_contexts)
    assert loaded.modalities == history.modalities
    assert all(
        x.trajectory == y.trajectory for x, y in zip(loaded.results, history.results, strict=True)
    )
    assert loaded.results[0].info["is_success"] == history.results[0].info["is_success"]
    assert loaded.metadata == json.loads(js.read_text())["metadata"]
    # A npz from another run must not be paired with this json.
    other = History(metadata={"other": True})
    other.save(tmp_path / "other")
    (tmp_path / "other.npz").replace(npz)
    with pytest.raises(ValueError, match=r"run\.npz (lacks the arrays|and)|do not match"):
        History.load(tmp_path / "run.json")


def _edit_json(path, edit) -> None:
    payload = json.loads(path.read_text())
    edit(payload)
    path.write_text(json.dumps(payload))


CORRUPTIONS = {
    "deleted result": lambda js, npz: _edit_json(js, lambda p: p["results"].pop(0)),
    "edited metadata": lambda js, npz: _edit_json(js, lambda p: p["metadata"].update(seed=6)),
    "edited modality": lambda js, npz: _edit_json(
        js, lambda p: p["results"][2].update(modality="demonstration")
    ),
    "edited info": lambda js, npz: _edit_json(js, lambda p: p["results"][0]["info"].clear()),
    "truncated json": lambda js, npz: js.write_text(js.read_text()[:100]),
    "missing digest": lambda js, npz: _edit_json(js, lambda p: p.pop("digest")),
    "missing results": lambda js, npz: _edit_json(js, lambda p: p.pop("results")),
    "truncated npz": lambda js, npz: npz.write_bytes(npz.read_bytes()[:200]),
    "missing npz": lambda js, npz: npz.unlink(),
    "not a history": lambda js, npz: js.write_text("[1, 2]"),
}


@pytest.mark.parametrize("corruption", sorted(CORRUPTIONS))
def test_every_corruption_of_a_history_is_named(history_and_env, tmp_path, corruption) -> None:
    """One digest covers the JSON and the npz: any change is a ValueError naming a file."""
    history, *_ = history_and_env
    npz, js = history.save(tmp_path / "run")
    assert history.results[2].modality is Modality.EXECUTION  # what "edited modality" flips
    CORRUPTIONS[corruption](js, npz)
    with pytest.raises(ValueError, match=r"run\.(json|npz)"):
        History.load(tmp_path / "run")


class Recorder(RunCallback):
    """Records the hooks' order and what the agent knew at each; stops after ``stop`` results."""

    def __init__(self, stop: int | None = None) -> None:
        self.calls: list[tuple[str, int]] = []
        self.stop = stop

    def on_run_start(self, agent, history) -> None:
        self.calls.append(("start", len(agent.results_)))

    def on_query(self, agent, query) -> None:
        assert query in agent.pending  # asked, not yet answered
        self.calls.append(("query", len(agent.results_)))

    def on_result(self, agent, result, history) -> bool:
        assert agent.results_[-1] is result and history.results[-1].index == len(agent.results_) - 1
        self.calls.append(("result", len(agent.results_)))
        return self.stop is None or len(agent.results_) < self.stop

    def on_run_end(self, agent, history) -> None:
        self.calls.append(("end", len(history.results)))


def test_a_callback_sees_every_query_before_its_answer_and_may_stop_the_run() -> None:
    env = make_reach_env()
    space = env.context_space

    def go(callback: RunCallback | None) -> History:
        agent = NearestDemoAgent(space.low, space.high, random_state=0)
        return run(agent, env, env.oracle, budget=3, initial=2, seed=1, callback=callback)

    recorder = Recorder()
    watched = go(recorder)
    expected = [("start", 2), ("query", 2), ("result", 3), ("query", 3), ("result", 4)]
    assert recorder.calls == [*expected, ("query", 4), ("result", 5), ("end", 5)]
    plain = go(None)  # watching changes nothing
    assert [r.context.tolist() for r in watched.results] == [
        r.context.tolist() for r in plain.results
    ]
    stopping = Recorder(stop=4)
    assert len(go(stopping).results) == 4 and stopping.calls == [*expected, ("end", 4)]


def test_run_validates_its_arguments() -> None:
    env = make_reach_env()
    agent = NearestDemoAgent(env.context_space.low, env.context_space.high)
    with pytest.raises(ValueError, match="run: budget must be >= 0, found -1"):
        run(agent, env, env.oracle, budget=-1)
    with pytest.raises(TypeError, match="run: budget must be an integer, found None"):
        run(agent, env, env.oracle, budget=None)
    with pytest.raises(TypeError, match="run: initial must be a number of demonstrations"):
        run(agent, env, env.oracle, budget=1, initial="2")
    with pytest.raises(ValueError, match=r"initial has shape \(2,\), expected \(n, 3\)"):
        run(agent, env, env.oracle, budget=1, initial=np.zeros(2))
    with pytest.raises(ValueError, match="outside the valid range"):
        run(agent, env, env.oracle, budget=1, initial=[[5.0, 0.0, 0.0]])
    with pytest.raises(ValueError, match=r"evaluate_at contains \[9\]"):
        run(agent, env, env.oracle, budget=1, initial=1, evaluate_at=[9])
