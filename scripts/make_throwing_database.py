"""Build the waste-throwing demonstration database (thesis 5.5.1) and Figs. 5.1 and 5.2.

    python scripts/make_throwing_database.py [--jobs 2] [--quick]

200 placing and 260 throwing demonstrations of the oracle (``--quick``: 10 and 10).
Writes ``<out>/throwing.npz``, ``fig_5_1.png`` (can trajectories of 3 placing and 3
throwing demonstrations), ``fig_5_2.png`` (final can positions coloured by placing or
throwing, with the goal space G) and ``summary.json`` (the oracle's errors for placing
and throwing, the real-time factor of a rollout, the build time).
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
from _common import output_dir, script_parser, write_json
from matplotlib.patches import Rectangle

import lfd_envs  # noqa: F401 (registers the envs)
from lfd_envs import execute
from lfd_envs.domains.throwing.database import (
    ThrowingDatabase,
    make_throwing_database,
    throwing_goals,
)
from lfd_envs.domains.throwing.task import GOAL_HIGH, GOAL_LOW
from lfd_envs.records import JOINT_COLUMNS, Trajectory


def errors(costs: np.ndarray) -> dict:
    return {
        "n": int(costs.size),
        "median_m": float(np.median(costs)),
        "p95_m": float(np.percentile(costs, 95)),
        "max_m": float(np.max(costs)),
        "share_at_most_10cm": float(np.mean(costs <= 0.10)),
    }


def real_time_factor(database: ThrowingDatabase) -> dict:
    """Wall time of replaying one throw and one placing movement, against simulated time."""
    env = gym.make("lfd/PandaThrowing-v0")
    out = {}
    for label, index in (("throw", int(np.argmax(database.thrown))), ("place", 0)):
        movement = Trajectory(database.time, database.trajectories[index, :, :7], JOINT_COLUMNS)
        start = time.perf_counter()
        rollout = execute(env, movement, context=database.goals[index])
        wall = time.perf_counter() - start
        simulated = float(rollout.trajectory.time[-1])
        out[label] = {
            "simulated_s": simulated,
            "wall_s": wall,
            "real_time_factor": simulated / wall,
        }
    return out


def plot_trajectories(database: ThrowingDatabase, path: Path) -> None:
    fig = plt.figure(figsize=(7, 5))
    ax = fig.add_subplot(projection="3d")
    can = [database.columns.index(c) for c in ("can_x", "can_y", "can_z")]
    for thrown, colour in ((False, "tab:blue"), (True, "tab:orange")):
        for index in np.flatnonzero(database.thrown == thrown)[:3]:
            xyz = database.trajectories[index][:, can]
            ax.plot(*xyz.T, color=colour)
            ax.scatter(*database.final_positions[index], color=colour, s=15)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title("can trajectories: placing (blue), throwing (orange)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_final_positions(database: ThrowingDatabase, path: Path) -> None:
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.add_patch(
        Rectangle(GOAL_LOW, *(GOAL_HIGH - GOAL_LOW), color="0.8", zorder=0, label="goal space G")
    )
    final = database.final_positions
    ax.scatter(*final[~database.thrown, :2].T, s=8, color="tab:blue", label="placing")
    ax.scatter(*final[database.thrown, :2].T, s=8, color="tab:orange", label="throwing")
    ax.scatter([0], [0], marker="^", color="k", label="robot base")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="results/throwing", jobs=2, seed=0)
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    goals = throwing_goals(10, 10, seed=args.seed) if args.quick else throwing_goals(seed=args.seed)
    start = time.perf_counter()
    database = make_throwing_database(goals, seed=args.seed, n_jobs=args.jobs)
    build = time.perf_counter() - start
    database.save(out / "throwing.npz")
    summary = {
        "quick": args.quick,
        "jobs": args.jobs,
        "seed": args.seed,
        "build_time_s": build,
        "all": errors(database.task_costs),
        "placing": errors(database.task_costs[~database.thrown]),
        "throwing": errors(database.task_costs[database.thrown]),
        "mean_shots_per_throw": float(
            np.mean(np.array(database.metadata["shots"])[database.thrown])
        ),
        "rollout": real_time_factor(database),
    }
    for key in ("all", "placing", "throwing"):
        print(key, summary[key])
    print(f"built {len(database)} demonstrations in {build:.1f} s on {args.jobs} processes")
    print("rollout real-time factors:", summary["rollout"])
    plot_trajectories(database, out / "fig_5_1.png")
    plot_final_positions(database, out / "fig_5_2.png")
    write_json(out / "summary.json", summary)

    return summary


if __name__ == "__main__":
    main()
