"""Input checks shared by the estimators (clear errors instead of numpy tracebacks)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.exceptions import NotFittedError


def check_trajectories(Y: ArrayLike, *, owner: str, min_demos: int = 1) -> NDArray[np.float64]:
    """``Y`` as float64 of shape (n_demos, T, D), finite, with at least ``min_demos`` rows."""
    array = np.asarray(Y, dtype=np.float64)
    if array.ndim == 2:
        array = array[:, :, None]
    if array.ndim != 3:
        raise ValueError(f"{owner}.fit expects Y of shape (n_demos, T, D), found {array.shape}")
    if array.shape[1] < 2:
        raise ValueError(
            f"{owner}.fit needs trajectories of at least 2 samples, found T = {array.shape[1]}"
        )
    if array.shape[0] < min_demos:
        raise ValueError(
            f"{owner} needs at least {min_demos} demonstrations, found {array.shape[0]}; "
            "record more or lower n_components"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{owner}.fit: Y contains NaN or inf")
    return array


def check_fitted(estimator: object, attribute: str) -> None:
    """Raise sklearn's NotFittedError unless ``attribute`` exists."""
    if not hasattr(estimator, attribute):
        raise NotFittedError(
            f"This {type(estimator).__name__} is not fitted yet: call fit(Y) first."
        )


def seed_from(random_state: int | np.random.Generator | None) -> int | None:
    """An integer seed for libraries that do not take a numpy Generator (sklearn)."""
    if isinstance(random_state, np.random.Generator):
        return int(random_state.integers(2**31 - 1))
    return random_state


def check_positions(
    values: ArrayLike, n_dims: int, *, name: str, owner: str
) -> NDArray[np.float64]:
    """Positions as (n, D), finite; a single position (D,) becomes (1, D)."""
    array = np.asarray(values, dtype=np.float64)
    if array.ndim == 1:
        array = array[None, :]
    if array.ndim != 2 or array.shape[1] != n_dims:
        raise ValueError(
            f"{owner}: {name} has shape {np.shape(values)}, expected (n, {n_dims}) or ({n_dims},)"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{owner}: {name} contains NaN or inf")
    return array
