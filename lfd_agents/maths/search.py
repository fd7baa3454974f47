"""The one search of the agents: where a score is highest, over candidates, uniformly or by TPE.

Every agent that chooses where to ask or what to try (the strategies of chapter 4, the
imitation and intrinsic-motivation requests of chapter 5) maximises a score with
:func:`maximise`:

* ``"grid"``: the best of a finite candidate set (the thesis's database contexts), the
  score evaluated once on all of them;
* ``"uniform"``: no score at all, a uniformly random candidate or point of the space
  (the Random baselines);
* ``"tpe"``: hyperopt's tree-structured Parzen estimator over a :class:`SearchSpace` of
  uniform and normal dimensions (the thesis's 3D and chapter-5 searches, 100
  evaluations), seeded from the caller's generator.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Literal, NamedTuple

import numpy as np
from hyperopt import STATUS_OK, Trials, fmin, hp, tpe
from numpy.typing import ArrayLike, NDArray

from lfd_agents._validation import seed_from
from lfd_envs.context_box import ContextBox
from lfd_envs.validation import check_int, check_matrix

Method = Literal["grid", "uniform", "tpe"]
#: ``score(points (m, d)) -> (m,)``, higher is better.
Score = Callable[[NDArray[np.float64]], NDArray[np.float64]]


@dataclass(frozen=True)
class SearchDimension:
    """One dimension of a :class:`SearchSpace`: ``uniform(low, high)`` or ``normal(mean, std)``."""

    kind: Literal["uniform", "normal"]
    first: float
    second: float

    def __post_init__(self) -> None:
        if self.kind not in ("uniform", "normal"):
            raise ValueError(f"kind must be 'uniform' or 'normal', found {self.kind!r}")
        if not (np.isfinite(self.first) and np.isfinite(self.second)):
            raise ValueError(f"a {self.kind} dimension needs finite parameters, found {self}")
        if self.kind == "uniform" and not self.first < self.second:
            raise ValueError(f"a uniform dimension needs low < high, found {self}")
        if self.kind == "normal" and not self.second > 0:
            raise ValueError(f"a normal dimension needs std > 0, found {self}")


@dataclass(frozen=True)
class SearchSpace:
    """Where TPE searches (and uniform choices sample): one prior per dimension."""

    dimensions: tuple[SearchDimension, ...]

    @classmethod
    def box(cls, box: ContextBox) -> SearchSpace:
        """Uniform over a context box."""
        return cls(
            tuple(
                SearchDimension("uniform", float(lo), float(hi))
                for lo, hi in zip(box.low, box.high, strict=True)
            )
        )

    @classmethod
    def normal(cls, means: ArrayLike, stds: ArrayLike) -> SearchSpace:
        """Independent normals (e.g. along principal components of the data)."""
        return cls(
            tuple(
                SearchDimension("normal", float(m), float(s))
                for m, s in zip(np.atleast_1d(means), np.atleast_1d(stds), strict=True)
            )
        )

    @property
    def dims(self) -> int:
        """Number of dimensions."""
        return len(self.dimensions)

    def hyperopt_space(self) -> list[Any]:
        """The space in hyperopt's terms, labels ``x0, x1, ...``."""
        out = []
        for i, dim in enumerate(self.dimensions):
            make = hp.uniform if dim.kind == "uniform" else hp.normal
            out.append(make(f"x{i}", dim.first, dim.second))
        return out


class SearchResult(NamedTuple):
    """The chosen point (d,), its score (NaN for a uniform choice) and how it was found."""

    point: NDArray[np.float64]
    score: float
    method: Method


def maximise(
    score: Score | None,
    *,
    method: Method,
    rng: np.random.Generator,
    candidates: ArrayLike | None = None,
    space: SearchSpace | None = None,
    n_evaluations: int = 100,
) -> SearchResult:
    """The point where ``score`` is highest (or a uniform choice), by ``method``.

    Parameters
    ----------
    score : callable or None
        ``score(points (m, d)) -> (m,)``; unused (may be None) for ``"uniform"``.
    method : {"grid", "uniform", "tpe"}
        See the module docstring.
    rng : numpy Generator
        Source of the uniform choice, or of the TPE seed (one integer drawn per search).
    candidates : array-like of shape (n, d), optional
        Required for ``"grid"``; for ``"uniform"``, choose among them (else sample
        ``space``, which must then be uniform).
    space : SearchSpace, optional
        Required for ``"tpe"``, and for ``"uniform"`` without candidates.
    n_evaluations : int, default 100
        TPE evaluations.
    """
    if method == "grid" or (method == "uniform" and candidates is not None):
        if candidates is None:
            raise ValueError("a grid search needs candidates")
        pool = check_matrix(candidates, name="candidates", min_rows=1, single_row=False)
        if method == "uniform":
            return SearchResult(pool[int(rng.integers(len(pool)))], float("nan"), method)
        if score is None:
            raise ValueError("a grid search needs a score")
        values = np.asarray(score(pool), dtype=np.float64)
        best = int(np.argmax(values))
        return SearchResult(pool[best], float(values[best]), method)
    if space is None:
        raise ValueError(f"a {method} search without candidates needs a SearchSpace")
    if method == "uniform":
        if any(d.kind != "uniform" for d in space.dimensions):
            raise ValueError("a uniform choice needs a space of uniform dimensions")
        low = np.array([d.first for d in space.dimensions])
        high = np.array([d.second for d in space.dimensions])
        return SearchResult(
            np.asarray(rng.uniform(low, high), dtype=np.float64), float("nan"), method
        )
    if method != "tpe":
        raise ValueError(f"method must be 'grid', 'uniform' or 'tpe', found {method!r}")
    if score is None:
        raise ValueError("a TPE search needs a score")
    evaluations = check_int(n_evaluations, name="n_evaluations", minimum=1)
    return _tpe(score, space, evaluations, rng)


def _tpe(
    score: Score, space: SearchSpace, n_evaluations: int, rng: np.random.Generator
) -> SearchResult:
    def loss(values: Sequence[float]) -> dict[str, Any]:
        point = np.asarray(values, dtype=np.float64)[None]
        return {"loss": -float(np.asarray(score(point))[0]), "status": STATUS_OK}

    trials = Trials()
    best = fmin(
        loss,
        space.hyperopt_space(),
        algo=tpe.suggest,
        max_evals=n_evaluations,
        trials=trials,
        rstate=np.random.default_rng(seed_from(rng)),
        show_progressbar=False,
    )
    point = np.array([best[f"x{i}"] for i in range(space.dims)], dtype=np.float64)
    return SearchResult(point, -float(trials.best_trial["result"]["loss"]), "tpe")
