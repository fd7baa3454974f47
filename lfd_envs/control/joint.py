"""Joint-space PD control of the Panda with gravity/Coriolis compensation.

``tau = M qdd_d + K (q_d - q) + D (qd_d - qd) + b``, clipped to the Panda's torque limits,
in two realisations:

* in MuJoCo's C, the one the environments use: the arm's actuators are PD servos
  (``make_panda_spec(joint_gains=...)``, ``force = kp ctrl - kp q - kd qd``), gravity is
  compensated through the actuators (``gravcomp``/``actgravcomp``, at the measured state,
  at every physics step) and the joints' ``actuatorfrcrange`` clamps the sum. The rest,
  ``M(q_d) qdd_d + c(q_d, qd_d)`` (inertia and Coriolis at the *reference*, from
  MuJoCo's RNE: :class:`JointFeedforward`), is folded into the servo's set-point once per
  control period by :func:`servo_ctrl`, so that the physics steps of a period run in one
  ``mj_step(model, data, nstep)`` call;
* in Python, :func:`joint_pd_torques`: the same law on the measured state for torque
  motors (it returns torques and does not write ``data.ctrl``), used where a task holds
  the arm while it prepares its scene.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.control.reference import Reference, Setpoints
from lfd_envs.control.scratch import scratch
from lfd_envs.physics import PandaIndices, Physics
from lfd_envs.robot import panda
from lfd_envs.validation import check_vector

#: Joint stiffness (N m/rad) of :func:`joint_pd_torques`, Franka's joint-impedance example.
DEFAULT_JOINT_STIFFNESS: NDArray[np.float64] = np.array(
    [600.0, 600.0, 600.0, 600.0, 250.0, 150.0, 50.0]
)
#: Joint damping (N m s/rad) of :func:`joint_pd_torques`.
DEFAULT_JOINT_DAMPING: NDArray[np.float64] = np.array([50.0, 50.0, 50.0, 50.0, 20.0, 20.0, 10.0])


_LOWER_TORQUES = -panda.TORQUE_LIMITS


def clip_torques(tau: NDArray[np.float64]) -> NDArray[np.float64]:
    """Clip arm torques (7,) to the Panda's limits (87 N m joints 1-4, 12 N m joints 5-7)."""
    return np.minimum(np.maximum(tau, _LOWER_TORQUES), panda.TORQUE_LIMITS)


def joint_pd_torques(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    q_desired: ArrayLike,
    qd_desired: ArrayLike | None = None,
    qdd_desired: ArrayLike | None = None,
    *,
    stiffness: ArrayLike = DEFAULT_JOINT_STIFFNESS,
    damping: ArrayLike = DEFAULT_JOINT_DAMPING,
) -> NDArray[np.float64]:
    """Joint-space PD with gravity/Coriolis compensation, shape (7,) (N m).

    Parameters
    ----------
    model, data : mujoco.MjModel, mujoco.MjData
        The scene, with current dynamics (``qM``, ``qfrc_bias``).
    q_desired : array-like of shape (7,)
        Desired joint angles (rad).
    qd_desired, qdd_desired : array-like of shape (7,), optional
        Desired joint velocities (rad/s) and accelerations (rad/s^2); zero if omitted.
        The acceleration is fed forward through the arm's inertia.
    stiffness, damping : array-like of shape (7,) or float
        PD gains (N m/rad, N m s/rad).

    Returns
    -------
    ndarray of shape (7,)
        Arm torques clipped to the torque limits.
    """
    robot = PandaIndices.of(model)
    q_d = check_vector(q_desired, 7, name="q_desired", broadcast_scalar=True)
    qd_d = (
        np.zeros(7)
        if qd_desired is None
        else check_vector(qd_desired, 7, name="qd_desired", broadcast_scalar=True)
    )
    kp = check_vector(stiffness, 7, name="stiffness", broadcast_scalar=True)
    kd = check_vector(damping, 7, name="damping", broadcast_scalar=True)
    q = data.qpos[robot.arm_qpos]
    qd = data.qvel[robot.arm_dof]
    tau = kp * (q_d - q) + kd * (qd_d - qd) + data.qfrc_bias[robot.arm_dof]
    if qdd_desired is not None:
        tau = tau + arm_inertia_times(
            model,
            data,
            robot,
            check_vector(qdd_desired, 7, name="qdd_desired", broadcast_scalar=True),
        )
    return clip_torques(tau)


def arm_inertia_times(
    model: mujoco.MjModel, data: mujoco.MjData, robot: PandaIndices, qdd: NDArray[np.float64]
) -> NDArray[np.float64]:
    """``(M qdd)`` on the arm joints for an acceleration of the arm joints only."""
    ws = scratch(model)
    ws.vector[:] = 0.0
    ws.vector[robot.arm_dof] = qdd
    mujoco.mj_mulM(model, data, ws.product, ws.vector)
    return ws.product[robot.arm_dof].copy()


class JointFeedforward:
    """``M(q) qdd + c(q, qd)`` on the arm joints at reference states, by MuJoCo's RNE.

    ``M`` is MuJoCo's inertia, armature (rotor inertia) included: RNE leaves it out, so
    ``armature * qdd`` is added to its result.

    Computed on a scratch ``MjData`` whose other degrees of freedom (fingers, objects) stay
    at ``base_qpos`` (an episode's initial configuration), so that the feed-forward of a
    movement is a function of the movement alone: the sequential and the threaded
    execution of one movement get the same controls. Gravity is left out: the servos
    compensate it at the measured state.

    Parameters
    ----------
    model : mujoco.MjModel
        A scene containing the Panda.
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self.data = mujoco.MjData(model)
        self.robot = PandaIndices.of(model)
        self._gravity = np.zeros(model.nv)
        self._full = np.zeros(model.nv)
        # RNE leaves out the rotor inertia that MuJoCo adds to M (armature): added here.
        self._armature = model.dof_armature[self.robot.arm_dof].copy()

    def set_base(self, qpos: ArrayLike) -> None:
        """The configuration (nq,) of every degree of freedom but the arm's."""
        self.data.qpos[:] = qpos

    def __call__(
        self, q: NDArray[np.float64], qd: NDArray[np.float64], qdd: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The feed-forward torques (7,) at one reference sample (rad, rad/s, rad/s^2)."""
        model, data, robot = self.model, self.data, self.robot
        data.qpos[robot.arm_qpos] = q
        data.qvel[:] = 0.0
        data.qacc[:] = 0.0
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_comVel(model, data)
        mujoco.mj_rne(model, data, 0, self._gravity)
        data.qvel[robot.arm_dof] = qd
        data.qacc[robot.arm_dof] = qdd
        mujoco.mj_comVel(model, data)
        mujoco.mj_rne(model, data, 1, self._full)
        return (self._full - self._gravity)[robot.arm_dof] + self._armature * qdd

    def batch(
        self, q: NDArray[np.float64], qd: NDArray[np.float64], qdd: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """The feed-forward (n, 7) at ``n`` reference samples, arrays of shape (n, 7).

        The same computation as :meth:`__call__`, sample by sample, with the loop's
        attribute look-ups hoisted (it runs for every period of a movement).
        """
        model, data = self.model, self.data
        arm_q, arm_v = self.robot.arm_qpos, self.robot.arm_dof
        qpos, qvel, qacc = data.qpos, data.qvel, data.qacc
        gravity, full, armature = self._gravity, self._full, self._armature
        kinematics, com_pos, com_vel, rne = (
            mujoco.mj_kinematics,
            mujoco.mj_comPos,
            mujoco.mj_comVel,
            mujoco.mj_rne,
        )
        out = np.empty((len(q), 7))
        for k in range(len(q)):
            qpos[arm_q] = q[k]
            qvel[:] = 0.0
            qacc[:] = 0.0
            kinematics(model, data)
            com_pos(model, data)
            com_vel(model, data)
            rne(model, data, 0, gravity)
            qvel[arm_v] = qd[k]
            qacc[arm_v] = qdd[k]
            com_vel(model, data)
            rne(model, data, 1, full)
            out[k] = (full - gravity)[arm_v] + armature * qdd[k]
        return out


#: A zero joint acceleration (read only).
_ZERO_7 = np.zeros(7)
_ZERO_7.setflags(write=False)

_FEEDFORWARDS: weakref.WeakKeyDictionary[Physics, JointFeedforward] = weakref.WeakKeyDictionary()


def feedforward_of(physics: Physics) -> JointFeedforward:
    """The :class:`JointFeedforward` of a scene (created on first use, based at its state then).

    Environments set its base to every episode's initial state
    (:meth:`JointFeedforward.set_base`).
    """
    feedforward = _FEEDFORWARDS.get(physics)
    if feedforward is None:
        feedforward = _FEEDFORWARDS[physics] = JointFeedforward(physics.model)
        feedforward.set_base(physics.data.qpos)
    return feedforward


def servo_ctrl(
    robot: PandaIndices,
    q_desired: NDArray[np.float64],
    qd_desired: NDArray[np.float64],
    feedforward: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The servos' ``ctrl`` (..., 7) that realises ``kp (q_d - q) + kd (qd_d - qd) + ff``.

    With ``force = kp ctrl - kp q - kd qd`` the set-point ``ctrl = q_d + (kd / kp) qd_d +
    ff / kp`` gives exactly that law; the model must have been built with joint servos.
    """
    if robot.servo_stiffness is None or robot.servo_damping is None:
        raise RuntimeError(
            "the model's arm actuators are torque motors: build it with "
            "make_panda_spec(joint_gains=...) to track joint references"
        )
    kp, kd = robot.servo_stiffness, robot.servo_damping
    return q_desired + (kd / kp) * qd_desired + feedforward / kp


@dataclass(frozen=True, eq=False)
class ServoSchedule:
    """The servos' set-points of consecutive control periods, computed ahead.

    Period ``k`` starts at ``start_time + k * steps * dt``; its set-point is the reference
    at the period's middle (``+ (steps - 1) dt / 2``: the physics steps of a period see
    the set-point half a step early and half a step late on average), folded with the
    feed-forward into one ``ctrl`` (:func:`servo_ctrl`) that holds for the period's
    ``steps`` physics steps. After the last period the last set-point holds.

    Attributes
    ----------
    start_time : float
        (s) start of period 0.
    steps : int
        Physics steps per period.
    period : float
        (s) ``steps * dt``.
    ctrl : ndarray of shape (n, 7)
        The arm servos' ``ctrl`` of every period.
    position : ndarray of shape (n, 7)
        The set-points themselves (rad), for the tracking error.
    gripper : ndarray of shape (n,) or None
        The gripper's ``ctrl`` of every period, when the reference commands it.
    """

    start_time: float
    steps: int
    period: float
    ctrl: NDArray[np.float64]
    position: NDArray[np.float64]
    gripper: NDArray[np.float64] | None

    @classmethod
    def build(
        cls,
        physics: Physics,
        reference: Reference,
        start_time: float,
        n_periods: int,
        steps: int,
    ) -> ServoSchedule:
        """The schedule of ``n_periods`` periods of ``steps`` physics steps from ``start_time``.

        ``physics``'s model must have joint servos; ``reference`` is a joint-space
        :class:`Reference`.
        """
        if reference.space != "joint":
            raise ValueError(
                f"a servo schedule needs a joint-space reference, found {reference.space}"
            )
        dt = physics.timestep
        period = steps * dt
        middles = start_time + period * np.arange(n_periods) + dt * (steps - 1) / 2
        setpoints = reference(middles)
        feedforward = np.zeros_like(setpoints.position)
        # Where the reference rests the feed-forward is exactly zero: not computed.
        moving = np.any(setpoints.velocity != 0.0, axis=1) | np.any(
            setpoints.acceleration != 0.0, axis=1
        )
        if np.any(moving):
            feedforward[moving] = feedforward_of(physics).batch(
                setpoints.position[moving],
                setpoints.velocity[moving],
                setpoints.acceleration[moving],
            )
        ctrl = servo_ctrl(physics.robot, setpoints.position, setpoints.velocity, feedforward)
        return cls(start_time, steps, period, ctrl, setpoints.position, setpoints.gripper)

    @classmethod
    def segment(
        cls,
        physics: Physics,
        begin: NDArray[np.float64],
        end: NDArray[np.float64],
        t0: float,
        t1: float,
        steps: int,
    ) -> ServoSchedule:
        """One period from ``t0`` of a linear joint move from ``begin`` to ``end`` at ``t1``.

        Equal, bit for bit, to :meth:`build` of the linear :class:`Reference` through the
        two samples ``(t0, begin)`` and ``(t1, end)`` for one period of ``steps`` steps,
        without building it: the step-based action of a joint task runs it every period.
        ``begin`` and ``end`` (7,) must be valid joint angles (the caller's own commands).
        """
        dt = physics.timestep
        middle = t0 + dt * (steps - 1) / 2  # build's middle of period 0 (t0 + period * 0)
        span = t1 - t0
        step = end - begin
        position = begin + ((middle - t0) / span) * step
        velocity = step / span
        if velocity.any():
            feedforward = feedforward_of(physics)(position, velocity, _ZERO_7)
        else:
            feedforward = _ZERO_7
        ctrl = servo_ctrl(physics.robot, position, velocity, feedforward)
        return cls(t0, steps, steps * dt, ctrl[None], position[None], None)

    def __len__(self) -> int:
        return int(self.ctrl.shape[0])

    def index(self, time: float) -> int:
        """The period that starts at ``time`` (clamped to the last one)."""
        k = int(round((time - self.start_time) / self.period))
        return min(max(k, 0), len(self) - 1)

    def indices(self, times: ArrayLike) -> NDArray[np.intp]:
        """:meth:`index` of every time in ``times``."""
        k = np.round((np.asarray(times) - self.start_time) / self.period).astype(np.intp)
        return np.clip(k, 0, len(self) - 1)

    def setpoint(self, time: float) -> Setpoints:
        """The set-point of the period at ``time``, at rest (length 1)."""
        position = self.position[self.index(time)][None]
        zero = np.zeros_like(position)
        gripper = None if self.gripper is None else self.gripper[self.index(time)][None]
        return Setpoints("joint", position, zero, zero, None, None, gripper)
