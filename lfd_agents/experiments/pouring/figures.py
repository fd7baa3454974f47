"""Chapter 4's figures: databases, learning curves, entropy maps and the toys.

The databases (Fig. 4.6), the learning curves (Figs. 4.7-4.9), the entropy maps
(Fig. 4.10) and the toys (Figs. 4.3, 4.4).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from lfd_agents.core.plotting import (
    Runs,
    cost_label,
    covariance_ellipse,
    markdown_table,
    save_figure,
    write_markdown,
)


def pouring_databases(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Fig. 4.6: a subset of the databases' tilt profiles coloured by context."""
    result = runs[0]["result"]
    dims = [k for k in result if k != "cost"]
    # One panel per colouring: 1D by the pitcher's fill; 2D by each of its two fills.
    panels = [(k, c) for k in dims for c in ((0,) if k == "1d" else (0, 1))]
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4), squeeze=False)
    cmap = plt.get_cmap("viridis")
    names = ("initial pitcher fill c_pitcher", "desired mug fill c_mug")
    for ax, (key, column) in zip(axes[0], panels, strict=True):
        entry = result[key]
        contexts = np.asarray(entry["shown_contexts"])
        colour = contexts[:, column]
        norm = plt.Normalize(0.0, 1.0)
        for tilt, c in zip(np.asarray(entry["shown_tilts"]), colour, strict=True):
            ax.plot(entry["time"], tilt, color=cmap(norm(c)), lw=1)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("tilt (rad)")
        ax.set_title(f"{key.upper()} demonstrations, coloured by {names[column].split(' c_')[0]}")
        bar = fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax)
        bar.set_label(f"{names[column]} (fraction of full)")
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
    ax_cost.set_ylabel(cost_label(summary.get("unit", "balls"), "test-set mean task cost"))
    ax_cost.legend()
    seeds = len({r["seed"] for r in runs})
    world = summary.get("env_id", f"lfd/PandaPouring{dims}D-v0")
    fig.suptitle(f"{dims}D-context pouring on {world}: median and quartiles over {seeds} seeds")
    return [save_figure(fig, folder / f"fig_4_{6 + dims}.png", quick=quick)]


def _factorial_points(cells: dict[str, Any]) -> list[int]:
    """Requests of the factorial's columns: 5, 10, 20 where evaluated, else the last point."""
    points = [n for n in (5, 10, 20) if all(n in e["eval_at"] for e in cells.values())]
    return points or [max(next(iter(cells.values()))["eval_at"])]


def factorial_table(summary: dict[str, Any]) -> str:
    """The study's model x acquisition table: median test cost after 5, 10 and 20 requests.

    One row per model, one column per (acquisition, requests); the cells are the medians
    over the seeds of the test-set mean cost.
    """
    cells = summary["summary"]
    at = _factorial_points(cells)
    models = list(dict.fromkeys(name.split("-", 1)[0] for name in cells))
    acquisitions = list(dict.fromkeys(name.split("-", 1)[1] for name in cells))
    header = ["model", *(f"{a} @{n}" for a in acquisitions for n in at)]
    rows = []
    for model in models:
        row: list[Any] = [model]
        for acquisition in acquisitions:
            entry = cells.get(f"{model}-{acquisition}")
            for n in at:
                if entry is None or n not in entry["eval_at"]:
                    row.append("")
                else:
                    row.append(float(entry["median_cost"][entry["eval_at"].index(n)]))
        rows.append(row)
    return markdown_table(header, rows)


def factorial(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """The study's factorial: median cost per model x acquisition after 5, 10, 20 requests."""
    cells = summary["summary"]
    models = list(dict.fromkeys(name.split("-", 1)[0] for name in cells))
    acquisitions = list(dict.fromkeys(name.split("-", 1)[1] for name in cells))
    points = _factorial_points(cells)
    # One more narrow column for the colour bar (save_figure's tight layout keeps it apart).
    fig, axes = plt.subplots(
        1,
        len(points) + 1,
        figsize=(4.4 * len(points) + 1.2, 3.8),
        squeeze=False,
        gridspec_kw={"width_ratios": [1] * len(points) + [0.06]},
    )
    values = np.full((len(points), len(models), len(acquisitions)), np.nan)
    for i, model in enumerate(models):
        for j, acquisition in enumerate(acquisitions):
            entry = cells.get(f"{model}-{acquisition}")
            for p, n in enumerate(points):
                if entry is not None:
                    values[p, i, j] = entry["median_cost"][entry["eval_at"].index(n)]
    low, high = np.nanmin(values), np.nanmax(values)
    for p, (ax, n) in enumerate(zip(axes[0][:-1], points, strict=True)):
        image = ax.imshow(values[p], cmap="viridis_r", vmin=low, vmax=high)
        middle = (low + high) / 2
        for (i, j), value in np.ndenumerate(values[p]):
            if np.isnan(value):  # a structure variant runs the uncertainty only
                continue
            colour = "k" if value < middle else "w"  # dark on the bright (low) cells
            ax.text(j, i, f"{value:.2f}", ha="center", va="center", color=colour, fontsize=8)
        ax.set_xticks(range(len(acquisitions)), acquisitions, rotation=30, ha="right")
        ax.set_yticks(range(len(models)), models)
        ax.set_title(f"after {n} requests")
    unit = summary.get("unit", "units")
    fig.colorbar(image, cax=axes[0][-1], label=cost_label(unit, "median cost, lower is better"))
    seeds = len({r["seed"] for r in runs})
    fig.suptitle(f"{summary['dims']}D liquid pouring, model x acquisition ({seeds} seeds)")
    table = write_markdown(folder / "factorial.md", factorial_table(summary), quick=quick)
    return [save_figure(fig, folder / "factorial.png", quick=quick), table]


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
            ax.add_patch(
                covariance_ellipse(mean, cov, fill=False, ec="white", lw=1 + 2 * weight, alpha=0.8)
            )
        demonstrated = np.asarray(frame["demonstrated"])
        ax.scatter(*demonstrated.T, marker="*", s=160, color="0.6", edgecolor="k", clip_on=False)
        ax.scatter(*frame["next"], marker="*", s=220, color="red", edgecolor="k", clip_on=False)
        ax.set_xlim(0.05, 1.0)
        ax.set_ylim(0.05, 1.0)
        ax.set_xlabel("pitcher fill (context 0: a share of its capacity)")
        ax.set_ylabel("desired mug fill (context 1: a share of the target's range)")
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
        axes[1].add_patch(covariance_ellipse(mean, cov, sigmas=2.0, fill=False, ec="C2"))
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
        ax.set_xlabel("x (toy input, no unit)")
    paths = [save_figure(fig, folder / "fig_4_3.png", quick=quick)]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (noise, gp) in zip(axes, result["gps"].items(), strict=True):
        mean, std = np.asarray(gp["mean"]), np.asarray(gp["std"])
        ax.scatter(x, y, s=8, color="0.7")
        ax.plot(query, mean, color="C1")
        ax.fill_between(query, mean - 2 * std, mean + 2 * std, alpha=0.3)
        ax.set_title(f"GP, noise std {noise}")
        ax.set_xlabel("x (toy input, no unit)")
    paths.append(save_figure(fig, folder / "fig_4_4.png", quick=quick))
    return paths
