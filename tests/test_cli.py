"""The ``lfd`` console script: the main job, help, listing, the benchmark's quick variant."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import lfd_envs
from lfd_agents import cli
from lfd_agents.core import sweep
from lfd_agents.core.history import History
from lfd_agents.experiments.registry import experiments
from lfd_envs.registration import task_bundle


def test_demo_quick_teaches_asks_and_writes_the_figures(tmp_path: Path) -> None:
    result = cli.main(["demo", "--quick", "--out", str(tmp_path), "--requests", "3", "--video"])
    assert result["n_demonstrations"] == [2, 3, 4, 5]
    assert np.all(np.isfinite(result["costs"])) and min(result["costs"]) >= 0
    requested = np.array(result["requested"])
    assert requested.shape == (3, 2)
    for name in ("learning_curve.png", "learned_throws.png"):
        assert (tmp_path / "demo" / name).stat().st_size > 10_000
    assert (tmp_path / "demo" / "learned_throw.mp4").read_bytes()[4:8] == b"ftyp"  # --video
    history = History.load(tmp_path / "demo" / "history")
    assert [r.modality.value for r in history.results] == ["demonstration"] * 5
    assert "History(agent=ActiveImitationAgent" in repr(history) and len(repr(history)) < 300
    # lfd plot takes the demo's folder (its History), lfd video replays one of its results.
    plotted = cli.main(["plot", str(tmp_path / "demo")])
    assert plotted["paths"] == [str(tmp_path / "demo" / "history_curve.png")]
    video = tmp_path / "last.mp4"
    shown = cli.main(
        ["video", "lfd/PandaThrowing-v1", "--agent", str(tmp_path / "demo" / "history.json"),
         "--every", "8", "--out", str(video)]
    )  # fmt: skip
    # The replay of the last demonstration lands where its recording did.
    assert shown["task_cost"] == pytest.approx(history.results[-1].task_cost, abs=0.02)
    assert shown["frames"] > 10 and video.stat().st_size > 1_000


def test_info_prints_an_environments_documentation(capsys: pytest.CaptureFixture[str]) -> None:
    result = cli.main(["info", "lfd/PandaPouring2D-v1"])
    assert result["text"] == lfd_envs.describe("lfd/PandaPouring2D-v1")
    assert "make_liquid_pouring_2d" in capsys.readouterr().out


def test_overwrite_runs_an_experiment_again(tmp_path: Path) -> None:
    first = cli.main(["run", "fig-3.3", "--quick", "--out", str(tmp_path), "--no-progress"])
    folder = Path(first["folder"])
    (folder / "stale.png").write_bytes(b"x")
    again = cli.main(
        ["run", "fig-3.3", "--quick", "--out", str(tmp_path), "--no-progress", "--overwrite"]
    )
    assert again["summary"]["experiment"]["reused_runs"] == 0
    assert not (folder / "stale.png").exists()  # the folder was emptied first
    assert again["summary"]["fmp"] == first["summary"]["fmp"]  # seeded: the same result


def test_list_names_every_experiment_and_env(capsys: pytest.CaptureFixture[str]) -> None:
    listed = cli.main(["list"])
    assert listed["experiments"] == list(experiments())
    assert listed["environments"] == list(lfd_envs.registered_ids())
    printed = capsys.readouterr().out
    assert all(name in printed for name in experiments())


@pytest.mark.parametrize(
    "command", ["demo", "list", "info", "video", "run", "plot", "bench", "export-minari"]
)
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
    with pytest.raises(ValueError, match="--publish needs the full experiment"):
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
    for row in record["envs"].values():  # the overhead and its ratio to Pusher-v5's
        if "raw_mj_step_per_s" in row:
            physics_s = row["physics_steps_per_env_step"] / row["raw_mj_step_per_s"]
            overhead = 1e6 * (1 / row["env_steps_per_s"] - physics_s)
            assert row["overhead_per_step_us"] == pytest.approx(overhead)
    pusher = record["envs"]["Pusher-v5"]
    assert pusher["physics_steps_per_env_step"] == 5 and pusher["control_dt_s"] == 0.05
    throwing = record["envs"]["lfd/PandaThrowing-v1"]
    ratio = throwing["overhead_per_step_us"] / pusher["overhead_per_step_us"]
    assert throwing["overhead_over_pusher"] == pytest.approx(ratio)
    assert "Ant-v5" in record["envs"]
    for env_id, row in record["envs"].items():  # the raw side replays the env's own physics
        # The replay steps with MuJoCo's own actuator velocities where the env's refresh set
        # them in numpy: round-off, grown through stiff contacts (3D-v1: ~5e-6 in a
        # velocity); a missed input leaves the arm elsewhere (1e2 before the reset settings
        # were replayed). The granular pours (v0) are chaotic: their balls turn that
        # round-off into any difference (0.4 in 100 steps of 3D-v0), so only finite there.
        error = row["replay_max_state_error"]
        if "Pouring" in env_id and env_id.endswith("-v0"):
            assert np.isfinite(error), env_id
        else:
            assert error < 1e-4, env_id
        assert row["recorded_env_steps"] == record["record_steps"]
    assert record["vector_sizes"] == [1, 8]
    for env_id, sizes in record["vectors"].items():
        substeps = record["envs"][env_id]["physics_steps_per_env_step"]
        for row in sizes.values():
            if "skipped" in row:
                assert row["skipped"] == "no vector entry point"
                continue
            physics = row["n_envs"] * substeps * row["vector_steps_per_s"]
            assert row["physics_steps_per_s"] == pytest.approx(physics)
            assert row["vector_over_rollout"] == pytest.approx(
                physics / row["rollout_physics_steps_per_s"]
            )
    checks = {row["check"]: row for row in record["targets"]}
    assert checks["throwing overhead per step / Pusher-v5's"]["measured"] == pytest.approx(ratio)
    assert checks["lfd/PandaThrowing-v1 vector N=32 / rollout"]["verdict"].startswith(
        "not measured"
    )  # --quick runs N = 1 and 8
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
                "quote": "a beats b",
                "median_a": 0.1,
                "median_b": 0.13,
                "gain": 0.23,
                "thesis_gain": 0.3,
                "p_value": 0.01,
                "p_holm": 0.03,
                "margin": None,
                "verdict": "holds",
            },
            {
                "claim": "a@5 not worse than b@5",
                "quote": "on par",
                "median_a": 0.14,
                "median_b": 0.13,
                "p_value": 0.2,
                "p_holm": 0.4,
                "margin": 0.013,
                "verdict": "inconclusive",
            },
            {"claim": "old", "median_a": 0.1, "median_b": 0.2, "p_value": 0.01},
            {
                "claim": "entropy: a < b",
                "median_a": -4.0,
                "median_b": 0.2,
                "gain": 21.0,
                "p_value": 0.001,
                "p_holm": 0.002,
                "verdict": "holds",
            },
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
    assert "| a < b | a beats b | 0.100 | 0.130 | 23 % (30 %) | 0.01 | 0.03 | holds |" in out
    assert "| 0.2 | 0.4 | inconclusive (margin 0.013) |" in out
    assert "| old |  | 0.100 | 0.200 |  | 0.01 |  | (no verdict: re-run) |" in out
    # No gain of a negative median (an entropy): the ratio would mean nothing.
    assert "| entropy: a < b |  | -4.000 | 0.200 |  | 0.001 | 0.002 | holds |" in out
    assert "| active | 0 | 9.000 | 4.000 | 3.000 | 2.000 | 1.500 |\n" in out
    assert out.index("liquid-2d") < out.index("fig-5.5")
    assert (tmp_path / "results_report.md").exists()


def _lfd(argv: list[str], capsys: pytest.CaptureFixture[str], monkeypatch: Any) -> tuple[int, str]:
    """Run the console script in this process: its exit status and what it printed to stderr."""
    monkeypatch.setattr(sys, "argv", ["lfd", *argv])
    with pytest.raises(SystemExit) as exit_:
        cli.entry_point()
    code = exit_.value.code
    return int(code) if isinstance(code, int) else 1, capsys.readouterr().err


def _throwing_database(out: Path) -> Path:
    kind = task_bundle("throwing").database
    assert kind is not None
    return kind.path(out / "databases", quick=True)


def _bad_case(name: str, tmp_path: Path) -> tuple[list[str], str]:
    """Set up one failure: the command and what its one line must say."""
    out = tmp_path / "out"
    if name == "out is a file":
        (tmp_path / "file").write_text("x")
        return ["run", "fig-3.3", "--quick", "--out", str(tmp_path / "file")], "the file"
    if name == "out under a file":
        (tmp_path / "file").write_text("x")
        return ["run", "fig-3.3", "--quick", "--out", str(tmp_path / "file" / "o")], "file/o"
    if name == "empty out":
        return ["run", "fig-3.3", "--quick", "--out", ""], "--out: must name a folder"
    if name == "jobs 0":
        return ["run", "fig-5.4", "--quick", "--jobs", "0", "--out", str(out)], "--jobs"
    if name == "truncated database":
        path = _throwing_database(out)
        path.parent.mkdir(parents=True)
        path.write_bytes(b"PK\x03\x04" + bytes(40))
        return ["run", "throwing-database", "--quick", "--out", str(out)], str(path)
    if name == "random-bytes database":
        path = _throwing_database(out)
        path.parent.mkdir(parents=True)
        path.write_bytes(np.random.default_rng(0).bytes(300))
        return ["run", "throwing-database", "--quick", "--out", str(out)], str(path)
    if name in ("header [] run", "header [] plot"):
        folder = out / "fig-3.3-quick"
        folder.mkdir(parents=True)
        (folder / "experiment.json").write_text("[]")
        if name == "header [] run":
            return ["run", "fig-3.3", "--quick", "--out", str(out)], "is not an experiment header"
        return ["plot", str(folder)], "is not an experiment header"
    if name == "plot a run file":
        runs = out / "toy" / "runs"
        runs.mkdir(parents=True)
        (runs / "a-seed0.json").write_text(json.dumps({"record_digest": "0" * 16}))
        return ["plot", str(runs / "a-seed0.json")], f"lfd plot {out / 'toy'}"
    if name == "plot a plain folder":
        out.mkdir()
        return ["plot", str(out)], "is not an experiment folder"
    if name == "unknown task":
        return ["export-minari", "--task", "lfd/Nope-v0", "--out", str(out)], "--task 'lfd/Nope-v0'"
    if name == "unknown option":
        return ["run", "fig-3.3", "--bogus"], "unrecognized arguments: --bogus"
    if name == "overwrite and resume":
        return ["run", "fig-3.3", "--quick", "--overwrite", "--resume"], "exclude each other"
    if name == "unknown env info":
        return ["info", "lfd/Nope-v0"], "env_id must be one of"
    if name == "bench option":
        return ["bench", "--rounds", "x"], "argument --rounds: invalid int value: 'x'"
    raise AssertionError(name)


BAD_CASES = [
    "out is a file",
    "out under a file",
    "empty out",
    "jobs 0",
    "truncated database",
    "random-bytes database",
    "header [] run",
    "header [] plot",
    "plot a run file",
    "plot a plain folder",
    "unknown task",
    "unknown option",
    "bench option",
    "overwrite and resume",
    "unknown env info",
]


@pytest.mark.parametrize("name", BAD_CASES)
def test_every_failure_is_one_line_naming_the_file_or_argument(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: Any
) -> None:
    """Each is refused before any work with exit status 2 and one ``lfd: error:`` line
    naming what is wrong (the file, the argument), never a traceback."""
    argv, named = _bad_case(name, tmp_path)
    code, err = _lfd(argv, capsys, monkeypatch)
    assert code == 2, err
    assert err.startswith("lfd: error: ") and err.count("\n") == 1, err
    assert named in err and "Traceback" not in err
    assert not (tmp_path / "out" / "databases" / "throwing_quick.npz").exists() or name.endswith(
        "database"
    )


def test_a_write_failure_names_the_file(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: Any
) -> None:
    """A folder that cannot be written (read-only: a PermissionError, simulated since tests
    may run as root) is one line with the reason and the file."""

    def refuse(path: Any, payload: Any, **kwargs: Any) -> Any:
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(sweep, "write_json", refuse)
    code, err = _lfd(["run", "fig-3.3", "--quick", "--out", str(tmp_path)], capsys, monkeypatch)
    header = tmp_path / "fig-3.3-quick" / "experiment.json"
    assert (code, err) == (2, f"lfd: error: Permission denied: {header}\n")


def test_ctrl_c_keeps_the_runs_and_prints_the_resume_command(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: Any
) -> None:
    """Ctrl-C in ``lfd run`` is one line: what finished, and the command that continues."""

    def interrupted(argv: Any = None) -> Any:
        raise sweep.ExperimentInterrupted("fig-5.4", tmp_path / "fig-5.4-quick", 3, 8)

    monkeypatch.setattr(cli, "main", interrupted)
    argv = ["run", "fig-5.4", "--quick", "--out", str(tmp_path / "my out")]
    code, err = _lfd(argv, capsys, monkeypatch)
    assert code == 130
    assert err == (
        f"lfd: interrupted: fig-5.4 interrupted: 3 of 8 runs finished and kept in "
        f"{tmp_path / 'fig-5.4-quick'}; continue with: lfd run fig-5.4 --quick --out "
        f"'{tmp_path / 'my out'}' --resume\n"
    )
    monkeypatch.setattr(cli, "main", lambda argv=None: (_ for _ in ()).throw(KeyboardInterrupt))
    assert _lfd(["list"], capsys, monkeypatch) == (130, "lfd: interrupted\n")


def test_lfd_run_into_a_folder_in_use_is_refused_before_its_database_is_built(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: Any
) -> None:
    """Another process holds the experiment's folder: ``lfd run`` is one line naming it,
    before it builds anything."""
    folder = tmp_path / "fig-5.4-quick"
    code = (
        "import sys, time; from pathlib import Path; from lfd_agents.core.sweep import "
        "folder_lock; lock = folder_lock(Path(sys.argv[1])); lock.__enter__();"
        "print('held', flush=True); time.sleep(60)"
    )
    holder = subprocess.Popen(
        [sys.executable, "-c", code, str(folder)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        argv = ["run", "fig-5.4", "--quick", "--out", str(tmp_path)]
        code_, err = _lfd(argv, capsys, monkeypatch)
    finally:
        holder.kill()
        holder.wait()
    assert code_ == 2 and err.startswith(f"lfd: error: {folder} is in use by another run (pid ")
    assert not (tmp_path / "databases").exists()
