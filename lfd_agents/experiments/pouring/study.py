"""Chapter 4's experiments: runs, summaries and registration (``lfd run pouring-1d``, ...).

Both pouring worlds run the same experiments: the thesis's granular world (``-v0``,
experiments ``pouring-*``) and the liquid (``-v1``, ``liquid-*``); each experiment's
task is a registered bundle (``pouring1d`` ... ``liquid3d``,
:func:`lfd_envs.registration.task_bundle`). Databases are built on first use into
``<out>/databases`` (:mod:`lfd_agents.experiments.databases`) and their digest is part
of the experiment's settings.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lfd_agents.core.sweep import Experiment, RunSpec, run_function
from lfd_agents.experiments.common import one_run, results
from lfd_agents.experiments.databases import DatabaseRef, ensure_database, load_database, maybe_load
from lfd_agents.experiments.pouring import figures, methods, uncertainty
from lfd_agents.experiments.registry import Builder, ExperimentInfo, experiment, register
from lfd_agents.experiments.statistics import assess_claims
from lfd_envs.domains.pouring import PouringDatabase
from lfd_envs.domains.pouring.bundle import LIQUID_1D_TEST
from lfd_envs.registration import task_bundle

#: The two pouring worlds by version: the thesis's granular one and the liquid; ``lfd
#: run`` names their experiments ``pouring-*`` and ``liquid-*``.
POURING_WORLDS = {0: "pouring", 1: "liquid"}
# Test contexts of the 1D liquid experiment (LIQUID_1D_TEST, shared with the RL comparison):
# every 4th database context (25 of 100). The granular world tests on all 100, its cost
# being a noisy count; the liquid's cost is a smooth function of the context, and 25 evenly
# spaced contexts keep its 80 runs to about one CPU-hour (measured: 57 min of runs; most of
# a run is its test episodes).


def pouring_n_test(dims: int, version: int, quick: bool) -> int | None:
    """``n_test`` of the pouring experiments' :func:`methods.active_learning_setup` (None: all)."""
    if quick:
        return 2  # two test pours per evaluation: the quick variants test the pipeline
    return LIQUID_1D_TEST if version == 1 and dims == 1 else None


# ------------------------------------------------------------ Figs. 4.3, 4.4


@run_function("pouring.uncertainty-toys")
def toys_run(*, n_query: int) -> dict:
    """Figs. 4.3, 4.4 and the coin example of Section 4.5.1."""
    x, y = uncertainty.toy_dataset()
    query = np.linspace(-10.0, 10.0, n_query)
    toy = uncertainty.toy_uncertainties(x, y, query)
    gps = {str(noise): uncertainty.toy_gp(x, y, query, noise) for noise in (0.1, 1.0)}

    def at(value: float) -> int:
        return int(np.argmin(np.abs(query - value)))

    coins = uncertainty.coin_entropies()
    points = {
        f"x={v}": {
            k: float(toy[k][at(v)]) for k in toy if k.startswith(("entropy", "epist", "alea"))
        }
        for v in (-2.5, 3.5, 8.0)
    }
    return {
        "x": x,
        "y": y,
        "query": query,
        "toy": toy,
        "gps": gps,
        "coins": coins,
        "points": points,
        "gp_std_at_left_cluster": {n: float(g["std"][at(-2.5)]) for n, g in gps.items()},
        "gp_std_at_right_cluster": {n: float(g["std"][at(3.5)]) for n, g in gps.items()},
        "cost": coins["gold"],
    }


@experiment("toys-4.3-4.4", chapter="4", figure="Figs. 4.3, 4.4")
def _toys(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """Aleatoric vs epistemic uncertainty on toys (Figs. 4.3, 4.4)."""
    settings = {"n_query": 41 if quick else 401}

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        result = runs[0]["result"]
        keys = ("coins", "points", "gp_std_at_left_cluster", "gp_std_at_right_cluster")
        return {k: result[k] for k in keys}

    stages = one_run("toys", toys_run, **settings)
    return Experiment("toys-4.3-4.4", settings, stages, summarise, figures.toys, quick)


# ---------------------------------------------------------------- databases


@run_function("pouring.databases")
def pouring_databases_run(*, databases: dict[str, DatabaseRef]) -> dict:
    """Statistics of the 1D and 2D pouring databases and the curves of Fig. 4.6."""
    out: dict[str, Any] = {}
    for dims, entry in databases.items():
        database = load_database(entry["path"], entry["digest"], PouringDatabase)
        costs, feasible = database.task_costs, database.feasible()
        order = np.linspace(0, len(database) - 1, min(len(database), 25)).astype(int)
        outcomes = database.outcomes
        granular = database.version == 0
        out[dims] = {
            "n": len(database),
            "env_id": database.env_id,
            "unit": task_bundle(database.env_id).cost_unit,
            "mean_cost": float(costs.mean()),
            "median_cost": float(np.median(costs)),
            "n_feasible": int(feasible.sum()),
            "feasible_mean_cost": float(costs[feasible].mean()) if feasible.any() else None,
            "feasible_max_cost": float(costs[feasible].max()) if feasible.any() else None,
            "mean_spilled": float(
                outcomes["balls_spilled" if granular else "liquid_spilled"].mean()
            ),
            "max_lost": int(outcomes["balls_lost"].max()) if granular else None,
            "time": database.time,
            "shown_contexts": database.contexts[order],
            "shown_tilts": database.movements[order, :, 0],
        }
    out["cost"] = float(np.mean([v["mean_cost"] for v in out.values()]))
    return out


def _pouring_databases(version: int) -> Builder:
    world = POURING_WORLDS[version]

    def builder(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
        databases = {
            f"{d}d": ensure_database(
                task_bundle(f"{world}{d}d"), quick=quick, out=out, n_jobs=n_jobs
            )
            for d in (1, 2)
        }
        settings = {"databases": {k: v["digest"] for k, v in databases.items()}}

        def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
            result = runs[0]["result"]
            drop = ("time", "shown_contexts", "shown_tilts")
            return {
                k: {kk: vv for kk, vv in v.items() if kk not in drop}
                for k, v in result.items()
                if k != "cost"
            }

        stages = one_run("databases", pouring_databases_run, databases=databases)
        return Experiment(
            f"{world}-databases", settings, stages, summarise, figures.pouring_databases, quick
        )

    return builder


# ----------------------------------------------------------- active learning


@run_function("pouring.active-learning")
def pouring_run(
    *,
    task: str,
    method: str,
    seed: int,
    database: DatabaseRef | None,
    n_test: int | None,
    n_evaluations: int,
    n_requests: int,
    eval_at: list[int],
) -> dict:
    """One active-learning run of chapter 4 (:func:`methods.run_method`) on ``task``."""
    setup = methods.active_learning_setup(
        task_bundle(task), database=maybe_load(database), n_test=n_test, n_evaluations=n_evaluations
    )
    result = methods.run_method(setup, method, seed, n_requests=n_requests, eval_at=eval_at)
    result["cost"] = float(np.mean(result["costs"][-1]))
    result["test_contexts"] = setup.test_contexts
    return result


def _pouring(
    dims: int,
    version: int,
    *,
    study: str | None = None,
    cells: tuple[str, ...] = methods.METHODS,
    first_seed: int = 0,
) -> Builder:
    """The active-learning experiment of a pouring task: the thesis's, or a study's.

    ``study`` names a study experiment ``<study>-<world>-<d>d`` on seeds ``first_seed + 0,
    1, ...``: ``"study"`` runs ``cells`` (:data:`methods.STUDY_CELLS`; quick:
    :data:`methods.QUICK_FACTORIAL`) and tests no claim (its table is what it reports);
    ``"confirm"`` runs the pre-registered cell and its baselines
    (:func:`methods.confirmation_cells`) and tests :func:`methods.confirmation_claims`. The
    thesis's experiment runs :data:`methods.METHODS` and tests the figure's claims.
    """
    world = POURING_WORLDS[version]
    name = f"{world}{dims}d"
    title = f"{world}-{dims}d" if study is None else f"{study}-{world}-{dims}d"

    def builder(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
        bundle = task_bundle(name)
        run_cells = cells
        if study == "study" and quick:
            run_cells = methods.QUICK_FACTORIAL
        elif study == "confirm":
            run_cells = methods.confirmation_cells(dims, quick)
        database = (
            None
            if bundle.database is None
            else ensure_database(bundle, quick=quick, out=out, n_jobs=n_jobs)
        )
        kwargs: dict[str, Any] = {
            "task": name,
            "database": database,
            "n_test": pouring_n_test(dims, version, quick),
            "n_evaluations": 20 if quick else 100,
            "n_requests": 4 if quick else 20,
            "eval_at": [0, 4] if quick else list(methods.EVAL_AT),
        }
        settings = {
            **kwargs,
            "database": None if database is None else database["digest"],
            "env_id": bundle.env_id,
        }

        def stage(finished: Mapping[str, Any]) -> list[RunSpec]:
            chosen = [first_seed + s for s in seeds]
            return [
                RunSpec(m, s, pouring_run, {**kwargs, "method": m, "seed": s})
                for s in chosen
                for m in run_cells
            ]

        def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
            found = results(runs)
            summary = methods.summarise(found)
            claims: list[dict[str, Any]] = []
            if not quick and study is None:
                claims = assess_claims(methods.CLAIMS[dims], summary)
            elif not quick and study == "confirm":
                family = methods.confirmation_claims(dims, run_cells[0])
                claims = assess_claims(family, summary)
            per_seed = {
                f"seed_{key}": {m: [r[key] for r in found if r["method"] == m] for m in summary}
                for key in ("requested", "contexts", "stopping")
            }
            return {
                "dims": dims,
                "env_id": bundle.env_id,
                "unit": bundle.cost_unit,
                "claims": claims,
                "test_contexts": runs[0]["result"]["test_contexts"],
                "summary": {
                    m: {k: v for k, v in s.items() if not k.startswith("seed_")}
                    for m, s in summary.items()
                },
                # Per seed (rows in the order of each method's ``seeds``): every curve
                # and every context asked for and demonstrated.
                "seed_costs": {m: s["seed_costs"] for m, s in summary.items()},
                "seed_entropy": {m: s["seed_entropy"] for m, s in summary.items()},
                **per_seed,
            }

        if study is not None:
            settings = {**settings, "cells": list(run_cells), "first_seed": first_seed}
        draw = figures.factorial if study == "study" else figures.pouring
        return Experiment(title, settings, [stage], summarise, draw, quick)

    return builder


# -------------------------------------------------------------- registration


def _register() -> None:
    """The databases and active-learning experiments of both worlds, the thesis's first."""
    for version, world in POURING_WORLDS.items():
        label = "" if version == 0 else " in the liquid world (-v1)"
        register(
            ExperimentInfo(
                f"{world}-databases",
                "4",
                f"The oracle's 1D, 2D pouring databases{label} (Fig. 4.6)",
                _pouring_databases(version),
                figure="Fig. 4.6",
                study=__name__,
            )
        )
        for dims in (1, 2, 3):
            figure = f"Fig. {4.6 + dims / 10:.1f}"
            register(
                ExperimentInfo(
                    f"{world}-{dims}d",
                    "4",
                    f"Active learning, {dims}D-context pouring{label} ({figure})",
                    _pouring(dims, version),
                    figure=figure,
                    seeds=20,
                    quick_seeds=2,
                    study=__name__,
                )
            )

    for dims in (1, 2, 3):
        register(
            ExperimentInfo(
                f"study-liquid-{dims}d",
                "4",
                f"Chapter 4's study, development seeds 0-9: model x acquisition, {dims}D "
                "liquid pouring",
                _pouring(dims, 1, study="study", cells=methods.STUDY_CELLS),
                seeds=10,
                quick_seeds=1,
                study=__name__,
            )
        )
        register(
            ExperimentInfo(
                f"confirm-liquid-{dims}d",
                "4",
                f"Chapter 4's study, confirmation on seeds 100-119: the pre-registered "
                f"configuration against random and the GP, {dims}D liquid pouring",
                _pouring(dims, 1, study="confirm", first_seed=100),
                seeds=20,
                quick_seeds=1,
                study=__name__,
            )
        )


_register()


# ---------------------------------------------------------------- Fig. 4.10


@run_function("pouring.entropy-maps")
def fig_4_10_run(*, database: DatabaseRef, seed: int, resolution: int) -> dict:
    """Fig. 4.10: the epistemic entropy over the 2D context space, first 3 requests."""
    frames = methods.entropy_maps(
        task_bundle("pouring2d"),
        load_database(database["path"], database["digest"]),
        seed=seed,
        resolution=resolution,
    )
    return {"frames": frames, "resolution": resolution, "cost": float(frames[-1]["entropy"].mean())}


@experiment("fig-4.10", chapter="4", figure="Fig. 4.10")
def _fig_4_10(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """Epistemic entropy over the 2D contexts (Fig. 4.10)."""
    database = ensure_database(task_bundle("pouring2d"), quick=quick, out=out, n_jobs=n_jobs)
    kwargs = {"database": database, "seed": 0, "resolution": 15 if quick else 60}

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        frames = runs[0]["result"]["frames"]
        return {
            "frames": [
                {
                    "demonstrated": f["demonstrated"],
                    "next": f["next"],
                    "entropy_min": float(np.min(f["entropy"])),
                    "entropy_max": float(np.max(f["entropy"])),
                }
                for f in frames
            ]
        }

    return Experiment(
        "fig-4.10",
        {**kwargs, "database": database["digest"]},
        one_run("fig-4.10", fig_4_10_run, **kwargs),
        summarise,
        figures.fig_4_10,
        quick,
    )
