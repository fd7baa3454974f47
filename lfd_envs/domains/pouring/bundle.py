"""The pouring tasks for the experiments: the bundles of ``lfd/PandaPouring{1,2,3}D-v0/-v1``.

Thesis chapter 4 (Section 4.6.1) in two worlds: the granular one of the thesis (``-v0``,
``pouring{1,2,3}d``, costs in balls) and the liquid (``-v1``, ``liquid{1,2,3}d``, costs in
units). Test contexts: in 1D every k-th context of the database (its 100 by default),
in 2D an ``n x n`` grid of the context box (5 x 5 by default), in 3D a fixed random set
drawn from its own seed (:data:`TEST_SEED_3D`, used by nothing else; 25 by default).
Databases (thesis 4.6.1): 100 demonstrations in 1D and a 20 x 20 grid in 2D
(:func:`~lfd_envs.domains.pouring.database.database_contexts`); the quick variants' are
10 of the 1D ones and a 4 x 4 sub-grid (:func:`quick_database_contexts`); 3D
demonstrations are made on request by the oracle.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from lfd_envs.bundle import DatabaseKind, LearnerSpec, RLSettings, TaskBundle
from lfd_envs.context_box import ContextBox
from lfd_envs.database import DemonstrationDatabase
from lfd_envs.domains.pouring.database import database_contexts, make_pouring_database
from lfd_envs.domains.pouring.liquid_task import LiquidPouringTask
from lfd_envs.domains.pouring.task import GranularPouringTask

#: Seed of the 3D test contexts (used by nothing else).
TEST_SEED_3D = 20_240_406
#: The two worlds: version -> name prefix of their tasks and the unit of their costs.
WORLDS = {0: ("pouring", "balls"), 1: ("liquid", "units")}


def quick_database_contexts(dims: int) -> NDArray[np.float64]:
    """Coarse database contexts of the quick variants: 10 in 1D, a 4 x 4 sub-grid in 2D."""
    contexts = database_contexts(dims)
    if dims == 1:
        return contexts[np.linspace(0, 99, 10).astype(int)]
    keep = np.isin(np.round((contexts - 0.05) / 0.05), [0, 6, 13, 19]).all(axis=1)
    return contexts[keep]


def _make_task(dims: int, version: int) -> Callable[[], Any]:
    return (
        (lambda: GranularPouringTask(dims)) if version == 0 else (lambda: LiquidPouringTask(dims))
    )


def _test_contexts(dims: int, make_task: Callable[[], Any]) -> Callable[..., NDArray[np.float64]]:
    def test_contexts(
        n_test: int | None = None, database: DemonstrationDatabase | None = None
    ) -> NDArray[np.float64]:
        """1D: every k-th database context (about ``n_test``); 2D: a grid; 3D: a fixed set."""
        if dims == 1:
            if database is None:
                raise ValueError("the 1D pouring test contexts are the database's: pass it")
            candidates = np.asarray(database.contexts)
            step = 1 if n_test is None else max(1, len(candidates) // n_test)
            return candidates[::step]
        box = ContextBox.from_space(make_task().context_space)
        if dims == 2:
            side = 5 if n_test is None else max(2, int(round(np.sqrt(n_test))))
            return box.grid(side)
        return box.sample(np.random.default_rng(TEST_SEED_3D), n_test or 25)

    return test_contexts


def _database(dims: int, version: int) -> DatabaseKind | None:
    if dims == 3:
        return None

    def build(quick: bool, n_jobs: int) -> DemonstrationDatabase:
        contexts = quick_database_contexts(dims) if quick else None
        return make_pouring_database(dims, version=version, contexts=contexts, n_jobs=n_jobs)

    size = "100 fills" if dims == 1 else "a 20 x 20 grid of fills and targets"
    # Granular v2: the teacher's stop rule fitted by scripts/fit_pouring_stops.py.
    kind_version = 2 if version == 0 else 1
    return DatabaseKind(
        f"{WORLDS[version][0]}{dims}d", kind_version, build, f"the oracle at {size}"
    )


def _rl(dims: int) -> RLSettings:
    """The RL comparison on the liquid world: Bayesian ProMPs with active and random contexts.

    The yardstick is the active learner's (chapter 4's method); the test contexts are the
    liquid study's (``liquid-<d>d``: 25 of the 100 database fills in 1D, the 5 x 5 grid in
    2D, 25 drawn in 3D), so the comparison's learners are evaluated as there.
    """
    return RLSettings(
        learners={
            f"BayesianProMP-{strategy}": LearnerSpec(
                "active-promp", {"strategy": strategy, "n_evaluations": 100}, {"n_evaluations": 15}
            )
            for strategy in ("active", "random")
        },
        n_basis=20,
        basis="evenly_spread",
        demonstration_stream=(1000, 4),
        quick_test=(4, 2),
        n_test=LIQUID_1D_TEST if dims == 1 else None,
        spread=_EXPLORATION[dims][0],
        cma_sigma0=_EXPLORATION[dims][1],
        episodic_log_std=_EXPLORATION[dims][2],
    )


#: The episodic searches' exploration per context dimension, chosen by scripts/tune_rl.py on
#: 3 development contexts (docs/results/rl-tuning: the scale and sigma0 of the best per-context
#: CMA-ES after 300 rollouts each, then the episodic PPO's best step at that scale after
#: 1000). 1D: every setting within 1.1 % (18.33-18.53 units; the PPO 18.93-18.97), the rule's
#: pick kept. 2D: CMA-ES 1.27 units at sigma0 1 (2.12 at 0.1), the PPO 3.09 at 0.1. 3D:
#: CMA-ES 3.21 at sigma0 1 (3.89 at 0.1), the PPO 5.17 at 0.1.
#: (spread, cma_sigma0, episodic_log_std) per context dimension.
_EXPLORATION: dict[int, tuple[float, float, float]] = {
    1: (4.0, 1.0, 0.0),
    2: (2.0, 1.0, -2.303),
    3: (2.0, 1.0, -2.303),
}


#: Test contexts of the 1D liquid world's evaluations (every 4th of the 100 database fills);
#: the ``liquid-1d`` study and the RL comparison share them.
LIQUID_1D_TEST = 25


def _bundle(dims: int, version: int) -> TaskBundle:
    world, unit = WORLDS[version]
    name = "liquid" if version else "balls"
    make_task = _make_task(dims, version)
    return TaskBundle(
        name=f"{world}{dims}d",
        env_id=f"lfd/PandaPouring{dims}D-v{version}",
        entry_point=f"lfd_envs.domains.pouring:make_{'liquid_' if version else ''}pouring_{dims}d",
        # 7 s at 25 Hz (a 6 s movement, then 1 s for the pour to settle).
        max_episode_steps=175,
        make_task=make_task,
        test_contexts=_test_contexts(dims, make_task),
        cost_unit=unit,
        description=f"pour {name}, {dims}D context (chapter 4)",
        database=_database(dims, version),
        rl=_rl(dims) if version == 1 else None,
    )


#: The domain's tasks (registered by ``import lfd_envs``): v0 then v1, 1D to 3D.
TASKS = tuple(_bundle(dims, version) for version in (0, 1) for dims in (1, 2, 3))
