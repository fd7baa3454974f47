"""Speed of the environments against MuJoCo's raw step rate and against panda-gym.

    lfd bench [--seconds 2] [--rounds 3] [--quick] [--out FILE]
    lfd bench --controllers [--out FILE]        the controllers' tracking instead
    python -m lfd_envs.benchmark ...            (the same)

Everything is measured in one run, in interleaved blocks: every subject runs for
``--seconds`` per round and the rounds cycle through the subjects, so that the load of a
shared machine falls on all of them alike. Printed and written:

* per registered id, and for Gymnasium's own ``Pusher-v5`` and ``Ant-v5`` as anchors
  (``gymnasium[mujoco]``, in the ``bench`` and ``dev`` extras): env steps per second with
  random actions (controller, task hooks and observations included), the real-time
  factor (simulated seconds per wall-clock second), the raw ``mj_step`` rate of the same
  model (zero controls, from the reset state), the ratio ``env steps/s x physics steps
  per env step / raw rate`` and the Python overhead per env step, ``1 / env rate -
  physics steps per env step / raw rate``, also as a multiple of ``Pusher-v5``'s;
* when ``panda_gym`` is importable (the ``bench`` extra): ``PandaReach-v3`` and
  ``PandaPush-v3`` steps per second and real-time factor (0.04 s per step), and our
  real-time factor over theirs;
* the time of one 25-goal throwing evaluation (the 5 x 5 grid of the goal space, the
  oracle's placing movement or its drag-free ballistic throw at every goal) by
  ``evaluate_movements`` sequentially and, where it takes ``n_threads``, threaded, with the
  largest difference between the two sets of costs;
* the real-time factor of a 7-s ``lfd/PandaPouring1D-v0`` episode with a full pitcher.

The module uses only the public API (``gym.make``, ``lfd_envs.execute``,
``evaluate_movements``, the throwing oracle's movement builders) and the standard
library's ``json``, so that the same file measures an older commit of the package
(``PYTHONPATH=<checkout> python <this file>``, run from outside the repository).
"""

from __future__ import annotations

import argparse
import inspect
import json
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np

import lfd_envs
from lfd_envs import execute
from lfd_envs.control import performance
from lfd_envs.execution import evaluate_movements
from lfd_envs.records import Trajectory

PANDA_GYM_IDS = ("PandaReach-v3", "PandaPush-v3")
#: Gymnasium's own MuJoCo envs, the anchors of the overhead per step.
GYMNASIUM_IDS = ("Pusher-v5", "Ant-v5")
#: Simulated seconds per panda-gym step (timestep 0.002 s x 20 substeps).
PANDA_GYM_DT = 0.04

Block = Callable[[float], tuple[int, float]]


def random_action_block(env: gym.Env[Any, Any], seed: int = 0) -> Block:
    """A block runner of random actions on ``env`` (reset when an episode ends).

    The actions are drawn before the clock starts (256 of them, cycled), for every env
    alike: the rate is the env's, not that of ``Box.sample``.
    """
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(256)]

    def block(seconds: float) -> tuple[int, float]:
        steps, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            _, _, terminated, truncated, _ = env.step(actions[steps % 256])
            steps += 1
            if terminated or truncated:
                env.reset()
        return steps, time.perf_counter() - start

    return block


def env_block(env_id: str, seed: int = 0) -> tuple[Block, dict[str, float]]:
    """A block runner of random actions on ``env_id``: (steps, simulated s) per call."""
    if env_id in PANDA_GYM_IDS:
        import panda_gym  # noqa: F401 (registers the ids)

        env = gym.make(env_id)
        dt, substeps = PANDA_GYM_DT, 20
    elif env_id in GYMNASIUM_IDS:
        env = gym.make(env_id)
        dt, substeps = float(env.unwrapped.dt), int(env.unwrapped.frame_skip)  # type: ignore[attr-defined]
    else:
        env = gym.make(env_id)
        base: Any = env.unwrapped
        dt, substeps = float(base.task.control_dt), int(base.n_substeps)
    block = random_action_block(env, seed)
    return block, {"control_dt_s": dt, "physics_steps_per_env_step": substeps}


def raw_block(env_id: str) -> Block:
    """A block runner of ``mj_step`` with zero controls on the env's model, from its reset."""
    env = gym.make(env_id)
    base: Any = env.unwrapped
    env.reset(seed=0)
    model = base.model
    data = mujoco.MjData(model)
    start_state = np.empty(mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_INTEGRATION))
    mujoco.mj_getState(model, base.data, start_state, mujoco.mjtState.mjSTATE_INTEGRATION)

    def block(seconds: float) -> tuple[int, float]:
        steps, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds:
            mujoco.mj_setState(model, data, start_state, mujoco.mjtState.mjSTATE_INTEGRATION)
            data.ctrl[:] = 0.0
            for _ in range(200):
                mujoco.mj_step(model, data)
            steps += 200
        return steps, time.perf_counter() - start

    return block


def interleaved(blocks: dict[str, Block], seconds: float, rounds: int) -> dict[str, float]:
    """Steps per second of every block runner, measured in ``rounds`` interleaved rounds."""
    totals = {name: [0, 0.0] for name in blocks}
    for _ in range(rounds):
        for name, block in blocks.items():
            steps, wall = block(seconds)
            totals[name][0] += steps
            totals[name][1] += wall
    return {name: steps / wall for name, (steps, wall) in totals.items()}


def throwing_evaluation(quick: bool) -> dict[str, Any]:
    """Wall time of the 25-goal evaluation, sequential and threaded where available."""
    env = gym.make("lfd/PandaThrowing-v1")
    base: Any = env.unwrapped
    oracle = base.oracle
    space = base.context_space
    side = 3 if quick else 5
    axes = [np.linspace(lo, hi, side) for lo, hi in zip(space.low, space.high, strict=True)]
    goals = np.column_stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")])
    if not hasattr(oracle, "first_movement"):  # a checkout older than the method
        return {"goals": len(goals), "skipped": "the throwing oracle has no first_movement"}
    movements = {tuple(goal): oracle.first_movement(goal) for goal in goals}

    def movement_at(goal: np.ndarray) -> Trajectory:
        return movements[tuple(np.asarray(goal, dtype=np.float64))]

    parameters = inspect.signature(evaluate_movements).parameters
    threaded = "n_threads" in parameters
    out: dict[str, Any] = {"goals": len(goals), "threaded_available": threaded}
    start = time.perf_counter()
    kwargs = {"rollout": False} if "rollout" in parameters else {}
    sequential = evaluate_movements(env, movement_at, goals, **kwargs)
    out["sequential_s"] = time.perf_counter() - start
    out["mean_cost_m"] = float(np.mean(sequential))
    if threaded:
        start = time.perf_counter()
        parallel = evaluate_movements(env, movement_at, goals, n_threads=2)
        out["threaded_s"] = time.perf_counter() - start
        out["threaded_speedup"] = out["sequential_s"] / out["threaded_s"]
        out["max_cost_difference_m"] = float(np.max(np.abs(parallel - sequential)))
    env.close()
    return out


def pouring_episode(version: int = 0) -> dict[str, float]:
    """Real-time factor of a 7-s pour (a tilt ramp) with a full pitcher on v0 or v1."""
    env = gym.make(f"lfd/PandaPouring1D-v{version}")
    time_axis = np.arange(0.0, 6.0 + 1e-9, 0.04)
    tilt = np.interp(time_axis, [0.0, 5.0, 6.0], [0.0, 2.4, 2.4])[:, None]
    movement = Trajectory(time_axis, tilt, ("tilt",))
    execute(env, movement, context=[1.0])  # the first reset settles the balls: not timed
    start = time.perf_counter()
    rollout = execute(env, movement, context=[1.0])
    wall = time.perf_counter() - start
    simulated = float(rollout.trajectory.time[-1])
    env.close()
    return {"simulated_s": simulated, "wall_s": wall, "real_time_factor": simulated / wall}


def _plain(value: Any) -> Any:
    """JSON for numpy scalars (``json.dumps`` default)."""
    return value.item() if hasattr(value, "item") else str(value)


def main(
    argv: list[str] | None = None,
    *,
    parser_class: type[argparse.ArgumentParser] = argparse.ArgumentParser,
) -> dict[str, Any]:
    """Run the benchmark with command-line ``argv``; print the table, write the JSON.

    ``parser_class``: the argument parser's class (``lfd`` passes its own, whose errors
    are one line).
    """
    parser = parser_class(
        prog="lfd bench",
        description=(__doc__ or "").strip().splitlines()[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--out", default="lfd-output/bench_envs.json", help="output file")
    parser.add_argument("--quick", action="store_true", help="1 round of 1 s, a 3 x 3 grid")
    parser.add_argument("--seed", type=int, default=0, help="reset seed")
    parser.add_argument("--seconds", type=float, default=2.0, help="wall time per block")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds")
    parser.add_argument(
        "--controllers",
        action="store_true",
        help="instead: the controllers' circle tracking and step responses "
        "(lfd_envs.control.performance), written to --out",
    )
    args = parser.parse_args(argv)
    if args.controllers:
        figures: dict[str, Any] = performance.main([])
        target = Path(args.out)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(json.dumps(figures, indent=2, default=_plain))
        print(f"wrote {target}")
        return figures
    seconds, rounds = (1.0, 1) if args.quick else (args.seconds, args.rounds)
    ids = list(lfd_envs.registered_ids())
    try:
        for env_id in GYMNASIUM_IDS:
            gym.make(env_id).close()
        ids += list(GYMNASIUM_IDS)
    except (ImportError, gym.error.DependencyNotInstalled) as error:
        print(f"Gymnasium's MuJoCo envs are unavailable ({error}): no Pusher-v5 anchor")
    try:
        import panda_gym  # noqa: F401

        ids += list(PANDA_GYM_IDS)
    except ImportError:
        print("panda_gym is not installed (pip install -e '.[bench]'): no panda-gym comparison")
    blocks: dict[str, Block] = {}
    settings: dict[str, dict[str, float]] = {}
    for env_id in ids:
        blocks[env_id], settings[env_id] = env_block(env_id, args.seed)
        if env_id not in PANDA_GYM_IDS:
            blocks[f"raw {env_id}"] = raw_block(env_id)
    rates = interleaved(blocks, seconds, rounds)
    envs: dict[str, Any] = {}
    for env_id in ids:
        rate, info = rates[env_id], settings[env_id]
        row = {"env_steps_per_s": rate, **info, "real_time_factor": rate * info["control_dt_s"]}
        if env_id not in PANDA_GYM_IDS:
            raw = rates[f"raw {env_id}"]
            row["raw_mj_step_per_s"] = raw
            row["env_over_raw"] = rate * info["physics_steps_per_env_step"] / raw
            physics_s = info["physics_steps_per_env_step"] / raw
            row["overhead_per_step_us"] = 1e6 * (1.0 / rate - physics_s)
        envs[env_id] = row
    pusher = envs.get("Pusher-v5")
    if pusher is not None:
        for row in envs.values():
            if "overhead_per_step_us" in row:
                row["overhead_over_pusher"] = (
                    row["overhead_per_step_us"] / pusher["overhead_per_step_us"]
                )
    results: dict[str, Any] = {"seconds": seconds, "rounds": rounds, "envs": envs}
    reach = envs.get("PandaReach-v3")
    if reach is not None:
        results["real_time_factor_over_panda_reach"] = {
            env_id: row["real_time_factor"] / reach["real_time_factor"]
            for env_id, row in envs.items()
            if env_id.startswith("lfd/")
        }
    results["throwing_evaluation"] = throwing_evaluation(args.quick)
    results["pouring_v0_full_pitcher"] = pouring_episode()
    if "lfd/PandaPouring1D-v1" in gym.registry:  # the liquid world (not in older checkouts)
        results["pouring_v1_full_pitcher"] = pouring_episode(1)
    results["versions"] = {"numpy": np.__version__, "mujoco": mujoco.__version__}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2, default=_plain))
    print(f"wrote {out}")

    header = ("env", "steps/s", "RTF", "raw/s", "env/raw", "over µs", "/Pusher", "RTF/reach")
    print(f"{header[0]:26s} " + " ".join(f"{h:>9s}" for h in header[1:]))
    over = results.get("real_time_factor_over_panda_reach", {})
    nan = float("nan")
    for env_id, row in envs.items():
        print(
            f"{env_id:26s} {row['env_steps_per_s']:9.1f} {row['real_time_factor']:9.2f} "
            f"{row.get('raw_mj_step_per_s', nan):9.0f} {row.get('env_over_raw', nan):9.3f} "
            f"{row.get('overhead_per_step_us', nan):9.1f} "
            f"{row.get('overhead_over_pusher', nan):9.2f} {over.get(env_id, nan):9.2f}"
        )
    evaluation = results["throwing_evaluation"]
    if "skipped" in evaluation:
        print(f"throwing evaluation skipped: {evaluation['skipped']}")
    else:
        line = (
            f"{evaluation['goals']}-goal throwing evaluation: "
            f"sequential {evaluation['sequential_s']:.2f} s"
        )
        if evaluation["threaded_available"]:
            line += (
                f", threaded {evaluation['threaded_s']:.2f} s "
                f"(x{evaluation['threaded_speedup']:.1f}, largest cost difference "
                f"{evaluation['max_cost_difference_m']:.2e} m)"
            )
        print(line)
    pour = results["pouring_v0_full_pitcher"]
    print(f"pouring v0, full pitcher, 7-s episode: real-time factor {pour['real_time_factor']:.2f}")
    if "pouring_v1_full_pitcher" in results:
        pour = results["pouring_v1_full_pitcher"]
        print(
            f"pouring v1 (liquid), full pitcher, 7-s episode: real-time factor "
            f"{pour['real_time_factor']:.2f}"
        )
    return results


if __name__ == "__main__":
    main()
