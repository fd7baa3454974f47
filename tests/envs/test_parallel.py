"""The package's one process pool (lfd_envs.parallel): order, processes, and no orphans."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import types
from pathlib import Path
from typing import Any

import joblib
import pytest

from lfd_envs import parallel
from lfd_envs.parallel import imap_unordered, map_ordered
from tests._processes import children, survivors


def _square_and_pid(x: int) -> tuple[int, int]:
    return x * x, os.getpid()


def _fails(x: int) -> int:
    if x == 2:
        raise ValueError(f"task {x} fails")
    return x


def test_map_ordered_runs_in_worker_processes_and_keeps_the_order() -> None:
    """With 2 jobs the calls run in other processes and come back in the given order, equal
    to the serial results; n_jobs=1 (or one call) runs here; errors reach the caller;
    joblib.Parallel works beside it."""
    serial = map_ordered(_square_and_pid, [(x,) for x in range(6)], 1)
    assert [v for v, _ in serial] == [x * x for x in range(6)]
    assert {pid for _, pid in serial} == {os.getpid()}
    pooled = map_ordered(_square_and_pid, [(x,) for x in range(6)], 2)
    assert [v for v, _ in pooled] == [x * x for x in range(6)]
    assert os.getpid() not in {pid for _, pid in pooled}
    assert map_ordered(_square_and_pid, [(3,)], 2)[0][1] == os.getpid()
    assert map_ordered(_square_and_pid, [], 2) == []
    assert sorted(imap_unordered(_square_and_pid, [(1,), (2,)], 2))[0][0] == 1
    with pytest.raises(ValueError, match="task 2 fails"):
        map_ordered(_fails, [(x,) for x in range(4)], 2)
    # joblib's own pool still works in this process (the pool here is not its shared one).
    assert joblib.Parallel(n_jobs=2)(joblib.delayed(_fails)(x) for x in (0, 1)) == [0, 1]
    with pytest.raises(ValueError, match=r"n_jobs must be >= 1, found 0"):
        map_ordered(_fails, [(1,)], 0)
    with pytest.raises(TypeError, match=r"n_jobs must be an integer, found 1.5"):
        list(imap_unordered(_fails, [(1,)], 1.5))  # type: ignore[arg-type]


def test_a_worker_ends_itself_once_its_parent_is_gone(monkeypatch: pytest.MonkeyPatch) -> None:
    """``watch_parent`` starts one daemon watchdog thread (named, so it shows in a thread
    dump) that polls faster than once a second and exits with status 1 when the worker is
    re-parented; given a live pid that is not its parent (the caller itself), or no pid,
    or the same parent again, it starts none; a parent gone before the worker got there
    ends the worker at once. The process calls are replaced."""
    parent = 4242
    state = {"ppid": parent}
    sleeps: list[float] = []
    exits: list[int] = []
    threads: list[dict[str, Any]] = []

    def sleep(seconds: float) -> None:
        sleeps.append(seconds)
        if len(sleeps) % 2 == 0:
            state["ppid"] = 1  # the parent was killed: the worker now belongs to init

    class Thread:
        def __init__(self, **kwargs: Any) -> None:
            threads.append(kwargs)

        def start(self) -> None:
            threads[-1]["target"]()  # the watchdog's loop, run to its end here

    alive = {parent, 999}

    def kill(pid: int, signal: int) -> None:
        assert signal == 0
        if pid not in alive:
            raise ProcessLookupError(pid)

    fake_os = types.SimpleNamespace(getppid=lambda: state["ppid"], _exit=exits.append, kill=kill)
    monkeypatch.setattr(parallel, "os", fake_os)
    monkeypatch.setattr(parallel, "time", types.SimpleNamespace(sleep=sleep))
    monkeypatch.setattr(parallel, "threading", types.SimpleNamespace(Thread=Thread))
    monkeypatch.setattr(parallel, "_WATCHED_PARENT", None)
    assert parallel.watch_parent(parent) is True
    assert [(t["name"], t["daemon"]) for t in threads] == [("lfd-parent-watchdog", True)]
    assert len(sleeps) == 2 and all(0 < s < 1 for s in sleeps) and exits == [1]
    state["ppid"] = parent
    assert parallel.watch_parent(parent) is False  # one watchdog per process is enough
    assert parallel.watch_parent(None) is False
    monkeypatch.setattr(parallel, "_WATCHED_PARENT", None)
    assert parallel.watch_parent(999) is False  # a live process, not this one's parent
    assert len(threads) == 1 and exits == [1]
    assert parallel.watch_parent(31337) is False  # gone before the worker started: exit now
    assert len(threads) == 1 and exits == [1, 1]


BUILD = (
    "from lfd_envs.domains.throwing.database import make_throwing_database, throwing_goals\n"
    "make_throwing_database(throwing_goals(seed=0)[:2000], n_jobs=2)\n"
)
IDLE = (
    "import time\n"
    "from lfd_envs.parallel import map_ordered\n"
    "print('idle', flush=True)\n"
    "map_ordered(time.sleep, [(60,), (0.01,)], 2)\n"  # one worker busy, one idle
)


@pytest.mark.skipif(not Path("/proc").exists(), reason="reads process states from /proc")
@pytest.mark.parametrize("stage", ["workers starting", "database build", "idle workers"])
def test_kill_9_leaves_no_worker_behind(stage: str) -> None:
    """``kill -9`` of a process building a database with 2 jobs, as its workers start
    (they may not have imported the package yet) or once they are busy, or of a process
    holding a pool with an idle worker: every worker ends within 5 s."""
    script = IDLE if stage == "idle workers" else BUILD
    process = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    if stage == "idle workers":
        assert process.stdout is not None and process.stdout.readline().strip() == "idle"
    deadline = time.monotonic() + 120
    workers: list[int] = []
    while len(workers) < 2 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.1)
        workers = children(process.pid)
    assert process.poll() is None and len(workers) >= 2, "no workers to orphan"
    if stage != "workers starting":
        time.sleep(3.0)  # the workers are busy (or idle) now
        workers = children(process.pid)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    assert not survivors(workers, 5.0), "workers outlived their parent"
