"""One table of every ``compare_rl.py`` result found under a folder.

    python scripts/summarise_rl.py [--root results/rl]

Reads every ``compare_rl_<task>.json`` below ``<root>`` and writes ``<root>/summary.md``:
per task, the best learner from demonstration and its cost, each RL method's mean test
cost at its budget and the rollouts it needed to match the learner, the budget, seeds,
number of test contexts and the wall time of the comparison.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from _common import markdown_table, script_parser, write_markdown


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="results/rl", quick=None, jobs=None, seed=None)
    args = parser.parse_args(argv)
    root = Path(args.out)
    rows = []
    for path in sorted(root.rglob("compare_rl_*.json")):
        record = json.loads(path.read_text())
        reference = record["reference"]
        for method, rollouts in record["rollouts_to_match"].items():
            rows.append(
                [
                    record["task"],
                    f"{reference['method']} ({reference['n_demonstrations']} demos)",
                    float(reference["cost"]),
                    method,
                    float(record["curves"][method]["mean_cost"][-1]),
                    "not within the budget" if rollouts is None else rollouts,
                    record["budget_rollouts"],
                    len(record["seeds"]),
                    record["n_test"],
                    f"{record['wall_s'] / 60:.1f}",
                ]
            )
    header = [
        "task",
        "best learner",
        "its cost",
        "RL method",
        "RL cost at budget",
        "rollouts to match",
        "budget (rollouts)",
        "seeds",
        "test contexts",
        "wall (min, whole task)",
    ]
    text = "# RL baselines against learning from demonstration\n\n" + markdown_table(header, rows)
    write_markdown(root / "summary.md", text)
    print(text)
    return {"rows": rows, "markdown": text}


if __name__ == "__main__":
    main()
