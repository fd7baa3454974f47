"""Digests of every experiment's quick variant: the check that a refactoring changed no result.

Runs ``lfd run <name> --quick`` for every registered experiment (or the ones named) into
``--out`` and writes ``<out>/quick_digests.json``: per experiment, the SHA-256 of each
run's ``result`` and of the summary, with what varies between two identical runs taken
out (wall times, real-time factors, the platform, the output folder's path, and the
provenance of the code, which is meant to differ between two versions of the code).
Run it on two versions of the code into two folders and compare the files with
``--compare OLD NEW``: the names of the experiments, runs and summary entries whose
digests differ.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path
from typing import Any

try:
    from scripts._common import script_parser, write_json
except ModuleNotFoundError:  # run as a file: python scripts/quick_digests.py
    from _common import script_parser, write_json  # type: ignore[no-redef]

#: Entries that differ between two identical runs (timings, machine, code identity).
VOLATILE = {
    "wall_s",
    "run_wall_s",
    "call_wall_s",
    "real_time_factor",
    "platform",
    "platforms",
    "code",
    "provenance",
    "reused_runs",
    "n_jobs",
    "backend",
}


def _canonical(value: Any, folder: str) -> Any:
    if isinstance(value, dict):
        return {k: _canonical(v, folder) for k, v in value.items() if k not in VOLATILE}
    if isinstance(value, list):
        return [_canonical(v, folder) for v in value]
    if isinstance(value, str):
        return value.replace(folder, "<out>")
    return value


def canonical_digest(value: Any, folder: str | Path) -> str:
    """SHA-256 of ``value``'s canonical JSON without :data:`VOLATILE` entries or ``folder``."""
    text = json.dumps(_canonical(value, str(folder)), sort_keys=True, allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _experiment_names() -> list[str]:
    try:
        from lfd_agents.experiments.registry import experiments

        return list(experiments())
    except ImportError:  # the layout before the registry
        from lfd_agents.experiments.catalogue import EXPERIMENTS

        return list(EXPERIMENTS)


def digests_of(folder: Path, out: Path) -> dict[str, Any]:
    """Per-run and summary digests of one experiment folder."""
    runs = {}
    for path in sorted((folder / "runs").glob("*.json")):
        record = json.loads(path.read_text())
        runs[record["key"]] = canonical_digest(record["result"], out)
    summary = json.loads((folder / "summary.json").read_text())
    summary.pop("experiment", None)
    return {
        "runs": runs,
        "summary": canonical_digest(summary, out),
        "summary_entries": {k: canonical_digest(v, out) for k, v in summary.items()},
    }


def compare(old_path: Path, new_path: Path) -> dict[str, Any]:
    """What differs between two digest files: experiments, runs and summary entries."""
    old, new = json.loads(old_path.read_text()), json.loads(new_path.read_text())
    report: dict[str, Any] = {"same": [], "differ": {}, "only_old": [], "only_new": []}
    report["only_old"] = sorted(set(old) - set(new))
    report["only_new"] = sorted(set(new) - set(old))
    for name in sorted(set(old) & set(new)):
        a, b = old[name], new[name]
        if a == b:
            report["same"].append(name)
            continue
        runs = sorted(
            k for k in set(a["runs"]) | set(b["runs"]) if a["runs"].get(k) != b["runs"].get(k)
        )
        entries = sorted(
            k
            for k in set(a["summary_entries"]) | set(b["summary_entries"])
            if a["summary_entries"].get(k) != b["summary_entries"].get(k)
        )
        report["differ"][name] = {"runs": runs, "summary_entries": entries}
    return report


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output/quick-digests", quick=None, seed=None, jobs=2)
    parser.add_argument("names", nargs="*", help="experiments (default: every one)")
    parser.add_argument("--compare", nargs=2, metavar=("OLD", "NEW"), help="two digest files")
    args = parser.parse_args(argv)
    if args.compare:
        report = compare(Path(args.compare[0]), Path(args.compare[1]))
        print(json.dumps(report, indent=1))
        return report
    from lfd_agents import cli

    out = Path(args.out).resolve()
    names = args.names or _experiment_names()
    target = out / "quick_digests.json"
    result = json.loads(target.read_text()) if target.exists() else {}
    for name in names:
        print(f"--- {name}", flush=True)
        made = cli.main(
            ["run", name, "--quick", "--out", str(out), "--no-progress", "--jobs", str(args.jobs)]
        )
        result[name] = digests_of(Path(made["folder"]), out)
        write_json(target, result, quiet=True)
    print(f"wrote {target}")
    return result


if __name__ == "__main__":
    main(sys.argv[1:])
