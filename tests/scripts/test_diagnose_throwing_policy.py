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
        assert np.isfinite(row[f"{key}_mean"]) and row[f"{key}_mean"] >= row[f"{key}_median"] / 2
    # The model's own weights replay its demonstrations: within the database's accuracy
    # (placing < 1 mm, throwing ~1 cm) plus the RBF fit's; a broken fit or replay misses by
    # tens of centimetres.
    assert row["reconstruction_median"] < 0.05
    # Asked at a training goal it predicts that goal's weights (relative to their spread),
    # and lands near it; between the demonstrations it does worse than at them.
    assert row["map_to_own_weights_median"] < 0.1 * row["weight_spread_median"]
    assert row["in_sample_median"] < 0.05 < row["grid_median"]
