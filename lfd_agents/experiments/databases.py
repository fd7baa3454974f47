"""The demonstration databases of the experiments: built deterministically, cached, checked.

A database is made by the task's oracle from its seed (the task bundle's
:class:`~lfd_envs.bundle.DatabaseKind`), so it is not stored in git: the first
experiment that needs it builds it into ``<out>/databases/`` (``quick`` variants are
small), later ones read it back. Runs receive the file's path *relative to* ``out``
(``databases/<file>``) and its content digest (:func:`lfd_envs.storage.dataset_digest`,
over the arrays and metadata, not the file's bytes), and refuse a file whose content
differs, so that resumed and distributed runs all learn from the same demonstrations.
The relative path is resolved where the run executes, against the experiment's ``out``
folder (:func:`lfd_agents.core.sweep.run_root`): a run's arguments, hence its digest and
``--resume``, do not depend on how ``--out`` was written or where the folder was moved,
and a Ray worker started in another folder finds the file (on a cluster of several
machines, ``out`` must be a path every node sees, such as a shared file system).
"""

from __future__ import annotations

import functools
import os
from pathlib import Path
from typing import TypeVar

from lfd_agents.core.sweep import run_path
from lfd_envs.bundle import TaskBundle
from lfd_envs.database import DemonstrationDatabase
from lfd_envs.database import load_database as read_database
from lfd_envs.registration import task_bundle
from lfd_envs.storage import dataset_digest

_Database = TypeVar("_Database", bound=DemonstrationDatabase)
#: What a run receives of a database: ``{"path": ..., "digest": ...}``.
DatabaseRef = dict[str, str]


#: The folder of the databases under an experiments' ``out`` folder.
DATABASES = "databases"


def ensure_database(
    task: TaskBundle | str, *, quick: bool, out: str | Path, n_jobs: int = 1
) -> DatabaseRef:
    """The cached database of a task (built into ``<out>/databases/`` when missing).

    ``task`` is a bundle or a registered task's name (e.g. ``"throwing"``).

    Returns
    -------
    dict
        ``{"path": "databases/<file>", "digest": ...}``: the path relative to ``out``
        (see the module docstring) and the content digest.

    Raises
    ------
    ValueError
        If the task is unknown or has no database.
    """
    bundle = task_bundle(task) if isinstance(task, str) else task
    kind = bundle.database
    if kind is None:
        raise ValueError(f"the task {bundle.name!r} ({bundle.env_id}) has no database")
    path = kind.path(Path(out) / DATABASES, quick)
    if not path.exists():
        print(
            f"building the {'quick ' if quick else ''}{kind.name} database into {path}", flush=True
        )
        kind.build(quick, n_jobs).save(path)
    return {"path": path.relative_to(out).as_posix(), "digest": dataset_digest(path)}


def load_database(
    path: str | os.PathLike[str],
    digest: str,
    expected: type[_Database] = DemonstrationDatabase,  # type: ignore[assignment]
    *,
    root: str | Path | None = None,
) -> _Database:
    """The database in ``path``, checked against ``digest`` (cached per process).

    A relative ``path`` is taken from ``root`` (:func:`~lfd_agents.core.sweep.run_path`:
    the run's ``out`` folder by default); ``expected``: the class it
    must be (e.g. ``ThrowingDatabase``).

    Raises
    ------
    FileNotFoundError
        If the file is missing, naming where it was looked for.
    RuntimeError
        If the file's content is not the one the experiment was set up with.
    TypeError
        If it holds another class of database.
    """
    file = run_path(path, root).resolve()
    if not file.is_file():
        raise FileNotFoundError(
            f"the database {path} is not in {file.parent} (the experiments' out folder "
            "must hold it; on a Ray cluster of several machines, out must be on a file system "
            "every node sees)"
        )
    return _load(str(file), digest, expected)


@functools.lru_cache(maxsize=4)
def _load(path: str, digest: str, expected: type[_Database]) -> _Database:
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


def maybe_load(
    reference: DatabaseRef | None, *, root: str | Path | None = None
) -> DemonstrationDatabase | None:
    """:func:`load_database` of a run's reference (relative to ``root``), or None without one."""
    if reference is None:
        return None
    return load_database(reference["path"], reference["digest"], root=root)
