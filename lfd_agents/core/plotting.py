"""Figures of runs: learning curves of histories, and the saving of figures and tables.

* :func:`plot_histories`: learners and RL baselines on one axis.
* :func:`save_figure` and :func:`write_markdown`: every figure and table of the
  experiments goes through them; a quick variant's output says "quick" on it, so that it
  cannot pass for the full experiment.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from lfd_agents.core.history import History
from lfd_envs.storage import atomic_write

#: The mark on the figures and tables of quick variants.
QUICK_MARK = "QUICK VARIANT: a small test of the pipeline, not the experiment's result"


def save_figure(fig: Any, path: str | Path, *, quick: bool, dpi: int = 110) -> Path:
    """Save ``fig`` to ``path`` (tight layout), close it; quick figures carry :data:`QUICK_MARK`."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    if quick:
        fig.subplots_adjust(top=0.86)
        fig.text(0.5, 0.985, QUICK_MARK, ha="center", va="top", color="tab:red", fontsize=10)
    fig.savefig(target, dpi=dpi)
    plt.close(fig)
    return target


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A markdown table; floats with 3 significant digits."""

    def cell(value: Any) -> str:
        return f"{value:.3g}" if isinstance(value, float) else str(value)

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def write_markdown(path: str | Path, text: str, *, quick: bool) -> Path:
    """Write ``text`` to ``path`` atomically; quick tables start with :data:`QUICK_MARK`."""
    body = (f"> **{QUICK_MARK}**\n\n" + text) if quick else text
    return atomic_write(Path(path), lambda handle: handle.write(body.encode()))


def plot_histories(
    groups: Mapping[str, Sequence[History]],
    ax: Any = None,
    *,
    log_x: bool = True,
    ylabel: str = "mean test task cost",
) -> Any:
    """Mean test cost (over runs, with its range) against results received, one line per group.

    The x-axis is ``eval_n_results``: demonstrations plus executions (for RL,
    rollouts), so learners from demonstration and RL baselines share one plot. Runs
    of a group are cut to their common number of evaluations. Returns the axes.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4.2))
    for label, histories in groups.items():
        if not histories:
            continue
        n = min(len(h.eval_n_results) for h in histories)
        x = np.asarray(histories[0].eval_n_results[:n], dtype=np.float64)
        curves = np.array([h.mean_eval_costs[:n] for h in histories])
        x_plot = np.maximum(x, 0.8) if log_x else x
        (line,) = ax.plot(x_plot, curves.mean(axis=0), marker="o", ms=3, label=label)
        if len(curves) > 1:
            ax.fill_between(
                x_plot, curves.min(axis=0), curves.max(axis=0), color=line.get_color(), alpha=0.15
            )
    if log_x:
        ax.set_xscale("log")
    ax.set_xlabel("demonstrations + executions (rollouts)")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=8)
    return ax
