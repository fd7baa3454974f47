"""Worker pools that end with their parent: the one process pool of the package.

Every pool of worker processes the package starts (an experiment's runs, a database's
demonstrations) comes from :func:`imap_unordered` or :func:`map_ordered`. Each worker
runs :func:`watch_parent` when it starts (the pool's initializer, so a worker that
never receives a task watches too): a daemon thread polls ``os.getppid()`` every
:data:`WATCH_INTERVAL_S` seconds and ends the worker once the process that started it
is gone (killed with ``kill -9``, or crashed), since a worker whose parent died is
re-parented. So a killed experiment or database build leaves no process behind within
about a second. An interrupted call (Ctrl-C, or an error in one task) cancels the tasks
not started yet and, on Ctrl-C, kills the workers.

The pool is a loky process executor of its own per call (processes started fresh,
without re-running the caller's ``__main__``, and ended when the call ends), not
joblib's shared reusable one, which ``joblib.Parallel`` elsewhere in the process (a
script, scikit-learn) expects to be its own. With ``n_jobs=1``, or a single task,
everything runs in the calling process, in order.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from typing import Any, TypeVar

from joblib.externals.loky import ProcessPoolExecutor
from tqdm import tqdm

from lfd_envs.validation import check_int

#: Seconds between two checks of a worker's parent.
WATCH_INTERVAL_S = 0.5

_T = TypeVar("_T")
_WATCHED_PARENT: int | None = None


def watch_parent(parent: int | None) -> bool:
    """In a worker process started by ``parent``: end the process once ``parent`` is gone.

    Starts one daemon thread, named ``lfd-parent-watchdog``, per process. Nothing
    happens when ``parent`` is None, is watched already, or is a live process other than
    this one's parent (e.g. the calling process itself). A worker whose parent is gone
    already (killed while the worker was starting) ends at once.

    Returns
    -------
    bool
        Whether a watchdog was started.
    """
    global _WATCHED_PARENT
    if parent is None or _WATCHED_PARENT == parent:
        return False
    if os.getppid() != parent:
        if not _exists(parent):
            os._exit(1)
        return False
    _WATCHED_PARENT = parent

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(WATCH_INTERVAL_S)
        os._exit(1)

    threading.Thread(target=watch, name="lfd-parent-watchdog", daemon=True).start()
    return True


def _exists(pid: int) -> bool:
    """Whether a process ``pid`` exists (signal 0 checks without sending anything)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, as another user's process
        return True
    return True


def _start_worker(parent: int) -> None:
    """A worker's initializer: watch ``parent``; tqdm's lock a thread lock.

    tqdm's default lock holds a multiprocessing semaphore per process; a worker killed
    (Ctrl-C ends the workers at once) would leave it registered, and the resource
    tracker warns of leaked semaphores on stderr as the caller exits. A worker's bars
    never share a terminal line with another process, so a thread lock is enough.
    """
    watch_parent(parent)
    tqdm.set_lock(threading.RLock())


def _executor(n_workers: int) -> Any:
    return ProcessPoolExecutor(
        max_workers=n_workers, initializer=_start_worker, initargs=(os.getpid(),)
    )


def imap_unordered(
    function: Callable[..., _T], arguments: Iterable[Sequence[Any]], n_jobs: int
) -> Iterator[_T]:
    """``function(*args)`` for every ``args`` of ``arguments``, yielded as they finish.

    Parameters
    ----------
    function : callable
        A module-level function (the workers import it).
    arguments : iterable of tuples
        The positional arguments of each call.
    n_jobs : int
        Worker processes (at most one per call); 1 runs every call here, in order.

    Raises
    ------
    ValueError
        If ``n_jobs`` is not a positive integer.
    """
    n_jobs = check_int(n_jobs, name="n_jobs", owner="imap_unordered", minimum=1)
    calls = [tuple(args) for args in arguments]
    if n_jobs == 1 or len(calls) <= 1:
        for args in calls:
            yield function(*args)
        return
    executor = _executor(min(n_jobs, len(calls)))
    futures: set[Future[_T]] = {executor.submit(function, *args) for args in calls}
    try:
        while futures:
            done, futures = wait(futures, return_when=FIRST_COMPLETED)
            for future in done:
                yield future.result()
    except KeyboardInterrupt:
        # End the workers at once; loky's shutdown(kill_workers=True) races with its
        # manager thread (a KeyError traceback on stderr), and so does cancelling here.
        for process in list(getattr(executor, "_processes", {}).values()):
            with contextlib.suppress(ProcessLookupError, TypeError):
                os.kill(process.pid, signal.SIGKILL)
        futures = set()
        # Let the executor see its dead workers and release its semaphores (else loky's
        # resource tracker warns of leaked ones on stderr as the process exits).
        executor.shutdown(wait=True)
        raise
    finally:
        # An error, or a consumer that stops early, cancels the tasks not started yet;
        # the workers end once the running ones are done.
        for future in futures:
            future.cancel()
        executor.shutdown(wait=False)  # no-op after the interrupt's shutdown


def map_ordered(
    function: Callable[..., _T], arguments: Iterable[Sequence[Any]], n_jobs: int
) -> list[_T]:
    """``[function(*args) for args in arguments]``, computed by up to ``n_jobs`` workers.

    See :func:`imap_unordered`; the results come back in the order of ``arguments``.
    """
    indexed = [(k, function, tuple(args)) for k, args in enumerate(arguments)]
    out: dict[int, _T] = {}
    for k, value in imap_unordered(_indexed_call, indexed, n_jobs):
        out[k] = value
    return [out[k] for k in range(len(indexed))]


def _indexed_call(k: int, function: Callable[..., _T], args: tuple[Any, ...]) -> tuple[int, _T]:
    return k, function(*args)
