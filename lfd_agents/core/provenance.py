"""What code a run ran with: the package, its git commit, a digest of its sources, the libraries.

Every run record and every experiment summary carries :func:`code_provenance`, so that a
result says which code made it and ``--resume`` can refuse runs of other code
(:func:`code_differences` names what differs):

* ``package``: the installed distribution's name and version;
* ``git``: the commit of the checkout the packages were imported from and whether its
  tracked files differed from it (``dirty``), or None where there is no git checkout
  (an installed wheel) or no ``git`` command;
* ``sources``: a SHA-256 over the source files of ``lfd_envs`` and ``lfd_agents``
  (``*.py`` and the model assets), and each file's own digest (``files``);
* ``libraries``: the versions of numpy, scipy, mujoco, scikit-learn, gymnasium, and of
  torch and stable-baselines3 when the run imported them.
"""

from __future__ import annotations

import functools
import hashlib
import importlib.metadata
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import lfd_envs

#: Distribution of the package.
DISTRIBUTION = "lfd-panda"
#: Libraries always recorded (import name -> distribution name).
LIBRARIES = {
    "numpy": "numpy",
    "scipy": "scipy",
    "mujoco": "mujoco",
    "sklearn": "scikit-learn",
    "gymnasium": "gymnasium",
}
#: Libraries recorded when the process imported them.
OPTIONAL_LIBRARIES = {"torch": "torch", "stable_baselines3": "stable-baselines3", "ray": "ray"}
#: The packages whose sources are digested.
PACKAGES = ("lfd_envs", "lfd_agents")
_SUFFIXES = (".py", ".xml")


def _root() -> Path:
    """The folder that holds the packages (a checkout's root, or site-packages)."""
    return Path(lfd_envs.__file__).resolve().parents[1]


@functools.lru_cache(maxsize=1)
def source_files() -> dict[str, str]:
    """SHA-256 (16 hex digits) of every source file of the packages, by relative path."""
    root = _root()
    out = {}
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*")):
            if path.suffix in _SUFFIXES and "__pycache__" not in path.parts:
                digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
                out[path.relative_to(root).as_posix()] = digest
    return out


def _git(*args: str) -> str | None:
    try:
        done = subprocess.run(
            ["git", "-C", str(_root()), *args],
            capture_output=True,
            text=True,
            timeout=10,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return done.stdout.strip() if done.returncode == 0 else None


@functools.lru_cache(maxsize=1)
def git_state() -> dict[str, Any] | None:
    """``{"commit": sha, "dirty": bool}`` of the packages' checkout, None outside one."""
    top = _git("rev-parse", "--show-toplevel")
    if top is None or Path(top).resolve() != _root():
        return None
    commit = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--untracked-files=no")
    if commit is None or status is None:
        return None
    return {"commit": commit, "dirty": bool(status)}


def _version(distribution: str) -> str | None:
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return None


def library_versions() -> dict[str, str | None]:
    """Versions of :data:`LIBRARIES`, and of :data:`OPTIONAL_LIBRARIES` this process imported."""
    out = {name: _version(dist) for name, dist in LIBRARIES.items()}
    out.update(
        {name: _version(dist) for name, dist in OPTIONAL_LIBRARIES.items() if name in sys.modules}
    )
    return out


def code_provenance() -> dict[str, Any]:
    """The code this process runs (see the module docstring); JSON types only."""
    files = source_files()
    combined = hashlib.sha256("".join(f"{k}:{v}\n" for k, v in files.items()).encode())
    return {
        "package": {"name": DISTRIBUTION, "version": _version(DISTRIBUTION)},
        "git": git_state(),
        "sources": {"digest": combined.hexdigest()[:16], "files": files},
        "libraries": library_versions(),
    }


def same_code(old: Mapping[str, Any] | None, new: Mapping[str, Any]) -> bool:
    """Whether two provenances name the same sources (None, an old record, is not the same)."""
    if not old or "sources" not in old:
        return False
    return bool(old["sources"].get("digest") == new["sources"]["digest"])


def code_differences(old: Mapping[str, Any] | None, new: Mapping[str, Any]) -> str:
    """What differs between the code of ``old`` and ``new``, in words.

    The files whose content differs (changed, added, removed), and the commits when
    both are known.
    """
    if not old or "sources" not in old:
        return "the finished run records no code (it predates code provenance)"
    before, after = old["sources"].get("files", {}), new["sources"]["files"]
    changed = sorted(k for k in set(before) & set(after) if before[k] != after[k])
    added = sorted(set(after) - set(before))
    removed = sorted(set(before) - set(after))
    parts = []
    for label, names in (("changed", changed), ("added", added), ("removed", removed)):
        if names:
            shown = ", ".join(names[:8]) + (f" and {len(names) - 8} more" if len(names) > 8 else "")
            parts.append(f"{label}: {shown}")
    old_git, new_git = old.get("git"), new.get("git")
    if old_git and new_git and old_git.get("commit") != new_git.get("commit"):
        parts.append(f"commit {old_git['commit'][:10]} -> {new_git['commit'][:10]}")
    return "; ".join(parts) or "the sources' digest"


def summary_of(provenances: list[Mapping[str, Any] | None]) -> list[dict[str, Any]]:
    """The distinct codes of a set of runs (without the per-file digests) and their counts."""
    counts: dict[str, int] = {}
    shown: dict[str, dict[str, Any]] = {}
    for provenance in provenances:
        if not provenance or "sources" not in provenance:
            key = "unrecorded"
            shown[key] = {"sources": None}
        else:
            key = provenance["sources"]["digest"]
            shown[key] = {
                "package": provenance.get("package"),
                "git": provenance.get("git"),
                "sources": key,
                "libraries": provenance.get("libraries"),
            }
        counts[key] = counts.get(key, 0) + 1
    return [{**shown[key], "runs": n} for key, n in counts.items()]
