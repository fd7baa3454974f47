"""Tasks: the worlds the robot learns in (scene, context, observation, reward, cost)."""

from lfd_envs.tasks.reach import ReachTask

__all__ = ["ReachTask"]
