"""The liquid pouring worlds (``lfd/PandaPouring{1,2,3}D-v1``) and their teacher.

The liquid model itself is tested in ``test_liquid.py``; these tests check it inside the
environments: determinism, conservation at every physics step, a stream that misses the
mug, and the teacher's accuracy and smoothness (``scripts/liquid_oracle_report.py``).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from lfd_envs import execute
from lfd_envs.records import Trajectory

TIME = np.linspace(0.0, 6.0, 100)
TILT = np.interp(TIME, [0.0, 1.5, 3.5, 4.5, 6.0], [0.0, 1.9, 2.2, 1.0, 0.5])


def test_a_movement_repeats_bit_for_bit() -> None:
    env = gym.make("lfd/PandaPouring2D-v1")
    movement = Trajectory(TIME, TILT, ("tilt",))
    first = execute(env, movement, context=[0.8, 0.5], seed=0)
    second = execute(env, movement, context=[0.8, 0.5], seed=3)
    np.testing.assert_array_equal(first.trajectory.values, second.trajectory.values)
    assert first.task_cost == second.task_cost and first.info == second.info
    assert first.info["liquid_in_mug"] > 10  # the movement pours


def test_the_liquid_is_conserved_at_every_physics_step() -> None:
    env = gym.make("lfd/PandaPouring1D-v1")
    liquid = env.unwrapped.task.liquid
    step, gaps = liquid.step, []

    def checked(*args, **kwargs):
        poured = step(*args, **kwargs)
        gaps.append(abs(liquid.left + liquid.in_mug + liquid.spilled - liquid.initial))
        return poured

    liquid.step = checked
    rollout = execute(env, Trajectory(TIME, TILT, ("tilt",)), context=[1.0], seed=0)
    assert len(gaps) == round(7.0 / env.unwrapped.task.physics_dt)  # every physics step
    assert max(gaps) <= 1e-9
    assert rollout.info["liquid_in_mug"] > 10


def test_a_pitcher_held_away_from_the_mug_spills_everything() -> None:
    env = gym.make("lfd/PandaPouring3D-v1")
    task = env.unwrapped.task
    env.reset(options={"context": [0.8, 0.5, 0.5]})
    start = task.start_movement()
    away = start + np.array([0.25, 0.0, 0.0, 0.0, 0.0, 0.0])  # 25 cm beyond the mug
    poured = away + np.array([0.0, 0.0, 0.0, 0.0, -2.4, 0.0])
    values = np.array([start, away, poured, poured])
    movement = Trajectory(np.array([0.0, 1.5, 3.5, 6.0]), values, task.movement_columns)
    rollout = execute(env, movement, context=[0.8, 0.5, 0.5], seed=0)
    info = rollout.info
    assert info["liquid_in_mug"] == 0.0
    assert info["liquid_spilled"] > 0.9 * (info["liquid_initial"] - info["liquid_left"]) > 20
    assert rollout.task_cost == pytest.approx(50 * 0.5)


@pytest.mark.parametrize("version", [0, 1])
def test_recorded_pitcher_angles_stay_continuous_past_a_quarter_turn(version: int) -> None:
    """A low-fill 3D pour tilts past pi/2: the recorded Euler angles must not jump by pi.

    Both worlds record the same pose columns; the learners of the 6-D pose read them.
    """
    from lfd_envs.rotations import euler_to_matrix

    env = gym.make(f"lfd/PandaPouring3D-v{version}")
    base = env.unwrapped
    # The commanded 6-D pose of a pour to 1.9 rad (pitch -1.9) from the start pose.
    start = base.task.start_movement()
    pose = np.tile(start, (len(TIME), 1))
    pose[:, 4] = -np.interp(TIME, [0.0, 3.0, 6.0], [0.0, 1.9, 1.9])
    rollout = execute(
        env, Trajectory(TIME, pose, base.task.movement_columns), context=[0.2, 0.3, 0.5]
    )
    angles = rollout.trajectory.select(("roll", "pitch", "yaw")).values
    assert angles[:, 1].min() < -np.pi / 2 - 0.2  # it went past the quarter turn
    assert np.abs(np.diff(angles, axis=0)).max() < 0.2  # and nothing jumped
    np.testing.assert_allclose(angles[-1], [0.0, -1.9, 0.0], atol=0.05)  # as commanded
    for row in angles[::20]:  # still the recorded rotation: the standard triple's matrix
        standard = np.array(row)
        standard[1] = np.clip(standard[1], -np.pi, np.pi)
        assert np.allclose(euler_to_matrix(*row), euler_to_matrix(*standard), atol=1e-12)
