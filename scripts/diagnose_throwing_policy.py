"""Where the chapter-5 throwing policy's cost floor comes from (a diagnostic, not a figure).

    python scripts/diagnose_throwing_policy.py [--seeds 2] [--sizes 10 30] [--quick]

For each number ``n`` of random database demonstrations and seed, fits the imitation
agent's model on them and executes three policies, reporting the median and mean task
cost (m):

* ``grid``: the MAP movement at the 5 x 5 evaluation goals (the figures' cost);
* ``in_sample``: the MAP movement at the demonstrations' own goals;
* ``reconstruction``: each demonstration's own fitted ProMP weights (what the basis
  alone loses).

It also gives the median distance between the MAP robot weights at a demonstration's
goal and that demonstration's weights, against the median spread of the weights. A low
reconstruction cost with a high in-sample cost says the floor is the model's
goal -> movement map, not the basis or the data.

Then, from ``--trial-start`` (10) demonstrations, ``--trials`` (8) active
intrinsically-motivated executions per seed: how many landed inside G, and the median
distance between where the can came to rest and where the model predicted (the goal the
agent recorded, i.e. the predicted landing clipped into G). Writes
``<out>/diagnose_policy.json``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from _common import output_dir, script_parser, write_json

from lfd_agents import run
from lfd_agents.experiments.databases import ensure_database, load_database
from lfd_agents.experiments.throwing import methods as chapter5
from lfd_envs.domains.throwing.task import GOAL_HIGH, GOAL_LOW, evaluation_goals
from lfd_envs.execution import evaluate_movements
from lfd_envs.oracle import DatabaseOracle
from lfd_envs.registration import task_bundle


def diagnose(database, n: int, seed: int, grid: np.ndarray) -> dict:
    env = task_bundle(chapter5.TASK).make_env()
    agent = chapter5.make_agent("imitation", seed)
    goals = chapter5.initial_goals(database, n, seed)
    run(agent, env, DatabaseOracle(database), 0, initial=goals, evaluate_at=[], seed=seed)
    model = agent.model_
    weights = model.training_weights_
    robot = weights[:, model.robot_indices]

    def own(goal: np.ndarray):
        i = int(np.argmin(np.linalg.norm(goals - goal, axis=1)))
        return agent._movement(model.trajectory(weights[i])[:, : agent.n_robot_dims])

    costs = {
        "grid": evaluate_movements(env, agent.predict, grid, seed=seed),
        "in_sample": evaluate_movements(env, agent.predict, goals, seed=seed),
        "reconstruction": evaluate_movements(env, own, goals, seed=seed),
    }
    env.close()
    mapped = np.array([model.robot_weights_for_goal(g) for g in goals])
    return {
        "n": n,
        "seed": seed,
        **{f"{k}_median": float(np.median(v)) for k, v in costs.items()},
        **{f"{k}_mean": float(np.mean(v)) for k, v in costs.items()},
        "map_to_own_weights_median": float(np.median(np.linalg.norm(mapped - robot, axis=1))),
        "weight_spread_median": float(
            np.median(np.linalg.norm(robot - robot.mean(axis=0), axis=1))
        ),
    }


def trial_outcomes(database, n_initial: int, n_trials: int, seed: int) -> dict:
    env = task_bundle(chapter5.TASK).make_env()
    agent = chapter5.make_agent("intrinsic", seed, intrinsic="active")
    goals = chapter5.initial_goals(database, n_initial, seed)
    run(agent, env, DatabaseOracle(database), n_trials, initial=goals, seed=seed)
    env.close()
    goal_columns = agent.columns[agent.n_robot_dims : agent.n_robot_dims + 2]
    trials = agent.results_[n_initial:]
    landed = np.array([r.trajectory.select(goal_columns).values[-1] for r in trials])
    predicted = np.array([r.query.context for r in trials])
    inside = np.all((landed >= GOAL_LOW) & (landed <= GOAL_HIGH), axis=1)
    return {
        "seed": seed,
        "n_initial": n_initial,
        "trials": len(trials),
        "inside_goal_space": int(inside.sum()),
        "landing_to_prediction_median": float(
            np.median(np.linalg.norm(landed - predicted, axis=1))
        ),
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", jobs=None, seed=None)
    parser.add_argument("--seeds", type=int, default=2)
    parser.add_argument("--sizes", type=int, nargs="+", default=[10, 30])
    parser.add_argument("--trials", type=int, default=8)
    parser.add_argument("--trial-start", type=int, default=10)
    args = parser.parse_args(argv)
    entry = ensure_database("throwing", quick=args.quick, out=args.out)
    database = load_database(entry["path"], entry["digest"], root=args.out)
    grid = evaluation_goals(3 if args.quick else 5)
    sizes = [4] if args.quick else args.sizes
    rows = [diagnose(database, n, s, grid) for n in sizes for s in range(args.seeds)]
    for r in rows:
        print(
            f"n={r['n']:2d} seed={r['seed']}: cost median (mean) grid {r['grid_median']:.3f} "
            f"({r['grid_mean']:.3f}), in-sample {r['in_sample_median']:.3f} "
            f"({r['in_sample_mean']:.3f}), reconstruction {r['reconstruction_median']:.3f} "
            f"({r['reconstruction_mean']:.3f}); |w(goal_i) - w_i| "
            f"{r['map_to_own_weights_median']:.2f} vs spread {r['weight_spread_median']:.2f}"
        )
    n_trials, start = (2, 4) if args.quick else (args.trials, args.trial_start)
    trials = [trial_outcomes(database, start, n_trials, s) for s in range(args.seeds)]
    for t in trials:
        print(
            f"seed={t['seed']}: {t['trials']} active trials from {t['n_initial']} demonstrations,"
            f" {t['inside_goal_space']} landed inside G, median "
            f"{t['landing_to_prediction_median']:.3f} m from the predicted landing point"
        )
    payload = {"quick": args.quick, "rows": rows, "trials": trials}
    return write_json(output_dir(args.out) / "diagnose_policy.json", payload)


if __name__ == "__main__":
    main()
