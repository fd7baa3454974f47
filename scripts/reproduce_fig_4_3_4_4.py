"""Reproduce thesis Figs. 4.3 and 4.4 (aleatoric vs epistemic on a toy) and the coin example.

    python scripts/reproduce_fig_4_3_4_4.py [--quick]

Fig. 4.3: ``y = x`` with high noise on the left cluster and low noise on the right, a
2-component BGMM: (a) data, (b) MAP with the components, (c) aleatoric std, (d)
epistemic std, (e) entropies of the aleatoric, epistemic and full conditionals.
Fig. 4.4: zero-mean GPs with a low and a high noise level on the same data. Section
4.5.1: the entropies of the gold and silver coins (thesis: 0.69 and 0.64).
Writes ``<out>/fig_4_3.png``, ``fig_4_4.png`` and ``toys.json``.
"""

from __future__ import annotations

from typing import Any

import matplotlib.pyplot as plt
import numpy as np
from _common import output_dir, script_parser, write_json

from lfd_agents.experiments import chapter4


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(
        __doc__, out="results/chapter4", quick="fewer query points", jobs=None, seed=None
    )
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    x, y = chapter4.toy_dataset()
    query = np.linspace(-10.0, 10.0, 41 if args.quick else 401)
    toy = chapter4.toy_uncertainties(x, y, query)
    fig, axes = plt.subplots(1, 5, figsize=(22, 4))
    axes[0].scatter(x, y, s=8)
    axes[0].set_title("(a) data")
    axes[1].scatter(x, y, s=8, color="0.7")
    axes[1].plot(query, toy["map"], color="C1", label="MAP")
    for mean, cov in zip(toy["component_means"], toy["component_covariances"], strict=True):
        values, vectors = np.linalg.eigh(cov)
        angle = np.arctan2(vectors[1, 1], vectors[0, 1])
        t = np.linspace(0, 2 * np.pi, 100)
        ring = np.stack([2 * np.sqrt(values[1]) * np.cos(t), 2 * np.sqrt(values[0]) * np.sin(t)])
        rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
        axes[1].plot(*(rotation @ ring + mean[:, None]), color="C2")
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
    fig.tight_layout()
    fig.savefig(out / "fig_4_3.png", dpi=100)
    plt.close(fig)
    print(f"wrote {out / 'fig_4_3.png'}")

    gps = {noise: chapter4.toy_gp(x, y, query, noise) for noise in (0.1, 1.0)}
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, (noise, gp) in zip(axes, gps.items(), strict=True):
        ax.scatter(x, y, s=8, color="0.7")
        ax.plot(query, gp["mean"], color="C1")
        ax.fill_between(query, gp["mean"] - 2 * gp["std"], gp["mean"] + 2 * gp["std"], alpha=0.3)
        ax.set_title(f"GP, noise std {noise}")
        ax.set_xlabel("x")
    fig.tight_layout()
    fig.savefig(out / "fig_4_4.png", dpi=100)
    plt.close(fig)
    print(f"wrote {out / 'fig_4_4.png'}")

    def at(value: float) -> int:
        return int(np.argmin(np.abs(query - value)))

    coins = chapter4.coin_entropies()
    print(f"coin entropies: gold {coins['gold']:.2f}, silver {coins['silver']:.2f}")
    points = {
        f"x={v}": {
            k: float(toy[k][at(v)]) for k in toy if k.startswith(("entropy", "epist", "alea"))
        }
        for v in (-2.5, 3.5, 8.0)
    }
    for name, values in points.items():
        print(name, {k: round(v, 3) for k, v in values.items()})
    payload = {
        "coins": coins,
        "points": points,
        "gp_std_at_left_cluster": {str(n): float(g["std"][at(-2.5)]) for n, g in gps.items()},
        "gp_std_at_right_cluster": {str(n): float(g["std"][at(3.5)]) for n, g in gps.items()},
    }
    write_json(out / "toys.json", payload)
    return payload


if __name__ == "__main__":
    main()
