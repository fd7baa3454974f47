"""The calls of one env step, each timed alone: where the Python of a step goes.

    python scripts/bench_step_calls.py [--ids lfd/PandaThrowing-v1 ...] [--warmup 500]

For each id, the env is stepped ``--warmup`` times with small seeded random actions (for
throwing, past the release), then each part of the step is called ``--calls`` times on
that state and timed with the thread's CPU clock (``time.thread_time``: other processes
on a shared machine do not inflate it; the best of three rounds). The parts: the action's
reference (validation and the task's part apart), the observation, the reward, the task's
``after_period``, the stability check, the final kinematics, ``finish_period``; for the
pitcher worlds the segment reference, its evaluation at the period's steps and the
impedance refresh, with the LAPACK and MuJoCo calls of a refresh timed alone (the floor of
a refresh in Python); for throwing the servo segment, its feed-forward and the can's rest
test. Writes ``<out>`` (JSON, microseconds per call). Some parts change the task's state
(the reward's previous distance, the command): the numbers are costs, not an episode.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from _common import script_parser, write_json
from scipy.linalg import lapack

import lfd_envs  # noqa: F401 (registers the ids)
from lfd_envs.control import impedance
from lfd_envs.control.joint import ServoSchedule, feedforward_of
from lfd_envs.control.tracking import TrackingOutcome

IDS = ("lfd/PandaThrowing-v1", "lfd/PandaPouring2D-v1")


def timed(call: Callable[[], Any], n: int) -> float:
    """Best of three rounds of ``n`` calls: thread CPU microseconds per call."""
    best = np.inf
    for _ in range(3):
        start = time.thread_time()
        for _ in range(n):
            call()
        best = min(best, (time.thread_time() - start) / n)
    return float(best * 1e6)


def parts(env_id: str, warmup: int, n: int, seed: int) -> dict[str, float]:
    """Microseconds per call of every part of ``env_id``'s step (module docstring)."""
    env = gym.make(env_id).unwrapped
    env.reset(seed=seed)
    env.action_space.seed(seed)
    action = 0.1 * env.action_space.sample()
    for _ in range(warmup):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    physics, task, model, data = env.physics, env.task, env.model, env.data
    t0 = physics.time
    out = {
        "action_reference": timed(lambda: env.action_reference(action), n),
        "task_action_reference": timed(
            lambda: task.action_reference(
                physics, action.astype(float), None, t0, t0 + task.control_dt
            ),
            n,
        ),
        "observation": timed(env._observation, n),
        "task_observation": timed(lambda: task.get_observation(physics), n),
        "reward": timed(lambda: task.get_reward(physics), n),
        "after_period": timed(lambda: task.after_period(physics), n),
        "stability_check": timed(physics.unstable_reason, n),
        "kinematics": timed(
            lambda: (mujoco.mj_kinematics(model, data), mujoco.mj_comPos(model, data)), n
        ),
    }
    outcome = TrackingOutcome(None, env.n_substeps, 0.1)

    def finish() -> None:
        env._episode_over = False
        env.finish_period(outcome)

    out["finish_period"] = timed(finish, n)
    if "Throwing" in env_id:
        from lfd_envs.domains.throwing.task import rest_since_after

        command = task._command
        out["servo_segment"] = timed(
            lambda: ServoSchedule.segment(physics, command, command + 1e-3, t0, t0 + 0.004, 2), n
        )
        feedforward = feedforward_of(physics)
        out["feedforward"] = timed(lambda: feedforward(command, command, np.zeros(7)), n)
        velocity, height = physics.can_velocity()[None], physics.can_state_position()[2:3]
        since = np.array([task._rest_since])
        out["rest_test_arrays"] = timed(
            lambda: rest_since_after(since, physics.time, velocity, height), n
        )
    if "Pouring" in env_id:
        command = task._command
        out["segment_reference"] = timed(
            lambda: task.segment_reference(physics, command, command + 1e-3, t0, t0 + 0.04), n
        )
        reference = task.segment_reference(physics, command, command + 1e-3, t0, t0 + 0.04)
        times = t0 + physics.timestep * np.arange(env.n_substeps + 1)
        out["reference_at_period_steps"] = timed(lambda: reference(times), n)
        law = impedance.impedance_actuators(model, data)
        sp = reference(times)
        gains = env._settings.impedance
        twist = np.hstack([sp.velocity, sp.angvel])
        end, middle = env.n_substeps, env.n_substeps // 2
        out["impedance_refresh"] = timed(
            lambda: law.refresh(
                physics.robot.tcp_site,
                gains,
                (sp.position[0], sp.quat[0]),
                (sp.position[end], sp.quat[end]),
                twist[middle],
                sp.acceleration[middle],
                env.n_substeps * physics.timestep,
            ),
            n,
        )
        out.update(refresh_floor(model, data, physics.robot.tcp_site, n))
    env.close()
    return out


def refresh_floor(model: Any, data: Any, site: int, n: int) -> dict[str, float]:
    """The compiled calls of one impedance refresh, each timed alone (microseconds)."""
    rng = np.random.default_rng(0)
    square = rng.normal(size=(6, 6))
    spd = square @ square.T + 6 * np.eye(6)
    jacobian = rng.normal(size=(6, 7))
    position, rotation = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    full, solved = np.zeros((6, model.nv)), np.zeros((6, model.nv))
    floor = {
        "floor_mj_jacSite": timed(
            lambda: mujoco.mj_jacSite(model, data, position, rotation, site), n
        ),
        "floor_mj_solveM": timed(lambda: mujoco.mj_solveM(model, data, solved, full), n),
        "floor_dsyevd": timed(lambda: lapack.dsyevd(spd), n),
        "floor_qr": timed(
            lambda: lapack.dorgqr(np.zeros((7, 7), order="F"), lapack.dgeqrf(jacobian.T)[1]), n
        ),
        "floor_dpotrf": timed(lambda: lapack.dpotrf(spd, lower=1, clean=1), n),
        "floor_tendon_transmission": timed(
            lambda: (mujoco.mj_tendon(model, data), mujoco.mj_transmission(model, data)), n
        ),
        "floor_six_6x6_products": timed(lambda: [np.dot(spd, spd) for _ in range(6)], n),
    }
    floor["floor_total"] = float(sum(floor.values()))
    return floor


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__,
        out="lfd-output/bench_step_calls.json",
        quick="50 warm-up steps and 50 calls (a test of the script)",
        jobs=None,
    )
    parser.add_argument("--ids", nargs="+", default=list(IDS), help="env ids")
    parser.add_argument("--warmup", type=int, default=500, help="steps before timing")
    parser.add_argument("--calls", type=int, default=3000, help="calls per part and round")
    args = parser.parse_args(argv)
    warmup, calls = (50, 50) if args.quick else (args.warmup, args.calls)
    report = {env_id: parts(env_id, warmup, calls, args.seed) for env_id in args.ids}
    for env_id, found in report.items():
        print(env_id)
        for name, value in found.items():
            print(f"  {name:28s} {value:8.2f} us")
    return write_json(Path(args.out), report)


if __name__ == "__main__":
    main()
