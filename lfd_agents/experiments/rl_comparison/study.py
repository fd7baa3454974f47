"""The RL comparison's experiments: ``rl-<task>`` for every task with RL settings.

Each experiment runs the task's learners from demonstration (every seed, 20
demonstrations) and the RL methods of
:data:`~lfd_agents.experiments.rl_comparison.methods.RL_METHODS` at :data:`BUDGETS` (CMA-ES
on every seed, the SB3 methods on the first :data:`SB3_SEEDS`; default 5 seeds), and
summarises (:func:`summarise_comparison`) how many rollouts each RL method needs for its
median test cost to reach the median of the task's reference learner (the package's active
learner; wiping: the FMP after its one demonstration) after 20 demonstrations, with a
bootstrap interval over seeds. Fewer seeds (``--seeds``) give a summary marked
``partial``; ``--seeds 5 --resume`` later adds the rest.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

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
from lfd_agents.experiments.statistics import quartiles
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


#: Full budgets: (rollouts, evaluation every) per RL method. CMA-ES-per-context's rollouts
#: are summed over the test contexts.
BUDGETS = {
    "CMA-ES": (5000, 250),
    "CMA-ES-per-context": (5000, 250),
    "PPO-episodic": (5000, 250),
    "PPO": (2000, 100),
    "SAC": (300, 25),
}
#: Seeds of the SB3 methods (at most; the learners and CMA-ES run every seed).
SB3_SEEDS = 3
#: The experiment's default seeds (the learners' and CMA-ES's): a summary with fewer is
#: ``partial``.
N_SEEDS = 5
#: Oracle demonstrations the episodic action is scaled from (full run).
EPISODIC_DEMONSTRATIONS = 10


def rl_settings(method: str, quick: bool) -> dict[str, Any]:
    """A method's ``rl`` arguments of :func:`comparison_run` (budget, evaluations, worlds).

    Quick: one generation of 4 for CMA-ES (with 4 contexts: 16 rollouts; per context,
    4 per quick test context), two rollouts for the others, evaluated after each. With 6
    rollouts evaluated every 3, SAC alone took 81 s of the quick throwing run (a gradient
    step per env step); with 2 it takes 5 s.
    """
    if method not in rc.RL_METHODS:
        raise ValueError(f"method must be one of {rc.RL_METHODS}, found {method!r}")
    cma = method in rc.CMA_METHODS
    if quick:
        budget, every = (16, 16) if method == "CMA-ES" else (8, 8) if cma else (2, 1)
    else:
        budget, every = BUDGETS[method]
    settings: dict[str, Any] = {
        "budget": budget,
        "eval_every": every,
        # The step-based PPO on 8 worlds of the native vector env (one process; its policy
        # answers 8 observations per forward pass: 3440 against 1730 env steps/s on
        # throwing, one thread, 2048 transitions per update either way); SAC on one, its
        # gradient step per env step (the replay ratio) as SB3's default. The runner
        # parallelises across runs.
        "n_envs": (2 if quick else 8) if method == "PPO" else 1,
        "n_demonstrations": 3 if quick else EPISODIC_DEMONSTRATIONS,
    }
    if cma:
        settings["popsize"] = 4 if quick else None
    return settings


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
    rl: dict[str, Any] | None = None,
) -> dict:
    """One method of the comparison on one seed, its history saved in ``folder``.

    ``folder`` is relative to the experiments' ``out`` folder
    (:func:`~lfd_agents.core.sweep.run_path`).

    ``label`` is a learner from demonstration of the task (``rl`` None; ``n_demonstrations``
    demonstrations), or one of :data:`~.methods.RL_METHODS` trained with ``rl``
    (:func:`rl_settings`), continuing from its checkpoint in ``folder``.
    """
    setup = _comparison(task, database, quick, n_test)
    checkpoint = run_path(Path(folder) / "checkpoints" / f"{label}_seed{seed}")
    if rl is None:
        history = rc.run_learner(setup, label, seed, n_demonstrations)
    elif label in rc.CMA_METHODS:
        history = rc.run_cma(
            setup,
            label,
            seed,
            budget=rl["budget"],
            eval_every=rl["eval_every"],
            n_demonstrations=rl["n_demonstrations"],
            popsize=rl["popsize"],
            checkpoint=checkpoint,
            resume=True,
        )
    else:
        history = rc.run_rl(
            setup,
            label,
            seed,
            budget=rl["budget"],
            eval_every=rl["eval_every"],
            n_envs=rl["n_envs"],
            n_demonstrations=rl["n_demonstrations"],
            quick=quick,
            checkpoint=checkpoint,
            resume=True,
        )
    return _saved(history, folder, label, seed)


def summarise_comparison(
    groups: Mapping[str, list[History]],
    reference: str,
    n_demonstrations: int,
    wall_s: Mapping[str, list[float]],
    planned_seeds: Mapping[str, int],
) -> dict[str, Any]:
    """The comparison's statistics from its runs' histories, by label (learners and RL).

    * ``reference``: the yardstick, the median over seeds of learner ``reference``'s test
      cost after ``n_demonstrations`` demonstrations (and its per-seed costs);
    * ``learners``: every learner's per-seed costs after :data:`~.methods.LEARNER_COUNTS`
      and ``n_demonstrations`` demonstrations (at most: ``n_used`` is what it had);
    * ``curves``: every RL method's per-seed test cost on its evaluation points (rollouts;
      :func:`~.methods.seed_curves`), their median and quartiles;
    * ``rollouts_to_match``: the first rollout count at which the median reaches the
      yardstick, with a bootstrap 90 % interval over both methods' seeds
      (:func:`~.methods.match_interval`; None: not within the budget);
    * ``final_cost``: median and quartiles at the last evaluation; ``compute``: wall
      seconds per run; ``partial``: some method has fewer seeds than planned.
    """
    learned = {k: v for k, v in groups.items() if k not in rc.RL_METHODS}
    counts = sorted({*rc.LEARNER_COUNTS, n_demonstrations})
    learners = {}
    for label, histories in learned.items():
        costs = rc.learner_costs(histories, counts)
        first = histories[0].eval_n_demonstrations
        used = [int(max(n for n in first if n <= c)) for c in counts]
        learners[label] = {
            "n_demonstrations": counts,
            "n_used": used,
            "seeds": [int(h.metadata.get("seed", i)) for i, h in enumerate(histories)],
            "seed_costs": costs.tolist(),
            **{k: v.tolist() for k, v in quartiles(costs).items()},
        }
    ref_costs = rc.learner_costs(learned[reference], [n_demonstrations])[:, 0]
    target = float(np.median(ref_costs))
    curves, match, final = {}, {}, {}
    for method in (m for m in rc.RL_METHODS if m in groups):
        grid, costs = rc.seed_curves(groups[method])
        budget = int(groups[method][0].metadata["budget_rollouts"])
        curves[method] = {
            "rollouts": grid.tolist(),
            "seeds": [int(h.metadata["seed"]) for h in groups[method]],
            "seed_costs": costs.tolist(),
            **{k: v.tolist() for k, v in quartiles(costs).items()},
        }
        low, high = rc.match_interval(grid, costs, ref_costs)
        match[method] = {
            "median": rc.rollouts_to_match(grid, costs, target),
            "interval_90": [low, high],
            "budget": budget,
        }
        final[method] = {k: float(v) for k, v in quartiles(costs[:, -1]).items()}
    return {
        "reference": {
            "method": reference,
            "n_demonstrations": n_demonstrations,
            "median_cost": target,
            "seed_costs": ref_costs.tolist(),
        },
        "learners": learners,
        "curves": curves,
        "rollouts_to_match": match,
        "final_cost": final,
        "compute": {
            label: {"wall_s": times, "total_wall_s": float(sum(times))}
            for label, times in wall_s.items()
        },
        "partial": any(len(groups.get(m, [])) < n for m, n in planned_seeds.items()),
        "planned_seeds": dict(planned_seeds),
    }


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
        n_demonstrations = 3 if quick else 20
        common: dict[str, Any] = {
            "task": task,
            "n_demonstrations": n_demonstrations,
            "database": database,
            "quick": quick,
            "n_test": None,
            "folder": folder,
        }
        setup = _comparison(task, database, quick, None, root=out)
        labels = list(setup.rl.learners)
        methods = {m: rl_settings(m, quick) for m in rc.RL_METHODS}

        def method_seeds(method: str) -> range:
            return seeds if method in rc.CMA_METHODS else seeds[:SB3_SEEDS]

        def stage(finished: Mapping[str, Any]) -> list[RunSpec]:
            runs = [
                RunSpec(label, s, comparison_run, {**common, "label": label, "seed": s})
                for label in labels
                for s in seeds
            ]
            runs += [
                RunSpec(m, s, comparison_run, {**common, "label": m, "seed": s, "rl": methods[m]})
                for m in rc.RL_METHODS
                for s in method_seeds(m)
            ]
            return runs

        def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
            groups: dict[str, list[History]] = {}
            wall: dict[str, list[float]] = {}
            for run in sorted(runs, key=lambda r: (r["label"], r["seed"])):
                history = History.load(run_path(run["result"]["history"], out))
                history.metadata.setdefault("seed", run["seed"])
                groups.setdefault(run["label"], []).append(history)
                wall.setdefault(run["label"], []).append(float(run["wall_s"]))
            # What the full experiment plans (the quick variant: its one seed), whatever
            # --seeds asked for: a summary of fewer seeds is marked partial.
            full = range(1) if quick else range(N_SEEDS)
            planned = {
                m: len(full if m in rc.CMA_METHODS else full[:SB3_SEEDS]) for m in rc.RL_METHODS
            }
            planned.update({label: len(full) for label in labels})
            stats = summarise_comparison(
                groups, setup.rl.reference_learner, n_demonstrations, wall, planned
            )
            return {
                "task": task,
                "env_id": bundle.env_id,
                "unit": bundle.cost_unit,
                "task_settings": learners.learner_settings(bundle, quick),
                "n_test": len(setup.test_contexts),
                "test_contexts": setup.test_contexts.tolist(),
                "methods": methods,
                "rl_settings": {
                    "spread": setup.rl.spread,
                    "cma_sigma0": setup.rl.cma_sigma0,
                    "cma_contexts": setup.rl.cma_contexts,
                    "episodic_log_std": setup.rl.episodic_log_std,
                    "n_basis": setup.rl.n_basis,
                    "basis": setup.rl.basis,
                },
                **stats,
            }

        settings = {
            **{k: v for k, v in common.items() if k not in ("database", "folder")},
            "methods": methods,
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
        seeds=N_SEEDS,
        quick_seeds=1,
        study=__name__,
    )
