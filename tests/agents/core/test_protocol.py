"""The ask/tell protocol's records and the validation of BaseAgent."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_agents import Agent, BaseAgent, Modality, Query, Result
from lfd_envs.context_box import ContextBox
from lfd_envs.records import Rollout, Trajectory

TRAJ = Trajectory(np.arange(3.0), np.zeros((3, 1)), ("x",))


class CountingAgent(BaseAgent):
    def __init__(self, *, modality: Modality = Modality.DEMONSTRATION, random_state=None) -> None:
        super().__init__(random_state=random_state)
        self.modality = modality
        self.learned_: list[int] = []

    def _propose(self):
        context = self.rng_.uniform(0, 1, size=2)
        trajectory = TRAJ if self.modality is Modality.EXECUTION else None
        return self.modality, context, trajectory, {"strategy": "random", "score": 0.5}

    def _learn(self, results):
        self.learned_.append(len(results))

    def predict(self, context):
        return TRAJ


def _result(query: Query | None) -> Result:
    """The answer to ``query`` (at its context) or an unasked result."""
    context = [0.1, 0.2] if query is None or query.context is None else query.context
    return Result(query, Rollout(context, TRAJ, 1.0, {"note": "ok"}))


def test_queries_are_numbered_frozen_and_carry_their_info() -> None:
    agent = CountingAgent(random_state=0)
    q0, q1 = agent.ask(), agent.ask()
    assert (q0.number, q1.number) == (0, 1)
    assert q0.modality is Modality.DEMONSTRATION and q0.info["score"] == 0.5
    assert agent.pending == (q0, q1)
    with pytest.raises(AttributeError):
        q0.number = 5  # type: ignore[misc]
    with pytest.raises(ValueError):
        q0.context[0] = 1.0
    with pytest.raises(TypeError):
        q0.info["score"] = 1.0  # type: ignore[index]
    assert isinstance(agent, Agent)


def test_tell_in_any_order_once_each() -> None:
    agent = CountingAgent()
    q0, q1 = agent.ask(), agent.ask()
    agent.tell(_result(q1))
    agent.tell(_result(q0))
    assert agent.pending == ()
    assert agent.learned_ == [1, 1]
    with pytest.raises(ValueError, match="Cannot tell query 1: it was already told."):
        agent.tell(_result(q1))


def test_tell_rejects_unknown_and_foreign_queries() -> None:
    agent, other = CountingAgent(random_state=0), CountingAgent(random_state=1)
    stranger = Query(7, Modality.DEMONSTRATION, [0.0, 0.0])
    with pytest.raises(ValueError, match="Cannot tell query 7: it was never asked."):
        agent.tell(_result(stranger))
    agent.ask()
    foreign = other.ask()  # also number 0, but a different context
    with pytest.raises(
        ValueError, match="Cannot tell query 0: it is not the query this agent asked."
    ):
        agent.tell(_result(foreign))
    with pytest.raises(ValueError, match="use add_results"):
        agent.tell(_result(None))
    with pytest.raises(TypeError, match="tell expects a Result"):
        agent.tell("result")  # type: ignore[arg-type]


def test_add_results_takes_only_unasked_results() -> None:
    agent = CountingAgent()
    agent.add_results([_result(None), _result(None)])
    assert agent.learned_ == [2] and agent.n_demonstrations == 2
    query = agent.ask()
    with pytest.raises(ValueError, match="Cannot add the result of query 0: use tell"):
        agent.add_results([_result(query)])


def test_query_consistency_checks() -> None:
    with pytest.raises(ValueError, match="EXECUTION query needs the trajectory"):
        Query(0, Modality.EXECUTION, [0.0])
    with pytest.raises(ValueError, match="DEMONSTRATION query carries no trajectory"):
        Query(0, Modality.DEMONSTRATION, [0.0], TRAJ)
    with pytest.raises(TypeError, match="modality must be a Modality"):
        Query(0, "demonstration", [0.0])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="context contains NaN or inf"):
        Query(0, Modality.DEMONSTRATION, [np.nan])


def test_result_modality_and_counts() -> None:
    agent = CountingAgent(modality=Modality.EXECUTION)
    query = agent.ask()
    assert query.trajectory is TRAJ
    agent.tell(_result(query))
    agent.add_results([_result(None)])
    assert agent.n_executions == 1 and agent.n_demonstrations == 1
    assert [r.modality for r in agent.results_] == [Modality.EXECUTION, Modality.DEMONSTRATION]


def test_same_seed_same_queries() -> None:
    a, b = CountingAgent(random_state=4), CountingAgent(random_state=4)
    np.testing.assert_array_equal(a.ask().context, b.ask().context)


class BoxedAgent(CountingAgent):
    """A CountingAgent that learns over the unit square and predicts TRAJ inside it."""

    @property
    def context_box(self) -> ContextBox:
        return ContextBox([0.0, 0.0], [1.0, 1.0])

    def predict(self, context, *, extrapolate=False):
        self._predict_context(context, extrapolate=extrapolate)
        return TRAJ


def test_a_result_must_answer_its_query() -> None:
    agent = BoxedAgent(modality=Modality.EXECUTION, random_state=0)
    query = agent.ask()
    moved = Result(query, Rollout(query.context + 0.01, TRAJ, 1.0))
    with pytest.raises(ValueError, match="Cannot tell query 0: the result's context .* is not"):
        agent.tell(moved)
    for cost in (np.nan, np.inf):
        with pytest.raises(ValueError, match=r"Cannot tell query 0: task_cost is (nan|inf)"):
            agent.tell(Result(query, Rollout(query.context, TRAJ, cost)))
    other = Trajectory(TRAJ.time, TRAJ.values + 1.0, TRAJ.columns)
    with pytest.raises(ValueError, match="commanded trajectory is not the query's"):
        agent.tell(Result(query, Rollout(query.context, TRAJ, 1.0, commanded=other)))
    copy = Query(query.number, Modality.EXECUTION, query.context, other)
    with pytest.raises(ValueError, match=r"not the query this agent asked \(another trajectory\)"):
        agent.tell(Result(copy, Rollout(query.context, TRAJ, 1.0)))
    assert agent.results_ == [] and agent.pending == (query,)  # nothing was stored
    agent.tell(Result(query, Rollout(query.context, TRAJ, 1.0, commanded=TRAJ)))
    assert agent.n_executions == 1


def test_a_database_answer_names_the_context_it_was_asked_for() -> None:
    agent = BoxedAgent(random_state=0)
    query = agent.ask()
    nearest = np.array([0.5, 0.5])
    info = {"requested_context": query.context.tolist()}
    agent.tell(Result(query, Rollout(nearest, TRAJ, 1.0, info)))
    query = agent.ask()
    with pytest.raises(ValueError, match="is not the query's"):
        agent.tell(Result(query, Rollout(nearest, TRAJ, 1.0, {"requested_context": [0.5, 0.5]})))


def test_demonstrations_and_predictions_outside_the_context_box() -> None:
    agent = BoxedAgent()
    with pytest.raises(ValueError, match=r"Cannot add result 1 \(no query\): .* outside the"):
        agent.add_results([_result(None), Result(None, Rollout([1.5, 0.5], TRAJ, 0.0))])
    with pytest.raises(ValueError, match="context has shape"):
        agent.add_results([Result(None, Rollout([0.5], TRAJ, 0.0))])
    assert agent.results_ == []
    with pytest.raises(ValueError, match="outside the context box .* extrapolate=True"):
        agent.predict([1.5, 0.5])
    assert agent.predict([1.5, 0.5], extrapolate=True) is TRAJ
    with pytest.raises(ValueError, match="must be finite"):
        agent.predict([np.nan, 0.5], extrapolate=True)


def test_results_are_checked_on_construction() -> None:
    with pytest.raises(TypeError, match="trajectory must be a Trajectory"):
        Result(None, Rollout([0.1], np.zeros((3, 1)), 0.0))  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="task_cost must be a number"):
        Result(None, Rollout([0.1], TRAJ, "0.5"))  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="query must be a Query"):
        Result("q0", Rollout([0.1], TRAJ, 0.0))  # type: ignore[arg-type]
