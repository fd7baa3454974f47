"""``scripts/liquid_oracle_report.py``: its quick variant runs and writes what it says."""

from __future__ import annotations

import json
from pathlib import Path

from tests._scripts import run_script


def test_the_teacher_pours_within_half_a_unit_and_its_replay_is_smooth(tmp_path: Path) -> None:
    """The quick report: 20 demonstrations over the three worlds (6 + 9 + 5 contexts).

    On the feasible contexts every pour ends within 0.5 unit of its target; the open-loop
    replay of the recorded movement (100 samples) costs within 0.5 unit of the
    demonstration (median) and 1.5 (max); 1e-6 perturbations of the replayed movements
    change their costs by at most 1e-3 unit (feasible contexts: a teacher that pours
    everything tilts the 3D pitcher past pi/2, where its Euler angles flip). The full
    report checks 114 contexts.
    """
    run_script("liquid_oracle_report.py", "--quick", "--out", str(tmp_path))
    worlds = json.loads((tmp_path / "liquid_oracle.json").read_text())["worlds"]
    assert sum(world["n"] for world in worlds.values()) == 20
    for world in worlds.values():
        assert world["unstable"] == 0 and world["feasible"] >= 2
        assert world["within_half_unit"] == 1.0
        assert world["replay_difference_median"] <= 0.5
        assert world["replay_difference_max"] <= 1.5
        assert world["perturbation_change_max_feasible"] <= 1e-3
