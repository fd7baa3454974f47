"""The statistics of the experiments' curves and claims: one place for chapters 4 and 5.

A :class:`Claim` is one comparative sentence of the thesis's figure discussions, quoted,
as a one-sided test on per-seed values; :func:`assess_claims` tests a figure's claims as one
family (Holm's step-down adjustment) and says in words whether each holds. The choices,
stated before any test was run:

* the decision test is the thesis's one-sided Mann-Whitney U test on the per-seed values
  at the claimed evaluation points (independent samples); the paired Wilcoxon test over
  the common seeds is reported beside it;
* "better" holds when its Holm-adjusted p is below :data:`ALPHA`; otherwise it fails, and
  "fails (reversed)" says that the opposite one-sided test is significant after Holm;
* "not worse" (the thesis's "on par", "similar", "without suffering from a performance
  degradation") is a non-inferiority test with the margin :data:`NON_INFERIORITY_MARGIN`
  of the baseline's median: it holds when ``a < b + margin`` is significant, fails when
  ``a > b + margin`` is, and is inconclusive otherwise (a non-significant difference is
  no evidence of parity);
* "less spread" (the thesis's "less variance across experiments") is the one-sided
  Brown-Forsythe test: a t-test on the absolute deviations from each sample's median.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from scipy.stats import mannwhitneyu, ttest_ind, wilcoxon

#: The significance level of every claim (after Holm's adjustment within its figure).
ALPHA = 0.05
#: The margin of every "not worse" claim: this fraction of the baseline's median.
NON_INFERIORITY_MARGIN = 0.10

ClaimKind = Literal["better", "not worse", "less spread"]
Metric = Literal["cost", "entropy"]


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


@dataclass(frozen=True)
class Claim:
    """One comparative sentence of a thesis figure's discussion, as a test.

    ``better@at`` against ``worse@at_worse``: labels of a summary and evaluation points
    (numbers of requests or iterations). ``kind`` and ``metric`` say what is claimed
    (lower ``cost`` or lower epistemic ``entropy``; see the module docstring);
    ``gain`` is the relative improvement ``1 - a / b`` the thesis quotes (its "around 30 %
    better"), reported beside the measured one, None where it quotes none. ``quote`` holds
    the thesis's words.
    """

    figure: str
    quote: str
    better: str
    at: int
    worse: str
    at_worse: int
    kind: ClaimKind = "better"
    metric: Metric = "cost"
    gain: float | None = None

    @property
    def text(self) -> str:
        """The claim in short: ``"active@5 < random@5"``, ``"x@20 not worse than y@20"``."""
        a, b = f"{self.better}@{self.at}", f"{self.worse}@{self.at_worse}"
        prefix = "" if self.metric == "cost" else f"{self.metric}: "
        relation = {
            "better": "<",
            "not worse": "not worse than",
            "less spread": "spreads less than",
        }
        return f"{prefix}{a} {relation[self.kind]} {b}"


#: Where a sentence names no stage it is tested after 5, 10 and 20 requests or iterations
#: (early, middle, end); "at all stages" / "across the whole learning process": every point.
STAGES = (5, 10, 20)
ALL_STAGES = (5, 10, 15, 20)


def claims_at(
    figure: str, *rows: tuple[str, str, Sequence[int], str, ClaimKind, Metric]
) -> list[Claim]:
    """The claims of ``figure`` from rows (quote, better, stages, worse, kind, metric).

    One :class:`Claim` per stage ``n``: ``better@n`` against ``worse@n``.
    """
    return [
        Claim(figure, quote, better, n, worse, n, kind, metric)
        for quote, better, stages, worse, kind, metric in rows
        for n in stages
    ]


def holm(p_values: Sequence[float]) -> list[float]:
    """Holm's step-down adjustment of a family's p-values (same order as given).

    The ``k``-th smallest of ``m`` is multiplied by ``m - k + 1`` (k from 1), made
    non-decreasing in that order and capped at 1: a claim holds at level ``alpha`` when its
    adjusted p is below ``alpha``, which controls the family-wise error rate.
    """
    p = np.asarray(p_values, dtype=np.float64)
    if p.ndim != 1 or np.any(~np.isfinite(p)) or np.any((p < 0) | (p > 1)):
        raise ValueError(f"p_values must be finite probabilities, found {p_values!r:.80}")
    m = p.size
    order = np.argsort(p, kind="stable")
    scaled = np.minimum(1.0, (m - np.arange(m)) * p[order])
    adjusted = np.empty(m)
    adjusted[order] = np.maximum.accumulate(scaled)
    return adjusted.tolist()


def _values(summary: Mapping[str, Any], label: str, at: int, metric: Metric) -> Any:
    """(per-seed values at ``at``, their seeds), or None when the summary lacks them."""
    entry = summary.get(label)
    key = "seed_costs" if metric == "cost" else "seed_entropy"
    if entry is None or key not in entry:
        return None
    values = np.asarray(entry[key], dtype=np.float64)
    if metric == "cost":
        column = list(entry["eval_at"]).index(at)
    else:  # the entropy is recorded after every request: column n is after n requests
        column = at
    seeds = list(entry.get("seeds", range(values.shape[0])))
    return values[:, column], seeds


def _paired(a: Any, seeds_a: list[int], b: Any, seeds_b: list[int], alternative: str) -> tuple:
    """The paired Wilcoxon test over the common seeds: (p, number of pairs)."""
    common = sorted(set(seeds_a) & set(seeds_b))
    x = np.array([a[seeds_a.index(k)] for k in common])
    y = np.array([b[seeds_b.index(k)] for k in common])
    if len(common) and np.any(x != y):
        return float(wilcoxon(x, y, alternative=alternative).pvalue), len(common)
    return 1.0, len(common)  # no pairs, or every difference zero: no evidence either way


def _spread_test(a: Any, b: Any, alternative: str) -> float:
    """One-sided Brown-Forsythe test: ``a``'s spread about its median below ``b``'s."""
    deviation_a, deviation_b = np.abs(a - np.median(a)), np.abs(b - np.median(b))
    if np.all(deviation_a == deviation_a[0]) and np.all(deviation_b == deviation_b[0]):
        return 1.0  # no variation of the deviations: a t-test is undefined
    return float(ttest_ind(deviation_a, deviation_b, alternative=alternative).pvalue)


def assess_claims(
    claims: Sequence[Claim], summary: Mapping[str, Any], alpha: float = ALPHA
) -> list[dict[str, Any]]:
    """Test one figure's ``claims`` on ``summary`` as a family: p-values, Holm, verdicts.

    ``summary[label]`` holds ``eval_at``, ``seed_costs`` (seeds, len(eval_at)), optionally
    ``seeds`` and ``seed_entropy`` (seeds, requests + 1). A claim whose values the summary
    lacks (an entropy claim of a summary without per-seed entropies) is reported
    ``"untested"`` and left out of the family.

    Returns
    -------
    list of dict
        Per claim: ``figure``, ``quote``, ``claim`` (:attr:`Claim.text`), ``kind``,
        ``metric``, ``median_a``, ``median_b``, ``margin`` (non-inferiority; else None),
        ``gain`` (measured ``1 - median_a / median_b``) and ``thesis_gain``, ``p_value``
        (raw, the decision test), ``p_holm``, ``p_opposite`` and ``p_opposite_holm`` (the
        other direction), ``p_wilcoxon`` and ``n_pairs`` (paired, raw), ``verdict`` in
        words (see the module docstring) and ``significant`` (``p_holm < alpha``).
    """
    rows: list[dict[str, Any]] = []
    for claim in claims:
        row: dict[str, Any] = {
            "figure": claim.figure,
            "quote": claim.quote,
            "claim": claim.text,
            "kind": claim.kind,
            "metric": claim.metric,
            "thesis_gain": claim.gain,
        }
        found_a = _values(summary, claim.better, claim.at, claim.metric)
        found_b = _values(summary, claim.worse, claim.at_worse, claim.metric)
        if found_a is None or found_b is None:
            rows.append({**row, "verdict": "untested", "significant": False})
            continue
        (a, seeds_a), (b, seeds_b) = found_a, found_b
        median_a, median_b = float(np.median(a)), float(np.median(b))
        margin = None
        if claim.kind == "less spread":
            p, p_opposite = _spread_test(a, b, "less"), _spread_test(a, b, "greater")
            p_paired, n_pairs = float("nan"), len(set(seeds_a) & set(seeds_b))
        else:
            shift = 0.0
            if claim.kind == "not worse":
                margin = NON_INFERIORITY_MARGIN * abs(median_b)
                shift = margin
            p = float(mannwhitneyu(a - shift, b, alternative="less").pvalue)
            p_opposite = float(mannwhitneyu(a - shift, b, alternative="greater").pvalue)
            p_paired, n_pairs = _paired(a - shift, seeds_a, b, seeds_b, "less")
        gain = 1.0 - median_a / median_b if median_b != 0 else float("nan")
        rows.append(
            {
                **row,
                "median_a": median_a,
                "median_b": median_b,
                "margin": margin,
                "gain": float(gain),
                "p_value": p,
                "p_opposite": p_opposite,
                "p_wilcoxon": p_paired,
                "n_pairs": n_pairs,
            }
        )
    tested = [row for row in rows if "p_value" in row]
    if tested:
        adjusted = holm([row["p_value"] for row in tested])
        opposite = holm([row["p_opposite"] for row in tested])
        for row, p_holm, p_opposite_holm in zip(tested, adjusted, opposite, strict=True):
            holds, against = p_holm < alpha, p_opposite_holm < alpha
            if row["kind"] == "not worse":
                verdict = "holds" if holds else ("fails" if against else "inconclusive")
            else:
                verdict = "holds" if holds else ("fails (reversed)" if against else "fails")
            row.update(
                p_holm=p_holm,
                p_opposite_holm=p_opposite_holm,
                verdict=verdict,
                significant=bool(holds),
            )
    return rows
