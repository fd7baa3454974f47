"""The RL comparison's experiments: ``rl-<task>`` for every task with RL settings.

Each experiment runs the task's learners from demonstration and the RL methods of
:data:`~lfd_agents.experiments.rl_comparison.methods.RL_METHODS` over the seeds, and
summarises how many rollouts each RL method needs to match the best learner with
``n_demonstrations`` demonstrations.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from lfd_agents.core.history import History
from lfd_agents.core.sweep import (
    Experiment,
    RunSpec,
    experiment_folder,
    run_function,
    run_path,
)
from lfd_agents.experiments import learners
from lfd_agents.experiments.databases import DatabaseRef, ensure_database, maybe_load
from lfd_agents.experiments.registry import ExperimentInfo, per_task
from lfd_agents.experiments.rl_comparison import figures
from lfd_agents.experiments.rl_comparison import methods as rc
from lfd_envs.bundle import TaskBundle
from lfd_envs.registration import task_bundle


def _comparison(
    task: str,
    database: DatabaseRef | None,
    quick: bool,
    n_test: int | None,
    root: str | Path | None = None,
) -> rc.Comparison:
    return rc.comparison(
        task_bundle(task), database=maybe_load(database, root=root), quick=quick, n_test=n_test
    )


def _saved(history: History, folder: str, label: str, seed: int) -> dict[str, Any]:
    """Save a run's history under ``<folder>/histories``; the result names it relative to out."""
    relative = Path(folder) / "histories" / f"{label}_seed{seed}"
    history.save(run_path(relative))
    return {
        "history": relative.as_posix(),
        **history.evaluation_summary(),
        "cost": float(history.mean_eval_costs[-1]),
    }


@run_function("rl-comparison.method")
def comparison_run(
    *,
    task: str,
    label: str,
    seed: int,
    n_demonstrations: int,
    database: DatabaseRef | None,
    quick: bool,
    n_test: int | None,
    folder: str,
    rl: dict[str, int] | None = None,
) -> dict:
    """One method of the comparison on one seed, its history saved in ``folder``.

    ``folder`` is relative to the experiments' ``out`` folder
    (:func:`~lfd_agents.core.sweep.run_path`).

    ``label`` is a learner from demonstration of the task (``rl`` None), or one of
    :data:`~.methods.RL_METHODS` trained with ``rl`` (``budget``, ``eval_every``,
    ``n_envs``), continuing from its checkpoint in ``folder``.
    """
    setup = _comparison(task, database, quick, n_test)
    if rl is None:
        history = rc.run_learner(setup, label, seed, n_demonstrations)
    else:
        history = rc.run_rl(
            setup,
            label,
            seed,
            budget=rl["budget"],
            eval_every=rl["eval_every"],
            n_envs=rl["n_envs"],
            n_demonstrations=n_demonstrations,
            quick=quick,
            checkpoint=run_path(Path(folder) / "checkpoints" / f"{label}_seed{seed}"),
            resume=True,
        )
    return _saved(history, folder, label, seed)


def _builder(task: str) -> Any:
    def builder(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
        name = f"rl-{task}"
        bundle = task_bundle(task)
        database = (
            None
            if bundle.database is None
            else ensure_database(bundle, quick=quick, out=out, n_jobs=n_jobs)
        )
        # The runs' histories and checkpoints live in the experiment's own folder (the quick
        # variant's apart from the full one's, whose runs would resume from them), named
        # relative to out like every path of a run's arguments.
        folder = experiment_folder(name, quick)
        n_demonstrations = 3 if quick else 10
        common: dict[str, Any] = {
            "task": task,
            "n_demonstrations": n_demonstrations,
            "database": database,
            "quick": quick,
            "n_test": None,
            "folder": folder,
        }
        # One world per run (the native vector env of one world): the runner
        # parallelises across runs.
        # Quick: two rollouts, evaluated after each. With 6 rollouts evaluated every 3,
        # SAC alone took 81 s of the quick throwing run (a gradient step per env step);
        # with 2 it takes 5 s.
        rl_settings = {
            "budget": 2 if quick else 1000,
            "eval_every": 1 if quick else 100,
            "n_envs": 1,
        }
        setup = _comparison(task, database, quick, None, root=out)
        labels = list(setup.rl.learners)

        def stage(finished: Mapping[str, Any]) -> list[RunSpec]:
            runs = [
                RunSpec(label, s, comparison_run, {**common, "label": label, "seed": s})
                for label in labels
                for s in seeds
            ]
            runs += [
                RunSpec(m, s, comparison_run, {**common, "label": m, "seed": s, "rl": rl_settings})
                for m in rc.RL_METHODS
                for s in seeds
            ]
            return runs

        def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
            groups: dict[str, list[History]] = {}
            for run in runs:
                history = History.load(run_path(run["result"]["history"], out))
                groups.setdefault(run["label"], []).append(history)
            learned = {k: v for k, v in groups.items() if k in labels}
            baselines = {k: v for k, v in groups.items() if k not in labels}
            reference = rc.reference_cost(learned, n_demonstrations)
            return {
                "task": task,
                "env_id": bundle.env_id,
                "task_settings": learners.learner_settings(bundle, quick),
                "n_test": len(setup.test_contexts),
                **rl_settings,
                "n_demonstrations": n_demonstrations,
                "reference": reference,
                "rollouts_to_match": {
                    m: rc.rollouts_to_match(h, reference["cost"]) for m, h in baselines.items()
                },
                "curves": {
                    label: dict(zip(("x", "mean_cost"), map(list, rc.mean_curve(h)), strict=True))
                    for label, h in groups.items()
                },
                "cost_at_budget": {m: float(rc.mean_curve(h)[1][-1]) for m, h in baselines.items()},
            }

        settings = {
            **{k: v for k, v in common.items() if k not in ("database", "folder")},
            **rl_settings,
            "database": None if database is None else database["digest"],
        }
        return Experiment(name, settings, [stage], summarise, figures.rl_comparison, quick)

    return builder


@per_task
def rl_experiment(bundle: TaskBundle) -> ExperimentInfo | None:
    """``rl-<task>`` for a task with RL settings (None for the others)."""
    if bundle.rl is None:
        return None
    return ExperimentInfo(
        f"rl-{bundle.name}",
        "RL",
        f"RL baselines vs learning from demonstration on {bundle.name} ({bundle.env_id})",
        _builder(bundle.name),
        seeds=3,
        quick_seeds=1,
        study=__name__,
    )
