"""The estimators' checks: the package's one validation family plus sklearn's fitted check.

Array, vector, matrix and trajectory checks are :mod:`lfd_envs.validation`'s (re-exported
here for the estimators); this module adds what only estimators need.
"""

from __future__ import annotations

import numbers
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.exceptions import NotFittedError

from lfd_envs.validation import check_int, check_matrix, check_positive, check_trajectories

__all__ = [
    "InvalidParameterError",
    "check_fitted",
    "check_params",
    "check_positions",
    "check_trajectories",
    "seed_from",
]


class InvalidParameterError(ValueError, TypeError):
    """A hyperparameter outside its valid range, or of the wrong type.

    Both a ``ValueError`` and a ``TypeError`` (as scikit-learn's), so that callers
    catching either see it.
    """


def check_params(
    estimator: object,
    *,
    counts: tuple[str, ...] = (),
    positive: tuple[str, ...] = (),
    nonnegative: tuple[str, ...] = (),
    fractions: tuple[str, ...] = (),
    choices: Mapping[str, Sequence[Any]] | None = None,
    optional: tuple[str, ...] = (),
) -> None:
    """Check an estimator's (or agent's) hyperparameters when used (scikit-learn's convention).

    ``counts`` must be integers >= 1, ``positive`` finite numbers > 0, ``nonnegative``
    finite numbers >= 0, ``fractions`` numbers in [0, 1], ``choices`` one of the values
    listed for each name; names in ``optional`` may also be None. The error, an
    :class:`InvalidParameterError`, names the estimator, the parameter, its valid range
    and the value found.
    """
    owner = type(estimator).__name__

    def given(name: str) -> bool:
        return not (name in optional and getattr(estimator, name) is None)

    try:
        for name in counts:
            value = getattr(estimator, name)
            if not given(name):
                continue
            if isinstance(value, numbers.Real) and not isinstance(value, bool):
                if not float(value).is_integer():
                    raise TypeError(f"{owner}: {name} must be an integer >= 1, found {value!r}")
            check_int(value, name=name, owner=owner, minimum=1)
        for name in positive:
            if given(name):
                check_positive(getattr(estimator, name), name=name, owner=owner)
        for name in nonnegative:
            if given(name):
                check_positive(getattr(estimator, name), name=name, owner=owner, allow_zero=True)
        for name in fractions:
            if given(name):
                value = check_positive(
                    getattr(estimator, name), name=name, owner=owner, allow_zero=True
                )
                if value > 1.0:
                    raise ValueError(
                        f"{owner}: {name} must be in [0, 1], found {getattr(estimator, name)!r}"
                    )
        for name, allowed in (choices or {}).items():
            value = getattr(estimator, name)
            if given(name) and not any(
                value == option and type(value) is type(option) for option in allowed
            ):
                raise ValueError(
                    f"{owner}: {name} must be one of {tuple(allowed)}, found {value!r}"
                )
    except InvalidParameterError:
        raise
    except (TypeError, ValueError) as error:
        raise InvalidParameterError(str(error)) from None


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
