"""Trajectory/Rollout records and controller references."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lfd_envs.control.reference import Reference, SetpointSchedule, hold, minimum_jerk
from lfd_envs.records import (
    JOINT_COLUMNS,
    TCP_POSITION_COLUMNS,
    TCP_QUAT_COLUMNS,
    Rollout,
    Trajectory,
)


def test_trajectory_is_read_only_and_copies_its_input() -> None:
    values = np.arange(6.0).reshape(3, 2)
    traj = Trajectory(np.array([0.0, 0.1, 0.2]), values, ("a", "b"))
    values[0, 0] = 99.0
    assert traj["a"][0] == 0.0
    with pytest.raises(ValueError):
        traj.values[0, 0] = 1.0
    with pytest.raises(ValueError):
        traj.time[0] = 1.0
    with pytest.raises(AttributeError):
        traj.columns = ("x", "y")  # type: ignore[misc]


def test_trajectory_validation_messages() -> None:
    with pytest.raises(ValueError, match=r"values has shape \(3, 2\), expected \(3, 3\)"):
        Trajectory(np.arange(3.0), np.zeros((3, 2)), ("a", "b", "c"))
    with pytest.raises(ValueError, match="strictly increasing"):
        Trajectory(np.array([0.0, 0.0]), np.zeros((2, 1)), ("a",))
    with pytest.raises(ValueError, match=r"NaN or inf in columns \['b'\]"):
        Trajectory(np.arange(2.0), np.array([[0.0, np.nan], [0.0, 0.0]]), ("a", "b"))
    with pytest.raises(ValueError, match="unique"):
        Trajectory(np.arange(2.0), np.zeros((2, 2)), ("a", "a"))
    with pytest.raises(KeyError, match="no column 'z'"):
        Trajectory(np.arange(2.0), np.zeros((2, 1)), ("a",))["z"]


def test_trajectory_select_resample_and_dict_round_trip() -> None:
    traj = Trajectory.uniform(
        np.column_stack([np.arange(5.0), 2 * np.arange(5.0)]), ("a", "b"), dt=0.5
    )
    assert traj.n_steps == 5 and traj.duration == 2.0
    assert traj.select(["b"]).columns == ("b",)
    np.testing.assert_allclose(traj.resample([0.25, 1.0])["b"], [1.0, 4.0])
    assert Trajectory.from_dict(traj.to_dict()) == traj
    both = Trajectory.from_columns(np.arange(2.0), {"x": [1.0, 2.0], "v": np.ones((2, 2))})
    assert both.columns == ("x", "v_0", "v_1")


def test_a_trajectory_declares_its_movement_columns() -> None:
    time = np.linspace(0.0, 1.0, 5)
    values = np.column_stack([time, 2 * time, -time])
    recorded = Trajectory(time, values, ("tilt", "x", "y"), ("tilt",))
    assert recorded.movement_columns == ("tilt",)
    assert recorded.movement() == Trajectory(time, time, ("tilt",))
    assert recorded.resample(np.linspace(0, 1, 3)).movement_columns == ("tilt",)
    assert recorded.select(("x", "tilt")).movement_columns is None  # a plain selection
    assert Trajectory.from_dict(recorded.to_dict()) == recorded
    assert recorded != Trajectory(time, values, ("tilt", "x", "y"))  # the declaration counts
    plain = Trajectory(time, values, ("tilt", "x", "y"))
    assert plain.movement() == plain and "movement_columns" not in plain.to_dict()
    with pytest.raises(ValueError, match=r"not columns: \['z'\]"):
        Trajectory(time, values, ("tilt", "x", "y"), ("z",))
    with pytest.raises(ValueError, match="must be distinct names"):
        Trajectory(time, values, ("tilt", "x", "y"), ("x", "x"))
    with pytest.raises(TypeError, match="movement_columns must be a sequence of names"):
        Trajectory(time, values, ("tilt", "x", "y"), "tilt")


def test_rollout_is_frozen() -> None:
    traj = Trajectory(np.arange(2.0), np.zeros((2, 1)), ("a",))
    rollout = Rollout(context=[0.1, 0.2], trajectory=traj, task_cost=1, info={"k": 1})
    assert rollout.task_cost == 1.0 and isinstance(rollout.task_cost, float)
    with pytest.raises(TypeError):
        rollout.info["k"] = 2  # type: ignore[index]
    with pytest.raises(ValueError):
        rollout.context[0] = 1.0


@settings(max_examples=25, deadline=None)
@given(st.integers(min_value=3, max_value=30), st.integers(min_value=0, max_value=2**16))
def test_cubic_reference_interpolates_samples_and_differentiates_them(n: int, seed: int) -> None:
    rng = np.random.default_rng(seed)
    time = np.cumsum(rng.uniform(0.05, 0.2, n))
    values = rng.normal(size=(n, 7))
    ref = Reference(Trajectory(time, values, JOINT_COLUMNS))
    sp = ref(time)
    np.testing.assert_allclose(sp.position, values, atol=1e-9)
    # Velocity is the derivative of position (central differences), inside the knots.
    t = np.linspace(time[0] + 1e-3, time[-1] - 1e-3, 50)
    h = 1e-6
    numeric = (ref(t + h).position - ref(t - h).position) / (2 * h)
    np.testing.assert_allclose(ref(t).velocity, numeric, rtol=1e-4, atol=1e-4)


def test_reference_holds_the_end_samples_at_rest() -> None:
    time = np.array([1.0, 2.0, 3.0])
    values = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.1, 0.0]])
    ref = Reference(Trajectory(time, values, TCP_POSITION_COLUMNS), default_quat=[1, 0, 0, 0])
    sp = ref(np.array([0.0, 5.0]))
    np.testing.assert_allclose(sp.position, values[[0, -1]])
    np.testing.assert_array_equal(sp.velocity, 0.0)
    np.testing.assert_array_equal(sp.acceleration, 0.0)


def test_linear_reference_velocity_is_the_segment_slope() -> None:
    ref = Reference(
        Trajectory(np.array([0.0, 0.5]), np.array([[0.0] * 7, [1.0] * 7]), JOINT_COLUMNS),
        interpolation="linear",
    )
    sp = ref(np.array([0.1, 0.25]))
    np.testing.assert_allclose(sp.position[:, 0], [0.2, 0.5])
    np.testing.assert_allclose(sp.velocity, 2.0)


def test_orientation_slerp_and_angular_velocity() -> None:
    angle = 1.0
    q0 = np.array([1.0, 0.0, 0.0, 0.0])
    q1 = np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])  # rotation about z
    values = np.array([[0, 0, 0, *q0], [0, 0, 0, *q1]])
    ref = Reference(
        Trajectory(np.array([0.0, 2.0]), values, TCP_POSITION_COLUMNS + TCP_QUAT_COLUMNS)
    )
    sp = ref(np.array([1.0]))
    np.testing.assert_allclose(sp.quat[0], [np.cos(angle / 4), 0, 0, np.sin(angle / 4)], atol=1e-12)
    np.testing.assert_allclose(sp.angvel[0], [0, 0, angle / 2], atol=1e-12)


def test_reference_errors_name_what_is_missing() -> None:
    with pytest.raises(ValueError, match="needs joint columns"):
        Reference(Trajectory(np.arange(2.0), np.zeros((2, 1)), ("tilt",)))
    with pytest.raises(ValueError, match="orientation columns"):
        Reference(Trajectory(np.arange(2.0), np.zeros((2, 3)), TCP_POSITION_COLUMNS))
    with pytest.raises(ValueError, match="holding a task-space set-point needs quat"):
        hold("task", np.zeros(3))
    sp = hold("joint", np.ones(7), gripper=0.02)(np.array([0.0, 1.0]))
    np.testing.assert_array_equal(sp.gripper, [0.02, 0.02])


def test_slerp_matches_scipy_on_random_quaternions() -> None:
    from scipy.spatial.transform import Rotation, Slerp

    from lfd_envs.rotations import slerp

    rng = np.random.default_rng(0)
    for _ in range(50):
        n = int(rng.integers(2, 8))
        knots = np.cumsum(rng.uniform(0.01, 1.0, n))
        quats = rng.normal(size=(n, 4))
        quats /= np.linalg.norm(quats, axis=1, keepdims=True)
        times = np.concatenate([rng.uniform(knots[0], knots[-1], 40), knots])
        ours, angvel = slerp(knots, quats, times)
        rotations = Rotation.from_quat(quats[:, [1, 2, 3, 0]])
        expected = Slerp(knots, rotations)(times).as_quat()[:, [3, 0, 1, 2]]
        sign = np.sign(np.sum(ours * expected, axis=1))[:, None]
        np.testing.assert_allclose(ours, sign * expected, atol=1e-12)
        relative = (rotations[:-1].inv() * rotations[1:]).as_rotvec()
        world = rotations[:-1].apply(relative) / np.diff(knots)[:, None]
        segment = np.clip(np.searchsorted(knots, times, side="right") - 1, 0, n - 2)
        np.testing.assert_allclose(angvel, world[segment], atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    near=st.sampled_from([1.0, 1e-6, 0.0]),  # a random turn, a tiny one, none
)
def test_a_segment_is_the_two_sample_linear_reference_and_slerps_as_scipy(
    seed: int, near: float
) -> None:
    from scipy.spatial.transform import Rotation, Slerp

    rng = np.random.default_rng(seed)
    quats = rng.normal(size=(2, 4))
    quats[1] = quats[0] + near * quats[1]
    position = rng.normal(size=(2, 3))
    t0, t1 = sorted(rng.uniform(0.0, 2.0, 2))
    times = np.concatenate([rng.uniform(t0 - 0.1, t1 + 0.1, 9), [t0, t1]])
    segment = Reference.segment(t0, t1, position, quats, gripper=np.array([0.01, 0.03]))
    values = np.hstack([position, quats, [[0.01], [0.03]]])
    columns = TCP_POSITION_COLUMNS + TCP_QUAT_COLUMNS + ("gripper",)
    linear = Reference(Trajectory(np.array([t0, t1]), values, columns), interpolation="linear")
    ours, theirs = segment(times), linear(times)
    for name in ("position", "velocity", "acceleration", "quat", "angvel", "gripper"):
        np.testing.assert_array_equal(getattr(ours, name), getattr(theirs, name), err_msg=name)
    # The orientation against scipy's Slerp (clamped to the segment, at rest outside).
    unit = quats / np.linalg.norm(quats, axis=1, keepdims=True)
    rotations = Rotation.from_quat(unit[:, [1, 2, 3, 0]])
    inside = (times >= t0) & (times <= t1)
    expected = Slerp([t0, t1], rotations)(np.clip(times, t0, t1)).as_quat()[:, [3, 0, 1, 2]]
    sign = np.sign(np.sum(ours.quat * expected, axis=1))[:, None]
    np.testing.assert_allclose(ours.quat, sign * expected, atol=1e-12)
    angvel = rotations[0].apply((rotations[0].inv() * rotations[1]).as_rotvec()) / (t1 - t0)
    np.testing.assert_allclose(ours.angvel, inside[:, None] * angvel, atol=1e-9)


def test_slerp_holds_a_repeated_orientation_at_rest() -> None:
    """Where two neighbouring samples have one orientation (no turn: a zero rotation vector,
    divided by a zero sine), slerp holds it with zero angular velocity, in a segment of
    its own and beside a turning one."""
    from lfd_envs.rotations import slerp

    quat = np.array([0.5, 0.5, -0.5, 0.5])
    turned = np.array([np.cos(0.2), 0.0, 0.0, np.sin(0.2)])
    quats = np.array([quat, quat, turned])
    knots = np.array([0.0, 1.0, 2.0])
    times = np.array([0.0, 0.25, 0.5, 0.75, 0.999])  # in the repeated segment
    ours, angvel = slerp(knots, quats, times)
    np.testing.assert_allclose(ours, np.tile(quat, (5, 1)), atol=1e-15)
    np.testing.assert_array_equal(angvel, np.zeros((5, 3)))


def test_nearest_euler_in_the_lock_zone_moves_only_the_free_combination() -> None:
    """Within ``lock_zone`` of gimbal lock (``|cos p| < lock_zone``) the combination the
    matrix fixes (``r - sign y``, sign that of ``sin p``) stays, the other (``r + sign y``)
    moves toward the reference's by ``1 - |cos p| / lock_zone``, the pitch is kept, and the
    rotation turns by at most ``lock_zone / 4`` times the gap between the two combinations
    (measured: ``|cos p| / 2`` times the move, at most ``lock_zone / 8`` times the gap); both
    locks, random roll and yaw of either sign. Outside the zone the angles are those without
    it."""
    from lfd_envs.rotations import euler_to_matrix, nearest_euler

    rng = np.random.default_rng(4)
    lock = 0.01
    for _ in range(200):
        side = rng.choice([-1.0, 1.0])
        pitch = side * (np.pi / 2 - rng.uniform(1e-4, 0.009))
        angles = np.array([rng.uniform(-1.0, 1.0), pitch, rng.uniform(-1.0, 1.0)])
        reference = angles + rng.uniform(-0.3, 0.3, 3) * np.array([1.0, 0.0, 1.0])
        plain = nearest_euler(angles, reference)
        held = nearest_euler(angles, reference, lock_zone=lock)
        sign = 1.0 if np.sin(plain[1]) > 0 else -1.0
        cos_pitch = abs(np.cos(plain[1]))
        assert held[1] == plain[1]
        fixed = held[0] - sign * held[2]
        assert fixed == pytest.approx(plain[0] - sign * plain[2], abs=1e-12)
        free, wanted = plain[0] + sign * plain[2], reference[0] + sign * reference[2]
        moved = free + (1.0 - cos_pitch / lock) * (wanted - free)
        assert held[0] + sign * held[2] == pytest.approx(moved, abs=1e-12)
        turn = euler_to_matrix(*plain).T @ euler_to_matrix(*held)
        angle = np.arccos(np.clip((np.trace(turn) - 1.0) / 2.0, -1.0, 1.0))
        assert angle <= lock / 4 * abs(wanted - free) + 1e-7  # (the arccos's rounding)
    away = np.array([0.2, 1.0, -0.4])  # cos p = 0.54: outside the zone
    np.testing.assert_array_equal(
        nearest_euler(away, away + 0.1, lock_zone=lock), nearest_euler(away, away + 0.1)
    )


def test_linear_is_the_same_samples_interpolated_linearly() -> None:
    """``Reference.linear()``: the cubic reference's samples, straight lines between them
    (the segment's slope as velocity, no acceleration); a linear reference is its own."""
    time = np.array([0.0, 1.0, 3.0])
    values = np.array([[0.0] * 7, [1.0] * 7, [-1.0] * 7])
    cubic = Reference(Trajectory(time, values, JOINT_COLUMNS))
    linear = cubic.linear()
    assert linear.interpolation == "linear" and cubic.interpolation == "cubic"
    assert linear.linear() is linear and linear.trajectory is cubic.trajectory
    setpoints = linear(np.array([0.5, 2.0]))
    np.testing.assert_allclose(setpoints.position[:, 0], [0.5, 0.0], atol=1e-15)
    np.testing.assert_allclose(setpoints.velocity[:, 0], [1.0, -1.0], atol=1e-15)
    np.testing.assert_array_equal(setpoints.acceleration, 0.0)
    assert cubic(np.array([0.5])).position[0, 0] != pytest.approx(0.5, abs=1e-3)  # curved


def test_quat_to_mat_and_mat_to_quat_match_scipy() -> None:
    from scipy.spatial.transform import Rotation

    from lfd_envs.rotations import mat_to_quat, quat_to_mat

    rng = np.random.default_rng(5)
    for quat in rng.normal(size=(50, 4)):
        quat /= np.linalg.norm(quat)
        expected = Rotation.from_quat(quat[[1, 2, 3, 0]]).as_matrix()
        np.testing.assert_allclose(quat_to_mat(quat), expected, atol=1e-12)
        back = mat_to_quat(expected)
        np.testing.assert_allclose(back * np.sign(back @ quat), quat, atol=1e-12)


def test_minimum_jerk_is_its_polynomial_with_rest_at_both_ends() -> None:
    """``start + (goal - start)(10 s^3 - 15 s^4 + 6 s^5)``: the ends, the middle, a quarter
    (0.103515625 of the way), clipped outside [0, 1], and its slope the polynomial's."""
    start, goal = np.array([1.0, -2.0, 0.5]), np.array([3.0, 2.0, 0.5])
    s = np.array([-0.5, 0.0, 0.25, 0.5, 1.0, 1.5])
    path = minimum_jerk(start, goal, s)
    assert path.shape == (6, 3)
    np.testing.assert_allclose(path[[0, 1]], [start, start], atol=1e-15)
    np.testing.assert_allclose(path[[4, 5]], [goal, goal], atol=1e-15)
    np.testing.assert_allclose(path[2], start + 0.103515625 * (goal - start), atol=1e-15)
    np.testing.assert_allclose(path[3], (start + goal) / 2, atol=1e-15)
    # Its slope is (goal - start) 30 s^2 (1 - s)^2: zero at both ends (central differences).
    h, inner = 1e-6, np.array([0.1, 0.3, 0.7, 0.9])
    slope = (minimum_jerk(start, goal, inner + h) - minimum_jerk(start, goal, inner - h)) / (2 * h)
    blend = 30 * inner**2 * (1 - inner) ** 2
    np.testing.assert_allclose(slope, blend[:, None] * (goal - start), atol=1e-6)


def test_setpoint_schedule_rows_are_the_reference_at_its_steps_clamped_at_both_ends() -> None:
    """``SetpointSchedule.rows(time, n)``: the reference's set-points at the steps from the
    one nearest ``time``, the last one repeated past the end, the first before the start;
    the orientation, angular velocity and gripper follow the same rows."""
    values = np.array(
        [[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.01], [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0, 0.03]]
    )
    columns = TCP_POSITION_COLUMNS + TCP_QUAT_COLUMNS + ("gripper",)
    reference = Reference(Trajectory(np.array([2.0, 3.0]), values, columns), interpolation="linear")
    dt, n = 0.1, 11
    schedule = SetpointSchedule.build(reference, 2.0, n, dt)
    assert len(schedule) == n
    expected = reference(2.0 + dt * np.arange(n))
    rows = schedule.rows(2.0 + 3 * dt + 0.02, 4)  # nearest step 3
    for name in ("position", "velocity", "acceleration", "quat", "angvel", "gripper"):
        np.testing.assert_array_equal(getattr(rows, name), getattr(expected, name)[3:7])
    late = schedule.rows(2.0 + 9 * dt, 4)  # steps 9, 10, then 10 repeated
    np.testing.assert_array_equal(late.position, expected.position[[9, 10, 10, 10]])
    np.testing.assert_array_equal(late.gripper, expected.gripper[[9, 10, 10, 10]])
    early = schedule.rows(2.0 - 5 * dt, 2)  # before the start: from step 0
    np.testing.assert_array_equal(early.quat, expected.quat[[0, 1]])
    assert schedule.index(2.0) == 0 and schedule.index(2.0 + 4.4 * dt) == 4
    assert schedule.index(100.0) == n - 1
    assert schedule.setpoint(2.0 + 2 * dt).position.tolist() == [expected.position[2].tolist()]


def test_matrix_to_euler_matches_scipy_and_round_trips_at_gimbal_lock() -> None:
    import warnings

    from scipy.spatial.transform import Rotation

    from lfd_envs.rotations import euler_to_matrix, matrix_to_euler

    matrices = Rotation.random(2000, random_state=0).as_matrix()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        expected = Rotation.from_matrix(matrices).as_euler("xyz")
    ours = np.array([matrix_to_euler(m) for m in matrices])
    wrapped = np.angle(np.exp(1j * (ours - expected)))
    np.testing.assert_allclose(wrapped, 0.0, atol=1e-12)
    # At and next to the lock the angles are not unique: the matrix must come back.
    for pitch in (np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-9, -np.pi / 2 + 1e-7, 1.5):
        matrix = euler_to_matrix(0.3, pitch, -0.7)
        angles = matrix_to_euler(matrix)
        assert abs(angles[1]) <= np.pi / 2
        np.testing.assert_allclose(euler_to_matrix(*angles), matrix, atol=1e-7)


def test_nearest_euler_is_the_same_rotation_and_follows_a_sweep() -> None:
    from lfd_envs.rotations import euler_to_matrix, matrix_to_euler, nearest_euler

    rng = np.random.default_rng(1)
    for _ in range(200):
        angles = rng.uniform(-np.pi, np.pi, 3)
        reference = rng.uniform(-3 * np.pi, 3 * np.pi, 3)
        near = nearest_euler(angles, reference)
        np.testing.assert_allclose(euler_to_matrix(*near), euler_to_matrix(*angles), atol=1e-12)
        # Neither triple of the rotation, shifted by 2 pi anywhere, is nearer the reference.
        twin = angles + np.array([np.pi, np.pi - 2 * angles[1], np.pi])
        for candidate in (angles, twin):
            for shift in np.ndindex(3, 3, 3):
                moved = candidate + 2 * np.pi * (
                    np.array(shift) - 1 + np.round((reference - candidate) / (2 * np.pi))
                )
                assert np.sum((near - reference) ** 2) <= np.sum((moved - reference) ** 2) + 1e-9
    # A pitch sweep through -pi/2: the standard angles jump by pi, the nearest ones do not.
    previous, out = np.zeros(3), []
    for pitch in np.linspace(0.0, -2.9, 100):
        previous = nearest_euler(matrix_to_euler(euler_to_matrix(0.1, pitch, 0.3)), previous)
        out.append(previous)
    np.testing.assert_allclose(np.array(out)[:, 1], np.linspace(0.0, -2.9, 100), atol=1e-9)
    np.testing.assert_allclose(np.array(out)[:, [0, 2]], [[0.1, 0.3]] * 100, atol=1e-9)
    # Next to the lock the split of roll and yaw follows the reference (lock_zone).
    rotation = euler_to_matrix(0.32, -np.pi / 2 + 1e-4, -0.32)
    exact = nearest_euler(matrix_to_euler(rotation), np.zeros(3))
    held = nearest_euler(matrix_to_euler(rotation), np.zeros(3), lock_zone=0.01)
    assert abs(held[0]) < 0.01 and abs(held[2]) < 0.01 and abs(exact[0]) > 0.3
    assert np.abs(euler_to_matrix(*held) - rotation).max() < 0.0025 * 0.64
