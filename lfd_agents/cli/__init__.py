"""The ``lfd`` command: the main job, the thesis experiments, figures, benchmark, datasets.

    lfd demo [--video]             the main job on a default task (about a minute)
    lfd list                       experiments and environment ids
    lfd info <env-id>              an environment's documentation (spaces, rewards, arguments)
    lfd video <env-id> [--context C ...] [--agent oracle|<history>] [--out FILE]
                                   a video of a demonstration or of a learned movement
    lfd run <experiment> [--quick] [--seeds N] [--jobs N] [--backend joblib|ray]
                         [--address auto|HOST:PORT] [--out DIR] [--resume | --overwrite]
                         [--reuse-other-code] [--publish]
    lfd plot <record>              redraw an experiment folder, or plot a History (or the
                                   demo's folder)
    lfd report [--results DIR]     tables and claims of the learning-curve experiments
    lfd bench [--quick]            environment speed (against panda-gym when installed)
    lfd export-minari --task ID    oracle demonstrations as a Minari dataset

Every output goes under ``--out`` (default ``lfd-output/``, ignored by git); only
``lfd run ... --publish`` writes the small summary and figures of a full experiment into
``docs/results/<experiment>/``. ``lfd <command> --help`` documents each command.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NoReturn

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lfd_agents.cli.report import report  # noqa: E402
from lfd_agents.core.history import History  # noqa: E402
from lfd_agents.core.plotting import cost_label, plot_histories, save_figure  # noqa: E402
from lfd_agents.core.sweep import (  # noqa: E402
    ExperimentInterrupted,
    experiment_folder,
    folder_lock,
    load_runs,
    read_header,
    run_experiment,
)
from lfd_agents.experiments.demo import demo  # noqa: E402
from lfd_agents.experiments.registry import build, experiments  # noqa: E402
from lfd_envs.benchmark import main as benchmark  # noqa: E402
from lfd_envs.minari_export import export_minari  # noqa: E402
from lfd_envs.registration import describe, task_bundles  # noqa: E402
from lfd_envs.video import record, write_video  # noqa: E402

DEFAULT_OUT = "lfd-output"
PUBLISHED = Path("docs") / "results"


def _demo(args: argparse.Namespace) -> dict[str, Any]:
    out = Path(args.out) / "demo"
    print(
        "Active imitation on lfd/PandaThrowing-v1: the scripted oracle demonstrates 2 random "
        f"goals, then the learner requests {args.requests} goals where it is least sure; after "
        "each request its movements are executed at the test goals.",
        flush=True,
    )
    result = demo(out, n_requests=args.requests, seed=args.seed, quick=args.quick, video=args.video)
    for n, cost in zip(result["n_demonstrations"], result["costs"], strict=True):
        print(f"  {n:2d} demonstrations: mean distance of the can to the goal {cost:.3f} m")
    for goal in result["requested"]:
        print(f"  requested goal ({goal[0]:.2f}, {goal[1]:.2f}) m")
    print(f"wrote {', '.join(result['paths'])} in {result['wall_s']:.0f} s")
    return result


def _list(args: argparse.Namespace) -> dict[str, Any]:
    known = experiments()
    print("experiments (lfd run <name> [--quick]):")
    for info in known.values():
        seeds = f"{info.seeds} seeds" if info.seeds else "one run"
        print(f"  {info.name:18s} ch. {info.chapter:3s} {info.description} [{seeds}]")
    bundles = task_bundles()
    print("tasks and environments (gym.make(id)):")
    for name, bundle in bundles.items():
        print(f"  {bundle.env_id:24s} {name:10s} {bundle.description}")
    ids = [bundle.env_id for bundle in bundles.values()]
    return {"experiments": list(known), "environments": ids, "tasks": list(bundles)}


def _run(args: argparse.Namespace) -> dict[str, Any]:
    if args.publish and args.quick:
        raise ValueError("--publish needs the full experiment: leave out --quick")
    if args.experiment not in experiments():
        build(args.experiment)  # raises, naming the known experiments
    # Locked before the build, which may build the experiment's database.
    with folder_lock(Path(args.out) / experiment_folder(args.experiment, args.quick)):
        experiment = build(
            args.experiment, quick=args.quick, seeds=args.seeds, out=args.out, n_jobs=args.jobs
        )
        publish = PUBLISHED / experiment.name if args.publish else None
        result = run_experiment(
            experiment,
            args.out,
            backend=args.backend,
            n_jobs=args.jobs,
            address=args.address,
            resume=args.resume,
            reuse_other_code=args.reuse_other_code,
            progress=not args.no_progress,
            publish=publish,
            overwrite=args.overwrite,
        )
    print(
        f"{experiment.name}: {len(result.runs)} runs ({result.reused} reused) in "
        f"{result.wall_s:.0f} s on {args.backend} with {args.jobs} workers"
    )
    for claim in result.summary.get("claims", []):
        if "p_holm" in claim:
            print(f"  claim {claim['claim']}: p Holm = {claim['p_holm']:.4f} -> {claim['verdict']}")
        else:
            print(f"  claim {claim['claim']}: {claim.get('verdict', 'untested')}")
    print(f"wrote {result.folder / 'summary.json'}")
    for path in result.figures:
        print(f"wrote {path}")
    if publish is not None:
        print(f"published the summary and figures to {publish}")
    return {"summary": result.summary, "folder": str(result.folder), "wall_s": result.wall_s}


def _info(args: argparse.Namespace) -> dict[str, Any]:
    text = describe(args.env_id)
    print(text)
    return {"text": text}


def _video(args: argparse.Namespace) -> dict[str, Any]:
    env = gym.make(args.env_id)
    if args.agent == "oracle":
        movement, context = None, args.context
        what = "the oracle's demonstration"
    else:
        history = History.load(args.agent)
        recorded_on = history.metadata.get("env")
        if recorded_on not in (None, args.env_id):
            raise ValueError(f"{args.agent} was recorded on {recorded_on}, not on {args.env_id}")
        if not -len(history.results) <= args.index < len(history.results):
            raise ValueError(
                f"--index must be in [{-len(history.results)}, {len(history.results) - 1}] "
                f"(the history's {len(history.results)} results), found {args.index}"
            )
        chosen = history.results[args.index]
        if args.context is not None:
            raise ValueError("--context applies to --agent oracle: a history's result has its own")
        movement, context = chosen.trajectory.movement(), chosen.context
        what = f"result {args.index} ({chosen.modality.name.lower()}) of {args.agent}, replayed"
    seen = record(env, movement, context, seed=args.seed, camera=args.camera, every=args.every)
    path = write_video(seen.frames, args.out, seen.fps)
    env.close()
    print(
        f"{args.env_id}: {what} at context {np.round(seen.rollout.context, 3).tolist()}, task "
        f"cost {seen.rollout.task_cost:.4g}; {len(seen.frames)} frames at {seen.fps:g} fps "
        f"-> {path} ({path.stat().st_size / 1e6:.2f} MB)"
    )
    return {"path": str(path), "frames": len(seen.frames), "task_cost": seen.rollout.task_cost}


def _read_summary(folder: Path) -> dict[str, Any]:
    path = folder / "summary.json"
    try:
        summary = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(
            f"cannot read {path} ({error}): run the experiment again with --resume to write it"
        ) from None
    if not isinstance(summary, dict):
        raise ValueError(f"{path} is not an experiment summary: run again with --resume")
    return summary


def _run_record(path: Path) -> bool:
    """Whether ``path`` is a run record of an experiment (``runs/<key>.json``)."""
    if path.suffix != ".json" or not path.is_file():
        return False
    try:
        content = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError):
        return False
    return isinstance(content, dict) and "record_digest" in content


def _plot(args: argparse.Namespace) -> dict[str, Any]:
    record = Path(args.record)
    if record.is_dir() and (record / "history.json").exists():  # the demo's folder
        record = record / "history.json"
    if record.is_dir() and not (record / "experiment.json").exists():
        raise FileNotFoundError(
            f"{record} is not an experiment folder (no experiment.json) nor a demo's (no "
            "history.json): name <out>/<experiment>, <out>/demo or a History file"
        )
    if (record / "experiment.json").exists():
        header = read_header(record)
        experiment = build(header["name"], quick=header["quick"], out=record.parent)
        runs = load_runs(record)
        summary = _read_summary(record)
        if experiment.plot is None:
            raise ValueError(f"the experiment {header['name']!r} draws no figures")
        paths = experiment.plot(runs, summary, record, header["quick"])
    elif _run_record(record):
        folder = record.parent.parent
        raise ValueError(
            f"{record} is one run of an experiment, not a History: plot the experiment's "
            f"folder, lfd plot {folder}"
        )
    else:
        history = History.load(record)
        fig, ax = plt.subplots(figsize=(7, 4.2))
        meta = history.metadata
        unit = _cost_unit(str(meta.get("env", "")))
        plot_histories(
            {meta.get("agent", "run"): [history]}, ax, log_x=False,
            ylabel=cost_label(unit, "mean task cost at the test contexts"),
        )  # fmt: skip
        ax.set_title(f"{meta.get('agent', 'an agent')} on {meta.get('env', 'its env')}", fontsize=9)
        stem = record.with_suffix("") if record.suffix in (".json", ".npz") else record
        paths = [save_figure(fig, stem.with_name(stem.name + "_curve.png"), quick=False)]
    for path in paths:
        print(f"wrote {path}")
    return {"paths": [str(p) for p in paths]}


def _cost_unit(env_id: str) -> str:
    """The task cost's unit of a registered env id ("" when it is not one)."""
    for bundle in task_bundles().values():
        if bundle.env_id == env_id:
            return bundle.cost_unit
    return ""


def _report(args: argparse.Namespace) -> dict[str, Any]:
    result = report(args.results, args.out)
    print(result["text"])
    print(f"wrote {result['path']}")
    return result


def _export(args: argparse.Namespace) -> dict[str, Any]:
    try:
        gym.spec(args.task)
    except gym.error.Error as error:
        known = ", ".join(bundle.env_id for bundle in task_bundles().values())
        raise ValueError(f"--task {args.task!r}: {error} (known: {known})") from None
    path = Path(args.out) / "minari"
    dataset = export_minari(
        args.task,
        n_episodes=args.episodes,
        dataset_id=args.dataset_id,
        seed=args.seed,
        path=path,
        overwrite=args.overwrite,
    )
    size = sum(f.stat().st_size for f in path.rglob("*") if f.is_file())
    print(
        f"{dataset.spec.dataset_id}: {dataset.total_episodes} episodes, {dataset.total_steps} "
        f"steps, in {path} ({size / 1e6:.2f} MB); load it with "
        f"MINARI_DATASETS_PATH={path} and minari.load_dataset({dataset.spec.dataset_id!r})"
    )
    return {
        "dataset_id": dataset.spec.dataset_id,
        "episodes": dataset.total_episodes,
        "steps": dataset.total_steps,
        "bytes": size,
    }


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line, ``lfd: error: ...``, as every failure."""

    def error(self, message: str) -> NoReturn:
        """Print ``lfd: error: <message> (see <prog> --help)`` and exit with status 2."""
        self.exit(2, f"lfd: error: {message} (see `{self.prog} --help`)\n")


def _folder(text: str) -> str:
    """An output folder argument: not empty, not a file."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a folder, found an empty path")
    if Path(text).exists() and not Path(text).is_dir():
        raise argparse.ArgumentTypeError(f"must name a folder, found the file {text}")
    return text


def _positive(text: str) -> int:
    """A positive integer argument."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive integer, found {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, found {value}")
    return value


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``lfd`` and its commands."""
    top = _Parser(
        prog="lfd",
        description=__doc__.strip().splitlines()[0] if __doc__ else None,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="Run `lfd <command> --help` for a command's options.",
    )
    commands = top.add_subparsers(dest="command", required=True, metavar="command")
    defaults = argparse.ArgumentDefaultsHelpFormatter

    demo = commands.add_parser(
        "demo",
        help="the main job: the oracle teaches, an active learner asks",
        formatter_class=defaults,
    )
    demo.add_argument(
        "--out", type=_folder, default=DEFAULT_OUT, help="output folder (writes <out>/demo)"
    )
    demo.add_argument(
        "--requests", type=_positive, default=5, help="demonstrations the learner requests"
    )
    demo.add_argument("--seed", type=int, default=0, help="seed of everything")
    demo.add_argument(
        "--quick", action="store_true", help="a 3 x 3 test grid, cheaper search (tests)"
    )
    demo.add_argument(
        "--video", action="store_true",
        help="also record learned_throw.mp4 (the video extra; MUJOCO_GL=egl headless)",
    )  # fmt: skip
    demo.set_defaults(handler=_demo)

    listing = commands.add_parser("list", help="experiments and environment ids")
    listing.set_defaults(handler=_list)

    info = commands.add_parser("info", help="an environment's documentation")
    info.add_argument("env_id", help="e.g. lfd/PandaPouring1D-v1 (`lfd list` names them)")
    info.set_defaults(handler=_info)

    video = commands.add_parser(
        "video",
        help="a video of a demonstration or a learned movement (the video extra)",
        formatter_class=defaults,
    )
    video.add_argument("env_id", help="e.g. lfd/PandaThrowing-v1")
    video.add_argument(
        "--context", type=float, nargs="+", default=None,
        help="the context (oracle only; the centre of the context box by default)",
    )  # fmt: skip
    video.add_argument(
        "--agent", default="oracle",
        help="oracle, or a saved History (e.g. lfd-output/demo/history.json) whose result "
        "--index is replayed",
    )  # fmt: skip
    video.add_argument("--index", type=int, default=-1, help="the History's result (last: -1)")
    video.add_argument("--camera", default=None, help="task (default), side, top or front")
    video.add_argument("--every", type=_positive, default=1, help="control periods per frame")
    video.add_argument("--seed", type=int, default=0, help="the reset's and the oracle's seed")
    video.add_argument("--out", default="lfd-output/video.mp4", help="an .mp4 or a .gif")
    video.set_defaults(handler=_video)

    run = commands.add_parser(
        "run", help="run a thesis experiment (`lfd list` names them)", formatter_class=defaults
    )
    run.add_argument("experiment", help="its name, e.g. pouring-2d or fig-5.4")
    run.add_argument(
        "--quick", action="store_true", help="the small variant (minutes, tested in CI)"
    )
    run.add_argument(
        "--seeds", type=_positive, default=None, help="number of seeds (default: the thesis's)"
    )
    run.add_argument("--jobs", type=_positive, default=1, help="worker processes (or Ray CPUs)")
    run.add_argument("--backend", choices=("joblib", "ray"), default="joblib")
    run.add_argument("--address", default=None, help="Ray cluster: auto or HOST:PORT")
    run.add_argument("--out", type=_folder, default=DEFAULT_OUT, help="output folder")
    run.add_argument("--resume", action="store_true", help="reuse the finished runs in --out")
    run.add_argument(
        "--overwrite", action="store_true",
        help="remove the experiment's folder in --out first and run everything again",
    )  # fmt: skip
    run.add_argument(
        "--reuse-other-code",
        action="store_true",
        help="with --resume: reuse finished runs made by other code (a change known not to "
        "alter results); they are refused by default, naming the files that differ",
    )
    run.add_argument(
        "--publish", action="store_true", help=f"copy the summary and figures to {PUBLISHED}/<name>"
    )
    run.add_argument("--no-progress", action="store_true", help="no progress bar")
    run.set_defaults(handler=_run)

    plot = commands.add_parser("plot", help="redraw an experiment folder or plot a History")
    plot.add_argument("record", help="an experiment folder (<out>/<name>) or a History file")
    plot.set_defaults(handler=_plot)

    reporting = commands.add_parser(
        "report",
        help="tables and claims of the learning-curve experiments",
        formatter_class=defaults,
    )
    reporting.add_argument(
        "--results", default=DEFAULT_OUT, help="folder of the experiments (or docs/results)"
    )
    reporting.add_argument(
        "--out", type=_folder, default=DEFAULT_OUT, help="writes <out>/results_report.md"
    )
    reporting.set_defaults(handler=_report)

    # Parsed by lfd_envs.benchmark itself (see main); listed here for the help.
    commands.add_parser("bench", help="environment speed (`lfd bench --help`)", add_help=False)

    export = commands.add_parser(
        "export-minari", help="oracle demonstrations as a Minari dataset", formatter_class=defaults
    )
    export.add_argument("--task", required=True, help="env id, e.g. lfd/PandaThrowing-v1")
    export.add_argument("--episodes", type=_positive, default=10)
    export.add_argument("--dataset-id", default=None, help="default lfd/<EnvName>/oracle-v<N>")
    export.add_argument("--seed", type=int, default=0)
    export.add_argument("--out", type=_folder, default=DEFAULT_OUT, help="writes <out>/minari")
    export.add_argument("--overwrite", action="store_true", help="replace a dataset of the same id")
    export.set_defaults(handler=_export)
    return top


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run ``lfd`` with ``argv`` (``sys.argv[1:]`` by default); returns what the command made."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    if arguments[:1] == ["bench"]:  # its own parser (lfd_envs.benchmark), options and all
        return benchmark(arguments[1:], parser_class=_Parser)
    args = parser().parse_args(arguments)
    result: dict[str, Any] = args.handler(args)
    return result


#: What the console script reports as one line (anything else is a bug: a traceback).
EXPECTED_ERRORS = (ValueError, TypeError, RuntimeError, OSError, gym.error.Error)


def _one_line(error: BaseException) -> str:
    """The error's message on one line; an OSError names its file."""
    if isinstance(error, OSError) and error.filename is not None and error.strerror:
        return f"{error.strerror}: {error.filename}"
    text = " ".join(str(error).split())
    return text or type(error).__name__


def _resume_command(argv: Sequence[str]) -> str:
    """The ``lfd`` command line of ``argv`` with ``--resume``."""
    arguments = list(argv)
    if "--resume" not in arguments:
        arguments.append("--resume")
    return "lfd " + shlex.join(arguments)


def entry_point() -> None:
    """The console script: every failure is one line and exit status 2, not a traceback.

    Ctrl-C during ``lfd run`` says how many runs finished (they are kept) and the
    command that continues (``--resume``), with exit status 130.
    """
    try:
        main()
    except ExperimentInterrupted as interrupted:
        print(
            f"lfd: interrupted: {interrupted}; continue with: {_resume_command(sys.argv[1:])}",
            file=sys.stderr,
        )
        raise SystemExit(130) from None
    except KeyboardInterrupt:
        print("lfd: interrupted", file=sys.stderr)
        raise SystemExit(130) from None
    except EXPECTED_ERRORS as error:
        print(f"lfd: error: {_one_line(error)}", file=sys.stderr)
        raise SystemExit(2) from None
