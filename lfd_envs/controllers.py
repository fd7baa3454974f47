"""Torque controllers of the Panda and a damped-least-squares IK helper.

Every controller is a function of the MuJoCo ``model`` and ``data`` (with current
kinematics and dynamics, i.e. after ``mj_forward`` or ``mj_step1``) and of a
set-point; it returns the 7 arm torques (N m), clipped to the Panda's limits. It
does not write ``data.ctrl``: the caller decides when torques are applied.

* :func:`joint_pd_torques`: joint-space PD with gravity and Coriolis compensation
  and an optional inertial feed-forward of the desired acceleration,
  ``tau = M qdd_d + K (q_d - q) + D (qd_d - qd) + b(q, qd)``.
* :func:`cartesian_impedance_torques`: Cartesian impedance of the tcp pose, as on
  the torque-controlled Panda of thesis chapter 3:
  ``tau = J^T (K e + D (v_d - v) + Lambda a_d) + N^T tau_null + b(q, qd)`` with a
  per-axis stiffness expressed in a chosen frame, a damping designed for the
  requested damping ratio from the task-space inertia ``Lambda`` (the factorisation
  design of Albu-Schaeffer et al., 2003: ``D = zeta (Lambda^1/2 K^1/2 + K^1/2
  Lambda^1/2)``, which is critical damping per axis for ``zeta = 1``), and a
  null-space posture spring projected with the dynamically consistent projector.
  The term ``-Lambda Jdot qd`` is neglected, as in Franka's own examples.
* :func:`solve_ik`: damped least squares on a scratch copy of the state, used to
  put the robot at a start pose.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field
from typing import NamedTuple

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.physics import PandaIndices, arm_jacobian, quat_error
from lfd_envs.robot import panda

#: Joint stiffness (N m/rad) of :func:`joint_pd_torques`, Franka's joint-impedance example.
DEFAULT_JOINT_STIFFNESS: NDArray[np.float64] = np.array(
    [600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0]
)
#: Joint damping (N m s/rad) of :func:`joint_pd_torques`.
DEFAULT_JOINT_DAMPING: NDArray[np.float64] = np.array([50.0, 50.0, 50.0, 50.0, 20.0, 20.0, 10.0])


def _vector(value: ArrayLike, size: int, name: str) -> NDArray[np.float64]:
    array = np.asarray(value, dtype=np.float64)
    if array.shape == ():
        array = np.full(size, float(array))
    if array.shape != (size,):
        raise ValueError(f"{name} has shape {array.shape}, expected ({size},)")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} contains non-finite values: {array}")
    return array


def clip_torques(tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """Clip arm torques (7,) to the Panda's limits (87 N m joints 1-4, 12 N m joints 5-7)."""
    return np.clip(tau, -panda.TORQUE_LIMITS, panda.TORQUE_LIMITS)


def joint_pd_torques(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    q_desired: ArrayLike,
    qd_desired: ArrayLike | None = None,
    qdd_desired: ArrayLike | None = None,
    *,
    stiffness: ArrayLike = DEFAULT_JOINT_STIFFNESS,
    damping: ArrayLike = DEFAULT_JOINT_DAMPING,
) -> NDArray[np.float64]:
    """Joint-space PD with gravity/Coriolis compensation, shape (7,) (N m).

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        The scene, with current dynamics (``qM``, ``qfrc_bias``).
    q_desired : array-like of shape (7,)
        Desired joint angles (rad).
    qd_desired, qdd_desired : array-like of shape (7,), optional
        Desired joint velocities (rad/s) and accelerations (rad/s^2); zero if omitted.
        The acceleration is fed forward through the arm's inertia.
    stiffness, damping : array-like of shape (7,) or float
        PD gains (N m/rad, N m s/rad).

    Returns
    -------
    ndarray of shape (7,)
        Arm torques clipped to the torque limits.
    """
    robot = PandaIndices.of(model)
    q_d = _vector(q_desired, 7, "q_desired")
    qd_d = np.zeros(7) if qd_desired is None else _vector(qd_desired, 7, "qd_desired")
    kp = _vector(stiffness, 7, "stiffness")
    kd = _vector(damping, 7, "damping")
    q = data.qpos[robot.arm_qpos]
    qd = data.qvel[robot.arm_dof]
    tau = kp * (q_d - q) + kd * (qd_d - qd) + data.qfrc_bias[robot.arm_dof]
    if qdd_desired is not None:
        tau = tau + _arm_inertia_times(model, data, robot, _vector(qdd_desired, 7, "qdd_desired"))
    return clip_torques(tau)


@dataclass(frozen=True)
class ImpedanceGains:
    """Gains of :func:`cartesian_impedance_torques`.

    Attributes
    ----------
    stiffness : ndarray of shape (6,)
        Translational (N/m) and rotational (N m/rad) stiffness along the axes of
        ``frame``: (x, y, z, rx, ry, rz).
    frame : ndarray of shape (3, 3)
        Rotation from the stiffness frame to the world; identity by default. For a
        low stiffness about a board normal ``n``, pick a frame whose z axis is ``n``.
    damping_ratio : float
        1.0 is critical damping along every stiffness axis.
    nullspace_stiffness : float
        Stiffness (N m/rad) of the posture spring in the null space.
    nullspace_posture : ndarray of shape (7,)
        Posture (rad) the null-space spring pulls towards.
    """

    stiffness: NDArray[np.float64] = field(
        default_factory=lambda: np.array([2000.0, 2000.0, 2000.0, 150.0, 150.0, 150.0])
    )
    frame: NDArray[np.float64] = field(default_factory=lambda: np.eye(3))
    damping_ratio: float = 1.0
    nullspace_stiffness: float = 10.0
    nullspace_posture: NDArray[np.float64] = field(default_factory=lambda: panda.HOME_QPOS.copy())

    def __post_init__(self) -> None:
        stiffness = _vector(self.stiffness, 6, "stiffness")
        if np.any(stiffness < 0):
            raise ValueError(f"stiffness must be >= 0, found {stiffness}")
        frame = np.asarray(self.frame, dtype=np.float64)
        if frame.shape != (3, 3) or not np.allclose(frame @ frame.T, np.eye(3), atol=1e-6):
            raise ValueError("frame must be a (3, 3) rotation matrix")
        if not self.damping_ratio >= 0:
            raise ValueError(f"damping_ratio must be >= 0, found {self.damping_ratio}")
        object.__setattr__(self, "stiffness", stiffness)
        object.__setattr__(self, "frame", frame)
        object.__setattr__(
            self, "nullspace_posture", _vector(self.nullspace_posture, 7, "nullspace_posture")
        )
        # Computed once: the controller runs at every physics step.
        object.__setattr__(self, "_world", self._rotated(stiffness))
        object.__setattr__(self, "_world_sqrt", self._rotated(np.sqrt(stiffness)))

    def _rotated(self, diagonal: NDArray[np.float64]) -> NDArray[np.float64]:
        rotation = self.frame
        matrix = np.zeros((6, 6))
        matrix[:3, :3] = rotation @ np.diag(diagonal[:3]) @ rotation.T
        matrix[3:, 3:] = rotation @ np.diag(diagonal[3:]) @ rotation.T
        return matrix

    def world_stiffness(self) -> NDArray[np.float64]:
        """Stiffness matrix (6, 6) in world coordinates."""
        return self._world.copy()  # type: ignore[attr-defined]

    def world_stiffness_sqrt(self) -> NDArray[np.float64]:
        """Symmetric square root (6, 6) of :meth:`world_stiffness`."""
        return self._world_sqrt.copy()  # type: ignore[attr-defined]


def _task_space_inertia(
    jacobian: NDArray[np.float64], mass_inv_jt: NDArray[np.float64], min_eig: float = 1e-6
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``Lambda = (J M^-1 J^T)^-1`` and ``Lambda^1/2`` from ``J`` (6, 7) and ``M^-1 J^T`` (7, 6).

    A floor on the eigenvalues of ``Lambda^-1`` keeps the inverse finite at kinematic
    singularities.
    """
    inv_lambda = jacobian @ mass_inv_jt
    eigenvalues, vectors = np.linalg.eigh(0.5 * (inv_lambda + inv_lambda.T))
    eigenvalues = np.maximum(eigenvalues, min_eig)
    lam = (vectors / eigenvalues) @ vectors.T
    lam_sqrt = (vectors / np.sqrt(eigenvalues)) @ vectors.T
    return lam, lam_sqrt


class _Workspace:
    """Per-model scratch arrays, so that the controller allocates nothing per step."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.jac = np.zeros((6, model.nv))
        self.minv_jt = np.zeros((6, model.nv))
        self.vector = np.zeros(model.nv)
        self.product = np.zeros(model.nv)


_WORKSPACES: weakref.WeakKeyDictionary[mujoco.MjModel, _Workspace] = weakref.WeakKeyDictionary()


def _workspace(model: mujoco.MjModel) -> _Workspace:
    workspace = _WORKSPACES.get(model)
    if workspace is None:
        workspace = _WORKSPACES[model] = _Workspace(model)
    return workspace


def _arm_jacobian_and_mobility(
    model: mujoco.MjModel, data: mujoco.MjData, robot: PandaIndices, site: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The site Jacobian on the arm (6, 7) and ``M^-1 J^T`` restricted to the arm (7, 6).

    ``M^-1`` comes from MuJoCo's factorisation of the whole tree (``mj_solveM``), so the
    fingers are free, as they are in the simulation.
    """
    ws = _workspace(model)
    mujoco.mj_jacSite(model, data, ws.jac[:3], ws.jac[3:], site)
    mujoco.mj_solveM(model, data, ws.minv_jt, ws.jac)
    dofs = robot.arm_dof
    return ws.jac[:, dofs].copy(), ws.minv_jt[:, dofs].T.copy()


def _arm_inertia_times(
    model: mujoco.MjModel, data: mujoco.MjData, robot: PandaIndices, qdd: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``(M qdd)`` on the arm joints for an acceleration of the arm joints only."""
    ws = _workspace(model)
    ws.vector[:] = 0.0
    ws.vector[robot.arm_dof] = qdd
    mujoco.mj_mulM(model, data, ws.product, ws.vector)
    return ws.product[robot.arm_dof].copy()


def cartesian_impedance_torques(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    pos_desired: ArrayLike,
    quat_desired: ArrayLike,
    vel_desired: ArrayLike | None = None,
    angvel_desired: ArrayLike | None = None,
    acc_desired: ArrayLike | None = None,
    *,
    gains: ImpedanceGains | None = None,
    site: int | None = None,
) -> NDArray[np.float64]:
    """Cartesian impedance control of a site's pose (the tcp by default), shape (7,) (N m).

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        The scene, with current kinematics and dynamics.
    pos_desired : array-like of shape (3,)
        Desired world position of the site (m).
    quat_desired : array-like of shape (4,)
        Desired world orientation (w, x, y, z).
    vel_desired, angvel_desired : array-like of shape (3,), optional
        Desired linear (m/s) and angular (rad/s) velocity; zero if omitted.
    acc_desired : array-like of shape (3,), optional
        Desired linear acceleration (m/s^2), fed forward through ``Lambda``.
    gains : ImpedanceGains, optional
        Stiffness, its frame, damping ratio and null-space posture.
    site : int, optional
        Controlled site id; the tcp by default.

    Returns
    -------
    ndarray of shape (7,)
        Arm torques clipped to the torque limits.
    """
    robot = PandaIndices.of(model)
    gains = ImpedanceGains() if gains is None else gains
    site_id = robot.tcp_site if site is None else int(site)
    p_d = _vector(pos_desired, 3, "pos_desired")
    q_d = _vector(quat_desired, 4, "quat_desired")
    norm = np.linalg.norm(q_d)
    if not norm > 0:
        raise ValueError("quat_desired must be a non-zero quaternion")
    twist_d = np.zeros(6)
    if vel_desired is not None:
        twist_d[:3] = _vector(vel_desired, 3, "vel_desired")
    if angvel_desired is not None:
        twist_d[3:] = _vector(angvel_desired, 3, "angvel_desired")
    acc_d = None if acc_desired is None else _vector(acc_desired, 3, "acc_desired")
    return impedance_torques_unchecked(
        model, data, robot, site_id, p_d, q_d / norm, twist_d, acc_d, gains
    )


class ImpedanceDynamics:
    """The configuration-dependent terms of the impedance law, refreshed on demand.

    ``J``, ``M^-1 J^T``, ``Lambda``, the damping matrix and the null-space projector
    change slowly with the configuration; :func:`~lfd_envs.tracking.track` may refresh
    them every few physics steps (``ControllerSettings.dynamics_period``) while the
    feedback on the measured pose and velocity is computed at every step.
    """

    def __init__(self) -> None:
        self.jac = np.zeros((6, 7))
        self.lam = np.zeros((6, 6))
        self.damping = np.zeros((6, 6))
        self.projector = np.eye(7)

    def refresh(
        self,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        robot: PandaIndices,
        site: int,
        gains: ImpedanceGains,
    ) -> None:
        """Recompute every term at the current state."""
        jac, mass_inv_jt = _arm_jacobian_and_mobility(model, data, robot, site)
        lam, lam_sqrt = _task_space_inertia(jac, mass_inv_jt)
        k_sqrt = gains._world_sqrt  # type: ignore[attr-defined]
        self.jac = jac
        self.lam = lam
        self.damping = gains.damping_ratio * (lam_sqrt @ k_sqrt + k_sqrt @ lam_sqrt)
        # Dynamically consistent null-space projector N^T = I - J^T (Lambda J M^-1).
        self.projector = np.eye(7) - jac.T @ (lam @ mass_inv_jt.T)

    def torques(
        self,
        data: mujoco.MjData,
        robot: PandaIndices,
        site: int,
        pos_desired: NDArray[np.float64],
        quat_desired: NDArray[np.float64],
        twist_desired: NDArray[np.float64],
        acc_desired: NDArray[np.float64] | None,
        gains: ImpedanceGains,
    ) -> NDArray[np.float64]:
        """The impedance torques with the stored terms and the measured state."""
        dofs = robot.arm_dof
        qd = data.qvel[dofs]
        quat = np.zeros(4)
        mujoco.mju_mat2Quat(quat, data.site_xmat[site])
        error = np.concatenate([pos_desired - data.site_xpos[site], quat_error(quat_desired, quat)])
        wrench = gains._world @ error + self.damping @ (twist_desired - self.jac @ qd)  # type: ignore[attr-defined]
        if acc_desired is not None:
            # The whole wrench Lambda (a_d, 0): the linear acceleration also needs a moment
            # wherever the task-space inertia couples translation and rotation.
            wrench += self.lam[:, :3] @ acc_desired
        q = data.qpos[robot.arm_qpos]
        k_null = gains.nullspace_stiffness
        tau_null = k_null * (gains.nullspace_posture - q) - 2.0 * np.sqrt(k_null) * qd
        tau = self.jac.T @ wrench + self.projector @ tau_null + data.qfrc_bias[dofs]
        return clip_torques(tau)


def impedance_torques_unchecked(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    robot: PandaIndices,
    site: int,
    pos_desired: NDArray[np.float64],
    quat_desired: NDArray[np.float64],
    twist_desired: NDArray[np.float64],
    acc_desired: NDArray[np.float64] | None,
    gains: ImpedanceGains,
) -> NDArray[np.float64]:
    """:func:`cartesian_impedance_torques` without input checks, every term fresh.

    ``quat_desired`` must be a unit quaternion and ``twist_desired`` the stacked (6,)
    linear and angular velocity.
    """
    dynamics = ImpedanceDynamics()
    dynamics.refresh(model, data, robot, site, gains)
    return dynamics.torques(
        data, robot, site, pos_desired, quat_desired, twist_desired, acc_desired, gains
    )


class IKResult(NamedTuple):
    """Outcome of :func:`solve_ik`."""

    qpos: NDArray[np.float64]
    success: bool
    position_error: float
    orientation_error: float
    iterations: int


def solve_ik(
    model: mujoco.MjModel,
    pos: ArrayLike,
    quat: ArrayLike | None = None,
    *,
    q_init: ArrayLike | None = None,
    site: int | None = None,
    data: mujoco.MjData | None = None,
    damping: float = 1e-3,
    posture_gain: float = 0.05,
    tol_pos: float = 1e-5,
    tol_rot: float = 1e-4,
    max_iterations: int = 500,
) -> IKResult:
    """Joint angles that put a site (the tcp by default) at a world pose.

    Damped least squares ``dq = J^T (J J^T + damping^2 I)^-1 e`` with a small pull
    towards ``q_init`` in the null space, clamped to the joint limits. The search runs
    on a scratch ``MjData``; the caller's state is not modified.

    Parameters
    ----------
    model : mujoco.MjModel
        A scene containing the Panda.
    pos : array-like of shape (3,)
        Target world position (m).
    quat : array-like of shape (4,), optional
        Target world orientation (w, x, y, z); position only when omitted.
    q_init : array-like of shape (7,), optional
        Initial guess and null-space posture; :data:`~lfd_envs.robot.HOME_QPOS` by default.
    site : int, optional
        Site id; the tcp by default.
    data : mujoco.MjData, optional
        State the rest of the scene (e.g. the base pose) is read from; copied.
    damping, posture_gain, tol_pos, tol_rot, max_iterations
        Solver settings (tolerances in m and rad).

    Returns
    -------
    IKResult
        ``qpos`` (7,), whether both tolerances were met, residual errors and iterations.
    """
    robot = PandaIndices.of(model)
    site_id = robot.tcp_site if site is None else int(site)
    target = _vector(pos, 3, "pos")
    target_quat = None if quat is None else _vector(quat, 4, "quat")
    if target_quat is not None:
        target_quat = target_quat / np.linalg.norm(target_quat)
    q0 = panda.HOME_QPOS.copy() if q_init is None else _vector(q_init, 7, "q_init")
    scratch = mujoco.MjData(model)
    if data is not None:
        scratch.qpos[:] = data.qpos
        scratch.mocap_pos[:] = data.mocap_pos
        scratch.mocap_quat[:] = data.mocap_quat
    lower, upper = panda.JOINT_LIMITS[:, 0], panda.JOINT_LIMITS[:, 1]
    q = np.clip(q0, lower, upper)
    rows = 3 if target_quat is None else 6
    pos_err = rot_err = np.inf
    iteration = 0
    for iteration in range(1, max_iterations + 1):  # noqa: B007 - reported below
        scratch.qpos[robot.arm_qpos] = q
        mujoco.mj_kinematics(model, scratch)
        mujoco.mj_comPos(model, scratch)
        error = np.zeros(rows)
        error[:3] = target - scratch.site_xpos[site_id]
        pos_err = float(np.linalg.norm(error[:3]))
        rot_err = 0.0
        if target_quat is not None:
            current = np.zeros(4)
            mujoco.mju_mat2Quat(current, scratch.site_xmat[site_id])
            error[3:] = quat_error(target_quat, current)
            rot_err = float(np.linalg.norm(error[3:]))
        if pos_err < tol_pos and rot_err < tol_rot:
            break
        jac = arm_jacobian(model, scratch, site_id, robot.arm_dof)[:rows]
        jjt = jac @ jac.T + damping**2 * np.eye(rows)
        step = jac.T @ np.linalg.solve(jjt, error)
        jac_pinv = jac.T @ np.linalg.inv(jjt)
        step += posture_gain * (np.eye(7) - jac_pinv @ jac) @ (q0 - q)
        # Limit the step so that the linearisation stays valid far from the target.
        largest = np.max(np.abs(step))
        if largest > 0.2:
            step *= 0.2 / largest
        q = np.clip(q + step, lower, upper)
    success = bool(pos_err < tol_pos and rot_err < tol_rot)
    return IKResult(q, success, pos_err, rot_err, iteration)


def straight_down_quat(yaw: float = 0.0) -> NDArray[np.float64]:
    """Tcp orientation (w, x, y, z) with the tool z axis pointing down, turned by ``yaw`` (rad).

    At ``yaw = 0`` this is the tcp orientation of :data:`~lfd_envs.robot.HOME_QPOS`.
    """
    # R = Rz(yaw) Rx(pi): in the home pose the hand's -45 deg offset and q7 = pi/4 cancel.
    quat_home = np.array([0.0, 1.0, 0.0, 0.0])
    quat_yaw = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, quat_yaw, quat_home)
    return out
