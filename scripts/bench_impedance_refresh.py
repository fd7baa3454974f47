"""What refreshing the impedance law's configuration terms less often costs in fidelity.

    python scripts/bench_impedance_refresh.py [--quick] [--periods 1 2 5 10 25]

The Cartesian impedance law runs in MuJoCo's C at every physics step, linearised about
the state of its last refresh (Jacobian, task-space inertia, damping, null-space
direction, and the set-point ramp), which happens every ``n`` steps
(``ControllerSettings.dynamics_period``). For each ``n`` this runs the same wiping
demonstration of the rhythmic teacher (seeded, 15 s of rhythm; ``--quick``: 5 s) and the
same 6-s pour of a fixed tilt ramp (the tcp only: the ball count of a pour is chaotic), and
reports, against a refresh at every step: the largest and RMS deviation of the recorded
tcp, the ink left, and the wall time (real-time factor). One run, one machine.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from _common import script_parser, write_json

import lfd_envs
from lfd_envs import execute
from lfd_envs.records import TCP_POSITION_COLUMNS, Trajectory


def _with_refresh(env: gym.Env[Any, Any], period: int) -> None:
    """Set the impedance refresh period of ``env``'s task and controller."""
    base = env.unwrapped
    settings = dataclasses.replace(base.task.controller_settings(), dynamics_period=period)
    base._settings = settings  # the settings the env's control loop reads


def wiping(period: int, duration: float, seed: int) -> dict[str, Any]:
    """One wiping demonstration with the impedance refreshed every ``period`` steps."""
    env = gym.make("lfd/PandaWiping-v0")
    _with_refresh(env, period)
    start = time.perf_counter()
    demonstration = env.unwrapped.oracle.demonstrate(
        np.array([0.5, 0.0, 0.15]), np.random.default_rng(seed), duration=duration
    )
    wall = time.perf_counter() - start
    tcp = demonstration.trajectory[list(TCP_POSITION_COLUMNS)]
    env.close()
    simulated = float(demonstration.trajectory.time[-1])
    return {
        "tcp": tcp,
        "ink_left": demonstration.task_cost,
        "wall_s": wall,
        "rtf": simulated / wall,
    }


def pouring(period: int) -> dict[str, Any]:
    """One 7-s pour of a tilt ramp (full pitcher) with the refresh every ``period`` steps."""
    env = gym.make("lfd/PandaPouring1D-v0")
    _with_refresh(env, period)
    time_axis = np.arange(0.0, 6.0 + 1e-9, 0.04)
    tilt = np.interp(time_axis, [0.0, 5.0, 6.0], [0.0, 2.4, 2.4])[:, None]
    movement = Trajectory(time_axis, tilt, ("tilt",))
    execute(env, movement, context=[1.0])  # settles the balls once: not timed
    start = time.perf_counter()
    rollout = execute(env, movement, context=[1.0])
    wall = time.perf_counter() - start
    env.close()
    return {
        "tcp": rollout.trajectory[list(TCP_POSITION_COLUMNS)],
        "wall_s": wall,
        "rtf": float(rollout.trajectory.time[-1]) / wall,
    }


def deviation(tcp: np.ndarray, reference: np.ndarray) -> dict[str, float]:
    """Largest and RMS distance (mm) between two recorded tcp paths."""
    distance = np.linalg.norm(tcp - reference, axis=1)
    return {
        "max_mm": 1e3 * float(distance.max()),
        "rms_mm": 1e3 * float(np.sqrt(np.mean(distance**2))),
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__, out="lfd-output/bench_impedance_refresh.json", quick="5 s of wiping", jobs=None
    )
    parser.add_argument("--periods", type=int, nargs="+", default=[1, 2, 5, 10, 25])
    args = parser.parse_args(argv)
    periods = sorted(set(args.periods) | {1})
    duration = 5.0 if args.quick else 15.0
    wipes = {n: wiping(n, duration, args.seed) for n in periods}
    pours = {n: pouring(n) for n in periods}
    rows: dict[str, Any] = {}
    print(f"{'refresh':>8s} {'wipe tcp max/rms (mm)':>22s} {'ink left':>9s} {'wipe RTF':>9s} "
          f"{'pour tcp max/rms (mm)':>22s} {'pour RTF':>9s}")  # fmt: skip
    for n in periods:
        wipe_dev = deviation(wipes[n]["tcp"], wipes[1]["tcp"])
        pour_dev = deviation(pours[n]["tcp"], pours[1]["tcp"])
        rows[str(n)] = {
            "wiping": {**wipe_dev, "ink_left": wipes[n]["ink_left"], "rtf": wipes[n]["rtf"]},
            "pouring": {**pour_dev, "rtf": pours[n]["rtf"]},
        }
        print(
            f"{n:8d} {wipe_dev['max_mm']:10.3f} / {wipe_dev['rms_mm']:.3f} "
            f"{wipes[n]['ink_left']:9.4f} {wipes[n]['rtf']:9.1f} "
            f"{pour_dev['max_mm']:10.3f} / {pour_dev['rms_mm']:.3f} {pours[n]['rtf']:9.1f}"
        )
    results = {"quick": args.quick, "wiping_duration_s": duration, "periods": rows}
    results["versions"] = {"lfd_envs": lfd_envs.__version__}
    return write_json(Path(args.out), results)


if __name__ == "__main__":
    main()
