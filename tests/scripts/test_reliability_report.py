"""``scripts/reliability_report.py``: its scenarios run, record and tabulate (a cheap few)."""

from __future__ import annotations

import json
from pathlib import Path

from tests._scripts import run_script


def test_scenarios_are_recorded_and_put_beside_an_earlier_record(tmp_path: Path) -> None:
    """Three cheap scenarios of this code: an unknown task is one ``lfd: error:`` line with
    status 2, files honour umask 022; ``--before`` puts an earlier record in its column."""
    names = ["cli-unknown-task", "umask"]
    run_script("reliability_report.py", "--only", *names, "--out", str(tmp_path / "a"))
    record = json.loads((tmp_path / "a" / "reliability.json").read_text())
    outcomes = record["outcomes"]
    assert list(outcomes) == ["cli-unknown-task", "resume-spelt", "umask"]
    assert outcomes["cli-unknown-task"]["status"] == 2
    assert outcomes["cli-unknown-task"]["one_line"] is True
    assert outcomes["cli-unknown-task"]["last_line"].startswith("lfd: error: --task 'lfd/Nope-v0'")
    assert outcomes["resume-spelt"]["status"] == 0 and outcomes["umask"]["modes"] == ["0o644"]
    earlier = tmp_path / "before.json"
    earlier.write_text(json.dumps({"outcomes": {"umask": {"modes": ["0o600"]}}}))
    run_script(
        "reliability_report.py", "--only", "cli-unknown-task", "--before", str(earlier),
        "--out", str(tmp_path / "b"),
    )  # fmt: skip
    table = (tmp_path / "b" / "reliability.md").read_text().splitlines()
    assert table[0] == "| scenario | before | after |"
    assert table[2].startswith("| cli-unknown-task | (not run) | status 2, ")
