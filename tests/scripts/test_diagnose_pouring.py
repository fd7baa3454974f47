"""``scripts/diagnose_pouring.py``: its quick variant runs and writes what it says."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lfd_agents.core.sweep import digest
from lfd_agents.experiments.pouring import methods as pouring
from lfd_agents.experiments.pouring.study import pouring_n_test
from lfd_envs.registration import task_bundle
from tests._scripts import ROOT, run_script


@pytest.mark.parametrize("world", ["granular", "liquid"])
def test_diagnose_pouring_quick(tmp_path: Path, world: str) -> None:
    """The teacher's replays, and the per-method part read from a result file we control."""
    version, prefix = (0, "pouring") if world == "granular" else (1, "liquid")
    n_test = pouring_n_test(3, version, quick=True)  # the script's --quick test set
    setup = pouring.active_learning_setup(task_bundle(f"{prefix}3d"), n_test=n_test)
    low, high = setup.bundle.context_box.low, setup.bundle.context_box.high
    corner, centre = np.vstack([low, high]), np.tile((low + high) / 2, (2, 1))
    initial = np.tile(low, (2, 1))
    runs = [
        {"method": method, "seed": 0, "contexts": np.vstack([initial, asked]).tolist(),
         "eval_at": [0, 2], "costs": [[10.0] * n_test, [20.0] * n_test]}
        for method, asked in (("corners", corner), ("centre", centre))
    ]  # fmt: skip
    folder = tmp_path / f"{prefix}-3d"
    (folder / "runs").mkdir(parents=True)
    for k, run in enumerate(runs):  # run records as the experiment runner writes them
        record = {
            "key": f"{run['method']}-seed0", "label": run["method"], "seed": 0, "digest": "",
            "run": {}, "result": run, "wall_s": 0.0, "platform": {},
        }  # fmt: skip
        record["record_digest"] = digest(record)
        (folder / "runs" / f"{k}.json").write_text(json.dumps(record))
    summary = {"test_contexts": setup.test_contexts.tolist()}
    (folder / "summary.json").write_text(json.dumps(summary))
    output = run_script(
        "diagnose_pouring.py", "--quick", "--world", world, "--results", str(folder),
        "--out", str(tmp_path),
    ).stdout  # fmt: skip
    assert f"3D teacher on {n_test} test contexts" in output
    result = json.loads((tmp_path / f"diagnose_{prefix}_3d.json").read_text())
    assert result["env_id"] == setup.bundle.env_id
    replays = np.array(result["teacher"]["replay_costs"])
    assert replays.shape == (2, n_test) and np.all(replays >= 0)
    floor = replays[0].mean()
    methods = result["methods"]
    assert methods["corners"]["share_at_face"] == 1.0
    assert methods["corners"]["median_face_distance"] == 0.0
    assert methods["centre"]["share_at_face"] == 0.0
    assert methods["centre"]["median_face_distance"] == pytest.approx(0.5)
    excess = methods["corners"]["median_excess_over_teacher"]
    assert excess == pytest.approx([10.0 - floor, 20.0 - floor])
    if world == "liquid":  # the unavoidable part, from the contexts' amounts
        initial, target = 100 * setup.test_contexts[:, 0], 50 * setup.test_contexts[:, 1]
        shortfall = np.maximum(0.0, target - initial)
        np.testing.assert_allclose(result["teacher"]["shortfall"], shortfall)
        above = methods["centre"]["median_excess_over_shortfall"]
        assert above == pytest.approx([10.0 - shortfall.mean(), 20.0 - shortfall.mean()])
        assert methods["centre"]["share_below_shortfall"] == np.mean(shortfall > 10.0) / 2 + (
            np.mean(shortfall > 20.0) / 2
        )
    else:
        assert "median_excess_over_shortfall" not in methods["corners"]
    # Runs of another test set are refused before any simulation.
    summary["test_contexts"] = summary["test_contexts"][:-1]
    (folder / "summary.json").write_text(json.dumps(summary))
    refused = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "diagnose_pouring.py"), "--quick"]
        + ["--world", world, "--results", str(folder), "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert refused.returncode == 2 and "is not this setup's" in refused.stderr
