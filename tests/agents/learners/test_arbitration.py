"""Chapter 5: via-point conditioning, expected entropy reduction and the three agents."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

from lfd_agents import Result
from lfd_agents.core.protocol import Modality
from lfd_agents.experiments.throwing.methods import policy_task_cost
from lfd_agents.learners.arbitration import (
    ActiveImitationAgent,
    ArbitrationAgent,
    IntrinsicallyMotivatedAgent,
)
from lfd_agents.maths.student_t import TMixture
from lfd_envs.domains.throwing.task import final_position
from lfd_envs.records import Rollout, Trajectory
from tests._toy_skill import GOAL_HIGH, GOAL_LOW, skill_agent, skill_demonstration

TIME = np.linspace(0.0, 1.0, 60)


def demonstration(goal: np.ndarray, query=None) -> Result:
    return skill_demonstration(goal, TIME, query)


def agent(cls=ActiveImitationAgent, **kwargs):
    return skill_agent(cls, TIME, n_basis=10, n_evaluations=25, **kwargs)


# ------------------------------------------------------------------- maths


def test_via_point_conditioning_equals_the_explicit_linear_transform() -> None:
    """Condition [H x, x] jointly built by hand on its first block vs condition_linear."""
    rng = np.random.default_rng(0)
    K, d, p = 2, 5, 2
    weights = np.array([0.3, 0.7])
    means = rng.normal(size=(K, d))
    scales = np.array(
        [(lambda a: a @ a.T / d + 0.3 * np.eye(d))(rng.normal(size=(d, d))) for _ in range(K)]
    )
    dofs = np.array([6.0, 9.0])
    h = rng.normal(size=(p, d))
    mixture = TMixture(weights, means, scales, dofs)
    y = rng.normal(size=(4, p))
    linear = mixture.condition_linear(h, y)
    augmented_means = np.hstack([means @ h.T, means])
    augmented_scales = np.array(
        [np.block([[h @ s @ h.T, h @ s], [s @ h.T, s]]) + 1e-12 * np.eye(p + d) for s in scales]
    )
    brute = TMixture(weights, augmented_means, augmented_scales, dofs).condition(np.arange(p), y)
    np.testing.assert_allclose(linear.weights, brute.weights, rtol=1e-6)
    np.testing.assert_allclose(linear.means, brute.means, atol=1e-6)
    np.testing.assert_allclose(linear.scales(), brute.scales(), atol=1e-6)
    # And against Monte Carlo: samples whose H x is near a likely y0.
    y0 = h @ means[1] + 0.2
    samples = mixture.sample(2_000_000, rng)
    near = samples[np.linalg.norm(samples @ h.T - y0, axis=1) < 0.15]
    conditional = mixture.condition_linear(h, y0).at(0)
    mean = conditional.weights @ conditional.means
    assert len(near) > 1500
    standard_error = near.std(axis=0) / np.sqrt(len(near))
    np.testing.assert_array_less(np.abs(near.mean(axis=0) - mean), 5 * standard_error + 0.02)


def test_goal_marginal_is_the_linear_map_of_the_model() -> None:
    learner = agent()
    learner.add_results([demonstration(np.array(g)) for g in ([0.5, 0.2], [1.5, -0.3], [1.0, 0.6])])
    model = learner.model_
    marginal = model.goal_marginal()
    h = model.goal_observation()
    np.testing.assert_allclose(marginal.means, model.mixture_.means @ h.T)
    # The MAP movement for a demonstrated goal ends the object at that goal.
    final = model.trajectory(model.full_weights_for_goal([1.5, -0.3]))[-1, 2:]
    np.testing.assert_allclose(final, [1.5, -0.3], atol=0.02)


def test_expected_entropy_reduction_is_smaller_in_a_dense_region() -> None:
    rng = np.random.default_rng(1)
    cluster = np.column_stack([rng.uniform(0.2, 0.6, 8), rng.uniform(-0.8, -0.4, 8)])
    learner = agent()
    learner.add_results([demonstration(g) for g in cluster])
    model = learner.model_
    dense = model.weights(demonstration(np.array([0.4, -0.6])).trajectory.values[None])[0]
    empty = model.weights(demonstration(np.array([1.8, 0.8])).trajectory.values[None])[0]
    assert learner.expected_reduction(dense) < learner.expected_reduction(empty)


# ------------------------------------------------------------------ agents


def test_active_imitation_asks_far_from_the_demonstrations() -> None:
    learner = agent()
    learner.add_results(
        [demonstration(np.array([0.3, -0.7])), demonstration(np.array([0.5, -0.5]))]
    )
    query = learner.ask()
    assert query.modality is Modality.DEMONSTRATION
    assert query.info["modality"] == "imitation" and query.info["strategy"] == "active"
    assert np.linalg.norm(query.context - [0.4, -0.6]) > 0.8
    assert np.all((query.context >= GOAL_LOW) & (query.context <= GOAL_HIGH))
    prediction = learner.predict([1.0, 0.0])
    assert prediction.columns == ("q1", "q2") and prediction.values.shape == (60, 2)


@pytest.mark.parametrize("strategy", ["random", "min-lik"])
def test_imitation_baselines_stay_in_the_goal_space(strategy: str) -> None:
    learner = agent(imitation=strategy)
    learner.add_results(
        [demonstration(np.array([0.3, -0.7])), demonstration(np.array([0.5, -0.5]))]
    )
    for _ in range(3):
        query = learner.ask()
        assert np.all((query.context >= GOAL_LOW) & (query.context <= GOAL_HIGH))
        learner.tell(demonstration(query.context, query))
    assert [q.info["strategy"] for q in (r.query for r in learner.results_[2:])] == [strategy] * 3


@pytest.mark.parametrize("strategy", ["active", "random"])
def test_intrinsic_agent_executes_a_movement_clipped_to_the_robot_bounds(strategy: str) -> None:
    learner = agent(
        IntrinsicallyMotivatedAgent,
        intrinsic=strategy,
        robot_low=[-0.5, -0.5],
        robot_high=[1.0, 0.3],
    )
    learner.add_results([demonstration(np.array(g)) for g in ([0.3, -0.7], [1.5, 0.5], [1.0, 0.0])])
    query = learner.ask()
    assert query.modality is Modality.EXECUTION and query.info["modality"] == "intrinsic"
    assert query.trajectory is not None and query.trajectory.columns == ("q1", "q2")
    assert np.all(query.trajectory.values >= [-0.5, -0.5]) and np.all(
        query.trajectory.values <= [1.0, 0.3]
    )
    assert np.all((query.context >= GOAL_LOW) & (query.context <= GOAL_HIGH))
    if strategy == "active":
        assert "score" in query.info and len(query.info["pca"]) == 2


def test_arbitration_records_both_reductions_and_takes_the_larger() -> None:
    learner = agent(ArbitrationAgent)
    learner.add_results([demonstration(np.array(g)) for g in ([0.3, -0.7], [1.5, 0.5], [1.0, 0.0])])
    query = learner.ask()
    info = query.info
    larger = "imitation" if info["eer_imitation"] > info["eer_intrinsic"] else "intrinsic"
    assert info["modality"] == larger
    assert query.modality is (
        Modality.DEMONSTRATION if larger == "imitation" else Modality.EXECUTION
    )
    random_choice = agent(ArbitrationAgent, choice="random", p_intrinsic=1.0)
    random_choice.add_results([demonstration(np.array(g)) for g in ([0.3, -0.7], [1.5, 0.5])])
    assert random_choice.ask().modality is Modality.EXECUTION


def test_the_effort_weighted_arbitration_compares_reductions_per_unit_of_cost(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Imitation when ``EER_imitation / demonstration_cost > EER_intrinsic / execution_cost``.

    The reductions are fixed (imitation 3, intrinsic 1: quotient 3) so that only the rule
    decides: a demonstration costing 2 trials keeps imitation, 4 trials turns to a trial,
    and so do equal costs of 4 and 1 scaled together (only the ratio counts).
    """
    goals = ([0.3, -0.7], [1.5, 0.5], [1.0, 0.0])
    for costs, expected in (((2.0, 1.0), "imitation"), ((4.0, 1.0), "intrinsic"),
                            ((8.0, 2.0), "intrinsic"), ((1.0, 1.0), "imitation")):  # fmt: skip
        learner = agent(ArbitrationAgent, demonstration_cost=costs[0], execution_cost=costs[1])
        learner.add_results([demonstration(np.array(g)) for g in goals])
        answers = iter([3.0, 1.0])  # imitation's reduction is asked first, then intrinsic's
        monkeypatch.setattr(
            learner, "expected_reduction", lambda weights, answers=answers: next(answers)
        )
        query = learner.ask()
        assert query.info["modality"] == expected, costs
        assert (query.info["eer_imitation"], query.info["eer_intrinsic"]) == (3.0, 1.0)
    with pytest.raises(ValueError, match="demonstration_cost must be"):
        agent(ArbitrationAgent, demonstration_cost=0.0).ask()


def test_the_model_fits_the_commanded_robot_part_and_the_recorded_object() -> None:
    goals = [np.array([0.5, 0.2]), np.array([1.0, -0.2]), np.array([0.8, 0.0])]
    results = []
    for goal in goals:
        recorded = demonstration(goal).rollout
        # The commands lead the recorded joints by a fixed offset (a lagging servo).
        joints = recorded.trajectory.values[:, :2] + 0.1
        commanded = Trajectory(TIME, joints, recorded.trajectory.columns[:2])
        rollout = Rollout(goal, recorded.trajectory, 0.0, commanded=commanded)
        results.append(Result(None, rollout))
    by_default, as_thesis = agent(), agent(fit_on="recorded")
    for learner in (by_default, as_thesis):
        learner.add_results(results)
    fitted, recorded = by_default.trajectories(), as_thesis.trajectories()
    np.testing.assert_allclose(fitted[:, :, :2], recorded[:, :, :2] + 0.1, atol=1e-12)
    np.testing.assert_array_equal(fitted[:, :, 2:], recorded[:, :, 2:])  # the object: recorded
    # A result without a commanded movement is fitted as recorded.
    plain = agent()
    plain.add_results([demonstration(g) for g in goals])
    np.testing.assert_array_equal(plain.trajectories(), recorded)
    with pytest.raises(ValueError, match="fit_on"):
        agent(fit_on="both").add_results(results)


def test_agent_validation() -> None:
    # Hyperparameters are validated when used (scikit-learn's way): here at the first ask.
    with pytest.raises(ValueError, match="imitation must be one of"):
        agent(imitation="best").ask()
    with pytest.raises(ValueError, match=r"choice must be one of \('active', 'random'\)"):
        agent(ArbitrationAgent, choice="sometimes").ask()
    with pytest.raises(ValueError, match="p_intrinsic must be in"):
        agent(ArbitrationAgent, p_intrinsic=1.5).ask()
    learner = agent(IntrinsicallyMotivatedAgent)
    with pytest.raises(RuntimeError, match="needs at least 2 results"):
        learner.ask()
    imitation = agent()
    assert imitation.ask().info["strategy"] == "random (no model yet)"
    with pytest.raises(RuntimeError, match="needs at least 2 results"):
        imitation.predict([1.0, 0.0])
    bad = Result(
        None, Rollout(np.array([1.0, 0.0]), Trajectory(TIME, np.zeros((60, 2)), ("a", "b")), 0.0)
    )
    with pytest.raises(ValueError, match="lacks the movement columns"):
        imitation.add_results([bad])
    assert imitation.results_ == []


# ----------------------------------------------------------------- scripts


def test_policy_task_cost_executes_every_goal() -> None:
    env = gym.make("lfd/PandaThrowing-v1")
    goals = np.array([[0.4, 0.0], [0.6, 0.1]])
    oracle = env.unwrapped.oracle
    mean, costs = policy_task_cost(env, oracle.place_movement, goals)
    assert costs.shape == (2,) and mean == pytest.approx(costs.mean())
    assert np.all(costs < 0.01)


def test_the_final_position_is_the_can_at_T_when_it_rests_there() -> None:
    at_T = np.array([[1.0, 0.0, 0.03], [1.0, 0.0, 0.03], [np.nan, np.nan, np.nan]])
    rest = np.array([[1.005, 0.0, 0.033], [1.2, 0.0, 0.033], [0.9, 0.1, 0.033]])
    np.testing.assert_array_equal(final_position(at_T, rest), np.array([at_T[0], rest[1], rest[2]]))
    env = gym.make("lfd/PandaThrowing-v1")
    demonstration = env.unwrapped.oracle.demonstrate([1.1, 0.1], np.random.default_rng(0))
    info = demonstration.info
    rule = {"at T": info["position_at_T"], "resting": info["resting_position"]}
    assert info["final_position"] == rule[info["final_rule"]]
    assert demonstration.task_cost == pytest.approx(
        np.hypot(*(np.asarray(info["final_position"][:2]) - [1.1, 0.1]))
    )
    assert np.isfinite(info["landing_position"]).all()
