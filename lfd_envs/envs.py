"""Factories of the registered environments (the entry points of :mod:`lfd_envs.registration`).

Each factory splits its keyword arguments between the task (e.g. ``episode_duration``)
and the environment (``render_mode``, ``width``, ``height``, ``camera``).
"""

from __future__ import annotations

from typing import Any

from lfd_envs.env import LfdEnv


def make_wiping(
    *, episode_duration: float = 20.0, press_force: float = 10.0, **env_kwargs: Any
) -> LfdEnv:
    """``lfd/PandaWiping-v0``: see :class:`lfd_envs.tasks.wiping.WipingTask`."""
    from lfd_envs.oracles.rhythmic import RhythmicOracle
    from lfd_envs.tasks.wiping import WipingTask

    task = WipingTask(episode_duration=episode_duration, press_force=press_force)
    return LfdEnv(task, oracle=RhythmicOracle, **env_kwargs)
