"""Chapter 3's experiments: runs, summaries and registration (``lfd run table-3.1``, ...)."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from lfd_agents.core.history import History
from lfd_agents.core.sweep import Experiment, RunSpec, run_function
from lfd_agents.experiments.common import one_run, results
from lfd_agents.experiments.registry import experiment
from lfd_agents.experiments.rhythmic import figures, methods
from lfd_agents.primitives.fmp import PHASES, Phase
from lfd_envs.domains.wiping.dataset import make_rhythmic_dataset


@run_function("rhythmic.table-3.1")
def table_3_1_run(*, seed: int, duration: float | None, n_samples: int, heatmaps: bool) -> dict:
    """Table 3.1 for one seed (a new 8-shape dataset): FMP and ProMP-VM-Mult KLs."""
    result = methods.table_3_1(seeds=(seed,), duration=duration, n_samples=n_samples)
    row = dict(result["per_seed"][0])
    row["cost"] = row["fmp_forward"]
    if heatmaps:
        row["heatmaps"] = result["heatmaps"]
    row["grid"] = result["grid"]
    return row


#: Table 3.1 of the thesis (its 8-shape demonstration; lower is better).
THESIS_TABLE_3_1 = {
    "fmp_forward": 0.11,
    "fmp_reverse": 0.28,
    "mult_forward": 0.20,
    "mult_reverse": 0.53,
}


@experiment("table-3.1", chapter="3", figure="Table 3.1", seeds=20, quick_seeds=2)
def _table_3_1(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """8-shape heat-map KL, FMP vs ProMP-VM-Mult (Table 3.1)."""
    kwargs = {"duration": 30.0 if quick else None, "n_samples": 2000 if quick else 10_000}

    def stage(finished: Mapping[str, Any]) -> list[RunSpec]:
        return [
            RunSpec("table-3.1", s, table_3_1_run, {**kwargs, "seed": s, "heatmaps": s == seeds[0]})
            for s in seeds
        ]

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        rows = results(runs)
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
            "thesis": THESIS_TABLE_3_1,
            "thesis_ratios": {
                kind: THESIS_TABLE_3_1[f"fmp_{kind}"] / THESIS_TABLE_3_1[f"mult_{kind}"]
                for kind in ("forward", "reverse")
            },
            "n_samples": kwargs["n_samples"],
            "grid": rows[0]["grid"],
        }

    return Experiment("table-3.1", kwargs, [stage], summarise, figures.table_3_1, quick)


@run_function("rhythmic.fig-3.3")
def fig_3_3_run(*, n_draws: int) -> dict:
    """Fig. 3.3: symmetrised FMP against an RBF ProMP on non-aligned toy movements."""
    result = methods.toy_point_to_point(n_draws=n_draws)
    result["cost"] = result["fmp"]["forward_kl"]
    return result


@experiment("fig-3.3", chapter="3", figure="Fig. 3.3")
def _fig_3_3(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """Non-aligned toys, symmetrised FMP vs RBF ProMP (Fig. 3.3)."""
    settings = {"n_draws": 2000 if quick else 10_000}

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        result = runs[0]["result"]
        keys = ("fmp", "rbf_promp", "rbf_reconstruction_rmse")
        return {k: result[k] for k in keys}

    stages = one_run("fig-3.3", fig_3_3_run, **settings)
    return Experiment("fig-3.3", settings, stages, summarise, figures.fig_3_3, quick)


@run_function("rhythmic.limit-cycles")
def limit_cycles_run(*, kind: str, seed: int, duration: float | None) -> dict:
    """Figs. 3.5-3.7, 3.10 (polishing, eight) or 3.11 (wiping): generation from starts."""
    dataset = make_rhythmic_dataset(kind, seed=seed, duration=duration)
    if kind == "wiping":
        spread = methods.generation_spread(dataset, seed=seed)
        window = methods.generation_spread(dataset, seed=seed, phase="window")
        return {
            "kind": kind,
            **spread,
            "window": {mode: window[mode] for mode in ("mean", "sample")},
            "window_mean_trajectory": window["mean_trajectory"],
            "cost": spread["mean"]["cycle_to_cycle_spread"],
        }
    result = methods.limit_cycles(dataset, seed=seed)
    fmp = result["distances"]["FMP"]
    return {"kind": kind, **result, "demonstration": dataset.positions, "cost": max(fmp.values())}


@experiment("limit-cycles", chapter="3", figure="Figs. 3.5-3.7, 3.10, 3.11")
def _limit_cycles(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """Limit cycles, long generations (Figs. 3.5-3.7, 3.10, 3.11)."""
    settings = {"duration": 30.0 if quick else None, "seed": 0}

    def stage(finished: Mapping[str, Any]) -> list[RunSpec]:
        return [
            RunSpec(kind, 0, limit_cycles_run, {**settings, "kind": kind})
            for kind in ("polishing", "eight", "wiping")
        ]

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for result in results(runs):
            kind = result["kind"]
            if kind == "wiping":
                out["fig_3_11"] = {mode: result[mode] for mode in ("mean", "sample")}
                out["fig_3_11"]["window"] = result["window"]
            else:
                out[kind] = {k: result[k] for k in ("period", "distances", "start_distance")}
        return out

    return Experiment("limit-cycles", settings, [stage], summarise, figures.limit_cycles, quick)


@run_function("rhythmic.wiping-robot")
def wiping_robot_run(
    *, mode: str, seed: int, duration: float | None, phase: Phase = "estimate"
) -> dict:
    """FMP wiping on lfd/PandaWiping-v0 from five starts (thesis 3.5.4), one mode and phase."""
    result = methods.wiping_on_robot(seed=seed, duration=duration, mode=mode, phase=phase)
    history: History = result.pop("history")
    result["mode"], result["phase"] = mode, phase
    result["history"] = history.evaluation_summary()
    result["cost"] = float(np.mean(result["ink_left"]))
    return result


@experiment("wiping-robot", chapter="3", figure="Section 3.5.4")
def _wiping_robot(*, quick: bool, seeds: range, out: Path, n_jobs: int) -> Experiment:
    """FMP wiping on the robot from five starts (3.5.4), both modes and both phase rules.

    The summary is ``{phase: {mode: ...}}``: ``"estimate"`` (the start's phase estimated
    on the learned cycle, the default) and ``"window"`` (the thesis's windows' phases).
    """
    settings = {"duration": 30.0 if quick else None, "seed": 0}

    def stage(finished: Mapping[str, Any]) -> list[RunSpec]:
        return [
            RunSpec(
                mode if phase == "estimate" else f"{mode}, window phase",
                0,
                wiping_robot_run,
                {**settings, "mode": mode, "phase": phase},
            )
            for phase in PHASES
            for mode in ("mean", "sample")
        ]

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        keys = ("starts", "ink_erased", "demonstration_ink_erased", "n_windows")
        out: dict[str, dict[str, Any]] = {phase: {} for phase in PHASES}
        for r in results(runs):
            out[r["phase"]][r["mode"]] = {k: r[k] for k in keys}
        return out

    return Experiment("wiping-robot", settings, [stage], summarise, figures.wiping_robot, quick)
