"""Damped-least-squares inverse kinematics of the Panda, used to put the robot at a start pose."""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.physics import PandaIndices, arm_jacobian
from lfd_envs.robot import panda
from lfd_envs.rotations import quat_error
from lfd_envs.validation import check_vector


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
    target = check_vector(pos, 3, name="pos", broadcast_scalar=True)
    target_quat = (
        None if quat is None else check_vector(quat, 4, name="quat", broadcast_scalar=True)
    )
    if target_quat is not None:
        target_quat = target_quat / np.linalg.norm(target_quat)
    q0 = (
        panda.HOME_QPOS.copy()
        if q_init is None
        else check_vector(q_init, 7, name="q_init", broadcast_scalar=True)
    )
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
