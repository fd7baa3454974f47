"""The architecture as a picture, drawn from the code's own imports.

    python scripts/draw_architecture.py [--out lfd-output]    (docs: --out docs)

Reads every module of ``lfd_envs`` and ``lfd_agents`` (their ``import`` statements, as
text: nothing is imported), groups them into the packages of :data:`GROUPS`, and draws
one box per group (with its modules' number and lines) and one arrow per pair of
groups that import each other, its width growing with the number of import statements.
Writes ``<out>/architecture.png`` and ``<out>/architecture.json`` (the groups, their
modules and the edges); an arrow that points up the layers would be a layering
violation, and the JSON lists it under ``upward``.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
from _common import output_dir, script_parser, write_json  # noqa: E402
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]

#: (group, module prefixes, column, layer, what): the most specific prefix that matches a
#: module names its group; columns 0 (lfd_agents) and 1 (lfd_envs), layers from the top.
GROUPS: tuple[tuple[str, tuple[str, ...], int, int, str], ...] = (
    ("api", ("lfd_agents",), 0, 0, "the public names (lfd_agents.X)"),
    ("cli", ("lfd_agents.cli",), 0, 1, "lfd, lfd report"),
    ("experiments", ("lfd_agents.experiments",), 0, 2, "registry, studies, a task's learners"),
    ("learners", ("lfd_agents.learners",), 0, 3, "active, arbitration, rhythmic, RL"),
    ("primitives", ("lfd_agents.primitives",), 0, 4, "basis, ProMP, FMP, BGMM-ProMP"),
    ("maths", ("lfd_agents.maths",), 0, 5, "mixtures, Student-t, search, metrics"),
    ("core", ("lfd_agents.core",), 0, 6, "protocol, runner, history, sweep"),
    ("validation", ("lfd_agents._validation",), 0, 7, "checks of estimator arguments"),
    ("domains", ("lfd_envs.domains",), 1, 2, "wiping, pouring, throwing: task, oracle, bundle"),
    ("envs", ("lfd_envs",), 1, 3, "Task, LfdEnv, execute, bundles, databases"),
    ("control", ("lfd_envs.control",), 1, 4, "references, joint, impedance, IK"),
    ("robot", ("lfd_envs.robot", "lfd_envs.physics"), 1, 5, "the Panda model, Physics"),
    (
        "base",
        tuple(
            f"lfd_envs.{m}"
            for m in ("records", "validation", "rotations", "storage", "context_box", "signals")
        ),
        1,
        6,
        "records, validation, rotations, storage",
    ),
)


def module_name(path: Path) -> str:
    """``lfd_envs/domains/pouring/task.py`` -> ``lfd_envs.domains.pouring.task``."""
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def group_of(module: str) -> str | None:
    """The group of a module (the most specific prefix), None outside the packages."""
    best = None
    for name, prefixes, *_ in GROUPS:
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and (
                best is None or len(prefix) > len(best[1])
            ):
                best = (name, prefix)
    return None if best is None else best[0]


def imports(path: Path) -> list[str]:
    """The absolute modules a file imports (``from x import y`` counts ``x`` and ``x.y``)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [f"{node.module}.{alias.name}" for alias in node.names]
            out.append(
                next((n for n in names if group_of(n) != group_of(node.module)), node.module)
            )
    return out


def measure() -> dict[str, Any]:
    """Groups (modules, lines) and edges (import statements between groups)."""
    groups: dict[str, dict[str, Any]] = {g[0]: {"modules": [], "lines": 0} for g in GROUPS}
    edges: dict[tuple[str, str], int] = {}
    for package in ("lfd_envs", "lfd_agents"):
        for path in sorted((ROOT / package).rglob("*.py")):
            source = group_of(module_name(path))
            assert source is not None
            groups[source]["modules"].append(module_name(path))
            groups[source]["lines"] += len(path.read_text().splitlines())
            for target in map(group_of, imports(path)):
                if target is not None and target != source:
                    edges[(source, target)] = edges.get((source, target), 0) + 1
    place = {g[0]: (g[2], g[3]) for g in GROUPS}
    upward = [
        f"{a} -> {b}"
        for (a, b) in edges
        if place[a][0] == place[b][0] and place[a][1] > place[b][1]
    ]
    return {
        "groups": groups,
        "edges": [{"from": a, "to": b, "imports": n} for (a, b), n in sorted(edges.items())],
        "upward": upward,
    }


def draw(measured: dict[str, Any], path: Path) -> Path:
    """The boxes and arrows of :func:`measure` in one figure."""
    fig, ax = plt.subplots(figsize=(12, 9.5))
    width, height, gap_x = 3.6, 0.78, 5.2
    centre = {name: (column * gap_x, -layer * 1.25) for name, _, column, layer, _ in GROUPS}
    colours = {0: "#dbe9f6", 1: "#e4f2df"}
    for name, prefixes, column, _, what in GROUPS:
        x, y = centre[name]
        info = measured["groups"][name]
        ax.add_patch(
            FancyBboxPatch(
                (x - width / 2, y - height / 2), width, height,
                boxstyle="round,pad=0.02,rounding_size=0.12", fc=colours[column], ec="0.35",
            )
        )  # fmt: skip
        label = {"api": "lfd_agents", "envs": "lfd_envs (top level)"}.get(
            name, prefixes[0] if len(prefixes) == 1 else f"lfd_envs: {name}"
        )
        ax.text(x, y + 0.14, label, ha="center", va="center", fontsize=10, weight="bold")
        detail = f"{what}\n{len(info['modules'])} modules, {info['lines']} lines"
        ax.text(x, y - 0.17, detail, ha="center", va="center", fontsize=7.5)
    for edge in measured["edges"]:
        (x0, y0), (x1, y1) = centre[edge["from"]], centre[edge["to"]]
        if x0 != x1:  # across the columns: edge to edge
            start, end, bend = (x0 + width / 2, y0), (x1 - width / 2, y1), 0.0
        else:  # within a column: along its outer side, longer skips bend further out
            side = -1 if x0 == 0 else 1
            start, end = (x0 + side * width / 2, y0), (x1 + side * width / 2, y1)
            bend = -0.45 * side * (1 if y1 < y0 else -1)
        upward = f"{edge['from']} -> {edge['to']}" in measured["upward"]
        ax.add_patch(
            FancyArrowPatch(
                start, end, arrowstyle="-|>", mutation_scale=10,
                lw=0.6 + 0.5 * min(edge["imports"], 40) ** 0.5,
                color="C3" if upward else "0.45", alpha=0.6, connectionstyle=f"arc3,rad={bend}",
            )
        )  # fmt: skip
    ax.text(0, 0.95, "lfd_agents: learners and experiments", ha="center", fontsize=12)
    ax.text(gap_x, 0.95, "lfd_envs: worlds and teachers", ha="center", fontsize=12)
    layers = max(g[3] for g in GROUPS)
    ax.set_xlim(-width / 2 - 2.2, gap_x + width / 2 + 2.2)
    ax.set_ylim(-layers * 1.25 - 0.8, 1.4)
    ax.axis("off")
    ax.set_title(
        "Packages and their imports (arrow: imports; width: number of import statements)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", quick=None, jobs=None, seed=None)
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    measured = measure()
    draw(measured, out / "architecture.png")
    print(f"wrote {out / 'architecture.png'}")
    write_json(out / "architecture.json", measured)
    for edge in measured["edges"]:
        print(f"  {edge['from']:12s} -> {edge['to']:12s} {edge['imports']:4d} imports")
    if measured["upward"]:
        print(f"imports up the layers: {measured['upward']}")
    return measured


if __name__ == "__main__":
    main(sys.argv[1:])
