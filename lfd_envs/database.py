"""Demonstration databases: the one base of every domain's precomputed demonstrations.

A database is a frozen record of demonstrations, one entry per context: ``contexts``
(n, n_context), the movements' sample ``time`` (T,) and ``columns``, the ``movements``
(n, T, D), their ``task_costs`` (n,) and ``outcomes`` (name -> (n,) array). The thesis
precomputes them so that every method learns from the same teacher (4.6.1, 5.5.1);
:class:`~lfd_envs.oracle.DatabaseOracle` answers a request with the :meth:`nearest`
entry. :class:`DemonstrationDatabase` gives every domain's database (pouring,
throwing, the rhythmic recordings of wiping) the same file handling:

* :meth:`~DemonstrationDatabase.save` / :meth:`~DemonstrationDatabase.load`: one
  ``.npz`` of arrays and metadata through :mod:`lfd_envs.storage` (atomic write, format
  version, the file's ``kind`` checked);
* :meth:`~DemonstrationDatabase.digest`: the content digest, equal to
  :func:`~lfd_envs.storage.dataset_digest` of the saved file, so that a run can check
  that it learns from the database its experiment was set up with;
* :func:`load_database`: any database file, by the kind its metadata names.

A subclass declares :attr:`~DemonstrationDatabase.file_kind` (the metadata kind of its
files; a trailing ``-`` makes it a family, e.g. ``"pouring-"`` for ``"pouring-1d"``)
and implements :meth:`~DemonstrationDatabase.to_arrays` and
:meth:`~DemonstrationDatabase.from_arrays`.
"""

from __future__ import annotations

import abc
import os
from collections.abc import Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, ClassVar, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.storage import content_digest, load_arrays, save_arrays
from lfd_envs.validation import as_float_array

_Database = TypeVar("_Database", bound="DemonstrationDatabase")


class DemonstrationDatabase(abc.ABC):
    """Base of the demonstration databases (see the module docstring).

    Attributes
    ----------
    file_kind : str
        Class attribute: the metadata kind of the subclass's files (a family when it
        ends in ``-``).
    """

    file_kind: ClassVar[str] = ""
    _kinds: ClassVar[dict[str, type[DemonstrationDatabase]]] = {}

    if TYPE_CHECKING:  # what every subclass provides, as dataclass fields or properties

        @property
        def contexts(self) -> NDArray[np.float64]: ...  # noqa: D102

        @property
        def time(self) -> NDArray[np.float64]: ...  # noqa: D102

        @property
        def columns(self) -> tuple[str, ...]: ...  # noqa: D102

        @property
        def movements(self) -> NDArray[np.float64]: ...  # noqa: D102

        @property
        def task_costs(self) -> NDArray[np.float64]: ...  # noqa: D102

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if cls.file_kind:
            DemonstrationDatabase._kinds[cls.file_kind] = cls

    # ------------------------------------------------------------ to implement
    @abc.abstractmethod
    def to_arrays(self) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
        """The arrays and the metadata (with its ``"kind"``) that :meth:`save` writes."""

    @classmethod
    @abc.abstractmethod
    def from_arrays(
        cls: type[_Database], arrays: dict[str, NDArray[Any]], metadata: dict[str, Any]
    ) -> _Database:
        """The database of :meth:`to_arrays`'s output, read back.

        ``metadata`` may be consumed; what remains of it (with the file's ``kind`` and
        ``format_version``) becomes the database's metadata.
        """

    # --------------------------------------------------------------- shared
    def __len__(self) -> int:
        return int(np.shape(self.contexts)[0])

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the database as one compressed npz (see :mod:`lfd_envs.storage`)."""
        arrays, metadata = self.to_arrays()
        return save_arrays(path, arrays, metadata)

    @classmethod
    def load(cls: type[_Database], path: str | os.PathLike[str]) -> _Database:
        """Read a database written by :meth:`save`.

        Raises
        ------
        ValueError
            If the file holds another kind of dataset, or another format version.
        """
        arrays, metadata = load_arrays(path)
        found = str(metadata.get("kind", ""))
        if not _matches(cls.file_kind, found):
            raise ValueError(
                f"{path} holds a {found!r} dataset, expected a {cls.file_kind!r} one "
                f"({cls.__name__})"
            )
        return cls.from_arrays(arrays, metadata)

    def digest(self) -> str:
        """SHA-256 of the content: :func:`~lfd_envs.storage.dataset_digest` of the saved file."""
        return content_digest(*self.to_arrays())

    def nearest(self, context: ArrayLike, *, scale: ArrayLike | None = None) -> tuple[int, float]:
        """Index of the entry nearest ``context`` and its distance.

        Parameters
        ----------
        context : array-like of shape (n_context,)
        scale : array-like of shape (n_context,), optional
            Per-dimension scale of the Euclidean distance (default 1).

        Raises
        ------
        ValueError
            If ``context`` is not ``n_context`` finite values, or ``scale`` not as many
            positive ones.
        """
        contexts = np.asarray(self.contexts, dtype=np.float64)
        dims = contexts.shape[1]
        factor = _scale(scale, dims)
        c = np.atleast_1d(as_float_array(context, name="context", owner=type(self).__name__))
        if c.shape != (dims,) or not np.all(np.isfinite(c)):
            raise ValueError(f"context must be {dims} finite values, found {context!r}")
        distances = np.linalg.norm(contexts / factor - c / factor, axis=1)
        index = int(np.argmin(distances))
        return index, float(distances[index])

    def _freeze(self, names: Iterable[str], dtype: type = np.float64) -> None:
        """Make the attributes ``names`` read-only arrays of ``dtype`` (in ``__post_init__``)."""
        for name in names:
            array: NDArray[Any] = np.array(getattr(self, name), dtype=dtype)
            array.setflags(write=False)
            object.__setattr__(self, name, array)


def _matches(kind: str, found: str) -> bool:
    return found == kind or (kind.endswith("-") and found.startswith(kind))


def _scale(scale: ArrayLike | None, dims: int) -> NDArray[np.float64]:
    if scale is None:
        return np.ones(dims)
    factor = np.asarray(scale, dtype=np.float64)
    if factor.shape != (dims,) or not np.all(factor > 0):
        raise ValueError(f"scale must be {dims} positive values, found {scale!r}")
    return factor


def database_kinds() -> dict[str, type[DemonstrationDatabase]]:
    """The database classes known so far, by the kind of their files."""
    return dict(DemonstrationDatabase._kinds)


def load_database(path: str | os.PathLike[str]) -> DemonstrationDatabase:
    """The database in ``path``, whatever its domain (by the kind its metadata names).

    Raises
    ------
    ValueError
        If no database class of the imported domains reads that kind (import the
        domain, e.g. ``lfd_envs.domains.throwing``, or use its class's ``load``).
    """
    arrays, metadata = load_arrays(path)
    found = str(metadata.get("kind", ""))
    for kind, cls in DemonstrationDatabase._kinds.items():
        if _matches(kind, found):
            return cls.from_arrays(arrays, metadata)
    known = sorted(DemonstrationDatabase._kinds)
    raise ValueError(
        f"{path} holds a {found!r} dataset, which no database class reads (known kinds: "
        f"{known}); import the domain that defines it"
    )
