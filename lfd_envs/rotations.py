"""Rotations: quaternions (w, x, y, z), rotation matrices and Euler angles, in one place.

Functions on the controllers' hot path (called at every physics step) use MuJoCo's own
``mju_*`` quaternion routines; the others use :class:`scipy.spatial.transform.Rotation`,
so that little rotation maths of our own has to be trusted. The exceptions are
:func:`slerp`, vectorised numpy because references are built at every control period
and scipy's ``Slerp`` costs more than the physics of a period there, its one-segment
form :func:`slerp_segment` (``mju_*`` and one 4 x 4 product: a step-based action's
reference), and :func:`matrix_to_euler`, closed form because the pouring records call
it every period; tests check them against scipy's. Quaternions follow MuJoCo's
(w, x, y, z) order; scipy's (x, y, z, w) is converted at the boundary.
"""

from __future__ import annotations

import math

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


def _cross(first: NDArray[np.float64], second: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row-wise cross products of (n, 3) arrays (``np.cross`` costs more at these sizes)."""
    a0, a1, a2 = first[:, 0], first[:, 1], first[:, 2]
    b0, b1, b2 = second[:, 0], second[:, 1], second[:, 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=1)


def _quat_products(first: NDArray[np.float64], second: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row-wise quaternion products ``first[i] * second[i]``, shape (n, 4)."""
    w1, v1 = first[:, :1], first[:, 1:]
    w2, v2 = second[:, :1], second[:, 1:]
    return np.hstack(
        [w1 * w2 - np.sum(v1 * v2, axis=1, keepdims=True), w1 * v2 + w2 * v1 + _cross(v1, v2)]
    )


def _segment_rotvecs(quats: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation vectors (n - 1, 3) of ``conj(q_k) q_(k+1)`` (local frame, shortest way)."""
    conjugate = quats[:-1] * np.array([1.0, -1.0, -1.0, -1.0])
    relative = _quat_products(conjugate, quats[1:])
    relative[relative[:, 0] < 0] *= -1.0
    sine = np.linalg.norm(relative[:, 1:], axis=1)
    angle = 2.0 * np.arctan2(sine, relative[:, 0])
    scale = np.divide(angle, sine, out=np.zeros_like(angle), where=sine > 1e-300)
    return relative[:, 1:] * scale[:, None]


def slerp(
    knots: NDArray[np.float64], quats: NDArray[np.float64], times: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Spherical linear interpolation of unit quaternions, and each segment's angular velocity.

    Parameters
    ----------
    knots : ndarray of shape (n,)
        Increasing sample times, n >= 2.
    quats : ndarray of shape (n, 4)
        Unit quaternions (w, x, y, z) at the knots.
    times : ndarray of shape (m,)
        Query times, inside ``[knots[0], knots[-1]]``.

    Returns
    -------
    quat : ndarray of shape (m, 4)
        Interpolated unit quaternions (the shortest way between neighbours, as scipy's
        ``Slerp``).
    angvel : ndarray of shape (m, 3)
        World angular velocity (rad/s) of the segment each time falls in.
    """
    rotvecs = _segment_rotvecs(quats)
    segment = np.clip(np.searchsorted(knots, times, side="right") - 1, 0, knots.size - 2)
    base = quats[segment]
    fraction = (times - knots[segment]) / (knots[segment + 1] - knots[segment])
    partial = rotvecs[segment] * fraction[:, None]
    angle = np.linalg.norm(partial, axis=1)
    half = 0.5 * angle
    scale = np.divide(np.sin(half), angle, out=np.full_like(angle, 0.5), where=angle > 1e-300)
    step = np.hstack([np.cos(half)[:, None], partial * scale[:, None]])
    quat = _quat_products(base, step)
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    # The local rotation vector in the world frame: rotate it by the segment's start.
    world = _rotate(quats[:-1], rotvecs) / np.diff(knots)[:, None]
    return quat, world[segment]


def slerp_segment(
    knots: NDArray[np.float64], quats: NDArray[np.float64], times: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """:func:`slerp` of one segment: two samples (``knots`` (2,), ``quats`` (2, 4)).

    The same rotations (to rounding; a test checks them against :func:`slerp` and
    scipy's ``Slerp``), cheaper for the few times of a control period: the segment's
    rotation vector comes from MuJoCo's quaternion routines, and the rotations at the
    times are the start's quaternion times ``exp(fraction * rotvec / 2)``, one product
    with a 4 x 4 matrix (unit to rounding, as the samples are: not normalised again). A
    step-based action's reference is one segment, evaluated every control period.
    """
    start = quats[0]
    relative = np.empty(4)
    mujoco.mju_negQuat(relative, start)
    mujoco.mju_mulQuat(relative, relative, quats[1])  # conj(q0) q1: the local rotation
    rotvec = np.empty(3)
    mujoco.mju_quat2Vel(rotvec, relative, 1.0)  # the shortest way (angle <= pi)
    span = float(knots[1] - knots[0])
    world = np.empty(3)
    mujoco.mju_rotVecQuat(world, rotvec, start)
    angvel = np.repeat(world[None] / span, times.size, axis=0)
    rx, ry, rz = rotvec.tolist()
    angle = math.sqrt(rx * rx + ry * ry + rz * rz)
    if angle <= 1e-300:
        return np.repeat(start[None], times.size, axis=0), angvel
    half = (0.5 * angle / span) * (times - knots[0])
    step = np.empty((times.size, 4))
    step[:, 0] = np.cos(half)
    step[:, 1:] = np.sin(half)[:, None] * (rotvec / angle)
    w, x, y, z = start.tolist()
    left = np.array([[w, -x, -y, -z], [x, w, -z, y], [y, z, w, -x], [z, -y, x, w]])
    return step @ left.T, angvel  # start * step, row by row


def _rotate(quats: NDArray[np.float64], vectors: NDArray[np.float64]) -> NDArray[np.float64]:
    """Row-wise rotation of ``vectors`` (n, 3) by unit quaternions (n, 4)."""
    w, u = quats[:, :1], quats[:, 1:]
    twice = 2.0 * _cross(u, vectors)
    return vectors + w * twice + _cross(u, twice)


# ------------------------------------------------------------ elsewhere (scipy)
def euler_to_matrix(roll: float, pitch: float, yaw: float) -> NDArray[np.float64]:
    """``Rz(yaw) Ry(pitch) Rx(roll)``: extrinsic x-y-z angles (rad), shape (3, 3)."""
    return np.asarray(Rotation.from_euler("xyz", [roll, pitch, yaw]).as_matrix())


#: ``cos(pitch)`` below which :func:`matrix_to_euler` treats the pitch as +-pi/2:
#: sqrt(machine epsilon), where the error of the two branches (about ``cos(pitch)`` and
#: ``eps / cos(pitch)``) meet.
GIMBAL_LOCK = 1e-8


def matrix_to_euler(matrix: ArrayLike) -> NDArray[np.float64]:
    """Inverse of :func:`euler_to_matrix`, (roll, pitch, yaw) with pitch in [-pi/2, pi/2].

    Closed form (it is on the per-period record path, where scipy's conversion cost a
    sixth of a pour): with ``R = Rz(yaw) Ry(pitch) Rx(roll)``, ``R[2, 0] = -sin(pitch)``,
    ``R[2, 1] / R[2, 2] = tan(roll)``, ``R[1, 0] / R[0, 0] = tan(yaw)``. At pitch =
    +-pi/2 (gimbal lock: ``cos(pitch) <=`` :data:`GIMBAL_LOCK`) roll and yaw are not
    separable; yaw is set to zero, as scipy does, and roll read from the remaining block,
    so the returned triple still reproduces the matrix (to about 1e-8 next to the lock,
    1e-14 elsewhere). A test checks it against scipy's ``as_euler``.
    """
    r = np.asarray(matrix, dtype=np.float64).reshape(3, 3)
    sin_pitch = -r[2, 0]
    cos_pitch = float(np.hypot(r[0, 0], r[1, 0]))
    pitch = float(np.arctan2(sin_pitch, cos_pitch))  # the arcsine would lose digits at +-pi/2
    if cos_pitch > GIMBAL_LOCK:
        roll = float(np.arctan2(r[2, 1], r[2, 2]))
        yaw = float(np.arctan2(r[1, 0], r[0, 0]))
    else:
        yaw = 0.0
        sign = 1.0 if sin_pitch > 0 else -1.0
        roll = float(np.arctan2(sign * r[0, 1], r[1, 1]))
    return np.array([roll, pitch, yaw])


def nearest_euler(
    angles: ArrayLike, reference: ArrayLike, *, lock_zone: float = 0.0
) -> NDArray[np.float64]:
    """The (roll, pitch, yaw) of the same rotation as ``angles`` nearest to ``reference``.

    Extrinsic x-y-z angles have two triples per rotation, ``(r, p, y)`` and
    ``(r + pi, pi - p, y + pi)``, each defined up to ``2 pi`` per angle; this picks, of
    both, the one nearest ``reference`` (Euclidean, each angle shifted by the multiple of
    ``2 pi`` nearest it). Along a recorded trajectory, feeding each sample the previous
    result keeps the angles continuous where :func:`matrix_to_euler` (pitch in
    [-pi/2, pi/2]) jumps by pi in roll and yaw: a pitcher tilted past pi/2.

    Next to gimbal lock the matrix fixes only ``r + y`` (``sin p < 0``) or ``r - y``
    (``sin p > 0``): a sample within a fraction of a degree of it can swing roll and yaw by
    tenths of a radian in opposite directions. With ``lock_zone > 0``, where
    ``|cos p| < lock_zone`` the other combination moves toward the reference's, with
    weight ``1 - |cos p| / lock_zone``; the rotation then changes by at most
    ``lock_zone / 4`` times the change of that combination (rad). 0 (default): exact.
    """
    first = np.asarray(angles, dtype=np.float64)
    near = np.asarray(reference, dtype=np.float64)
    best, best_distance = first, np.inf
    for candidate in (first, first + np.array([np.pi, np.pi - 2 * first[1], np.pi])):
        shifted = candidate + 2 * np.pi * np.round((near - candidate) / (2 * np.pi))
        distance = float(np.sum((shifted - near) ** 2))
        if distance < best_distance:
            best, best_distance = shifted, distance
    cos_pitch = abs(float(np.cos(best[1])))
    if lock_zone > 0 and cos_pitch < lock_zone:
        sign = -1.0 if np.sin(best[1]) < 0 else 1.0  # fixed: r - sign * y
        fixed = best[0] - sign * best[2]
        free = best[0] + sign * best[2]
        wanted = near[0] + sign * near[2]
        free += (1.0 - cos_pitch / lock_zone) * (wanted - free)
        best = np.array([(free + fixed) / 2, best[1], sign * (free - fixed) / 2])
    return best


def axis_rotation(axis: ArrayLike, angle: float) -> NDArray[np.float64]:
    """Rotation matrix (3, 3) of ``angle`` (rad) about the unit vector ``axis``."""
    direction = np.asarray(axis, dtype=np.float64)
    return np.asarray(
        Rotation.from_rotvec(angle * direction / np.linalg.norm(direction)).as_matrix()
    )


def rotation_y(angle: float) -> NDArray[np.float64]:
    """Rotation matrix about world y by ``angle`` (rad)."""
    return axis_rotation([0.0, 1.0, 0.0], angle)
