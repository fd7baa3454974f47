"""The public names stay importable where users import them from."""

from __future__ import annotations

import importlib

import pytest

import lfd_agents
import lfd_envs

#: The names ``lfd_agents`` offers (as before the packages were split).
AGENTS = (
    "ActiveProMPAgent", "Agent", "BaseAgent", "BayesianProMP", "FMPAgent", "FourierMP",
    "History", "Modality", "ProMP", "ProMPAgent", "Query", "Result", "ResultRecord",
    "evaluate", "run",
)  # fmt: skip
#: The names ``lfd_envs`` offers.
ENVS = (
    "Demonstration", "LfdEnv", "Oracle", "Rollout", "Task", "Trajectory", "describe",
    "execute", "register_envs", "registered_ids", "validate_context",
)  # fmt: skip
#: Modules the README's examples and the docs name, with a name each must hold.
MODULES = {
    "lfd_agents.learners.active": "EpistemicEntropy",
    "lfd_agents.learners.arbitration": "ArbitrationAgent",
    "lfd_agents.learners.rl": "EpisodicEnv",
    "lfd_agents.primitives.movement_model": "RobotObjectProMP",
    "lfd_agents.core.sweep": "run_experiment",
    "lfd_agents.core.runner": "RunCallback",
    "lfd_agents.experiments.registry": "build",
    "lfd_agents.experiments.throwing.methods": "policy_task_cost",
    "lfd_envs.registration": "task_bundle",
    "lfd_envs.bundle": "TaskBundle",
    "lfd_envs.database": "DemonstrationDatabase",
    "lfd_envs.domains.throwing": "evaluation_goals",
    "lfd_envs.domains.pouring": "GranularPouringTask",
}


def test_the_packages_offer_their_public_names() -> None:
    assert sorted(lfd_agents.__all__) == sorted(AGENTS)
    assert sorted(lfd_envs.__all__) == sorted(ENVS)
    for package, names in ((lfd_agents, AGENTS), (lfd_envs, ENVS)):
        for name in names:
            assert getattr(package, name) is not None


@pytest.mark.parametrize(("module", "name"), MODULES.items())
def test_documented_modules_hold_their_names(module: str, name: str) -> None:
    assert hasattr(importlib.import_module(module), name)
