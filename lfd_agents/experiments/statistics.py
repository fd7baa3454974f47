"""The statistics of the experiments' curves and claims: one place for chapters 4 and 5."""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.stats import mannwhitneyu, wilcoxon


def quartiles(values: Any, suffix: str = "") -> dict[str, Any]:
    """Median and quartiles over the seeds (axis 0) of per-seed values (seeds, ...).

    Keys ``median``, ``q25``, ``q75``, each followed by ``suffix`` (``"_cost"``).
    """
    array = np.asarray(values)
    return {
        f"median{suffix}": np.median(array, axis=0),
        f"q25{suffix}": np.percentile(array, 25, axis=0),
        f"q75{suffix}": np.percentile(array, 75, axis=0),
    }


def compare(
    summary: dict[str, dict[str, Any]],
    better: str,
    at: int,
    worse: str,
    at_worse: int,
    *,
    alternative: str = "less",
) -> dict[str, Any]:
    """One-sided tests of ``better@at < worse@at_worse`` on per-seed costs.

    ``summary[method]`` holds ``eval_at`` (the evaluation points), ``seed_costs`` (seeds,
    len(eval_at)) and optionally ``seeds`` (the seed of each row; default 0, 1, ...).
    The thesis's Mann-Whitney U test (independent samples), and a paired Wilcoxon
    signed-rank test over the seeds both share: the methods of a figure start from each
    seed's same initial demonstrations, so the pairs are matched. ``alternative=
    "greater"`` tests the opposite direction (used for "not significantly worse": the
    claim holds when that test is *not* significant). ``significant`` is the
    Mann-Whitney's at 0.05, as in the thesis.
    """
    a_all = summary[better]["seed_costs"][:, summary[better]["eval_at"].index(at)]
    b_all = summary[worse]["seed_costs"][:, summary[worse]["eval_at"].index(at_worse)]
    test = mannwhitneyu(a_all, b_all, alternative=alternative)
    seeds_a = summary[better].get("seeds", list(range(len(a_all))))
    seeds_b = summary[worse].get("seeds", list(range(len(b_all))))
    common = sorted(set(seeds_a) & set(seeds_b))
    a = np.array([a_all[seeds_a.index(k)] for k in common])
    b = np.array([b_all[seeds_b.index(k)] for k in common])
    if len(common) and np.any(a != b):
        p_paired = float(wilcoxon(a, b, alternative=alternative).pvalue)
    else:  # no pairs, or every difference zero: no evidence either way
        p_paired = 1.0
    symbol = "<" if alternative == "less" else ">"
    return {
        "claim": f"{better}@{at} {symbol} {worse}@{at_worse}",
        "median_a": float(np.median(a_all)),
        "median_b": float(np.median(b_all)),
        "p_value": float(test.pvalue),
        "p_wilcoxon": p_paired,
        "n_pairs": len(common),
        "significant": bool(test.pvalue < 0.05),
    }
