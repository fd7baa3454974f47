"""``scripts/diagnose_wiping_contact.py``: the raw contact force over the teacher's strokes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests._scripts import ROOT, run_script


def test_the_quick_variant_writes_the_statistics_it_prints(tmp_path: Path) -> None:
    """Every steady stroke, the pooled strokes and the rhythm, consistent with the raw
    forces printed; the lfd_envs that ran is named (for before/after comparisons)."""
    output = run_script("diagnose_wiping_contact.py", "--quick", "--steps", "25",
                        "--out", str(tmp_path)).stdout  # fmt: skip
    result = json.loads((tmp_path / "diagnose_wiping_contact.json").read_text())
    assert result["duration"] == 2.0 and result["lfd_envs"] == str(ROOT / "lfd_envs")
    assert f"lfd_envs from {ROOT / 'lfd_envs'}" in output
    strokes = result["strokes"]
    assert strokes and all(s["stop"] - s["start"] >= 0.098 for s in strokes)
    for row in (*strokes, result["steady"], result["rhythm"]):
        assert row["ratio"] == pytest.approx(row["std"] / row["mean"])
    assert result["steady"]["n_steps"] == sum(s["n_steps"] for s in strokes)
    raw = np.array(result["raw_first_stroke"])
    assert raw.size == 25 and np.all(raw >= 0)
    assert " ".join(f"{value:.1f}" for value in raw) in output
    assert "stroke 0:" in output and "steady:" in output and "rhythm:" in output


def test_a_package_without_the_contact_module_gets_it_from_the_scripts_tree(
    tmp_path: Path,
) -> None:
    """An older checkout (simulated: the module hidden) still gets measured."""
    code = (
        "import runpy, sys; sys.modules['lfd_envs.domains.wiping.contact'] = None; "
        f"sys.argv = ['x', '--quick', '--out', {str(tmp_path)!r}]; "
        f"runpy.run_path({str(ROOT / 'scripts' / 'diagnose_wiping_contact.py')!r}, "
        "run_name='__main__')"
    )
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, cwd=ROOT)
    result = json.loads((tmp_path / "diagnose_wiping_contact.json").read_text())
    assert result["strokes"] and result["steady"]["n_steps"] > 0
