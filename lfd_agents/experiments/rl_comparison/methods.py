"""Reinforcement learning against the learners from demonstration, on one task.

``lfd run rl-<task>`` runs, with these functions, on one task (a registered
:class:`~lfd_envs.bundle.TaskBundle` with RL settings, :class:`~lfd_envs.bundle.RLSettings`)
and its fixed test contexts,

* the task's learners from demonstration (:func:`lfd_agents.experiments.learners.make_learner`,
  through :func:`lfd_agents.run`), evaluated after 1 .. ``n_demonstrations``
  demonstrations;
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
* Checkpoints: after every evaluation each RL run saves its model (and SAC's replay
  buffer) and its history under ``<out>/checkpoints``; ``resume=True`` continues from
  there (the rollouts since the last evaluation are run again).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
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
from lfd_agents.learners.rl import EpisodicEnv
from lfd_agents.primitives.basis import evenly_spread_rbf_basis, rbf_basis
from lfd_envs.bundle import RLSettings, TaskBundle
from lfd_envs.database import DemonstrationDatabase
from lfd_envs.execution import evaluate_movements
from lfd_envs.registration import task_bundles

RL_METHODS = ("PPO", "SAC", "PPO-episodic")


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

    ``n_test`` asks the task for that many test contexts; by default its whole test set,
    and in the quick variant the first ``first`` of ``n_test`` of its RL settings'
    ``quick_test``.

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
    if n_test is not None:
        test = bundle.test_contexts(n_test, database)
    elif quick:
        asked, first = bundle.rl.quick_test
        test = bundle.test_contexts(asked, database)[:first]
    else:
        test = bundle.test_contexts(None, database)
    return Comparison(bundle, database, quick, np.asarray(test, dtype=np.float64))


# ---------------------------------------------------------------- learners


def run_learner(setup: Comparison, label: str, seed: int, n_demonstrations: int = 10) -> History:
    """One learner from demonstration, evaluated after each of its demonstrations.

    A learner that starts from no initial demonstration (FMP) asks for one: its
    single long demonstration.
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
        evaluate_at=range(max(n_initial, 1), n_initial + budget + 1),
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
        movement_low=low,
        movement_high=high,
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
) -> History:
    """Train ``method`` for ``budget`` rollouts, evaluating every ``eval_every`` rollouts.

    Step-based methods train on :func:`~lfd_agents.learners.rl.make_vec_env` with ``n_envs``
    worlds of the id's native vector env (in this process); the episodic one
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
        model = rl.make_model(algorithm, train_env, seed=seed, **_model_settings(method, quick))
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
                "settings": _model_settings(method, quick),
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
    "Comparison",
    "comparison",
    "comparison_tasks",
    "demonstrations",
    "episodic_basis",
    "episodic_env",
    "mean_curve",
    "reference_cost",
    "rollouts_to_match",
    "run_learner",
    "run_rl",
]
