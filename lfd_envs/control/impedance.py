"""Cartesian impedance control of the Panda's tcp pose, as on the torque-controlled Panda.

``tau = J^T (K e + D (v_d - v) + Lambda a_d) + N^T tau_null + b(q, qd)`` (thesis chapter 3)
with a per-axis stiffness expressed in a chosen frame, a damping designed for the
requested damping ratio from the task-space inertia ``Lambda`` (the factorisation design
of Albu-Schaeffer et al., 2003: ``D = zeta (Lambda^1/2 K^1/2 + K^1/2 Lambda^1/2)``, which is
critical damping per axis for ``zeta = 1``), and a null-space posture spring projected
with the dynamically consistent projector. The term ``-Lambda Jdot qd`` is neglected, as
in Franka's own examples. Torques are clipped to the Panda's limits; ``data.ctrl`` is not
written.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.control.scratch import scratch
from lfd_envs.physics import PandaIndices
from lfd_envs.robot import panda
from lfd_envs.validation import check_vector

_LOWER_TORQUES = -panda.TORQUE_LIMITS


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
        stiffness = check_vector(self.stiffness, 6, name="stiffness", broadcast_scalar=True)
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
            self,
            "nullspace_posture",
            check_vector(
                self.nullspace_posture, 7, name="nullspace_posture", broadcast_scalar=True
            ),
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


def _arm_jacobian_and_mobility(
    model: mujoco.MjModel, data: mujoco.MjData, robot: PandaIndices, site: int
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The site Jacobian on the arm (6, 7) and ``M^-1 J^T`` restricted to the arm (7, 6).

    ``M^-1`` comes from MuJoCo's factorisation of the whole tree (``mj_solveM``), so the
    fingers are free, as they are in the simulation.
    """
    ws = scratch(model)
    mujoco.mj_jacSite(model, data, ws.jac[:3], ws.jac[3:], site)
    mujoco.mj_solveM(model, data, ws.minv_jt, ws.jac)
    dofs = robot.arm_dof
    return ws.jac[:, dofs].copy(), ws.minv_jt[:, dofs].T.copy()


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
    p_d = check_vector(pos_desired, 3, name="pos_desired", broadcast_scalar=True)
    q_d = check_vector(quat_desired, 4, name="quat_desired", broadcast_scalar=True)
    norm = np.linalg.norm(q_d)
    if not norm > 0:
        raise ValueError("quat_desired must be a non-zero quaternion")
    twist_d = np.zeros(6)
    if vel_desired is not None:
        twist_d[:3] = check_vector(vel_desired, 3, name="vel_desired", broadcast_scalar=True)
    if angvel_desired is not None:
        twist_d[3:] = check_vector(angvel_desired, 3, name="angvel_desired", broadcast_scalar=True)
    acc_d = (
        None
        if acc_desired is None
        else check_vector(acc_desired, 3, name="acc_desired", broadcast_scalar=True)
    )
    return impedance_torques_unchecked(
        model, data, robot, site_id, p_d, q_d / norm, twist_d, acc_d, gains
    )


_EYE7 = np.eye(7)


class ImpedanceDynamics:
    """The configuration-dependent terms of the impedance law, refreshed on demand.

    ``J``, ``M^-1 J^T``, ``Lambda``, the damping matrix and the null-space projector
    change slowly with the configuration; :func:`~lfd_envs.control.tracking.track` may
    refresh them every few physics steps (``ControllerSettings.dynamics_period``) while the
    feedback on the measured pose and velocity is computed at every step. At a refresh the
    whole law is folded into one matrix, ``tau = W x + c + b(q, qd)`` with
    ``x = [e, v_d, a_d, qd, q]`` (pose error, desired twist and linear acceleration, joint
    velocities and angles), so that a physics step costs one product of a (7, 29) matrix:
    ``W = [J^T K, J^T D, J^T Lambda_(:, :3), -(J^T D J + 2 sqrt(k0) N^T), -k0 N^T]`` and
    ``c = k0 N^T q0`` for the null-space spring of stiffness ``k0`` toward ``q0``. The
    eigen-decomposition of ``Lambda^-1`` (for ``Lambda`` and ``Lambda^1/2`` at once) runs at
    the refresh rate only.
    """

    def __init__(self) -> None:
        self.jac = np.zeros((6, 7))
        self.lam = np.zeros((6, 6))
        self.damping = np.zeros((6, 6))
        self.projector = np.eye(7)
        self._law = np.zeros((7, 29))
        self._offset = np.zeros(7)
        self._x = np.zeros(29)
        self._tau = np.zeros(7)
        self._quat = np.zeros(4)
        self._local = np.zeros(3)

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
        self.projector = _EYE7 - jac.T @ (lam @ mass_inv_jt.T)
        k_null = gains.nullspace_stiffness
        jt = jac.T
        jt_damping = jt @ self.damping
        law = self._law
        law[:, 0:6] = jt @ gains._world  # type: ignore[attr-defined]
        law[:, 6:12] = jt_damping
        # The whole wrench Lambda (a_d, 0): the linear acceleration also needs a moment
        # wherever the task-space inertia couples translation and rotation.
        law[:, 12:15] = jt @ lam[:, :3]
        law[:, 15:22] = -(jt_damping @ jac + 2.0 * np.sqrt(k_null) * self.projector)
        law[:, 22:29] = -k_null * self.projector
        self._offset = k_null * (self.projector @ gains.nullspace_posture)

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
        """The impedance torques with the stored terms and the measured state.

        ``gains`` must be those of the last :meth:`refresh` (they are folded in there).
        Returns this object's buffer (7,), overwritten by the next call: no allocation at
        every physics step.
        """
        x = self._x
        x[0:3] = pos_desired - data.site_xpos[site]
        # Orientation error: the rotation vector, world frame, from the desired attitude.
        xmat = data.site_xmat[site]
        mujoco.mju_mat2Quat(self._quat, xmat)
        mujoco.mju_subQuat(self._local, quat_desired, self._quat)
        x[3:6] = xmat.reshape(3, 3) @ self._local
        x[6:12] = twist_desired
        if acc_desired is None:
            x[12:15] = 0.0
        else:
            x[12:15] = acc_desired
        dofs = robot.arm_dof
        x[15:22] = data.qvel[dofs]
        x[22:29] = data.qpos[robot.arm_qpos]
        tau = self._tau
        np.dot(self._law, x, out=tau)
        tau += self._offset
        tau += data.qfrc_bias[dofs]
        np.maximum(tau, _LOWER_TORQUES, out=tau)
        np.minimum(tau, panda.TORQUE_LIMITS, out=tau)
        return tau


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
    ).copy()
