"""The demonstration databases the experiment scripts read, built and saved when missing."""

from __future__ import annotations

from pathlib import Path

import numpy as np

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


def quick_contexts(dims: int) -> np.ndarray:
    """Coarse database contexts for --quick: 10 in 1D, a 4 x 4 sub-grid in 2D."""
    contexts = database_contexts(dims)
    if dims == 1:
        return contexts[np.linspace(0, 99, 10).astype(int)]
    keep = np.isin(np.round((contexts - 0.05) / 0.05), [0, 6, 13, 19]).all(axis=1)
    return contexts[keep]


def pouring_database(dims: int, folder: Path, quick: bool, jobs: int) -> PouringDatabase:
    """The full database from ``folder`` (built and saved there if missing), or a quick one."""
    path = folder / f"pouring_{dims}d.npz"
    if not quick and path.exists():
        database = PouringDatabase.load(path)
        if len(database) == len(database_contexts(dims)):
            print(f"read {path}")
            return database
    print(f"building the {dims}D database ({'quick' if quick else 'full'})")
    contexts = quick_contexts(dims) if quick else None
    database = make_pouring_database(dims, contexts=contexts, n_jobs=jobs)
    if not quick:
        database.save(path)
    return database


def throwing_database(path: Path, quick: bool, jobs: int) -> ThrowingDatabase:
    """The full throwing database from ``path`` (built and saved if missing), or a quick 10 + 10."""
    if quick:
        return make_throwing_database(throwing_goals(10, 10), n_jobs=jobs)
    if path.exists():
        print(f"read {path}")
        return ThrowingDatabase.load(path)
    print("building the throwing database")
    database = make_throwing_database(n_jobs=jobs)
    database.save(path)
    return database
