"""The wiping eraser's raw contact force at every physics step over the teacher's strokes.

    python scripts/diagnose_wiping_contact.py [--duration 10] [--seed 0] [--steps 60]
    PYTHONPATH=/tmp/base python /work/main/scripts/diagnose_wiping_contact.py   # an older checkout

Runs one ``RhythmicOracle`` wiping demonstration (``--duration`` s of rhythm after the
5-s lead-in, from a start 10 cm above the board centre; ``--seed`` drives the teacher and
the ink) and records the eraser-board normal force of every physics step, unfiltered (not
the task's 10-ms pressure; :mod:`lfd_envs.domains.wiping.contact`). Prints, for every
steady stroke (the middle of a long stroke, where the tcp's speed along y is at least 80 %
of its largest), for all of them pooled and for the whole rhythm: mean, std, std / mean,
the share of steps with zero force, the mean lengths of the runs with and without force
and the dominant frequency above 5 Hz; then the raw force of the first ``--steps`` steps
of the first steady stroke. Writes ``<out>/diagnose_wiping_contact.json``.

Before/after: run it from outside the repository with ``PYTHONPATH`` pointing at another
checkout; the physics is that checkout's. A checkout older than the contact module gets
the module from this script's own tree (it uses only names every version has); the output
names the ``lfd_envs`` that ran. ``--quick``: 2 s of rhythm.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import sys
from pathlib import Path
from types import ModuleType
from typing import Any

import numpy as np

import lfd_envs
from lfd_envs.domains.wiping.task import CONTACT_HEIGHT

try:
    from scripts._common import output_dir, script_parser, write_json
except ModuleNotFoundError:  # run as a file: python scripts/diagnose_wiping_contact.py
    from _common import output_dir, script_parser, write_json  # type: ignore[no-redef]

#: The demonstration's start: 10 cm above the board centre.
START = (0.5, 0.0, CONTACT_HEIGHT + 0.1)


def _contact_module() -> ModuleType:
    """``lfd_envs.domains.wiping.contact``, from this tree's file if the package lacks it."""
    try:
        from lfd_envs.domains.wiping import contact
    except ImportError:  # an older checkout
        path = Path(__file__).resolve().parents[1] / "lfd_envs/domains/wiping/contact.py"
        spec = importlib.util.spec_from_file_location("_wiping_contact", path)
        if spec is None or spec.loader is None:
            raise RuntimeError(f"cannot load the contact module from {path}") from None
        contact = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = contact  # dataclasses resolve their module by name
        spec.loader.exec_module(contact)
    return contact


def _line(label: str, stats: Any) -> str:
    return (
        f"{label:>10}: {stats.n_steps:5d} steps, mean {stats.mean:6.2f} N, std "
        f"{stats.std:6.2f} N, std/mean {stats.ratio:6.3f}, zero-force {stats.zero_fraction:6.1%}, "
        f"runs on/off {stats.mean_on_steps:6.1f}/{stats.mean_off_steps:5.1f} steps, "
        f"dominant {stats.dominant_frequency:5.1f} Hz"
    )


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", quick="2 s of rhythm", jobs=None)
    parser.add_argument("--duration", type=float, default=10.0, help="seconds of rhythm")
    parser.add_argument("--steps", type=int, default=60, help="raw forces printed")
    args = parser.parse_args(argv)
    contact = _contact_module()
    duration = 2.0 if args.quick else args.duration
    record = contact.record_contact(START, np.random.default_rng(args.seed), duration=duration)
    summary = contact.stroke_statistics(record)
    strokes = contact.steady_strokes(record)
    print(f"lfd_envs from {Path(lfd_envs.__file__).parent}")
    print(
        f"wiping demonstration: {duration:g} s of rhythm, seed {args.seed}, "
        f"{record.time.size} physics steps, ink erased {1 - record.demonstration.task_cost:.1%}"
    )
    for k, (where, stats) in enumerate(zip(strokes, summary["strokes"], strict=True)):
        span = f"{record.time[where.start]:.2f}-{record.time[where.stop - 1]:.2f} s"
        print(_line(f"stroke {k}", stats) + f" ({span})")
    for key in ("steady", "rhythm"):
        if summary[key] is not None:
            print(_line(key, summary[key]))
    raw = record.force[strokes[0]][: args.steps] if strokes else np.zeros(0)
    if raw.size:
        print(f"raw force (N) of the first {raw.size} steps of stroke 0:")
        print(" ".join(f"{value:.1f}" for value in raw))

    def plain(stats: Any) -> dict[str, Any] | None:
        return None if stats is None else dataclasses.asdict(stats)

    out = output_dir(args.out)
    return write_json(
        out / "diagnose_wiping_contact.json",
        {
            "lfd_envs": str(Path(lfd_envs.__file__).parent),
            "duration": duration,
            "seed": args.seed,
            "erased": 1.0 - record.demonstration.task_cost,
            "strokes": [
                {
                    "start": float(record.time[w.start]),
                    "stop": float(record.time[w.stop - 1]),
                    **dataclasses.asdict(s),
                }
                for w, s in zip(strokes, summary["strokes"], strict=True)
            ],
            "steady": plain(summary["steady"]),
            "rhythm": plain(summary["rhythm"]),
            "raw_first_stroke": raw.tolist(),
        },
    )


if __name__ == "__main__":
    main()
