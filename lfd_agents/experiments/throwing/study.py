"""Chapter 5's experiments: runs, summaries and registration (``lfd run fig-5.4``, ...).

Every figure's runs share the throwing database (built on first use into
``<out>/databases``, its digest part of the settings) and the settings of
:func:`_common`; a figure lists its (label, seed) runs, and Fig. 5.8's baselines are a
second stage that reads the active arbitration's runs.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lfd_agents.core.sweep import Experiment, RunSpec, Stage, run_function
from lfd_agents.experiments.common import one_run, results
from lfd_agents.experiments.databases import DatabaseRef, ensure_database, load_database
from lfd_agents.experiments.registry import experiment
from lfd_agents.experiments.throwing import figures, methods
from lfd_envs import execute
from lfd_envs.domains.throwing import ThrowingDatabase, evaluation_goals
from lfd_envs.records import JOINT_COLUMNS, Trajectory
from lfd_envs.registration import task_bundle


def _database(quick: bool, out: Path, n_jobs: int) -> DatabaseRef:
    bundle = task_bundle(methods.TASK)
    return ensure_database(bundle, quick=quick, out=out, n_jobs=n_jobs)


@run_function("throwing.database")
def throwing_database_run(*, database: DatabaseRef) -> dict:
    """The throwing database's errors, Figs. 5.1 and 5.2, and a rollout's real-time factor."""
    db = load_database(database["path"], database["digest"], ThrowingDatabase)

    def errors(costs: np.ndarray) -> dict[str, float]:
        return {
            "n": int(costs.size),
            "median_m": float(np.median(costs)),
            "p95_m": float(np.percentile(costs, 95)),
            "max_m": float(np.max(costs)),
            "share_at_most_10cm": float(np.mean(costs <= 0.10)),
        }

    env = task_bundle(methods.TASK).make_env()
    rollout = {}
    for label, index in (("throw", int(np.argmax(db.thrown))), ("place", 0)):
        movement = Trajectory(db.time, db.trajectories[index, :, :7], JOINT_COLUMNS)
        start = time.perf_counter()
        result = execute(env, movement, context=db.goals[index])
        wall = time.perf_counter() - start
        simulated = float(result.trajectory.time[-1])
        rollout[label] = {
            "simulated_s": simulated,
            "wall_s": wall,
            "real_time_factor": simulated / wall,
        }
    env.close()
    can = [db.columns.index(c) for c in ("can_x", "can_y", "can_z")]
    shown = [*np.flatnonzero(~db.thrown)[:3], *np.flatnonzero(db.thrown)[:3]]
    return {
        "all": errors(db.task_costs),
        "placing": errors(db.task_costs[~db.thrown]),
        "throwing": errors(db.task_costs[db.thrown]),
        "mean_shots_per_throw": float(np.mean(np.array(db.metadata["shots"])[db.thrown])),
        "rollout": rollout,
        "final_positions": db.final_positions,
        "thrown": db.thrown,
        "shown_thrown": db.thrown[shown],
        "shown_can_paths": db.trajectories[shown][:, :, can],
        "cost": float(np.median(db.task_costs)),
    }


@experiment("throwing-database", chapter="5", figure="Figs. 5.1, 5.2")
def _throwing_database(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """The throwing oracle's database (Figs. 5.1, 5.2)."""
    database = _database(quick, out, n_jobs)

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        result = runs[0]["result"]
        keys = ("all", "placing", "throwing", "mean_shots_per_throw", "rollout")
        return {k: result[k] for k in keys}

    return Experiment(
        "throwing-database",
        {"database": database["digest"]},
        one_run("database", throwing_database_run, database=database),
        summarise,
        figures.throwing_database,
        quick,
    )


@run_function("throwing.agent")
def throwing_run(
    *,
    database: DatabaseRef,
    kind: str,
    seed: int,
    n_initial: int,
    budget: int,
    eval_at: list[int],
    label: str,
    test_goals: list[list[float]] | None,
    agent_kwargs: dict[str, Any],
    fine_grid: int | None = None,
) -> dict:
    """One run of chapter 5 (:func:`methods.run_agent`)."""
    result = methods.run_agent(
        load_database(database["path"], database["digest"], ThrowingDatabase),
        kind,
        seed,
        n_initial=n_initial,
        budget=budget,
        eval_at=eval_at,
        label=label,
        test_goals=None if test_goals is None else np.asarray(test_goals, dtype=np.float64),
        fine_grid=fine_grid,
        **agent_kwargs,
    )
    result["cost"] = float(result["costs"][-1])
    return result


@run_function("throwing.goal-selection")
def fig_5_3_run(*, database: DatabaseRef, n_evaluations: int) -> dict:
    """Fig. 5.3: the goals active imitation requests over its first 6 requests."""
    frames = methods.goal_selection(
        load_database(database["path"], database["digest"], ThrowingDatabase),
        n_evaluations=n_evaluations,
    )
    return {"frames": frames, "cost": float(len(frames))}


def _common(quick: bool, out: Path, n_jobs: int) -> tuple[DatabaseRef, dict[str, Any]]:
    """The database and the settings every chapter-5 figure shares."""
    database = _database(quick, out, n_jobs)
    common = {
        "database": database,
        "budget": 3 if quick else 20,
        "eval_at": [0, 3] if quick else list(methods.EVAL_AT),
        "test_goals": evaluation_goals(3).tolist() if quick else None,
        "fine_grid": 4 if quick else 10,
        "agent_kwargs": {"n_evaluations": 15 if quick else 100},
    }
    return database, common


def _spec(common: Mapping[str, Any], kind: str, seed: int, label: str, **extra: Any) -> RunSpec:
    """The run of ``kind`` with ``label``: the common settings, ``extra`` and ``agent`` options."""
    kwargs = {**common, "n_initial": 2, **extra, "kind": kind, "seed": seed, "label": label}
    agent = dict(kwargs.pop("agent_kwargs"))
    agent.update(kwargs.pop("agent", {}))
    return RunSpec(label, seed, throwing_run, {**kwargs, "agent_kwargs": agent})


def _summary(figure: str, quick: bool) -> Callable[[list[dict[str, Any]]], dict[str, Any]]:
    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        found = results(runs)
        extra: dict[str, Any] = {}
        if figure == "5.8":
            found, extra = methods.arbitration_results(found)
        summary = methods.summarise(found)
        claims = [] if quick else methods.claims(figure, summary)
        return {
            "figure": figure,
            "claims": claims,
            **extra,
            "summary": {
                k: {kk: vv for kk, vv in v.items() if kk != "seed_costs"}
                for k, v in summary.items()
            },
            "seed_costs": {k: v["seed_costs"] for k, v in summary.items()},
            # Per seed (rows in the order of each label's ``seeds``): the requested goals
            # and the stopping statistics.
            **{
                f"seed_{key}": {
                    k: [r[key] for r in found if r["label"] == k and key in r] for k in summary
                }
                for key in ("requested", "stopping")
            },
        }

    return summarise


def _curves(figure: str, quick: bool, out: Path, n_jobs: int, stages: Any) -> Experiment:
    """A learning-curve figure: ``stages(common)`` lists its runs."""
    database, common = _common(quick, out, n_jobs)
    settings = {**common, "database": database["digest"]}
    return Experiment(
        f"fig-{figure}",
        settings,
        stages(common),
        _summary(figure, quick),
        figures.throwing_curves,
        quick,
    )


@experiment("fig-5.3", chapter="5", figure="Fig. 5.3")
def _fig_5_3(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """Goal selection of active imitation (Fig. 5.3)."""
    database, common = _common(quick, out, n_jobs)
    kwargs = {"database": database, "n_evaluations": common["agent_kwargs"]["n_evaluations"]}
    return Experiment(
        "fig-5.3",
        {**kwargs, "database": database["digest"]},
        one_run("fig-5.3", fig_5_3_run, **kwargs),
        lambda runs: {"frames": runs[0]["result"]["frames"]},
        figures.fig_5_3,
        quick,
    )


@experiment("fig-5.4", chapter="5", figure="Fig. 5.4", seeds=20, quick_seeds=2)
def _fig_5_4(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """Active imitation vs Random and Min-Lik (Fig. 5.4)."""

    def stages(common: Mapping[str, Any]) -> list[Stage]:
        return [
            lambda finished: [
                _spec(common, "imitation", s, strategy, agent={"imitation": strategy})
                for s in seeds
                for strategy in ("active", "random", "min-lik")
            ]
        ]

    return _curves("5.4", quick, out, n_jobs, stages)


@experiment("fig-5.5", chapter="5", figure="Fig. 5.5", seeds=20, quick_seeds=2)
def _fig_5_5(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """Intrinsic motivation vs random demonstrations (Fig. 5.5)."""

    def stages(common: Mapping[str, Any]) -> list[Stage]:
        n_more = common["budget"]
        random_only = {**common, "budget": 0, "eval_at": [0]}
        return [
            lambda finished: [
                *(
                    _spec(random_only, "imitation", s, f"{n} random demos", n_initial=n)
                    for n in sorted({10, 20, 10 + n_more})
                    for s in seeds
                ),
                *(
                    _spec(
                        common,
                        "intrinsic",
                        s,
                        "active IM from 10",
                        n_initial=10,
                        agent={"intrinsic": "active"},
                    )
                    for s in seeds
                ),
            ]
        ]

    return _curves("5.5", quick, out, n_jobs, stages)


@experiment("fig-5.6", chapter="5", figure="Fig. 5.6", seeds=20, quick_seeds=2)
def _fig_5_6(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """Active vs random intrinsic motivation (Fig. 5.6)."""

    def stages(common: Mapping[str, Any]) -> list[Stage]:
        return [
            lambda finished: [
                _spec(
                    common,
                    "intrinsic",
                    s,
                    f"{strategy} IM from {n}",
                    n_initial=n,
                    agent={"intrinsic": strategy},
                )
                for s in seeds
                for n in (5, 10)
                for strategy in ("active", "random")
            ]
        ]

    return _curves("5.6", quick, out, n_jobs, stages)


@experiment("fig-5.8", chapter="5", figure="Figs. 5.7, 5.8", seeds=20, quick_seeds=2)
def _fig_5_8(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """Arbitration, imitation vs intrinsic (Figs. 5.7, 5.8)."""

    def stages(common: Mapping[str, Any]) -> list[Stage]:
        def baselines(finished: Mapping[str, Any]) -> list[RunSpec]:
            active = [finished[RunSpec("active", s, throwing_run).key] for s in seeds]
            share = float(np.mean(np.array([r["modalities"] for r in active]) == "execution"))
            out = []
            for s, run in zip(seeds, active, strict=True):
                out.append(
                    _spec(
                        common,
                        "arbitration",
                        s,
                        "random arbitration",
                        agent={"choice": "random", "p_intrinsic": share},
                    )
                )
                needed = sorted(set(common["eval_at"]) | set(run["n_demonstrations"]))
                out.append(_spec(common, "imitation", s, "imitation only", eval_at=needed))
                out.append(_spec(common, "intrinsic", s, "intrinsic only"))
            return out

        return [
            lambda finished: [_spec(common, "arbitration", s, "active") for s in seeds],
            baselines,
        ]

    return _curves("5.8", quick, out, n_jobs, stages)


#: The teacher's effort per demonstration, relative to an autonomous trial's cost.
EFFORT_RATIOS = (1.0, 3.0, 10.0)


@experiment("effort-arbitration", chapter="5", seeds=20, quick_seeds=1)
def _effort(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """Arbitration that weighs the teacher's effort (thesis 6.1.3): effort ratios 1, 3, 10.

    The active arbitration choosing by expected entropy reduction per unit of cost, a
    demonstration costing ``ratio`` trials (``ratio`` 1 is the thesis's arbitration), and
    imitation only; the figure draws the task cost against the teacher's effort (the
    demonstrations it gave) and against the total effort (ratio x demonstrations + trials).
    """

    def stages(common: Mapping[str, Any]) -> list[Stage]:
        def runs(finished: Mapping[str, Any]) -> list[RunSpec]:
            out = [_spec(common, "imitation", s, "imitation only") for s in seeds]
            for ratio in EFFORT_RATIOS:
                label = f"arbitration, effort ratio {ratio:g}"
                agent = {"choice": "active", "demonstration_cost": ratio}
                out += [_spec(common, "arbitration", s, label, agent=agent) for s in seeds]
            return out

        return [runs]

    database, common = _common(quick, out, n_jobs)
    settings = {**common, "database": database["digest"], "ratios": list(EFFORT_RATIOS)}
    return Experiment(
        "effort-arbitration",
        settings,
        stages(common),
        _summary("effort", quick),
        figures.effort,
        quick,
    )
