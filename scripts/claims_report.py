"""The thesis's claims tested on published summaries' per-seed costs, Holm within a figure.

    python scripts/claims_report.py [--results docs/results] [--seeds N] [--out FILE]

For summaries published before the claims were quoted and Holm-adjusted (their claim lists
are the older ones), the same tests as a re-published summary will carry
(:func:`lfd_agents.experiments.statistics.assess_claims` on every claim of
``CLAIMS``), from the per-seed costs every summary kept. Entropy claims need per-seed
entropies, which only re-published summaries have: "untested" until then. Prints each
figure's verdict counts and every claim; writes them to ``--out``. ``--seeds N`` tests
each label's first ``N`` seeds only (to set a summary beside a run of fewer seeds: the
same seeds, the same power).
"""

from __future__ import annotations

import collections
import json
from pathlib import Path
from typing import Any

import numpy as np
from _common import script_parser, write_json

from lfd_agents.experiments.pouring.methods import CLAIMS as POURING
from lfd_agents.experiments.statistics import assess_claims
from lfd_agents.experiments.throwing.methods import CLAIMS as THROWING

FAMILIES = {
    **{f"liquid-{dims}d": claims for dims, claims in POURING.items()},
    **{f"fig-{figure}": claims for figure, claims in THROWING.items()},
}


def per_seed(summary: dict[str, Any], n_seeds: int | None = None) -> dict[str, dict[str, Any]]:
    """Label -> ``eval_at``, ``seeds``, ``seed_costs`` (and ``seed_entropy`` where kept).

    With ``n_seeds``, the first ``n_seeds`` rows (seeds) of each only.
    """
    keep = slice(None) if n_seeds is None else slice(0, n_seeds)
    out = {}
    for label, entry in summary["summary"].items():
        found = dict(entry)
        costs = summary.get("seed_costs", {}).get(label, entry.get("seed_costs"))
        found["seed_costs"] = np.asarray(costs, dtype=np.float64)[keep]
        if "seeds" in found:
            found["seeds"] = list(found["seeds"])[keep]
        if label in summary.get("seed_entropy", {}):
            entropy = np.asarray(summary["seed_entropy"][label], dtype=np.float64)
            found["seed_entropy"] = entropy[keep]
        out[label] = found
    return out


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output/claims.json", quick=None, jobs=None, seed=None)
    parser.add_argument("--results", default="docs/results", help="folder of the summaries")
    parser.add_argument("--seeds", type=int, default=None, help="test the first N seeds only")
    args = parser.parse_args(argv)
    report: dict[str, Any] = {}
    for name, claims in FAMILIES.items():
        path = Path(args.results) / name / "summary.json"
        if not path.exists():
            continue
        rows = assess_claims(claims, per_seed(json.loads(path.read_text()), args.seeds))
        counts = collections.Counter(row["verdict"] for row in rows)
        report[name] = {"verdicts": dict(counts), "claims": rows}
        print(f"{name}: {dict(counts)}")
        for row in rows:
            p = row.get("p_holm")
            shown = "" if p is None else f"p Holm {p:.2g}"
            print(f"  {row['claim']:58s} {shown:14s} {row['verdict']}")
    return write_json(Path(args.out), report)


if __name__ == "__main__":
    main()
