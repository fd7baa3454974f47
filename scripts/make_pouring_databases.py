"""Build the pouring demonstration databases (thesis 4.6.1) and a figure like Fig. 4.6.

    python scripts/make_pouring_databases.py [--jobs 2] [--quick]

1D: 100 demonstrations at c = 0.05 + 0.95 k / 99; 2D: a 20 x 20 grid (400). ``--quick``
builds 10 and a 4 x 4 sub-grid instead. Writes ``<out>/pouring_{1,2}d.npz``, ``fig_4_6.png`` (a
subset of demonstrations coloured by context) and ``summary.json`` with the oracle's
task-cost statistics over each database and the build times.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from _common import output_dir, script_parser, write_json
from _datasets import quick_contexts

from lfd_envs.domains.pouring.database import (
    PouringDatabase,
    database_contexts,
    make_pouring_database,
)


def statistics(database: PouringDatabase) -> dict:
    costs = database.task_costs
    feasible = database.feasible()
    return {
        "n": len(database),
        "mean_cost": float(costs.mean()),
        "median_cost": float(np.median(costs)),
        "n_feasible": int(feasible.sum()),
        "feasible_mean_cost": float(costs[feasible].mean()) if feasible.any() else None,
        "feasible_share_cost_at_most_2": float(np.mean(costs[feasible] <= 2))
        if feasible.any()
        else None,
        "mean_spilled": float(database.outcomes["balls_spilled"].mean()),
        "max_lost": int(database.outcomes["balls_lost"].max()),
    }


def plot(databases: dict[int, PouringDatabase], path: Path) -> None:
    fig, axes = plt.subplots(1, len(databases), figsize=(5.5 * len(databases), 4))
    axes = np.atleast_1d(axes)
    for ax, (dims, database) in zip(axes, databases.items(), strict=True):
        contexts = database.contexts
        colour = contexts[:, 0] if dims == 1 else contexts[:, 1]
        order = np.linspace(0, len(database) - 1, min(len(database), 25)).astype(int)
        cmap = plt.get_cmap("viridis")
        for k in order:
            ax.plot(database.time, database.movements[k, :, 0], color=cmap(colour[k]), lw=1)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("tilt (rad)")
        ax.set_title(f"{dims}D: coloured by {'pitcher fill' if dims == 1 else 'desired mug fill'}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="results/pouring", jobs=2, seed=0)
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    summary: dict = {"quick": args.quick, "jobs": args.jobs, "seed": args.seed}
    databases = {}
    for dims in (1, 2):
        contexts = quick_contexts(dims) if args.quick else database_contexts(dims)
        start = time.perf_counter()
        database = make_pouring_database(dims, contexts=contexts, seed=args.seed, n_jobs=args.jobs)
        seconds = time.perf_counter() - start
        database.save(out / f"pouring_{dims}d.npz")
        databases[dims] = database
        summary[f"{dims}d"] = {**statistics(database), "build_time_s": seconds}
        print(f"{dims}D: {summary[f'{dims}d']}")
    plot(databases, out / "fig_4_6.png")
    write_json(out / "summary.json", summary)

    return summary


if __name__ == "__main__":
    main()
