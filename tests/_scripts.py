"""Running the scripts of ``scripts/`` from the tests (their ``--quick`` variants)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_script(name: str, *args: str) -> subprocess.CompletedProcess[str]:
    """``python scripts/<name> <args>`` from the repository root; fails on a non-zero exit."""
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts" / name), *args],
        check=True,
        capture_output=True,
        text=True,
        cwd=ROOT,
    )
