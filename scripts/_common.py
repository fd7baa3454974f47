"""Helpers shared by the scripts: arguments, output folders, JSON, run summaries, step rates."""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")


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
