"""The figures (and markdown tables) of the thesis experiments, from their run records.

Every function has the signature of :attr:`lfd_agents.core.sweep.Experiment.plot`:
``plot(runs, summary, folder, quick) -> list of paths``, reads the runs as the runner
stored them (JSON: lists, not arrays) and saves through
:func:`lfd_agents.core.plotting.save_figure`, which marks quick figures as such.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Ellipse, Rectangle  # noqa: E402

from lfd_agents.core.plotting import markdown_table, save_figure, write_markdown  # noqa: E402
from lfd_envs.domains.throwing.task import GOAL_HIGH, GOAL_LOW  # noqa: E402

Runs = list[dict[str, Any]]


def _goal_space(**style: Any) -> Rectangle:
    """The goal space G of the throwing world as a rectangle."""
    low = (float(GOAL_LOW[0]), float(GOAL_LOW[1]))
    size = GOAL_HIGH - GOAL_LOW
    return Rectangle(low, float(size[0]), float(size[1]), **style)


def _by_label(runs: Runs) -> dict[str, list[dict[str, Any]]]:
    out: dict[str, list[dict[str, Any]]] = {}
    for run in runs:
        out.setdefault(run["label"], []).append(run["result"])
    return out


# ==================================================================== chapter 3


def table_3_1(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Fig. 3.9's heat-maps of the first seed and Table 3.1 as markdown."""
    heatmaps = next(r["result"]["heatmaps"] for r in runs if "heatmaps" in r["result"])
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    panels = [("demonstrations", "Demonstrations"), ("mult", "ProMP-VM-Mult"), ("fmp", "FMP")]
    for ax, (name, title) in zip(axes, panels, strict=True):
        ax.imshow(np.asarray(heatmaps[name]).T, origin="lower", cmap="magma")
        ax.set_title(title)
        ax.set_xticks([])
        ax.set_yticks([])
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
        ax.set_xlabel("t")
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
        fig.axes[0].legend(fontsize=6, loc="upper left")
        out.append(save_figure(fig, folder / names[kind], quick=quick))
        labels = list(result["start_distance"])
        rows = [["start's distance", *[result["start_distance"][s] for s in labels]]]
        rows += [[m, *[d[s] for s in labels]] for m, d in result["distances"].items()]
        text += f"## {kind}\n\n" + markdown_table(["", *labels], rows) + "\n"
    spread = summary["fig_3_11"]
    text += "## Fig. 3.11: 400-step wiping generations (m)\n\n" + markdown_table(
        ["mode", "cycle-to-cycle spread", "spread across 5 runs"],
        [
            [m, spread[m]["cycle_to_cycle_spread"], spread[m]["across_runs_spread"]]
            for m in ("mean", "sample")
        ],
    )
    out.append(write_markdown(folder / "limit_cycles.md", text, quick=quick))
    return out


def wiping_robot(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """The ink each start erased, per mode (table) and as bars."""
    modes = {mode: summary[mode] for mode in ("mean", "sample") if mode in summary}
    rows = [
        [mode, str([round(v, 3) for v in start]), erased]
        for mode, result in modes.items()
        for start, erased in zip(result["starts"], result["ink_erased"], strict=True)
    ]
    text = (
        "# FMP wiping on lfd/PandaWiping-v0 (20 s per start)\n\n"
        + markdown_table(["mode", "start (m)", "ink erased"], rows)
        + f"\nThe oracle's demonstration erased {summary['mean']['demonstration_ink_erased']:.3f} "
        f"of its ink; {summary['mean']['n_windows']} windows.\n"
    )
    fig, ax = plt.subplots(figsize=(6, 3.5))
    width = 0.4
    for k, (mode, result) in enumerate(modes.items()):
        starts = np.arange(len(result["ink_erased"]))
        ax.bar(starts + (k - 0.5) * width, result["ink_erased"], width, label=mode)
    ax.set_xlabel("start position")
    ax.set_ylabel("share of the ink erased in 20 s")
    ax.set_ylim(0, 1.05)
    ax.legend()
    return [
        save_figure(fig, folder / "wiping_robot.png", quick=quick),
        write_markdown(folder / "wiping_robot.md", text, quick=quick),
    ]


# ==================================================================== chapter 4


def pouring_databases(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Fig. 4.6: a subset of the databases' tilt profiles coloured by context."""
    result = runs[0]["result"]
    dims = [k for k in result if k != "cost"]
    fig, axes = plt.subplots(1, len(dims), figsize=(5.5 * len(dims), 4))
    cmap = plt.get_cmap("viridis")
    for ax, key in zip(np.atleast_1d(axes), dims, strict=True):
        entry = result[key]
        contexts = np.asarray(entry["shown_contexts"])
        colour = contexts[:, 0] if key == "1d" else contexts[:, 1]
        for tilt, c in zip(np.asarray(entry["shown_tilts"]), colour, strict=True):
            ax.plot(entry["time"], tilt, color=cmap(c), lw=1)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("tilt (rad)")
        ax.set_title(
            f"{key.upper()}: coloured by {'pitcher fill' if key == '1d' else 'desired mug fill'}"
        )
    return [save_figure(fig, folder / "fig_4_6.png", quick=quick)]


_LABELS = {"active": "BGMM active", "random": "BGMM random", "gp": "GP", "conkey19": "Conkey19"}


def pouring(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Figs. 4.7-4.9: entropy and task cost against requested demonstrations."""
    dims = summary["dims"]
    fig, (ax_entropy, ax_cost) = plt.subplots(1, 2, figsize=(11, 4))
    for method, stats in summary["summary"].items():
        label = _LABELS.get(method, method)
        requests = np.arange(len(stats["median_entropy"]))
        line = ax_entropy.plot(requests, stats["median_entropy"], label=label)[0]
        ax_entropy.fill_between(
            requests, stats["q25_entropy"], stats["q75_entropy"], color=line.get_color(), alpha=0.2
        )
        at = np.array(stats["eval_at"])
        ax_cost.plot(at, stats["median_cost"], marker="o", color=line.get_color(), label=label)
        ax_cost.fill_between(
            at, stats["q25_cost"], stats["q75_cost"], color=line.get_color(), alpha=0.2
        )
    ax_entropy.set_xlabel("requested demonstrations")
    ax_entropy.set_ylabel("mean epistemic entropy (nats)")
    ax_cost.set_xlabel("requested demonstrations")
    ax_cost.set_ylabel(f"task cost ({summary.get('unit', 'balls')}), test-set mean")
    ax_cost.legend()
    seeds = len({r["seed"] for r in runs})
    world = summary.get("env_id", f"lfd/PandaPouring{dims}D-v0")
    fig.suptitle(f"{dims}D-context pouring on {world}: median and quartiles over {seeds} seeds")
    return [save_figure(fig, folder / f"fig_4_{6 + dims}.png", quick=quick)]


def _ellipse(mean: Any, cov: Any, *, sigmas: float = 1.0, **style: Any) -> Ellipse:
    """The ``sigmas``-standard-deviation ellipse of a 2 x 2 covariance (or scale) matrix."""
    values, vectors = np.linalg.eigh(np.asarray(cov))
    angle = np.degrees(np.arctan2(vectors[1, 1], vectors[0, 1]))
    width, height = 2 * sigmas * np.sqrt(values[1]), 2 * sigmas * np.sqrt(values[0])
    return Ellipse(mean, width, height, angle=angle, **style)


def fig_4_10(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Fig. 4.10: entropy maps with the demonstrations, the next request and the components."""
    result = runs[0]["result"]
    frames, resolution = result["frames"], result["resolution"]
    fig, axes = plt.subplots(1, len(frames), figsize=(5 * len(frames), 4.4))
    for k, (ax, frame) in enumerate(zip(np.atleast_1d(axes), frames, strict=True)):
        image = np.asarray(frame["entropy"]).reshape(resolution, resolution).T
        mesh = ax.imshow(
            image, origin="lower", extent=(0.05, 1.0, 0.05, 1.0), cmap="viridis", aspect="auto"
        )
        for mean, cov, weight in zip(
            frame["component_means"],
            frame["component_scales"],
            frame["component_weights"],
            strict=True,
        ):
            ax.add_patch(_ellipse(mean, cov, fill=False, ec="white", lw=1 + 2 * weight, alpha=0.8))
        demonstrated = np.asarray(frame["demonstrated"])
        ax.scatter(*demonstrated.T, marker="*", s=160, color="0.6", edgecolor="k", clip_on=False)
        ax.scatter(*frame["next"], marker="*", s=220, color="red", edgecolor="k", clip_on=False)
        ax.set_xlim(0.05, 1.0)
        ax.set_ylim(0.05, 1.0)
        ax.set_xlabel("pitcher fill")
        ax.set_ylabel("desired mug fill")
        ax.set_title(f"iteration {k + 1}")
        fig.colorbar(mesh, ax=ax, label="epistemic entropy (nats)")
    return [save_figure(fig, folder / "fig_4_10.png", quick=quick)]


def toys(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Figs. 4.3 (BGMM uncertainties) and 4.4 (GPs with two noise levels)."""
    result = runs[0]["result"]
    x, y, query = (np.asarray(result[k]) for k in ("x", "y", "query"))
    toy = result["toy"]
    fig, axes = plt.subplots(1, 5, figsize=(22, 4))
    axes[0].scatter(x, y, s=8)
    axes[0].set_title("(a) data")
    axes[1].scatter(x, y, s=8, color="0.7")
    axes[1].plot(query, toy["map"], color="C1", label="MAP")
    for mean, cov in zip(toy["component_means"], toy["component_covariances"], strict=True):
        axes[1].add_patch(_ellipse(mean, cov, sigmas=2.0, fill=False, ec="C2"))
    axes[1].set_title("(b) BGMM MAP and components")
    axes[2].plot(query, toy["aleatoric_std"])
    axes[2].set_title("(c) aleatoric std")
    axes[3].plot(query, toy["epistemic_std"])
    axes[3].set_title("(d) epistemic std")
    for key, label in (
        ("entropy_aleatoric", "aleatoric"),
        ("entropy_epistemic", "epistemic"),
        ("entropy_total", "aleatoric + epistemic"),
    ):
        axes[4].plot(query, toy[key], label=label)
    axes[4].legend()
    axes[4].set_title("(e) entropies (lower bounds, nats)")
    for ax in axes:
        ax.set_xlabel("x")
    paths = [save_figure(fig, folder / "fig_4_3.png", quick=quick)]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (noise, gp) in zip(axes, result["gps"].items(), strict=True):
        mean, std = np.asarray(gp["mean"]), np.asarray(gp["std"])
        ax.scatter(x, y, s=8, color="0.7")
        ax.plot(query, mean, color="C1")
        ax.fill_between(query, mean - 2 * std, mean + 2 * std, alpha=0.3)
        ax.set_title(f"GP, noise std {noise}")
        ax.set_xlabel("x")
    paths.append(save_figure(fig, folder / "fig_4_4.png", quick=quick))
    return paths


# ==================================================================== chapter 5


def throwing_database(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Fig. 5.1 (can paths of placing and throwing) and Fig. 5.2 (final positions)."""
    result = runs[0]["result"]
    fig = plt.figure(figsize=(7, 5))
    ax = fig.add_subplot(projection="3d")
    for thrown, path in zip(result["shown_thrown"], result["shown_can_paths"], strict=True):
        colour = "tab:orange" if thrown else "tab:blue"
        path = np.asarray(path)
        ax.plot(*path.T, color=colour)
        ax.scatter(*path[-1], color=colour, s=15)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title("can trajectories: placing (blue), throwing (orange)")
    paths = [save_figure(fig, folder / "fig_5_1.png", quick=quick)]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    ax.add_patch(_goal_space(color="0.8", zorder=0, label="goal space G"))
    final, thrown = np.asarray(result["final_positions"]), np.asarray(result["thrown"], dtype=bool)
    ax.scatter(final[~thrown, 0], final[~thrown, 1], s=8, color="tab:blue", label="placing")
    ax.scatter(final[thrown, 0], final[thrown, 1], s=8, color="tab:orange", label="throwing")
    ax.scatter([0], [0], marker="^", color="k", label="robot base")
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.legend(loc="upper left", fontsize=8)
    paths.append(save_figure(fig, folder / "fig_5_2.png", quick=quick))
    return paths


def fig_5_3(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Fig. 5.3: demonstrated goals, the goal marginal's components and the next request."""
    frames = runs[0]["result"]["frames"]
    fig, axes = plt.subplots(2, 3, figsize=(13, 6.5))
    for k, (ax, frame) in enumerate(zip(axes.ravel(), frames, strict=False)):
        ax.add_patch(_goal_space(color="0.9", zorder=0))
        for mean, scale, weight in zip(
            frame["means"], frame["scales"], frame["weights"], strict=True
        ):
            ax.add_patch(_ellipse(mean, scale, alpha=0.1 + 0.3 * weight))
        ax.scatter(
            *np.asarray(frame["demonstrated"]).T,
            marker="*",
            s=120,
            color="0.5",
            label="demonstrations",
        )
        ax.scatter(*frame["next"], marker="*", s=200, color="tab:orange", label="next goal")
        ax.set_xlim(GOAL_LOW[0] - 0.1, GOAL_HIGH[0] + 0.1)
        ax.set_ylim(GOAL_LOW[1] - 0.1, GOAL_HIGH[1] + 0.1)
        ax.set_aspect("equal")
        ax.set_title(f"request {k + 1}")
    axes[0, 0].legend(fontsize=7, loc="upper left")
    return [save_figure(fig, folder / "fig_5_3.png", quick=quick)]


def throwing_curves(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Figs. 5.4-5.6 and 5.8 (median and quartiles over seeds), with Fig. 5.7 for 5.8."""
    figure = summary["figure"]
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for label, stats in summary["summary"].items():
        at = np.array(stats["eval_at"])
        median, q25, q75 = (np.asarray(stats[k]) for k in ("median", "q25", "q75"))
        if at.size == 1:
            ax.errorbar(
                at + 0.2 * len(ax.lines), median, yerr=[median - q25, q75 - median],
                fmt="s", capsize=4, label=label,
            )  # fmt: skip
            continue
        line = ax.plot(at, median, marker="o", label=label)[0]
        ax.fill_between(at, q25, q75, color=line.get_color(), alpha=0.15)
    ax.set_xlabel("iterations (requests after the initial demonstrations)")
    ax.set_ylabel("task cost (m): median and quartiles over seeds")
    if figure == "5.6":
        ax.set_yscale("log")
    ax.set_title(f"Fig. {figure}")
    ax.legend(fontsize=8)
    paths = [save_figure(fig, folder / f"fig_{figure.replace('.', '_')}.png", quick=quick)]
    if figure == "5.8":
        shares = summary["per_iteration_intrinsic"]
        fig, ax = plt.subplots(figsize=(7, 3))
        ax.bar(np.arange(1, len(shares) + 1), shares)
        ax.set_xlabel("iteration")
        ax.set_ylabel("share of intrinsic motivation")
        ax.set_title(
            f"modality chosen by the active arbitration (mean {summary['share_intrinsic']:.2f})"
        )
        paths.append(save_figure(fig, folder / "fig_5_7.png", quick=quick))
    return paths


# ================================================================= RL comparison


def rl_comparison(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Mean test cost against demonstrations + rollouts, and the table of rollouts to match."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    for label, curve in summary["curves"].items():
        x = np.maximum(np.asarray(curve["x"], dtype=float), 0.8)
        ax.plot(x, curve["mean_cost"], marker="o", ms=3, label=label)
    ax.set_xscale("log")
    ax.axhline(summary["reference"]["cost"], color="k", lw=0.8, ls="--")
    ax.set_xlabel("demonstrations + executions (rollouts)")
    ax.set_ylabel("mean test task cost")
    ax.set_title(f"{summary['env_id']}: RL against learning from demonstration")
    ax.legend(fontsize=8)
    reference = summary["reference"]
    rows = [
        [m, "not within the budget" if n is None else n, f"{summary['cost_at_budget'][m]:.4g}"]
        for m, n in summary["rollouts_to_match"].items()
    ]
    seeds = sorted({r["seed"] for r in runs})
    text = (
        f"# RL against learning from demonstration on {summary['env_id']}\n\n"
        f"Best learner from demonstration: {reference['method']}, mean test cost "
        f"{reference['cost']:.4g} with {reference['n_demonstrations']} demonstrations "
        f"({summary['n_test']} test contexts, seeds {seeds}).\n\n"
        + markdown_table(["RL method", "rollouts to match", "cost at the budget"], rows)
        + f"\nBudget {summary['budget']} rollouts, evaluated every {summary['eval_every']}.\n"
    )
    name = summary["task"]
    return [
        save_figure(fig, folder / f"compare_rl_{name}.png", quick=quick),
        write_markdown(folder / f"compare_rl_{name}.md", text, quick=quick),
    ]
