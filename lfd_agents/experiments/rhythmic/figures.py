"""Chapter 3's figures: heat-maps and Table 3.1, Fig. 3.3, the limit cycles, the robot."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from lfd_agents.core.plotting import (
    Runs,
    markdown_table,
    save_figure,
    write_markdown,
)


def table_3_1(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Fig. 3.9's heat-maps of the first seed and Table 3.1 as markdown."""
    heatmaps = next(r["result"]["heatmaps"] for r in runs if "heatmaps" in r["result"])
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    panels = [("demonstrations", "Demonstrations"), ("mult", "ProMP-VM-Mult"), ("fmp", "FMP")]
    for ax, (name, title) in zip(axes, panels, strict=True):
        image = ax.imshow(np.asarray(heatmaps[name]).T, origin="lower", cmap="magma")
        ax.set_title(title)
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel("1st principal axis of the demonstrations")
        fig.colorbar(image, ax=ax, fraction=0.046, label="share of the points per cell")
    axes[0].set_ylabel("2nd principal axis")
    mean, std = summary["mean"], summary["std"]
    rows = [
        [
            f"{kind.title()} KL",
            f"{mean[f'mult_{kind}']:.3f} +- {std[f'mult_{kind}']:.3f}",
            f"{mean[f'fmp_{kind}']:.3f} +- {std[f'fmp_{kind}']:.3f}",
        ]
        for kind in ("forward", "reverse")
    ]
    ratios = summary["ratios"]
    text = (
        f"# Table 3.1 (8-shape), {len(summary['per_seed'])} seeds, "
        f"{summary['n_samples']} samples per model\n\n"
        + markdown_table(["", "ProMP-VM-Mult", "FMP"], rows)
        + f"\nRatios FMP / ProMP-VM-Mult: forward {ratios['forward']:.2f}, reverse "
        f"{ratios['reverse']:.2f} (thesis: 0.11/0.20 = 0.55, 0.28/0.53 = 0.53).\n"
        f"Grid: {summary['grid']}.\n"
    )
    return [
        save_figure(fig, folder / "fig_3_9_heatmaps.png", quick=quick),
        write_markdown(folder / "table_3_1.md", text, quick=quick),
    ]


def fig_3_3(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Fig. 3.3's panels (a), (c), (d), (f) and the KL table."""
    result = runs[0]["result"]
    fig, axes = plt.subplots(1, 4, figsize=(14, 3.2), sharey=True)
    panels = [
        ("demonstrations", "(a) demonstrations"),
        ("rbf_reconstruction", "(c) RBF reconstruction"),
        ("rbf_promp_samples", "(d) RBF ProMP samples"),
        ("fmp_samples", "(f) FMP samples"),
    ]
    for ax, (key, title) in zip(axes, panels, strict=True):
        ax.plot(np.asarray(result[key])[:, :, 0].T, lw=0.8)
        ax.set_title(title)
        ax.set_xlabel("time step")
    axes[0].set_ylabel("position (toy units)")
    rows = [
        ["Forward KL", summary["rbf_promp"]["forward_kl"], summary["fmp"]["forward_kl"]],
        ["Reverse KL", summary["rbf_promp"]["reverse_kl"], summary["fmp"]["reverse_kl"]],
    ]
    text = (
        "# Fig. 3.3 toy (20 non-aligned point-to-point demonstrations)\n\n"
        + markdown_table(
            ["", "ProMP, 20 RBFs, 5 Gaussians", "FMP (symmetrised), 5 Gaussians"], rows
        )
        + f"\nRBF reconstruction RMSE of the demonstrations: "
        f"{summary['rbf_reconstruction_rmse']:.4f}.\n"
    )
    return [
        save_figure(fig, folder / "fig_3_3.png", quick=quick),
        write_markdown(folder / "fig_3_3.md", text, quick=quick),
    ]


def limit_cycles(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Figs. 3.5-3.7 and 3.10 (generations from the starts), Fig. 3.11 and the tables."""
    out = []
    text = (
        "# Limit cycles (Figs. 3.5-3.7, 3.10)\n\n"
        "Mean distance (m) of the last period to the demonstrations.\n\n"
    )
    names = {"polishing": "fig_3_5_3_7_polishing.png", "eight": "fig_3_10_eight.png"}
    for result in (r["result"] for r in runs):
        kind = result["kind"]
        if kind == "wiping":
            fig, axes = plt.subplots(3, 1, figsize=(9, 6), sharex=True)
            for mode, style in (("mean", "-"), ("sample", "--")):
                trajectory = np.asarray(result[f"{mode}_trajectory"])
                for k, ax in enumerate(axes):
                    ax.plot(trajectory[:, k], style, lw=0.9, label=mode)
                    ax.set_ylabel("xyz"[k] + " (m)")
            axes[0].legend()
            axes[-1].set_xlabel("sample (20 Hz)")
            out.append(save_figure(fig, folder / "fig_3_11_generation.png", quick=quick))
            continue
        models = list(result["trajectories"])
        fig = plt.figure(figsize=(4.2 * len(models), 4))
        demo = np.asarray(result["demonstration"])
        for n, model in enumerate(models, start=1):
            ax = fig.add_subplot(1, len(models), n, projection="3d")
            ax.plot(*demo.T, color="0.8", lw=0.4)
            for label, trajectory in result["trajectories"][model].items():
                trajectory = np.asarray(trajectory)
                ax.plot(*trajectory.T, lw=1.0, label=label)
                ax.scatter(*trajectory[0], s=12)
            ax.set_title(f"{kind}: {model}", fontsize=9)
            ax.set_xlabel("x (m)", fontsize=7)
            ax.set_ylabel("y (m)", fontsize=7)
            ax.set_zlabel("z (m)", fontsize=7)
        fig.axes[0].legend(fontsize=6, loc="upper left")
        out.append(save_figure(fig, folder / names[kind], quick=quick))
        labels = list(result["start_distance"])
        rows = [["start's distance", *[result["start_distance"][s] for s in labels]]]
        rows += [[m, *[d[s] for s in labels]] for m, d in result["distances"].items()]
        text += f"## {kind}\n\n" + markdown_table(["", *labels], rows) + "\n"
    spread = summary["fig_3_11"]
    phases = {"estimated phase": spread, "window phase (thesis)": spread.get("window", {})}
    text += "## Fig. 3.11: 400-step wiping generations (m)\n\n" + markdown_table(
        ["FMP phase", "mode", "cycle-to-cycle spread", "spread across 5 runs"],
        [
            [phase, m, values[m]["cycle_to_cycle_spread"], values[m]["across_runs_spread"]]
            for phase, values in phases.items()
            for m in ("mean", "sample")
            if m in values
        ],
    )
    out.append(write_markdown(folder / "limit_cycles.md", text, quick=quick))
    return out


def wiping_robot(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """The ink each start erased, per mode (table) and as bars."""
    names = {"estimate": "estimated phase", "window": "window phase (thesis)"}
    cases = {
        f"{mode}, {names[phase]}": summary[phase][mode]
        for phase in ("estimate", "window")
        for mode in ("mean", "sample")
        if mode in summary.get(phase, {})
    }
    rows = [
        [case, str([round(v, 3) for v in start]), erased]
        for case, result in cases.items()
        for start, erased in zip(result["starts"], result["ink_erased"], strict=True)
    ]
    first = next(iter(cases.values()))
    text = (
        "# FMP wiping on lfd/PandaWiping-v0 (20 s per start)\n\n"
        + markdown_table(["FMP mode, phase", "start (m)", "ink erased"], rows)
        + f"\nThe oracle's demonstration erased {first['demonstration_ink_erased']:.3f} "
        f"of its ink; {first['n_windows']} windows.\n"
    )
    fig, ax = plt.subplots(figsize=(7, 3.5))
    width = 0.8 / len(cases)
    for k, (case, result) in enumerate(cases.items()):
        starts = np.arange(len(result["ink_erased"]))
        offset = (k - (len(cases) - 1) / 2) * width
        ax.bar(starts + offset, result["ink_erased"], width, label=case)
    ax.set_xticks(np.arange(len(first["ink_erased"])))
    ax.set_xlabel("start position (index; the table gives them in m)")
    ax.set_ylabel("share of the ink erased in 20 s")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=7)
    return [
        save_figure(fig, folder / "wiping_robot.png", quick=quick),
        write_markdown(folder / "wiping_robot.md", text, quick=quick),
    ]
