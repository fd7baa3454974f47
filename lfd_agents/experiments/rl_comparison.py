"""Reinforcement learning against the learners from demonstration, on one task.

``scripts/compare_rl.py`` runs, with these functions, on one task and its fixed test contexts,

* the task's learners from demonstration (through :func:`lfd_agents.run`), evaluated
  after 1 .. ``n_demonstrations`` demonstrations;
* ``PPO`` and ``SAC`` step-based (:func:`lfd_agents.learners.rl.make_vec_env`) and ``PPO``
  episodic (:class:`lfd_agents.learners.rl.EpisodicEnv`, its action scaling fitted to
  ``n_demonstrations`` oracle demonstrations), evaluated every ``eval_every`` rollouts
  (training episodes) up to ``budget`` rollouts;

all through :func:`lfd_envs.execution.evaluate_movements` with the runner's evaluation
seed, and all stored as :class:`~lfd_agents.core.history.History` (``eval_n_demonstrations``,
``eval_n_executions`` = rollouts), so that :func:`lfd_agents.core.plotting.plot_histories`
draws them together. :func:`rollouts_to_match` then gives, for each RL method, the
number of rollouts after which its mean test cost (over seeds) first reaches the best
learner's cost with ``n_demonstrations`` demonstrations.

Choices (no thesis counterpart):

* Learners: pouring, the Bayesian ProMP with active and with random contexts (chapter
  4, two random initial demonstrations); throwing, active imitation (chapter 5, two
  initial demonstrations); wiping, FMP from its one long demonstration (chapter 3:
  the wiping learner needs a single demonstration, so its reference is the cost after
  that one).
* Episodic ProMP bases: the learners' representation, ``n_basis`` evenly spread RBFs
  per movement column (pouring 20, throwing 30 over the 7 joints, wiping 40 over the
  tcp position for the 20-s episode).
* Checkpoints: after every evaluation each RL run saves its model (and SAC's replay
  buffer) and its history under ``<out>/checkpoints``; ``resume=True`` continues from
  there (the rollouts since the last evaluation are run again).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from lfd_agents.core.history import History
from lfd_agents.core.protocol import Agent
from lfd_agents.core.runner import EVAL_SEED, run
from lfd_agents.experiments import chapter4, chapter5
from lfd_agents.experiments.chapter3 import FixedDurationOracle, wiping_starts
from lfd_agents.experiments.chapter5 import throwing_agent_kwargs
from lfd_agents.learners import rl
from lfd_agents.learners.rhythmic import FMPAgent
from lfd_agents.learners.rl import EpisodicEnv
from lfd_agents.primitives.basis import evenly_spread_rbf_basis, rbf_basis
from lfd_envs.domains.throwing.task import evaluation_goals
from lfd_envs.environment import unwrap
from lfd_envs.execution import evaluate_movements
from lfd_envs.oracle import DatabaseOracle

TASKS = ("wiping", "pouring1d", "pouring2d", "pouring3d", "throwing")
RL_METHODS = ("PPO", "SAC", "PPO-episodic")


@dataclass
class ComparisonTask:
    """What one comparison needs about a task.

    Attributes
    ----------
    name, env_id : str
    test_contexts : ndarray of shape (n_test, n_context)
    columns : tuple of str
        Movement columns of the episodic action.
    time : ndarray of shape (T,)
        Sample times of the episodic movement (s).
    n_basis : int
        RBFs per column of the episodic action.
    basis : str
        ``"evenly_spread"`` (chapter 4's RBFs) or ``"chapter5"`` (centres from ``-2h``
        to ``T + 2h``).
    movement_low, movement_high : ndarray or None
        Bounds the episodic movement is clipped to.
    oracle : object
        Answers ``demonstrate(context, rng)`` (the env's oracle or a database).
    learners : dict of str to callable
        ``learner(seed) -> (agent, initial, oracle)``: a fresh learner, its initial
        demonstrations (contexts, or their number) and who demonstrates to it.
    demonstration_contexts : callable
        ``(n, seed) -> contexts`` of the demonstrations the episodic scaling is fitted to.
    """

    name: str
    env_id: str
    test_contexts: NDArray[np.float64]
    columns: tuple[str, ...]
    time: NDArray[np.float64]
    n_basis: int
    basis: str
    movement_low: NDArray[np.float64] | None
    movement_high: NDArray[np.float64] | None
    oracle: Any
    learners: dict[str, Callable[[int], tuple[Agent, Any, Any]]]
    demonstration_contexts: Callable[[int, int], NDArray[np.float64]]
    settings: dict[str, Any] = field(default_factory=dict)


def comparison_task(
    name: str, *, database: Any = None, quick: bool = False, n_test: int | None = None
) -> ComparisonTask:
    """The :class:`ComparisonTask` of ``name`` (one of :data:`TASKS`).

    ``database``: the pouring database (1D, 2D) or the throwing database. ``quick``:
    fewer test contexts and cheaper learners (for tests).
    """
    if name not in TASKS:
        raise ValueError(f"task must be one of {TASKS}, found {name!r}")
    if name == "wiping":
        return _wiping_task(quick, n_test)
    if name == "throwing":
        return _throwing_task(database, quick, n_test)
    return _pouring_task(int(name[-2]), database, quick, n_test)


def _wiping_task(quick: bool, n_test: int | None) -> ComparisonTask:

    base = unwrap(gym.make("lfd/PandaWiping-v0"))
    n_steps = int(round(base.task.episode_duration / base.task.control_dt))
    test = wiping_starts()[: n_test or (2 if quick else None)]
    # The FMP learns from one long demonstration; the episodic scaling from 20-s ones.
    teacher = base.oracle
    long_demo = FixedDurationOracle(teacher, 30.0) if quick else teacher
    episode = FixedDurationOracle(teacher, base.task.episode_duration)

    def fmp(seed: int) -> tuple[Agent, Any, Any]:
        return FMPAgent(n_steps=n_steps, random_state=seed), 0, long_demo

    box = base.task.context_box
    return ComparisonTask(
        name="wiping",
        env_id="lfd/PandaWiping-v0",
        test_contexts=test,
        columns=tuple(base.task.movement_columns),
        time=np.arange(n_steps, dtype=np.float64) * float(base.task.control_dt),
        n_basis=40,
        basis="evenly_spread",
        movement_low=None,
        movement_high=None,
        oracle=episode,
        learners={"FMP": fmp},
        demonstration_contexts=lambda n, seed: box.sample(np.random.default_rng([seed, 9]), n),
        settings={"fmp_demonstration_s": 30.0 if quick else "oracle default (120)"},
    )


def _pouring_task(dims: int, database: Any, quick: bool, n_test: int | None) -> ComparisonTask:

    setup = chapter4.pouring_setup(
        dims,
        database=database,
        n_test=n_test or (4 if quick else None),
        n_evaluations=15 if quick else 100,
    )
    test = setup.test_contexts[: n_test or 2] if quick else setup.test_contexts
    if setup.database is not None:
        oracle: Any = DatabaseOracle(setup.database)
    else:
        oracle = unwrap(gym.make(setup.env_id)).oracle

    def learner(method: str) -> Callable[[int], tuple[Agent, Any, Any]]:
        def make(seed: int) -> tuple[Agent, Any, Any]:
            agent = chapter4.make_agent(setup, method, seed)
            return agent, chapter4.initial_contexts(setup, 2, seed), oracle

        return make

    agent = chapter4.make_agent(setup, "random", 0)
    return ComparisonTask(
        name=f"pouring{dims}d",
        env_id=setup.env_id,
        test_contexts=test,
        columns=setup.columns,
        time=np.asarray(agent.time, dtype=np.float64),
        n_basis=20,
        basis="evenly_spread",
        movement_low=setup.movement_low,
        movement_high=setup.movement_high,
        oracle=oracle,
        learners={
            "BayesianProMP-active": learner("active"),
            "BayesianProMP-random": learner("random"),
        },
        demonstration_contexts=lambda n, seed: chapter4.initial_contexts(setup, n, seed + 1000),
    )


def _throwing_task(database: Any, quick: bool, n_test: int | None) -> ComparisonTask:

    if database is None:
        raise ValueError("the throwing comparison needs the throwing database")
    kwargs = throwing_agent_kwargs()
    test = evaluation_goals()
    if quick or n_test:
        test = test[np.linspace(0, len(test) - 1, n_test or 2).astype(int)]

    oracle = DatabaseOracle(database)

    def imitation(seed: int) -> tuple[Agent, Any, Any]:
        extra = {"n_evaluations": 15, "entropy_grid": 3} if quick else {}
        agent = chapter5.make_agent("imitation", seed, **extra)
        return agent, chapter5.initial_goals(database, 2, seed), oracle

    return ComparisonTask(
        name="throwing",
        env_id=chapter5.ENV_ID,
        test_contexts=test,
        columns=tuple(kwargs["columns"][: kwargs["n_robot_dims"]]),
        time=np.asarray(kwargs["time"]),
        n_basis=30,
        basis="chapter5",
        movement_low=kwargs["robot_low"],
        movement_high=kwargs["robot_high"],
        oracle=oracle,
        learners={"ActiveImitation": imitation},
        demonstration_contexts=lambda n, seed: chapter5.initial_goals(database, n, seed + 1000),
    )


# ---------------------------------------------------------------- learners


def run_learner(task: ComparisonTask, label: str, seed: int, n_demonstrations: int = 10) -> History:
    """One learner from demonstration, evaluated after each of its demonstrations.

    A learner that starts from no initial demonstration (FMP) asks for one: its
    single long demonstration.
    """
    agent, initial, oracle = task.learners[label](seed)
    n_initial = initial if isinstance(initial, int) else len(initial)
    budget = 1 if n_initial == 0 else n_demonstrations - n_initial
    env = gym.make(task.env_id)
    history = run(
        agent,
        env,
        oracle,
        budget,
        initial=initial,
        evaluate_at=range(max(n_initial, 1), n_initial + budget + 1),
        test_contexts=task.test_contexts,
        seed=seed,
    )
    env.close()
    history.metadata.update({"method": label, "task": task.name})
    return history


# ---------------------------------------------------------------------- RL


def demonstrations(task: ComparisonTask, n: int, seed: int) -> NDArray[np.float64]:
    """``n`` oracle demonstrations (n, T, len(columns)) resampled on ``task.time``."""
    rng = np.random.default_rng([seed, 11])
    out = []
    for context in task.demonstration_contexts(n, seed):
        demonstration = task.oracle.demonstrate(context, rng)
        out.append(demonstration.trajectory.select(task.columns).resample(task.time).values)
    return np.array(out)


def episodic_basis(task: ComparisonTask) -> NDArray[np.float64]:
    """The episodic action's basis: the task's learner's RBFs, shape (T, n_basis)."""
    if task.basis == "chapter5":
        return rbf_basis(task.time.size, task.n_basis)
    if task.basis == "evenly_spread":
        return evenly_spread_rbf_basis(task.time.size, task.n_basis)
    raise ValueError(f"basis must be 'chapter5' or 'evenly_spread', found {task.basis!r}")


def episodic_env(task: ComparisonTask, n_demonstrations: int, seed: int) -> Any:
    """The task's :class:`~lfd_agents.learners.rl.EpisodicEnv`, scaled from oracle demonstrations."""
    return EpisodicEnv.from_demonstrations(
        gym.make(task.env_id),
        demonstrations(task, n_demonstrations, seed),
        task.columns,
        task.time,
        basis=episodic_basis(task),
        movement_low=task.movement_low,
        movement_high=task.movement_high,
    )


def _model_settings(method: str, quick: bool) -> dict[str, Any]:
    """SB3 hyperparameters: the library's defaults, smaller batches for the quick runs."""
    if method == "PPO-episodic":
        # One step per episode: short rollouts so that the policy updates every 32 episodes.
        return {"n_steps": 8 if quick else 32, "batch_size": 8 if quick else 32}
    if method == "PPO":
        return {"n_steps": 32, "batch_size": 32} if quick else {}
    return {"learning_starts": 32, "batch_size": 32} if quick else {}


def run_rl(
    task: ComparisonTask,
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
) -> History:
    """Train ``method`` for ``budget`` rollouts, evaluating every ``eval_every`` rollouts.

    Step-based methods train on :func:`~lfd_agents.learners.rl.make_vec_env` with ``n_envs``
    processes (``SubprocVecEnv``; ``n_envs = 1`` runs in this process); the episodic one
    on one :class:`~lfd_agents.learners.rl.EpisodicEnv`. A rollout is one finished training
    episode. The history's ``eval_n_executions`` are rollouts and its
    ``eval_n_demonstrations`` the demonstrations used (the episodic scaling's).
    """
    import stable_baselines3 as sb3
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.vec_env import DummyVecEnv

    if method not in RL_METHODS:
        raise ValueError(f"method must be one of {RL_METHODS}, found {method!r}")
    if budget < 1 or eval_every < 1:
        raise ValueError(f"budget and eval_every must be >= 1, found {budget}, {eval_every}")
    algorithm = method.split("-")[0]
    eval_env = gym.make(task.env_id)
    if method == "PPO-episodic":
        episodic = episodic_env(task, n_demonstrations, seed)
        train_env: Any = DummyVecEnv([lambda: episodic])
        train_env.seed(seed)
        n_demos = n_demonstrations
        max_steps = 1

        def movement_at(model: Any) -> Callable[[NDArray[np.float64]], Any]:
            return episodic.movement_at(model)
    else:
        train_env = rl.make_vec_env(task.env_id, n_envs, subprocess=n_envs > 1, seed=seed)
        n_demos = 0
        spec = gym.spec(task.env_id)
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
        model = rl.make_model(algorithm, train_env, seed=seed, **_model_settings(method, quick))
        history = History(
            test_contexts=task.test_contexts,
            metadata={
                "method": method,
                "task": task.name,
                "env": task.env_id,
                "seed": seed,
                "budget_rollouts": budget,
                "eval_every": eval_every,
                "n_envs": 1 if method == "PPO-episodic" else n_envs,
                "settings": _model_settings(method, quick),
            },
        )
    start = time.perf_counter()

    def evaluate(rollouts: int) -> None:
        costs = evaluate_movements(eval_env, movement_at(model), task.test_contexts, seed=EVAL_SEED)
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

    if done < budget:
        model.learn(
            total_timesteps=(budget - done + n_envs) * max_steps + 10_000,
            callback=Evaluations(),
            reset_num_timesteps=done == 0,
            progress_bar=progress_bar,
        )
    train_env.close()
    eval_env.close()
    history.metadata["wall_s"] = history.metadata.get("wall_s", 0.0) + time.perf_counter() - start
    history.metadata["num_timesteps"] = int(model.num_timesteps)
    return history


# ------------------------------------------------------------- summaries


def mean_curve(histories: Sequence[History]) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
    """Evaluation points (executions + demonstrations) and mean test cost over runs.

    Runs are cut to their common number of evaluations.
    """
    n = min(len(h.eval_n_results) for h in histories)
    x = histories[0].eval_n_results[:n]
    return x, np.mean([h.mean_eval_costs[:n] for h in histories], axis=0)


def reference_cost(
    learners: Mapping[str, Sequence[History]], n_demonstrations: int
) -> dict[str, Any]:
    """The best learner's mean test cost at ``n_demonstrations`` (or at its last evaluation)."""
    best: dict[str, Any] = {}
    for label, histories in learners.items():
        costs = []
        for h in histories:
            at = np.flatnonzero(h.eval_n_demonstrations <= n_demonstrations)
            costs.append(float(h.mean_eval_costs[at[-1]]))
        cost = float(np.mean(costs))
        n_used = int(
            max(
                h.eval_n_demonstrations[h.eval_n_demonstrations <= n_demonstrations][-1]
                for h in histories
            )
        )
        if not best or cost < best["cost"]:
            best = {"method": label, "cost": cost, "n_demonstrations": n_used}
    return best


def rollouts_to_match(histories: Sequence[History], target: float) -> int | None:
    """First rollout count at which the mean test cost over runs is <= ``target`` (None: never)."""
    n = min(len(h.eval_n_executions) for h in histories)
    mean = np.mean([h.mean_eval_costs[:n] for h in histories], axis=0)
    hits = np.flatnonzero(mean <= target)
    return None if hits.size == 0 else int(histories[0].eval_n_executions[hits[0]])


__all__ = [
    "RL_METHODS",
    "TASKS",
    "ComparisonTask",
    "comparison_task",
    "demonstrations",
    "episodic_basis",
    "episodic_env",
    "mean_curve",
    "reference_cost",
    "rollouts_to_match",
    "run_learner",
    "run_rl",
]
