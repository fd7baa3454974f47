"""``scripts/throwing_reconstruction.py``: its quick variant runs and writes what it says."""

from __future__ import annotations

import json
from pathlib import Path

from tests._scripts import run_script


def test_chapter_5_basis_reconstructs_every_database_throw(tmp_path: Path) -> None:
    """Issue 18's property on the quick database (10 placements, 10 throws).

    The ridge weights of each demonstration's joints, executed open loop at its goal:
    the can lands (first touches the floor) within 1 cm of where the demonstration's did,
    at worst; it ends within 1.5 cm of the demonstration's final position on average; at
    worst the task cost is 1 cm above that of the demonstration's own recorded joints
    replayed the same way (the recorded joints trail the oracle's commands: the replay is
    the floor of any representation of the recorded data); the joint velocities at
    release differ by less than 0.03 rad/s. (``scripts/throwing_reconstruction.py``
    without ``--quick`` checks the full 460-entry database, where the touchdown, the
    mean and the release velocity hold but the final position's worst case does not:
    far throws that either tip over or roll on after landing.)
    """
    run_script(
        "throwing_reconstruction.py", "--quick", "--margins", "widths", "--out", str(tmp_path)
    )
    record = json.loads((tmp_path / "throwing_reconstruction.json").read_text())
    result = record["reconstruction"]["widths"]
    assert result["unstable"] == 0
    assert result["touchdown_error"]["max"] < 0.01
    assert result["landing_error"]["mean"] < 0.015
    assert result["cost_excess_vs_replay"]["max"] < 0.01
    assert result["release_velocity_error"]["max"] < 0.03
    stops = record["stops"]
    assert stops["n"] == 20 and 0 <= stops["scored_at_T"] <= 20
