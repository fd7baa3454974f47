"""Env steps per second through stable-baselines3 beside each env's own step rate.

    python scripts/bench_rl.py [--seconds 4] [--repeats 3] [--out lfd-output/bench_rl.json]
    python scripts/bench_rl.py --quick        # 0.5 s, one repeat, two envs (tested in CI)

For every registered env, in one run and interleaved (raw, SB3 1 process, SB3 2
processes, repeated ``--repeats`` times; medians reported):

* ``raw``: ``gym.make(env_id)`` stepped with random actions, reset when done;
* ``sb3_1proc``: the same through :func:`lfd_agents.learners.rl.make_vec_env` with one env
  (``DummyVecEnv``: ``RescaleObservation``, SB3's ``Monitor`` and the vector-env
  bookkeeping), random actions;
* ``sb3_subproc2``: ``SubprocVecEnv`` over 2 processes (steps of both counted);
* ``ppo_collect``: PPO's ``learn`` for ``n_steps = 256`` on the 1-process env, i.e.
  rollout collection with the policy's forward pass plus one update (information).

``overhead_1proc = 1 - sb3_1proc / raw`` (target <= 0.30) and
``speedup_subproc2 = sb3_subproc2 / raw``. Ratios come from the same run.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from _common import random_step_rate, script_parser, write_json

import lfd_envs
from lfd_agents.learners import rl


def _raw_rate(env_id: str, seconds: float, seed: int) -> float:
    env = gym.make(env_id)
    rate = random_step_rate(env, seconds, seed)
    env.close()
    return rate


def _vec_rate(venv: Any, seconds: float, seed: int) -> float:
    rng = np.random.default_rng(seed)
    low, high = venv.action_space.low, venv.action_space.high
    venv.reset()
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        actions = rng.uniform(low, high, (venv.num_envs, *low.shape)).astype(np.float32)
        venv.step(actions)  # auto-resets finished envs
        steps += venv.num_envs
    return steps / (time.perf_counter() - start)


def _ppo_rate(venv: Any, n_steps: int) -> float:
    model = rl.make_model("PPO", venv, n_steps=n_steps, batch_size=64, n_epochs=1)
    start = time.perf_counter()
    model.learn(n_steps)
    return model.num_timesteps / (time.perf_counter() - start)


def bench(env_id: str, seconds: float, repeats: int) -> dict[str, Any]:
    one = rl.make_vec_env(env_id, 1, backend="dummy", seed=0)
    two = rl.make_vec_env(env_id, 2, backend="subprocess", seed=0)
    rates: dict[str, list[float]] = {"raw": [], "sb3_1proc": [], "sb3_subproc2": []}
    for k in range(repeats):
        rates["raw"].append(_raw_rate(env_id, seconds, k))
        rates["sb3_1proc"].append(_vec_rate(one, seconds, k))
        rates["sb3_subproc2"].append(_vec_rate(two, seconds, k))
    ppo = _ppo_rate(one, 256)
    one.close()
    two.close()
    median = {name: float(np.median(values)) for name, values in rates.items()}
    return {
        **{f"{name}_steps_per_s": value for name, value in median.items()},
        "ppo_collect_steps_per_s": ppo,
        "overhead_1proc": 1.0 - median["sb3_1proc"] / median["raw"],
        "speedup_subproc2": median["sb3_subproc2"] / median["raw"],
        "samples": rates,
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output/bench_rl.json", jobs=None, seed=None)
    parser.add_argument("--seconds", type=float, default=4.0, help="wall time per measurement")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    ids = list(lfd_envs.registered_ids())
    seconds, repeats = (0.5, 1) if args.quick else (args.seconds, args.repeats)
    if args.quick:
        ids = ["lfd/PandaPouring1D-v0", "lfd/PandaThrowing-v1"]
    results = {env_id: bench(env_id, seconds, repeats) for env_id in ids}
    payload = {"seconds": seconds, "repeats": repeats, "target_overhead": 0.30, "envs": results}
    write_json(Path(args.out), payload, quiet=True)
    header = ("env", "raw/s", "sb3 1p/s", "sb3 2p/s", "ppo/s", "overhead", "2p/raw")
    print(f"{header[0]:26s} " + " ".join(f"{h:>9s}" for h in header[1:]))
    for env_id, r in results.items():
        print(
            f"{env_id:26s} {r['raw_steps_per_s']:9.1f} {r['sb3_1proc_steps_per_s']:9.1f} "
            f"{r['sb3_subproc2_steps_per_s']:9.1f} {r['ppo_collect_steps_per_s']:9.1f} "
            f"{r['overhead_1proc']:9.1%} {r['speedup_subproc2']:9.2f}"
        )
    worst = max(r["overhead_1proc"] for r in results.values())
    print(f"worst SB3 overhead {worst:.1%} (target <= 30 %)")
    print(f"wrote {args.out}")
    return payload


if __name__ == "__main__":
    main()
