"""Benchmark the active-learning requests of chapter 4 against their targets.

    python scripts/bench_active.py [--quick]

* ``ask()`` of the entropy strategy with 20 demonstrations over the 400-context 2D grid
  (target < 0.5 s);
* ``ask()`` with TPE over 100 evaluations in 3D (target < 5 s), 20 demonstrations of
  the 3D shape (6-D pose, 100 samples);
* the wall time of the full 2D figure on 2 cores (target < 60 min), read from the summary
  of ``lfd run pouring-2d`` (``--record``, default ``lfd-output/pouring-2d/summary.json``)
  when it holds a full 20-seed run. A summary made in one call gives its measured wall
  time; one completed with ``--resume`` measured only its last call, so the figure's time
  is then estimated as the sum of its runs' own wall times divided by the number of
  workers (which ignores load imbalance and the database build, and so slightly flatters
  the figure), and labelled as an estimate.

The demonstrations are synthetic but of the pouring shapes (smooth context-dependent
movements, T = 100): latency depends on the dimensions and the number of components,
not on the physics. One BLAS thread; best of ``--repeats``. Writes
``<out>/bench_active.json``.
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

from lfd_agents import ActiveProMPAgent, Result  # noqa: E402
from lfd_agents.learners.active import make_strategy  # noqa: E402
from lfd_envs.context_box import ContextBox  # noqa: E402
from lfd_envs.domains.pouring.scene import POSE_COLUMNS
from lfd_envs.records import Rollout, Trajectory

TIME = np.linspace(0.0, 6.0, 100)


def synthetic(context: np.ndarray, dims: int) -> Trajectory:
    """A smooth movement whose shape depends on the context (tilt, or a 6-D pose)."""
    bump = np.sin(np.pi * TIME / 6.0) ** 2
    if dims < 3:
        tilt = (2.4 - 0.6 * context[0] + 0.4 * context[-1]) * bump
        return Trajectory(TIME, tilt[:, None], ("tilt",))
    offsets = np.array([0.1, 0.05, 0.2, 0.0, 1.5, 0.0]) * (1 + context[[0, 1, 2, 0, 1, 2]])
    pose = np.array([0.45, 0.05, 0.4, 0.0, 0.0, 0.0]) + np.outer(bump, offsets)
    return Trajectory(TIME, pose, POSE_COLUMNS)


def agent_with_demonstrations(dims: int, n: int, candidates: np.ndarray | None, evals: int):
    rng = np.random.default_rng(0)
    agent = ActiveProMPAgent(
        make_strategy("active"),
        context_low=np.full(dims, 0.05),
        context_high=np.ones(dims),
        candidates=candidates,
        n_evaluations=evals,
        columns=("tilt",) if dims < 3 else POSE_COLUMNS,
        random_state=0,
    )
    contexts = rng.uniform(0.05, 1.0, (n, dims))
    agent.add_results([Result(None, Rollout(c, synthetic(c, dims), 0.0)) for c in contexts])
    return agent


def best_ask(agent: ActiveProMPAgent, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        agent.ask()
        times.append(time.perf_counter() - start)
    return min(times)


def figure_minutes(experiment: dict) -> tuple[float, str]:
    """The full figure's wall time in minutes, and whether it was measured or estimated.

    ``experiment`` is the ``"experiment"`` entry of an ``lfd run`` summary.
    """
    if experiment.get("reused_runs") == 0:
        return experiment["call_wall_s"] / 60, "measured in one call"
    return (
        experiment["run_wall_s"] / experiment["n_jobs"] / 60,
        "estimated: the runs' own wall times / workers",
    )


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__, out="lfd-output", quick="fewer repeats and TPE evaluations", jobs=None, seed=None
    )
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument(
        "--record",
        default="lfd-output/pouring-2d/summary.json",
        help="the summary of `lfd run pouring-2d`, for the full figure's wall time",
    )
    args = parser.parse_args(argv)
    repeats = 2 if args.quick else args.repeats
    results: dict = {"quick": args.quick, "repeats": repeats}

    grid_agent = agent_with_demonstrations(2, 20, ContextBox([0.05] * 2, [1.0] * 2).grid(20), 100)
    seconds = best_ask(grid_agent, repeats)
    results["ask_grid_2d_400_s"] = seconds
    print(
        f"ask(), 20 demos, 400-context grid: {seconds:.3f} s (target 0.5 s: {0.5 / seconds:.1f}x)"
    )

    evals = 20 if args.quick else 100
    tpe_agent = agent_with_demonstrations(3, 20, None, evals)
    seconds = best_ask(tpe_agent, repeats)
    results[f"ask_tpe_3d_{evals}_s"] = seconds
    print(
        f"ask(), 20 demos, TPE {evals} evaluations in 3D: {seconds:.3f} s "
        f"(target 5 s: {5 / seconds:.1f}x)"
    )

    experiment = full_run_experiment(Path(args.record))
    if experiment is not None:
        minutes, how = figure_minutes(experiment)
        results["full_2d_figure_min"] = minutes
        results["full_2d_figure_how"] = how
        print(
            f"full 2D figure ({experiment['n_jobs']} workers, {how}): "
            f"{minutes:.1f} min (target 60 min: {60 / minutes:.2f}x)"
        )
    return write_json(output_dir(args.out) / "bench_active.json", results)


if __name__ == "__main__":
    main()
