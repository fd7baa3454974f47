"""Figures of runs: learning curves of histories (learners and RL baselines on one axis)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from lfd_agents.history import History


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
