"""Chapter 4's figures: databases, learning curves, entropy maps and the toys.

The databases (Fig. 4.6), the learning curves (Figs. 4.7-4.9), the entropy maps
(Fig. 4.10) and the toys (Figs. 4.3, 4.4).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from lfd_agents.core.plotting import Runs, covariance_ellipse, save_figure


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
