"""The RL comparison's compute: one short run of every (method, task), extrapolated.

    python scripts/plan_rl.py [--tasks throwing liquid1d ...] [--out lfd-output/plan_rl.json]
    python scripts/plan_rl.py --quick      # one task, the quick variant's runs (CI)

For every task of the comparison and every RL method, a short run through the comparison's
own functions (:func:`~lfd_agents.experiments.rl_comparison.methods.run_cma`, ``run_rl``;
one thread, as the runner runs them) gives the wall seconds per training rollout, and one
evaluation on the test contexts its seconds. The full run of a method is estimated as
``budget x s/rollout + evaluations x s/evaluation`` at the budgets of
:data:`lfd_agents.experiments.rl_comparison.study.BUDGETS`, and the experiment's CPU hours
as that times its seeds (CMA-ES every seed, the SB3 methods ``SB3_SEEDS``; the learners
are not included). The short runs are:

* CMA-ES: one generation (cma's default population; with ``cma_contexts`` contexts each
  for the contextual search, one per test context for the per-context one);
* episodic PPO: 64 rollouts (two policy updates);
* PPO: enough episodes for about 4096 env steps (two updates of 2048 transitions), on
  the experiment's worlds;
* SAC: two episodes past ``learning_starts`` (a gradient step per env step).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import gymnasium as gym
from _common import script_parser, write_json

from lfd_agents.experiments.databases import ensure_database, maybe_load
from lfd_agents.experiments.rl_comparison import methods as rc
from lfd_agents.experiments.rl_comparison import study
from lfd_envs.execution import evaluate_movements
from lfd_envs.registration import task_bundle


def _evaluation_s(setup: rc.Comparison) -> float:
    """Seconds of one evaluation of the demonstrations' mean movement on the test contexts."""
    episodic = rc.episodic_env(setup, 3, 0)
    zero = episodic.movement(episodic.action_space.sample() * 0)
    start = time.perf_counter()
    evaluate_movements(episodic.env, lambda c: zero, setup.test_contexts, seed=0)
    return time.perf_counter() - start


def _short_run(setup: rc.Comparison, method: str, quick: bool) -> tuple[int, float]:
    """(rollouts, wall seconds) of a short run of ``method`` (evaluations excluded)."""
    spec = gym.spec(setup.bundle.env_id)
    steps = int(spec.max_episode_steps or 1000)
    start = time.perf_counter()
    if method in rc.CMA_METHODS:
        # Budget 1: one generation (the budget is checked after each; per context, one
        # rollout each asks for one generation of every context).
        popsize = 4 if quick else None
        history = rc.run_cma(
            setup, method, 0, budget=1, eval_every=10**9, popsize=popsize, n_demonstrations=3
        )
    else:
        if quick:
            budget = 2
        elif method == "PPO-episodic":
            budget = 64
        elif method == "PPO":
            budget = max(2, -(-4096 // steps))
        else:
            budget = 2
        n_envs = study.rl_settings(method, quick)["n_envs"]  # the experiment's worlds
        history = rc.run_rl(
            setup, method, 0, budget=budget, eval_every=budget, n_envs=n_envs, quick=quick,
            n_demonstrations=3,
        )  # fmt: skip
    return int(history.eval_n_executions[-1]), time.perf_counter() - start


def plan(task: str, quick: bool, out: Path) -> dict[str, Any]:
    bundle = task_bundle(task)
    database = None
    if bundle.database is not None:
        database = maybe_load(ensure_database(bundle, quick=quick, out=out, n_jobs=1), root=out)
    setup = rc.comparison(bundle, database=database, quick=quick)
    evaluation = _evaluation_s(setup)
    rows = {}
    for method in rc.RL_METHODS:
        settings = study.rl_settings(method, quick)
        rollouts, wall = _short_run(setup, method, quick)
        # The short run evaluates twice (at 0 and at its end).
        per_rollout = max(wall - 2 * evaluation, 0.0) / max(rollouts, 1)
        budget, every = settings["budget"], settings["eval_every"]
        n_eval = budget // every + 1
        run_s = budget * per_rollout + n_eval * evaluation
        seeds = 5 if method in rc.CMA_METHODS else study.SB3_SEEDS
        rows[method] = {
            "short_rollouts": rollouts,
            "short_wall_s": wall,
            "s_per_rollout": per_rollout,
            "budget": budget,
            "evaluations": n_eval,
            "run_s": run_s,
            "seeds": seeds,
            "cpu_h": seeds * run_s / 3600,
        }
        print(
            f"{task:9s} {method:19s} {per_rollout * 1e3:8.1f} ms/rollout  run {run_s / 60:6.1f} min"
            f"  x {seeds} seeds = {seeds * run_s / 3600:5.2f} CPU h",
            flush=True,
        )
    return {"n_test": len(setup.test_contexts), "evaluation_s": evaluation, "methods": rows}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output/plan_rl.json", jobs=None, seed=None)
    parser.add_argument("--tasks", nargs="+", default=rc.comparison_tasks())
    args = parser.parse_args(argv)
    tasks = ["throwing"] if args.quick else args.tasks
    out = Path(args.out)
    results = {task: plan(task, args.quick, out.parent) for task in tasks}
    total = sum(r["cpu_h"] for t in results.values() for r in t["methods"].values())
    print(f"total {total:.1f} CPU hours (learners not included)")
    return write_json(out, {"quick": args.quick, "tasks": results, "total_cpu_h": total})


if __name__ == "__main__":
    main()
