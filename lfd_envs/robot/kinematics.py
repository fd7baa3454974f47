r"""Forward kinematics of the Panda from Franka's published modified-DH parameters.

The parameters follow Craig's *modified* Denavit-Hartenberg convention, in which
the transform from frame ``i-1`` to frame ``i`` is

.. math:: T_{i-1,i} = R_x(\alpha_{i-1})\, D_x(a_{i-1})\, R_z(\theta_i)\, D_z(d_i).

This module is pure numpy: it is the independent reference against which the
MuJoCo model built in :mod:`lfd_envs.robot.panda` is tested.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: Modified-DH parameters ``(a_{i-1}, d_i, alpha_{i-1})`` of joints 1-7, in metres and radians.
DH_PARAMETERS: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.333, 0.0),
    (0.0, 0.0, -np.pi / 2),
    (0.0, 0.316, np.pi / 2),
    (0.0825, 0.0, np.pi / 2),
    (-0.0825, 0.384, -np.pi / 2),
    (0.0, 0.0, np.pi / 2),
    (0.088, 0.0, np.pi / 2),
)

#: Distance from the frame of joint 7 to the flange along its z axis (m).
FLANGE_OFFSET = 0.107


def dh_transform(a: float, d: float, alpha: float, theta: float) -> NDArray[np.float64]:
    """Homogeneous transform of one modified-DH link.

    Parameters
    ----------
    a, d : float
        Link length ``a_{i-1}`` and offset ``d_i`` (m).
    alpha : float
        Link twist ``alpha_{i-1}`` (rad).
    theta : float
        Joint angle ``theta_i`` (rad).

    Returns
    -------
    ndarray of shape (4, 4)
        ``R_x(alpha) D_x(a) R_z(theta) D_z(d)``.
    """
    ca, sa = np.cos(alpha), np.sin(alpha)
    ct, st = np.cos(theta), np.sin(theta)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -d * sa],
            [st * sa, ct * sa, ca, d * ca],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def forward_kinematics(q: NDArray[np.float64]) -> list[NDArray[np.float64]]:
    """Frames of joints 1-7 and of the flange relative to the robot base.

    Parameters
    ----------
    q : array-like of shape (7,)
        Joint angles (rad).

    Returns
    -------
    list of 8 ndarrays of shape (4, 4)
        ``T_0i`` for the frames of joints 1..7, then the flange frame.
    """
    q = np.asarray(q, dtype=np.float64)
    if q.shape != (7,):
        raise ValueError(f"q has shape {q.shape}, expected (7,)")
    frames = []
    transform = np.eye(4)
    for (a, d, alpha), theta in zip(DH_PARAMETERS, q, strict=True):
        transform = transform @ dh_transform(a, d, alpha, float(theta))
        frames.append(transform)
    frames.append(transform @ dh_transform(0.0, FLANGE_OFFSET, 0.0, 0.0))
    return frames


def flange_pose(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Flange frame ``T_0F`` relative to the robot base, shape (4, 4)."""
    return forward_kinematics(q)[-1]
