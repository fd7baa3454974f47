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


def _claim_lists() -> dict[str, list]:
    from lfd_agents.experiments.pouring.methods import CLAIMS as POURING
    from lfd_agents.experiments.throwing.methods import CLAIMS as THROWING

    return {
        **{f"liquid-{d}d": c for d, c in POURING.items()},
        **{f"fig-{f}": c for f, c in THROWING.items()},
    }


def test_every_claim_names_labels_and_points_of_its_published_figure() -> None:
    """The claims test what the published summaries hold: their labels and eval points."""
    import json
    from pathlib import Path

    root = Path(__file__).parents[3] / "docs" / "results"
    if not root.is_dir():  # a copy of the package without the published results (mutmut's)
        pytest.skip("docs/results is not in this copy of the tree")
    for name, claims in _claim_lists().items():
        published = json.loads((root / name / "summary.json").read_text())["summary"]
        assert claims and len({c.text for c in claims}) == len(claims), name  # no repeats
        for claim in claims:
            figure = {"liquid-1d": "4.7", "liquid-2d": "4.8", "liquid-3d": "4.9"}.get(
                name, name[4:]
            )
            assert claim.quote and claim.figure == figure
            for label, at in ((claim.better, claim.at), (claim.worse, claim.at_worse)):
                assert label in published, (name, label)
                if claim.metric == "cost":
                    assert at in published[label]["eval_at"], (name, claim.text)
                else:
                    assert 0 <= at <= 20


def test_every_claim_holds_where_its_better_side_clearly_wins() -> None:
    """Each claim, alone, on two labels built to satisfy it by far: its verdict is "holds".

    A claim that compared the wrong labels, columns or direction would not hold here.
    """
    from lfd_agents.experiments.statistics import assess_claims

    rng = np.random.default_rng(3)
    for name, claims in _claim_lists().items():
        for claim in claims:
            columns = [0, 5, 10, 15, 20]
            good = rng.normal(1.0, 0.01, (20, 21))
            bad = rng.normal(2.0, 0.01, (20, 21))
            if claim.kind == "not worse":
                good = rng.normal(2.0, 0.01, (20, 21))  # equal to the baseline
            if claim.kind == "less spread":
                good = rng.normal(2.0, 0.01, (20, 21))
                bad = rng.normal(2.0, 1.0, (20, 21))
            summary: dict = {}
            for label, values in ((claim.worse, bad), (claim.better, good)):
                entry = summary.setdefault(label, {"eval_at": columns, "seeds": list(range(20))})
                # One label on both sides (a change over iterations): low at ``at`` only.
                if claim.better == claim.worse:
                    values = rng.normal(2.0, 0.01, (20, 21))
                    values[:, claim.at] -= 1.0
                entry["seed_costs"] = values[:, columns]
                entry["seed_entropy"] = values
            (found,) = assess_claims([claim], summary)
            assert found["verdict"] == "holds", (name, claim.text, found)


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


def test_holm_adjusts_by_rank_and_keeps_the_order() -> None:
    """By hand: sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1, then made non-decreasing."""
    from lfd_agents.experiments.statistics import holm

    found = holm([0.01, 0.04, 0.03, 0.005])
    np.testing.assert_allclose(found, [0.03, 0.06, 0.06, 0.02])
    assert holm([0.3, 0.02]) == [0.3, 0.04]
    assert holm([0.6, 0.7, 0.1]) == pytest.approx([1.0, 1.0, 0.3])  # capped at 1
    with pytest.raises(ValueError, match="finite probabilities"):
        holm([0.1, float("nan")])


def test_holm_controls_the_family_wise_error_and_is_between_raw_and_bonferroni() -> None:
    """Monte Carlo: 20000 families of 6 true null hypotheses (uniform p-values).

    Holm rejects at least one in at most 5 % of the families (with independent nulls its
    first step decides: ``1 - (1 - 0.05 / 6)^6``, about 4.9 %); raw tests reject in 26 %.
    """
    from lfd_agents.experiments.statistics import holm

    rng = np.random.default_rng(0)
    p = rng.uniform(size=(20000, 6))
    adjusted = np.array([holm(row) for row in p])
    assert np.all(adjusted >= p) and np.all(adjusted <= np.minimum(1, 6 * p) + 1e-15)
    any_rejected = (adjusted < 0.05).any(axis=1).mean()
    assert any_rejected <= 0.05 + 3 * np.sqrt(0.05 * 0.95 / 20000)
    assert (p < 0.05).any(axis=1).mean() > 0.2


def test_non_inferiority_holds_fails_or_is_inconclusive_by_the_margin() -> None:
    """``a < b + 10 % of b's median``: the shifted Mann-Whitney test, both ways."""
    from scipy.stats import mannwhitneyu

    from lfd_agents.experiments.statistics import Claim, assess_claims

    rng = np.random.default_rng(5)
    b = rng.normal(10.0, 0.2, 30)
    claim = Claim("x", "on par", "a", 0, "b", 0, "not worse")

    def verdict(a: np.ndarray) -> dict:
        summary = {k: {"eval_at": [0], "seed_costs": v[:, None]} for k, v in (("a", a), ("b", b))}
        return assess_claims([claim], summary)[0]

    same = verdict(b + rng.normal(0, 0.2, 30))  # on par: well inside the 1.0 margin
    assert same["verdict"] == "holds"
    margin = 0.1 * np.median(b)
    assert same["margin"] == pytest.approx(margin)
    a = b + rng.normal(0, 0.2, 30)
    assert verdict(a)["p_value"] == pytest.approx(
        mannwhitneyu(a - margin, b, alternative="less").pvalue
    )
    assert verdict(b + 2.0)["verdict"] == "fails"  # worse by twice the margin
    # Worse by the margin itself, few seeds: no evidence either way.
    summary = {"a": {"eval_at": [0], "seed_costs": (b[:4] + margin)[:, None]},
               "b": {"eval_at": [0], "seed_costs": b[:4, None]}}  # fmt: skip
    assert assess_claims([claim], summary)[0]["verdict"] == "inconclusive"


def test_a_superiority_claim_against_the_data_fails_reversed_and_entropy_needs_its_values() -> None:
    from lfd_agents.experiments.statistics import Claim, assess_claims

    rng = np.random.default_rng(6)
    summary = {
        "a": {"eval_at": [5], "seed_costs": rng.normal(2.0, 0.1, (20, 1))},
        "b": {"eval_at": [5], "seed_costs": rng.normal(1.0, 0.1, (20, 1))},
    }
    claims = [Claim("x", "a beats b", "a", 5, "b", 5), Claim("x", "lower entropy", "a", 5, "b", 5,
              metric="entropy")]  # fmt: skip
    reversed_, untested = assess_claims(claims, summary)
    assert reversed_["verdict"] == "fails (reversed)" and not reversed_["significant"]
    assert reversed_["gain"] == pytest.approx(1 - np.median(summary["a"]["seed_costs"])
                                              / np.median(summary["b"]["seed_costs"]))  # fmt: skip
    assert untested["verdict"] == "untested" and "p_value" not in untested


def test_less_spread_is_a_one_sided_brown_forsythe_test() -> None:
    from scipy.stats import ttest_ind

    from lfd_agents.experiments.statistics import Claim, assess_claims

    rng = np.random.default_rng(7)
    narrow, wide = rng.normal(5, 0.1, 20), rng.normal(5, 1.0, 20)
    summary = {
        k: {"eval_at": [0], "seed_costs": v[:, None]} for k, v in (("a", narrow), ("b", wide))
    }
    (found,) = assess_claims([Claim("x", "less variance", "a", 0, "b", 0, "less spread")], summary)
    expected = ttest_ind(
        np.abs(narrow - np.median(narrow)), np.abs(wide - np.median(wide)), alternative="less"
    ).pvalue
    assert found["p_value"] == pytest.approx(expected) and found["verdict"] == "holds"
    other = ttest_ind(
        np.abs(narrow - np.median(narrow)), np.abs(wide - np.median(wide)), alternative="greater"
    ).pvalue
    assert found["p_opposite"] == pytest.approx(other) and found["n_pairs"] == 20
    assert np.isnan(found["p_wilcoxon"]) and found["margin"] is None
    # Deviations all equal on both sides: no test is possible, no evidence either way.
    flat = {k: {"eval_at": [0], "seed_costs": [[1.0], [3.0]]} for k in ("a", "b")}
    (none,) = assess_claims([Claim("x", "q", "a", 0, "b", 0, "less spread")], flat)
    assert none["p_value"] == 1.0 and none["p_opposite"] == 1.0 and none["verdict"] == "fails"


def test_the_confirmation_needs_a_preregistered_choice_and_tests_it_against_both_baselines(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from lfd_agents.experiments.pouring import methods

    monkeypatch.setattr(methods, "PREREGISTERED", {1: None, 2: "mean-density", 3: None})
    with pytest.raises(ValueError, match="no pre-registered configuration for the 1D"):
        methods.confirmation_cells(1, quick=False)
    assert methods.confirmation_cells(1, quick=True)[0] == "mode-uncertainty"
    cells = methods.confirmation_cells(2, quick=False)
    assert cells == ("mean-density", "mode-random", "gp-uncertainty", "mode-uncertainty")
    family = methods.confirmation_claims(2, "mean-density")
    assert [c.text for c in family] == [
        "mean-density@10 < mode-random@10", "mean-density@20 < mode-random@20",
        "mean-density@10 < gp-uncertainty@10", "mean-density@20 < gp-uncertainty@20",
    ]  # fmt: skip
    assert all(c.figure == "confirm-2d" for c in family)


def test_claims_at_makes_one_claim_per_stage_with_every_field() -> None:
    from lfd_agents.experiments.statistics import Claim, claims_at

    found = claims_at("4.8", ("q one", "a", (5, 10), "b", "not worse", "entropy"),
                      ("q two", "c", (20,), "d", "better", "cost"))  # fmt: skip
    assert found == [
        Claim("4.8", "q one", "a", 5, "b", 5, "not worse", "entropy"),
        Claim("4.8", "q one", "a", 10, "b", 10, "not worse", "entropy"),
        Claim("4.8", "q two", "c", 20, "d", 20, "better", "cost"),
    ]
    assert [c.text for c in found] == [
        "entropy: a@5 not worse than b@5", "entropy: a@10 not worse than b@10", "c@20 < d@20"
    ]  # fmt: skip
    assert Claim("x", "q", "a", 0, "b", 5, "less spread").text == "a@0 spreads less than b@5"


def test_holm_accepts_the_bounds_of_a_probability_and_refuses_beyond() -> None:
    from lfd_agents.experiments.statistics import holm

    assert holm([0.0, 1.0]) == [0.0, 1.0]
    for bad in ([1.5], [-0.1], [[0.1, 0.2]]):
        with pytest.raises(ValueError, match="finite probabilities"):
            holm(bad)


def test_every_field_of_an_assessed_claim_against_scipy() -> None:
    """Paired by seed (b stored in another seed order), the raw and adjusted p-values, the
    opposite direction, the medians, the gain and the margin, each computed here apart."""
    from scipy.stats import mannwhitneyu, wilcoxon

    from lfd_agents.experiments.statistics import Claim, assess_claims, holm

    rng = np.random.default_rng(8)
    a = rng.normal(1.0, 0.3, (12, 2))
    b = rng.normal(1.3, 0.3, (12, 2))
    order = rng.permutation(12)
    summary = {
        "a": {"eval_at": [5, 10], "seed_costs": a.tolist(), "seeds": list(range(12))},
        "b": {"eval_at": [5, 10], "seed_costs": b[order], "seeds": order.tolist()},
    }
    claims = [Claim("9.9", "a beats b", "a", 10, "b", 10, gain=0.25),
              Claim("9.9", "a on par with b", "a", 5, "b", 5, "not worse")]  # fmt: skip
    better, parity = assess_claims(claims, summary)
    x, y = a[:, 1], b[:, 1]  # seed-aligned
    margin = 0.1 * np.median(b[:, 0])
    p = [mannwhitneyu(x, y, alternative="less").pvalue,
         mannwhitneyu(a[:, 0] - margin, b[:, 0], alternative="less").pvalue]  # fmt: skip
    opposite = [mannwhitneyu(x, y, alternative="greater").pvalue,
                mannwhitneyu(a[:, 0] - margin, b[:, 0], alternative="greater").pvalue]  # fmt: skip
    assert better["figure"] == "9.9" and better["quote"] == "a beats b"
    assert better["kind"] == "better" and better["metric"] == "cost"
    assert better["median_a"] == pytest.approx(np.median(x))
    assert better["median_b"] == pytest.approx(np.median(y))
    assert better["gain"] == pytest.approx(1 - np.median(x) / np.median(y))
    assert better["thesis_gain"] == 0.25 and better["margin"] is None
    assert parity["margin"] == pytest.approx(margin) and parity["thesis_gain"] is None
    for row, raw, other, adjusted, against in zip(
        (better, parity), p, opposite, holm(p), holm(opposite), strict=True
    ):
        assert row["p_value"] == pytest.approx(raw) and row["p_opposite"] == pytest.approx(other)
        assert row["p_holm"] == pytest.approx(adjusted)
        assert row["p_opposite_holm"] == pytest.approx(against)
        assert row["n_pairs"] == 12 and row["significant"] == (adjusted < 0.05)
    assert better["p_wilcoxon"] == pytest.approx(wilcoxon(x, y, alternative="less").pvalue)
    assert parity["p_wilcoxon"] == pytest.approx(
        wilcoxon(a[:, 0] - margin, b[:, 0], alternative="less").pvalue
    )
    # Without ``seeds`` the rows are the seeds 0, 1, ...; equal costs are no evidence.
    same = {k: {"eval_at": [5], "seed_costs": [[1.0], [2.0], [3.0]]} for k in ("a", "b")}
    (row,) = assess_claims([Claim("x", "q", "a", 5, "b", 5)], same)
    assert row["n_pairs"] == 3 and row["p_wilcoxon"] == 1.0 and row["verdict"] == "fails"
    ints = {k: {"eval_at": [5], "seed_costs": [[1], [2], [3]]} for k in ("a", "b")}
    assert assess_claims([Claim("x", "q", "a", 5, "b", 5)], ints)[0]["median_a"] == 2.0
