"""``scripts/tune_rl.py`` and ``scripts/plan_rl.py``: their quick variants run and write what
they say."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests._scripts import run_script

pytest.importorskip("stable_baselines3")
pytest.importorskip("cma")


def test_tune_rl_quick_picks_the_cheapest_setting(tmp_path: Path) -> None:
    out = tmp_path / "tune.json"
    run_script("tune_rl.py", "--quick", "--out", str(out))
    record = json.loads(out.read_text())["tasks"]["throwing"]
    rows = record["rows"]
    assert len(rows) == 2 and all(np.isfinite(r["cma_cost"]) and r["ppo_cost"] >= 0 for r in rows)
    best = min(rows, key=lambda r: r["cma_cost"])
    assert record["best_cma"] == {"spread": best["spread"], "sigma0": best["step"]}
    assert record["chosen"]["cma_sigma0"] == best["step"]
    # Outputs of several runs join: rows of both, the rule applied to all of them.
    merged = tmp_path / "merged.json"
    run_script("tune_rl.py", "--merge", str(out), str(out), "--out", str(merged))
    joined = json.loads(merged.read_text())["tasks"]["throwing"]
    assert joined["rows"] == rows + rows and joined["chosen"] == record["chosen"]
    # The development contexts are none of the test contexts.
    from lfd_envs.registration import task_bundle

    test = task_bundle("throwing").test_contexts(None, None)
    for context in record["development_contexts"]:
        assert np.min(np.linalg.norm(test - np.array(context), axis=1)) > 1e-9


def test_plan_rl_quick_extrapolates_its_short_runs(tmp_path: Path) -> None:
    out = tmp_path / "plan.json"
    run_script("plan_rl.py", "--quick", "--out", str(out))
    record = json.loads(out.read_text())
    task = record["tasks"]["throwing"]
    assert set(task["methods"]) == {"CMA-ES", "CMA-ES-per-context", "PPO-episodic", "PPO", "SAC"}
    for row in task["methods"].values():
        assert row["short_rollouts"] >= 1 and row["s_per_rollout"] >= 0
        expected = row["budget"] * row["s_per_rollout"] + row["evaluations"] * task["evaluation_s"]
        assert row["run_s"] == pytest.approx(expected)
    assert record["total_cpu_h"] == pytest.approx(sum(r["cpu_h"] for r in task["methods"].values()))


def test_every_comparison_task_uses_the_published_tuning_choice() -> None:
    """The RL settings are what ``scripts/tune_rl.py`` chose (docs/results/rl-tuning)."""
    from lfd_agents.experiments.rl_comparison.methods import comparison_tasks
    from lfd_envs.registration import task_bundle

    published = Path(__file__).parents[2] / "docs" / "results" / "rl-tuning" / "tune_rl.json"
    tasks = json.loads(published.read_text())["tasks"]
    assert set(tasks) == set(comparison_tasks())
    for task, entry in tasks.items():
        rl = task_bundle(task).rl
        assert rl is not None
        chosen = {"spread": rl.spread, "cma_sigma0": rl.cma_sigma0}
        chosen["episodic_log_std"] = rl.episodic_log_std
        assert chosen == entry["chosen"], task
