"""One experiment runner: independent (label, seed) runs, checkpointed, resumable, parallel.

An :class:`Experiment` is a named set of runs. Each run (:class:`RunSpec`) is a call
``function(**kwargs) -> dict`` of a module-level function with JSON-able arguments,
stored under a stable ``key`` (``<label>-seed<seed>``) and identified by the function's
explicit id (:func:`run_function`: ``@run_function("pouring.active-learning")``, so that
a function may move between modules) and its arguments; an experiment whose later runs
depend on earlier results (chapter 5's random arbitration takes its probability from
the active one) lists them in later *stages*. :func:`run_experiment` runs them

* on a **backend**: ``"joblib"`` (processes on this machine, the default) or ``"ray"``
  (each run a Ray task on a new local instance, or on a cluster: ``address="auto"`` or
  ``"HOST:PORT"``; ``pip install "lfd-panda[ray]"``), collecting results as they finish.
  Joining a cluster fails within :data:`RAY_CONNECT_TIMEOUT_S` with a RuntimeError
  naming the address; a run that fails on Ray is one line naming the run;
* with **paths relative to out**: a run executes with :func:`run_root`, the absolute
  ``out`` folder, and names files of its arguments and results relative to it
  (:func:`run_path`; the databases: ``databases/<file>``), so that a run's identity, and
  ``resume``, do not depend on how ``out`` was written or where the folder was moved,
  and a Ray worker started in another folder finds them (several machines need ``out``
  on a file system they all see);
* with a **checkpoint** per run: each finished run is written atomically to
  ``<out>/<experiment>/runs/<key>.json`` as soon as it ends, so an interrupted
  experiment loses only the runs in flight; nothing is ever deleted: a call with fewer
  seeds summarises those and leaves the other runs in place. Every run file carries a
  digest of its whole record (``record_digest``): an edited, truncated or incomplete
  file is a ``ValueError`` naming it, never a run silently reused. Ctrl-C raises
  :class:`ExperimentInterrupted` (a ``KeyboardInterrupt``) saying how many runs are kept;
* with **one run per folder**: the folder's lock (:func:`folder_lock`) refuses a second
  call into a folder in use, naming its holder; the kernel releases it when the holder
  ends, however it ends;
* with **workers that stop with their parent**: the runs go to the package's one pool
  (:mod:`lfd_envs.parallel`), whose workers exit within a second once the process that
  started the experiment is gone (killed, even by ``kill -9``, or interrupted), so a
  killed sweep leaves no process behind (with Ray the task workers end with the driver,
  a local instance's agent processes within about two minutes; ``ray stop`` ends them);
* with **resume**: ``resume=True`` reuses the finished runs when the experiment's
  settings and the run's id and arguments are identical (compared by digest), and
  refuses with a ``ValueError`` naming what differs otherwise; more seeds extend an
  experiment;
* with **provenance**: every run record stores the code it ran with
  (:func:`~lfd_agents.core.provenance.code_provenance`: the package version, the git
  commit and whether the tree was dirty, a digest of the sources, the library versions),
  and a resumed experiment refuses finished runs of other code, naming the files or the
  commit that differ, unless ``reuse_other_code=True`` (for a change known not to alter
  results); the summary lists the code of its runs;
* with a **progress bar** (runs done / total, ETA, the latest run's cost);

then summarises every run (the summary always sees runs read back from their JSON,
so a resumed experiment summarises exactly like a fresh one) into
``<out>/<experiment>/summary.json`` and draws the experiment's figures there.
``publish`` copies the summary and the figures (never the raw runs) into a folder
such as ``docs/results/<experiment>``.

Runs repeat bit for bit only on one MuJoCo build and processor: every run record
carries its :func:`~lfd_envs.physics.simulation_platform`, and the summary lists the
platforms its runs were made on.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import socket
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from tqdm.auto import tqdm

try:
    import fcntl
except ImportError:  # pragma: no cover (Windows: experiment folders are not locked)
    fcntl = None  # type: ignore[assignment]

from lfd_agents.core.provenance import code_differences, code_provenance, same_code, summary_of
from lfd_envs.parallel import imap_unordered
from lfd_envs.physics import simulation_platform
from lfd_envs.storage import to_jsonable, write_json

#: Backends of :func:`run_experiment`.
BACKENDS = ("joblib", "ray")
_KEY = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.+-]*$")
#: Run functions by id (:func:`run_function`).
RUN_FUNCTIONS: dict[str, Callable[..., dict[str, Any]]] = {}

_Function = TypeVar("_Function", bound=Callable[..., Any])


def run_function(run_id: str) -> Callable[[_Function], _Function]:
    """Name a run function by a stable id (its identity in run records), e.g. ``"toys.figure"``.

    The id, not the function's module path, identifies the runs it makes, so the
    function can move without invalidating finished runs; two functions cannot share
    an id.

    Raises
    ------
    ValueError
        If ``run_id`` is malformed or names another function already.
    """
    if not isinstance(run_id, str) or not _KEY.match(run_id):
        raise ValueError(f"run_id must match {_KEY.pattern}, found {run_id!r}")

    def decorate(function: _Function) -> _Function:
        known = RUN_FUNCTIONS.get(run_id)
        if known is not None and _qualified(known) != _qualified(function):
            raise ValueError(f"run id {run_id!r} names {_qualified(known)} already")
        RUN_FUNCTIONS[run_id] = function
        function.run_id = run_id  # type: ignore[attr-defined]
        return function

    return decorate


def _qualified(function: Callable[..., Any]) -> str:
    return f"{function.__module__}:{function.__qualname__}"


def run_key(label: str, seed: int) -> str:
    """The stable key of the run of ``label`` with ``seed``: ``<label>-seed<seed>``.

    Characters other than letters, digits and ``_.+-`` in ``label`` become ``_``.
    """
    return f"{re.sub(r'[^A-Za-z0-9_.+-]', '_', label)}-seed{int(seed)}"


@dataclass(frozen=True)
class RunSpec:
    """One independent run: ``function(**kwargs)``.

    Attributes
    ----------
    label : str
        The method (or condition) the run belongs to.
    seed : int
    function : callable
        A module-level function (so that worker processes and Ray can import it) named
        by :func:`run_function`, returning a dict; a float ``"cost"`` entry, when present,
        is shown by the progress bar.
    kwargs : mapping
        JSON-able arguments (numbers, strings, lists, numpy arrays): they are stored with
        the run and their digest decides whether a finished run can be reused.
    """

    label: str
    seed: int
    function: Callable[..., dict[str, Any]]
    kwargs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(getattr(self.function, "run_id", None), str):
            raise ValueError(
                f"run {self.key}: {_qualified(self.function)} has no run id; name it with "
                "@run_function('<study>.<name>')"
            )

    @property
    def key(self) -> str:
        """:func:`run_key` of the label and seed."""
        return run_key(self.label, self.seed)

    @property
    def id(self) -> str:
        """The function's stable id (:func:`run_function`)."""
        return str(self.function.run_id)  # type: ignore[attr-defined]

    def description(self) -> dict[str, Any]:
        """The JSON-able identity of the run: its function's id and its arguments."""
        return {"function": self.id, "kwargs": to_jsonable(dict(self.kwargs))}


#: ``stage(finished) -> runs``: the runs of one stage, given the results of the earlier
#: stages by key.
Stage = Callable[[Mapping[str, dict[str, Any]]], Sequence[RunSpec]]


def experiment_folder(name: str, quick: bool) -> str:
    """The folder of the experiment ``name`` under ``out``: ``<name>`` or ``<name>-quick``."""
    return f"{name}-quick" if quick else name


@dataclass(frozen=True)
class Experiment:
    """A named set of independent runs, their summary and their figures.

    Attributes
    ----------
    name : str
        Folder name of the experiment (``<out>/<name>``).
    settings : mapping
        JSON-able settings every run shares (quick or full, budgets, test set, the
        database's checksum, ...); a resumed experiment must have identical settings.
        The number of seeds is not a setting: more seeds extend an experiment.
    stages : sequence of callables
        ``stage(finished) -> list of RunSpec``, in order; most experiments have one.
    summarise : callable
        ``summarise(runs) -> dict``: ``runs`` are the run records (``label``, ``seed``,
        ``key``, ``result``, ...) in stage order, read back from JSON.
    plot : callable, optional
        ``plot(runs, summary, folder, quick) -> list of paths`` of the figures drawn.
    quick : bool
        A small variant: its figures say so (:func:`lfd_agents.core.plotting.save_figure`)
        and it cannot be published.
    """

    name: str
    settings: Mapping[str, Any]
    stages: Sequence[Stage]
    summarise: Callable[[list[dict[str, Any]]], dict[str, Any]]
    plot: Callable[[list[dict[str, Any]], dict[str, Any], Path, bool], list[Path]] | None = None
    quick: bool = False

    @property
    def folder_name(self) -> str:
        """``<name>``, or ``<name>-quick`` for the quick variant (never mixed with the full)."""
        return experiment_folder(self.name, self.quick)

    def __post_init__(self) -> None:
        if not _KEY.match(self.name):
            raise ValueError(f"experiment name must match {_KEY.pattern}, found {self.name!r}")
        if not self.stages:
            raise ValueError(f"experiment {self.name!r} has no stages")


@dataclass
class ExperimentResult:
    """What :func:`run_experiment` returns.

    Attributes
    ----------
    runs : list of dict
        Every run record, in stage order.
    summary : dict
        The experiment's summary (also in ``folder / "summary.json"``).
    folder : pathlib.Path
    figures : list of pathlib.Path
    reused : int
        Runs taken from earlier calls.
    wall_s : float
        Wall time of this call.
    """

    runs: list[dict[str, Any]]
    summary: dict[str, Any]
    folder: Path
    figures: list[Path]
    reused: int
    wall_s: float


def digest(value: Any) -> str:
    """SHA-256 (first 16 hex digits) of the canonical JSON of ``value``."""
    text = json.dumps(to_jsonable(value), sort_keys=True, allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _differences(old: Any, new: Any, prefix: str = "") -> list[str]:
    """Dotted names of the entries in which two JSON values differ."""
    if isinstance(old, dict) and isinstance(new, dict):
        out = []
        for key in sorted(set(old) | set(new)):
            name = f"{prefix}.{key}" if prefix else str(key)
            if key not in old or key not in new:
                out.append(name)
            else:
                out += _differences(old[key], new[key], name)
        return out
    return [] if old == new else [prefix or "(value)"]


_RUN_ROOT: Path | None = None


def run_root() -> Path | None:
    """The ``out`` folder (absolute) of the experiment whose run executes in this process.

    Set by the runner around each run, wherever it executes (this process, a joblib
    worker, a Ray worker started elsewhere), so that a run's arguments name files
    relative to it (e.g. a database, :func:`lfd_agents.experiments.databases.load_database`)
    and do not depend on how ``out`` was written or where the folder lies; None outside
    a run.
    """
    return _RUN_ROOT


def run_path(path: str | os.PathLike[str], root: str | os.PathLike[str] | None = None) -> Path:
    """A path of a run's arguments or result: a relative one is taken from ``root``.

    ``root`` defaults to :func:`run_root` during a run, the current folder outside one.
    Run arguments name files relative to the experiments' ``out`` folder so that they
    do not depend on how ``--out`` was written, where the folder lies, or where a
    worker runs.
    """
    file = Path(path)
    if file.is_absolute():
        return file
    base = root if root is not None else run_root()
    return (Path.cwd() if base is None else Path(base)) / file


def _execute(spec: RunSpec, root: str | None = None) -> dict[str, Any]:
    """Run one spec and wrap its result in a run record (JSON-able).

    ``root``: the absolute ``out`` folder of the experiment, :func:`run_root` during the run.
    """
    global _RUN_ROOT
    previous, _RUN_ROOT = _RUN_ROOT, None if root is None else Path(root)
    try:
        return _record(spec)
    finally:
        _RUN_ROOT = previous


def _record(spec: RunSpec) -> dict[str, Any]:
    start = time.perf_counter()
    result = spec.function(**spec.kwargs)
    if not isinstance(result, Mapping):
        kind = type(result).__name__
        raise TypeError(f"run {spec.key}: {spec.id} returned {kind}, not a dict")
    record = to_jsonable(
        {
            "key": spec.key,
            "label": spec.label,
            "seed": int(spec.seed),
            "digest": digest(spec.description()),
            "run": spec.description(),
            "result": result,
            "wall_s": time.perf_counter() - start,
            "platform": simulation_platform(),
            "code": code_provenance(),
        }
    )
    record["record_digest"] = digest(record)
    return record


#: Entries of every run record (and ``code``, its provenance, in records made since it exists).
RECORD_KEYS = ("key", "label", "seed", "digest", "run", "result", "wall_s", "platform")


def read_run(path: str | Path) -> dict[str, Any]:
    """A run record written by :func:`run_experiment`, checked whole.

    Raises
    ------
    ValueError
        Naming the file, if it is truncated or not JSON, lacks an entry, or its content
        differs from what was written (its ``record_digest``).
    """
    path = Path(path)
    record = _read_json(path)
    if not isinstance(record, dict):
        raise ValueError(f"{path} is not a run record: remove it to run the run again")
    missing = [key for key in (*RECORD_KEYS, "record_digest") if key not in record]
    if missing:
        raise ValueError(
            f"{path} lacks the entries {missing}: it is corrupt; remove it to run the run again"
        )
    content = {key: value for key, value in record.items() if key != "record_digest"}
    if digest(content) != record["record_digest"]:
        raise ValueError(
            f"{path} was changed after it was written (its record digest differs): remove "
            "it to run the run again"
        )
    return record


def _joblib_results(specs: Sequence[RunSpec], n_jobs: int, root: str) -> Iterator[dict[str, Any]]:
    # Worker processes that end with this one (lfd_envs.parallel).
    yield from imap_unordered(_execute, [(spec, root) for spec in specs], n_jobs)


#: Seconds :func:`run_experiment` waits to join a Ray cluster before it gives up.
RAY_CONNECT_TIMEOUT_S = 30.0


def _probe(address: str, timeout: float) -> None:
    """Fail at once, naming ``address``, when nothing listens at a ``HOST:PORT`` address."""
    host, _, port = address.rpartition(":")
    if not host or not port.isdigit():
        return  # "auto", "ray://...": Ray parses and reports these itself
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
    except OSError as error:
        reason = error.strerror or type(error).__name__
        raise RuntimeError(
            f"cannot reach the Ray cluster at {address} ({reason}): start one there with "
            "`ray start --head`, or check --address"
        ) from None


def _connect_ray(ray: Any, address: str, timeout: float) -> None:
    """``ray.init(address=...)`` within ``timeout`` seconds, or a RuntimeError naming it.

    Ray keeps retrying an address where no cluster answers (a port that is open but is
    no Ray head, a firewalled host); the connection runs in a daemon thread so that the
    call returns after ``timeout`` whatever Ray does.
    """
    _probe(address, min(timeout, 5.0))
    outcome: dict[str, BaseException | None] = {}

    def connect() -> None:
        try:
            ray.init(address=address, log_to_driver=False)
            outcome["error"] = None
        except BaseException as error:  # noqa: BLE001 (re-raised in the caller)
            outcome["error"] = error

    thread = threading.Thread(target=connect, name="lfd-ray-connect", daemon=True)
    thread.start()
    thread.join(timeout)
    if "error" not in outcome:
        raise RuntimeError(
            f"no Ray cluster answered at {address} within {timeout:g} s: check --address "
            "(`ray status` on the head node prints it)"
        )
    error = outcome["error"]
    if isinstance(error, (ConnectionError, TimeoutError)):
        first = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise RuntimeError(f"cannot join the Ray cluster at {address}: {first}") from None
    if error is not None:
        raise error


def _ray_results(
    specs: Sequence[RunSpec], n_jobs: int, address: str | None, root: str
) -> Iterator[dict[str, Any]]:
    try:
        import ray  # optional: pip install "lfd-panda[ray]"
    except ImportError as error:
        raise RuntimeError(
            'backend="ray" needs Ray: pip install "lfd-panda[ray]" (or pip install ray)'
        ) from error
    started = not ray.is_initialized()
    if started:
        if address is None:
            # "local": a new instance, even where another cluster runs on this machine.
            ray.init(address="local", num_cpus=n_jobs, include_dashboard=False, log_to_driver=False)
        else:
            _connect_ray(ray, address, RAY_CONNECT_TIMEOUT_S)
    where = "a local Ray instance" if address is None else f"the Ray cluster at {address}"
    try:
        remote = ray.remote(_execute)
        keys = {}
        for spec in specs:
            keys[remote.remote(spec, root)] = spec.key
        pending = list(keys)
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            try:
                yield ray.get(ready[0])
            except ray.exceptions.RayTaskError as error:
                cause = error.cause if error.cause is not None else error
                first = str(cause).strip().splitlines()[0] if str(cause).strip() else ""
                raise RuntimeError(
                    f"run {keys[ready[0]]} failed on {where}: {type(cause).__name__}: {first}"
                ) from None
            except ray.exceptions.RayError as error:
                first = str(error).strip().splitlines()[0] if str(error).strip() else ""
                raise RuntimeError(
                    f"run {keys[ready[0]]} failed on {where} ({type(error).__name__}: "
                    f"{first}); the finished runs are kept: run again with --resume"
                ) from None
    finally:
        if started:
            ray.shutdown()


def _results(
    specs: Sequence[RunSpec], backend: str, n_jobs: int, address: str | None, root: str
) -> Iterator[dict[str, Any]]:
    if backend == "ray":
        return _ray_results(specs, n_jobs, address, root)
    return _joblib_results(specs, n_jobs, root)


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(
            f"cannot read {path} (truncated or not JSON: {error}); remove it to run again"
        ) from None


#: The header of an experiment folder: its name, variant and settings.
HEADER_FILE = "experiment.json"


def read_header(folder: str | Path) -> dict[str, Any]:
    """The header (``name``, ``quick``, ``settings``) of an experiment folder, checked.

    Raises
    ------
    FileNotFoundError
        If the folder has no ``experiment.json``.
    ValueError
        Naming the file, if it is not JSON or not an experiment header.
    """
    path = Path(folder) / HEADER_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{Path(folder)} is not an experiment folder (no {HEADER_FILE})")
    stored = _read_json(path)
    header = stored.get("header") if isinstance(stored, dict) else None
    if (
        not isinstance(header, dict)
        or not isinstance(header.get("name"), str)
        or not isinstance(header.get("quick"), bool)
        or not isinstance(stored.get("digest"), str)
    ):
        raise ValueError(
            f"{path} is not an experiment header (a digest and a header with a name, quick and "
            "settings): remove it or choose another out folder"
        )
    return header


def _check_settings(folder: Path, experiment: Experiment, resume: bool) -> None:
    header_path = folder / HEADER_FILE
    header = {"name": experiment.name, "quick": experiment.quick, "settings": experiment.settings}
    header = to_jsonable(header)
    runs = sorted((folder / "runs").glob("*.json"))
    if header_path.exists():
        old = read_header(folder)
        stored_digest = _read_json(header_path)["digest"]
        if stored_digest != digest(header):
            changed = _differences(old, header)
            raise ValueError(
                f"{folder} holds experiment {old.get('name')!r} with other "
                f"settings (differing: {', '.join(changed) or 'the digest'}): choose another "
                "out folder or remove it"
            )
        if runs and not resume:
            raise ValueError(
                f"{folder} already holds {len(runs)} finished runs of this experiment: pass "
                "resume=True (--resume) to reuse them, or choose another out folder"
            )
    elif runs:
        raise ValueError(f"{folder} has runs but no experiment.json: remove it or choose another")
    write_json(header_path, {"digest": digest(header), "header": header})


#: The lock file of an experiment folder while :func:`run_experiment` works in it.
LOCK_FILE = ".lock"


_HELD: dict[Path, int] = {}


@contextlib.contextmanager
def folder_lock(folder: str | os.PathLike[str]) -> Iterator[Path]:
    """Hold ``folder``'s lock file for the duration, or refuse: one run per folder.

    The lock is an advisory ``fcntl.flock`` on ``<folder>/.lock``, which holds the
    holder's pid, host and start time (for the message). The kernel releases it when
    the holder ends in any way (``kill -9`` included), so a stale lock file is detected
    and taken over without a word; a lock of a live run elsewhere is refused. A process
    holding the lock may take it again (``lfd run`` holds it while it builds the
    experiment's database, then :func:`run_experiment` takes it). On a platform without
    ``fcntl`` (Windows) the folder is not locked.

    Raises
    ------
    RuntimeError
        If another process holds the lock, naming its pid, host and start.
    """
    folder = Path(folder)
    path = folder / LOCK_FILE
    key = folder.resolve()
    if fcntl is None or key in _HELD:  # Windows (pragma: no cover), or held by this process
        _HELD[key] = _HELD.get(key, 0) + 1
        try:
            yield path
        finally:
            _HELD[key] -= 1
            if not _HELD[key]:
                del _HELD[key]
        return
    folder.mkdir(parents=True, exist_ok=True)
    while True:
        descriptor = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
        try:
            fcntl.flock(descriptor, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            text = os.read(descriptor, 4096).decode(errors="replace")
            os.close(descriptor)
            try:
                info = json.loads(text)
                who = f"pid {info['pid']} on {info['host']}, started {info['since']}"
            except (ValueError, KeyError, TypeError):
                who = "another process"
            raise RuntimeError(
                f"{folder} is in use by another run ({who}): wait for it to end or choose "
                "another out folder (two runs into one folder would compute everything twice)"
            ) from None
        try:  # the file we locked must still be the one at `path` (not removed meanwhile)
            same = os.stat(path).st_ino == os.fstat(descriptor).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(descriptor)
    holder = {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "since": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    }
    os.ftruncate(descriptor, 0)
    os.write(descriptor, json.dumps(holder).encode())
    _HELD[key] = 1
    try:
        yield path
    finally:
        del _HELD[key]
        path.unlink(missing_ok=True)
        os.close(descriptor)


class ExperimentInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGINT) during :func:`run_experiment`: the finished runs are kept.

    Attributes
    ----------
    name : str
        The experiment.
    folder : pathlib.Path
        Its folder, holding ``finished`` run files.
    finished : int
        Runs finished (by this call or earlier ones).
    known : int
        Runs of the stages started so far.
    """

    def __init__(self, name: str, folder: Path, finished: int, known: int) -> None:
        self.name, self.folder, self.finished, self.known = name, folder, finished, known
        super().__init__(
            f"{name} interrupted: {finished} of {known} runs finished and kept in {folder}"
        )


def run_experiment(
    experiment: Experiment,
    out: str | Path,
    *,
    backend: str = "joblib",
    n_jobs: int = 1,
    address: str | None = None,
    resume: bool = False,
    reuse_other_code: bool = False,
    progress: bool = True,
    publish: str | Path | None = None,
    overwrite: bool = False,
) -> ExperimentResult:
    """Run every run of ``experiment`` not finished yet, then summarise and plot.

    Parameters
    ----------
    experiment : Experiment
    out : path
        Parent folder; the experiment writes ``<out>/<experiment.folder_name>/``:
        ``experiment.json`` (settings), ``runs/<key>.json`` (one per run),
        ``summary.json`` and the figures.
    backend : {"joblib", "ray"}, default "joblib"
    n_jobs : int, default 1
        Worker processes (joblib) or CPUs of a local Ray instance.
    address : str, optional
        Ray only: the cluster to join (``"auto"`` or ``"HOST:PORT"``); a local instance
        with ``n_jobs`` CPUs by default.
    resume : bool, default False
        Reuse the finished runs in the folder (settings and run arguments must match,
        and the code: see ``reuse_other_code``). Without it an existing folder with
        finished runs is refused.
    reuse_other_code : bool, default False
        Reuse finished runs made by other code too (other sources than this process's);
        by default they are refused, naming the files or the commit that differ.
    progress : bool, default True
        Show a tqdm progress bar (runs done / total, ETA, latest cost).
    publish : path, optional
        Copy ``summary.json`` and the figures there (refused for a quick experiment).
    overwrite : bool, default False
        Remove what the experiment's folder holds first (its runs, settings, summary and
        figures; not the shared databases of ``<out>/databases``) and run everything
        again (``lfd run --overwrite``); excludes ``resume``.

    Returns
    -------
    ExperimentResult
    """
    if overwrite and resume:
        raise ValueError("overwrite and resume exclude each other: overwrite runs everything again")
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, found {backend!r}")
    if int(n_jobs) != n_jobs or n_jobs < 1:
        raise ValueError(f"n_jobs must be a positive integer, found {n_jobs!r}")
    if address is not None and backend != "ray":
        raise ValueError(f"address applies to backend='ray' only, found backend={backend!r}")
    if publish is not None and experiment.quick:
        raise ValueError("a quick experiment cannot be published: run the full one")
    if not str(out).strip():
        raise ValueError("out must name a folder, found an empty path")
    if Path(out).exists() and not Path(out).is_dir():
        raise ValueError(f"out must be a folder, found the file {out}")
    start = time.perf_counter()
    folder = Path(out) / experiment.folder_name
    with folder_lock(folder):
        if overwrite:
            for entry in folder.iterdir():
                if entry.name == LOCK_FILE:
                    continue
                shutil.rmtree(entry) if entry.is_dir() else entry.unlink()
        return _run_locked(
            experiment, folder, backend, int(n_jobs), address, resume, reuse_other_code,
            progress, publish, start,
        )  # fmt: skip


def _run_locked(
    experiment: Experiment,
    folder: Path,
    backend: str,
    n_jobs: int,
    address: str | None,
    resume: bool,
    reuse_other_code: bool,
    progress: bool,
    publish: str | Path | None,
    start: float,
) -> ExperimentResult:
    """:func:`run_experiment` once the folder is checked and locked."""
    _check_settings(folder, experiment, resume)
    root = str(folder.parent.resolve())
    code = code_provenance()
    finished: dict[str, dict[str, Any]] = {}
    order: list[str] = []
    reused = 0
    bar = tqdm(total=0, desc=experiment.name, unit="run", disable=not progress, dynamic_ncols=True)
    try:
        for stage in experiment.stages:
            specs = list(stage({k: finished[k]["result"] for k in order}))
            keys = [spec.key for spec in specs]
            duplicates = sorted({k for k in keys if keys.count(k) > 1} | (set(keys) & set(order)))
            if duplicates:
                raise ValueError(f"experiment {experiment.name!r} repeats run keys {duplicates}")
            todo = []
            for spec in specs:
                path = folder / "runs" / f"{spec.key}.json"
                if path.exists():
                    record = read_run(path)
                    if record.get("digest") != digest(spec.description()):
                        changed = _differences(record.get("run", {}), spec.description())
                        raise ValueError(
                            f"finished run {spec.key} in {path.parent} was made with other "
                            f"arguments (differing: {', '.join(changed) or 'the digest'}): "
                            "remove it to run it again, or choose another out folder"
                        )
                    if not reuse_other_code and not same_code(record.get("code"), code):
                        raise ValueError(
                            f"finished run {spec.key} in {path.parent} was made by other code "
                            f"({code_differences(record.get('code'), code)}): remove it to "
                            "run it again, or pass reuse_other_code=True (--reuse-other-code) "
                            "if the change cannot alter its result"
                        )
                    finished[spec.key] = record
                    reused += 1
                else:
                    todo.append(spec)
            order += keys
            bar.total += len(specs)
            bar.update(len(specs) - len(todo))
            for record in _results(todo, backend, n_jobs, address, root):
                write_json(folder / "runs" / f"{record['key']}.json", record)
                finished[record["key"]] = record
                cost = record["result"].get("cost")
                if isinstance(cost, (int, float)):
                    bar.set_postfix_str(f"{record['key']}: cost {cost:.4g}", refresh=False)
                bar.update(1)
    except KeyboardInterrupt:
        done = len(list((folder / "runs").glob("*.json")))
        raise ExperimentInterrupted(experiment.name, folder, done, int(bar.total)) from None
    finally:
        bar.close()
    runs = [finished[key] for key in order]
    summary = dict(experiment.summarise(runs))
    summary["experiment"] = {
        "name": experiment.name,
        "quick": experiment.quick,
        "settings": to_jsonable(experiment.settings),
        "runs": len(runs),
        "seeds": sorted({r["seed"] for r in runs}),
        "run_wall_s": float(sum(r["wall_s"] for r in runs)),
        "call_wall_s": time.perf_counter() - start,
        "backend": backend,
        "n_jobs": n_jobs,
        "reused_runs": reused,
        "platforms": platforms(runs),
        "code": {k: v for k, v in code.items() if k != "sources"}
        | {"sources": code["sources"]["digest"]},
        "run_codes": summary_of([r.get("code") for r in runs]),
    }
    write_json(folder / "summary.json", summary)
    figures = experiment.plot(runs, summary, folder, experiment.quick) if experiment.plot else []
    if publish is not None:
        target = Path(publish)
        target.mkdir(parents=True, exist_ok=True)
        for path in [folder / "summary.json", *figures]:
            shutil.copyfile(path, target / path.name)
    return ExperimentResult(runs, summary, folder, figures, reused, time.perf_counter() - start)


def platforms(runs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Each distinct ``platform`` of ``runs`` with its number of runs.

    Runs repeat bit for bit only on one MuJoCo build and processor
    (:func:`lfd_envs.physics.simulation_platform`), so an experiment completed by
    ``resume`` on another machine says so here.
    """
    counts: dict[str, int] = {}
    for run in runs:
        key = json.dumps(run.get("platform", "unrecorded"), sort_keys=True)
        counts[key] = counts.get(key, 0) + 1
    return [{"platform": json.loads(key), "runs": n} for key, n in counts.items()]


def load_runs(folder: str | Path) -> list[dict[str, Any]]:
    """The run records of an experiment folder, in key order."""
    paths = sorted((Path(folder) / "runs").glob("*.json"))
    if not paths:
        raise FileNotFoundError(f"no runs in {Path(folder) / 'runs'}")
    return [read_run(path) for path in paths]
