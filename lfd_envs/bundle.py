"""Task bundles: everything experiments and benchmarks need to know of one task, in one place.

A domain (``lfd_envs/domains/<domain>/``) declares one :class:`TaskBundle` per task it
offers, in its ``bundle`` module's ``TASKS``: the env id and how Gymnasium makes it, the
task (its context box and movement spec), the test contexts an evaluation uses, the
unit of the task cost, the demonstration database of the thesis's experiments
(:class:`DatabaseKind`: how it is built, its version) and the settings of the
reinforcement-learning comparison (:class:`RLSettings`). The experiments of
``lfd_agents`` read a task only through its bundle
(:func:`lfd_envs.registration.task_bundle`), so a new task needs its domain folder and one
line in :data:`lfd_envs.registration.DOMAINS` (or one call of
:func:`lfd_envs.registration.register_task`): see ``docs/adding-a-task.md``.

Bundles are data: learners are named by kind (:class:`LearnerSpec`) and built by
``lfd_agents`` (``lfd_envs`` never imports ``lfd_agents``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from types import MappingProxyType
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from lfd_envs.context_box import ContextBox
from lfd_envs.database import DemonstrationDatabase
from lfd_envs.environment import unwrap
from lfd_envs.oracle import DatabaseOracle, Oracle
from lfd_envs.task import MovementSpec, Task

#: ``test_contexts(n_test=None, database=None) -> (n, n_context)``: a task's test contexts.
TestContexts = Callable[..., NDArray[np.float64]]


def fixed_test_contexts(
    contexts: Callable[[], NDArray[np.float64]], *, spread: bool = False
) -> TestContexts:
    """The ``test_contexts`` of a task that tests on a fixed set of contexts.

    ``test_contexts(n_test)`` is the whole set (``n_test`` None), or ``n_test`` of its
    contexts: the first ones, or (``spread``) ones evenly spread along the set.
    """

    def test_contexts(
        n_test: int | None = None, database: DemonstrationDatabase | None = None
    ) -> NDArray[np.float64]:
        chosen = contexts()
        if n_test is None:
            return chosen
        if spread:
            return chosen[np.linspace(0, len(chosen) - 1, n_test).astype(int)]
        return chosen[:n_test]

    test_contexts.__doc__ = (
        f"{'Evenly spread' if spread else 'The first'} ``n_test`` of ``{contexts.__name__}()``"
        " (all by default)."
    )
    return test_contexts


@dataclass(frozen=True)
class DatabaseKind:
    """A demonstration database of a task, built by its oracle and cached by experiments.

    Attributes
    ----------
    name : str
        The kind (e.g. ``"throwing"``); with the version, the cached file's name.
    version : int
        Bumped when what the database holds changes, so that a file cached by an older
        version is never reused (``<name>-v<version>.npz`` from version 2 on).
    build : callable
        ``build(quick, n_jobs) -> DemonstrationDatabase``: the full database (the
        thesis's) or the small one of the quick variants, made with ``n_jobs`` processes.
    description : str
        One line: what the database holds.
    """

    name: str
    version: int
    build: Callable[[bool, int], DemonstrationDatabase]
    description: str = ""

    def file_name(self, quick: bool) -> str:
        """``<name>[-v<version>][_quick].npz`` (version 1 has no suffix)."""
        suffix = f"-v{self.version}" if self.version > 1 else ""
        return f"{self.name}{suffix}{'_quick' if quick else ''}.npz"

    def path(self, folder: str | Path, quick: bool) -> Path:
        """Where the database is cached in ``folder``."""
        return Path(folder) / self.file_name(quick)


@dataclass(frozen=True)
class LearnerSpec:
    """A learner from demonstration of the RL comparison, named by kind (built in lfd_agents).

    Attributes
    ----------
    kind : str
        ``"active-promp"`` (chapter 4's Bayesian ProMP with a context strategy),
        ``"active-imitation"`` (chapter 5) or ``"fmp"`` (chapter 3).
    options : mapping
        The kind's options (e.g. ``{"strategy": "random"}``).
    quick : mapping
        Options that replace them in the quick variants (cheaper searches).
    """

    kind: str
    options: Mapping[str, Any] = field(default_factory=dict)
    quick: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "options", MappingProxyType(dict(self.options)))
        object.__setattr__(self, "quick", MappingProxyType(dict(self.quick)))

    def settings(self, quick: bool) -> dict[str, Any]:
        """The options of the variant."""
        return {**self.options, **(self.quick if quick else {})}


@dataclass(frozen=True)
class RLSettings:
    """How the RL comparison treats a task (``lfd run rl-<task>``).

    Attributes
    ----------
    learners : mapping of str to LearnerSpec
        The learners from demonstration the RL methods are compared with, by label.
    n_basis : int
        RBFs per movement column of the episodic action.
    basis : {"evenly_spread", "chapter5"}
        Chapter 4's evenly spread RBFs, or chapter 5's centres from ``-2h`` to ``T + 2h``.
    demonstration_stream : (int, int)
        The contexts of the demonstrations the episodic action is scaled from, for a
        run's ``seed``: drawn by ``default_rng([seed + offset, salt])`` (from the
        database's contexts, or uniformly in the context box without a database).
    quick_test : (int, int)
        ``(n_test, first)``: the quick variant tests on the first ``first`` contexts of
        ``test_contexts(n_test)``.
    clip_movements : bool, default True
        Clip the episodic movement to the movement spec's range.
    episodic_teacher : callable, optional
        ``episodic_teacher(oracle, task) -> oracle`` answering the episodic scaling's
        demonstrations (e.g. one episode long); the task's teacher by default.
    n_test : int, optional
        Test contexts of the comparison (``test_contexts(n_test)``): those of the chapter
        study its learners' yardstick comes from; the whole test set by default.
    reference : str, optional
        The learner whose median cost is the yardstick (rollouts to match); the first
        of ``learners`` by default.
    spread : float, default 2.0
        The episodic action's scale in standard deviations of the demonstrations' weights
        (:meth:`EpisodicEnv.from_demonstrations`).
    cma_sigma0 : float, default 0.3
        CMA-ES's initial step size in action units.
    cma_contexts : int, default 4
        Contexts per generation of the contextual CMA-ES.
    episodic_log_std : float, default -1.2
        The episodic PPO's initial log standard deviation (SB3's ``log_std_init``).
    """

    learners: Mapping[str, LearnerSpec]
    n_basis: int
    basis: str
    demonstration_stream: tuple[int, int]
    quick_test: tuple[int, int] = (2, 2)
    clip_movements: bool = True
    episodic_teacher: Callable[[Any, Task], Any] | None = None
    n_test: int | None = None
    reference: str | None = None
    spread: float = 2.0
    cma_sigma0: float = 0.3
    cma_contexts: int = 4
    episodic_log_std: float = -1.2

    def __post_init__(self) -> None:
        if self.basis not in ("evenly_spread", "chapter5"):
            raise ValueError(f"basis must be 'evenly_spread' or 'chapter5', found {self.basis!r}")
        if self.reference is not None and self.reference not in self.learners:
            raise ValueError(
                f"reference must be one of the learners {sorted(self.learners)}, "
                f"found {self.reference!r}"
            )
        for name in ("spread", "cma_sigma0"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, found {value!r}")
        if int(self.cma_contexts) != self.cma_contexts or self.cma_contexts < 1:
            raise ValueError(
                f"cma_contexts must be a positive integer, found {self.cma_contexts!r}"
            )

    @property
    def reference_learner(self) -> str:
        """The learner of the yardstick: ``reference``, or the first of ``learners``."""
        return self.reference if self.reference is not None else next(iter(self.learners))
        object.__setattr__(self, "learners", MappingProxyType(dict(self.learners)))


@dataclass(frozen=True)
class TaskBundle:
    """What experiments and benchmarks need to know of one task (see the module docstring).

    Attributes
    ----------
    name : str
        Short name used by experiments and files (``"pouring1d"``, ``"throwing"``).
    env_id : str
        The Gymnasium id (``"lfd/PandaThrowing-v1"``).
    entry_point : str or callable
        What ``gym.make`` calls (a ``"module:function"`` string keeps registration cheap).
    max_episode_steps : int or None
        Gymnasium's ``TimeLimit``.
    make_task : callable
        ``make_task() -> Task``: a task object (no model built), for its context box and
        movement spec.
    test_contexts : callable
        ``test_contexts(n_test=None, database=None) -> (n, n_context)``: the contexts an
        evaluation uses (the thesis's grid or set; ``n_test`` asks for fewer; tasks whose
        test set is a subset of the database's contexts need ``database``).
    cost_unit : str
        Unit of the task cost (``"m"``, ``"balls"``, ...).
    description : str
        One line for listings.
    database : DatabaseKind, optional
        The demonstration database of the experiments.
    rl : RLSettings, optional
        The RL comparison's settings (None: the task is not in the comparison).
    object_columns : tuple of str
        Recorded columns of the task's object that robot-object learners model (throwing:
        the can's position), appended to the movement's columns.
    env_kwargs : mapping
        Keyword arguments of the registration.
    """

    name: str
    env_id: str
    entry_point: str | Callable[..., gym.Env[Any, Any]]
    max_episode_steps: int | None
    make_task: Callable[[], Task]
    test_contexts: TestContexts
    cost_unit: str
    description: str = ""
    database: DatabaseKind | None = None
    rl: RLSettings | None = None
    object_columns: tuple[str, ...] = ()
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)

    @cached_property
    def task(self) -> Task:
        """One task object of the bundle (built once; read, never stepped)."""
        return self.make_task()

    @property
    def context_box(self) -> ContextBox:
        """The task's contexts."""
        box = self.task.context_box
        return ContextBox(box.low, box.high, owner=self.env_id, name=box.name)

    @property
    def movement_spec(self) -> MovementSpec:
        """What the task's movement is made of (columns, range, the thesis's sample times)."""
        return self.task.movement_spec

    def make_env(self, **kwargs: Any) -> gym.Env[Any, Any]:
        """``gym.make(env_id, **kwargs)``."""
        return gym.make(self.env_id, **kwargs)

    def teacher(
        self, database: DemonstrationDatabase | None = None, env: gym.Env[Any, Any] | None = None
    ) -> Oracle:
        """Who demonstrates: the database's nearest entry, or the oracle of ``env`` (a new one)."""
        if database is not None:
            return DatabaseOracle(database)
        oracle = unwrap(self.make_env() if env is None else env).oracle
        if oracle is None:
            raise RuntimeError(f"{self.env_id} has no oracle and no database was given")
        return oracle

    def draw_contexts(
        self,
        n: int,
        seed: int,
        salt: int,
        database: DemonstrationDatabase | None = None,
    ) -> NDArray[np.float64]:
        """``n`` contexts from the stream ``default_rng([seed, salt])``.

        Without replacement from the database's contexts when there is one, else
        uniformly in the context box: how experiments draw initial demonstrations.
        """
        rng = np.random.default_rng([seed, salt])
        if database is not None:
            contexts = np.asarray(database.contexts)
            return contexts[rng.choice(len(contexts), size=n, replace=False)]
        return self.context_box.sample(rng, n)
