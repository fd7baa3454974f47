"""The demonstration databases of the experiments: built deterministically, cached, checked.

A database is made by the oracle from its seed, so it is not stored in git: the first
experiment that needs it builds it into ``<out>/databases/`` (``quick`` variants are
small), later ones read it back. Runs receive the file's path and its content digest
(:func:`lfd_envs.storage.dataset_digest`, over the arrays and metadata, not the file's
bytes) and refuse a file whose content differs, so that resumed and distributed runs all
learn from the same demonstrations.

* 1D pouring: 100 demonstrations at ``c = 0.05 + 0.95 k / 99`` (quick: 10 of them);
  2D pouring: a 20 x 20 grid (quick: a 4 x 4 sub-grid); thesis 4.6.1. Kinds
  ``pouring1d``, ``pouring2d`` in the granular world (``lfd/PandaPouring{d}D-v0``),
  ``liquid1d``, ``liquid2d`` the same contexts in the liquid one (``-v1``).
* Throwing: 200 placing and 260 throwing demonstrations (quick: 10 and 10); thesis 5.5.1.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lfd_envs.domains.pouring.database import (
    PouringDatabase,
    database_contexts,
    make_pouring_database,
)
from lfd_envs.domains.throwing.database import (
    ThrowingDatabase,
    make_throwing_database,
    throwing_goals,
)
from lfd_envs.storage import dataset_digest

#: Kinds of database.
KINDS = ("pouring1d", "pouring2d", "liquid1d", "liquid2d", "throwing")


def quick_pouring_contexts(dims: int) -> NDArray[np.float64]:
    """Coarse database contexts of the quick variants: 10 in 1D, a 4 x 4 sub-grid in 2D."""
    contexts = database_contexts(dims)
    if dims == 1:
        return contexts[np.linspace(0, 99, 10).astype(int)]
    keep = np.isin(np.round((contexts - 0.05) / 0.05), [0, 6, 13, 19]).all(axis=1)
    return contexts[keep]


#: Version of each kind's database: bumped when what a database holds changes, so that a
#: database cached by an older version is never reused (its file name differs).
#: Throwing v2: the final-position rule (the can at T when it rests there) and the
#: landing and resting positions.
VERSIONS = {"pouring1d": 1, "pouring2d": 1, "liquid1d": 1, "liquid2d": 1, "throwing": 2}


def database_path(kind: str, quick: bool, folder: str | Path) -> Path:
    """Where the database of ``kind`` is cached in ``folder`` (versioned file name)."""
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, found {kind!r}")
    version = VERSIONS[kind]
    suffix = f"-v{version}" if version > 1 else ""
    return Path(folder) / f"{kind}{suffix}{'_quick' if quick else ''}.npz"


def ensure_database(
    kind: str, *, quick: bool, folder: str | Path, n_jobs: int = 1
) -> dict[str, str]:
    """The cached database of ``kind`` (built and saved when missing): its path and digest.

    Returns
    -------
    dict
        ``{"path": ..., "digest": ...}``: what a run passes to :func:`load_database`.
    """
    path = database_path(kind, quick, folder)
    if not path.exists():
        print(f"building the {'quick ' if quick else ''}{kind} database into {path}", flush=True)
        database: PouringDatabase | ThrowingDatabase
        if kind == "throwing":
            goals = throwing_goals(10, 10) if quick else None
            database = make_throwing_database(goals, n_jobs=n_jobs)
        else:
            dims = int(kind[-2])
            contexts = quick_pouring_contexts(dims) if quick else None
            database = make_pouring_database(
                dims,
                version=1 if kind.startswith("liquid") else 0,
                contexts=contexts,
                n_jobs=n_jobs,
            )
        database.save(path)
    return {"path": str(path), "digest": dataset_digest(path)}


@functools.lru_cache(maxsize=4)
def load_database(path: str, digest: str) -> Any:
    """The database in ``path``, checked against ``digest`` (cached per process).

    Raises
    ------
    RuntimeError
        If the file's content is not the one the experiment was set up with.
    """
    found = dataset_digest(path)
    if found != digest:
        raise RuntimeError(
            f"{path} changed since the experiment was set up (digest {found}, expected "
            f"{digest}): remove the experiment's folder or restore the database"
        )
    if Path(path).name.startswith("throwing"):
        return ThrowingDatabase.load(path)
    return PouringDatabase.load(path)
