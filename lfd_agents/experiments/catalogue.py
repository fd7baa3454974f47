"""Every experiment of the thesis as an :class:`~lfd_agents.core.sweep.Experiment`: ``lfd run <name>``.

:data:`EXPERIMENTS` maps a name to its :class:`ExperimentInfo`; :func:`build` makes the
experiment for the chosen variant (``quick`` or full), number of seeds and output folder.
Each run is a module-level function of this module with JSON-able arguments (so that
joblib processes and Ray workers import it); the figures come from
:mod:`lfd_agents.experiments.figures`. Databases are built on first use into
``<out>/databases`` (:mod:`lfd_agents.experiments.databases`) and their digest is part
of the experiment's settings.

Quick variants are small (tested in CI); their figures say "quick" and they cannot be
published.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import lfd_envs  # noqa: F401 (registers the envs)
from lfd_agents.core.history import History
from lfd_agents.core.sweep import Experiment, RunSpec
from lfd_agents.experiments import chapter3, chapter4, chapter5, figures
from lfd_agents.experiments import rl_comparison as rc
from lfd_agents.experiments.databases import ensure_database, load_database
from lfd_agents.experiments.statistics import compare
from lfd_envs import execute
from lfd_envs.domains.pouring import pouring_env_id
from lfd_envs.domains.throwing.database import ThrowingDatabase
from lfd_envs.domains.throwing.task import evaluation_goals
from lfd_envs.domains.wiping.dataset import make_rhythmic_dataset
from lfd_envs.records import JOINT_COLUMNS, Trajectory

Builder = Callable[..., Experiment]


@dataclass(frozen=True)
class ExperimentInfo:
    """An entry of :data:`EXPERIMENTS`.

    Attributes
    ----------
    name : str
    chapter : str
        ``"3"``, ``"4"``, ``"5"`` or ``"RL"``.
    description : str
        One line for ``lfd list``.
    builder : callable
        ``builder(quick=..., seeds=..., out=..., n_jobs=...) -> Experiment``.
    seeds : int or None
        Seeds of the full experiment (None: one computation, no seed sweep).
    quick_seeds : int or None
        Seeds of the quick variant.
    """

    name: str
    chapter: str
    description: str
    builder: Builder
    seeds: int | None = None
    quick_seeds: int | None = None


def _seeds(info: ExperimentInfo, quick: bool, seeds: int | None) -> range:
    default = info.quick_seeds if quick else info.seeds
    n = default if seeds is None else seeds
    if n is None:
        return range(1)
    if int(n) != n or n < 1:
        raise ValueError(f"seeds must be a positive integer, found {n!r}")
    return range(int(n))


def _one(label: str, function: Callable[..., dict[str, Any]], **kwargs: Any) -> Sequence[Any]:
    """A stage of one run (seed 0)."""
    spec = RunSpec(label, 0, function, kwargs)
    return [lambda finished: [spec]]


def _results(runs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    return [dict(run["result"]) for run in runs]


# ==================================================================== chapter 3


def table_3_1_run(*, seed: int, duration: float | None, n_samples: int, heatmaps: bool) -> dict:
    """Table 3.1 for one seed (a new 8-shape dataset): FMP and ProMP-VM-Mult KLs."""
    result = chapter3.table_3_1(seeds=(seed,), duration=duration, n_samples=n_samples)
    row = dict(result["per_seed"][0])
    row["cost"] = row["fmp_forward"]
    if heatmaps:
        row["heatmaps"] = result["heatmaps"]
    row["grid"] = result["grid"]
    return row


def _table_3_1(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    kwargs = {"duration": 30.0 if quick else None, "n_samples": 2000 if quick else 10_000}

    def stage(finished: Mapping[str, Any]) -> list[RunSpec]:
        return [
            RunSpec("table-3.1", s, table_3_1_run, {**kwargs, "seed": s, "heatmaps": s == seeds[0]})
            for s in seeds
        ]

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        rows = _results(runs)
        keys = ("fmp_forward", "fmp_reverse", "mult_forward", "mult_reverse")
        mean = {k: float(np.mean([r[k] for r in rows])) for k in keys}
        return {
            "per_seed": [{k: r[k] for k in ("seed", "n_windows", *keys)} for r in rows],
            "mean": mean,
            "std": {k: float(np.std([r[k] for r in rows])) for k in keys},
            "ratios": {
                "forward": mean["fmp_forward"] / mean["mult_forward"],
                "reverse": mean["fmp_reverse"] / mean["mult_reverse"],
            },
            "thesis_ratios": {"forward": 0.11 / 0.20, "reverse": 0.28 / 0.53},
            "n_samples": kwargs["n_samples"],
            "grid": rows[0]["grid"],
        }

    return Experiment(
        "table-3.1",
        kwargs,
        [stage],
        summarise,
        figures.table_3_1,
        quick,
    )


def fig_3_3_run(*, n_draws: int) -> dict:
    """Fig. 3.3: symmetrised FMP against an RBF ProMP on non-aligned toy movements."""
    result = chapter3.toy_point_to_point(n_draws=n_draws)
    result["cost"] = result["fmp"]["forward_kl"]
    return result


def _fig_3_3(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    settings = {"n_draws": 2000 if quick else 10_000}

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        result = runs[0]["result"]
        keys = ("fmp", "rbf_promp", "rbf_reconstruction_rmse")
        return {k: result[k] for k in keys}

    return Experiment(
        "fig-3.3",
        settings,
        _one("fig-3.3", fig_3_3_run, **settings),
        summarise,
        figures.fig_3_3,
        quick,
    )


def limit_cycles_run(*, kind: str, seed: int, duration: float | None) -> dict:
    """Figs. 3.5-3.7, 3.10 (polishing, eight) or 3.11 (wiping): generation from starts."""
    dataset = make_rhythmic_dataset(kind, seed=seed, duration=duration)
    if kind == "wiping":
        spread = chapter3.generation_spread(dataset, seed=seed)
        return {"kind": kind, **spread, "cost": spread["mean"]["cycle_to_cycle_spread"]}
    result = chapter3.limit_cycles(dataset, seed=seed)
    fmp = result["distances"]["FMP"]
    return {"kind": kind, **result, "demonstration": dataset.positions, "cost": max(fmp.values())}


def _limit_cycles(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    settings = {"duration": 30.0 if quick else None, "seed": 0}

    def stage(finished: Mapping[str, Any]) -> list[RunSpec]:
        return [
            RunSpec(kind, 0, limit_cycles_run, {**settings, "kind": kind})
            for kind in ("polishing", "eight", "wiping")
        ]

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for result in _results(runs):
            kind = result["kind"]
            if kind == "wiping":
                out["fig_3_11"] = {mode: result[mode] for mode in ("mean", "sample")}
            else:
                out[kind] = {k: result[k] for k in ("period", "distances", "start_distance")}
        return out

    return Experiment(
        "limit-cycles",
        settings,
        [stage],
        summarise,
        figures.limit_cycles,
        quick,
    )


def wiping_robot_run(*, mode: str, seed: int, duration: float | None) -> dict:
    """FMP wiping on lfd/PandaWiping-v0 from five starts (thesis 3.5.4), one mode."""
    result = chapter3.wiping_on_robot(seed=seed, duration=duration, mode=mode)
    history: History = result.pop("history")
    result["mode"] = mode
    result["history"] = history.evaluation_summary()
    result["cost"] = float(np.mean(result["ink_left"]))
    return result


def _wiping_robot(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    settings = {"duration": 30.0 if quick else None, "seed": 0}

    def stage(finished: Mapping[str, Any]) -> list[RunSpec]:
        return [
            RunSpec(mode, 0, wiping_robot_run, {**settings, "mode": mode})
            for mode in ("mean", "sample")
        ]

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        keys = ("starts", "ink_erased", "demonstration_ink_erased", "n_windows")
        return {r["mode"]: {k: r[k] for k in keys} for r in _results(runs)}

    return Experiment(
        "wiping-robot",
        settings,
        [stage],
        summarise,
        figures.wiping_robot,
        quick,
    )


# ==================================================================== chapter 4


#: The two pouring worlds: the thesis's granular one and the liquid; ``lfd run`` names
#: their experiments ``pouring-*`` and ``liquid-*``.
POURING_WORLDS = {0: "pouring", 1: "liquid"}
#: Unit of the pouring costs in each world.
POURING_UNITS = {0: "balls", 1: "units"}
#: Test contexts of the 1D liquid experiment: every 4th database context (25 of 100).
#: The granular world tests on all 100, its cost being a noisy count; the liquid's cost is
#: a smooth function of the context, and 25 evenly spaced contexts keep its 80 runs to
#: about one CPU-hour (measured: 57 min of runs; most of a run is its test episodes).
LIQUID_1D_TEST = 25


def pouring_n_test(dims: int, version: int, quick: bool) -> int | None:
    """``n_test`` of :func:`chapter4.pouring_setup` in the experiments (None: its default)."""
    if quick:
        return 2  # two test pours per evaluation: the quick variants test the pipeline
    return LIQUID_1D_TEST if version == 1 and dims == 1 else None


def pouring_databases_run(*, databases: dict[str, dict[str, str]]) -> dict:
    """Statistics of the 1D and 2D pouring databases and the curves of Fig. 4.6."""
    out: dict[str, Any] = {}
    for dims, entry in databases.items():
        database = load_database(entry["path"], entry["digest"])
        costs, feasible = database.task_costs, database.feasible()
        order = np.linspace(0, len(database) - 1, min(len(database), 25)).astype(int)
        outcomes = database.outcomes
        granular = database.version == 0
        out[dims] = {
            "n": len(database),
            "env_id": database.env_id,
            "unit": POURING_UNITS[database.version],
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
        folder = Path(out) / "databases"
        databases = {
            f"{d}d": ensure_database(f"{world}{d}d", quick=quick, folder=folder, n_jobs=n_jobs)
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

        return Experiment(
            f"{world}-databases",
            settings,
            _one("databases", pouring_databases_run, databases=databases),
            summarise,
            figures.pouring_databases,
            quick,
        )

    return builder


def pouring_run(
    *,
    dims: int,
    method: str,
    seed: int,
    database: dict[str, str] | None,
    n_test: int | None,
    n_evaluations: int,
    n_requests: int,
    eval_at: list[int],
    version: int = 0,
) -> dict:
    """One active-learning run of chapter 4 (:func:`chapter4.run_method`)."""
    db = None if database is None else load_database(database["path"], database["digest"])
    setup = chapter4.pouring_setup(
        dims, database=db, n_test=n_test, n_evaluations=n_evaluations, version=version
    )
    result = chapter4.run_method(setup, method, seed, n_requests=n_requests, eval_at=eval_at)
    result["cost"] = float(np.mean(result["costs"][-1]))
    result["test_contexts"] = setup.test_contexts
    return result


def _pouring(dims: int, version: int = 0) -> Builder:
    world = POURING_WORLDS[version]

    def builder(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
        database = (
            ensure_database(
                f"{world}{dims}d", quick=quick, folder=Path(out) / "databases", n_jobs=n_jobs
            )
            if dims < 3
            else None
        )
        kwargs: dict[str, Any] = {
            "dims": dims,
            "database": database,
            "n_test": pouring_n_test(dims, version, quick),
            "n_evaluations": 20 if quick else 100,
            "n_requests": 4 if quick else 20,
            "eval_at": [0, 4] if quick else list(chapter4.EVAL_AT),
        }
        if version:
            kwargs["version"] = version  # v0's arguments (and digests) stay as they were
        settings = {
            **kwargs,
            "database": None if database is None else database["digest"],
            "env_id": pouring_env_id(dims, version),
        }

        def stage(finished: Mapping[str, Any]) -> list[RunSpec]:
            return [
                RunSpec(m, s, pouring_run, {**kwargs, "method": m, "seed": s})
                for s in seeds
                for m in chapter4.METHODS
            ]

        def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
            summary = chapter4.summarise(_results(runs))
            claims = [] if quick else [compare(summary, *c) for c in chapter4.CLAIMS[dims]]
            return {
                "dims": dims,
                "env_id": settings["env_id"],
                "unit": POURING_UNITS[version],
                "claims": claims,
                "test_contexts": runs[0]["result"]["test_contexts"],
                "summary": {
                    m: {k: v for k, v in s.items() if not k.startswith("seed_")}
                    for m, s in summary.items()
                },
                "seed_costs": {m: s["seed_costs"] for m, s in summary.items()},
            }

        return Experiment(
            f"{world}-{dims}d",
            settings,
            [stage],
            summarise,
            figures.pouring,
            quick,
        )

    return builder


def fig_4_10_run(*, database: dict[str, str], seed: int, resolution: int) -> dict:
    """Fig. 4.10: the epistemic entropy over the 2D context space, first 3 requests."""
    frames = chapter4.entropy_maps(
        load_database(database["path"], database["digest"]), seed=seed, resolution=resolution
    )
    return {"frames": frames, "resolution": resolution, "cost": float(frames[-1]["entropy"].mean())}


def _fig_4_10(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    database = ensure_database(
        "pouring2d", quick=quick, folder=Path(out) / "databases", n_jobs=n_jobs
    )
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
        _one("fig-4.10", fig_4_10_run, **kwargs),
        summarise,
        figures.fig_4_10,
        quick,
    )


def toys_run(*, n_query: int) -> dict:
    """Figs. 4.3, 4.4 and the coin example of Section 4.5.1."""
    x, y = chapter4.toy_dataset()
    query = np.linspace(-10.0, 10.0, n_query)
    toy = chapter4.toy_uncertainties(x, y, query)
    gps = {str(noise): chapter4.toy_gp(x, y, query, noise) for noise in (0.1, 1.0)}

    def at(value: float) -> int:
        return int(np.argmin(np.abs(query - value)))

    coins = chapter4.coin_entropies()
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


def _toys(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    settings = {"n_query": 41 if quick else 401}

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        result = runs[0]["result"]
        keys = ("coins", "points", "gp_std_at_left_cluster", "gp_std_at_right_cluster")
        return {k: result[k] for k in keys}

    return Experiment(
        "toys-4.3-4.4",
        settings,
        _one("toys", toys_run, **settings),
        summarise,
        figures.toys,
        quick,
    )


# ==================================================================== chapter 5


def throwing_database_run(*, database: dict[str, str]) -> dict:
    """The throwing database's errors, Figs. 5.1 and 5.2, and a rollout's real-time factor."""
    db: ThrowingDatabase = load_database(database["path"], database["digest"])

    def errors(costs: np.ndarray) -> dict[str, float]:
        return {
            "n": int(costs.size),
            "median_m": float(np.median(costs)),
            "p95_m": float(np.percentile(costs, 95)),
            "max_m": float(np.max(costs)),
            "share_at_most_10cm": float(np.mean(costs <= 0.10)),
        }

    env = gym.make("lfd/PandaThrowing-v1")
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


def _throwing_database(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    database = ensure_database(
        "throwing", quick=quick, folder=Path(out) / "databases", n_jobs=n_jobs
    )

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        result = runs[0]["result"]
        keys = ("all", "placing", "throwing", "mean_shots_per_throw", "rollout")
        return {k: result[k] for k in keys}

    return Experiment(
        "throwing-database",
        {"database": database["digest"]},
        _one("database", throwing_database_run, database=database),
        summarise,
        figures.throwing_database,
        quick,
    )


def throwing_run(
    *,
    database: dict[str, str],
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
    """One run of chapter 5 (:func:`chapter5.run_agent`)."""
    result = chapter5.run_agent(
        load_database(database["path"], database["digest"]),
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


def fig_5_3_run(*, database: dict[str, str], n_evaluations: int) -> dict:
    """Fig. 5.3: the goals active imitation requests over its first 6 requests."""
    frames = chapter5.goal_selection(
        load_database(database["path"], database["digest"]), n_evaluations=n_evaluations
    )
    return {"frames": frames, "cost": float(len(frames))}


def _chapter5_common(quick: bool, out: Path, n_jobs: int) -> tuple[dict[str, str], dict[str, Any]]:
    database = ensure_database(
        "throwing", quick=quick, folder=Path(out) / "databases", n_jobs=n_jobs
    )
    common = {
        "database": database,
        "budget": 3 if quick else 20,
        "eval_at": [0, 3] if quick else list(chapter5.EVAL_AT),
        "test_goals": evaluation_goals(3).tolist() if quick else None,
        "fine_grid": 4 if quick else 10,
        "agent_kwargs": {"n_evaluations": 15 if quick else 100},
    }
    return database, common


def _throwing_spec(
    common: Mapping[str, Any], kind: str, seed: int, label: str, **extra: Any
) -> RunSpec:
    kwargs = {**common, "n_initial": 2, **extra, "kind": kind, "seed": seed, "label": label}
    agent = dict(kwargs.pop("agent_kwargs"))
    agent.update(kwargs.pop("agent", {}))
    return RunSpec(label, seed, throwing_run, {**kwargs, "agent_kwargs": agent})


def _throwing_summary(figure: str, quick: bool) -> Callable[[list[dict[str, Any]]], dict[str, Any]]:
    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        results = _results(runs)
        extra: dict[str, Any] = {}
        if figure == "5.8":
            results, extra = chapter5.arbitration_results(results)
        summary = chapter5.summarise(results)
        claims = [] if quick else chapter5.claims(figure, summary)
        return {
            "figure": figure,
            "claims": claims,
            **extra,
            "summary": {
                k: {kk: vv for kk, vv in v.items() if kk != "seed_costs"}
                for k, v in summary.items()
            },
            "seed_costs": {k: v["seed_costs"] for k, v in summary.items()},
        }

    return summarise


def _fig_5(figure: str) -> Builder:
    def builder(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
        database, common = _chapter5_common(quick, out, n_jobs)
        settings = {**common, "database": database["digest"]}
        name = f"fig-{figure}"
        if figure == "5.3":
            kwargs = {
                "database": database,
                "n_evaluations": common["agent_kwargs"]["n_evaluations"],
            }
            return Experiment(
                name,
                {**kwargs, "database": database["digest"]},
                _one(name, fig_5_3_run, **kwargs),
                lambda runs: {"frames": runs[0]["result"]["frames"]},
                figures.fig_5_3,
                quick,
            )
        stages: list[Any]
        if figure == "5.4":
            stages = [
                lambda finished: [
                    _throwing_spec(common, "imitation", s, strategy, agent={"imitation": strategy})
                    for s in seeds
                    for strategy in ("active", "random", "min-lik")
                ]
            ]
        elif figure == "5.5":
            n_more = common["budget"]
            random_only = {**common, "budget": 0, "eval_at": [0]}
            stages = [
                lambda finished: [
                    *(
                        _throwing_spec(
                            random_only, "imitation", s, f"{n} random demos", n_initial=n
                        )
                        for n in sorted({10, 20, 10 + n_more})
                        for s in seeds
                    ),
                    *(
                        _throwing_spec(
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
        elif figure == "5.6":
            stages = [
                lambda finished: [
                    _throwing_spec(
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
        elif figure == "5.8":

            def baselines(finished: Mapping[str, Any]) -> list[RunSpec]:
                active = [finished[RunSpec("active", s, throwing_run).key] for s in seeds]
                share = float(np.mean(np.array([r["modalities"] for r in active]) == "execution"))
                out = []
                for s, run in zip(seeds, active, strict=True):
                    out.append(
                        _throwing_spec(
                            common,
                            "arbitration",
                            s,
                            "random arbitration",
                            agent={"choice": "random", "p_intrinsic": share},
                        )
                    )
                    needed = sorted(set(common["eval_at"]) | set(run["n_demonstrations"]))
                    out.append(
                        _throwing_spec(common, "imitation", s, "imitation only", eval_at=needed)
                    )
                    out.append(_throwing_spec(common, "intrinsic", s, "intrinsic only"))
                return out

            stages = [
                lambda finished: [
                    _throwing_spec(common, "arbitration", s, "active") for s in seeds
                ],
                baselines,
            ]
        else:
            raise ValueError(f"unknown chapter-5 figure {figure!r}")
        return Experiment(
            name,
            settings,
            stages,
            _throwing_summary(figure, quick),
            figures.throwing_curves,
            quick,
        )

    return builder


# =================================================================== RL comparison


def _comparison_task(
    task: str, database: dict[str, str] | None, quick: bool, n_test: int | None
) -> rc.ComparisonTask:
    db = None if database is None else load_database(database["path"], database["digest"])
    return rc.comparison_task(task, database=db, quick=quick, n_test=n_test)


def rl_learner_run(
    *,
    task: str,
    label: str,
    seed: int,
    n_demonstrations: int,
    database: dict[str, str] | None,
    quick: bool,
    n_test: int | None,
    folder: str,
) -> dict:
    """A learner from demonstration of the RL comparison, its history saved in ``folder``."""
    comparison = _comparison_task(task, database, quick, n_test)
    history = rc.run_learner(comparison, label, seed, n_demonstrations)
    path = Path(folder) / "histories" / f"{label}_seed{seed}"
    history.save(path)
    return {
        "history": str(path),
        **history.evaluation_summary(),
        "cost": float(history.mean_eval_costs[-1]),
    }


def rl_method_run(
    *,
    task: str,
    method: str,
    seed: int,
    budget: int,
    eval_every: int,
    n_demonstrations: int,
    n_envs: int,
    database: dict[str, str] | None,
    quick: bool,
    n_test: int | None,
    folder: str,
) -> dict:
    """An RL baseline of the comparison; continues from its checkpoint in ``folder``."""
    comparison = _comparison_task(task, database, quick, n_test)
    history = rc.run_rl(
        comparison,
        method,
        seed,
        budget=budget,
        eval_every=eval_every,
        n_demonstrations=n_demonstrations,
        n_envs=n_envs,
        quick=quick,
        checkpoint=Path(folder) / "checkpoints" / f"{method}_seed{seed}",
        resume=True,
    )
    path = Path(folder) / "histories" / f"{method}_seed{seed}"
    history.save(path)
    return {
        "history": str(path),
        **history.evaluation_summary(),
        "cost": float(history.mean_eval_costs[-1]),
    }


def _rl(task: str) -> Builder:
    def builder(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
        name = f"rl-{task}"
        kind = {"pouring1d": "pouring1d", "pouring2d": "pouring2d", "throwing": "throwing"}.get(
            task
        )
        database = (
            None
            if kind is None
            else ensure_database(kind, quick=quick, folder=Path(out) / "databases", n_jobs=n_jobs)
        )
        folder = str(Path(out) / name)
        n_demonstrations = 3 if quick else 10
        common: dict[str, Any] = {
            "task": task,
            "n_demonstrations": n_demonstrations,
            "database": database,
            "quick": quick,
            "n_test": None,
            "folder": folder,
        }
        # One env per run (DummyVecEnv): the runner parallelises across runs, and a
        # SubprocVecEnv cannot start its processes inside a joblib (loky) worker.
        # Quick: two rollouts, evaluated after each. With 6 rollouts evaluated every 3,
        # SAC alone took 81 s of the quick throwing run (a gradient step per env step);
        # with 2 it takes 5 s.
        rl_settings = {
            "budget": 2 if quick else 1000,
            "eval_every": 1 if quick else 100,
            "n_envs": 1,
        }
        comparison = _comparison_task(task, database, quick, None)
        learners = list(comparison.learners)

        def stage(finished: Mapping[str, Any]) -> list[RunSpec]:
            runs = [
                RunSpec(label, s, rl_learner_run, {**common, "label": label, "seed": s})
                for label in learners
                for s in seeds
            ]
            runs += [
                RunSpec(m, s, rl_method_run, {**common, **rl_settings, "method": m, "seed": s})
                for m in rc.RL_METHODS
                for s in seeds
            ]
            return runs

        def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
            groups: dict[str, list[History]] = {}
            for run in runs:
                groups.setdefault(run["label"], []).append(History.load(run["result"]["history"]))
            learned = {k: v for k, v in groups.items() if k in learners}
            baselines = {k: v for k, v in groups.items() if k not in learners}
            reference = rc.reference_cost(learned, n_demonstrations)
            return {
                "task": task,
                "env_id": comparison.env_id,
                "task_settings": comparison.settings,
                "n_test": len(comparison.test_contexts),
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
        return Experiment(
            name,
            settings,
            [stage],
            summarise,
            figures.rl_comparison,
            quick,
        )

    return builder


# ======================================================================= registry


#: (name, chapter, description, builder, seeds, quick seeds) of every experiment.
_TABLE: list[tuple[str, str, str, Builder, int | None, int | None]] = (
    [
        (
            "table-3.1",
            "3",
            "8-shape heat-map KL, FMP vs ProMP-VM-Mult (Table 3.1)",
            _table_3_1,
            5,
            2,
        ),
        (
            "fig-3.3",
            "3",
            "non-aligned toys, symmetrised FMP vs RBF ProMP (Fig. 3.3)",
            _fig_3_3,
            None,
            None,
        ),
        (
            "limit-cycles",
            "3",
            "limit cycles, long generations (Figs. 3.5-3.7, 3.10, 3.11)",
            _limit_cycles,
            None,
            None,
        ),
        (
            "wiping-robot",
            "3",
            "FMP wiping on the robot from five starts (3.5.4)",
            _wiping_robot,
            None,
            None,
        ),
        (
            "toys-4.3-4.4",
            "4",
            "aleatoric vs epistemic uncertainty on toys (Figs. 4.3, 4.4)",
            _toys,
            None,
            None,
        ),
        (
            "pouring-databases",
            "4",
            "the oracle's 1D, 2D pouring databases (Fig. 4.6)",
            _pouring_databases(0),
            None,
            None,
        ),
        ("pouring-1d", "4", "active learning, 1D-context pouring (Fig. 4.7)", _pouring(1), 20, 2),
        ("pouring-2d", "4", "active learning, 2D-context pouring (Fig. 4.8)", _pouring(2), 20, 2),
        ("pouring-3d", "4", "active learning, 3D-context pouring (Fig. 4.9)", _pouring(3), 20, 2),
        (
            "liquid-databases",
            "4",
            "the oracle's 1D, 2D databases in the liquid world (Fig. 4.6 on -v1)",
            _pouring_databases(1),
            None,
            None,
        ),
    ]
    + [
        (
            f"liquid-{d}d",
            "4",
            f"active learning, {d}D-context pouring of the liquid (Fig. {4.6 + d / 10:.1f} on -v1)",
            _pouring(d, version=1),
            20,
            2,
        )
        for d in (1, 2, 3)
    ]
    + [
        (
            "fig-4.10",
            "4",
            "epistemic entropy over the 2D contexts (Fig. 4.10)",
            _fig_4_10,
            None,
            None,
        ),
        (
            "throwing-database",
            "5",
            "the throwing oracle's database (Figs. 5.1, 5.2)",
            _throwing_database,
            None,
            None,
        ),
        (
            "fig-5.3",
            "5",
            "goal selection of active imitation (Fig. 5.3)",
            _fig_5("5.3"),
            None,
            None,
        ),
        ("fig-5.4", "5", "active imitation vs Random and Min-Lik (Fig. 5.4)", _fig_5("5.4"), 20, 2),
        (
            "fig-5.5",
            "5",
            "intrinsic motivation vs random demonstrations (Fig. 5.5)",
            _fig_5("5.5"),
            20,
            2,
        ),
        ("fig-5.6", "5", "active vs random intrinsic motivation (Fig. 5.6)", _fig_5("5.6"), 20, 2),
        (
            "fig-5.8",
            "5",
            "arbitration, imitation vs intrinsic (Figs. 5.7, 5.8)",
            _fig_5("5.8"),
            20,
            2,
        ),
    ]
    + [
        (f"rl-{t}", "RL", f"RL baselines vs learning from demonstration, {t}", _rl(t), 3, 1)
        for t in rc.TASKS
    ]
)


#: Every experiment, by name.
EXPERIMENTS: dict[str, ExperimentInfo] = {row[0]: ExperimentInfo(*row) for row in _TABLE}


def build(
    name: str,
    *,
    quick: bool = False,
    seeds: int | None = None,
    out: str | Path = "lfd-output",
    n_jobs: int = 1,
) -> Experiment:
    """The experiment ``name`` (see :data:`EXPERIMENTS`) for this variant.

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
    """
    if name not in EXPERIMENTS:
        raise ValueError(
            f"unknown experiment {name!r}; `lfd list` shows them: {sorted(EXPERIMENTS)}"
        )
    info = EXPERIMENTS[name]
    return info.builder(quick=quick, seeds=_seeds(info, quick, seeds), out=Path(out), n_jobs=n_jobs)
