"""The experiments of thesis chapter 4 as library functions (the catalogue runs them).

* :func:`pouring_setup` and :func:`run_method`: one active-learning run of a method
  (Active, Random, GP, Conkey19, Min-Lik) on ``lfd/PandaPouring{1,2,3}D-v0`` (the
  thesis's granular world, costs in balls) or ``-v1`` (the liquid, costs in units):
  2 initial demonstrations, then requested ones; the task cost of ``predict``
  executed on a fixed test set at given numbers of requested demonstrations, and the
  mean epistemic entropy over the context space after every demonstration.
* :func:`summarise`, and :func:`lfd_agents.experiments.statistics.compare`: medians,
  one-sided Mann-Whitney tests (the thesis's) and paired Wilcoxon signed-rank tests over
  the seeds (each seed's methods share their initial demonstrations); the (method, seed)
  runs are listed in :mod:`lfd_agents.experiments.catalogue`.
* :func:`entropy_maps`: Fig. 4.10, the entropy over the 2D context space during the
  first iterations.
* :func:`toy_dataset`, :func:`toy_uncertainties`, :func:`toy_gp`: Figs. 4.3 and 4.4;
  :func:`coin_entropies`: the coin example of Section 4.5.1.

The entropy curve is, for every method, the mean epistemic entropy of a
:class:`~lfd_agents.BayesianProMP` (same seed) fitted to the demonstrations that
method gathered: the same yardstick for all, and for Active and Random exactly their
own model. The test sets: the 1D database contexts, a 5 x 5 grid in
2D, a fixed random set in 3D drawn from its own seed (:data:`TEST_SEED_3D`), which
nothing else uses.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.mixture import BayesianGaussianMixture

from lfd_agents.core.protocol import Result
from lfd_agents.core.runner import run
from lfd_agents.learners.active import ActiveProMPAgent, make_strategy
from lfd_agents.maths.mixtures import gmm_entropy_lower_bound
from lfd_agents.primitives.bayesian_promp import BayesianProMP, t_mixture_from_bgmm
from lfd_envs.context_box import ContextBox
from lfd_envs.domains.pouring import PouringDatabase, pouring_env_id
from lfd_envs.environment import unwrap
from lfd_envs.oracle import DatabaseOracle
from lfd_envs.physics import simulation_platform

#: The methods of thesis Figs. 4.7-4.9.
METHODS = ("active", "random", "gp", "conkey19")
#: Numbers of requested demonstrations at which the task cost is measured.
EVAL_AT = (0, 5, 10, 15, 20)
#: Seed of the 3D test contexts and of the 3D entropy contexts (used by nothing else).
TEST_SEED_3D = 20_240_406
ENTROPY_SEED_3D = 20_240_407


@dataclass(frozen=True)
class PouringSetup:
    """Everything a run on one pouring env needs.

    Attributes
    ----------
    dims : int
    env_id : str
        ``lfd/PandaPouring{dims}D-v0`` (granular) or ``-v1`` (liquid).
    context_low, context_high : ndarray of shape (dims,)
    candidates : ndarray of shape (n, dims) or None
        Grid of requestable contexts (the database's); None: TPE over the box.
    database : PouringDatabase or None
        Answers requests (1D, 2D); None: the env's oracle demonstrates (3D).
    test_contexts : ndarray of shape (n_test, dims)
    entropy_contexts : ndarray of shape (n_entropy, dims)
        Where the mean epistemic entropy is averaged.
    columns : tuple of str
        Movement columns.
    movement_low, movement_high : ndarray or None
        Bounds the predictions are clipped to (the task's ``movement_spec``).
    time : ndarray of shape (T,)
        Sample times of the movements (the thesis's 100 samples over 6 s).
    n_evaluations : int
        TPE evaluations per request (3D).
    """

    dims: int
    env_id: str
    context_low: NDArray[np.float64]
    context_high: NDArray[np.float64]
    candidates: NDArray[np.float64] | None
    database: PouringDatabase | None
    test_contexts: NDArray[np.float64]
    entropy_contexts: NDArray[np.float64]
    columns: tuple[str, ...]
    movement_low: NDArray[np.float64] | None
    movement_high: NDArray[np.float64] | None
    time: NDArray[np.float64]
    n_evaluations: int = 100

    @property
    def box(self) -> ContextBox:
        """The context box."""
        return ContextBox(self.context_low, self.context_high, owner=self.env_id)


def pouring_setup(
    dims: int,
    *,
    database: PouringDatabase | None = None,
    n_test: int | None = None,
    n_evaluations: int = 100,
    version: int = 0,
) -> PouringSetup:
    """The thesis's setup of the ``dims``-D pouring experiment.

    Parameters
    ----------
    dims : {1, 2, 3}
    database : PouringDatabase, optional
        Required for 1D and 2D (its contexts are the candidates, and in 1D the test set);
        recorded in the same world (``version``).
    n_test : int, optional
        Test contexts: 1D, every k-th database context to keep about ``n_test``
        (default all); 2D, an ``n x n`` grid with ``n = sqrt(n_test)`` (default 5 x 5);
        3D, ``n_test`` random contexts (default 25).
    n_evaluations : int, default 100
        TPE evaluations per request (3D).
    version : {0, 1}, default 0
        The world: 0 the granular ``lfd/PandaPouring{dims}D-v0``, 1 the liquid ``-v1``.
    """
    env_id = pouring_env_id(dims, version)
    base = unwrap(gym.make(env_id))
    box = ContextBox.from_space(base.context_space, env_id)
    spec = base.task.movement_spec
    base.close()
    if spec.time is None:
        raise RuntimeError(f"{env_id} declares no movement time")
    if dims in (1, 2):
        if database is None or database.dims != dims:
            raise ValueError(f"the {dims}D experiment needs the {dims}D pouring database")
        if database.version != version:
            raise ValueError(
                f"the database was recorded in {database.env_id}, the setup is on {env_id}"
            )
        candidates: NDArray[np.float64] | None = np.asarray(database.contexts)
        assert candidates is not None
        entropy_contexts = candidates
        if dims == 1:
            step = 1 if n_test is None else max(1, len(candidates) // n_test)
            test = candidates[::step]
        else:
            side = 5 if n_test is None else max(2, int(round(np.sqrt(n_test))))
            test = box.grid(side)
    else:
        candidates, database = None, None
        test = box.sample(np.random.default_rng(TEST_SEED_3D), n_test or 25)
        entropy_contexts = box.sample(np.random.default_rng(ENTROPY_SEED_3D), 200)
    return PouringSetup(
        dims,
        env_id,
        np.array(box.low),
        np.array(box.high),
        candidates,
        database,
        test,
        entropy_contexts,
        spec.columns,
        None if spec.low is None else np.array(spec.low),
        None if spec.high is None else np.array(spec.high),
        np.array(spec.time),
        n_evaluations,
    )


def make_agent(setup: PouringSetup, method: str, seed: int) -> ActiveProMPAgent:
    """The agent of ``method`` for ``setup``."""
    return ActiveProMPAgent(
        make_strategy(method),
        context_low=setup.context_low,
        context_high=setup.context_high,
        candidates=setup.candidates,
        n_evaluations=setup.n_evaluations,
        columns=setup.columns,
        duration=float(setup.time[-1] - setup.time[0]),
        n_samples=setup.time.size,
        movement_low=setup.movement_low,
        movement_high=setup.movement_high,
        random_state=seed,
    )


def initial_contexts(setup: PouringSetup, n: int, seed: int) -> NDArray[np.float64]:
    """``n`` random initial contexts: database contexts (1D, 2D) or uniform in the box (3D)."""
    rng = np.random.default_rng([seed, 4])
    if setup.candidates is not None:
        return setup.candidates[rng.choice(len(setup.candidates), size=n, replace=False)]
    return setup.box.sample(rng, n)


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
    setup: PouringSetup,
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
    env = gym.make(setup.env_id)
    oracle: Any = (
        DatabaseOracle(setup.database) if setup.database is not None else unwrap(env).oracle
    )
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
            "median_cost": np.median(costs, axis=0),
            "q25_cost": np.percentile(costs, 25, axis=0),
            "q75_cost": np.percentile(costs, 75, axis=0),
            "seed_entropy": entropy,
            "median_entropy": np.median(entropy, axis=0),
            "q25_entropy": np.percentile(entropy, 25, axis=0),
            "q75_entropy": np.percentile(entropy, 75, axis=0),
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


def entropy_maps(
    database: PouringDatabase, seed: int = 0, n_iterations: int = 3, resolution: int = 40
) -> list[dict[str, Any]]:
    """Fig. 4.10: the epistemic entropy over the 2D context space at the first iterations.

    Returns, per iteration, the demonstrated contexts, the next requested context, the
    entropy on a ``resolution x resolution`` grid and the components' context marginals
    (locations and 2 x 2 scale matrices of the predictive's Student-t components: a
    component holding one demonstration has 2 degrees of freedom and no covariance).
    """
    setup = pouring_setup(2, database=database)
    setup_grid = setup.box.grid(resolution)
    oracle = DatabaseOracle(database)
    agent = make_agent(setup, "active", seed)
    rng = np.random.default_rng([seed, 4])
    first = database.contexts[rng.choice(len(database), size=2, replace=False)]
    agent.add_results([Result(None, oracle.demonstrate(c, rng)) for c in first])
    frames = []
    for _ in range(n_iterations):
        query = agent.ask()
        model = agent.strategy_.model_
        mixture = model.mixture_.marginal(model.context_indices)
        frames.append(
            {
                "demonstrated": np.array([r.context for r in agent.results_]),
                "next": np.asarray(query.context),
                "grid": setup_grid,
                "entropy": model.epistemic_entropy(setup_grid),
                "component_means": mixture.means,
                "component_scales": mixture.scales,
                "component_weights": mixture.weights,
            }
        )
        assert query.context is not None
        agent.tell(Result(query, oracle.demonstrate(query.context, rng)))
    return frames


# ------------------------------------------------------------ Figs. 4.3, 4.4


def toy_dataset(seed: int = 0, n_per_cluster: int = 30) -> tuple[NDArray[np.float64], ...]:
    """Fig. 4.3a: ``y = x`` with high noise for x in [-4, -1] and low noise in [2, 5]."""
    rng = np.random.default_rng(seed)
    x_left = rng.uniform(-4.0, -1.0, n_per_cluster)
    x_right = rng.uniform(2.0, 5.0, n_per_cluster)
    y_left = x_left + rng.normal(0.0, 1.0, n_per_cluster)
    y_right = x_right + rng.normal(0.0, 0.1, n_per_cluster)
    return np.concatenate([x_left, x_right]), np.concatenate([y_left, y_right])


def toy_uncertainties(
    x: ArrayLike, y: ArrayLike, query: ArrayLike, seed: int = 0
) -> dict[str, NDArray[np.float64]]:
    """Figs. 4.3b-e: a 2-component BGMM on (x, y); MAP, aleatoric/epistemic std, entropies.

    The entropies are the closed-form lower bounds of the aleatoric, epistemic and full
    (aleatoric + epistemic) conditionals, each moment-matched to a GMM.
    """
    data = np.column_stack([np.asarray(x, float), np.asarray(y, float)])
    bgmm = BayesianGaussianMixture(n_components=2, covariance_type="full", random_state=seed)
    mixture, _ = t_mixture_from_bgmm(bgmm.fit(data))
    q = np.asarray(query, dtype=np.float64)[:, None]
    conditional = mixture.condition([0], q)
    weights, means = conditional.weights, conditional.means
    factor = conditional.dofs / (conditional.dofs - 2)
    aleatoric = factor[None, :, None, None] * conditional.aleatoric()
    _, _, epistemic = conditional.epistemic_gmm()
    best = np.argmax(weights, axis=1)
    rows = np.arange(len(q))
    return {
        "query": q[:, 0],
        "map": means[rows, best, 0],
        "aleatoric_std": np.sqrt(np.einsum("mk,mk->m", weights, aleatoric[:, :, 0, 0])),
        "epistemic_std": np.sqrt(np.einsum("mk,mk->m", weights, epistemic[:, :, 0, 0])),
        "entropy_aleatoric": gmm_entropy_lower_bound(weights, means, aleatoric),
        "entropy_epistemic": gmm_entropy_lower_bound(weights, means, epistemic),
        "entropy_total": gmm_entropy_lower_bound(weights, means, aleatoric + epistemic),
        "component_means": mixture.means,
        "component_covariances": mixture.covariances(),
    }


def toy_gp(
    x: ArrayLike, y: ArrayLike, query: ArrayLike, noise_std: float
) -> dict[str, NDArray[np.float64]]:
    """Fig. 4.4: a GP (squared-exponential, zero mean, fixed noise) on the toy data.

    The kernel's amplitude and length scale are fitted by marginal likelihood within
    bounds (length scale 0.5-20) for the given noise, as the thesis does not state them.
    """
    kernel = ConstantKernel(1.0, (1e-2, 1e3)) * RBF(2.0, (0.5, 20.0)) + WhiteKernel(
        noise_std**2, "fixed"
    )
    with warnings.catch_warnings():
        # With the low noise the length scale goes to its bound to fit the noisy cluster:
        # that is the point of the figure, not a problem to report.
        warnings.simplefilter("ignore", ConvergenceWarning)
        gp = GaussianProcessRegressor(kernel, random_state=0).fit(np.asarray(x, float)[:, None], y)
    mean, std = gp.predict(np.asarray(query, float)[:, None], return_std=True)
    return {"query": np.asarray(query, float), "mean": mean, "std": std, "kernel": str(gp.kernel_)}


def coin_entropies() -> dict[str, float]:
    """Section 4.5.1: outcome entropies of the fair gold coin and the tricked silver coin."""

    def entropy(p: Sequence[float]) -> float:
        q = np.asarray(p, dtype=np.float64)
        return float(-np.sum(q * np.log(q)))

    gold = entropy([0.5, 0.5])
    silver = 0.5 * entropy([0.6, 0.4]) + 0.5 * entropy([0.7, 0.3])
    return {"gold": gold, "silver": silver}
