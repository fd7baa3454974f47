"""What a run produced: every result received and every evaluation, saved and loaded.

A :class:`History` is saved as two files written atomically (temporary file, fsync,
rename): ``<stem>.npz`` with the arrays and ``<stem>.json`` with the metadata and the
outcome infos. One SHA-256, stored in the JSON, covers both: the JSON's own content
(without the digest) and the npz's arrays. Any edit, deletion, truncation or a pair
that does not belong together is a ``ValueError`` naming the file on load.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_agents.core.protocol import Modality, Result
from lfd_envs.records import Trajectory
from lfd_envs.storage import atomic_write, to_jsonable

#: Version 2: one digest over JSON and npz (version 1 covered the npz only).
FORMAT_VERSION = 2
_KEYS = ("format_version", "digest", "metadata", "results")
_ARRAYS = (
    "test_contexts",
    "eval_n_results",
    "eval_n_demonstrations",
    "eval_n_executions",
    "eval_costs",
    "result_contexts",
    "result_costs",
)


@dataclass(frozen=True)
class ResultRecord:
    """One result as stored in a history (the agent's :class:`Result` minus the query object)."""

    index: int
    query_number: int | None
    modality: Modality
    context: NDArray[np.float64]
    task_cost: float
    trajectory: Trajectory
    info: Mapping[str, Any]
    query_info: Mapping[str, Any]

    @classmethod
    def from_result(cls, index: int, result: Result) -> ResultRecord:
        """Record ``result``, the ``index``-th the agent received."""
        query = result.query
        return cls(
            index=index,
            query_number=None if query is None else query.number,
            modality=result.modality,
            context=np.array(result.context),
            task_cost=float(result.task_cost),
            trajectory=result.trajectory,
            info=to_jsonable(dict(result.info)),
            query_info={} if query is None else to_jsonable(dict(query.info)),
        )


@dataclass
class History:
    """Results and evaluations of one run of :func:`lfd_agents.run`.

    Attributes
    ----------
    results : list of ResultRecord
        Every result the agent received, in order (initial demonstrations first).
    test_contexts : ndarray of shape (n_test, n_context)
        Contexts at which ``agent.predict`` was evaluated.
    eval_n_results, eval_n_demonstrations, eval_n_executions : ndarray of shape (n_eval,)
        How many results (all, demonstrations, executions) the agent had at each evaluation.
    eval_costs : ndarray of shape (n_eval, n_test)
        Task cost of the predicted movement at every test context.
    metadata : dict
        Agent, environment, seed, budget and any run settings (JSON types).
    """

    results: list[ResultRecord] = field(default_factory=list)
    test_contexts: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    eval_n_results: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    eval_n_demonstrations: NDArray[np.int64] = field(
        default_factory=lambda: np.zeros(0, dtype=np.int64)
    )
    eval_n_executions: NDArray[np.int64] = field(
        default_factory=lambda: np.zeros(0, dtype=np.int64)
    )
    eval_costs: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    metadata: dict[str, Any] = field(default_factory=dict)

    # ------------------------------------------------------------- building
    def add_evaluation(self, n_demonstrations: int, n_executions: int, costs: ArrayLike) -> None:
        """Append one evaluation (costs at every test context)."""
        costs_row = np.asarray(costs, dtype=np.float64).reshape(1, -1)
        self.eval_n_results = np.append(self.eval_n_results, n_demonstrations + n_executions)
        self.eval_n_demonstrations = np.append(self.eval_n_demonstrations, n_demonstrations)
        self.eval_n_executions = np.append(self.eval_n_executions, n_executions)
        self.eval_costs = (
            costs_row if self.eval_costs.size == 0 else np.vstack([self.eval_costs, costs_row])
        )

    def __repr__(self) -> str:
        meta = self.metadata
        last = f", last mean cost {self.mean_eval_costs[-1]:.4g}" if self.eval_costs.size else ""
        return (
            f"History(agent={meta.get('agent', '?')}, env={meta.get('env', '?')}, "
            f"seed={meta.get('seed')}, {len(self.results)} results, "
            f"{len(self.eval_n_results)} evaluations on {len(self.test_contexts)} contexts{last})"
        )

    def evaluation_summary(self) -> dict[str, Any]:
        """The evaluations as JSON-able lists: counts, per-context and mean costs."""
        return {
            "eval_n_results": self.eval_n_results.tolist(),
            "eval_n_demonstrations": self.eval_n_demonstrations.tolist(),
            "eval_n_executions": self.eval_n_executions.tolist(),
            "eval_costs": np.asarray(self.eval_costs).tolist(),
            "mean_eval_costs": self.mean_eval_costs.tolist(),
        }

    # --------------------------------------------------------------- queries
    @property
    def mean_eval_costs(self) -> NDArray[np.float64]:
        """Mean task cost over the test contexts at every evaluation, shape (n_eval,)."""
        return self.eval_costs.mean(axis=1) if self.eval_costs.size else np.zeros(0)

    @property
    def result_costs(self) -> NDArray[np.float64]:
        """Task cost of every result received, shape (n_results,)."""
        return np.array([r.task_cost for r in self.results])

    @property
    def result_contexts(self) -> NDArray[np.float64]:
        """Context of every result received, shape (n_results, n_context)."""
        return np.array([r.context for r in self.results])

    @property
    def modalities(self) -> list[Modality]:
        """Modality of every result received."""
        return [r.modality for r in self.results]

    # ------------------------------------------------------------ save/load
    def save(self, path: str | os.PathLike[str]) -> tuple[Path, Path]:
        """Write ``<path>.npz`` and ``<path>.json`` atomically; returns both paths."""
        stem = Path(path)
        if stem.suffix in (".npz", ".json"):
            stem = stem.with_suffix("")
        stem.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, Any] = {
            "test_contexts": np.asarray(self.test_contexts, dtype=np.float64),
            "eval_n_results": np.asarray(self.eval_n_results, dtype=np.int64),
            "eval_n_demonstrations": np.asarray(self.eval_n_demonstrations, dtype=np.int64),
            "eval_n_executions": np.asarray(self.eval_n_executions, dtype=np.int64),
            "eval_costs": np.asarray(self.eval_costs, dtype=np.float64),
            "result_contexts": self.result_contexts if self.results else np.zeros((0, 0)),
            "result_costs": self.result_costs,
        }
        records = []
        for k, record in enumerate(self.results):
            arrays[f"trajectory_{k}_time"] = np.asarray(record.trajectory.time)
            arrays[f"trajectory_{k}_values"] = np.asarray(record.trajectory.values)
            records.append(
                {
                    "index": record.index,
                    "query_number": record.query_number,
                    "modality": record.modality.value,
                    "columns": list(record.trajectory.columns),
                    "movement_columns": to_jsonable(record.trajectory.movement_columns),
                    "info": to_jsonable(record.info),
                    "query_info": to_jsonable(record.query_info),
                }
            )
        npz_path = stem.with_name(stem.name + ".npz")
        json_path = stem.with_name(stem.name + ".json")
        atomic_write(npz_path, lambda handle: np.savez_compressed(handle, **arrays))
        payload = {
            "format_version": FORMAT_VERSION,
            "metadata": to_jsonable(self.metadata),
            "results": records,
        }
        payload["digest"] = _digest(payload, arrays)
        text = json.dumps(payload, indent=1, allow_nan=True).encode()
        atomic_write(json_path, lambda handle: handle.write(text))
        return npz_path, json_path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> History:
        """Read a history written by :meth:`save` (``path`` with or without suffix).

        Raises
        ------
        ValueError
            Naming the file, if either file is missing, truncated or not of this format,
            lacks an entry, or was changed after :meth:`save` (the digest over both
            differs), or if the two do not belong together.
        """
        stem = Path(path)
        if stem.suffix in (".npz", ".json"):
            stem = stem.with_suffix("")
        npz_path = stem.with_name(stem.name + ".npz")
        json_path = stem.with_name(stem.name + ".json")
        payload = _read_payload(json_path)
        arrays = _read_arrays(npz_path, len(payload["results"]))
        if (
            _digest({k: v for k, v in payload.items() if k != "digest"}, arrays)
            != payload["digest"]
        ):
            raise ValueError(
                f"{json_path} and {npz_path} do not match their digest: one of them was "
                "edited, or they do not belong together; re-run to write them again"
            )
        return cls._from_files(payload, arrays)

    @classmethod
    def _from_files(cls, payload: dict[str, Any], arrays: dict[str, NDArray[Any]]) -> History:
        """Build the history from checked file contents."""
        results = []
        for k, entry in enumerate(payload["results"]):
            movement = entry.get("movement_columns")
            trajectory = Trajectory(
                arrays[f"trajectory_{k}_time"],
                arrays[f"trajectory_{k}_values"],
                tuple(entry["columns"]),
                None if movement is None else tuple(movement),
            )
            results.append(
                ResultRecord(
                    index=int(entry["index"]),
                    query_number=entry["query_number"],
                    modality=Modality(entry["modality"]),
                    context=np.array(arrays["result_contexts"][k]),
                    task_cost=float(arrays["result_costs"][k]),
                    trajectory=trajectory,
                    info=entry["info"],
                    query_info=entry["query_info"],
                )
            )
        return cls(
            results=results,
            test_contexts=np.array(arrays["test_contexts"]),
            eval_n_results=np.array(arrays["eval_n_results"]),
            eval_n_demonstrations=np.array(arrays["eval_n_demonstrations"]),
            eval_n_executions=np.array(arrays["eval_n_executions"]),
            eval_costs=np.array(arrays["eval_costs"]),
            metadata=payload["metadata"],
        )


def _digest(payload: Mapping[str, Any], arrays: Mapping[str, NDArray[Any]]) -> str:
    """SHA-256 of the JSON payload (canonical, without its digest) and of every array."""
    digest = hashlib.sha256(json.dumps(payload, sort_keys=True, allow_nan=True).encode())
    for key in sorted(arrays):
        array = np.ascontiguousarray(arrays[key])
        digest.update(f"{key}:{array.dtype.str}:{array.shape}".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def _read_payload(path: Path) -> dict[str, Any]:
    """The JSON half of a history, with its keys checked."""
    try:
        payload = json.loads(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"{path} is missing: a history is a .json and a .npz") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{path} is not a readable history (truncated?): {error}") from None
    if not isinstance(payload, dict):
        raise ValueError(f"{path} is not a history: it holds {type(payload).__name__}")
    if payload.get("format_version") != FORMAT_VERSION:
        raise ValueError(
            f"{path} has format version {payload.get('format_version')}, expected "
            f"{FORMAT_VERSION}: re-run to write it with this version"
        )
    missing = [key for key in _KEYS if key not in payload]
    if missing or not isinstance(payload["results"], list):
        raise ValueError(f"{path} lacks the entries {missing or ['results']}: it is corrupt")
    return payload


def _read_arrays(path: Path, n_results: int) -> dict[str, NDArray[Any]]:
    """The npz half of a history, with its arrays checked."""
    try:
        with np.load(path, allow_pickle=False) as archive:
            arrays = {key: np.array(archive[key]) for key in archive.files}
    except FileNotFoundError:
        raise ValueError(f"{path} is missing: a history is a .json and a .npz") from None
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as error:
        raise ValueError(f"{path} is not a readable history (truncated?): {error}") from None
    expected = [*_ARRAYS]
    for k in range(n_results):
        expected += [f"trajectory_{k}_time", f"trajectory_{k}_values"]
    missing = [key for key in expected if key not in arrays]
    if missing:
        raise ValueError(f"{path} lacks the arrays {missing[:4]}: it is corrupt or another's")
    return arrays
