"""The episodic searches' exploration settings, chosen on development contexts.

    python scripts/tune_rl.py [--tasks throwing liquid1d] [--out lfd-output/tune_rl.json]
    python scripts/tune_rl.py --quick      # one task, two settings, a few rollouts (CI)

The RL comparison's episodic methods share the action ``weights = mean + scale * action``
with ``scale = spread`` standard deviations of ten oracle demonstrations' weights
(:meth:`~lfd_agents.learners.rl.EpisodicEnv.from_demonstrations`); how far they explore is
CMA-ES's ``sigma0`` and the episodic PPO's ``log_std_init`` in action units. This script
measures, for every ``spread`` x step size of a small grid,

* per-context CMA-ES (:class:`~lfd_agents.learners.cma_search.PerContextCMA`) on
  ``--contexts`` development contexts, ``--cma-rollouts`` rollouts each;
* the episodic PPO trained for ``--ppo-rollouts`` rollouts on contexts drawn in the box;

and reports the mean cost at the development contexts of the search mean / the
deterministic policy at the end, seed ``--seed``, and the settings its rule chooses
(``chosen``): the scale and ``sigma0`` of the best CMA-ES row (the primary search), then
the episodic PPO's best step at that scale (the two share the action). Development
contexts are drawn from the task's context distribution (:meth:`TaskBundle.draw_contexts`,
salt ``DEV_SALT``) and exclude the test contexts, so that no published number chooses a
setting. The chosen values live in :class:`lfd_envs.bundle.RLSettings` (``spread``, ``cma_sigma0``,
``episodic_log_std``).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
from _common import script_parser, write_json

from lfd_agents.experiments.databases import ensure_database, maybe_load
from lfd_agents.experiments.rl_comparison import methods as rc
from lfd_envs.registration import task_bundle

#: The development contexts' stream (``draw_contexts(n, seed, DEV_SALT)``).
DEV_SALT = 4242
SPREADS = (2.0, 4.0)
#: Step sizes in action units; the PPO's ``log_std_init`` is their log.
STEPS = (0.1, 0.3, 1.0)


def development_contexts(setup: rc.Comparison, n: int, seed: int) -> np.ndarray:
    """``n`` contexts of the task's distribution, none of them a test context."""
    candidates = setup.bundle.draw_contexts(
        4 * n + len(setup.test_contexts), seed, DEV_SALT, setup.database
    )
    test = setup.test_contexts
    far = [c for c in candidates if np.min(np.linalg.norm(test - c, axis=1)) > 1e-9]
    if len(far) < n:
        raise RuntimeError(f"only {len(far)} development contexts outside the test set")
    return np.array(far[:n])


def tune(task: str, args: Any, out: Path) -> dict[str, Any]:
    bundle = task_bundle(task)
    database = None
    if bundle.database is not None:
        ref = ensure_database(bundle, quick=args.quick, out=out, n_jobs=1)
        database = maybe_load(ref, root=out)
    base = rc.comparison(bundle, database=database, quick=args.quick)
    dev = development_contexts(base, args.contexts, args.seed)
    rows = []
    for spread, step in itertools.product(args.spreads, args.steps):
        rl = dataclasses.replace(
            base.rl, spread=spread, cma_sigma0=step, episodic_log_std=float(np.log(step))
        )
        setup = dataclasses.replace(
            base, bundle=dataclasses.replace(bundle, rl=rl), test_contexts=dev
        )
        row: dict[str, Any] = {"spread": spread, "step": step}
        start = time.perf_counter()
        cma = rc.run_cma(
            setup,
            "CMA-ES-per-context",
            args.seed,
            budget=args.cma_rollouts * len(dev),
            eval_every=args.cma_rollouts * len(dev),
            popsize=4 if args.quick else None,
        )
        row["cma_cost"] = float(cma.mean_eval_costs[-1])
        row["cma_start_cost"] = float(cma.mean_eval_costs[0])
        row["cma_s"] = time.perf_counter() - start
        start = time.perf_counter()
        ppo = rc.run_rl(
            setup,
            "PPO-episodic",
            args.seed,
            budget=args.ppo_rollouts,
            eval_every=args.ppo_rollouts,
            quick=args.quick,
        )
        row["ppo_cost"] = float(ppo.mean_eval_costs[-1])
        row["ppo_s"] = time.perf_counter() - start
        print(
            f"{task:10s} spread {spread:3.1f} step {step:4.2f}: "
            f"CMA-ES {row['cma_start_cost']:.4g} -> {row['cma_cost']:.4g} ({row['cma_s']:.0f} s), "
            f"PPO {row['ppo_cost']:.4g} ({row['ppo_s']:.0f} s)",
            flush=True,
        )
        rows.append(row)
    return {"development_contexts": dev.tolist(), "rows": rows, **choose(rows)}


def choose(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The best rows and the settings the rule chooses from them (see the module)."""
    best_cma = min(rows, key=lambda r: r["cma_cost"])
    best_ppo = min(rows, key=lambda r: r["ppo_cost"])
    same_scale = [r for r in rows if r["spread"] == best_cma["spread"]]
    ppo_at_scale = min(same_scale, key=lambda r: r["ppo_cost"])
    return {
        "best_cma": {"spread": best_cma["spread"], "sigma0": best_cma["step"]},
        "best_ppo": {"spread": best_ppo["spread"], "log_std_init": float(np.log(best_ppo["step"]))},
        "chosen": {
            "spread": best_cma["spread"],
            "cma_sigma0": best_cma["step"],
            "episodic_log_std": round(float(np.log(ppo_at_scale["step"])), 3),
        },
    }


def merge(paths: list[str]) -> dict[str, Any]:
    """Outputs of several runs (other grids, other tasks) as one, each task's rows joined."""
    tasks: dict[str, Any] = {}
    runs = []
    for path in paths:
        record = json.loads(Path(path).read_text())
        runs.append({k: v for k, v in record.items() if k != "tasks"} | {"file": Path(path).name})
        for task, result in record["tasks"].items():
            entry = tasks.setdefault(
                task, {"development_contexts": result["development_contexts"], "rows": []}
            )
            if entry["development_contexts"] != result["development_contexts"]:
                raise ValueError(f"{path}: other development contexts for {task}")
            entry["rows"] += result["rows"]
    for entry in tasks.values():
        entry.update(choose(entry["rows"]))
    return {"runs": runs, "tasks": tasks}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output/tune_rl.json", jobs=None)
    parser.add_argument("--tasks", nargs="+", default=["throwing", "liquid1d"])
    parser.add_argument("--contexts", type=int, default=3, help="development contexts")
    parser.add_argument("--cma-rollouts", type=int, default=300, help="per context")
    parser.add_argument("--ppo-rollouts", type=int, default=1000)
    parser.add_argument("--spreads", type=float, nargs="+", default=list(SPREADS))
    parser.add_argument("--steps", type=float, nargs="+", default=list(STEPS), help="step sizes")
    parser.add_argument(
        "--merge", nargs="+", default=None, help="instead: join these outputs into --out"
    )
    args = parser.parse_args(argv)
    if args.merge:
        return write_json(Path(args.out), merge(args.merge))
    if args.quick:
        args.tasks, args.contexts, args.cma_rollouts, args.ppo_rollouts = ["throwing"], 1, 4, 2
        args.spreads, args.steps = SPREADS[:1], STEPS[:2]
    out = Path(args.out)
    results = {task: tune(task, args, out.parent) for task in args.tasks}
    payload = {
        "seed": args.seed,
        "contexts": args.contexts,
        "cma_rollouts_per_context": args.cma_rollouts,
        "ppo_rollouts": args.ppo_rollouts,
        "spreads": list(args.spreads),
        "steps": list(args.steps),
        "tasks": results,
    }
    return write_json(out, payload)


if __name__ == "__main__":
    main()
