"""Chapter 4 experiments: the quick variants of every script, and the statistics helpers."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from lfd_agents.core.sweep import digest
from lfd_agents.experiments import chapter4
from lfd_agents.experiments.catalogue import pouring_n_test
from tests._scripts import ROOT, run_script


@pytest.mark.parametrize("world", ["granular", "liquid"])
def test_diagnose_pouring_quick(tmp_path: Path, world: str) -> None:
    """The teacher's replays, and the per-method part read from a result file we control."""
    version, prefix = (0, "pouring") if world == "granular" else (1, "liquid")
    n_test = pouring_n_test(3, version, quick=True)  # the script's --quick test set
    setup = chapter4.pouring_setup(3, n_test=n_test, version=version)
    low, high = setup.context_low, setup.context_high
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
    assert result["env_id"] == setup.env_id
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


def test_bench_active_quick(tmp_path: Path) -> None:
    output = run_script("bench_active.py", "--quick", "--out", str(tmp_path)).stdout
    assert "400-context grid" in output and "TPE 20 evaluations" in output
    record = json.loads((tmp_path / "bench_active.json").read_text())
    assert record["ask_grid_2d_400_s"] > 0


@pytest.mark.parametrize(
    ("reused", "expected", "how"),
    [(0, 50.0, "measured in one call"), (40, 80 * 90 / 2 / 60, "estimated")],
)
def test_bench_active_full_figure_time_is_measured_or_estimated_from_the_runs(
    tmp_path: Path, reused: int, expected: float, how: str
) -> None:
    """A summary completed by --resume timed only its last call: the runs' times are summed."""
    experiment = {
        "quick": False, "seeds": list(range(20)), "n_jobs": 2, "call_wall_s": 3000.0,
        "run_wall_s": 80 * 90.0, "reused_runs": reused,
    }  # fmt: skip
    path = tmp_path / "summary.json"
    path.write_text(json.dumps({"experiment": experiment}))
    output = run_script(
        "bench_active.py", "--quick", "--out", str(tmp_path), "--record", str(path)
    ).stdout
    assert how in output
    bench = json.loads((tmp_path / "bench_active.json").read_text())
    assert bench["full_2d_figure_min"] == pytest.approx(expected)
    assert bench["full_2d_figure_how"].startswith(how)


def test_compare_is_a_one_sided_mann_whitney_and_a_paired_wilcoxon_test() -> None:
    from scipy.stats import mannwhitneyu, wilcoxon

    from lfd_agents.experiments.statistics import compare

    rng = np.random.default_rng(0)
    low, high = rng.normal(5, 1, (20, 2)), rng.normal(8, 1, (20, 2))
    summary = {
        "a": {"eval_at": [5, 10], "seed_costs": low},
        "b": {"eval_at": [5, 10], "seed_costs": high},
    }
    better = compare(summary, "a", 5, "b", 10)
    assert better["significant"] and better["p_value"] < 1e-4
    assert better["median_a"] == pytest.approx(np.median(low[:, 0]))
    worse = compare(summary, "b", 10, "a", 5)
    assert not worse["significant"] and worse["p_value"] > 0.99
    # The pairs follow the seeds: b's rows in another order pair with a's by seed.
    order = rng.permutation(20)
    summary["b"] = {"eval_at": [5, 10], "seed_costs": high[order], "seeds": order.tolist()}
    summary["a"]["seeds"] = list(range(20))
    paired = compare(summary, "a", 5, "b", 5)
    assert paired["n_pairs"] == 20
    assert paired["p_wilcoxon"] == pytest.approx(
        wilcoxon(low[:, 0], high[:, 0], alternative="less").pvalue
    )
    assert paired["p_value"] == pytest.approx(
        mannwhitneyu(low[:, 0], high[:, 0], alternative="less").pvalue
    )


def test_setups_follow_the_thesis() -> None:
    with pytest.raises(ValueError, match="needs the 2D pouring database"):
        chapter4.pouring_setup(2)
    setup = chapter4.pouring_setup(3, n_test=7)
    assert setup.candidates is None and setup.database is None
    assert setup.test_contexts.shape == (7, 3)
    assert setup.columns == ("pivot_x", "pivot_y", "pivot_z", "roll", "pitch", "yaw")
    again = chapter4.pouring_setup(3, n_test=7)
    np.testing.assert_array_equal(setup.test_contexts, again.test_contexts)
    # The test set is not the entropy set, nor the initial contexts of any seed.
    initial = np.vstack([chapter4.initial_contexts(setup, 2, s) for s in range(20)])
    pool = np.vstack([setup.entropy_contexts, initial])
    assert np.min(np.linalg.norm(setup.test_contexts[:, None] - pool[None], axis=2)) > 1e-6
    np.testing.assert_allclose(np.unique(setup.box.grid(5)[:, 0]), np.linspace(0.05, 1.0, 5))
