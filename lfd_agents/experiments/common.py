"""What the study modules share: one-run stages and reading run results."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from lfd_agents.core.sweep import RunSpec, Stage


def one_run(label: str, function: Callable[..., dict[str, Any]], **kwargs: Any) -> list[Stage]:
    """The stages of an experiment that is one computation: one run (seed 0)."""
    spec = RunSpec(label, 0, function, kwargs)
    return [lambda finished: [spec]]


def results(runs: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """The ``result`` of every run record, in order."""
    return [dict(run["result"]) for run in runs]
