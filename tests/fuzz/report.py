"""Counts of the fuzz suite per area: bad inputs tried, clear errors, documented accepts, other.

    python -m tests.fuzz.report [--examples 40] [--out lfd-output]

Draws the same cases as ``tests/fuzz`` (Hypothesis, fixed seed; ``--examples`` per
area: 40 is the default test run, 400 the ``slow`` one) and writes
``<out>/fuzz/summary.json`` and ``summary.md`` (a table per area) and prints the table
and every ``other`` outcome.
"""

from __future__ import annotations

import argparse
import sys
import warnings
from pathlib import Path
from typing import Any

from lfd_agents.core.plotting import markdown_table, write_markdown
from lfd_envs.storage import write_json
from tests.fuzz.cases import AREAS, counts, others, run_area


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Run the fuzz cases of every area and write their counts (see the module docstring)."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--out", default="lfd-output", help="output folder")
    parser.add_argument("--examples", type=int, default=40, help="cases per area")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")  # MuJoCo's own warnings of the unstable cases
    table: dict[str, dict[str, int]] = {}
    problems: list[str] = []
    for area in AREAS:
        outcomes = run_area(area, args.examples)
        table[area] = counts(outcomes)
        problems += list(others(outcomes))
    total = {
        key: sum(row[key] for row in table.values())
        for key in ("tried", "clear", "accept", "other")
    }
    rows = [[area, *row.values()] for area, row in table.items()] + [["total", *total.values()]]
    text = markdown_table(["area", "tried", "clear error", "documented accept", "other"], rows)
    folder = Path(args.out) / "fuzz"
    summary = {
        "examples_per_area": args.examples,
        "areas": table,
        "total": total,
        "other": problems,
    }
    write_json(folder / "summary.json", summary)
    write_markdown(folder / "summary.md", text, quick=False)
    print(text)
    for line in problems:
        print("OTHER", line)
    return summary


if __name__ == "__main__":
    main(sys.argv[1:])
