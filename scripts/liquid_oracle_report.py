"""The liquid pouring teacher (v1): its cost, and the open-loop replay of what it recorded.

    python scripts/liquid_oracle_report.py [--quick] [--jobs 2] [--out lfd-output]
    python scripts/liquid_oracle_report.py --predicted-back-rate 2.5   # the teacher's calibration

For each of ``lfd/PandaPouring{1,2,3}D-v1``, the oracle demonstrates at a set of contexts
(1D: 20 fills from 0.05 to 1; 2D: an 8 x 8 grid; 3D: 30 seeded uniform contexts;
``--quick``: 6, 3 x 3 and 5, 20 demonstrations), then its recorded movement,
resampled to the thesis's 100 samples (``demonstration_movement``), is executed open
loop. Reported per world: the
oracle's cost on the feasible contexts (``target <= 100 c_0``; the others report their
excess over the unavoidable shortfall), the share within 0.5 unit, and the replay's
difference from the demonstration's cost (median, max over the feasible contexts; the
infeasible ones pour everything, tilting the pitcher to 2.8 rad, and are given apart).
Then 1e-6 rad perturbations of
the replayed movements: the largest change of cost. ``signed_error_mean`` (in the mug minus
the target, feasible contexts) shows the teacher's bias; ``--predicted-back-rate`` sets
the tilt-back rate its stop rule predicts the drain with (its calibration constant,
``_LiquidPourer.PREDICTED_BACK_RATE``). Writes ``<out>/liquid_oracle.json``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from _common import output_dir, script_parser, write_json
from joblib import Parallel, delayed

from lfd_envs import execute
from lfd_envs.context_box import ContextBox
from lfd_envs.domains.pouring import demonstration_movement
from lfd_envs.records import Trajectory

PERTURBATION = 1e-6  # (rad, or m for the 3D pivot)


def contexts(dims: int, quick: bool) -> np.ndarray:
    """The contexts a world's oracle is measured at."""
    space = gym.make(f"lfd/PandaPouring{dims}D-v1").unwrapped.context_space
    box = ContextBox.from_space(space)
    if dims == 1:
        return np.linspace(box.low[0], box.high[0], 6 if quick else 20)[:, None]
    if dims == 2:
        return box.grid(3 if quick else 8)
    return box.sample(np.random.default_rng(3), 5 if quick else 30)


def _measure(
    dims: int, chunk: np.ndarray, seed: int, back_rate: float | None
) -> list[dict[str, Any]]:
    if back_rate is not None:
        from lfd_envs.domains.pouring import liquid_oracle

        liquid_oracle._LiquidPourer.PREDICTED_BACK_RATE = back_rate
    env = gym.make(f"lfd/PandaPouring{dims}D-v1")
    base = env.unwrapped
    columns = base.task.movement_columns
    rows = []
    for k, context in enumerate(chunk):
        demo = base.oracle.demonstrate(context, np.random.default_rng(seed + k))
        movement = demonstration_movement(demo.trajectory, columns)
        replay = execute(env, movement, context=context, seed=0)
        rng = np.random.default_rng(seed + 1000 + k)
        nudged = Trajectory(
            movement.time,
            movement.values + PERTURBATION * rng.standard_normal(movement.values.shape),
            columns,
        )
        perturbed = execute(env, nudged, context=context, seed=0)
        rows.append(
            {
                "context": context.tolist(),
                "cost": demo.task_cost,
                "signed_error": demo.info["liquid_in_mug"] - demo.info["target"],
                "shortfall": demo.info["shortfall"],
                "replay_cost": replay.task_cost,
                "perturbed_cost": perturbed.task_cost,
                "unstable": bool(demo.info["sim_unstable"] or replay.info["sim_unstable"]),
            }
        )
    env.close()
    return rows


def measure(dims: int, quick: bool, jobs: int, back_rate: float | None = None) -> dict[str, Any]:
    chosen = contexts(dims, quick)
    chunks = np.array_split(np.arange(len(chosen)), max(jobs, 1))
    parts = Parallel(n_jobs=jobs)(
        delayed(_measure)(dims, chosen[c], 100 * int(c[0]), back_rate) for c in chunks if len(c)
    )
    rows = [row for part in parts for row in part]
    cost = np.array([r["cost"] for r in rows])
    shortfall = np.array([r["shortfall"] for r in rows])
    feasible = shortfall == 0
    replay = np.abs(np.array([r["replay_cost"] for r in rows]) - cost)
    perturbed = np.abs(
        np.array([r["perturbed_cost"] for r in rows]) - [r["replay_cost"] for r in rows]
    )
    return {
        "n": len(rows),
        "feasible": int(feasible.sum()),
        "within_half_unit": float(np.mean(cost[feasible] <= 0.5)) if feasible.any() else None,
        "cost_feasible_median": float(np.median(cost[feasible])) if feasible.any() else None,
        "signed_error_mean": float(
            np.mean([r["signed_error"] for r, f in zip(rows, feasible, strict=True) if f])
        )
        if feasible.any()
        else None,
        "cost_feasible_max": float(np.max(cost[feasible])) if feasible.any() else None,
        "infeasible_excess_max": float(np.max(cost[~feasible] - shortfall[~feasible]))
        if (~feasible).any()
        else None,
        "replay_difference_median": float(np.median(replay[feasible])),
        "replay_difference_max": float(np.max(replay[feasible])),
        "replay_difference_max_all": float(np.max(replay)),
        "perturbation_change_max": float(np.max(perturbed)),
        "perturbation_change_max_feasible": float(np.max(perturbed[feasible]))
        if feasible.any()
        else None,
        "unstable": int(sum(r["unstable"] for r in rows)),
        "rows": rows,
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", seed=None, jobs=2)
    parser.add_argument(
        "--predicted-back-rate", type=float, default=None, help="the stop rule's tilt-back rate"
    )
    args = parser.parse_args(argv)
    rate = args.predicted_back_rate
    results = {f"{d}d": measure(d, args.quick, args.jobs, rate) for d in (1, 2, 3)}
    for name, r in results.items():
        print(
            f"{name}: {r['feasible']}/{r['n']} feasible, "
            f"{100 * (r['within_half_unit'] or 0):.0f} % "
            f"within 0.5 unit (median {r['cost_feasible_median']:.3f}, max "
            f"{r['cost_feasible_max']:.3f}, bias {r['signed_error_mean']:+.3f}); "
            "replay - demonstration median "
            f"{r['replay_difference_median']:.3f}, max {r['replay_difference_max']:.3f} units; "
            "1e-6 perturbation changes the cost by at most "
            f"{r['perturbation_change_max_feasible']:.2e} (feasible), "
            f"{r['perturbation_change_max']:.2e} (all)"
        )
    payload = {"quick": args.quick, "predicted_back_rate": rate, "worlds": results}
    return write_json(output_dir(args.out) / "liquid_oracle.json", payload)


if __name__ == "__main__":
    main()
