"""Chapter 5's experiments on ``lfd/PandaThrowing-v1`` as library functions (the study runs them).

Every run starts from demonstrations drawn at random from the throwing database
(:func:`initial_goals`: the same for every method of a seed), answers demonstration
requests with the database's nearest entry (:class:`~lfd_envs.oracle.DatabaseOracle`)
and executes the agents' own movements in the simulator, all through
:func:`lfd_agents.run`; the task cost is the thesis's: the mean over the 5 x 5 goal grid
of the distance between the resting can and the goal, for the MAP movement at that goal.

* :func:`run_agent`: one run (an agent kind, its strategies, a seed); the figures'
  (label, seed) runs are listed in :mod:`lfd_agents.experiments.throwing.study`.
* :func:`goal_selection` (Fig. 5.3): the goals active imitation requests first.
* :func:`arbitration_results` (Figs. 5.7, 5.8): the arbitration's shares of modalities
  and the imitation baselines at the arbitration's numbers of demonstrations.
* :func:`summarise`, :func:`claims`: medians, quartiles and the one-sided Mann-Whitney
  tests of the thesis's claims on per-seed costs
  (:func:`lfd_agents.experiments.statistics.compare`).

The task is the registered bundle ``"throwing"`` (:data:`TASK`); its learners are built
by :func:`lfd_agents.experiments.learners.skill_agent`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from lfd_agents.core.protocol import Agent, Query
from lfd_agents.core.runner import RunCallback, evaluate, run
from lfd_agents.experiments.common import watch_requests
from lfd_agents.experiments.learners import INITIAL_STREAMS, skill_agent
from lfd_agents.experiments.statistics import (
    ALL_STAGES,
    STAGES,
    Claim,
    assess_claims,
    quartiles,
)
from lfd_agents.experiments.stopping import StoppingStatistics
from lfd_agents.learners.arbitration import SkillAgent
from lfd_envs.domains.throwing import ThrowingDatabase, evaluation_goals
from lfd_envs.execution import evaluate_movements
from lfd_envs.oracle import DatabaseOracle
from lfd_envs.physics import simulation_platform
from lfd_envs.records import Trajectory
from lfd_envs.registration import task_bundle

#: Requests (iterations) after which the task cost is measured.
EVAL_AT = (0, 5, 10, 15, 20)
#: The task (a registered bundle).
TASK = "throwing"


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
    return task_bundle(TASK).draw_contexts(n, seed, INITIAL_STREAMS["active-imitation"], database)


def make_agent(kind: str, seed: int, **kwargs: Any) -> SkillAgent:
    """``kind`` in {"imitation", "intrinsic", "arbitration"} with the throwing settings."""
    return skill_agent(task_bundle(TASK), kind, seed, **kwargs)


#: Goals per side of the grid the stopping statistics watch (the learner predicts there
#: after every request). 3 x 3, not the test set's 5 x 5: a prediction is a mixture's
#: mode, and with 25 of them after every request fig-5.6's runs took 295-394 s each (two
#: other jobs sharing the 2 cores; py-spy found them in these predictions), against 28 s
#: per run in the published fig-5.6, which had no stopping statistics.
WATCHED_GOALS = 3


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
    fine_grid: int | None = None,
    **agent_kwargs: Any,
) -> dict[str, Any]:
    """One run: ``n_initial`` random database demonstrations, then ``budget`` requests.

    ``eval_at`` counts the requests (iterations) after the initial data. ``fine_grid``
    (e.g. 10): the final agent is also evaluated on a ``fine_grid`` x ``fine_grid`` grid
    of G, beside the thesis's 5 x 5 (``fine_grid_costs``, ``fine_grid_cost``).

    Returns
    -------
    dict
        ``label``, ``seed``, ``eval_at``, ``costs`` (len(eval_at),) mean test cost,
        ``goal_costs`` (len(eval_at), 25), ``modalities`` of the requests,
        ``n_demonstrations`` (requested demonstrations at each eval point), ``requested``
        (budget, 2) the goals of the requests (demonstrations and executions), ``stopping``
        (:class:`~lfd_agents.experiments.stopping.StoppingStatistics` on the 3 x 3 grid of
        G, :data:`WATCHED_GOALS`),
        ``wall_s``,
        ``platform`` (:func:`lfd_envs.physics.simulation_platform`).
    """
    bad = [k for k in eval_at if not 0 <= k <= budget]
    if bad:
        raise ValueError(f"eval_at has {bad}, outside [0, budget = {budget}]")
    start = time.perf_counter()
    env = task_bundle(TASK).make_env()
    agent = make_agent(kind, seed, **agent_kwargs)
    goals = evaluation_goals() if test_goals is None else test_goals
    watch = StoppingStatistics(evaluation_goals(WATCHED_GOALS))
    history = run(
        agent,
        env,
        DatabaseOracle(database),
        budget,
        initial=initial_goals(database, n_initial, seed),
        evaluate_at=sorted({n_initial + k for k in eval_at}),
        test_contexts=goals,
        seed=seed,
        callback=watch,
    )
    fine: dict[str, Any] = {}
    if fine_grid is not None:
        costs = evaluate(agent, env, evaluation_goals(int(fine_grid)))
        fine = {"fine_grid": int(fine_grid), "fine_grid_costs": costs}
        fine["fine_grid_cost"] = float(np.mean(costs))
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
        "requested": np.array(
            [q.context for q in (r.query for r in agent.results_) if q is not None],
            dtype=np.float64,
        ).reshape(-1, 2),
        **fine,
        "stopping": watch.record(),
        "wall_s": time.perf_counter() - start,
        "platform": simulation_platform(),
    }


class _GoalFrames(RunCallback):
    """Records, at every request, the goal marginal of the model that chose it (Fig. 5.3)."""

    def __init__(self) -> None:
        self.frames: list[dict[str, Any]] = []

    def on_query(self, agent: Agent, query: Query) -> None:
        assert isinstance(agent, SkillAgent)
        marginal = agent.model_.goal_marginal()
        finals = np.column_stack(
            [
                [r.trajectory["can_x"][-1] for r in agent.results_],
                [r.trajectory["can_y"][-1] for r in agent.results_],
            ]
        )
        self.frames.append(
            {
                "demonstrated": finals,
                "next": np.asarray(query.context),
                "means": marginal.means,
                "scales": marginal.scales,
                "weights": marginal.weights,
            }
        )


def goal_selection(
    database: ThrowingDatabase, *, n_requests: int = 6, n_evaluations: int = 100, seed: int = 0
) -> list[dict[str, Any]]:
    """Fig. 5.3: the goal marginal and the next request over the first ``n_requests``.

    Active imitation from two random database demonstrations; each request is answered
    by the database (no evaluation). Per request: the demonstrated final can positions,
    the next goal and the goal marginal's components (means, 2 x 2 scales, weights).
    """
    frames = _GoalFrames()
    agent = make_agent("imitation", seed, n_evaluations=n_evaluations)
    initial = initial_goals(database, 2, seed)
    watch_requests(task_bundle(TASK), agent, database, n_requests, initial, seed, frames)
    return frames.frames


def arbitration_results(
    runs: Sequence[dict[str, Any]],
) -> tuple[list[dict[str, Any]], dict[str, Any]]:
    """Figs. 5.7, 5.8 from the runs of the active arbitration and its baselines.

    The active arbitration ("active") chose a modality at every iteration; its share of
    intrinsic motivation is the random arbitration's probability (the baselines are run
    after it). "imitation only" was also evaluated at the numbers of demonstrations the
    arbitration had requested at each eval point (same seed, so the same initial
    demonstrations); it becomes two labels: "imitation only" at the common eval points,
    and "imitation, same demonstrations" at the arbitration's counts.

    Returns
    -------
    runs : list of dict
        The runs to summarise.
    extra : dict
        ``share_intrinsic`` and ``per_iteration_intrinsic`` (the active arbitration's).
    """
    active = [r for r in runs if r["label"] == "active"]
    modalities = np.array([r["modalities"] for r in active]) == "execution"
    matched = {r["seed"]: r["n_demonstrations"] for r in active}
    eval_at = list(active[0]["eval_at"])
    out = [r for r in runs if r["label"] != "imitation only"]
    for r in runs:
        if r["label"] != "imitation only":
            continue
        by_count = dict(zip(r["eval_at"], r["costs"], strict=True))
        demos_at = dict(zip(r["eval_at"], r["n_demonstrations"], strict=True))
        # Restricted to the common eval points (the run also evaluated at the
        # arbitration's per-seed counts, so its own lists differ in length across seeds).
        common = {**r, "eval_at": eval_at, "goal_costs": None}
        out.append(
            {
                **common,
                "costs": np.array([by_count[k] for k in eval_at]),
                "n_demonstrations": [demos_at[k] for k in eval_at],
            }
        )
        # The fine grid was evaluated once, with the run's last model (20 requested
        # demonstrations): no such number exists at the arbitration's counts.
        matched_common = {k: v for k, v in common.items() if not k.startswith("fine_grid")}
        out.append(
            {
                **matched_common,
                "label": "imitation, same demonstrations",
                "costs": np.array([by_count[k] for k in matched[r["seed"]]]),
                "n_demonstrations": matched[r["seed"]],
            }
        )
    extra = {
        "share_intrinsic": float(modalities.mean()),
        "per_iteration_intrinsic": modalities.mean(axis=0),
    }
    return out, extra


def summarise(runs: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per label: per-seed costs, medians and quartiles at each eval point."""
    out: dict[str, dict[str, Any]] = {}
    for label in dict.fromkeys(r["label"] for r in runs):
        chosen = [r for r in runs if r["label"] == label]
        costs = np.array([r["costs"] for r in chosen])
        out[label] = {
            "eval_at": chosen[0]["eval_at"],
            "seeds": [int(r["seed"]) for r in chosen],
            "seed_costs": costs,
            **quartiles(costs),
            "mean_demonstrations": np.mean([r["n_demonstrations"] for r in chosen], axis=0),
            "wall_s": float(np.sum([r["wall_s"] for r in chosen])),
        }
        if all("fine_grid_cost" in r for r in chosen):
            fine = np.array([r["fine_grid_cost"] for r in chosen])
            out[label]["fine_grid"] = int(chosen[0]["fine_grid"])
            out[label]["fine_grid_seed_costs"] = fine
            out[label]["fine_grid_median"] = float(np.median(fine))
    return out


_IM = (
    "our method presents a clear improvement over the baseline in both cases",
    "the baseline deteriorates the task cost across the iterations",
    "whereas our method permits to reduce the task cost [...] (the mean task cost is reduced "
    "by around 20% after 10 autonomous trials in both cases)",
)

#: Every comparative sentence of the discussions of Figs. 5.4-5.8 (Section 5.4), quoted;
#: :func:`claims` tests each figure's as one Holm family.
CLAIMS: dict[str, list[Claim]] = {
    "5.4": [
        Claim(
            "5.4",
            "our method outperforms both baselines [...] it performs around 30% better than the "
            "random strategy at all stages of the learning process (at 5, 10, 15, and 20 "
            "iterations)",
            "active", n, "random", n, gain=0.30,
        )
        for n in ALL_STAGES
    ]
    + [
        Claim(
            "5.4", "and about 50% better than the minimum likelihood strategy",
            "active", n, "min-lik", n, gain=0.50,
        )
        for n in ALL_STAGES
    ],
    "5.5": [
        Claim(
            "5.5",
            "starting from 10 initial demonstrations, 20 intrinsically-motivated learning "
            "trials can improve the model",
            "active IM from 10", 20, "10 random demos", 0,
        ),
        Claim(
            "5.5",
            "intrinsically-motivated trials are less informative than demonstrations",
            "30 random demos", 0, "active IM from 10", 20,
        ),
        # Not the thesis's: in a world that separates learners more data must be better.
        Claim(
            "5.5", "(a check of the world: 30 random demonstrations beat 10)",
            "30 random demos", 0, "10 random demos", 0,
        ),
    ],
    "5.6": [
        claim
        for n in (5, 10)
        for claim in (
            *(
                Claim("5.6", _IM[0], f"active IM from {n}", k, f"random IM from {n}", k)
                for k in (10, 20)
            ),
            Claim("5.6", _IM[1], f"random IM from {n}", 0, f"random IM from {n}", 20),
            Claim("5.6", _IM[2], f"active IM from {n}", 10, f"active IM from {n}", 0, gain=0.20),
        )
    ],
    "5.8": [
        Claim(
            "5.8",
            "our method outperforms this baseline [random arbitration] in the beginning of the "
            "learning process (at iteration 5)",
            "active", 5, "random arbitration", 5,
        ),
        *(
            Claim(
                "5.8", "but gives similar results later in the training process",
                "active", n, "random arbitration", n, "not worse",
            )
            for n in (10, 20)
        ),
        *(
            Claim(
                "5.8",
                "choosing always intrinsically-motivated learning results in very poor learning",
                "active", n, "intrinsic only", n,
            )
            for n in STAGES
        ),
        *(
            Claim(
                "5.8",
                "choosing actively the learning modalities results in a task cost on par with "
                "only imitation learning across the whole learning process",
                "active", n, "imitation only", n, "not worse",
            )
            for n in ALL_STAGES
        ),
        *(
            Claim(
                "5.8",
                "our method outperforms this baseline [imitation only, same number of "
                "demonstrations] at iterations 15 and 20 by around 15%",
                "active", n, "imitation, same demonstrations", n, gain=0.15,
            )
            for n in (15, 20)
        ),
    ],
}  # fmt: skip


def claims(figure: str, summary: dict[str, dict[str, Any]]) -> list[dict[str, Any]]:
    """The thesis's claims of Fig. ``figure`` ("5.4", "5.5", "5.6", "5.8") tested on ``summary``.

    One Holm family per figure (:func:`~lfd_agents.experiments.statistics.assess_claims`);
    no claims for another figure.
    """
    return assess_claims(CLAIMS.get(figure, []), summary)
