"""The teacher of the example :class:`~lfd_envs.tasks.ReachTask`."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.env import unwrap
from lfd_envs.execution import execute
from lfd_envs.records import TCP_POSITION_COLUMNS, Demonstration, Trajectory


def minimum_jerk(start: ArrayLike, goal: ArrayLike, fraction: ArrayLike) -> NDArray[np.float64]:
    """Minimum-jerk interpolation ``start + (goal - start) (10 s^3 - 15 s^4 + 6 s^5)``.

    Parameters
    ----------
    start, goal : array-like of shape (d,)
        End points.
    fraction : array-like of shape (n,)
        Normalised time in [0, 1] (clipped).

    Returns
    -------
    ndarray of shape (n, d)
    """
    s = np.clip(np.asarray(fraction, dtype=np.float64), 0.0, 1.0)[:, None]
    blend = 10 * s**3 - 15 * s**4 + 6 * s**5
    start = np.asarray(start, dtype=np.float64)
    return start + (np.asarray(goal, dtype=np.float64) - start) * blend


class ReachOracle:
    """Reaches the target along a straight minimum-jerk path.

    Human-like variability: the movement duration is drawn uniformly in
    [1.5, 2.5] s from the ``rng`` passed to :meth:`demonstrate`.

    Parameters
    ----------
    env : gymnasium.Env
        An environment of :class:`~lfd_envs.tasks.ReachTask`; the oracle executes
        its movements there.
    """

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        self.env = env

    def demonstrate(self, context: ArrayLike, rng: np.random.Generator) -> Demonstration:
        """A recorded reaching movement to ``context``."""
        base = unwrap(self.env)
        base.reset(options={"context": context})
        start = base.physics.tcp_pos()
        duration = rng.uniform(1.5, 2.5)
        dt = base.task.control_dt
        time = np.arange(0.0, duration + dt / 2, dt)
        path = minimum_jerk(start, base.context, time / duration)
        movement = Trajectory(time, path, TCP_POSITION_COLUMNS)
        return execute(self.env, movement, context=context)
