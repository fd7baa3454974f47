"""``scripts/profile_step.py``: the per-call breakdown of an env's step and reset."""

from __future__ import annotations

import json
from pathlib import Path

from tests._scripts import run_script


def test_the_breakdown_lists_the_functions_of_most_own_time_per_call(tmp_path: Path) -> None:
    """The quick variant on throwing: every row is per env step (per reset), sorted by own
    time, with shares that add up to at most the whole; mj_step is among the step's rows."""
    run_script("profile_step.py", "--quick", "--ids", "lfd/PandaThrowing-v1", "--top", "40",
               "--out", str(tmp_path))  # fmt: skip
    (result,) = json.loads((tmp_path / "profile_step.json").read_text())["results"]
    assert result["id"] == "lfd/PandaThrowing-v1" and result["steps"] == 20
    assert result["step_wall_us"] > 0 and result["reset_wall_us"] > 0
    for kind in ("step", "reset"):
        rows = result[kind]
        own = [row["own_us"] for row in rows]
        assert own == sorted(own, reverse=True) and 0 < sum(r["share"] for r in rows) <= 1
    step = {row["function"]: row for row in result["step"]}
    physics = [name for name in step if "mj_step" in name]
    assert physics and step[physics[0]]["calls_per_call"] >= 1
    assert "## lfd/PandaThrowing-v1: step" in (tmp_path / "profile_step.md").read_text()
