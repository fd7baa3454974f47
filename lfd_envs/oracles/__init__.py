"""Scripted teachers: each oracle plays the human demonstrator of one task."""

from lfd_envs.oracles.base import Oracle
from lfd_envs.oracles.reach import ReachOracle, minimum_jerk

__all__ = ["Oracle", "ReachOracle", "minimum_jerk"]
