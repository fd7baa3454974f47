"""Write the code-built Panda as MJCF to lfd_envs/assets/panda.xml (package data).

The model is defined in lfd_envs/robot/panda.py; this file is an export for tools
that read MJCF (e.g. ``python -m mujoco.viewer --mjcf lfd_envs/assets/panda.xml``).
``tests/test_packaging.py`` checks that the export matches the code.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from _common import script_parser

from lfd_envs.robot import make_panda_spec

OUT = Path(__file__).resolve().parents[1] / "lfd_envs" / "assets" / "panda.xml"


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out=str(OUT), quick=None, jobs=None, seed=None)
    args = parser.parse_args(argv)
    spec, _ = make_panda_spec()
    spec.compile()
    path = Path(args.out)
    path.write_text(spec.to_xml())
    print(f"wrote {path}")
    return {"path": str(path)}


if __name__ == "__main__":
    main()
