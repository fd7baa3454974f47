"""The RL comparison's figure and table: learning curves against the learners' yardstick."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import numpy as np

from lfd_agents.core.plotting import Runs, cost_label, markdown_table, save_figure, write_markdown

#: Line styles of the reference learner after 5, 10 and 20 demonstrations.
_LEARNER_STYLES = (":", "--", "-")


def match_text(entry: dict[str, Any]) -> str:
    """``rollouts_to_match`` in words: ``1250 [750, 2000]`` or ``not within 5000``."""
    budget = entry["budget"]
    low, high = entry["interval_90"]
    if entry["median"] is None:
        bound = "" if low is None else f" [{low}, not within]"
        return f"not within {budget}{bound}"
    upper = "not within" if high is None else str(high)
    return f"{entry['median']} [{low}, {upper}]"


def cost_text(stats: dict[str, float]) -> str:
    """A median and its quartiles: ``0.081 (0.07-0.09)``."""
    return f"{stats['median']:.3g} ({stats['q25']:.3g}-{stats['q75']:.3g})"


def comparison_rows(summary: dict[str, Any]) -> list[list[Any]]:
    """One row per RL method: rollouts to match (90 % interval), final cost, seeds, budget."""
    rows = []
    for method, entry in summary["rollouts_to_match"].items():
        curve = summary["curves"][method]
        rows.append(
            [
                method,
                match_text(entry),
                cost_text(summary["final_cost"][method]),
                len(curve["seeds"]),
                entry["budget"],
            ]
        )
    return rows


def rl_comparison(runs: Runs, summary: dict[str, Any], folder: Path, quick: bool) -> list[Path]:
    """Median test cost (quartile band) against rollouts, the yardstick as lines, a table."""
    fig, ax = plt.subplots(figsize=(7.5, 4.6))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, (method, curve) in enumerate(summary["curves"].items()):
        # Rollouts on a log axis: 0 (the starting policy) is drawn at 1.
        x = np.maximum(np.asarray(curve["rollouts"], dtype=float), 1.0)
        colour = colours[k % len(colours)]
        ax.step(x, curve["median"], where="post", color=colour, label=method)
        ax.fill_between(x, curve["q25"], curve["q75"], step="post", color=colour, alpha=0.2)
    reference = summary["reference"]
    learner = summary["learners"][reference["method"]]
    styles = dict(zip((5, 10, 20), _LEARNER_STYLES, strict=True))
    shown = set()
    for count, used, median in zip(
        learner["n_demonstrations"], learner["n_used"], learner["median"], strict=True
    ):
        if count not in styles or used in shown:
            continue
        shown.add(used)
        plural = "s" if used != 1 else ""
        label = f"{reference['method']}, {used} demonstration{plural}"
        ax.axhline(median, color="k", lw=1.0, ls=styles[count], label=label)
    ax.set_xscale("log")
    ax.set_xlabel("rollouts (training episodes; the start drawn at 1)")
    ax.set_ylabel(cost_label(summary["unit"], "test task cost"))
    seeds = sorted({r["seed"] for r in runs})
    over = f"seed {seeds[0]}" if len(seeds) == 1 else f"seeds {seeds[0]}-{seeds[-1]}"
    ax.set_title(
        f"{summary['env_id']}: RL against learning from demonstration\n"
        f"median and quartiles over {over}, {summary['n_test']} test contexts"
        f"{' (partial: not every planned seed yet)' if summary['partial'] else ''}",
        fontsize=10,
    )
    ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    text = (
        f"# RL against learning from demonstration on {summary['env_id']}\n\n"
        f"Yardstick: {reference['method']}'s median test cost after "
        f"{reference['n_demonstrations']} demonstrations, {reference['median_cost']:.4g} "
        f"{summary['unit']} ({len(reference['seed_costs'])} seeds, {summary['n_test']} test "
        "contexts). Rollouts to match: the first rollout count at which a method's median "
        "test cost reaches it, with a bootstrap 90 % interval over the seeds of both.\n\n"
        + markdown_table(
            ["RL method", "rollouts to match [90 %]", "final cost (quartiles)", "seeds", "budget"],
            comparison_rows(summary),
        )
        + ("\nPartial: not every planned seed has finished.\n" if summary["partial"] else "")
    )
    name = summary["task"]
    return [
        save_figure(fig, folder / f"compare_rl_{name}.png", quick=quick),
        write_markdown(folder / f"compare_rl_{name}.md", text, quick=quick),
    ]
