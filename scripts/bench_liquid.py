"""The cost and the accuracy of the liquid model's steps: ``step`` and ``advance_period``.

    python scripts/bench_liquid.py [--quick] [--repeats 7] [--out lfd-output/bench_liquid.json]

Steps the reduced-order liquid (``lfd_envs.domains.pouring.liquid``) alone, outside any
simulation, along the scripted pour of its tests (``scripted_tilt``: 0 -> 2 rad over 3 s,
held 2 s, back in 1 s, 1 s at rest; the pitcher turning about its pouring edge, 3 cm above
the mug's rim), a full pitcher (100 units), with numpy poses and velocities as MuJoCo
gives them. For each physics time step (2 and 4 ms; ``--quick``: 4 ms, one repeat) it
reports the best of ``--repeats`` timed pours: microseconds per step and per 7-s episode,
and the pour's outcome (units in the mug, spilled, left); the same for
``advance_period`` once per 40-ms control period (the worlds' liquid: microseconds per
period). Then the accuracy of one step per period: along the same pour at fills 20, 30,
60, 100 units, run 1, 2 and 3 times faster (``--quick``: fill 60 at speed 1), the largest
difference over the periods of the units poured from 1-ms steps of ``step``, for 4-ms
steps of ``step`` (the worlds' former liquid), ``advance_period`` (the midpoint) and a
``step`` of the whole period (the head at its start). One run, one machine.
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


def _timed(poses: list[Any], advance: str, dt: float, repeats: int) -> tuple[float, Any]:
    """The best time (s) of ``repeats`` full pitchers advanced through ``poses``, and the last.

    Each pose goes to ``PouringLiquid.<advance>(dt, rotation, origin, velocity, omega)``.
    """
    liquid = PouringLiquid((0.0, 0.0), MUG_FLOOR)
    best = float("inf")
    for _ in range(repeats):
        liquid.reset(100.0)
        method = getattr(liquid, advance)
        start = time.perf_counter()
        for rotation, origin, velocity, omega in poses:
            method(dt, rotation, origin, velocity, omega)
        best = min(best, time.perf_counter() - start)
    return best, liquid


def _outcome(liquid: PouringLiquid) -> dict[str, float]:
    """The pour's amounts (units)."""
    return {"in_mug": liquid.in_mug, "spilled": liquid.spilled, "left": liquid.left}


def pour_timing(dt: float, duration: float = 7.0, repeats: int = 7) -> dict[str, Any]:
    """The best of ``repeats`` timed scripted pours at time step ``dt`` (s), and the outcome."""
    poses = [edge_pose(*scripted_tilt(k * dt), EDGE) for k in range(int(round(duration / dt)))]
    best, liquid = _timed(poses, "step", dt, repeats)
    return {
        "steps": len(poses),
        "us_per_step": 1e6 * best / len(poses),
        "episode_ms": 1e3 * best,
        **_outcome(liquid),
    }


PERIOD = 0.04  # (s) the pouring worlds' control period


def period_timing(duration: float = 7.0, repeats: int = 7) -> dict[str, Any]:
    """The best of ``repeats`` scripted pours by ``advance_period``, one per period."""
    n = int(round(duration / PERIOD))
    poses = [edge_pose(*scripted_tilt((k + 0.5) * PERIOD), EDGE) for k in range(n)]
    best, liquid = _timed(poses, "advance_period", PERIOD, repeats)
    return {
        "periods": n,
        "us_per_period": 1e6 * best / n,
        "episode_ms": 1e3 * best,
        **_outcome(liquid),
    }


def poured(fill: float, speed: float, how: str, steps: int = 1) -> np.ndarray:
    """Units out of the pitcher after each period of the pour run ``speed`` times faster.

    ``how``: ``"steps"`` (``steps`` steps of ``step`` per period, each from its start's
    pose), ``"period"`` (``advance_period`` from the middle's) or ``"start-head"`` (one
    ``step`` of the period from the middle's pose).
    """
    liquid = PouringLiquid((0.0, 0.0), MUG_FLOOR)
    liquid.reset(fill)
    out = []
    for k in range(int(round(7.0 / speed / PERIOD))):
        t = k * PERIOD
        if how == "steps":
            for j in range(steps):
                tilt, rate = scripted_tilt((t + j * PERIOD / steps) * speed)
                liquid.step(PERIOD / steps, *edge_pose(tilt, rate * speed, EDGE))
        else:
            tilt, rate = scripted_tilt((t + PERIOD / 2) * speed)
            advance = liquid.advance_period if how == "period" else liquid.step
            advance(PERIOD, *edge_pose(tilt, rate * speed, EDGE))
        out.append(liquid.in_mug + liquid.spilled)
    return np.array(out)


def accuracy(fills: tuple[float, ...], speeds: tuple[float, ...]) -> list[dict[str, Any]]:
    """Largest |poured - poured by 1-ms steps| over the periods, per fill, speed and scheme."""
    rows = []
    for fill in fills:
        for speed in speeds:
            fine = poured(fill, speed, "steps", 40)
            rows.append(
                {
                    "fill": fill,
                    "speed": speed,
                    "steps_4ms": float(np.abs(poured(fill, speed, "steps", 10) - fine).max()),
                    "period_midpoint": float(np.abs(poured(fill, speed, "period") - fine).max()),
                    "period_start_head": float(
                        np.abs(poured(fill, speed, "start-head") - fine).max()
                    ),
                }
            )
    return rows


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
        "period": period_timing(repeats=repeats),
        "accuracy": accuracy((60.0,), (1.0,))
        if args.quick
        else accuracy((20.0, 30.0, 60.0, 100.0), (1.0, 2.0, 3.0)),
        "versions": {"lfd_envs": lfd_envs.__version__},
    }
    for dt, row in results["time_steps"].items():
        print(
            f"dt={dt} s: {row['us_per_step']:.2f} us/step, {row['episode_ms']:.1f} ms per "
            f"7-s pour; in mug {row['in_mug']:.3f}, spilled {row['spilled']:.3f}, "
            f"left {row['left']:.3f} units"
        )
    row = results["period"]
    print(
        f"advance_period every {PERIOD:g} s: {row['us_per_period']:.2f} us/period, "
        f"{row['episode_ms']:.1f} ms per 7-s pour; in mug {row['in_mug']:.3f}, spilled "
        f"{row['spilled']:.3f}, left {row['left']:.3f} units"
    )
    columns = "fill, speed, 4-ms steps, period midpoint, start head"
    print(f"largest |poured - 1-ms steps| (units): {columns}")
    for row in results["accuracy"]:
        print(
            f"  {row['fill']:5.0f} {row['speed']:3.0f}x  {row['steps_4ms']:.3f}  "
            f"{row['period_midpoint']:.3f}  {row['period_start_head']:.3f}"
        )
    return write_json(Path(args.out), results)


if __name__ == "__main__":
    main()
