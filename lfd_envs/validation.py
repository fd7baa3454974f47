"""Checks of user input, shared by both halves of the package.

Every check names the argument (``name``) and, where one is given, its owner (an env
id, an estimator, an agent), says what was expected and what was found, and raises
``ValueError`` (wrong shape, value or range) or ``TypeError`` (not numbers at all)
instead of letting numpy fail deep inside a computation. Environments, controllers,
records, agents and estimators all validate through these functions; the context box
(:mod:`lfd_envs.context_box`) adds the range checks of contexts.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray


def where(name: str, owner: str | None = None) -> str:
    """``"owner: name"`` (or ``name``), the subject of an error message."""
    return f"{owner}: {name}" if owner else name


def as_float_array(
    value: Any, *, name: str, owner: str | None = None, bools: bool = False
) -> NDArray[np.float64]:
    """``value`` as a float64 array; a clear ``TypeError`` for strings, bools, dicts, ragged lists.

    A float64 array is returned as it is (no copy: validating a large dataset does not
    double its memory); anything else is converted into a new array. Strings and bools
    are refused wherever they are (the value itself, an element of a nested list, an
    entry of a numpy array): numpy would read ``"0.8"`` as 0.8 and ``True`` as 1.0.

    Parameters
    ----------
    bools : bool, default False
        Accept booleans as 0.0 and 1.0 (masks, such as wiping's ink cells).

    Raises
    ------
    TypeError
        If ``value`` is not numeric (a string, a bool, a mapping, ``None``, a ragged
        sequence, complex numbers).
    """
    if type(value) is np.ndarray and value.dtype.kind == "f":
        # Real floats hold no string or bool: the common case (actions, states) in one step.
        return value.astype(np.float64, copy=False)
    if isinstance(value, dict) or value is None:
        raise TypeError(
            f"{where(name, owner)} must be numbers (an array-like of floats), "
            f"found {type(value).__name__} {value!r:.60}"
        )
    refused = _first_non_number(value, (str, bytes) if bools else _NOT_NUMBERS)
    if refused is not None:
        inside = "" if refused is value else f" in a {type(value).__name__}"
        raise TypeError(
            f"{where(name, owner)} must be numbers (an array-like of floats), "
            f"found {type(refused).__name__} {refused!r:.60}{inside}"
        )
    try:
        raw = np.asarray(value)
        converted = None if np.iscomplexobj(raw) else raw.astype(np.float64, copy=False)
    except (TypeError, ValueError) as error:
        raise TypeError(
            f"{where(name, owner)} must be a rectangular array of numbers, found "
            f"{type(value).__name__} that numpy cannot convert ({error})"
        ) from None
    if converted is None:
        raise TypeError(f"{where(name, owner)} must be real numbers, found complex values")
    return converted


#: What numpy would read as numbers but is not: strings (``"0.8"`` becomes 0.8) and
#: booleans (``True`` becomes 1.0); numpy's own scalars (``np.str_``, ``np.bytes_``,
#: ``np.bool_``) included.
_NOT_NUMBERS: tuple[type, ...] = (str, bytes, bool, np.bool_)


def _first_non_number(value: Any, refused: tuple[type, ...]) -> Any:
    """The first element of ``value`` of a ``refused`` type (``value`` itself too), or None.

    Looks into lists, tuples and numpy arrays of strings, bools or objects; an array of
    numbers holds none and is not looked into (no cost for large datasets).
    """
    if isinstance(value, refused):
        return value
    if isinstance(value, np.ndarray):
        if np.issubdtype(value.dtype, np.number):
            return None
        items: Any = value.flat
    elif isinstance(value, (list, tuple)):
        items = value
    else:
        return None
    for item in items:
        found = _first_non_number(item, refused)
        if found is not None:
            return found
    return None


def check_finite(
    array: NDArray[np.float64], *, name: str, owner: str | None = None
) -> NDArray[np.float64]:
    """``array`` unchanged if every value is finite, else a ``ValueError`` naming the first."""
    if not np.all(np.isfinite(array)):
        bad = np.argwhere(~np.isfinite(array))[0]
        index = tuple(int(i) for i in bad) if array.ndim else ()
        raise ValueError(
            f"{where(name, owner)} contains NaN or inf (non-finite value "
            f"{array[index] if index else array} at index {list(index)}): it must be finite"
        )
    return array


def check_vector(
    value: ArrayLike,
    size: int | None = None,
    *,
    name: str,
    owner: str | None = None,
    broadcast_scalar: bool = False,
    finite: bool = True,
) -> NDArray[np.float64]:
    """A 1-D float64 copy of ``value`` of length ``size`` (any length when None).

    Parameters
    ----------
    broadcast_scalar : bool, default False
        A scalar becomes ``size`` copies of itself (gains given as one number).
    finite : bool, default True
        Reject NaN and inf.
    """
    array = as_float_array(value, name=name, owner=owner)
    if array.ndim == 0 and broadcast_scalar and size is not None:
        array = np.full(size, float(array))
    elif array.ndim == 0 and size == 1:
        array = array.reshape(1)
    expected = f"({size},)" if size is not None else "(n,)"
    if array.ndim != 1 or (size is not None and array.shape != (size,)):
        raise ValueError(f"{where(name, owner)} has shape {array.shape}, expected {expected}")
    if finite:
        check_finite(array, name=name, owner=owner)
    return array.copy()


def check_matrix(
    value: ArrayLike,
    n_columns: int | None = None,
    *,
    name: str,
    owner: str | None = None,
    single_row: bool = True,
    min_rows: int = 0,
    finite: bool = True,
) -> NDArray[np.float64]:
    """A 2-D float64 copy of ``value`` with ``n_columns`` columns (rows of a batch).

    Parameters
    ----------
    single_row : bool, default True
        Accept one row of shape ``(n_columns,)`` as ``(1, n_columns)``; with one column,
        a vector of shape ``(n,)`` is read as ``n`` rows.
    min_rows : int, default 0
        Fewest rows accepted.
    """
    array = as_float_array(value, name=name, owner=owner)
    if array.ndim == 0 and n_columns == 1 and single_row:
        array = array.reshape(1, 1)
    elif array.ndim == 1 and n_columns == 1:
        array = array[:, None]
    elif array.ndim == 1 and single_row and (n_columns is None or array.size == n_columns):
        array = array[None, :]
    columns = "d" if n_columns is None else str(n_columns)
    if array.ndim != 2 or (n_columns is not None and array.shape[1] != n_columns):
        raise ValueError(
            f"{where(name, owner)} has shape {np.shape(array)}, expected (n, {columns})"
            + (f" or ({columns},)" if single_row and n_columns not in (None, 1) else "")
        )
    if array.shape[0] < min_rows:
        raise ValueError(
            f"{where(name, owner)} needs at least {min_rows} rows, found {array.shape[0]}"
        )
    if finite:
        check_finite(array, name=name, owner=owner)
    return array.copy()


def check_int(
    value: Any, *, name: str, owner: str | None = None, minimum: int | None = None
) -> int:
    """``value`` as an int (a bool or a non-integral float is refused), at least ``minimum``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{where(name, owner)} must be an integer, found {value!r}")
    number = float(value)
    if not number.is_integer():
        raise TypeError(f"{where(name, owner)} must be an integer, found {value!r}")
    integer = int(number)
    if minimum is not None and integer < minimum:
        raise ValueError(f"{where(name, owner)} must be >= {minimum}, found {integer}")
    return integer


def check_positive(
    value: Any, *, name: str, owner: str | None = None, allow_zero: bool = False
) -> float:
    """``value`` as a finite float > 0 (>= 0 with ``allow_zero``)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise TypeError(f"{where(name, owner)} must be a number, found {value!r}")
    number = float(value)
    valid = number >= 0 if allow_zero else number > 0
    if not (np.isfinite(number) and valid):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{where(name, owner)} must be a finite number {bound}, found {value!r}")
    return number


#: Largest magnitude accepted in demonstrations: products of two values (covariances,
#: least squares) must stay finite, and sqrt(max float) is 1.3e154.
MAX_MAGNITUDE = 1e150


def check_trajectories(Y: ArrayLike, *, owner: str, min_demos: int = 1) -> NDArray[np.float64]:
    """``Y`` as float64 of shape (n_demos, T, D), finite, with at least ``min_demos`` rows.

    A 2-D ``Y`` (n_demos, T) is read as one dimension.
    """
    array = as_float_array(Y, name="Y", owner=f"{owner}.fit")
    if array.ndim == 2:
        array = array[:, :, None]
    if array.ndim != 3:
        raise ValueError(f"{owner}.fit expects Y of shape (n_demos, T, D), found {array.shape}")
    if array.shape[1] < 2 or array.shape[2] < 1:
        raise ValueError(
            f"{owner}.fit: Y of shape {array.shape} must hold trajectories of at least 2 "
            f"samples (T = {array.shape[1]}) of at least one dimension (D = {array.shape[2]})"
        )
    if array.shape[0] < min_demos:
        raise ValueError(
            f"{owner} needs at least {min_demos} demonstrations, found {array.shape[0]} in Y; "
            "record more or lower n_components"
        )
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{owner}.fit: Y contains NaN or inf")
    largest = float(np.abs(array).max()) if array.size else 0.0
    if largest > MAX_MAGNITUDE:
        raise ValueError(
            f"{owner}.fit: Y holds values up to {largest:.3g}; |Y| must stay below "
            f"{MAX_MAGNITUDE:.0e} (squares of the values must be finite)"
        )
    return array
