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
    # The thesis's layout: the first six requests, in a 2 x 3 grid.
    fig, axes = plt.subplots(2, 3, figsize=(13, 8.5))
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
        ax.set_xlabel("goal x (m)")
        ax.set_ylabel("goal y (m)")
    axes[0, 0].legend(fontsize=7, loc="upper left")
    fig.suptitle(f"Fig. 5.3: active imitation's first {len(frames)} requests (seed 0)", y=0.97)
    fig.text(
        0.5,
        0.005,
        "grey stars: demonstrated final can positions; orange: the next goal; ellipses: the "
        "goal marginal's components (1 sd, opacity = weight); grey box: the goal space G",
        ha="center",
        fontsize=9,
    )
    return [save_figure(fig, folder / "fig_5_3.png", quick=quick, rect=(0, 0.03, 1, 0.95))]


def throwing_curves(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Figs. 5.4-5.6 and 5.8 (median and quartiles over seeds), with Fig. 5.7 for 5.8."""
    figure = summary["figure"]
    name = folder / f"fig_{figure.replace('.', '_')}.png"
    if figure == "5.5":
        paths = [save_figure(_categorical(summary), name, quick=quick)]
    elif figure == "5.8":
        paths = [save_figure(_arbitration_panels(summary), name, quick=quick)]
    else:
        fig, ax = plt.subplots(figsize=(7, 4.2))
        _curves(ax, summary, list(summary["summary"]))
        if figure == "5.6":
            ax.set_yscale("log")
        ax.set_title(f"Fig. {figure}")
        paths = [save_figure(fig, name, quick=quick)]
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


def _curves(ax: Any, summary: dict[str, Any], labels: list[str]) -> None:
    """Median and quartile band over seeds of ``labels``' costs against iterations."""
    for label in labels:
        stats = summary["summary"][label]
        at = np.array(stats["eval_at"])
        median, q25, q75 = (np.asarray(stats[k]) for k in ("median", "q25", "q75"))
        line = ax.plot(at, median, marker="o", label=label)[0]
        ax.fill_between(at, q25, q75, color=line.get_color(), alpha=0.15)
    ax.set_xlabel("iterations (requests after the initial demonstrations)")
    ax.set_ylabel("task cost (m): median and quartiles over seeds")
    ax.legend(fontsize=8)


def _categorical(summary: dict[str, Any]) -> Any:
    """Fig. 5.5: each condition's final cost on a categorical axis (median, quartiles)."""
    fig, ax = plt.subplots(figsize=(7, 4.2))
    labels = list(summary["summary"])
    for x, label in enumerate(labels):
        stats = summary["summary"][label]
        median, q25, q75 = (float(np.asarray(stats[k])[-1]) for k in ("median", "q25", "q75"))
        ax.errorbar(x, median, yerr=[[median - q25], [q75 - median]], fmt="s", capsize=5)
    names = [
        f"{label}\n(after {summary['summary'][label]['eval_at'][-1]} trials)"
        if summary["summary"][label]["eval_at"][-1]
        else label
        for label in labels
    ]
    ax.set_xticks(range(len(labels)), names, fontsize=8)
    ax.set_ylabel("task cost (m): median and quartiles over seeds")
    ax.set_title("Fig. 5.5: demonstrations against intrinsically-motivated trials")
    return fig


def _arbitration_panels(summary: dict[str, Any]) -> Any:
    """Fig. 5.8 in three panels, one per claimed comparison of the active arbitration."""
    groups = [
        ("against the random arbitration", ["active", "random arbitration"]),
        (
            "against imitation only",
            ["active", "imitation only", "imitation, same demonstrations"],
        ),
        ("against intrinsic motivation only", ["active", "intrinsic only"]),
    ]
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.4), sharey=False)
    for ax, (title, labels) in zip(axes, groups, strict=True):
        _curves(ax, summary, [label for label in labels if label in summary["summary"]])
        ax.set_title(f"Fig. 5.8: {title}")
    axes[2].set_yscale("log")
    return fig


def effort(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Task cost against the teacher's effort and the total effort, per effort ratio."""
    fig, (by_teacher, by_total) = plt.subplots(1, 2, figsize=(13, 4.6))
    imitation = summary["summary"].get("imitation only")
    for label, stats in summary["summary"].items():
        at = np.asarray(stats["eval_at"], dtype=float)
        demos = np.asarray(stats["mean_demonstrations"], dtype=float)
        median = np.asarray(stats["median"])
        line = by_teacher.plot(demos, median, marker="o", label=label)[0]
        if label == "imitation only":
            continue
        ratio = float(label.rsplit(" ", 1)[-1])
        by_total.plot(ratio * demos + at - demos, median, marker="o", color=line.get_color())
        if imitation is not None:  # imitation only at the same ratio: dashed, same colour
            by_total.plot(
                ratio * np.asarray(imitation["mean_demonstrations"], dtype=float),
                imitation["median"],
                ls="--",
                color=line.get_color(),
                alpha=0.7,
            )
    by_teacher.set_xlabel("teacher's effort: demonstrations requested (mean over seeds)")
    by_total.set_xlabel(
        "total effort: ratio x demonstrations + autonomous trials (dashed: imitation only)"
    )
    for ax in (by_teacher, by_total):
        ax.set_ylabel("task cost (m): median over seeds")
    by_teacher.legend(fontsize=8)
    fig.suptitle(
        "Arbitration that weighs the teacher's effort (a demonstration = ratio trials)", y=0.95
    )
    return [save_figure(fig, folder / "effort.png", quick=quick, rect=(0, 0, 1, 0.9))]
