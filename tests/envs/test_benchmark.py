"""``lfd_envs.benchmark``: the raw side replays the env's own physics; resets timed apart."""

from __future__ import annotations

import time
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
import pytest

from lfd_envs import benchmark


def test_the_recording_replays_the_envs_own_trajectory() -> None:
    """Pusher-v5 writes its action into ``ctrl`` and steps 5 times: the recording holds that."""
    env = gym.make("Pusher-v5")
    recording = benchmark.record_physics(env, seed=0, env_steps=120)  # past an episode's end
    assert recording.physics_steps == 5 * 120 and recording.lengths.sum() == 600
    assert len(recording.episodes) == 2  # 100-step episodes
    model = env.unwrapped.model  # type: ignore[attr-defined]
    data = mujoco.MjData(model)
    timer = benchmark.EnvTimer(gym.make("Pusher-v5"), seed=0)
    # Every step has its own action: one segment of 5 steps per env step, whose control
    # is that action (not zeros, as the raw rate used to step).
    assert len(recording.lengths) == 120 and set(recording.lengths.tolist()) == {5}
    for k in (0, 57, 119):
        mujoco.mj_setState(model, data, recording.starts[k], benchmark.STEP_STATE)
        np.testing.assert_array_equal(data.ctrl, timer.actions[k])
    # Replaying every segment from its start gives the state the env reached.
    assert benchmark.replay_error(model, recording) == 0.0


def test_the_impedance_tasks_replay_their_tendons_and_episode_settings() -> None:
    """Pouring v0 writes tendon coefficients each refresh and ball settings each reset.

    The replay differs from the env at round-off the balls' contacts grow (seeds 0-3:
    7e-13 to 1.4e-9, measured); without the tendons' writes it misses by about 4."""
    env = gym.make("lfd/PandaPouring1D-v0")
    recording = benchmark.record_physics(env, seed=0, env_steps=180)  # 175-step episodes
    assert "wrap_prm" in recording.parameters
    assert {"geom_contype", "body_gravcomp"} <= set(recording.episode_parameters)
    assert recording.physics_steps == 10 * 180
    model = env.unwrapped.model  # type: ignore[attr-defined]
    assert benchmark.replay_error(model, recording) < 1e-6
    steps, seconds = benchmark.replay_block(model, recording)(0.05)
    assert steps > 0 and seconds >= 0.05


class _SlowResetEnv(gym.Env[Any, Any]):
    """Steps take no time; resets take 20 ms; episodes last 3 steps."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (1,))
    action_space = gym.spaces.Box(-1.0, 1.0, (1,))

    def reset(self, *, seed: int | None = None, options: Any = None) -> tuple[Any, dict]:
        super().reset(seed=seed)
        self.t = 0
        time.sleep(0.02)
        return np.zeros(1, dtype=np.float32), {}

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict]:
        self.t += 1
        return np.zeros(1, dtype=np.float32), 0.0, self.t >= 3, False, {}


def test_resets_are_timed_apart_from_steps() -> None:
    timer = benchmark.EnvTimer(_SlowResetEnv(), seed=0)
    steps, stepping = timer(0.2)
    assert timer.resets >= 5 and steps >= 3 * timer.resets
    assert stepping < 0.01  # the steps' own time, without the resets' ~0.2 s
    assert timer.reset_ms == pytest.approx(1e3 * timer.reset_s / timer.resets)
    assert timer.reset_ms >= 20.0


def test_no_vector_entry_point_gives_no_vector_block() -> None:
    assert benchmark.vector_block("Pusher-v5", 2) is None


def test_the_vector_block_counts_vector_steps() -> None:
    block = benchmark.vector_block("Pusher-v5", 2, mode="sync")
    assert block is not None
    steps, seconds = block(0.05)
    assert steps > 0 and seconds >= 0.05


def test_target_checks_say_pass_fail_or_why_not_measured() -> None:
    envs = {
        "lfd/PandaThrowing-v1": {"overhead_over_pusher": 2.5},
        "lfd/PandaWiping-v0": {"env_over_raw": 0.5},
        "lfd/PandaPouring1D-v0": {"env_over_raw": 0.7},
        "lfd/PandaPouring1D-v1": {},
    }
    vectors = {
        "lfd/PandaThrowing-v1": {"32": {"vector_over_rollout": 0.8, "vector_over_single_env": 2}},
        "lfd/PandaWiping-v0": {"32": {"n_envs": 32, "skipped": benchmark.NO_VECTOR}},
        "lfd/PandaPouring1D-v0": {"8": {}},
    }
    verdicts = {row["check"]: row["verdict"] for row in benchmark.target_checks(envs, vectors)}
    assert verdicts == {
        "throwing overhead per step / Pusher-v5's": "fail",
        "lfd/PandaWiping-v0 env / raw": "pass",
        "lfd/PandaPouring1D-v0 env / raw": "fail",  # v0's bound is 0.75
        "lfd/PandaPouring1D-v1 env / raw": "not measured (no raw rate)",
        "lfd/PandaThrowing-v1 vector N=32 / rollout": "pass",
        "lfd/PandaThrowing-v1 vector N=32 / single env": "fail",
        "lfd/PandaWiping-v0 vector N=32 / rollout": f"not measured ({benchmark.NO_VECTOR})",
        "lfd/PandaPouring1D-v0 vector N=32 / rollout": "not measured (N = 32 not run)",
    }
