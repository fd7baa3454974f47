"""The base environment and the execution path, on the example reach task."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from lfd_envs import LfdEnv, execute
from lfd_envs.domains.reach import ReachTask
from lfd_envs.records import TCP_POSITION_COLUMNS, Trajectory
from tests.conftest import make_reach_env


def test_reset_echoes_a_given_context_and_samples_one_reproducibly(reach_env: LfdEnv) -> None:
    _, info = reach_env.reset(seed=0, options={"context": [0.5, 0.1, 0.3]})
    np.testing.assert_array_equal(info["context"], [0.5, 0.1, 0.3])
    np.testing.assert_array_equal(reach_env.context, [0.5, 0.1, 0.3])
    _, a = reach_env.reset(seed=7)
    _, b = reach_env.reset(seed=7)
    np.testing.assert_array_equal(a["context"], b["context"])
    assert reach_env.context_space.contains(a["context"])


def test_reset_rejects_bad_contexts_with_the_valid_range(reach_env: LfdEnv) -> None:
    with pytest.raises(
        ValueError, match=r"context has shape \(2,\), expected \(3,\) for PandaReach"
    ):
        reach_env.reset(options={"context": [0.5, 0.1]})
    with pytest.raises(ValueError, match=r"outside the valid range \[\[0.35, -0.25, 0.15\]"):
        reach_env.reset(options={"context": [0.9, 0.1, 0.3]})
    with pytest.raises(ValueError, match="must be finite"):
        reach_env.reset(options={"context": [np.nan, 0.1, 0.3]})


def test_step_validates_actions_and_order(reach_env: LfdEnv) -> None:
    with pytest.raises(RuntimeError, match="call reset"):
        reach_env.step(np.zeros(3))
    reach_env.reset(seed=0)
    with pytest.raises(
        ValueError, match=r"Action dimension mismatch. Expected \(3,\), found \(2,\)"
    ):
        reach_env.step(np.zeros(2))
    with pytest.raises(ValueError, match="action must be finite"):
        reach_env.step(np.array([np.nan, 0.0, 0.0]))


def test_episode_is_truncated_at_its_duration_with_task_cost(reach_env: LfdEnv) -> None:
    obs, _ = reach_env.reset(seed=0)
    steps = 0
    while True:
        obs, reward, terminated, truncated, info = reach_env.step(np.zeros(3))
        steps += 1
        assert "reward_distance" in info and reward == pytest.approx(info["reward_distance"])
        if terminated or truncated:
            break
        assert "task_cost" not in info
    assert steps == 60 and truncated and not terminated
    assert info["task_cost"] == pytest.approx(-info["reward_distance"])
    with pytest.raises(RuntimeError, match="episode is over"):
        reach_env.step(np.zeros(3))


def test_unstable_simulation_truncates_with_flag_and_finite_observation(reach_env: LfdEnv) -> None:
    obs0, _ = reach_env.reset(seed=0)
    reach_env.data.qvel[:] = 1e12
    obs, reward, terminated, truncated, info = reach_env.step(np.zeros(3))
    assert info["sim_unstable"] is True and truncated and not terminated
    assert "unstable_reason" in info
    assert np.all(np.isfinite(obs)) and reach_env.observation_space.contains(obs)
    assert info["task_cost"] == ReachTask.worst_cost
    reach_env.reset(seed=0)
    reach_env.data.qpos[0] = np.nan
    _, _, _, truncated, info = reach_env.step(np.zeros(3))
    assert truncated and info["sim_unstable"]


def test_metadata_render_fps_matches_control_rate(reach_env: LfdEnv) -> None:
    assert reach_env.metadata["render_fps"] == 20
    assert reach_env.n_substeps == 25


def test_control_dt_must_be_a_multiple_of_physics_dt() -> None:
    task = ReachTask()
    task.control_dt = 0.005
    task.physics_dt = 0.002
    with pytest.raises(ValueError, match="multiple of physics_dt"):
        LfdEnv(task)


def test_oracle_demonstration_reaches_and_is_recorded(reach_env: LfdEnv) -> None:
    demo = reach_env.oracle.demonstrate([0.5, 0.15, 0.3], np.random.default_rng(0))
    assert demo.task_cost < 0.005
    assert demo.info["is_success"] and not demo.info["sim_unstable"]
    traj = demo.trajectory
    assert traj.n_steps == demo.info["n_steps"] + 1 == 61
    np.testing.assert_allclose(np.diff(traj.time), 0.05, atol=1e-9)
    assert traj.has(TCP_POSITION_COLUMNS) and traj.has([f"joint{i}" for i in range(1, 8)])
    # Recorded, not commanded: the tcp lags its set-point a little but ends on target.
    assert demo.commanded is not None and not np.array_equal(
        traj[list(TCP_POSITION_COLUMNS)][:5], demo.commanded.values[:5]
    )
    np.testing.assert_allclose(traj[list(TCP_POSITION_COLUMNS)][-1], [0.5, 0.15, 0.3], atol=0.005)
    assert demo.info["tracking_rmse"] < 0.005


def test_execute_is_deterministic_and_replays_a_recorded_demonstration() -> None:
    env_a, env_b = make_reach_env(), make_reach_env()
    demo = env_a.oracle.demonstrate([0.45, -0.1, 0.25], np.random.default_rng(1))
    movement = demo.trajectory.select(TCP_POSITION_COLUMNS)
    first = execute(env_a, movement, context=demo.context, seed=3)
    second = execute(env_b, movement, context=demo.context, seed=3)
    assert first.trajectory == second.trajectory
    assert first.task_cost == second.task_cost
    # Replaying the recorded path open loop lands where the demonstration did.
    assert abs(first.task_cost - demo.task_cost) < 0.005


def test_execute_rejects_a_movement_without_the_task_columns(reach_env: LfdEnv) -> None:
    movement = Trajectory(np.arange(3.0), np.zeros((3, 7)), tuple(f"joint{i}" for i in range(1, 8)))
    with pytest.raises(
        ValueError, match=r"the movement lacks columns \['tcp_x', 'tcp_y', 'tcp_z'\]"
    ):
        execute(reach_env, movement, context=[0.5, 0.0, 0.3])


def test_execute_needs_an_lfd_env() -> None:
    import gymnasium as gym

    with pytest.raises(TypeError, match="expected an lfd_envs environment"):
        execute(
            gym.make("CartPole-v1"),
            Trajectory(np.arange(2.0), np.zeros((2, 3)), TCP_POSITION_COLUMNS),
        )


@pytest.mark.render
def test_an_env_that_has_rendered_can_be_copied_and_the_copy_renders_alike() -> None:
    """MuJoCo's renderer holds an OpenGL context that cannot be copied: a copy makes its own.

    Before, ``copy.deepcopy`` of an env that had rendered raised "ctypes objects containing
    pointers cannot be pickled".
    """
    import copy
    import pickle

    env = make_reach_env(render_mode="rgb_array", width=64, height=48)
    env.reset(seed=0)
    frame = env.render()
    for twin in (copy.deepcopy(env), pickle.loads(pickle.dumps(env))):
        np.testing.assert_array_equal(twin.render(), frame)
        twin.close()
    np.testing.assert_array_equal(env.render(), frame)  # the original's context still works
    env.close()


@pytest.mark.parametrize("env_id", ["reach", "lfd/PandaThrowing-v1", "lfd/PandaPouring1D-v1"])
def test_a_task_gets_the_last_set_point_only_if_its_actions_read_it(
    env_id: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``Task.action_uses_start``: the reach task's actions move from the last set-point
    and receive it; throwing and pouring move their own command and receive None (the
    env does not evaluate a set-point nobody reads)."""
    env = make_reach_env() if env_id == "reach" else gym.make(env_id).unwrapped
    task = env.task
    starts: list[object] = []
    original = task.action_reference

    def recorded(physics, action, start, t0, t1):  # type: ignore[no-untyped-def]
        starts.append(start)
        return original(physics, action, start, t0, t1)

    monkeypatch.setattr(task, "action_reference", recorded)
    env.reset(seed=0)
    for _ in range(2):
        env.step(np.zeros(env.action_space.shape, dtype=env.action_space.dtype))
    if task.action_uses_start:
        assert env_id == "reach" and all(s is not None for s in starts) and len(starts) == 2
        assert np.allclose(starts[1].position, env.physics.tcp_pos(), atol=0.05)
    else:
        assert env_id != "reach" and starts == [None, None]
