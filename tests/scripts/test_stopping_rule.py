"""``scripts/stopping_rule.py``: the threshold comes from the development seeds only."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from tests._scripts import run_script


def _summary(seeds: list[int], change: np.ndarray, costs: np.ndarray) -> dict:
    return {
        "summary": {"active": {"eval_at": [0, 5, 10, 15, 20], "seeds": seeds}},
        "seed_costs": {"active": costs.tolist()},
        "seed_stopping": {
            "active": [
                {"movement_change": row.tolist(), "expected_reduction": [float("nan")] * 20}
                for row in change
            ]
        },
    }


def test_the_rule_is_chosen_on_development_seeds_and_reported_on_the_others(tmp_path: Path) -> None:
    # Seeds 0-9: the cost is least after 10 requests, where the change falls below 0.5.
    change = np.tile(np.linspace(1.0, 0.05, 20), (20, 1))
    costs = np.tile([9.0, 4.0, 2.0, 3.0, 3.5], (20, 1))
    costs[10:] = [9.0, 2.0, 3.0, 3.0, 3.0]  # confirmation seeds: best at 5
    folder = tmp_path / "results" / "fig-5.4"
    folder.mkdir(parents=True)
    (folder / "summary.json").write_text(json.dumps(_summary(list(range(20)), change, costs)))
    out = tmp_path / "stopping.json"
    run_script("stopping_rule.py", "--results", str(tmp_path / "results"), "--out", str(out))
    report = json.loads(out.read_text())
    assert report["liquid-1d"].startswith("missing")
    entry = report["throwing"]["movement_change"]
    assert entry["development"]["median_stop"] == 10 and entry["development"]["median_regret"] == 0
    assert entry["confirmation"]["threshold"] == entry["development"]["threshold"]
    assert entry["confirmation"]["median_stop"] == 10
    assert entry["confirmation"]["median_regret"] == 1.0  # 3 at 10 against 2 at 5
    assert report["throwing"]["expected_reduction"] == "not recorded for this learner"
