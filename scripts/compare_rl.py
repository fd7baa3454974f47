"""RL baselines against the learners from demonstration on one task: one command.

    python scripts/compare_rl.py --task throwing              # full: 3 seeds, 1000 rollouts
    python scripts/compare_rl.py --task pouring2d --quick     # a minute: tests the pipeline
    python scripts/compare_rl.py --task throwing --resume     # continue from checkpoints

Runs, on the task's fixed test contexts (pouring: chapter 4's; throwing: the 5 x 5
goal grid; wiping: chapter 3's five starts), the task's learners from demonstration up
to ``--n-demonstrations`` (default 10) demonstrations, and PPO and SAC step-based and
PPO episodic for ``--budget`` rollouts (training episodes), evaluated every
``--eval-every`` rollouts; all through the same evaluation function and saved as
``History`` files under ``<out>/histories``. Writes ``compare_rl_<task>.json`` and
``.md`` (for each RL method, the rollouts it needed to reach the best learner's cost at
10 demonstrations, or "not within the budget") and ``compare_rl_<task>.png``.
Checkpoints (model, replay buffer, history after every evaluation) go to
``<out>/checkpoints``; ``--resume`` continues each run from its checkpoint.

The pouring (1D, 2D) and throwing databases are read from ``results/`` (built when
missing). ``--quick``: 1 seed, 2 test contexts, 6 rollouts, 3 demonstrations,
small SB3 batches, quick databases.
"""

from __future__ import annotations

import time
from pathlib import Path

import matplotlib.pyplot as plt
from _common import markdown_table, output_dir, script_parser, write_json, write_markdown
from _datasets import pouring_database, throwing_database

from lfd_agents.experiments import rl_comparison as rc
from lfd_agents.history import History
from lfd_agents.plotting import plot_histories


def main(argv: list[str] | None = None) -> dict:
    parser = script_parser(__doc__, out=None, jobs=2, seed=None)
    parser.add_argument("--task", required=True, choices=rc.TASKS)
    parser.add_argument("--seeds", type=int, default=None, help="default 3 (quick 1)")
    parser.add_argument("--budget", type=int, default=None, help="rollouts; default 1000 (6)")
    parser.add_argument("--eval-every", type=int, default=None, help="default 100 (3)")
    parser.add_argument("--n-demonstrations", type=int, default=None, help="default 10 (3)")
    parser.add_argument("--methods", nargs="+", default=list(rc.RL_METHODS), choices=rc.RL_METHODS)
    parser.add_argument("--n-test", type=int, default=None, help="fewer test contexts")
    parser.add_argument("--n-envs", type=int, default=2, help="SubprocVecEnv processes")
    parser.add_argument("--resume", action="store_true")
    parser.add_argument("--no-progress", action="store_true", help="no SB3 progress bar")
    args = parser.parse_args(argv)
    quick = args.quick
    seeds = range(args.seeds if args.seeds is not None else (1 if quick else 3))
    budget = args.budget or (6 if quick else 1000)
    eval_every = args.eval_every or (3 if quick else 100)
    n_demos = args.n_demonstrations or (3 if quick else 10)
    out = output_dir(args.out or f"results/rl/{args.task}")

    database = None
    if args.task in ("pouring1d", "pouring2d"):
        database = pouring_database(int(args.task[-2]), Path("results/pouring"), quick, args.jobs)
    elif args.task == "throwing":
        database = throwing_database(Path("results/throwing/throwing.npz"), quick, args.jobs)
    task = rc.comparison_task(args.task, database=database, quick=quick, n_test=args.n_test)

    start = time.perf_counter()
    learners: dict[str, list[History]] = {}
    for label in task.learners:
        learners[label] = []
        for seed in seeds:
            history = rc.run_learner(task, label, seed, n_demos)
            history.save(out / "histories" / f"{label}_seed{seed}")
            learners[label].append(history)
            print(f"{label} seed {seed}: {history.mean_eval_costs.round(4).tolist()}", flush=True)
    reference = rc.reference_cost(learners, n_demos)

    baselines: dict[str, list[History]] = {}
    for method in args.methods:
        baselines[method] = []
        for seed in seeds:
            history = rc.run_rl(
                task,
                method,
                seed,
                budget=budget,
                eval_every=eval_every,
                n_demonstrations=n_demos,
                n_envs=args.n_envs,
                quick=quick,
                checkpoint=out / "checkpoints" / f"{method}_seed{seed}",
                resume=args.resume,
                progress_bar=not args.no_progress,
            )
            history.save(out / "histories" / f"{method}_seed{seed}")
            baselines[method].append(history)
            print(f"{method} seed {seed}: {history.mean_eval_costs.round(4).tolist()}", flush=True)

    matches = {m: rc.rollouts_to_match(h, reference["cost"]) for m, h in baselines.items()}
    summary = {
        "task": task.name,
        "env_id": task.env_id,
        "quick": quick,
        "seeds": list(seeds),
        "budget_rollouts": budget,
        "eval_every": eval_every,
        "n_demonstrations": n_demos,
        "n_test": len(task.test_contexts),
        "task_settings": task.settings,
        "reference": reference,
        "rollouts_to_match": matches,
        "curves": {
            label: dict(zip(("x", "mean_cost"), map(list, rc.mean_curve(h)), strict=True))
            for label, h in {**learners, **baselines}.items()
        },
        "wall_s": time.perf_counter() - start,
    }
    write_json(out / f"compare_rl_{task.name}.json", summary)

    fig, ax = plt.subplots(figsize=(7, 4.2))
    plot_histories({**learners, **baselines}, ax)
    ax.axhline(reference["cost"], color="k", lw=0.8, ls="--")
    ax.set_title(f"{task.env_id}: RL against learning from demonstration")
    fig.tight_layout()
    fig.savefig(out / f"compare_rl_{task.name}.png", dpi=120)
    plt.close(fig)

    rows = [
        [
            m,
            "not within the budget" if n is None else n,
            f"{rc.mean_curve(baselines[m])[1][-1]:.4g}",
        ]
        for m, n in matches.items()
    ]
    text = (
        f"# RL against learning from demonstration on {task.env_id}\n\n"
        f"Best learner from demonstration: {reference['method']}, mean test cost "
        f"{reference['cost']:.4g} with {reference['n_demonstrations']} demonstrations "
        f"({len(task.test_contexts)} test contexts, seeds {list(seeds)}).\n\n"
        + markdown_table(["RL method", "rollouts to match", "cost at the budget"], rows)
        + f"\nBudget {budget} rollouts, evaluated every {eval_every}.\n"
    )
    write_markdown(out / f"compare_rl_{task.name}.md", text)
    print(text)
    return summary


if __name__ == "__main__":
    main()
