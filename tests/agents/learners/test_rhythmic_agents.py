"""FMPAgent and ProMPAgent on the ask/tell protocol."""

from __future__ import annotations

import numpy as np
import pytest

from lfd_agents import FMPAgent, FourierMP, Modality, ProMP, ProMPAgent, Result
from lfd_agents.primitives.promp import promp_vm_mixture
from lfd_envs.domains.wiping.dataset import make_rhythmic_dataset
from lfd_envs.records import TCP_POSITION_COLUMNS, Rollout


@pytest.fixture(scope="module")
def demonstration() -> Result:
    dataset = make_rhythmic_dataset("polishing", seed=2, duration=30.0)
    return Result(
        None,
        Rollout(
            dataset.metadata["start"],
            dataset.recording,
            dataset.metadata["task_cost"],
            {"lead_in": 5.0},
        ),
    )


@pytest.mark.parametrize(
    "make",
    [lambda: FMPAgent(FourierMP(n_components=5), n_steps=150), lambda: ProMPAgent(n_steps=150)],
)
def test_agents_ask_for_a_demonstration_learn_windows_and_predict(
    make, demonstration: Result
) -> None:
    agent = make()
    query = agent.ask()
    assert query.modality is Modality.DEMONSTRATION and query.context is None
    agent.tell(
        Result(
            query, Rollout(demonstration.context, demonstration.trajectory, 0.0, demonstration.info)
        )
    )
    # 30 s after the 5 s lead-in at 20 Hz: 601 samples -> 49 windows of 120.
    assert agent.windows_.shape == (49, 120, 3)
    start = np.array([0.5, 0.05, 0.1])
    movement = agent.predict(start)
    assert movement.columns == TCP_POSITION_COLUMNS and movement.n_steps == 150
    np.testing.assert_allclose(np.diff(movement.time), 0.05)
    # Starts at the context (ProMP conditioning with observation noise: within 1 cm).
    np.testing.assert_allclose(movement.values[0], start, atol=0.01)
    np.testing.assert_array_equal(agent.predict(start).values, movement.values)  # no side effects
    assert len(agent.results_) == 1


def test_predict_before_learning_fails_clearly() -> None:
    from sklearn.exceptions import NotFittedError

    with pytest.raises(NotFittedError):
        FMPAgent().predict([0.5, 0.0, 0.1])


def test_each_agent_brings_its_default_estimator_and_the_base_needs_one() -> None:
    from lfd_agents.learners.rhythmic import RhythmicAgent

    fmp_default, promp_default = FMPAgent().estimator, ProMPAgent().estimator
    assert (
        isinstance(fmp_default, FourierMP) and fmp_default.get_params() == FourierMP().get_params()
    )
    assert promp_default.get_params() == promp_vm_mixture().get_params()
    custom = ProMP(n_basis=7)
    assert ProMPAgent(custom, window=60).estimator is custom
    with pytest.raises(TypeError, match="RhythmicAgent needs an estimator"):
        RhythmicAgent()
