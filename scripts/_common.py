"""Helpers shared by the experiment scripts: arguments, output folders, JSON, tables."""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

from lfd_envs import storage


def script_parser(
    doc: str | None,
    *,
    out: str,
    quick: str | None = "a small, fast variant (tested in CI)",
    jobs: int | None = 1,
    seed: int | None = 0,
) -> argparse.ArgumentParser:
    """The parser of a script with the arguments every script shares.

    ``--out`` (default ``out``), ``--quick`` (help ``quick``), ``--jobs`` (processes,
    default ``jobs``) and ``--seed`` (default ``seed``); pass None to leave out one a
    script has no use for.
    """
    parser = argparse.ArgumentParser(
        description=(doc or "").strip().splitlines()[0] if doc else None,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--out", default=out, help="output folder or file")
    if quick is not None:
        parser.add_argument("--quick", action="store_true", help=quick)
    if jobs is not None:
        parser.add_argument("--jobs", type=int, default=jobs, help="processes")
    if seed is not None:
        parser.add_argument("--seed", type=int, default=seed, help="base seed")
    return parser


def output_dir(path: str | Path) -> Path:
    out = Path(path)
    out.mkdir(parents=True, exist_ok=True)
    return out


def write_json(path: Path, payload: Any, quiet: bool = False) -> None:
    """Write ``payload`` as JSON, atomically (:func:`lfd_envs.storage.write_json`)."""
    storage.write_json(path, payload)
    if not quiet:
        print(f"wrote {path}")


def previous_runs(path: Path, expected: dict[str, Any]) -> list[dict[str, Any]]:
    """The runs of an earlier result file, for ``--resume``; [] when there is none.

    Every key of ``expected`` (the settings that determine a run: quick flag, budget, test
    set, ...) must equal the file's value, else the runs cannot be reused and a
    ``ValueError`` names the first setting that differs.
    """
    if not path.exists():
        return []
    previous = json.loads(path.read_text())
    for key, value in expected.items():
        stored = previous.get(key)
        if stored is None or not np.array_equal(np.asarray(stored), np.asarray(value)):
            raise ValueError(
                f"cannot resume from {path}: its {key} is {stored!r}, this run's is {value!r}"
            )
    runs: list[dict[str, Any]] = previous["runs"]
    print(f"resuming from {path}: {len(runs)} finished runs")
    return runs


def platforms(runs: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Where the runs were simulated: each distinct ``platform`` with its number of runs.

    Runs repeat bit for bit only on one MuJoCo build and processor
    (:func:`lfd_envs.physics.simulation_platform`), so a record completed by ``--resume``
    on another machine says so here. Runs from before the field existed count as
    ``"unrecorded"``.
    """
    counts: dict[str, int] = {}
    for run in runs:
        key = json.dumps(run.get("platform", "unrecorded"), sort_keys=True)
        counts[key] = counts.get(key, 0) + 1
    return [{"platform": json.loads(key), "runs": n} for key, n in counts.items()]


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    def cell(value: Any) -> str:
        return f"{value:.3g}" if isinstance(value, float) else str(value)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def write_markdown(path: Path, text: str) -> None:
    path.write_text(text)
    print(f"wrote {path}")


def random_step_rate(env: Any, seconds: float, seed: int = 0) -> float:
    """Steps per second of ``env`` with random actions for ``seconds``, reset when done.

    The actions are drawn before the clock starts (256 of them, cycled), for every env
    alike: the rate is the env's, not that of ``Box.sample``.
    """
    env.reset(seed=seed)
    env.action_space.seed(seed)
    actions = [env.action_space.sample() for _ in range(256)]
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        _, _, terminated, truncated, _ = env.step(actions[steps % 256])
        steps += 1
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - start)
