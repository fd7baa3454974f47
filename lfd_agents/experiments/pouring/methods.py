"""Chapter 4's active learning as library functions, on any task with a timed movement.

* :func:`active_learning_setup` and :func:`run_method`: one active-learning run of a
  method (Active, Random, GP, Conkey19, Min-Lik) on a task (its
  :class:`~lfd_envs.bundle.TaskBundle`; the thesis's are the pouring tasks
  ``lfd/PandaPouring{1,2,3}D-v0``, costs in balls, and their liquid versions ``-v1``,
  costs in units): 2 initial demonstrations, then requested ones; the task cost of
  ``predict`` executed on a fixed test set at given numbers of requested
  demonstrations, and the mean epistemic entropy over the context space after every
  demonstration.
* :func:`summarise`, and :func:`lfd_agents.experiments.statistics.compare`: medians,
  one-sided Mann-Whitney tests (the thesis's) and paired Wilcoxon signed-rank tests over
  the seeds (each seed's methods share their initial demonstrations); the (method, seed)
  runs are listed in :mod:`lfd_agents.experiments.pouring.study`.
* :func:`entropy_maps`: Fig. 4.10, the entropy over the 2D context space during the
  first iterations.

The entropy curve is, for every method, the mean epistemic entropy of a
:class:`~lfd_agents.BayesianProMP` (same seed) fitted to the demonstrations that
method gathered: the same yardstick for all, and for Active and Random exactly their
own model. With a database (the 1D and 2D pouring tasks) the requests are among its
contexts, which are also where the entropy is averaged; without one (3D) TPE searches
the box and the entropy is averaged over 200 contexts drawn from their own seed
(:data:`ENTROPY_SEED_3D`). The test contexts are the task's
(:attr:`TaskBundle.test_contexts <lfd_envs.bundle.TaskBundle>`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lfd_agents.core.protocol import Agent, Query
from lfd_agents.core.runner import RunCallback, run
from lfd_agents.experiments.common import watch_requests
from lfd_agents.experiments.learners import INITIAL_STREAMS, active_promp_agent
from lfd_agents.experiments.statistics import quartiles
from lfd_agents.learners.active import ActiveProMPAgent
from lfd_agents.primitives.bayesian_promp import BayesianProMP
from lfd_envs.bundle import TaskBundle
from lfd_envs.database import DemonstrationDatabase
from lfd_envs.physics import simulation_platform

#: The methods of thesis Figs. 4.7-4.9.
METHODS = ("active", "random", "gp", "conkey19")
#: Numbers of requested demonstrations at which the task cost is measured.
EVAL_AT = (0, 5, 10, 15, 20)
#: Seed of the entropy contexts of a task without a database (3D; used by nothing else).
ENTROPY_SEED_3D = 20_240_407


@dataclass(frozen=True, eq=False)
class ActiveLearningSetup:
    """The choices of an active-learning experiment on one task (the task's are its bundle's).

    Attributes
    ----------
    bundle : TaskBundle
        The task: env id, context box, movement spec, test contexts.
    database : DemonstrationDatabase or None
        Answers requests among its contexts (1D, 2D pouring); None: the env's oracle
        demonstrates wherever TPE requests (3D).
    test_contexts : ndarray of shape (n_test, n_context)
    entropy_contexts : ndarray of shape (n_entropy, n_context)
        Where the mean epistemic entropy is averaged.
    n_evaluations : int
        TPE evaluations per request (without a database).
    """

    bundle: TaskBundle
    database: DemonstrationDatabase | None
    test_contexts: NDArray[np.float64]
    entropy_contexts: NDArray[np.float64]
    n_evaluations: int = 100

    @property
    def candidates(self) -> NDArray[np.float64] | None:
        """The requestable contexts (the database's), None: TPE over the box."""
        return None if self.database is None else np.asarray(self.database.contexts)


def active_learning_setup(
    bundle: TaskBundle,
    *,
    database: DemonstrationDatabase | None = None,
    n_test: int | None = None,
    n_evaluations: int = 100,
) -> ActiveLearningSetup:
    """The thesis's setup of the active-learning experiment on ``bundle``'s task.

    Parameters
    ----------
    bundle : TaskBundle
        A task with a timed movement (``movement_spec.time``).
    database : DemonstrationDatabase, optional
        Required when the task has a database (its contexts are the candidates, and in
        1D pouring the test set), recorded on the same env; ignored otherwise.
    n_test : int, optional
        Test contexts: ``bundle.test_contexts(n_test, database)`` (the task's default
        set when None).
    n_evaluations : int, default 100
        TPE evaluations per request (tasks without a database).

    Raises
    ------
    ValueError
        If the task has a database and ``database`` is missing or of another env.
    """
    if bundle.movement_spec.time is None:
        raise ValueError(f"{bundle.env_id} declares no movement time for the ProMP learners")
    if bundle.database is None:
        box = bundle.context_box
        return ActiveLearningSetup(
            bundle,
            None,
            bundle.test_contexts(n_test),
            box.sample(np.random.default_rng(ENTROPY_SEED_3D), 200),
            n_evaluations,
        )
    if database is None:
        raise ValueError(
            f"the {bundle.name} experiment needs its database ({bundle.database.name})"
        )
    recorded = getattr(database, "env_id", bundle.env_id)
    if recorded != bundle.env_id:
        raise ValueError(
            f"the database was recorded in {recorded}, the setup is on {bundle.env_id}"
        )
    candidates = np.asarray(database.contexts)
    test = bundle.test_contexts(n_test, database)
    return ActiveLearningSetup(bundle, database, test, candidates, n_evaluations)


def make_agent(setup: ActiveLearningSetup, method: str, seed: int) -> ActiveProMPAgent:
    """The agent of ``method`` for ``setup``, requesting among its candidates."""
    return active_promp_agent(
        setup.bundle,
        method,
        seed,
        candidates=setup.candidates,
        n_evaluations=setup.n_evaluations,
    )


def initial_contexts(setup: ActiveLearningSetup, n: int, seed: int) -> NDArray[np.float64]:
    """``n`` random initial contexts: database contexts, or uniform in the box (3D)."""
    return setup.bundle.draw_contexts(n, seed, INITIAL_STREAMS["active-promp"], setup.database)


def entropy_curve(
    contexts: NDArray[np.float64],
    movements: NDArray[np.float64],
    entropy_contexts: NDArray[np.float64],
    start: int,
    seed: int,
) -> NDArray[np.float64]:
    """Mean epistemic entropy over ``entropy_contexts`` after ``start, start + 1, ...`` demos."""
    out = []
    for n in range(start, len(contexts) + 1):
        model = BayesianProMP(random_state=seed).fit(contexts[:n], movements[:n])
        out.append(float(np.mean(model.epistemic_entropy(entropy_contexts))))
    return np.array(out)


def run_method(
    setup: ActiveLearningSetup,
    method: str,
    seed: int,
    *,
    n_initial: int = 2,
    n_requests: int = 20,
    eval_at: Sequence[int] = EVAL_AT,
) -> dict[str, Any]:
    """One active-learning run: ``n_initial`` random demonstrations, ``n_requests`` requested.

    Returns
    -------
    dict
        ``method``, ``seed``, ``contexts`` (every demonstration's realised context, in
        order), ``eval_at``, ``costs`` (len(eval_at), n_test) task costs of ``predict``
        on the test set, ``entropy`` (n_requests + 1,) mean epistemic entropy after
        0 .. n_requests requests, ``wall_s``, ``platform``
        (:func:`lfd_envs.physics.simulation_platform`: runs repeat bit for bit only on the
        same MuJoCo build and processor).
    """
    bad = [k for k in eval_at if not 0 <= k <= n_requests]
    if bad:
        raise ValueError(f"eval_at has {bad}, outside [0, n_requests = {n_requests}]")
    start = time.perf_counter()
    env = setup.bundle.make_env()
    oracle = setup.bundle.teacher(setup.database, env)
    agent = make_agent(setup, method, seed)
    history = run(
        agent,
        env,
        oracle,
        n_requests,
        initial=initial_contexts(setup, n_initial, seed),
        evaluate_at=[n_initial + k for k in eval_at],
        test_contexts=setup.test_contexts,
        seed=seed,
    )
    env.close()
    contexts, movements = agent.demonstration_data()
    entropy = entropy_curve(contexts, movements, setup.entropy_contexts, n_initial, seed)
    return {
        "method": method,
        "seed": seed,
        "contexts": contexts,
        "eval_at": list(eval_at),
        "costs": np.asarray(history.eval_costs),
        "entropy": entropy,
        "wall_s": time.perf_counter() - start,
        "platform": simulation_platform(),
    }


def summarise(results: Sequence[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per method: seeds, per-seed mean test costs and entropy curves, medians, quartiles."""
    out: dict[str, dict[str, Any]] = {}
    for method in dict.fromkeys(r["method"] for r in results):
        runs = [r for r in results if r["method"] == method]
        costs = np.array([np.mean(r["costs"], axis=1) for r in runs])  # (seeds, n_eval)
        entropy = np.array([r["entropy"] for r in runs])  # (seeds, n_requests + 1)
        out[method] = {
            "eval_at": runs[0]["eval_at"],
            "seeds": [int(r["seed"]) for r in runs],
            "seed_costs": costs,
            **quartiles(costs, "_cost"),
            "seed_entropy": entropy,
            **quartiles(entropy, "_entropy"),
            "wall_s": float(np.sum([r["wall_s"] for r in runs])),
        }
    return out


#: The thesis's claims of Figs. 4.7-4.9: (better, at, worse, at_worse) per context dimension.
CLAIMS: dict[int, list[tuple[str, int, str, int]]] = {
    1: [("active", 5, "random", 5)] + [("active", n, "gp", n) for n in (5, 10, 15, 20)],
    2: [("active", 5, "random", 10), ("active", 10, "random", 20)],
    3: [("active", n, other, n) for n in (10, 20) for other in ("random", "gp", "conkey19")],
}


# ---------------------------------------------------------------- Fig. 4.10


class _EntropyFrames(RunCallback):
    """Records, at every request, the entropy map of the model that chose it (Fig. 4.10)."""

    def __init__(self, grid: NDArray[np.float64]) -> None:
        self.grid = grid
        self.frames: list[dict[str, Any]] = []

    def on_query(self, agent: Agent, query: Query) -> None:
        assert isinstance(agent, ActiveProMPAgent)
        model = agent.strategy_.model_
        mixture = model.mixture_.marginal(model.context_indices)
        self.frames.append(
            {
                "demonstrated": np.array([r.context for r in agent.results_]),
                "next": np.asarray(query.context),
                "grid": self.grid,
                "entropy": model.epistemic_entropy(self.grid),
                "component_means": mixture.means,
                "component_scales": mixture.scales,
                "component_weights": mixture.weights,
            }
        )


def entropy_maps(
    bundle: TaskBundle,
    database: DemonstrationDatabase,
    seed: int = 0,
    n_iterations: int = 3,
    resolution: int = 40,
) -> list[dict[str, Any]]:
    """Fig. 4.10: the epistemic entropy over a 2D context space at the first iterations.

    Active learning from two random database demonstrations, each request answered by
    the database (no evaluation). Returns, per iteration, the demonstrated contexts, the
    next requested context, the entropy on a ``resolution x resolution`` grid and the
    components' context marginals (locations and 2 x 2 scale matrices of the
    predictive's Student-t components: a component holding one demonstration has 2
    degrees of freedom and no covariance).
    """
    setup = active_learning_setup(bundle, database=database)
    frames = _EntropyFrames(bundle.context_box.grid(resolution))
    agent = make_agent(setup, "active", seed)
    initial = initial_contexts(setup, 2, seed)
    watch_requests(bundle, agent, database, n_iterations, initial, seed, frames)
    return frames.frames
