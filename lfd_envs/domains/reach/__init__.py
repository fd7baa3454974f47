"""A minimal example domain: bring the tool centre point to a target (not registered).

It shows how a task and its teacher are written and lets the generic environment,
execution and runner tests exercise the base machinery independently of the real tasks.
"""

from lfd_envs.domains.reach.oracle import ReachOracle
from lfd_envs.domains.reach.task import ReachTask

__all__ = ["ReachOracle", "ReachTask"]
