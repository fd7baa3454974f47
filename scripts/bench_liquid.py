"""The cost of one step of the liquid model: microseconds per ``PouringLiquid.step``.

    python scripts/bench_liquid.py [--quick] [--repeats 7] [--out lfd-output/bench_liquid.json]

Steps the reduced-order liquid (``lfd_envs.domains.pouring.liquid``) alone, outside any
simulation, along the scripted pour of its tests (``scripted_tilt``: 0 -> 2 rad over 3 s,
held 2 s, back in 1 s, 1 s at rest; the pitcher turning about its pouring edge, 3 cm above
the mug's rim), a full pitcher (100 units), with numpy poses and velocities as MuJoCo
gives them. For each physics time step (2 and 4 ms; ``--quick``: 4 ms, one repeat) it
reports the best of ``--repeats`` timed pours: microseconds per step and per 7-s episode,
and the pour's outcome (units in the mug, spilled, left). One run, one machine.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
from _common import script_parser, write_json

import lfd_envs
from lfd_envs.domains.pouring.liquid import H_MUG, PouringLiquid, edge_pose, scripted_tilt

#: (m) the mug's floor, and the pouring edge 1 cm outside the rim and 3 cm above it.
MUG_FLOOR = 0.3
EDGE = np.array([0.05, 0.0, MUG_FLOOR + H_MUG + 0.03])


def pour_timing(dt: float, duration: float = 7.0, repeats: int = 7) -> dict[str, Any]:
    """The best of ``repeats`` timed scripted pours at time step ``dt`` (s), and the outcome."""
    poses = [edge_pose(*scripted_tilt(k * dt), EDGE) for k in range(int(round(duration / dt)))]
    liquid = PouringLiquid((0.0, 0.0), MUG_FLOOR)
    best = float("inf")
    for _ in range(repeats):
        liquid.reset(100.0)
        start = time.perf_counter()
        for rotation, origin, velocity, omega in poses:
            liquid.step(dt, rotation, origin, velocity, omega)
        best = min(best, time.perf_counter() - start)
    return {
        "steps": len(poses),
        "us_per_step": 1e6 * best / len(poses),
        "episode_ms": 1e3 * best,
        "in_mug": liquid.in_mug,
        "spilled": liquid.spilled,
        "left": liquid.left,
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__,
        out="lfd-output/bench_liquid.json",
        quick="4 ms only, one repeat",
        jobs=None,
        seed=None,
    )
    parser.add_argument("--repeats", type=int, default=7, help="timed pours (best of)")
    args = parser.parse_args(argv)
    steps = (0.004,) if args.quick else (0.002, 0.004)
    repeats = 1 if args.quick else args.repeats
    results = {
        "quick": args.quick,
        "repeats": repeats,
        "time_steps": {f"{dt:g}": pour_timing(dt, repeats=repeats) for dt in steps},
        "versions": {"lfd_envs": lfd_envs.__version__},
    }
    for dt, row in results["time_steps"].items():
        print(
            f"dt={dt} s: {row['us_per_step']:.2f} us/step, {row['episode_ms']:.1f} ms per "
            f"7-s pour; in mug {row['in_mug']:.3f}, spilled {row['spilled']:.3f}, "
            f"left {row['left']:.3f} units"
        )
    return write_json(Path(args.out), results)


if __name__ == "__main__":
    main()
