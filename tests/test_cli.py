"""The ``lfd`` console script: the main job, help, listing, the benchmark's quick variant."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import lfd_envs
from lfd_agents import cli
from lfd_agents.core.history import History
from lfd_agents.experiments.catalogue import EXPERIMENTS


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
    assert listed["experiments"] == list(EXPERIMENTS)
    assert listed["environments"] == list(lfd_envs.registered_ids())
    printed = capsys.readouterr().out
    assert all(name in printed for name in EXPERIMENTS)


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
        row = record["envs"][env_id]
        assert row["env_steps_per_s"] > 0 and 0 < row["env_over_raw"] < 1.5
    evaluation = record["throwing_evaluation"]
    assert evaluation["threaded_available"] and evaluation["max_cost_difference_m"] < 1e-9
