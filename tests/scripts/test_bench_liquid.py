"""``scripts/bench_liquid.py``: its quick variant times the liquid model and records the pour."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests._scripts import run_script


def test_bench_liquid_quick(tmp_path: Path) -> None:
    out = tmp_path / "bench_liquid.json"
    output = run_script("bench_liquid.py", "--quick", "--out", str(out)).stdout
    assert "us/step" in output
    record = json.loads(out.read_text())
    row = record["time_steps"]["0.004"]
    assert record["quick"] and record["repeats"] == 1 and row["steps"] == 1750
    assert 0.0 < row["us_per_step"] and row["episode_ms"] > 0.0
    # The scripted pour empties the full pitcher: the mug fills to its brim, the rest spills.
    assert row["in_mug"] == pytest.approx(60.0) and row["left"] == pytest.approx(0.0, abs=1e-9)
    assert row["in_mug"] + row["spilled"] + row["left"] == pytest.approx(100.0, abs=1e-9)
    # One step per 40-ms period pours the same pitcher the same way, and is measured.
    period = record["period"]
    assert period["periods"] == 175 and period["us_per_period"] > 0.0
    assert period["in_mug"] == pytest.approx(60.0) and period["left"] == pytest.approx(
        0.0, abs=1e-9
    )
    (row,) = record["accuracy"]
    assert (row["fill"], row["speed"]) == (60.0, 1.0)
    assert 0.0 < row["period_midpoint"] < row["period_start_head"]
