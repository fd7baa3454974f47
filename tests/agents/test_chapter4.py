"""Chapter 4 experiments: the quick variants of every script, and the statistics helpers."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from lfd_agents.experiments import chapter4
from lfd_envs.environment import unwrap
from lfd_envs.physics import simulation_platform
from tests._scripts import ROOT, run_script


def test_pouring_reproduction_quick(tmp_path: Path) -> None:
    """3 seeds x 4 methods x 6 demonstrations on the three pouring envs, end to end."""
    run_script("reproduce_chapter4_pouring.py", "--quick", "--out", str(tmp_path))
    for dims, figure in ((1, "fig_4_7.png"), (2, "fig_4_8.png"), (3, "fig_4_9.png")):
        assert (tmp_path / figure).stat().st_size > 10_000
        record = json.loads((tmp_path / f"pouring_{dims}d.json").read_text())
        runs = record["runs"]
        assert sorted({r["method"] for r in runs}) == sorted(chapter4.METHODS)
        assert len(runs) == 3 * len(chapter4.METHODS)
        n_test = len(record["test_contexts"])
        space = unwrap(gym.make(f"lfd/PandaPouring{dims}D-v0")).context_space
        for run in runs:
            contexts = np.array(run["contexts"])
            assert contexts.shape == (6, dims)
            assert np.all((contexts >= space.low - 1e-9) & (contexts <= space.high + 1e-9))
            assert np.array(run["costs"]).shape == (2, n_test)
            assert np.all(np.array(run["costs"]) >= 0)
            assert len(run["entropy"]) == 5 and np.all(np.isfinite(run["entropy"]))
        # Every run says where it was simulated; the record sums them up.
        assert all(run["platform"] == simulation_platform() for run in runs)
        assert record["platforms"] == [{"platform": simulation_platform(), "runs": len(runs)}]
        # The same initial demonstrations for every method of a seed.
        for seed in range(3):
            firsts = {tuple(np.ravel(r["contexts"][:2])) for r in runs if r["seed"] == seed}
            assert len(firsts) == 1
    # An interrupted run leaves its finished runs in the partial file (removed on success);
    # --resume finds every one of them and reproduces the result file unchanged.
    assert not list(tmp_path.glob("*.partial.json"))
    record = json.loads((tmp_path / "pouring_1d.json").read_text())
    assert record["reused_runs"] == 0
    before = record["runs"]
    (tmp_path / "pouring_1d.json").unlink()
    settings = {k: record[k] for k in ("dims", "quick", "n_requests", "test_contexts")}
    (tmp_path / "pouring_1d.partial.json").write_text(json.dumps({**settings, "runs": before}))
    output = run_script(
        "reproduce_chapter4_pouring.py",
        "--quick",
        "--dims",
        "1",
        "--resume",
        "--out",
        str(tmp_path),
    ).stdout
    assert f"{len(before)} finished runs" in output
    resumed = json.loads((tmp_path / "pouring_1d.json").read_text())
    assert resumed["runs"] == before and resumed["reused_runs"] == len(before)
    assert not (tmp_path / "pouring_1d.partial.json").exists()


def test_run_experiment_reuses_done_runs_and_runs_only_the_missing_pairs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    calls: list[tuple[str, int]] = []

    def fake_run_method(setup: object, method: str, seed: int, **kwargs: object) -> dict:
        calls.append((method, seed))
        return {"method": method, "seed": seed, "eval_at": list(kwargs["eval_at"]), "new": True}

    monkeypatch.setattr(chapter4, "run_method", fake_run_method)
    done = [{"method": "gp", "seed": 1, "eval_at": [0, 5], "new": False}]
    checkpointed: list[tuple[str, int]] = []
    runs = chapter4.run_experiment(
        None,
        methods=("gp", "random"),
        seeds=range(2),
        eval_at=(0, 5),
        done=done,
        on_run=lambda run: checkpointed.append((run["method"], run["seed"])),
    )
    assert calls == [("gp", 0), ("random", 0), ("random", 1)]
    assert sorted(checkpointed) == sorted(calls)  # every fresh run, no reused one
    assert [(r["method"], r["seed"], r["new"]) for r in runs] == [
        ("gp", 0, True),
        ("random", 0, True),
        ("gp", 1, False),
        ("random", 1, True),
    ]
    with pytest.raises(ValueError, match="evaluated at other points"):
        chapter4.run_experiment(None, methods=("gp",), seeds=[1], eval_at=(0, 10), done=done)


def test_platforms_counts_each_distinct_platform_and_unrecorded_runs(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.syspath_prepend(str(ROOT / "scripts"))
    from _common import platforms

    here = simulation_platform()
    assert set(here) == {"mujoco", "machine", "cpu"} and all(here.values())
    other = {**here, "cpu": "another processor"}
    runs = [{"platform": here}, {}, {"platform": other}, {"platform": dict(here)}]
    assert platforms(runs) == [
        {"platform": here, "runs": 2},
        {"platform": "unrecorded", "runs": 1},
        {"platform": other, "runs": 1},
    ]
    assert platforms([]) == []


def test_previous_runs_refuses_other_settings(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.syspath_prepend(str(ROOT / "scripts"))
    from _common import previous_runs

    path = tmp_path / "old.json"
    assert previous_runs(path, {"quick": False}) == []
    path.write_text(json.dumps({"quick": False, "test_contexts": [[0.1], [0.2]], "runs": [{}]}))
    assert previous_runs(path, {"quick": False, "test_contexts": np.array([[0.1], [0.2]])}) == [{}]
    with pytest.raises(ValueError, match="its test_contexts is"):
        previous_runs(path, {"test_contexts": np.array([[0.1], [0.3]])})
    with pytest.raises(ValueError, match="its n_requests is None"):
        previous_runs(path, {"n_requests": 20})


def test_diagnose_pouring_quick(tmp_path: Path) -> None:
    """The teacher's replays, and the per-method part read from a result file we control."""
    setup = chapter4.pouring_setup(3, n_test=4)
    low, high = setup.context_low, setup.context_high
    corner, centre = np.vstack([low, high]), np.tile((low + high) / 2, (2, 1))
    initial = np.tile(low, (2, 1))
    runs = [
        {"method": method, "seed": 0, "contexts": np.vstack([initial, asked]).tolist(),
         "eval_at": [0, 2], "costs": [[10.0] * 4, [20.0] * 4]}
        for method, asked in (("corners", corner), ("centre", centre))
    ]  # fmt: skip
    record = {"test_contexts": setup.test_contexts.tolist(), "runs": runs}
    (tmp_path / "pouring_3d.json").write_text(json.dumps(record))
    output = run_script(
        "diagnose_pouring.py", "--quick", "--results", str(tmp_path), "--out", str(tmp_path)
    ).stdout
    assert "3D teacher on 4 test contexts" in output
    result = json.loads((tmp_path / "diagnose_pouring_3d.json").read_text())
    replays = np.array(result["teacher"]["replay_costs"])
    assert replays.shape == (2, 4) and np.all(replays >= 0)
    floor = replays[0].mean()
    methods = result["methods"]
    assert methods["corners"]["share_at_face"] == 1.0
    assert methods["corners"]["median_face_distance"] == 0.0
    assert methods["centre"]["share_at_face"] == 0.0
    assert methods["centre"]["median_face_distance"] == pytest.approx(0.5)
    excess = methods["corners"]["median_excess_over_teacher"]
    assert excess == pytest.approx([10.0 - floor, 20.0 - floor])
    # A result file of another test set is refused before any simulation.
    record["test_contexts"] = record["test_contexts"][:3]
    (tmp_path / "pouring_3d.json").write_text(json.dumps(record))
    refused = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "diagnose_pouring.py"), "--quick"]
        + ["--results", str(tmp_path), "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
    assert refused.returncode == 2 and "is not this setup's" in refused.stderr


def test_fig_4_10_quick_requests_far_from_the_first_demonstrations(tmp_path: Path) -> None:
    run_script("reproduce_fig_4_10.py", "--quick", "--out", str(tmp_path))
    record = json.loads((tmp_path / "fig_4_10.json").read_text())
    assert len(record["frames"]) == 3
    first = record["frames"][0]
    demonstrated, request = np.array(first["demonstrated"]), np.array(first["next"])
    assert np.min(np.linalg.norm(demonstrated - request, axis=1)) > 0.3
    assert (tmp_path / "fig_4_10.png").exists()


def test_toys_script_reproduces_the_coin_values(tmp_path: Path) -> None:
    output = run_script("reproduce_fig_4_3_4_4.py", "--quick", "--out", str(tmp_path)).stdout
    assert "gold 0.69, silver 0.64" in output
    record = json.loads((tmp_path / "toys.json").read_text())
    noisy, far = record["points"]["x=-2.5"], record["points"]["x=8.0"]
    assert noisy["entropy_total"] > far["entropy_total"]  # total entropy chases noise
    assert far["entropy_epistemic"] > noisy["entropy_epistemic"]  # epistemic does not
    gp_low_noise = record["gp_std_at_left_cluster"]["0.1"]
    assert gp_low_noise < 0.5  # overconfident on the noisy cluster (noise std 1)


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
    """A record completed by --resume timed only its last call: the runs' times are summed."""
    runs = [{"wall_s": 90.0}] * 80
    record = {"quick": False, "seeds": 20, "jobs": 2, "wall_s": 3000.0, "runs": runs}
    path = tmp_path / "pouring_2d.json"
    path.write_text(json.dumps({**record, "reused_runs": reused}))
    output = run_script(
        "bench_active.py", "--quick", "--out", str(tmp_path), "--record", str(path)
    ).stdout
    assert how in output
    bench = json.loads((tmp_path / "bench_active.json").read_text())
    assert bench["full_2d_figure_min"] == pytest.approx(expected)
    assert bench["full_2d_figure_how"].startswith(how)


def test_compare_is_a_one_sided_mann_whitney_test() -> None:
    rng = np.random.default_rng(0)
    low, high = rng.normal(5, 1, (20, 2)), rng.normal(8, 1, (20, 2))
    summary = {
        "a": {"eval_at": [5, 10], "seed_costs": low},
        "b": {"eval_at": [5, 10], "seed_costs": high},
    }
    better = chapter4.compare(summary, "a", 5, "b", 10)
    assert better["holds"] and better["p_value"] < 1e-4
    assert better["median_better"] == pytest.approx(np.median(low[:, 0]))
    worse = chapter4.compare(summary, "b", 10, "a", 5)
    assert not worse["holds"] and worse["p_value"] > 0.99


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
