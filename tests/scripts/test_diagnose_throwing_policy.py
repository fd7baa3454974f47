"""``scripts/diagnose_throwing_policy.py``: its quick variant runs and writes what it says."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tests._scripts import run_script


def test_policy_diagnostic_quick(tmp_path: Path) -> None:
    run_script("diagnose_throwing_policy.py", "--quick", "--seeds", "1", "--out", str(tmp_path))
    record = json.loads((tmp_path / "diagnose_policy.json").read_text())
    (row,) = record["rows"]
    (trial,) = record["trials"]
    assert trial["trials"] == 2 and 0 <= trial["inside_goal_space"] <= 2
    for key in ("grid", "in_sample", "reconstruction"):
        assert 0.0 <= row[f"{key}_median"] < 5.0 and np.isfinite(row[f"{key}_mean"])
    assert 0.0 <= row["map_to_own_weights_median"] and row["weight_spread_median"] > 0
