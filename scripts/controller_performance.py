"""Controller figures: circle tracking and step responses of both controllers.

Runs :func:`lfd_envs.control.performance.main` and writes the figures to
``<out>/controllers.json``::

    python scripts/controller_performance.py
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from _common import output_dir, script_parser, write_json

from lfd_envs.control import performance


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", quick=None, jobs=None, seed=None)
    args = parser.parse_args(argv)
    figures = performance.main([])
    write_json(output_dir(Path(args.out)) / "controllers.json", figures)
    return figures


if __name__ == "__main__":
    main()
