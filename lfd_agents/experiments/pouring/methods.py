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
from lfd_agents.experiments.statistics import ALL_STAGES, STAGES, Claim, claims_at, quartiles
from lfd_agents.experiments.stopping import StoppingStatistics
from lfd_agents.learners.acquisitions import ACQUISITIONS, Acquisition
from lfd_agents.learners.active import ActiveProMPAgent, EpistemicEntropy, GPVariance, Strategy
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


#: The chapter-4 study's models: the BayesianProMP predicting by its mode (the thesis's)
#: or its mean, and the GP.
MODELS = ("mode", "mean", "gp")
#: Its cells, model x acquisition (:mod:`lfd_agents.learners.acquisitions`):
#: ``"mode-uncertainty"`` is the thesis's method ("active"), ``"mode-random"`` its random
#: baseline, ``"gp-uncertainty"`` the GP baseline (the same requests: the entropy of the
#: GP's predictive grows with its variance).
FACTORIAL = tuple(f"{model}-{acquisition}" for model in MODELS for acquisition in ACQUISITIONS)
#: The BayesianProMP's structure, studied with the thesis's acquisition beside the
#: factorial: a truncated Dirichlet-process mixture of up to 10 components instead of the
#: cap of 5 (sklearn's ``weight_concentration_prior_type="dirichlet_process"``), and the
#: weight prior's standard deviation 0.3 and 3 instead of 1 (the data's units).
MODEL_VARIANTS: dict[str, dict[str, Any]] = {
    "dp10": {
        "max_components": 10,
        "bgmm_params": {"weight_concentration_prior_type": "dirichlet_process"},
    },
    "prior0.3": {"weight_prior_std": 0.3},
    "prior3": {"weight_prior_std": 3.0},
}
#: The study's cells: the factorial, then each structure variant with the uncertainty.
STUDY_CELLS = FACTORIAL + tuple(f"{name}-uncertainty" for name in MODEL_VARIANTS)
#: The quick variant's cells: every acquisition once, the models in turn (every one is
#: run), and one structure variant.
QUICK_FACTORIAL = tuple(
    f"{MODELS[k % len(MODELS)]}-{acquisition}" for k, acquisition in enumerate(ACQUISITIONS)
) + ("dp10-uncertainty",)
#: The pre-registered configuration of each liquid task (context dimension -> study cell),
#: chosen on the development seeds of ``study-liquid-<d>d`` only and committed in a commit
#: of its own, whose message says it is the pre-registered choice, *before* the
#: confirmation ``confirm-liquid-<d>d`` runs (seeds 100-119, the thesis's test contexts).
#: None: not chosen yet (the confirmation refuses to run at full scale).
PREREGISTERED: dict[int, str | None] = {1: None, 2: None, 3: None}
#: The confirmation's baselines: the BGMM with random requests, the GP (the thesis's), and
#: the thesis's own configuration as its row.
CONFIRMATION_BASELINES = ("mode-random", "gp-uncertainty", "mode-uncertainty")


def confirmation_cells(dims: int, quick: bool) -> tuple[str, ...]:
    """The confirmation's cells: the pre-registered one first, then the baselines.

    Raises
    ------
    ValueError
        At full scale, if no configuration is pre-registered for ``dims``; the quick
        variant (a test of the pipeline) then confirms the thesis's configuration.
    """
    chosen = PREREGISTERED.get(dims)
    if chosen is None:
        if not quick:
            raise ValueError(
                f"no pre-registered configuration for the {dims}D liquid task: choose it on "
                f"the development seeds (lfd run study-liquid-{dims}d), commit it to "
                "lfd_agents.experiments.pouring.methods.PREREGISTERED in a commit of its own, "
                "then run the confirmation"
            )
        chosen = "mode-uncertainty"
    return tuple(dict.fromkeys((chosen, *CONFIRMATION_BASELINES)))


def confirmation_claims(dims: int, chosen: str) -> list[Claim]:
    """The confirmation's family: the chosen cell beats random and the GP after 10 and 20."""
    figure = f"confirm-{dims}d"
    quote = "the pre-registered configuration beats random requests and the GP"
    return [
        Claim(figure, quote, chosen, n, baseline, n)
        for baseline in ("mode-random", "gp-uncertainty")
        if baseline != chosen
        for n in (10, 20)
    ]


#: A teacher's demonstration counts as a success for the feasibility-aware acquisition when
#: its cost is at most this (units): twice the liquid oracle's tolerance of 0.5 unit.
FEASIBLE_COST = 1.0


def study_strategy(setup: ActiveLearningSetup, method: str) -> Acquisition:
    """The strategy of a cell of :data:`STUDY_CELLS` on ``setup``.

    The density is the test contexts'; the lookahead integrates over the entropy contexts
    (the box); the feasibility threshold is :data:`FEASIBLE_COST`; a structure variant
    (:data:`MODEL_VARIANTS`) predicts by the mode.
    """
    if method not in STUDY_CELLS:
        raise ValueError(f"unknown study cell {method!r}; choose one of {STUDY_CELLS}")
    model_name, acquisition = method.split("-", 1)
    model: Strategy = GPVariance()
    if model_name in MODEL_VARIANTS:
        model = EpistemicEntropy(BayesianProMP(**MODEL_VARIANTS[model_name]))
    elif model_name != "gp":
        model = EpistemicEntropy(BayesianProMP(prediction=model_name))
    contexts = setup.entropy_contexts if acquisition == "lookahead" else setup.test_contexts
    return Acquisition(model, acquisition, contexts=contexts, feasible_cost=FEASIBLE_COST)


def make_agent(setup: ActiveLearningSetup, method: str, seed: int) -> ActiveProMPAgent:
    """The agent of ``method`` (:data:`METHODS` or a :data:`STUDY_CELLS` cell) for ``setup``."""
    return active_promp_agent(
        setup.bundle,
        study_strategy(setup, method) if method in STUDY_CELLS else method,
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
        order), ``requested`` (n_requests, n_context) the contexts the agent asked for,
        ``eval_at``, ``costs`` (len(eval_at), n_test) task costs of ``predict`` on the test set,
        ``entropy`` (n_requests + 1,) mean epistemic entropy after 0 .. n_requests requests,
        ``stopping`` the statistics of :class:`~lfd_agents.experiments.stopping.StoppingStatistics`
        over the entropy contexts (n_requests values each),
        ``wall_s``, ``platform`` (:func:`lfd_envs.physics.simulation_platform`: runs repeat
        bit for bit only on the same MuJoCo build and processor).
    """
    bad = [k for k in eval_at if not 0 <= k <= n_requests]
    if bad:
        raise ValueError(f"eval_at has {bad}, outside [0, n_requests = {n_requests}]")
    start = time.perf_counter()
    env = setup.bundle.make_env()
    oracle = setup.bundle.teacher(setup.database, env)
    agent = make_agent(setup, method, seed)
    watch = StoppingStatistics(setup.entropy_contexts)
    history = run(
        agent,
        env,
        oracle,
        n_requests,
        initial=initial_contexts(setup, n_initial, seed),
        evaluate_at=[n_initial + k for k in eval_at],
        test_contexts=setup.test_contexts,
        seed=seed,
        callback=watch,
    )
    env.close()
    contexts, movements = agent.demonstration_data()
    entropy = entropy_curve(contexts, movements, setup.entropy_contexts, n_initial, seed)
    requested = [r.query.context for r in agent.results_ if r.query is not None]
    return {
        "method": method,
        "seed": seed,
        "contexts": contexts,
        "requested": np.array(requested, dtype=np.float64).reshape(-1, contexts.shape[1]),
        "eval_at": list(eval_at),
        "costs": np.asarray(history.eval_costs),
        "entropy": entropy,
        "stopping": watch.record(),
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


_ENTROPY = "our strategy outperforms the random strategy in terms of reduction of the epistemic uncertainties"  # noqa: E501

#: Every comparative sentence of the discussions of Figs. 4.7-4.9 (Section 4.4), quoted, per
#: context dimension; :func:`~lfd_agents.experiments.statistics.assess_claims` tests each
#: figure's as one Holm family.
CLAIMS: dict[int, list[Claim]] = {
    1: claims_at(
        "4.7",
        (_ENTROPY, "active", STAGES, "random", "better", "entropy"),
        (
            "our method significantly outperforms the random strategy in the beginning of the "
            "learning process (5 demonstrations)",
            "active", (5,), "random", "better", "cost",
        ),
        (
            "while afterwards the results are similar",
            "active", (10, 20), "random", "not worse", "cost",
        ),
        (
            "our method has less variance across experiments than the random strategy",
            "active", STAGES, "random", "less spread", "cost",
        ),
        (
            "our movement representation with a BGMM gives much better results than the GP "
            "approach as it achieves a significantly lower task cost at all stages",
            "active", ALL_STAGES, "gp", "better", "cost",
        ),
        (
            "our method also outperforms Conkey19",
            "active", ALL_STAGES, "conkey19", "better", "cost",
        ),
    ),
    2: claims_at(
        "4.8",
        (_ENTROPY, "active", STAGES, "random", "better", "entropy"),
        (
            "our BGMM approach significantly outperforms the GP baseline",
            "active", STAGES, "gp", "better", "cost",
        ),
        (
            "[the GP approach] then performs worse than the two approaches based on BGMMs",
            "random", (10, 20), "gp", "better", "cost",
        ),
        (
            "the Conkey19 approach performs similarly to our approach, though slightly worse",
            "conkey19", STAGES, "active", "not worse", "cost",
        ),
    )
    + [
        Claim(
            "4.8",
            "the model improved with 5 demonstrations obtained using our method achieves lower "
            "task cost than if the same model was improved with 10 demonstrations using the "
            "random strategy",
            "active", 5, "random", 10,
        ),
        Claim(
            "4.8",
            "10 actively gathered demonstrations contribute better to the task cost than 20 "
            "randomly gathered ones",
            "active", 10, "random", 20,
        ),
        Claim(
            "4.8",
            "the GP approach is on par with the BGMM-Random approach after 5 requested "
            "demonstrations",
            "gp", 5, "random", 5, "not worse",
        ),
    ],
    3: claims_at(
        "4.9",
        (_ENTROPY, "active", STAGES, "random", "better", "entropy"),
        (
            "this epistemic reduction correlates with a better task cost",
            "active", STAGES, "random", "better", "cost",
        ),
        (
            "our method outperforms the two alternative baselines from the literature by a "
            "very large margin",
            "active", STAGES, "gp", "better", "cost",
        ),
        (
            "our method outperforms the two alternative baselines from the literature by a "
            "very large margin",
            "active", STAGES, "conkey19", "better", "cost",
        ),
    ),
}  # fmt: skip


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
