"""Chapter 4 experiments: the quick variants of every script, and the statistics helpers."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_agents.experiments.pouring import methods as pouring
from lfd_envs.registration import task_bundle


def test_compare_is_a_one_sided_mann_whitney_and_a_paired_wilcoxon_test() -> None:
    from scipy.stats import mannwhitneyu, wilcoxon

    from lfd_agents.experiments.statistics import compare

    rng = np.random.default_rng(0)
    low, high = rng.normal(5, 1, (20, 2)), rng.normal(8, 1, (20, 2))
    summary = {
        "a": {"eval_at": [5, 10], "seed_costs": low},
        "b": {"eval_at": [5, 10], "seed_costs": high},
    }
    better = compare(summary, "a", 5, "b", 10)
    assert better["significant"] and better["p_value"] < 1e-4
    assert better["median_a"] == pytest.approx(np.median(low[:, 0]))
    worse = compare(summary, "b", 10, "a", 5)
    assert not worse["significant"] and worse["p_value"] > 0.99
    # The pairs follow the seeds: b's rows in another order pair with a's by seed.
    order = rng.permutation(20)
    summary["b"] = {"eval_at": [5, 10], "seed_costs": high[order], "seeds": order.tolist()}
    summary["a"]["seeds"] = list(range(20))
    paired = compare(summary, "a", 5, "b", 5)
    assert paired["n_pairs"] == 20
    assert paired["p_wilcoxon"] == pytest.approx(
        wilcoxon(low[:, 0], high[:, 0], alternative="less").pvalue
    )
    assert paired["p_value"] == pytest.approx(
        mannwhitneyu(low[:, 0], high[:, 0], alternative="less").pvalue
    )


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
