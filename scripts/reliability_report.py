"""The operator's checks of the cluster path, kills, refusals and files, as one table.

Runs each scenario through the ``lfd`` command (``python -m lfd_agents``) of the code in
``--code`` (a checkout's root: this one by default; another version of the code, e.g. a
``git worktree`` of an older commit, gives its "before" column) and records what happened:
the exit status, the seconds it took, the last line it printed on stderr and whether it
was one ``lfd: error:`` line, the processes left behind, the files' modes. Writes
``<out>/reliability.json`` and ``<out>/reliability.md``; with ``--before OLD.json`` the
table puts that earlier record beside this one.

Scenarios (``--quick`` leaves out the slow ones: the Ray cluster, the database build that
is killed, two runs at once, Ctrl-C):

* ``ray-cluster``: ``ray start --head`` in one folder, ``lfd run throwing-database --quick
  --backend ray --address 127.0.0.1:PORT --out rel`` from another (token authentication
  off for this local head);
* ``wrong-address``: ``--address 127.0.0.1:<a closed port>`` (capped at 90 s);
* ``resume-spelt``: a run with ``--out rel``, then ``--out <absolute path> --resume``;
* ``kill-9-build``: ``kill -9`` of ``lfd run throwing-database --jobs 2`` while it builds
  the full database; the workers alive 5 s later;
* ``umask``: the mode of the files of ``resume-spelt`` under umask 022;
* ``two-runs``: a second ``lfd run fig-5.4 --quick`` into the folder of a running one;
* ``ctrl-c``: SIGINT to ``lfd run fig-5.4 --quick --jobs 2`` after 8 s;
* ``cli-*``: ``--out`` naming a file, ``--out ''``, ``--jobs 0`` (and whether the database
  was built first), ``experiment.json`` holding ``[]``, a truncated database, an unknown
  ``export-minari --task``.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

try:
    from scripts._common import output_dir, script_parser, write_json
except ModuleNotFoundError:  # run as a file: python scripts/reliability_report.py
    from _common import output_dir, script_parser, write_json  # type: ignore[no-redef]

ROOT = Path(__file__).resolve().parents[1]
#: Scenarios left out by ``--quick``.
SLOW = ("ray-cluster", "kill-9-build", "two-runs", "ctrl-c")


class Lfd:
    """The ``lfd`` command of the code in ``code``, run in a folder of its own."""

    def __init__(self, code: Path, work: Path) -> None:
        self.code, self.work = code, work
        self.env = {
            **os.environ,
            "PYTHONPATH": str(code),
            "RAY_AUTH_MODE": "disabled",
            "MPLBACKEND": "Agg",
        }

    def command(self, *args: str) -> list[str]:
        """The command line of ``lfd args``."""
        return [sys.executable, "-m", "lfd_agents", *args]

    def run(self, *args: str, cwd: Path | None = None, timeout: float = 600) -> dict[str, Any]:
        """Run ``lfd args`` to its end (or ``timeout``): status, seconds, stderr's last line."""
        start = time.monotonic()
        try:
            done = subprocess.run(
                self.command(*args, "--no-progress") if args[0] == "run" else self.command(*args),
                cwd=cwd or self.work, env=self.env, capture_output=True, text=True,
                timeout=timeout, preexec_fn=lambda: os.umask(0o022),
            )  # fmt: skip
        except subprocess.TimeoutExpired as expired:
            err = expired.stderr.decode() if isinstance(expired.stderr, bytes) else ""
            return {"status": None, "seconds": timeout, **_stderr(err), "timed_out": True}
        return {
            "status": done.returncode,
            "seconds": time.monotonic() - start,
            **_stderr(done.stderr),
        }

    def start(self, *args: str, cwd: Path | None = None) -> subprocess.Popen[str]:
        """Start ``lfd args`` (umask 022, Ctrl-C as in a terminal); stderr piped."""

        def child() -> None:
            os.umask(0o022)
            signal.signal(signal.SIGINT, signal.SIG_DFL)  # a terminal's Ctrl-C

        arguments = [*args, "--no-progress"] if args[0] == "run" else list(args)
        return subprocess.Popen(
            self.command(*arguments), cwd=cwd or self.work, env=self.env, stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE, text=True, preexec_fn=child,
        )  # fmt: skip


def _stderr(text: str) -> dict[str, Any]:
    """The last line of ``text`` and whether the whole of it is one ``lfd: error:`` line."""
    lines = [line for line in text.splitlines() if line.strip()]
    meaningful = [line for line in lines if not line.startswith(("building ", "20"))]
    return {
        "last_line": (lines[-1] if lines else "")[:300],
        "one_line": len(meaningful) == 1 and meaningful[0].startswith("lfd: "),
        "traceback": "Traceback" in text,
    }


def _descendants(pid: int) -> list[int]:
    direct = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            if int(stat.read_text().rsplit(")", 1)[1].split()[1]) == pid:
                direct.append(int(stat.parent.name))
        except (OSError, IndexError, ValueError):
            continue
    return direct + [g for c in direct for g in _descendants(c)]


def _alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


def ray_cluster(lfd: Lfd) -> dict[str, Any]:
    head_folder, driver = lfd.work / "head", lfd.work / "driver"
    head_folder.mkdir()
    driver.mkdir()
    port = _free_port()
    ray = str(Path(sys.executable).with_name("ray"))
    with tempfile.TemporaryDirectory(prefix="lfdray", dir="/tmp") as temp:
        head = subprocess.Popen(
            [ray, "start", "--head", "--port", str(port), "--num-cpus", "2", "--block",
             "--disable-usage-stats", "--include-dashboard=false", "--temp-dir", temp],
            cwd=head_folder, env=lfd.env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        try:
            deadline = time.monotonic() + 60
            while time.monotonic() < deadline:
                try:
                    socket.create_connection(("127.0.0.1", port), timeout=1).close()
                    break
                except OSError:
                    time.sleep(0.5)
            return lfd.run(
                "run", "throwing-database", "--quick", "--backend", "ray", "--address",
                f"127.0.0.1:{port}", "--out", "rel", cwd=driver, timeout=300,
            )  # fmt: skip
        finally:
            head.terminate()
            head.wait(timeout=60)


def wrong_address(lfd: Lfd) -> dict[str, Any]:
    address = f"127.0.0.1:{_free_port()}"
    return lfd.run(
        "run", "throwing-database", "--quick", "--backend", "ray", "--address", address,
        "--out", "wrong", timeout=90,
    )  # fmt: skip


def resume_spelt(lfd: Lfd) -> dict[str, Any]:
    first = lfd.run("run", "throwing-database", "--quick", "--out", "spelt")
    absolute = str((lfd.work / "spelt").resolve())
    again = lfd.run("run", "throwing-database", "--quick", "--out", absolute, "--resume")
    return {**again, "first_status": first["status"]}


def umask(lfd: Lfd) -> dict[str, Any]:
    folder = lfd.work / "spelt"
    files = sorted(p for p in folder.rglob("*") if p.is_file() and p.name != ".lock")
    modes = sorted({oct(p.stat().st_mode & 0o777) for p in files})
    return {"files": len(files), "modes": modes, "one_line": None}


def kill_9_build(lfd: Lfd) -> dict[str, Any]:
    process = lfd.start("run", "throwing-database", "--jobs", "2", "--out", "killed")
    deadline = time.monotonic() + 120
    workers: list[int] = []
    while len(workers) < 2 and time.monotonic() < deadline and process.poll() is None:
        time.sleep(0.2)
        workers = _descendants(process.pid)
    time.sleep(3.0)
    workers = _descendants(process.pid)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    time.sleep(5.0)
    left = [pid for pid in workers if _alive(pid)]
    for pid in left:  # do not leave them to the machine
        os.kill(pid, signal.SIGKILL)
    return {"workers": len(workers), "alive_after_5_s": len(left), "one_line": None}


def two_runs(lfd: Lfd) -> dict[str, Any]:
    first = lfd.start("run", "fig-5.4", "--quick", "--out", "shared")
    time.sleep(8.0)  # the first one builds its database and starts its runs
    second = lfd.run("run", "fig-5.4", "--quick", "--out", "shared", "--resume")
    first.wait(timeout=600)
    return {**second, "first_status": first.returncode}


def ctrl_c(lfd: Lfd) -> dict[str, Any]:
    process = lfd.start("run", "fig-5.4", "--quick", "--jobs", "2", "--out", "interrupted")
    time.sleep(8.0)
    workers = _descendants(process.pid)
    process.send_signal(signal.SIGINT)
    start = time.monotonic()
    try:
        _, err = process.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        process.kill()
        _, err = process.communicate()
    seconds = time.monotonic() - start
    time.sleep(3.0)
    left = [pid for pid in workers if _alive(pid)]
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    return {
        "status": process.returncode, "seconds": seconds, **_stderr(err),
        "workers_alive_after_3_s": len(left),
    }  # fmt: skip


def _cli(prepare: Callable[[Path], list[str]]) -> Callable[[Lfd], dict[str, Any]]:
    def scenario(lfd: Lfd) -> dict[str, Any]:
        return lfd.run(*prepare(lfd.work), timeout=300)

    return scenario


def _out_is_file(work: Path) -> list[str]:
    (work / "a-file").write_text("x")
    return ["run", "fig-3.3", "--quick", "--out", "a-file"]


def _header_list(work: Path) -> list[str]:
    (work / "listed" / "fig-3.3-quick").mkdir(parents=True)
    (work / "listed" / "fig-3.3-quick" / "experiment.json").write_text("[]")
    return ["plot", "listed/fig-3.3-quick"]


def _truncated(work: Path) -> list[str]:
    databases = work / "truncated" / "databases"
    databases.mkdir(parents=True)
    for name in ("throwing-v4_quick.npz", "throwing-v3_quick.npz", "throwing-v2_quick.npz"):
        (databases / name).write_bytes(b"PK\x03\x04" + bytes(40))
    return ["run", "throwing-database", "--quick", "--out", "truncated"]


def jobs_0(lfd: Lfd) -> dict[str, Any]:
    outcome = lfd.run("run", "fig-5.4", "--quick", "--jobs", "0", "--out", "jobs0")
    return {**outcome, "database_built_first": (lfd.work / "jobs0" / "databases").exists()}


def empty_out(lfd: Lfd) -> dict[str, Any]:
    folder = lfd.work / "empty-out"
    folder.mkdir()
    outcome = lfd.run("run", "fig-3.3", "--quick", "--out", "", cwd=folder)
    return {**outcome, "wrote_into_cwd": any(folder.iterdir())}


SCENARIOS: dict[str, Callable[[Lfd], dict[str, Any]]] = {
    "ray-cluster": ray_cluster,
    "wrong-address": wrong_address,
    "resume-spelt": resume_spelt,
    "umask": umask,
    "kill-9-build": kill_9_build,
    "two-runs": two_runs,
    "ctrl-c": ctrl_c,
    "cli-out-is-a-file": _cli(_out_is_file),
    "cli-empty-out": empty_out,
    "cli-jobs-0": jobs_0,
    "cli-header-list": _cli(_header_list),
    "cli-truncated-database": _cli(_truncated),
    "cli-unknown-task": _cli(lambda work: ["export-minari", "--task", "lfd/Nope-v0"]),
}


def _cell(outcome: dict[str, Any] | None) -> str:
    if outcome is None:
        return "(not run)"
    shown = {k: v for k, v in outcome.items() if k not in ("last_line",)}
    if isinstance(shown.get("seconds"), float):
        shown["seconds"] = round(shown["seconds"], 1)
    text = ", ".join(f"{k} {v}" for k, v in shown.items() if v is not None)
    line = outcome.get("last_line")
    return (text + (f"; stderr: `{line}`" if line else "")).replace("|", "/")


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output/reliability", jobs=None, seed=None)
    parser.add_argument("--code", default=str(ROOT), help="root of the checkout to check")
    parser.add_argument("--before", default=None, help="an earlier reliability.json")
    parser.add_argument("--only", nargs="+", default=None, choices=list(SCENARIOS))
    args = parser.parse_args(argv)
    out = output_dir(args.out)
    names = args.only or [n for n in SCENARIOS if not (args.quick and n in SLOW)]
    if "umask" in names and "resume-spelt" not in names:
        names.insert(names.index("umask"), "resume-spelt")
    work = Path(tempfile.mkdtemp(prefix="lfd-reliability-"))
    lfd = Lfd(Path(args.code).resolve(), work)
    outcomes: dict[str, Any] = {}
    try:
        for name in names:
            outcomes[name] = SCENARIOS[name](lfd)
            print(f"{name}: {_cell(outcomes[name])}", flush=True)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    before = json.loads(Path(args.before).read_text())["outcomes"] if args.before else {}
    rows = ["| scenario | before | after |", "|---|---|---|"] if before else [
        "| scenario | outcome |", "|---|---|"
    ]  # fmt: skip
    for name in names:
        cells = [_cell(before.get(name)), _cell(outcomes[name])] if before else [
            _cell(outcomes[name])
        ]  # fmt: skip
        rows.append(f"| {name} | " + " | ".join(cells) + " |")
    (out / "reliability.md").write_text("\n".join(rows) + "\n")
    print(f"wrote {out / 'reliability.md'}")
    payload = {"code": str(lfd.code), "outcomes": outcomes}
    return write_json(out / "reliability.json", payload)


if __name__ == "__main__":
    main()
