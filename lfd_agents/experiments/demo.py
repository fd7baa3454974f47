"""The main job in one call: the oracle demonstrates, an active learner asks, a result appears.

:func:`demo` (``lfd demo``) runs chapter 5's active imitation on ``lfd/PandaThrowing-v1``:
two random demonstrations of the scripted oracle, then the learner asks for the goals it
is least sure about (the epistemic uncertainty of its Bayesian GMM), the oracle
demonstrates each, and after every request the learned movement is executed at the 5 x 5
test goals (the thesis's task cost: the mean distance of the resting can to its goal).
It writes the learning curve, a picture of the learned throws and the run's history, and
returns what it measured.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import lfd_envs  # noqa: E402, F401 (registers the envs)
from lfd_agents.core.plotting import box_rectangle, save_figure  # noqa: E402
from lfd_agents.core.runner import run  # noqa: E402
from lfd_agents.experiments.learners import skill_agent  # noqa: E402
from lfd_agents.learners.arbitration import SkillAgent  # noqa: E402
from lfd_envs import execute  # noqa: E402
from lfd_envs.domains.throwing.task import PLACE_RADIUS, evaluation_goals  # noqa: E402
from lfd_envs.environment import unwrap  # noqa: E402
from lfd_envs.registration import task_bundle  # noqa: E402
from lfd_envs.video import record, write_video  # noqa: E402

#: The demo's task (a registered bundle).
TASK = "throwing"


def demo(
    out: str | Path = "lfd-output/demo",
    *,
    n_requests: int = 5,
    seed: int = 0,
    quick: bool = False,
    progress: bool = True,
    video: bool = False,
) -> dict[str, Any]:
    """Active imitation of throwing from the oracle: ``2 + n_requests`` demonstrations.

    Parameters
    ----------
    out : path, default "lfd-output/demo"
        Where ``learning_curve.png``, ``learned_throws.png`` and ``history.{npz,json}``
        are written.
    n_requests : int, default 5
        Demonstrations the learner requests after the two random ones.
    seed : int, default 0
        Seeds the initial goals, the oracle, the learner and the resets.
    quick : bool, default False
        A 3 x 3 test grid and 15 TPE evaluations per request (for tests); its figures
        say "quick".
    progress : bool, default True
        Show the progress bar (requests, ETA, latest test cost).
    video : bool, default False
        Also record ``learned_throw.mp4``: the learned movement thrown at the farthest
        test goal, seen from the scene's default camera at 30 frames per second, 360 x
        360 (needs the ``video`` extra and an OpenGL platform: ``MUJOCO_GL=egl`` without
        a display).

    Returns
    -------
    dict
        ``costs`` (mean test cost after 2, 3, ... demonstrations), ``requested`` (the
        goals the learner asked for), ``paths`` (files written), ``wall_s``.
    """
    if int(n_requests) != n_requests or n_requests < 1:
        raise ValueError(f"n_requests must be a positive integer, found {n_requests!r}")
    start = time.perf_counter()
    folder = Path(out)
    bundle = task_bundle(TASK)
    env = bundle.make_env()
    oracle = unwrap(env).oracle
    assert oracle is not None
    test = evaluation_goals(3 if quick else 5)
    agent = skill_agent(bundle, "imitation", seed, n_evaluations=15 if quick else 100)
    history = run(
        agent, env, oracle, int(n_requests), initial=2, test_contexts=test, seed=seed,
        progress=progress,
    )  # fmt: skip
    history.save(folder / "history")
    demonstrations = history.eval_n_demonstrations
    costs = history.mean_eval_costs
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(demonstrations, costs, marker="o")
    ax.set_xlabel("demonstrations (2 random, then requested)")
    ax.set_ylabel("can's distance to the goal (m)")
    ax.set_title(f"active imitation of throwing: mean over {len(test)} test goals", fontsize=10)
    ax.set_ylim(bottom=0)
    paths = [save_figure(fig, folder / "learning_curve.png", quick=quick)]
    paths.append(_plot_throws(env, agent, test, folder / "learned_throws.png", quick, seed))
    if video:
        far = test[int(np.argmax(np.linalg.norm(test, axis=1)))]
        seen = record(
            env, agent.predict(far), context=far, seed=seed, every=8, width=360, height=360
        )
        paths.append(write_video(seen.frames, folder / "learned_throw.mp4", seen.fps))
    env.close()
    requested = history.result_contexts[2:]
    return {
        "n_demonstrations": demonstrations.tolist(),
        "costs": costs.tolist(),
        "requested": requested.tolist(),
        "paths": [str(p) for p in [*paths, folder / "history.json"]],
        "wall_s": time.perf_counter() - start,
    }


def _plot_throws(
    env: gym.Env[Any, Any],
    agent: SkillAgent,
    goals: np.ndarray,
    path: Path,
    quick: bool,
    seed: int,
) -> Path:
    """The can's path (top and side views) for the learned movement at some test goals."""
    fig, (top, side) = plt.subplots(1, 2, figsize=(11, 4.2))
    top.add_patch(
        box_rectangle(task_bundle(TASK).context_box, color="0.9", zorder=0, label="goal space")
    )
    shown = goals[np.linspace(0, len(goals) - 1, min(5, len(goals))).astype(int)]
    for k, goal in enumerate(shown):
        rollout = execute(env, agent.predict(goal), context=goal, seed=seed + k)
        can = rollout.trajectory
        colour = f"C{k}"
        # Goals within reach are placed (the can put down), the others thrown.
        kind = "placed" if np.linalg.norm(goal) < PLACE_RADIUS else "thrown"
        label = f"goal ({goal[0]:.2f}, {goal[1]:.2f}) m: {kind}, {rollout.task_cost:.3f} m off"
        top.plot(can["can_x"], can["can_y"], color=colour, label=label)
        top.scatter(*goal, marker="x", s=80, color=colour)
        # Along the goal's direction, signed: the wind-up swings the can behind the base.
        direction = np.asarray(goal) / np.linalg.norm(goal)
        along = can["can_x"] * direction[0] + can["can_y"] * direction[1]
        side.plot(along, can["can_z"], color=colour)
        side.scatter(np.linalg.norm(goal), 0.0, marker="x", s=80, color=colour)
    top.scatter([0.0], [0.0], marker="^", color="k", label="robot base")
    top.set_aspect("equal")
    top.set_xlabel("x (m)")
    top.set_ylabel("y (m)")
    top.set_title(f"learned movements from above (x: goals; placed within {PLACE_RADIUS} m)")
    top.legend(loc="upper left", fontsize=7)
    side.set_xlabel("position along the goal's direction from the base (m)")
    side.set_ylabel("height (m)")
    side.set_title("the same throws from the side")
    return save_figure(fig, path, quick=quick)
