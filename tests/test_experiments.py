"""Every experiment's quick variant through ``lfd run``, with what each must show.

The quick variants share one output folder (and so the quick databases, built once).
Full-scale runs are ``lfd run <name>`` and are not part of the default test run.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lfd_agents import cli
from lfd_agents.core.plotting import QUICK_MARK
from lfd_agents.core.sweep import load_runs
from lfd_agents.experiments.registry import experiments
from lfd_envs.physics import simulation_platform

EXPERIMENTS = experiments()


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("lfd-output")


def _run(name: str, out: Path) -> tuple[dict[str, Any], Path]:
    result = cli.main(["run", name, "--quick", "--out", str(out), "--no-progress", "--jobs", "2"])
    folder = Path(result["folder"])
    assert folder == out / f"{name}-quick"
    return json.loads((folder / "summary.json").read_text()), folder


def _check_pouring(summary: dict[str, Any], folder: Path) -> None:
    dims = summary["dims"]
    runs = load_runs(folder)
    assert {r["label"] for r in runs} == {"active", "random", "gp", "conkey19"}
    assert len(runs) == 2 * 4 and summary["claims"] == []  # quick: no claim is tested
    for method in ("active", "random", "gp", "conkey19"):  # per seed: curves and contexts
        assert np.array(summary["seed_entropy"][method]).shape == (2, 5)
        assert [np.array(c).shape for c in summary["seed_requested"][method]] == [(4, dims)] * 2
        assert [np.array(c).shape for c in summary["seed_contexts"][method]] == [(6, dims)] * 2
    n_test = len(summary["test_contexts"])
    for run in runs:
        result = run["result"]
        contexts = np.array(result["contexts"])
        assert contexts.shape == (6, dims)
        assert np.array(result["costs"]).shape == (2, n_test)
        assert np.all(np.array(result["costs"]) >= 0)
        assert len(result["entropy"]) == 5 and np.all(np.isfinite(result["entropy"]))
        assert run["platform"] == simulation_platform()
    # The same initial demonstrations for every method of a seed.
    for seed in range(2):
        firsts = {tuple(np.ravel(r["result"]["contexts"][:2])) for r in runs if r["seed"] == seed}
        assert len(firsts) == 1


def _check_study(summary: dict[str, Any], folder: Path) -> None:
    """The study's quick cells: every model and acquisition, per-seed values, the table."""
    from lfd_agents.experiments.pouring.methods import MODELS, QUICK_FACTORIAL
    from lfd_agents.learners.acquisitions import ACQUISITIONS

    runs = load_runs(folder)
    labels = {r["label"] for r in runs}
    assert labels == set(QUICK_FACTORIAL) and summary["claims"] == []
    assert {label.split("-", 1)[0] for label in labels} == {*MODELS, "dp10"}
    assert {label.split("-", 1)[1] for label in labels} == set(ACQUISITIONS)
    dims = summary["dims"]
    for label in labels:
        (requested,) = summary["seed_requested"][label]
        assert np.array(requested).shape == (4, dims)  # quick: 4 requests, one seed
        assert np.array(summary["seed_entropy"][label]).shape == (1, 5)
    table = (folder / "factorial.md").read_text()
    assert all(f"| {model} |" in table for model in MODELS)


def _check_confirm(summary: dict[str, Any], folder: Path) -> None:
    """Quick: the thesis's cell stands for the unregistered choice; seeds from 100."""
    runs = load_runs(folder)
    assert {r["label"] for r in runs} == {"mode-uncertainty", "mode-random", "gp-uncertainty"}
    assert {r["seed"] for r in runs} == {100} and summary["claims"] == []


def _check_effort(summary: dict[str, Any], folder: Path) -> None:
    runs = load_runs(folder)
    labels = {r["label"] for r in runs}
    assert labels == {"imitation only"} | {
        f"arbitration, effort ratio {r:g}" for r in (1.0, 3.0, 10.0)
    }
    assert (folder / "effort.png").stat().st_size > 5_000


def _check_fig_4_10(summary: dict[str, Any], folder: Path) -> None:
    first = summary["frames"][0]
    assert len(summary["frames"]) == 3
    demonstrated, request = np.array(first["demonstrated"]), np.array(first["next"])
    assert np.min(np.linalg.norm(demonstrated - request, axis=1)) > 0.3


def _check_toys(summary: dict[str, Any], folder: Path) -> None:
    assert summary["coins"]["gold"] == pytest.approx(0.69, abs=0.005)
    assert summary["coins"]["silver"] == pytest.approx(0.64, abs=0.005)
    noisy, far = summary["points"]["x=-2.5"], summary["points"]["x=8.0"]
    assert noisy["entropy_total"] > far["entropy_total"]  # total entropy chases noise
    assert far["entropy_epistemic"] > noisy["entropy_epistemic"]  # epistemic does not
    assert summary["gp_std_at_left_cluster"]["0.1"] < 0.5  # overconfident on the noisy side


def _check_fig_5_8(summary: dict[str, Any], folder: Path) -> None:
    assert set(summary["summary"]) == {
        "active", "random arbitration", "imitation only", "imitation, same demonstrations",
        "intrinsic only",
    }  # fmt: skip
    assert 0.0 <= summary["share_intrinsic"] <= 1.0
    for stats in summary["summary"].values():
        assert np.all(np.isfinite(stats["median"])) and np.all(np.array(stats["median"]) >= 0)


def _check_rl(summary: dict[str, Any], folder: Path) -> None:
    from lfd_agents.experiments.rl_comparison.methods import RL_METHODS

    assert set(summary["rollouts_to_match"]) == set(RL_METHODS) == set(summary["curves"])
    # Histories and checkpoints stay in the quick variant's own folder.
    # Named relative to out (resume and Ray workers do not depend on where out lies).
    histories = [Path(r["result"]["history"]) for r in load_runs(folder)]
    assert all(
        not h.is_absolute() and (folder.parent / h).parent.parent == folder for h in histories
    )
    assert (folder / "checkpoints").is_dir()
    reference = summary["reference"]
    assert reference["median_cost"] == np.median(reference["seed_costs"]) >= 0
    for method, curve in summary["curves"].items():
        costs = np.array(curve["seed_costs"])
        assert np.all(np.isfinite(costs)) and costs.shape == (1, len(curve["rollouts"]))
        assert (
            curve["rollouts"][0] == 0
            and curve["rollouts"][-1] >= summary["methods"][method]["budget"]
        )
        np.testing.assert_allclose(curve["median"], np.median(costs, axis=0))
        # One seed: the interval is the point (or both "not within").
        match = summary["rollouts_to_match"][method]
        assert match["interval_90"] == [match["median"], match["median"]]
        hits = np.flatnonzero(costs[0] <= reference["median_cost"])
        assert match["median"] == (None if hits.size == 0 else curve["rollouts"][hits[0]])
    assert summary["partial"] is False  # the quick variant plans one seed
    # lfd report's RL table: a row per method, its rollouts to match in words.
    from lfd_agents.cli.report import rl_table
    from lfd_agents.experiments.rl_comparison.figures import match_text

    rows = rl_table({folder.name: summary}).splitlines()[2:]
    assert [r.split(" | ")[2] for r in rows] == list(summary["rollouts_to_match"])
    for row, entry in zip(rows, summary["rollouts_to_match"].values(), strict=True):
        assert match_text(entry) in row


def _check_table_3_1(summary: dict[str, Any], folder: Path) -> None:
    rows = summary["per_seed"]
    assert [r["seed"] for r in rows] == [0, 1]
    keys = ("fmp_forward", "fmp_reverse", "mult_forward", "mult_reverse")
    for key in keys:  # the mean and the ratios are the seeds', recomputed here
        assert summary["mean"][key] == pytest.approx(np.mean([r[key] for r in rows]))
        assert all(np.isfinite(r[key]) and r[key] >= 0 for r in rows)
    assert summary["ratios"]["forward"] == pytest.approx(
        summary["mean"]["fmp_forward"] / summary["mean"]["mult_forward"]
    )
    # The FMP models the 8-shape better than ProMP-VM-Mult, even at 30 s (the table's point).
    assert summary["ratios"]["forward"] < 1 and summary["ratios"]["reverse"] < 1
    assert summary["thesis_ratios"]["forward"] == pytest.approx(0.11 / 0.20)
    from lfd_agents.cli.report import table_3_1_text

    text = table_3_1_text(summary)  # the report: ours beside the thesis's numbers
    assert f"{summary['ratios']['forward']:.2f} | 0.55" in text and "| 0.53 |" in text


def _check_fig_3_3(summary: dict[str, Any], folder: Path) -> None:
    for model in ("fmp", "rbf_promp"):
        assert all(0 <= v < 1 for v in summary[model].values())
    assert 0 <= summary["rbf_reconstruction_rmse"] < 0.01  # the RBF ProMP fits its data


def _check_limit_cycles(summary: dict[str, Any], folder: Path) -> None:
    for kind in ("polishing", "eight"):
        assert summary[kind]["period"] > 10
        fmp = summary[kind]["distances"]["FMP"]
        # The FMP returns to its cycle from every start (within 1 cm), inside or outside.
        assert len(fmp) == 4 and max(fmp.values()) < 0.01
        # The thesis's phase rule beside it, from the same starts.
        assert set(summary[kind]["distances"]["FMP (window phase)"]) == set(fmp)
    assert set(summary["fig_3_11"]) == {"mean", "sample", "window"}
    assert set(summary["fig_3_11"]["window"]) == {"mean", "sample"}


def _check_wiping_robot(summary: dict[str, Any], folder: Path) -> None:
    assert set(summary) - {"experiment"} == {"estimate", "window"}  # both phase rules
    for phase in ("estimate", "window"):
        for mode in ("mean", "sample"):
            entry = summary[phase][mode]
            erased = np.array(entry["ink_erased"])
            assert erased.shape == (5,) and np.all((0 <= erased) & (erased <= 1))
            assert entry["demonstration_ink_erased"] > 0.9  # the teacher wipes the board
            assert np.median(erased) > 0.5  # the learned wiping erases most of it too


def _check_databases(summary: dict[str, Any], folder: Path) -> None:
    unit = "units" if folder.name.startswith("liquid") else "balls"
    for dims, n in (("1d", 10), ("2d", 16)):  # the quick databases' sizes
        entry = summary[dims]
        assert entry["n"] == n and entry["unit"] == unit and 0 < entry["n_feasible"] <= n
        assert entry["env_id"].endswith("-v1" if unit == "units" else "-v0")
        assert 0 <= entry["feasible_mean_cost"] <= entry["feasible_max_cost"]
        assert entry["median_cost"] >= 0 and entry["mean_cost"] >= entry["feasible_mean_cost"] / 2


def _check_throwing_database(summary: dict[str, Any], folder: Path) -> None:
    assert (summary["all"]["n"], summary["placing"]["n"], summary["throwing"]["n"]) == (20, 10, 10)
    for part in ("all", "placing", "throwing"):
        entry = summary[part]
        assert 0 <= entry["median_m"] <= entry["p95_m"] <= entry["max_m"]
        assert 0 <= entry["share_at_most_10cm"] <= 1
    assert summary["placing"]["median_m"] < 0.001  # the teacher places to a millimetre
    assert summary["throwing"]["share_at_most_10cm"] >= 0.9
    assert all(r["real_time_factor"] > 1 for r in summary["rollout"].values())


def _check_fig_5_3(summary: dict[str, Any], folder: Path) -> None:
    frames = summary["frames"]
    assert len(frames) == 6
    for k, frame in enumerate(frames):
        assert len(frame["demonstrated"]) == 2 + k  # one more demonstration per request
        assert 0.3 <= frame["next"][0] <= 1.3 and -0.35 <= frame["next"][1] <= 0.35  # in G
        assert sum(frame["weights"]) == pytest.approx(1.0)


def _check_curves(summary: dict[str, Any], folder: Path) -> None:
    """Chapter 5's learning curves: the statistics are their seeds', in metres on G's scale."""
    labels = {
        "5.4": {"active", "random", "min-lik"},
        "5.5": {"10 random demos", "13 random demos", "20 random demos", "active IM from 10"},
        "5.6": {f"{s} IM from {n}" for s in ("active", "random") for n in (5, 10)},
    }[summary["figure"]]
    assert set(summary["summary"]) == labels
    for label, stats in summary["summary"].items():
        costs = np.array(summary["seed_costs"][label])
        assert stats["seeds"] == [0, 1] and costs.shape == (2, len(stats["eval_at"]))
        np.testing.assert_allclose(stats["median"], np.median(costs, axis=0))
        assert np.all(np.array(stats["q25"]) <= stats["median"])
        assert np.all((costs >= 0) & (costs < 1.5))  # distances on a 1 m x 0.7 m goal space


CHECKS = {
    "table-3.1": _check_table_3_1,
    "fig-3.3": _check_fig_3_3,
    "limit-cycles": _check_limit_cycles,
    "wiping-robot": _check_wiping_robot,
    "pouring-databases": _check_databases,
    "liquid-databases": _check_databases,
    "throwing-database": _check_throwing_database,
    "fig-5.3": _check_fig_5_3,
    **{f"fig-{f}": _check_curves for f in ("5.4", "5.5", "5.6")},
    "pouring-1d": _check_pouring,
    "pouring-2d": _check_pouring,
    "pouring-3d": _check_pouring,
    **{f"liquid-{d}d": _check_pouring for d in (1, 2, 3)},
    **{f"study-liquid-{d}d": _check_study for d in (1, 2, 3)},
    **{f"confirm-liquid-{d}d": _check_confirm for d in (1, 2, 3)},
    "effort-arbitration": _check_effort,
    "fig-4.10": _check_fig_4_10,
    "toys-4.3-4.4": _check_toys,
    "fig-5.8": _check_fig_5_8,
    **{name: _check_rl for name in EXPERIMENTS if name.startswith("rl-")},
}


@pytest.mark.parametrize("name", list(EXPERIMENTS))
def test_quick_variant_runs_and_says_quick(name: str, out: Path) -> None:
    summary, folder = _run(name, out)
    assert summary["experiment"]["quick"] is True and summary["experiment"]["runs"] >= 1
    figures = [p for p in folder.iterdir() if p.suffix in (".png", ".md")]
    assert any(p.suffix == ".png" and p.stat().st_size > 5_000 for p in figures), figures
    for table in (p for p in figures if p.suffix == ".md"):
        assert QUICK_MARK in table.read_text()
    CHECKS[name](summary, folder)
    # Run again with --resume: every run is reused and the summary is unchanged.
    again = cli.main(["run", name, "--quick", "--out", str(out), "--no-progress", "--resume"])
    resumed = json.loads((folder / "summary.json").read_text())
    assert resumed["experiment"]["reused_runs"] == summary["experiment"]["runs"]

    def text(record: dict[str, Any]) -> str:  # JSON text: NaN equals NaN there
        return json.dumps({k: v for k, v in record.items() if k != "experiment"}, sort_keys=True)

    assert text(resumed) == text(summary)
    assert again["folder"] == str(folder)


def test_plot_redraws_an_experiment_folder(out: Path) -> None:
    summary, folder = _run("fig-3.3", out / "plot")
    (folder / "fig_3_3.png").unlink()
    cli.main(["plot", str(folder)])
    assert (folder / "fig_3_3.png").exists()
