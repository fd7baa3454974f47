"""Why the active learner's cost rises after 10 requests: where it asks, and what its model does.

From a published chapter-4 summary (its per-seed requested and demonstrated contexts, kept
since the claims' re-publication) and the task's database:

* :func:`face_share`: the share of requests within ``tolerance`` of a face of the context
  box (measured on the granular runs: 97 % in 2D, against 64 % of the test contexts);
* :func:`infeasible_share`: the share of requests at contexts the teacher cannot satisfy
  (the database's flags: an analysis may read them, no learner does);
* :func:`components_along`: the BayesianProMP's components and their weights after each
  demonstration, refitted from the database's demonstrations at the run's contexts (the
  database answers a request with the entry it holds, so the refit is the run's model).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_agents.primitives.bayesian_promp import BayesianProMP
from lfd_envs.context_box import ContextBox
from lfd_envs.domains.pouring import PouringDatabase


def near_face(contexts: ArrayLike, box: ContextBox, tolerance: float = 0.05) -> NDArray[np.bool_]:
    """Whether each context (n, d) lies within ``tolerance`` of the box's width of a face."""
    points = np.atleast_2d(np.asarray(contexts, dtype=np.float64))
    width = box.high - box.low
    lower = (points - box.low) <= tolerance * width
    upper = (box.high - points) <= tolerance * width
    return np.any(lower | upper, axis=1)


def face_share(
    requested: Sequence[ArrayLike], box: ContextBox, tolerance: float = 0.05
) -> NDArray[np.float64]:
    """Per request index: the share of seeds whose request lies near a face, (n_requests,)."""
    flags = np.array([near_face(r, box, tolerance) for r in requested], dtype=float)
    return flags.mean(axis=0)


def infeasible_share(
    requested: Sequence[ArrayLike], database: PouringDatabase
) -> NDArray[np.float64]:
    """Per request index: the share of seeds whose request the teacher cannot satisfy."""
    feasible = database.feasible()
    flags = []
    for contexts in requested:
        rows = [database.nearest(c)[0] for c in np.atleast_2d(contexts)]
        flags.append(~feasible[rows])
    return np.array(flags, dtype=float).mean(axis=0)


def components_along(
    contexts: ArrayLike, database: PouringDatabase, seed: int, start: int = 2
) -> dict[str, Any]:
    """The model after each demonstration ``n >= start``: components, their weights.

    Refits :class:`~lfd_agents.BayesianProMP` (the thesis's settings, the run's seed) on the
    database's demonstrations at the first ``n`` contexts.
    """
    points = np.atleast_2d(np.asarray(contexts, dtype=np.float64))
    rows = [database.nearest(c)[0] for c in points]
    movements = database.movements[rows]
    counts, largest = [], []
    for n in range(start, len(points) + 1):
        model = BayesianProMP(random_state=seed).fit(database.contexts[rows[:n]], movements[:n])
        weights = np.asarray(model.mixture_.weights)
        counts.append(len(weights))
        largest.append(float(weights.max()))
    return {"n_components": counts, "largest_weight": largest}
