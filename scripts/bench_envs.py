"""Speed of every registered environment beside the raw MuJoCo step rate of its model.

    python scripts/bench_envs.py [--seconds 5] [--out results/bench_envs.json]

For each id: env steps per second with random actions (controller, task hooks and
observations included), the real-time factor (simulated seconds per wall-clock
second), and ``mj_step`` per second on the same model from the same start state
with zero controls. All numbers come from one run on this machine.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from _common import random_step_rate, script_parser, write_json

import lfd_envs


def bench(env_id: str, seconds: float) -> dict[str, float]:
    env = gym.make(env_id)
    base = env.unwrapped
    env_rate = random_step_rate(env, seconds, 0)
    env.reset(seed=0)
    data = mujoco.MjData(base.model)
    data.qpos[:] = base.data.qpos
    raw_steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            mujoco.mj_step(base.model, data)
        raw_steps += 100
    raw_rate = raw_steps / (time.perf_counter() - start)
    control_dt = base.task.control_dt
    physics_rate = env_rate * base.n_substeps
    env.close()
    return {
        "env_steps_per_s": env_rate,
        "control_dt_s": control_dt,
        "real_time_factor": env_rate * control_dt,
        "physics_steps_per_s_in_env": physics_rate,
        "raw_mj_step_per_s": raw_rate,
        "env_over_raw": physics_rate / raw_rate,
        "raw_real_time_factor": raw_rate * base.model.opt.timestep,
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="results/bench_envs.json", quick=None, jobs=None, seed=None)
    parser.add_argument("--seconds", type=float, default=5.0, help="wall time per measurement")
    args = parser.parse_args(argv)
    results = {env_id: bench(env_id, args.seconds) for env_id in lfd_envs.registered_ids()}
    write_json(Path(args.out), results)
    header = ("env", "steps/s", "RTF", "phys/s", "raw mj_step/s", "env/raw")
    print(f"{header[0]:28s} " + " ".join(f"{h:>9s}" for h in header[1:]))
    for env_id, r in results.items():
        print(
            f"{env_id:28s} {r['env_steps_per_s']:9.1f} {r['real_time_factor']:9.2f} "
            f"{r['physics_steps_per_s_in_env']:9.0f} {r['raw_mj_step_per_s']:9.0f} "
            f"{r['env_over_raw']:9.3f}"
        )
    print(f"numpy {np.__version__}, mujoco {mujoco.__version__}")
    return results


if __name__ == "__main__":
    main()
