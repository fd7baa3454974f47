"""``lfd report``: the tables of the learning-curve experiments, from their summaries.

For every registered experiment whose summary lies under ``--results`` (``lfd run
<name>``'s output, or the published ``docs/results``) and holds learning curves (chapter
4's ``pouring-*`` and ``liquid-*``, chapter 5's ``fig-5.4`` ... ``fig-5.8``): per method the
median over seeds of the test-set mean cost at 0, 5, 10, 15 and 20 requests (chapter 5
adds the 10 x 10 grid after the last one), then every claim of the thesis with its
one-sided Mann-Whitney p-value, raw and Holm-adjusted within its figure, and its verdict in
words (:func:`claim_row`). The RL comparison's summaries (``rl-<task>``)
give one table of every task and method: the yardstick, the rollouts to match with their
bootstrap interval and the final cost (:func:`rl_table`; the README's RL table is this
one, from ``docs/results``). Chapter 3's ``table-3.1`` is printed beside the thesis's
numbers, ``limit-cycles`` and ``wiping-robot`` with both FMP phase rules
(:data:`CHAPTER_3`). The report goes to ``<out>/results_report.md``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from lfd_agents.core.plotting import markdown_table, write_markdown
from lfd_agents.experiments.registry import ExperimentInfo, experiments
from lfd_agents.experiments.rl_comparison.figures import cost_text, match_text

#: Evaluation points (requests) of the tables' columns.
COLUMNS = (0, 5, 10, 15, 20)


def has_curves(summary: dict[str, Any]) -> bool:
    """Whether a summary holds per-method learning curves (``summary[label]["eval_at"]``)."""
    entries = summary.get("summary")
    return isinstance(entries, dict) and all(
        isinstance(e, dict) and "eval_at" in e for e in entries.values()
    )


def tables(summary: dict[str, Any]) -> str:
    """The cost and claim tables of one experiment's summary."""
    rows = []
    fine_grid = any("fine_grid_median" in e for e in summary["summary"].values())  # ch. 5
    for label, entry in summary["summary"].items():
        medians = entry["median"] if "median" in entry else entry["median_cost"]  # ch. 5, 4
        costs = dict(zip(entry["eval_at"], medians, strict=True))
        cells = [f"{costs[k]:.3f}" if k in costs else "" for k in COLUMNS]
        row = [label, len(entry.get("seeds", [])), *cells]
        if fine_grid:
            fine = entry.get("fine_grid_median")
            row.append("" if fine is None else f"{fine:.3f}")
        rows.append(row)
    header = ["method", "seeds", *(f"@{k}" for k in COLUMNS)]
    text = markdown_table(header + (["10 x 10 @last"] if fine_grid else []), rows)
    claims = [claim_row(c) for c in summary.get("claims", [])]
    if claims:
        header = ["claim", "the thesis", "median a", "median b", "gain (thesis)", "p", "p Holm",
                  "verdict"]  # fmt: skip
        text += "\n" + markdown_table(header, claims)
    return text


def _p(value: Any) -> str:
    return "" if value is None else f"{value:.2g}"


def claim_row(claim: dict[str, Any]) -> list[str]:
    """One claim's row: its test, the thesis's words, medians, gains, p-values, verdict.

    ``gain`` is ``1 - median a / median b`` (the thesis's quoted one in brackets), left
    blank where a median is not positive (an entropy, which may be negative: a ratio of
    its medians means nothing); the p-values are the one-sided Mann-Whitney test's, raw and
    Holm-adjusted within the figure (:func:`~lfd_agents.experiments.statistics.assess_claims`).
    A summary made before the Holm adjustment has no verdict: its row says "(no verdict:
    re-run)".
    """
    if claim.get("verdict") == "untested":
        return [claim["claim"], claim.get("quote", ""), "", "", "", "", "",
                "untested (no per-seed values)"]  # fmt: skip
    gain = claim.get("gain")
    thesis = claim.get("thesis_gain")
    ratio_means_something = claim["median_a"] > 0 and claim["median_b"] > 0
    gains = "" if gain is None or not ratio_means_something else f"{100 * gain:.0f} %"
    if thesis is not None:
        gains += f" ({100 * thesis:.0f} %)"
    margin = claim.get("margin")
    verdict = claim.get("verdict", "(no verdict: re-run)")
    if margin is not None:
        verdict += f" (margin {margin:.3g})"
    return [
        claim["claim"],
        claim.get("quote", ""),
        f"{claim['median_a']:.3f}",
        f"{claim['median_b']:.3f}",
        gains,
        _p(claim.get("p_value")),
        _p(claim.get("p_holm")),
        verdict,
    ]


def is_rl_comparison(summary: dict[str, Any]) -> bool:
    """Whether a summary is an RL comparison's (``rl-<task>``)."""
    return isinstance(summary.get("rollouts_to_match"), dict) and "reference" in summary


def rl_table(summaries: dict[str, dict[str, Any]]) -> str:
    """Task x method: rollouts to match [90 % interval] and final cost (median, quartiles)."""
    rows = []
    for summary in summaries.values():
        reference = summary["reference"]
        yardstick = (
            f"{reference['method']} @{reference['n_demonstrations']}: "
            f"{reference['median_cost']:.3g} {summary['unit']}"
        )
        for method, entry in summary["rollouts_to_match"].items():
            seeds = len(summary["curves"][method]["seeds"])
            partial = (
                " (partial)" if seeds < summary.get("planned_seeds", {}).get(method, 0) else ""
            )
            rows.append(
                [
                    summary["env_id"],
                    yardstick,
                    method,
                    match_text(entry),
                    cost_text(summary["final_cost"][method]),
                    f"{seeds}{partial}",
                ]
            )
    header = ["task", "yardstick (median)", "RL method", "rollouts to match [90 %]",
              "final cost (quartiles)", "seeds"]  # fmt: skip
    return markdown_table(header, rows)


def table_3_1_text(summary: dict[str, Any]) -> str:
    """Table 3.1: our mean +- std of each KL over seeds beside the thesis's, and the ratios."""
    mean, std, thesis = summary["mean"], summary["std"], summary["thesis"]
    rows = [
        [
            f"{kind} KL, {model}",
            f"{mean[f'{key}_{kind}']:.3f} +- {std[f'{key}_{kind}']:.3f}",
            f"{thesis[f'{key}_{kind}']:.2f}",
        ]
        for kind in ("forward", "reverse")
        for key, model in (("mult", "ProMP-VM-Mult"), ("fmp", "FMP"))
    ]
    rows += [
        [
            f"{kind} ratio FMP / ProMP-VM-Mult",
            f"{summary['ratios'][kind]:.2f}",
            f"{summary['thesis_ratios'][kind]:.2f}",
        ]  # fmt: skip
        for kind in ("forward", "reverse")
    ]
    n = len(summary["per_seed"])
    return markdown_table(["", f"ours ({n} seeds)", "thesis"], rows)


def limit_cycles_text(summary: dict[str, Any]) -> str:
    """The limit cycles' distances per model and start, and Fig. 3.11's spreads."""
    parts = []
    for kind in ("polishing", "eight"):
        if kind not in summary:
            continue
        distances = summary[kind]["distances"]
        starts = list(summary[kind]["start_distance"])
        rows = [[model, *[f"{d[s]:.4f}" for s in starts]] for model, d in distances.items()]
        parts.append(f"{kind}, distance of the last period to the demonstrations (m):\n\n"
                     + markdown_table(["model", *starts], rows))  # fmt: skip
    return "\n".join(parts)


def wiping_robot_text(summary: dict[str, Any]) -> str:
    """The share of ink erased from the five starts, per FMP phase rule and mode."""
    rows = [
        [phase, mode, f"{np.mean(entry['ink_erased']):.3f}", f"{min(entry['ink_erased']):.3f}"]
        for phase, modes in summary.items()
        if isinstance(modes, dict)
        for mode, entry in modes.items()
        if isinstance(entry, dict) and "ink_erased" in entry
    ]
    return markdown_table(["FMP phase", "mode", "ink erased (mean)", "worst start"], rows)


#: Chapter 3's experiments and the text of their tables in the report.
CHAPTER_3 = {
    "table-3.1": table_3_1_text,
    "limit-cycles": limit_cycles_text,
    "wiping-robot": wiping_robot_text,
}


def _title(info: ExperimentInfo, summary: dict[str, Any]) -> str:
    unit = summary.get("unit", "m" if info.chapter == "5" else "")
    where = summary.get("env_id", "")
    parts = [info.figure or info.name, where, f"costs in {unit}" if unit else ""]
    return ", ".join(p for p in parts if p)


def report(results: str | Path, out: str | Path) -> dict[str, Any]:
    """Write ``<out>/results_report.md`` from the summaries under ``results``.

    Returns
    -------
    dict
        ``text`` (the markdown), ``figures`` (experiment -> summary path), ``path``.
    """
    parts, found, rl = [], {}, {}
    for name, info in experiments().items():
        path = Path(results) / name / "summary.json"
        if not path.exists():
            continue
        summary = json.loads(path.read_text())
        if is_rl_comparison(summary):
            found[name], rl[name] = str(path), summary
            continue
        if name in CHAPTER_3:
            found[name] = str(path)
            parts.append(f"### {_title(info, summary)}: `{name}`\n\n" + CHAPTER_3[name](summary))
            continue
        if not has_curves(summary):
            continue
        found[name] = str(path)
        parts.append(f"### {_title(info, summary)}: `{name}`\n\n" + tables(summary))
    if rl:
        parts.append("### RL baselines against learning from demonstration\n\n" + rl_table(rl))
    text = "\n".join(parts)
    target = write_markdown(Path(out) / "results_report.md", text, quick=False)
    return {"text": text, "figures": found, "path": str(target)}
