"""``scripts/mutation_report.py``: its quick variant mutates one module and scores it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests._scripts import run_script

pytest.importorskip("mutmut")


def test_the_quick_mutation_report_scores_the_context_box(tmp_path: Path) -> None:
    run_script("mutation_report.py", "--quick", "--out", str(tmp_path), "--jobs", "2")
    summary = json.loads((tmp_path / "mutation" / "summary.json").read_text())
    (module,) = summary["modules"]
    entry = summary["modules"][module]
    assert module == "lfd_envs/context_box.py" and entry["mutants"] > 100
    counted = entry["mutants"] - entry["equivalent"]
    outcomes = ("killed", "timeout", "survived", "not covered", "suspicious")
    assert sum(entry[k] for k in outcomes) == counted
    assert entry["score"] == pytest.approx((entry["killed"] + entry["timeout"]) / counted)
    assert len(entry["surviving"]) == entry["survived"] + entry["not covered"] + entry["suspicious"]
    assert "| `lfd_envs/context_box.py` |" in (tmp_path / "mutation" / "summary.md").read_text()
    # Again on an unchanged tree: mutmut keeps every verdict (a wrong copy or a changed
    # configuration would re-test or lose them).
    run_script("mutation_report.py", "--quick", "--again", "--out", str(tmp_path), "--jobs", "2")
    again = json.loads((tmp_path / "mutation" / "summary.json").read_text())
    assert again["again"] is True and again["modules"] == summary["modules"]
    # Collecting reads the same outcomes without running mutmut.
    run_script("mutation_report.py", "--quick", "--collect", "--out", str(tmp_path))
    collected = json.loads((tmp_path / "mutation" / "summary.json").read_text())
    assert collected["collect"] is True and collected["modules"] == summary["modules"]
