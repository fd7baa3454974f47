"""Table 3.1's KL ratio against the heat-map's settings: which choice moves it, and how far.

    python scripts/table31_settings.py [--quick] [--seeds 5] [--out FILE]

The thesis (3.5.3) gives Table 3.1's KLs (FMP 0.11 / 0.28, ProMP-VM-Mult 0.20 / 0.53,
forward / reverse: ratios 0.55 and 0.53) but not its heat-map's cells, smoothing or the
floor that keeps a KL finite where a heat-map is empty. ``table-3.1`` uses 60 x 60 cells,
1 cell of smoothing and a floor of 1e-6. For each seed (the 8-shape datasets of
``table-3.1``, seeds 0 ..), both models are fitted and sampled once (10 000 trajectories,
as there) and the KLs recomputed on grids that differ in one setting at a time from
that default: cells 20, 40, 100; smoothing 0, 2, 4 cells; floor 1e-3, 1e-2. Printed and
written: each setting's mean KLs and ratios over the seeds, and per model what its samples
look like beside the demonstrations (``shapes``: the spread of the points per axis, the
mean step between samples, and the mean distance of 200 samples' points to the nearest
demonstration point: a sample off the 8-shape is far from every demonstration).
``--quick``: 2 seeds, 30-s datasets, 2000 samples.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from _common import script_parser, write_json

from lfd_agents import FourierMP
from lfd_agents.maths.metrics import HeatmapGrid, forward_and_reverse_kl, limit_cycle_distance
from lfd_agents.primitives.promp import promp_vm_mult
from lfd_envs.domains.wiping.dataset import make_rhythmic_dataset

#: The default grid of ``table-3.1`` and the one-at-a-time variations.
DEFAULT = {"bins": 60, "smoothing": 1.0, "floor": 1e-6}
VARIATIONS = {"bins": (20, 40, 100), "smoothing": (0.0, 2.0, 4.0), "floor": (1e-3, 1e-2)}


def settings() -> dict[str, dict[str, float]]:
    """Every setting's name and grid keywords: the default first."""
    out = {"default (60 cells, 1-cell smoothing, floor 1e-6)": dict(DEFAULT)}
    for key, values in VARIATIONS.items():
        for value in values:
            out[f"{key} {value:g}"] = {**DEFAULT, key: value}
    return out


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output/table31_settings.json", jobs=None)
    parser.add_argument("--seeds", type=int, default=5, help="datasets (seeds from --seed)")
    args = parser.parse_args(argv)
    n_seeds, duration, n_samples = (2, 30.0, 2000) if args.quick else (args.seeds, None, 10_000)
    grids = settings()
    kls: dict[str, list[list[float]]] = {name: [] for name in grids}
    shapes: dict[str, list[list[float]]] = {"demonstrations": [], "fmp": [], "mult": []}
    for seed in range(args.seed, args.seed + n_seeds):
        windows = make_rhythmic_dataset("eight", seed=seed, duration=duration).windows
        samples = {
            "fmp": FourierMP(n_components=10, random_state=seed).fit(windows),
            "mult": promp_vm_mult(n_components=10, random_state=seed).fit(windows),
        }
        drawn = {k: m.sample(n_samples, random_state=seed) for k, m in samples.items()}
        points = windows.reshape(-1, windows.shape[-1])
        for key, data in (
            ("demonstrations", windows),
            ("fmp", drawn["fmp"]),
            ("mult", drawn["mult"]),
        ):
            some = data[:200]
            spread = some.reshape(-1, some.shape[-1]).std(axis=0)
            step = float(np.mean(np.linalg.norm(np.diff(some, axis=1), axis=-1)))
            flat = some.reshape(-1, some.shape[-1])
            off = (
                limit_cycle_distance(flat, points, last=len(flat))
                if key != "demonstrations"
                else 0.0
            )
            shapes[key].append([*spread.tolist(), step, off])
        for name, keywords in grids.items():
            grid = HeatmapGrid.from_demonstrations(
                windows, bins=int(keywords["bins"]), smoothing=keywords["smoothing"],
                floor=keywords["floor"],
            )  # fmt: skip
            truth = grid.heatmap(windows)
            row = []
            for key in ("fmp", "mult"):
                row.extend(forward_and_reverse_kl(grid.heatmap(drawn[key]), truth))
            kls[name].append(row)
    report: dict[str, Any] = {"seeds": list(range(args.seed, args.seed + n_seeds))}
    report["shapes"] = {}
    for key, rows in shapes.items():
        mean = np.mean(rows, axis=0)
        report["shapes"][key] = {
            "spread_m": mean[:-2].tolist(),
            "mean_step_m": mean[-2],
            "distance_to_demos_m": mean[-1],
        }
        print(
            f"{key:15s} spread {np.round(mean[:-2], 3).tolist()} m, step {mean[-2]:.4f} m, "
            f"distance to the demonstrations {mean[-1]:.4f} m"
        )
    for name, rows in kls.items():
        fmp_f, fmp_r, mult_f, mult_r = np.mean(rows, axis=0)
        report[name] = {
            "fmp_forward": fmp_f, "fmp_reverse": fmp_r, "mult_forward": mult_f,
            "mult_reverse": mult_r, "ratio_forward": fmp_f / mult_f,
            "ratio_reverse": fmp_r / mult_r,
        }  # fmt: skip
        print(
            f"{name:50s} FMP {fmp_f:.3f} / {fmp_r:.3f}  Mult {mult_f:.3f} / {mult_r:.3f}  "
            f"ratios {fmp_f / mult_f:.2f} / {fmp_r / mult_r:.2f}"
        )
    return write_json(Path(args.out), report)


if __name__ == "__main__":
    main()
