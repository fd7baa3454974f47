"""The ask/tell protocol between learners and the runner.

An agent never sees the simulator and the simulator never sees the agent. The
runner (:func:`lfd_agents.run`) asks the agent what it wants next
(:meth:`Agent.ask` returns a numbered :class:`Query`), obtains it (a demonstration
from the oracle, or an execution of the agent's own movement), and tells the agent
what happened (:meth:`Agent.tell` with a :class:`Result`). Demonstrations that
nobody asked for (the initial ones) enter through :meth:`Agent.add_results`.

Rules, enforced by :class:`BaseAgent`: one tell per ask, in any order; telling an
unknown or an already-told query is an error; a result carries the query it
answers, or None when nobody asked for it.
"""

from __future__ import annotations

import abc
import enum
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.records import Rollout, Trajectory
from lfd_envs.validation import as_float_array, check_vector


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

    Attributes
    ----------
    query : Query or None
        The query answered; None for results nobody asked for (initial demonstrations).
    context : ndarray of shape (n_context,)
        The realised context.
    trajectory : Trajectory
        The recorded states (robot and objects), named columns.
    task_cost : float
        The task's cost of the outcome.
    info : Mapping[str, Any]
        Outcome terms, success, diagnostics, failure reason.
    """

    query: Query | None
    context: NDArray[np.float64]
    trajectory: Trajectory
    task_cost: float
    info: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        context = _readonly_vector(self.context, "context")
        object.__setattr__(self, "context", context)
        object.__setattr__(self, "task_cost", float(self.task_cost))
        object.__setattr__(self, "info", MappingProxyType(dict(self.info)))

    @property
    def modality(self) -> Modality:
        """DEMONSTRATION for teacher data (asked for or not), else EXECUTION."""
        return Modality.DEMONSTRATION if self.query is None else self.query.modality

    @classmethod
    def from_rollout(cls, rollout: Rollout, query: Query | None = None) -> Result:
        """Wrap an env :class:`~lfd_envs.records.Rollout` (from an oracle or ``execute``)."""
        return cls(query, rollout.context, rollout.trajectory, rollout.task_cost, rollout.info)


def _same_query(asked: Query, told: Query) -> bool:
    """Whether ``told`` is ``asked`` or a copy of it (e.g. sent through another process)."""
    if asked is told:
        return True
    same_context = (asked.context is None and told.context is None) or (
        asked.context is not None
        and told.context is not None
        and np.array_equal(asked.context, told.context)
    )
    return asked.number == told.number and asked.modality == told.modality and same_context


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
        if not _same_query(self._pending[query.number], query):
            raise ValueError(
                f"Cannot tell query {query.number}: it is not the query this agent asked."
            )
        self._check_result(result)
        del self._pending[query.number]
        self._told.add(query.number)
        self.results_.append(result)
        self._learn([result])

    def add_results(self, results: Iterable[Result]) -> None:
        """Add results nobody asked for (their ``query`` must be None) and learn from them."""
        batch = list(results)
        for result in batch:
            if not isinstance(result, Result):
                raise TypeError(f"add_results expects Results, found {type(result).__name__}")
            if result.query is not None:
                raise ValueError(
                    f"Cannot add the result of query {result.query.number}: "
                    "use tell() for asked queries."
                )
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
    def predict(self, context: ArrayLike) -> Trajectory:
        """The movement to execute at ``context``; must not change the agent."""
