"""lfd/PandaWiping-v0: ink, erasing, pressing, rewards and the contact statistics."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from lfd_envs import execute
from lfd_envs.domains.wiping import task as wiping
from lfd_envs.domains.wiping.contact import force_statistics, record_contact, stroke_statistics
from lfd_envs.domains.wiping.task import (
    CONTACT_HEIGHT,
    INK_SHAPE,
    cell_centers,
    coarse_ink,
    footprint,
)
from lfd_envs.records import TCP_POSITION_COLUMNS, Trajectory


@pytest.fixture
def env():
    environment = gym.make("lfd/PandaWiping-v0")
    yield environment
    environment.close()


def _stroke(y_from: float, y_to: float, z: float, x: float = 0.5) -> Trajectory:
    """Descend from the start, then slide along y at height z (1 s down, 3 s along)."""
    time = np.arange(0.0, 5.0, 0.05)
    y = np.interp(time, [0.0, 1.0, 4.0], [y_from, y_from, y_to])
    z_path = np.interp(time, [0.0, 1.0], [CONTACT_HEIGHT + 0.08, z])
    return Trajectory(
        time, np.column_stack([np.full_like(time, x), y, z_path]), TCP_POSITION_COLUMNS
    )


def test_footprint_matches_brute_force_and_rotates() -> None:
    centers = cell_centers()
    rng = np.random.default_rng(0)
    for _ in range(5):
        center = rng.uniform([0.42, -0.15], [0.58, 0.15])
        angle = rng.uniform(0, np.pi)
        axis = np.array([np.cos(angle), np.sin(angle)])
        mask = footprint(center, axis, np.array([0.06, 0.025]))
        expected = np.zeros(INK_SHAPE, dtype=bool)
        for ix, iy in np.ndindex(*INK_SHAPE):
            d = centers[ix, iy] - center
            along = d @ axis
            across = d @ np.array([-axis[1], axis[0]])
            expected[ix, iy] = abs(along) <= 0.06 and abs(across) <= 0.025
        np.testing.assert_array_equal(mask, expected)
        assert 40 <= mask.sum() <= 75  # ~ 12 x 5 cells of 1 cm


def test_coarse_ink_summarises_blocks() -> None:
    initial = np.zeros(INK_SHAPE, dtype=bool)
    initial[:5, :5] = True  # exactly block (0, 0)
    left = initial.copy()
    left[:5, :2] = False
    summary = coarse_ink(left, initial)
    assert summary.shape == (32,)
    assert summary[0] == pytest.approx(15 / 25) and np.all(summary[1:] == 0)


def test_ink_is_seeded_settable_and_validated(env) -> None:
    env.reset(seed=4)
    first = env.unwrapped.task.ink.copy()
    env.reset(seed=4)
    np.testing.assert_array_equal(env.unwrapped.task.ink, first)
    env.reset(seed=5)
    assert not np.array_equal(env.unwrapped.task.ink, first)
    assert first.mean() >= 0.1
    custom = np.zeros(INK_SHAPE, dtype=bool)
    custom[3:6, 10:20] = True
    obs, _ = env.reset(seed=0, options={"ink": custom})
    np.testing.assert_array_equal(env.unwrapped.task.ink, custom)
    assert obs[20] == 1.0  # fraction of ink left
    with pytest.raises(ValueError, match=r"ink has shape \(2, 2\), expected \(20, 40\)"):
        env.reset(options={"ink": np.ones((2, 2))})
    with pytest.raises(ValueError, match="unknown reset options \\['colour'\\]"):
        env.reset(options={"colour": "red"})
    with pytest.raises(ValueError, match="outside the valid range"):
        env.reset(options={"context": [0.5, 0.0, 0.0]})


def test_pressing_stroke_erases_its_band_and_hovering_does_not(env) -> None:
    ink = np.ones(INK_SHAPE, dtype=bool)
    start = [0.5, -0.15, CONTACT_HEIGHT + 0.08]
    hover = execute(
        env, _stroke(-0.15, 0.15, CONTACT_HEIGHT + 0.03), context=start, options={"ink": ink}
    )
    assert hover.task_cost == 1.0 and hover.info["contact_fraction"] == 0.0
    press = execute(env, _stroke(-0.15, 0.15, CONTACT_HEIGHT), context=start, options={"ink": ink})
    left = env.unwrapped.task.ink
    rows = cell_centers()[:, 0, 0]
    band = np.abs(rows - 0.5) <= 0.055  # under the 12 cm eraser (x = 0.5 +- 0.06)
    columns = np.abs(cell_centers()[0, :, 1]) <= 0.13  # the slid part, clear of its ends
    assert not left[np.ix_(band, columns)].any()
    outside = np.abs(rows - 0.5) >= 0.075
    assert left[outside].all()
    assert 0.2 < 1 - press.task_cost < 0.7
    assert 5.0 < press.info["mean_contact_force"] < 20.0  # 10 N pressing force
    assert press.info["contact_fraction"] > 0.4
    assert press.info["ink_left"] == left.sum() and press.info["ink_initial"] == ink.size


def test_return_equals_one_minus_task_cost(env) -> None:
    env.reset(seed=2, options={"context": [0.5, 0.0, CONTACT_HEIGHT + 0.06]})
    total, done = 0.0, False
    rng = np.random.default_rng(0)
    while not done:
        action = rng.uniform(-1, 1, 3)
        action[2] = -1.0  # push down onto the board
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        done = terminated or truncated
    assert total == pytest.approx(1.0 - info["task_cost"], abs=1e-12)
    assert info["task_cost"] < 1.0  # random scrubbing in contact erased something


def test_low_rotational_stiffness_about_the_board_normal() -> None:
    stiffness = wiping.STIFFNESS
    assert stiffness[5] < 0.1 * min(stiffness[3], stiffness[4])


def test_touch_history_holds_the_contact_force_of_every_physics_step(env) -> None:
    """The pressure filter reads MuJoCo's touch history: it must be the per-step contact force."""
    from lfd_envs.control.reference import hold
    from lfd_envs.control.tracking import track
    from lfd_envs.environment import unwrap

    base = unwrap(env)
    env.reset(seed=0, options={"context": [0.5, 0.0, wiping.CONTACT_HEIGHT + 0.05]})
    task, physics = base.task, base.physics
    pressed = physics.tcp_pos() - np.array([0.0, 0.0, 0.08])  # into the board
    per_step: list[tuple[float, float]] = []

    def record(p) -> None:
        # After a step the contacts are those of the state at time - dt.
        per_step.append((round(p.time - p.timestep, 9), p.contact_force()))

    track(
        physics,
        hold("task", pressed, quat=task.quat),
        200,
        settings=task.controller_settings(),
        on_substep=record,
    )
    times, forces = physics.touch_history()
    assert times.size == task.substep_stride
    recorded = dict(per_step)
    np.testing.assert_allclose([recorded[round(float(t), 9)] for t in times], forces)
    assert forces.max() > 1.0  # the eraser is pressed: the values are not all zero


def test_force_statistics_of_an_on_off_force_match_its_closed_form() -> None:
    """A bounce of 3 steps at 30 N and 10 steps at 0 (2-ms steps): duty p = 3/13, so
    std/mean = sqrt((1 - p) / p), zero-force share 1 - p, runs of 3 and 10 steps, and the
    fundamental 1 / 26 ms (the largest harmonic of a 3/13 pulse train) dominates."""
    force = np.tile(np.r_[np.full(3, 30.0), np.zeros(10)], 40)
    stats = force_statistics(force, 0.002)
    p = 3 / 13
    assert stats.mean == pytest.approx(30 * p)
    assert stats.ratio == pytest.approx(np.sqrt((1 - p) / p))
    assert stats.zero_fraction == pytest.approx(1 - p)
    assert (stats.mean_on_steps, stats.mean_off_steps) == (3.0, 10.0)
    assert stats.dominant_frequency == pytest.approx(1 / (13 * 0.002))
    steady = force_statistics(10.0 + np.sin(np.arange(500) * 2 * np.pi * 0.02), 0.002)
    assert steady.ratio == pytest.approx(1 / (np.sqrt(2) * 10.0))
    assert steady.zero_fraction == 0.0 and steady.mean_off_steps == 0.0
    assert steady.dominant_frequency == pytest.approx(10.0)  # 0.02 cycles per 2-ms step


def test_the_eraser_stays_on_the_board_through_the_teachers_strokes() -> None:
    """Over the steady middle of every stroke of the teacher's demonstration, the raw
    per-step contact force (not the 10-ms pressure) is never zero and its std is below
    (1 - ERASE_FORCE / PRESS_FORCE) / 3 = 0.27 of its mean.

    Why that fraction: a steady contact keeps the eraser on the board, so that the erase
    rule would hold on the raw force itself, its mean less three standard deviations above
    the 2-N erase force at the nominal 10-N press. What a steady stroke has left is the
    press's slow change over the board and the arm riding its felt pad (about 0.1 mm of
    compression) at 6-13 Hz, excited by the teacher's 6-9 Hz tremor: std/mean 0.09-0.23.
    A bouncing contact is an on-off force, std/mean = sqrt((1 - p) / p) for a duty p:
    with the rigid pad 2.4-2.7 (p = 0.13-0.15, on for 1-2 steps at 45-60 N, off for 8-12).
    """
    record = record_contact([0.5, 0.0, CONTACT_HEIGHT + 0.1], np.random.default_rng(0))
    summary = stroke_statistics(record)
    assert len(summary["strokes"]) >= 3  # 4 s of rhythm: two strokes per 2-s period
    bound = (1 - wiping.ERASE_FORCE / wiping.PRESS_FORCE) / 3
    for stats in summary["strokes"]:
        assert stats.zero_fraction == 0.0
        assert stats.ratio < bound
        assert stats.mean > wiping.ERASE_FORCE
