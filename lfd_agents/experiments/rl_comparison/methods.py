"""Reinforcement learning against the learners from demonstration, on one task.

``lfd run rl-<task>`` runs, with these functions, on one task (a registered
:class:`~lfd_envs.bundle.TaskBundle` with RL settings, :class:`~lfd_envs.bundle.RLSettings`)
and its fixed test contexts,

* the task's learners from demonstration (:func:`lfd_agents.experiments.learners.make_learner`,
  through :func:`lfd_agents.run`), evaluated after their initial demonstrations, after
  :data:`LEARNER_COUNTS` and after ``n_demonstrations`` demonstrations;
* CMA-ES on the episodic action (:func:`run_cma`: a contextual policy, and one search per
  test context as the upper bound of search), ``PPO`` episodic
  (:class:`lfd_agents.learners.rl.EpisodicEnv`, its action scaling fitted to oracle
  demonstrations), and ``PPO`` and ``SAC`` step-based
  (:func:`lfd_agents.learners.rl.make_vec_env`) (:func:`run_rl`), evaluated every
  ``eval_every`` rollouts (training episodes) up to ``budget`` rollouts;

all through :func:`lfd_envs.execution.evaluate_movements` with the runner's evaluation
seed, and all stored as :class:`~lfd_agents.core.history.History` (``eval_n_demonstrations``,
``eval_n_executions`` = rollouts), so that :func:`lfd_agents.core.plotting.plot_histories`
draws them together. :func:`seed_curves`, :func:`rollouts_to_match` and
:func:`match_interval` then give, for each RL method, its per-seed learning curves and the
number of rollouts after which its median test cost first reaches the reference learner's
median cost with ``n_demonstrations`` demonstrations.

Choices (no thesis counterpart), per task in its bundle's RL settings:

* Learners: pouring, the Bayesian ProMP with active and with random contexts (chapter
  4, two random initial demonstrations); throwing, active imitation (chapter 5, two
  initial demonstrations); wiping, FMP from its one long demonstration (chapter 3:
  the wiping learner needs a single demonstration, so its reference is the cost after
  that one).
* Episodic ProMP bases: the learners' representation, ``n_basis`` evenly spread RBFs
  per movement column (pouring 20, throwing 30 over the 7 joints, wiping 40 over the
  tcp position for the 20-s episode), at the movement spec's sample times (wiping, whose
  movement has none: one sample per control period of the episode).
* Exploration: the episodic action's scale (``spread`` standard deviations of the
  demonstrations' weights), CMA-ES's ``sigma0`` and the episodic PPO's ``log_std_init``
  are the task's RL settings, chosen on development contexts by ``scripts/tune_rl.py``.
* Checkpoints: after every evaluation each RL run saves its model (and SAC's replay
  buffer; CMA-ES its search state) and its history under ``<out>/checkpoints``;
  ``resume=True`` continues from there (the rollouts since the last evaluation are run
  again).
"""

from __future__ import annotations

import pickle
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from lfd_agents.core.history import History
from lfd_agents.core.runner import EVAL_SEED, run
from lfd_agents.experiments.learners import make_learner
from lfd_agents.learners import rl
from lfd_agents.learners.cma_search import ContextualCMA, PerContextCMA
from lfd_agents.learners.rl import EpisodicEnv
from lfd_agents.primitives.basis import evenly_spread_rbf_basis, rbf_basis
from lfd_envs.bundle import RLSettings, TaskBundle
from lfd_envs.database import DemonstrationDatabase
from lfd_envs.execution import evaluate_movements
from lfd_envs.registration import task_bundles
from lfd_envs.storage import atomic_write

#: The RL methods: black-box search and episodic PPO on the episodic action, PPO and SAC
#: step-based.
RL_METHODS = ("CMA-ES", "CMA-ES-per-context", "PPO-episodic", "PPO", "SAC")
#: The methods searching with CMA-ES (:mod:`lfd_agents.learners.cma_search`).
CMA_METHODS = ("CMA-ES", "CMA-ES-per-context")


def comparison_tasks() -> list[str]:
    """Names of the registered tasks that take part in the RL comparison."""
    return [name for name, bundle in task_bundles().items() if bundle.rl is not None]


@dataclass(frozen=True, eq=False)
class Comparison:
    """One task of the RL comparison, as one variant sets it up (its knowledge: the bundle).

    Attributes
    ----------
    bundle : TaskBundle
        The task, with RL settings.
    database : DemonstrationDatabase or None
        The task's database (it answers the learners and the episodic demonstrations).
    quick : bool
        The quick variant (fewer test contexts, cheaper learners).
    test_contexts : ndarray of shape (n_test, n_context)
    """

    bundle: TaskBundle
    database: DemonstrationDatabase | None
    quick: bool
    test_contexts: NDArray[np.float64]

    @property
    def rl(self) -> RLSettings:
        """The task's RL settings."""
        assert self.bundle.rl is not None
        return self.bundle.rl

    @property
    def columns(self) -> tuple[str, ...]:
        """Movement columns of the episodic action."""
        return self.bundle.movement_spec.columns

    @property
    def time(self) -> NDArray[np.float64]:
        """Sample times of the episodic movement (s)."""
        spec = self.bundle.movement_spec
        if spec.time is not None:
            return np.asarray(spec.time)
        task = self.bundle.task
        n_steps = int(round(task.episode_duration / task.control_dt))
        return np.arange(n_steps, dtype=np.float64) * float(task.control_dt)

    def movement_bounds(self) -> tuple[NDArray[np.float64] | None, NDArray[np.float64] | None]:
        """The range the episodic movement is clipped to (None, None: unclipped)."""
        spec = self.bundle.movement_spec
        if not self.rl.clip_movements or spec.low is None or spec.high is None:
            return None, None
        return np.array(spec.low), np.array(spec.high)


def comparison(
    bundle: TaskBundle,
    *,
    database: DemonstrationDatabase | None = None,
    quick: bool = False,
    n_test: int | None = None,
) -> Comparison:
    """The :class:`Comparison` on ``bundle``'s task.

    ``n_test`` asks the task for that many test contexts; by default its RL settings'
    ``n_test`` (the whole test set if None), and in the quick variant the first ``first``
    of ``n_test`` of its RL settings' ``quick_test``.

    Raises
    ------
    ValueError
        If the task has no RL settings, or needs its database and none is given.
    """
    if bundle.rl is None:
        raise ValueError(f"the task {bundle.name!r} is not part of the RL comparison")
    if bundle.database is not None and database is None:
        raise ValueError(
            f"the {bundle.name} comparison needs its database ({bundle.database.name})"
        )
    if n_test is None and not quick:
        n_test = bundle.rl.n_test
    if n_test is not None:
        test = bundle.test_contexts(n_test, database)
    elif quick:
        asked, first = bundle.rl.quick_test
        test = bundle.test_contexts(asked, database)[:first]
    else:
        test = bundle.test_contexts(None, database)
    return Comparison(bundle, database, quick, np.asarray(test, dtype=np.float64))


# ---------------------------------------------------------------- learners


#: The demonstration counts the learners are evaluated at (and drawn as lines) besides
#: their first and last.
LEARNER_COUNTS = (5, 10, 20)


def run_learner(setup: Comparison, label: str, seed: int, n_demonstrations: int = 20) -> History:
    """One learner from demonstration, evaluated along its demonstrations.

    After its initial demonstrations, after :data:`LEARNER_COUNTS` and after
    ``n_demonstrations``. A learner that starts from no initial demonstration (FMP) asks
    for one: its single long demonstration.
    """
    agent, initial, oracle = make_learner(
        setup.bundle, label, seed, quick=setup.quick, database=setup.database
    )
    n_initial = initial if isinstance(initial, int) else len(initial)
    budget = 1 if n_initial == 0 else n_demonstrations - n_initial
    env = setup.bundle.make_env()
    history = run(
        agent,
        env,
        oracle,
        budget,
        initial=initial,
        evaluate_at=sorted(
            {max(n_initial, 1), n_initial + budget}
            | {c for c in LEARNER_COUNTS if n_initial < c < n_initial + budget}
        ),
        test_contexts=setup.test_contexts,
        seed=seed,
    )
    env.close()
    history.metadata.update({"method": label, "task": setup.bundle.name})
    return history


# ---------------------------------------------------------------------- RL


def demonstrations(setup: Comparison, n: int, seed: int) -> NDArray[np.float64]:
    """``n`` oracle demonstrations (n, T, len(columns)) resampled on ``setup.time``."""
    rng = np.random.default_rng([seed, 11])
    bundle, rl_settings = setup.bundle, setup.rl
    teacher: Any = bundle.teacher(setup.database)
    if rl_settings.episodic_teacher is not None:
        teacher = rl_settings.episodic_teacher(teacher, bundle.task)
    offset, salt = rl_settings.demonstration_stream
    out = []
    for context in bundle.draw_contexts(n, seed + offset, salt, setup.database):
        demonstration = teacher.demonstrate(context, rng)
        out.append(demonstration.trajectory.select(setup.columns).resample(setup.time).values)
    return np.array(out)


def episodic_basis(setup: Comparison) -> NDArray[np.float64]:
    """The episodic action's basis: the task's learner's RBFs, shape (T, n_basis)."""
    size, n_basis = setup.time.size, setup.rl.n_basis
    if setup.rl.basis == "chapter5":
        return rbf_basis(size, n_basis)
    return evenly_spread_rbf_basis(size, n_basis)


def episodic_env(setup: Comparison, n_demonstrations: int, seed: int) -> Any:
    """The task's :class:`~lfd_agents.learners.rl.EpisodicEnv`, scaled from demonstrations."""
    low, high = setup.movement_bounds()
    return EpisodicEnv.from_demonstrations(
        setup.bundle.make_env(),
        demonstrations(setup, n_demonstrations, seed),
        setup.columns,
        setup.time,
        basis=episodic_basis(setup),
        spread=setup.rl.spread,
        movement_low=low,
        movement_high=high,
    )


def _model_settings(
    method: str, quick: bool, rl_settings: RLSettings, n_envs: int = 1
) -> dict[str, Any]:
    """SB3 hyperparameters: the library's defaults, smaller batches for the quick runs.

    The step-based PPO collects SB3's default 2048 transitions per update over its
    ``n_envs`` worlds (``n_steps = 2048 // n_envs``).

    The episodic PPO explores at the action's scale: its initial log standard deviation
    is the task's :attr:`RLSettings.episodic_log_std` (SB3's default 0, a standard
    deviation of 1 on a ``[-1, 1]`` action, clips about a third of the components).
    """
    if method == "PPO-episodic":
        # One step per episode: short rollouts so that the policy updates every 32 episodes.
        return {
            "n_steps": 8 if quick else 32,
            "batch_size": 8 if quick else 32,
            "policy_kwargs": {"log_std_init": rl_settings.episodic_log_std},
        }
    if method == "PPO":
        return {"n_steps": 32, "batch_size": 32} if quick else {"n_steps": 2048 // n_envs}
    return {"learning_starts": 32, "batch_size": 32} if quick else {}


def run_rl(
    setup: Comparison,
    method: str,
    seed: int,
    *,
    budget: int,
    eval_every: int,
    n_demonstrations: int = 10,
    n_envs: int = 2,
    quick: bool = False,
    checkpoint: str | Path | None = None,
    resume: bool = False,
    progress_bar: bool = False,
    torch_threads: int | None = 1,
) -> History:
    """Train ``method`` for ``budget`` rollouts, evaluating every ``eval_every`` rollouts.

    Step-based methods train on :func:`~lfd_agents.learners.rl.make_vec_env` with ``n_envs``
    worlds of the id's native vector env (in this process); the episodic one
    on one :class:`~lfd_agents.learners.rl.EpisodicEnv`. A rollout is one finished training
    episode. The history's ``eval_n_executions`` are rollouts and its
    ``eval_n_demonstrations`` the demonstrations used (the episodic scaling's).
    ``torch_threads``: PyTorch's threads while training (restored after; None: left as
    they are). One by default: the runner runs one run per core, and two runs of two
    threads each on 2 cores trained SAC 4x slower here than one thread each.
    """
    import stable_baselines3 as sb3
    import torch
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv

    if method not in RL_METHODS:
        raise ValueError(f"method must be one of {RL_METHODS}, found {method!r}")
    if budget < 1 or eval_every < 1:
        raise ValueError(f"budget and eval_every must be >= 1, found {budget}, {eval_every}")
    algorithm = method.split("-")[0]
    env_id = setup.bundle.env_id
    eval_env = gym.make(env_id)
    if method == "PPO-episodic":
        episodic = episodic_env(setup, n_demonstrations, seed)
        train_env: Any = DummyVecEnv([lambda: episodic])
        train_env.seed(seed)
        n_demos = n_demonstrations
        max_steps = 1

        def movement_at(model: Any) -> Callable[[NDArray[np.float64]], Any]:
            return episodic.movement_at(model)
    else:
        train_env = rl.make_vec_env(env_id, n_envs, seed=seed)
        n_demos = 0
        spec = gym.spec(env_id)
        max_steps = int(spec.max_episode_steps or 1000)

        def movement_at(model: Any) -> Callable[[NDArray[np.float64]], Any]:
            return rl.StepPolicy(model).movement_at

    folder = None if checkpoint is None else Path(checkpoint)
    model_path = None if folder is None else folder / "model.zip"
    buffer_path = None if folder is None else folder / "replay_buffer.pkl"
    history_path = None if folder is None else folder / "history"
    model: Any
    if resume and model_path is not None and model_path.exists():
        assert history_path is not None and buffer_path is not None
        model = getattr(sb3, algorithm).load(model_path, env=train_env)
        if buffer_path.exists():
            model.load_replay_buffer(buffer_path)
        history = History.load(history_path)
        history.metadata["budget_rollouts"] = budget
    else:
        model = rl.make_model(
            algorithm, train_env, seed=seed, **_model_settings(method, quick, setup.rl, n_envs)
        )
        history = History(
            test_contexts=setup.test_contexts,
            metadata={
                "method": method,
                "task": setup.bundle.name,
                "env": env_id,
                "seed": seed,
                "budget_rollouts": budget,
                "eval_every": eval_every,
                "n_envs": 1 if method == "PPO-episodic" else n_envs,
                "settings": _model_settings(method, quick, setup.rl, n_envs),
            },
        )
    start = time.perf_counter()

    def evaluate(rollouts: int) -> None:
        costs = evaluate_movements(
            eval_env, movement_at(model), setup.test_contexts, seed=EVAL_SEED
        )
        history.add_evaluation(n_demos, rollouts, costs)
        if folder is not None:
            assert model_path is not None and history_path is not None
            folder.mkdir(parents=True, exist_ok=True)
            model.save(model_path)
            if hasattr(model, "save_replay_buffer"):
                model.save_replay_buffer(buffer_path)
            history.save(history_path)

    done = int(history.eval_n_executions[-1]) if history.eval_n_executions.size else 0
    if history.eval_n_executions.size == 0:
        evaluate(0)

    # Evaluate at every multiple of eval_every and at the budget itself.
    pending = sorted(c for c in {*range(eval_every, budget + 1, eval_every), budget} if c > done)

    class Evaluations(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.rollouts = done

        def _on_step(self) -> bool:
            self.rollouts += int(np.sum(self.locals["dones"]))
            while pending and self.rollouts >= pending[0]:
                evaluate(pending.pop(0))
            return bool(pending)

    threads = torch.get_num_threads()
    if torch_threads is not None:
        torch.set_num_threads(torch_threads)
    try:
        if done < budget:
            model.learn(
                total_timesteps=(budget - done + n_envs) * max_steps + 10_000,
                callback=Evaluations(),
                reset_num_timesteps=done == 0,
                progress_bar=progress_bar,
            )
    finally:
        torch.set_num_threads(threads)
    train_env.close()
    eval_env.close()
    history.metadata["wall_s"] = history.metadata.get("wall_s", 0.0) + time.perf_counter() - start
    history.metadata["num_timesteps"] = int(model.num_timesteps)
    return history


#: Reset seeds of the search's training rollouts: ``TRAIN_SEED + rollouts so far + k``
#: (apart from the evaluations' :data:`~lfd_agents.core.runner.EVAL_SEED`).
TRAIN_SEED = 1_000_000


def run_cma(
    setup: Comparison,
    method: str,
    seed: int,
    *,
    budget: int,
    eval_every: int,
    n_demonstrations: int = 10,
    sigma0: float | None = None,
    popsize: int | None = None,
    n_threads: int = 1,
    checkpoint: str | Path | None = None,
    resume: bool = False,
) -> History:
    """CMA-ES on the task's :class:`EpisodicEnv` for ``budget`` rollouts.

    ``"CMA-ES"``: :class:`~lfd_agents.learners.cma_search.ContextualCMA`, trained on
    contexts drawn from the task's distribution each generation
    (:meth:`TaskBundle.draw_contexts`), evaluated as its mean policy.
    ``"CMA-ES-per-context"``: :class:`~lfd_agents.learners.cma_search.PerContextCMA` on the
    test contexts, ``ceil(budget / n_test)`` rollouts each (``budget`` summed), evaluated
    as every context's search mean at its own context. Evaluations on the test contexts
    with the runner's evaluation seed, after every generation that passes a multiple of
    ``eval_every`` rollouts (and at the end); they are not counted as rollouts. The
    action scaling is the episodic PPO's (``n_demonstrations`` oracle demonstrations).
    ``sigma0`` defaults to the task's RL settings' (:attr:`RLSettings.cma_sigma0`);
    ``popsize`` to cma's ``4 + 3 ln n`` (the quick variants use fewer).
    ``checkpoint``: a folder where the search state and the history are saved after every
    evaluation (one pickle, written atomically); ``resume=True`` continues from it.
    """
    if method not in CMA_METHODS:
        raise ValueError(f"method must be one of {CMA_METHODS}, found {method!r}")
    if budget < 1 or eval_every < 1:
        raise ValueError(f"budget and eval_every must be >= 1, found {budget}, {eval_every}")
    sigma = setup.rl.cma_sigma0 if sigma0 is None else float(sigma0)
    episodic = episodic_env(setup, n_demonstrations, seed)
    env, test = episodic.env, setup.test_contexts
    n_action = int(episodic.action_space.shape[0])
    folder = None if checkpoint is None else Path(checkpoint)
    # The search state and the history in one file, written atomically: always consistent.
    state_path = None if folder is None else folder / "search.pkl"
    search: Any
    if resume and state_path is not None and state_path.exists():
        state = pickle.loads(state_path.read_bytes())
        search, history = state["search"], state["history"]
        history.metadata["budget_rollouts"] = budget
        if method == "CMA-ES-per-context":  # a larger budget gives every context more
            search.budget_per_context = -(-budget // len(test))
            history.metadata["settings"]["budget_per_context"] = search.budget_per_context
    else:
        if method == "CMA-ES":
            search = ContextualCMA(
                n_action,
                episodic.context_box,
                sigma,
                contexts_per_generation=setup.rl.cma_contexts,
                seed=seed,
                popsize=popsize,
            )
        else:
            per_context = -(-budget // len(test))
            search = PerContextCMA(n_action, test, sigma, per_context, seed=seed, popsize=popsize)
        history = History(
            test_contexts=test,
            metadata={
                "method": method,
                "task": setup.bundle.name,
                "env": setup.bundle.env_id,
                "seed": seed,
                "budget_rollouts": budget,
                "eval_every": eval_every,
                "settings": {
                    "sigma0": sigma,
                    "contexts_per_generation": setup.rl.cma_contexts
                    if method == "CMA-ES"
                    else None,
                    "budget_per_context": None if method == "CMA-ES" else -(-budget // len(test)),
                    "spread": setup.rl.spread,
                    "popsize": popsize,
                },
            },
        )

    def evaluate(actions: NDArray[np.float64], contexts: NDArray[np.float64]) -> Any:
        movements = [episodic.movement(a) for a in actions]
        return evaluate_movements(
            env, movements, contexts, seed=TRAIN_SEED + search.rollouts, n_threads=n_threads
        )

    def evaluate_mean() -> None:
        if method == "CMA-ES":
            actions = search.mean_actions(test)
        else:
            actions = search.mean_actions()
        movements = [episodic.movement(a) for a in actions]
        costs = evaluate_movements(env, movements, test, seed=EVAL_SEED, n_threads=n_threads)
        history.add_evaluation(n_demonstrations, search.rollouts, costs)
        history.metadata["restarts"] = search.restarts
        if state_path is not None:
            state_path.parent.mkdir(parents=True, exist_ok=True)
            state = {"search": search, "history": history}
            atomic_write(state_path, lambda file: pickle.dump(state, file))

    start = time.perf_counter()
    if history.eval_n_executions.size == 0:
        evaluate_mean()

    def finished() -> bool:
        if method == "CMA-ES":
            return bool(search.rollouts >= budget)
        return bool(search.done)

    while not finished():
        before = search.rollouts
        if method == "CMA-ES":
            contexts = setup.bundle.draw_contexts(
                setup.rl.cma_contexts, seed * 100_003 + search.generations, 17, setup.database
            )
            search.generation(evaluate, contexts)
        else:
            search.generation(evaluate)
        if search.rollouts // eval_every > before // eval_every or finished():
            evaluate_mean()
    env.close()
    history.metadata["wall_s"] = history.metadata.get("wall_s", 0.0) + time.perf_counter() - start
    return history


# ------------------------------------------------------------- summaries


def seed_curves(histories: Sequence[History]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Every run's mean test cost on the union of their evaluation points (rollouts).

    A run's cost at ``g`` rollouts is that of its last evaluation at or before ``g``: the
    policy it had after ``g`` rollouts (runs evaluate after the generation or episode
    that passes a multiple of ``eval_every``, so their points differ a little). Returns
    ``(grid, costs)`` with ``costs`` of shape (n_runs, len(grid)); every run is evaluated
    at 0 rollouts, so no entry is missing.
    """
    if not histories:
        raise ValueError("seed_curves needs at least one history")
    grid = np.unique(np.concatenate([h.eval_n_executions for h in histories]))
    rows = []
    for h in histories:
        x, cost = np.asarray(h.eval_n_executions), h.mean_eval_costs
        index = np.searchsorted(x, grid, side="right") - 1
        if np.any(index < 0):
            raise ValueError("every history must be evaluated at 0 rollouts")
        rows.append(cost[index])
    return grid.astype(np.int64), np.array(rows)


def learner_costs(histories: Sequence[History], at: Sequence[int]) -> NDArray[np.float64]:
    """Each learner run's mean test cost after ``at`` demonstrations, (n_runs, len(at)).

    The last evaluation with at most that many demonstrations (a learner evaluated from
    its initial demonstrations on).
    """
    out = np.empty((len(histories), len(at)))
    for i, h in enumerate(histories):
        n = np.asarray(h.eval_n_demonstrations)
        for j, count in enumerate(at):
            done = np.flatnonzero(n <= count)
            if done.size == 0:
                raise ValueError(f"run {i} has no evaluation with at most {count} demonstrations")
            out[i, j] = h.mean_eval_costs[done[-1]]
    return out


def rollouts_to_match(
    grid: NDArray[np.int64], costs: NDArray[np.float64], target: float
) -> int | None:
    """The first rollout count at which the median over runs is <= ``target`` (None: never)."""
    hits = np.flatnonzero(np.median(costs, axis=0) <= target)
    return None if hits.size == 0 else int(grid[hits[0]])


def match_interval(
    grid: NDArray[np.int64],
    costs: NDArray[np.float64],
    reference: NDArray[np.float64],
    *,
    level: float = 0.9,
    n_boot: int = 2000,
    seed: int = 0,
) -> tuple[int | None, int | None]:
    """Bootstrap interval of :func:`rollouts_to_match` over seeds.

    Both the RL runs (rows of ``costs``) and the learner runs giving the target
    (``reference``, one cost per run: the target is their median) are resampled with
    replacement, ``n_boot`` times; the interval is the ``(1 - level) / 2`` and
    ``(1 + level) / 2`` percentiles of the resampled rollouts to match, "never" counting
    as beyond the budget. ``None`` for a bound beyond the budget ("not within N").
    """
    if not 0 < level < 1:
        raise ValueError(f"level must be in (0, 1), found {level!r}")
    rng = np.random.default_rng(seed)
    n, m = len(costs), len(reference)
    values = np.empty(n_boot)
    for b in range(n_boot):
        target = float(np.median(reference[rng.integers(0, m, m)]))
        found = rollouts_to_match(grid, costs[rng.integers(0, n, n)], target)
        values[b] = np.inf if found is None else found
    low = np.percentile(values, 50 * (1 - level), method="lower")
    high = np.percentile(values, 50 * (1 + level), method="higher")
    return (None if np.isinf(low) else int(low)), (None if np.isinf(high) else int(high))


__all__ = [
    "CMA_METHODS",
    "LEARNER_COUNTS",
    "RL_METHODS",
    "TRAIN_SEED",
    "Comparison",
    "comparison",
    "comparison_tasks",
    "demonstrations",
    "episodic_basis",
    "episodic_env",
    "learner_costs",
    "match_interval",
    "rollouts_to_match",
    "seed_curves",
    "run_cma",
    "run_learner",
    "run_rl",
]
