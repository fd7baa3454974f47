"""Frozen records shared by environments, oracles, agents and the runner.

* :class:`Trajectory`: time stamps and named columns, read-only arrays.
* :class:`Rollout`: what happened when a movement was executed: the realised
  context, the *recorded* trajectory (robot and object states), the task cost and
  the outcome. Oracles return the same record (:data:`Demonstration`): a
  demonstration is the rollout of the teacher's movement.

Column names used across the package are collected here so that every producer
and consumer of trajectories agrees on them.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.validation import as_float_array, check_vector

#: Arm joint angles (rad).
JOINT_COLUMNS: tuple[str, ...] = tuple(f"joint{i}" for i in range(1, 8))
#: Tool-centre-point world position (m).
TCP_POSITION_COLUMNS: tuple[str, ...] = ("tcp_x", "tcp_y", "tcp_z")
#: Tool-centre-point world orientation, unit quaternion (w, x, y, z).
TCP_QUAT_COLUMNS: tuple[str, ...] = ("tcp_qw", "tcp_qx", "tcp_qy", "tcp_qz")
#: Commanded opening of each finger (m, 0-0.04).
GRIPPER_COLUMN = "gripper"


def _readonly(array: NDArray[Any]) -> NDArray[Any]:
    array = np.array(array, copy=True)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class Trajectory:
    """Samples of named quantities over time.

    Parameters
    ----------
    time : array-like of shape (n_steps,)
        Strictly increasing time stamps (s).
    values : array-like of shape (n_steps, n_columns)
        One row per time stamp.
    columns : sequence of str
        Unique column names, ``len(columns) == n_columns``.
    movement_columns : sequence of str, optional
        The columns that make up the *movement* (what a learner imitates and
        :func:`~lfd_envs.execute` takes), in the task's order, when the trajectory
        records more than the movement (a rollout's robot and object states); None:
        not declared. Every name must be a column.

    Both arrays are copied and made read-only.
    """

    time: NDArray[np.float64]
    values: NDArray[np.float64]
    columns: tuple[str, ...]
    movement_columns: tuple[str, ...] | None = None

    def __post_init__(self) -> None:
        time = as_float_array(self.time, name="time", owner="Trajectory")
        values = as_float_array(self.values, name="values", owner="Trajectory")
        if isinstance(self.columns, (str, bytes)) or not isinstance(self.columns, Iterable):
            raise TypeError(
                f"Trajectory: columns must be a sequence of names, found {self.columns!r:.60}"
            )
        columns = tuple(str(c) for c in self.columns)
        if time.ndim != 1 or time.size == 0:
            raise ValueError(f"time must be a non-empty 1-D array, found shape {time.shape}")
        if values.ndim == 1 and len(columns) == 1:
            values = values[:, None]
        if values.shape != (time.size, len(columns)):
            raise ValueError(
                f"values has shape {values.shape}, expected ({time.size}, {len(columns)}) "
                f"for {time.size} time stamps and columns {columns}"
            )
        if len(set(columns)) != len(columns):
            raise ValueError(f"column names must be unique, found {columns}")
        if not np.all(np.isfinite(time)) or np.any(np.diff(time) <= 0):
            raise ValueError("time must be finite and strictly increasing")
        if not np.all(np.isfinite(values)):
            bad = sorted({columns[j] for j in np.nonzero(~np.isfinite(values))[1]})
            raise ValueError(f"values contain NaN or inf in columns {bad}")
        object.__setattr__(self, "time", _readonly(time))
        object.__setattr__(self, "values", _readonly(values))
        object.__setattr__(self, "columns", columns)
        object.__setattr__(self, "movement_columns", _movement(self.movement_columns, columns))

    # ------------------------------------------------------------------ build
    @classmethod
    def trusted(
        cls,
        time: NDArray[np.float64],
        values: NDArray[np.float64],
        columns: tuple[str, ...],
        movement_columns: tuple[str, ...] | None = None,
    ) -> Trajectory:
        """A trajectory of arrays the caller guarantees valid (no checks, no copies).

        For the control loop's short-lived references, whose arrays it builds itself; the
        arrays are made read-only. Anything from outside goes through the constructor.
        """
        trajectory = object.__new__(cls)
        for array in (time, values):
            array.setflags(write=False)
        object.__setattr__(trajectory, "time", time)
        object.__setattr__(trajectory, "values", values)
        object.__setattr__(trajectory, "columns", columns)
        object.__setattr__(trajectory, "movement_columns", movement_columns)
        return trajectory

    @classmethod
    def from_columns(cls, time: ArrayLike, columns: Mapping[str, ArrayLike]) -> Trajectory:
        """Build from ``{name: array of shape (n_steps,)}`` (or (n_steps, k) named ``name_0..``)."""
        names: list[str] = []
        blocks: list[NDArray[np.float64]] = []
        for name, column in columns.items():
            array = np.asarray(column, dtype=np.float64)
            if array.ndim == 1:
                names.append(name)
                blocks.append(array[:, None])
            elif array.ndim == 2:
                names.extend(f"{name}_{k}" for k in range(array.shape[1]))
                blocks.append(array)
            else:
                raise ValueError(f"column {name!r} must be 1-D or 2-D, found shape {array.shape}")
        return cls(np.asarray(time, dtype=np.float64), np.hstack(blocks), tuple(names))

    @classmethod
    def uniform(
        cls, values: ArrayLike, columns: Sequence[str], *, dt: float, t0: float = 0.0
    ) -> Trajectory:
        """Build from samples taken every ``dt`` seconds starting at ``t0``."""
        values = np.asarray(values, dtype=np.float64)
        if not dt > 0:
            raise ValueError(f"dt must be > 0, found {dt}")
        n_steps = values.shape[0] if values.ndim else 0
        time = t0 + dt * np.arange(n_steps, dtype=np.float64)
        return cls(time, values, tuple(columns))

    # ---------------------------------------------------------------- queries
    @property
    def n_steps(self) -> int:
        """Number of samples."""
        return int(self.time.size)

    @property
    def duration(self) -> float:
        """Time between the first and the last sample (s)."""
        return float(self.time[-1] - self.time[0])

    def has(self, columns: Iterable[str]) -> bool:
        """Whether every name in ``columns`` is a column."""
        return all(c in self.columns for c in columns)

    def __getitem__(self, key: str | Sequence[str]) -> NDArray[np.float64]:
        """Column ``key`` (n_steps,) or columns ``[k1, k2, ...]`` (n_steps, k), read-only."""
        if isinstance(key, str):
            return self.values[:, self._index(key)]
        names = tuple(key)
        if names == self.columns:  # every column in order: the (read-only) array itself
            return self.values
        return self.values[:, [self._index(k) for k in names]]

    def select(self, columns: Sequence[str]) -> Trajectory:
        """A trajectory with only ``columns``, in that order (a plain one: no movement declared)."""
        return Trajectory(self.time, self[list(columns)], tuple(columns))

    def movement(self) -> Trajectory:
        """The movement: :attr:`movement_columns` (all columns when none are declared)."""
        return self.select(self.movement_columns or self.columns)

    def resample(self, time: ArrayLike) -> Trajectory:
        """Linear interpolation of every column at ``time`` (clamped at the ends)."""
        time = np.asarray(time, dtype=np.float64)
        values = np.column_stack(
            [np.interp(time, self.time, self.values[:, j]) for j in range(len(self.columns))]
        )
        return Trajectory(time, values, self.columns, self.movement_columns)

    def to_dict(self) -> dict[str, Any]:
        """Plain arrays and names, for saving (see :meth:`from_dict`)."""
        out: dict[str, Any] = {
            "time": np.array(self.time),
            "values": np.array(self.values),
            "columns": list(self.columns),
        }
        if self.movement_columns is not None:
            out["movement_columns"] = list(self.movement_columns)
        return out

    @classmethod
    def from_dict(cls, payload: Mapping[str, Any]) -> Trajectory:
        """Inverse of :meth:`to_dict`."""
        movement = payload.get("movement_columns")
        return cls(
            payload["time"],
            payload["values"],
            tuple(payload["columns"]),
            None if movement is None else tuple(movement),
        )

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Trajectory):
            return NotImplemented
        return (
            self.columns == other.columns
            and self.movement_columns == other.movement_columns
            and np.array_equal(self.time, other.time)
            and np.array_equal(self.values, other.values)
        )

    __hash__ = None  # type: ignore[assignment]

    def _index(self, name: str) -> int:
        try:
            return self.columns.index(name)
        except ValueError:
            raise KeyError(f"no column {name!r}; columns are {self.columns}") from None


def _movement(movement: Iterable[str] | None, columns: tuple[str, ...]) -> tuple[str, ...] | None:
    """``movement_columns`` checked against ``columns`` (None stays None)."""
    if movement is None:
        return None
    if isinstance(movement, (str, bytes)) or not isinstance(movement, Iterable):
        raise TypeError(
            f"Trajectory: movement_columns must be a sequence of names, found {movement!r:.60}"
        )
    names = tuple(str(c) for c in movement)
    missing = [c for c in names if c not in columns]
    if missing or len(set(names)) != len(names) or not names:
        raise ValueError(
            f"movement_columns {names} must be distinct names of the columns {columns}"
            + (f" (not columns: {missing})" if missing else "")
        )
    return names


def _frozen_mapping(mapping: Mapping[str, Any] | None) -> Mapping[str, Any]:
    return MappingProxyType(dict(mapping or {}))


@dataclass(frozen=True)
class Rollout:
    """One executed movement and its outcome.

    Attributes
    ----------
    context : ndarray of shape (n_context,)
        The realised context (read-only).
    trajectory : Trajectory
        The *recorded* states at the control rate: robot and task objects.
    task_cost : float
        The task's cost of this outcome (lower is better).
    info : Mapping[str, Any]
        Outcome terms, success flag, diagnostics, failure reason (read-only).
    commanded : Trajectory or None
        The movement that was tracked, when there was one.
    """

    context: NDArray[np.float64]
    trajectory: Trajectory
    task_cost: float
    info: Mapping[str, Any] = field(default_factory=dict)
    commanded: Trajectory | None = None

    def __post_init__(self) -> None:
        context = np.atleast_1d(as_float_array(self.context, name="context", owner="Rollout"))
        context = check_vector(context, name="context", owner="Rollout")
        for name in ("trajectory", "commanded"):
            value = getattr(self, name)
            if not (isinstance(value, Trajectory) or (name == "commanded" and value is None)):
                kind = type(value).__name__
                raise TypeError(f"Rollout: {name} must be a Trajectory, found {kind}")
        cost = self.task_cost
        if isinstance(cost, bool) or not isinstance(cost, numbers.Real):
            raise TypeError(f"Rollout: task_cost must be a number, found {cost!r:.60}")
        object.__setattr__(self, "context", _readonly(context))
        object.__setattr__(self, "task_cost", float(cost))
        object.__setattr__(self, "info", _frozen_mapping(self.info))


#: A demonstration is the rollout of the teacher's movement.
Demonstration = Rollout
