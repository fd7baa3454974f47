"""The physics levers of the pouring world, measured one by one on the same pour.

    python scripts/bench_pouring_physics.py [--fill 0.6]

Every configuration runs the same scripted 6-s pour (the tilt ramps to 2.4 rad over 5 s,
then holds; 7 s in all) on ``PandaPouring1D`` and reports the wall time, the real-time
factor, the raw ``mj_step`` rate of the model beside the environment's, and what the
physics did (balls in the mug, spilled, left, lost). The levers are applied
cumulatively, from MuJoCo's defaults to the chosen settings. It also prints the tilt
at which the first balls leave the pitcher for several fills (the oracle's fit), how
much the count changes when one movement is perturbed by 1e-12 to 1e-6 rad (the pour
is chaotic), what a quasi-static pour (a held tilt) leaves for offsets of 1e-9 rad,
and what open-loop replays of the oracle's demonstrations give.
Writes ``<out>/bench_pouring_physics.json`` (default ``lfd-output/``).
"""

from __future__ import annotations

import time
from typing import Any

import mujoco
import numpy as np
from _common import output_dir, script_parser, write_json

from lfd_envs import LfdEnv, execute
from lfd_envs.domains.pouring.scene import BallSettings
from lfd_envs.domains.pouring.task import GranularPouringTask
from lfd_envs.records import Trajectory

_DEFAULTS = {
    "ball_joints": "free",
    "condim": 3,
    "solver": "Newton",
    "iterations": 100,
    "timestep": 0.002,
}
#: Levers applied cumulatively: (label, the settings that change).
_STEPS = [
    ("MuJoCo defaults: free joints, friction (condim 3), Newton 100 it, 2 ms", {}),
    ("+ frictionless ball contacts (condim 1)", {"condim": 1}),
    ("+ slide joints (3 translations per ball)", {"ball_joints": "slide"}),
    ("+ CG solver", {"solver": "CG"}),
    ("+ 10 iterations", {"iterations": 10}),
    ("+ 4 ms time step (chosen)", {"timestep": 0.004}),
]


def _levers() -> list[tuple[str, BallSettings]]:
    settings, out = dict(_DEFAULTS), []
    for label, change in _STEPS:
        settings.update(change)
        out.append((label, BallSettings(**settings)))
    return out


LEVERS = _levers()


def pour(physics: BallSettings, fill: float) -> dict:
    env = LfdEnv(GranularPouringTask(1, ball_settings=physics))
    time_axis = np.arange(0.0, 6.0 + 1e-9, 0.04)
    tilt = np.interp(time_axis, [0.0, 5.0, 6.0], [0.0, 2.4, 2.4])
    movement = Trajectory(time_axis, tilt[:, None], ("tilt",))
    execute(env, movement, context=[fill])  # the first reset settles the balls (cached)
    start = time.perf_counter()
    rollout = execute(env, movement, context=[fill])
    wall = time.perf_counter() - start
    data = mujoco.MjData(env.model)
    data.qpos[:] = env.data.qpos
    raw_steps, raw_start = 0, time.perf_counter()
    while time.perf_counter() - raw_start < 1.0:
        for _ in range(50):
            mujoco.mj_step(env.model, data)
        raw_steps += 50
    raw_rate = raw_steps / (time.perf_counter() - raw_start)
    simulated = env.episode_duration
    return {
        "wall_s": wall,
        "real_time_factor": simulated / wall,
        "env_physics_steps_per_s": simulated / env.model.opt.timestep / wall,
        "raw_mj_step_per_s": raw_rate,
        "raw_real_time_factor": raw_rate * env.model.opt.timestep,
        **{
            k: rollout.info[k]
            for k in ("balls_in_mug", "balls_spilled", "balls_left", "balls_lost")
        },
    }


def flow_angles(fills: list[float]) -> dict[int, float]:
    """Tilt at which the first balls leave the pitcher, with a slow 0.25 rad/s ramp."""
    env = LfdEnv(GranularPouringTask(1))
    time_axis = np.arange(0.0, 9.0, 0.04)
    tilt = np.where(time_axis < 1.0, 0.8 * time_axis, 0.8 + 0.25 * (time_axis - 1.0))
    movement = Trajectory(time_axis, np.clip(tilt, 0.0, 2.8)[:, None], ("tilt",))
    out = {}
    for fill in fills:
        rollout = execute(env, movement, context=[fill], options={"episode_duration": 9.0})
        n = round(100 * fill)
        first = int(np.argmax(rollout.trajectory["balls_left"] < n))
        out[n] = float(rollout.trajectory["tilt"][first])
    return out


def sensitivity(fills: list[float]) -> dict[str, list[int]]:
    """Balls in the mug for one movement and for copies perturbed by tiny tilt offsets.

    The same movement twice (determinism), then offsets of +-1e-12, 1e-9 and 1e-6 rad:
    how chaotic the pour is.
    """
    env = LfdEnv(GranularPouringTask(1))
    time_axis = np.arange(0.0, 6.0 + 1e-9, 0.04)
    tilt = np.interp(time_axis, [0.0, 1.0, 2.5, 3.0, 3.3, 6.0], [0.0, 1.6, 2.2, 2.2, 1.2, 1.2])
    offsets = [0.0, 0.0, 1e-12, -1e-12, 1e-9, 1e-6]
    out = {}
    for fill in fills:
        counts = []
        for offset in offsets:
            movement = Trajectory(time_axis, (tilt + offset)[:, None], ("tilt",))
            counts.append(int(execute(env, movement, context=[fill]).info["balls_in_mug"]))
        out[f"fill {fill}"] = counts
    return {"offsets_rad": offsets, **out}


def quasi_static(fills: list[float], hold: float = 2.0) -> dict[str, list[int]]:
    """Balls left in the pitcher after holding ``hold`` rad for 2.5 s, for tiny offsets.

    A slow pour that waits for the flow to stop is the least chaotic movement there is:
    what it leaves is the granular noise floor of the pour.
    """
    env = LfdEnv(GranularPouringTask(1))
    knots = np.array([0.0, 1.0, 2.5, 5.0, 5.6, 6.0])
    tilt = np.array([0.0, 1.0, hold, hold, 0.8, 0.8])
    held = np.array([0.0, 0.0, 1.0, 1.0, 0.0, 0.0])
    offsets = [0.0, 1e-9, 2e-9, 3e-9]
    out = {}
    for fill in fills:
        left = []
        for offset in offsets:
            movement = Trajectory(knots, (tilt + offset * held)[:, None], ("tilt",))
            left.append(int(execute(env, movement, context=[fill]).info["balls_left"]))
        out[f"fill {fill}"] = left
    return {"hold_rad": hold, "offsets_rad": offsets, **out}


def replays(fills: list[float]) -> list[dict]:
    """The oracle's demonstrations replayed open loop (recorded tilt resampled to 100 samples)."""
    import gymnasium as gym

    from lfd_envs.domains.pouring.oracle import demonstration_movement

    env = gym.make("lfd/PandaPouring1D-v0")
    base = env.unwrapped
    rows = []
    for fill in fills:
        demonstration = base.oracle.demonstrate([fill], np.random.default_rng(0))
        movement = demonstration_movement(demonstration.trajectory, ("tilt",))
        replay = execute(env, movement, context=[fill])
        rows.append(
            {
                "fill": fill,
                "demonstration": demonstration.info["balls_in_mug"],
                "replay": replay.info["balls_in_mug"],
            }
        )
    return rows


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", quick=None, jobs=None, seed=None)
    parser.add_argument("--fill", type=float, default=0.6)
    args = parser.parse_args(argv)
    results = {"fill": args.fill, "levers": {}}
    for name, physics in LEVERS:
        result = pour(physics, args.fill)
        results["levers"][name] = result
        print(
            f"{name:72s} RTF {result['real_time_factor']:6.2f} "
            f"(raw mj_step {result['raw_real_time_factor']:6.1f}) "
            f"mug {result['balls_in_mug']:3d} spilled {result['balls_spilled']:3d} "
            f"left {result['balls_left']:3d} lost {result['balls_lost']}"
        )
    results["flow_angles"] = flow_angles([0.05, 0.2, 0.4, 0.6, 0.8, 1.0])
    print("tilt (rad) at which the first balls leave, by ball count:", results["flow_angles"])
    results["sensitivity"] = sensitivity([0.6, 0.8, 0.95])
    print("balls in the mug, same movement twice then offsets", results["sensitivity"])
    results["quasi_static"] = quasi_static([0.5, 1.0])
    print("balls left after a 2.5-s hold at 2.0 rad, offsets 0..3e-9:", results["quasi_static"])
    results["replays"] = replays(list(np.linspace(0.55, 1.0, 8).round(3)))
    errors = [row["replay"] - row["demonstration"] for row in results["replays"]]
    results["replay_errors"] = errors
    print("open-loop replay of oracle demonstrations, replay - demonstration:", errors)
    return write_json(output_dir(args.out) / "bench_pouring_physics.json", results)


if __name__ == "__main__":
    main()
