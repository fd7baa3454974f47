"""Cartesian impedance control: the law's terms against closed forms, in Python and in C.

The evidence is independent of the controller's code: the site Jacobian of
``mj_jacSite`` (:meth:`Physics.site_jacobian`), the task-space inertia from the inverse of
MuJoCo's dense inertia (``mj_fullM``), the null space and pseudo-inverse of numpy, the
matrix square roots of scipy and pose errors built with scipy's rotations. Every torque
difference is taken inside the torque limits, where the law is linear in its inputs.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from scipy.linalg import block_diag, null_space, sqrtm
from scipy.spatial.transform import Rotation

from lfd_envs.control.impedance import (
    ImpedanceActuators,
    ImpedanceDynamics,
    ImpedanceGains,
    _factor,
    _null_direction,
    _span,
    _task_space_inertia,
    cartesian_impedance_torques,
    impedance_actuators,
    nullspace_projector,
    release_impedance,
)
from lfd_envs.physics import Physics, full_mass_matrix
from lfd_envs.robot import HOME_QPOS, TORQUE_LIMITS, build_panda_model

#: A posture away from home (rad) where the state of every test starts.
Q0 = HOME_QPOS + np.array([0.2, -0.15, 0.1, 0.25, -0.2, 0.15, 0.3])
#: The stiffness frame: a rotation about a skew axis, so that frame mistakes show.
FRAME = Rotation.from_rotvec([0.3, -0.5, 0.8]).as_matrix()
STIFFNESS = np.array([1800.0, 900.0, 1200.0, 120.0, 60.0, 30.0])
GAINS = ImpedanceGains(
    stiffness=STIFFNESS,
    frame=FRAME,
    damping_ratio=0.7,
    nullspace_stiffness=20.0,
    nullspace_posture=Q0,
)


@pytest.fixture(scope="module")
def physics() -> Physics:
    """The torque-motor Panda (the Python law's model) at ``Q0``, fingers half open."""
    physics = Physics(build_panda_model())
    physics.data.qpos[physics.robot.finger_qpos] = 0.02
    physics.set_arm_qpos(Q0)
    return physics


def place(physics: Physics, q: np.ndarray = Q0, qd: np.ndarray | None = None) -> None:
    """Put the arm at ``q`` with velocity ``qd`` (zero when None), dynamics current."""
    physics.set_arm_qpos(q, qd)


def task_space_inertia(physics: Physics) -> np.ndarray:
    """``(J M^-1 J^T)^-1`` with ``M^-1`` the arm block of the inverse of the whole inertia."""
    arm = physics.robot.arm_dof
    mobility = np.linalg.inv(full_mass_matrix(physics.model, physics.data))[np.ix_(arm, arm)]
    jac = physics.site_jacobian(physics.robot.tcp_site)
    return np.linalg.inv(jac @ mobility @ jac.T)


def world_stiffness() -> np.ndarray:
    """The stiffness along ``FRAME``'s axes, in world coordinates (6, 6)."""
    rotate = block_diag(FRAME, FRAME)
    return rotate @ np.diag(STIFFNESS) @ rotate.T


def turned(xmat: np.ndarray, rotvec: np.ndarray) -> np.ndarray:
    """The quaternion (w, x, y, z) of the attitude ``xmat`` turned by a world rotation vector."""
    x, y, z, w = Rotation.from_matrix(Rotation.from_rotvec(rotvec).as_matrix() @ xmat).as_quat()
    return np.array([w, x, y, z])


def torques(physics: Physics, pos: np.ndarray, quat: np.ndarray, **kwargs: object) -> np.ndarray:
    """The Python law with ``GAINS`` (unless given), checked to be inside the limits."""
    kwargs.setdefault("gains", GAINS)
    tau = cartesian_impedance_torques(physics.model, physics.data, pos, quat, **kwargs)  # type: ignore[arg-type]
    assert np.all(np.abs(tau) < TORQUE_LIMITS)  # linear regime: not clipped
    return tau


def test_at_the_desired_pose_at_rest_in_the_posture_the_law_is_the_bias_force(
    physics: Physics,
) -> None:
    """No error, no velocity, no null-space offset: only gravity is compensated."""
    place(physics)
    tau = torques(physics, physics.tcp_pos(), physics.tcp_quat())
    np.testing.assert_allclose(tau, physics.arm_bias(), atol=1e-9)


@pytest.mark.parametrize("axis", range(6))
def test_an_error_along_a_stiffness_axis_pulls_with_that_axis_stiffness(
    physics: Physics, axis: int
) -> None:
    """A desired pose ``eps`` along axis ``i`` of the frame: the wrench is ``k_i eps`` there.

    Translation axes move the desired position, rotation axes turn the desired attitude
    about the frame's axis (a world rotation vector): the torque is ``J^T`` of that
    wrench. The stiffness of another axis, a frame used the wrong way round, an error
    of the wrong sign or an orientation error in the site's frame fail.
    """
    place(physics)
    pos, xmat = physics.tcp_pos(), physics.site_xmat(physics.robot.tcp_site)
    direction = FRAME[:, axis % 3]
    wrench = np.zeros(6)
    if axis < 3:
        eps = 0.004
        tau = torques(physics, pos + eps * direction, physics.tcp_quat())
        wrench[:3] = STIFFNESS[axis] * eps * direction
    else:
        eps = 0.03
        tau = torques(physics, pos, turned(xmat, eps * direction))
        wrench[3:] = STIFFNESS[axis] * eps * direction
    jac = physics.site_jacobian(physics.robot.tcp_site)
    np.testing.assert_allclose(tau - physics.arm_bias(), jac.T @ wrench, rtol=1e-8, atol=1e-9)


def test_another_site_is_controlled_through_its_own_jacobian(physics: Physics) -> None:
    """With ``site`` the flange, its own position error and Jacobian make the torque."""
    place(physics)
    flange = physics.robot.flange_site
    error = np.array([0.002, -0.003, 0.001])
    tau = torques(physics, physics.site_pos(flange) + error, physics.site_quat(flange), site=flange)
    wrench = np.concatenate([world_stiffness()[:3, :3] @ error, np.zeros(3)])
    expected = physics.site_jacobian(flange).T @ wrench
    np.testing.assert_allclose(tau - physics.arm_bias(), expected, rtol=1e-8, atol=1e-9)


def test_the_damping_is_the_factorisation_design_on_the_twist_error(physics: Physics) -> None:
    """``D = zeta (Lambda^1/2 K^1/2 + K^1/2 Lambda^1/2)`` on the desired and the measured twist.

    ``D`` is recovered column by column twice: from a desired twist (``J^T D v_d``) and
    from a joint velocity ``J^+ v`` (no null-space motion: ``-J^T D v``), and both must be
    the design with scipy's square roots and the inertia from MuJoCo's ``M^-1``. A damping
    without ``zeta``, with one product only, with the stiffness for its root, acting on
    the wrong sign of the velocity error, or a desired angular velocity dropped, fails.
    """
    place(physics)
    pos, quat = physics.tcp_pos(), physics.tcp_quat()
    jac = physics.site_jacobian(physics.robot.tcp_site)
    at_rest = torques(physics, pos, quat)
    lam = task_space_inertia(physics)
    k_root, lam_root = sqrtm(world_stiffness()).real, sqrtm(lam).real
    design = 0.7 * (lam_root @ k_root + k_root @ lam_root)
    from_desired, from_measured = np.zeros((6, 6)), np.zeros((6, 6))
    speed = 0.02
    for column in range(6):
        twist = speed * np.eye(6)[column]
        tau = torques(physics, pos, quat, vel_desired=twist[:3], angvel_desired=twist[3:])
        from_desired[:, column] = np.linalg.lstsq(jac.T, tau - at_rest, rcond=None)[0] / speed
        place(physics, Q0, np.linalg.pinv(jac) @ twist)
        # (the bias force at the moving state holds its Coriolis terms)
        tau = torques(physics, pos, quat) - physics.arm_bias()
        from_measured[:, column] = -np.linalg.lstsq(jac.T, tau, rcond=None)[0] / speed
        place(physics)
    np.testing.assert_allclose(from_desired, design, rtol=1e-6, atol=1e-6 * np.abs(design).max())
    np.testing.assert_allclose(from_measured, design, rtol=1e-6, atol=1e-6 * np.abs(design).max())


def test_the_posture_spring_and_damper_act_along_the_null_direction_only(
    physics: Physics,
) -> None:
    """``k0 N (q0 - q) - 2 sqrt(k0) N qd`` with ``N`` the null-space projector of ``J``.

    A joint velocity along the null direction ``n`` (no tcp motion) meets the damping
    ``2 sqrt(k0)``; a posture offset along ``n`` the stiffness ``k0``; an offset in the
    row space of ``J`` no torque at all. A projector other than ``n n^T``, or a damping
    of ``sqrt(k0)`` or ``k0``, fails.
    """
    place(physics)
    pos, quat = physics.tcp_pos(), physics.tcp_quat()
    bias = physics.arm_bias()
    jac = physics.site_jacobian(physics.robot.tcp_site)
    null = null_space(jac)[:, 0]
    k0 = 20.0
    offset = 0.05
    pulled = ImpedanceGains(
        stiffness=STIFFNESS,
        frame=FRAME,
        nullspace_stiffness=k0,
        nullspace_posture=Q0 + offset * null,
    )
    tau = torques(physics, pos, quat, gains=pulled)
    np.testing.assert_allclose(tau - bias, k0 * offset * null, atol=1e-9)
    row_space = np.linalg.pinv(jac) @ np.array([0.1, -0.2, 0.1, 0.3, 0.2, -0.1])
    sideways = ImpedanceGains(
        stiffness=STIFFNESS, frame=FRAME, nullspace_stiffness=k0, nullspace_posture=Q0 + row_space
    )
    np.testing.assert_allclose(torques(physics, pos, quat, gains=sideways), bias, atol=1e-9)
    speed = 0.3
    place(physics, Q0, speed * null)
    tau = torques(physics, pos, quat)
    np.testing.assert_allclose(
        tau - physics.arm_bias(), -2.0 * np.sqrt(k0) * speed * null, atol=1e-9
    )
    place(physics)


def test_the_desired_acceleration_is_fed_forward_through_the_task_space_inertia(
    physics: Physics,
) -> None:
    """``J^T Lambda (a_d, 0)``: the whole wrench, moment included, of the linear acceleration."""
    place(physics)
    pos, quat = physics.tcp_pos(), physics.tcp_quat()
    acc = np.array([1.5, -2.0, 1.0])
    tau = torques(physics, pos, quat, acc_desired=acc) - torques(physics, pos, quat)
    jac = physics.site_jacobian(physics.robot.tcp_site)
    wrench = task_space_inertia(physics) @ np.concatenate([acc, np.zeros(3)])
    assert np.linalg.norm(wrench[3:]) > 0.01 * np.linalg.norm(wrench[:3])  # coupled
    np.testing.assert_allclose(tau, jac.T @ wrench, rtol=1e-6, atol=1e-8)


def test_torques_saturate_at_both_limits(physics: Physics) -> None:
    """Far targets on either side: every torque within its limit, some at +limit, some at -limit."""
    place(physics)
    model, data = physics.model, physics.data
    reached = []
    for sign in (1.0, -1.0):
        far = physics.tcp_pos() + sign * np.array([2.0, -2.0, 2.0])
        tau = cartesian_impedance_torques(model, data, far, physics.tcp_quat())
        assert np.all(np.abs(tau) <= TORQUE_LIMITS)
        reached.append(tau)
    both = np.concatenate(reached)
    limits = np.concatenate([TORQUE_LIMITS, TORQUE_LIMITS])
    assert np.any(both == limits) and np.any(both == -limits)


def test_the_law_normalises_the_quaternion_and_broadcasts_scalars(physics: Physics) -> None:
    """A quaternion's scale does not matter; a scalar set-point is that value on every axis.

    ``gains=None`` means the default :class:`ImpedanceGains`.
    """
    place(physics, Q0, np.linspace(-0.2, 0.2, 7))
    model, data = physics.model, physics.data
    pos = physics.tcp_pos() + 0.003
    quat = turned(physics.site_xmat(physics.robot.tcp_site), np.array([0.02, -0.01, 0.03]))
    unit = cartesian_impedance_torques(model, data, pos, quat, 0.01, -0.02, 0.5)
    scaled = cartesian_impedance_torques(
        model, data, pos, 3.0 * quat, [0.01] * 3, [-0.02] * 3, [0.5] * 3, gains=ImpedanceGains()
    )
    np.testing.assert_allclose(unit, scaled, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(
        cartesian_impedance_torques(model, data, pos, 2.0),  # (2, 2, 2, 2): (0.5, 0.5, 0.5, 0.5)
        cartesian_impedance_torques(model, data, pos, np.full(4, 0.5)),
    )
    from_scalar = cartesian_impedance_torques(model, data, 0.4, quat)
    np.testing.assert_array_equal(
        from_scalar, cartesian_impedance_torques(model, data, np.full(3, 0.4), quat)
    )
    place(physics)


@pytest.mark.parametrize(
    ("argument", "size"),
    [("pos_desired", 3), ("quat_desired", 4), ("vel_desired", 3), ("angvel_desired", 3),
     ("acc_desired", 3)],
)  # fmt: skip
def test_the_law_rejects_set_points_of_the_wrong_length_by_name(
    physics: Physics, argument: str, size: int
) -> None:
    """Every set-point is checked under its own name with its expected shape."""
    values: dict[str, object] = {"pos_desired": np.zeros(3), "quat_desired": [1.0, 0, 0, 0]}
    values[argument] = np.zeros(size + 2)
    with pytest.raises(
        ValueError, match=rf"{argument} has shape \({size + 2},\), expected \({size},\)"
    ):
        cartesian_impedance_torques(physics.model, physics.data, **values)  # type: ignore[arg-type]


def test_the_law_rejects_a_zero_quaternion(physics: Physics) -> None:
    """A zero quaternion has no orientation: the message names it and the requirement."""
    with pytest.raises(ValueError, match=r"^quat_desired must be a non-zero quaternion$"):
        cartesian_impedance_torques(physics.model, physics.data, np.zeros(3), np.zeros(4))


def test_gains_are_validated_with_their_ranges() -> None:
    """Negative or NaN damping ratios, a wrong posture length, a non-rotation frame refused.

    Zero is a valid stiffness and a valid damping ratio (the bounds are inclusive).
    """
    for ratio in (-0.1, float("nan")):
        with pytest.raises(ValueError, match="damping_ratio must be >= 0"):
            ImpedanceGains(damping_ratio=ratio)
    with pytest.raises(ValueError, match=r"nullspace_posture has shape \(6,\), expected \(7,\)"):
        ImpedanceGains(nullspace_posture=np.zeros(6))
    with pytest.raises(ValueError, match=r"stiffness has shape \(5,\), expected \(6,\)"):
        ImpedanceGains(stiffness=np.ones(5))
    for frame in (np.eye(2), 1.001 * FRAME):  # not (3, 3); scaled by 0.1 %
        with pytest.raises(ValueError, match=r"^frame must be a \(3, 3\) rotation matrix$"):
            ImpedanceGains(frame=frame)
    free = ImpedanceGains(stiffness=0.0, damping_ratio=0.0, nullspace_posture=0.5)
    np.testing.assert_array_equal(free.world_stiffness(), np.zeros((6, 6)))
    assert free.nullspace_posture.shape == (7,)
    np.testing.assert_array_equal(free.nullspace_posture, np.full(7, 0.5))
    np.testing.assert_array_equal(
        ImpedanceGains(stiffness=4.0).world_stiffness_sqrt(), 2 * np.eye(6)
    )


def test_gains_store_their_inputs_as_float_arrays() -> None:
    """Lists, scalars and integer frames become float64 arrays of the documented shapes.

    A frame written with 7 decimals (orthogonal to ~1e-7, inside the 1e-6 tolerance) is
    accepted as it is.
    """
    rounded = np.round(FRAME, 7)
    deviation = np.max(np.abs(rounded @ rounded.T - np.eye(3)))
    assert 1e-8 < deviation < 1e-6
    gains = ImpedanceGains(stiffness=list(STIFFNESS), frame=rounded.tolist())
    assert isinstance(gains.stiffness, np.ndarray) and isinstance(gains.frame, np.ndarray)
    np.testing.assert_array_equal(gains.stiffness, STIFFNESS)
    np.testing.assert_array_equal(gains.frame, rounded)
    integer = ImpedanceGains(stiffness=3, frame=np.eye(3, dtype=int))
    assert integer.frame.dtype == np.float64 and integer.stiffness.dtype == np.float64
    np.testing.assert_array_equal(integer.stiffness, np.full(6, 3.0))


def test_gain_matrices_are_returned_as_copies() -> None:
    """Editing a returned matrix does not change the gains (they are frozen)."""
    gains = ImpedanceGains()
    gains.world_stiffness()[0, 0] = -1.0
    gains.world_stiffness_sqrt()[0, 0] = -1.0
    assert gains.world_stiffness()[0, 0] == 2000.0
    assert gains.world_stiffness_sqrt()[0, 0] == pytest.approx(np.sqrt(2000.0))


def test_zero_damping_ratio_leaves_only_the_posture_damper(physics: Physics) -> None:
    """``zeta = 0``: a tcp motion without null-space motion meets no damping at all."""
    place(physics)
    pos, quat = physics.tcp_pos(), physics.tcp_quat()
    jac = physics.site_jacobian(physics.robot.tcp_site)
    undamped = ImpedanceGains(
        stiffness=STIFFNESS, frame=FRAME, damping_ratio=0.0, nullspace_posture=Q0
    )
    place(physics, Q0, np.linalg.pinv(jac) @ np.array([0.05, 0.02, -0.03, 0.1, 0.0, 0.2]))
    np.testing.assert_allclose(
        torques(physics, pos, quat, gains=undamped), physics.arm_bias(), atol=1e-9
    )
    place(physics)


def test_impedance_dynamics_keeps_the_terms_of_its_refresh(physics: Physics) -> None:
    """After :meth:`refresh` the stored ``J``, ``Lambda`` and projector are MuJoCo's and numpy's.

    The torques of the stored law equal the one-shot law's, and a call without an
    acceleration after one with an acceleration has none.
    """
    place(physics, Q0, np.linspace(0.1, -0.1, 7))
    model, data, robot = physics.model, physics.data, physics.robot
    dynamics = ImpedanceDynamics()
    dynamics.refresh(model, data, robot, robot.tcp_site, GAINS)
    jac = physics.site_jacobian(robot.tcp_site)
    np.testing.assert_allclose(dynamics.jac, jac, atol=1e-12)
    np.testing.assert_allclose(dynamics.lam, task_space_inertia(physics), rtol=1e-7)
    np.testing.assert_allclose(dynamics.projector, np.eye(7) - np.linalg.pinv(jac) @ jac, atol=1e-9)
    pos, quat = physics.tcp_pos() + 0.002, physics.tcp_quat()
    twist = np.array([0.01, 0.0, -0.02, 0.05, 0.0, 0.0])
    args = (data, robot, robot.tcp_site, pos, quat)
    with_acc = dynamics.torques(*args, twist, np.array([1.0, 2.0, -1.0]), GAINS).copy()
    without = dynamics.torques(*args, twist, None, GAINS).copy()
    expected = cartesian_impedance_torques(
        model, data, pos, quat, twist[:3], twist[3:], gains=GAINS
    )
    np.testing.assert_allclose(without, expected, rtol=1e-12, atol=1e-12)
    assert np.max(np.abs(with_acc - without)) > 0.1
    place(physics)


def test_the_task_space_inertia_stays_finite_at_a_singularity() -> None:
    """Rank 5: ``Lambda^-1``'s zero eigenvalue is floored at 1e-6 (``Lambda``'s largest: 1e6)."""
    rng = np.random.default_rng(4)
    jac = rng.normal(size=(6, 7))
    jac[5] = jac[4]  # two equal rows: rank 5
    a = rng.normal(size=(7, 7))
    mass = a @ a.T + 7 * np.eye(7)
    lam, lam_sqrt = _task_space_inertia(jac, np.linalg.solve(mass, jac.T))
    eigenvalues = np.linalg.eigvalsh(lam)
    assert np.all(np.isfinite(lam))
    assert eigenvalues[-1] == pytest.approx(1e6, rel=1e-6)
    np.testing.assert_allclose(lam_sqrt @ lam_sqrt, lam, rtol=1e-8, atol=1e-4)


def test_nullspace_projector_is_the_pseudo_inverse_projector() -> None:
    """``n n^T = I - J^+ J`` for a full-rank (6, 7) Jacobian: symmetric, idempotent, ``J N = 0``."""
    rng = np.random.default_rng(6)
    jac = rng.normal(size=(6, 7))
    projector = nullspace_projector(jac)
    np.testing.assert_allclose(projector, np.eye(7) - np.linalg.pinv(jac) @ jac, atol=1e-12)
    np.testing.assert_allclose(jac @ projector, 0.0, atol=1e-12)


def test_factor_reproduces_definite_and_indefinite_dampings() -> None:
    """``F^T diag(s) F`` is the matrix: Cholesky (``s = 1``, ``F`` upper triangular) when it is
    positive definite, else signed square roots of the eigenvalues.

    Indefinite matrices with a negative and with a positive first entry (Cholesky fails
    at the first and at a later pivot) both need the eigen-decomposition.
    """
    rng = np.random.default_rng(8)
    a = rng.normal(size=(6, 6))
    definite = a @ a.T + np.eye(6)
    factor, sign = _factor(definite)
    np.testing.assert_array_equal(sign, np.ones(6))
    np.testing.assert_allclose(factor, np.triu(factor), atol=0.0)
    np.testing.assert_allclose(factor.T @ factor, definite, rtol=1e-12, atol=1e-12)
    vectors, _ = np.linalg.qr(rng.normal(size=(6, 6)))
    for values in ([-1.0, 2.0, 3.0, 0.5, 4.0, 1.0], [5.0, 2.0, -3.0, 0.5, -0.2, 1.0]):
        matrix = vectors @ np.diag(values) @ vectors.T
        matrix[0, 0] = -abs(matrix[0, 0]) if values[0] < 0 else abs(matrix[0, 0])
        factor, sign = _factor(matrix)
        assert np.sum(sign < 0) >= 1
        np.testing.assert_allclose(factor.T @ np.diag(sign) @ factor, matrix, atol=1e-12)


def test_lapack_failures_on_non_finite_states_name_the_matrix() -> None:
    """A NaN state (an unstable simulation) raises LinAlgError naming the matrix, not garbage."""
    with pytest.raises(np.linalg.LinAlgError, match=r"dsyevd failed on J M\^-1 J\^T"):
        _task_space_inertia(np.full((6, 7), np.nan), np.full((7, 6), np.nan))
    for entry in ((0, 0), (5, 6), (3, 2)):  # a NaN in the first, last or any row and column
        jacobian = np.random.default_rng(1).normal(size=(6, 7))
        jacobian[entry] = np.nan
        with pytest.raises(np.linalg.LinAlgError, match="null direction is not finite"):
            _null_direction(jacobian)
    not_definite = np.full((6, 6), np.nan)
    not_definite[0, 0] = -1.0  # (Cholesky stops at the first pivot, before any NaN)
    with pytest.raises(np.linalg.LinAlgError, match="dsyevd failed on the damping matrix"):
        _factor(not_definite)


def test_a_law_before_its_first_refresh_holds_neutral_terms(physics: Physics) -> None:
    """Fresh laws: no Jacobian, inertia or damping yet, the identity projector; no torque but
    the bias force from the Python law."""
    place(physics)
    dynamics = ImpedanceDynamics()
    actuators = ImpedanceActuators(*_impedance_model_and_data())
    for law in (dynamics, actuators):
        np.testing.assert_array_equal(law.jac, np.zeros((6, 7)))
        np.testing.assert_array_equal(law.lam, np.zeros((6, 6)))
        np.testing.assert_array_equal(law.damping, np.zeros((6, 6)))
    np.testing.assert_array_equal(dynamics.projector, np.eye(7))
    robot = physics.robot
    tau = dynamics.torques(
        physics.data, robot, robot.tcp_site, np.zeros(3), np.array([1.0, 0, 0, 0]), np.zeros(6),
        None, GAINS,
    )  # fmt: skip
    np.testing.assert_array_equal(tau, physics.arm_bias())


def _impedance_model_and_data() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = build_panda_model(impedance=True)
    return model, mujoco.MjData(model)


@pytest.fixture(scope="module")
def impedance_physics() -> Physics:
    """The Panda with the impedance law's actuators, at ``Q0`` and moving."""
    physics = Physics(build_panda_model(impedance=True))
    physics.set_arm_qpos(Q0, np.array([0.3, -0.2, 0.25, 0.1, -0.3, 0.4, 0.2]))
    return physics


def test_the_c_law_ramps_to_the_end_set_point_with_a_rotated_frame(
    impedance_physics: Physics,
) -> None:
    """The actuators apply the Python law toward ``start`` now, toward ``end`` after ``duration``.

    A rotated, anisotropic stiffness makes the damping indefinite (the signed-actuator
    factorisation), the posture differs from ``q`` (the null-space spring pulls) and no
    acceleration is given. The stiffness activations integrate their ``ctrl`` (the
    slope): advanced by ``duration`` at the refresh state they must give the law toward
    the end pose. :meth:`ImpedanceActuators.hold` stops the ramp only.
    """
    physics = impedance_physics
    model, data, robot = physics.model, physics.data, physics.robot
    frame = Rotation.from_rotvec([0.4, 0.9, -0.3]).as_matrix()
    gains = ImpedanceGains(
        stiffness=[4000.0, 60.0, 4000.0, 300.0, 2.0, 300.0],
        frame=frame,
        damping_ratio=0.8,
        nullspace_stiffness=15.0,
        nullspace_posture=Q0 + 0.1,
    )
    mujoco.mj_step1(model, data)
    pos, xmat = physics.tcp_pos(), physics.site_xmat(robot.tcp_site)
    start = (pos + np.array([0.001, -0.002, 0.001]), turned(xmat, np.array([0.01, 0.0, -0.01])))
    end = (pos + np.array([-0.002, 0.001, 0.002]), turned(xmat, np.array([-0.01, 0.02, 0.0])))
    twist = np.array([0.02, -0.01, 0.03, 0.05, -0.02, 0.04])
    duration = 0.01
    law = impedance_actuators(model, data)
    law.refresh(robot.tcp_site, gains, start, end, twist, None, duration)
    assert np.linalg.eigvalsh(law.damping).min() < 0  # the signed branch
    python = ImpedanceDynamics()
    python.refresh(model, data, robot, robot.tcp_site, gains)

    def applied() -> np.ndarray:
        mujoco.mj_fwdActuation(model, data)
        return data.qfrc_actuator[robot.arm_dof].copy()

    def expected(target: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        return python.torques(data, robot, robot.tcp_site, *target, twist, None, gains).copy()

    now = applied()
    np.testing.assert_allclose(now, expected(start), atol=1e-8)
    act = robot.impedance_act
    slope = data.act_dot[act].copy()
    data.act[act] += duration * slope
    np.testing.assert_allclose(applied(), expected(end), atol=1e-8)
    data.act[act] -= duration * slope
    law.hold()
    later = applied()
    np.testing.assert_array_equal(data.act_dot[robot.impedance_act], 0.0)
    np.testing.assert_allclose(later, now, atol=1e-12)  # the rest of the law unchanged


def test_release_zeroes_the_impedance_tendons_and_leaves_other_models_alone(
    impedance_physics: Physics,
) -> None:
    """After a release the tendons apply nothing; a model without them keeps its tendons."""
    physics = impedance_physics
    model, robot = physics.model, physics.robot
    assert robot.impedance_wrap is not None
    law = impedance_actuators(model, physics.data)
    mujoco.mj_step1(model, physics.data)
    pose = (physics.tcp_pos() + 0.01, physics.tcp_quat())
    law.refresh(robot.tcp_site, GAINS, pose, pose, np.zeros(6), None, 0.01)
    assert np.any(model.wrap_prm[robot.impedance_wrap] != 0.0)
    release_impedance(model)
    np.testing.assert_array_equal(model.wrap_prm[robot.impedance_wrap], 0.0)
    plain = build_panda_model()
    before = plain.wrap_prm.copy()
    assert np.any(before != 0.0)  # the gripper's tendon
    release_impedance(plain)
    np.testing.assert_array_equal(plain.wrap_prm, before)


def _reference_refresh(
    physics: Physics,
    gains: ImpedanceGains,
    start: tuple[np.ndarray, np.ndarray],
    end: tuple[np.ndarray, np.ndarray],
    twist: np.ndarray,
    acc: np.ndarray,
    duration: float,
) -> dict[str, np.ndarray]:
    """The refresh as it was written before it was made cheaper (issue 27), with numpy.

    Symmetrised eigen-decomposition for ``Lambda`` and ``Lambda^1/2``, both products of
    the damping design, numpy's Cholesky, the SVD's last right singular vector for the
    null direction, pose errors with a matrix product and the ramp from both set-points.
    Returns what the refresh writes into the model and the data.
    """
    model, data, robot = physics.model, physics.data, physics.robot
    site = robot.tcp_site
    jac = physics.site_jacobian(site)
    full = np.zeros((6, model.nv))
    full[:, robot.arm_dof] = jac
    minv = np.zeros((6, model.nv))
    mujoco.mj_solveM(model, data, minv, full)
    inverse = jac @ minv[:, robot.arm_dof].T
    values, vectors = np.linalg.eigh(0.5 * (inverse + inverse.T))
    values = np.maximum(values, 1e-6)
    lam = (vectors / values) @ vectors.T
    lam_sqrt = (vectors / np.sqrt(values)) @ vectors.T
    k_sqrt = gains.world_stiffness_sqrt()
    damping = gains.damping_ratio * (lam_sqrt @ k_sqrt + k_sqrt @ lam_sqrt)
    root = block_diag(
        np.sqrt(gains.stiffness[:3])[:, None] * gains.frame.T,
        np.sqrt(gains.stiffness[3:])[:, None] * gains.frame.T,
    )
    null = np.linalg.svd(jac)[2][-1]

    def error(pos: np.ndarray, quat: np.ndarray) -> np.ndarray:
        xmat = data.site_xmat[site].copy()
        current, local = np.zeros(4), np.zeros(3)
        mujoco.mju_mat2Quat(current, xmat)
        mujoco.mju_subQuat(local, quat, current)
        return np.concatenate([pos - data.site_xpos[site], xmat.reshape(3, 3) @ local])

    ramp = root @ np.column_stack([error(*start), error(*end)])
    q, qd = data.qpos[robot.arm_qpos], data.qvel[robot.arm_dof]
    k0 = gains.nullspace_stiffness
    bias = data.qfrc_bias[robot.arm_dof] - data.qfrc_gravcomp[robot.arm_dof]
    return {
        "lam": lam,
        "damping": damping,
        "stiffness_rows": root @ jac,
        "null": null,
        "act": ramp[:, 0] + root @ jac @ q,
        "ctrl_stiffness": (ramp[:, 1] - ramp[:, 0]) / duration,
        "ctrl_null": k0 * (null @ gains.nullspace_posture),
        "feedforward": bias + jac.T @ (lam[:, :3] @ acc),
        "tendon_velocity": np.concatenate([root @ jac @ qd, [null @ qd]]),
        "twist": twist,
        "jac": jac,
    }


@pytest.mark.parametrize("definite", [True, False])
def test_the_c_law_refresh_equals_its_reference_formulas_on_random_states(
    impedance_physics: Physics, definite: bool
) -> None:
    """Random postures, velocities, set-points and rotated gains: every term the refresh
    writes equals :func:`_reference_refresh`'s to ~1e-10 (relative).

    The null direction's sign is free (the law uses ``n n^T``): its row and its
    set-point are compared with the reference's sign. The damping tendons are compared
    through what they apply (``C^T diag(s) C = J^T D J`` and ``C^T ctrl = J^T D v_d``),
    and, for a positive definite damping, as the Cholesky factor itself
    (``C = L^T J``, unique). ``definite=False``: a stiffness of 2 N m/rad beside 4000 N/m
    on rotated axes, whose damping is indefinite (the signed factorisation).
    """
    physics = impedance_physics
    model, data, robot = physics.model, physics.data, physics.robot
    rng = np.random.default_rng(27 + definite)
    law = impedance_actuators(model, data)
    acts = robot.impedance_actuators
    indefinite = 0
    for _ in range(8):
        stiffness = (
            rng.uniform([500, 500, 500, 20, 20, 5], [3000, 3000, 3000, 300, 300, 300])
            if definite
            else np.array([4000.0, 60.0, 4000.0, 300.0, 2.0, 300.0])
        )
        rotvec = rng.normal(0.0, 1.0, 3) if definite else np.array([0.4, 0.9, -0.3])
        gains = ImpedanceGains(
            stiffness=stiffness,
            frame=Rotation.from_rotvec(rotvec).as_matrix(),
            damping_ratio=rng.uniform(0.3, 1.2),
            nullspace_stiffness=rng.uniform(1.0, 30.0),
            nullspace_posture=HOME_QPOS + rng.uniform(-0.3, 0.3, 7),
        )
        place(physics, HOME_QPOS + rng.uniform(-0.5, 0.5, 7), rng.normal(0.0, 0.5, 7))
        mujoco.mj_step1(model, data)
        pos, xmat = physics.tcp_pos(), physics.site_xmat(robot.tcp_site)
        start = (pos + rng.normal(0.0, 0.01, 3), turned(xmat, rng.normal(0.0, 0.05, 3)))
        end = (pos + rng.normal(0.0, 0.01, 3), turned(xmat, rng.normal(0.0, 0.05, 3)))
        twist, acc, duration = rng.normal(0.0, 0.2, 6), rng.normal(0.0, 1.0, 3), 0.02
        reference = _reference_refresh(physics, gains, start, end, twist, acc, duration)
        law.refresh(robot.tcp_site, gains, start, end, twist, acc, duration)
        wrap = model.wrap_prm[robot.impedance_wrap].reshape(13, 7)

        def close(found: np.ndarray, expected: np.ndarray) -> None:
            scale = np.abs(expected).max()
            np.testing.assert_allclose(found, expected, rtol=1e-10, atol=1e-10 * scale)

        close(law.jac, reference["jac"])
        close(law.lam, reference["lam"])
        close(law.damping, reference["damping"])
        close(wrap[0:6], reference["stiffness_rows"])
        sign = np.sign(wrap[12] @ reference["null"])
        close(wrap[12], sign * reference["null"])
        close(data.act[robot.impedance_act], reference["act"])
        close(data.ctrl[acts[0:6]], reference["ctrl_stiffness"])
        close(data.ctrl[acts[12]], sign * reference["ctrl_null"])
        close(data.ctrl[robot.arm_actuators], reference["feedforward"])
        velocity = data.actuator_velocity[acts]
        close(velocity[0:6], reference["tendon_velocity"][0:6])
        close(velocity[12], sign * reference["tendon_velocity"][6])
        signs = -model.actuator_biasprm[acts[6:12], 2]
        rows, ctrl = wrap[6:12], data.ctrl[acts[6:12]]
        jac, design = reference["jac"], reference["damping"]
        close(rows.T @ (signs[:, None] * rows), jac.T @ design @ jac)
        close(rows.T @ ctrl, jac.T @ design @ twist)
        if definite:
            np.testing.assert_array_equal(signs, 1.0)
            close(rows, np.linalg.cholesky(design).T @ jac)
        indefinite += bool(np.any(signs < 0))
    assert indefinite == (0 if definite else 8)


def test_the_python_law_refresh_equals_its_reference_formulas_on_random_states(
    physics: Physics,
) -> None:
    """:class:`ImpedanceDynamics` folds the reference terms into its matrix, to ~1e-10.

    ``W = [J^T K, J^T D, J^T Lambda_(:, :3), -(J^T D J + 2 sqrt(k0) N), -k0 N]`` and
    ``c = k0 N q0`` with :func:`_reference_refresh`'s ``Lambda`` and ``D`` and the
    projector ``I - J^+ J`` of numpy's pseudo-inverse.
    """
    model, data, robot = physics.model, physics.data, physics.robot
    rng = np.random.default_rng(15)
    dynamics = ImpedanceDynamics()
    for _ in range(8):
        gains = ImpedanceGains(
            stiffness=rng.uniform([500, 500, 500, 20, 20, 5], [3000, 3000, 3000, 300, 300, 300]),
            frame=Rotation.from_rotvec(rng.normal(0.0, 1.0, 3)).as_matrix(),
            damping_ratio=rng.uniform(0.3, 1.2),
            nullspace_stiffness=rng.uniform(1.0, 30.0),
            nullspace_posture=HOME_QPOS + rng.uniform(-0.3, 0.3, 7),
        )
        place(physics, HOME_QPOS + rng.uniform(-0.5, 0.5, 7), rng.normal(0.0, 0.5, 7))
        pose = (physics.tcp_pos(), physics.tcp_quat())
        reference = _reference_refresh(physics, gains, pose, pose, np.zeros(6), np.zeros(3), 1.0)
        dynamics.refresh(model, data, robot, robot.tcp_site, gains)
        jac, lam, design = reference["jac"], reference["lam"], reference["damping"]
        projector = np.eye(7) - np.linalg.pinv(jac) @ jac
        k0 = gains.nullspace_stiffness
        law = np.hstack(
            [
                jac.T @ gains.world_stiffness(),
                jac.T @ design,
                jac.T @ lam[:, :3],
                -(jac.T @ design @ jac + 2.0 * np.sqrt(k0) * projector),
                -k0 * projector,
            ]
        )
        scale = np.abs(law).max()
        np.testing.assert_allclose(dynamics._law, law, rtol=1e-10, atol=1e-10 * scale)
        np.testing.assert_allclose(
            dynamics._offset, k0 * projector @ gains.nullspace_posture, rtol=1e-10, atol=1e-10
        )
        np.testing.assert_allclose(dynamics.projector, projector, atol=1e-10)
    place(physics)


def test_the_null_direction_is_a_unit_null_vector_at_a_singularity_too() -> None:
    """Rank 5 (two equal rows): the QR's last column still has ``J n = 0`` and unit norm."""
    rng = np.random.default_rng(5)
    for rank_deficient in (False, True):
        jac = rng.normal(size=(6, 7))
        if rank_deficient:
            jac[5] = jac[4]
        direction = _null_direction(jac)
        assert direction.shape == (7,)
        assert np.linalg.norm(direction) == pytest.approx(1.0, abs=1e-12)
        np.testing.assert_allclose(jac @ direction, 0.0, atol=1e-12)
        if not rank_deficient:  # the one null direction: numpy's, up to its sign
            expected = null_space(jac)[:, 0]
            np.testing.assert_allclose(np.abs(direction @ expected), 1.0, atol=1e-12)


def test_impedance_actuators_are_one_per_data_and_need_the_actuators(
    impedance_physics: Physics, physics: Physics
) -> None:
    """The same law for the same ``(model, data)``, another for other data; none without them."""
    model, data = impedance_physics.model, impedance_physics.data
    law = impedance_actuators(model, data)
    assert impedance_actuators(model, data) is law and law.model is model
    assert impedance_actuators(model, mujoco.MjData(model)) is not law
    with pytest.raises(ValueError) as raised:
        ImpedanceActuators(physics.model, physics.data)
    message = str(raised.value)
    assert message.startswith("the model has no impedance actuators: build it with ")
    assert message.endswith("make_panda_spec(impedance=True)")


def test_span_turns_contiguous_indices_into_a_slice() -> None:
    """Contiguous indices give their slice; gaps, disorder or no indices are refused."""
    assert _span(np.array([3, 4, 5])) == slice(3, 6)
    for indices in (np.array([3, 5]), np.array([4, 3]), np.array([], dtype=np.intp)):
        with pytest.raises(ValueError, match="expected contiguous indices"):
            _span(indices)
