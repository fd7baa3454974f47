"""Chapter 4 experiments: the quick variants of every script, and the statistics helpers."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_agents.experiments.pouring import methods as pouring
from lfd_envs.registration import task_bundle


def test_setups_follow_the_thesis() -> None:
    with pytest.raises(ValueError, match="needs its database"):
        pouring.active_learning_setup(task_bundle("pouring2d"))
    setup = pouring.active_learning_setup(task_bundle("pouring3d"), n_test=7)
    assert setup.candidates is None and setup.database is None
    assert setup.test_contexts.shape == (7, 3)
    pose = ("pivot_x", "pivot_y", "pivot_z", "roll", "pitch", "yaw")
    assert setup.bundle.movement_spec.columns == pose
    again = pouring.active_learning_setup(task_bundle("pouring3d"), n_test=7)
    np.testing.assert_array_equal(setup.test_contexts, again.test_contexts)
    # The test set is not the entropy set, nor the initial contexts of any seed.
    initial = np.vstack([pouring.initial_contexts(setup, 2, s) for s in range(20)])
    pool = np.vstack([setup.entropy_contexts, initial])
    assert np.min(np.linalg.norm(setup.test_contexts[:, None] - pool[None], axis=2)) > 1e-6
    grid = setup.bundle.context_box.grid(5)
    np.testing.assert_allclose(np.unique(grid[:, 0]), np.linspace(0.05, 1.0, 5))
