"""The claims' statistics: one-sided Mann-Whitney and paired Wilcoxon tests by seed."""

from __future__ import annotations

import numpy as np
import pytest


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


def _summary(costs: dict[str, np.ndarray], seeds: dict[str, list[int]] | None = None) -> dict:
    return {
        k: {
            "eval_at": [0, 5, 10, 15, 20],
            "seed_costs": v,
            **({"seeds": seeds[k]} if seeds else {}),
        }
        for k, v in costs.items()
    }


def test_pairing_by_seed_finds_what_overlapping_samples_hide() -> None:
    """Seeds differ a lot, a beats b by a little on every seed: only the pairs show it.

    Pairing rows instead of seeds (b stored in another seed order) or testing the wrong
    column would fail the exact values below.
    """
    from scipy.stats import mannwhitneyu, wilcoxon

    from lfd_agents.experiments.statistics import compare

    rng = np.random.default_rng(1)
    base = rng.normal(10.0, 3.0, (20, 5)) + np.arange(5) * 7.0  # a column per eval point
    a = base - rng.uniform(0.1, 0.3, (20, 5))
    order = rng.permutation(20)
    summary = _summary({"a": a, "b": base[order]}, {"a": list(range(20)), "b": order.tolist()})
    result = compare(summary, "a", 10, "b", 10)
    mw = mannwhitneyu(a[:, 2], base[:, 2], alternative="less").pvalue
    paired = wilcoxon(a[:, 2], base[:, 2], alternative="less").pvalue
    assert result == {
        "claim": "a@10 < b@10",
        "median_a": pytest.approx(np.median(a[:, 2])),
        "median_b": pytest.approx(np.median(base[:, 2])),
        "p_value": pytest.approx(mw),
        "p_wilcoxon": pytest.approx(paired),
        "n_pairs": 20,
        "significant": bool(mw < 0.05),
    }
    assert mw > 0.3 and paired < 1e-5  # the samples overlap; the pairs do not
    by_row = wilcoxon(a[:, 2], base[order, 2], alternative="less").pvalue
    assert by_row > 1e-3  # what pairing by row would give


def test_partial_seed_overlap_pairs_only_the_common_seeds() -> None:
    from scipy.stats import mannwhitneyu, wilcoxon

    from lfd_agents.experiments.statistics import compare

    rng = np.random.default_rng(2)
    a, b = rng.normal(5, 1, (10, 5)), rng.normal(5.5, 1, (10, 5))
    summary = _summary({"a": a, "b": b}, {"a": list(range(10)), "b": list(range(5, 15))})
    result = compare(summary, "b", 20, "a", 0, alternative="greater")
    assert result["claim"] == "b@20 > a@0" and result["n_pairs"] == 5
    assert result["p_wilcoxon"] == pytest.approx(
        wilcoxon(b[:5, 4], a[5:, 0], alternative="greater").pvalue
    )
    assert result["p_value"] == pytest.approx(
        mannwhitneyu(b[:, 4], a[:, 0], alternative="greater").pvalue
    )
    disjoint = _summary({"a": a, "b": b}, {"a": list(range(10)), "b": list(range(10, 20))})
    assert compare(disjoint, "a", 5, "b", 5)["n_pairs"] == 0
    assert compare(disjoint, "a", 5, "b", 5)["p_wilcoxon"] == 1.0
    same = _summary({"a": a, "b": a.copy()})
    assert compare(same, "a", 5, "b", 5)["p_wilcoxon"] == 1.0  # every difference zero


def test_the_claim_maps_of_chapters_4_and_5_test_what_the_thesis_claims() -> None:
    """Every claim is computed on a summary where the claimed method is clearly better."""
    from lfd_agents.experiments.pouring.methods import CLAIMS
    from lfd_agents.experiments.throwing.methods import claims

    rng = np.random.default_rng(3)

    def costs(level: float) -> np.ndarray:
        return rng.normal(level, 0.1, (20, 5))

    pouring = _summary({"active": costs(1.0), "random": costs(2.0), "gp": costs(2.0),
                        "conkey19": costs(2.0)})  # fmt: skip
    names = {
        1: ["active@5 < random@5"] + [f"active@{n} < gp@{n}" for n in (5, 10, 15, 20)],
        2: ["active@5 < random@10", "active@10 < random@20"],
        3: [f"active@{n} < {o}@{n}" for n in (10, 20) for o in ("random", "gp", "conkey19")],
    }
    from lfd_agents.experiments.statistics import compare

    for dims, expected in names.items():
        found = [compare(pouring, *claim) for claim in CLAIMS[dims]]
        assert [c["claim"] for c in found] == expected
        assert all(c["significant"] and c["n_pairs"] == 20 for c in found)
    labels = {
        "5.4": {"active": 1.0, "random": 2.0, "min-lik": 2.0},
        "5.5": {"active IM from 10": 1.0, "10 random demos": 2.0, "30 random demos": 0.5},
        "5.6": {
            f"{s} IM from {n}": v for n in (5, 10) for s, v in (("active", 1.0), ("random", 2.0))
        },
        "5.8": {"active": 1.0, "imitation only": 1.0, "imitation, same demonstrations": 2.0},
    }
    counts = {"5.4": 7, "5.5": 3, "5.6": 6, "5.8": 3}
    for figure, levels in labels.items():
        summary = _summary({k: costs(v) for k, v in levels.items()})
        if figure == "5.6":  # more intrinsic iterations lower the cost
            for k in summary:
                summary[k]["seed_costs"] = summary[k]["seed_costs"] - np.array([0, 0, 1, 1, 1])
        found = claims(figure, summary)
        assert len(found) == counts[figure], figure
        if figure == "5.8":  # "not worse than imitation only": the greater test must fail
            assert found[0]["claim"] == "active@20 > imitation only@20"
            assert not found[0]["significant"]
            assert all(c["significant"] for c in found[1:])
        else:
            assert all(c["significant"] for c in found), (figure, found)
    assert claims("4.7", {}) == []


def test_quartiles_are_the_order_statistics_over_the_seeds() -> None:
    """Five seeds (rows): the quartiles are the 2nd, 3rd and 4th smallest of each column.

    With ``n = 5`` the linear-interpolation quantile at ``p`` sits at rank ``4 p``, so the
    25th, 50th and 75th percentiles are order statistics, read off by hand; a quantile
    taken over the wrong axis, over the flattened array or at another level fails.
    """
    from lfd_agents.experiments.statistics import quartiles

    values = [[5.0, 10.0], [1.0, 30.0], [4.0, 20.0], [2.0, 50.0], [3.0, 40.0]]
    found = quartiles(values)
    assert sorted(found) == ["median", "q25", "q75"]
    np.testing.assert_array_equal(found["median"], [3.0, 30.0])
    np.testing.assert_array_equal(found["q25"], [2.0, 20.0])
    np.testing.assert_array_equal(found["q75"], [4.0, 40.0])
    named = quartiles(np.array(values), suffix="_cost")
    assert sorted(named) == ["median_cost", "q25_cost", "q75_cost"]
    np.testing.assert_array_equal(named["q75_cost"], [4.0, 40.0])
    # One evaluation point: a vector of per-seed values gives scalars.
    assert quartiles([7.0, 1.0, 3.0, 9.0, 5.0]) == {"median": 5.0, "q25": 3.0, "q75": 7.0}


def test_significance_is_strictly_below_five_percent() -> None:
    """Three seeds each, every ``a`` below every ``b``: the exact one-sided p is 1/C(6, 3).

    Only one of the 20 equally likely rank splits puts all of ``a`` lowest, so p is exactly
    0.05: the thesis's ``p < 0.05`` is not met (a ``<=`` would call it significant).
    """
    from math import comb

    from lfd_agents.experiments.statistics import compare

    summary = {
        "a": {"eval_at": [0], "seed_costs": np.array([[1.0], [2.0], [3.0]])},
        "b": {"eval_at": [0], "seed_costs": np.array([[4.0], [5.0], [6.0]])},
    }
    result = compare(summary, "a", 0, "b", 0)
    assert result["p_value"] == pytest.approx(1 / comb(6, 3), rel=1e-12)
    assert result["significant"] is False
    summary["b"]["seed_costs"] = np.array([[4.0], [5.0], [6.0], [7.0]])  # p = 1/C(7, 3)
    assert compare(summary, "a", 0, "b", 0)["significant"] is True


@pytest.mark.parametrize("n_seeds", [1, 30])
def test_equal_paired_costs_are_no_evidence(n_seeds: int) -> None:
    """Every common seed with the same cost: no paired test is run, ``p_wilcoxon`` is 1.

    scipy's Wilcoxon test on all-zero differences is no answer here (it refuses one pair
    and returns NaN for 30): running it anyway would fail.
    """
    from lfd_agents.experiments.statistics import compare

    costs = np.random.default_rng(4).normal(5.0, 1.0, (n_seeds, 1))
    summary = {
        "a": {"eval_at": [0], "seed_costs": costs},
        "b": {"eval_at": [0], "seed_costs": costs.copy()},
    }
    result = compare(summary, "a", 0, "b", 0)
    assert result["n_pairs"] == n_seeds and result["p_wilcoxon"] == 1.0
