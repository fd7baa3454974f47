"""When to stop asking: a threshold chosen on development seeds, its regret on others.

    python scripts/stopping_rule.py                      # the published summaries
    python scripts/stopping_rule.py --results lfd-output --out lfd-output/stopping.json

For each task, the learner's recorded stopping statistics
(:mod:`lfd_agents.experiments.stopping`: the change of its predicted movements over the
box after each request, and the entropy reduction it expected from each request) and its
test cost at the evaluation points: the threshold of least median regret is chosen on the
development seeds, then applied unchanged to the confirmation seeds. Per task, statistic
and split: the threshold, the median number of requests at stop, the median and quartiles
of the regret against each seed's best stopping point, and the regret of never stopping
early (all 20 requests).

Tasks: the liquid tasks' pre-registered cells (development ``study-liquid-<d>d``,
confirmation ``confirm-liquid-<d>d``; the thesis's cell until one is registered), and
throwing's active imitation (``fig-5.4``: seeds 0-9 develop, 10-19 confirm). A task whose
summaries are missing or lack the statistics is reported as such.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from _common import script_parser, write_json

from lfd_agents.experiments.pouring.methods import PREREGISTERED
from lfd_agents.experiments.stopping import STATISTICS, choose_threshold, stopping_table


def _seeds(summary: dict[str, Any], label: str) -> dict[str, Any] | None:
    """(statistics per name, costs, eval_at, seeds) of one label, None without them."""
    if label not in summary.get("seed_stopping", {}):
        return None
    entry = summary["summary"][label]
    costs = np.asarray(summary["seed_costs"][label], dtype=np.float64)
    records = summary["seed_stopping"][label]
    return {
        "statistics": {k: np.array([r[k] for r in records], dtype=np.float64) for k in STATISTICS},
        "costs": costs,
        "eval_at": list(entry["eval_at"]),
        "seeds": list(entry["seeds"]),
    }


def _load(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.exists() else None


def evaluate(development: dict[str, Any], confirmation: dict[str, Any]) -> dict[str, Any]:
    """Per statistic: the threshold chosen on ``development``, the tables of both splits."""
    out: dict[str, Any] = {}
    for name in STATISTICS:
        dev = development["statistics"][name]
        if not np.isfinite(dev).any():
            out[name] = "not recorded for this learner"
            continue
        threshold = choose_threshold(dev, development["costs"], development["eval_at"])
        out[name] = {
            "development": stopping_table(
                dev, development["costs"], development["eval_at"], threshold
            ),
            "confirmation": stopping_table(
                confirmation["statistics"][name],
                confirmation["costs"],
                confirmation["eval_at"],
                threshold,
            ),
        }
    return out


def _split(found: dict[str, Any], seeds: range) -> dict[str, Any]:
    rows = [k for k, s in enumerate(found["seeds"]) if s in seeds]
    return {
        "statistics": {k: v[rows] for k, v in found["statistics"].items()},
        "costs": found["costs"][rows],
        "eval_at": found["eval_at"],
        "seeds": [found["seeds"][k] for k in rows],
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__, out="lfd-output/stopping.json", quick=None, jobs=None, seed=None
    )
    parser.add_argument("--results", default="docs/results", help="folder of the summaries")
    args = parser.parse_args(argv)
    results = Path(args.results)
    report: dict[str, Any] = {}
    for dims in (1, 2, 3):
        task = f"liquid-{dims}d"
        cell = PREREGISTERED.get(dims) or "mode-uncertainty"
        dev_summary = _load(results / f"study-{task}" / "summary.json")
        confirm_summary = _load(results / f"confirm-{task}" / "summary.json")
        dev = None if dev_summary is None else _seeds(dev_summary, cell)
        confirm = None if confirm_summary is None else _seeds(confirm_summary, cell)
        if dev is None or confirm is None:
            report[task] = "missing: the development or confirmation summary (or its statistics)"
            continue
        report[task] = {"cell": cell, **evaluate(dev, confirm)}
    throwing = _load(results / "fig-5.4" / "summary.json")
    found = None if throwing is None else _seeds(throwing, "active")
    if found is None:
        report["throwing"] = "missing: fig-5.4's summary (or its statistics)"
    else:
        report["throwing"] = {
            "cell": "active (seeds 0-9 develop, 10-19 confirm)",
            **evaluate(_split(found, range(0, 10)), _split(found, range(10, 20))),
        }
    for task, entry in report.items():
        print(f"{task}: {entry if isinstance(entry, str) else entry['cell']}")
        if isinstance(entry, dict):
            for name in STATISTICS:
                value = entry[name]
                if isinstance(value, str):
                    print(f"  {name}: {value}")
                    continue
                for split in ("development", "confirmation"):
                    t = value[split]
                    print(
                        f"  {name:18s} {split:12s} threshold {t['threshold']:.3g}: stop at "
                        f"{t['median_stop']:.0f}, regret {t['median_regret']:.3g} "
                        f"[{t['q25_regret']:.3g}, {t['q75_regret']:.3g}] (all 20: "
                        f"{t['regret_at_last']:.3g})"
                    )
    return write_json(Path(args.out), report)


if __name__ == "__main__":
    main()
