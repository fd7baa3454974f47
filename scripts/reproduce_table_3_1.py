"""Thesis Table 3.1 and Fig. 3.9: 8-shape heat-map KL of FMP against ProMP-VM-Mult.

    python scripts/reproduce_table_3_1.py            # 5 seeds, 3-min datasets, 10 000 samples
    python scripts/reproduce_table_3_1.py --quick    # 2 seeds, 30-s datasets, 2 000 samples

Writes ``table_3_1.json``, ``table_3_1.md`` and ``fig_3_9_heatmaps.png`` to ``--out``.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
from _common import markdown_table, output_dir, script_parser, write_json, write_markdown

from lfd_agents.experiments.chapter3 import table_3_1


def main(argv: list[str] | None = None) -> dict:
    parser = script_parser(__doc__, out="results/chapter3", jobs=None, seed=None)
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    if args.quick:
        result = table_3_1(seeds=(0, 1), duration=30.0, n_samples=2000)
    else:
        result = table_3_1()
    heatmaps = result.pop("heatmaps")
    mean, std = result["mean"], result["std"]
    result["ratios"] = {
        "forward": mean["fmp_forward"] / mean["mult_forward"],
        "reverse": mean["fmp_reverse"] / mean["mult_reverse"],
    }
    result["quick"] = args.quick
    write_json(out / "table_3_1.json", result)
    rows = [
        [
            "Forward KL",
            f"{mean['mult_forward']:.3f} +- {std['mult_forward']:.3f}",
            f"{mean['fmp_forward']:.3f} +- {std['fmp_forward']:.3f}",
        ],
        [
            "Reverse KL",
            f"{mean['mult_reverse']:.3f} +- {std['mult_reverse']:.3f}",
            f"{mean['fmp_reverse']:.3f} +- {std['fmp_reverse']:.3f}",
        ],
    ]
    text = (
        f"# Table 3.1 (8-shape), {len(result['per_seed'])} seeds, "
        f"{result['n_samples']} samples per model\n\n"
        + markdown_table(["", "ProMP-VM-Mult", "FMP"], rows)
        + f"\nRatios FMP / ProMP-VM-Mult: forward {result['ratios']['forward']:.2f}, "
        f"reverse {result['ratios']['reverse']:.2f} (thesis: 0.11/0.20 = 0.55, 0.28/0.53 = 0.53).\n"
        f"Grid: {result['grid']}.\n"
    )
    write_markdown(out / "table_3_1.md", text)
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    for ax, (name, title) in zip(
        axes,
        [("demonstrations", "Demonstrations"), ("mult", "ProMP-VM-Mult"), ("fmp", "FMP")],
        strict=True,
    ):
        ax.imshow(heatmaps[name].T, origin="lower", cmap="magma")
        ax.set_title(title)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    fig.savefig(out / "fig_3_9_heatmaps.png", dpi=110)
    plt.close(fig)
    print(text)
    return result


if __name__ == "__main__":
    main()
