"""The ``lfd`` console script: the main job, help, listing, the benchmark's quick variant."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import lfd_envs
from lfd_agents import cli
from lfd_agents.core.history import History
from lfd_agents.experiments.registry import experiments


def test_demo_quick_teaches_asks_and_writes_the_figures(tmp_path: Path) -> None:
    result = cli.main(["demo", "--quick", "--out", str(tmp_path), "--requests", "3"])
    assert result["n_demonstrations"] == [2, 3, 4, 5]
    assert np.all(np.isfinite(result["costs"])) and min(result["costs"]) >= 0
    requested = np.array(result["requested"])
    assert requested.shape == (3, 2)
    for name in ("learning_curve.png", "learned_throws.png"):
        assert (tmp_path / "demo" / name).stat().st_size > 10_000
    history = History.load(tmp_path / "demo" / "history")
    assert [r.modality.value for r in history.results] == ["demonstration"] * 5
    assert "History(agent=ActiveImitationAgent" in repr(history) and len(repr(history)) < 300


def test_list_names_every_experiment_and_env(capsys: pytest.CaptureFixture[str]) -> None:
    listed = cli.main(["list"])
    assert listed["experiments"] == list(experiments())
    assert listed["environments"] == list(lfd_envs.registered_ids())
    printed = capsys.readouterr().out
    assert all(name in printed for name in experiments())


@pytest.mark.parametrize("command", ["demo", "list", "run", "plot", "bench", "export-minari"])
def test_every_command_has_help(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_:
        cli.main([command, "--help"])
    assert exit_.value.code == 0 and "usage: lfd" in capsys.readouterr().out


def test_console_script_reports_errors_in_one_line(tmp_path: Path) -> None:
    lfd = Path(sys.executable).with_name("lfd")
    command = [str(lfd)] if lfd.exists() else [sys.executable, "-m", "lfd_agents"]
    done = subprocess.run(
        [*command, "run", "no-such-experiment", "--out", str(tmp_path)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 2
    assert done.stderr.startswith("lfd: error: unknown experiment 'no-such-experiment'")
    assert "Traceback" not in done.stderr


def test_publish_refuses_the_quick_variant(tmp_path: Path) -> None:
    with pytest.raises(SystemExit, match="--publish needs the full experiment"):
        cli.main(["run", "fig-3.3", "--quick", "--publish", "--out", str(tmp_path)])


def test_bench_quick_prints_the_table_and_writes_its_record(tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    record = cli.main(["bench", "--quick", "--out", str(out)])
    assert json.loads(out.read_text())["envs"].keys() == record["envs"].keys()
    for env_id in lfd_envs.registered_ids():
        # The figures are measured; how they combine is not: a wrong ratio or unit fails.
        row = record["envs"][env_id]
        task = gym.make(env_id).unwrapped.task
        assert row["control_dt_s"] == task.control_dt
        assert row["physics_steps_per_env_step"] == round(task.control_dt / task.physics_dt)
        assert row["env_steps_per_s"] > 0 and row["raw_mj_step_per_s"] > 0
        assert row["env_over_raw"] == pytest.approx(
            row["env_steps_per_s"] * row["physics_steps_per_env_step"] / row["raw_mj_step_per_s"]
        )
        assert row["real_time_factor"] == pytest.approx(row["env_steps_per_s"] * task.control_dt)
    evaluation = record["throwing_evaluation"]
    assert evaluation["threaded_available"] and evaluation["max_cost_difference_m"] < 1e-9


def test_report_tables_from_summaries(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``lfd report``: the tables of every learning-curve experiment found, in registry order."""
    folder = tmp_path / "fig-5.5"
    folder.mkdir()
    summary = {
        "summary": {
            "10 random demos": {"eval_at": [0], "median": [0.13], "seeds": [0, 1]},
            "active IM from 10": {
                "eval_at": [0, 5, 10, 15, 20],
                "median": [0.13, 0.11, 0.1, 0.1, 0.1],
                "seeds": [0, 1],
                "fine_grid_median": 0.09,
            },
        },
        "claims": [
            {
                "claim": "a < b",
                "median_a": 0.1,
                "median_b": 0.13,
                "p_value": 0.01,
                "p_wilcoxon": 0.02,
                "significant": True,
            }
        ],  # fmt: skip
    }
    (folder / "summary.json").write_text(json.dumps(summary))
    chapter4 = tmp_path / "liquid-2d"
    chapter4.mkdir()
    entry = {"eval_at": [0, 5, 10, 15, 20], "median_cost": [9.0, 4.0, 3.0, 2.0, 1.5]}
    (chapter4 / "summary.json").write_text(json.dumps({"summary": {"active": entry}}))
    cli.main(["report", "--results", str(tmp_path), "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert "| active IM from 10 | 2 | 0.130 | 0.110 | 0.100 | 0.100 | 0.100 | 0.090 |" in out
    assert "| a < b | 0.100 | 0.130 | 0.01 | 0.02 | yes |" in out
    assert "| active | 0 | 9.000 | 4.000 | 3.000 | 2.000 | 1.500 |\n" in out
    assert out.index("liquid-2d") < out.index("fig-5.5")
    assert (tmp_path / "results_report.md").exists()
