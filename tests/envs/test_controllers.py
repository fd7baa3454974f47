"""Controllers on their own: step responses, circle tracking, limits, IK, gain maths."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from lfd_envs.control.ik import solve_ik
from lfd_envs.control.impedance import (
    ImpedanceGains,
    _task_space_inertia,
    cartesian_impedance_torques,
    impedance_damping,
)
from lfd_envs.control.joint import clip_torques, joint_pd_torques
from lfd_envs.control.performance import step_response, track_circle
from lfd_envs.physics import Physics
from lfd_envs.robot import (
    HOME_QPOS,
    JOINT_LIMITS,
    TORQUE_LIMITS,
    build_panda_model,
    straight_down_quat,
)
from lfd_envs.rotations import quat_error


@pytest.fixture
def physics() -> Physics:
    p = Physics(build_panda_model())
    p.set_arm_qpos(HOME_QPOS)
    return p


@pytest.mark.parametrize("controller", ["impedance", "joint"])
def test_step_target_settles_within_2mm_and_0p02rad_in_0p6s(controller) -> None:
    result = step_response(controller, duration=2.0)
    assert result.position_error < 0.002
    assert result.orientation_error < 0.02
    assert result.settling_time < 0.6
    if controller == "joint":
        assert result.joint_error < 0.02


@pytest.mark.parametrize("controller", ["impedance", "joint"])
def test_tracks_half_hertz_circle_of_5cm_with_rms_below_1mm(controller) -> None:
    result = track_circle(controller, radius=0.05, frequency=0.5, periods=2)
    assert result.duration == pytest.approx(4.0)
    assert result.rms_error < 0.001


def test_joint_pd_is_gravity_compensation_at_the_target(physics: Physics) -> None:
    mujoco.mj_forward(physics.model, physics.data)
    tau = joint_pd_torques(physics.model, physics.data, HOME_QPOS)
    np.testing.assert_allclose(tau, physics.arm_bias(), atol=1e-12)


def test_torques_are_clipped_to_the_limits(physics: Physics) -> None:
    far = physics.tcp_pos() + np.array([2.0, -2.0, 2.0])
    tau = cartesian_impedance_torques(physics.model, physics.data, far, [1.0, 0.0, 0.0, 0.0])
    assert np.all(np.abs(tau) <= TORQUE_LIMITS + 1e-12)
    assert np.any(np.isclose(np.abs(tau), TORQUE_LIMITS))
    np.testing.assert_array_equal(clip_torques(np.full(7, 1e3)), TORQUE_LIMITS)


def test_controllers_reject_bad_set_points(physics: Physics) -> None:
    model, data = physics.model, physics.data
    with pytest.raises(ValueError, match=r"q_desired has shape \(6,\), expected \(7,\)"):
        joint_pd_torques(model, data, np.zeros(6))
    with pytest.raises(ValueError, match="non-finite"):
        joint_pd_torques(model, data, np.full(7, np.nan))
    with pytest.raises(ValueError, match=r"pos_desired has shape \(2,\)"):
        cartesian_impedance_torques(model, data, np.zeros(2), [1, 0, 0, 0])
    with pytest.raises(ValueError, match="non-zero quaternion"):
        cartesian_impedance_torques(model, data, np.zeros(3), np.zeros(4))
    with pytest.raises(ValueError, match="rotation matrix"):
        ImpedanceGains(frame=np.ones((3, 3)))
    with pytest.raises(ValueError, match="stiffness must be >= 0"):
        ImpedanceGains(stiffness=[-1.0, 1, 1, 1, 1, 1])


def test_stiffness_frame_rotates_the_stiffness_matrix() -> None:
    angle = 0.7
    rot = np.array(
        [[np.cos(angle), -np.sin(angle), 0], [np.sin(angle), np.cos(angle), 0], [0, 0, 1]]
    )
    gains = ImpedanceGains(stiffness=[100.0, 400.0, 900.0, 1.0, 4.0, 9.0], frame=rot)
    k = gains.world_stiffness()
    # The stiffness frame's y axis is an eigenvector with eigenvalue 400.
    np.testing.assert_allclose(k[:3, :3] @ rot[:, 1], 400.0 * rot[:, 1], atol=1e-9)
    np.testing.assert_allclose(k[3:, 3:] @ rot[:, 2], 9.0 * rot[:, 2], atol=1e-12)
    root = gains.world_stiffness_sqrt()
    np.testing.assert_allclose(root @ root, k, atol=1e-9)


def test_low_rotational_stiffness_axis_yields_under_an_external_torque(physics: Physics) -> None:
    # Stiff about x and y, soft about z (the "board normal" of the wiping task).
    gains = ImpedanceGains(stiffness=[2000.0, 2000.0, 2000.0, 150.0, 150.0, 5.0])
    model, data = physics.model, physics.data
    pos, quat = physics.tcp_pos(), physics.tcp_quat()
    hand = physics.robot.hand_body

    def rotation_under(torque: np.ndarray) -> np.ndarray:
        physics.set_arm_qpos(HOME_QPOS)
        for _ in range(1000):
            mujoco.mj_step1(model, data)
            data.ctrl[physics.robot.arm_actuators] = cartesian_impedance_torques(
                model, data, pos, quat, gains=gains
            )
            data.xfrc_applied[hand, 3:] = torque
            mujoco.mj_step2(model, data)
        data.xfrc_applied[hand] = 0.0
        physics.forward()
        return quat_error(physics.tcp_quat(), quat)

    about_z = np.abs(rotation_under(np.array([0.0, 0.0, 0.5]))[2])
    about_x = np.abs(rotation_under(np.array([0.5, 0.0, 0.0]))[0])
    assert about_z == pytest.approx(0.5 / 5.0, rel=0.2)  # compliance 1/k
    assert about_x == pytest.approx(0.5 / 150.0, rel=0.2)


def test_damping_design_is_critical_for_a_scalar_system() -> None:
    rng = np.random.default_rng(1)
    a = rng.normal(size=(7, 7))
    mass = a @ a.T + 7 * np.eye(7)
    jac = rng.normal(size=(6, 7))
    lam, lam_sqrt = _task_space_inertia(jac, np.linalg.solve(mass, jac.T), min_eig=0.0)
    np.testing.assert_allclose(lam, np.linalg.inv(jac @ np.linalg.inv(mass) @ jac.T), rtol=1e-8)
    np.testing.assert_allclose(lam_sqrt @ lam_sqrt, lam, rtol=1e-8, atol=1e-10)


@pytest.mark.parametrize("zeta", [1.0, 0.5, 0.2])
def test_the_damping_design_gives_the_requested_damping_ratio_on_every_axis(zeta: float) -> None:
    """Inertia and stiffness sharing random axes: the closed loop's modes have ratio zeta.

    A damping with a wrong factor (one square root term, no ``zeta``, ``K`` for ``K^1/2``)
    gives other eigenvalues of ``[[0, I], [-L^-1 K, -L^-1 D]]``.
    """
    rng = np.random.default_rng(int(10 * zeta))
    axes, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    masses, stiffnesses = rng.uniform(0.5, 5.0, 6), rng.uniform(50.0, 3000.0, 6)

    def along(values: np.ndarray) -> np.ndarray:
        return axes @ np.diag(values) @ axes.T

    inertia = along(masses)
    damping = impedance_damping(along(np.sqrt(masses)), along(np.sqrt(stiffnesses)), zeta)
    solve = np.linalg.solve
    closed = np.block(
        [
            [np.zeros((6, 6)), np.eye(6)],
            [-solve(inertia, along(stiffnesses)), -solve(inertia, damping)],
        ]
    )
    eigenvalues = np.linalg.eigvals(closed)
    natural = np.sort(np.repeat(np.sqrt(stiffnesses / masses), 2))
    np.testing.assert_allclose(np.sort(np.abs(eigenvalues)), natural, rtol=1e-5)
    np.testing.assert_allclose(-eigenvalues.real / np.abs(eigenvalues), zeta, rtol=1e-4)


def test_ik_reaches_poses_of_random_configurations_without_touching_data(physics: Physics) -> None:
    rng = np.random.default_rng(3)
    model = physics.model
    before = physics.data.qpos.copy()
    scratch = Physics(model)
    for _ in range(10):
        q = HOME_QPOS + rng.uniform(-0.5, 0.5, 7)
        q = np.clip(q, JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1])
        scratch.set_arm_qpos(q)
        pos, quat = scratch.tcp_pos(), scratch.tcp_quat()
        result = solve_ik(model, pos, quat, data=physics.data)
        assert result.success
        scratch.set_arm_qpos(result.qpos)
        assert np.linalg.norm(scratch.tcp_pos() - pos) < 1e-5
        assert np.linalg.norm(quat_error(quat, scratch.tcp_quat())) < 1e-4
        assert np.all(result.qpos >= JOINT_LIMITS[:, 0]) and np.all(
            result.qpos <= JOINT_LIMITS[:, 1]
        )
    np.testing.assert_array_equal(physics.data.qpos, before)


def test_ik_reports_failure_for_an_unreachable_target(physics: Physics) -> None:
    result = solve_ik(physics.model, [2.0, 0.0, 0.5], straight_down_quat(), max_iterations=100)
    assert not result.success
    assert result.position_error > 0.5


def test_straight_down_quat_is_the_home_orientation(physics: Physics) -> None:
    assert np.linalg.norm(quat_error(straight_down_quat(), physics.tcp_quat())) < 1e-9


def test_impedance_in_c_applies_the_python_law_at_the_refresh_state() -> None:
    """The tendon actuators' torques equal the Python law's (clipped) at the refresh state.

    Independent evidence for the C realisation: at the state where it is refreshed its
    linearisation is exact, so MuJoCo's actuator torques (tendons, motors and gravity
    compensation, clamped by actuatorfrcrange) must equal ImpedanceDynamics' torques.
    """
    from lfd_envs.control.impedance import ImpedanceDynamics, impedance_actuators

    model = build_panda_model(impedance=True)
    data = mujoco.MjData(model)
    physics = Physics(model, data)
    robot = physics.robot
    rng = np.random.default_rng(3)
    gains = ImpedanceGains(stiffness=[1500.0, 900.0, 1200.0, 100.0, 60.0, 20.0])
    worst = 0.0
    for _ in range(20):
        q = HOME_QPOS + rng.uniform(-0.4, 0.4, 7)
        physics.set_arm_qpos(q)
        data.qvel[robot.arm_dof] = rng.normal(0.0, 0.5, 7)
        mujoco.mj_step1(model, data)
        pos = data.site_xpos[robot.tcp_site] + rng.normal(0.0, 0.01, 3)
        quat = straight_down_quat(rng.uniform(-0.3, 0.3))
        twist = rng.normal(0.0, 0.2, 6)
        acc = rng.normal(0.0, 1.0, 3)
        law = impedance_actuators(model, data)
        law.refresh(robot.tcp_site, gains, (pos, quat), (pos, quat), twist, acc, 0.01)
        mujoco.mj_fwdActuation(model, data)
        applied = data.qfrc_actuator[robot.arm_dof].copy()
        python = ImpedanceDynamics()
        python.refresh(model, data, robot, robot.tcp_site, gains)
        expected = python.torques(data, robot, robot.tcp_site, pos, quat, twist, acc, gains)
        # The Python law includes the bias forces; MuJoCo adds gravity by gravcomp and
        # the refresh holds Coriolis on the motors, so the totals are comparable.
        worst = max(worst, float(np.max(np.abs(applied - expected))))
    assert worst < 1e-8


def test_impedance_in_c_tracks_like_the_python_law() -> None:
    """One circle, one set of gains: the C law refreshed every 5 steps against Python at every step.

    The tcp paths agree within a millimetre at every physics step.
    """
    from lfd_envs.control.reference import Reference
    from lfd_envs.control.tracking import ControllerSettings, track
    from lfd_envs.records import TCP_POSITION_COLUMNS, TCP_QUAT_COLUMNS, Trajectory

    paths = []
    for impedance, period in ((True, 5), (False, 1)):
        physics = Physics(build_panda_model(impedance=impedance))
        assert (physics.robot.impedance_actuators is not None) == impedance
        physics.set_arm_qpos(HOME_QPOS)
        start = physics.tcp_pos()
        time = np.linspace(0.0, 2.0, 201)
        phase = np.pi * time
        path = start + 0.05 * np.column_stack(
            [np.cos(phase) - 1.0, np.sin(phase), np.zeros_like(phase)]
        )
        values = np.hstack([path, np.tile(straight_down_quat(), (time.size, 1))])
        reference = Reference(Trajectory(time, values, TCP_POSITION_COLUMNS + TCP_QUAT_COLUMNS))
        tcp: list[np.ndarray] = []

        def record(p: Physics, tcp: list[np.ndarray] = tcp) -> None:
            tcp.append(p.data.site_xpos[p.robot.tcp_site].copy())

        track(
            physics,
            reference,
            1000,
            settings=ControllerSettings(dynamics_period=period),
            on_substep=record,
        )
        paths.append(np.array(tcp))
    assert np.max(np.linalg.norm(paths[0] - paths[1], axis=1)) < 0.001
