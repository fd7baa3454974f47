"""What the study modules share: one-run stages, run results, requests watched by a callback."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from numpy.typing import ArrayLike

from lfd_agents.core.protocol import Agent
from lfd_agents.core.runner import RunCallback, run
from lfd_agents.core.sweep import RunSpec, Stage
from lfd_envs.bundle import TaskBundle
from lfd_envs.database import DemonstrationDatabase
from lfd_envs.oracle import DatabaseOracle


def one_run(label: str, function: Callable[..., dict[str, Any]], **kwargs: Any) -> list[Stage]:
    """The stages of an experiment that is one computation: one run (seed 0)."""
    spec = RunSpec(label, 0, function, kwargs)
    return [lambda finished: [spec]]


def results(runs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The ``result`` of every run record, in order."""
    return [dict(run["result"]) for run in runs]


def watch_requests(
    bundle: TaskBundle,
    agent: Agent,
    database: DemonstrationDatabase,
    n_requests: int,
    initial: ArrayLike,
    seed: int,
    callback: RunCallback,
) -> None:
    """``n_requests`` requests of ``agent`` answered by ``database``, watched by ``callback``.

    The agent starts from the database's demonstrations at ``initial``; nothing is
    evaluated (Figs. 4.10 and 5.3 record what the agent knew when it chose).
    """
    env = bundle.make_env()
    run(
        agent,
        env,
        DatabaseOracle(database),
        n_requests,
        initial=initial,
        seed=seed,
        callback=callback,
    )
    env.close()
