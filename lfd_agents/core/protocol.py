"""The ask/tell protocol between learners and the runner.

An agent never sees the simulator and the simulator never sees the agent. The
runner (:func:`lfd_agents.run`) asks the agent what it wants next
(:meth:`Agent.ask` returns a numbered :class:`Query`), obtains it (a demonstration
from the oracle, or an execution of the agent's own movement), and tells the agent
what happened (:meth:`Agent.tell` with a :class:`Result`). Demonstrations that
nobody asked for (the initial ones) enter through :meth:`Agent.add_results`.

Rules, enforced by :class:`BaseAgent`: one tell per ask, in any order; telling an
unknown or an already-told query is an error; a result carries the query it
answers (the same modality, context and trajectory; an execution's commanded
movement is the query's; a result at another context, such as a database's nearest
demonstration, names the context it answers in ``info["requested_context"]``), or
None when nobody asked for it; its task cost is finite; a demonstration lies in the
agent's context box, and ``predict`` outside the box needs ``extrapolate=True``. Every
violation is a ``ValueError`` naming the query (or the unasked result's position).
"""

from __future__ import annotations

import abc
import enum
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.context_box import ContextBox
from lfd_envs.records import Rollout, Trajectory
from lfd_envs.validation import MAX_MAGNITUDE, as_float_array, check_vector


class Modality(enum.Enum):
    """How the agent wants to learn at the next step."""

    #: Ask the teacher for a demonstration at a context.
    DEMONSTRATION = "demonstration"
    #: Execute the agent's own movement and observe the outcome.
    EXECUTION = "execution"


def _readonly_vector(value: ArrayLike | None, name: str) -> NDArray[np.float64] | None:
    if value is None:
        return None
    array = check_vector(np.atleast_1d(as_float_array(value, name=name)), name=name)
    array.setflags(write=False)
    return array


@dataclass(frozen=True, eq=False)
class Query:
    """What an agent asks for; created by :meth:`BaseAgent.ask`, never by hand.

    Attributes
    ----------
    number : int
        0, 1, 2, ... in the order of asking.
    modality : Modality
        DEMONSTRATION or EXECUTION.
    context : ndarray of shape (n_context,) or None
        The context to demonstrate or execute at (None: let the env sample one).
    trajectory : Trajectory or None
        The movement to execute (EXECUTION only).
    info : Mapping[str, Any]
        Why it was asked, e.g. ``{"strategy": "epistemic-entropy", "score": 0.31}``.
    """

    number: int
    modality: Modality
    context: NDArray[np.float64] | None = None
    trajectory: Trajectory | None = None
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.modality, Modality):
            raise TypeError(f"modality must be a Modality, found {self.modality!r}")
        if self.modality is Modality.EXECUTION and self.trajectory is None:
            raise ValueError("an EXECUTION query needs the trajectory to execute")
        if self.modality is Modality.DEMONSTRATION and self.trajectory is not None:
            raise ValueError("a DEMONSTRATION query carries no trajectory")
        object.__setattr__(self, "context", _readonly_vector(self.context, "context"))
        object.__setattr__(self, "info", MappingProxyType(dict(self.info)))


@dataclass(frozen=True, eq=False)
class Result:
    """What happened: the answer to a query, or a demonstration nobody asked for.

    A result is the :class:`~lfd_envs.records.Rollout` of a movement (a demonstration is
    the rollout of the teacher's) with the query it answers; its fields are the
    rollout's.

    Attributes
    ----------
    query : Query or None
        The query answered; None for results nobody asked for (initial demonstrations).
    rollout : Rollout
        What the env (or the teacher) recorded: the realised ``context``, the recorded
        ``trajectory`` (robot and objects, named columns, the movement's columns
        declared), the ``task_cost``, the outcome ``info`` and the ``commanded``
        movement (an execution's must be its query's trajectory; None when unknown).
    """

    query: Query | None
    rollout: Rollout

    def __post_init__(self) -> None:
        if self.query is not None and not isinstance(self.query, Query):
            raise TypeError(f"Result: query must be a Query or None, found {self.query!r:.60}")
        if not isinstance(self.rollout, Rollout):
            kind = type(self.rollout).__name__
            raise TypeError(
                f"Result: rollout must be a Rollout (lfd_envs.records), found {kind}; build "
                "one with Rollout(context, trajectory, task_cost, info, commanded)"
            )

    @property
    def context(self) -> NDArray[np.float64]:
        """The realised context, shape (n_context,) (read-only)."""
        return self.rollout.context

    @property
    def trajectory(self) -> Trajectory:
        """The recorded states (robot and objects), named columns."""
        return self.rollout.trajectory

    @property
    def task_cost(self) -> float:
        """The task's cost of the outcome."""
        return self.rollout.task_cost

    @property
    def info(self) -> Mapping[str, Any]:
        """Outcome terms, success, diagnostics, failure reason."""
        return self.rollout.info

    @property
    def commanded(self) -> Trajectory | None:
        """The movement that was executed, None when unknown (then trusted)."""
        return self.rollout.commanded

    @property
    def modality(self) -> Modality:
        """DEMONSTRATION for teacher data (asked for or not), else EXECUTION."""
        return Modality.DEMONSTRATION if self.query is None else self.query.modality


def _same_array(a: NDArray[np.float64] | None, b: NDArray[np.float64] | None) -> bool:
    if a is None or b is None:
        return a is b
    return a.shape == b.shape and bool(np.allclose(a, b, rtol=0.0, atol=CONTEXT_ATOL))


def _same_trajectory(a: Trajectory | None, b: Trajectory | None) -> bool:
    if a is None or b is None:
        return a is b
    return (
        a.columns == b.columns
        and a.values.shape == b.values.shape
        and bool(np.array_equal(a.time, b.time) and np.array_equal(a.values, b.values))
    )


def _query_differences(asked: Query, told: Query) -> list[str]:
    """What differs between the query asked and the one a result carries (empty: a copy)."""
    if asked is told:
        return []
    differs = []
    if asked.modality != told.modality:
        differs.append(f"modality {told.modality.value} instead of {asked.modality.value}")
    if not _same_array(asked.context, told.context):
        differs.append(f"context {told.context} instead of {asked.context}")
    if not _same_trajectory(asked.trajectory, told.trajectory):
        differs.append("another trajectory")
    return differs


#: Largest difference (context units) between a query's context and its result's.
CONTEXT_ATOL = 1e-9


@runtime_checkable
class Agent(Protocol):
    """The interface every learner implements (see :class:`BaseAgent`)."""

    def ask(self) -> Query:
        """The next query."""
        ...

    def tell(self, result: Result) -> None:
        """The result of a query this agent asked."""
        ...

    def add_results(self, results: Iterable[Result]) -> None:
        """Results nobody asked for, e.g. the initial demonstrations."""
        ...

    def predict(self, context: ArrayLike) -> Trajectory:
        """The movement the agent would execute at ``context``; no side effects."""
        ...


class BaseAgent(abc.ABC):
    """Numbering, bookkeeping and validation of the ask/tell protocol.

    Subclasses implement :meth:`_propose` (what to ask next), :meth:`_learn` (update
    on new results) and :meth:`predict`. ``self.results_`` holds every result
    received, in order.

    Parameters
    ----------
    random_state : int, numpy Generator or None
        Seed of ``self.rng_`` for stochastic strategies.
    """

    def __init__(self, *, random_state: int | np.random.Generator | None = None) -> None:
        self.random_state = random_state
        self.rng_ = np.random.default_rng(random_state)
        self.results_: list[Result] = []
        self._n_asked = 0
        self._pending: dict[int, Query] = {}
        self._told: set[int] = set()

    # -------------------------------------------------------------- protocol
    def ask(self) -> Query:
        """Number and record the query proposed by :meth:`_propose`."""
        modality, context, trajectory, info = self._propose()
        query = Query(self._n_asked, modality, context, trajectory, info)
        self._n_asked += 1
        self._pending[query.number] = query
        return query

    def tell(self, result: Result) -> None:
        """Record the result of a pending query and learn from it.

        Raises
        ------
        ValueError
            If the result answers no query, a query never asked, one already told,
            or a query that is not this agent's.
        """
        if not isinstance(result, Result):
            raise TypeError(f"tell expects a Result, found {type(result).__name__}")
        query = result.query
        if query is None:
            raise ValueError(
                "Cannot tell a result without a query: use add_results() for unasked results."
            )
        if query.number in self._told:
            raise ValueError(f"Cannot tell query {query.number}: it was already told.")
        if query.number not in self._pending:
            raise ValueError(f"Cannot tell query {query.number}: it was never asked.")
        differs = _query_differences(self._pending[query.number], query)
        if differs:
            raise ValueError(
                f"Cannot tell query {query.number}: it is not the query this agent asked "
                f"({'; '.join(differs)})."
            )
        self._check_told(result, f"Cannot tell query {query.number}")
        self._check_result(result)
        del self._pending[query.number]
        self._told.add(query.number)
        self.results_.append(result)
        self._learn([result])

    def add_results(self, results: Iterable[Result]) -> None:
        """Add results nobody asked for (their ``query`` must be None) and learn from them."""
        batch = list(results)
        for k, result in enumerate(batch):
            if not isinstance(result, Result):
                raise TypeError(f"add_results expects Results, found {type(result).__name__}")
            if result.query is not None:
                raise ValueError(
                    f"Cannot add the result of query {result.query.number}: "
                    "use tell() for asked queries."
                )
            self._check_told(result, f"Cannot add result {k} (no query)")
            self._check_result(result)
        if batch:
            self.results_.extend(batch)
            self._learn(batch)

    @property
    def pending(self) -> tuple[Query, ...]:
        """Queries asked and not yet told, in order."""
        return tuple(self._pending[k] for k in sorted(self._pending))

    @property
    def n_demonstrations(self) -> int:
        """Number of teacher demonstrations received (asked for or not)."""
        return sum(r.modality is Modality.DEMONSTRATION for r in self.results_)

    @property
    def n_executions(self) -> int:
        """Number of the agent's own executions received."""
        return sum(r.modality is Modality.EXECUTION for r in self.results_)

    @property
    def context_box(self) -> ContextBox | None:
        """The contexts this agent learns over (None: any context of the right size).

        Demonstrations outside it are refused and :meth:`predict` outside it needs
        ``extrapolate=True``.
        """
        return None

    def _check_told(self, result: Result, subject: str) -> None:
        """What every agent checks of a result: its cost, its context, its query."""
        if not math.isfinite(result.task_cost):
            raise ValueError(
                f"{subject}: task_cost is {result.task_cost}; a result's task cost must be "
                "finite (an unstable simulation reports the task's worst cost)"
            )
        query = result.query
        if query is not None and query.context is not None:
            # A database oracle answers with its nearest recorded demonstration, at that
            # demonstration's context, and says which context it was asked for.
            requested = result.info.get("requested_context", result.context)
            try:
                asked = np.asarray(requested, dtype=np.float64)
            except (TypeError, ValueError):
                asked = result.context
            if not _same_array(asked, query.context):
                raise ValueError(
                    f"{subject}: the result's context {asked.tolist()} is not the "
                    f"query's {query.context.tolist()}"
                )
        if query is not None and query.modality is Modality.EXECUTION:
            if result.commanded is not None and not _same_trajectory(
                result.commanded, query.trajectory
            ):
                raise ValueError(
                    f"{subject}: the result's commanded trajectory is not the query's "
                    "trajectory (the execution ran another movement)"
                )
        box = self.context_box
        if box is None:
            return
        if result.context.shape != (box.dims,):
            raise ValueError(
                f"{subject}: context has shape {result.context.shape}, expected ({box.dims},)"
            )
        if (
            result.modality is Modality.DEMONSTRATION
            and not box.contains(result.context[None], tolerance=CONTEXT_ATOL)[0]
        ):
            raise ValueError(
                f"{subject}: the demonstration's {box.name} {result.context.tolist()} lies "
                f"outside the context box [{box.low.tolist()}, {box.high.tolist()}]"
            )

    def _predict_context(
        self, context: ArrayLike, *, extrapolate: bool = False, size: int | None = None
    ) -> NDArray[np.float64]:
        """``context`` of :meth:`predict` as a vector: shape, finite, inside the box.

        Outside :attr:`context_box` it raises unless ``extrapolate`` (then the model is
        evaluated where it saw no data). Without a box, ``size`` is the expected length.
        """
        owner = f"{type(self).__name__}.predict"
        box = self.context_box
        if box is None:
            array = np.atleast_1d(as_float_array(context, name="context", owner=owner))
            array = check_vector(array, size, name="context", owner=owner)
            if np.abs(array).max(initial=0.0) > MAX_MAGNITUDE:
                raise ValueError(
                    f"{owner}: context {array.tolist()} is beyond any workspace "
                    f"(|context| must stay below {MAX_MAGNITUDE:.0e})"
                )
            return array
        try:
            array = box.validate(context, inside=False)
        except ValueError as error:
            raise ValueError(f"{owner}: {error}") from None
        if not extrapolate and not box.contains(array[None])[0]:
            raise ValueError(
                f"{owner}: {box.name} {array.tolist()} lies outside the context box "
                f"[{box.low.tolist()}, {box.high.tolist()}]; pass extrapolate=True to "
                "predict there anyway"
            )
        return array

    # ---------------------------------------------------------- to implement
    def _check_result(self, result: Result) -> None:  # noqa: B027 (an optional hook)
        """Raise ValueError if this agent cannot learn from ``result`` (before it is stored)."""

    @abc.abstractmethod
    def _propose(
        self,
    ) -> tuple[Modality, NDArray[np.float64] | None, Trajectory | None, Mapping[str, Any]]:
        """``(modality, context, trajectory, info)`` of the next query."""

    @abc.abstractmethod
    def _learn(self, results: list[Result]) -> None:
        """Update the model with new results (``self.results_`` already holds them)."""

    @abc.abstractmethod
    def predict(self, context: ArrayLike, *, extrapolate: bool = False) -> Trajectory:
        """The movement to execute at ``context``; must not change the agent.

        Implementations validate ``context`` with :meth:`_predict_context` (outside the
        context box only with ``extrapolate=True``).
        """
