"""Control of the Panda: references, torque controllers, the tracking loop and IK.

* :mod:`~lfd_envs.control.reference`: what the controllers track (:class:`Reference`,
  splined from a joint- or task-space trajectory), :func:`minimum_jerk`;
* :mod:`~lfd_envs.control.joint`: joint PD with gravity/Coriolis compensation;
* :mod:`~lfd_envs.control.impedance`: Cartesian impedance with null-space posture;
* :mod:`~lfd_envs.control.tracking`: :func:`track`, the only loop that steps physics
  under control;
* :mod:`~lfd_envs.control.ik`: damped-least-squares IK (start poses);
* :mod:`~lfd_envs.control.performance`: circle tracking and step responses.
"""

from lfd_envs.control.ik import IKResult, solve_ik
from lfd_envs.control.impedance import ImpedanceGains, cartesian_impedance_torques
from lfd_envs.control.joint import (
    DEFAULT_JOINT_DAMPING,
    DEFAULT_JOINT_STIFFNESS,
    clip_torques,
    joint_pd_torques,
)
from lfd_envs.control.reference import Reference, Setpoints, Space, hold, minimum_jerk
from lfd_envs.control.tracking import ControllerSettings, TrackingOutcome, track

__all__ = [
    "DEFAULT_JOINT_DAMPING",
    "DEFAULT_JOINT_STIFFNESS",
    "ControllerSettings",
    "IKResult",
    "ImpedanceGains",
    "Reference",
    "Setpoints",
    "Space",
    "TrackingOutcome",
    "cartesian_impedance_torques",
    "clip_torques",
    "hold",
    "joint_pd_torques",
    "minimum_jerk",
    "solve_ik",
    "track",
]
