"""Figures of runs: learning curves of histories, and the saving of figures and tables.

* :func:`plot_histories`: learners and RL baselines on one axis.
* :func:`save_figure` and :func:`write_markdown`: every figure and table of the
  experiments goes through them; a quick variant's output says "quick" on it, so that it
  cannot pass for the full experiment.
* :func:`covariance_ellipse` and :func:`box_rectangle`: a 2-D Gaussian component and a
  2-D context box as patches.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Ellipse, Rectangle

from lfd_agents.core.history import History
from lfd_envs.context_box import ContextBox
from lfd_envs.storage import atomic_write

#: What every figure function of an experiment reads: the run records as the runner
#: stored them (JSON: lists, not arrays), in stage order. A figure function is
#: ``plot(runs, summary, folder, quick) -> list of paths`` (``Experiment.plot``) and
#: saves through :func:`save_figure`, which marks quick figures as such.
Runs = list[dict[str, Any]]

#: The mark on the figures and tables of quick variants.
QUICK_MARK = "QUICK VARIANT: a small test of the pipeline, not the experiment's result"


#: What a cost unit means, for the axis labels of every figure in that unit.
UNIT_MEANINGS = {"units": "1 unit = 1/60 of the mug's brim volume", "balls": "balls"}


def cost_label(unit: str, what: str = "task cost") -> str:
    """An axis label ``"<what> (<unit>)"``; the liquid's units say what a unit is."""
    if not unit:
        return what
    meaning = UNIT_MEANINGS.get(unit)
    if meaning is None or meaning == unit:
        return f"{what} ({unit})"
    return f"{what} ({unit}; {meaning})"


def save_figure(
    fig: Any,
    path: str | Path,
    *,
    quick: bool,
    dpi: int = 110,
    rect: tuple[float, float, float, float] | None = None,
) -> Path:
    """Save ``fig`` to ``path`` (tight layout), close it; quick figures carry :data:`QUICK_MARK`.

    ``rect`` (left, bottom, right, top in figure fractions): the area the tight layout
    fills, leaving room for a title or a caption outside it.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout(rect=rect)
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


def covariance_ellipse(mean: Any, cov: Any, *, sigmas: float = 1.0, **style: Any) -> Ellipse:
    """The ``sigmas``-standard-deviation ellipse of a 2 x 2 covariance (or scale) matrix."""
    values, vectors = np.linalg.eigh(np.asarray(cov))
    angle = np.degrees(np.arctan2(vectors[1, 1], vectors[0, 1]))
    width, height = 2 * sigmas * np.sqrt(values[1]), 2 * sigmas * np.sqrt(values[0])
    return Ellipse(mean, width, height, angle=angle, **style)


def box_rectangle(box: ContextBox, **style: Any) -> Rectangle:
    """A 2-D context box (e.g. throwing's goal space G) as a rectangle patch."""
    if box.dims != 2:
        raise ValueError(f"box_rectangle draws 2-D boxes, found {box.dims} dimensions")
    size = box.high - box.low
    return Rectangle(
        (float(box.low[0]), float(box.low[1])), float(size[0]), float(size[1]), **style
    )
