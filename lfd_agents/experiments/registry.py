"""The registry of experiments: each study module registers its own (``lfd list``, ``lfd run``).

A study decorates the builder of each of its experiments (the first line of the
builder's docstring is the experiment's description in ``lfd list``)::

    @experiment("fig-5.4", chapter="5", figure="Fig. 5.4", seeds=20, quick_seeds=2)
    def _fig_5_4(*, quick, seeds, out, n_jobs) -> Experiment:
        '''Active imitation vs Random and Min-Lik (Fig. 5.4).'''

or, for an experiment it makes for every task that supports it (the RL comparison's
``rl-<task>``), decorates a function of the task's bundle with :func:`per_task`: it
returns the :class:`ExperimentInfo` of that task, or None. :func:`experiments` lists
them all, importing the study modules of :data:`STUDIES` first and asking each
:func:`per_task` function about every registered task
(:func:`lfd_envs.registration.task_bundles`, a user's own included);
:func:`build` makes the :class:`~lfd_agents.core.sweep.Experiment` of a name for the
chosen variant.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from lfd_agents.core.sweep import Experiment
from lfd_envs.bundle import TaskBundle
from lfd_envs.registration import task_bundles

#: ``builder(quick=, seeds=, out=, n_jobs=) -> Experiment``.
Builder = Callable[..., Experiment]

#: The study modules, imported by :func:`experiments` (each registers its experiments).
STUDIES = (
    "lfd_agents.experiments.rhythmic.study",
    "lfd_agents.experiments.pouring.study",
    "lfd_agents.experiments.throwing.study",
    "lfd_agents.experiments.rl_comparison.study",
)


@dataclass(frozen=True)
class ExperimentInfo:
    """One registered experiment.

    Attributes
    ----------
    name : str
        ``lfd run <name>``; its folder under ``--out``.
    chapter : str
        The thesis chapter (``"3"``, ``"4"``, ``"5"``) or ``"RL"``.
    description : str
        One line for ``lfd list``.
    builder : callable
        ``builder(quick=..., seeds=..., out=..., n_jobs=...) -> Experiment``.
    figure : str or None
        What of the thesis it reproduces (``"Fig. 4.7"``, ``"Table 3.1"``), for reports.
    seeds : int or None
        Seeds of the full experiment (None: one computation, no seed sweep).
    quick_seeds : int or None
        Seeds of the quick variant.
    study : str
        The module that registered it.
    """

    name: str
    chapter: str
    description: str
    builder: Builder
    figure: str | None = None
    seeds: int | None = None
    quick_seeds: int | None = None
    study: str = ""

    def seed_range(self, quick: bool, seeds: int | None) -> range:
        """``range(n)`` of the variant's seeds (``seeds`` overrides the default)."""
        default = self.quick_seeds if quick else self.seeds
        n = default if seeds is None else seeds
        if n is None:
            return range(1)
        if isinstance(n, bool) or int(n) != n or n < 1:
            raise ValueError(f"seeds must be a positive integer, found {n!r}")
        return range(int(n))


#: Every registered experiment, by name, in registration order.
EXPERIMENTS: dict[str, ExperimentInfo] = {}
#: Functions ``task_experiment(bundle) -> ExperimentInfo | None`` (:func:`per_task`).
PER_TASK: list[Callable[[TaskBundle], ExperimentInfo | None]] = []
#: Names of the experiments made by :data:`PER_TASK` functions, with their task's name.
_MADE_FOR: dict[str, str] = {}


def register(info: ExperimentInfo) -> ExperimentInfo:
    """Register ``info`` (the same name twice is refused unless it is the same builder).

    Raises
    ------
    ValueError
        If another experiment has that name.
    """
    known = EXPERIMENTS.get(info.name)
    if known is not None and known.builder is not info.builder:
        raise ValueError(f"experiment {info.name!r} is registered already, by {known.study}")
    EXPERIMENTS[info.name] = info
    return info


def experiment(
    name: str,
    *,
    chapter: str,
    figure: str | None = None,
    seeds: int | None = None,
    quick_seeds: int | None = None,
    description: str | None = None,
) -> Callable[[Builder], Builder]:
    """Register the decorated builder as the experiment ``name`` (see :class:`ExperimentInfo`).

    ``description`` defaults to the first line of the builder's docstring.

    Raises
    ------
    ValueError
        If the builder has neither a description nor a docstring.
    """

    def decorate(builder: Builder) -> Builder:
        text = description or (builder.__doc__ or "").strip().split("\n")[0].rstrip(".")
        if not text:
            raise ValueError(f"experiment {name!r}: give a description or a docstring")
        register(
            ExperimentInfo(
                name=name,
                chapter=chapter,
                description=text,
                builder=builder,
                figure=figure,
                seeds=seeds,
                quick_seeds=quick_seeds,
                study=builder.__module__,
            )
        )
        return builder

    return decorate


def per_task(
    function: Callable[[TaskBundle], ExperimentInfo | None],
) -> Callable[[TaskBundle], ExperimentInfo | None]:
    """Register ``function(bundle) -> ExperimentInfo or None``: an experiment per task."""
    if function not in PER_TASK:
        PER_TASK.append(function)
    return function


def experiments() -> dict[str, ExperimentInfo]:
    """Every experiment: the studies' own, then those made for each registered task."""
    for module in STUDIES:
        importlib.import_module(module)
    bundles = task_bundles()
    for name, task in list(_MADE_FOR.items()):  # a task unregistered since
        if task not in bundles:
            del EXPERIMENTS[name], _MADE_FOR[name]
    for function in PER_TASK:
        for bundle in bundles.values():
            info = function(bundle)
            if info is not None and info.name not in EXPERIMENTS:
                register(info)
                _MADE_FOR[info.name] = bundle.name
    return dict(EXPERIMENTS)


def build(
    name: str,
    *,
    quick: bool = False,
    seeds: int | None = None,
    out: str | Path = "lfd-output",
    n_jobs: int = 1,
) -> Experiment:
    """The experiment ``name`` (``lfd list`` names them) for this variant.

    Parameters
    ----------
    name : str
    quick : bool, default False
        The small variant (minutes on one core).
    seeds : int, optional
        Number of seeds (``range(seeds)``); the experiment's default otherwise.
        Ignored by experiments that are one computation.
    out : path, default "lfd-output"
        Output folder (databases are cached in ``<out>/databases``).
    n_jobs : int, default 1
        Processes for building a missing database.

    Raises
    ------
    ValueError
        For an unknown name (naming the known ones) or a bad number of seeds.
    """
    known = experiments()
    if name not in known:
        raise ValueError(f"unknown experiment {name!r}; `lfd list` shows them: {sorted(known)}")
    info = known[name]
    return info.builder(
        quick=quick, seeds=info.seed_range(quick, seeds), out=Path(out), n_jobs=n_jobs
    )
