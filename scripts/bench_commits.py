"""``lfd bench`` of two checkouts, interleaved on one machine: before and after a change.

    git worktree add /tmp/old <commit>
    python scripts/bench_commits.py /tmp/old . [--rounds 2] [--bench-args "--seconds 0.5 ..."]

Runs ``lfd bench`` of the first tree (the baseline), then of the second, ``--rounds``
times in turn (A B A B ...), each in a fresh process importing that tree's packages, and
prints per env id and round the overhead per step, env / raw and the overhead over
``Pusher-v5``'s of the same run (the anchor moves with the machine's speed; a ratio to it
compares rounds measured at different speeds). Writes every run's bench JSON and
``<out>/bench_commits.json`` (the table's numbers). Stop other work on the machine first.
"""

from __future__ import annotations

import json
import shlex
import subprocess
import sys
from pathlib import Path
from typing import Any

from _common import output_dir, script_parser, write_json

RUNNER = (
    "import sys; sys.path.insert(0, {root!r}); from lfd_agents.cli import entry_point; "
    "sys.argv = ['lfd', 'bench', *{args!r}]; entry_point()"
)


def bench(root: Path, args: list[str], out: Path) -> dict[str, Any]:
    """One ``lfd bench`` of the tree at ``root`` (its JSON)."""
    command = [
        sys.executable,
        "-c",
        RUNNER.format(root=str(root.resolve()), args=[*args, "--out", str(out)]),
    ]
    subprocess.run(command, check=True, cwd="/", capture_output=True)
    return json.loads(out.read_text())


def rows(record: dict[str, Any]) -> dict[str, dict[str, float]]:
    """Per env id: overhead per step (µs), env / raw, overhead over Pusher-v5's."""
    return {
        env: {
            "overhead_us": entry["overhead_per_step_us"],
            "env_over_raw": entry["env_over_raw"],
            "over_pusher": entry.get("overhead_over_pusher", float("nan")),
        }
        for env, entry in record["envs"].items()
    }


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__, out="lfd-output/bench-commits", quick=None, jobs=None, seed=None
    )
    parser.add_argument("baseline", help="the baseline's checkout (e.g. a git worktree)")
    parser.add_argument("change", help="the changed checkout")
    parser.add_argument("--rounds", type=int, default=2, help="A B rounds")
    parser.add_argument(
        "--bench-args",
        default="--seconds 0.5 --rounds 2 --record-steps 300",
        help="arguments of each lfd bench",
    )
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    extra = shlex.split(args.bench_args)
    report: dict[str, Any] = {"bench_args": extra, "rounds": []}
    for k in range(args.rounds):
        found = {}
        for name, root in (("baseline", Path(args.baseline)), ("change", Path(args.change))):
            found[name] = rows(bench(root, extra, out / f"bench_{name}_{k + 1}.json"))
        report["rounds"].append(found)
    for k, found in enumerate(report["rounds"], start=1):
        print(f"round {k}: env | overhead µs (baseline -> change) | env/raw | /Pusher")
        for env in found["baseline"]:
            a, b = found["baseline"][env], found["change"].get(env, {})
            print(
                f"  {env:24s} {a['overhead_us']:8.1f} -> {b.get('overhead_us', float('nan')):8.1f}"
                f" | {a['env_over_raw']:.3f} -> {b.get('env_over_raw', float('nan')):.3f}"
                f" | {a['over_pusher']:.2f} -> {b.get('over_pusher', float('nan')):.2f}"
            )
    return write_json(out / "bench_commits.json", report)


if __name__ == "__main__":
    main()
