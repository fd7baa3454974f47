"""Tables of the chapter-4 and chapter-5 figures from their experiment summaries.

    python scripts/results_report.py [--results lfd-output] [--out lfd-output]

For each experiment found under ``--results`` (``lfd run <name>`` or the published
``docs/results``): chapter 4's ``pouring-{1,2,3}d`` (granular, balls) and
``liquid-{1,2,3}d`` (liquid, units), per method the median over seeds of the test-set mean
cost after 0, 5, 10, 15 and 20 requested demonstrations; chapter 5's Figs. 5.4, 5.5, 5.6
and 5.8, per method the median task cost (m) on the 5 x 5 goals at each evaluation point
(iterations 0, 5, 10, 15, 20) and on the 10 x 10 grid after the last one. Then every
claim with its one-sided Mann-Whitney and paired Wilcoxon p-values. Writes
``<out>/results_report.md``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from _common import output_dir, script_parser

from lfd_agents.core.plotting import markdown_table, write_markdown

#: (folder, title) of the experiments reported, in this order.
EXPERIMENTS = (
    *((f"pouring-{d}d", f"Fig. 4.{6 + d}, granular pouring (v0, balls)") for d in (1, 2, 3)),
    *((f"liquid-{d}d", f"Fig. 4.{6 + d} on the liquid (v1, units)") for d in (1, 2, 3)),
    *((f"fig-{f}", f"Fig. {f}, throwing (m)") for f in ("5.4", "5.5", "5.6", "5.8")),
)


def tables(summary: dict[str, Any]) -> str:
    """The cost and claim tables of one figure's summary."""
    rows = []
    fine_grid = any("fine_grid_median" in e for e in summary["summary"].values())  # ch. 5
    for label, entry in summary["summary"].items():
        medians = entry["median"] if "median" in entry else entry["median_cost"]  # ch. 5, 4
        costs = dict(zip(entry["eval_at"], medians, strict=True))
        cells = [f"{costs[k]:.3f}" if k in costs else "" for k in (0, 5, 10, 15, 20)]
        row = [label, len(entry.get("seeds", [])), *cells]
        if fine_grid:
            fine = entry.get("fine_grid_median")
            row.append("" if fine is None else f"{fine:.3f}")
        rows.append(row)
    header = ["method", "seeds", "@0", "@5", "@10", "@15", "@20"]
    text = markdown_table(header + (["10 x 10 @last"] if fine_grid else []), rows)
    claims = [
        [c["claim"], f"{c['median_a']:.3f}", f"{c['median_b']:.3f}", f"{c['p_value']:.2g}",
         f"{c['p_wilcoxon']:.2g}", "yes" if c["significant"] else "no"]
        for c in summary.get("claims", [])
    ]  # fmt: skip
    if claims:
        header = ["claim", "median a", "median b", "p Mann-Whitney", "p Wilcoxon", "holds (MW)"]
        text += "\n" + markdown_table(header, claims)
    return text


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", quick=None, jobs=None, seed=None)
    parser.add_argument("--results", default="lfd-output", help="folder of the experiments")
    args = parser.parse_args(argv)
    parts, found = [], {}
    for name, title in EXPERIMENTS:
        path = Path(args.results) / name / "summary.json"
        if not path.exists():
            continue
        summary = json.loads(path.read_text())
        found[name] = str(path)
        parts.append(f"### {title}: `{name}`\n\n" + tables(summary))
    text = "\n".join(parts)
    write_markdown(output_dir(args.out) / "results_report.md", text, quick=False)
    print(text)
    return {"figures": found}


if __name__ == "__main__":
    main()
