"""Imitation, intrinsically-motivated learning and their arbitration (thesis chapter 5).

Three agents on the ask/tell protocol share one :class:`SkillAgent` base: the model
(:class:`~lfd_agents.primitives.movement_model.RobotObjectProMP`) is refitted on every result,
demonstrations and the agent's own executions alike (both record the robot's joints and
the object), and ``predict(goal)`` is the MAP robot movement given the goal.

* :class:`ActiveImitationAgent` (Algorithm 6) asks for demonstrations at the goal of
  highest epistemic entropy of ``p(w_robot | goal)`` (TPE over G, 100 evaluations);
  baselines ``"random"`` (uniform goal) and ``"min-lik"`` (the goal of least likelihood
  under the model's goal marginal, same TPE search).
* :class:`IntrinsicallyMotivatedAgent` (Algorithm 7) executes the robot movement of
  highest ``H_lower(p_ep(w_obj | w_robot)) + beta log p(z)``, searched with TPE over the
  coordinates ``z`` of the first two principal components of the robot weights of the
  data (prior: a normal with the data's mean and spread along each component, i.e. the
  marginal ``p(w_robot)`` projected on that plane); ``p(z)`` is the projected marginal
  of the model. Baseline ``"random"``: a sample of the marginal ``p(w_robot)``.
* :class:`ArbitrationAgent` (Algorithm 8) computes both candidates and the expected
  reduction of the expected epistemic entropy over G (Eqs. 5.2-5.6) that each would
  bring, with the most probable new data point (the thesis's footnote II: the MAP
  demonstration under ``p(w | goal*)``, the MAP outcome under ``p(w | w_robot*)``), each
  by refitting the model on the augmented data; it chooses the larger. Baseline:
  ``choice="random"`` with a given probability of intrinsic motivation.

Choices the thesis leaves open:

* ``beta = d_obj / 2`` (45 for 3 object dimensions x 30 bases) in Eq. 5.1 with the
  *log*-density: the entropy of the ``d_obj``-dimensional epistemic part grows like
  ``(d_obj / 2) log Delta^2`` away from the data, so scaling the log-density of the
  2-D projection by ``d_obj / 2`` compares both in nats per object dimension; the sum
  then peaks about 1.4 standard deviations from the data, exploring near it as the
  information-density method intends. A plain density (``beta p``) is not comparable
  across units.
* The expectation of Eq. 5.2 is the mean over a regular ``n x n`` grid of G (``n = 6``).
* The goal of an execution (its reset context, which only sets where the cost is
  measured) is the model's predicted final object position, clipped into G.
* Executed movements are clipped to the joint limits.
* The robot part a model is fitted on is the movement that was *commanded* (``fit_on=
  "commanded"``, the default): the oracle's commands for a demonstration, the agent's
  own movement for an execution; the object part is always recorded. The recorded
  joints trail the commands (the joint servo's lag: replaying the recorded joints of the
  throwing demonstrations costs 0.0095 m against the oracle's 0.0075), and the agent
  commands what it predicts, so fitting the recorded joints would teach it the lag too.
  ``fit_on="recorded"`` is the thesis's choice (the recorded trajectory, robot and object);
  a result without a commanded movement is fitted as recorded either way.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import clone

from lfd_agents._validation import check_params, seed_from
from lfd_agents.core.protocol import BaseAgent, Modality, Result
from lfd_agents.maths.search import Score, SearchSpace, maximise
from lfd_agents.primitives.movement_model import RobotObjectProMP
from lfd_envs.context_box import ContextBox
from lfd_envs.records import Trajectory

IMITATION_STRATEGIES = ("active", "random", "min-lik")
INTRINSIC_STRATEGIES = ("active", "random")
#: What a model's robot part is fitted on (see the module docstring).
FIT_SOURCES = ("commanded", "recorded")


class SkillAgent(BaseAgent):
    """Data, model and both modalities' proposals (see the module docstring).

    Parameters
    ----------
    goal_low, goal_high : array-like of shape (n_goal,)
        The goal space G.
    columns : sequence of str
        Recorded columns of a trajectory, the robot's first (e.g. 7 joints then the
        object's x, y, z).
    n_robot_dims : int
        How many of ``columns`` are the robot's.
    time : array-like of shape (T,)
        Sample times of the model's trajectories (results are resampled there).
    model : RobotObjectProMP, optional
        Cloned at every fit (thesis chapter 5 defaults when omitted).
    n_evaluations : int, default 100
        TPE evaluations per search.
    entropy_grid : int, default 6
        Goals per side of the grid of Eq. 5.2.
    robot_low, robot_high : array-like of shape (n_robot,), optional
        Bounds executed and predicted robot movements are clipped to.
    beta : float, optional
        Information-density weight of Eq. 5.1 (default ``d_obj / 2``).
    imitation : {"active", "random", "min-lik"}, default "active"
    intrinsic : {"active", "random"}, default "active"
    fit_on : {"commanded", "recorded"}, default "commanded"
        The robot part of each result the model is fitted on: the commanded movement
        (where the result has one) or, as in the thesis, the recorded joints.
    random_state : int, numpy Generator or None

    The goal space, ``columns``, ``n_robot_dims`` and ``time`` declare the agent's task
    and are checked at construction; the other hyperparameters are stored unchanged
    and validated when used (``ask``, ``tell``, ``add_results``, ``predict``),
    scikit-learn's way.
    """

    def __init__(
        self,
        *,
        goal_low: ArrayLike,
        goal_high: ArrayLike,
        columns: Sequence[str],
        n_robot_dims: int,
        time: ArrayLike,
        model: RobotObjectProMP | None = None,
        n_evaluations: int = 100,
        entropy_grid: int = 6,
        robot_low: ArrayLike | None = None,
        robot_high: ArrayLike | None = None,
        beta: float | None = None,
        imitation: str = "active",
        intrinsic: str = "active",
        fit_on: str = "commanded",
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        super().__init__(random_state=random_state)
        self.goal_box = ContextBox(goal_low, goal_high, owner=type(self).__name__, name="goal")
        self.goal_low, self.goal_high = self.goal_box.low, self.goal_box.high
        self.columns = tuple(columns)
        if not 0 < n_robot_dims < len(self.columns):
            raise ValueError(
                f"n_robot_dims must be in [1, {len(self.columns) - 1}], found {n_robot_dims}"
            )
        self.n_robot_dims = int(n_robot_dims)
        self.time = np.asarray(time, dtype=np.float64)
        if self.time.ndim != 1 or self.time.size < 2 or np.any(np.diff(self.time) <= 0):
            raise ValueError("time must be increasing sample times (T >= 2)")
        self.model = RobotObjectProMP(n_robot_dims=n_robot_dims) if model is None else model
        self.n_evaluations = n_evaluations
        self.entropy_grid = entropy_grid
        self.robot_low = robot_low
        self.robot_high = robot_high
        self.beta = beta
        self.imitation = imitation
        self.intrinsic = intrinsic
        self.fit_on = fit_on

    def _validate_params(self) -> None:
        check_params(
            self,
            counts=("n_evaluations", "entropy_grid"),
            nonnegative=("beta",),
            choices={
                "imitation": IMITATION_STRATEGIES,
                "intrinsic": INTRINSIC_STRATEGIES,
                "fit_on": FIT_SOURCES,
            },
            optional=("beta",),
        )

    # -------------------------------------------------------------- data
    @property
    def robot_columns(self) -> tuple[str, ...]:
        """The robot's columns (those a movement is made of)."""
        return self.columns[: self.n_robot_dims]

    @property
    def context_box(self) -> ContextBox:
        """The goal space G (demonstrations outside it are refused)."""
        return self.goal_box

    @property
    def movement_columns(self) -> tuple[str, ...]:
        """The robot's columns: a demonstration's declared movement must be these."""
        return self.robot_columns

    def _check_result(self, result: Result) -> None:
        if not result.trajectory.has(self.columns):
            raise ValueError(
                f"a result lacks the columns {self.columns}; it has {result.trajectory.columns}"
            )

    def trajectories(self) -> NDArray[np.float64]:
        """Every result's fitted trajectory on :attr:`time`, shape (n, T, D).

        The recorded trajectory, its robot columns replaced by the commanded movement's
        where ``fit_on="commanded"`` and the result has one (see the module docstring).
        """
        self._validate_params()
        rows = []
        for result in self.results_:
            recorded = result.trajectory.select(self.columns).resample(self.time).values
            commanded = result.rollout.commanded
            if self.fit_on == "commanded" and commanded is not None:
                if not commanded.has(self.robot_columns):
                    raise ValueError(
                        f"a result's commanded movement lacks the robot columns "
                        f"{self.robot_columns}; it has {commanded.columns}"
                    )
                robot = commanded.select(self.robot_columns).resample(self.time).values
                recorded = np.concatenate([robot, recorded[:, self.n_robot_dims :]], axis=1)
            rows.append(recorded)
        return np.array(rows).reshape(-1, self.time.size, len(self.columns))

    def _learn(self, results: list[Result]) -> None:
        data = self.trajectories()
        if len(data) >= 2:
            seed = seed_from(self.random_state)
            self.model_ = clone(self.model).set_params(random_state=seed).fit(data)

    @property
    def fitted(self) -> bool:
        """Whether there was enough data (2 results) for a model."""
        return hasattr(self, "model_")

    def _require_model(self) -> RobotObjectProMP:
        if not self.fitted:
            raise RuntimeError(f"{type(self).__name__} needs at least 2 results before this")
        return self.model_

    def _beta(self) -> float:
        model = self._require_model()
        return float(model.object_indices.size / 2 if self.beta is None else self.beta)

    # ------------------------------------------------------------ search
    def imitation_request(self) -> tuple[NDArray[np.float64], dict[str, Any]]:
        """The goal to ask a demonstration for, and why (Algorithm 6 or a baseline)."""
        space = SearchSpace.box(self.goal_box)
        if self.imitation == "random" or not self.fitted:
            found = maximise(None, method="uniform", rng=self.rng_, space=space)
            return found.point, {"strategy": "random" if self.fitted else "random (no model yet)"}
        model = self._require_model()
        score: Score
        if self.imitation == "active":
            score = model.goal_entropy
        else:
            marginal = model.goal_marginal()

            def least_likely(goals: NDArray[np.float64]) -> NDArray[np.float64]:
                return -marginal.log_pdf(goals)

            score = least_likely

        found = maximise(
            score, method="tpe", rng=self.rng_, space=space, n_evaluations=int(self.n_evaluations)
        )
        return found.point, {"strategy": self.imitation, "score": found.score}

    def intrinsic_request(self) -> tuple[NDArray[np.float64], dict[str, Any]]:
        """The robot weights to execute, and why (Algorithm 7 or the random baseline)."""
        model = self._require_model()
        robot = model.training_weights_[:, model.robot_indices]
        if self.intrinsic == "random":
            sample = model.robot_marginal().sample(1, self.rng_)[0]
            return sample, {"strategy": "random"}
        centre = robot.mean(axis=0)
        _, _, vt = np.linalg.svd(robot - centre, full_matrices=False)
        plane = vt[:2] if len(vt) >= 2 else np.vstack([vt[:1], np.zeros_like(vt[:1])])
        projected = (robot - centre) @ plane.T
        spread = np.maximum(projected.std(axis=0), 1e-6)
        marginal = model.robot_marginal().linear_map(plane)
        marginal = type(marginal)(
            marginal.weights, marginal.means - plane @ centre, marginal.scales, marginal.dofs
        )
        beta = self._beta()

        def score(z: NDArray[np.float64]) -> NDArray[np.float64]:
            w = centre + z[0] @ plane
            return np.array([float(model.object_entropy(w)[0] + beta * marginal.log_pdf(z)[0])])

        found = maximise(
            score,
            method="tpe",
            rng=self.rng_,
            space=SearchSpace.normal(projected.mean(axis=0), spread),
            n_evaluations=int(self.n_evaluations),
        )
        z = found.point
        return centre + z @ plane, {"strategy": "active", "score": found.score, "pca": z.tolist()}

    # -------------------------------------------------------- arbitration
    def expected_entropy(self, model: RobotObjectProMP | None = None) -> float:
        """Eq. 5.2 on the agent's grid of G."""
        model = self._require_model() if model is None else model
        return model.expected_entropy(self.goal_box.grid(int(self.entropy_grid)))

    def expected_reduction(self, w_new: ArrayLike) -> float:
        """Eq. 5.3: ``EE(W) - EE(W + w_new)``, refitting the model on the augmented data."""
        model = self._require_model()
        return self.expected_entropy(model) - self.expected_entropy(model.refit_with(w_new))

    # --------------------------------------------------------- queries
    def _demonstration(
        self, extra: Mapping[str, Any] | None = None
    ) -> tuple[Modality, NDArray[np.float64], None, dict[str, Any]]:
        goal, info = self.imitation_request()
        return (
            Modality.DEMONSTRATION,
            goal,
            None,
            {"modality": "imitation", **info, **(extra or {})},
        )

    def _execution(
        self, w_robot: NDArray[np.float64], info: Mapping[str, Any]
    ) -> tuple[Modality, NDArray[np.float64], Trajectory, dict[str, Any]]:
        model = self._require_model()
        outcome = model.trajectory(model.full_weights_for_robot(w_robot))
        goal_dims = [self.n_robot_dims + int(d) for d in model.goal_dims]
        goal = np.clip(outcome[-1, goal_dims], self.goal_low, self.goal_high)
        movement = self._movement(model.trajectory(w_robot))
        return Modality.EXECUTION, goal, movement, {"modality": "intrinsic", **info}

    def _movement(self, values: NDArray[np.float64]) -> Trajectory:
        if self.robot_low is not None or self.robot_high is not None:
            values = np.clip(values, self.robot_low, self.robot_high)
        return Trajectory(self.time, values, self.robot_columns)

    def predict(self, context: ArrayLike, *, extrapolate: bool = False) -> Trajectory:
        """The MAP robot movement that brings the object to the goal ``context``.

        The goal must lie in the goal space G unless ``extrapolate=True``.
        """
        model = self._require_model()
        goal = self._predict_context(context, extrapolate=extrapolate)
        return self._movement(model.trajectory(model.robot_weights_for_goal(goal)))


class ActiveImitationAgent(SkillAgent):
    """Only demonstrations, at goals chosen by ``imitation`` (Algorithm 6 or a baseline)."""

    def _propose(self) -> tuple[Modality, NDArray[np.float64], None, dict[str, Any]]:
        return self._demonstration()


class IntrinsicallyMotivatedAgent(SkillAgent):
    """Only its own executions, chosen by ``intrinsic`` (Algorithm 7 or the random baseline).

    It needs 2 results (e.g. initial demonstrations) before its first request.
    """

    def _propose(self) -> tuple[Modality, NDArray[np.float64], Trajectory, dict[str, Any]]:
        w_robot, info = self.intrinsic_request()
        return self._execution(w_robot, info)


class ArbitrationAgent(SkillAgent):
    """Chooses imitation or intrinsic motivation at every request (Algorithm 8).

    Parameters
    ----------
    choice : {"active", "random"}, default "active"
        ``"active"``: the modality whose most probable new data point reduces the
        expected epistemic entropy more; ``"random"``: intrinsic motivation with
        probability ``p_intrinsic``.
    p_intrinsic : float, default 0.36
        Used by ``choice="random"`` (the thesis's measured share; pass the share your
        active runs measured).
    demonstration_cost, execution_cost : float, default 1.0
        What a demonstration costs the teacher and an autonomous trial costs (any common
        unit, e.g. minutes). ``choice="active"`` compares the expected entropy reductions
        *per unit of cost*: imitation when ``EER_imitation / demonstration_cost >
        EER_intrinsic / execution_cost`` (thesis 6.1.3's open question; equal costs are
        the thesis's rule, Algorithm 8).
    **kwargs
        Of :class:`SkillAgent`.
    """

    def __init__(
        self,
        *,
        choice: str = "active",
        p_intrinsic: float = 0.36,
        demonstration_cost: float = 1.0,
        execution_cost: float = 1.0,
        **kwargs: Any,
    ) -> None:
        super().__init__(**kwargs)
        self.choice = choice
        self.p_intrinsic = p_intrinsic
        self.demonstration_cost = demonstration_cost
        self.execution_cost = execution_cost

    def _validate_params(self) -> None:
        super()._validate_params()
        check_params(
            self,
            fractions=("p_intrinsic",),
            positive=("demonstration_cost", "execution_cost"),
            choices={"choice": ("active", "random")},
        )

    def _propose(self) -> tuple[Modality, NDArray[np.float64], Trajectory | None, dict[str, Any]]:
        if not self.fitted:
            return self._demonstration({"choice": "no model yet"})
        if self.choice == "random":
            if self.rng_.uniform() < self.p_intrinsic:
                w_robot, info = self.intrinsic_request()
                return self._execution(w_robot, {**info, "choice": "random"})
            return self._demonstration({"choice": "random"})
        model = self._require_model()
        goal, imitation_info = self.imitation_request()
        w_robot, intrinsic_info = self.intrinsic_request()
        eer_imitation = self.expected_reduction(model.full_weights_for_goal(goal))
        eer_intrinsic = self.expected_reduction(model.full_weights_for_robot(w_robot))
        scores = {
            "eer_imitation": eer_imitation,
            "eer_intrinsic": eer_intrinsic,
            "choice": "active",
        }
        if eer_imitation / self.demonstration_cost > eer_intrinsic / self.execution_cost:
            info = {"modality": "imitation", **imitation_info, **scores}
            return Modality.DEMONSTRATION, goal, None, info
        return self._execution(w_robot, {**intrinsic_info, **scores})


__all__ = [
    "ActiveImitationAgent",
    "ArbitrationAgent",
    "IntrinsicallyMotivatedAgent",
    "SkillAgent",
]
