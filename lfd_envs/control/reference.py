"""Controller references: what the controllers track, as a function of time.

A movement reaches the controllers as a :class:`Reference`, built from a
:class:`~lfd_envs.records.Trajectory` in *controller space*:

* joint space: columns ``joint1`` ... ``joint7`` (rad), tracked by
  :func:`~lfd_envs.control.joint.joint_pd_torques`;
* task space: columns ``tcp_x, tcp_y, tcp_z`` (m), optionally the orientation
  ``tcp_qw ... tcp_qz``, tracked by
  :func:`~lfd_envs.control.impedance.cartesian_impedance_torques`;
* optionally ``gripper`` (m per finger) in either space.

Positions are interpolated by a cubic spline through the samples (``"cubic"``, the
default: continuous velocity and acceleration for the feed-forward terms) or
piecewise linearly (``"linear"``, for step-based actions); orientations by
spherical linear interpolation; the gripper piecewise linearly. Before the first
sample and after the last the reference holds that sample at rest.
:func:`minimum_jerk` is the smooth point-to-point path the scripted teachers build on.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, NamedTuple

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.interpolate import CubicSpline

from lfd_envs.records import (
    GRIPPER_COLUMN,
    JOINT_COLUMNS,
    TCP_POSITION_COLUMNS,
    TCP_QUAT_COLUMNS,
    Trajectory,
)
from lfd_envs.rotations import continuous_quats

Space = Literal["joint", "task"]


class Setpoints(NamedTuple):
    """Controller set-points at ``n`` instants.

    ``position``, ``velocity`` and ``acceleration`` have shape (n, 7) in joint space
    and (n, 3) in task space; ``quat`` (n, 4) and ``angvel`` (n, 3) are task-space
    only; ``gripper`` (n,) is None when the reference leaves the gripper alone.
    """

    space: Space
    position: NDArray[np.float64]
    velocity: NDArray[np.float64]
    acceleration: NDArray[np.float64]
    quat: NDArray[np.float64] | None
    angvel: NDArray[np.float64] | None
    gripper: NDArray[np.float64] | None


@dataclass(frozen=True, eq=False)
class Reference:
    """A controller reference built from a controller-space trajectory.

    Parameters
    ----------
    trajectory : Trajectory
        Joint-space or task-space samples (see the module docstring).
    interpolation : {"cubic", "linear"}, default "cubic"
        How positions are interpolated between samples.
    default_quat : array-like of shape (4,), optional
        Tcp orientation held when a task-space trajectory has no orientation columns.
    """

    trajectory: Trajectory
    interpolation: Literal["cubic", "linear"] = "cubic"
    default_quat: ArrayLike | None = None

    def __post_init__(self) -> None:
        traj = self.trajectory
        if traj.has(JOINT_COLUMNS):
            space: Space = "joint"
            columns = JOINT_COLUMNS
        elif traj.has(TCP_POSITION_COLUMNS):
            space = "task"
            columns = TCP_POSITION_COLUMNS
        else:
            raise ValueError(
                "a controller reference needs joint columns "
                f"{JOINT_COLUMNS} or tcp columns {TCP_POSITION_COLUMNS}; found {traj.columns}"
            )
        if self.interpolation not in ("cubic", "linear"):
            raise ValueError(
                f"interpolation must be 'cubic' or 'linear', found {self.interpolation!r}"
            )
        quats = None
        if space == "task":
            if traj.has(TCP_QUAT_COLUMNS):
                quats = continuous_quats(np.array(traj[list(TCP_QUAT_COLUMNS)]))
            elif self.default_quat is not None:
                quat = np.asarray(self.default_quat, dtype=np.float64)
                if quat.shape != (4,):
                    raise ValueError(f"default_quat has shape {quat.shape}, expected (4,)")
                quats = np.tile(quat / np.linalg.norm(quat), (traj.n_steps, 1))
            else:
                raise ValueError(
                    f"a task-space trajectory needs orientation columns {TCP_QUAT_COLUMNS} "
                    "or a default_quat"
                )
        position = np.array(traj[list(columns)])
        spline = None
        if self.interpolation == "cubic" and traj.n_steps >= 3:
            spline = CubicSpline(traj.time, position, axis=0, bc_type="not-a-knot")
        elif self.interpolation == "cubic" and traj.n_steps == 2:
            spline = CubicSpline(traj.time, position, axis=0, bc_type="natural")
        object.__setattr__(self, "_space", space)
        object.__setattr__(self, "_position", position)
        object.__setattr__(self, "_spline", spline)
        object.__setattr__(self, "_quats", quats)
        gripper = np.array(traj[GRIPPER_COLUMN]) if GRIPPER_COLUMN in traj.columns else None
        object.__setattr__(self, "_gripper", gripper)

    @property
    def space(self) -> Space:
        """``"joint"`` or ``"task"``: which controller tracks this reference."""
        return self._space  # type: ignore[attr-defined]

    @property
    def start_time(self) -> float:
        """Time of the first sample (s)."""
        return float(self.trajectory.time[0])

    @property
    def end_time(self) -> float:
        """Time of the last sample (s)."""
        return float(self.trajectory.time[-1])

    def __call__(self, times: ArrayLike) -> Setpoints:
        """Set-points at ``times`` (s), shape (n,)."""
        t = np.atleast_1d(np.asarray(times, dtype=np.float64))
        knots = self.trajectory.time
        inside = (t >= knots[0]) & (t <= knots[-1])
        clamped = np.clip(t, knots[0], knots[-1])
        position: NDArray[np.float64] = self._position  # type: ignore[attr-defined]
        spline = self._spline  # type: ignore[attr-defined]
        dim = position.shape[1]
        if spline is not None:
            pos = spline(clamped)
            vel = spline(clamped, 1) * inside[:, None]
            acc = spline(clamped, 2) * inside[:, None]
        elif knots.size == 1:
            pos = np.repeat(position, t.size, axis=0)
            vel = np.zeros((t.size, dim))
            acc = np.zeros((t.size, dim))
        else:
            pos = np.column_stack([np.interp(clamped, knots, position[:, j]) for j in range(dim)])
            segment = np.clip(np.searchsorted(knots, clamped, side="right") - 1, 0, knots.size - 2)
            slopes = np.diff(position, axis=0) / np.diff(knots)[:, None]
            vel = slopes[segment] * inside[:, None]
            acc = np.zeros((t.size, dim))
        quat = angvel = None
        if self.space == "task":
            quat, angvel = self._orientation(clamped, inside)
        gripper_samples = self._gripper  # type: ignore[attr-defined]
        gripper = None if gripper_samples is None else np.interp(clamped, knots, gripper_samples)
        return Setpoints(self.space, pos, vel, acc, quat, angvel, gripper)

    def _orientation(
        self, t: NDArray[np.float64], inside: NDArray[np.bool_]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        quats: NDArray[np.float64] = self._quats  # type: ignore[attr-defined]
        knots = self.trajectory.time
        out = np.empty((t.size, 4))
        angvel = np.zeros((t.size, 3))
        if knots.size == 1:
            out[:] = quats[0]
            return out, angvel
        segment = np.clip(np.searchsorted(knots, t, side="right") - 1, 0, knots.size - 2)
        for k, (time, seg) in enumerate(zip(t, segment, strict=True)):
            q0, q1 = quats[seg], quats[seg + 1]
            span = knots[seg + 1] - knots[seg]
            # Relative rotation q0^-1 q1 as a rotation vector in q0's frame.
            rel = np.zeros(3)
            mujoco.mju_subQuat(rel, q1, q0)
            fraction = (time - knots[seg]) / span
            step = np.zeros(4)
            mujoco.mju_axisAngle2Quat(
                step, rel / (np.linalg.norm(rel) or 1.0), np.linalg.norm(rel) * fraction
            )
            mujoco.mju_mulQuat(out[k], q0, step)
            if inside[k]:
                rot = np.zeros(9)
                mujoco.mju_quat2Mat(rot, q0)
                angvel[k] = rot.reshape(3, 3) @ rel / span
        return out, angvel


def hold(
    space: Space, position: ArrayLike, quat: ArrayLike | None = None, gripper: float | None = None
) -> Reference:
    """A reference that holds one set-point at rest."""
    columns: tuple[str, ...] = JOINT_COLUMNS if space == "joint" else TCP_POSITION_COLUMNS
    values = list(np.asarray(position, dtype=np.float64))
    if space == "task":
        if quat is None:
            raise ValueError("holding a task-space set-point needs quat")
        columns = columns + TCP_QUAT_COLUMNS
        values += list(np.asarray(quat, dtype=np.float64))
    if gripper is not None:
        columns = columns + (GRIPPER_COLUMN,)
        values.append(float(gripper))
    return Reference(Trajectory(np.zeros(1), np.array([values]), columns), interpolation="linear")


def minimum_jerk(start: ArrayLike, goal: ArrayLike, fraction: ArrayLike) -> NDArray[np.float64]:
    """Minimum-jerk interpolation ``start + (goal - start) (10 s^3 - 15 s^4 + 6 s^5)``.

    Parameters
    ----------
    start, goal : array-like of shape (d,)
        End points.
    fraction : array-like of shape (n,)
        Normalised time in [0, 1] (clipped).

    Returns
    -------
    ndarray of shape (n, d)
    """
    s = np.clip(np.asarray(fraction, dtype=np.float64), 0.0, 1.0)[:, None]
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5
    start = np.asarray(start, dtype=np.float64)
    return start + (np.asarray(goal, dtype=np.float64) - start) * blend
