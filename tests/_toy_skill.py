"""A toy throwing skill: two 'joints' whose swing sets where the 'object' ends.

The chapter-5 agents learn it in their tests (``tests/agents/learners/test_arbitration.py``)
and in the fuzz cases (``tests/fuzz/cases.py``), each at its own number of samples and
model size.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from lfd_agents import Result
from lfd_agents.core.protocol import BaseAgent, Query
from lfd_agents.primitives.movement_model import RobotObjectProMP
from lfd_envs.records import Rollout, Trajectory

#: Recorded columns: the two 'joints', then the object's position.
COLUMNS = ("q1", "q2", "obj_x", "obj_y")
#: The goal space G.
GOAL_LOW, GOAL_HIGH = np.array([0.0, -1.0]), np.array([2.0, 1.0])


def skill_demonstration(goal: np.ndarray, time: np.ndarray, query: Query | None = None) -> Result:
    """The teacher's throw to ``goal`` sampled at ``time``: the object ends at the goal."""
    s = np.sin(np.pi * time / 2) ** 2
    values = np.column_stack([0.8 * goal[0] * s, 0.5 * goal[1] * s, np.outer(s, goal)])
    return Result(query, Rollout(goal, Trajectory(time, values, COLUMNS), 0.0))


def skill_agent(
    cls: type[BaseAgent], time: np.ndarray, *, n_basis: int, n_evaluations: int, **kwargs: Any
) -> Any:
    """A chapter-5 agent ``cls`` on the toy skill, seeded 0 (``kwargs`` are ``cls``'s)."""
    return cls(
        goal_low=GOAL_LOW,
        goal_high=GOAL_HIGH,
        columns=COLUMNS,
        n_robot_dims=2,
        time=time,
        model=RobotObjectProMP(n_robot_dims=2, n_basis=n_basis),
        n_evaluations=n_evaluations,
        random_state=0,
        **kwargs,
    )
