"""Simulated Franka Panda environments for learning from demonstration.

Importing this package registers its environments with Gymnasium under the
namespace ``lfd`` (see :mod:`lfd_envs.registration`).
"""

from lfd_envs.env import LfdEnv
from lfd_envs.execution import execute
from lfd_envs.oracles.base import Oracle
from lfd_envs.records import Demonstration, Rollout, Trajectory
from lfd_envs.registration import register_envs, registered_ids
from lfd_envs.task import Task, validate_context

register_envs()

__version__ = "0.1.0"

__all__ = [
    "Demonstration",
    "LfdEnv",
    "Oracle",
    "Rollout",
    "Task",
    "Trajectory",
    "execute",
    "register_envs",
    "registered_ids",
    "validate_context",
]
