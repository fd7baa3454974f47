"""A new task in three files: a toy domain defined here joins ``lfd`` with one registration.

The domain (a reach-to-goal task, its teacher and its factory) and its bundle are written
in this file, as ``docs/adding-a-task.md`` says a domain's folder holds them; one
``register_task`` line makes it a Gymnasium id, an ``lfd list`` entry and an RL
comparison (``rl-toyreach``) whose learner from demonstration is chapter 4's active
Bayesian ProMP. Nothing else of the package is touched.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from numpy.typing import ArrayLike, NDArray

from lfd_agents import cli
from lfd_envs import LfdEnv, execute
from lfd_envs.bundle import LearnerSpec, RLSettings, TaskBundle, fixed_test_contexts
from lfd_envs.control.reference import Reference, Setpoints, minimum_jerk
from lfd_envs.environment import unwrap
from lfd_envs.physics import Physics
from lfd_envs.records import TCP_POSITION_COLUMNS, Demonstration, Trajectory
from lfd_envs.registration import register_task, task_bundles, unregister_task
from lfd_envs.robot import HOME_QPOS, straight_down_quat
from lfd_envs.task import Context, MovementSpec, ResetOptions, Task

pytest.importorskip("stable_baselines3")

# ----------------------------------------------------------------- the domain

GOAL_LOW = np.array([0.40, -0.15, 0.25])  # (m) world
GOAL_HIGH = np.array([0.60, 0.15, 0.45])  # (m) world
DURATION = 1.0  # (s) of a movement
SAMPLES = 20  # of a movement in the learners' representation


class ToyReachTask(Task):
    """Bring the tcp from the home pose to a goal (tool down) within 1.5 s; cost: the miss (m)."""

    name = "ToyReach"
    control_dt = 0.05
    episode_duration = 1.5

    def __init__(self) -> None:
        self._goal = (GOAL_LOW + GOAL_HIGH) / 2

    @property
    def context_space(self) -> spaces.Box:
        return spaces.Box(GOAL_LOW, GOAL_HIGH, dtype=np.float64)

    @property
    def observation_space(self) -> spaces.Box:
        return spaces.Box(-3.0, 3.0, (6,), dtype=np.float32)

    @property
    def action_space(self) -> spaces.Box:
        return spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)

    @property
    def movement_spec(self) -> MovementSpec:  # type: ignore[override]
        time = np.linspace(0.0, DURATION, SAMPLES)
        return MovementSpec(TCP_POSITION_COLUMNS, GOAL_LOW - 0.3, GOAL_HIGH + 0.3, time)

    def initialize_episode(
        self, physics: Physics, context: Context, rng: np.random.Generator, options: ResetOptions
    ) -> None:
        self._goal = np.array(context, dtype=np.float64)
        physics.set_arm_qpos(HOME_QPOS)
        physics.set_gripper(0.0)
        physics.forward()

    def action_reference(
        self, physics: Physics, action: NDArray[np.float64], start: Setpoints, t0: float, t1: float
    ) -> Reference:
        begin = start.position[0]
        return self.segment_reference(physics, begin, begin + 0.05 * action, t0, t1)

    def movement_reference(self, physics: Physics, movement: Trajectory) -> Reference:
        self.movement_values(movement)
        return Reference(movement.select(TCP_POSITION_COLUMNS), default_quat=straight_down_quat())

    def get_observation(self, physics: Physics) -> NDArray[np.float64]:
        return np.concatenate([physics.tcp_pos(), self._goal])

    def get_reward(self, physics: Physics) -> dict[str, float]:
        return {"distance": -self.task_cost(physics)}

    def task_cost(self, physics: Physics) -> float:
        return float(np.linalg.norm(physics.tcp_pos() - self._goal))


class ToyReachOracle:
    """A minimum-jerk reach to the goal over 1 s."""

    def __init__(self, env: gym.Env[Any, Any]) -> None:
        self.env = env

    def demonstrate(self, context: ArrayLike, rng: np.random.Generator) -> Demonstration:
        base = unwrap(self.env)
        base.reset(options={"context": context})
        time = np.linspace(0.0, DURATION, SAMPLES)
        path = minimum_jerk(base.physics.tcp_pos(), base.context, time / DURATION)
        return execute(self.env, Trajectory(time, path, TCP_POSITION_COLUMNS), context=context)


def make_toy_reach(**kwargs: Any) -> LfdEnv:
    """The toy domain's factory (the env's entry point)."""
    return LfdEnv(ToyReachTask(), oracle=ToyReachOracle, **kwargs)


TOY = TaskBundle(
    name="toyreach",
    env_id="lfd/ToyReach-v0",
    entry_point=make_toy_reach,
    max_episode_steps=30,
    make_task=ToyReachTask,
    test_contexts=fixed_test_contexts(lambda: ToyReachTask().context_box.grid(2)),
    cost_unit="m",
    description="reach a goal (a toy domain defined in a test)",
    rl=RLSettings(
        learners={"BayesianProMP-active": LearnerSpec("active-promp", {"strategy": "active"})},
        n_basis=5,
        basis="evenly_spread",
        demonstration_stream=(1000, 4),
        quick_test=(2, 2),
    ),
)

# ------------------------------------------------------------------ the test


@pytest.fixture
def toy() -> Iterator[TaskBundle]:
    register_task(TOY)  # the one registration line
    yield TOY
    unregister_task(TOY.name)


def test_a_toy_domain_runs_through_the_registry_the_active_learner_and_rl(
    toy: TaskBundle, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    env = gym.make(toy.env_id)
    demonstration = unwrap(env).oracle.demonstrate([0.5, 0.0, 0.35], np.random.default_rng(0))
    assert demonstration.task_cost < 0.02  # the teacher reaches its goal
    assert demonstration.trajectory.movement_columns == TCP_POSITION_COLUMNS

    listed = cli.main(["list"])
    assert "rl-toyreach" in listed["experiments"] and "toyreach" in listed["tasks"]
    assert "lfd/ToyReach-v0" in capsys.readouterr().out

    made = cli.main(["run", "rl-toyreach", "--quick", "--out", str(tmp_path), "--no-progress"])
    summary = json.loads((Path(made["folder"]) / "summary.json").read_text())
    assert summary["env_id"] == "lfd/ToyReach-v0" and summary["n_test"] == 2
    from lfd_agents.experiments.rl_comparison.methods import RL_METHODS

    assert set(summary["rollouts_to_match"]) == set(RL_METHODS)
    active = summary["learners"]["BayesianProMP-active"]
    # The quick variant's 3 demonstrations (2 initial, 1 requested) at every count asked.
    assert active["n_demonstrations"] == [3, 5, 10, 20] and active["n_used"] == [3, 3, 3, 3]
    assert all(np.isfinite(c) and 0 <= c < 0.3 for c in active["median"])
    assert summary["reference"]["method"] == "BayesianProMP-active"
    code = summary["experiment"]["code"]
    assert code["sources"] and code["package"]["name"] == "lfd-panda"


def test_the_toy_domain_leaves_no_trace_once_unregistered(toy: TaskBundle) -> None:
    assert toy.name in task_bundles()
    unregister_task(toy.name)
    assert toy.name not in task_bundles() and toy.env_id not in gym.registry
    listed = cli.main(["list"])
    assert "rl-toyreach" not in listed["experiments"]
    register_task(toy)  # for the fixture's own unregistering
