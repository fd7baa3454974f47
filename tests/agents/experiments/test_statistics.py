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
