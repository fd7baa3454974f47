"""How well the controllers track: circle tracking and step responses on the bare Panda.

``python -m lfd_envs.control.performance`` (or ``lfd bench --controllers``)
builds the Panda, tracks a 0.5 Hz circle of 5 cm radius with the Cartesian impedance
controller and with the joint PD controller, applies step targets to both, checks the
model's flange against the DH kinematics, and prints the errors.
"""

from __future__ import annotations

import argparse
import json
from typing import Literal, NamedTuple

import mujoco
import numpy as np
from numpy.typing import NDArray

from lfd_envs.control.ik import solve_ik
from lfd_envs.control.joint import DEFAULT_JOINT_DAMPING, DEFAULT_JOINT_STIFFNESS
from lfd_envs.control.reference import Reference, hold
from lfd_envs.control.tracking import ControllerSettings, track
from lfd_envs.physics import Physics
from lfd_envs.records import JOINT_COLUMNS, TCP_POSITION_COLUMNS, TCP_QUAT_COLUMNS, Trajectory
from lfd_envs.robot import HOME_QPOS, JOINT_LIMITS, build_panda_model, straight_down_quat
from lfd_envs.robot.kinematics import flange_pose
from lfd_envs.rotations import quat_error

Controller = Literal["impedance", "joint"]
#: Physics steps between set-point updates of the joint servos (4 ms at the default 2 ms
#: step, about the throwing world's 240 Hz movement rate).
JOINT_UPDATE = 2
#: Physics steps between refreshes of the impedance law (10 ms at the default 2 ms step):
#: what the wiping and pouring worlds use.
IMPEDANCE_REFRESH = 5
#: The controllers' settings of the figures: defaults, the servos updated every
#: JOINT_UPDATE steps, the impedance law refreshed every IMPEDANCE_REFRESH steps.
SETTINGS = ControllerSettings(joint_update=JOINT_UPDATE, dynamics_period=IMPEDANCE_REFRESH)

#: Start pose of the demos: the home posture.
START_QPOS = HOME_QPOS


class CircleResult(NamedTuple):
    """Tcp error (m) against the analytic circle, at every physics step."""

    rms_error: float
    max_error: float
    duration: float


class StepResult(NamedTuple):
    """Errors after a step target: final values and when they settled for good."""

    position_error: float
    orientation_error: float
    joint_error: float
    settling_time: float


def _home_physics(controller: Controller = "impedance") -> Physics:
    """The bare Panda at home: the impedance actuators, or the servos for joint PD."""
    gains = None
    if controller == "joint":
        gains = (DEFAULT_JOINT_STIFFNESS, DEFAULT_JOINT_DAMPING)
    physics = Physics(build_panda_model(joint_gains=gains, impedance=gains is None))
    physics.set_arm_qpos(START_QPOS)
    physics.set_gripper(0.0)
    if controller == "joint":
        physics.data.ctrl[physics.robot.arm_actuators] = START_QPOS
    physics.reset_warnings()
    return physics


def circle_path(
    center: NDArray[np.float64], radius: float, frequency: float, time: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Points of a horizontal circle that starts at ``center + (radius, 0, 0)``, shape (n, 3)."""
    phase = 2 * np.pi * frequency * time
    return center + radius * np.column_stack([np.cos(phase), np.sin(phase), np.zeros_like(phase)])


def track_circle(
    controller: Controller = "impedance",
    *,
    radius: float = 0.05,
    frequency: float = 0.5,
    periods: float = 2.0,
    sample_rate: float = 100.0,
) -> CircleResult:
    """Track a horizontal circle with the tool pointing down; error against the exact circle.

    The robot starts at rest on the circle; the reference is the circle sampled at
    ``sample_rate`` (task space, or joint space through IK at every sample) and
    splined by :class:`~lfd_envs.control.reference.Reference`. The error is measured at every
    physics step against the analytic circle, start-up transient included.
    """
    physics = _home_physics(controller)
    quat = straight_down_quat()
    start = physics.tcp_pos()
    center = start - np.array([radius, 0.0, 0.0])
    duration = periods / frequency
    time = np.arange(0.0, duration + 0.5 / sample_rate, 1.0 / sample_rate)
    path = circle_path(center, radius, frequency, time)
    if controller == "impedance":
        values = np.hstack([path, np.tile(quat, (time.size, 1))])
        reference = Reference(Trajectory(time, values, TCP_POSITION_COLUMNS + TCP_QUAT_COLUMNS))
    elif controller == "joint":
        joints = []
        guess = START_QPOS
        for point in path:
            solution = solve_ik(physics.model, point, quat, q_init=guess)
            if not solution.success:
                raise RuntimeError(f"IK failed on the circle at {point}")
            joints.append(solution.qpos)
            guess = solution.qpos
        reference = Reference(Trajectory(time, np.array(joints), JOINT_COLUMNS))
    else:
        raise ValueError(f"controller must be 'impedance' or 'joint', found {controller!r}")

    errors: list[float] = []

    def measure(p: Physics) -> None:
        # After mj_step2 the kinematics lag one step; compare with the circle at the
        # time of the state they describe.
        target = circle_path(center, radius, frequency, np.array([p.time - p.timestep]))[0]
        errors.append(float(np.linalg.norm(p.data.site_xpos[p.robot.tcp_site] - target)))

    n_steps = int(round(duration / physics.timestep))
    outcome = track(physics, reference, n_steps, settings=SETTINGS, on_substep=measure)
    if outcome.unstable_reason is not None:
        raise RuntimeError(f"simulation unstable: {outcome.unstable_reason}")
    error = np.array(errors)
    return CircleResult(float(np.sqrt(np.mean(error**2))), float(error.max()), duration)


def step_response(
    controller: Controller = "impedance",
    *,
    offset: tuple[float, float, float] = (0.05, -0.05, 0.05),
    yaw: float = 0.3,
    duration: float = 2.0,
    position_tolerance: float = 0.002,
    angle_tolerance: float = 0.02,
) -> StepResult:
    """Jump the set-point from the home pose to a pose offset by ``offset`` (m) and ``yaw`` (rad).

    The joint controller receives the IK solution of the same pose. Returns the
    errors after ``duration`` seconds and the time after which the tcp stayed within
    ``position_tolerance`` and ``angle_tolerance`` (joint controller: every joint
    within ``angle_tolerance`` too); ``inf`` if it never settled.
    """
    physics = _home_physics(controller)
    target = physics.tcp_pos() + np.asarray(offset)
    quat = straight_down_quat(yaw)
    target_q = solve_ik(physics.model, target, quat).qpos
    if controller == "impedance":
        reference = hold("task", target, quat=quat)
    elif controller == "joint":
        reference = hold("joint", target_q)
    else:
        raise ValueError(f"controller must be 'impedance' or 'joint', found {controller!r}")

    inside: list[bool] = []

    def measure(p: Physics) -> None:
        mujoco.mj_kinematics(p.model, p.data)
        pos = float(np.linalg.norm(p.data.site_xpos[p.robot.tcp_site] - target))
        rot = float(np.linalg.norm(quat_error(quat, p.tcp_quat())))
        joint = float(np.max(np.abs(p.arm_qpos() - target_q)))
        ok = pos < position_tolerance and rot < angle_tolerance
        if controller == "joint":
            ok = ok and joint < angle_tolerance
        inside.append(ok)

    n_steps = int(round(duration / physics.timestep))
    outcome = track(physics, reference, n_steps, settings=SETTINGS, on_substep=measure)
    if outcome.unstable_reason is not None:
        raise RuntimeError(f"simulation unstable: {outcome.unstable_reason}")
    flags = np.array(inside)
    outside = np.nonzero(~flags)[0]
    if not flags[-1]:
        settling = float("inf")
    else:
        settling = 0.0 if outside.size == 0 else float((outside[-1] + 1) * physics.timestep)
    return StepResult(
        float(np.linalg.norm(physics.tcp_pos() - target)),
        float(np.linalg.norm(quat_error(quat, physics.tcp_quat()))),
        float(np.max(np.abs(physics.arm_qpos() - target_q))),
        settling,
    )


def fk_residuals(n_configurations: int = 100, seed: int = 0) -> tuple[float, float]:
    """Largest flange pose error of the MuJoCo model against the DH kinematics.

    Over ``n_configurations`` joint configurations drawn uniformly within the joint
    limits; returns (position error in m, rotation error in rad), relative to the base.
    """
    physics = Physics(build_panda_model())
    rng = np.random.default_rng(seed)
    worst_pos = worst_rot = 0.0
    for _ in range(n_configurations):
        q = rng.uniform(JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1])
        physics.set_arm_qpos(q)
        measured, expected = physics.site_pose_in_base("flange"), flange_pose(q)
        worst_pos = max(worst_pos, float(np.linalg.norm(measured[:3, 3] - expected[:3, 3])))
        # 2 arcsin(|R1 - R2|_F / sqrt(8)) is the rotation angle, accurate near zero.
        gap = np.linalg.norm(measured[:3, :3] - expected[:3, :3]) / np.sqrt(8.0)
        worst_rot = max(worst_rot, float(2 * np.arcsin(min(gap, 1.0))))
    return worst_pos, worst_rot


def main(argv: list[str] | None = None) -> dict[str, dict[str, float]]:
    """Measure the controllers and print a summary (``--json`` prints JSON)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="print the figures as JSON")
    args = parser.parse_args(argv)
    figures: dict[str, dict[str, float]] = {}
    for controller in ("impedance", "joint"):
        circle = track_circle(controller)
        step = step_response(controller)
        figures[controller] = {
            "circle_rms_error_mm": 1e3 * circle.rms_error,
            "circle_max_error_mm": 1e3 * circle.max_error,
            "step_position_error_mm": 1e3 * step.position_error,
            "step_orientation_error_rad": step.orientation_error,
            "step_joint_error_rad": step.joint_error,
            "step_settling_time_s": step.settling_time,
        }
    fk_pos, fk_rot = fk_residuals()
    figures["kinematics"] = {"fk_max_position_error_m": fk_pos, "fk_max_rotation_error_rad": fk_rot}
    if args.json:
        print(json.dumps(figures, indent=2))
    else:
        print("Panda controllers: 0.5 Hz circle of 5 cm radius (2 periods), and a step of")
        print("(5, -5, 5) cm + 0.3 rad yaw; settling = within 2 mm / 0.02 rad for good.")
        for controller in ("impedance", "joint"):
            values = figures[controller]
            print(
                f"  {controller:9s}  circle RMS {values['circle_rms_error_mm']:.2f} mm "
                f"(max {values['circle_max_error_mm']:.2f} mm) | step after 2 s: "
                f"{values['step_position_error_mm']:.3f} mm, "
                f"{values['step_orientation_error_rad']:.4f} rad, "
                f"settled in {values['step_settling_time_s']:.2f} s"
            )
        print(
            f"Flange vs DH forward kinematics over 100 random configurations: max "
            f"{fk_pos:.1e} m, {fk_rot:.1e} rad"
        )
    return figures


if __name__ == "__main__":
    main()
