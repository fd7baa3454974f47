"""Off-screen (``rgb_array``, ``depth_array``) and on-screen (``human``) rendering.

Off-screen rendering uses :class:`mujoco.Renderer`; headless machines select an
OpenGL back-end with ``MUJOCO_GL=egl`` (Mesa, no GPU needed) or ``osmesa`` before
importing mujoco. ``human`` opens MuJoCo's passive viewer and needs a display.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from lfd_envs.validation import check_int

RENDER_MODES = ("rgb_array", "depth_array", "human")


@dataclass(frozen=True)
class View:
    """A fixed camera aimed at ``target`` from a direction and a distance.

    The eye sits at ``target + distance * (cos e cos a, cos e sin a, sin e)`` for azimuth
    ``a`` (degrees, counter-clockwise from the world's +x axis, seen from above) and
    elevation ``e`` (degrees above the horizontal plane); the image's up is the world's
    +z (+x for a camera looking straight down). Scenes declare their cameras this way
    (:attr:`lfd_envs.task.Task.views`) so that each says what it frames, not a rotation.
    """

    target: tuple[float, float, float]
    distance: float
    azimuth: float
    elevation: float
    fovy: float = 45.0

    def eye(self) -> NDArray[np.float64]:
        """The camera's position (m, world frame)."""
        a, e = np.radians(self.azimuth), np.radians(self.elevation)
        direction = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
        return np.asarray(self.target, dtype=np.float64) + self.distance * direction

    def xyaxes(self) -> list[float]:
        """The camera frame's x (image right) and y (image up) axes, MuJoCo's ``xyaxes``."""
        forward = np.asarray(self.target, dtype=np.float64) - self.eye()
        forward /= np.linalg.norm(forward)
        right = np.cross(forward, [0.0, 0.0, 1.0])
        if np.linalg.norm(right) < 1e-6:  # straight down (or up): the image's up is +x
            right = np.cross(forward, [1.0, 0.0, 0.0])
        right /= np.linalg.norm(right)
        return [*right.tolist(), *np.cross(right, forward).tolist()]


def add_views(spec: mujoco.MjSpec, views: Mapping[str, View]) -> None:
    """Add one fixed camera per view to ``spec``'s world body, named by its key."""
    for name, view in views.items():
        if view.distance <= 0 or not 0 < view.fovy < 180:
            raise ValueError(
                f"view {name!r}: distance must be > 0 and fovy in (0, 180) degrees, "
                f"found {view.distance} and {view.fovy}"
            )
        spec.worldbody.add_camera(
            name=name, pos=view.eye().tolist(), xyaxes=view.xyaxes(), fovy=view.fovy
        )


def display_available() -> bool:
    """Whether an on-screen window can be opened (always assumed off Linux)."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


#: What to do on a machine without a display (the hint of every rendering error).
GL_HINT = (
    "set MUJOCO_GL=egl (Mesa or a GPU's EGL; or MUJOCO_GL=osmesa) in the environment "
    "before Python imports mujoco, e.g. `MUJOCO_GL=egl python ...`"
)


def check_gl() -> None:
    """Raise a clear error where off-screen rendering cannot work, before MuJoCo's own.

    On Linux without a display, MuJoCo's default back-end (GLFW) has no OpenGL platform
    and fails deep inside ``mujoco.Renderer`` ("an OpenGL platform library has not been
    loaded"); this names the missing piece and the fix instead.

    Raises
    ------
    RuntimeError
        If ``MUJOCO_GL`` selects GLFW (or is unset) on Linux with neither ``DISPLAY`` nor
        ``WAYLAND_DISPLAY`` set.
    """
    backend = os.environ.get("MUJOCO_GL", "").lower().strip()
    if backend in ("egl", "osmesa") or display_available():
        return
    raise RuntimeError(
        f"rendering needs an OpenGL platform: MUJOCO_GL is {backend or 'unset'} (GLFW) "
        f"and there is no display (DISPLAY and WAYLAND_DISPLAY are unset); {GL_HINT}"
    )


def make_renderer(model: mujoco.MjModel, *, width: int, height: int) -> mujoco.Renderer:
    """``mujoco.Renderer(model, height, width)``, its OpenGL failures named (:func:`check_gl`)."""
    check_gl()
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except (mujoco.FatalError, ImportError, RuntimeError) as error:
        if "OpenGL" not in str(error) and "GL" not in str(error):
            raise
        raise RuntimeError(
            f"rendering could not create an OpenGL context ({error}); {GL_HINT}"
        ) from error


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
            self._renderer = make_renderer(self.model, height=self.height, width=self.width)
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


def geom_groups(
    model: mujoco.MjModel, objects: Mapping[str, tuple[str, ...]]
) -> dict[str, NDArray[np.int64]]:
    """The ids of each object's geoms: those whose names start with one of its prefixes.

    Raises
    ------
    ValueError
        If an object matches no geom (a misspelt prefix would pass every check).
    """
    names = [
        mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "" for g in range(model.ngeom)
    ]
    groups = {}
    for name, prefixes in objects.items():
        ids = [g for g, geom in enumerate(names) if geom.startswith(tuple(prefixes))]
        if not ids:
            raise ValueError(f"scene object {name!r}: no geom starts with {prefixes}")
        groups[name] = np.array(ids, dtype=np.int64)
    return groups


def framing_report(
    segmentations: list[NDArray[Any]],
    groups: Mapping[str, NDArray[np.int64]],
    *,
    floor: NDArray[np.int64] | None = None,
    isolated: Mapping[str, list[NDArray[Any]]] | None = None,
) -> dict[str, Any]:
    """How a camera frames a movement's objects, from its frames' segmentation images.

    ``isolated`` (``Recording.isolated`` of :func:`lfd_envs.video.record`) holds each
    object's images drawn alone: where given, an object's share and cut are where it lies
    in the frame, occluded or not (balls behind a pitcher's glass, an eraser under the
    hand); otherwise what shows of it.

    Returns
    -------
    dict
        Per object (``objects``): ``max_share`` and ``min_share`` of the pixels over the
        frames, and ``cut``, the share of the frames where it shows and touches the
        image's border (cut by the frame); ``max_empty``: the largest share of a frame
        that is background (sky) or ``floor``; ``shares``: every frame's share per
        object (frames x objects, in the order of ``groups``).
    """

    def masks(images: list[NDArray[Any]], ids: NDArray[np.int64]) -> list[NDArray[np.bool_]]:
        out = []
        for seg in images:
            geom = (seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM) & (seg[..., 0] >= 0)
            out.append(geom & np.isin(seg[..., 0], ids))
        return out

    names = list(groups)
    shares = np.zeros((len(segmentations), len(names)))
    cut = np.zeros(len(names))
    for k, name in enumerate(names):
        images = segmentations if isolated is None or name not in isolated else isolated[name]
        for f, mask in enumerate(masks(images, groups[name])):
            shares[f, k] = mask.mean()
            border = np.concatenate([mask[0], mask[-1], mask[:, 0], mask[:, -1]])
            cut[k] += bool(border.any())
    empty = []
    floor_masks = masks(segmentations, floor) if floor is not None else None
    for f, seg in enumerate(segmentations):
        blank = seg[..., 0] < 0
        if floor_masks is not None:
            blank = blank | floor_masks[f]
        empty.append(float(blank.mean()))
    objects = {
        name: {
            "max_share": float(shares[:, k].max()),
            "min_share": float(shares[:, k].min()),
            "cut": float(cut[k] / len(segmentations)),
        }
        for k, name in enumerate(names)
    }
    return {"objects": objects, "max_empty": max(empty), "shares": shares}
