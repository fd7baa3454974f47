"""The context box: the valid contexts of a task; the one place that checks, grids, samples.

Every task declares its contexts as a box (``Task.context_space``, a
:class:`gymnasium.spaces.Box`); :class:`ContextBox` is that box with the operations that
environments, runners, agents, datasets and experiments need: validating one context or
a batch (shape, finite, inside the box, with a message naming the owner and the valid
range), a regular grid (the thesis's evaluation grids and databases) and uniform
samples.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from lfd_envs.validation import as_float_array, where


def _readonly(array: ArrayLike) -> NDArray[np.float64]:
    out = np.array(array, dtype=np.float64)
    out.setflags(write=False)
    return out


class ContextBox:
    """A box ``[low, high]`` of contexts (immutable: its arrays are read-only).

    Parameters
    ----------
    low, high : array-like of shape (d,)
        Bounds, ``low < high`` componentwise.
    owner : str, optional
        Named in error messages (e.g. the env id).
    name : str, default "context"
        What one element is called in messages.
    """

    __slots__ = ("_high", "_low", "name", "owner")

    def __init__(
        self, low: ArrayLike, high: ArrayLike, owner: str | None = None, name: str = "context"
    ) -> None:
        low_array = np.atleast_1d(as_float_array(low, name="low", owner=owner))
        high_array = np.atleast_1d(as_float_array(high, name="high", owner=owner))
        if low_array.ndim != 1 or low_array.shape != high_array.shape or low_array.size == 0:
            raise ValueError(
                f"{where('the context box', owner)} needs 1-D low and high of one "
                f"shape, found {low_array.shape} and {high_array.shape}"
            )
        finite = np.all(np.isfinite(low_array)) and np.all(np.isfinite(high_array))
        if not (finite and np.all(low_array < high_array)):
            raise ValueError(
                f"{where('the context box', owner)} needs finite bounds: low "
                f"{low_array.tolist()} must be below high {high_array.tolist()} in every dimension"
            )
        self._low = _readonly(low_array)
        self._high = _readonly(high_array)
        self.owner = owner
        self.name = name

    @property
    def low(self) -> NDArray[np.float64]:
        """Lower bounds (d,), read-only."""
        return self._low

    @property
    def high(self) -> NDArray[np.float64]:
        """Upper bounds (d,), read-only."""
        return self._high

    def __repr__(self) -> str:
        return f"ContextBox(low={self._low.tolist()}, high={self._high.tolist()})"

    @classmethod
    def from_space(cls, space: spaces.Box, owner: str | None = None) -> ContextBox:
        """The box of a gymnasium ``Box`` space (a task's ``context_space``)."""
        return cls(space.low.astype(np.float64), space.high.astype(np.float64), owner)

    @property
    def dims(self) -> int:
        """Number of context dimensions ``d``."""
        return int(self.low.size)

    def _range(self) -> str:
        return f"[{self.low.tolist()}, {self.high.tolist()}]"

    def _for(self) -> str:
        return f" for {self.owner}" if self.owner else ""

    # -------------------------------------------------------------- checks
    def validate(
        self, context: ArrayLike, *, tolerance: float = 0.0, inside: bool = True
    ) -> NDArray[np.float64]:
        """One context as a float64 copy of shape (d,); a scalar is accepted when d = 1.

        ``inside=False`` checks the shape and finiteness only (a context to extrapolate to).

        Raises
        ------
        ValueError
            Naming the expected shape, or the valid range, when the context does not fit.
        """
        array = as_float_array(context, name=self.name, owner=self.owner)
        if array.shape == () and self.dims == 1:
            array = array.reshape(1)
        if array.shape != (self.dims,):
            raise ValueError(
                f"{self.name} has shape {array.shape}, expected ({self.dims},){self._for()}"
            )
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{self.name} must be finite, found {array}{self._for()}")
        if inside and (
            np.any(array < self.low - tolerance) or np.any(array > self.high + tolerance)
        ):
            raise ValueError(
                f"{self.name} {array.tolist()} is outside the valid range {self._range()}"
                f"{self._for()}"
            )
        return array.copy()

    def validate_many(
        self,
        contexts: ArrayLike,
        *,
        name: str = "contexts",
        min_rows: int = 0,
        tolerance: float = 0.0,
    ) -> NDArray[np.float64]:
        """A batch of contexts as a float64 copy of shape (n, d).

        With one dimension a vector of shape (n,) is read as ``n`` contexts.

        Raises
        ------
        ValueError
            Naming ``name``, the expected shape or the valid range and the first row
            that does not fit.
        """
        array = as_float_array(contexts, name=name, owner=self.owner)
        if array.ndim == 1 and self.dims == 1:
            array = array[:, None]
        if array.ndim != 2 or array.shape[1] != self.dims:
            raise ValueError(
                f"{name} has shape {array.shape}, expected (n, {self.dims}){self._for()}"
            )
        if array.shape[0] < min_rows:
            raise ValueError(
                f"{name} needs at least {min_rows} contexts, found {array.shape[0]}{self._for()}"
            )
        finite = np.all(np.isfinite(array), axis=1)
        if not np.all(finite):
            row = int(np.flatnonzero(~finite)[0])
            raise ValueError(f"{name} contains NaN or inf (row {row}){self._for()}")
        outside = ~self.contains(array, tolerance=tolerance)
        if np.any(outside):
            row = int(np.flatnonzero(outside)[0])
            raise ValueError(
                f"{name} has {int(outside.sum())} rows outside the context box (outside the "
                f"valid range {self._range()}; first: row {row} = {array[row].tolist()})"
                f"{self._for()}"
            )
        return array.copy()

    def contains(self, contexts: ArrayLike, *, tolerance: float = 0.0) -> NDArray[np.bool_]:
        """Whether each context (n, d) lies in the box (widened by ``tolerance``), shape (n,)."""
        array = np.atleast_2d(np.asarray(contexts, dtype=np.float64))
        return np.all((array >= self.low - tolerance) & (array <= self.high + tolerance), axis=1)

    # ----------------------------------------------------------- contexts
    def grid(self, n_per_dim: int | ArrayLike) -> NDArray[np.float64]:
        """A regular grid with ``n_per_dim`` points per dimension, corners included, (n, d).

        Points of dimension ``i`` are ``low_i + (high_i - low_i) k / (n - 1)``,
        ``k = 0 .. n - 1`` (the thesis's formula for its database contexts; the last point
        is ``high_i`` exactly), ordered with the first dimension slowest (``"ij"``).
        """
        counts = np.broadcast_to(np.asarray(n_per_dim), (self.dims,))
        axes = []
        for lo, hi, n in zip(self.low, self.high, counts, strict=True):
            count = int(n)
            if count != n or count < 1:
                raise ValueError(f"n_per_dim must be positive integers, found {n_per_dim!r}")
            if count == 1:
                axes.append(np.array([(lo + hi) / 2]))
                continue
            values = lo + (hi - lo) * np.arange(count) / (count - 1)
            values[-1] = hi
            axes.append(values)
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.column_stack([m.ravel() for m in mesh])

    def sample(self, rng: np.random.Generator, n: int | None = None) -> NDArray[np.float64]:
        """Uniform contexts: (d,) for ``n=None``, else (n, d); one ``rng.uniform`` call."""
        if n is None:
            return np.asarray(rng.uniform(self.low, self.high), dtype=np.float64)
        return np.asarray(rng.uniform(self.low, self.high, size=(int(n), self.dims)))

    def to_unit(self, contexts: ArrayLike) -> NDArray[np.float64]:
        """Contexts mapped affinely from the box onto ``[-1, 1]`` (not clipped)."""
        c = np.asarray(contexts, dtype=np.float64)
        return 2 * (c - self.low) / (self.high - self.low) - 1


def validate_context(context: ArrayLike, space: spaces.Box, owner: str) -> NDArray[np.float64]:
    """Check one context against a gymnasium ``Box`` and return it as a float64 copy.

    A shortcut for ``ContextBox.from_space(space, owner).validate(context)``.
    """
    return ContextBox.from_space(space, owner).validate(context)
