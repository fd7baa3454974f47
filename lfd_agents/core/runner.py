"""The one loop that connects an agent to a simulated world and its teacher.

:func:`run` asks, answers (the oracle for a demonstration, :func:`lfd_envs.execute`
for an execution), tells and evaluates; a :class:`RunCallback` watches it (what the
agent asked and knew at each query, e.g. the entropy map before each request) and may
stop it, as stable-baselines3's callbacks do for its training loop. :func:`evaluate`
is the evaluation of a learner on test contexts.
"""

from __future__ import annotations

import numbers
import os
from collections.abc import Iterable
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike, NDArray
from tqdm.auto import tqdm

from lfd_agents.core.history import History, ResultRecord
from lfd_agents.core.protocol import Agent, BaseAgent, Modality, Query, Result
from lfd_envs.context_box import ContextBox
from lfd_envs.environment import unwrap
from lfd_envs.execution import evaluate_movements, execute
from lfd_envs.oracle import Oracle
from lfd_envs.storage import to_jsonable
from lfd_envs.validation import check_int


def _env_name(env: gym.Env[Any, Any]) -> str:
    return unwrap(env).env_name


def _box(env: gym.Env[Any, Any]) -> ContextBox:
    base = unwrap(env)
    return ContextBox.from_space(base.context_space, base.env_name)


class RunCallback:
    """Hooks of :func:`run`; subclass and override what you need (all do nothing here).

    The order in one run: :meth:`on_run_start` once, after the initial demonstrations
    are learned (and evaluated); then per query :meth:`on_query` right after the agent
    asked (before the query is answered: the agent's model is the one that chose it)
    and :meth:`on_result` once the agent was told the answer, the result recorded and,
    where due, the agent evaluated; last :meth:`on_run_end`. A callback must not change
    the agent.
    """

    def on_run_start(self, agent: Agent, history: History) -> None:
        """After the initial demonstrations."""

    def on_query(self, agent: Agent, query: Query) -> None:
        """After ``agent.ask()`` returned ``query``, before it is answered."""

    def on_result(self, agent: Agent, result: Result, history: History) -> bool:
        """After ``agent.tell(result)``; return False to end the run early."""
        return True

    def on_run_end(self, agent: Agent, history: History) -> None:
        """After the last query (or the one a callback ended the run at)."""


def evaluate(
    agent: Agent, env: gym.Env[Any, Any], contexts: ArrayLike, *, seed: int = 0
) -> NDArray[np.float64]:
    """Task cost of ``agent.predict(c)`` executed at every context ``c``.

    Parameters
    ----------
    agent : Agent
        Anything with ``predict(context) -> Trajectory``.
    env : gymnasium.Env
        The task's environment.
    contexts : array-like of shape (n, n_context)
        Test contexts.
    seed : int, default 0
        Reset seed of the ``k``-th context is ``seed + k``, so that repeated
        evaluations see the same randomisation (common random numbers).

    Returns
    -------
    ndarray of shape (n,)
    """
    test = _box(env).validate_many(contexts)
    return evaluate_movements(env, agent.predict, test, seed=seed)


def run(
    agent: Agent,
    env: gym.Env[Any, Any],
    oracle: Oracle,
    budget: int,
    *,
    initial: int | ArrayLike = 0,
    evaluate_at: Iterable[int] | None = None,
    test_contexts: ArrayLike | None = None,
    seed: int | None = None,
    save_to: str | os.PathLike[str] | None = None,
    progress: bool = False,
    callback: RunCallback | None = None,
) -> History:
    """Run ``budget`` ask/tell rounds and evaluate the agent along the way.

    Parameters
    ----------
    agent : Agent
        The learner; it never sees ``env`` or ``oracle``.
    env : gymnasium.Env
        Where EXECUTION queries and evaluations are executed (via ``execute``).
    oracle : Oracle
        Answers DEMONSTRATION queries.
    budget : int
        Number of queries (demonstrations and executions) after the initial data.
    initial : int or array-like of shape (n, n_context), default 0
        Initial demonstrations nobody asked for: their number (contexts sampled
        uniformly from the env's context space with the run's seed) or their contexts.
    evaluate_at : iterable of int, optional
        Numbers of results received (initial included) after which to evaluate;
        by default after the initial data and after every query. The initial
        demonstrations are learned as one batch, so counts inside it are skipped.
    test_contexts : array-like of shape (n_test, n_context), optional
        Fixed evaluation contexts; no evaluation without them.
    seed : int, optional
        Seeds the initial contexts, the oracle's variability and the resets.
    save_to : path, optional
        Save the history there after every evaluation (so a long run leaves a
        usable record) and at the end.
    progress : bool, default False
        Show a tqdm progress bar (queries done, ETA, and after each evaluation the
        demonstrations received and the mean test cost).
    callback : RunCallback, optional
        Called after the initial data, at every query and result, and at the end (see
        :class:`RunCallback`); its :meth:`~RunCallback.on_result` may end the run early.

    Returns
    -------
    History
    """
    budget = check_int(budget, name="budget", owner="run", minimum=0)
    box = _box(env)
    name = _env_name(env)
    rng = np.random.default_rng(seed)
    oracle_rng, reset_rng, context_rng = rng.spawn(3)
    if isinstance(initial, numbers.Real) and not isinstance(initial, bool):
        n_initial = check_int(initial, name="initial", owner="run", minimum=0)
        initial_contexts = box.sample(context_rng, n_initial)
    elif initial is None or isinstance(initial, (str, bool)):
        raise TypeError(
            f"run: initial must be a number of demonstrations or their contexts, found {initial!r}"
        )
    else:
        initial_contexts = box.validate_many(initial, name="initial")
    test = (
        None
        if test_contexts is None
        else box.validate_many(test_contexts, name="test_contexts", min_rows=1)
    )
    total = len(initial_contexts) + int(budget)
    if evaluate_at is None:
        checkpoints = set(range(len(initial_contexts), total + 1))
    elif isinstance(evaluate_at, Iterable) and not isinstance(evaluate_at, (str, bytes)):
        checkpoints = {check_int(c, name="evaluate_at", owner="run") for c in evaluate_at}
    else:
        raise TypeError(f"run: evaluate_at must be an iterable of counts, found {evaluate_at!r}")
    bad = sorted(c for c in checkpoints if not 0 <= c <= total)
    if bad:
        raise ValueError(f"evaluate_at contains {bad}, outside [0, {total}] for this budget")

    history = History(
        test_contexts=np.zeros((0, box.dims)) if test is None else test,
        metadata={
            "agent": type(agent).__name__,
            "agent_params": _agent_params(agent),
            "env": name,
            "budget": int(budget),
            "n_initial": len(initial_contexts),
            "seed": seed,
        },
    )
    counts = {Modality.DEMONSTRATION: 0, Modality.EXECUTION: 0}

    def record(result: Result) -> None:
        history.results.append(ResultRecord.from_result(len(history.results), result))
        counts[result.modality] += 1

    def maybe_evaluate() -> None:
        if test is not None and len(history.results) in checkpoints:
            costs = evaluate(agent, env, test, seed=EVAL_SEED)
            history.add_evaluation(
                counts[Modality.DEMONSTRATION], counts[Modality.EXECUTION], costs
            )
            if save_to is not None:
                history.save(save_to)

    if len(initial_contexts) > 0 or 0 in checkpoints:
        initial_results = [
            Result(None, oracle.demonstrate(context, oracle_rng)) for context in initial_contexts
        ]
        if initial_results:
            agent.add_results(initial_results)
        for result in initial_results:
            record(result)
        # The initial batch is learned at once: only the count after it can be evaluated.
        maybe_evaluate()

    hooks = RunCallback() if callback is None else callback
    hooks.on_run_start(agent, history)
    bar = tqdm(
        total=int(budget), disable=not progress, desc=f"{type(agent).__name__} on {name}",
        unit="query",
    )  # fmt: skip
    with bar:
        for _ in range(int(budget)):
            query = agent.ask()
            hooks.on_query(agent, query)
            result = _answer(query, env, oracle, box, oracle_rng, reset_rng)
            agent.tell(result)
            record(result)
            maybe_evaluate()
            bar.update(1)
            if history.eval_costs.size:
                bar.set_postfix(
                    demonstrations=counts[Modality.DEMONSTRATION],
                    cost=f"{history.mean_eval_costs[-1]:.4g}",
                )
            if not hooks.on_result(agent, result, history):
                break
    hooks.on_run_end(agent, history)

    if save_to is not None:
        history.save(save_to)
    return history


#: Base reset seed of evaluations (see :func:`evaluate`).
EVAL_SEED = 10_000


def _answer(
    query: Query,
    env: gym.Env[Any, Any],
    oracle: Oracle,
    box: ContextBox,
    oracle_rng: np.random.Generator,
    reset_rng: np.random.Generator,
) -> Result:
    if query.context is not None:
        context = box.validate(query.context)
    else:
        context = box.sample(reset_rng)
    if query.modality is Modality.DEMONSTRATION:
        return Result(query, oracle.demonstrate(context, oracle_rng))
    assert query.trajectory is not None  # enforced by Query
    seed = int(reset_rng.integers(2**31 - 1))
    return Result(query, execute(env, query.trajectory, context=context, seed=seed))


def _agent_params(agent: Agent) -> dict[str, Any]:
    if isinstance(agent, BaseAgent):
        return {
            k: to_jsonable(v)
            for k, v in vars(agent).items()
            if not k.startswith("_") and not k.endswith("_")
        }
    return {}
