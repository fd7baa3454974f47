"""How well chapter 5's RBF basis reconstructs the throwing database, and where cans stop.

    python scripts/throwing_reconstruction.py [--quick] [--jobs 2] [--out lfd-output]

For each basis margin (``widths``, the default of :func:`lfd_agents.primitives.basis.rbf_basis`,
and ``literal``, the footnote's ``2h`` as written), the ridge ProMP weights (30 RBFs,
ridge 1e-6) of every database demonstration's 7 joint trajectories are executed open
loop at the demonstration's goal (:func:`lfd_envs.execute`), and compared with the
demonstration:

* ``touchdown_error``: floor distance (m) between where the reconstruction's can first
  touches the floor and where the demonstration's did (``info["landing_position"]``):
  the flight, which the movement decides, without what the can does after landing;
* ``landing_error``: floor distance (m) between the reconstruction's final can position
  and the demonstration's (the task's final-position rule for both), which adds the
  roll after landing (far throws can either tip over and stop or roll on, so a small
  change at touchdown can move the final position by up to the roll, 0.16 m);
* ``cost_excess``: the reconstruction's task cost minus the oracle's (m);
* ``cost_excess_vs_replay``: the reconstruction's task cost minus that of the
  demonstration's own recorded joint trajectory executed the same way (the *replay*,
  what a learner sees of the demonstration: the recorded joints trail the oracle's
  commands, so the replay is the floor of any representation of the recorded data, and
  this excess is what the basis alone loses);
* ``release_velocity_error``: the largest joint-velocity difference (rad/s) at the
  release sample (420), by central differences of the two joint trajectories.

It also reports, for every database entry, the floor distances landing -> rest and
can at T -> rest, and how many entries score the can at T. Writes
``<out>/throwing_reconstruction.json``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from _common import output_dir, script_parser, write_json
from joblib import Parallel, delayed

from lfd_agents.experiments.databases import ensure_database, load_database
from lfd_agents.primitives.basis import RBF_MARGINS, rbf_basis, ridge_weights
from lfd_envs import execute
from lfd_envs.domains.throwing.task import AT_T_MATCH, CONTROL_RATE, RELEASE_STEP
from lfd_envs.records import JOINT_COLUMNS, Trajectory

N_BASIS = 30
RIDGE = 1e-6


def release_velocity(joints: np.ndarray) -> np.ndarray:
    """Joint velocities (rad/s) at the release sample by central differences, (..., 7)."""
    return (joints[..., RELEASE_STEP + 1, :] - joints[..., RELEASE_STEP - 1, :]) * CONTROL_RATE / 2


def reconstructions(trajectories: np.ndarray, margin: str) -> np.ndarray:
    """The joint trajectories rebuilt from their ridge weights, (n, T, 7)."""
    joints = trajectories[:, :, :7]
    phi = rbf_basis(joints.shape[1], N_BASIS, margin=margin)  # type: ignore[arg-type]
    weights = ridge_weights(phi, joints, RIDGE)
    return np.einsum("tb,nbd->ntd", phi, weights.reshape(len(joints), 7, N_BASIS).swapaxes(1, 2))


def _execute(time: np.ndarray, movements: np.ndarray, goals: np.ndarray) -> list[dict]:
    """Worker: execute each movement at its goal; final position and cost."""
    env = gym.make("lfd/PandaThrowing-v1")
    out = []
    for movement, goal in zip(movements, goals, strict=True):
        rollout = execute(env, Trajectory(time, movement, JOINT_COLUMNS), context=goal, seed=0)
        out.append(
            {"final": rollout.info["final_position"], "cost": rollout.task_cost,
             "touchdown": rollout.info["landing_position"],
             "unstable": rollout.info["sim_unstable"]}
        )  # fmt: skip
    env.close()
    return out


def executed(time: np.ndarray, movements: np.ndarray, goals: np.ndarray, jobs: int) -> list[dict]:
    chunks = np.array_split(np.arange(len(goals)), max(jobs, 1))
    parts = Parallel(n_jobs=jobs)(
        delayed(_execute)(time, movements[c], goals[c]) for c in chunks if len(c)
    )
    return [row for part in parts for row in part]


def _floor_distance(rows: list[dict], positions: np.ndarray) -> np.ndarray:
    """Floor distance (m) from each row's touchdown to the given positions, (n,)."""
    touchdowns = np.array([row["touchdown"] for row in rows])
    return np.hypot(*(touchdowns - positions)[:, :2].T)


def _stats(values: np.ndarray) -> dict[str, float]:
    return {
        "mean": float(np.mean(values)),
        "median": float(np.median(values)),
        "max": float(np.max(values)),
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", seed=None, jobs=2)
    parser.add_argument("--margins", nargs="+", default=list(RBF_MARGINS), choices=RBF_MARGINS)
    args = parser.parse_args(argv)
    database_file = ensure_database("throwing", quick=args.quick, out=args.out, n_jobs=args.jobs)
    db = load_database(database_file["path"], database_file["digest"], root=args.out)
    at_T = db.trajectories[:, -1, 7:10]
    rest = db.resting_positions
    stops = {
        "landing_to_rest": _stats(np.hypot(*(db.landing_positions - rest)[:, :2].T)),
        "at_T_to_rest": _stats(np.hypot(*(at_T - rest)[:, :2].T)),
        "scored_at_T": int(np.sum(np.linalg.norm(at_T - rest, axis=1) < AT_T_MATCH)),
        "n": len(db),
        "thrown": int(db.thrown.sum()),
    }
    radius = np.hypot(*db.goals.T)
    roll = np.hypot(*(db.landing_positions - rest)[:, :2].T)
    edges = [0.3, 0.5, 0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.3, 1.5]
    stops["by_radius"] = [
        {
            "radius": [lo, hi],
            "n": int(np.sum(m)),
            "roll_median": float(np.median(roll[m])),
            "oracle_cost_median": float(np.median(db.task_costs[m])),
            "scored_at_T": int(np.sum(np.linalg.norm(at_T - rest, axis=1)[m] < AT_T_MATCH)),
        }
        for lo, hi in zip(edges[:-1], edges[1:], strict=True)
        if np.any(m := (radius >= lo) & (radius < hi))
    ]
    for row in stops["by_radius"]:
        print(
            f"  goals {row['radius'][0]:.1f}-{row['radius'][1]:.1f} m: n={row['n']}, landing -> "
            f"rest median {row['roll_median']:.3f} m, oracle cost median "
            f"{row['oracle_cost_median']:.4f} m, {row['scored_at_T']} scored at T"
        )
    for kind, mask in (("placed", ~db.thrown), ("thrown", db.thrown)):
        if mask.any():
            stops[f"landing_to_rest_{kind}"] = _stats(
                np.hypot(*(db.landing_positions - rest)[mask, :2].T)
            )
    print(
        f"{len(db)} demonstrations ({stops['thrown']} thrown): landing -> rest "
        f"median {stops['landing_to_rest']['median']:.3f} m, max "
        f"{stops['landing_to_rest']['max']:.3f}; can at T -> rest median "
        f"{stops['at_T_to_rest']['median']:.4f} m; {stops['scored_at_T']} scored at T"
    )
    replays = executed(db.time, db.trajectories[:, :, :7], db.goals, args.jobs)
    results: dict[str, Any] = {}
    for margin in args.margins:
        movements = reconstructions(db.trajectories, margin)
        rows = executed(db.time, movements, db.goals, args.jobs)
        replay_costs = np.array([row["cost"] for row in replays])
        finals = np.array([row["final"] for row in rows])
        landing = np.hypot(*(finals - db.final_positions)[:, :2].T)
        touchdown = _floor_distance(rows, db.landing_positions)
        costs = np.array([row["cost"] for row in rows])
        excess = costs - db.task_costs
        velocity = np.abs(
            release_velocity(movements) - release_velocity(db.trajectories[:, :, :7])
        ).max(axis=1)
        results[margin] = {
            "touchdown_error": _stats(touchdown),
            "replay_touchdown_error": _stats(_floor_distance(replays, db.landing_positions)),
            "landing_error": _stats(landing),
            "cost_excess": _stats(excess),
            "cost_excess_vs_replay": _stats(costs - replay_costs),
            "replay_cost": _stats(replay_costs),
            "release_velocity_error": _stats(velocity),
            "oracle_cost": _stats(db.task_costs),
            "unstable": int(sum(row["unstable"] for row in rows)),
        }
        r = results[margin]
        print(
            f"margin={margin}: touchdown error mean {r['touchdown_error']['mean']:.4f} m, max "
            f"{r['touchdown_error']['max']:.4f} (replay max "
            f"{r['replay_touchdown_error']['max']:.4f}); final-position error mean "
            f"{r['landing_error']['mean']:.4f} m, max "
            f"{r['landing_error']['max']:.4f}; cost - oracle max {r['cost_excess']['max']:.4f}"
            f" m (- replay max {r['cost_excess_vs_replay']['max']:.4f} m); release velocity "
            f"error max {r['release_velocity_error']['max']:.4f} rad/s; replay cost mean "
            f"{r['replay_cost']['mean']:.4f} m vs the oracle's {r['oracle_cost']['mean']:.4f}"
        )
    payload = {
        "quick": args.quick,
        "database_digest": database_file["digest"],
        "stops": stops,
        "reconstruction": results,
    }
    return write_json(output_dir(args.out) / "throwing_reconstruction.json", payload)


if __name__ == "__main__":
    main()
