"""``scripts/table31_settings.py``: Table 3.1's KLs under other heat-map settings."""

from __future__ import annotations

import json
from pathlib import Path

from tests._scripts import run_script


def test_quick_run_reports_every_setting_and_the_samples_shapes(tmp_path: Path) -> None:
    out = tmp_path / "t31.json"
    run_script("table31_settings.py", "--quick", "--out", str(out))
    report = json.loads(out.read_text())
    settings = [k for k in report if k not in ("seeds", "shapes")]
    assert len(settings) == 1 + 3 + 3 + 2  # the default, then one change at a time
    for name in settings:
        row = report[name]
        assert row["ratio_forward"] == row["fmp_forward"] / row["mult_forward"]
    # More smoothing blurs both heat-maps towards each other's: every KL falls.
    assert report["smoothing 4"]["mult_forward"] < report["smoothing 2"]["mult_forward"]
    shapes = report["shapes"]
    assert shapes["demonstrations"]["distance_to_demos_m"] == 0.0
    # The FMP's samples lie on the 8; ProMP-VM-Mult's stray from it (its blurred heat-map).
    assert shapes["fmp"]["distance_to_demos_m"] < shapes["mult"]["distance_to_demos_m"]
