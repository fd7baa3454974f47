"""Every example of the README runs as written.

Python blocks run as scripts, in order, in one scratch folder (so that ``lfd-output/`` is
made there); in bash blocks the ``lfd`` commands run, while ``pip install`` and ``pytest``
are left out: installing is what CI itself does, and the test command is this suite.
"""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"```(python|bash)\n(.*?)```", re.DOTALL)
#: A Python block followed by "prints ..." and a plain block: what it must print, exactly.
PRINTS = re.compile(r"```python\n(.*?)```\n\nprints[^\n]*\n\n```\n(.*?)```", re.DOTALL)


def _blocks() -> list[tuple[str, str]]:
    return BLOCK.findall((ROOT / "README.md").read_text())


def _lfd_commands(block: str) -> list[list[str]]:
    commands = []
    for line in block.splitlines():
        for part in line.split("&&"):
            words = shlex.split(part)
            if words and words[0] == "lfd":
                commands.append(words)
            elif words:
                assert words[0] in ("pip", "pytest"), f"unexpected shell command {part!r}"
    return commands


def test_the_readme_has_the_two_quick_start_commands() -> None:
    quick_start = (ROOT / "README.md").read_text().split("## Quick start")[1].split("##")[0]
    commands = [block for kind, block in BLOCK.findall(quick_start) if kind == "bash"]
    assert [c.strip() for c in commands] == [
        "pip install -e . && lfd demo",
        "pip install torch==2.13.0 --index-url https://download.pytorch.org/whl/cpu && "
        'pip install -e ".[dev,rl,ray,minari]" && pytest -n auto --dist worksteal',
    ]


def test_every_example_runs_as_written(tmp_path: Path) -> None:
    lfd = [sys.executable, "-m", "lfd_agents"]
    printed = dict(PRINTS.findall((ROOT / "README.md").read_text()))
    assert printed  # the README shows at least one example's output
    for k, (kind, block) in enumerate(_blocks()):
        if kind == "bash":
            for words in _lfd_commands(block):
                done = subprocess.run(lfd + words[1:], cwd=tmp_path, capture_output=True, text=True)
                assert done.returncode == 0, f"{' '.join(words)}:\n{done.stderr[-2000:]}"
            continue
        script = tmp_path / f"example_{k}.py"
        script.write_text(block)
        done = subprocess.run(
            [sys.executable, str(script)], cwd=tmp_path, capture_output=True, text=True
        )
        assert done.returncode == 0, f"block {k}:\n{block}\n{done.stderr[-3000:]}"
        if block in printed:  # the output the README quotes is the example's, as run
            assert done.stdout == printed[block], done.stdout
    assert (tmp_path / "lfd-output" / "demo" / "learning_curve.png").exists()
    assert (tmp_path / "lfd-output" / "my_run.json").exists()


def test_the_readme_points_at_no_retired_results_folder() -> None:
    text = (ROOT / "README.md").read_text()
    assert "results/" not in text.replace("docs/results/", "")


def test_the_readme_rl_table_is_lfd_reports_of_the_published_summaries() -> None:
    """The README's RL table is ``lfd report``'s (``rl_table``) of ``docs/results/rl-*``, row for
    row: no number typed by hand, none left behind by a newer publication."""
    import json

    from lfd_agents.cli.report import is_rl_comparison, rl_table

    summaries = {}
    for path in sorted((ROOT / "docs" / "results").glob("rl-*/summary.json")):
        summary = json.loads(path.read_text())
        if is_rl_comparison(summary):
            summaries[path.parent.name] = summary
    from lfd_agents.experiments.rl_comparison.methods import RL_METHODS

    lines = (ROOT / "README.md").read_text().splitlines()
    rows = [
        line
        for line in lines
        if line.startswith("| lfd/Panda") and any(f" | {m} | " in line for m in RL_METHODS)
    ]
    expected = rl_table(summaries).splitlines()[2:] if summaries else []
    assert rows == expected
