"""Acquisitions beside the maximum entropy: their scores against independent evidence."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate
from scipy.stats import norm

from lfd_agents import ActiveProMPAgent, BayesianProMP, Result
from lfd_agents.learners.acquisitions import (
    Acquisition,
    feasible_probability,
    kernel_log_density,
    model_entropy,
)
from lfd_agents.learners.active import EpistemicEntropy, GPVariance
from lfd_envs.records import Rollout

from .test_active import TIME, teacher

GRID = np.stack(np.meshgrid(*[np.linspace(0.05, 1.0, 9)] * 2, indexing="ij"), -1).reshape(-1, 2)


def data(n: int = 6, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    contexts = np.random.default_rng(seed).uniform(0.05, 1.0, (n, 2))
    return contexts, np.array([teacher(c).values for c in contexts])


def test_the_kernel_density_is_normalised_and_has_the_closed_form_at_one_centre() -> None:
    centres = np.array([[0.2], [0.5], [0.55]])
    mass, _ = integrate.quad(
        lambda x: np.exp(kernel_log_density(np.array([[x]]), centres, 0.1))[0], -2, 3
    )
    assert mass == pytest.approx(1.0, abs=1e-8)
    one = np.array([[0.3, 0.7]])
    found = kernel_log_density(np.array([[0.4, 0.7]]), one, 0.2)[0]
    assert found == pytest.approx(norm.logpdf(0.4, 0.3, 0.2) + norm.logpdf(0.7, 0.7, 0.2))


def test_feasibility_is_the_kernel_share_of_successes_with_a_uniform_prior() -> None:
    asked = np.array([[0.0, 0.0], [1.0, 0.0]])
    success = np.array([True, False])
    far, at_success, at_failure = feasible_probability(
        np.array([[50.0, 50.0], [0.0, 0.0], [1.0, 0.0]]), asked, success, 0.1
    )
    assert far == pytest.approx(0.5)
    kernel = np.exp(-0.5 / 0.1**2)  # the other answer, 1 away
    assert at_success == pytest.approx(2.0 / (3.0 + kernel))
    assert at_failure == pytest.approx((1.0 + kernel) / (3.0 + kernel))


@pytest.mark.parametrize("model", ["mode", "mean", "gp"])
def test_uncertainty_and_density_scores_are_the_models_entropy_plus_the_log_density(
    model: str,
) -> None:
    C, Y = data()
    base = GPVariance() if model == "gp" else EpistemicEntropy(BayesianProMP(prediction=model))
    uncertainty = Acquisition(base, "uncertainty", random_state=0).fit(C, Y)
    density = Acquisition(base, "density", contexts=GRID, beta=2.0, random_state=0).fit(C, Y)
    entropy = uncertainty.score(GRID)
    np.testing.assert_allclose(entropy, model_entropy(uncertainty.model_, GRID))
    expected = entropy + 2.0 * kernel_log_density(GRID, GRID, 0.1)
    np.testing.assert_allclose(density.score(GRID), expected)
    if model == "gp":  # the GP's entropy: D / 2 log(2 pi e s^2) from its own std
        _, std = uncertainty.model_.gp_.predict(GRID, return_std=True)
        variance = std**2 if std.ndim == 1 else (std**2).mean(axis=1)
        np.testing.assert_allclose(entropy, 0.5 * Y[0].size * np.log(2 * np.pi * np.e * variance))
    else:  # the prediction follows the model's choice
        c = GRID[10]
        np.testing.assert_allclose(
            uncertainty.predict(c), uncertainty.model_.model_.predict(c), atol=0
        )


@pytest.mark.parametrize("model", ["mode", "gp"])
def test_lookahead_is_the_reduction_of_the_mean_entropy_after_refitting_by_hand(
    model: str,
) -> None:
    C, Y = data()
    base = GPVariance() if model == "gp" else EpistemicEntropy(BayesianProMP())
    strategy = Acquisition(base, "lookahead", contexts=GRID, n_lookahead=3, random_state=4)
    strategy.fit(C, Y)
    scores = strategy.score(GRID)
    entropy = model_entropy(strategy.model_, GRID)
    top = np.argsort(-entropy, kind="stable")[:3]
    assert np.all(np.isinf(np.delete(scores, top))) and np.all(np.isfinite(scores[top]))
    k = top[0]  # by hand: the prediction added as a demonstration, the same seed
    guess = strategy.model_.predict(GRID[k])
    refit = EpistemicEntropy(BayesianProMP()) if model == "mode" else GPVariance()
    refit.set_params(random_state=strategy.seed_).fit(
        np.vstack([C, GRID[k]]), np.vstack([Y, guess[None]])
    )
    before = np.mean(model_entropy(strategy.model_, GRID))
    assert scores[k] == pytest.approx(before - np.mean(model_entropy(refit, GRID)))
    if model == "gp":  # a GP's variance only falls with data
        assert np.all(scores[top] > 0)


def test_feasibility_aware_agent_turns_away_from_where_the_teacher_failed() -> None:
    """The teacher fails (cost 5) at every context with c0 > 0.7: the agent learns it."""

    def answer(context: np.ndarray, query=None) -> Result:
        cost = 5.0 if context[0] > 0.7 else 0.1
        return Result(query, Rollout(context, teacher(context), cost))

    agent = ActiveProMPAgent(
        Acquisition(EpistemicEntropy(), "feasibility", bandwidth=0.15),
        context_low=np.full(2, 0.05),
        context_high=np.ones(2),
        candidates=GRID,
        columns=("tilt",),
        random_state=0,
    )
    initial = np.array([[0.1, 0.1], [0.9, 0.9], [0.95, 0.2], [0.85, 0.5], [0.3, 0.8]])
    agent.add_results([answer(c) for c in initial])
    strategy = agent.strategy_
    np.testing.assert_array_equal(strategy.success_, initial[:, 0] <= 0.7)
    plain = model_entropy(strategy.model_, GRID)
    bonus = strategy.score(GRID) - plain
    assert bonus[GRID[:, 0] > 0.8].mean() < bonus[GRID[:, 0] < 0.4].mean()
    asked = []
    for _ in range(4):
        query = agent.ask()
        asked.append(query.context)
        agent.tell(answer(query.context, query))
    assert agent.strategy.name == "active-feasibility"
    assert len(asked) == 4 and agent.results_[-1].query.info["strategy"] == "active-feasibility"


def test_random_acquisition_asks_uniformly_on_any_model() -> None:
    strategy = Acquisition(GPVariance(), "random")
    assert strategy.uniform and not Acquisition(GPVariance()).uniform
    C, Y = data()
    np.testing.assert_array_equal(strategy.fit(C, Y).score(GRID), np.zeros(len(GRID)))


def test_acquisition_errors_name_the_argument_and_the_fix() -> None:
    C, Y = data()
    with pytest.raises(ValueError, match="acquisition must be one of"):
        Acquisition(GPVariance(), "maximum").fit(C, Y)
    with pytest.raises(ValueError, match="'density' acquisition needs contexts"):
        Acquisition(GPVariance(), "density").fit(C, Y)
    with pytest.raises(ValueError, match="needs the teacher's costs"):
        Acquisition(GPVariance(), "feasibility").fit(C, Y)
    with pytest.raises(ValueError, match=r"costs has shape \(2,\), expected \(6,\)"):
        Acquisition(GPVariance(), "feasibility").fit(C, Y, costs=[1.0, 2.0])
    with pytest.raises(TypeError, match="model must be an EpistemicEntropy or a GPVariance"):
        Acquisition("gp", "uncertainty").fit(C, Y)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="contexts must be a finite"):
        Acquisition(GPVariance(), "lookahead", contexts=np.full((3, 2), np.nan)).fit(C, Y)
    assert TIME.size == Y.shape[1]


def test_the_uncertainty_cell_of_the_bgmm_asks_as_the_thesiss_active_strategy() -> None:
    """``Acquisition(EpistemicEntropy(), "uncertainty")`` = ``"active"``: same requests."""
    from lfd_agents.learners.active import make_strategy

    def agent(strategy):
        return ActiveProMPAgent(
            strategy, context_low=np.full(2, 0.05), context_high=np.ones(2),
            candidates=GRID, columns=("tilt",), random_state=3,
        )  # fmt: skip

    asked = []
    for strategy in (make_strategy("active"), Acquisition(EpistemicEntropy(), "uncertainty")):
        learner = agent(strategy)
        learner.add_results([Result(None, Rollout(c, teacher(c), 0.0)) for c in GRID[[0, 80]]])
        contexts = []
        for _ in range(4):
            query = learner.ask()
            contexts.append(query.context)
            learner.tell(Result(query, Rollout(query.context, teacher(query.context), 0.0)))
        asked.append(np.array(contexts))
    np.testing.assert_array_equal(asked[0], asked[1])


def test_every_study_cell_builds_the_strategy_its_name_says() -> None:
    from lfd_agents.experiments.pouring.methods import (
        FEASIBLE_COST,
        MODEL_VARIANTS,
        STUDY_CELLS,
        study_strategy,
    )

    class Setup:  # what study_strategy reads
        test_contexts = GRID[:5]
        entropy_contexts = GRID

    for cell in STUDY_CELLS:
        strategy = study_strategy(Setup(), cell)  # type: ignore[arg-type]
        model, acquisition = cell.split("-", 1)
        assert strategy.acquisition == acquisition and strategy.feasible_cost == FEASIBLE_COST
        expected = GRID if acquisition == "lookahead" else GRID[:5]
        np.testing.assert_array_equal(strategy.contexts, expected)
        if model == "gp":
            assert isinstance(strategy.model, GPVariance)
        else:
            params = strategy.model.model.get_params()
            assert params["prediction"] == (model if model in ("mode", "mean") else "mode")
            for key, value in MODEL_VARIANTS.get(model, {}).items():
                assert params[key] == value
    with pytest.raises(ValueError, match="unknown study cell"):
        study_strategy(Setup(), "mode-best")  # type: ignore[arg-type]
