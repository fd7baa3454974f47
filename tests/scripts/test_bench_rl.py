"""``scripts/bench_rl.py``: its quick variant runs and writes what it says."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests._scripts import run_script

pytest.importorskip("stable_baselines3")


def test_bench_rl_quick(tmp_path: Path) -> None:
    out = tmp_path / "bench_rl.json"
    run_script("bench_rl.py", "--quick", "--out", str(out))
    record = json.loads(out.read_text())
    for entry in record["envs"].values():
        assert entry["raw_steps_per_s"] > 0 and entry["sb3_1proc_steps_per_s"] > 0
        assert entry["overhead_1proc"] == pytest.approx(
            1 - entry["sb3_1proc_steps_per_s"] / entry["raw_steps_per_s"]
        )
