"""Cartesian impedance control of the Panda's tcp pose, as on the torque-controlled Panda.

``tau = J^T (K e + D (v_d - v) + Lambda a_d) + N (k0 (q0 - q) - d0 qd) + b(q, qd)``
(thesis chapter 3) with a per-axis stiffness expressed in a chosen frame, a damping
designed for the requested damping ratio from the task-space inertia ``Lambda`` (the
factorisation design of Albu-Schaeffer et al., 2003: ``D = zeta (Lambda^1/2 K^1/2 +
K^1/2 Lambda^1/2)``, which is critical damping per axis for ``zeta = 1``), and a null-space
posture spring of stiffness ``k0`` and damping ``d0 = 2 sqrt(k0)`` projected with the
kinematic projector ``N = I - J^+ J`` (as in Franka's ``cartesian_impedance_example_controller``;
symmetric, so that MuJoCo's actuators can realise it). The term ``-Lambda Jdot qd`` is
neglected, as in Franka's own examples. Torques are clipped to the Panda's limits.

Two realisations of the one law:

* :class:`ImpedanceActuators` runs it in MuJoCo's C, on a model built with
  ``make_panda_spec(impedance=True)``: at every refresh (every few physics steps) the
  configuration-dependent terms are factorised into the joint coefficients of 13 fixed
  tendons (``K^1/2 R^T J``, ``L^T J`` with ``D = L L^T``, the null-space direction) whose
  actuators apply ``J^T K (e - J dq)``, ``J^T D (v_d - J qd)`` and the null-space spring at
  every physics step from the measured ``q`` and ``qd``; the pose error is linearised
  about the refresh state (``e(q) = e_r - J (q - q_r)``), the set-point ramps linearly over
  the refresh period (actuator activations), gravity is compensated by MuJoCo
  (``gravcomp``) and Coriolis and payload forces and ``J^T Lambda a_d`` are held from the
  refresh. :func:`~lfd_envs.control.tracking.track` uses it whenever the model has the
  actuators.
* :class:`ImpedanceDynamics` evaluates it in Python at every physics step (torques written
  to plain torque motors; ``data.ctrl`` of the arm = torque), for models without them.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import lapack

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
        # K^1/2 R^T (block-diagonal): its product with J gives the stiffness tendons.
        root = np.zeros((6, 6))
        root[:3, :3] = np.sqrt(stiffness[:3])[:, None] * frame.T
        root[3:, 3:] = np.sqrt(stiffness[3:])[:, None] * frame.T
        object.__setattr__(self, "_root", root)
        # zeta K^1/2 and the null-space actuator's terms: what every refresh folds in.
        damping_root = self.damping_ratio * self._world_sqrt  # type: ignore[attr-defined]
        object.__setattr__(self, "_damping_root", damping_root)
        k_null = self.nullspace_stiffness
        object.__setattr__(self, "_null_bias", np.array([-k_null, -2.0 * np.sqrt(k_null)]))
        object.__setattr__(self, "_null_target", k_null * self.nullspace_posture)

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
    jacobian: NDArray[np.float64],
    mass_inv_jt: NDArray[np.float64],
    min_eig: float = 1e-6,
    *,
    out: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``Lambda = (J M^-1 J^T)^-1`` and ``Lambda^1/2`` from ``J`` (6, 7) and ``M^-1 J^T`` (7, 6).

    One eigen-decomposition ``J M^-1 J^T = V diag(w) V^T`` gives both: with
    ``S = V diag(w)^-1/2``, ``Lambda = S S^T`` and ``Lambda^1/2 = S V^T``. A floor on the
    eigenvalues ``w`` keeps the inverse finite at kinematic singularities. LAPACK is
    called directly (``dsyevd``, on one triangle): at 6 x 6 numpy's wrappers cost more
    than the decomposition, and this runs at every refresh of the law. ``out``: two
    C-contiguous (6, 6) arrays to write ``Lambda`` and ``Lambda^1/2`` into (returned).
    """
    lam, lam_sqrt = (np.empty((6, 6)), np.empty((6, 6))) if out is None else out
    np.dot(jacobian, mass_inv_jt, out=lam)
    eigenvalues, vectors, info = lapack.dsyevd(lam)
    if info != 0:
        raise np.linalg.LinAlgError(f"dsyevd failed on J M^-1 J^T (info {info})")
    np.maximum(eigenvalues, min_eig, out=eigenvalues)
    scaled = vectors / np.sqrt(eigenvalues, out=eigenvalues)  # S = V w^-1/2
    np.dot(scaled, scaled.T, out=lam)
    np.dot(scaled, vectors.T, out=lam_sqrt)
    return lam, lam_sqrt


def impedance_damping(
    lam_sqrt: NDArray[np.float64],
    k_sqrt: NDArray[np.float64],
    ratio: float,
    *,
    out: NDArray[np.float64] | None = None,
) -> NDArray[np.float64]:
    """The damping of the impedance law: ``D = zeta (Lambda^1/2 K^1/2 + K^1/2 Lambda^1/2)``.

    For a task-space inertia ``Lambda`` and a stiffness ``K`` that share their axes, the
    closed loop ``Lambda x'' + D x' + K x = 0`` has damping ratio ``zeta`` along each
    (``D = 2 zeta sqrt(k m)`` per axis); shape (6, 6) like its inputs, which are
    symmetric: ``K^1/2 Lambda^1/2`` is the transpose of ``X = Lambda^1/2 K^1/2``, and
    ``D = zeta (X + X^T)`` costs one product. ``out``: a (6, 6) array to write ``D`` into.
    """
    cross = lam_sqrt @ k_sqrt
    if ratio != 1.0:
        cross *= ratio
    return np.add(cross, cross.T, out=out)


def _factor(matrix: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(F, s)`` with ``matrix = F^T diag(s) F`` for a symmetric (6, 6) matrix.

    Cholesky (``F = L^T``, ``s = 1``) when it is positive definite, else the
    eigen-decomposition (``F = |w|^1/2 V^T``, ``s = sign(w)``).
    """
    lower, info = lapack.dpotrf(matrix, lower=1, clean=1)
    if info == 0:
        return lower.T, _ONES6
    values, vectors, info = lapack.dsyevd(0.5 * (matrix + matrix.T))
    if info != 0:
        raise np.linalg.LinAlgError(f"dsyevd failed on the damping matrix (info {info})")
    return np.sqrt(np.abs(values))[:, None] * vectors.T, np.sign(values)


def _null_direction(jacobian: NDArray[np.float64]) -> NDArray[np.float64]:
    """A unit vector (7,) spanning the null space of a (6, 7) Jacobian.

    The last column of ``Q`` in the QR decomposition ``J^T = Q R`` (``Q`` of shape
    (7, 7)): orthogonal to the six columns of ``J^T``, so ``J n = 0`` whatever the rank
    (at a singularity, one direction of the larger null space). Householder QR
    (``dgeqrf``, ``dorgqr``) costs half the SVD it replaces; the sign is arbitrary, as
    the SVD's was (the law uses ``n n^T``).
    """
    reflectors, tau, _, info = lapack.dgeqrf(jacobian.T)
    if info != 0:
        raise np.linalg.LinAlgError(f"dgeqrf failed on the Jacobian (info {info})")
    square = np.empty((7, 7), order="F")
    square[:, :6] = reflectors
    q, _, info = lapack.dorgqr(square, tau, overwrite_a=1)
    if info != 0:
        raise np.linalg.LinAlgError(f"dorgqr failed on the Jacobian's QR (info {info})")
    direction = q[:, 6]
    # Householder QR does not stop at a NaN (whose reflectors spread it to the last
    # column): an unstable simulation must not pass silently.
    if not math.isfinite(direction @ direction):
        raise np.linalg.LinAlgError(
            "the Jacobian's null direction is not finite: the Jacobian has NaN entries "
            "(an unstable simulation?)"
        )
    return direction


class _Terms:
    """The configuration terms of one refresh of the law, in arrays made once.

    ``lam`` (``Lambda``), ``lam_sqrt`` (``Lambda^1/2``), ``damping`` (``D``, Albu-Schaeffer's
    design) and ``null`` (the unit null direction of ``J``) are overwritten by every
    :meth:`update`; both realisations of the law read them.
    """

    def __init__(self) -> None:
        self.lam = np.zeros((6, 6))
        self.lam_sqrt = np.zeros((6, 6))
        self.damping = np.zeros((6, 6))
        self.null = np.zeros(7)
        self._out = (self.lam, self.lam_sqrt)

    def update(
        self,
        jacobian: NDArray[np.float64],
        mass_inv_jt: NDArray[np.float64],
        gains: ImpedanceGains,
    ) -> None:
        """Recompute every term from ``J`` (6, 7) and ``M^-1 J^T`` (7, 6)."""
        _task_space_inertia(jacobian, mass_inv_jt, out=self._out)
        damping_root = gains._damping_root  # type: ignore[attr-defined]
        impedance_damping(self.lam_sqrt, damping_root, 1.0, out=self.damping)  # zeta folded in
        self.null[:] = _null_direction(jacobian)


def nullspace_projector(jacobian: NDArray[np.float64]) -> NDArray[np.float64]:
    """The kinematic null-space projector ``I - J^+ J = n n^T`` (7, 7) of a (6, 7) Jacobian.

    ``n`` is the unit null vector (:func:`_null_direction`): for the Panda's full-rank
    Jacobian the null space is one direction, and this is the projector the tendon
    realisation applies (at a singularity both keep the one direction of the smallest
    singular value).
    """
    direction = _null_direction(jacobian)
    return np.outer(direction, direction)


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
    # Every term fresh: the stored terms of a new ImpedanceDynamics, refreshed here.
    dynamics = ImpedanceDynamics()
    dynamics.refresh(model, data, robot, site_id, gains)
    return dynamics.torques(data, robot, site_id, p_d, q_d / norm, twist_d, acc_d, gains).copy()


_EYE7 = np.eye(7)
_ONES6 = np.ones(6)
_MINUS_ONES6 = -_ONES6


class ImpedanceDynamics:
    """The configuration-dependent terms of the impedance law, refreshed on demand.

    ``J``, ``M^-1 J^T``, ``Lambda``, the damping matrix and the null-space projector
    change slowly with the configuration; :func:`~lfd_envs.control.tracking.track` may
    refresh them every few physics steps (``ControllerSettings.dynamics_period``) while the
    feedback on the measured pose and velocity is computed at every step. At a refresh the
    whole law is folded into one matrix, ``tau = W x + c + b(q, qd)`` with
    ``x = [e, v_d, a_d, qd, q]`` (pose error, desired twist and linear acceleration, joint
    velocities and angles), so that a physics step costs one product of a (7, 29) matrix:
    ``W = [J^T K, J^T D, J^T Lambda_(:, :3), -(J^T D J + 2 sqrt(k0) N), -k0 N]`` and
    ``c = k0 N q0`` for the null-space spring of stiffness ``k0`` toward ``q0``. The
    eigen-decomposition of ``Lambda^-1`` (for ``Lambda`` and ``Lambda^1/2`` at once) runs at
    the refresh rate only.
    """

    def __init__(self) -> None:
        self._terms = _Terms()
        self.jac = np.zeros((6, 7))
        self.lam = self._terms.lam
        self.damping = self._terms.damping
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
        terms = self._terms
        terms.update(jac, mass_inv_jt, gains)
        lam = terms.lam
        self.jac = jac
        self.projector = np.outer(terms.null, terms.null)
        k_null = gains.nullspace_stiffness
        jt = jac.T
        jt_damping = jt @ terms.damping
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
        _pose_error(data, site, pos_desired, quat_desired, x[0:6], self._quat, self._local)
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


def _pose_error(
    data: mujoco.MjData,
    site: int,
    pos_desired: NDArray[np.float64],
    quat_desired: NDArray[np.float64],
    out: NDArray[np.float64],
    quat: NDArray[np.float64],
    local: NDArray[np.float64],
) -> None:
    """Position and orientation error (6,) of ``site`` toward the desired pose, into ``out``.

    The orientation error is the rotation vector, in the world frame, that turns the
    site's attitude into the desired one. MuJoCo's vector functions write into ``out``
    (and the scratch ``quat`` (4,), ``local`` (3,)): nothing is allocated.
    """
    mujoco.mju_sub3(out[0:3], pos_desired, data.site_xpos[site])
    xmat = data.site_xmat[site]
    mujoco.mju_mat2Quat(quat, xmat)
    mujoco.mju_subQuat(local, quat_desired, quat)
    mujoco.mju_mulMatVec3(out[3:6], xmat, local)


class ImpedanceActuators:
    """The impedance law in MuJoCo's C: actuators on fixed tendons, refreshed on demand.

    For a model built with ``make_panda_spec(impedance=True)``; :func:`impedance_actuators`
    gives the one instance of a ``(model, data)`` pair. :meth:`refresh` (after
    ``mj_step1`` of the refresh step, so that kinematics, ``M`` and the bias forces belong
    to the current state) writes, for the law about the refresh state ``q_r``:

    * the stiffness tendons' coefficients ``B = K^1/2 R^T J`` (so ``B^T B = J^T K J``) and
      activations ``act = K^1/2 R^T e_r + B q_r``, ramping (``ctrl`` = slope) to the value of
      the set-point at the end of the period: the actuators apply
      ``B^T (act - B q) = J^T K (e_r(t) - J (q - q_r))``;
    * the damping tendons' coefficients ``C = L^T J`` with ``D = L L^T`` (Cholesky; an
      eigen-decomposition with signed actuators if ``D`` is not positive definite) and
      ``ctrl = L^T v_d``: ``C^T (ctrl - C qd) = J^T D (v_d - J qd)``;
    * the null-space tendon along the unit null vector ``n`` of ``J`` (``N = n n^T``):
      ``n (k0 n.q0 - k0 n.q - d0 n.qd)``;
    * the arm motors' ``ctrl = J^T Lambda_(:, :3) a_d + (qfrc_bias - qfrc_gravcomp)``: the
      desired acceleration's feed-forward plus Coriolis and the weight of any payload the
      robot's ``gravcomp`` does not cover, held over the period.

    Then the tendons' lengths, moments and velocities are recomputed, so that the rest of
    the step (``mj_step2``) and the following ``mj_step`` calls apply the new law. The
    joints' ``actuatorfrcrange`` clips the sum of every arm torque (gravity included), as
    :class:`ImpedanceDynamics` clips its torques. The model's tendon coefficients are
    written in place: one model per simulation (not shared by threads). Every array is a
    view into the model or the data, made once: a refresh allocates little.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        robot = PandaIndices.of(model)
        if robot.impedance_actuators is None or robot.impedance_wrap is None:
            raise ValueError(
                "the model has no impedance actuators: build it with "
                "make_panda_spec(impedance=True)"
            )
        assert robot.impedance_act is not None
        self.model, self.data, self.robot = model, data, robot
        acts, wrap = _span(robot.impedance_actuators), _span(robot.impedance_wrap.ravel())
        arm_q, arm_v, arm_u = (
            _span(robot.arm_qpos),
            _span(robot.arm_dof),
            _span(robot.arm_actuators),
        )
        self._wrap = model.wrap_prm[wrap].reshape(13, 7)
        self._bias = model.actuator_biasprm[acts]
        self._act = data.act[_span(robot.impedance_act)]
        self._ctrl = data.ctrl[acts]
        self._actuator_velocity = data.actuator_velocity[acts]
        self._arm_ctrl = data.ctrl[arm_u]
        self._q, self._qd = data.qpos[arm_q], data.qvel[arm_v]
        self._qfrc_bias, self._gravcomp = data.qfrc_bias[arm_v], data.qfrc_gravcomp[arm_v]
        self._ctrl_stiffness, self._ctrl_damping = self._ctrl[0:6], self._ctrl[6:12]
        self._damping_bias, self._null_bias = self._bias[6:12, 2], self._bias[12, 1:3]
        self._stiffness_rows, self._damping_rows = self._wrap[0:6], self._wrap[6:12]
        self._jac_full = np.zeros((6, model.nv))
        self._jac_parts = self._jac_full[:3], self._jac_full[3:]
        self._minv_full = np.zeros((6, model.nv))
        self._minv_jt = self._minv_full[:, arm_v].T
        self._terms = _Terms()
        #: The law's terms of the last refresh (views, overwritten by the next one).
        self.jac = self._jac_full[:, arm_v]
        self.lam = self._terms.lam
        self.damping = self._terms.damping
        self._jac_t = self.jac.T
        self._lam_linear = self.lam[:, :3]
        self._error = np.zeros((2, 6))
        self._vector = np.zeros(6)
        self._wrench = np.zeros(6)
        self._torque = np.zeros(7)
        self._quat = np.zeros(4)
        self._local = np.zeros(3)

    def refresh(
        self,
        site: int,
        gains: ImpedanceGains,
        start: tuple[NDArray[np.float64], NDArray[np.float64]],
        end: tuple[NDArray[np.float64], NDArray[np.float64]],
        twist_desired: NDArray[np.float64],
        acc_desired: NDArray[np.float64] | None,
        duration: float,
    ) -> None:
        """Write the law about the current state for the next ``duration`` seconds.

        ``start`` and ``end`` are the desired (position, unit quaternion) at the start and
        the end of the period; ``twist_desired`` (6,) and ``acc_desired`` (3,) hold over it.
        """
        model, data = self.model, self.data
        mujoco.mj_jacSite(model, data, *self._jac_parts, site)
        mujoco.mj_solveM(model, data, self._minv_full, self._jac_full)
        jac, terms, root = self.jac, self._terms, gains._root  # type: ignore[attr-defined]
        terms.update(jac, self._minv_jt, gains)
        factor, sign = _factor(terms.damping)
        wrap = self._wrap
        np.dot(root, jac, out=self._stiffness_rows)
        np.dot(factor, jac, out=self._damping_rows)
        wrap[12] = terms.null
        self._damping_bias[:] = _MINUS_ONES6 if sign is _ONES6 else -sign
        self._null_bias[:] = gains._null_bias  # type: ignore[attr-defined]
        # The stiffness set-point K^1/2 R^T e(t) about the refresh state, ramping from
        # e_r(start) to e_r(end): act = K^1/2 R^T (e_r(start) + J q_r), ctrl = its slope.
        error, vector = self._error, self._vector
        _pose_error(data, site, start[0], start[1], error[0], self._quat, self._local)
        _pose_error(data, site, end[0], end[1], error[1], self._quat, self._local)
        np.dot(jac, self._q, out=vector)
        vector += error[0]
        np.dot(root, vector, out=self._act)
        np.subtract(error[1], error[0], out=vector)
        vector /= duration
        np.dot(root, vector, out=self._ctrl_stiffness)
        ctrl_damping = self._ctrl_damping
        np.dot(factor, twist_desired, out=ctrl_damping)
        if sign is not _ONES6:
            ctrl_damping *= sign
        self._ctrl[12] = terms.null @ gains._null_target  # type: ignore[attr-defined]
        feedforward = self._arm_ctrl
        np.subtract(self._qfrc_bias, self._gravcomp, out=feedforward)
        if acc_desired is not None:
            np.dot(self._lam_linear, acc_desired, out=self._wrench)
            feedforward += np.dot(self._jac_t, self._wrench, out=self._torque)
        # mj_step1 computed the tendons with the old coefficients: recompute what
        # mj_step2 reads (lengths, moments, velocities of the actuators).
        mujoco.mj_tendon(model, data)
        mujoco.mj_transmission(model, data)
        np.dot(wrap, self._qd, out=self._actuator_velocity)

    def hold(self) -> None:
        """Stop the set-point ramp: the law keeps the last set-point until the next refresh."""
        self._ctrl[0:6] = 0.0


_ACTUATORS: weakref.WeakKeyDictionary[mujoco.MjData, ImpedanceActuators] = (
    weakref.WeakKeyDictionary()
)


def release_impedance(model: mujoco.MjModel) -> None:
    """Zero the impedance tendons' coefficients: no force from them until the next refresh.

    Used at a reset and wherever the arm is held by other means; nothing happens for a
    model without the tendons.
    """
    robot = PandaIndices.of(model)
    if robot.impedance_wrap is not None:
        model.wrap_prm[robot.impedance_wrap] = 0.0


def _span(indices: NDArray[np.intp]) -> slice:
    """Contiguous indices as a slice (views, not copies); the impedance parts are contiguous."""
    if indices.size == 0 or not np.all(np.diff(indices) == 1):
        raise ValueError(f"expected contiguous indices, found {indices}")
    return slice(int(indices[0]), int(indices[-1]) + 1)


def impedance_actuators(model: mujoco.MjModel, data: mujoco.MjData) -> ImpedanceActuators:
    """The :class:`ImpedanceActuators` of ``(model, data)`` (made on first use, cached)."""
    law = _ACTUATORS.get(data)
    if law is None or law.model is not model:
        law = _ACTUATORS[data] = ImpedanceActuators(model, data)
    return law
