"""Frames and videos of whole movements: a demonstration or a learned movement, as seen.

:func:`record` tracks a movement (or asks the env's oracle for a demonstration) with
:func:`lfd_envs.execute` and renders one frame every ``every`` control periods from a named
camera (optionally with the segmentation image: the geom under every pixel, which the
camera tests read); :func:`write_video` writes frames to an MP4 (H.264) or a GIF with
imageio and its bundled ffmpeg (the ``video`` extra: ``pip install "lfd-panda[video]"``).
``lfd video <env-id>`` is the command line's way to both.

Rendering needs an OpenGL platform: ``MUJOCO_GL=egl`` (or ``osmesa``) on a machine without
a display; :func:`lfd_envs.rendering.check_gl` names what is missing.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.environment import LfdEnv, unwrap
from lfd_envs.execution import execute
from lfd_envs.records import Rollout, Trajectory
from lfd_envs.rendering import check_gl, check_image_size, make_renderer
from lfd_envs.validation import check_int


@dataclass
class Recording:
    """What :func:`record` saw: the frames, their times and the rollout they show."""

    frames: list[NDArray[np.uint8]]
    times: list[float]
    rollout: Rollout
    fps: float
    segmentations: list[NDArray[np.int32]] = field(default_factory=list)
    #: Per object of ``record(isolate=...)``: its segmentation images drawn alone (every
    #: other geom hidden), which show where it is in the frame even when occluded.
    isolated: dict[str, list[NDArray[np.int32]]] = field(default_factory=dict)


class _FrameGrabber:
    """Renders ``base``'s state every ``every`` periods (``on_period`` of ``execute``)."""

    def __init__(
        self,
        base: LfdEnv,
        camera: str,
        width: int,
        height: int,
        every: int,
        segmentation: bool,
        isolate: Mapping[str, NDArray[np.int64]],
    ) -> None:
        if mujoco.mj_name2id(base.model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            cameras = [
                mujoco.mj_id2name(base.model, mujoco.mjtObj.mjOBJ_CAMERA, c)
                for c in range(base.model.ncam)
            ]
            raise ValueError(f"camera must be one of the scene's {cameras}, found {camera!r}")
        self.base, self.camera, self.every = base, camera, every
        self.renderer = make_renderer(base.model, height=height, width=width)
        wanted = segmentation or bool(isolate)
        self.segmenter = make_renderer(base.model, height=height, width=width) if wanted else None
        if self.segmenter is not None:
            self.segmenter.enable_segmentation_rendering()
        self.segmentation = segmentation
        self.count = 0
        self.frames: list[NDArray[np.uint8]] = []
        self.times: list[float] = []
        self.segmentations: list[NDArray[np.int32]] = []
        self.isolate = dict(isolate)
        self.isolated: dict[str, list[NDArray[np.int32]]] = {name: [] for name in isolate}

    def __call__(self, base: LfdEnv) -> None:
        if self.count % self.every == 0:
            base.task.before_render(base.physics)
            self.renderer.update_scene(base.data, camera=self.camera)
            self.frames.append(np.array(self.renderer.render(), copy=True))
            self.times.append(float(base.physics.time))
            if self.segmentation and self.segmenter is not None:
                self.segmenter.update_scene(base.data, camera=self.camera)
                self.segmentations.append(np.array(self.segmenter.render(), copy=True))
            for name, geoms in self.isolate.items():
                self.isolated[name].append(self._alone(base, geoms))
        self.count += 1

    def _alone(self, base: LfdEnv, geoms: NDArray[np.int64]) -> NDArray[np.int32]:
        """The segmentation image with only ``geoms`` drawn (MuJoCo skips alpha-0 geoms)."""
        assert self.segmenter is not None
        rgba = base.model.geom_rgba
        saved = rgba[:, 3].copy()
        keep = np.zeros(len(saved), dtype=bool)
        keep[geoms] = True
        rgba[~keep, 3] = 0.0
        rgba[keep, 3] = np.maximum(saved[keep], 1e-3)  # drawn even where see-through
        try:
            self.segmenter.update_scene(base.data, camera=self.camera)
            return np.array(self.segmenter.render(), copy=True)
        finally:
            rgba[:, 3] = saved

    def close(self) -> None:
        self.renderer.close()
        if self.segmenter is not None:
            self.segmenter.close()


def record(
    env: gym.Env[Any, Any],
    movement: Trajectory | None = None,
    context: ArrayLike | None = None,
    *,
    seed: int = 0,
    camera: str | None = None,
    width: int = 480,
    height: int = 480,
    every: int = 1,
    segmentation: bool = False,
    isolate: Mapping[str, NDArray[np.int64]] | None = None,
) -> Recording:
    """Frames of ``movement`` (or of the oracle's demonstration) executed at ``context``.

    Parameters
    ----------
    env : gymnasium.Env
        An lfd_envs environment (any render mode: the frames have their own renderer).
    movement : Trajectory, optional
        The movement to execute; by default the env's oracle demonstrates ``context``
        (with ``numpy.random.default_rng(seed)``) and its commanded movement is shown.
    context : array-like, optional
        The episode's context; the centre of the env's context box by default.
    seed : int, default 0
        The reset's seed (and the oracle's).
    camera : str, optional
        A camera of the scene; the task's default camera by default.
    width, height : int, default 480
        Frame size in pixels (within the model's off-screen buffer).
    every : int, default 1
        One frame every ``every`` control periods (the first after the reset).
    segmentation : bool, default False
        Also render the segmentation image of each frame (object id and type per pixel).
    isolate : mapping of str to array of int, optional
        Objects by their geom ids (:func:`lfd_envs.rendering.geom_groups`): each also
        rendered alone, every other geom hidden, in every frame's segmentation
        (``Recording.isolated``): where it lies in the frame, occluded or not.

    Returns
    -------
    Recording
        Frames, times (s), the rollout and the frames' rate (``fps``).
    """
    base = unwrap(env)
    check_gl()
    every = check_int(every, name="every")
    if every < 1:
        raise ValueError(f"every must be >= 1 control period, found {every}")
    width, height = check_image_size(base.model, width, height, offscreen=True)
    space = base.task.context_space
    ctx = (space.low + space.high) / 2 if context is None else np.asarray(context, dtype=float)
    if movement is None:
        if base.oracle is None:
            raise ValueError(f"{base.task.name}: no oracle to demonstrate; pass a movement")
        shown = base.oracle.demonstrate(ctx, np.random.default_rng(seed)).commanded
        if shown is None:
            raise ValueError(
                f"{base.task.name}: the oracle's demonstration has no commanded movement to "
                "show; pass a movement"
            )
        movement = shown
    grabber = _FrameGrabber(
        base, base.task.default_camera if camera is None else camera, width, height, every,
        segmentation, {} if isolate is None else isolate,
    )  # fmt: skip
    try:
        rollout = execute(env, movement, context=ctx, seed=seed, on_period=grabber)
    finally:
        grabber.close()
    return Recording(
        grabber.frames, grabber.times, rollout, 1.0 / (every * base.task.control_dt),
        grabber.segmentations, grabber.isolated,
    )  # fmt: skip


def write_video(frames: list[NDArray[np.uint8]], path: str | Path, fps: float) -> Path:
    """Write ``frames`` to ``path``: an MP4 (H.264, yuv420p) or, for ``.gif``, a GIF.

    Needs imageio and imageio-ffmpeg (the ``video`` extra); raises ``ImportError``
    naming them otherwise.
    """
    try:
        import imageio.v3 as iio
    except ImportError as error:  # pragma: no cover - exercised without the extra
        raise ImportError(
            'writing videos needs imageio and imageio-ffmpeg: pip install "lfd-panda[video]"'
        ) from error
    if not frames:
        raise ValueError("write_video: no frames to write")
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    if target.suffix.lower() == ".gif":
        iio.imwrite(target, np.stack(frames), duration=1000.0 / fps, loop=0)
        return target
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError as error:  # pragma: no cover - exercised without the extra
        raise ImportError(
            'writing MP4 needs imageio-ffmpeg (its bundled ffmpeg): pip install "lfd-panda[video]"'
        ) from error
    _write_ffmpeg(frames, target, fps)
    return target


def _write_ffmpeg(frames: list[NDArray[np.uint8]], target: Path, fps: float) -> None:
    import imageio_ffmpeg

    height, width = frames[0].shape[:2]
    writer = imageio_ffmpeg.write_frames(
        str(target),
        (width, height),
        fps=fps,
        codec="libx264",
        pix_fmt_out="yuv420p",
        quality=None,
        output_params=["-crf", "28", "-preset", "slow"],
        macro_block_size=16,
    )
    writer.send(None)
    for frame in frames:
        writer.send(np.ascontiguousarray(frame))
    writer.close()
