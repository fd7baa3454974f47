"""``scripts/bench_active.py``: its quick variant runs and writes what it says."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests._scripts import run_script


def test_bench_active_quick(tmp_path: Path) -> None:
    output = run_script("bench_active.py", "--quick", "--out", str(tmp_path)).stdout
    assert "400-context grid" in output and "TPE 20 evaluations" in output
    record = json.loads((tmp_path / "bench_active.json").read_text())
    assert record["ask_grid_2d_400_s"] > 0


@pytest.mark.parametrize(
    ("reused", "expected", "how"),
    [(0, 50.0, "measured in one call"), (40, 80 * 90 / 2 / 60, "estimated")],
)
def test_bench_active_full_figure_time_is_measured_or_estimated_from_the_runs(
    tmp_path: Path, reused: int, expected: float, how: str
) -> None:
    """A summary completed by --resume timed only its last call: the runs' times are summed."""
    experiment = {
        "quick": False, "seeds": list(range(20)), "n_jobs": 2, "call_wall_s": 3000.0,
        "run_wall_s": 80 * 90.0, "reused_runs": reused,
    }  # fmt: skip
    path = tmp_path / "summary.json"
    path.write_text(json.dumps({"experiment": experiment}))
    output = run_script(
        "bench_active.py", "--quick", "--out", str(tmp_path), "--record", str(path)
    ).stdout
    assert how in output
    bench = json.loads((tmp_path / "bench_active.json").read_text())
    assert bench["full_2d_figure_min"] == pytest.approx(expected)
    assert bench["full_2d_figure_how"].startswith(how)
