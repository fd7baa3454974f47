"""Benchmark the chapter-5 agents: per-iteration ``ask()`` latency on one core.

    python scripts/bench_arbitration.py [--quick]

Each agent gets 10 demonstrations of the throwing shape (7 joints and the can, T = 639,
30 bases per dimension: 300 weights) and is asked once (best of ``--repeats``): active
imitation (target < 2 s), active intrinsic motivation, and the arbitration with its two
refits (target < 10 s). The demonstrations come from the throwing database of ``lfd run``
(``<out>/databases/throwing-v4.npz``) when it exists, else from the quick 10 + 10 database
(built there if missing). The wall time of the full Fig. 5.8 experiment (target < 2 h) is
read from ``<out>/fig-5.8/summary.json`` when it holds a full 20-seed run made in one
call. Writes ``<out>/bench_arbitration.json``.
"""

from __future__ import annotations

import os
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from _common import full_run_experiment, output_dir, script_parser, write_json  # noqa: E402

from lfd_agents import Result  # noqa: E402
from lfd_agents.experiments.databases import DATABASES, ensure_database, load_database  # noqa: E402
from lfd_agents.experiments.throwing import methods as chapter5  # noqa: E402
from lfd_envs.oracle import DatabaseOracle  # noqa: E402
from lfd_envs.registration import task_bundle  # noqa: E402

TARGETS = {"active imitation": 2.0, "active intrinsic motivation": None, "arbitration": 10.0}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__, out="lfd-output", quick="one repeat, 20 TPE evaluations", jobs=None, seed=None
    )
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    bundle = task_bundle("throwing")
    assert bundle.database is not None
    full = bundle.database.path(Path(args.out) / DATABASES, quick=False).exists()
    entry = ensure_database(bundle, quick=not full, out=args.out)
    database = load_database(entry["path"], entry["digest"], root=args.out)
    repeats = 1 if args.quick else args.repeats
    evaluations = 20 if args.quick else 100
    oracle, rng = DatabaseOracle(database), np.random.default_rng(0)
    demonstrations = [
        Result(None, oracle.demonstrate(g, rng)) for g in chapter5.initial_goals(database, 10, 0)
    ]
    results: dict = {"quick": args.quick, "repeats": repeats, "tpe_evaluations": evaluations}
    for label, kind in (
        ("active imitation", "imitation"),
        ("active intrinsic motivation", "intrinsic"),
        ("arbitration", "arbitration"),
    ):
        times = []
        for _ in range(repeats):
            agent = chapter5.make_agent(kind, 0, n_evaluations=evaluations)
            agent.add_results(demonstrations)
            start = time.perf_counter()
            agent.ask()
            times.append(time.perf_counter() - start)
        seconds = min(times)
        results[label] = seconds
        target = TARGETS[label]
        ratio = f" (target {target:.0f} s: {target / seconds:.1f}x)" if target else ""
        print(f"{label}: ask() {seconds:.2f} s with 10 demonstrations{ratio}")
    experiment = full_run_experiment(Path(args.out) / "fig-5.8" / "summary.json")
    if experiment is not None and experiment["reused_runs"] == 0:  # measured in one call
        hours = experiment["call_wall_s"] / 3600
        results["full_fig_5_8_h"] = hours
        print(
            f"full Fig. 5.8 ({experiment['n_jobs']} workers, measured by lfd run): "
            f"{hours:.2f} h (target 2 h: {2 / hours:.2f}x)"
        )
    return write_json(output_dir(args.out) / "bench_arbitration.json", results)


if __name__ == "__main__":
    main()
