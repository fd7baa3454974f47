"""The teacher of the example :class:`~lfd_envs.domains.reach.ReachTask`."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from lfd_envs.control.reference import minimum_jerk
from lfd_envs.environment import unwrap
from lfd_envs.execution import execute
from lfd_envs.records import TCP_POSITION_COLUMNS, Demonstration, Trajectory


class ReachOracle:
    """Reaches the target along a straight minimum-jerk path.

    Human-like variability: the movement duration is drawn uniformly in
    [1.5, 2.5] s from the ``rng`` passed to :meth:`demonstrate`.

    Parameters
    ----------
    env : gymnasium.Env
        An environment of :class:`~lfd_envs.domains.reach.ReachTask`; the oracle executes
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
