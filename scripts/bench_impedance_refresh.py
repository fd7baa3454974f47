"""What the impedance law's refresh costs: per call, and in fidelity per refresh period.

    python scripts/bench_impedance_refresh.py [--quick] [--periods 1 2 5 10 25]
    python scripts/bench_impedance_refresh.py --micro [--calls 2000] [--rounds 7]
    python scripts/bench_impedance_refresh.py --fidelity [--quick] [--periods 5 10 25]

The Cartesian impedance law runs in MuJoCo's C at every physics step, linearised about
the state of its last refresh (Jacobian, task-space inertia, damping, null-space
direction, and the set-point ramp), which happens every ``n`` steps
(``ControllerSettings.dynamics_period``).

* Default: for each ``n`` this runs the same wiping demonstration of the rhythmic teacher
  (seeded, 15 s of rhythm; ``--quick``: 5 s) and the same 6-s pour of a fixed tilt ramp
  (the tcp only: the ball count of a pour is chaotic), and reports, against a refresh at
  every step: the largest and RMS deviation of the recorded tcp, the ink left, and the
  wall time (real-time factor).
* ``--micro``: the wall time of one :meth:`ImpedanceActuators.refresh` (and of
  :meth:`ImpedanceDynamics.refresh` and the refresh's parts that keep their names) on the
  bare impedance Panda at seeded random states, best and median of ``--rounds`` rounds
  of ``--calls`` calls, in microseconds per call. It runs on whatever ``lfd_envs`` is
  imported: ``PYTHONPATH=<worktree of another commit>`` measures that commit, so that a
  before/after comes from interleaved runs of this one script.
* ``--fidelity``: for each ``n`` (applied to every task and to the controller figures:
  the tasks' own period when ``n`` is 0) the fidelity guards and the step time: the
  0.5 Hz, 5-cm circle's RMS tracking error (:func:`track_circle`, 2-ms steps), the 2-min
  wiping demonstration's erased share and mean contact force (the rhythmic dataset,
  seed 0), the liquid teacher's share of feasible contexts within 0.5 unit of its target
  per world (the contexts of ``scripts/liquid_oracle_report.py``; ``--quick``: its quick
  contexts and no wiping dataset), and the wall time per env step of
  ``lfd/PandaPouring1D-v1`` and ``lfd/PandaWiping-v0`` with seeded random actions
  (rounds interleaved over the periods).

One run, one machine.
"""

from __future__ import annotations

import contextlib
import dataclasses
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from _common import script_parser, write_json

import lfd_envs
from lfd_envs import execute
from lfd_envs.records import TCP_POSITION_COLUMNS, Trajectory

#: The envs whose step time ``--fidelity`` measures, with their own refresh period.
STEP_IDS = ("lfd/PandaPouring1D-v1", "lfd/PandaWiping-v0")


def _with_refresh(env: gym.Env[Any, Any], period: int) -> None:
    """Set the impedance refresh period of ``env``'s task and controller."""
    base = env.unwrapped
    settings = dataclasses.replace(base.task.controller_settings(), dynamics_period=period)
    base._settings = settings  # the settings the env's control loop reads


@contextlib.contextmanager
def refresh_every(period: int) -> Iterator[None]:
    """Every task's controller settings, and the controller figures', refreshed every ``period``.

    A measurement device: the pouring and wiping tasks' ``controller_settings`` and
    :data:`lfd_envs.control.performance.SETTINGS` are replaced for the block (envs made
    inside it, by whatever code makes them, use ``period``); 0 leaves them as they are.
    """
    from lfd_envs.control import performance
    from lfd_envs.domains.pouring.pitcher import PitcherTask
    from lfd_envs.domains.wiping.task import WipingTask

    if period == 0:
        yield
        return
    originals = {task: task.controller_settings for task in (PitcherTask, WipingTask)}
    figures = performance.SETTINGS

    def replaced(original: Any) -> Any:
        def settings(self: Any) -> Any:
            return dataclasses.replace(original(self), dynamics_period=period)

        return settings

    try:
        for task, original in originals.items():
            task.controller_settings = replaced(original)  # type: ignore[method-assign]
        performance.SETTINGS = dataclasses.replace(figures, dynamics_period=period)
        yield
    finally:
        for task, original in originals.items():
            task.controller_settings = original  # type: ignore[method-assign]
        performance.SETTINGS = figures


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


def _best_and_median(call: Any, calls: int, rounds: int) -> dict[str, float]:
    """Microseconds per call of ``call()``: best and median of ``rounds`` rounds."""
    per_call = []
    for _ in range(rounds):
        start = time.perf_counter()
        for _ in range(calls):
            call()
        per_call.append((time.perf_counter() - start) / calls * 1e6)
    return {"best_us": float(min(per_call)), "median_us": float(np.median(per_call))}


def _refresh_parts(physics: Any, law: Any, python: Any, gains: Any, rng: Any) -> dict[str, Any]:
    """The calls ``--micro`` times, at a seeded random state of ``physics`` (``mj_step1`` done)."""
    from lfd_envs.control import impedance
    from lfd_envs.robot import HOME_QPOS

    model, data, robot = physics.model, physics.data, physics.robot
    site = robot.tcp_site
    physics.set_arm_qpos(HOME_QPOS + rng.uniform(-0.4, 0.4, 7), rng.normal(0.0, 0.3, 7))
    mujoco.mj_step1(model, data)
    pos, quat = physics.tcp_pos(), physics.tcp_quat()
    start, end = (pos + 0.001, quat), (pos - 0.001, quat)
    twist, acc = rng.normal(0.0, 0.1, 6), rng.normal(0.0, 1.0, 3)
    law.refresh(site, gains, start, end, twist, acc, 0.02)
    jac, damping = np.array(law.jac), np.array(law.damping)
    full, minv = np.zeros((6, model.nv)), np.zeros((6, model.nv))
    full[:, robot.arm_dof] = jac
    mujoco.mj_solveM(model, data, minv, full)
    minv_jt = minv[:, robot.arm_dof].T.copy()
    error, scratch_quat, scratch_local = np.zeros(6), np.zeros(4), np.zeros(3)
    return {
        "ImpedanceActuators.refresh": lambda: law.refresh(
            site, gains, start, end, twist, acc, 0.02
        ),
        "ImpedanceDynamics.refresh": lambda: python.refresh(model, data, robot, site, gains),
        "_task_space_inertia": lambda: impedance._task_space_inertia(jac, minv_jt),
        "_null_direction": lambda: impedance._null_direction(jac),
        "_factor": lambda: impedance._factor(damping),
        "_pose_error": lambda: impedance._pose_error(
            data, site, start[0], start[1], error, scratch_quat, scratch_local
        ),
        "mj_jacSite + mj_solveM": lambda: (
            mujoco.mj_jacSite(model, data, full[:3], full[3:], site),
            mujoco.mj_solveM(model, data, minv, full),
        ),
        "mj_tendon + mj_transmission": lambda: (
            mujoco.mj_tendon(model, data),
            mujoco.mj_transmission(model, data),
        ),
    }


def micro(calls: int, rounds: int, seed: int) -> dict[str, dict[str, float]]:
    """The wall time of one refresh and of its parts, at 8 seeded random states.

    Each state is set (``mj_step1`` of it done), then every function is called ``calls``
    times per round at that state; the per-call times are averaged over the states.
    """
    from lfd_envs.control import impedance
    from lfd_envs.physics import Physics
    from lfd_envs.robot import build_panda_model

    physics = Physics(build_panda_model(impedance=True))
    rng = np.random.default_rng(seed)
    law = impedance.impedance_actuators(physics.model, physics.data)
    python = impedance.ImpedanceDynamics()
    gains = impedance.ImpedanceGains(stiffness=[1500.0, 1500.0, 1000.0, 120.0, 120.0, 5.0])
    totals: dict[str, list[dict[str, float]]] = {}
    for _ in range(8):
        for name, call in _refresh_parts(physics, law, python, gains, rng).items():
            call()  # first-call costs
            totals.setdefault(name, []).append(_best_and_median(call, calls, rounds))
    rows = {
        name: {key: float(np.mean([t[key] for t in times])) for key in times[0]}
        for name, times in totals.items()
    }
    print(f"{'per call (us), mean over 8 states':36s} {'best':>8s} {'median':>8s}")
    for name, row in rows.items():
        print(f"{name:36s} {row['best_us']:8.2f} {row['median_us']:8.2f}")
    return rows


def _liquid_share(dims: int, quick: bool) -> dict[str, Any]:
    """The liquid teacher's share of feasible contexts within 0.5 unit, one world."""
    from liquid_oracle_report import contexts

    env = gym.make(f"lfd/PandaPouring{dims}D-v1")
    costs, feasible = [], []
    for k, context in enumerate(contexts(dims, quick)):
        demo = env.unwrapped.oracle.demonstrate(context, np.random.default_rng(k))
        costs.append(demo.task_cost)
        feasible.append(demo.info["shortfall"] == 0)
    env.close()
    cost, ok = np.array(costs), np.array(feasible)
    return {
        "n": int(cost.size),
        "feasible": int(ok.sum()),
        "within_half_unit": float(np.mean(cost[ok] <= 0.5)),
        "cost_feasible_max": float(cost[ok].max()),
    }


def _step_times(periods: list[int], steps: int, rounds: int, seed: int) -> dict[str, Any]:
    """Wall time (us) per env step of :data:`STEP_IDS` per period, rounds interleaved."""
    envs: dict[tuple[str, int], gym.Env[Any, Any]] = {}
    actions: dict[str, np.ndarray] = {}
    for env_id in STEP_IDS:
        for period in periods:
            with refresh_every(period):
                envs[env_id, period] = gym.make(env_id)
        space = envs[env_id, periods[0]].action_space
        rng = np.random.default_rng(seed)
        actions[env_id] = rng.uniform(space.low, space.high, (steps, *space.shape)).astype(
            space.dtype
        )
    times: dict[tuple[str, int], list[float]] = {key: [] for key in envs}
    for _ in range(rounds):
        for (env_id, period), env in envs.items():
            env.reset(seed=seed)
            start = time.perf_counter()
            for action in actions[env_id]:
                _, _, terminated, truncated, _ = env.step(action)
                if terminated or truncated:
                    env.reset(seed=seed)
            times[env_id, period].append((time.perf_counter() - start) / steps * 1e6)
    for env in envs.values():
        env.close()
    return {
        env_id: {
            str(period): {
                "best_us": float(min(times[env_id, period])),
                "median_us": float(np.median(times[env_id, period])),
                "dynamics_period": envs[env_id, period].unwrapped._settings.dynamics_period,
            }
            for period in periods
        }
        for env_id in STEP_IDS
    }


def fidelity(periods: list[int], quick: bool, seed: int) -> dict[str, Any]:
    """The fidelity guards and the step time with the refresh every ``n`` of ``periods``."""
    from lfd_envs.control.performance import track_circle
    from lfd_envs.domains.wiping.dataset import make_rhythmic_dataset

    rows: dict[str, Any] = {}
    for period in periods:
        with refresh_every(period):
            row: dict[str, Any] = {"circle_rms_mm": 1e3 * track_circle("impedance").rms_error}
            if not quick:
                dataset = make_rhythmic_dataset("wiping", seed=0)
                row["wiping_erased"] = 1.0 - dataset.metadata["task_cost"]
                row["wiping_mean_force_N"] = dataset.metadata["outcome"]["mean_contact_force"]
            row["liquid"] = {f"{d}d": _liquid_share(d, quick) for d in (1, 2, 3)}
        rows[str(period)] = row
        shares = " ".join(
            f"{name} {100 * r['within_half_unit']:.0f} %" for name, r in row["liquid"].items()
        )
        erased = f"{100 * row['wiping_erased']:.2f} %" if "wiping_erased" in row else "-"
        print(
            f"refresh {period or 'own':>4}: circle RMS {row['circle_rms_mm']:.3f} mm, "
            f"wiping erased {erased}, liquid within 0.5 unit: {shares}"
        )
    steps = _step_times(periods, 100 if quick else 400, 3 if quick else 5, seed)
    for env_id, by_period in steps.items():
        for row in by_period.values():
            print(
                f"{env_id:24s} refresh every {row['dynamics_period']:3d} steps: "
                f"{row['best_us']:8.1f} us/step (median {row['median_us']:.1f})"
            )
    return {"periods": rows, "step_us": steps}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__, out="lfd-output/bench_impedance_refresh.json", quick="5 s of wiping", jobs=None
    )
    parser.add_argument("--periods", type=int, nargs="+", default=None)
    parser.add_argument("--micro", action="store_true", help="time one refresh per call")
    parser.add_argument("--calls", type=int, default=2000, help="--micro: calls per round")
    parser.add_argument("--rounds", type=int, default=7, help="--micro: rounds")
    parser.add_argument("--fidelity", action="store_true", help="the guards per period")
    args = parser.parse_args(argv)
    versions = {"lfd_envs": lfd_envs.__version__, "lfd_envs_path": str(Path(lfd_envs.__file__))}
    if args.micro:
        rows = micro(args.calls, args.rounds, args.seed)
        return write_json(Path(args.out), {"micro": rows, "versions": versions})
    if args.fidelity:
        periods = args.periods or [0, 10, 25]
        measured = fidelity(periods, args.quick, args.seed)
        return write_json(Path(args.out), {"quick": args.quick, **measured, "versions": versions})
    periods = sorted(set(args.periods or [1, 2, 5, 10, 25]) | {1})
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
    results["versions"] = versions
    return write_json(Path(args.out), results)


if __name__ == "__main__":
    main()
