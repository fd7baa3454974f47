"""``scripts/quick_digests.py``: two runs of the same code give the same digests; a change shows."""

from __future__ import annotations

import json
from pathlib import Path

from tests._scripts import run_script


def test_the_same_code_gives_the_same_digests_and_a_changed_result_is_named(
    tmp_path: Path,
) -> None:
    for name in ("a", "b"):
        run_script("quick_digests.py", "fig-3.3", "--out", str(tmp_path / name), "--jobs", "1")
    a, b = (tmp_path / name / "quick_digests.json" for name in ("a", "b"))
    report = json.loads(run_script("quick_digests.py", "--compare", str(a), str(b)).stdout)
    assert report["same"] == ["fig-3.3"] and report["differ"] == {}
    changed = json.loads(b.read_text())
    changed["fig-3.3"]["runs"]["fig-3.3-seed0"] = "0" * 64
    changed["fig-3.3"]["summary_entries"]["fmp"] = "0" * 64
    b.write_text(json.dumps(changed))
    report = json.loads(run_script("quick_digests.py", "--compare", str(a), str(b)).stdout)
    assert report["differ"] == {"fig-3.3": {"runs": ["fig-3.3-seed0"], "summary_entries": ["fmp"]}}
