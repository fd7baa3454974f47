"""Chapter 3 experiments: quick variants in the default run, full scale behind ``slow``."""

from __future__ import annotations

import pytest

from lfd_agents.experiments.rhythmic import methods as chapter3
from lfd_envs.domains.wiping.bundle import wiping_starts
from lfd_envs.domains.wiping.dataset import make_rhythmic_dataset


@pytest.fixture(scope="module")
def polishing():
    return make_rhythmic_dataset("polishing", seed=0, duration=30.0)


def test_table_3_1_quick_fmp_is_closer_to_the_demonstrations() -> None:
    result = chapter3.table_3_1(seeds=(0,), duration=30.0, n_samples=2000)
    mean = result["mean"]
    assert mean["fmp_forward"] <= 0.6 * mean["mult_forward"]
    assert mean["fmp_reverse"] <= 0.6 * mean["mult_reverse"]


def test_toy_point_to_point_fmp_beats_the_rbf_promp() -> None:
    result = chapter3.toy_point_to_point(n_draws=2000)
    assert result["fmp"]["forward_kl"] < result["rbf_promp"]["forward_kl"]
    assert result["fmp"]["reverse_kl"] < result["rbf_promp"]["reverse_kl"]
    assert result["rbf_reconstruction_rmse"] < 0.02  # the RBFs can represent the demonstrations


def test_fmp_returns_to_the_limit_cycle_and_promp_vm_does_not(polishing) -> None:
    result = chapter3.limit_cycles(polishing)
    fmp, aligned = result["distances"]["FMP"], result["distances"]["ProMP-VM (aligned)"]
    for label in ("10 cm outside", "20 cm outside"):
        assert result["start_distance"][label] > 0.09
        assert fmp[label] < 0.01
        assert aligned[label] > 0.05


def test_sample_mode_varies_more_than_mean_mode(polishing) -> None:
    result = chapter3.generation_spread(polishing, n_steps=200, n_runs=3)
    assert result["sample"]["across_runs_spread"] > 10 * max(
        result["mean"]["across_runs_spread"], 1e-6
    )


def test_fmp_agent_wipes_through_the_runner_quick() -> None:
    starts = wiping_starts()[[0, 3]]  # one over the board, one high outside it
    result = chapter3.wiping_on_robot(seed=0, duration=30.0, starts=starts)
    history = result["history"]
    assert [r.modality.value for r in history.results] == ["demonstration"]
    assert history.eval_costs.shape == (1, 2)
    assert min(result["ink_erased"]) >= 0.9


# ---------------------------------------------------------------- full scale


@pytest.mark.slow
def test_table_3_1_full_scale_acceptance() -> None:
    result = chapter3.table_3_1()
    mean = result["mean"]
    assert mean["fmp_forward"] <= 0.6 * mean["mult_forward"]
    assert mean["fmp_reverse"] <= 0.6 * mean["mult_reverse"]


@pytest.mark.slow
def test_wiping_on_robot_full_scale_acceptance() -> None:
    result = chapter3.wiping_on_robot(seed=0)
    assert min(result["ink_erased"]) >= 0.9


@pytest.mark.slow
def test_generation_spread_full_scale() -> None:
    wiping = make_rhythmic_dataset("wiping", seed=0)
    result = chapter3.generation_spread(wiping)
    assert result["sample"]["cycle_to_cycle_spread"] > result["mean"]["cycle_to_cycle_spread"]
    assert result["sample"]["across_runs_spread"] > result["mean"]["across_runs_spread"]
