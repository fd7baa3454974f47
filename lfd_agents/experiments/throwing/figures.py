"""Chapter 5's figures: the database, goal selection and the learning curves.

The database (Figs. 5.1, 5.2), goal selection (Fig. 5.3) and the learning curves
(Figs. 5.4-5.8).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from lfd_agents.core.plotting import Runs, box_rectangle, covariance_ellipse, save_figure
from lfd_envs.context_box import ContextBox
from lfd_envs.domains.throwing.task import GOAL_HIGH, GOAL_LOW

#: The goal space G.
GOAL_SPACE = ContextBox(GOAL_LOW, GOAL_HIGH, name="goal")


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
    ax.add_patch(box_rectangle(GOAL_SPACE, color="0.8", zorder=0, label="goal space G"))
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
        ax.add_patch(box_rectangle(GOAL_SPACE, color="0.9", zorder=0))
        for mean, scale, weight in zip(
            frame["means"], frame["scales"], frame["weights"], strict=True
        ):
            ax.add_patch(covariance_ellipse(mean, scale, alpha=0.1 + 0.3 * weight))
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
