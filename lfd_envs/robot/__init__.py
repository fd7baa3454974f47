"""The Franka Emika Panda: its MuJoCo model and its reference kinematics."""

from lfd_envs.robot.kinematics import flange_pose, forward_kinematics
from lfd_envs.robot.panda import (
    ARM_JOINTS,
    HOME_QPOS,
    JOINT_LIMITS,
    TORQUE_LIMITS,
    VELOCITY_LIMITS,
    PandaHandles,
    add_panda,
    build_panda_model,
    make_panda_spec,
    straight_down_quat,
)

__all__ = [
    "ARM_JOINTS",
    "HOME_QPOS",
    "JOINT_LIMITS",
    "TORQUE_LIMITS",
    "VELOCITY_LIMITS",
    "PandaHandles",
    "add_panda",
    "build_panda_model",
    "flange_pose",
    "forward_kinematics",
    "make_panda_spec",
    "straight_down_quat",
]
