"""The experiments of thesis chapter 5 on ``lfd/PandaThrowing-v0`` (scripts only plot and save).

Every run starts from demonstrations drawn at random from the throwing database
(:func:`initial_goals`: the same for every method of a seed), answers demonstration
requests with the database's nearest entry (:class:`~lfd_envs.oracle.DatabaseOracle`)
and executes the agents' own movements in the simulator, all through
:func:`lfd_agents.run`; the task cost is the thesis's: the mean over the 5 x 5 goal grid
of the distance between the resting can and the goal, for the MAP movement at that goal.

* :func:`imitation` (Fig. 5.4): active imitation against Random and Min-Lik.
* :func:`intrinsic` (Figs. 5.5, 5.6): intrinsic motivation after ``n`` random
  demonstrations, active or random; :func:`random_demonstrations`: ``n`` random
  demonstrations only.
* :func:`arbitration` (Figs. 5.7, 5.8): the active choice of modality and its baselines.
* :func:`compare`: one-sided Mann-Whitney tests on per-seed costs.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from joblib import Parallel, delayed
from numpy.typing import NDArray
from scipy.stats import mannwhitneyu

from lfd_agents.arbitration import (
    ActiveImitationAgent,
    ArbitrationAgent,
    IntrinsicallyMotivatedAgent,
    SkillAgent,
)
from lfd_agents.runner import run
from lfd_envs.domains.throwing import (
    GOAL_HIGH,
    GOAL_LOW,
    TRAJECTORY_COLUMNS,
    ThrowingDatabase,
    ThrowingTask,
    evaluation_goals,
)
from lfd_envs.execution import evaluate_movements
from lfd_envs.oracle import DatabaseOracle
from lfd_envs.physics import simulation_platform
from lfd_envs.records import Trajectory

EVAL_AT = (0, 5, 10, 15, 20)
ENV_ID = "lfd/PandaThrowing-v0"


def throwing_agent_kwargs() -> dict[str, Any]:
    """The :class:`SkillAgent` settings of the thesis on ``lfd/PandaThrowing-v0``.

    The goal space G, the 10 trajectory columns (7 joints, then the can), the task's
    movement time (639 samples at 240 Hz) and the joint limits the movements are clipped to.
    """
    spec = ThrowingTask().movement_spec
    assert spec.time is not None and spec.low is not None and spec.high is not None
    return {
        "goal_low": GOAL_LOW,
        "goal_high": GOAL_HIGH,
        "columns": TRAJECTORY_COLUMNS,
        "n_robot_dims": len(spec.columns),
        "time": np.array(spec.time),
        "robot_low": np.array(spec.low),
        "robot_high": np.array(spec.high),
    }


def policy_task_cost(
    env: gym.Env[Any, Any],
    movement_at: Callable[[NDArray[np.float64]], Trajectory],
    goals: NDArray[np.float64] | None = None,
) -> tuple[float, NDArray[np.float64]]:
    """Thesis 5.5.1's task cost of a policy: the mean over the 5 x 5 goal grid.

    ``movement_at(goal) -> Trajectory`` (e.g. ``agent.predict``) is executed at every goal
    of :func:`~lfd_envs.domains.throwing.evaluation_goals` (or ``goals``) through
    :func:`lfd_envs.execution.evaluate_movements`.

    Returns
    -------
    mean cost (m), per-goal costs (m)
    """
    costs = evaluate_movements(env, movement_at, evaluation_goals() if goals is None else goals)
    return float(np.mean(costs)), costs


def initial_goals(database: ThrowingDatabase, n: int, seed: int) -> NDArray[np.float64]:
    """``n`` database goals drawn without replacement by the seed (shared by all methods)."""
    rng = np.random.default_rng([seed, 5])
    return database.goals[rng.choice(len(database), size=n, replace=False)]


def make_agent(kind: str, seed: int, **kwargs: Any) -> SkillAgent:
    """``kind`` in {"imitation", "intrinsic", "arbitration"} with the throwing settings."""
    classes = {
        "imitation": ActiveImitationAgent,
        "intrinsic": IntrinsicallyMotivatedAgent,
        "arbitration": ArbitrationAgent,
    }
    if kind not in classes:
        raise ValueError(f"kind must be one of {sorted(classes)}, found {kind!r}")
    return classes[kind](**throwing_agent_kwargs(), random_state=seed, **kwargs)


def run_agent(
    database: ThrowingDatabase,
    kind: str,
    seed: int,
    *,
    n_initial: int,
    budget: int,
    eval_at: Sequence[int] = EVAL_AT,
    label: str | None = None,
    test_goals: NDArray[np.float64] | None = None,
    **agent_kwargs: Any,
) -> dict[str, Any]:
    """One run: ``n_initial`` random database demonstrations, then ``budget`` requests.

    ``eval_at`` counts the requests (iterations) after the initial data.

    Returns
    -------
    dict
        ``label``, ``seed``, ``eval_at``, ``costs`` (len(eval_at),) mean test cost,
        ``goal_costs`` (len(eval_at), 25), ``modalities`` of the requests,
        ``n_demonstrations`` (requested demonstrations at each eval point), ``wall_s``,
        ``platform`` (:func:`lfd_envs.physics.simulation_platform`).
    """
    bad = [k for k in eval_at if not 0 <= k <= budget]
    if bad:
        raise ValueError(f"eval_at has {bad}, outside [0, budget = {budget}]")
    start = time.perf_counter()
    env = gym.make(ENV_ID)
    agent = make_agent(kind, seed, **agent_kwargs)
    history = run(
        agent,
        env,
        DatabaseOracle(database),
        budget,
        initial=initial_goals(database, n_initial, seed),
        evaluate_at=sorted({n_initial + k for k in eval_at}),
        test_contexts=evaluation_goals() if test_goals is None else test_goals,
        seed=seed,
    )
    env.close()
    modalities = [r.modality.value for r in history.results[n_initial:]]
    order = sorted(set(eval_at))
    index = {k: i for i, k in enumerate(order)}
    goal_costs = np.asarray(history.eval_costs)
    requested = np.cumsum([0] + [m == "demonstration" for m in modalities])
    return {
        "label": label or kind,
        "seed": seed,
        "eval_at": list(eval_at),
        "costs": np.array([goal_costs[index[k]].mean() for k in eval_at]),
        "goal_costs": np.array([goal_costs[index[k]] for k in eval_at]),
        "modalities": modalities,
        "n_demonstrations": [int(requested[k]) for k in eval_at],
        "scores": [dict(q.info) for q in (r.query for r in agent.results_) if q is not None],
        "wall_s": time.perf_counter() - start,
        "platform": simulation_platform(),
    }


def _parallel(
    jobs: list[tuple[Any, ...]], n_jobs: int, done: Sequence[dict[str, Any]] = ()
) -> list[dict[str, Any]]:
    """:func:`run_agent` for every job, reusing the runs in ``done`` (same label and seed).

    A reused run must have the job's ``eval_at``; runs are deterministic in the seed on one
    MuJoCo build and processor (each records its ``platform``), so reusing the runs of an
    earlier call with the same settings (the caller checks them) extends an experiment to
    more seeds without repeating the finished ones.
    """

    def key(args: tuple[Any, ...], kwargs: dict[str, Any]) -> tuple[str, int]:
        return kwargs.get("label") or args[1], int(args[2])

    reused = {(r["label"], int(r["seed"])): r for r in done}
    todo = []
    for args, kwargs in jobs:
        r = reused.get(key(args, kwargs))
        if r is None:
            todo.append((args, kwargs))
        elif list(r["eval_at"]) != list(kwargs.get("eval_at", EVAL_AT)):
            raise ValueError(
                f"done run {key(args, kwargs)} was evaluated at {r['eval_at']}, "
                f"not at {list(kwargs.get('eval_at', EVAL_AT))}"
            )
    fresh = Parallel(n_jobs=n_jobs)(delayed(run_agent)(*a, **k) for a, k in todo)
    results = {key(*job): r for job, r in zip(todo, fresh, strict=True)}
    return [results.get(key(*job)) or reused[key(*job)] for job in jobs]


def imitation(
    database: ThrowingDatabase,
    seeds: Iterable[int] = range(20),
    *,
    n_initial: int = 2,
    budget: int = 20,
    eval_at: Sequence[int] = EVAL_AT,
    n_jobs: int = 1,
    done: Sequence[dict[str, Any]] = (),
    **agent_kwargs: Any,
) -> list[dict[str, Any]]:
    """Fig. 5.4: active imitation, Random and Min-Lik (``done``: runs to reuse)."""
    jobs = [
        (
            (database, "imitation", s),
            {
                "n_initial": n_initial,
                "budget": budget,
                "eval_at": eval_at,
                "imitation": strategy,
                "label": strategy,
                **agent_kwargs,
            },
        )
        for s in seeds
        for strategy in ("active", "random", "min-lik")
    ]
    return _parallel(jobs, n_jobs, done)


def random_demonstrations(
    database: ThrowingDatabase,
    n: int,
    seeds: Iterable[int],
    *,
    n_jobs: int = 1,
    test_goals: NDArray[np.float64] | None = None,
    done: Sequence[dict[str, Any]] = (),
) -> list[dict[str, Any]]:
    """The model of ``n`` random database demonstrations, evaluated once (Fig. 5.5)."""
    jobs = [
        (
            (database, "imitation", s),
            {
                "n_initial": n,
                "budget": 0,
                "eval_at": (0,),
                "label": f"{n} random demos",
                "test_goals": test_goals,
            },
        )
        for s in seeds
    ]
    return _parallel(jobs, n_jobs, done)


def intrinsic(
    database: ThrowingDatabase,
    seeds: Iterable[int] = range(20),
    *,
    initial: Sequence[int] = (5, 10),
    strategies: Sequence[str] = ("active", "random"),
    budget: int = 20,
    eval_at: Sequence[int] = EVAL_AT,
    n_jobs: int = 1,
    done: Sequence[dict[str, Any]] = (),
    **agent_kwargs: Any,
) -> list[dict[str, Any]]:
    """Figs. 5.5, 5.6: intrinsic motivation after ``n`` random demonstrations."""
    jobs = [
        (
            (database, "intrinsic", s),
            {
                "n_initial": n,
                "budget": budget,
                "eval_at": eval_at,
                "intrinsic": strategy,
                "label": f"{strategy} IM from {n}",
                **agent_kwargs,
            },
        )
        for s in seeds
        for n in initial
        for strategy in strategies
    ]
    return _parallel(jobs, n_jobs, done)


def arbitration(
    database: ThrowingDatabase,
    seeds: Iterable[int] = range(20),
    *,
    n_initial: int = 2,
    budget: int = 20,
    eval_at: Sequence[int] = EVAL_AT,
    n_jobs: int = 1,
    **agent_kwargs: Any,
) -> dict[str, Any]:
    """Figs. 5.7, 5.8: the active arbitration, then its baselines.

    Phase 1 runs the active arbitration for every seed; its share of intrinsic
    motivation sets the random arbitration's probability. Phase 2 runs the random
    arbitration, imitation only, intrinsic motivation only, and imitation only evaluated
    at the number of demonstrations the arbitration had requested at each eval point
    (same seed, so the same initial demonstrations and choices).
    """
    seeds = list(seeds)
    common = {"n_initial": n_initial, "budget": budget, **agent_kwargs}
    active = _parallel(
        [
            ((database, "arbitration", s), {**common, "eval_at": eval_at, "label": "active"})
            for s in seeds
        ],
        n_jobs,
    )
    modalities = np.array([r["modalities"] for r in active]) == "execution"
    share = float(modalities.mean())
    matched_counts = {r["seed"]: r["n_demonstrations"] for r in active}
    jobs = []
    for s in seeds:
        jobs.append(
            (
                (database, "arbitration", s),
                {
                    **common,
                    "eval_at": eval_at,
                    "choice": "random",
                    "p_intrinsic": share,
                    "label": "random arbitration",
                },
            )
        )
        needed = sorted(set(eval_at) | set(matched_counts[s]))
        jobs.append(
            ((database, "imitation", s), {**common, "eval_at": needed, "label": "imitation only"})
        )
        jobs.append(
            ((database, "intrinsic", s), {**common, "eval_at": eval_at, "label": "intrinsic only"})
        )
    baselines = _parallel(jobs, n_jobs)
    runs = active + [r for r in baselines if r["label"] != "imitation only"]
    for r in baselines:
        if r["label"] != "imitation only":
            continue
        by_count = dict(zip(r["eval_at"], r["costs"], strict=True))
        demos_at = dict(zip(r["eval_at"], r["n_demonstrations"], strict=True))
        # Restricted to the common eval points (the run also evaluated at the
        # arbitration's per-seed counts, so its own lists differ in length across seeds).
        runs.append(
            {
                **r,
                "eval_at": list(eval_at),
                "costs": np.array([by_count[k] for k in eval_at]),
                "goal_costs": None,
                "n_demonstrations": [demos_at[k] for k in eval_at],
            }
        )
        runs.append(
            {
                **r,
                "label": "imitation, same demonstrations",
                "eval_at": list(eval_at),
                "costs": np.array([by_count[k] for k in matched_counts[r["seed"]]]),
                "goal_costs": None,
                "n_demonstrations": matched_counts[r["seed"]],
            }
        )
    return {
        "share_intrinsic": share,
        "per_iteration_intrinsic": modalities.mean(axis=0),
        "runs": runs,
    }


def summarise(runs: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per label: per-seed costs, medians and quartiles at each eval point."""
    out: dict[str, dict[str, Any]] = {}
    for label in dict.fromkeys(r["label"] for r in runs):
        chosen = [r for r in runs if r["label"] == label]
        costs = np.array([r["costs"] for r in chosen])
        out[label] = {
            "eval_at": chosen[0]["eval_at"],
            "seed_costs": costs,
            "median": np.median(costs, axis=0),
            "q25": np.percentile(costs, 25, axis=0),
            "q75": np.percentile(costs, 75, axis=0),
            "mean_demonstrations": np.mean([r["n_demonstrations"] for r in chosen], axis=0),
            "wall_s": float(np.sum([r["wall_s"] for r in chosen])),
        }
    return out


def compare(
    summary: dict[str, dict[str, Any]],
    better: str,
    at: int,
    worse: str,
    at_worse: int,
    *,
    alternative: str = "less",
) -> dict[str, Any]:
    """One-sided Mann-Whitney test of ``better@at < worse@at_worse`` on per-seed costs.

    ``alternative="greater"`` tests the opposite direction (used for "not
    significantly worse": the claim holds when that test is *not* significant).
    """
    a = summary[better]["seed_costs"][:, summary[better]["eval_at"].index(at)]
    b = summary[worse]["seed_costs"][:, summary[worse]["eval_at"].index(at_worse)]
    test = mannwhitneyu(a, b, alternative=alternative)
    symbol = "<" if alternative == "less" else ">"
    return {
        "claim": f"{better}@{at} {symbol} {worse}@{at_worse}",
        "median_a": float(np.median(a)),
        "median_b": float(np.median(b)),
        "p_value": float(test.pvalue),
        "significant": bool(test.pvalue < 0.05),
    }
