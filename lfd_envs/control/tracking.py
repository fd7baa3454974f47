"""Tracking a controller reference with the torque controllers: the inner control loop.

:func:`track` is the only place where physics is stepped under control; the
environment (and through it :func:`lfd_envs.execute`, the oracles and RL) and the
controller demos all use it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple

import mujoco
import numpy as np
from numpy.typing import NDArray

from lfd_envs.control import impedance, joint
from lfd_envs.control.reference import Reference
from lfd_envs.physics import Physics


@dataclass(frozen=True)
class ControllerSettings:
    """Gains of both controllers; which one runs depends on the reference's space."""

    impedance: impedance.ImpedanceGains = field(default_factory=impedance.ImpedanceGains)
    joint_stiffness: NDArray[np.float64] = field(
        default_factory=lambda: joint.DEFAULT_JOINT_STIFFNESS.copy()
    )
    joint_damping: NDArray[np.float64] = field(
        default_factory=lambda: joint.DEFAULT_JOINT_DAMPING.copy()
    )
    #: Physics steps between refreshes of the impedance law's configuration-dependent
    #: terms (Jacobian, task-space inertia, damping, null-space projector); 1 = every step.
    dynamics_period: int = 1


class TrackingOutcome(NamedTuple):
    """What :func:`track` reports.

    ``rms_error`` is the RMS over the physics steps of the distance between the
    set-point and the measured position (tcp in m for task space, joint vector in rad
    for joint space), NaN when the simulation went unstable.
    """

    unstable_reason: str | None
    n_steps: int
    rms_error: float


def track(
    physics: Physics,
    reference: Reference,
    n_steps: int,
    *,
    settings: ControllerSettings | None = None,
    on_substep: Callable[[Physics], None] | None = None,
) -> TrackingOutcome:
    """Track ``reference`` for ``n_steps`` physics steps from the current state.

    At every step the set-point at the current time is computed, the controller of
    the reference's space turns it into torques (``mj_step1``, controller,
    ``mj_step2``, so that the controller sees consistent kinematics), the gripper
    servo receives the reference's gripper value if it has one. Stability is checked
    at the end (MuJoCo's warning counters and a finite state). Ends with the
    kinematics (``mj_kinematics``, ``mj_comPos``) of the final state, so that
    positions, sites and Jacobians match it; contact data stay those of the last step.

    Parameters
    ----------
    physics : Physics
        The scene.
    reference : Reference
        What to track; times are simulation times (``data.time``).
    n_steps : int
        Number of physics steps.
    settings : ControllerSettings, optional
        Controller gains; defaults otherwise.
    on_substep : callable, optional
        Called with ``physics`` after every physics step.
    """
    model, data = physics.model, physics.data
    settings = ControllerSettings() if settings is None else settings
    setpoints = reference(data.time + model.opt.timestep * np.arange(n_steps))
    robot = physics.robot
    squared_error = 0.0
    if setpoints.space == "task":
        assert setpoints.quat is not None and setpoints.angvel is not None
        twists = np.hstack([setpoints.velocity, setpoints.angvel])
        quats = setpoints.quat / np.linalg.norm(setpoints.quat, axis=1, keepdims=True)
        dynamics = impedance.ImpedanceDynamics()
    for k in range(n_steps):
        mujoco.mj_step1(model, data)
        if setpoints.space == "task":
            if k % settings.dynamics_period == 0:
                dynamics.refresh(model, data, robot, robot.tcp_site, settings.impedance)
            tau = dynamics.torques(
                data,
                robot,
                robot.tcp_site,
                setpoints.position[k],
                quats[k],
                twists[k],
                setpoints.acceleration[k],
                settings.impedance,
            )
            measured = data.site_xpos[robot.tcp_site]
        else:
            tau = joint.joint_pd_torques(
                model,
                data,
                setpoints.position[k],
                setpoints.velocity[k],
                setpoints.acceleration[k],
                stiffness=settings.joint_stiffness,
                damping=settings.joint_damping,
            )
            measured = data.qpos[robot.arm_qpos]
        squared_error += float(np.sum((setpoints.position[k] - measured) ** 2))
        data.ctrl[robot.arm_actuators] = tau
        if setpoints.gripper is not None:
            data.ctrl[robot.gripper_actuator] = setpoints.gripper[k]
        mujoco.mj_step2(model, data)
        if on_substep is not None:
            on_substep(physics)
    # Stability is checked once per call: MuJoCo's warning counters remember a bad step,
    # and a non-finite state stays non-finite.
    reason = physics.unstable_reason()
    if reason is not None:
        return TrackingOutcome(reason, n_steps, float("nan"))
    # Positions only (no collision or constraint solve): what observations and counts read.
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    return TrackingOutcome(None, n_steps, float(np.sqrt(squared_error / max(n_steps, 1))))
