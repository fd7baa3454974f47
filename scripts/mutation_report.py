"""Mutation scores of the core modules: how many plausible bugs the tests catch.

    python scripts/mutation_report.py [--groups agents envs] [--quick] [--out lfd-output]

For each group of :data:`GROUPS` (a package, its core modules and the tests that cover
them) the script copies the working tree into ``<out>/mutation/<group>/``, writes the
group's ``mutmut`` configuration there (``setup.cfg``), runs ``mutmut run`` (mutmut 3: each
mutant of a function runs the selected tests that cover that function) and reads the
outcome of every mutant. A module's score is ``killed / (mutants - equivalent)``: a
mutant that survives or that no test reaches counts against it, one listed in
:data:`EQUIVALENTS` (a change no test can see, with the reason) does not. Writes
``<out>/mutation/summary.json`` (per module: mutants, killed, survived, not covered,
timeouts, equivalent, score, and the surviving mutants' names) and ``summary.md``, and
prints the table. ``mutmut show <name>`` in a group's folder shows a mutant's diff.

``--again`` updates the folders of an earlier run instead of starting afresh: ``mutmut``
re-tests only the mutants the changes can alter (edited functions, survivors that new or
edited tests reach). It is for checking tests while writing them; publish scores from a
fresh run.

``--collect`` scores the outcomes already in the folders (an interrupted run: only the
mutants it reached; or an earlier run after editing the equivalents) without running.

``--quick`` mutates one small module (``lfd_envs/context_box.py``) against its tests: a
check of the pipeline that takes about a minute. The full report takes a few hours on
2 cores (``--modules`` runs some modules only); it is not part of the test run (the
``dev`` extra installs ``mutmut``).
"""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from _common import output_dir, script_parser, write_json

ROOT = Path(__file__).resolve().parents[1]

#: Per-test arguments of every run: one process (the mutants switch inside it), no
#: plugins that reorder or parallelise.
PYTEST_ARGS = ("-n", "0", "-q", "-p", "no:cacheprovider", "-m", "not slow")


@dataclass(frozen=True)
class Group:
    """One ``mutmut`` run: the package copied, the modules mutated, the tests selected."""

    package: str
    modules: tuple[str, ...]
    tests: tuple[str, ...]
    deselect: tuple[str, ...] = ()


#: The core modules, by package, with the tests that cover them.
GROUPS: dict[str, Group] = {
    "agents": Group(
        package="lfd_agents",
        modules=(
            "lfd_agents/maths/student_t.py",
            "lfd_agents/maths/mixtures.py",
            "lfd_agents/maths/search.py",
            "lfd_agents/primitives/basis.py",
            "lfd_agents/primitives/promp.py",
            "lfd_agents/primitives/fmp.py",
            "lfd_agents/primitives/_weight_mixture.py",
            "lfd_agents/primitives/bayesian_promp.py",
            "lfd_agents/experiments/statistics.py",
            "lfd_agents/core/sweep.py",
        ),
        tests=(
            "tests/agents/maths",
            "tests/agents/primitives",
            "tests/agents/learners/test_active.py",
            "tests/agents/learners/test_rhythmic_agents.py",
            "tests/agents/experiments/test_statistics.py",
            "tests/agents/core/test_sweep.py",
        ),
        # Integration tests of the sweep that start processes or a Ray instance (15-20 s
        # each): the other sweep tests cover the same functions in-process.
        deselect=(
            "tests/agents/core/test_sweep.py::test_ray_backend_gives_the_same_runs_as_joblib",
            "tests/agents/core/test_sweep.py::"
            "test_kill_9_then_resume_gives_the_same_record_and_leaves_no_worker",
            "tests/agents/core/test_sweep.py::test_joblib_processes_give_the_same_runs_as_one_process",
            "tests/agents/core/test_sweep.py::"
            "test_ctrl_c_keeps_the_finished_runs_ends_the_workers_and_says_how_to_resume",
            "tests/agents/core/test_sweep.py::"
            "test_a_ray_cluster_started_elsewhere_runs_a_database_experiment",
            "tests/agents/core/test_sweep.py::test_a_folder_held_by_another_process_is_refused_naming_it",
        ),
    ),
    "envs": Group(
        package="lfd_envs",
        modules=(
            "lfd_envs/context_box.py",
            "lfd_envs/validation.py",
            "lfd_envs/control/joint.py",
            "lfd_envs/control/impedance.py",
            "lfd_envs/control/reference.py",
            "lfd_envs/rotations.py",
            "lfd_envs/domains/pouring/free_surface.py",
            "lfd_envs/domains/pouring/weir.py",
            "lfd_envs/domains/pouring/liquid.py",
            "lfd_envs/domains/pouring/liquid_task.py",
            "lfd_envs/domains/pouring/liquid_oracle.py",
        ),
        tests=(
            "tests/envs/test_context_box.py",
            "tests/envs/test_records_and_reference.py",
            "tests/envs/test_controllers.py",
            "tests/envs/test_liquid.py",
            "tests/envs/test_weir_law.py",
            "tests/envs/test_liquid_env.py",
            "tests/envs/test_validation.py",
            "tests/envs/test_joint.py",
            "tests/envs/test_impedance.py",
            "tests/envs/test_liquid_oracle.py",
        ),
    ),
}
#: The ``--quick`` group.
QUICK = Group("lfd_envs", ("lfd_envs/context_box.py",), ("tests/envs/test_context_box.py",))
#: Mutants no test can tell from the original, kept out of the scores: one JSON file per
#: module (``lfd_envs.context_box.json``: a ``mutmut`` name -> why). A name follows its
#: function's code: an edit of the function renumbers them, and the report then lists the
#: names it no longer finds.
EQUIVALENTS = ROOT / "scripts" / "mutation_equivalents"
#: Outcome of each ``mutmut`` exit code (mutmut 3's ``status_by_exit_code``).
STATUS = {1: "killed", 3: "killed", 0: "survived", 5: "not covered", 33: "not covered"}
TIMEOUTS = {36, -24, 24, 152, 255}


def equivalents() -> dict[str, str]:
    """The justified equivalent mutants of every module (:data:`EQUIVALENTS`)."""
    found: dict[str, str] = {}
    for path in sorted(EQUIVALENTS.glob("*.json")):
        found.update(json.loads(path.read_text()))
    return found


def _config(group: Group) -> str:
    def lines(values: tuple[str, ...]) -> str:
        return "\n".join(f"    {v}" for v in values)

    args = (*PYTEST_ARGS, *(f"--deselect={d}" for d in group.deselect))
    tests = tuple(t for t in group.tests if (ROOT / t).exists())  # (an older checkout)
    return (
        "[mutmut]\n"
        f"source_paths={group.package}/\n"
        f"only_mutate=\n{lines(group.modules)}\n"
        f"pytest_add_cli_args=\n{lines(args)}\n"
        f"pytest_add_cli_args_test_selection=\n{lines(tests)}\n"
    )


def prepare(group: Group, folder: Path, again: bool = False) -> None:
    """A copy of the working tree in ``folder`` with the group's configuration.

    A fresh copy, or with ``again`` the working tree copied over an earlier run's folder:
    ``mutmut`` then keeps the verdicts the changes cannot alter and re-tests the mutants
    of edited functions and the survivors that new or edited tests reach.
    """
    if folder.exists() and not again:
        shutil.rmtree(folder)
    folder.mkdir(parents=True, exist_ok=True)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc", ".hypothesis", "lfd-output")
    for name in ("lfd_envs", "lfd_agents", "tests", "scripts"):
        if (folder / name).exists():
            shutil.rmtree(folder / name)
        shutil.copytree(ROOT / name, folder / name, ignore=ignore)
    shutil.copyfile(ROOT / "pyproject.toml", folder / "pyproject.toml")
    config = folder / "setup.cfg"
    # (an unchanged configuration keeps mutmut's cache: it invalidates all on a change)
    if not config.exists() or config.read_text() != _config(group):
        config.write_text(_config(group))


def outcomes(group: Group, folder: Path) -> dict[str, dict[str, int]]:
    """The exit code of every mutant of every module, from mutmut's ``.meta`` files."""
    out = {}
    for module in group.modules:
        meta = folder / "mutants" / f"{module}.meta"
        out[module] = json.loads(meta.read_text())["exit_code_by_key"] if meta.exists() else {}
    return out


def score(codes: dict[str, int], justified: dict[str, str]) -> dict[str, Any]:
    """The counts and the score of one module's mutants."""
    statuses = {
        name: "timeout" if code in TIMEOUTS else STATUS.get(code, "suspicious")
        for name, code in codes.items()
    }
    equivalent = sorted(n for n, s in statuses.items() if s != "killed" and n in justified)
    counts = {s: sum(v == s for n, v in statuses.items() if n not in equivalent) for s in
              ("killed", "survived", "not covered", "timeout", "suspicious")}  # fmt: skip
    counted = len(codes) - len(equivalent)
    # A timeout is a caught bug (the mutant hangs): mutmut counts it so.
    caught = counts["killed"] + counts["timeout"]
    return {
        "mutants": len(codes),
        **counts,
        "equivalent": len(equivalent),
        "score": caught / counted if counted else None,
        "surviving": sorted(
            n for n, s in statuses.items() if s in ("survived", "not covered", "suspicious")
            and n not in equivalent
        ),
    }  # fmt: skip


def run_group(
    group: Group, folder: Path, jobs: int, again: bool = False
) -> dict[str, dict[str, int]]:
    """Run ``mutmut`` on ``group`` in ``folder``; the outcomes by module."""
    prepare(group, folder, again)
    log = folder / "mutmut.log"
    with log.open("w") as handle:
        done = subprocess.run(
            [sys.executable, "-m", "mutmut", "run", "--max-children", str(jobs)],
            cwd=folder,
            stdout=handle,
            stderr=subprocess.STDOUT,
            check=False,
        )
    if done.returncode != 0:
        raise RuntimeError(f"mutmut failed in {folder} (exit {done.returncode}); see {log}")
    return outcomes(group, folder)


def table(modules: dict[str, dict[str, Any]]) -> str:
    """The markdown table of the scores."""
    header = "| module | mutants | killed | timeout | survived | not covered | equivalent | score |"
    rows = [header, "|---|---|---|---|---|---|---|---|"]
    for module, s in modules.items():
        value = "n/a" if s["score"] is None else f"{100 * s['score']:.1f} %"
        rows.append(
            f"| `{module}` | {s['mutants']} | {s['killed']} | {s['timeout']} | {s['survived']} "
            f"| {s['not covered']} | {s['equivalent']} | {value} |"
        )
    return "\n".join(rows) + "\n"


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", quick="one small module", jobs=2, seed=None)
    parser.add_argument("--groups", nargs="*", default=list(GROUPS), choices=list(GROUPS))
    parser.add_argument(
        "--modules", nargs="*", default=None, help="only these modules of the groups (paths)"
    )
    parser.add_argument(
        "--again",
        action="store_true",
        help="update an earlier run's folder and re-test only what the changes can alter "
        "(a check while writing tests; publish scores from a fresh run)",
    )
    parser.add_argument(
        "--collect",
        action="store_true",
        help="score the outcomes already in <out>/mutation without running mutmut "
        "(an interrupted run, or after editing the equivalents)",
    )
    args = parser.parse_args(argv)
    if args.collect and args.again:
        parser.error("--collect reads an earlier run as it is: it cannot be combined with --again")
    out = output_dir(Path(args.out) / "mutation")
    chosen = {"quick": QUICK} if args.quick else {name: GROUPS[name] for name in args.groups}
    if args.modules:
        unknown = sorted(set(args.modules) - {m for g in GROUPS.values() for m in g.modules})
        if unknown:
            parser.error(f"--modules: not core modules of a group: {unknown}")
        chosen = {
            name: dataclasses.replace(g, modules=tuple(m for m in g.modules if m in args.modules))
            for name, g in chosen.items()
            if any(m in args.modules for m in g.modules)
        }
    justified = equivalents()
    modules: dict[str, dict[str, Any]] = {}
    names: set[str] = set()
    for name, group in chosen.items():
        verb = "scoring" if args.collect else "mutating"
        print(f"{verb} the {name} group ({len(group.modules)} modules)", flush=True)
        if args.collect:
            found = outcomes(group, out / name)
        else:
            found = run_group(group, out / name, args.jobs, args.again)
        for module, codes in found.items():
            # (mutants an interrupted run did not reach have no outcome yet)
            codes = {n: c for n, c in codes.items() if c is not None}
            modules[module] = score(codes, justified)
            names |= set(codes)
    # Justifications of the modules run whose mutant no longer exists (its code changed).
    stale = sorted(n for n in justified if _in_modules(n, modules) and n not in names)
    text = table(modules)
    (out / "summary.md").write_text(text)
    print(text)
    payload = {
        "quick": args.quick,
        "again": args.again,
        "collect": args.collect,
        "modules": modules,
        "stale_equivalents": stale,
    }
    return write_json(out / "summary.json", payload)


def _in_modules(name: str, modules: dict[str, Any]) -> bool:
    """Whether the mutant ``name`` (``package.module.x_function__mutmut_3``) is of ``modules``."""
    return any(name.startswith(m.removesuffix(".py").replace("/", ".") + ".") for m in modules)


if __name__ == "__main__":
    main(sys.argv[1:])
