"""Joint-space PD control: the law against MuJoCo's own dynamics and actuators.

The evidence is independent of the controller's code: the dense inertia of
``mj_fullM``, the bias forces of ``mj_forward`` at chosen states and the force that
MuJoCo's servo actuators apply for a ``ctrl`` (``force = kp ctrl - kp q - kd qd``).
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from lfd_envs.control.joint import (
    DEFAULT_JOINT_DAMPING,
    DEFAULT_JOINT_STIFFNESS,
    JointFeedforward,
    ServoSchedule,
    arm_inertia_times,
    clip_torques,
    feedforward_of,
    joint_pd_torques,
    servo_ctrl,
)
from lfd_envs.control.reference import Reference, hold
from lfd_envs.control.scratch import scratch
from lfd_envs.physics import Physics, full_mass_matrix
from lfd_envs.records import GRIPPER_COLUMN, JOINT_COLUMNS, Trajectory
from lfd_envs.robot import HOME_QPOS, TORQUE_LIMITS, build_panda_model, make_panda_spec, panda

#: Distinct gains per joint, so that a gain applied to the wrong joint shows.
KP = np.array([300.0, 500.0, 400.0, 350.0, 120.0, 90.0, 40.0])
KD = np.array([30.0, 45.0, 25.0, 35.0, 12.0, 8.0, 4.0])


@pytest.fixture(scope="module")
def torque_physics() -> Physics:
    """The torque-motor Panda away from home, moving, fingers half open (bias current)."""
    physics = Physics(build_panda_model())
    rng = np.random.default_rng(11)
    physics.data.qpos[physics.robot.finger_qpos] = 0.02
    physics.set_arm_qpos(HOME_QPOS + rng.uniform(-0.4, 0.4, 7), rng.normal(0.0, 0.6, 7))
    return physics


@pytest.fixture(scope="module")
def servo_physics() -> Physics:
    """The Panda with joint servos of gains ``KP``, ``KD``."""
    physics = Physics(build_panda_model(joint_gains=(KP, KD)))
    physics.set_arm_qpos(HOME_QPOS)
    return physics


def reference_feedforward(
    model: mujoco.MjModel,
    base: np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
) -> np.ndarray:
    """``M(q) qdd + c(q, qd)`` on the arm by MuJoCo's forward dynamics (not RNE by hand).

    ``c`` is ``qfrc_bias`` at velocity ``qd`` minus ``qfrc_bias`` at rest (gravity), ``M``
    the dense inertia of ``mj_fullM``; the other degrees of freedom stay at ``base``, at rest.
    """
    physics = Physics(model)
    arm = physics.robot.arm_dof
    physics.data.qpos[:] = base
    physics.set_arm_qpos(q)
    gravity = physics.data.qfrc_bias[arm].copy()
    mass = full_mass_matrix(model, physics.data)[np.ix_(arm, arm)]
    physics.set_arm_qpos(q, qd)
    return mass @ qdd + physics.data.qfrc_bias[arm] - gravity


def test_clip_torques_saturates_each_joint_at_its_own_limit_in_both_directions() -> None:
    """87 N m on joints 1-4, 12 N m on 5-7, symmetric; values inside pass unchanged.

    A clip with one bound only, or the bounds swapped, fails on the negative entries.
    """
    tau = np.array([-500.0, 500.0, -40.0, 86.0, -12.5, 11.0, -1e6])
    expected = np.array([-87.0, 87.0, -40.0, 86.0, -12.0, 11.0, -12.0])
    np.testing.assert_array_equal(clip_torques(tau), expected)
    np.testing.assert_array_equal(clip_torques(-TORQUE_LIMITS * 3), -TORQUE_LIMITS)


def test_joint_pd_gains_act_per_joint_on_the_position_and_velocity_errors(
    torque_physics: Physics,
) -> None:
    """At the measured state the law is the bias force; each error adds gain times error.

    The derivative of the torque along one joint's position (velocity) error must be that
    joint's stiffness (damping) on that joint only: a gain on the wrong sign, joint or
    error fails, and so does a law that ignores ``qd_desired`` or the bias forces.
    """
    model, data = torque_physics.model, torque_physics.data
    q, qd = torque_physics.arm_qpos(), torque_physics.arm_qvel()
    bias = data.qfrc_bias[torque_physics.robot.arm_dof]
    at_state = joint_pd_torques(model, data, q, qd, stiffness=KP, damping=KD)
    np.testing.assert_allclose(at_state, clip_torques(bias), atol=1e-12)
    assert np.all(np.abs(bias) < TORQUE_LIMITS)  # the state is inside the limits
    delta = 1e-3
    for joint in range(7):
        step = delta * np.eye(7)[joint]
        position = joint_pd_torques(model, data, q + step, qd, stiffness=KP, damping=KD)
        velocity = joint_pd_torques(model, data, q, qd + step, stiffness=KP, damping=KD)
        np.testing.assert_allclose((position - at_state) / delta, KP * np.eye(7)[joint], atol=1e-6)
        np.testing.assert_allclose((velocity - at_state) / delta, KD * np.eye(7)[joint], atol=1e-6)


def test_joint_pd_defaults_are_franka_gains_and_no_reference_velocity(
    torque_physics: Physics,
) -> None:
    """Omitted gains are the documented defaults, an omitted ``qd_desired`` is zero.

    The measured velocity is then damped with the default damping: ``-D qd``.
    """
    model, data = torque_physics.model, torque_physics.data
    q, qd = torque_physics.arm_qpos(), torque_physics.arm_qvel()
    bias = data.qfrc_bias[torque_physics.robot.arm_dof]
    offset = np.linspace(-0.01, 0.01, 7)
    tau = joint_pd_torques(model, data, q + offset)
    np.testing.assert_allclose(
        tau, clip_torques(DEFAULT_JOINT_STIFFNESS * offset - DEFAULT_JOINT_DAMPING * qd + bias)
    )
    explicit = joint_pd_torques(
        model,
        data,
        q + offset,
        np.zeros(7),
        stiffness=DEFAULT_JOINT_STIFFNESS,
        damping=DEFAULT_JOINT_DAMPING,
    )
    np.testing.assert_array_equal(tau, explicit)


def test_joint_pd_scalar_gains_and_set_points_broadcast(torque_physics: Physics) -> None:
    """A scalar gain or set-point means the same value on every joint."""
    model, data = torque_physics.model, torque_physics.data
    scalar = joint_pd_torques(model, data, 0.1, 0.2, 0.3, stiffness=5.0, damping=2.0)
    full = joint_pd_torques(
        model, data, np.full(7, 0.1), np.full(7, 0.2), np.full(7, 0.3), stiffness=[5.0] * 7,
        damping=[2.0] * 7,
    )  # fmt: skip
    np.testing.assert_array_equal(scalar, full)


def test_joint_pd_feeds_the_acceleration_forward_through_the_arm_inertia(
    torque_physics: Physics,
) -> None:
    """``qdd_desired`` adds ``M qdd`` with ``M`` the arm block of MuJoCo's dense inertia."""
    model, data = torque_physics.model, torque_physics.data
    q, qd = torque_physics.arm_qpos(), torque_physics.arm_qvel()
    arm = torque_physics.robot.arm_dof
    qdd = np.array([2.0, -1.0, 1.5, -2.0, 3.0, -3.0, 4.0])
    without = joint_pd_torques(model, data, q, qd)
    with_acc = joint_pd_torques(model, data, q, qd, qdd)
    mass = full_mass_matrix(model, data)[np.ix_(arm, arm)]
    assert np.all(np.abs(with_acc) < TORQUE_LIMITS)  # not clipped
    np.testing.assert_allclose(with_acc - without, mass @ qdd, rtol=1e-10, atol=1e-12)


def test_joint_pd_torques_saturate_at_the_limits(torque_physics: Physics) -> None:
    """A far target gives the limit torque, with the sign of the error, on every joint."""
    model, data = torque_physics.model, torque_physics.data
    signs = np.array([1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0])
    tau = joint_pd_torques(model, data, torque_physics.arm_qpos() + 3.0 * signs)
    np.testing.assert_array_equal(tau, signs * TORQUE_LIMITS)


@pytest.mark.parametrize("argument", ["q_desired", "qd_desired", "qdd_desired"])
def test_joint_pd_rejects_set_points_of_the_wrong_length_by_name(
    torque_physics: Physics, argument: str
) -> None:
    """Every set-point is checked under its own name (the project's error contract)."""
    values = {"q_desired": np.zeros(7), "qd_desired": np.zeros(7), "qdd_desired": np.zeros(7)}
    values[argument] = np.zeros(5)
    with pytest.raises(ValueError, match=rf"{argument} has shape \(5,\), expected \(7,\)"):
        joint_pd_torques(torque_physics.model, torque_physics.data, **values)


@pytest.mark.parametrize("argument", ["stiffness", "damping"])
def test_joint_pd_rejects_gains_of_the_wrong_length_by_name(
    torque_physics: Physics, argument: str
) -> None:
    """Gains of the wrong shape name the gain."""
    with pytest.raises(ValueError, match=rf"{argument} has shape \(3,\), expected \(7,\)"):
        joint_pd_torques(
            torque_physics.model, torque_physics.data, np.zeros(7), **{argument: np.ones(3)}
        )


def test_arm_inertia_times_is_the_arm_block_of_the_dense_inertia(torque_physics: Physics) -> None:
    """``M qdd`` for an arm acceleration, the fingers at rest, whatever the scratch holds.

    The scratch arrays are shared per model: a product that kept another user's values in
    the finger entries of its input vector would add the arm-finger coupling of those.
    """
    model, data = torque_physics.model, torque_physics.data
    robot = torque_physics.robot
    mass = full_mass_matrix(model, data)
    assert np.any(mass[np.ix_(robot.arm_dof, robot.finger_dof)] != 0.0)  # coupled
    qdd = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0, -0.5])
    scratch(model).vector[:] = 7.0  # another user's leftovers
    product = arm_inertia_times(model, data, robot, qdd)
    np.testing.assert_allclose(
        product, mass[np.ix_(robot.arm_dof, robot.arm_dof)] @ qdd, rtol=1e-12, atol=1e-12
    )


@pytest.fixture(scope="module")
def tool_physics() -> Physics:
    """The servo Panda with a hinged tool in its hand, the tool turned by 0.3 rad.

    The fingers are mirror images, so an equal acceleration of both exerts nothing on the
    arm; a tool's own hinge on the arm's tree does.
    """
    spec, _ = make_panda_spec(joint_gains=(KP, KD))
    tool = spec.body(panda.HAND_BODY).add_body(name="tool", pos=[0.0, 0.05, 0.12])
    tool.mass, tool.ipos, tool.inertia = 0.4, [0.0, 0.0, 0.05], [1e-3, 1e-3, 5e-4]
    tool.explicitinertial = True
    tool.add_joint(name="tool_hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[1.0, 0.0, 0.0])
    physics = Physics(spec.compile())
    physics.data.qpos[-1] = 0.3
    physics.set_arm_qpos(HOME_QPOS + 0.1)
    return physics


def test_inertia_product_and_feedforward_keep_a_hand_tool_at_rest(
    tool_physics: Physics, feedforward_samples: tuple[np.ndarray, ...]
) -> None:
    """With a tool hinged to the hand only the arm accelerates: ``M_arm,arm qdd``.

    The arm-tool coupling of the dense inertia is not zero: a product or a feed-forward
    that gave the other degrees of freedom an acceleration (or kept another user's values
    in the shared scratch vector) would add it.
    """
    model, data, robot = tool_physics.model, tool_physics.data, tool_physics.robot
    arm = robot.arm_dof
    mass = full_mass_matrix(model, data)
    tool = [dof for dof in range(model.nv) if dof not in arm]
    assert np.max(np.abs(mass[np.ix_(arm, tool)].sum(axis=1))) > 1e-3  # coupled
    qdd = np.array([1.0, -2.0, 0.5, 3.0, -1.0, 2.0, -0.5])
    scratch(model).vector[:] = 1.0
    np.testing.assert_allclose(
        arm_inertia_times(model, data, robot, qdd), mass[np.ix_(arm, arm)] @ qdd, atol=1e-12
    )
    feedforward = JointFeedforward(model)
    feedforward.set_base(data.qpos)
    q, qd, qdd = feedforward_samples
    expected = np.array(
        [
            reference_feedforward(model, data.qpos, *sample)
            for sample in zip(q, qd, qdd, strict=True)
        ]
    )
    called = np.array([feedforward(*sample) for sample in zip(q, qd, qdd, strict=True)])
    np.testing.assert_allclose(called, expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(feedforward.batch(q, qd, qdd), expected, rtol=1e-9, atol=1e-9)


@pytest.fixture(scope="module")
def feedforward_samples(servo_physics: Physics) -> tuple[np.ndarray, ...]:
    """Reference samples (q, qd, qdd), shape (4, 7) each, with brisk velocities."""
    rng = np.random.default_rng(5)
    q = HOME_QPOS + rng.uniform(-0.5, 0.5, (4, 7))
    qd = rng.normal(0.0, 1.0, (4, 7))
    qdd = rng.normal(0.0, 3.0, (4, 7))
    return q, qd, qdd


def test_feedforward_is_inertia_and_coriolis_without_gravity(
    servo_physics: Physics, feedforward_samples: tuple[np.ndarray, ...]
) -> None:
    """``M(q) qdd + c(q, qd)`` at every sample, called in sequence and as a batch.

    Against MuJoCo's forward dynamics at each state (the fingers at the base
    configuration): a feed-forward with gravity left in, the velocity or acceleration
    dropped, or state carried over from the previous sample, fails. The batch is the
    same computation sample by sample.
    """
    model = servo_physics.model
    base = servo_physics.data.qpos.copy()
    base[servo_physics.robot.finger_qpos] = 0.035  # the base's fingers count
    feedforward = JointFeedforward(model)
    feedforward.set_base(base)
    q, qd, qdd = feedforward_samples
    expected = np.array(
        [reference_feedforward(model, base, *sample) for sample in zip(q, qd, qdd, strict=True)]
    )
    called = np.array([feedforward(*sample) for sample in zip(q, qd, qdd, strict=True)])
    np.testing.assert_allclose(called, expected, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(feedforward.batch(q, qd, qdd), called, rtol=1e-12, atol=1e-12)
    # At rest the feed-forward is exactly zero: gravity is the servos' business.
    np.testing.assert_allclose(feedforward(q[0], np.zeros(7), np.zeros(7)), 0.0, atol=1e-12)
    assert np.max(np.abs(expected)) > 1.0  # the samples exercise the terms


def test_feedforward_of_a_scene_is_made_once_based_at_its_state_then() -> None:
    """One feed-forward per scene, based at the scene's state of its first use."""
    physics = Physics(build_panda_model(joint_gains=(KP, KD)))
    physics.data.qpos[physics.robot.finger_qpos] = 0.03
    first = feedforward_of(physics)
    physics.data.qpos[physics.robot.finger_qpos] = 0.01
    assert feedforward_of(physics) is first
    np.testing.assert_array_equal(first.data.qpos[physics.robot.finger_qpos], 0.03)
    other = Physics(physics.model)
    assert feedforward_of(other) is not first


def test_servo_ctrl_makes_mujocos_servos_apply_the_pd_law_with_feedforward(
    servo_physics: Physics,
) -> None:
    """``kp ctrl - kp q - kd qd`` as MuJoCo applies it equals ``kp e + kd ed + ff``.

    Independent evidence: MuJoCo's actuator force for the set-point at a moving state. A
    set-point without the velocity term, with ``kd`` and ``kp`` swapped or the
    feed-forward unscaled, gives another force.
    """
    model = servo_physics.model
    physics = Physics(model)
    rng = np.random.default_rng(2)
    q, qd = HOME_QPOS + rng.uniform(-0.3, 0.3, 7), rng.normal(0.0, 0.5, 7)
    physics.set_arm_qpos(q, qd)
    q_d = q + rng.uniform(-0.02, 0.02, 7)
    qd_d = qd + rng.normal(0.0, 0.3, 7)
    ff = rng.normal(0.0, 2.0, 7)
    physics.data.ctrl[physics.robot.arm_actuators] = servo_ctrl(physics.robot, q_d, qd_d, ff)
    mujoco.mj_fwdActuation(model, physics.data)
    force = physics.data.actuator_force[physics.robot.arm_actuators]
    np.testing.assert_allclose(force, KP * (q_d - q) + KD * (qd_d - qd) + ff, rtol=1e-10)
    # Broadcast over set-points (n, 7): row by row the same.
    rows = servo_ctrl(physics.robot, np.stack([q_d, q]), np.stack([qd_d, qd]), np.stack([ff, ff]))
    np.testing.assert_array_equal(rows[0], servo_ctrl(physics.robot, q_d, qd_d, ff))


def test_servo_ctrl_needs_joint_servos(torque_physics: Physics) -> None:
    """Torque motors have no set-point: a RuntimeError says what is wrong and how to build it."""
    with pytest.raises(RuntimeError) as raised:
        servo_ctrl(torque_physics.robot, np.zeros(7), np.zeros(7), np.zeros(7))
    message = str(raised.value)
    assert message.startswith("the model's arm actuators are torque motors")
    assert message.endswith("make_panda_spec(joint_gains=...) to track joint references")


def _joint_reference(
    time: np.ndarray, positions: np.ndarray, gripper: np.ndarray | None = None, **kwargs: object
) -> Reference:
    columns: tuple[str, ...] = JOINT_COLUMNS
    values = positions
    if gripper is not None:
        columns = columns + (GRIPPER_COLUMN,)
        values = np.column_stack([positions, gripper])
    return Reference(Trajectory(time, values, columns), **kwargs)  # type: ignore[arg-type]


def test_servo_schedule_samples_the_reference_at_the_middle_of_each_period(
    servo_physics: Physics,
) -> None:
    """A linear joint ramp: the set-point of period ``k`` is the ramp at its middle.

    Period ``k`` starts at ``start + k steps dt``; its middle is ``(steps - 1) dt / 2``
    later. The gripper follows the same instants; after the reference ends the last
    set-point holds at rest (its ``ctrl`` is the position itself).
    """
    dt = servo_physics.timestep
    goal = HOME_QPOS + np.linspace(-0.2, 0.2, 7)
    reference = _joint_reference(
        np.array([0.0, 0.1]),
        np.stack([HOME_QPOS, goal]),
        gripper=np.array([0.0, 0.04]),
        interpolation="linear",
    )
    start, steps, n = 0.01, 4, 15
    schedule = ServoSchedule.build(servo_physics, reference, start, n, steps)
    assert len(schedule) == n and schedule.steps == steps and schedule.start_time == start
    assert schedule.period == pytest.approx(steps * dt)
    middles = start + steps * dt * np.arange(n) + (steps - 1) * dt / 2
    fraction = np.minimum(middles / 0.1, 1.0)
    np.testing.assert_allclose(
        schedule.position, HOME_QPOS + fraction[:, None] * (goal - HOME_QPOS), atol=1e-12
    )
    assert schedule.gripper is not None
    np.testing.assert_allclose(schedule.gripper, 0.04 * fraction, atol=1e-12)
    resting = middles > 0.1
    assert resting.any() and not resting.all()
    np.testing.assert_array_equal(schedule.ctrl[resting], schedule.position[resting])
    assert np.all(schedule.ctrl[~resting] != schedule.position[~resting])


def test_servo_schedule_ctrl_applies_the_feedforward_at_the_set_point(
    servo_physics: Physics,
) -> None:
    """On the set-point's own state the servos' force is the feed-forward alone.

    With ``q = q_d`` and ``qd = qd_d`` the PD terms vanish and MuJoCo's actuator force for
    the scheduled ``ctrl`` must be ``M qdd + c`` of the reference there (a linear ramp:
    Coriolis only; a cubic one: inertia too). A schedule that drops the feed-forward of
    samples that move with zero acceleration, or of all of them, fails.
    """
    model = servo_physics.model
    base = servo_physics.data.qpos.copy()
    physics = Physics(model)
    physics.data.qpos[:] = base
    time = np.array([0.0, 0.05, 0.1])
    goal = HOME_QPOS + np.array([0.5, -0.4, 0.4, 0.5, -0.6, 0.6, -0.8])
    positions = np.stack([HOME_QPOS, 0.5 * (HOME_QPOS + goal) + 0.05, goal])
    for interpolation in ("linear", "cubic"):
        reference = _joint_reference(time, positions, interpolation=interpolation)
        schedule = ServoSchedule.build(physics, reference, 0.0, 10, 5)
        assert schedule.gripper is None
        period = schedule.period
        for k in (1, 7):
            middle = k * period + (schedule.steps - 1) * physics.timestep / 2
            setpoints = reference(middle)
            q, qd, qdd = setpoints.position[0], setpoints.velocity[0], setpoints.acceleration[0]
            physics.set_arm_qpos(q, qd)
            physics.data.ctrl[physics.robot.arm_actuators] = schedule.ctrl[k]
            mujoco.mj_fwdActuation(model, physics.data)
            force = physics.data.actuator_force[physics.robot.arm_actuators]
            expected = reference_feedforward(model, base, q, qd, qdd)
            assert np.max(np.abs(expected)) > 0.05
            np.testing.assert_allclose(force, expected, rtol=1e-7, atol=1e-7)


#: References whose set-point at ``time`` has exactly the given velocity and acceleration on
#: every joint (powers of two: the spline's values are exact): two turning points and a
#: ramp at exactly 1 rad/s.
EXACT_MOTIONS = {
    "turning point": ([0.0, 0.5, 1.0], [0.0, 0.25, 0.0], "cubic", 0.5, 0.0, -2.0),
    "unit acceleration at rest": ([0.0, 1.0, 2.0], [0.0, -0.5, 0.0], "cubic", 1.0, 0.0, 1.0),
    "unit velocity": ([0.0, 1.0], [0.0, 1.0], "linear", 0.5, 1.0, 0.0),
}


@pytest.mark.parametrize("motion", list(EXACT_MOTIONS))
def test_servo_schedule_feeds_forward_wherever_the_reference_moves(
    servo_physics: Physics, motion: str
) -> None:
    """Zero velocity with an acceleration (a turning point) or a velocity without one moves.

    Only a set-point without velocity *and* acceleration is at rest; everywhere else the
    schedule must fold ``M qdd + c`` in: MuJoCo's servo force at the set-point's state
    equals it (``mj_fullM`` and ``mj_forward``'s bias). Round values (0, 1 rad/s,
    1 rad/s^2) catch a test for motion that compares with the wrong constant.
    """
    times, offsets, interpolation, time, velocity, acceleration = EXACT_MOTIONS[motion]
    model = servo_physics.model
    base = servo_physics.data.qpos.copy()
    physics = Physics(model)
    physics.data.qpos[:] = base
    positions = HOME_QPOS + np.array(offsets)[:, None] * np.ones(7)
    if motion == "unit velocity":
        positions = np.array(offsets)[:, None] * np.ones(7)  # 0 to 1 rad: a slope of exactly 1
    reference = _joint_reference(np.array(times), positions, interpolation=interpolation)
    setpoint = reference(time)
    assert np.all(setpoint.velocity == velocity) and np.all(setpoint.acceleration == acceleration)
    schedule = ServoSchedule.build(physics, reference, time, 1, 1)  # its one middle: ``time``
    q, qd = setpoint.position[0], setpoint.velocity[0]
    physics.set_arm_qpos(q, qd)
    physics.data.ctrl[physics.robot.arm_actuators] = schedule.ctrl[0]
    mujoco.mj_fwdActuation(model, physics.data)
    expected = reference_feedforward(model, base, q, qd, setpoint.acceleration[0])
    assert np.max(np.abs(expected)) > 0.05
    np.testing.assert_allclose(
        physics.data.actuator_force[physics.robot.arm_actuators], expected, rtol=1e-7, atol=1e-7
    )


def test_servo_schedule_of_a_held_set_point_is_the_set_point(servo_physics: Physics) -> None:
    """A reference at rest needs no feed-forward: ``ctrl`` equals the set-point exactly."""
    target = HOME_QPOS + 0.1
    schedule = ServoSchedule.build(servo_physics, hold("joint", target), 0.0, 3, 4)
    np.testing.assert_array_equal(schedule.ctrl, np.tile(target, (3, 1)))
    assert schedule.gripper is None


def test_servo_schedule_needs_a_joint_space_reference(servo_physics: Physics) -> None:
    """A task-space reference is refused, naming what it found."""
    reference = hold("task", [0.4, 0.0, 0.4], quat=[0.0, 1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="needs a joint-space reference, found task"):
        ServoSchedule.build(servo_physics, reference, 0.0, 3, 4)


def test_servo_schedule_periods_of_times_round_and_clamp(servo_physics: Physics) -> None:
    """``index`` and ``indices`` give the nearest period start, clamped to the schedule.

    The set-point of a time is the position of its period, at rest, with its gripper.
    """
    reference = _joint_reference(
        np.array([0.0, 1.0]),
        np.stack([HOME_QPOS, HOME_QPOS + 0.3]),
        gripper=np.array([0.0, 0.04]),
        interpolation="linear",
    )
    schedule = ServoSchedule.build(servo_physics, reference, 0.5, 6, 10)
    period = schedule.period  # 0.02 s
    times = 0.5 + period * np.array([-3.0, -0.6, -0.4, 0.0, 1.4, 1.6, 2.0, 5.0, 5.4, 9.0])
    expected = np.array([0, 0, 0, 0, 1, 2, 2, 5, 5, 5])
    indices = schedule.indices(times)
    np.testing.assert_array_equal(indices, expected)
    np.testing.assert_array_equal(schedule.ctrl[indices], schedule.ctrl[expected])  # integers
    assert [schedule.index(float(t)) for t in times] == list(expected)
    setpoint = schedule.setpoint(0.5 + 2 * period)
    assert setpoint.space == "joint" and setpoint.quat is None and setpoint.angvel is None
    np.testing.assert_array_equal(setpoint.position, schedule.position[2][None])
    for rest in (setpoint.velocity, setpoint.acceleration):
        assert rest.shape == (1, 7) and rest.dtype == np.float64
        np.testing.assert_array_equal(rest, np.zeros((1, 7)))
    assert setpoint.gripper is not None
    np.testing.assert_array_equal(setpoint.gripper, schedule.gripper[2:3])  # type: ignore[index]
    held = ServoSchedule.build(servo_physics, hold("joint", HOME_QPOS), 0.0, 2, 4)
    assert held.setpoint(0.0).gripper is None


@pytest.mark.parametrize("steps", [1, 2, 5])
def test_a_servo_segment_is_the_schedule_of_its_linear_reference_bit_for_bit(
    servo_physics: Physics, steps: int
) -> None:
    """``ServoSchedule.segment`` equals :meth:`ServoSchedule.build` of the linear two-sample
    joint reference for one period exactly (the step path of a joint task takes it); a
    segment at rest has no feed-forward (its ctrl is the position)."""
    dt = servo_physics.timestep
    rng = np.random.default_rng(steps)
    # A dyadic span (the env's is steps * dt; any span that holds the period's middle
    # will do), so that a move of every joint by the span is exactly 1 rad/s.
    t0, t1 = 0.125, 0.125 + 2.0**-6
    assert t0 + dt * (steps - 1) / 2 < t1
    quarter = np.round(HOME_QPOS * 4) / 4  # + (t1 - t0): every joint at exactly 1 rad/s
    assert np.all(((quarter + (t1 - t0)) - quarter) / (t1 - t0) == 1.0)
    for begin, end in (
        (HOME_QPOS + rng.uniform(-0.3, 0.3, 7), HOME_QPOS + rng.uniform(-0.3, 0.3, 7)),
        (quarter, quarter + (t1 - t0)),
        (HOME_QPOS.copy(), HOME_QPOS.copy()),
    ):
        values = np.vstack([begin, end])
        segment = Trajectory.trusted(np.array([t0, t1]), values, JOINT_COLUMNS)
        built = ServoSchedule.build(
            servo_physics, Reference(segment, interpolation="linear"), t0, 1, steps
        )
        fast = ServoSchedule.segment(servo_physics, begin, end, t0, t1, steps)
        assert (fast.start_time, fast.steps, fast.period) == (t0, steps, built.period)
        np.testing.assert_array_equal(fast.position, built.position)
        np.testing.assert_array_equal(fast.ctrl, built.ctrl)
        assert fast.gripper is None and built.gripper is None
    np.testing.assert_array_equal(fast.ctrl, fast.position)  # the resting one
    assert np.all(built.position == HOME_QPOS)


def test_track_servo_period_is_track_of_the_same_period_bit_for_bit(
    servo_physics: Physics,
) -> None:
    from lfd_envs.control.tracking import track, track_servo_period

    # A moving reference: the period's set-point and feed-forward are not trivial.
    t = np.array([0.0, 0.2])
    q = np.vstack([HOME_QPOS, HOME_QPOS + 0.3])
    reference = Reference(Trajectory(t, q, JOINT_COLUMNS), interpolation="linear")
    twin = Physics(servo_physics.model, mujoco.MjData(servo_physics.model))
    twin.data.qpos[:] = servo_physics.data.qpos
    mujoco.mj_forward(twin.model, twin.data)
    outcomes = []
    for physics, run in ((servo_physics, track), (twin, track_servo_period)):
        for _ in range(5):
            schedule = ServoSchedule.build(physics, reference, physics.time, 1, 4)
            outcomes.append(run(physics, schedule, 4))
    assert outcomes[:5] == outcomes[5:]
    np.testing.assert_array_equal(twin.data.qpos, servo_physics.data.qpos)
    np.testing.assert_array_equal(twin.data.qvel, servo_physics.data.qvel)
    with pytest.raises(ValueError, match="4 steps, expected 3"):
        track_servo_period(twin, schedule, 3)
