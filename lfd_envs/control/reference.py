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
from lfd_envs.rotations import continuous_quats, slerp, slerp_segment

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
        constant = quats is not None and bool(np.all(quats == quats[0]))
        object.__setattr__(self, "_constant_quat", constant)
        object.__setattr__(self, "_space", space)
        object.__setattr__(self, "_position", position)
        object.__setattr__(self, "_spline", None)  # built on first use (cubic only)
        object.__setattr__(self, "_quats", quats)
        gripper = np.array(traj[GRIPPER_COLUMN]) if GRIPPER_COLUMN in traj.columns else None
        object.__setattr__(self, "_gripper", gripper)

    @classmethod
    def segment(
        cls,
        t0: float,
        t1: float,
        position: NDArray[np.float64],
        quat: NDArray[np.float64] | None = None,
        gripper: NDArray[np.float64] | None = None,
    ) -> Reference:
        """The linear move between two set-points, from ``t0`` to ``t1`` (``t0 < t1``).

        What ``Reference(trajectory, interpolation="linear")`` gives for the two-sample
        trajectory of these rows, bit for bit (a test checks it), without its checks:
        the step-based action of a task-space task builds one every control period, from
        its own commands.

        Parameters
        ----------
        t0, t1 : float
            The samples' times (s).
        position : ndarray of shape (2, 7) or (2, 3)
            Joint angles (rad; ``quat`` None) or tcp positions (m; ``quat`` given).
        quat : ndarray of shape (2, 4), optional
            The tcp's orientations (w, x, y, z); task space only.
        gripper : ndarray of shape (2,), optional
            The gripper's opening (m per finger).
        """
        space: Space = "joint" if quat is None else "task"
        blocks = [position] if quat is None else [position, quat]
        columns = JOINT_COLUMNS if quat is None else TCP_POSITION_COLUMNS + TCP_QUAT_COLUMNS
        if gripper is not None:
            blocks.append(gripper[:, None])
            columns = columns + (GRIPPER_COLUMN,)
        values = np.hstack(blocks)
        trajectory = Trajectory.trusted(np.array([t0, t1], dtype=np.float64), values, columns)
        reference = object.__new__(cls)
        quats = None if quat is None else continuous_quats(quat)
        fields = reference.__dict__
        fields.update(trajectory=trajectory, interpolation="linear", default_quat=None)
        fields.update(_space=space, _position=np.array(position), _spline=None, _quats=quats)
        fields.update(_gripper=None if gripper is None else np.array(gripper))
        fields["_constant_quat"] = quats is not None and bool(np.all(quats == quats[0]))
        return reference

    def linear(self) -> Reference:
        """The same reference with linear interpolation, sharing its samples (none recomputed)."""
        if self.interpolation == "linear":
            return self
        copy = object.__new__(Reference)
        copy.__dict__.update(self.__dict__)
        object.__setattr__(copy, "interpolation", "linear")
        object.__setattr__(copy, "_spline", None)
        return copy

    def _cubic(self) -> CubicSpline | None:
        """The position spline (None for linear interpolation or a single sample)."""
        spline = self._spline  # type: ignore[attr-defined]
        if spline is None and self.interpolation == "cubic" and self.trajectory.n_steps >= 2:
            bc = "not-a-knot" if self.trajectory.n_steps >= 3 else "natural"
            spline = CubicSpline(self.trajectory.time, self._position, axis=0, bc_type=bc)  # type: ignore[attr-defined]
            object.__setattr__(self, "_spline", spline)
        return spline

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
        first, last = knots[0], knots[-1]
        inside = (t >= first) & (t <= last)
        clamped = np.minimum(np.maximum(t, first), last)
        position: NDArray[np.float64] = self._position  # type: ignore[attr-defined]
        spline = self._cubic()
        dim = position.shape[1]
        if spline is not None:
            pos = spline(clamped)
            vel = spline(clamped, 1) * inside[:, None]
            acc = spline(clamped, 2) * inside[:, None]
        elif knots.size == 2:  # a segment (step-based actions): closed form
            span = knots[1] - knots[0]
            step = position[1] - position[0]
            pos = position[0] + ((clamped - knots[0]) / span)[:, None] * step
            vel = step / span * inside[:, None]
            acc = np.zeros((t.size, dim))
        elif knots.size == 1:
            pos = np.repeat(position, t.size, axis=0)
            vel = np.zeros((t.size, dim))
            acc = np.zeros((t.size, dim))
        else:
            segment = np.searchsorted(knots, clamped, side="right") - 1
            segment = np.minimum(np.maximum(segment, 0), knots.size - 2)
            span = knots[segment + 1] - knots[segment]
            step = position[segment + 1] - position[segment]
            pos = position[segment] + ((clamped - knots[segment]) / span)[:, None] * step
            vel = step / span[:, None] * inside[:, None]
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
        """Slerp between the samples (:func:`lfd_envs.rotations.slerp`) and its angular velocity."""
        quats: NDArray[np.float64] = self._quats  # type: ignore[attr-defined]
        knots = self.trajectory.time
        if knots.size == 1 or self._constant_quat:  # type: ignore[attr-defined]
            return np.tile(quats[0], (t.size, 1)), np.zeros((t.size, 3))
        if knots.size == 2:
            quat, angvel = slerp_segment(knots, quats, t)
        else:
            quat, angvel = slerp(knots, quats, t)
        return quat, angvel * inside[:, None]


@dataclass(frozen=True, eq=False)
class SetpointSchedule:
    """A reference's set-points at every physics step of an episode, computed ahead.

    Step ``k`` is at ``start_time + k * dt``; after the last step the last set-point
    holds. :meth:`LfdEnv.movement_plan` builds one per open-loop movement of a task-space
    task, so that a control period evaluates no spline and no slerp.
    """

    start_time: float
    dt: float
    setpoints: Setpoints

    @classmethod
    def build(
        cls, reference: Reference, start_time: float, n_steps: int, dt: float
    ) -> SetpointSchedule:
        """The set-points of ``n_steps`` steps of ``dt`` seconds from ``start_time``."""
        return cls(start_time, dt, reference(start_time + dt * np.arange(n_steps)))

    @property
    def space(self) -> Space:
        """The reference's space."""
        return self.setpoints.space

    def __len__(self) -> int:
        return int(self.setpoints.position.shape[0])

    def index(self, time: float) -> int:
        """The step at ``time`` (clamped to the last one)."""
        k = int(round((time - self.start_time) / self.dt))
        return min(max(k, 0), len(self) - 1)

    def rows(self, time: float, n_steps: int) -> Setpoints:
        """The set-points of ``n_steps`` steps from ``time`` (the last one repeated after)."""
        first = self.index(time)
        index = np.minimum(np.arange(first, first + n_steps), len(self) - 1)
        return Setpoints(
            self.setpoints.space,
            self.setpoints.position[index],
            self.setpoints.velocity[index],
            self.setpoints.acceleration[index],
            None if self.setpoints.quat is None else self.setpoints.quat[index],
            None if self.setpoints.angvel is None else self.setpoints.angvel[index],
            None if self.setpoints.gripper is None else self.setpoints.gripper[index],
        )

    def setpoint(self, time: float) -> Setpoints:
        """The set-point at ``time`` (length 1)."""
        return self.rows(time, 1)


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
    trajectory = Trajectory.trusted(np.zeros(1), np.array([values]), columns)
    return Reference(trajectory, interpolation="linear")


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
