"""Named queries on the wiping scene: the eraser's pose and pressure, the ink tiles.

:class:`WipingPhysics` is the robot's :class:`~lfd_envs.physics.Physics` plus the queries of
this scene (as dm_control's domain ``Physics`` classes), with the scene's MuJoCo indices
resolved once per model. The task reads the world only through them.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.physics import Physics

#: Names of the scene's elements (built by
#: :meth:`~lfd_envs.domains.wiping.task.WipingTask.build_scene`).
ERASER_GEOM = "eraser"  # the eraser's geom and its body
BOARD_GEOM = "whiteboard"
TOUCH_SENSOR = "eraser_touch"  # the touch sensor and its site around the eraser
INK_BODY = "ink"  # the body of the visual ink tiles, one geom per cell


class WipingPhysics(Physics):
    """A wiping scene's ``(model, data)`` with the eraser and ink queries.

    Constructed as :class:`~lfd_envs.physics.Physics` (``model``, optional ``data``), from a model
    built by :class:`~lfd_envs.domains.wiping.task.WipingTask`.

    Attributes
    ----------
    eraser_geom, eraser_body, board_geom, touch_sensor : int
        The MuJoCo ids of the eraser's geom and body, the board's geom and the eraser's
        touch sensor.
    ink_geoms : ndarray of int, shape (n_cells,)
        The ink tiles' geoms, cell by cell in row-major order (along x, then y).
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData | None = None) -> None:
        super().__init__(model, data)
        self.eraser_geom = model.geom(ERASER_GEOM).id
        self.eraser_body = model.body(ERASER_GEOM).id
        self.board_geom = model.geom(BOARD_GEOM).id
        self.touch_sensor = model.sensor(TOUCH_SENSOR).id
        ink = model.body(INK_BODY).id
        self.ink_geoms = model.body_geomadr[ink] + np.arange(model.body_geomnum[ink])
        self._wrench = np.zeros(6)

    # -------------------------------------------------------------- queries
    def contact_force(self) -> float:
        """Total normal force (N) between the eraser and the board."""
        data = self.data
        contacts = data.contact
        eraser, board = self.eraser_geom, self.board_geom
        first, second = contacts.geom1, contacts.geom2
        pairs = np.flatnonzero(
            ((first == eraser) & (second == board)) | ((first == board) & (second == eraser))
        )
        total = 0.0
        for i in pairs:
            mujoco.mj_contactForce(self.model, data, int(i), self._wrench)
            total += self._wrench[0]
        return total

    def touch_history(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The touch sensor's stored samples ``(times, forces)`` (s, N), oldest first.

        The normal force of every contact around the eraser at each of the last physics
        steps (:meth:`~lfd_envs.physics.Physics.sensor_history`).
        """
        return self.sensor_history(self.touch_sensor)

    def eraser_center(self) -> NDArray[np.float64]:
        """World (x, y) of the eraser's centre (m), shape (2,)."""
        return self.data.xpos[self.eraser_body, :2].copy()

    def eraser_axis(self) -> NDArray[np.float64]:
        """Unit direction (2,) of the eraser's long axis in the board plane (world x, y).

        The body's x axis is the eraser's long axis (the capsule geom's frame has its z
        axis along the capsule instead).
        """
        xmat = self.data.xmat[self.eraser_body].reshape(3, 3)
        return xmat[:2, 0] / (np.linalg.norm(xmat[:2, 0]) or 1.0)

    # ---------------------------------------------------------------- scene
    def show_ink(self, ink: ArrayLike) -> None:
        """Show the tiles of the inked cells (``ink``, bool of shape (20, 40)), hide the rest."""
        self.model.geom_rgba[self.ink_geoms, 3] = np.asarray(ink).ravel().astype(float)
