"""The Franka Emika Panda, built in code with :class:`mujoco.MjSpec`.

Everything in this model was written for this project; no file of another project
was used. Sources of the numbers:

* **Kinematics**: Franka's published modified-DH parameters (see
  :mod:`lfd_envs.robot.kinematics`). Each link body sits at
  ``(a_{i-1}, -d_i sin alpha_{i-1}, d_i cos alpha_{i-1})`` in its parent, rotated by
  ``R_x(alpha_{i-1})``, and its hinge turns about the body's z axis, so the body
  frames *are* the DH frames.
* **Limits**: Franka's datasheet: joint ranges, velocity limits 2.175 rad/s
  (joints 1-4) and 2.61 rad/s (joints 5-7), torque limits 87 N m (joints 1-4) and
  12 N m (joints 5-7). MuJoCo does not enforce velocity limits; they are exposed as
  :data:`VELOCITY_LIMITS` for oracles and trajectory checks.
* **Dynamics of links 1-7**: C. Gaz, M. Cognetti, A. Oliva, P. Robuffo Giordano and
  A. De Luca, "Dynamic Identification of the Franka Emika Panda Robot With Retrieval
  of Feasible Parameters Using Penalty-Based Optimization", *IEEE Robotics and
  Automation Letters* 4(4):4147-4154, 2019: masses, centres of mass and inertia
  tensors (about the centre of mass, in the DH link frame).
* **Hand**: Franka Hand datasheet (0.73 kg, 2 x 0.04 m stroke, 70 N continuous
  force); its inertia is that of a solid box of the hand's size (our choice), the
  tool centre point 0.1034 m beyond the flange and the hand rotated by -45 deg about
  the flange's z axis, as in Franka's documentation.
* **Joint damping and armature** (our choice, documented): viscous damping of
  0.1 N m s/rad on every arm joint, and an armature (reflected rotor inertia) of
  0.1 kg m^2 on joints 1-4 and 0.05 kg m^2 on joints 5-7, the order of a rotor of
  ~1e-5 kg m^2 behind a ~1:100 gear.

Collision geometry is made of primitives (capsules, cylinders, boxes) shaped like
the links. Robot geoms collide with the world but not with each other
(``contype=2, conaffinity=1``; world geoms use ``contype=1, conaffinity=3``, see
:data:`WORLD_CONTYPE`), which keeps the primitive hull from creating spurious
self-contacts.

Names: arm joints ``joint1`` ... ``joint7``; torque actuators ``torque1`` ...
``torque7``; finger joints ``finger_joint1``/``finger_joint2``, kept symmetric by an
equality constraint and driven by the position actuator ``gripper`` on the tendon
``finger_opening`` (control = the opening of each finger, 0-0.04 m); bodies
``link0`` (the base) ... ``link7`` and ``hand``; sites ``flange`` (the DH flange
frame, on ``link7``) and ``tcp`` (the tool centre point, on ``hand``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.robot.kinematics import DH_PARAMETERS, FLANGE_OFFSET, forward_kinematics
from lfd_envs.rotations import multiply_quats

N_ARM_JOINTS = 7
ARM_JOINTS: tuple[str, ...] = tuple(f"joint{i}" for i in range(1, 8))
ARM_ACTUATORS: tuple[str, ...] = tuple(f"torque{i}" for i in range(1, 8))
FINGER_JOINTS: tuple[str, str] = ("finger_joint1", "finger_joint2")
GRIPPER_ACTUATOR = "gripper"
GRIPPER_TENDON = "finger_opening"
#: Fixed tendons (and the actuators on them) of the Cartesian impedance law in C
#: (``add_panda(impedance=True)``): 6 for the stiffness, 6 for the damping, 1 for the
#: null space; their joint coefficients are written at every refresh of the law.
IMPEDANCE_TENDONS = tuple(
    [f"impedance_stiffness{i}" for i in range(6)]
    + [f"impedance_damping{i}" for i in range(6)]
    + ["impedance_nullspace"]
)
#: A box (m, relative to the robot base) around every tcp position the arm can reach:
#: the shoulder (joint 2) is 0.333 m above the base and the tcp at most about 1.05 m
#: from it (0.855 m of arm reach, 0.107 m of flange, the hand and its tool), rounded
#: up to 1.1 m. A movement target outside it is a mistake, not a hard reach.
TCP_WORKSPACE: NDArray[np.float64] = np.array([[-1.1, 1.1], [-1.1, 1.1], [-0.77, 1.43]])
BASE_BODY = "link0"
HAND_BODY = "hand"
FLANGE_SITE = "flange"
TCP_SITE = "tcp"

#: Joint position limits (rad), shape (7, 2).
JOINT_LIMITS: NDArray[np.float64] = np.array(
    [
        [-2.8973, 2.8973],
        [-1.7628, 1.7628],
        [-2.8973, 2.8973],
        [-3.0718, -0.0698],
        [-2.8973, 2.8973],
        [-0.0175, 3.7525],
        [-2.8973, 2.8973],
    ]
)
#: Joint velocity limits (rad/s), shape (7,).
VELOCITY_LIMITS: NDArray[np.float64] = np.array([2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61])
#: Joint torque limits (N m), shape (7,).
TORQUE_LIMITS: NDArray[np.float64] = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
#: Viscous joint damping (N m s/rad), shape (7,).
JOINT_DAMPING: NDArray[np.float64] = np.full(7, 0.1)
#: Armature, the reflected rotor inertia (kg m^2), shape (7,).
JOINT_ARMATURE: NDArray[np.float64] = np.array([0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05])

#: Franka's "ready" posture (rad): elbow up, flange pointing down.
HOME_QPOS: NDArray[np.float64] = np.array(
    [0.0, -np.pi / 4, 0.0, -3 * np.pi / 4, 0.0, np.pi / 2, np.pi / 4]
)

FINGER_STROKE = 0.04  # (m) travel of each finger
GRIPPER_FORCE = 70.0  # (N) continuous grasping force of the Franka Hand
GRIPPER_KP = 4000.0  # (N/m) stiffness of the gripper servo on the mean finger opening
FINGER_DAMPING = 200.0  # (N s/m) keeps the fingers at Franka-like speeds (~0.3 m/s at 70 N)
FINGER_ARMATURE = 0.05  # (kg) reflected inertia of the finger drive; less makes grasps ring
HAND_MASS = 0.73  # (kg)
FINGER_MASS = 0.015  # (kg)
TCP_OFFSET = 0.1034  # (m) from the flange along its z axis
HAND_ROTATION = -np.pi / 4  # (rad) of the hand about the flange z axis

# Gaz et al. (2019), feasible parameters: mass (kg), centre of mass (m) and inertia
# about the centre of mass (kg m^2) as (ixx, iyy, izz, ixy, ixz, iyz), in link frames.
LINK_INERTIALS: tuple[tuple[float, tuple[float, float, float], tuple[float, ...]], ...] = (
    (4.970684, (3.875e-03, 2.081e-03, -4.762e-02),
     (7.0337e-01, 7.0661e-01, 9.1170e-03, -1.3900e-04, 6.7720e-03, 1.9169e-02)),
    (0.646926, (-3.141e-03, -2.872e-02, 3.495e-03),
     (7.9620e-03, 2.8110e-02, 2.5995e-02, -3.9250e-03, 1.0254e-02, 7.0400e-04)),
    (3.228604, (2.7518e-02, 3.9252e-02, -6.6502e-02),
     (3.7242e-02, 3.6155e-02, 1.0830e-02, -4.7610e-03, -1.1396e-02, -1.2805e-02)),
    (3.587895, (-5.317e-02, 1.04419e-01, 2.7454e-02),
     (2.5853e-02, 1.9552e-02, 2.8323e-02, 7.7960e-03, -1.3320e-03, 8.6410e-03)),
    (1.225946, (-1.1953e-02, 4.1065e-02, -3.8437e-02),
     (3.5549e-02, 2.9474e-02, 8.6270e-03, -2.1170e-03, -4.0370e-03, 2.2900e-04)),
    (1.666555, (6.0149e-02, -1.4117e-02, -1.0517e-02),
     (1.9640e-03, 4.3540e-03, 5.4330e-03, 1.0900e-04, -1.1580e-03, 3.4100e-04)),
    (7.35522e-01, (1.0517e-02, -4.252e-03, 6.1597e-02),
     (1.2516e-02, 1.0027e-02, 4.8150e-03, -4.2800e-04, -1.1960e-03, -7.4100e-04)),
)  # fmt: skip

ROBOT_CONTYPE = 2
ROBOT_CONAFFINITY = 1
#: Contact bits for world geoms so that they collide with the robot and each other.
WORLD_CONTYPE = 1
WORLD_CONAFFINITY = 3

_LINK_RGBA = (0.92, 0.92, 0.95, 1.0)
_JOINT_RGBA = (0.25, 0.25, 0.28, 1.0)

# Collision primitives in world coordinates with the arm at q = 0 (base at the origin):
# (link index, geom type, fromto or (pos, size), rgba). Segment ends coincide with the
# DH joint frames, so the shapes follow the links for every configuration.
_CAPSULE = mujoco.mjtGeom.mjGEOM_CAPSULE
_CYLINDER = mujoco.mjtGeom.mjGEOM_CYLINDER
_SEGMENTS: tuple[tuple[int, int, tuple[float, ...], float, tuple[float, ...]], ...] = (
    # link, type, fromto (world, q = 0), radius, rgba
    (0, _CYLINDER, (-0.04, 0.0, 0.0, -0.04, 0.0, 0.14), 0.09, _LINK_RGBA),
    (1, _CAPSULE, (0.0, 0.0, 0.16, 0.0, 0.0, 0.30), 0.065, _LINK_RGBA),
    (2, _CYLINDER, (0.0, -0.065, 0.333, 0.0, 0.065, 0.333), 0.065, _JOINT_RGBA),
    (2, _CAPSULE, (0.0, 0.0, 0.36, 0.0, 0.0, 0.52), 0.06, _LINK_RGBA),
    (3, _CAPSULE, (0.0, 0.0, 0.55, 0.0, 0.0, 0.649), 0.06, _LINK_RGBA),
    (3, _CAPSULE, (0.0, 0.0, 0.649, 0.0825, 0.0, 0.649), 0.055, _LINK_RGBA),
    (4, _CYLINDER, (0.0825, -0.06, 0.649, 0.0825, 0.06, 0.649), 0.06, _JOINT_RGBA),
    (4, _CAPSULE, (0.0825, 0.0, 0.68, 0.01, 0.0, 0.76), 0.055, _LINK_RGBA),
    (5, _CAPSULE, (0.0, 0.0, 0.80, 0.0, 0.0, 0.99), 0.055, _LINK_RGBA),
    (5, _CAPSULE, (0.0, 0.055, 0.86, 0.0, 0.055, 0.98), 0.03, _LINK_RGBA),
    (6, _CYLINDER, (0.0, -0.055, 1.033, 0.0, 0.055, 1.033), 0.055, _JOINT_RGBA),
    (6, _CAPSULE, (0.02, 0.0, 1.033, 0.088, 0.0, 1.033), 0.045, _LINK_RGBA),
    (7, _CYLINDER, (0.088, 0.0, 1.075, 0.088, 0.0, 0.926), 0.045, _JOINT_RGBA),
)


@dataclass(frozen=True)
class PandaHandles:
    """Names of the parts a task may attach to or query, returned by :func:`add_panda`."""

    base: str = BASE_BODY
    hand: str = HAND_BODY
    flange: str = FLANGE_SITE
    tcp: str = TCP_SITE
    joints: tuple[str, ...] = ARM_JOINTS
    actuators: tuple[str, ...] = ARM_ACTUATORS
    fingers: tuple[str, str] = FINGER_JOINTS
    gripper: str = GRIPPER_ACTUATOR


def _quat_x(angle: float) -> list[float]:
    return [float(np.cos(angle / 2)), float(np.sin(angle / 2)), 0.0, 0.0]


def _quat_z(angle: float) -> list[float]:
    return [float(np.cos(angle / 2)), 0.0, 0.0, float(np.sin(angle / 2))]


def _to_link_frame(frame: NDArray[np.float64], point: Sequence[float]) -> NDArray[np.float64]:
    """Express a world point (arm at q = 0) in a link frame ``T_0i``."""
    rotation, origin = frame[:3, :3], frame[:3, 3]
    return rotation.T @ (np.asarray(point, dtype=np.float64) - origin)


def add_panda(
    parent: mujoco.MjsBody,
    *,
    pos: Sequence[float] = (0.0, 0.0, 0.0),
    quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    spec: mujoco.MjSpec,
    joint_gains: tuple[ArrayLike, ArrayLike] | None = None,
    impedance: bool = False,
) -> PandaHandles:
    """Add the Panda arm and hand under ``parent`` of ``spec``.

    Parameters
    ----------
    parent : mujoco.MjsBody
        Body the robot base is fixed to (usually ``spec.worldbody``).
    pos : sequence of 3 floats, default (0, 0, 0)
        Base position in the parent frame (m).
    quat : sequence of 4 floats, default (1, 0, 0, 0)
        Base orientation in the parent frame (w, x, y, z).
    spec : mujoco.MjSpec
        The spec being built; receives the actuators and the finger coupling.
    joint_gains : (stiffness, damping), optional
        Arrays of shape (7,) (N m/rad, N m s/rad). Without them the arm actuators are
        torque motors (``ctrl`` = torque, for controllers written in Python); with them
        they are MuJoCo's own joint PD servos (:func:`joint_servo_ctrl` gives the ``ctrl``
        of a set-point and feed-forward), the robot's bodies are gravity-compensated
        through the actuators (``gravcomp`` and ``actgravcomp``), and the torque limits
        clamp the sum of servo and gravity torques of each joint (``actuatorfrcrange``).
    impedance : bool, default False
        Realise the Cartesian impedance law in MuJoCo's C
        (:class:`~lfd_envs.control.impedance.ImpedanceActuators`): the bodies are
        gravity-compensated through the actuators as with ``joint_gains``, the arm
        motors carry the feed-forward torques, and the :data:`IMPEDANCE_TENDONS` (fixed
        tendons over the seven arm joints) carry one actuator each: ``force = act - L``
        (stiffness; ``act`` integrates ``ctrl``, a ramp of the set-point over a refresh
        period), ``force = ctrl -+ dL/dt`` (damping) and ``force = ctrl - k L - d dL/dt``
        (null space). The joints' ``actuatorfrcrange`` clamps the sum of every torque.

    Returns
    -------
    PandaHandles
        The names of the robot's bodies, sites, joints and actuators.
    """
    if spec.compiler.degree:
        raise ValueError(
            "spec.compiler.degree must be False: the Panda's joint ranges are in radians"
        )
    zero_frames = [np.eye(4), *forward_kinematics(np.zeros(7))[:7]]
    link0 = parent.add_body(name=BASE_BODY, pos=list(pos), quat=list(quat))
    link0.mass = 2.92  # datasheet base mass; the base is fixed, so only rendering cares
    link0.ipos = [-0.025, 0.0, 0.06]
    link0.inertia = [0.01, 0.01, 0.01]
    link0.explicitinertial = True
    bodies = [link0]
    body = link0
    for i, ((a, d, alpha), (mass, com, inertia)) in enumerate(
        zip(DH_PARAMETERS, LINK_INERTIALS, strict=True), start=1
    ):
        body = body.add_body(
            name=f"link{i}",
            pos=[a, -d * np.sin(alpha), d * np.cos(alpha)],
            quat=_quat_x(alpha),
        )
        body.mass = mass
        body.ipos = list(com)
        body.fullinertia = list(inertia)
        body.explicitinertial = True
        joint = body.add_joint(
            name=ARM_JOINTS[i - 1],
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=[0.0, 0.0, 1.0],
            range=list(JOINT_LIMITS[i - 1]),
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            damping=float(JOINT_DAMPING[i - 1]),
            armature=float(JOINT_ARMATURE[i - 1]),
        )
        if joint_gains is not None or impedance:
            joint.actgravcomp = True
            joint.actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
            limit = float(TORQUE_LIMITS[i - 1])
            joint.actfrcrange = [-limit, limit]
        bodies.append(body)

    for link, gtype, fromto, radius, rgba in _SEGMENTS:
        start = _to_link_frame(zero_frames[link], fromto[:3])
        end = _to_link_frame(zero_frames[link], fromto[3:])
        bodies[link].add_geom(
            type=gtype,
            fromto=[*start, *end],
            size=[radius, 0.0, 0.0],
            rgba=list(rgba),
            contype=ROBOT_CONTYPE,
            conaffinity=ROBOT_CONAFFINITY,
            group=1,
        )

    link7 = bodies[7]
    link7.add_site(name=FLANGE_SITE, pos=[0.0, 0.0, FLANGE_OFFSET], size=[0.005, 0, 0], group=4)
    hand = link7.add_body(
        name=HAND_BODY, pos=[0.0, 0.0, FLANGE_OFFSET], quat=_quat_z(HAND_ROTATION)
    )
    hand_size = np.array([0.025, 0.10, 0.03])  # half-sizes (m) of the palm
    hand.mass = HAND_MASS
    hand.ipos = [0.0, 0.0, 0.03]
    hand.inertia = list(
        HAND_MASS / 3.0 * np.array([hand_size[1] ** 2 + hand_size[2] ** 2,
                                    hand_size[0] ** 2 + hand_size[2] ** 2,
                                    hand_size[0] ** 2 + hand_size[1] ** 2])
    )  # fmt: skip
    hand.explicitinertial = True
    hand.add_geom(
        type=mujoco.mjtGeom.mjGEOM_BOX,
        pos=[0.0, 0.0, 0.03],
        size=list(hand_size * np.array([1.0, 1.0, 0.95])),
        rgba=list(_LINK_RGBA),
        contype=ROBOT_CONTYPE,
        conaffinity=ROBOT_CONAFFINITY,
        group=1,
    )
    hand.add_site(name=TCP_SITE, pos=[0.0, 0.0, TCP_OFFSET], size=[0.005, 0, 0], group=4)

    fingers = []
    for side, joint_name in zip((1.0, -1.0), FINGER_JOINTS, strict=True):
        finger = hand.add_body(
            name=f"finger{'_left' if side > 0 else '_right'}", pos=[0, 0, 0.0584]
        )
        finger.mass = FINGER_MASS
        finger.ipos = [0.0, side * 0.01, 0.03]
        finger.inertia = [2e-6, 2e-6, 1e-6]
        finger.explicitinertial = True
        finger.add_joint(
            name=joint_name,
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[0.0, side, 0.0],
            range=[0.0, FINGER_STROKE],
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            damping=FINGER_DAMPING,
            armature=FINGER_ARMATURE,
        )
        fingers.append(finger)
        # The finger's inner face is at |y| = joint position, so the opening is 2 q.
        finger.add_geom(
            type=mujoco.mjtGeom.mjGEOM_BOX,
            pos=[0.0, side * 0.01, 0.0275],
            size=[0.011, 0.01, 0.0275],
            rgba=list(_JOINT_RGBA),
            friction=[1.5, 0.01, 0.001],
            condim=4,
            # Stiff pads that win the parameter mixing, so grasps do not sink into objects.
            priority=1,
            solref=[0.004, 1.0],
            solimp=[0.95, 0.99, 0.001, 0.5, 2.0],
            contype=ROBOT_CONTYPE,
            conaffinity=ROBOT_CONAFFINITY,
            group=1,
        )

    if joint_gains is not None and impedance:
        raise ValueError("joint_gains (joint servos) and impedance exclude each other")
    if joint_gains is not None or impedance:
        # Gravity compensation through the actuators acts on every body of the robot.
        for body in [*bodies[1:], hand, *fingers]:
            body.gravcomp = 1.0
    if impedance:
        # The joints' actuatorfrcrange clamps the sum of motor, tendon and gravity torques.
        _add_arm_motors(spec, None)
    elif joint_gains is None:
        _add_arm_motors(spec, TORQUE_LIMITS)
    else:
        stiffness, damping = (np.broadcast_to(np.asarray(g, float), (7,)) for g in joint_gains)
        if np.any(~(stiffness > 0)) or np.any(damping < 0):
            raise ValueError(
                f"joint_gains need stiffness > 0 and damping >= 0, found {stiffness}, {damping}"
            )
        for joint_name, actuator_name, kp, kd in zip(
            ARM_JOINTS, ARM_ACTUATORS, stiffness, damping, strict=True
        ):
            # force = kp ctrl - kp q - kd qd; the joint's actuatorfrcrange clamps it.
            spec.add_actuator(
                name=actuator_name,
                target=joint_name,
                trntype=mujoco.mjtTrn.mjTRN_JOINT,
                gaintype=mujoco.mjtGain.mjGAIN_FIXED,
                gainprm=[float(kp)] + [0.0] * 9,
                biastype=mujoco.mjtBias.mjBIAS_AFFINE,
                biasprm=[0.0, -float(kp), -float(kd)] + [0.0] * 7,
                ctrllimited=mujoco.mjtLimited.mjLIMITED_FALSE,
                forcelimited=mujoco.mjtLimited.mjLIMITED_FALSE,
            )
    # One servo drives both fingers through a tendon whose length is the mean finger
    # opening, so the squeeze is shared equally; the equality keeps the fingers symmetric.
    tendon = spec.add_tendon(name=GRIPPER_TENDON)
    for joint_name in FINGER_JOINTS:
        tendon.wrap_joint(joint_name, 0.5)
    spec.add_actuator(
        name=GRIPPER_ACTUATOR,
        target=GRIPPER_TENDON,
        trntype=mujoco.mjtTrn.mjTRN_TENDON,
        gaintype=mujoco.mjtGain.mjGAIN_FIXED,
        gainprm=[GRIPPER_KP] + [0.0] * 9,
        biastype=mujoco.mjtBias.mjBIAS_AFFINE,
        biasprm=[0.0, -GRIPPER_KP, 0.0] + [0.0] * 7,
        ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        ctrlrange=[0.0, FINGER_STROKE],
        forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE,
        # Tendon force F gives each finger F/2: +-140 N is Franka's 70 N squeeze.
        forcerange=[-2 * GRIPPER_FORCE, 2 * GRIPPER_FORCE],
    )
    spec.add_equality(
        type=mujoco.mjtEq.mjEQ_JOINT,
        name1=FINGER_JOINTS[1],
        name2=FINGER_JOINTS[0],
        data=[0.0, 1.0, 0.0, 0.0, 0.0] + [0.0] * 7,
    )
    if impedance:
        _add_impedance_tendons(spec)
    return PandaHandles()


def _add_arm_motors(spec: mujoco.MjSpec, limits: NDArray[np.float64] | None) -> None:
    """Torque motors on the arm joints (see :func:`add_panda`).

    Their control and force limited to ``limits`` (N m, (7,)), or unlimited (None: the
    impedance law's feed-forward, clamped by the joints' ``actuatorfrcrange``).
    """
    limited = (
        mujoco.mjtLimited.mjLIMITED_FALSE if limits is None else mujoco.mjtLimited.mjLIMITED_TRUE
    )
    for k, (joint_name, actuator_name) in enumerate(zip(ARM_JOINTS, ARM_ACTUATORS, strict=True)):
        motor = spec.add_actuator(
            name=actuator_name,
            target=joint_name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            gainprm=[1.0] + [0.0] * 9,
            biastype=mujoco.mjtBias.mjBIAS_NONE,
            ctrllimited=limited,
            forcelimited=limited,
        )
        if limits is not None:
            motor.ctrlrange = motor.forcerange = [-float(limits[k]), float(limits[k])]


def _add_impedance_tendons(spec: mujoco.MjSpec) -> None:
    """The impedance tendons and their actuators (after the gripper's, see :func:`add_panda`)."""
    for name in IMPEDANCE_TENDONS:
        tendon = spec.add_tendon(name=name)
        for joint_name in ARM_JOINTS:
            tendon.wrap_joint(joint_name, 0.0)
        stiffness = name.startswith("impedance_stiffness")
        bias = {
            "impedance_s": [0.0, -1.0, 0.0],
            "impedance_d": [0.0, 0.0, -1.0],
            "impedance_n": [0.0, 0.0, 0.0],  # gains written at every refresh
        }[name[:11]]
        spec.add_actuator(
            name=name,
            target=name,
            trntype=mujoco.mjtTrn.mjTRN_TENDON,
            dyntype=mujoco.mjtDyn.mjDYN_INTEGRATOR if stiffness else mujoco.mjtDyn.mjDYN_NONE,
            gaintype=mujoco.mjtGain.mjGAIN_FIXED,
            gainprm=[1.0] + [0.0] * 9,
            biastype=mujoco.mjtBias.mjBIAS_AFFINE,
            biasprm=bias + [0.0] * 7,
            ctrllimited=mujoco.mjtLimited.mjLIMITED_FALSE,
            forcelimited=mujoco.mjtLimited.mjLIMITED_FALSE,
        )


def make_panda_spec(
    *,
    timestep: float = 0.002,
    floor: bool = True,
    base_pos: Sequence[float] = (0.0, 0.0, 0.0),
    joint_gains: tuple[ArrayLike, ArrayLike] | None = None,
    impedance: bool = False,
) -> tuple[mujoco.MjSpec, PandaHandles]:
    """A spec with the Panda on a floor, lights and a camera; tasks add their scene to it.

    Parameters
    ----------
    timestep : float, default 0.002
        Physics time step (s).
    floor : bool, default True
        Add a ground plane at z = 0.
    base_pos : sequence of 3 floats, default (0, 0, 0)
        Position of the robot base in the world (m).
    joint_gains : (stiffness, damping), optional
        Joint PD servos instead of torque motors (see :func:`add_panda`).
    impedance : bool, default False
        The Cartesian impedance law's actuators instead of torque motors (see
        :func:`add_panda`).

    Returns
    -------
    spec : mujoco.MjSpec
        The editable spec; call ``spec.compile()`` for a model.
    handles : PandaHandles
        Names of the robot's parts.
    """
    spec = mujoco.MjSpec()
    spec.modelname = "panda"
    spec.compiler.degree = False  # every angle in this project is in radians
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # No warm start of the constraint solver: a step starts from the unconstrained
    # acceleration, not from the previous step's solution (``qacc_warmstart``, which no
    # state the env exposes holds), so that the next state is a function of the MuJoCo
    # state alone (``mjSTATE_FULLPHYSICS``). N worlds stepped by ``mujoco.rollout`` from
    # their states (lfd_envs.vector), a chunked threaded evaluation, a copied env and a
    # replay from recorded states then equal the continuous simulation bit for bit.
    # Measured: +4 % per physics step in the granular pouring (36 contacts), nothing
    # measurable in the other scenes; the throwing oracle's 25-goal costs unchanged
    # to 1e-5 m.
    spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_WARMSTART)
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    # A sky: a light gradient instead of black above the horizon (visual only).
    spec.add_texture(
        name="sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.62, 0.72, 0.86],
        rgb2=[0.95, 0.96, 0.98],
        width=256,
        height=256,
    )
    spec.worldbody.add_light(
        name="top", pos=[0.5, 0.0, 2.5], dir=[0.0, 0.0, -1.0], diffuse=[0.7, 0.7, 0.7]
    )
    spec.worldbody.add_light(
        name="side", pos=[2.0, -1.5, 1.8], dir=[-1.0, 0.8, -0.8], diffuse=[0.3, 0.3, 0.3]
    )
    if floor:
        spec.worldbody.add_geom(
            name="floor",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[3.0, 3.0, 0.05],
            rgba=[0.55, 0.57, 0.6, 1.0],
            contype=WORLD_CONTYPE,
            conaffinity=WORLD_CONAFFINITY,
        )
    spec.worldbody.add_camera(
        name="front", pos=[1.9, 0.0, 1.1], xyaxes=[0.0, 1.0, 0.0, -0.4, 0.0, 1.0]
    )
    handles = add_panda(
        spec.worldbody, pos=base_pos, spec=spec, joint_gains=joint_gains, impedance=impedance
    )
    arm_ctrl = list(HOME_QPOS) if joint_gains is not None else [0.0] * N_ARM_JOINTS
    extra = [0.0] * len(IMPEDANCE_TENDONS) if impedance else []
    spec.add_key(
        name="home",
        qpos=[*HOME_QPOS, 0.04, 0.04],
        ctrl=[*arm_ctrl, 0.04, *extra],
        act=[0.0] * 6 if impedance else [],
    )
    return spec, handles


def build_panda_model(**kwargs: object) -> mujoco.MjModel:
    """Compile the bare Panda scene of :func:`make_panda_spec` (same keyword arguments)."""
    spec, _ = make_panda_spec(**kwargs)  # type: ignore[arg-type]
    return spec.compile()


def straight_down_quat(yaw: float = 0.0) -> NDArray[np.float64]:
    """Tcp orientation (w, x, y, z) with the tool z axis pointing down, turned by ``yaw`` (rad).

    At ``yaw = 0`` this is the tcp orientation of :data:`HOME_QPOS`.
    """
    # R = Rz(yaw) Rx(pi): in the home pose the hand's -45 deg offset and q7 = pi/4 cancel.
    quat_home = np.array([0.0, 1.0, 0.0, 0.0])
    quat_yaw = np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])
    return multiply_quats(quat_yaw, quat_home)
