"""Where an env's ``step`` and ``reset`` spend their time: a per-call breakdown of every id.

For each registered id (or the ones named), steps the env with seeded random actions
(``--steps`` of them, resetting at each episode's end) and resets it ``--resets`` times,
each under ``cProfile``, and writes the functions that take the most time of their own
(``tottime``), in microseconds per env step (or per reset), with their share of the
total, into ``<out>/profile_step.json`` and ``<out>/profile_step.md``. The profiler
inflates Python's share; the wall time per call without it is measured apart and
printed beside.

    python scripts/profile_step.py [--ids lfd/PandaThrowing-v1 ...] [--steps 2000]
"""

from __future__ import annotations

import cProfile
import pstats
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import lfd_envs

try:
    from scripts._common import output_dir, script_parser, write_json
except ModuleNotFoundError:  # run as a file: python scripts/profile_step.py
    from _common import output_dir, script_parser, write_json  # type: ignore[no-redef]


def _steps(env: gym.Env[Any, Any], actions: np.ndarray, seed: int) -> int:
    resets = 0
    for action in actions:
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset(seed=seed + resets)
            resets += 1
    return resets


def _top(stats: pstats.Stats, calls: int, n: int) -> list[dict[str, Any]]:
    """The ``n`` functions of most own time, in microseconds per call of the profiled loop."""
    rows = []
    total = sum(entry[2] for entry in stats.stats.values())  # type: ignore[attr-defined]
    for (path, line, name), entry in stats.stats.items():  # type: ignore[attr-defined]
        calls_of, _, own, cumulative = entry[0], entry[1], entry[2], entry[3]
        # Built-ins have no file ("~"): their name says what they are.
        where = name if path == "~" else f"{_short(path)}:{line}({name})"
        rows.append(
            {
                "function": where,
                "calls_per_call": calls_of / calls,
                "own_us": own / calls * 1e6,
                "cumulative_us": cumulative / calls * 1e6,
                "share": own / total if total else 0.0,
            }
        )
    rows.sort(key=lambda row: -row["own_us"])
    return rows[:n]


def _short(path: str) -> str:
    parts = Path(path).parts
    for root in ("lfd_envs", "lfd_agents", "gymnasium", "numpy", "mujoco"):
        if root in parts:
            return "/".join(parts[parts.index(root) :])
    return Path(path).name


def profile(env_id: str, steps: int, resets: int, seed: int, top: int) -> dict[str, Any]:
    """The breakdown of ``steps`` steps and ``resets`` resets of ``env_id``."""
    env = gym.make(env_id)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    space = env.action_space
    actions = rng.uniform(space.low, space.high, size=(steps, *space.shape)).astype(space.dtype)
    _steps(env, actions[: min(50, steps)], seed)  # warm up (caches, first-call costs)
    env.reset(seed=seed)
    start = time.perf_counter()
    _steps(env, actions, seed)
    wall_step = (time.perf_counter() - start) / steps
    env.reset(seed=seed)
    profiler = cProfile.Profile()
    profiler.enable()
    episode_resets = _steps(env, actions, seed)
    profiler.disable()
    step_rows = _top(pstats.Stats(profiler), steps, top)
    start = time.perf_counter()
    for k in range(resets):
        env.reset(seed=seed + k)
    wall_reset = (time.perf_counter() - start) / resets
    profiler = cProfile.Profile()
    profiler.enable()
    for k in range(resets):
        env.reset(seed=seed + k)
    profiler.disable()
    reset_rows = _top(pstats.Stats(profiler), resets, top)
    env.close()
    return {
        "id": env_id,
        "steps": steps,
        "episode_resets_in_steps": episode_resets,
        "step_wall_us": wall_step * 1e6,
        "reset_wall_us": wall_reset * 1e6,
        "step": step_rows,
        "reset": reset_rows,
    }


def _markdown(results: list[dict[str, Any]]) -> str:
    lines = []
    for result in results:
        lines.append(
            f"## {result['id']}: step {result['step_wall_us']:.0f} µs, reset "
            f"{result['reset_wall_us']:.0f} µs (wall, unprofiled)"
        )
        for kind in ("step", "reset"):
            lines += [
                "",
                f"| {kind}: function | calls per {kind} | own µs | cumulative µs | share |",
                "|---|---|---|---|---|",
            ]
            for row in result[kind]:
                lines.append(
                    f"| `{row['function']}` | {row['calls_per_call']:.2f} | {row['own_us']:.1f} "
                    f"| {row['cumulative_us']:.1f} | {100 * row['share']:.1f} % |"
                )
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__, out="lfd-output", quick="20 steps and 2 resets per id", jobs=None
    )
    parser.add_argument("--ids", nargs="+", default=None, help="env ids (default: every id)")
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--resets", type=int, default=20)
    parser.add_argument("--top", type=int, default=15, help="functions listed per table")
    args = parser.parse_args(argv)
    ids = args.ids or list(lfd_envs.registered_ids())
    steps, resets = (20, 2) if args.quick else (args.steps, args.resets)
    results = [profile(env_id, steps, resets, args.seed, args.top) for env_id in ids]
    out = output_dir(args.out)
    (out / "profile_step.md").write_text(_markdown(results))
    for result in results:
        print(
            f"{result['id']}: step {result['step_wall_us']:.0f} µs, reset "
            f"{result['reset_wall_us']:.0f} µs; most own time: {result['step'][0]['function']}"
        )
    return write_json(out / "profile_step.json", {"results": results})


if __name__ == "__main__":
    main()
