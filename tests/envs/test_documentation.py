"""Every registered env is documented in Gymnasium v5's manner, and the documentation is true.

The documentation is the docstring of the factory ``gym.make`` calls. Its Action Space and
Observation Space tables must cover exactly the indices of the env's spaces (Gymnasium's
own Pusher docs drifted: 17-D in the text, 23-D in the code), and its Context table the
context box.
"""

from __future__ import annotations

import importlib
import re

import gymnasium as gym
import numpy as np
import pytest

import lfd_envs

SECTIONS = (
    "## Description",
    "## Context",
    "## Action Space",
    "## Observation Space",
    "## Rewards",
    "## Starting State",
    "## Episode End",
    "## Arguments",
    "## Version History",
)


def factory_doc(env_id: str) -> str:
    module, name = gym.spec(env_id).entry_point.split(":")
    doc = getattr(importlib.import_module(module), name).__doc__
    assert doc, f"{env_id}: the factory {module}:{name} has no docstring"
    return doc


def table_indices(doc: str, section: str) -> list[int]:
    """Indices covered by the rows of the first table after ``section`` ("3", "0-2")."""
    body = re.split(r"\n\s*## ", doc.split(section, 1)[1], maxsplit=1)[0]
    indices: list[int] = []
    for line in body.splitlines():
        match = re.match(r"\s*\|\s*(\d+)(?:-(\d+))?\s*\|", line)
        if match:
            first = int(match.group(1))
            last = int(match.group(2) or first)
            indices.extend(range(first, last + 1))
    return indices


@pytest.mark.parametrize("env_id", lfd_envs.registered_ids())
def test_every_section_is_there(env_id: str) -> None:
    doc = factory_doc(env_id)
    assert env_id in doc.splitlines()[0], "the first line names the id"
    missing = [section for section in SECTIONS if section not in doc]
    assert not missing, f"{env_id} lacks {missing}"


@pytest.mark.parametrize("env_id", lfd_envs.registered_ids())
def test_tables_match_the_spaces(env_id: str) -> None:
    doc = factory_doc(env_id)
    env = gym.make(env_id)
    base = env.unwrapped
    for section, space in (
        ("## Action Space", env.action_space),
        ("## Observation Space", env.observation_space),
        ("## Context", base.context_space),
    ):
        indices = table_indices(doc, section)
        expected = list(range(int(np.prod(space.shape))))
        assert sorted(indices) == expected, f"{env_id} {section}: rows {indices}, space {space}"
        assert f"({space.shape[0]}," in doc.split(section, 1)[1][:200] or section == "## Context"
    env.close()
