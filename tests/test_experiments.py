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
    assert set(summary["rollouts_to_match"]) == {"PPO", "SAC", "PPO-episodic"}
    # Histories and checkpoints stay in the quick variant's own folder.
    assert all(Path(r["result"]["history"]).parent.parent == folder for r in load_runs(folder))
    assert (folder / "checkpoints").is_dir()
    for curve in summary["curves"].values():
        assert np.all(np.isfinite(curve["mean_cost"]))
    assert summary["reference"]["cost"] >= 0


CHECKS = {
    "pouring-1d": _check_pouring,
    "pouring-2d": _check_pouring,
    "pouring-3d": _check_pouring,
    **{f"liquid-{d}d": _check_pouring for d in (1, 2, 3)},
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
    CHECKS.get(name, lambda summary, folder: None)(summary, folder)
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
