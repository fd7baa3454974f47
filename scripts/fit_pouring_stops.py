"""The granular teacher's stop rule, measured and fitted: balls that still leave after a stop.

    python scripts/fit_pouring_stops.py [--quick] [--out lfd-output]

The teacher of ``lfd/PandaPouring{1,2,3}D-v0`` tilts back before its target because
balls keep leaving the pitcher after the tilt back; it predicts how many from the flow
(balls/s) and the balls left when it stops
(:meth:`~lfd_envs.domains.pouring.oracle._Pourer.extra_after_stop`). This script measures
that: for every fill of :data:`FILLS` and every count of :data:`STOPS` (balls poured when
the pourer tilts back), one pour on ``lfd/PandaPouring1D-v0`` with the teacher's own
pourer (speed 1, no tremor) that tilts back once it has poured that many balls, recording
the flow and the balls left at the stop and the balls that leave afterwards. It writes
the measurements to ``<out>/pouring_stops.json`` and fits ``extra = a flow + b left + c``
by least squares (printing the coefficients and the residual RMS). The teacher reads its
coefficients from the measurements shipped with the package
(``lfd_envs/domains/pouring/pouring_stops.json``: this script's output, copied there).
``--quick`` measures the first two stops only.
"""

from __future__ import annotations

import sys
from typing import Any

import gymnasium as gym
from _common import output_dir, script_parser, write_json

import lfd_envs  # noqa: F401 (registers the envs)
from lfd_envs.control.reference import Reference
from lfd_envs.domains.pouring.oracle import _Pourer, fit_stop_rule
from lfd_envs.environment import LfdEnv, unwrap
from lfd_envs.execution import execute

#: Pitcher fills (1D contexts) and counts of balls poured at the stop.
FILLS = (0.5, 0.625, 0.75, 0.875, 1.0)
STOPS = (10, 20, 30, 40)


class _StopAfter(_Pourer):
    """The teacher's pourer, tilting back once it has poured ``stop_after`` balls."""

    def __init__(self, task: Any, stop_after: int) -> None:
        super().__init__(task, lead=0, speed=1.0, tremor=None)
        self.stop_after = stop_after
        self.at_stop: dict[str, float] | None = None

    def extra_after_stop(self, flow: float, left: int) -> float:  # type: ignore[override]
        poured = self.task.n_balls - left
        if poured < self.stop_after:
            return -1e9  # never stop before the count
        if self.at_stop is None:
            self.at_stop = {"flow": float(flow), "left": int(left), "poured": int(poured)}
        return 1e9  # stop now

    def __call__(self, env: LfdEnv) -> Reference:
        reference = super().__call__(env)
        if self.phase in ("hold", "return", "resume"):
            self.phase = "hold"  # one stop, no top-up: what leaves now is the extra
        return reference


def measure(fill: float, stop_after: int) -> dict[str, Any]:
    """One pour that stops after ``stop_after`` balls: the flow, the left and the extra."""
    env = gym.make("lfd/PandaPouring1D-v0")
    base = unwrap(env)
    pourers: list[_StopAfter] = []

    def policy(env: LfdEnv) -> Reference:
        if not pourers:
            pourers.append(_StopAfter(base.task, stop_after))
        return pourers[0](env)

    rollout = execute(base, policy, context=[fill])
    env.close()
    stop = pourers[0].at_stop
    if stop is None:
        raise RuntimeError(f"the pour of fill {fill} never poured {stop_after} balls")
    left_at_end = int(rollout.info["balls_left"])
    return {
        "fill": fill,
        "stop_after": stop_after,
        **stop,
        "extra": stop["left"] - left_at_end,
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", quick="two stops", jobs=None, seed=None)
    args = parser.parse_args(argv)
    pairs = [(f, s) for f in FILLS for s in STOPS if s <= 0.8 * 100 * f]
    rows = [measure(f, s) for f, s in (pairs[:2] if args.quick else pairs)]
    for row in rows:
        print(
            f"fill {row['fill']:.3f}, stop after {row['stop_after']}: flow {row['flow']:.1f} "
            f"balls/s, {row['left']} left, {row['extra']} more left afterwards"
        )
    payload: dict[str, Any] = {"quick": args.quick, "stops": rows}
    if len(rows) >= 3:
        fit = fit_stop_rule(rows)
        payload["fit"] = fit
        print(
            f"extra = {fit['flow']:.4f} flow + {fit['left']:.4f} left + {fit['constant']:.3f}, "
            f"residual RMS {fit['residual_rms']:.2f} balls over {len(rows)} stops"
        )
    return write_json(output_dir(args.out) / "pouring_stops.json", payload)


if __name__ == "__main__":
    main(sys.argv[1:])
