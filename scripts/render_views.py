"""How every id's cameras frame its task: stills and the framing of the oracle's movement.

    MUJOCO_GL=egl python scripts/render_views.py [--quick] [--ids ...] [--media docs/media]

For every registered id and each of its task's views (``task``, ``side``, ``top``), the
oracle demonstrates the centre of the context box; one frame in ``--every`` control
periods is rendered with its segmentation (:func:`lfd_envs.video.record`) and
:func:`lfd_envs.rendering.framing_report` measures, per task object
(:attr:`lfd_envs.task.Task.scene_objects`, each also drawn alone: where it lies in the
frame, occluded or not), its largest and smallest share of the pixels and how often the
frame cuts it, and the largest share of a frame that is sky or floor.
Writes the report as JSON and a contact sheet of every id's views; ``--media DIR`` also
writes each id's still from its default camera (the frame with the most of its objects
in view) to ``DIR/<Name>.png`` (the README's pictures). ``--quick``: one id.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym
import matplotlib.pyplot as plt
import numpy as np
from _common import output_dir, script_parser, write_json

import lfd_envs
from lfd_envs.environment import unwrap
from lfd_envs.rendering import framing_report, geom_groups
from lfd_envs.video import record


def frame_views(env_id: str, *, every: int, size: int = 480) -> dict[str, Any]:
    """Each view's framing report and frames (the oracle at the context box's centre)."""
    env = gym.make(env_id)
    base = unwrap(env)
    groups = geom_groups(base.model, base.task.scene_objects)
    floor = geom_groups(base.model, {"floor": ("floor",)})["floor"]
    out = {}
    for camera in base.task.views:
        seen = record(
            env, camera=camera, every=every, segmentation=True, width=size, height=size,
            isolate=groups,
        )  # fmt: skip
        report = framing_report(seen.segmentations, groups, floor=floor, isolated=seen.isolated)
        shares = report.pop("shares")  # the still: the frame with most objects, then most pixels
        best = np.lexsort((shares.sum(axis=1), (shares > 0.001).sum(axis=1)))[-1]
        report["still"] = seen.frames[int(best)]
        out[camera] = report
    env.close()
    return out


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output/render_views", jobs=None, seed=None)
    parser.add_argument("--ids", nargs="*", help="env ids (default: every registered id)")
    parser.add_argument("--every", type=int, default=10, help="control periods per frame")
    parser.add_argument("--media", help="write each id's default-camera still here")
    args = parser.parse_args(argv)
    ids = args.ids or lfd_envs.registered_ids()
    if args.quick and not args.ids:
        ids = ids[-1:]
    out = output_dir(args.out)
    views = {}
    for env_id in ids:
        views[env_id] = frame_views(env_id, every=args.every)
        print(f"framed {env_id}", flush=True)
    if args.media:
        for env_id, per_camera in views.items():
            default = unwrap(gym.make(env_id)).task.default_camera
            target = output_dir(args.media) / f"{env_id.removeprefix('lfd/')}.png"
            plt.imsave(target, per_camera[default]["still"])
            print(f"wrote {target}")
    cameras = max(len(v) for v in views.values())
    fig, axes = plt.subplots(len(ids), cameras, figsize=(3.2 * cameras, 3.2 * len(ids)))
    axes = np.atleast_2d(axes)
    report: dict[str, Any] = {}
    for row, (env_id, per_camera) in zip(axes, views.items(), strict=True):
        report[env_id] = {}
        for ax, (camera, entry) in zip(row, per_camera.items(), strict=False):
            ax.imshow(entry.pop("still"))
            ax.set_title(f"{env_id.removeprefix('lfd/')} / {camera}", fontsize=7)
            report[env_id][camera] = entry
        for ax in row:
            ax.axis("off")
        for camera, entry in report[env_id].items():
            objects = ", ".join(
                f"{k} {v['max_share']:.3f}{' cut' if v['cut'] else ''}"
                for k, v in entry["objects"].items()
            )
            print(f"{env_id} {camera}: {objects}; sky+floor <= {entry['max_empty']:.2f}")
    fig.tight_layout()
    fig.savefig(out / "views.png", dpi=80)
    plt.close(fig)
    return write_json(Path(out) / "render_views.json", report)


if __name__ == "__main__":
    main()
