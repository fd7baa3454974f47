"""Simulated Franka Panda environments for learning from demonstration.

Importing this package registers its environments with Gymnasium under the
namespace ``lfd`` (see :mod:`lfd_envs.registration`).
"""

from lfd_envs.context_box import validate_context
from lfd_envs.environment import LfdEnv
from lfd_envs.execution import execute
from lfd_envs.oracle import Oracle
from lfd_envs.records import Demonstration, Rollout, Trajectory
from lfd_envs.registration import describe, register_envs, registered_ids
from lfd_envs.task import Task

register_envs()

__version__ = "0.1.0"

__all__ = [
    "Demonstration",
    "LfdEnv",
    "Oracle",
    "Rollout",
    "Task",
    "Trajectory",
    "describe",
    "execute",
    "register_envs",
    "registered_ids",
    "validate_context",
]
