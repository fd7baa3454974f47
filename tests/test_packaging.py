"""Packaging rules: typed packages, the dependency direction, shipped assets, lint."""

from __future__ import annotations

import importlib.resources
import shutil
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from lfd_envs.physics import Physics
from lfd_envs.robot import JOINT_LIMITS, build_panda_model

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("package", ["lfd_envs", "lfd_agents"])
def test_packages_are_typed(package: str) -> None:
    assert importlib.resources.files(package).joinpath("py.typed").is_file()


def test_shipped_panda_xml_matches_the_code_built_model() -> None:
    xml = importlib.resources.files("lfd_envs").joinpath("assets/panda.xml")
    shipped = Physics(mujoco.MjModel.from_xml_string(xml.read_text()))
    built = Physics(build_panda_model())
    assert (shipped.model.nq, shipped.model.nbody, shipped.model.ngeom, shipped.model.nu) == (
        built.model.nq, built.model.nbody, built.model.ngeom, built.model.nu,
    )  # fmt: skip
    np.testing.assert_allclose(shipped.model.body_mass, built.model.body_mass, rtol=1e-5)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q = rng.uniform(JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1])
        shipped.set_arm_qpos(q)
        built.set_arm_qpos(q)
        np.testing.assert_allclose(shipped.tcp_pos(), built.tcp_pos(), atol=1e-6)
        np.testing.assert_allclose(
            shipped.arm_mass_matrix(), built.arm_mass_matrix(), rtol=1e-4, atol=1e-7
        )


@pytest.mark.skipif(shutil.which("ruff") is None, reason="ruff is installed by the dev extra")
def test_ruff_check_and_format_are_clean() -> None:
    subprocess.run(["ruff", "check", "."], cwd=ROOT, check=True)
    subprocess.run(["ruff", "format", "--check", "."], cwd=ROOT, check=True)


@pytest.mark.skipif(shutil.which("mypy") is None, reason="mypy is installed by the dev extra")
def test_mypy_is_clean_on_lfd_agents() -> None:
    subprocess.run(["mypy"], cwd=ROOT, check=True, capture_output=True)


@pytest.mark.skipif(
    shutil.which("git") is None or not (ROOT / ".git").exists(), reason="needs the git checkout"
)
def test_published_results_are_not_ignored_by_git() -> None:
    """``docs/results`` is what the README cites: an ignore rule must never hide it."""
    for path in ("docs/results/README.md", "docs/results/fig-5.4/summary.json"):
        ignored = subprocess.run(["git", "check-ignore", "-q", path], cwd=ROOT, check=False)
        assert ignored.returncode == 1, f"{path} is ignored by git"
    raw = subprocess.run(["git", "check-ignore", "-q", "results/x.json"], cwd=ROOT, check=False)
    assert raw.returncode == 0  # raw runs at the top level stay out of git


def test_a_non_editable_install_runs_the_demo_from_another_folder(tmp_path: Path) -> None:
    """``pip install .`` (a wheel: only what the package ships) and ``lfd demo`` elsewhere.

    A venv that sees this interpreter's site-packages (the dependencies) but installs the
    project itself from a wheel built from a copy of the sources (``pip wheel``), then
    ``lfd demo --quick`` in an empty folder: a model, scene or data file the wheel does not
    ship fails here, where an editable install (the repository on the path) would hide it.
    """
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], check=True)
    python = venv / "bin" / "python"
    # Built from a copy of the sources: pip builds in the tree it is given (build/).
    ignored = shutil.ignore_patterns(
        ".*", "lfd-output", "build", "*.egg-info", "__pycache__", "docs"
    )
    source = shutil.copytree(ROOT, tmp_path / "source", ignore=ignored)
    wheel = [sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation"]
    subprocess.run([*wheel, str(source), "-w", str(tmp_path / "dist")], check=True)
    install = [str(python), "-m", "pip", "install", "-q", "--no-deps"]
    subprocess.run([*install, *map(str, (tmp_path / "dist").glob("*.whl"))], check=True)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    probe = [str(python), "-c", "import lfd_envs; print(lfd_envs.__file__)"]
    where = subprocess.run(probe, check=True, cwd=elsewhere, capture_output=True, text=True)
    assert str(venv) in where.stdout  # the installed copy, not the repository
    demo = [str(venv / "bin" / "lfd"), "demo", "--quick", "--requests", "1", "--out", "out"]
    done = subprocess.run(demo, cwd=elsewhere, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr[-2000:]
    assert (elsewhere / "out" / "demo" / "learning_curve.png").stat().st_size > 5_000
