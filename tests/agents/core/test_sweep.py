"""The experiment runner: checkpoints, resume and its refusals, stages, backends."""

from __future__ import annotations

import hashlib
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from lfd_agents.core import provenance, sweep
from lfd_agents.core.sweep import (
    Experiment,
    RunSpec,
    digest,
    load_runs,
    run_experiment,
    run_function,
    run_key,
)

CALLS: list[tuple[str, int]] = []


@run_function("tests.square")
def square(*, label: str, seed: int, scale: float = 1.0) -> dict[str, Any]:
    """A run: deterministic in its arguments, with a numpy array in its result."""
    CALLS.append((label, seed))
    rng = np.random.default_rng(seed)
    return {"values": rng.normal(size=3) * scale, "cost": float(seed * scale)}


@run_function("tests.fails")
def fails(*, label: str, seed: int) -> dict[str, Any]:
    if seed == 2:
        raise RuntimeError("run 2 breaks")
    return square(label=label, seed=seed)


def experiment(
    seeds: range = range(3), scale: float = 1.0, function: Any = square, quick: bool = False
) -> Experiment:
    def stage(finished: dict[str, Any]) -> list[RunSpec]:
        return [
            RunSpec(
                label,
                s,
                function,
                {"label": label, "seed": s, **({"scale": scale} if function is square else {})},
            )
            for s in seeds
            for label in ("a", "b")
        ]

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        return {"total": float(sum(np.sum(r["result"]["values"]) for r in runs))}

    return Experiment("toy", {"scale": scale}, [stage], summarise, quick=quick)


def test_every_run_is_checkpointed_and_the_summary_sees_json(tmp_path: Path) -> None:
    CALLS.clear()
    result = run_experiment(experiment(), tmp_path, progress=False)
    assert sorted(CALLS) == [(label, s) for label in "ab" for s in range(3)]
    files = sorted(p.name for p in (tmp_path / "toy" / "runs").iterdir())
    assert files == sorted(f"{run_key(label, s)}.json" for label in "ab" for s in range(3))
    record = json.loads((tmp_path / "toy" / "runs" / "a-seed1.json").read_text())
    np.testing.assert_allclose(record["result"]["values"], np.random.default_rng(1).normal(size=3))
    assert record["run"]["kwargs"] == {"label": "a", "seed": 1, "scale": 1.0}
    assert record["digest"] == digest(record["run"])
    summary = json.loads((tmp_path / "toy" / "summary.json").read_text())
    assert summary["total"] == pytest.approx(result.summary["total"])
    assert summary["experiment"]["runs"] == 6 and summary["experiment"]["seeds"] == [0, 1, 2]
    assert summary["experiment"]["reused_runs"] == 0
    assert [run["key"] for run in result.runs] == [
        run_key(r["label"], r["seed"]) for r in result.runs
    ]


def test_resume_reuses_finished_runs_and_more_seeds_run_only_the_new_ones(tmp_path: Path) -> None:
    first = run_experiment(experiment(range(2)), tmp_path, progress=False)
    CALLS.clear()
    with pytest.raises(ValueError, match="already holds 4 finished runs"):
        run_experiment(experiment(range(2)), tmp_path, progress=False)
    again = run_experiment(experiment(range(2)), tmp_path, resume=True, progress=False)
    assert CALLS == [] and again.reused == 4
    assert again.summary["total"] == pytest.approx(first.summary["total"])
    more = run_experiment(experiment(range(3)), tmp_path, resume=True, progress=False)
    assert sorted(CALLS) == [("a", 2), ("b", 2)] and more.reused == 4


def test_resume_refuses_other_settings_and_changed_runs(tmp_path: Path) -> None:
    run_experiment(experiment(range(1)), tmp_path, progress=False)
    with pytest.raises(ValueError, match=r"other settings \(differing: settings.scale\)"):
        run_experiment(experiment(range(1), scale=2.0), tmp_path, resume=True, progress=False)
    # A run file whose arguments differ from the run asked for now is refused by name.
    path = tmp_path / "toy" / "runs" / "a-seed0.json"
    record = json.loads(path.read_text())
    record["run"]["kwargs"]["scale"] = 3.0
    record["digest"] = digest(record["run"])
    del record["record_digest"]
    record["record_digest"] = digest(record)  # as if the run had been made that way
    path.write_text(json.dumps(record))
    with pytest.raises(ValueError, match=r"a-seed0 .* other arguments \(differing: kwargs.scale\)"):
        run_experiment(experiment(range(1)), tmp_path, resume=True, progress=False)


def test_a_failing_run_leaves_the_finished_ones_for_resume(tmp_path: Path) -> None:
    with pytest.raises(RuntimeError, match="run 2 breaks"):
        run_experiment(experiment(function=fails), tmp_path, progress=False)
    finished = {run["key"] for run in load_runs(tmp_path / "toy")}
    assert finished == {"a-seed0", "b-seed0", "a-seed1", "b-seed1"}
    assert not list((tmp_path / "toy" / "runs").glob(".*tmp"))  # atomic writes only


def test_later_stages_see_the_results_of_earlier_ones(tmp_path: Path) -> None:
    def second(finished: dict[str, Any]) -> list[RunSpec]:
        total = sum(finished[run_key("first", s)]["cost"] for s in range(2))
        return [RunSpec("second", 0, square, {"label": "second", "seed": 0, "scale": total + 1})]

    first = [
        lambda finished: [
            RunSpec("first", s, square, {"label": "first", "seed": s}) for s in range(2)
        ]
    ]
    staged = Experiment("staged", {}, [*first, second], lambda runs: {"n": len(runs)})
    result = run_experiment(staged, tmp_path, progress=False)
    assert [r["key"] for r in result.runs] == ["first-seed0", "first-seed1", "second-seed0"]
    assert result.runs[-1]["run"]["kwargs"]["scale"] == 2.0  # 0 + 1 from the first stage, + 1


def test_joblib_processes_give_the_same_runs_as_one_process(tmp_path: Path) -> None:
    one = run_experiment(experiment(), tmp_path / "one", progress=False)
    two = run_experiment(experiment(), tmp_path / "two", n_jobs=2, progress=False)
    assert [r["result"] for r in one.runs] == [r["result"] for r in two.runs]


def test_quick_experiments_get_their_own_folder_and_cannot_be_published(tmp_path: Path) -> None:
    run_experiment(experiment(range(1), quick=True), tmp_path, progress=False)
    assert (tmp_path / "toy-quick" / "summary.json").exists()
    run_experiment(experiment(range(1)), tmp_path, progress=False)  # the full one: no clash
    with pytest.raises(ValueError, match="cannot be published"):
        run_experiment(experiment(quick=True), tmp_path / "p", publish=tmp_path / "docs")


def test_published_files_are_the_summary_and_figures_only(tmp_path: Path) -> None:
    def plot(runs: list, summary: dict, folder: Path, quick: bool) -> list[Path]:
        path = folder / "figure.png"
        path.write_bytes(b"png")
        return [path]

    plotted = Experiment("toy", {}, experiment().stages, lambda runs: {}, plot)
    run_experiment(plotted, tmp_path / "out", publish=tmp_path / "docs", progress=False)
    assert sorted(p.name for p in (tmp_path / "docs").iterdir()) == ["figure.png", "summary.json"]


def test_argument_errors_name_the_argument(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="backend must be one of"):
        run_experiment(experiment(), tmp_path, backend="dask")
    with pytest.raises(ValueError, match="n_jobs must be a positive integer"):
        run_experiment(experiment(), tmp_path, n_jobs=0)
    with pytest.raises(ValueError, match="address applies to backend='ray' only"):
        run_experiment(experiment(), tmp_path, address="auto")
    with pytest.raises(ValueError, match="experiment name must match"):
        Experiment("bad name", {}, experiment().stages, lambda runs: {})
    with pytest.raises(ValueError, match="repeats run keys"):
        twice = [lambda finished: [RunSpec("a", 0, square, {"label": "a", "seed": 0})] * 2]
        run_experiment(Experiment("twice", {}, twice, lambda runs: {}), tmp_path, progress=False)


def test_ray_backend_gives_the_same_runs_as_joblib(tmp_path: Path) -> None:
    """A local 2-CPU Ray instance; each run one Ray task, collected as they finish."""
    joblib_runs = run_experiment(experiment(), tmp_path / "joblib", progress=False)
    ray_runs = run_experiment(
        experiment(), tmp_path / "ray", backend="ray", n_jobs=2, progress=False
    )
    assert [r["result"] for r in ray_runs.runs] == [r["result"] for r in joblib_runs.runs]
    assert ray_runs.summary["experiment"]["backend"] == "ray"


# ------------------------------------------------------------- reliability
@run_function("tests.slow-square")
def slow_square(*, label: str, seed: int, pids: str) -> dict[str, Any]:
    """A run that takes 0.4 s and leaves its process id in ``pids`` (for the kill test)."""
    Path(pids, str(os.getpid())).touch()
    time.sleep(0.4)
    return square(label=label, seed=seed)


def slow_experiment(pids: Path, seeds: range = range(4)) -> Experiment:
    def stage(finished: dict[str, Any]) -> list[RunSpec]:
        return [
            RunSpec(label, s, slow_square, {"label": label, "seed": s, "pids": str(pids)})
            for s in seeds
            for label in ("a", "b")
        ]

    def summarise(runs: list[dict[str, Any]]) -> dict[str, Any]:
        return {"values": [r["result"]["values"] for r in runs]}

    return Experiment("slow", {}, [stage], summarise)


def _alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie waiting for its new parent to reap it does not)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state != "Z"


@pytest.mark.skipif(not Path("/proc").exists(), reason="reads process states from /proc")
def test_kill_9_then_resume_gives_the_same_record_and_leaves_no_worker(tmp_path: Path) -> None:
    pids = tmp_path / "pids"
    pids.mkdir()
    script = (
        "import sys; sys.path.insert(0, sys.argv[1]);"
        "from pathlib import Path;"
        "from tests.agents.core.test_sweep import slow_experiment;"
        "from lfd_agents.core.sweep import run_experiment;"
        "run_experiment(slow_experiment(Path(sys.argv[2])), sys.argv[3], n_jobs=2, progress=False)"
    )
    root = Path(__file__).resolve().parents[3]
    process = subprocess.Popen(
        [sys.executable, "-c", script, str(root), str(pids), str(tmp_path / "killed")]
    )
    runs = tmp_path / "killed" / "slow" / "runs"
    deadline = time.monotonic() + 120
    while len(list(runs.glob("*.json"))) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    assert process.poll() is None, "the experiment ended before it could be killed"
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    finished = {p.name: p.read_bytes() for p in runs.glob("*.json")}
    assert 2 <= len(finished) < 8
    workers = [int(p.name) for p in pids.iterdir() if int(p.name) != process.pid]
    assert workers, "the runs ran in worker processes"
    deadline = time.monotonic() + 10
    while any(_alive(pid) for pid in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [pid for pid in workers if _alive(pid)], "workers outlived their parent"

    resumed = run_experiment(
        slow_experiment(pids), tmp_path / "killed", resume=True, progress=False
    )
    assert resumed.reused == len(finished)
    for name, content in finished.items():  # the finished runs were kept as they were
        assert (runs / name).read_bytes() == content
    fresh = run_experiment(slow_experiment(pids), tmp_path / "fresh", progress=False)
    drop = {"experiment"}
    assert {k: v for k, v in resumed.summary.items() if k not in drop} == {
        k: v for k, v in fresh.summary.items() if k not in drop
    }
    assert [r["result"] for r in resumed.runs] == [r["result"] for r in fresh.runs]


def test_fewer_or_more_seeds_keep_every_finished_run(tmp_path: Path) -> None:
    run_experiment(experiment(range(3)), tmp_path, progress=False)
    runs = tmp_path / "toy" / "runs"
    before = {p.name: p.read_bytes() for p in runs.glob("*.json")}
    fewer = run_experiment(experiment(range(1)), tmp_path, resume=True, progress=False)
    assert fewer.summary["experiment"]["seeds"] == [0] and fewer.reused == 2
    assert {p.name: p.read_bytes() for p in runs.glob("*.json")} == before
    CALLS.clear()
    more = run_experiment(experiment(range(4)), tmp_path, resume=True, progress=False)
    assert sorted(CALLS) == [("a", 3), ("b", 3)] and more.reused == 6
    assert len(list(runs.glob("*.json"))) == 8


@pytest.mark.parametrize(
    "corruption",
    ["edited result", "deleted entry", "truncated", "no record digest", "not a record"],
)
def test_a_corrupt_run_file_is_named_never_reused(tmp_path: Path, corruption: str) -> None:
    run_experiment(experiment(range(1)), tmp_path, progress=False)
    path = tmp_path / "toy" / "runs" / "a-seed0.json"
    record = json.loads(path.read_text())
    if corruption == "edited result":
        record["result"]["cost"] = 123.0
        path.write_text(json.dumps(record))
    elif corruption == "deleted entry":
        del record["platform"]
        path.write_text(json.dumps(record))
    elif corruption == "truncated":
        path.write_text(path.read_text()[:50])
    elif corruption == "no record digest":
        del record["record_digest"]
        path.write_text(json.dumps(record))
    else:
        path.write_text("[1, 2]")
    with pytest.raises(ValueError, match=re.escape(str(path))):
        run_experiment(experiment(range(1)), tmp_path, resume=True, progress=False)
    with pytest.raises(ValueError, match=re.escape(str(path))):
        load_runs(tmp_path / "toy")


# ---------------------------------------------------------------- run ids, provenance


def test_runs_are_named_by_their_function_id_not_its_module() -> None:
    spec = RunSpec("a", 0, square, {"label": "a", "seed": 0})
    assert spec.description()["function"] == "tests.square"
    with pytest.raises(ValueError, match=r"names tests.agents.core.test_sweep:square already"):
        run_function("tests.square")(fails)
    with pytest.raises(ValueError, match="run_id must match"):
        run_function("has space")

    def anonymous(**kwargs: Any) -> dict[str, Any]:
        return {}

    with pytest.raises(ValueError, match=r"has no run id; name it with @run_function"):
        RunSpec("a", 0, anonymous)


def test_every_record_and_summary_carry_the_code_they_ran_with(tmp_path: Path) -> None:
    run_experiment(experiment(range(1)), tmp_path, progress=False)
    record = json.loads((tmp_path / "toy" / "runs" / "a-seed0.json").read_text())
    code = record["code"]
    assert code == provenance.code_provenance()
    files = code["sources"]["files"]
    assert "lfd_agents/core/sweep.py" in files and "lfd_envs/assets/panda.xml" in files
    sweep_file = provenance._root() / "lfd_agents" / "core" / "sweep.py"  # the digested file
    digest16 = hashlib.sha256(sweep_file.read_bytes()).hexdigest()[:16]
    assert files["lfd_agents/core/sweep.py"] == digest16
    assert set(code["libraries"]) >= {"numpy", "scipy", "mujoco", "sklearn", "gymnasium"}
    if code["git"] is not None:  # a checkout: the commit and whether it was dirty
        assert len(code["git"]["commit"]) == 40 and isinstance(code["git"]["dirty"], bool)
    summary = json.loads((tmp_path / "toy" / "summary.json").read_text())["experiment"]
    assert summary["code"]["sources"] == code["sources"]["digest"]
    assert summary["run_codes"] == [{**summary["code"], "runs": 2}]


def test_resume_refuses_runs_of_other_code_unless_told_to_reuse_them(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    run_experiment(experiment(range(1)), tmp_path, progress=False)
    real = provenance.code_provenance()

    def changed() -> dict[str, Any]:
        files = {**real["sources"]["files"], "lfd_agents/core/sweep.py": "0" * 16}
        files["lfd_agents/new_module.py"] = "1" * 16
        return {**real, "sources": {"digest": "f" * 16, "files": files}}

    monkeypatch.setattr(sweep, "code_provenance", changed)
    expected = (
        r"a-seed0 .* was made by other code \(changed: lfd_agents/core/sweep.py; added: "
        r"lfd_agents/new_module.py\).*--reuse-other-code"
    )
    with pytest.raises(ValueError, match=expected):
        run_experiment(experiment(range(1)), tmp_path, resume=True, progress=False)
    CALLS.clear()
    reused = run_experiment(
        experiment(range(1)), tmp_path, resume=True, reuse_other_code=True, progress=False
    )
    assert reused.reused == 2 and CALLS == []
    codes = reused.summary["experiment"]["run_codes"]
    assert [c["sources"] for c in codes] == [real["sources"]["digest"]]  # the runs' own code
    assert reused.summary["experiment"]["code"]["sources"] == "f" * 16  # and the caller's


def test_a_run_recorded_without_its_code_is_not_reused_silently(tmp_path: Path) -> None:
    run_experiment(experiment(range(1)), tmp_path, progress=False)
    path = tmp_path / "toy" / "runs" / "b-seed0.json"
    record = json.loads(path.read_text())
    del record["code"], record["record_digest"]
    record["record_digest"] = digest(record)
    path.write_text(json.dumps(record))
    with pytest.raises(ValueError, match="b-seed0 .* records no code"):
        run_experiment(experiment(range(1)), tmp_path, resume=True, progress=False)


def test_code_differences_name_files_and_commits() -> None:
    old = {
        "git": {"commit": "a" * 40, "dirty": False},
        "sources": {"digest": "x", "files": {"a.py": "1", "b.py": "2", "c.py": "3"}},
    }
    new = {
        "git": {"commit": "b" * 40, "dirty": True},
        "sources": {"digest": "y", "files": {"a.py": "1", "b.py": "9", "d.py": "4"}},
    }
    words = provenance.code_differences(old, new)
    assert words == "changed: b.py; added: d.py; removed: c.py; commit aaaaaaaaaa -> bbbbbbbbbb"
    assert not provenance.same_code(old, new) and provenance.same_code(new, new)
    assert not provenance.same_code(None, new)
