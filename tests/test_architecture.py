"""The layering of the package, checked on its source (no import side effects).

* ``lfd_envs`` never imports ``lfd_agents``;
* the generic modules (everything but ``lfd_envs/domains/`` and ``lfd_agents/experiments/``)
  never import a task domain: task knowledge lives with the tasks or the experiments;
* imports sit at the top of modules, except optional dependencies;
* docstrings and comments never cite "the issue" (no reader can look it up).
"""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("lfd_envs", "lfd_agents")
#: Optional dependencies (extras) and display-only modules, imported where they are used.
LAZY = (
    "stable_baselines3",
    "ray",
    "minari",
    "cma",
    "panda_gym",
    "torch",
    "mujoco.viewer",
    # The video extra: lfd_envs.video imports them where it writes a file.
    "imageio",
    "imageio_ffmpeg",
    # Our stable-baselines3 adapter: it imports stable_baselines3 at its top.
    "lfd_agents.learners.sb3_vector",
)
#: Task knowledge: the domains (and the retired names of their old homes).
DOMAINS = ("lfd_envs.domains", "lfd_envs.tasks", "lfd_envs.oracles", "lfd_envs.data")


def _modules() -> list[Path]:
    return sorted(p for package in PACKAGES for p in (ROOT / package).rglob("*.py"))


def _imported(node: ast.AST) -> list[str]:
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
        return [node.module] + [f"{node.module}.{alias.name}" for alias in node.names]
    return []


def _in(name: str, packages: tuple[str, ...]) -> bool:
    """Whether the module ``name`` is one of ``packages`` or inside one."""
    return any(name == p or name.startswith(p + ".") for p in packages)


def _is_generic(path: Path) -> bool:
    parts = path.relative_to(ROOT).parts
    return not (parts[:2] == ("lfd_envs", "domains") or parts[:2] == ("lfd_agents", "experiments"))


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_layering(path: Path) -> None:
    tree = ast.parse(path.read_text())
    names = [name for node in ast.walk(tree) for name in _imported(node)]
    package = path.relative_to(ROOT).parts[0]
    if package == "lfd_envs":
        assert not [n for n in names if n.split(".")[0] == "lfd_agents"], "imports lfd_agents"
    if _is_generic(path):
        domain = sorted({n for n in names if _in(n, DOMAINS)})
        assert not domain, f"a generic module imports task domains: {domain}"


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(ROOT)))
def test_imports_at_the_top(path: Path) -> None:
    tree = ast.parse(path.read_text())
    local = []
    for function in ast.walk(tree):
        if not isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        for node in ast.walk(function):
            names = _imported(node)
            if names and not any(
                n == lazy or n.startswith(lazy + ".") for n in names for lazy in LAZY
            ):
                local.append(f"line {node.lineno}: {names[0]}")
    assert not local, f"function-local imports of non-optional modules: {local}"


def test_no_docstring_or_comment_cites_an_issue() -> None:
    pattern = re.compile(r"\b(the|this|an?) issue\b|\bissue \d+|\bthe issue's\b", re.IGNORECASE)
    cited = [
        f"{path.relative_to(ROOT)}:{k}"
        for path in [*_modules(), *sorted((ROOT / "scripts").glob("*.py"))]
        for k, line in enumerate(path.read_text().splitlines(), start=1)
        if pattern.search(line)
    ]
    assert not cited, f"lines citing issues: {cited}"


def test_importing_every_lfd_envs_module_loads_no_lfd_agents() -> None:
    code = (
        "import importlib, pkgutil, sys, lfd_envs\n"
        "for m in pkgutil.walk_packages(lfd_envs.__path__, 'lfd_envs.'):\n"
        "    importlib.import_module(m.name)\n"
        "assert not any(m.startswith('lfd_agents') for m in sys.modules)"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


@pytest.mark.parametrize(
    "path",
    sorted(p for p in (ROOT / "scripts").glob("*.py") if not p.name.startswith("_")),
    ids=lambda p: p.name,
)
def test_every_script_has_main_argv_returning_a_dict_and_the_shared_arguments(path: Path) -> None:
    tree = ast.parse(path.read_text())
    main = next((n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "main"), None)
    assert main is not None, "no main()"
    assert [a.arg for a in main.args.args] == ["argv"], "main must take argv"
    assert main.returns is not None and ast.unparse(main.returns).startswith("dict")
    calls = {ast.unparse(n.func) for n in ast.walk(main) if isinstance(n, ast.Call)}
    assert "script_parser" in calls, "arguments through _common.script_parser"


def test_the_rule_would_catch_a_violation(tmp_path: Path) -> None:
    """The checks see through ``from x import y`` and local imports (a planted example)."""
    planted = "def f():\n    from lfd_envs.domains.pouring import scene\n    return scene\n"
    tree = ast.parse(planted)
    names = [name for node in ast.walk(tree) for name in _imported(node)]
    assert any(_in(n, DOMAINS) for n in names)
    assert not _in("lfd_envs.database", DOMAINS)  # a generic module whose name starts alike
