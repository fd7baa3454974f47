"""The RL comparison's figure: the learning curves of the learners and the RL methods."""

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
