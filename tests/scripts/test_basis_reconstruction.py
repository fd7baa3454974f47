"""``scripts/basis_reconstruction.py``: its quick variant runs and writes what it says."""

from __future__ import annotations


def test_basis_reconstruction_script_quick(tmp_path) -> None:
    """The default margin reconstructs Fig. 3.3's toy better than the literal one."""
    import json

    from tests._scripts import run_script

    run_script("basis_reconstruction.py", "--quick", "--out", str(tmp_path))
    result = json.loads((tmp_path / "basis_reconstruction.json").read_text())
    toy = result["fig_3_3_toy"]
    assert toy["widths"]["relative_rmse"] < toy["literal"]["relative_rmse"]
    assert result["pouring_1d"]["evenly_spread"]["relative_rmse"] < 0.1
