"""``scripts/rising_cost.py`` and its analysis: faces, infeasible requests, components."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from lfd_agents.experiments.databases import ensure_database, load_database
from lfd_agents.experiments.pouring import analysis
from lfd_envs.context_box import ContextBox
from lfd_envs.domains.pouring import PouringDatabase
from tests._scripts import run_script


def test_near_face_is_within_the_tolerance_of_the_boxs_width() -> None:
    box = ContextBox([0.0, 0.0], [1.0, 2.0])
    points = [[0.5, 1.0], [0.04, 1.0], [0.5, 1.91], [0.5, 1.89], [0.96, 0.09]]
    np.testing.assert_array_equal(analysis.near_face(points, box), [False, True, True, False, True])
    shares = analysis.face_share([[[0.5, 1.0], [0.0, 1.0]], [[0.01, 1.0], [0.5, 1.0]]], box)
    np.testing.assert_array_equal(shares, [0.5, 0.5])


@pytest.fixture(scope="module")
def quick(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, PouringDatabase]:
    out = tmp_path_factory.mktemp("rising")
    reference = ensure_database("liquid2d", quick=True, out=out)
    return out, load_database(reference["path"], reference["digest"], PouringDatabase, root=out)


def test_infeasible_share_reads_the_databases_flags_and_components_refit(quick) -> None:
    _, database = quick
    feasible = database.feasible()
    contexts = database.contexts
    requested = [contexts[[0, 1]], contexts[[1, 0]]]
    expected = np.array([~feasible[[0, 1]], ~feasible[[1, 0]]], dtype=float).mean(axis=0)
    np.testing.assert_array_equal(analysis.infeasible_share(requested, database), expected)
    along = analysis.components_along(contexts[:5], database, seed=0)
    assert len(along["n_components"]) == 4  # after 2, 3, 4, 5 demonstrations
    assert all(
        1 <= k <= min(5, n - 1) for k, n in zip(along["n_components"], range(2, 6), strict=True)
    )
    assert all(0 < w <= 1 for w in along["largest_weight"])


def test_the_script_draws_and_writes_from_a_summary_with_per_seed_contexts(quick) -> None:
    out, database = quick
    results = out / "results"
    contexts = database.contexts
    rng = np.random.default_rng(0)
    summary = {"test_contexts": contexts[:3].tolist(), "summary": {}, "seed_requested": {},
               "seed_contexts": {}}  # fmt: skip
    for method in ("active", "random", "gp"):
        rows = [rng.permutation(len(contexts))[:5] for _ in range(2)]
        summary["summary"][method] = {"seeds": [0, 1], "eval_at": [0, 3],
                                      "median_cost": [5.0, 4.0]}  # fmt: skip
        summary["seed_contexts"][method] = [contexts[r].tolist() for r in rows]
        summary["seed_requested"][method] = [contexts[r[2:]].tolist() for r in rows]
    (results / "liquid-2d").mkdir(parents=True)
    (results / "liquid-2d" / "summary.json").write_text(json.dumps(summary))
    target = out / "analysis"
    run_script("rising_cost.py", "--quick", "--results", str(results), "--databases",
               str(out / "databases"), "--out", str(target))  # fmt: skip
    found = json.loads((target / "rising_cost.json").read_text())
    assert list(found) == ["liquid-2d"] and (target / "rising_cost.png").stat().st_size > 5_000
    entry = found["liquid-2d"]["methods"]["active"]
    assert len(entry["face_share"]) == 3 and len(entry["median_components"]) == 4


def test_claims_report_tests_the_published_summaries_per_seed_costs(tmp_path: Path) -> None:
    """One figure's summary: its claims tested, verdicts counted, entropy untested."""
    rng = np.random.default_rng(2)
    labels = {"active": 1.0, "random": 2.0, "gp": 2.0, "conkey19": 2.0}
    summary = {
        "summary": {k: {"eval_at": [0, 5, 10, 15, 20], "seeds": list(range(20))} for k in labels},
        "seed_costs": {k: rng.normal(v, 0.1, (20, 5)).tolist() for k, v in labels.items()},
    }
    (tmp_path / "liquid-1d").mkdir()
    (tmp_path / "liquid-1d" / "summary.json").write_text(json.dumps(summary))
    out = tmp_path / "claims.json"
    run_script("claims_report.py", "--results", str(tmp_path), "--out", str(out))
    report = json.loads(out.read_text())
    assert list(report) == ["liquid-1d"]
    verdicts = report["liquid-1d"]["verdicts"]
    assert verdicts["untested"] == 3  # the entropy claims: no per-seed entropies
    assert verdicts["holds"] >= 9  # active beats random, the GP and Conkey19 by far
    # --seeds 3: the first 3 seeds only; a 3 vs 3 Mann-Whitney test's smallest one-sided p
    # is 1/20 = 0.05, so after Holm's adjustment no "better" claim can hold.
    few = tmp_path / "few.json"
    run_script("claims_report.py", "--results", str(tmp_path), "--seeds", "3", "--out", str(few))
    rows = json.loads(few.read_text())["liquid-1d"]["claims"]
    assert all(r["verdict"] != "holds" for r in rows if r["claim"].startswith("active@5 <"))
    better = [r for r in rows if " < " in r["claim"] and "p_value" in r]
    assert better and min(r["p_value"] for r in better) >= 0.05 - 1e-12
