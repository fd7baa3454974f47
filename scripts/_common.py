"""Helpers shared by the scripts: arguments, output folders, JSON, run summaries, step rates."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, TypeVar

import matplotlib

matplotlib.use("Agg")


from lfd_envs import benchmark, storage

_Payload = TypeVar("_Payload")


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


def write_json(path: Path, payload: _Payload, quiet: bool = False) -> _Payload:
    """Write ``payload`` as JSON, atomically (:func:`lfd_envs.storage.write_json`).

    Returns ``payload``, so that a script's ``main`` ends with ``return write_json(...)``.
    """
    storage.write_json(path, payload)
    if not quiet:
        print(f"wrote {path}")
    return payload


def full_run_experiment(path: Path, *, n_seeds: int = 20) -> dict[str, Any] | None:
    """The ``"experiment"`` entry of the ``lfd run`` summary at ``path``, if a full run's.

    Full: not a quick variant, and ``n_seeds`` seeds. None when there is no summary at
    ``path`` or it records a quick or partial run.
    """
    if not path.exists():
        return None
    experiment: dict[str, Any] = json.loads(path.read_text())["experiment"]
    if experiment.get("quick") or len(experiment.get("seeds", [])) != n_seeds:
        return None
    return experiment


def random_step_rate(env: Any, seconds: float, seed: int = 0) -> float:
    """Steps per second of ``env`` with random actions for ``seconds``.

    The block of :func:`lfd_envs.benchmark.random_action_block` (actions drawn before the
    clock starts), run once.
    """
    steps, wall = benchmark.random_action_block(env, seed)(seconds)
    return steps / wall
