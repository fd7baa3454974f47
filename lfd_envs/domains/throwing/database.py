"""The demonstration database of the waste-throwing world (thesis 5.5.1).

200 placing and 260 throwing demonstrations (the thesis's numbers): goals drawn
uniformly in the reachable part of G (closer than
:data:`~lfd_envs.domains.throwing.task.PLACE_RADIUS` to the base) and in the rest of G, each
demonstrated by the oracle. Every entry keeps the recorded trajectory at the 639
movement samples, 10 columns (the 7 joint angles and the can's position, as in the
thesis), the joint angles the oracle commanded at the same samples (``commanded``: the
recorded joints trail them, and a learner that commands what it learned fits these by
default), the scored final can position (at sample T when the can rests there, else
where it comes to rest), where it landed and where it rested, the oracle's mode and the
task cost.
Goal ``k`` of each kind comes from ``default_rng([seed, kind, k])`` and the oracle is
deterministic, so a database does not depend on how it was split between processes.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.database import DemonstrationDatabase
from lfd_envs.domains.throwing.task import (
    CAN_COLUMNS,
    GOAL_HIGH,
    GOAL_LOW,
    N_MOVEMENT,
    PLACE_RADIUS,
)
from lfd_envs.environment import unwrap
from lfd_envs.parallel import map_ordered
from lfd_envs.records import JOINT_COLUMNS

#: Columns of a database trajectory: the 7 joint angles and the can's position.
TRAJECTORY_COLUMNS: tuple[str, ...] = JOINT_COLUMNS + CAN_COLUMNS
N_PLACE, N_THROW = 200, 260


def throwing_goals(
    n_place: int = N_PLACE, n_throw: int = N_THROW, *, seed: int = 0
) -> NDArray[np.float64]:
    """``n_place`` reachable goals then ``n_throw`` goals beyond reach, uniform in G."""
    goals = []
    for kind, count in ((0, n_place), (1, n_throw)):
        for k in range(count):
            rng = np.random.default_rng([seed, kind, k])
            while True:
                goal = rng.uniform(GOAL_LOW, GOAL_HIGH)
                if (np.hypot(*goal) <= PLACE_RADIUS) == (kind == 0):
                    break
            goals.append(goal)
    return np.array(goals, dtype=np.float64).reshape(-1, 2)


@dataclass(frozen=True)
class ThrowingDatabase(DemonstrationDatabase):
    """Demonstrations of ``lfd/PandaThrowing-v1`` (files of kind ``"throwing"``).

    Attributes
    ----------
    goals : ndarray of shape (n, 2)
        Requested goals (the contexts).
    time : ndarray of shape (639,)
        Sample times of the trajectories (s).
    columns : tuple of str
        :data:`TRAJECTORY_COLUMNS`.
    trajectories : ndarray of shape (n, 639, 10)
        Recorded joint angles and can positions.
    final_positions : ndarray of shape (n, 3)
        The scored can position (the task's ``final_position``: at sample T if the can
        rests there, else where it rests).
    thrown : ndarray of bool, shape (n,)
        Whether the oracle threw (else it placed).
    task_costs : ndarray of shape (n,)
        Distance (m) of the final position from the goal.
    landing_positions, resting_positions : ndarray of shape (n, 3)
        Where the can first touched the floor, and where it came to rest (NaN when
        not recorded).
    commanded : ndarray of shape (n, 639, 7) or None
        The oracle's commanded joint angles at ``time`` (columns
        :attr:`commanded_columns`); None in databases recorded before they were kept.
    metadata : Mapping[str, Any]
    """

    goals: NDArray[np.float64]
    time: NDArray[np.float64]
    columns: tuple[str, ...]
    trajectories: NDArray[np.float64]
    final_positions: NDArray[np.float64]
    thrown: NDArray[np.bool_]
    task_costs: NDArray[np.float64]
    landing_positions: NDArray[np.float64] | None = None
    resting_positions: NDArray[np.float64] | None = None
    commanded: NDArray[np.float64] | None = None
    metadata: Mapping[str, Any] = field(default_factory=dict)

    file_kind = "throwing"
    #: The columns of :attr:`commanded`: the 7 joint angles (rad).
    commanded_columns: ClassVar[tuple[str, ...]] = JOINT_COLUMNS

    def __post_init__(self) -> None:
        for name in ("landing_positions", "resting_positions"):
            if getattr(self, name) is None:
                object.__setattr__(self, name, np.full((len(self.goals), 3), np.nan))
        names = ("goals", "time", "trajectories", "final_positions", "task_costs")
        self._freeze((*names, "landing_positions", "resting_positions"))
        self._freeze(("thrown",), bool)
        object.__setattr__(self, "columns", tuple(self.columns))
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))
        n = len(self.goals)
        if self.trajectories.shape != (n, len(self.time), len(self.columns)):
            raise ValueError(
                f"trajectories have shape {self.trajectories.shape}, expected "
                f"({n}, {len(self.time)}, {len(self.columns)})"
            )
        if self.commanded is not None:
            self._freeze(("commanded",))
            expected = (n, len(self.time), len(self.commanded_columns))
            if self.commanded.shape != expected:
                raise ValueError(f"commanded has shape {self.commanded.shape}, expected {expected}")

    # The names the DatabaseOracle protocol reads.
    @property
    def contexts(self) -> NDArray[np.float64]:
        """The goals (n, 2)."""
        return self.goals

    @property
    def movements(self) -> NDArray[np.float64]:
        """The trajectories (n, 639, 10)."""
        return self.trajectories

    @property
    def outcomes(self) -> Mapping[str, NDArray[Any]]:
        """Per-entry outcome arrays: ``thrown``."""
        return MappingProxyType({"thrown": self.thrown.astype(np.int64)})

    def to_arrays(self) -> tuple[dict[str, NDArray[Any]], dict[str, Any]]:
        """The arrays and metadata of the file (kind ``"throwing"``)."""
        arrays = {
            "goals": np.asarray(self.goals),
            "time": np.asarray(self.time),
            "trajectories": np.asarray(self.trajectories),
            "final_positions": np.asarray(self.final_positions),
            "thrown": np.asarray(self.thrown),
            "task_costs": np.asarray(self.task_costs),
            "landing_positions": np.asarray(self.landing_positions),
            "resting_positions": np.asarray(self.resting_positions),
        }
        if self.commanded is not None:
            arrays["commanded"] = np.asarray(self.commanded)
        metadata = {**self.metadata, "kind": self.file_kind, "columns": list(self.columns)}
        return arrays, metadata

    @classmethod
    def from_arrays(
        cls, arrays: dict[str, NDArray[Any]], metadata: dict[str, Any]
    ) -> ThrowingDatabase:
        """The database of :meth:`to_arrays`'s output."""
        columns = tuple(metadata.pop("columns"))
        return cls(
            arrays["goals"],
            arrays["time"],
            columns,
            arrays["trajectories"],
            arrays["final_positions"],
            arrays["thrown"],
            arrays["task_costs"],
            arrays.get("landing_positions"),
            arrays.get("resting_positions"),
            commanded=arrays.get("commanded"),
            metadata=metadata,
        )


def _demonstrate(goals: NDArray[np.float64], indices: list[int]) -> list[dict[str, Any]]:
    """Worker: the oracle's demonstrations at ``goals[indices]`` (a fresh env per process)."""
    env = gym.make("lfd_envs:lfd/PandaThrowing-v1")
    oracle = unwrap(env).oracle
    if oracle is None:
        raise RuntimeError("PandaThrowing-v1 was registered without an oracle")
    rows = []
    for index in indices:
        demonstration = oracle.demonstrate(goals[index], np.random.default_rng(index))
        trajectory = demonstration.trajectory
        commanded = demonstration.commanded
        if commanded is None:
            raise RuntimeError("the throwing oracle's demonstration has no commanded movement")
        time = trajectory.time[:N_MOVEMENT]
        rows.append(
            {
                "index": int(index),
                "time": time,
                "trajectory": trajectory[list(TRAJECTORY_COLUMNS)][:N_MOVEMENT],
                "commanded": commanded.select(JOINT_COLUMNS).resample(time).values,
                "final_position": np.asarray(demonstration.info["final_position"]),
                "landing_position": np.asarray(demonstration.info["landing_position"]),
                "resting_position": np.asarray(demonstration.info["resting_position"]),
                "thrown": demonstration.info["oracle_mode"] == "throw",
                "task_cost": demonstration.task_cost,
                "shots": int(demonstration.info["shots"]),
            }
        )
    env.close()
    return rows


def make_throwing_database(
    goals: ArrayLike | None = None, *, seed: int = 0, n_jobs: int = 1
) -> ThrowingDatabase:
    """Record the oracle's demonstrations at ``goals`` (:func:`throwing_goals` by default)."""
    chosen = (
        throwing_goals(seed=seed)
        if goals is None
        else np.atleast_2d(np.asarray(goals, dtype=np.float64))
    )
    if chosen.ndim != 2 or chosen.shape[1] != 2:
        raise ValueError(f"goals have shape {chosen.shape}, expected (n, 2)")
    workers = max(int(n_jobs), 1)
    chunks = [list(range(k, len(chosen), workers)) for k in range(workers)]
    parts = map_ordered(_demonstrate, [(chosen, chunk) for chunk in chunks if chunk], workers)
    rows = sorted((row for part in parts for row in part), key=lambda row: row["index"])
    if any(len(row["time"]) != N_MOVEMENT for row in rows):
        raise RuntimeError("a demonstration ended before the end of its movement")
    return ThrowingDatabase(
        goals=chosen,
        time=rows[0]["time"],
        columns=TRAJECTORY_COLUMNS,
        trajectories=np.stack([row["trajectory"] for row in rows]),
        final_positions=np.stack([row["final_position"] for row in rows]),
        thrown=np.array([row["thrown"] for row in rows]),
        task_costs=np.array([row["task_cost"] for row in rows]),
        landing_positions=np.stack([row["landing_position"] for row in rows]),
        resting_positions=np.stack([row["resting_position"] for row in rows]),
        commanded=np.stack([row["commanded"] for row in rows]),
        metadata={
            "seed": seed,
            "n": len(rows),
            "shots": [row["shots"] for row in rows],
        },
    )
