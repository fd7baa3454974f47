"""Seeds alone decide a run: the same history whatever Python's string-hash seed."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

SCRIPT = (
    "import sys; from lfd_agents.experiments.demo import demo;"
    "demo(sys.argv[1], n_requests=2, quick=True, progress=False)"
)


def test_a_run_is_identical_under_different_pythonhashseeds(tmp_path: Path) -> None:
    """Two processes, PYTHONHASHSEED 0 and 4242: the demo's histories have one digest.

    The digest covers every result (contexts, trajectories, costs, query infos) and every
    evaluation (:class:`lfd_agents.History`), so set or dict order leaking into a choice
    would show here.
    """
    digests = []
    for hash_seed in ("0", "4242"):
        out = tmp_path / hash_seed
        env = {**os.environ, "PYTHONHASHSEED": hash_seed, "MPLBACKEND": "Agg"}
        subprocess.run([sys.executable, "-c", SCRIPT, str(out)], check=True, cwd=ROOT, env=env)
        digests.append(json.loads((out / "history.json").read_text())["digest"])
    assert digests[0] == digests[1]
