"""Oracle demonstrations as a Minari dataset: recorded through step, loadable offline."""

from __future__ import annotations

import os
from pathlib import Path

import gymnasium as gym
import minari
import numpy as np
import pytest

from lfd_envs.context_box import ContextBox
from lfd_envs.environment import unwrap
from lfd_envs.minari_export import default_dataset_id, export_minari
from lfd_envs.records import JOINT_COLUMNS

pytestmark = pytest.mark.filterwarnings("ignore::UserWarning")


def test_exported_throws_follow_the_oracles_trajectories(tmp_path: Path) -> None:
    dataset = export_minari("lfd/PandaThrowing-v1", n_episodes=2, path=tmp_path, seed=3)
    assert dataset.spec.dataset_id == default_dataset_id("lfd/PandaThrowing-v1")
    os.environ["MINARI_DATASETS_PATH"] = str(tmp_path)
    try:
        loaded = minari.load_dataset("lfd/PandaThrowing/oracle-v1")
        env = loaded.recover_environment()  # from the stored spec, offline
    finally:
        del os.environ["MINARI_DATASETS_PATH"]
    assert env.spec is not None and env.spec.id == "lfd/PandaThrowing-v1"
    assert loaded.total_episodes == 2
    assert loaded.observation_space == env.observation_space
    # The same demonstrations, made again from the same seeds, against the episodes.
    base = unwrap(gym.make("lfd/PandaThrowing-v1"))
    rng = np.random.default_rng([3, 12])
    contexts = ContextBox.from_space(base.context_space, base.env_name).sample(rng, 2)
    for context, episode in zip(contexts, loaded.iterate_episodes(), strict=True):
        demonstration = base.oracle.demonstrate(context, rng)
        joints = demonstration.trajectory[list(JOINT_COLUMNS)]
        n = min(len(joints), len(episode.observations))
        assert n > 600  # the whole throw, not a stub
        np.testing.assert_allclose(episode.observations[0, 20:22], context)  # the goal
        # Replayed through step (piecewise linear at 240 Hz), the joints follow the
        # oracle's own rollout (splined) within 0.03 rad (measured: 0.012 at most).
        assert np.max(np.abs(episode.observations[:n, :7] - joints[:n])) < 0.03
        assert np.all(np.abs(episode.actions) <= 1.0)


def test_export_refuses_to_overwrite_and_names_the_missing_replay(tmp_path: Path) -> None:
    export_minari("lfd/PandaPouring1D-v0", n_episodes=1, path=tmp_path)
    with pytest.raises(ValueError, match="exists already: pass overwrite=True"):
        export_minari("lfd/PandaPouring1D-v0", n_episodes=1, path=tmp_path)
    with pytest.raises(ValueError, match="n_episodes must be a positive integer"):
        export_minari("lfd/PandaPouring1D-v0", n_episodes=0, path=tmp_path)
