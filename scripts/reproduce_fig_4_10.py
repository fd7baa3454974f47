"""Reproduce thesis Fig. 4.10: the epistemic entropy over the 2D context space, first 3 requests.

    python scripts/reproduce_fig_4_10.py [--seed 0] [--quick]

Two random initial demonstrations from the 2D pouring database, then three requests by
the entropy strategy. Each panel: the entropy heat-map (bright = uncertain), the
demonstrations (grey stars), the next request (red star) and the ellipses of the scale
matrices of the components' context marginals (line width ~ weight). ``--quick`` uses a
4 x 4 database and a coarse map.
Writes ``<out>/fig_4_10.png`` and ``fig_4_10.json`` (requested contexts, entropy range).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from _common import output_dir, script_parser, write_json
from _datasets import pouring_database
from matplotlib.patches import Ellipse

from lfd_agents.experiments import chapter4


def ellipse(mean: np.ndarray, cov: np.ndarray, weight: float) -> Ellipse:
    values, vectors = np.linalg.eigh(cov)
    angle = np.degrees(np.arctan2(vectors[1, 1], vectors[0, 1]))
    width, height = 2 * np.sqrt(values[1]), 2 * np.sqrt(values[0])
    return Ellipse(
        mean, width, height, angle=angle, fill=False, ec="white", lw=1 + 2 * weight, alpha=0.8
    )


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="results/chapter4", jobs=2, seed=0)
    parser.add_argument("--databases", default="results/pouring")
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    database = pouring_database(2, Path(args.databases), args.quick, args.jobs)
    resolution = 15 if args.quick else 60
    frames = chapter4.entropy_maps(database, seed=args.seed, resolution=resolution)
    fig, axes = plt.subplots(1, len(frames), figsize=(5 * len(frames), 4.4))
    for k, (ax, frame) in enumerate(zip(np.atleast_1d(axes), frames, strict=True)):
        image = frame["entropy"].reshape(resolution, resolution).T
        mesh = ax.imshow(
            image, origin="lower", extent=(0.05, 1.0, 0.05, 1.0), cmap="viridis", aspect="auto"
        )
        for mean, cov, weight in zip(
            frame["component_means"],
            frame["component_scales"],
            frame["component_weights"],
            strict=True,
        ):
            ax.add_patch(ellipse(mean, cov, weight))
        demonstrated = frame["demonstrated"]
        ax.scatter(*demonstrated.T, marker="*", s=160, color="0.6", edgecolor="k", clip_on=False)
        ax.scatter(*frame["next"], marker="*", s=220, color="red", edgecolor="k", clip_on=False)
        ax.set_xlim(0.05, 1.0)
        ax.set_ylim(0.05, 1.0)
        ax.set_xlabel("pitcher fill")
        ax.set_ylabel("desired mug fill")
        ax.set_title(f"iteration {k + 1}")
        fig.colorbar(mesh, ax=ax, label="epistemic entropy (nats)")
    fig.tight_layout()
    fig.savefig(out / "fig_4_10.png", dpi=110)
    plt.close(fig)
    print(f"wrote {out / 'fig_4_10.png'}")
    summary = [
        {
            "demonstrated": frame["demonstrated"],
            "next": frame["next"],
            "entropy_min": float(frame["entropy"].min()),
            "entropy_max": float(frame["entropy"].max()),
        }
        for frame in frames
    ]
    for k, frame in enumerate(summary):
        print(f"iteration {k + 1}: next request {np.round(frame['next'], 3).tolist()}")
    payload = {"seed": args.seed, "quick": args.quick, "frames": summary}
    write_json(out / "fig_4_10.json", payload)
    return payload


if __name__ == "__main__":
    main()
