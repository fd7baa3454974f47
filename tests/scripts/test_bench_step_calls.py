"""``scripts/bench_step_calls.py`` and ``scripts/bench_commits.py`` run and write what they say."""

from __future__ import annotations

import json
from pathlib import Path

from tests._scripts import ROOT, run_script


def test_step_calls_times_every_part_and_the_refresh_floor(tmp_path: Path) -> None:
    out = tmp_path / "calls.json"
    run_script("bench_step_calls.py", "--quick", "--out", str(out))
    found = json.loads(out.read_text())
    throwing, pouring = found["lfd/PandaThrowing-v1"], found["lfd/PandaPouring2D-v1"]
    assert {"action_reference", "finish_period", "servo_segment", "feedforward"} <= set(throwing)
    assert all(value > 0 for value in throwing.values())
    floor = [v for k, v in pouring.items() if k.startswith("floor_") and k != "floor_total"]
    assert pouring["floor_total"] == sum(floor) and len(floor) == 7
    # The refresh in Python costs more than its compiled calls alone.
    assert pouring["impedance_refresh"] > pouring["floor_mj_jacSite"] + pouring["floor_dsyevd"]


def test_bench_commits_interleaves_the_two_trees(tmp_path: Path) -> None:
    out = tmp_path / "commits"
    run_script("bench_commits.py", str(ROOT), str(ROOT), "--rounds", "1", "--bench-args",
               "--quick --vector-sizes", "--out", str(out))  # fmt: skip
    report = json.loads((out / "bench_commits.json").read_text())
    (round_,) = report["rounds"]
    assert set(round_) == {"baseline", "change"}
    assert round_["change"]["Pusher-v5"]["over_pusher"] == 1.0
    assert (out / "bench_baseline_1.json").exists() and (out / "bench_change_1.json").exists()


def test_fmp_phase_reports_both_generations(tmp_path: Path) -> None:
    out = tmp_path / "phase.json"
    run_script("fmp_phase.py", "--quick", "--out", str(out))
    report = json.loads(out.read_text())
    assert set(report) == {"window", "estimate"}
    assert report["estimate"]["between_max_lag"] < 0.5 < report["window"]["between_max_lag"]
