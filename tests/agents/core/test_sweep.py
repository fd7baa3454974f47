"""The experiment runner: checkpoints, resume and its refusals, stages, backends."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import types
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from tqdm.auto import tqdm

from lfd_agents.core import provenance, sweep
from lfd_agents.core.sweep import (
    LOCK_FILE,
    Experiment,
    RunSpec,
    digest,
    folder_lock,
    load_runs,
    read_run,
    run_experiment,
    run_function,
    run_key,
)
from lfd_envs.physics import simulation_platform
from lfd_envs.storage import to_jsonable
from tests._processes import survivors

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
    with pytest.raises(
        ValueError, match=r"already holds 4 finished runs .*: pass resume=True \(--resume\)"
    ):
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
    # A run file whose function and arguments differ from the run asked for now is refused
    # by name, every difference named.
    path = tmp_path / "toy" / "runs" / "a-seed0.json"
    record = json.loads(path.read_text())
    asked = json.loads(path.read_text())["run"]  # the run asked for again below
    record["run"]["kwargs"]["scale"] = 3.0
    record["run"]["function"] = "tests.other"
    record["digest"] = digest(record["run"])
    del record["record_digest"]
    record["record_digest"] = digest(record)  # as if the run had been made that way
    path.write_text(json.dumps(record))
    differing = r"a-seed0 .* other arguments \(differing: function, kwargs.scale\)"
    with pytest.raises(ValueError, match=differing):
        run_experiment(experiment(range(1)), tmp_path, resume=True, progress=False)
    # Its identity digest differs from its own arguments' (hand-edited): the digest is named;
    # an identity that is not an object at all differs as a whole. Either way the remedy.
    for run, named in [(asked, "the digest"), ("x", "(value)")]:
        record.update(run=run, digest="0" * 16)
        del record["record_digest"]
        record["record_digest"] = digest(record)
        path.write_text(json.dumps(record))
        message = rf"a-seed0 .*\(differing: {re.escape(named)}\): remove it to run it again"
        with pytest.raises(ValueError, match=message):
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
    with pytest.raises(ValueError, match="^a quick experiment cannot be published"):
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
    """A run that takes 0.4 s and leaves its process id in ``pids`` (for the kill tests).

    It opens a (disabled) progress bar, as the runner's loop does: tqdm's default lock is
    a semaphore that a killed worker would leave behind (a warning on stderr)."""
    Path(pids, str(os.getpid())).touch()
    tqdm(total=1, disable=True).close()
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
    assert not survivors(workers, 10.0), "workers outlived their parent"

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
    # The file, what is wrong with it and the remedy (never a silent rerun or reuse).
    reason = {
        "edited result": "was changed after it was written",
        "deleted entry": "lacks the entries ['platform']",
        "truncated": "truncated or not JSON",
        "no record digest": "lacks the entries ['record_digest']",
        "not a record": "is not a run record",
    }[corruption]
    message = rf"{re.escape(str(path))} .*{re.escape(reason)}.*remove it to run"
    with pytest.raises(ValueError, match=message):
        run_experiment(experiment(range(1)), tmp_path, resume=True, progress=False)
    with pytest.raises(ValueError, match=message):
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
        r"lfd_agents/new_module.py\): remove it to run it again, or pass reuse_other_code=True "
        r"\(--reuse-other-code\) if the change cannot alter its result"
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


# ------------------------------------------------- in-process contracts of the runner
# The process, Ray and kill tests above are too slow for the mutation runs; these check
# the same functions in this process (Ray and the process calls replaced where needed).


def test_keys_keep_safe_characters_and_digests_are_canonical_json() -> None:
    """A key keeps letters of both cases, digits and ``_.+-`` and turns the rest into ``_``;
    a digest is the first 16 hex digits of SHA-256 of the JSON with sorted keys (written
    out here by hand), NaN included, so the order of a mapping's entries cannot change it.
    """
    assert run_key("5.5: IM from 10/a+b", np.int64(3)) == "5.5__IM_from_10_a+b-seed3"
    canonical = '{"a": [1, 2.5], "b": NaN}'
    expected = hashlib.sha256(canonical.encode()).hexdigest()[:16]
    assert digest({"b": float("nan"), "a": (1, 2.5)}) == expected
    assert digest({"a": (1, 2.5), "b": float("nan")}) == expected


def test_a_run_id_names_one_function(monkeypatch: pytest.MonkeyPatch) -> None:
    """The registry maps an id to its function; the same function (or its reloaded copy,
    same module and name) may take its id again, another function may not."""
    monkeypatch.setattr(sweep, "RUN_FUNCTIONS", {})

    def first(**kwargs: Any) -> dict[str, Any]:
        return {}

    def second(**kwargs: Any) -> dict[str, Any]:
        return {}

    assert run_function("tests.first")(first) is first
    assert sweep.RUN_FUNCTIONS == {"tests.first": first}
    assert first.run_id == "tests.first"  # type: ignore[attr-defined]
    assert RunSpec("a", 0, first).description() == {"function": "tests.first", "kwargs": {}}
    reloaded = types.FunctionType(first.__code__, first.__globals__, "first")
    assert run_function("tests.first")(reloaded) is reloaded
    assert sweep.RUN_FUNCTIONS["tests.first"] is reloaded
    with pytest.raises(ValueError, match=r"run id 'tests.first' names .*<locals>.first already"):
        run_function("tests.first")(second)
    with pytest.raises(ValueError, match="run_id must match"):
        run_function(3)  # type: ignore[arg-type]


@run_function("tests.not-a-dict")
def listed(*, label: str, seed: int) -> list[int]:
    """A broken run function: returns a list."""
    return [seed]


@run_function("tests.diverges")
def diverges(*, label: str, seed: int) -> dict[str, Any]:
    """A run whose cost is NaN (a diverged rollout), which a record must still hold."""
    return {"cost": float("nan"), "seed": seed}


def test_runs_of_nan_costs_are_kept_and_a_non_dict_result_is_named(tmp_path: Path) -> None:
    """A NaN cost is checkpointed and reused (JSON digests with NaN); a run returning
    something else than a dict is a TypeError naming the run, its id and the type."""

    def stage(finished: dict[str, Any]) -> list[RunSpec]:
        return [RunSpec("a", s, diverges, {"label": "a", "seed": s}) for s in range(2)]

    nan = Experiment("nan", {}, [stage], lambda runs: {"n": len(runs)})
    run_experiment(nan, tmp_path, progress=False)
    again = run_experiment(nan, tmp_path, resume=True, progress=False)
    assert again.reused == 2 and all(np.isnan(r["result"]["cost"]) for r in again.runs)
    broken = [lambda finished: [RunSpec("a", 0, listed, {"label": "a", "seed": 0})]]
    with pytest.raises(TypeError, match=r"run a-seed0: tests.not-a-dict returned list, not a dict"):
        run_experiment(Experiment("broken", {}, broken, lambda runs: {}), tmp_path, progress=False)


def test_the_summary_the_figures_and_the_result_describe_the_call(tmp_path: Path) -> None:
    """The plot gets the runs read back, the summary and the folder; the summary's
    ``experiment`` entry names the call (times bounded by the call's own wall time, the
    platform of this machine); publishing copies into a new nested folder, and again."""
    seen: list[tuple[Any, ...]] = []

    def plot(runs: list, summary: dict, folder: Path, quick: bool) -> list[Path]:
        seen.append((runs, summary, folder, quick))
        path = folder / "figure.png"
        path.write_bytes(b"png")
        return [path]

    plotted = dataclasses.replace(experiment(), plot=plot)
    docs = tmp_path / "docs" / "results" / "toy"  # its parents do not exist yet
    before = time.perf_counter()
    result = run_experiment(plotted, tmp_path / "out", publish=docs, progress=False)
    elapsed = time.perf_counter() - before
    folder = tmp_path / "out" / "toy"
    assert result.folder == folder and result.figures == [folder / "figure.png"]
    [(runs, summary, where, quick)] = seen
    assert runs == result.runs and summary == result.summary and where == folder
    assert quick is False
    assert json.loads((folder / "summary.json").read_text()) == summary
    block = summary["experiment"]
    timing = {"run_wall_s", "call_wall_s", "code", "run_codes"}
    assert {k: v for k, v in block.items() if k not in timing} == {
        "name": "toy",
        "quick": False,
        "settings": {"scale": 1.0},
        "runs": 6,
        "seeds": [0, 1, 2],
        "backend": "joblib",
        "n_jobs": 1,
        "reused_runs": 0,
        "platforms": [{"platform": to_jsonable(simulation_platform()), "runs": 6}],
    }
    walls = [run["wall_s"] for run in runs]
    assert min(walls) > 0 and block["run_wall_s"] == pytest.approx(sum(walls))
    assert block["run_wall_s"] <= block["call_wall_s"] <= result.wall_s <= elapsed
    assert sorted(p.name for p in docs.iterdir()) == ["figure.png", "summary.json"]
    resumed = run_experiment(plotted, tmp_path / "out", resume=True, publish=docs, progress=False)
    assert json.loads((docs / "summary.json").read_text()) == resumed.summary
    assert resumed.summary["experiment"]["reused_runs"] == 6


def test_platforms_count_the_runs_of_each_machine() -> None:
    """Runs group by their platform whatever the order of its entries, in order of first
    appearance; a record without one counts as ``"unrecorded"``."""
    here, there = {"mujoco": "3.1", "cpu": "x"}, {"mujoco": "3.2", "cpu": "y"}
    runs = [
        {"platform": here},
        {"platform": {"cpu": "x", "mujoco": "3.1"}},
        {"platform": there},
        {},
        {"platform": here},
    ]
    assert sweep.platforms(runs) == [
        {"platform": here, "runs": 3},
        {"platform": there, "runs": 1},
        {"platform": "unrecorded", "runs": 1},
    ]


def test_the_folder_header_is_checked_before_any_run(tmp_path: Path) -> None:
    """``experiment.json`` holds the header and its digest; a folder of another experiment,
    a digest that does not match, a header missing, runs without a header are refused by
    folder, what differs and the remedy, a file that is no header by its name (not an
    AttributeError); a folder whose runs were all removed runs again."""
    run_experiment(experiment(range(1)), tmp_path, progress=False)
    folder = tmp_path / "toy"
    header_path = folder / "experiment.json"
    header = {"name": "toy", "quick": False, "settings": {"scale": 1.0}}
    written = header_path.read_text()
    assert json.loads(written) == {"digest": digest(header), "header": header}
    cases = [
        ({"digest": "0" * 16, "header": {**header, "name": "other"}}, "'other'", "name"),
        ({"digest": "0" * 16, "header": header}, "'toy'", "the digest"),
    ]
    for content, name, differing in cases:
        header_path.write_text(json.dumps(content))
        message = (
            f"{folder} holds experiment {name} with other settings (differing: {differing}): "
            "choose another out folder or remove it"
        )
        with pytest.raises(ValueError, match=re.escape(message)):
            run_experiment(experiment(range(1)), tmp_path, resume=True, progress=False)
    no_header = (
        [1],
        [],
        {"digest": "0" * 16},
        {"digest": "0" * 16, "header": [1]},
        {"digest": "0" * 16, "header": {**header, "quick": "no"}},
        {"digest": "0" * 16, "header": {**header, "name": 3}},
        {"digest": 3, "header": header},
    )
    for content in no_header:  # JSON, but no header
        header_path.write_text(json.dumps(content))
        with pytest.raises(
            ValueError,
            match="^" + re.escape(f"{header_path} is not an experiment header (a digest and"),
        ):
            run_experiment(experiment(range(1)), tmp_path, resume=True, progress=False)
    header_path.unlink()
    with pytest.raises(ValueError, match=re.escape(f"{folder} has runs but no experiment.json")):
        run_experiment(experiment(range(1)), tmp_path, resume=True, progress=False)
    header_path.write_text(written)
    for path in (folder / "runs").glob("*.json"):
        path.unlink()
    again = run_experiment(experiment(range(1)), tmp_path, progress=False)  # no resume needed
    assert again.reused == 0 and len(again.runs) == 2


def test_more_argument_errors_name_the_argument(tmp_path: Path) -> None:
    """A fractional ``n_jobs``, an experiment without stages, a key repeated by a later
    stage, and a folder of no runs (``load_runs``) are refused by name."""
    with pytest.raises(ValueError, match=r"n_jobs must be a positive integer, found 1.5"):
        run_experiment(experiment(), tmp_path, n_jobs=1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="experiment 'none' has no stages"):
        Experiment("none", {}, [], lambda runs: {})
    once = experiment(range(1)).stages[0]
    with pytest.raises(ValueError, match=r"repeats run keys \['a-seed0', 'b-seed0'\]"):
        run_experiment(
            Experiment("twice", {}, [once, once], lambda runs: {}), tmp_path, progress=False
        )
    with pytest.raises(
        FileNotFoundError, match=re.escape(f"no runs in {tmp_path / 'none' / 'runs'}")
    ):
        load_runs(tmp_path / "none")


def test_the_progress_bar_counts_the_runs_of_every_stage(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Two stages (2 + 1 runs): the bar ends at 3/3 runs with the experiment's name and the
    latest run's cost; ``progress=False`` writes nothing. A bar counting only the last
    stage, counting runs twice or losing the cost fails."""

    def first(finished: dict[str, Any]) -> list[RunSpec]:
        return [RunSpec("first", s, square, {"label": "first", "seed": s}) for s in range(2)]

    def second(finished: dict[str, Any]) -> list[RunSpec]:
        return [RunSpec("second", 3, square, {"label": "second", "seed": 3, "scale": 1.5})]

    staged = Experiment("staged", {}, [first, second], lambda runs: {})
    run_experiment(staged, tmp_path / "shown")
    final = capsys.readouterr().err.split("\r")[-1]  # the bar as it was left
    assert final.startswith("staged: ") and " 3/3 " in final, final
    assert re.search(r"(\drun/s|s/run), second-seed3: cost 4.5\]", final), final  # unit: runs
    run_experiment(staged, tmp_path / "hidden", progress=False)
    assert capsys.readouterr().err == ""


BARRIER = threading.Barrier(2, timeout=5)


@run_function("tests.together")
def together(*, label: str, seed: int) -> dict[str, Any]:
    """A run that ends only once a second run is under way too (two at once)."""
    BARRIER.wait()
    return {"cost": float(seed)}


def test_n_jobs_runs_go_to_the_shared_pool_with_the_out_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """With ``n_jobs=2`` the runs go to the package's one pool
    (:func:`lfd_envs.parallel.imap_unordered`, tested in tests/envs/test_parallel.py) as
    ``_execute(spec, root)`` calls, ``root`` the absolute out folder, which each run sees
    as :func:`run_root` (and no longer after it)."""
    calls: list[tuple[Any, list[tuple[Any, ...]], int]] = []

    def pool(function: Any, arguments: Any, n_jobs: int) -> Any:
        arguments = list(arguments)
        calls.append((function, arguments, n_jobs))
        return (function(*args) for args in arguments)

    monkeypatch.setattr(sweep, "imap_unordered", pool)
    monkeypatch.chdir(tmp_path)
    result = run_experiment(experiment(range(1)), "out", n_jobs=2, progress=False)
    assert [r["key"] for r in result.runs] == ["a-seed0", "b-seed0"]
    ((function, arguments, n_jobs),) = calls
    assert function is sweep._execute and n_jobs == 2
    assert [(spec.key, root) for spec, root in arguments] == [
        ("a-seed0", str((tmp_path / "out").resolve())),
        ("b-seed0", str((tmp_path / "out").resolve())),
    ]
    assert result.summary["experiment"]["n_jobs"] == 2
    assert sweep.run_root() is None


@run_function("tests.where")
def where(*, label: str, seed: int) -> dict[str, Any]:
    """Where the run sees its out folder, and a relative path resolved there."""
    return {"root": str(sweep.run_root()), "path": str(sweep.run_path("databases/x.npz"))}


def test_a_run_resolves_relative_paths_against_its_out_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Inside a run, relative paths are taken from the out folder, however ``out`` was
    written (relative here); outside a run from the current folder or a given root;
    absolute paths stay as they are."""
    monkeypatch.chdir(tmp_path)

    def stage(finished: dict[str, Any]) -> list[RunSpec]:
        return [RunSpec("a", 0, where, {"label": "a", "seed": 0})]

    result = run_experiment(Experiment("where", {}, [stage], lambda runs: {}), "o", progress=False)
    root = (tmp_path / "o").resolve()
    assert result.runs[0]["result"] == {"root": str(root), "path": str(root / "databases/x.npz")}
    assert sweep.run_path("a/b") == Path.cwd() / "a/b"
    assert sweep.run_path("a/b", tmp_path / "r") == tmp_path / "r" / "a/b"
    assert sweep.run_path(tmp_path / "abs", "elsewhere") == tmp_path / "abs"


class FakeRay:
    """Ray's API as the runner uses it, in this process: a task runs when submitted and
    ``wait`` hands back the latest one first (tasks finishing out of order)."""

    class RayError(Exception):
        """Ray's base error (a worker crash, a lost object, ...)."""

    class RayTaskError(RayError):
        """A task raised; ``cause`` is its exception."""

        def __init__(self, cause: BaseException) -> None:
            super().__init__(f"task failed\n  traceback lines\n{cause}")
            self.cause = cause

    exceptions = types.SimpleNamespace(RayError=RayError, RayTaskError=RayTaskError)

    def __init__(self, initialized: bool = False, connect: Any = None) -> None:
        self.connect = connect
        self.initialized = initialized
        self.inits: list[dict[str, Any]] = []
        self.submitted: list[tuple[Any, ...]] = []
        self.shutdowns = 0

    def is_initialized(self) -> bool:
        return self.initialized

    def init(self, **kwargs: Any) -> None:
        self.inits.append(kwargs)
        if self.connect is not None:
            self.connect()
        self.initialized = True

    def shutdown(self) -> None:
        self.shutdowns += 1
        self.initialized = False

    def remote(self, function: Any) -> Any:
        submitted = self.submitted

        class Task:
            @staticmethod
            def remote(*args: Any) -> Ref:
                submitted.append(args)
                return Ref(function(*args))

        return Task()

    def wait(self, pending: list[Any], *, num_returns: int = 1) -> tuple[list, list]:
        return pending[-num_returns:], pending[:-num_returns]

    def get(self, ref: Ref) -> Any:
        if isinstance(ref.value, BaseException):
            raise ref.value
        return ref.value


class Ref:
    """An object ref: a box holding the result (hashable, as Ray's are)."""

    def __init__(self, value: Any) -> None:
        self.value = value


def test_the_ray_backend_starts_collects_and_stops_its_instance(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """backend="ray": one task per run (just the run: a Ray worker has no parent to watch),
    collected as they finish (here last first) into the same runs as joblib's, in stage
    order; a local instance gets ``n_jobs`` CPUs, no dashboard and no worker logs, and is
    shut down after; an address joins that cluster; an instance already running is left
    running; a failing run still shuts down the instance it started; no Ray installed is a
    RuntimeError saying what to install."""
    reference = run_experiment(experiment(range(2)), tmp_path / "joblib", progress=False)
    ray = FakeRay()
    monkeypatch.setitem(sys.modules, "ray", ray)
    local = run_experiment(
        experiment(range(2)), tmp_path / "local", backend="ray", n_jobs=2, progress=False
    )
    assert [r["key"] for r in local.runs] == [r["key"] for r in reference.runs]
    assert [r["result"] for r in local.runs] == [r["result"] for r in reference.runs]
    assert local.summary["experiment"]["backend"] == "ray"
    root = str((tmp_path / "local").resolve())
    specs = experiment(range(2)).stages[0]({})
    assert [args for args in ray.submitted] == [(s, root) for s in specs]
    assert ray.inits == [
        {"address": "local", "num_cpus": 2, "include_dashboard": False, "log_to_driver": False}
    ]
    assert ray.shutdowns == 1 and not ray.initialized

    ray = FakeRay()
    monkeypatch.setitem(sys.modules, "ray", ray)
    probed: list[tuple[Any, ...]] = []
    monkeypatch.setattr(
        sweep.socket,
        "create_connection",
        lambda *args, **kwargs: (
            probed.append((*args, kwargs)) or types.SimpleNamespace(close=lambda: None)
        ),
    )
    run_experiment(
        experiment(range(1)), tmp_path / "cluster", backend="ray", address="HOST:6379",
        progress=False,
    )  # fmt: skip
    assert ray.inits == [{"address": "HOST:6379", "log_to_driver": False}] and ray.shutdowns == 1
    assert probed == [(("HOST", 6379), {"timeout": 5.0})]

    ray = FakeRay(initialized=True)
    monkeypatch.setitem(sys.modules, "ray", ray)
    run_experiment(experiment(range(1)), tmp_path / "running", backend="ray", progress=False)
    assert ray.inits == [] and ray.shutdowns == 0 and len(ray.submitted) == 2

    ray = FakeRay()
    monkeypatch.setitem(sys.modules, "ray", ray)
    with pytest.raises(RuntimeError, match="run 2 breaks"):
        run_experiment(experiment(function=fails), tmp_path / "fails", backend="ray")
    assert ray.shutdowns == 1

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray: ImportError
    with pytest.raises(
        RuntimeError, match=r'^backend="ray" needs Ray: pip install "lfd-panda\[ray\]"'
    ):
        run_experiment(experiment(range(1)), tmp_path / "none", backend="ray", progress=False)


def test_ray_failures_are_one_line_naming_the_run_or_the_address(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A run that raises on Ray is a RuntimeError naming the run and its exception's first
    line (not Ray's multi-line traceback); a crashed worker names the run and --resume; a
    cluster that refuses, cannot be found, or does not answer within
    ``RAY_CONNECT_TIMEOUT_S`` is a RuntimeError naming the address, within that time."""

    def raising(error: BaseException) -> Any:
        class Failing(FakeRay):
            def remote(self, function: Any) -> Any:
                class Task:
                    @staticmethod
                    def remote(*args: Any) -> Ref:
                        return Ref(error)

                return Task()

        return Failing()

    cause = ValueError("bad context\nsecond line")
    monkeypatch.setitem(sys.modules, "ray", raising(FakeRay.RayTaskError(cause)))
    with pytest.raises(RuntimeError) as caught:
        run_experiment(experiment(range(1)), tmp_path / "a", backend="ray", progress=False)
    expected = "run b-seed0 failed on a local Ray instance: ValueError: bad context"
    assert str(caught.value) == expected  # the fake hands back the last run first
    monkeypatch.setitem(sys.modules, "ray", raising(FakeRay.RayError("worker crashed\nlog")))
    message = (
        "run b-seed0 failed on a local Ray instance (RayError: worker crashed); the finished "
        "runs are kept: run again with --resume"
    )
    with pytest.raises(RuntimeError, match="^" + re.escape(message) + "$"):
        run_experiment(experiment(range(1)), tmp_path / "b", backend="ray", progress=False)

    with socket.socket() as closed:  # a port where nothing listens
        closed.bind(("127.0.0.1", 0))
        port = closed.getsockname()[1]
    monkeypatch.setitem(sys.modules, "ray", FakeRay())
    with pytest.raises(RuntimeError, match=rf"^cannot reach the Ray cluster at 127.0.0.1:{port} "):
        run_experiment(
            experiment(range(1)), tmp_path / "c", backend="ray", address=f"127.0.0.1:{port}",
            progress=False,
        )  # fmt: skip

    def missing() -> None:
        raise ConnectionError("Could not find any running Ray instance.\nPlease specify")

    monkeypatch.setitem(sys.modules, "ray", FakeRay(connect=missing))
    message = "cannot join the Ray cluster at auto: Could not find any running Ray instance."
    with pytest.raises(RuntimeError, match="^" + re.escape(message) + "$"):
        run_experiment(
            experiment(range(1)), tmp_path / "d", backend="ray", address="auto", progress=False
        )

    with socket.socket() as server:  # listening, but no Ray head: Ray would retry for ever
        server.bind(("127.0.0.1", 0))
        server.listen()
        address = f"127.0.0.1:{server.getsockname()[1]}"
        monkeypatch.setattr(sweep, "RAY_CONNECT_TIMEOUT_S", 0.3)
        monkeypatch.setitem(sys.modules, "ray", FakeRay(connect=lambda: time.sleep(30)))
        start = time.monotonic()
        with pytest.raises(
            RuntimeError, match=rf"^no Ray cluster answered at {address} within 0.3 s"
        ):
            run_experiment(
                experiment(range(1)), tmp_path / "e", backend="ray", address=address,
                progress=False,
            )  # fmt: skip
        assert time.monotonic() - start < 5


@pytest.mark.skipif(not Path("/proc").exists(), reason="reads process states from /proc")
def test_ctrl_c_keeps_the_finished_runs_ends_the_workers_and_says_how_to_resume(
    tmp_path: Path,
) -> None:
    """SIGINT to the console script running an experiment on 2 workers: exit status 130,
    one line with the runs finished and the ``--resume`` command, the finished runs kept
    whole, and the workers gone within 5 s."""
    pids = tmp_path / "pids"
    pids.mkdir()
    # A terminal's Ctrl-C: SIGINT handled (a test worker's children inherit it ignored).
    script = (
        "import signal, sys; sys.path.insert(0, sys.argv[1]);"
        "signal.signal(signal.SIGINT, signal.default_int_handler);"
        "from pathlib import Path;"
        "from tests.agents.core.test_sweep import slow_experiment;"
        "from lfd_agents import cli;"
        "from lfd_agents.core.sweep import run_experiment;"
        "pids, out = Path(sys.argv[2]), sys.argv[3];"
        "cli.main = lambda: run_experiment(slow_experiment(pids, range(30)), out, n_jobs=2,"
        " progress=False);"
        "sys.argv = ['lfd', 'run', 'slow', '--out', out];"
        "cli.entry_point()"
    )
    root = Path(__file__).resolve().parents[3]
    out = tmp_path / "out"
    process = subprocess.Popen(
        [sys.executable, "-c", script, str(root), str(pids), str(out)],
        stderr=subprocess.PIPE,
        text=True,
    )
    runs = out / "slow" / "runs"
    deadline = time.monotonic() + 120
    while (
        len(list(runs.glob("*.json"))) < 2
        and time.monotonic() < deadline
        and process.poll() is None
    ):
        time.sleep(0.05)
    assert process.poll() is None, process.communicate()[1]
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    finished = len(list(runs.glob("*.json")))
    assert 2 <= finished < 60
    assert err == (
        f"lfd: interrupted: slow interrupted: {finished} of 60 runs finished and kept in "
        f"{out / 'slow'}; continue with: lfd run slow --out {out} --resume\n"
    )
    for path in runs.glob("*.json"):
        read_run(path)  # whole
    assert not (out / "slow" / LOCK_FILE).exists()
    workers = [int(p.name) for p in pids.iterdir() if int(p.name) != process.pid]
    assert not survivors(workers, 5.0), "workers outlived the interrupt"


def test_a_folder_lock_names_its_holder_is_re_entrant_and_a_stale_one_taken_over(
    tmp_path: Path,
) -> None:
    """The lock file names its holder (pid, host); the holder itself may run into the
    folder (``lfd run`` locks before building a database); the lock ends with its
    holder, and a lock file left by a killed one (no process holds it) is taken over."""
    folder = tmp_path / "toy"
    with folder_lock(folder) as path:
        holder = json.loads(path.read_text())
        assert holder["pid"] == os.getpid() and holder["host"] == socket.gethostname()
        assert len(run_experiment(experiment(range(1)), tmp_path, progress=False).runs) == 2
        assert path.exists()  # still held after the inner run
    assert not path.exists()
    for run in (folder / "runs").glob("*.json"):
        run.unlink()
    path.write_text(json.dumps({"pid": 999999, "host": "gone", "since": "then"}))  # stale
    result = run_experiment(experiment(range(1)), tmp_path, progress=False)
    assert len(result.runs) == 2 and not path.exists()


def test_a_folder_held_by_another_process_is_refused_naming_it(tmp_path: Path) -> None:
    """Another process holds the folder: refused by pid, host and start, before any work;
    once it is killed, its lock file is stale and taken over."""
    folder = tmp_path / "toy"
    run_experiment(experiment(range(1)), tmp_path, progress=False)
    path = folder / LOCK_FILE
    code = (
        "import sys, time; sys.path.insert(0, sys.argv[1]);"
        "from pathlib import Path; from lfd_agents.core.sweep import folder_lock;"
        "lock = folder_lock(Path(sys.argv[2])); lock.__enter__(); print('held', flush=True);"
        "time.sleep(60)"
    )
    root = Path(__file__).resolve().parents[3]
    other = subprocess.Popen(
        [sys.executable, "-c", code, str(root), str(folder)], stdout=subprocess.PIPE, text=True
    )
    try:
        assert other.stdout is not None and other.stdout.readline().strip() == "held"
        holder = json.loads(path.read_text())
        message = (
            f"{folder} is in use by another run (pid {other.pid} on {socket.gethostname()}, "
            f"started {holder['since']}): wait for it to end or choose another out folder"
        )
        before = sorted(p.name for p in (folder / "runs").iterdir())
        with pytest.raises(RuntimeError, match="^" + re.escape(message)):
            run_experiment(experiment(range(2)), tmp_path, resume=True, progress=False)
        assert sorted(p.name for p in (folder / "runs").iterdir()) == before  # no work done
        assert run_experiment(experiment(range(1)), tmp_path / "other", progress=False).runs
    finally:
        other.kill()
        other.wait()
    again = run_experiment(experiment(range(1)), tmp_path, resume=True, progress=False)
    assert again.reused == 2  # the killed holder's lock file was stale


def test_resume_does_not_depend_on_how_out_is_written_or_where_it_lies(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Runs whose arguments name a file under out (a database, as the experiments do:
    relative to out) resume from a relative, an absolute, a ``..``-spelt and a moved
    folder, reusing every run, and the runs read the file where out now is."""
    monkeypatch.chdir(tmp_path)

    def stage(finished: dict[str, Any]) -> list[RunSpec]:
        return [
            RunSpec("a", s, reads, {"label": "a", "seed": s, "file": "data/x.txt"})
            for s in range(2)
        ]

    def made(out: str | Path) -> Experiment:
        (Path(out) / "data").mkdir(parents=True, exist_ok=True)
        (Path(out) / "data" / "x.txt").write_text("3")
        return Experiment("reads", {}, [stage], lambda runs: {})

    first = run_experiment(made("o"), "o", progress=False)
    assert [r["result"]["value"] for r in first.runs] == [3, 4]
    for spelt in (str(tmp_path / "o"), "./o/../o", "o/"):
        assert run_experiment(made(spelt), spelt, resume=True, progress=False).reused == 2
    shutil.move(str(tmp_path / "o"), str(tmp_path / "moved"))
    assert run_experiment(made("moved"), "moved", resume=True, progress=False).reused == 2
    (tmp_path / "moved" / "reads" / "runs" / "a-seed1.json").unlink()
    again = run_experiment(made("moved"), tmp_path / "moved", resume=True, progress=False)
    assert again.reused == 1 and [r["result"]["value"] for r in again.runs] == [3, 4]


@run_function("tests.reads")
def reads(*, label: str, seed: int, file: str) -> dict[str, Any]:
    """A run that reads a number from a file named relative to out."""
    return {"value": int(sweep.run_path(file).read_text()) + seed}


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def test_a_ray_cluster_started_elsewhere_runs_a_database_experiment(tmp_path: Path) -> None:
    """``ray start --head`` in one folder, ``lfd run throwing-database --quick --backend ray
    --address 127.0.0.1:PORT --out rel`` from another, with a relative out: the Ray
    workers (started in the head's folder) find the database, and the run equals the
    joblib run's (bar its wall times). Token authentication is off for this local head."""
    pytest.importorskip("ray")
    env = {**os.environ, "RAY_AUTH_MODE": "disabled"}
    head_folder, driver = tmp_path / "head", tmp_path / "driver"
    head_folder.mkdir()
    driver.mkdir()
    port = _free_port()
    ray_command = str(Path(sys.executable).with_name("ray"))
    # Ray's socket paths must stay short: its session folder goes under a short /tmp name.
    with tempfile.TemporaryDirectory(prefix="lfdray", dir="/tmp") as temp:
        head = subprocess.Popen(
            [ray_command, "start", "--head", "--port", str(port), "--num-cpus", "2", "--block",
             "--disable-usage-stats", "--include-dashboard=false", "--temp-dir", temp],
            cwd=head_folder, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            command = [sys.executable, "-m", "lfd_agents", "run", "throwing-database", "--quick"]
            options = ["--no-progress", "--out", "rel"]
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:  # until the head listens
                try:
                    socket.create_connection(("127.0.0.1", port), timeout=1).close()
                    break
                except OSError:
                    time.sleep(0.5)
            address = ["--backend", "ray", "--address", f"127.0.0.1:{port}"]
            done = subprocess.run(
                [*command, *address, *options], cwd=driver, env=env, capture_output=True,
                text=True, timeout=300,
            )  # fmt: skip
        finally:
            head.terminate()
            head.wait(timeout=60)
    assert done.returncode == 0, done.stderr
    subprocess.run([*command, *options], cwd=tmp_path, env=env, check=True, capture_output=True)
    on_ray = load_runs(driver / "rel" / "throwing-database-quick")
    on_joblib = load_runs(tmp_path / "rel" / "throwing-database-quick")

    def deterministic(runs: list[dict[str, Any]]) -> list[Any]:
        return [
            (r["digest"], {k: v for k, v in r["result"].items() if k != "rollout"}) for r in runs
        ]

    assert deterministic(on_ray) == deterministic(on_joblib)
    summary = json.loads((driver / "rel" / "throwing-database-quick" / "summary.json").read_text())
    assert summary["experiment"]["backend"] == "ray"


# ------------------------------------------------- in-process checks (mutation runs)
def test_differences_name_every_entry_that_differs_added_or_removed() -> None:
    old = {"a": 1, "b": {"c": 1, "e": 5}, "same": [1]}
    new = {"b": {"c": 2, "e": 5}, "d": 3, "same": [1]}
    assert sweep._differences(old, new) == ["a", "b.c", "d"]
    assert sweep._differences(1, 2) == ["(value)"] and sweep._differences([1], [1]) == []


def test_settings_that_differ_in_two_entries_name_both(tmp_path: Path) -> None:
    base = experiment(range(1))
    run_experiment(base, tmp_path, progress=False)
    other = dataclasses.replace(base, settings={"scale": 2.0, "extra": 1})
    with pytest.raises(ValueError, match=r"\(differing: settings.extra, settings.scale\): "):
        run_experiment(other, tmp_path, resume=True, progress=False)


def test_read_header_names_a_folder_without_one_and_what_a_header_holds(tmp_path: Path) -> None:
    with pytest.raises(
        FileNotFoundError,
        match=re.escape(f"{tmp_path} is not an experiment folder (no experiment.json)"),
    ):
        sweep.read_header(tmp_path)
    (tmp_path / "experiment.json").write_text("{}")
    message = (
        f"{tmp_path / 'experiment.json'} is not an experiment header (a digest and a header "
        "with a name, quick and settings): remove it or choose another out folder"
    )
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        sweep.read_header(tmp_path)


def test_out_must_name_a_folder(tmp_path: Path) -> None:
    for empty in ("", "  "):
        with pytest.raises(ValueError, match="^out must name a folder, found an empty path$"):
            run_experiment(experiment(range(1)), empty, progress=False)
    (tmp_path / "file").write_text("x")
    message = f"out must be a folder, found the file {tmp_path / 'file'}"
    with pytest.raises(ValueError, match="^" + re.escape(message) + "$"):
        run_experiment(experiment(range(1)), tmp_path / "file", progress=False)


def test_a_run_sees_its_root_and_the_previous_one_comes_back(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    spec = RunSpec("a", 0, where, {"label": "a", "seed": 0})
    assert sweep._execute(spec)["result"]["root"] == "None"  # no root: none during the run
    monkeypatch.setattr(sweep, "_RUN_ROOT", Path("/outer"))
    assert sweep._execute(spec, "/inner")["result"]["root"] == "/inner"
    assert sweep.run_root() == Path("/outer")


@run_function("tests.interrupted")
def interrupted(*, label: str, seed: int) -> dict[str, Any]:
    """A run that is interrupted (Ctrl-C) at seed 1."""
    if seed == 1:
        raise KeyboardInterrupt
    return square(label=label, seed=seed)


def test_ctrl_c_in_a_run_is_an_experiment_interrupted_that_counts_the_kept_runs(
    tmp_path: Path,
) -> None:
    """One process: runs a-seed0 and b-seed0 finish, a-seed1 is interrupted; the
    exception names the experiment, its folder, the 2 runs kept and the 6 runs known."""
    with pytest.raises(sweep.ExperimentInterrupted) as caught:
        run_experiment(experiment(range(3), function=interrupted), tmp_path, progress=False)
    error = caught.value
    folder = tmp_path / "toy"
    assert (error.name, error.folder, error.finished, error.known) == ("toy", folder, 2, 6)
    assert str(error) == f"toy interrupted: 2 of 6 runs finished and kept in {folder}"
    assert isinstance(error, KeyboardInterrupt) and not (folder / LOCK_FILE).exists()


def test_the_progress_bar_counts_runs_and_shows_the_latest_cost(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """One bar per call: named by the experiment, in runs, as wide as the terminal, off
    with progress=False; reused runs count at once; each new run's cost is shown without
    a redraw of its own (the update that follows draws it)."""
    bars: list[Any] = []

    class Bar:
        def __init__(self, **kwargs: Any) -> None:
            self.kwargs, self.total, self.updates, self.postfix = kwargs, kwargs["total"], [], []
            bars.append(self)

        def update(self, n: int) -> None:
            self.updates.append(n)

        def set_postfix_str(self, text: str, **kwargs: Any) -> None:
            self.postfix.append((text, kwargs))

        def close(self) -> None:
            self.closed = True

    monkeypatch.setattr(sweep, "tqdm", Bar)
    run_experiment(experiment(range(1)), tmp_path, progress=False)
    run_experiment(experiment(range(2)), tmp_path, resume=True)
    first, second = bars
    assert first.kwargs == {
        "total": 0, "desc": "toy", "unit": "run", "disable": True, "dynamic_ncols": True
    }  # fmt: skip
    assert second.kwargs["disable"] is False and second.total == 4 and first.closed
    assert second.updates == [2, 1, 1]  # two reused, then the two new runs
    assert second.postfix == [
        ("a-seed1: cost 1", {"refresh": False}),
        ("b-seed1: cost 1", {"refresh": False}),
    ]


def test_the_probe_parses_host_and_port_and_names_the_reason(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """``HOST:PORT`` (an IPv6 host in brackets too) is probed with the timeout; addresses
    without a host or a numeric port are left to Ray; a refusal or a timeout is named."""
    calls: list[tuple[Any, ...]] = []
    outcome: dict[str, BaseException | None] = {"error": None}

    def connect(target: Any, timeout: float) -> Any:
        calls.append((target, timeout))
        if outcome["error"] is not None:
            raise outcome["error"]
        return types.SimpleNamespace(close=lambda: None)

    monkeypatch.setattr(sweep.socket, "create_connection", connect)
    sweep._probe("[::1]:6379", 2.0)
    sweep._probe("head.local:10001", 2.0)
    sweep._probe("NODEX:1", 2.0)  # only brackets are stripped
    for left in ("auto", ":6379", "host:abc", "ray://"):
        sweep._probe(left, 2.0)
    assert calls == [(("::1", 6379), 2.0), (("head.local", 10001), 2.0), (("NODEX", 1), 2.0)]
    hint = ": start one there with `ray start --head`, or check --address"
    for error, reason in (
        (ConnectionRefusedError(111, "Connection refused"), "Connection refused"),
        (TimeoutError(), "TimeoutError"),
    ):
        outcome["error"] = error
        message = f"cannot reach the Ray cluster at h:1 ({reason}){hint}"
        with pytest.raises(RuntimeError, match="^" + re.escape(message) + "$"):
            sweep._probe("h:1", 2.0)


def test_joining_a_cluster_runs_in_a_daemon_thread_and_names_what_failed(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(sweep, "_probe", lambda address, timeout: None)
    seen: list[tuple[str, bool]] = []

    def hangs() -> None:
        thread = threading.current_thread()
        seen.append((thread.name, thread.daemon))
        time.sleep(30)

    message = (
        "no Ray cluster answered at h:1 within 0.2 s: check --address (`ray status` on the "
        "head node prints it)"
    )
    with pytest.raises(RuntimeError, match="^" + re.escape(message) + "$"):
        sweep._connect_ray(FakeRay(connect=hangs), "h:1", 0.2)
    assert seen == [("lfd-ray-connect", True)]

    def refuses(error: BaseException) -> Any:
        def connect() -> None:
            raise error

        return FakeRay(connect=connect)

    for error, said in (
        (ConnectionError(""), "ConnectionError"),
        (TimeoutError("late\nx"), "late"),
    ):
        with pytest.raises(RuntimeError, match=f"^cannot join the Ray cluster at h:1: {said}$"):
            sweep._connect_ray(refuses(error), "h:1", 5.0)
    with pytest.raises(KeyError):  # anything else is Ray's own error, raised as it is
        sweep._connect_ray(refuses(KeyError("x")), "h:1", 5.0)
    sweep._connect_ray(FakeRay(), "h:1", 5.0)  # joins


def test_ray_run_failures_name_the_cluster_and_the_cause_even_without_a_message(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sweep, "_probe", lambda address, timeout: None)

    class Failing(FakeRay):
        error: BaseException = RuntimeError()

        def remote(self, function: Any) -> Any:
            error = self.error

            class Task:
                @staticmethod
                def remote(*args: Any) -> Ref:
                    return Ref(error)

            return Task()

    cases = [
        (FakeRay.RayError(""), "(RayError: ); the finished runs are kept: run again with --resume"),
        (FakeRay.RayTaskError(ValueError("")), ": ValueError: "),
        (FakeRay.RayTaskError(None), ": RayTaskError: task failed"),  # no cause: Ray's own
    ]
    for k, (error, tail) in enumerate(cases):
        ray = Failing()
        ray.error = error
        monkeypatch.setitem(sys.modules, "ray", ray)
        message = f"run b-seed0 failed on the Ray cluster at h:1 {tail}".replace("1 :", "1:")
        with pytest.raises(RuntimeError, match="^" + re.escape(message) + "$"):
            run_experiment(
                experiment(range(1)), tmp_path / str(k), backend="ray", address="h:1",
                progress=False,
            )  # fmt: skip
