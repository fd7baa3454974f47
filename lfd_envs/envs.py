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


def make_pouring(context_dims: int, **env_kwargs: Any) -> LfdEnv:
    """``lfd/PandaPouring{1,2,3}D-v0``: see :class:`lfd_envs.tasks.pouring.PouringTask`."""
    from lfd_envs.oracles.pouring import PouringOracle
    from lfd_envs.tasks.pouring import PouringTask

    return LfdEnv(PouringTask(context_dims), oracle=PouringOracle, **env_kwargs)


def make_pouring_1d(**env_kwargs: Any) -> LfdEnv:
    """``lfd/PandaPouring1D-v0``: context = pitcher fill."""
    return make_pouring(1, **env_kwargs)


def make_pouring_2d(**env_kwargs: Any) -> LfdEnv:
    """``lfd/PandaPouring2D-v0``: context = (pitcher fill, desired mug fill)."""
    return make_pouring(2, **env_kwargs)


def make_pouring_3d(**env_kwargs: Any) -> LfdEnv:
    """``lfd/PandaPouring3D-v0``: context = (pitcher fill, desired mug fill, grasp height)."""
    return make_pouring(3, **env_kwargs)


def make_throwing(**env_kwargs: Any) -> LfdEnv:
    """``lfd/PandaThrowing-v0``: see :class:`lfd_envs.tasks.throwing.ThrowingTask`."""
    from lfd_envs.oracles.throwing import ThrowingOracle
    from lfd_envs.tasks.throwing import ThrowingTask

    return LfdEnv(ThrowingTask(), oracle=ThrowingOracle, **env_kwargs)
