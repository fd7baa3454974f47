"""Tracking a controller reference with the torque controllers: the inner control loop.

:func:`track` is the only place where physics is stepped under control; the
environment (and through it :func:`lfd_envs.execute`, the oracles and RL) and the
controller demos all use it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Generator
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import mujoco
import numpy as np
from numpy.typing import NDArray

from lfd_envs.control import impedance, joint
from lfd_envs.control.reference import Reference, SetpointSchedule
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
    #: Physics steps between updates of the joint servos' set-point; None: once per call
    #: of :func:`track` (the environments call it once per control period).
    joint_update: int | None = None


class TrackingOutcome(NamedTuple):
    """What :func:`track` reports.

    ``rms_error`` is the RMS of the distance between the set-point and the measured
    position (tcp in m for task space, at every physics step; joint vector in rad for
    joint space, at every set-point update), NaN when the simulation went unstable.
    """

    unstable_reason: str | None
    n_steps: int
    rms_error: float


def track(
    physics: Physics,
    reference: Reference | joint.ServoSchedule | SetpointSchedule,
    n_steps: int,
    *,
    settings: ControllerSettings | None = None,
    on_substep: Callable[[Physics], None] | None = None,
    substep_stride: int = 1,
) -> TrackingOutcome:
    """Track ``reference`` for ``n_steps`` physics steps from the current state.

    * A task-space :class:`Reference` is tracked by the Cartesian impedance law, refreshed
      every ``settings.dynamics_period`` physics steps: in MuJoCo's C when the model has
      the impedance actuators (``make_panda_spec(impedance=True)``,
      :class:`~lfd_envs.control.impedance.ImpedanceActuators`: ``mj_step1``, refresh,
      ``mj_step2``, then the period's other steps in one ``mj_step(nstep)`` call, the
      set-point ramping linearly from its value at the period's start to its value at the
      period's end), else in Python at every physics step (``mj_step1``, law,
      ``mj_step2``).
    * A joint-space reference is tracked by the model's own joint servos (the model must
      be built with ``joint_gains``): the set-point and feed-forward of every period of
      ``settings.joint_update`` physics steps (all ``n_steps`` by default) come from a
      :class:`~lfd_envs.control.joint.ServoSchedule` (given, or built here from the
      :class:`Reference`) and the period's steps run in one ``mj_step(nstep)`` call
      (in pieces of ``substep_stride`` steps when ``on_substep`` is given, with the same
      result).

    The gripper servo receives the reference's gripper value if it has one. Stability is
    checked at the end (MuJoCo's warning counters and a finite state). Ends with the
    kinematics (``mj_kinematics``, ``mj_comPos``) of the final state, so that positions,
    sites and Jacobians match it; contact data stay those of the last step.

    Parameters
    ----------
    physics : Physics
        The scene.
    reference : Reference, ServoSchedule or SetpointSchedule
        What to track; times are simulation times (``data.time``). The schedules are a
        movement's set-points computed ahead (:meth:`LfdEnv.movement_plan`).
    n_steps : int
        Number of physics steps.
    settings : ControllerSettings, optional
        Controller gains; defaults otherwise.
    on_substep : callable, optional
        Called with ``physics`` after every ``substep_stride`` physics steps (and after
        the last one).
    substep_stride : int, default 1
        Physics steps between two calls of ``on_substep``.
    """
    loop = tracking_loop(physics, reference, n_steps, settings, on_substep, substep_stride)
    return run_steps(physics, loop)


def run_steps(physics: Physics, loop: Generator[int, None, Any]) -> Any:
    """Run a :func:`tracking_loop` (or a generator of the same protocol) with ``mj_step``.

    Returns the generator's return value.
    """
    model, data = physics.model, physics.data
    try:
        count = next(loop)
        while True:
            mujoco.mj_step(model, data, count)
            count = loop.send(None)
    except StopIteration as stop:
        return stop.value


#: What a :func:`tracking_loop` yields: the number of physics steps it needs run now (its
#: controls are set), before it goes on.
Steps = Generator[int, None, TrackingOutcome]


def tracking_loop(
    physics: Physics,
    reference: Reference | joint.ServoSchedule | SetpointSchedule,
    n_steps: int,
    settings: ControllerSettings | None = None,
    on_substep: Callable[[Physics], None] | None = None,
    substep_stride: int = 1,
) -> Steps:
    """:func:`track` as a generator that leaves the stepping of the physics to its caller.

    Wherever :func:`track` runs ``mj_step(model, data, count)``, the generator yields
    ``count`` instead and goes on when it is resumed (``send(None)``), the ``count``
    steps having been run on ``physics`` meanwhile, by ``mj_step`` or by any means that
    gives the same state: :class:`~lfd_envs.vector.LfdVectorEnv` runs the steps of many
    worlds in one ``mujoco.rollout`` call. Its return value (``StopIteration.value``) is
    :func:`track`'s outcome. The arguments are :func:`track`'s.
    """
    if int(substep_stride) != substep_stride or substep_stride < 1:
        raise ValueError(f"substep_stride must be a positive integer, found {substep_stride!r}")
    settings = ControllerSettings() if settings is None else settings
    loop = _Loop(n_steps, settings, on_substep, int(substep_stride))
    if isinstance(reference, joint.ServoSchedule) or (
        isinstance(reference, Reference) and reference.space == "joint"
    ):
        squared_error, samples = yield from _track_joint(physics, reference, loop)
    else:
        if isinstance(reference, SetpointSchedule) and reference.space == "joint":
            raise ValueError("joint-space set-points are tracked through a ServoSchedule")
        squared_error, samples = yield from _track_task(physics, reference, loop)
    return _outcome(physics, n_steps, squared_error, samples)


def track_servo_period(
    physics: Physics, schedule: joint.ServoSchedule, n_steps: int
) -> TrackingOutcome:
    """:func:`track` of one period of ``schedule`` whose ``steps`` is ``n_steps``.

    The same state and outcome as ``track(physics, schedule, n_steps)`` with the default
    settings and no ``on_substep`` (one set-point, one ``mj_step(n_steps)``), without the
    generators: the period of a step-based action of a joint-controlled task
    (:meth:`LfdEnv.advance <lfd_envs.environment.LfdEnv.advance>`).
    """
    if schedule.steps != n_steps:
        raise ValueError(f"the schedule's periods have {schedule.steps} steps, expected {n_steps}")
    squared_error = _servo_setpoint(physics, schedule)
    mujoco.mj_step(physics.model, physics.data, n_steps)
    return _outcome(physics, n_steps, squared_error, 1)


def _outcome(physics: Physics, n_steps: int, squared_error: float, samples: int) -> TrackingOutcome:
    """The end of every tracking call: the stability check and the final kinematics."""
    # Stability is checked once per call: MuJoCo's warning counters remember a bad step,
    # and a non-finite state stays non-finite.
    reason = physics.unstable_reason()
    if reason is not None:
        return TrackingOutcome(reason, n_steps, float("nan"))
    # Positions only (no collision or constraint solve): what observations and counts read.
    model, data = physics.model, physics.data
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    return TrackingOutcome(None, n_steps, math.sqrt(squared_error / max(samples, 1)))


class _Loop(NamedTuple):
    """What every tracking loop of one :func:`track` call shares."""

    n_steps: int
    settings: ControllerSettings
    on_substep: Callable[[Physics], None] | None
    stride: int


def _track_joint(
    physics: Physics, reference: Reference | joint.ServoSchedule, loop: _Loop
) -> Generator[int, None, tuple[float, int]]:
    """The joint servos' loop; returns the summed squared set-point error and its samples."""
    n_steps, settings = loop.n_steps, loop.settings
    if isinstance(reference, joint.ServoSchedule):
        schedule = reference
    else:
        steps = n_steps if settings.joint_update is None else settings.joint_update
        periods = -(-n_steps // steps)
        schedule = joint.ServoSchedule.build(physics, reference, physics.time, periods, steps)
    squared_error, samples, done = 0.0, 0, 0
    while done < n_steps:
        count = min(schedule.steps, n_steps - done)
        squared_error += _servo_setpoint(physics, schedule)
        samples += 1
        if loop.on_substep is None:
            yield count  # _steps' one run, without a generator per period
        else:
            yield from _steps(physics, done, count, loop)
        done += count
    return squared_error, samples


def _servo_setpoint(physics: Physics, schedule: joint.ServoSchedule) -> float:
    """Set the servos to the period of ``schedule`` at the current time; its squared error."""
    data = physics.data
    k = schedule.index(data.time)
    error = schedule.position[k] - data.qpos[physics.arm_q]
    data.ctrl[physics.arm_u] = schedule.ctrl[k]
    if schedule.gripper is not None:
        data.ctrl[physics.robot.gripper_actuator] = schedule.gripper[k]
    return float(error @ error)


def _steps(physics: Physics, first: int, count: int, loop: _Loop) -> Generator[int, None, None]:
    """Physics steps ``first .. first + count - 1`` of ``n_steps``, yielded in runs.

    Each run is one ``mj_step(nstep)`` call of :func:`track`. ``on_substep`` runs after
    every step whose number (from 1) is a multiple of ``stride`` and after the last of
    the ``n_steps``.
    """
    n_steps, _, on_substep, stride = loop
    if count <= 0:
        return
    if on_substep is None:
        yield count
        return
    k, end = first, first + count
    while k < end:
        upto = min(end, (k // stride + 1) * stride)
        yield upto - k
        k = upto
        if k % stride == 0 or k == n_steps:
            on_substep(physics)


def _track_task(
    physics: Physics, reference: Reference | SetpointSchedule, loop: _Loop
) -> Generator[int, None, tuple[float, int]]:
    """The impedance loop; returns the summed squared set-point error and its samples."""
    n_steps, settings, on_substep, stride = loop
    model, data, robot = physics.model, physics.data, physics.robot
    dt = model.opt.timestep
    if isinstance(reference, SetpointSchedule):
        # One more row: the set-point at the end of the last period (the ramp's target).
        setpoints = reference.rows(data.time, n_steps + 1)
    else:
        setpoints = reference(data.time + dt * np.arange(n_steps + 1))
    assert setpoints.quat is not None and setpoints.angvel is not None
    twists = np.hstack([setpoints.velocity, setpoints.angvel])
    quats = setpoints.quat / np.linalg.norm(setpoints.quat, axis=1, keepdims=True)
    period = settings.dynamics_period
    if robot.impedance_actuators is None:
        # Steps in Python (mj_step1, law, mj_step2): nothing to yield.
        return _track_task_python(physics, setpoints, twists, quats, loop)
    law = impedance.impedance_actuators(model, data)
    squared_error, samples, done = 0.0, 0, 0
    while done < n_steps:
        count = min(period, n_steps - done)
        end = done + count
        middle = done + count // 2
        mujoco.mj_step1(model, data)
        law.refresh(
            robot.tcp_site,
            settings.impedance,
            (setpoints.position[done], quats[done]),
            (setpoints.position[end], quats[end]),
            twists[middle],
            setpoints.acceleration[middle],
            count * dt,
        )
        squared_error += float(
            np.sum((setpoints.position[done] - data.site_xpos[robot.tcp_site]) ** 2)
        )
        samples += 1
        if setpoints.gripper is not None:
            data.ctrl[robot.gripper_actuator] = setpoints.gripper[middle]
        mujoco.mj_step2(model, data)
        if on_substep is not None and ((done + 1) % stride == 0 or done + 1 == n_steps):
            on_substep(physics)
        yield from _steps(physics, done + 1, count - 1, loop)
        done = end
    law.hold()
    return squared_error, samples


def _track_task_python(
    physics: Physics,
    setpoints: Any,
    twists: NDArray[np.float64],
    quats: NDArray[np.float64],
    loop: _Loop,
) -> tuple[float, int]:
    """The impedance law in Python at every physics step (models with torque motors)."""
    n_steps, settings, on_substep, stride = loop
    model, data, robot = physics.model, physics.data, physics.robot
    dynamics = impedance.ImpedanceDynamics()
    squared_error = 0.0
    for k in range(n_steps):
        mujoco.mj_step1(model, data)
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
        squared_error += float(
            np.sum((setpoints.position[k] - data.site_xpos[robot.tcp_site]) ** 2)
        )
        data.ctrl[robot.arm_actuators] = tau
        if setpoints.gripper is not None:
            data.ctrl[robot.gripper_actuator] = setpoints.gripper[k]
        mujoco.mj_step2(model, data)
        if on_substep is not None and ((k + 1) % stride == 0 or k + 1 == n_steps):
            on_substep(physics)
    return squared_error, n_steps
