"""Demonstration databases of the pouring tasks (thesis Section 4.6.1).

* 1D: 100 demonstrations at the pitcher fills ``c = 0.05 + 0.95 k / 99``, k = 0..99;
* 2D: a 20 x 20 grid, ``0.05 + 0.95 i / 19`` for both the pitcher and the mug fill
  (the thesis's formula prints 99 for 19, which would not make a 20-point grid);
* 3D: demonstrations are generated on request (:func:`make_pouring_database` with
  explicit contexts).

Each entry is the oracle's *recorded* movement resampled to 100 samples over the 6 s
movement (:func:`lfd_envs.domains.pouring.oracle.demonstration_movement`) with its outcome.
A database belongs to one world: ``version`` 0, the granular ``lfd/PandaPouring{d}D-v0``
(outcomes in balls, :data:`OUTCOME_KEYS`), or 1, the liquid ``lfd/PandaPouring{d}D-v1``
(outcomes in units, :data:`LIQUID_OUTCOME_KEYS`); it is in the metadata.
The demonstration at index ``k`` uses the random stream ``default_rng([seed, k])``,
so a database does not depend on how it was split between processes.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.context_box import ContextBox
from lfd_envs.database import DemonstrationDatabase
from lfd_envs.domains.pouring.oracle import demonstration_movement
from lfd_envs.domains.pouring.scene import POSE_COLUMNS, TILT_COLUMN
from lfd_envs.environment import unwrap
from lfd_envs.parallel import map_ordered

#: Outcomes of a demonstration in the granular world (v0): ball counts.
OUTCOME_KEYS = (
    "balls_in_mug",
    "balls_spilled",
    "balls_left",
    "balls_lost",
    "target",
    "balls_initial",
)
#: Outcomes of a demonstration in the liquid world (v1): units (1/60 of the mug's brim).
LIQUID_OUTCOME_KEYS = (
    "liquid_in_mug",
    "liquid_spilled",
    "liquid_left",
    "liquid_initial",
    "target",
    "shortfall",
)
#: The outcome keys of each world version.
WORLD_OUTCOMES = {0: OUTCOME_KEYS, 1: LIQUID_OUTCOME_KEYS}
#: Default feasibility margin of each world: v0 pitchers keep a few balls stuck (in balls);
#: v1 pitchers drain to the lip plane, and the teacher meets every target the pitcher
#: holds (scripts/liquid_oracle_report.py), so none (units).
FEASIBLE_MARGIN = {0: 5.0, 1: 0.0}


def pouring_env_id(dims: int, version: int = 0) -> str:
    """``lfd/PandaPouring{dims}D-v{version}``, after checking both."""
    if dims not in (1, 2, 3):
        raise ValueError(f"dims must be 1, 2 or 3, found {dims}")
    if version not in WORLD_OUTCOMES:
        raise ValueError(f"version must be 0 (granular) or 1 (liquid), found {version!r}")
    return f"lfd/PandaPouring{dims}D-v{version}"


def database_contexts(dims: int) -> NDArray[np.float64]:
    """The thesis's database contexts: (100, 1) for 1D, (400, 2) for 2D.

    ``0.05 + 0.95 k / (n - 1)`` per dimension (:meth:`ContextBox.grid`).
    """
    if dims in (1, 2):
        box = ContextBox(np.full(dims, 0.05), np.ones(dims))
        return box.grid(100 if dims == 1 else 20)
    raise ValueError(
        "the thesis has databases for 1D and 2D only; 3D demonstrations are made on "
        f"request, found dims={dims}"
    )


@dataclass(frozen=True)
class PouringDatabase(DemonstrationDatabase):
    """Demonstrations of one pouring environment (files of kind ``"pouring-<dims>d"``).

    Attributes
    ----------
    dims : int
        Context dimension (1, 2 or 3).
    contexts : ndarray of shape (n, dims)
    time : ndarray of shape (T,)
        Sample times of the movements (s).
    columns : tuple of str
        Movement columns (``("tilt",)`` or the 6-D pose).
    movements : ndarray of shape (n, T, D)
        Recorded movements resampled to ``T`` samples.
    task_costs : ndarray of shape (n,)
    outcomes : Mapping[str, ndarray of shape (n,)]
        Ball counts (v0, :data:`OUTCOME_KEYS`) or liquid units (v1,
        :data:`LIQUID_OUTCOME_KEYS`).
    metadata : Mapping[str, Any]
        ``version`` (the world, default 0), ``seed``, ``n``, ``samples``.
    """

    dims: int
    contexts: NDArray[np.float64]
    time: NDArray[np.float64]
    columns: tuple[str, ...]
    movements: NDArray[np.float64]
    task_costs: NDArray[np.float64]
    outcomes: Mapping[str, NDArray[Any]]
    metadata: Mapping[str, Any] = field(default_factory=dict)

    file_kind = "pouring-"

    def __post_init__(self) -> None:
        self._freeze(("contexts", "time", "movements", "task_costs"))
        object.__setattr__(self, "columns", tuple(self.columns))
        object.__setattr__(
            self, "outcomes", MappingProxyType({k: np.asarray(v) for k, v in self.outcomes.items()})
        )
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))

    @property
    def version(self) -> int:
        """The world: 0 granular (balls), 1 liquid (units)."""
        return int(self.metadata.get("version", 0))

    @property
    def env_id(self) -> str:
        """The environment the demonstrations were recorded in."""
        return pouring_env_id(self.dims, self.version)

    def feasible(self, margin: float | None = None) -> NDArray[np.bool_]:
        """Contexts whose pitcher holds at least ``margin`` more than the target.

        In balls (v0, default 5) or units (v1, default 0): :data:`FEASIBLE_MARGIN`.
        """
        margin = FEASIBLE_MARGIN[self.version] if margin is None else float(margin)
        initial = "balls_initial" if self.version == 0 else "liquid_initial"
        return np.asarray(self.outcomes[initial] >= self.outcomes["target"] + margin)

    def to_arrays(self) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
        """The arrays and metadata of the file (kind ``"pouring-<dims>d"``)."""
        arrays = {
            "contexts": np.asarray(self.contexts),
            "time": np.asarray(self.time),
            "movements": np.asarray(self.movements),
            "task_costs": np.asarray(self.task_costs),
            **{f"outcome_{k}": np.asarray(v) for k, v in self.outcomes.items()},
        }
        metadata = {**self.metadata, "kind": f"pouring-{self.dims}d", "columns": list(self.columns)}
        return arrays, metadata

    @classmethod
    def from_arrays(
        cls, arrays: dict[str, NDArray[Any]], metadata: dict[str, Any]
    ) -> PouringDatabase:
        """The database of :meth:`to_arrays`'s output."""
        kind = str(metadata["kind"])
        dims = int(kind.removeprefix("pouring-").removesuffix("d"))
        outcomes = {
            k.removeprefix("outcome_"): v for k, v in arrays.items() if k.startswith("outcome_")
        }
        columns = tuple(metadata.pop("columns"))
        return cls(
            dims,
            arrays["contexts"],
            arrays["time"],
            columns,
            arrays["movements"],
            arrays["task_costs"],
            outcomes,
            metadata,
        )


def _demonstrate(
    dims: int, version: int, contexts: NDArray[np.float64], indices: Sequence[int], seed: int
) -> list[dict[str, Any]]:
    """Worker: the oracle's demonstrations at ``contexts[indices]`` (a fresh env per process)."""
    env_id = pouring_env_id(dims, version)
    env = gym.make(f"lfd_envs:{env_id}")
    base = unwrap(env)
    oracle = base.oracle
    if oracle is None:
        raise RuntimeError(f"{env_id} was registered without an oracle")
    kind = int if version == 0 else float
    out = []
    for index in indices:
        rng = np.random.default_rng([seed, int(index)])
        demonstration = oracle.demonstrate(contexts[index], rng)
        movement = demonstration_movement(demonstration.trajectory, base.task.movement_columns)
        out.append(
            {
                "index": int(index),
                "time": np.asarray(movement.time),
                "movement": np.asarray(movement.values),
                "task_cost": demonstration.task_cost,
                **{k: kind(demonstration.info[k]) for k in WORLD_OUTCOMES[version]},
            }
        )
    env.close()
    return out


def make_pouring_database(
    dims: int,
    *,
    version: int = 0,
    contexts: ArrayLike | None = None,
    seed: int = 0,
    n_jobs: int = 1,
) -> PouringDatabase:
    """Record the oracle's demonstrations at ``contexts`` (the thesis's grid by default).

    Parameters
    ----------
    dims : {1, 2, 3}
        Which environment.
    version : {0, 1}, default 0
        The world: 0 granular (``lfd/PandaPouring{dims}D-v0``), 1 liquid (``-v1``).
    contexts : array-like of shape (n, dims), optional
        Required for 3D; :func:`database_contexts` otherwise.
    seed : int, default 0
        Seeds the teacher's variability (1D); entry ``k`` uses ``default_rng([seed, k])``.
    n_jobs : int, default 1
        Processes (joblib).
    """
    pouring_env_id(dims, version)  # checks both
    chosen = (
        database_contexts(dims)
        if contexts is None
        else np.atleast_2d(np.asarray(contexts, dtype=np.float64))
    )
    if chosen.shape[1] != dims:
        raise ValueError(f"contexts have shape {chosen.shape}, expected (n, {dims})")
    chunks = [list(range(k, len(chosen), max(n_jobs, 1))) for k in range(max(n_jobs, 1))]
    results = map_ordered(
        _demonstrate,
        [(dims, version, chosen, chunk, seed) for chunk in chunks if chunk],
        max(n_jobs, 1),
    )
    rows = sorted((row for part in results for row in part), key=lambda row: row["index"])
    return PouringDatabase(
        dims=dims,
        contexts=chosen,
        time=rows[0]["time"],
        columns=POSE_COLUMNS if dims == 3 else (TILT_COLUMN,),
        movements=np.stack([row["movement"] for row in rows]),
        task_costs=np.array([row["task_cost"] for row in rows]),
        outcomes={k: np.array([row[k] for row in rows]) for k in WORLD_OUTCOMES[version]},
        metadata={
            "version": version,
            "seed": seed,
            "n": len(rows),
            "samples": int(rows[0]["time"].size),
        },
    )
