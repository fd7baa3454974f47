"""The pouring worlds: counting, conservation, the oracle, replays, databases."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from lfd_envs import execute
from lfd_envs.domains.pouring import scene as pouring
from lfd_envs.domains.pouring.database import (
    PouringDatabase,
    database_contexts,
    make_pouring_database,
)
from lfd_envs.domains.pouring.oracle import demonstration_movement
from lfd_envs.domains.pouring.scene import MAX_BALLS, MUG_FULL, measured_tilt, tilt_pose
from lfd_envs.domains.pouring.task import GranularPouringTask
from lfd_envs.records import Trajectory
from lfd_envs.rotations import euler_to_matrix, matrix_to_euler, quat_to_mat


@pytest.fixture(scope="module")
def env1d():
    return gym.make("lfd/PandaPouring1D-v0")


def _ramp(top: float = 2.4) -> Trajectory:
    time = np.arange(0.0, 6.0 + 1e-9, 0.04)
    return Trajectory(time, np.interp(time, [0.0, 5.0, 6.0], [0.0, top, top])[:, None], ("tilt",))


def test_contexts_set_balls_target_and_grasp() -> None:
    env = gym.make("lfd/PandaPouring3D-v0")
    _, info = env.reset(seed=0, options={"context": [0.73, 0.4, 0.9]})
    task = env.unwrapped.task
    assert task.n_balls == 73 and task.target == 20 and task.grasp == pytest.approx(0.9)
    counts = task.count(env.unwrapped.physics)
    assert counts["balls_left"] == 73 and counts["balls_in_mug"] == 0 and counts["balls_lost"] == 0
    with pytest.raises(
        ValueError, match=r"outside the valid range \[\[0.05, 0.05, 0.0\], \[1.0, 1.0, 1.0\]\]"
    ):
        env.reset(options={"context": [1.2, 0.5, 0.5]})
    with pytest.raises(ValueError, match=r"context has shape \(1,\), expected \(3,\)"):
        env.reset(options={"context": [0.5]})
    with pytest.raises(ValueError, match="unknown reset options"):
        env.reset(options={"colour": 1})


def test_balls_are_conserved_at_every_step_and_stack_in_the_mug(env1d) -> None:
    rollout = execute(env1d, _ramp(), context=[1.0])
    traj = rollout.trajectory
    total = traj["balls_in_mug"] + traj["balls_left"] + traj["balls_spilled"]
    np.testing.assert_array_equal(total, MAX_BALLS)
    np.testing.assert_array_equal(traj["balls_lost"], 0)
    # Pouring everything fills the mug and no more: at most what the densest packing
    # (0.74) of its volume holds, and at least a loose random packing (0.55).
    volume = np.pi * pouring.MUG_RADIUS**2 * pouring.MUG_HEIGHT
    ball = 4 / 3 * np.pi * pouring.BALL_RADIUS**3
    assert 0.55 * volume / ball <= rollout.info["balls_in_mug"] <= 0.74 * volume / ball
    assert not rollout.info["sim_unstable"]
    # The recorded tilt follows the commanded one.
    np.testing.assert_allclose(
        traj["tilt"][50:140], np.interp(traj.time[50:140], [0, 5, 6], [0, 2.4, 2.4]), atol=0.03
    )


def test_geometry_helpers_round_trip() -> None:
    rng = np.random.default_rng(0)
    for _ in range(10):
        angles = rng.uniform([-1.0, -1.2, -1.0], [1.0, 1.2, 1.0])
        np.testing.assert_allclose(matrix_to_euler(euler_to_matrix(*angles)), angles, atol=1e-12)
    for tilt in (0.0, 0.7, 1.9):
        pivot, rotation = tilt_pose(tilt)
        assert measured_tilt(rotation) == pytest.approx(tilt)
        np.testing.assert_allclose(pivot, pouring.PIVOT_START)


@pytest.mark.parametrize("env_id", ["lfd/PandaPouring1D-v1", "lfd/PandaPouring3D-v1"])
def test_movement_to_tcp_is_hand_from_pitcher_row_by_row(env_id: str) -> None:
    """The closed-form conversion against the scene's matrices, over the movement's range."""
    env = gym.make(env_id)
    env.reset(seed=3)
    task = env.unwrapped.task
    rng = np.random.default_rng(0)
    if task.config.six_dof:
        values = np.hstack([rng.uniform(0.2, 0.6, (40, 3)), rng.uniform(-7.0, 7.0, (40, 3))])
    else:
        values = rng.uniform(-0.2, 3.0, (40, 1))
    poses = task._movement_to_tcp(values)
    for value, pose in zip(values, poses, strict=True):
        if task.config.six_dof:
            pivot, rotation = value[:3], euler_to_matrix(*value[3:]) @ pouring.PITCHER_UPRIGHT
        else:
            pivot, rotation = tilt_pose(float(value[0]))
        position, hand = pouring.hand_from_pitcher(pivot, rotation, task.grasp)
        np.testing.assert_allclose(pose[:3], position, atol=1e-12)
        np.testing.assert_allclose(quat_to_mat(pose[3:]), hand, atol=1e-12)
    assert np.all(np.sum(poses[1:, 3:] * poses[:-1, 3:], axis=1) >= 0.0)  # continuous


def test_reward_sums_to_the_documented_return(env1d) -> None:
    env1d.reset(seed=0, options={"context": [0.7]})
    total, done = 0.0, False
    while not done:
        _, reward, terminated, truncated, info = env1d.step(np.array([0.6]))
        total += reward
        done = terminated or truncated
    assert total == pytest.approx((info["target"] - info["task_cost"]) / MUG_FULL)


@pytest.mark.parametrize("dims, context", [(1, [0.8]), (2, [0.9, 0.5]), (3, [0.9, 0.6, 0.3])])
def test_oracle_pours_close_to_the_target_and_records_its_movement(dims: int, context) -> None:
    env = gym.make(f"lfd/PandaPouring{dims}D-v0")
    base = env.unwrapped
    demonstration = base.oracle.demonstrate(context, np.random.default_rng(0))
    assert demonstration.info["balls_lost"] == 0
    assert demonstration.task_cost <= 5  # a feasible context (see the closing note for statistics)
    movement = demonstration_movement(demonstration.trajectory, base.task.movement_columns)
    assert movement.n_steps == 100 and movement.columns == base.task.movement_columns
    np.testing.assert_allclose(movement.time[[0, -1]], [0.0, 6.0])
    assert (
        demonstration.commanded is not None and demonstration.commanded.columns == movement.columns
    )
    again = base.oracle.demonstrate(context, np.random.default_rng(0))
    assert again.trajectory == demonstration.trajectory  # a deterministic teacher


def test_the_same_movement_pours_the_same_balls(env1d) -> None:
    # Bitwise determinism; open-loop replays of demonstrations do not reproduce their count
    # (the pour is chaotic, see scripts/bench_pouring_physics.py).
    first = execute(env1d, _ramp(2.2), context=[0.7])
    second = execute(env1d, _ramp(2.2), context=[0.7])
    assert first.trajectory == second.trajectory


def test_database_contexts_follow_the_thesis() -> None:
    one = database_contexts(1)
    assert (
        one.shape == (100, 1)
        and one[0, 0] == pytest.approx(0.05)
        and one[-1, 0] == pytest.approx(1.0)
    )
    two = database_contexts(2)
    assert two.shape == (400, 2) and len(np.unique(two[:, 0])) == 20
    with pytest.raises(ValueError, match="on request"):
        database_contexts(3)


def test_database_build_save_load_and_split_independence(tmp_path) -> None:
    contexts = [[0.3, 0.2], [0.9, 0.6]]
    database = make_pouring_database(2, contexts=contexts, seed=1)
    assert database.movements.shape == (2, 100, 1) and len(database) == 2
    loaded = PouringDatabase.load(database.save(tmp_path / "db"))
    np.testing.assert_array_equal(loaded.movements, database.movements)
    np.testing.assert_array_equal(
        loaded.outcomes["balls_in_mug"], database.outcomes["balls_in_mug"]
    )
    assert loaded.columns == ("tilt",) and loaded.metadata["seed"] == 1
    split = make_pouring_database(2, contexts=contexts, seed=1, n_jobs=2)
    np.testing.assert_array_equal(split.movements, database.movements)


def test_physics_options_are_validated() -> None:
    with pytest.raises(ValueError, match="ball_joints must be"):
        pouring.BallSettings(ball_joints="ball")
    with pytest.raises(ValueError, match="context_dims must be 1, 2 or 3"):
        GranularPouringTask(4)
