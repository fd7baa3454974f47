"""Off-screen (``rgb_array``, ``depth_array``) and on-screen (``human``) rendering.

Off-screen rendering uses :class:`mujoco.Renderer`; headless machines select an
OpenGL back-end with ``MUJOCO_GL=egl`` (Mesa, no GPU needed) or ``osmesa`` before
importing mujoco. ``human`` opens MuJoCo's passive viewer and needs a display.
"""

from __future__ import annotations

import os
import sys
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from lfd_envs.validation import check_int

RENDER_MODES = ("rgb_array", "depth_array", "human")


def display_available() -> bool:
    """Whether an on-screen window can be opened (always assumed off Linux)."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def check_image_size(
    model: mujoco.MjModel, width: Any, height: Any, *, offscreen: bool
) -> tuple[int, int]:
    """``(width, height)`` as ints of at least one pixel, within the off-screen buffer.

    MuJoCo renders off-screen into a buffer of ``model.vis.global_.offwidth`` by
    ``offheight`` pixels (set by the model, 1280 x 960 for the Panda scenes) and fails late
    (or draws an empty image) for sizes outside ``[1, offwidth] x [1, offheight]``; the
    on-screen viewer (``offscreen=False``) has no upper limit.

    Raises
    ------
    TypeError
        If a size is not an integer (a bool, a float with a fraction, a string).
    ValueError
        If a size is outside its valid range, naming the range.
    """
    limits = (model.vis.global_.offwidth, model.vis.global_.offheight)
    sizes = []
    for name, value, limit in zip(("width", "height"), (width, height), limits, strict=True):
        size = check_int(value, name=name)
        if size < 1 or (offscreen and size > limit):
            valid = f"[1, {limit}] (the model's off-screen buffer)" if offscreen else ">= 1"
            raise ValueError(f"{name} must be {valid} pixels, found {size}")
        sizes.append(size)
    return sizes[0], sizes[1]


class SceneRenderer:
    """Renders a model's state from a named camera.

    Parameters
    ----------
    model : mujoco.MjModel
        The scene.
    mode : {"rgb_array", "depth_array", "human"}
        What :meth:`render` returns (an image, a depth map in metres, or None).
    width, height : int
        Image size in pixels (off-screen modes).
    camera : str
        Name of the camera to render from.
    """

    def __init__(
        self, model: mujoco.MjModel, mode: str, *, width: int, height: int, camera: str
    ) -> None:
        if mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be one of {RENDER_MODES} or None, found {mode!r}")
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise ValueError(f"the model has no camera named {camera!r}")
        width, height = check_image_size(model, width, height, offscreen=mode != "human")
        if mode == "human" and not display_available():
            raise RuntimeError(
                "render_mode='human' needs a display (DISPLAY or WAYLAND_DISPLAY is unset); "
                "use render_mode='rgb_array' with MUJOCO_GL=egl on headless machines"
            )
        self.model = model
        self.mode = mode
        self.width = width
        self.height = height
        self.camera = camera
        self._renderer: mujoco.Renderer | None = None
        self._viewer: Any = None

    def __getstate__(self) -> dict[str, Any]:
        """The state to copy: an env's copy renders with an OpenGL context of its own.

        MuJoCo's renderer and viewer cannot be copied (their OpenGL context is not
        picklable); a copy makes its own at its first :meth:`render`.
        """
        return {**self.__dict__, "_renderer": None, "_viewer": None}

    def render(self, data: mujoco.MjData) -> NDArray[Any] | None:
        """An image of ``data`` (uint8 (H, W, 3) or float32 (H, W)), or None for ``human``."""
        if self.mode == "human":
            if self._viewer is None:
                from mujoco import viewer

                self._viewer = viewer.launch_passive(self.model, data)
            self._viewer.sync()
            return None
        if self._renderer is None:
            self._renderer = mujoco.Renderer(self.model, height=self.height, width=self.width)
            if self.mode == "depth_array":
                self._renderer.enable_depth_rendering()
        self._renderer.update_scene(data, camera=self.camera)
        image = self._renderer.render()
        return np.array(image, copy=True)

    def close(self) -> None:
        """Release the OpenGL context or the viewer window."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
