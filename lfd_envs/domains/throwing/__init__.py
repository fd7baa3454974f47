"""Waste throwing (thesis chapter 5, Section 5.5.1): put a can down on a floor goal, or throw it.

* :mod:`~lfd_envs.domains.throwing.physics`: :class:`ThrowingPhysics`, the scene's queries
  (the can's position, velocity and contacts; the grasp weld);
* :mod:`~lfd_envs.domains.throwing.task`: :class:`ThrowingTask` (the can, the goal space G,
  the thesis's evaluation grid :func:`evaluation_goals`);
* :mod:`~lfd_envs.domains.throwing.oracle`: :class:`ThrowingOracle`, which places or throws;
* :mod:`~lfd_envs.domains.throwing.database`: the 200 placing and 260 throwing
  demonstrations.
"""

from __future__ import annotations

from typing import Any

from lfd_envs.domains.throwing.database import (
    TRAJECTORY_COLUMNS,
    ThrowingDatabase,
    make_throwing_database,
    throwing_goals,
)
from lfd_envs.domains.throwing.oracle import ThrowingOracle, movement_time
from lfd_envs.domains.throwing.physics import ThrowingPhysics
from lfd_envs.domains.throwing.task import (
    CAN_COLUMNS,
    GOAL_HIGH,
    GOAL_LOW,
    N_MOVEMENT,
    PLACE_RADIUS,
    ThrowingTask,
    evaluation_goals,
)
from lfd_envs.environment import LfdEnv


def make_throwing(**env_kwargs: Any) -> LfdEnv:
    """``lfd/PandaThrowing-v1``: bring a held can to a goal on the floor by placing or throwing.

    ## Description
    The Panda stands on the floor holding a drinks can (radius 3.3 cm, half-height 6.1 cm,
    15 g) from above. In front of it a goal space G lies on the floor, partly within reach
    (goals closer than 0.70 m to the base: the can can be put down) and partly beyond (the
    can must be thrown). Thesis chapter 5, Section 5.5.1. The gripper opens at one fixed
    sample shared by every movement (sample 420, 1.75 s), so a movement is fully described
    by the 7 joint angles. Holding is a weld between hand and can, switched off at the
    release; the can collides with the floor only, with rolling friction so that a landed
    can rolls a little and stops. The movement (``lfd_envs.execute``) is the 7 joint angles
    (columns ``joint1 ... joint7``, rad) at 240 Hz, 639 samples (2.658 s, the thesis's T),
    tracked by the joint PD controller with gravity compensation and the movement's
    acceleration fed forward; after the movement the arm holds its last posture until the
    can rests. The recorded trajectory adds the can's position (``can_x, can_y, can_z``).

    ## Context
    | index | meaning | unit | range |
    |---|---|---|---|
    | 0-1 | goal (x, y) on the floor (base at the origin) | m | [0.3, 1.3] x [-0.35, 0.35] |

    ## Action Space
    ``Box(-1, 1, (7,), float32)``, one action per 1/240 s:

    | index | meaning | unit | range |
    |---|---|---|---|
    | 0-6 | joint targets, linear onto each joint's range (rate: velocity limit) | 1 | [-1, 1] |

    ## Observation Space
    ``Box((24,), float32)``:

    | index | meaning | unit | range |
    |---|---|---|---|
    | 0-6 | joint angles joint1 ... joint7 | rad | joint limits |
    | 7-13 | joint velocities | rad/s | 3 x velocity limits |
    | 14-16 | can position | m | [-3, 3] x [-3, 3] x [-0.5, 3] |
    | 17-19 | can linear velocity | m/s | [-20, 20] |
    | 20-21 | the goal | m | G |
    | 22 | time / movement duration (2.658 s) | 1 | [0, 1.88] |
    | 23 | 1 once the can is released, else 0 | 1 | [0, 1] |

    ## Rewards
    ``progress``: the decrease of the can-goal distance on the floor during the step (m,
    in ``info["reward_progress"]``), so that the return is ``d_start - task_cost`` with
    ``d_start`` the distance at reset.

    ## Starting State
    The arm at a fixed start posture in the x-z plane, the can held in front 0.75 m high,
    at rest; nothing is random (the reset seed only samples a goal when none is given).

    ## Episode End
    Terminated once the movement is over and the released can has rested for 0.1 s (speed
    below 0.02 m/s and angular speed below 0.3 rad/s, upright or on its side within 3 mm of
    its height); truncated at 5 s (1200 steps). Task cost: the distance (m) on the floor
    between the goal and the can's final position: the can at the movement's last sample
    T (2.658 s, the thesis's ``tau^{obj, t=T}``) when it lies within 1 cm of where it comes
    to rest, else the resting position. ``info`` at the end: ``final_position`` (x, y, z),
    ``final_rule`` ("at T" or "resting"), ``landing_position``, ``position_at_T``,
    ``resting_position``, ``goal``, ``mode`` ("placed" or "thrown": free
    fall of more than 0.08 s after release), ``landing_time`` (s from the episode start to
    the can's first floor contact after release, NaN if none), ``flight_time``,
    ``can_at_rest``, ``is_success`` (cost below 0.05 m).

    ## Arguments
    ``gym.make("lfd/PandaThrowing-v1", render_mode=None, width=480, height=480,
    camera=None)``: the renderer's mode, image size and camera (``"task"`` by default: the
    arm, the can and the goal area; ``"side"`` (the throw's arc), ``"top"``, ``"front"``).

    ## Version History
    * v1: the final position is the can at T when it rests there; a can rests only in a
      stable pose (in v0 a can balanced on its rim could "rest" and fall seconds later).
    * v0 (removed): scored where the can rested by speed alone; its results are not
      comparable with v1's.
    """
    return LfdEnv(ThrowingTask(), oracle=ThrowingOracle, **env_kwargs)


__all__ = [
    "CAN_COLUMNS",
    "GOAL_HIGH",
    "GOAL_LOW",
    "N_MOVEMENT",
    "PLACE_RADIUS",
    "TRAJECTORY_COLUMNS",
    "ThrowingDatabase",
    "ThrowingOracle",
    "ThrowingPhysics",
    "ThrowingTask",
    "evaluation_goals",
    "make_throwing",
    "make_throwing_database",
    "movement_time",
    "throwing_goals",
]
