"""A short video of every id: the oracle's demonstration of its context box's centre.

    MUJOCO_GL=egl python scripts/record_videos.py [--quick] [--ids ...] [--out docs/media]

Each id's default camera (the scene's ``task`` view), about 30 frames per second at most
(one frame every ``round(control rate / 30)`` periods), 480 x 480, H.264 with imageio's
bundled ffmpeg (:func:`lfd_envs.video.write_video`; the ``video`` extra), written to
``<out>/<Name>.mp4`` (the README and the environment pages link them). Prints each
file's size (the README keeps each below 2 MB). ``--quick``: one id, 160 x 160, to a
temporary folder by default.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
from _common import output_dir, script_parser, write_json

import lfd_envs
from lfd_envs.environment import unwrap
from lfd_envs.video import record, write_video


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output/videos", jobs=None)
    parser.add_argument("--ids", nargs="*", help="env ids (default: every registered id)")
    args = parser.parse_args(argv)
    ids = args.ids or lfd_envs.registered_ids()
    size = 160 if args.quick else 480
    if args.quick and not args.ids:
        ids = ids[-1:]
    out = output_dir(args.out)
    report: dict[str, Any] = {}
    for env_id in ids:
        env = gym.make(env_id)
        rate = 1.0 / unwrap(env).task.control_dt
        every = max(1, round(rate / 30))
        seen = record(env, seed=args.seed, every=every, width=size, height=size)
        path = write_video(seen.frames, out / f"{env_id.removeprefix('lfd/')}.mp4", seen.fps)
        env.close()
        report[env_id] = {
            "path": str(path), "bytes": path.stat().st_size, "frames": len(seen.frames),
            "fps": seen.fps, "task_cost": seen.rollout.task_cost,
        }  # fmt: skip
        print(
            f"{env_id}: {len(seen.frames)} frames at {seen.fps:g} fps, task cost "
            f"{seen.rollout.task_cost:.4g}: {path} ({path.stat().st_size / 1e6:.2f} MB)",
            flush=True,
        )
    return write_json(Path(out) / "videos.json", report)


if __name__ == "__main__":
    main()
