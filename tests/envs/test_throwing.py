"""lfd/PandaThrowing-v1: the can, its release, the oracle, the database and its replay."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from lfd_envs import execute
from lfd_envs.domains.throwing.database import (
    TRAJECTORY_COLUMNS,
    ThrowingDatabase,
    make_throwing_database,
    throwing_goals,
)
from lfd_envs.domains.throwing.oracle import movement_limits, movement_time, quintic_path
from lfd_envs.domains.throwing.task import (
    CAN_HALF_HEIGHT,
    CAN_RADIUS,
    GOAL_HIGH,
    GOAL_LOW,
    N_MOVEMENT,
    PLACE_RADIUS,
    RELEASE_TIME,
    START_QPOS,
    evaluation_goals,
)
from lfd_envs.execution import evaluate_movements
from lfd_envs.oracle import DatabaseOracle
from lfd_envs.records import JOINT_COLUMNS, Trajectory
from lfd_envs.robot.panda import TORQUE_LIMITS


@pytest.fixture(scope="module")
def env():
    environment = gym.make("lfd/PandaThrowing-v1")
    yield environment
    environment.close()


def hold_start() -> Trajectory:
    time = movement_time()
    return Trajectory(time, np.tile(START_QPOS, (N_MOVEMENT, 1)), JOINT_COLUMNS)


def test_the_can_is_held_until_the_release_then_falls_and_rests(env) -> None:
    rollout = execute(env, hold_start(), context=[0.5, 0.0])
    trajectory = rollout.trajectory
    held = trajectory.time < RELEASE_TIME - 1e-6
    offset = trajectory[["can_z"]][:, 0] - trajectory[["tcp_z"]][:, 0]
    np.testing.assert_allclose(offset[held], offset[0], atol=1e-3)  # welded to the hand
    # Dropped tilted from 0.7 m, it ends in a stable pose: upright or on its side.
    height = trajectory["can_z"][-1]
    assert min(abs(height - CAN_HALF_HEIGHT), abs(height - CAN_RADIUS)) < 2e-3
    assert rollout.info["can_at_rest"] and rollout.info["terminated"]
    assert rollout.info["landing_time"] > RELEASE_TIME
    assert trajectory.n_steps >= N_MOVEMENT  # the episode runs at least the movement
    final = np.asarray(rollout.info["final_position"])
    assert rollout.task_cost == pytest.approx(np.linalg.norm(final[:2] - [0.5, 0.0]))


def test_rewards_sum_to_the_start_distance_minus_the_task_cost(env) -> None:
    env.reset(seed=0, options={"context": [1.0, 0.2]})
    base = env.unwrapped
    start_distance = base.physics.floor_distance(base.task.goal)
    total, info, done = 0.0, {}, False
    rng = np.random.default_rng(0)
    while not done:
        _, reward, terminated, truncated, info = env.step(rng.uniform(-0.2, 0.2, 7))
        total += reward
        done = terminated or truncated
    assert total == pytest.approx(start_distance - info["task_cost"], abs=1e-9)
    assert info["mode"] in ("placed", "thrown")


@pytest.mark.parametrize("goal", [[0.35, -0.3], [0.65, 0.2], [0.9, 0.0], [1.25, -0.3], [1.3, 0.3]])
def test_oracle_reaches_goals_smoothly_within_the_limits(env, goal) -> None:
    base = env.unwrapped
    oracle, task = base.oracle, base.task
    peak = {"torque": 0.0}
    original = task.after_period

    def watch(physics):
        # Servo, feed-forward and gravity torques together, as the joints receive them.
        ratio = np.abs(physics.data.qfrc_actuator[:7]) / TORQUE_LIMITS
        peak["torque"] = max(peak["torque"], float(ratio.max()))
        original(physics)

    task.after_period = watch
    try:
        demonstration = oracle.demonstrate(goal, np.random.default_rng(0))
    finally:
        task.after_period = original
    placed = np.hypot(*goal) <= PLACE_RADIUS
    assert demonstration.info["oracle_mode"] == ("place" if placed else "throw")
    assert demonstration.info["mode"] == ("placed" if placed else "thrown")
    assert demonstration.task_cost < (0.01 if placed else 0.05)
    recorded = demonstration.trajectory.select(JOINT_COLUMNS)
    limits = movement_limits(recorded)
    assert limits["position"] < 0 and limits["velocity"] < 1.0
    assert peak["torque"] < 1.0  # never saturated
    # Smooth: no jerk spikes in the recorded joint angles.
    acceleration = np.diff(recorded.values, n=2, axis=0) * 240.0**2
    assert np.max(np.abs(acceleration)) < 60.0


def _oracle_costs(env, n_place: int, n_throw: int) -> tuple[np.ndarray, np.ndarray]:
    goals = throwing_goals(n_place, n_throw, seed=123)
    oracle = env.unwrapped.oracle
    costs = np.array([oracle.demonstrate(g, np.random.default_rng(0)).task_cost for g in goals])
    return costs[:n_place], costs[n_place:]


def test_oracle_places_to_a_millimetre_and_throws_to_a_centimetre(env) -> None:
    """The database's property on a stated sample (goals of seed 123: 8 placements, 20 throws).

    Placements median < 1 mm; throws median < 1 cm and <= 10 cm on >= 95 % (at least
    19 of the 20), the claim the full database is held to under ``-m slow``.
    """
    placed, thrown = _oracle_costs(env, 8, 20)
    assert np.median(placed) < 0.001
    assert np.median(thrown) < 0.01 and np.mean(thrown <= 0.10) >= 0.95


def test_the_first_movement_places_within_reach_and_throws_beyond(env) -> None:
    oracle = env.unwrapped.oracle
    near, far = np.array([0.5, 0.1]), np.array([1.2, -0.2])
    assert np.hypot(*near) <= PLACE_RADIUS < np.hypot(*far)
    assert oracle.first_movement(near) == oracle.place_movement(near)
    speed = oracle.ballistic_speed(float(np.hypot(*far)))
    assert oracle.first_movement(far) == oracle.throw_movement(speed, float(np.arctan2(-0.2, 1.2)))


@pytest.mark.slow
def test_oracle_property_over_the_whole_database(env) -> None:
    """200 placements median < 1 mm; 260 throws median < 1 cm, <= 10 cm on >= 95 %."""
    placed, thrown = _oracle_costs(env, 200, 260)
    assert np.median(placed) < 0.001
    assert np.median(thrown) < 0.01 and np.mean(thrown <= 0.10) >= 0.95


def test_threaded_evaluation_gives_the_sequential_costs(env) -> None:
    """mujoco.rollout in C threads reproduces execute() bit for bit (no warm start)."""
    oracle = env.unwrapped.oracle
    goals = np.array([[0.5, -0.2], [0.9, 0.3], [1.25, -0.1]])
    movements = {
        tuple(g): oracle.place_movement(g)
        if np.hypot(*g) <= PLACE_RADIUS
        else oracle.throw_movement(oracle.ballistic_speed(float(np.hypot(*g))), 0.0)
        for g in goals
    }

    def movement_at(goal):
        return movements[tuple(goal)]

    sequential = evaluate_movements(env, movement_at, goals, rollout=False)
    threaded = evaluate_movements(env, movement_at, goals, n_threads=2)
    np.testing.assert_array_equal(threaded, sequential)
    assert np.all(sequential > 0)


def test_same_movement_same_landing(env) -> None:
    movement = env.unwrapped.oracle.throw_movement(2.2, 0.1)
    first = execute(env, movement, context=[1.0, 0.1])
    second = execute(env, movement, context=[1.0, 0.1])
    np.testing.assert_array_equal(first.trajectory.values, second.trajectory.values)
    assert first.info["final_position"] == second.info["final_position"]


def test_database_replay_reproduces_the_final_position(env, tmp_path) -> None:
    goals = np.vstack([throwing_goals(2, 2, seed=5)])
    database = make_throwing_database(goals, seed=5)
    assert database.trajectories.shape == (4, N_MOVEMENT, 10)
    assert database.columns == TRAJECTORY_COLUMNS
    assert database.thrown.tolist() == [False, False, True, True]
    loaded = ThrowingDatabase.load(database.save(tmp_path / "db"))
    np.testing.assert_array_equal(loaded.trajectories, database.trajectories)
    np.testing.assert_array_equal(loaded.commanded, database.commanded)
    assert loaded.columns == database.columns
    # The commanded joints are the oracle's own movement at the database's samples, and
    # the recorded ones trail them (the servo's lag: 8e-4 rad at most here, enough to move a
    # thrown can's landing by millimetres).
    oracle = env.unwrapped.oracle
    again = oracle.demonstrate(database.goals[3], np.random.default_rng(3))
    expected = again.commanded.select(JOINT_COLUMNS).resample(database.time).values
    np.testing.assert_allclose(database.commanded[3], expected, atol=1e-12)
    lag = np.abs(database.commanded - database.trajectories[:, :, :7]).max()
    assert 1e-4 < lag < 0.05
    # The database oracle hands the commanded movement out with the recorded one.
    answer = DatabaseOracle(database).demonstrate(database.goals[2], np.random.default_rng(0))
    assert answer.commanded is not None and answer.commanded.columns == JOINT_COLUMNS
    np.testing.assert_array_equal(answer.commanded.values, database.commanded[2])
    with pytest.raises(ValueError, match="commanded has shape"):
        ThrowingDatabase(
            database.goals, database.time, database.columns, database.trajectories,
            database.final_positions, database.thrown, database.task_costs,
            commanded=database.commanded[:, :5],
        )  # fmt: skip
    for k in range(len(database)):
        movement = Trajectory(database.time, database.trajectories[k, :, :7], JOINT_COLUMNS)
        replay = execute(env, movement, context=database.goals[k])
        error = np.linalg.norm(
            np.asarray(replay.info["final_position"][:2]) - database.final_positions[k, :2]
        )
        assert error < 0.02


def test_goals_split_between_reach_and_beyond() -> None:
    goals = throwing_goals(30, 40, seed=1)
    radius = np.hypot(goals[:, 0], goals[:, 1])
    assert np.all(radius[:30] <= PLACE_RADIUS) and np.all(radius[30:] > PLACE_RADIUS)
    assert np.all((goals >= GOAL_LOW) & (goals <= GOAL_HIGH))
    np.testing.assert_array_equal(throwing_goals(30, 40, seed=1), goals)
    grid = evaluation_goals()
    assert grid.shape == (25, 2)
    np.testing.assert_allclose(grid.min(axis=0), GOAL_LOW)
    np.testing.assert_allclose(grid.max(axis=0), GOAL_HIGH)


def test_invalid_movements_and_goals_are_rejected(env) -> None:
    valid = r"outside the valid range \[\[0.3, -0.35\], \[1.3, 0.35\]\]"
    with pytest.raises(ValueError, match=valid):
        env.reset(options={"context": [2.0, 0.0]})
    bad = hold_start().values.copy()
    bad[:, 3] = 0.5  # joint 4 must stay below -0.0698
    with pytest.raises(ValueError, match=r"joint4 of the movement leaves its range"):
        execute(env, Trajectory(movement_time(), bad, JOINT_COLUMNS), context=[0.5, 0.0])
    with pytest.raises(ValueError, match="lacks columns"):
        execute(env, Trajectory(movement_time(), bad[:, :3], ("a", "b", "c")), context=[0.5, 0])


def test_quintic_path_meets_its_knots() -> None:
    knots = [
        (0.0, np.zeros(2), np.zeros(2)),
        (1.0, np.array([1.0, -1.0]), np.array([2.0, 0.5])),
        (2.0, np.array([3.0, 0.0]), np.zeros(2)),
    ]
    times = np.linspace(0, 2.5, 2501)
    path = quintic_path(knots, times)
    velocity = np.gradient(path, times, axis=0)
    for t, q, v in knots:
        k = int(round(t * 1000))
        np.testing.assert_allclose(path[k], q, atol=1e-12)
        np.testing.assert_allclose(velocity[min(k, 1999)], v, atol=5e-3)
    np.testing.assert_allclose(path[-1], [3.0, 0.0])


def test_the_single_cans_rest_rule_decides_as_the_batched_one() -> None:
    """can_rests (floats, the single env's step) against rest_since_after (arrays)."""
    from lfd_envs.domains.throwing.task import (
        POSE_TOLERANCE,
        REST_ANGULAR_SPEED,
        REST_SPEED,
        can_rests,
        rest_since_after,
    )

    rng = np.random.default_rng(3)
    n = 4000
    # Speeds and heights spread around every threshold, some exactly on it.
    direction = rng.normal(size=(n, 6))
    direction[:, :3] /= np.linalg.norm(direction[:, :3], axis=1, keepdims=True)
    direction[:, 3:] /= np.linalg.norm(direction[:, 3:], axis=1, keepdims=True)
    velocity = np.hstack(
        [
            direction[:, :3] * REST_SPEED * rng.uniform(0.9, 1.1, (n, 1)),
            direction[:, 3:] * REST_ANGULAR_SPEED * rng.uniform(0.9, 1.1, (n, 1)),
        ]
    )
    velocity[::7, :3] = [REST_SPEED, 0.0, 0.0]
    base = np.where(rng.random(n) < 0.5, CAN_HALF_HEIGHT, CAN_RADIUS)
    height = base + POSE_TOLERANCE * rng.uniform(-1.2, 1.2, n)
    height[::11] = base[::11] + POSE_TOLERANCE
    since = rest_since_after(np.full(n, np.nan), 1.0, velocity, height)
    single = np.array([can_rests(v, float(h)) for v, h in zip(velocity, height, strict=True)])
    np.testing.assert_array_equal(single, ~np.isnan(since))
    assert 0.1 < single.mean() < 0.9  # both outcomes are exercised
