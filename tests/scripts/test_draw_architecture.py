"""``scripts/draw_architecture.py``: every module in a group, no import up the layers."""

from __future__ import annotations

import json
from pathlib import Path

from tests._scripts import ROOT, run_script


def test_the_architecture_picture_covers_every_module_and_no_import_goes_up(
    tmp_path: Path,
) -> None:
    run_script("draw_architecture.py", "--out", str(tmp_path))
    measured = json.loads((tmp_path / "architecture.json").read_text())
    modules = sorted(m for group in measured["groups"].values() for m in group["modules"])
    sources = sorted(
        p for package in ("lfd_envs", "lfd_agents") for p in (ROOT / package).rglob("*.py")
    )
    assert len(modules) == len(sources) == len(set(modules))
    assert measured["upward"] == []
    edges = {(e["from"], e["to"]) for e in measured["edges"]}
    assert ("experiments", "domains") in edges and ("domains", "experiments") not in edges
    assert not any(b in ("api", "cli", "experiments") for a, b in edges if a.startswith("env"))
    assert (tmp_path / "architecture.png").stat().st_size > 20_000
