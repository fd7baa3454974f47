"""Reproduce thesis Figs. 4.7-4.9: active learning of Bayesian ProMPs on our pouring envs.

    python scripts/reproduce_chapter4_pouring.py --dims 2 [--jobs 2] [--seeds 20] [--quick]

For every method (Active, Random, GP, Conkey19) and seed: 2 random initial
demonstrations, then 20 requested ones; the task cost of ``predict`` on the fixed test
set after 0, 5, 10, 15 and 20 requests, and the mean epistemic entropy over the
context space after every request. 1D and 2D requests are answered from the
databases of ``scripts/make_pouring_databases.py`` (read from ``--databases`` if
there, built otherwise); 3D demonstrations are made on request by the oracle.

Writes ``<out>/pouring_{d}d.json`` (per-method medians and quartiles, every run, the
one-sided Mann-Whitney tests of the thesis's claims, wall time) and
``<out>/fig_4_{7,8,9}.png``. ``--quick``: 3 seeds, 4 requests (6 demonstrations),
small databases and test sets, TPE with 20 evaluations; no claims are tested.
``--resume`` reuses the finished runs of an earlier ``pouring_{d}d.json`` with the same
settings (runs are deterministic in the seed on one machine): ``--seeds 20 --resume``
after ``--seeds 10`` runs only seeds 10-19. While it runs, every finished (method, seed) run is also
written to ``<out>/pouring_{d}d.partial.json`` (removed once ``pouring_{d}d.json`` is
written), and ``--resume`` reuses those too: an interrupted run loses only the runs in
flight. The record's ``wall_s`` is the wall time of its last call, ``reused_runs`` the
number of runs that call took from earlier ones, ``platforms`` the MuJoCo builds and
processors the runs were simulated on (runs repeat bit for bit only on the same one).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from _common import output_dir, platforms, previous_runs, script_parser, write_json
from _datasets import pouring_database

from lfd_agents.experiments import chapter4

FIGURES = {1: "fig_4_7.png", 2: "fig_4_8.png", 3: "fig_4_9.png"}
LABELS = {"active": "BGMM active", "random": "BGMM random", "gp": "GP", "conkey19": "Conkey19"}


def plot(summary: dict, dims: int, path: Path) -> None:
    fig, (ax_entropy, ax_cost) = plt.subplots(1, 2, figsize=(11, 4))
    for method, stats in summary.items():
        label = LABELS.get(method, method)
        requests = np.arange(len(stats["median_entropy"]))
        line = ax_entropy.plot(requests, stats["median_entropy"], label=label)[0]
        ax_entropy.fill_between(
            requests, stats["q25_entropy"], stats["q75_entropy"], color=line.get_color(), alpha=0.2
        )
        at = np.array(stats["eval_at"])
        ax_cost.plot(at, stats["median_cost"], marker="o", color=line.get_color(), label=label)
        ax_cost.fill_between(
            at, stats["q25_cost"], stats["q75_cost"], color=line.get_color(), alpha=0.2
        )
    ax_entropy.set_xlabel("requested demonstrations")
    ax_entropy.set_ylabel("mean epistemic entropy (nats)")
    ax_cost.set_xlabel("requested demonstrations")
    ax_cost.set_ylabel("task cost (balls), test-set mean")
    ax_cost.legend()
    fig.suptitle(f"{dims}D-context pouring: median and quartiles over seeds")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


class Checkpoint:
    """Appends each finished run to ``runs`` and rewrites ``path`` with ``header`` and them."""

    def __init__(self, path: Path, header: dict, runs: list[dict]) -> None:
        self.path, self.header, self.runs = path, header, runs

    def __call__(self, run: dict) -> None:
        """Record ``run`` and rewrite the checkpoint file."""
        self.runs.append(run)
        write_json(self.path, {**self.header, "runs": self.runs}, quiet=True)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="results/chapter4", jobs=2, seed=None)
    parser.add_argument("--dims", type=int, nargs="+", default=[1, 2, 3], choices=[1, 2, 3])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--databases", default="results/pouring")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="reuse the finished (method, seed) runs of pouring_<d>d.json in --out (same "
        "--quick, requests and test set): only the missing seeds are run",
    )
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    n_seeds = 3 if args.quick else args.seeds
    n_requests = 4 if args.quick else 20
    eval_at = (0, 4) if args.quick else chapter4.EVAL_AT
    records: dict[str, Any] = {}
    for dims in args.dims:
        start = time.perf_counter()
        database = (
            pouring_database(dims, Path(args.databases), args.quick, args.jobs)
            if dims < 3
            else None
        )
        setup = chapter4.pouring_setup(
            dims,
            database=database,
            n_test=(5 if dims == 1 else 4) if args.quick else None,
            n_evaluations=20 if args.quick else 100,
        )
        settings = {
            "quick": args.quick,
            "n_requests": n_requests,
            "test_contexts": setup.test_contexts,
        }
        partial = out / f"pouring_{dims}d.partial.json"
        done: dict[tuple[str, int], dict] = {}
        if args.resume:
            for path in (out / f"pouring_{dims}d.json", partial):
                done.update({(r["method"], r["seed"]): r for r in previous_runs(path, settings)})
        reused = sum((m, s) in done for s in range(n_seeds) for m in chapter4.METHODS)
        checkpoint = Checkpoint(partial, {"dims": dims, **settings}, list(done.values()))
        runs = chapter4.run_experiment(
            setup,
            seeds=range(n_seeds),
            n_jobs=args.jobs,
            n_requests=n_requests,
            eval_at=eval_at,
            done=list(done.values()),
            on_run=checkpoint,
        )
        summary = chapter4.summarise(runs)
        claims = (
            []
            if args.quick
            else [chapter4.compare(summary, *claim) for claim in chapter4.CLAIMS[dims]]
        )
        wall = time.perf_counter() - start
        for method, stats in summary.items():
            costs = ", ".join(
                f"{n}: {c:.2f}" for n, c in zip(stats["eval_at"], stats["median_cost"], strict=True)
            )
            entropy = ", ".join(f"{n}: {stats['median_entropy'][n]:.1f}" for n in stats["eval_at"])
            print(f"{dims}D {method:9s} median cost {{{costs}}}  median entropy {{{entropy}}}")
        for claim in claims:
            print(f"{dims}D claim {claim['claim']}: p = {claim['p_value']:.4f} -> {claim['holds']}")
        print(
            f"{dims}D wall time {wall:.0f} s on {args.jobs} processes"
            + (f" ({reused} runs reused from earlier calls)" if reused else "")
        )
        record = {
            "dims": dims,
            "quick": args.quick,
            "jobs": args.jobs,
            "seeds": n_seeds,
            "n_requests": n_requests,
            "test_contexts": setup.test_contexts,
            "wall_s": wall,
            "reused_runs": reused,
            "platforms": platforms(runs),
            "claims": claims,
            "summary": {
                m: {k: v for k, v in s.items() if not k.startswith("seed_")}
                for m, s in summary.items()
            },
            "runs": runs,
        }
        write_json(out / f"pouring_{dims}d.json", record)
        records[f"{dims}d"] = record
        partial.unlink(missing_ok=True)
        plot(summary, dims, out / FIGURES[dims])
        print(f"wrote {out / FIGURES[dims]}")
    return records


if __name__ == "__main__":
    main()
