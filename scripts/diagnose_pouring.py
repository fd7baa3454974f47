"""How far the chapter-4 pouring costs can separate the strategies (a diagnostic, not a figure).

    python scripts/diagnose_pouring.py --dims 3 [--repeats 3] [--results lfd-output/pouring-3d]
    python scripts/diagnose_pouring.py --dims 2 --world liquid   # on lfd/PandaPouring2D-v1

Two parts, for the test set of the ``dims``-D experiment (``active_learning_setup``) in
the granular world (``--world granular``, ``lfd/PandaPouring{d}D-v0``, costs in balls,
``lfd run pouring-<d>d``) or the liquid one (``--world liquid``, ``-v1``, units,
``lfd run liquid-<d>d``):

* ``teacher`` (simulation): at every test context, the teacher's demonstration (the env's
  closed-loop oracle in 3D, the nearest database entry in 1D and 2D, as the experiment
  answers requests) and the open-loop replay of its recorded movement, executed like the
  evaluation (``evaluate_movements`` at ``lfd_agents.core.runner.EVAL_SEED``), and ``--repeats``
  replays of copies perturbed by N(0, 1e-6) noise. The replay cost is what a learner that
  reproduced the teacher's movement exactly would score; its spread over the perturbed
  copies is the noise of the cost of one movement (the world is deterministic but the pour
  is chaotic).
* ``methods`` (no simulation; when the folder of ``lfd run pouring-<d>d`` exists, with the
  same test set; ``--results``, default ``<out>/pouring-<d>d``): per method and number
  of requests, the median over seeds of the mean cost above the teacher's replay (at the
  same contexts and reset seeds), and where the requested contexts lie: the median
  distance to the nearest face of the context box, in fractions of its range, and the
  share of requests within 5 % of a face (the test contexts' own values for reference).
  In the liquid world also the median over seeds of the mean cost above the unavoidable
  shortfall ``max(0, target - initial)`` of each test context, and the share of test
  costs below it (none can be: a check of the cost).

Writes ``<out>/diagnose_pouring_<d>d.json`` (``diagnose_liquid_<d>d.json``).
``--quick``: the quick databases and test sets of ``lfd run <world>-<d>d --quick``, one
repeat, and no runs unless ``--results`` is given.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
from _common import output_dir, script_parser, write_json

from lfd_agents.core.runner import EVAL_SEED
from lfd_agents.core.sweep import load_runs
from lfd_agents.experiments.databases import ensure_database, load_database
from lfd_agents.experiments.pouring.methods import ActiveLearningSetup, active_learning_setup
from lfd_agents.experiments.pouring.study import POURING_WORLDS, pouring_n_test
from lfd_envs.domains.pouring.liquid_task import context_amounts
from lfd_envs.domains.pouring.oracle import demonstration_movement
from lfd_envs.execution import evaluate_movements
from lfd_envs.records import Trajectory
from lfd_envs.registration import task_bundle

#: Standard deviation of the perturbations of the replayed movements (rad or m).
PERTURBATION = 1e-6
#: A requested context is "at a face" within this fraction of the context range.
FACE_MARGIN = 0.05
#: ``--world``: the env version (its experiments' and tasks' prefix is the pouring study's).
WORLDS = {"granular": 0, "liquid": 1}


def shortfalls(contexts: np.ndarray) -> np.ndarray:
    """The liquid world's unavoidable cost ``max(0, target - initial)`` at each context."""
    amounts = np.array([context_amounts(c) for c in contexts])
    return np.maximum(0.0, amounts[:, 1] - amounts[:, 0])


def face_distance(contexts: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Distance of each context to the nearest face of the box, in fractions of its range."""
    scaled = (np.asarray(contexts) - low) / (high - low)
    return np.minimum(scaled, 1.0 - scaled).min(axis=1)


def teacher(setup: ActiveLearningSetup, repeats: int, seed: int) -> dict:
    """The teacher's demonstrations at the test contexts and their open-loop replays."""
    env = setup.bundle.make_env()
    oracle = setup.bundle.teacher(setup.database, env)
    test = setup.test_contexts
    rng = np.random.default_rng(seed)
    demonstrations = [oracle.demonstrate(c, rng) for c in test]
    columns = setup.bundle.movement_spec.columns
    movements = [demonstration_movement(d.trajectory, columns) for d in demonstrations]

    # Repeat 0 replays the recorded movement; repeat r >= 1 adds independent N(0, 1e-6)
    # noise to every value (rad or m): the world is deterministic, so this is the spread of
    # the cost of "one" movement (the pour is chaotic, scripts/bench_pouring_physics.py).
    noise = np.random.default_rng([seed, 1])

    def perturbed(m: Trajectory) -> Trajectory:
        return Trajectory(
            m.time, m.values + noise.normal(0.0, PERTURBATION, m.values.shape), m.columns
        )

    copies = [movements] + [[perturbed(m) for m in movements] for _ in range(repeats)]

    def nearest(context: np.ndarray) -> int:
        return int(np.argmin(np.linalg.norm(test - context, axis=1)))

    replays = np.array(
        [
            evaluate_movements(env, lambda c, ms=ms: ms[nearest(c)], test, seed=EVAL_SEED)
            for ms in copies
        ]
    )
    env.close()
    demo_costs = np.array([d.task_cost for d in demonstrations])
    spread = replays.std(axis=0)
    out: dict[str, Any] = {}
    if setup.bundle.env_id.endswith("-v1"):
        floor = shortfalls(test)
        out = {
            "shortfall": floor,
            "demonstration_excess_over_shortfall_median_mean": [
                float(np.median(demo_costs - floor)),
                float(np.mean(demo_costs - floor)),
            ],
            "replay_excess_over_shortfall_median_mean": [
                float(np.median(replays[0] - floor)),
                float(np.mean(replays[0] - floor)),
            ],
        }
    return {
        **out,
        "demonstration_costs": demo_costs,
        "replay_costs": replays,
        "demonstration_median_mean": [float(np.median(demo_costs)), float(demo_costs.mean())],
        "replay_median_mean": [float(np.median(replays[0])), float(replays[0].mean())],
        "replay_mean_over_repeats": float(replays.mean()),
        "replay_std_over_perturbations_median_mean": [
            float(np.median(spread)),
            float(spread.mean()),
        ],
    }


def load_record(folder: Path) -> dict:
    """The test set and the runs' results of an ``lfd run pouring-<d>d`` folder."""
    summary = json.loads((folder / "summary.json").read_text())
    return {
        "test_contexts": summary["test_contexts"],
        "runs": [run["result"] for run in load_runs(folder)],
    }


def check_test_set(setup: ActiveLearningSetup, record: dict) -> None:
    """``ValueError`` unless the result file was evaluated on this setup's test set."""
    stored = np.asarray(record["test_contexts"], dtype=np.float64)
    if stored.shape != setup.test_contexts.shape or not np.allclose(stored, setup.test_contexts):
        raise ValueError(
            f"the result file's test set (shape {stored.shape}) is not this setup's "
            f"(shape {setup.test_contexts.shape}): use the same --quick as the experiment"
        )


def methods(
    setup: ActiveLearningSetup,
    record: dict,
    floor: np.ndarray,
    shortfall: np.ndarray | None = None,
) -> dict:
    """Per method: cost above the teacher's replay (and the shortfall), where it asks."""
    check_test_set(setup, record)
    low, high = setup.bundle.context_box.low, setup.bundle.context_box.high
    out: dict = {
        "test_contexts": {
            "median_face_distance": float(np.median(face_distance(setup.test_contexts, low, high))),
            "share_at_face": float(
                np.mean(face_distance(setup.test_contexts, low, high) < FACE_MARGIN)
            ),
        }
    }
    for method in sorted({r["method"] for r in record["runs"]}):
        runs = [r for r in record["runs"] if r["method"] == method]
        # The first 2 contexts of every run are the random initial demonstrations.
        requested = np.concatenate([np.asarray(r["contexts"])[2:] for r in runs])
        distance = face_distance(requested, low, high)
        excess = np.array([np.mean(np.asarray(r["costs"]) - floor, axis=1) for r in runs])
        out[method] = {
            "eval_at": runs[0]["eval_at"],
            "median_excess_over_teacher": np.median(excess, axis=0),
            "median_face_distance": float(np.median(distance)),
            "share_at_face": float(np.mean(distance < FACE_MARGIN)),
        }
        if shortfall is not None:
            costs = np.array([np.asarray(r["costs"]) for r in runs])  # (seeds, n_eval, n_test)
            above = costs - shortfall
            out[method]["median_excess_over_shortfall"] = np.median(above.mean(axis=2), axis=0)
            out[method]["share_below_shortfall"] = float(np.mean(above < -1e-9))
    return out


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = script_parser(__doc__, out="lfd-output", jobs=1, seed=0)
    parser.add_argument("--dims", type=int, choices=(1, 2, 3), default=3)
    parser.add_argument("--world", choices=tuple(WORLDS), default="granular")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--results",
        help="folder of `lfd run <world>-<d>d` (default <out>/<world>-<d>d; with --quick, none)",
    )
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error(f"--repeats must be >= 1, found {args.repeats}")
    out = output_dir(args.out)
    version = WORLDS[args.world]
    prefix = POURING_WORLDS[version]
    database = None
    if args.dims < 3:
        entry = ensure_database(
            f"{prefix}{args.dims}d", quick=args.quick, out=out, n_jobs=args.jobs
        )
        database = load_database(entry["path"], entry["digest"], root=out)
    setup = active_learning_setup(
        task_bundle(f"{prefix}{args.dims}d"),
        database=database,
        n_test=pouring_n_test(args.dims, version, args.quick),
    )
    folder = args.results or (None if args.quick else str(out / f"{prefix}-{args.dims}d"))
    results = Path(folder or ".")
    record = load_record(results) if folder and (results / "summary.json").exists() else None
    if record is not None:
        try:
            check_test_set(setup, record)  # before the simulations
        except ValueError as error:
            parser.error(f"{results}: {error}")
    repeats = 1 if args.quick else args.repeats
    payload: dict = {
        "dims": args.dims,
        "world": args.world,
        "env_id": setup.bundle.env_id,
        "quick": args.quick,
        "repeats": repeats,
    }
    payload["teacher"] = teacher(setup, repeats, args.seed)
    t = payload["teacher"]

    def pair(values: list[float]) -> str:
        return f"median {values[0]:.2f} mean {values[1]:.2f}"

    print(
        f"{args.dims}D teacher on {len(setup.test_contexts)} test contexts: demonstration "
        f"{pair(t['demonstration_median_mean'])}; replay {pair(t['replay_median_mean'])}; "
        f"replay std over {repeats + 1} perturbed copies "
        f"{pair(t['replay_std_over_perturbations_median_mean'])}"
    )
    if "shortfall" in t:
        print(
            f"{args.dims}D teacher above the unavoidable shortfall: demonstration "
            f"{pair(t['demonstration_excess_over_shortfall_median_mean'])}; replay "
            f"{pair(t['replay_excess_over_shortfall_median_mean'])}"
        )
    if record is not None:
        payload["methods"] = methods(setup, record, t["replay_costs"][0], t.get("shortfall"))
        for name, row in payload["methods"].items():
            excess = row.get("median_excess_over_teacher")
            text = "" if excess is None else f"excess over teacher {np.round(excess, 2)}; "
            above = row.get("median_excess_over_shortfall")
            if above is not None:
                text += f"excess over shortfall {np.round(above, 2)}; "
            print(
                f"{args.dims}D {name:<13} {text}requests: median face distance "
                f"{row['median_face_distance']:.3f}, share at a face {row['share_at_face']:.2f}"
            )
    else:
        print(f"no result file ({results if folder else 'none with --quick'}): no per-method part")
    return write_json(out / f"diagnose_{prefix}_{args.dims}d.json", payload)


if __name__ == "__main__":
    main()
