"""``scripts/bench_impedance_refresh.py``: the per-call timing of one impedance refresh."""

from __future__ import annotations

import json
from pathlib import Path

from tests._scripts import ROOT, run_script


def test_the_micro_benchmark_times_the_refresh_and_its_parts(tmp_path: Path) -> None:
    """``--micro`` with a few calls: every part timed, the whole refresh costing more than
    each of its parts, and the library that was measured recorded."""
    out = tmp_path / "micro.json"
    output = run_script(
        "bench_impedance_refresh.py", "--micro", "--calls", "20", "--rounds", "2", "--out", str(out)
    ).stdout
    record = json.loads(out.read_text())
    rows = record["micro"]
    assert set(rows) == {
        "ImpedanceActuators.refresh", "ImpedanceDynamics.refresh", "_task_space_inertia",
        "_null_direction", "_factor", "_pose_error", "mj_jacSite + mj_solveM",
        "mj_tendon + mj_transmission",
    }  # fmt: skip
    for row in rows.values():
        assert row["best_us"] > 0 and row["median_us"] > 0
    whole = rows["ImpedanceActuators.refresh"]["best_us"]
    assert all(row["best_us"] < whole for name, row in rows.items() if name.startswith("_"))
    assert Path(record["versions"]["lfd_envs_path"]).parent == ROOT / "lfd_envs"
    assert "ImpedanceActuators.refresh" in output
