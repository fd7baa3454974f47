"""RL baselines: SB3 on every env (step-based and episodic), one evaluation path, the script."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

import stable_baselines3 as sb3  # noqa: E402
from stable_baselines3.common.env_checker import check_env as sb3_check_env  # noqa: E402

import lfd_envs  # noqa: E402,F401
from lfd_agents.core.history import History
from lfd_agents.core.plotting import plot_histories  # noqa: E402
from lfd_agents.core.runner import EVAL_SEED, evaluate  # noqa: E402
from lfd_agents.experiments.rl_comparison import methods as rc  # noqa: E402
from lfd_agents.learners import rl  # noqa: E402
from lfd_agents.primitives.bayesian_promp import BayesianProMP, evenly_spread_rbf_basis  # noqa: E402
from lfd_agents.primitives.movement_model import RobotObjectProMP  # noqa: E402
from lfd_envs.environment import unwrap
from lfd_envs.execution import evaluate_movements, execute  # noqa: E402
from lfd_envs.records import Trajectory  # noqa: E402
from lfd_envs.registration import task_bundle  # noqa: E402
from tests._processes import children, survivors  # noqa: E402

ENV_IDS = (
    "lfd/PandaWiping-v0",
    "lfd/PandaPouring1D-v0",
    "lfd/PandaPouring2D-v0",
    "lfd/PandaPouring3D-v0",
    "lfd/PandaThrowing-v1",
)

SMALL = {
    "PPO": {"n_steps": 64, "batch_size": 32, "n_epochs": 1},
    "SAC": {"learning_starts": 50, "batch_size": 32},
    "TD3": {"learning_starts": 50, "batch_size": 32},
}


@pytest.mark.parametrize("algorithm", rl.ALGORITHMS)
@pytest.mark.parametrize("env_id", ENV_IDS)
def test_step_based_training_saves_and_loads(env_id: str, algorithm: str, tmp_path: Path) -> None:
    env = rl.make_step_env(env_id)
    model = rl.make_model(algorithm, env, seed=0, **SMALL[algorithm])
    model.learn(200)
    assert model.num_timesteps >= 200
    model.save(tmp_path / "model.zip")
    loaded = getattr(sb3, algorithm).load(tmp_path / "model.zip")
    observation, _ = env.reset(seed=3)
    assert env.observation_space.contains(observation)
    a, _ = model.predict(observation, deterministic=True)
    b, _ = loaded.predict(observation, deterministic=True)
    np.testing.assert_array_equal(a, b)
    assert env.action_space.contains(a)


def test_subprocess_vector_env_over_two_processes() -> None:
    from stable_baselines3.common.vec_env import SubprocVecEnv

    venv = rl.make_vec_env("lfd/PandaPouring1D-v0", 2, backend="subprocess", seed=1)
    assert isinstance(venv, SubprocVecEnv) and venv.num_envs == 2
    model = rl.make_model("PPO", venv, seed=0, n_steps=32, batch_size=32, n_epochs=1)
    model.learn(64)
    observations = venv.reset()
    assert observations.shape == (2, *venv.observation_space.shape)
    assert np.all(np.abs(observations) <= 1.0 + 1e-6)
    # Different seeds per process: different initial contexts.
    assert not np.allclose(observations[0], observations[1])
    venv.close()


def test_native_vector_env_equals_sb3s_dummy_vec_env_and_trains() -> None:
    """The native backend (one process) gives DummyVecEnv's observations, rewards, dones
    and terminal observations step for step (same seeds, actions; a 3-step time limit:
    SB3's same-step autoreset twice per world); PPO trains on it."""
    from lfd_agents.learners.sb3_vector import NativeVecEnv

    env_id, n = "lfd/PandaThrowing-v1", 2
    native = rl.make_vec_env(env_id, n, seed=4, max_episode_steps=3)
    dummy = rl.make_vec_env(env_id, n, backend="dummy", seed=4, max_episode_steps=3)
    assert isinstance(native, NativeVecEnv) and native.observation_space == dummy.observation_space
    np.testing.assert_array_equal(native.reset(), dummy.reset())
    actions = np.random.default_rng(0).uniform(-1, 1, (7, n, *native.action_space.shape))
    ends = 0
    for action in actions:
        a_obs, a_rew, a_done, a_info = native.step(action)
        b_obs, b_rew, b_done, b_info = dummy.step(action)
        np.testing.assert_array_equal(a_obs, b_obs)
        np.testing.assert_array_equal(a_rew, b_rew)
        np.testing.assert_array_equal(a_done, b_done)
        for i in np.flatnonzero(a_done):
            np.testing.assert_array_equal(
                a_info[i]["terminal_observation"], b_info[i]["terminal_observation"]
            )
            assert a_info[i]["TimeLimit.truncated"] == b_info[i]["TimeLimit.truncated"]
            ends += 1
    assert ends == 2 * n
    model = rl.make_model("PPO", native, seed=0, n_steps=16, batch_size=32, n_epochs=1)
    model.learn(32)
    assert model.num_timesteps >= 32
    native.close()
    dummy.close()


def test_step_policy_executes_what_the_training_env_sees() -> None:
    """A model run by execute() (StepPolicy) = the same model stepping the rescaled env."""
    env_id = "lfd/PandaPouring1D-v0"
    env = rl.make_step_env(env_id)
    model = rl.make_model("PPO", env, seed=0, **SMALL["PPO"])
    context = np.array([0.4])
    observation, _ = env.reset(seed=5, options={"context": context})
    total, done, info = 0.0, False, {}
    while not done:
        action, _ = model.predict(observation, deterministic=True)
        observation, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        done = terminated or truncated
    rollout = execute(gym.make(env_id), rl.StepPolicy(model), context=context, seed=5)
    assert rollout.task_cost == pytest.approx(info["task_cost"], abs=1e-9)
    assert rollout.info["return"] == pytest.approx(total, abs=1e-9)


def test_rescale_observation_matches_the_wrapper() -> None:
    env = rl.make_step_env("lfd/PandaThrowing-v1")
    observation, _ = env.reset(seed=0)
    base = unwrap(env)
    np.testing.assert_array_equal(
        rl.rescale_observation(base.last_observation, base.observation_space), observation
    )
    low = rl.rescale_observation(base.observation_space.low, base.observation_space)
    np.testing.assert_allclose(low, -1.0, atol=1e-6)


# ------------------------------------------------------------------ episodic


def _episodic(env_id: str, n: int = 3, seed: int = 0, **kwargs: object) -> rl.EpisodicEnv:
    """An episodic env scaled from ``n`` valid movements: small waves around a posture."""
    from lfd_envs.domains.throwing.task import START_QPOS

    base = unwrap(gym.make(env_id))
    columns = base.task.movement_columns
    time = np.linspace(0.0, 6.0, 50)
    if env_id == "lfd/PandaThrowing-v1":
        level: np.ndarray = np.tile(START_QPOS, (time.size, 1))
    elif env_id == "lfd/PandaPouring3D-v0":
        demonstration = base.oracle.demonstrate([0.5, 0.5, 0.5], np.random.default_rng(seed))
        level = demonstration.trajectory.select(columns).resample(time).values
    else:
        level = np.full((time.size, 1), 0.5)
    rng = np.random.default_rng(seed)
    waves = 0.02 * np.sin(time)[None, :, None] * (1 + 0.2 * rng.standard_normal((n, 1, 1)))
    return rl.EpisodicEnv.from_demonstrations(
        gym.make(env_id), level[None] + waves, columns, time, **kwargs
    )


def test_episodic_action_is_the_promp_trajectory_of_its_weights() -> None:
    env = _episodic("lfd/PandaPouring1D-v0", n_basis=20)
    # The same basis as the chapter-4 learner's.
    T = env.time.size
    model = BayesianProMP(n_basis=20).fit(np.linspace(0.1, 0.9, 4)[:, None], np.ones((4, T, 1)))
    np.testing.assert_allclose(env.basis, model.basis_, atol=1e-12)
    # Closed form: y(t) = sum_m Phi_m(t) w_m with the normalised RBFs.
    h = ((T - 1) / 20) ** 2
    phi = np.exp(-((np.arange(T)[:, None] - np.linspace(0, T - 1, 20)) ** 2) / (2 * h))
    phi /= phi.sum(axis=1, keepdims=True)
    action = np.random.default_rng(1).uniform(-1, 1, env.action_space.shape)
    weights = env.mean + env.scale * action
    np.testing.assert_allclose(env.weights(action), weights)
    movement = env.movement(action)
    np.testing.assert_allclose(movement.values[:, 0], phi @ weights, atol=1e-12)
    np.testing.assert_array_equal(movement.time, env.time)
    # Actions are clipped to the box.
    np.testing.assert_allclose(env.weights(np.full(20, 5.0)), env.mean + env.scale)


def test_episodic_zero_action_is_the_demonstrations_mean() -> None:
    """Round trip: demonstrations in the span of the basis come back from action 0."""
    time = np.linspace(0.0, 2.0, 80)
    basis = evenly_spread_rbf_basis(time.size, 10)
    w = np.random.default_rng(2).normal(size=(5, 7 * 10))
    demos = np.einsum("tb,ndb->ntd", basis, w.reshape(5, 7, 10))
    columns = tuple(f"joint{i}" for i in range(1, 8))
    env = rl.EpisodicEnv.from_demonstrations(
        gym.make("lfd/PandaThrowing-v1"), demos, columns, time, basis=basis
    )
    np.testing.assert_allclose(env.mean, w.mean(axis=0), atol=1e-4)
    # Movements are clipped to the task's declared bounds (the joint limits) by default.
    limits = env.env.unwrapped.task.movement_spec
    expected = np.clip(demos.mean(axis=0), limits.low, limits.high)
    np.testing.assert_allclose(env.movement(np.zeros(70)).values, expected, atol=1e-4)


def _tiny_throwing_database() -> object:
    from lfd_envs.domains.throwing.database import TRAJECTORY_COLUMNS, ThrowingDatabase
    from lfd_envs.domains.throwing.task import CONTROL_RATE, N_MOVEMENT

    time = np.arange(N_MOVEMENT) / CONTROL_RATE
    return ThrowingDatabase(
        goals=np.array([[0.5, 0.0], [1.0, 0.2]]),
        time=time,
        columns=TRAJECTORY_COLUMNS,
        trajectories=np.zeros((2, time.size, len(TRAJECTORY_COLUMNS))),
        final_positions=np.zeros((2, 3)),
        thrown=np.array([False, True]),
        task_costs=np.zeros(2),
    )


@pytest.mark.parametrize("name", ["throwing", "liquid3d"])
def test_episodic_basis_is_the_learners(name: str) -> None:
    """The episodic action of each task is in its learner's representation."""
    rng = np.random.default_rng(0)
    database = _tiny_throwing_database() if name == "throwing" else None
    task = rc.comparison(task_bundle(name), database=database, quick=True)
    T = task.time.size
    if name == "throwing":
        learner: object = RobotObjectProMP().fit(rng.normal(size=(3, T, 10)))
    else:
        learner = BayesianProMP().fit(rng.uniform(size=(3, 3)), rng.normal(size=(3, T, 6)))
    np.testing.assert_allclose(rc.episodic_basis(task), learner.basis_, atol=1e-12)


def test_episodic_validation() -> None:
    env = gym.make("lfd/PandaPouring1D-v0")
    time = np.linspace(0, 6, 50)
    with pytest.raises(ValueError, match="trajectories must have shape"):
        rl.EpisodicEnv.from_demonstrations(env, np.zeros((3, 49, 1)), ("tilt",), time)
    with pytest.raises(ValueError, match="finite"):
        rl.EpisodicEnv.from_demonstrations(env, np.full((3, 50, 1), np.nan), ("tilt",), time)
    with pytest.raises(ValueError, match="scale must be > 0"):
        rl.EpisodicEnv(env, ("tilt",), time, np.zeros(20), np.zeros(20))
    with pytest.raises(ValueError, match="mean and scale must have shape"):
        rl.EpisodicEnv(env, ("tilt",), time, np.zeros(3), np.ones(3))
    episodic = _episodic("lfd/PandaPouring1D-v0")
    with pytest.raises(RuntimeError, match="reset"):
        episodic.step(np.zeros(20))
    with pytest.raises(ValueError, match="context"):
        episodic.reset(options={"context": [7.0]})
    with pytest.raises(ValueError, match=r"action must be \(20,\) finite values"):
        episodic.weights(np.zeros(19))
    with pytest.raises(ValueError, match="NaN"):
        episodic.weights(np.full(20, np.nan))


@pytest.mark.parametrize("env_id", ["lfd/PandaPouring1D-v0", "lfd/PandaThrowing-v1"])
def test_episodic_env_passes_the_checkers(env_id: str) -> None:
    from gymnasium.utils.env_checker import check_env

    check_env(_episodic(env_id), skip_render_check=True)
    sb3_check_env(_episodic(env_id), warn=True)


def test_episodic_step_executes_the_movement() -> None:
    env = _episodic("lfd/PandaPouring1D-v0")
    observation, info = env.reset(seed=4)
    assert env.observation_space.contains(observation)
    action = np.full(env.action_space.shape, 0.3, dtype=np.float32)
    _, reward, terminated, truncated, step_info = env.step(action)
    assert terminated and not truncated
    rollout = execute(
        gym.make("lfd/PandaPouring1D-v0"), env.movement(action), info["context"], seed=env._seed
    )
    assert reward == pytest.approx(-rollout.task_cost)
    assert step_info["task_cost"] == pytest.approx(rollout.task_cost)


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_episodic_ppo_trains_on_every_env(env_id: str, tmp_path: Path) -> None:
    if env_id == "lfd/PandaWiping-v0":
        base = unwrap(gym.make(env_id))
        time = np.arange(0, 2.0, base.task.control_dt)
        start = base.context_space.sample()
        demos = np.tile(start, (2, time.size, 1)) + np.array([0.0, 0.01])[:, None, None]
        env = rl.EpisodicEnv.from_demonstrations(
            gym.make(env_id), demos, base.task.movement_columns, time, n_basis=8
        )
    else:
        env = _episodic(env_id, n_basis=5)
    model = rl.make_model("PPO", env, seed=0, n_steps=4, batch_size=4, n_epochs=1)
    model.learn(4)
    model.save(tmp_path / "episodic.zip")
    loaded = sb3.PPO.load(tmp_path / "episodic.zip")
    observation, _ = env.reset(seed=0)
    np.testing.assert_array_equal(
        model.predict(observation, deterministic=True)[0],
        loaded.predict(observation, deterministic=True)[0],
    )


# ------------------------------------------------------------- evaluation


class _ConstantAgent:
    def __init__(self, tilt: float) -> None:
        self.tilt = tilt

    def predict(self, context: np.ndarray) -> Trajectory:
        time = np.linspace(0, 6, 30)
        return Trajectory(
            time, np.full((30, 1), self.tilt) * np.linspace(0, 1, 30)[:, None], ("tilt",)
        )


def test_agents_and_sb3_policies_share_one_evaluation() -> None:
    env = gym.make("lfd/PandaPouring1D-v0")
    contexts = np.array([[0.3], [0.8]])
    agent = _ConstantAgent(1.5)
    np.testing.assert_array_equal(
        evaluate(agent, env, contexts),
        evaluate_movements(env, agent.predict, contexts, seed=EVAL_SEED),
    )
    # An episodic model whose action is the agent's movement (weights fitted to it).
    episodic = rl.EpisodicEnv.from_demonstrations(
        env, agent.predict(contexts[0]).values[None], ("tilt",), np.linspace(0, 6, 30), n_basis=30
    )

    class Zero:
        def predict(self, observation: np.ndarray, deterministic: bool = True) -> tuple:
            return np.zeros(episodic.action_space.shape, np.float32), None

    # Its movement is the agent's (30 RBFs on 30 samples), so the one evaluation runs the same
    # movement (costs are not compared: the pour is chaotic at the 1e-6 rad level, issue 5).
    zero = episodic.movement_at(Zero())
    np.testing.assert_allclose(
        zero(contexts[0]).values, agent.predict(contexts[0]).values, atol=1e-3
    )
    episodic_costs = evaluate_movements(env, zero, contexts, seed=EVAL_SEED)
    np.testing.assert_array_equal(
        episodic_costs, evaluate_movements(env, zero, contexts, seed=EVAL_SEED)
    )
    step = rl.make_model("PPO", rl.make_step_env("lfd/PandaPouring1D-v0"), **SMALL["PPO"])
    costs = evaluate_movements(env, rl.StepPolicy(step).movement_at, contexts, seed=EVAL_SEED)
    assert costs.shape == (2,) and np.all(costs >= 0)


def _history(costs: list[float], demos: int = 0, step: int = 10) -> History:
    h = History(test_contexts=np.zeros((1, 1)))
    for k, c in enumerate(costs):
        h.add_evaluation(demos, k * step, [c])
    return h


def test_seed_curves_hold_each_runs_last_evaluation() -> None:
    """Runs evaluated at different rollout counts share a grid: each holds its last value."""
    a, b = History(test_contexts=np.zeros((1, 1))), History(test_contexts=np.zeros((1, 1)))
    for x, c in ((0, 1.0), (12, 0.6), (30, 0.2)):
        a.add_evaluation(0, x, [c])
    for x, c in ((0, 0.9), (10, 0.5), (25, 0.4)):
        b.add_evaluation(0, x, [c])
    grid, costs = rc.seed_curves([a, b])
    np.testing.assert_array_equal(grid, [0, 10, 12, 25, 30])
    np.testing.assert_array_equal(costs, [[1.0, 1.0, 0.6, 0.6, 0.2], [0.9, 0.5, 0.5, 0.4, 0.4]])
    late = History(test_contexts=np.zeros((1, 1)))
    late.add_evaluation(0, 5, [1.0])
    with pytest.raises(ValueError, match="0 rollouts"):
        rc.seed_curves([a, late])


def test_rollouts_to_match_and_learner_costs() -> None:
    runs = [_history([1.0, 0.6, 0.4, 0.2]), _history([1.0, 0.8, 0.4, 0.3])]
    grid, costs = rc.seed_curves(runs)
    assert rc.rollouts_to_match(grid, costs, 0.5) == 20  # medians 1.0, 0.7, 0.4, 0.25
    assert rc.rollouts_to_match(grid, costs, 0.1) is None
    learner = History(test_contexts=np.zeros((1, 1)))
    for n, c in zip((2, 5, 10, 12), (0.9, 0.5, 0.3, 0.1), strict=True):
        learner.add_evaluation(n, 0, [c])
    # At most that many demonstrations: 11 holds the cost after 10.
    np.testing.assert_array_equal(rc.learner_costs([learner], [5, 11, 20]), [[0.5, 0.3, 0.1]])
    with pytest.raises(ValueError, match="at most 1 demonstrations"):
        rc.learner_costs([learner], [1])
    ax = plot_histories({"rl": runs, "lfd": [learner]})
    assert len(ax.lines) == 2


def test_match_interval_is_a_bootstrap_over_both_sets_of_seeds() -> None:
    """Equal seeds give a point; the interval is the percentiles of a direct bootstrap."""
    grid = np.array([0, 100, 200, 300])
    same = np.tile([1.0, 0.5, 0.3, 0.1], (4, 1))
    assert rc.match_interval(grid, same, np.full(3, 0.4)) == (200, 200)
    assert rc.match_interval(grid, same, np.full(3, 0.01)) == (None, None)  # never
    rng = np.random.default_rng(3)
    costs = np.sort(rng.uniform(0, 1, (5, 4)), axis=1)[:, ::-1]
    reference = rng.uniform(0.2, 0.6, 6)
    low, high = rc.match_interval(grid, costs, reference, n_boot=500, seed=7)
    # The same bootstrap written out: resample both, first grid point of the median at or
    # below the resampled yardstick.
    again = np.random.default_rng(7)
    found = []
    for _ in range(500):
        target = np.median(reference[again.integers(0, 6, 6)])
        median = np.median(costs[again.integers(0, 5, 5)], axis=0)
        hits = np.flatnonzero(median <= target)
        found.append(np.inf if hits.size == 0 else grid[hits[0]])
    expected = np.percentile(found, 5, method="lower"), np.percentile(found, 95, method="higher")
    assert (low, high) == tuple(None if np.isinf(v) else int(v) for v in expected)
    point = rc.rollouts_to_match(grid, costs, float(np.median(reference)))
    assert point is None or (low is None or low <= point) and (high is None or point <= high)
    with pytest.raises(ValueError, match="level"):
        rc.match_interval(grid, costs, reference, level=1.0)


def test_rl_run_resumes_from_its_checkpoint_to_a_larger_budget(tmp_path: Path) -> None:
    """SAC on quick 1D pouring for 1 rollout, then resumed to 2 from its checkpoint."""
    from lfd_agents.experiments.databases import ensure_database, load_database

    bundle = task_bundle("liquid1d")
    entry = ensure_database(bundle, quick=True, out=tmp_path)
    database = load_database(entry["path"], entry["digest"], root=tmp_path)
    task = rc.comparison(bundle, database=database, quick=True)
    common = {"budget": 1, "eval_every": 1, "n_demonstrations": 3, "n_envs": 1, "quick": True}
    checkpoint = tmp_path / "checkpoints" / "SAC_seed0"
    first = rc.run_rl(task, "SAC", 0, checkpoint=checkpoint, resume=True, **common)
    np.testing.assert_array_equal(first.eval_n_executions, [0, 1])
    # Mark the checkpoint so that a resume can be told from a retrain (which would give
    # the same numbers: the training is deterministic): a model that has counted a million
    # steps, and a history whose first evaluation says 123.
    model = sb3.SAC.load(checkpoint / "model.zip")
    model.num_timesteps = 1_000_000
    model.save(checkpoint / "model.zip")
    saved = History.load(checkpoint / "history")
    saved.eval_costs = saved.eval_costs.copy()
    saved.eval_costs[0] = 123.0
    saved.save(checkpoint / "history")
    after = rc.run_rl(task, "SAC", 0, checkpoint=checkpoint, resume=True, **{**common, "budget": 2})
    np.testing.assert_array_equal(after.eval_n_executions, [0, 1, 2])
    # The first evaluations are the checkpoint's, not recomputed; the model is the saved one.
    assert np.all(after.eval_costs[0] == 123.0)
    np.testing.assert_array_equal(after.eval_costs[1], first.eval_costs[1])
    assert after.metadata["num_timesteps"] > 1_000_000


VEC = (
    "import os, numpy as np\n"
    "from lfd_agents.learners.rl import make_vec_env\n"
    "if __name__ == '__main__':\n"
    "    env = make_vec_env('lfd/PandaThrowing-v1', 2, backend='subprocess')\n"
    "    env.reset()\n"
    "    print('ready', flush=True)\n"
    "    while True:\n"
    "        env.step(np.zeros((2, *env.action_space.shape), dtype=np.float32))\n"
)


@pytest.mark.skipif(not Path("/proc").exists(), reason="reads process states from /proc")
def test_kill_9_of_a_process_stepping_a_subprocess_vector_env_leaves_no_worker(
    tmp_path: Path,
) -> None:
    """SB3's ``SubprocVecEnv`` workers (and their forkserver) end within 5 s of ``kill -9``
    of the process stepping them: each waits on a pipe from it."""
    script = tmp_path / "vec.py"  # a file: the forkserver re-imports the main module
    script.write_text(VEC)
    process = subprocess.Popen(
        [sys.executable, str(script)], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True
    )
    assert process.stdout is not None and process.stdout.readline().strip() == "ready"
    workers = children(process.pid)
    assert len(workers) >= 2, "no workers to orphan"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert not survivors(workers, 5.0), "vector env workers outlived their parent"
