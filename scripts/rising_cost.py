"""Why chapter 4's active learner gets worse after 10 requests: where it asks, what it learns.

    python scripts/rising_cost.py [--results docs/results] [--out lfd-output/rising-cost]
    python scripts/rising_cost.py --publish       # also into docs/results/rising-cost/

Reads the published ``liquid-1d`` and ``liquid-2d`` summaries (their per-seed requested and
demonstrated contexts) and the liquid databases (built into ``<databases>`` on first use,
as ``lfd run`` does), and draws per task, by request: the share of requests within 5 % of
a face of the context box (the test contexts' share as a line), the share of requests the
teacher cannot satisfy (the database's flags), the BayesianProMP's number of components
and its largest weight along the demonstrations (refitted from the database's
demonstrations at the run's contexts), and the test cost. Writes ``rising_cost.json`` and
``rising_cost.png`` (:mod:`lfd_agents.experiments.pouring.analysis`).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from _common import output_dir, script_parser, write_json

from lfd_agents.core.plotting import save_figure
from lfd_agents.experiments.databases import ensure_database, load_database
from lfd_agents.experiments.pouring import analysis
from lfd_envs.domains.pouring import PouringDatabase
from lfd_envs.registration import task_bundle

TASKS = {"liquid-1d": "liquid1d", "liquid-2d": "liquid2d"}
METHODS = ("active", "random", "gp")


def analyse(
    name: str, results: Path, databases: Path, quick: bool = False
) -> dict[str, Any] | None:
    """The analysis of one published summary (None when it lacks per-seed contexts)."""
    path = results / name / "summary.json"
    if not path.exists():
        print(f"{name}: no published summary in {path.parent}")
        return None
    summary = json.loads(path.read_text())
    if "seed_requested" not in summary:
        print(f"{name}: the published summary has no per-seed contexts (re-publish it)")
        return None
    bundle = task_bundle(TASKS[name])
    reference = ensure_database(bundle, quick=quick, out=databases.parent, n_jobs=1)
    database = load_database(
        reference["path"], reference["digest"], PouringDatabase, root=databases.parent
    )
    box = bundle.context_box
    test = np.asarray(summary["test_contexts"])
    out: dict[str, Any] = {
        "test_face_share": float(analysis.near_face(test, box).mean()),
        "methods": {},
    }
    for method in METHODS:
        requested = summary["seed_requested"][method]
        seeds = summary["summary"][method]["seeds"]
        components = [
            analysis.components_along(contexts, database, seed)
            for contexts, seed in zip(summary["seed_contexts"][method], seeds, strict=True)
        ]
        out["methods"][method] = {
            "face_share": analysis.face_share(requested, box).tolist(),
            "infeasible_share": analysis.infeasible_share(requested, database).tolist(),
            "median_components": np.median(
                [c["n_components"] for c in components], axis=0
            ).tolist(),
            "median_largest_weight": np.median(
                [c["largest_weight"] for c in components], axis=0
            ).tolist(),
            "eval_at": summary["summary"][method]["eval_at"],
            "median_cost": summary["summary"][method]["median_cost"],
        }
    return out


def draw(found: dict[str, dict[str, Any]], path: Path) -> Path:
    """One row per task: faces, infeasible requests, components, cost."""
    fig, axes = plt.subplots(len(found), 4, figsize=(16, 3.4 * len(found)), squeeze=False)
    for row, (name, result) in zip(axes, found.items(), strict=True):
        for method, entry in result["methods"].items():
            requests = np.arange(1, len(entry["face_share"]) + 1)
            line = row[0].plot(requests, 100 * np.array(entry["face_share"]), label=method)[0]
            colour = line.get_color()
            row[1].plot(requests, 100 * np.array(entry["infeasible_share"]), color=colour)
            demos = np.arange(2, 2 + len(entry["median_components"]))
            row[2].plot(demos, entry["median_components"], color=colour)
            row[3].plot(entry["eval_at"], entry["median_cost"], marker="o", color=colour)
        row[0].axhline(100 * result["test_face_share"], color="k", ls=":", label="test contexts")
        row[0].set_ylabel(f"{name}\n% of seeds' requests near a face")
        row[1].set_ylabel("% of requests infeasible")
        row[2].set_ylabel("mixture components (median)")
        row[3].set_ylabel("test cost (units), median")
        for ax, label in zip(
            row, ("request", "request", "demonstrations", "requests"), strict=True
        ):
            ax.set_xlabel(label)
        row[0].legend(fontsize=8)
    fig.suptitle("Where the learners ask and what the BGMM does with it (liquid pouring, 20 seeds)")
    return save_figure(fig, path, quick=False)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__,
        out="lfd-output/rising-cost",
        quick="the quick databases (for quick summaries: a test of the script)",
        jobs=None,
        seed=None,
    )
    parser.add_argument("--results", default="docs/results", help="published summaries")
    parser.add_argument("--databases", default="lfd-output/databases", help="database folder")
    parser.add_argument("--publish", action="store_true", help="copy into docs/results/rising-cost")
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    found = {}
    for name in TASKS:
        result = analyse(name, Path(args.results), Path(args.databases), args.quick)
        if result is not None:
            found[name] = result
    if not found:
        raise SystemExit("no summary with per-seed contexts: re-publish liquid-1d or liquid-2d")
    paths = [draw(found, out / "rising_cost.png")]
    write_json(out / "rising_cost.json", found)
    paths.append(out / "rising_cost.json")
    if args.publish:
        target = output_dir(Path(args.results) / "rising-cost")
        for path in paths:
            shutil.copy2(path, target / path.name)
        print(f"published to {target}")
    return found


if __name__ == "__main__":
    main()
