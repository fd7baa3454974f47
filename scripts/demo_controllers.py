"""Controller figures of the foundation: circle tracking and step responses.

Runs :func:`lfd_envs.demo.main` and writes the figures to
``results/controllers.json``::

    python scripts/demo_controllers.py
"""

import json
from pathlib import Path

from lfd_envs.demo import main

if __name__ == "__main__":
    figures = main([])
    out = Path("results") / "controllers.json"
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(figures, indent=2))
    print(f"wrote {out}")
