"""The estimators' checks: the package's one validation family plus sklearn's fitted check.

Array, vector, matrix and trajectory checks are :mod:`lfd_envs.validation`'s (re-exported
here for the estimators); this module adds what only estimators need.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.exceptions import NotFittedError

from lfd_envs.validation import check_int, check_matrix, check_positive, check_trajectories

__all__ = ["check_fitted", "check_params", "check_positions", "check_trajectories", "seed_from"]


def check_params(
    estimator: object,
    *,
    counts: tuple[str, ...] = (),
    positive: tuple[str, ...] = (),
    nonnegative: tuple[str, ...] = (),
) -> None:
    """Check an estimator's numeric parameters at ``fit`` (scikit-learn's convention).

    ``counts`` must be integers >= 1, ``positive`` finite numbers > 0, ``nonnegative``
    finite numbers >= 0; the error names the estimator and the parameter.
    """
    owner = type(estimator).__name__
    for name in counts:
        check_int(getattr(estimator, name), name=name, owner=owner, minimum=1)
    for name in positive:
        check_positive(getattr(estimator, name), name=name, owner=owner)
    for name in nonnegative:
        check_positive(getattr(estimator, name), name=name, owner=owner, allow_zero=True)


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
    return check_matrix(values, n_dims, name=name, owner=owner)
