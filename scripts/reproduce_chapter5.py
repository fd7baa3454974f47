"""Reproduce thesis Figs. 5.3-5.8 on lfd/PandaThrowing-v0: imitation, curiosity, arbitration.

    python scripts/reproduce_chapter5.py [--figures 5.3 5.4 5.5 5.6 5.8] [--jobs 2] [--quick]

Reads the database of ``scripts/make_throwing_database.py`` (``--database``; built when
missing). Task cost: the mean over the 5 x 5 goal grid of the resting can's distance to
the goal for the MAP movement (``--quick``: 2 seeds, 3 iterations, a 3 x 3 grid, TPE
with 15 evaluations, a 10 + 10 database; no claims tested). ``--seeds`` (default 20);
``--resume`` reuses the finished runs of an earlier result file (runs are deterministic in
the seed on one MuJoCo build and processor; the record lists its runs' ``platforms``),
so ``--seeds 20 --resume`` after ``--seeds 10`` runs only seeds 10-19. Writes
``<out>/chapter5_<figure>.json`` (medians, quartiles, every run, the one-sided
Mann-Whitney tests of the thesis's claims, wall times) and ``<out>/fig_<figure>.png``
(Fig. 5.7 comes with 5.8).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from _common import output_dir, platforms, previous_runs, script_parser, write_json
from _datasets import throwing_database
from matplotlib.patches import Ellipse

from lfd_agents.experiments import chapter5
from lfd_envs.domains.throwing.database import ThrowingDatabase
from lfd_envs.domains.throwing.task import GOAL_HIGH, GOAL_LOW, evaluation_goals


def plot_curves(summary: dict, path: Path, title: str, log: bool = False) -> None:
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for label, stats in summary.items():
        at = np.array(stats["eval_at"])
        if at.size == 1:
            ax.errorbar(
                at + 0.2 * len(ax.lines),
                stats["median"],
                yerr=[stats["median"] - stats["q25"], stats["q75"] - stats["median"]],
                fmt="s",
                capsize=4,
                label=label,
            )
            continue
        line = ax.plot(at, stats["median"], marker="o", label=label)[0]
        ax.fill_between(at, stats["q25"], stats["q75"], color=line.get_color(), alpha=0.15)
    ax.set_xlabel("iterations (requests after the initial demonstrations)")
    ax.set_ylabel("task cost (m): median and quartiles over seeds")
    if log:
        ax.set_yscale("log")
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_fig_5_3(database: ThrowingDatabase, path: Path, evaluations: int) -> list:
    """Goal selection of active imitation over the first 6 requests (no evaluation)."""
    from lfd_agents import Result
    from lfd_envs.oracle import DatabaseOracle

    oracle, rng = DatabaseOracle(database), np.random.default_rng(0)
    agent = chapter5.make_agent("imitation", 0, n_evaluations=evaluations)
    first = chapter5.initial_goals(database, 2, 0)
    agent.add_results([Result.from_rollout(oracle.demonstrate(g, rng)) for g in first])
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5))
    frames = []
    for ax in axes.ravel():
        query = agent.ask()
        marginal = agent.model_.goal_marginal()
        finals = (
            np.array([r.trajectory["can_x"][-1] for r in agent.results_]),
            np.array([r.trajectory["can_y"][-1] for r in agent.results_]),
        )
        ax.add_patch(plt.Rectangle(GOAL_LOW, *(GOAL_HIGH - GOAL_LOW), color="0.9", zorder=0))
        for mean, scale, weight in zip(
            marginal.means, marginal.scales, marginal.weights, strict=True
        ):
            values, vectors = np.linalg.eigh(scale)
            angle = np.degrees(np.arctan2(vectors[1, 1], vectors[0, 1]))
            ax.add_patch(
                Ellipse(mean, *(2 * np.sqrt(values[::-1])), angle=angle, alpha=0.1 + 0.3 * weight)
            )
        ax.scatter(*finals, marker="*", s=120, color="0.5", label="demonstrations")
        ax.scatter(*query.context, marker="*", s=200, color="tab:orange", label="next goal")
        ax.set_xlim(GOAL_LOW[0] - 0.1, GOAL_HIGH[0] + 0.1)
        ax.set_ylim(GOAL_LOW[1] - 0.1, GOAL_HIGH[1] + 0.1)
        ax.set_aspect("equal")
        ax.set_title(f"request {len(agent.results_) - 1}")
        frames.append({"next": query.context, "demonstrated": np.column_stack(finals)})
        agent.tell(Result.from_rollout(oracle.demonstrate(query.context, rng), query))
    axes[0, 0].legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return frames


def claims_for(figure: str, summary: dict, extra: dict) -> list:
    c = chapter5.compare
    if figure == "5.4":
        return [c(summary, "active", n, "random", n) for n in (10, 15, 20)] + [
            c(summary, "active", n, "min-lik", n) for n in (5, 10, 15, 20)
        ]
    if figure == "5.5":
        return [
            c(summary, "active IM from 10", 20, "10 random demos", 0),
            c(summary, "30 random demos", 0, "active IM from 10", 20),
        ]
    if figure == "5.6":
        out = []
        for n in (5, 10):
            out.append(c(summary, f"active IM from {n}", 10, f"active IM from {n}", 0))
            out += [
                c(summary, f"active IM from {n}", k, f"random IM from {n}", k) for k in (10, 20)
            ]
        return out
    if figure == "5.8":
        return [
            c(summary, "active", 20, "imitation only", 20, alternative="greater"),
            c(summary, "active", 15, "imitation, same demonstrations", 15),
            c(summary, "active", 20, "imitation, same demonstrations", 20),
        ]
    return []


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="results/chapter5", jobs=2, seed=None)
    parser.add_argument("--figures", nargs="+", default=["5.3", "5.4", "5.5", "5.6", "5.8"])
    parser.add_argument("--seeds", type=int, default=20)
    parser.add_argument("--database", default="results/throwing/throwing.npz")
    parser.add_argument(
        "--resume",
        action="store_true",
        help="reuse the finished (label, seed) runs of the figure's earlier JSON in --out "
        "(same --quick; Figs. 5.4-5.6): only the missing seeds are run",
    )
    args = parser.parse_args(argv)
    if args.resume and "5.8" in args.figures:
        parser.error(
            "--resume does not apply to Fig. 5.8 (the random arbitration's probability comes "
            "from every seed of the active one): leave 5.8 out of --figures"
        )
    out = output_dir(args.out)
    database = throwing_database(Path(args.database), args.quick, args.jobs)
    seeds = range(2 if args.quick else args.seeds)
    budget = 3 if args.quick else 20
    eval_at = (0, 3) if args.quick else chapter5.EVAL_AT
    settings = {"n_evaluations": 15 if args.quick else 100}
    test = {"test_goals": evaluation_goals(3)} if args.quick else {}
    records: dict[str, Any] = {}
    for figure in args.figures:
        start = time.perf_counter()
        extra: dict = {}
        if figure == "5.3":
            frames = plot_fig_5_3(database, out / "fig_5_3.png", settings["n_evaluations"])
            write_json(out / "chapter5_5.3.json", {"frames": frames})
            continue
        common = {"n_jobs": args.jobs, "budget": budget, "eval_at": eval_at, **settings, **test}
        done = (
            previous_runs(out / f"chapter5_{figure}.json", {"quick": args.quick})
            if args.resume
            else []
        )
        if figure == "5.4":
            runs = chapter5.imitation(database, seeds, done=done, **common)
        elif figure == "5.5":
            n_more = budget
            runs = chapter5.random_demonstrations(
                database, 10, seeds, n_jobs=args.jobs, done=done, **test
            )
            runs += chapter5.random_demonstrations(
                database, 10 + n_more, seeds, n_jobs=args.jobs, done=done, **test
            )
            runs += chapter5.intrinsic(
                database, seeds, initial=(10,), strategies=("active",), done=done, **common
            )
        elif figure == "5.6":
            runs = chapter5.intrinsic(database, seeds, initial=(5, 10), done=done, **common)
        elif figure == "5.8":
            result = chapter5.arbitration(database, seeds, **common)
            runs = result["runs"]
            extra = {
                "share_intrinsic": result["share_intrinsic"],
                "per_iteration_intrinsic": result["per_iteration_intrinsic"],
            }
            first = np.asarray(result["per_iteration_intrinsic"])[:5]
            extra["imitation_share_first_5"] = float(1 - first.mean())
            fig, ax = plt.subplots(figsize=(7, 3))
            ax.bar(
                np.arange(1, len(result["per_iteration_intrinsic"]) + 1),
                result["per_iteration_intrinsic"],
            )
            ax.set_xlabel("iteration")
            ax.set_ylabel("share of intrinsic motivation")
            ax.set_title(
                f"modality chosen by the active arbitration (mean {result['share_intrinsic']:.2f})"
            )
            fig.tight_layout()
            fig.savefig(out / "fig_5_7.png", dpi=110)
            plt.close(fig)
        else:
            raise SystemExit(f"unknown figure {figure}")
        # The raw runs first: a failure in the summary must not lose hours of rollouts.
        write_json(out / f"chapter5_{figure}_runs.json", {"runs": runs, **extra})
        summary = chapter5.summarise(runs)
        claims = [] if args.quick else claims_for(figure, summary, extra)
        wall = time.perf_counter() - start
        for label, stats in summary.items():
            points = ", ".join(
                f"{n}: {m:.3f}" for n, m in zip(stats["eval_at"], stats["median"], strict=True)
            )
            print(f"Fig. {figure} {label:32s} median cost {{{points}}}")
        for claim in claims:
            print(f"Fig. {figure} {claim['claim']}: p = {claim['p_value']:.4f}")
        if extra:
            print(f"Fig. {figure} {extra}")
        print(f"Fig. {figure} wall time {wall:.0f} s on {args.jobs} processes")
        plot_curves(
            summary,
            out / f"fig_{figure.replace('.', '_')}.png",
            f"Fig. {figure}",
            log=figure == "5.6",
        )
        record = {
            "figure": figure,
            "quick": args.quick,
            "jobs": args.jobs,
            "seeds": len(seeds),
            "wall_s": wall,
            "platforms": platforms(runs),
            "claims": claims,
            **extra,
            "summary": {
                k: {kk: vv for kk, vv in v.items() if kk != "seed_costs"}
                for k, v in summary.items()
            },
            "runs": runs,
        }
        write_json(out / f"chapter5_{figure}.json", record)
        records[figure] = record
    return records


if __name__ == "__main__":
    main()
