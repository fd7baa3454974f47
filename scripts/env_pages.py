"""The environment pages ``docs/envs/<Name>.md``, one per registered id, from the code.

    python scripts/env_pages.py [--out docs/envs] [--check]

Each page is the id's documentation (:func:`lfd_envs.describe`: its factory's docstring,
in Gymnasium's manner) under the scene's picture (``docs/media/<Name>.png``, written by
``scripts/render_views.py --media docs/media``) and a link to its video
(``docs/media/<Name>.mp4``, ``scripts/record_videos.py --out docs/media``), with its
cameras (:attr:`lfd_envs.task.Task.views`) and the objects they are framed on.
``--check`` writes nothing and fails, naming them, when a page differs from the code's
(a test runs it).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import gymnasium as gym
from _common import output_dir, script_parser

import lfd_envs
from lfd_envs.environment import unwrap

ROOT = Path(__file__).resolve().parents[1]


def page(env_id: str) -> str:
    """The markdown page of ``env_id``."""
    name = env_id.removeprefix("lfd/")
    task = unwrap(gym.make(env_id)).task
    views = "\n".join(
        f"| `{camera}` | {view.target} | {view.distance:g} | {view.azimuth:g} | "
        f"{view.elevation:g} |"
        for camera, view in task.views.items()
    )
    objects = ", ".join(f"{k} (`{'`, `'.join(v)}*`)" for k, v in task.scene_objects.items())
    return (
        f"<!-- written by scripts/env_pages.py from the code: edit the factory's docstring -->\n"
        f"# {env_id}\n\n"
        f"![{name}, default camera](../media/{name}.png)\n\n"
        f"[A video of the oracle's demonstration](../media/{name}.mp4) "
        f"(`lfd video {env_id}` records one).\n\n"
        f"```python\nimport gymnasium as gym\nimport lfd_envs\n\n"
        f'env = gym.make("{env_id}")\nprint(lfd_envs.describe("{env_id}"))  # this page\n```\n\n'
        f'## Cameras\n\n`gym.make(..., render_mode="rgb_array", camera=...)`; '
        f"`{task.default_camera}` by default; the robot's `front` besides. Each looks at "
        f"its target (m) from its distance (m), azimuth and elevation (degrees; "
        f"`lfd_envs.rendering.View`). Framed on: {objects}.\n\n"
        f"| camera | target | distance | azimuth | elevation |\n|---|---|---|---|---|\n"
        f"{views}\n\n"
        f"## Documentation\n\n{lfd_envs.describe(env_id)}"
    )


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__, out=str(ROOT / "docs" / "envs"), quick=None, jobs=None, seed=None
    )
    parser.add_argument("--check", action="store_true", help="fail if a page is out of date")
    args = parser.parse_args(argv)
    pages = {
        f"{env_id.removeprefix('lfd/')}.md": page(env_id) for env_id in lfd_envs.registered_ids()
    }
    stale = [
        name for name, text in pages.items()
        if not (Path(args.out) / name).exists() or (Path(args.out) / name).read_text() != text
    ]  # fmt: skip
    if args.check:
        if stale:
            print(
                f"out of date: {', '.join(stale)}; run python scripts/env_pages.py", file=sys.stderr
            )
            raise SystemExit(1)
        print(f"{len(pages)} pages up to date")
        return {"stale": stale}
    out = output_dir(args.out)
    for name, text in pages.items():
        (out / name).write_text(text)
        print(f"wrote {out / name}")
    return {"stale": stale, "pages": sorted(pages)}


if __name__ == "__main__":
    main()
