"""Thesis Fig. 3.3: non-aligned point-to-point toy movements, symmetrised FMP vs RBF ProMP.

    python scripts/reproduce_fig_3_3.py [--quick]

Twenty toy demonstrations; FMP on the symmetrised (2T-periodic) demonstrations with 5
Gaussians against a ProMP of 20 normalised RBFs with 5 Gaussians, both scored with the
(time, position) heat-map KL of 10 000 samples (2 000 with ``--quick``). Writes
``fig_3_3.json``, ``fig_3_3.md`` and ``fig_3_3.png``.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
from _common import markdown_table, output_dir, script_parser, write_json, write_markdown

from lfd_agents.experiments.chapter3 import toy_point_to_point


def main(argv: list[str] | None = None) -> dict:
    parser = script_parser(__doc__, out="results/chapter3", jobs=None, seed=None)
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    result = toy_point_to_point(n_draws=2000 if args.quick else 10_000)
    summary = {
        "fmp": result["fmp"],
        "rbf_promp": result["rbf_promp"],
        "rbf_reconstruction_rmse": result["rbf_reconstruction_rmse"],
        "quick": args.quick,
    }
    write_json(out / "fig_3_3.json", summary)
    rows = [
        ["Forward KL", result["rbf_promp"]["forward_kl"], result["fmp"]["forward_kl"]],
        ["Reverse KL", result["rbf_promp"]["reverse_kl"], result["fmp"]["reverse_kl"]],
    ]
    text = (
        "# Fig. 3.3 toy (20 non-aligned point-to-point demonstrations)\n\n"
        + markdown_table(
            ["", "ProMP, 20 RBFs, 5 Gaussians", "FMP (symmetrised), 5 Gaussians"], rows
        )
        + "\nRBF reconstruction RMSE of the demonstrations: "
        f"{result['rbf_reconstruction_rmse']:.4f}.\n"
    )
    write_markdown(out / "fig_3_3.md", text)
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.2), sharey=True)
    panels = [
        (result["demonstrations"], "(a) demonstrations"),
        (result["rbf_reconstruction"], "(c) RBF reconstruction"),
        (result["rbf_promp_samples"], "(d) RBF ProMP samples"),
        (result["fmp_samples"], "(f) FMP samples"),
    ]
    for ax, (curves, title) in zip(axes, panels, strict=True):
        ax.plot(curves[:, :, 0].T, lw=0.8)
        ax.set_title(title)
        ax.set_xlabel("t")
    fig.tight_layout()
    fig.savefig(out / "fig_3_3.png", dpi=110)
    plt.close(fig)
    print(text)
    return summary


if __name__ == "__main__":
    main()
