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
agent's context box, and ``predict`` outside the box needs ``extrapolate=True``; a
result has the context size and the movement columns of the agent's task (declared by
the agent, else fixed by its first result); an unasked result is added once. Every
violation is a ``ValueError`` naming the query (or the unasked result's position), and a
refused ``tell`` or ``add_results`` leaves the agent exactly as it was.
"""

from __future__ import annotations

import abc
import contextlib
import enum
import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.context_box import ContextBox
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
#: Largest magnitude of a context given to ``predict`` (extrapolating included): far
#: beyond any workspace, yet small enough that a model's squared distances and
#: densities stay finite (MAX_MAGNITUDE, 1e150, overflows them to NaN).
MAX_PREDICT_MAGNITUDE = 1e6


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
    on new results) and :meth:`predict`; they may declare their task
    (:attr:`context_box` or :attr:`context_size`, :attr:`movement_columns`), check a
    result further (:meth:`_check_result`) and validate their hyperparameters
    (:meth:`_validate_params`, called by :meth:`ask`, :meth:`tell`,
    :meth:`add_results` and :meth:`_predict_context`: scikit-learn's way, the
    constructor stores them unchanged). ``self.results_`` holds every result received,
    in order.

    Parameters
    ----------
    random_state : int, numpy Generator or None
        Seed of ``self.rng_`` for stochastic strategies.

    Notes
    -----
    **Transactions.** :meth:`tell` and :meth:`add_results` are all or nothing: when a
    check or :meth:`_learn` raises (a model that cannot be fitted on the data, a
    result of another task, an interrupt), the agent is restored to its state before
    the call, so the refused result is not kept, its query stays pending and a later
    valid result trains the same model as on an agent that never saw the refused one.
    The mechanism is a snapshot of the instance dictionary (the attribute bindings,
    not copies of the objects) and of the states of the random generators it holds,
    put back on failure; the protocol's own containers (``results_``, the pending and
    told queries) are rebound, never mutated in place. Its cost is a shallow copy of
    ``vars(self)`` per call, independent of the amount of data and of the model's
    size (a deep copy would copy every fitted model at every tell). In return,
    :meth:`_check_result` and :meth:`_learn` must follow scikit-learn's ``fit``
    convention: assign new (learned) attributes, do not mutate objects the agent
    already holds in place (random generators excepted: their states are restored).
    ``tests/agents/core/test_transactions.py`` checks every agent of the package
    against a deep digest of its state.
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
        self._validate_params()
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
        with self._transaction():
            self._validate_params()
            self._check_told(result, f"Cannot tell query {query.number}")
            self._check_result(result)
            self._pending = {k: q for k, q in self._pending.items() if k != query.number}
            self._told = self._told | {query.number}
            self.results_ = [*self.results_, result]
            self._learn([result])

    def add_results(self, results: Iterable[Result]) -> None:
        """Add results nobody asked for (their ``query`` must be None) and learn from them.

        All or nothing: if one result is refused, or learning from the batch fails, none
        is kept. A result object already received (or twice in ``results``) is refused;
        distinct results with equal content are kept (two demonstrations can coincide:
        a deterministic teacher asked twice at one context, or a database answering
        with its nearest entry).

        Raises
        ------
        ValueError
            If a result answers a query, is already held, or fails the checks of
            :meth:`tell` (named by its position in ``results``).
        """
        batch = list(results)
        if not batch:
            return
        with self._transaction():
            self._validate_params()
            held = {id(r) for r in self.results_}
            for k, result in enumerate(batch):
                if not isinstance(result, Result):
                    raise TypeError(f"add_results expects Results, found {type(result).__name__}")
                subject = f"Cannot add result {k} (no query)"
                if result.query is not None:
                    raise ValueError(
                        f"Cannot add the result of query {result.query.number}: "
                        "use tell() for asked queries."
                    )
                if id(result) in held:
                    raise ValueError(
                        f"{subject}: this Result object was added already (the agent holds "
                        "it); add each demonstration once"
                    )
                self._check_told(result, subject)
                self._check_result(result)
                held.add(id(result))
                # Rebound, so that the next result of the batch is checked against this one.
                self.results_ = [*self.results_, result]
            self._learn(batch)

    @contextlib.contextmanager
    def _transaction(self) -> Iterator[None]:
        """Restore the agent's attributes and generator states if the block raises.

        See the class Notes: a shallow snapshot, so the block must rebind attributes
        rather than mutate the objects they hold (generators excepted).
        """
        saved = dict(vars(self))
        generators = [
            (value, value.bit_generator.state)
            for value in saved.values()
            if isinstance(value, np.random.Generator)
        ]
        try:
            yield
        except BaseException:
            vars(self).clear()
            vars(self).update(saved)
            for generator, state in generators:
                generator.bit_generator.state = state
            raise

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

    @property
    def context_size(self) -> int | None:
        """Length of this agent's contexts: the context box's, None when not declared."""
        box = self.context_box
        return None if box is None else box.dims

    @property
    def movement_columns(self) -> tuple[str, ...] | None:
        """The recorded columns this agent's movements are made of (None: not declared).

        An agent declares its task by this and :attr:`context_size`; an agent that
        declares neither takes them from its first result.
        """
        return None

    def _check_task(self, result: Result, subject: str) -> None:
        """Refuse a result of another task: its context size and movement columns.

        Checked against the agent's declaration, or, for what it leaves undeclared,
        against its first result (the first result of a batch fixes them for the rest).
        """
        first = self.results_[0] if self.results_ else None
        size = self.context_size
        if size is None and first is not None:
            size = first.context.size
        if size is not None and result.context.shape != (size,):
            raise ValueError(
                f"{subject}: context has shape {result.context.shape}, expected ({size},): "
                f"{type(self).__name__}'s task has {size}-D contexts (a result of another task?)"
            )
        trajectory = result.trajectory
        columns = self.movement_columns
        if columns is None and first is not None:
            columns = first.trajectory.movement_columns
        if columns is None:
            return
        if not trajectory.has(columns):
            missing = [c for c in columns if c not in trajectory.columns]
            raise ValueError(
                f"{subject}: the result lacks the movement columns {missing} of "
                f"{type(self).__name__}'s task (expected {columns}); it has {trajectory.columns}"
            )
        declared = trajectory.movement_columns
        if (
            result.modality is Modality.DEMONSTRATION
            and declared is not None
            and declared != columns
        ):
            raise ValueError(
                f"{subject}: the demonstration's movement is the columns {declared}, "
                f"expected {columns} of {type(self).__name__}'s task (a result of another task?)"
            )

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
        self._check_task(result, subject)
        box = self.context_box
        if box is None:
            return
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
        self._validate_params()
        owner = f"{type(self).__name__}.predict"
        box = self.context_box
        if box is None:
            array = np.atleast_1d(as_float_array(context, name="context", owner=owner))
            array = check_vector(array, size, name="context", owner=owner)
        else:
            try:
                array = box.validate(context, inside=False)
            except ValueError as error:
                raise ValueError(f"{owner}: {error}") from None
        if np.abs(array).max(initial=0.0) > MAX_PREDICT_MAGNITUDE:
            raise ValueError(
                f"{owner}: context {array.tolist()} is beyond any workspace "
                f"(|context| must stay below {MAX_PREDICT_MAGNITUDE:.0e})"
            )
        if box is None:
            return array
        if not extrapolate and not box.contains(array[None])[0]:
            raise ValueError(
                f"{owner}: {box.name} {array.tolist()} lies outside the context box "
                f"[{box.low.tolist()}, {box.high.tolist()}]; pass extrapolate=True to "
                "predict there anyway"
            )
        return array

    # ---------------------------------------------------------- to implement
    def _validate_params(self) -> None:  # noqa: B027 (an optional hook)
        """Raise ValueError naming a hyperparameter outside its valid range (see the class)."""

    def _check_result(self, result: Result) -> None:  # noqa: B027 (an optional hook)
        """Raise ValueError if this agent cannot learn from ``result`` (before it is stored).

        Inside the transaction of :meth:`tell` or :meth:`add_results`: it may assign
        attributes (e.g. resolve a representation from the first result), which are
        undone if the call fails.
        """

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
