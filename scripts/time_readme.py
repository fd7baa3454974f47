"""The timings the README quotes, measured: ``lfd demo`` and (with ``--tests``) the test run.

    python scripts/time_readme.py [--tests] [--out lfd-output]

Runs each command as a fresh process from the repository root and records its wall time
and the CPU time of the process and its children (their ratio is the cores it kept
busy), on this machine's ``os.cpu_count()`` cores; writes ``<out>/readme_timings.json``
and prints one line per command, the line the README's figure comes from. ``lfd demo``
writes into a temporary folder, twice: as a first run on a fresh install (no compiled
bytecode, ``PYTHONPYCACHEPREFIX`` an empty folder, and no Matplotlib font cache,
``MPLCONFIGDIR`` an empty folder) and as a later run; ``--tests`` runs the README's
``pytest -n auto --dist worksteal`` (about 9 minutes on 2 cores).
"""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from _common import output_dir, script_parser, write_json

ROOT = Path(__file__).resolve().parents[1]


def timed(command: list[str], env: dict[str, str] | None = None) -> dict[str, Any]:
    """Wall and CPU seconds of ``command`` (a fresh process, children included)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(
        command, cwd=ROOT, capture_output=True, text=True, check=False,
        env=None if env is None else {**os.environ, **env},
    )  # fmt: skip
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if done.returncode != 0:
        output = (done.stdout + done.stderr)[-2000:]
        raise RuntimeError(f"{' '.join(command)} failed ({done.returncode}):\n{output}")
    return {"command": " ".join(command), "wall_s": wall, "cpu_s": cpu, "cores_busy": cpu / wall}


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", quick=None, jobs=None, seed=None)
    parser.add_argument("--tests", action="store_true", help="also time the test run")
    args = parser.parse_args(argv)
    results: dict[str, Any] = {"cores": os.cpu_count()}
    lfd = str(Path(sys.executable).with_name("lfd"))
    with tempfile.TemporaryDirectory() as folder:
        fresh = {"PYTHONPYCACHEPREFIX": f"{folder}/pycache", "MPLCONFIGDIR": f"{folder}/mpl"}
        results["demo (first run)"] = timed([lfd, "demo", "--out", f"{folder}/a"], env=fresh)
        results["demo"] = timed([lfd, "demo", "--out", f"{folder}/b"])
    if args.tests:
        pytest = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-n", "auto"]
        results["tests"] = timed([*pytest, "--dist", "worksteal"])
    for name, entry in results.items():
        if isinstance(entry, dict):
            print(
                f"{name}: {entry['wall_s']:.0f} s wall, {entry['cpu_s']:.0f} s CPU "
                f"({entry['cores_busy']:.1f} of {results['cores']} cores busy): {entry['command']}"
            )
    return write_json(output_dir(args.out) / "readme_timings.json", results)


if __name__ == "__main__":
    main(sys.argv[1:])
