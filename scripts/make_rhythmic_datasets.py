"""Record the three rhythmic datasets of thesis chapter 3 and plot them like Fig. 3.4.

    python scripts/make_rhythmic_datasets.py            # 3 min, 3 min, 2 min (thesis)
    python scripts/make_rhythmic_datasets.py --quick    # 20 s each, for CI

Writes ``<out>/{polishing,eight,wiping}.npz`` (load with
``lfd_envs.domains.wiping.RhythmicDataset.load``), a PNG of each (the path in 3-D and the
three coordinates over time) and ``<out>/summary.json`` with the window counts,
the ink erased by the wiping demonstration and the generation times.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from _common import output_dir, script_parser, write_json
from joblib import Parallel, delayed  # noqa: E402

from lfd_envs.domains.wiping.dataset import RhythmicDataset, make_rhythmic_dataset
from lfd_envs.domains.wiping.oracle import KINDS

TITLES = {"polishing": "Polishing", "eight": "8-shape drawing", "wiping": "Whiteboard wiping"}


def build(kind: str, seed: int, duration: float | None, out: Path) -> dict:
    start = time.perf_counter()
    dataset = make_rhythmic_dataset(kind, seed=seed, duration=duration)
    seconds = time.perf_counter() - start
    path = dataset.save(out / f"{kind}.npz")
    plot(dataset, out / f"{kind}.png")
    outcome = dataset.metadata["outcome"]
    summary = {
        "file": str(path),
        "duration_s": dataset.metadata["duration"],
        "samples": int(dataset.positions.shape[0]),
        "windows": list(dataset.windows.shape),
        "generation_time_s": seconds,
        "real_time_factor": (dataset.metadata["duration"] + dataset.metadata["lead_in"]) / seconds,
        "tracking_rmse_m": outcome["tracking_rmse"],
    }
    if kind == "wiping":
        summary["ink_erased"] = 1.0 - dataset.metadata["task_cost"]
        summary["mean_contact_force_N"] = outcome["mean_contact_force"]
        summary["contact_fraction"] = outcome["contact_fraction"]
    return summary


def plot(dataset: RhythmicDataset, path: Path) -> None:
    positions = dataset.positions
    time_axis = dataset.recording.time[-positions.shape[0] :]
    fig = plt.figure(figsize=(11, 4))
    ax3d = fig.add_subplot(1, 2, 1, projection="3d")
    ax3d.plot(*positions.T, lw=0.6)
    ax3d.set_xlabel("x (m)")
    ax3d.set_ylabel("y (m)")
    ax3d.set_zlabel("z (m)")
    ax3d.set_title(f"{TITLES[dataset.kind]}: recorded tcp path")
    for k, label in enumerate("xyz"):
        ax = fig.add_subplot(3, 2, 2 * (k + 1))
        ax.plot(time_axis, positions[:, k], lw=0.6)
        ax.set_ylabel(f"{label} (m)")
        if k < 2:
            ax.set_xticklabels([])
    ax.set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__, out="lfd-output/rhythmic", quick="20 s per dataset instead of the thesis's"
    )
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    duration = 20.0 if args.quick else None
    summaries = Parallel(n_jobs=args.jobs)(
        delayed(build)(k, args.seed, duration, out) for k in KINDS
    )
    summary = {"seed": args.seed, "quick": args.quick, **dict(zip(KINDS, summaries, strict=True))}
    write_json(out / "summary.json", summary, quiet=True)
    print(json.dumps(summary, indent=2))
    return summary


if __name__ == "__main__":
    main()
