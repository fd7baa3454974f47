"""Write the code-built Panda as MJCF to lfd_envs/assets/panda.xml (package data).

The model is defined in lfd_envs/robot/panda.py; this file is an export for tools
that read MJCF (e.g. ``python -m mujoco.viewer --mjcf lfd_envs/assets/panda.xml``).
``tests/test_packaging.py`` checks that the export matches the code.
"""

from pathlib import Path

from lfd_envs.robot import make_panda_spec

OUT = Path(__file__).resolve().parents[1] / "lfd_envs" / "assets" / "panda.xml"

if __name__ == "__main__":
    spec, _ = make_panda_spec()
    spec.compile()
    OUT.write_text(spec.to_xml())
    print(f"wrote {OUT}")
