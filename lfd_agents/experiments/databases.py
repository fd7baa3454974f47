"""The demonstration databases of the experiments: built deterministically, cached, checked.

A database is made by the task's oracle from its seed (the task bundle's
:class:`~lfd_envs.bundle.DatabaseKind`), so it is not stored in git: the first
experiment that needs it builds it into ``<out>/databases/`` (``quick`` variants are
small), later ones read it back. Runs receive the file's path and its content
digest (:func:`lfd_envs.storage.dataset_digest`, over the arrays and metadata, not the
file's bytes) and refuse a file whose content differs, so that resumed and distributed
runs all learn from the same demonstrations.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import TypeVar

from lfd_envs.bundle import TaskBundle
from lfd_envs.database import DemonstrationDatabase
from lfd_envs.database import load_database as read_database
from lfd_envs.registration import task_bundle
from lfd_envs.storage import dataset_digest

_Database = TypeVar("_Database", bound=DemonstrationDatabase)
#: What a run receives of a database: ``{"path": ..., "digest": ...}``.
DatabaseRef = dict[str, str]


def ensure_database(
    task: TaskBundle | str, *, quick: bool, folder: str | Path, n_jobs: int = 1
) -> DatabaseRef:
    """The cached database of a task (built and saved when missing): its path and digest.

    ``task`` is a bundle or a registered task's name (e.g. ``"throwing"``).

    Raises
    ------
    ValueError
        If the task is unknown or has no database.
    """
    bundle = task_bundle(task) if isinstance(task, str) else task
    kind = bundle.database
    if kind is None:
        raise ValueError(f"the task {bundle.name!r} ({bundle.env_id}) has no database")
    path = kind.path(folder, quick)
    if not path.exists():
        print(
            f"building the {'quick ' if quick else ''}{kind.name} database into {path}", flush=True
        )
        kind.build(quick, n_jobs).save(path)
    return {"path": str(path), "digest": dataset_digest(path)}


@functools.lru_cache(maxsize=4)
def load_database(
    path: str,
    digest: str,
    expected: type[_Database] = DemonstrationDatabase,  # type: ignore[assignment]
) -> _Database:
    """The database in ``path``, checked against ``digest`` (cached per process).

    ``expected``: the class it must be (e.g. ``ThrowingDatabase``).

    Raises
    ------
    RuntimeError
        If the file's content is not the one the experiment was set up with.
    TypeError
        If it holds another class of database.
    """
    found = dataset_digest(path)
    if found != digest:
        raise RuntimeError(
            f"{path} changed since the experiment was set up (digest {found}, expected "
            f"{digest}): remove the experiment's folder or restore the database"
        )
    database = read_database(path)
    if not isinstance(database, expected):
        raise TypeError(f"{path} holds a {type(database).__name__}, expected {expected.__name__}")
    return database


def maybe_load(reference: DatabaseRef | None) -> DemonstrationDatabase | None:
    """:func:`load_database` of a run's reference, or None without one."""
    return None if reference is None else load_database(reference["path"], reference["digest"])
