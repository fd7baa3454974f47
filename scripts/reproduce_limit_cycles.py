"""Thesis Figs. 3.5-3.7, 3.10 and 3.11: returning to the limit cycle, long generations.

Generation from start positions inside and outside the demonstrations, and long
generations in mean and sample mode.

    python scripts/reproduce_limit_cycles.py            # 3-min polishing/8-shape, 2-min wiping
    python scripts/reproduce_limit_cycles.py --quick    # 30-s datasets

For polishing and the 8-shape: the distance of the last period of a 12 s generation to
the nearest demonstration point, for FMP, ProMP-VM with alignment (one period, f = 1,
one Gaussian) and ProMP-VM with 10 Gaussians on the windows, from four starts. For
wiping: 400-step FMP generations, cycle-to-cycle and across-run spreads per mode.
Writes ``limit_cycles.json``, ``limit_cycles.md`` and PNGs.
"""

from __future__ import annotations

import matplotlib.pyplot as plt
from _common import markdown_table, output_dir, script_parser, write_json, write_markdown

from lfd_agents.experiments.chapter3 import generation_spread, limit_cycles
from lfd_envs.domains.wiping.dataset import make_rhythmic_dataset


def plot_generations(dataset, result, path, title) -> None:
    models = list(result["trajectories"])
    fig = plt.figure(figsize=(4.2 * len(models), 4))
    demo = dataset.positions
    for n, model in enumerate(models, start=1):
        ax = fig.add_subplot(1, len(models), n, projection="3d")
        ax.plot(*demo.T, color="0.8", lw=0.4)
        for label, trajectory in result["trajectories"][model].items():
            ax.plot(*trajectory.T, lw=1.0, label=label)
            ax.scatter(*trajectory[0], s=12)
        ax.set_title(f"{title}: {model}", fontsize=9)
    fig.axes[0].legend(fontsize=6, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict:
    parser = script_parser(__doc__, out="results/chapter3", jobs=None, seed=0)
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    duration = 30.0 if args.quick else None
    summary: dict = {"quick": args.quick, "seed": args.seed}
    text = (
        "# Limit cycles (Figs. 3.5-3.7, 3.10)\n\n"
        "Mean distance (m) of the last period to the demonstrations.\n\n"
    )
    for kind, figure in (
        ("polishing", "fig_3_5_3_7_polishing.png"),
        ("eight", "fig_3_10_eight.png"),
    ):
        dataset = make_rhythmic_dataset(kind, seed=args.seed, duration=duration)
        result = limit_cycles(dataset, seed=args.seed)
        plot_generations(dataset, result, out / figure, kind)
        summary[kind] = {k: result[k] for k in ("period", "distances", "start_distance", "starts")}
        labels = list(result["start_distance"])
        rows = [["start's distance", *[result["start_distance"][s] for s in labels]]]
        rows += [[model, *[d[s] for s in labels]] for model, d in result["distances"].items()]
        text += f"## {kind}\n\n" + markdown_table(["", *labels], rows) + "\n"
    wiping = make_rhythmic_dataset("wiping", seed=args.seed, duration=duration)
    spread = generation_spread(wiping, seed=args.seed)
    summary["fig_3_11"] = {mode: spread[mode] for mode in ("mean", "sample")}
    text += "## Fig. 3.11: 400-step wiping generations (m)\n\n" + markdown_table(
        ["mode", "cycle-to-cycle spread", "spread across 5 runs"],
        [
            [mode, spread[mode]["cycle_to_cycle_spread"], spread[mode]["across_runs_spread"]]
            for mode in ("mean", "sample")
        ],
    )
    fig, axes = plt.subplots(3, 1, figsize=(9, 6), sharex=True)
    for mode, style in (("mean", "-"), ("sample", "--")):
        for k, ax in enumerate(axes):
            ax.plot(spread[f"{mode}_trajectory"][:, k], style, lw=0.9, label=mode)
            ax.set_ylabel("xyz"[k] + " (m)")
    axes[0].legend()
    axes[-1].set_xlabel("sample (20 Hz)")
    fig.tight_layout()
    fig.savefig(out / "fig_3_11_generation.png", dpi=110)
    plt.close(fig)
    write_json(out / "limit_cycles.json", summary)
    write_markdown(out / "limit_cycles.md", text)
    print(text)
    return summary


if __name__ == "__main__":
    main()
