"""Teachers: the :class:`Oracle` protocol, and :class:`DatabaseOracle`, a precomputed teacher.

Every domain's scripted teacher (``lfd_envs.domains.<domain>.oracle``) implements
:class:`Oracle`. :class:`DatabaseOracle` answers from a precomputed demonstration
database (thesis 4.6.1): for reproducibility and a fair comparison the thesis
precomputes the demonstrations of the 1D and 2D pouring tasks, and every method that
requests a context receives the database's demonstration at the *nearest* database
context (the demonstrator "gives the closest demonstration"). The returned
demonstration's context is the database's, and ``info`` says which entry answered and
how far it was from the request.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from lfd_envs.database import DemonstrationDatabase
from lfd_envs.records import Demonstration, Trajectory


@runtime_checkable
class Oracle(Protocol):
    """A teacher that demonstrates a task at a requested context.

    Implementations execute their movement on a simulated robot (usually with
    :func:`lfd_envs.execute`), so the demonstration holds *recorded* states, as a
    kinesthetic demonstration would. Where a context cannot be achieved, an oracle
    returns its closest attempt and says so in ``info``.
    """

    def demonstrate(self, context: ArrayLike, rng: np.random.Generator) -> Demonstration:
        """Demonstrate the task at ``context``; ``rng`` drives any human-like variability."""
        ...


class FixedDurationOracle:
    """A teacher whose demonstrations last ``duration`` seconds.

    For teachers whose ``demonstrate`` takes a ``duration`` (the rhythmic teacher of
    wiping, whose demonstrations are long by default): ``demonstrate(context, rng)``
    calls ``oracle.demonstrate(context, rng, duration=duration)``.
    """

    def __init__(self, oracle: Any, duration: float) -> None:
        self.oracle = oracle
        self.duration = duration

    def demonstrate(self, context: ArrayLike, rng: np.random.Generator) -> Demonstration:
        """The teacher's demonstration at ``context``, ``duration`` seconds long."""
        demonstration: Demonstration = self.oracle.demonstrate(context, rng, duration=self.duration)
        return demonstration


class DatabaseOracle:
    """Answer ``demonstrate(context)`` with the nearest entry of ``database``.

    The demonstration's ``commanded`` movement is the entry's ``database.commanded``
    (columns ``database.commanded_columns``) where the database keeps one, else None.

    Parameters
    ----------
    database : DemonstrationDatabase
        Contexts (n, n_context), movements (n, T, D) sampled at ``time`` with
        ``columns``, task costs and (where it has them) outcome counts.
    scale : array-like of shape (n_context,), optional
        Per-dimension scale of the nearest-neighbour distance (default 1).
    """

    def __init__(self, database: DemonstrationDatabase, *, scale: ArrayLike | None = None) -> None:
        contexts = np.asarray(database.contexts, dtype=np.float64)
        if contexts.ndim != 2 or contexts.shape[0] == 0:
            raise ValueError(
                f"database.contexts must be (n >= 1, n_context), found {contexts.shape}"
            )
        self.database = database
        self.scale = np.ones(contexts.shape[1]) if scale is None else np.asarray(scale, float)
        if self.scale.shape != (contexts.shape[1],) or np.any(self.scale <= 0):
            raise ValueError(f"scale must be {contexts.shape[1]} positive values, found {scale!r}")

    def nearest(self, context: ArrayLike) -> tuple[int, float]:
        """Index of the nearest database context and its (scaled) distance."""
        return self.database.nearest(context, scale=self.scale)

    def demonstrate(self, context: ArrayLike, rng: np.random.Generator) -> Demonstration:
        """The nearest entry as a demonstration (``rng`` is unused: the data is fixed)."""
        index, distance = self.nearest(context)
        db = self.database
        outcomes = getattr(db, "outcomes", {})
        info: dict[str, object] = {k: int(v[index]) for k, v in outcomes.items()}
        info.update(
            {
                "database_index": index,
                "requested_context": np.asarray(context, dtype=np.float64).tolist(),
                "distance": distance,
            }
        )
        # The teacher's commanded movement, where the database keeps it.
        commanded = getattr(db, "commanded", None)
        return Demonstration(
            context=db.contexts[index],
            trajectory=Trajectory(db.time, db.movements[index], db.columns),
            task_cost=float(db.task_costs[index]),
            info=info,
            commanded=None
            if commanded is None
            else Trajectory(db.time, commanded[index], db.commanded_columns),  # type: ignore[attr-defined]
        )
