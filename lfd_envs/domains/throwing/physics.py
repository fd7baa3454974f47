"""Named queries on the throwing scene: where the can is, how it moves, what it touches.

:class:`ThrowingPhysics` is the robot's :class:`~lfd_envs.physics.Physics` plus the queries
and the few state changes of this scene (the can's free joint, the grasp weld, the goal
marker), as dm_control's domain ``Physics`` classes, with the scene's MuJoCo indices
resolved once per model. The task reads and changes the world only through them.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.physics import Physics

#: Names of the scene's elements (built by
#: :meth:`~lfd_envs.domains.throwing.task.ThrowingTask.build_scene`).
CAN = "can"  # the body, its free joint and its geom
GRASP = "grasp"  # the weld equality between the hand and the can
GOAL_SITE = "goal"


class ThrowingPhysics(Physics):
    """A throwing scene's ``(model, data)`` with the can's queries.

    Constructed as :class:`~lfd_envs.physics.Physics` (``model``, optional ``data``), from a model
    built by :class:`~lfd_envs.domains.throwing.task.ThrowingTask`.

    Attributes
    ----------
    can_body, can_geom, grasp_weld, goal_site : int
        The MuJoCo ids of the can's body and geom, of the grasp weld and the goal marker.
    can_qpos, can_dof : int
        The can's free joint: first entry of its position (x, y, z, then the quaternion) in
        ``qpos`` and of its velocity (linear, then angular) in ``qvel``.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData | None = None) -> None:
        super().__init__(model, data)
        joint = model.joint(CAN)
        self.can_body = model.body(CAN).id
        self.can_geom = model.geom(CAN).id
        self.can_qpos = int(joint.qposadr[0])
        self.can_dof = int(joint.dofadr[0])
        self.grasp_weld = model.equality(GRASP).id
        self.goal_site = model.site(GOAL_SITE).id

    # -------------------------------------------------------------- queries
    def can_position(self) -> NDArray[np.float64]:
        """World position of the can's centre (m), shape (3,), from the kinematics."""
        return self.data.xpos[self.can_body].copy()

    def can_state_position(self) -> NDArray[np.float64]:
        """The can's position in the simulation state (its free joint, m), as rollouts see it."""
        qpos = self.can_qpos
        return self.data.qpos[qpos : qpos + 3].copy()

    def can_velocity(self) -> NDArray[np.float64]:
        """The can's linear (m/s) and angular (rad/s) velocity, shape (6,) (free joint)."""
        dof = self.can_dof
        return self.data.qvel[dof : dof + 6].copy()

    def floor_distance(self, goal: ArrayLike) -> float:
        """Distance on the floor between the can's centre and ``goal`` (x, y; m)."""
        x, y = self.data.xpos[self.can_body, :2]
        goal = np.asarray(goal)
        return float(np.hypot(x - goal[0], y - goal[1]))

    def can_touches_floor(self) -> bool:
        """Whether the can has a contact in the current state (it collides with the floor only).

        Runs MuJoCo's collision detection on the current state (``mj_collision``, after the
        kinematics that :func:`~lfd_envs.control.tracking.track` leaves): what a period's
        stepping leaves in ``data.contact`` are the contacts of its last step's start, which
        a rollout of the period (:mod:`lfd_envs.vector`) does not give; the state does.
        """
        mujoco.mj_collision(self.model, self.data)
        contacts = self.data.contact
        geom = self.can_geom
        return bool(np.any((contacts.geom1 == geom) | (contacts.geom2 == geom)))

    # ---------------------------------------------------------------- state
    def set_grasp(self, active: bool) -> None:
        """Switch the weld that holds the can in the hand on or off."""
        self.data.eq_active[self.grasp_weld] = 1 if active else 0

    def place_can(self, position: ArrayLike, quat: ArrayLike) -> None:
        """Put the can at a world position and orientation (w, x, y, z), at rest."""
        qpos, dof = self.can_qpos, self.can_dof
        self.data.qpos[qpos : qpos + 3] = position
        self.data.qpos[qpos + 3 : qpos + 7] = quat
        self.data.qvel[dof : dof + 6] = 0.0

    def show_goal(self, goal: ArrayLike) -> None:
        """Move the goal marker to ``goal`` (x, y; m) on the floor."""
        self.model.site_pos[self.goal_site, :2] = goal
