"""Rotations: quaternions (w, x, y, z), rotation matrices and Euler angles, in one place.

Functions on the controllers' hot path (called at every physics step) use MuJoCo's own
``mju_*`` quaternion routines; the others use :class:`scipy.spatial.transform.Rotation`,
so that no rotation maths of our own has to be trusted. Quaternions follow MuJoCo's
(w, x, y, z) order; scipy's (x, y, z, w) is converted at the boundary.
"""

from __future__ import annotations

import warnings

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial.transform import Rotation


# -------------------------------------------------------------- hot path (mju_*)
def quat_error(quat_desired: NDArray[np.float64], quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation vector ``r`` (world frame, rad) with ``R_desired = exp([r]) R``.

    Parameters
    ----------
    quat_desired, quat : array-like of shape (4,)
        Unit quaternions (w, x, y, z).

    Returns
    -------
    ndarray of shape (3,)
        Axis times angle, the angle in [0, pi].
    """
    local = np.zeros(3)
    mujoco.mju_subQuat(local, np.asarray(quat_desired, float), np.asarray(quat, float))
    rotation = np.zeros(9)
    mujoco.mju_quat2Mat(rotation, np.asarray(quat, float))
    return rotation.reshape(3, 3) @ local


def mat_to_quat(matrix: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternion (w, x, y, z) of a rotation matrix of shape (3, 3) or (9,)."""
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.asarray(matrix, dtype=np.float64).reshape(9))
    return quat


def quat_to_mat(quat: ArrayLike) -> NDArray[np.float64]:
    """Rotation matrix (3, 3) of a unit quaternion (w, x, y, z)."""
    matrix = np.zeros(9)
    mujoco.mju_quat2Mat(matrix, np.asarray(quat, dtype=np.float64))
    return matrix.reshape(3, 3)


def multiply_quats(first: ArrayLike, second: ArrayLike) -> NDArray[np.float64]:
    """The quaternion product ``first * second`` (apply ``second``, then ``first``)."""
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, np.asarray(first, dtype=np.float64), np.asarray(second, float))
    return out


def continuous_quats(quats: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternions (n, 4), each flipped into the hemisphere of its predecessor.

    ``q`` and ``-q`` are the same rotation; interpolating between neighbours of opposite
    sign would take the long way round.
    """
    out = np.array(quats, dtype=np.float64)
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    for k in range(1, len(out)):
        if np.dot(out[k], out[k - 1]) < 0:
            out[k] = -out[k]
    return out


# ------------------------------------------------------------ elsewhere (scipy)
def euler_to_matrix(roll: float, pitch: float, yaw: float) -> NDArray[np.float64]:
    """``Rz(yaw) Ry(pitch) Rx(roll)``: extrinsic x-y-z angles (rad), shape (3, 3)."""
    return np.asarray(Rotation.from_euler("xyz", [roll, pitch, yaw]).as_matrix())


def matrix_to_euler(matrix: ArrayLike) -> NDArray[np.float64]:
    """Inverse of :func:`euler_to_matrix`, (roll, pitch, yaw) with pitch in [-pi/2, pi/2].

    At pitch = +-pi/2 (gimbal lock) roll and yaw are not separable; scipy then sets the
    third angle to zero and the returned triple still reproduces the matrix.
    """
    rotation = Rotation.from_matrix(np.asarray(matrix, dtype=np.float64))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # scipy's "Gimbal lock detected"
        return np.asarray(rotation.as_euler("xyz"))


def axis_rotation(axis: ArrayLike, angle: float) -> NDArray[np.float64]:
    """Rotation matrix (3, 3) of ``angle`` (rad) about the unit vector ``axis``."""
    direction = np.asarray(axis, dtype=np.float64)
    return np.asarray(
        Rotation.from_rotvec(angle * direction / np.linalg.norm(direction)).as_matrix()
    )


def rotation_y(angle: float) -> NDArray[np.float64]:
    """Rotation matrix about world y by ``angle`` (rad)."""
    return axis_rotation([0.0, 1.0, 0.0], angle)
