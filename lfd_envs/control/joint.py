"""Joint-space PD control of the Panda with gravity/Coriolis compensation.

``tau = M qdd_d + K (q_d - q) + D (qd_d - qd) + b(q, qd)``, clipped to the Panda's torque
limits, with an optional inertial feed-forward of the desired acceleration. Controllers
are functions of the MuJoCo ``model`` and ``data`` (current kinematics and dynamics, i.e.
after ``mj_forward`` or ``mj_step1``) and return the 7 arm torques (N m) without writing
``data.ctrl``: the caller decides when torques are applied.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.control.scratch import scratch
from lfd_envs.physics import PandaIndices
from lfd_envs.robot import panda
from lfd_envs.validation import check_vector

#: Joint stiffness (N m/rad) of :func:`joint_pd_torques`, Franka's joint-impedance example.
DEFAULT_JOINT_STIFFNESS: NDArray[np.float64] = np.array(
    [600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0]
)
#: Joint damping (N m s/rad) of :func:`joint_pd_torques`.
DEFAULT_JOINT_DAMPING: NDArray[np.float64] = np.array([50.0, 50.0, 50.0, 50.0, 20.0, 20.0, 10.0])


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
    q_d = check_vector(q_desired, 7, name="q_desired", broadcast_scalar=True)
    qd_d = (
        np.zeros(7)
        if qd_desired is None
        else check_vector(qd_desired, 7, name="qd_desired", broadcast_scalar=True)
    )
    kp = check_vector(stiffness, 7, name="stiffness", broadcast_scalar=True)
    kd = check_vector(damping, 7, name="damping", broadcast_scalar=True)
    q = data.qpos[robot.arm_qpos]
    qd = data.qvel[robot.arm_dof]
    tau = kp * (q_d - q) + kd * (qd_d - qd) + data.qfrc_bias[robot.arm_dof]
    if qdd_desired is not None:
        tau = tau + arm_inertia_times(
            model,
            data,
            robot,
            check_vector(qdd_desired, 7, name="qdd_desired", broadcast_scalar=True),
        )
    return clip_torques(tau)


def arm_inertia_times(
    model: mujoco.MjModel, data: mujoco.MjData, robot: PandaIndices, qdd: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``(M qdd)`` on the arm joints for an acceleration of the arm joints only."""
    ws = scratch(model)
    ws.vector[:] = 0.0
    ws.vector[robot.arm_dof] = qdd
    mujoco.mj_mulM(model, data, ws.product, ws.vector)
    return ws.product[robot.arm_dof].copy()
