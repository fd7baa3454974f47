"""The ``lfd`` command: the main job, the thesis experiments, figures, benchmark, datasets.

    lfd demo                       the main job on a default task (about a minute)
    lfd list                       experiments and environment ids
    lfd run <experiment> [--quick] [--seeds N] [--jobs N] [--backend joblib|ray]
                         [--address auto|HOST:PORT] [--out DIR] [--resume]
                         [--reuse-other-code] [--publish]
    lfd plot <record>              redraw an experiment folder, or plot a History file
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
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

from lfd_agents.cli.report import report  # noqa: E402
from lfd_agents.core.history import History  # noqa: E402
from lfd_agents.core.plotting import plot_histories, save_figure  # noqa: E402
from lfd_agents.core.sweep import load_runs, run_experiment  # noqa: E402
from lfd_agents.experiments.demo import demo  # noqa: E402
from lfd_agents.experiments.registry import build, experiments  # noqa: E402
from lfd_envs.benchmark import main as benchmark  # noqa: E402
from lfd_envs.minari_export import export_minari  # noqa: E402
from lfd_envs.registration import task_bundles  # noqa: E402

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
    result = demo(out, n_requests=args.requests, seed=args.seed, quick=args.quick)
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
        raise SystemExit("--publish needs the full experiment: leave out --quick")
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
    )
    print(
        f"{experiment.name}: {len(result.runs)} runs ({result.reused} reused) in "
        f"{result.wall_s:.0f} s on {args.backend} with {args.jobs} workers"
    )
    for claim in result.summary.get("claims", []):
        holds = claim.get("holds", claim.get("significant"))
        print(f"  claim {claim['claim']}: p = {claim['p_value']:.4f} -> {holds}")
    print(f"wrote {result.folder / 'summary.json'}")
    for path in result.figures:
        print(f"wrote {path}")
    if publish is not None:
        print(f"published the summary and figures to {publish}")
    return {"summary": result.summary, "folder": str(result.folder), "wall_s": result.wall_s}


def _plot(args: argparse.Namespace) -> dict[str, Any]:
    record = Path(args.record)
    if (record / "experiment.json").exists():
        header = json.loads((record / "experiment.json").read_text())["header"]
        experiment = build(header["name"], quick=header["quick"], out=record.parent)
        runs = load_runs(record)
        summary = json.loads((record / "summary.json").read_text())
        assert experiment.plot is not None
        paths = experiment.plot(runs, summary, record, header["quick"])
    else:
        history = History.load(record)
        fig, ax = plt.subplots(figsize=(7, 4.2))
        plot_histories({history.metadata.get("agent", "run"): [history]}, ax, log_x=False)
        ax.set_title(repr(history), fontsize=7)
        stem = record.with_suffix("") if record.suffix in (".json", ".npz") else record
        paths = [save_figure(fig, stem.with_name(stem.name + "_curve.png"), quick=False)]
    for path in paths:
        print(f"wrote {path}")
    return {"paths": [str(p) for p in paths]}


def _report(args: argparse.Namespace) -> dict[str, Any]:
    result = report(args.results, args.out)
    print(result["text"])
    print(f"wrote {result['path']}")
    return result


def _export(args: argparse.Namespace) -> dict[str, Any]:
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


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``lfd`` and its commands."""
    top = argparse.ArgumentParser(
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
    demo.add_argument("--out", default=DEFAULT_OUT, help="output folder (writes <out>/demo)")
    demo.add_argument("--requests", type=int, default=5, help="demonstrations the learner requests")
    demo.add_argument("--seed", type=int, default=0, help="seed of everything")
    demo.add_argument(
        "--quick", action="store_true", help="a 3 x 3 test grid, cheaper search (tests)"
    )
    demo.set_defaults(handler=_demo)

    listing = commands.add_parser("list", help="experiments and environment ids")
    listing.set_defaults(handler=_list)

    run = commands.add_parser(
        "run", help="run a thesis experiment (`lfd list` names them)", formatter_class=defaults
    )
    run.add_argument("experiment", help="its name, e.g. pouring-2d or fig-5.4")
    run.add_argument(
        "--quick", action="store_true", help="the small variant (minutes, tested in CI)"
    )
    run.add_argument(
        "--seeds", type=int, default=None, help="number of seeds (default: the thesis's)"
    )
    run.add_argument("--jobs", type=int, default=1, help="worker processes (or Ray CPUs)")
    run.add_argument("--backend", choices=("joblib", "ray"), default="joblib")
    run.add_argument("--address", default=None, help="Ray cluster: auto or HOST:PORT")
    run.add_argument("--out", default=DEFAULT_OUT, help="output folder")
    run.add_argument("--resume", action="store_true", help="reuse the finished runs in --out")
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
    reporting.add_argument("--out", default=DEFAULT_OUT, help="writes <out>/results_report.md")
    reporting.set_defaults(handler=_report)

    # Parsed by lfd_envs.benchmark itself (see main); listed here for the help.
    commands.add_parser("bench", help="environment speed (`lfd bench --help`)", add_help=False)

    export = commands.add_parser(
        "export-minari", help="oracle demonstrations as a Minari dataset", formatter_class=defaults
    )
    export.add_argument("--task", required=True, help="env id, e.g. lfd/PandaThrowing-v1")
    export.add_argument("--episodes", type=int, default=10)
    export.add_argument("--dataset-id", default=None, help="default lfd/<EnvName>/oracle-v<N>")
    export.add_argument("--seed", type=int, default=0)
    export.add_argument("--out", default=DEFAULT_OUT, help="writes <out>/minari")
    export.add_argument("--overwrite", action="store_true", help="replace a dataset of the same id")
    export.set_defaults(handler=_export)
    return top


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Run ``lfd`` with ``argv`` (``sys.argv[1:]`` by default); returns what the command made."""
    arguments = list(sys.argv[1:] if argv is None else argv)
    if arguments[:1] == ["bench"]:  # its own parser (lfd_envs.benchmark), options and all
        return benchmark(arguments[1:])
    args = parser().parse_args(arguments)
    result: dict[str, Any] = args.handler(args)
    return result


def entry_point() -> None:
    """The console script: errors as one line and exit status 2, not a traceback."""
    try:
        main()
    except (ValueError, RuntimeError, FileNotFoundError) as error:
        print(f"lfd: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
