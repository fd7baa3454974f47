"""Agents that learn a rhythmic skill from long demonstrations (thesis chapter 3).

:class:`FMPAgent` and :class:`ProMPAgent` ask the teacher for one long
demonstration (a DEMONSTRATION query), cut the recorded tcp positions into windows
(thesis 3.5.1) and fit a :class:`~lfd_agents.primitives.fmp.FourierMP` or a
:class:`~lfd_agents.primitives.promp.ProMP`. ``predict(context)`` generates a movement of
``n_steps`` samples from the context, the initial tcp position.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import clone

from lfd_agents._validation import check_fitted, check_params, seed_from
from lfd_agents.core.protocol import BaseAgent, Modality, Result
from lfd_agents.primitives.fmp import FourierMP
from lfd_agents.primitives.promp import ProMP, promp_vm_mixture
from lfd_envs.records import TCP_POSITION_COLUMNS, Trajectory
from lfd_envs.signals import WINDOW_LENGTH, WINDOW_STRIDE, cut_windows


class RhythmicAgent(BaseAgent):
    """Shared machinery of :class:`FMPAgent` and :class:`ProMPAgent`.

    Parameters
    ----------
    estimator : FourierMP or ProMP, optional
        Cloned and fitted on the windows of every demonstration received; by default
        the subclass's (:meth:`_default_estimator`).
    window, stride : int
        Windowing of the demonstrations (samples), thesis 3.5.1; integers >= 1.
    columns : sequence of str
        Recorded columns that make up the movement (the tcp position by default): the
        agent's task. A demonstration must record them (and, if it declares its movement
        columns, declare these) and start at a context of ``len(columns)`` values.
    n_steps : int, default 400
        Length of a predicted movement (20 s at 20 Hz); an integer >= 1.
    random_state : int, numpy Generator or None
        Seeds the estimator.

    Hyperparameters are stored unchanged and validated when used (``ask``, ``tell``,
    ``add_results``, ``predict``), scikit-learn's way.

    Attributes
    ----------
    model_ : FourierMP or ProMP
        The fitted estimator.
    windows_ : ndarray of shape (n_windows, window, D)
        The training windows.
    dt_ : float
        Sampling period of the demonstrations (s).
    """

    def __init__(
        self,
        estimator: FourierMP | ProMP | None = None,
        *,
        window: int = WINDOW_LENGTH,
        stride: int = WINDOW_STRIDE,
        columns: Sequence[str] = TCP_POSITION_COLUMNS,
        n_steps: int = 400,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        super().__init__(random_state=random_state)
        self.estimator = self._default_estimator() if estimator is None else estimator
        self.window = window
        self.stride = stride
        self.columns = tuple(columns)
        self.n_steps = n_steps

    @classmethod
    def _default_estimator(cls) -> FourierMP | ProMP:
        """The estimator used when none is given (each subclass names its own)."""
        raise TypeError(f"{cls.__name__} needs an estimator: a FourierMP or a ProMP")

    @property
    def movement_columns(self) -> tuple[str, ...]:
        """The recorded columns of the movement: ``columns``."""
        return self.columns

    @property
    def context_size(self) -> int:
        """A context is the movement's start: one value per column."""
        return len(self.columns)

    def _validate_params(self) -> None:
        check_params(self, counts=("window", "stride", "n_steps"))

    def _propose(self) -> tuple[Modality, None, None, Mapping[str, Any]]:
        return Modality.DEMONSTRATION, None, None, {"strategy": "one long demonstration"}

    def _learn(self, results: list[Result]) -> None:
        windows, periods = [], []
        for result in self.results_:
            if result.modality is not Modality.DEMONSTRATION:
                continue
            trajectory = result.trajectory
            keep = trajectory.time >= float(result.info.get("lead_in", 0.0)) - 1e-9
            windows.append(
                cut_windows(trajectory[list(self.columns)][keep], self.window, self.stride)
            )
            periods.append(float(np.median(np.diff(trajectory.time))))
        self.windows_ = np.concatenate(windows)
        self.dt_ = float(np.median(periods))
        estimator = clone(self.estimator)
        if getattr(estimator, "random_state", None) is None:
            estimator.set_params(random_state=seed_from(self.rng_))
        self.model_ = estimator.fit(self.windows_)

    def predict(self, context: ArrayLike, *, extrapolate: bool = False) -> Trajectory:
        """A movement of ``n_steps`` samples starting at the tcp position ``context``.

        The agent has no context box (any start of ``len(columns)`` finite values is
        valid), so ``extrapolate`` changes nothing.
        """
        check_fitted(self, "model_")
        start = self._predict_context(context, size=len(self.columns))
        positions = self._generate(start)
        time = self.dt_ * np.arange(positions.shape[0], dtype=np.float64)
        return Trajectory(time, positions, self.columns)

    def _generate(self, start: NDArray[np.float64]) -> NDArray[np.float64]:
        return self.model_.generate(start, self.n_steps)


#: ``FMPAgent``'s prediction modes (:meth:`FourierMP.generate`'s).
MODES = ("mean", "sample")


class FMPAgent(RhythmicAgent):
    """Fourier movement primitive agent (``mode`` "mean" or "sample" for predictions)."""

    def __init__(
        self,
        estimator: FourierMP | None = None,
        *,
        mode: str = "mean",
        window: int = WINDOW_LENGTH,
        stride: int = WINDOW_STRIDE,
        columns: Sequence[str] = TCP_POSITION_COLUMNS,
        n_steps: int = 400,
        random_state: int | np.random.Generator | None = None,
    ) -> None:
        super().__init__(
            estimator,
            window=window,
            stride=stride,
            columns=columns,
            n_steps=n_steps,
            random_state=random_state,
        )
        self.mode = mode

    @classmethod
    def _default_estimator(cls) -> FourierMP:
        return FourierMP()

    def _validate_params(self) -> None:
        super()._validate_params()
        check_params(self, choices={"mode": MODES})

    def _generate(self, start: NDArray[np.float64]) -> NDArray[np.float64]:
        # predict() must not change the agent: a fixed seed per call for sample mode.
        model: FourierMP = self.model_
        return model.generate(start, self.n_steps, mode=self.mode, random_state=0)  # type: ignore[arg-type]


class ProMPAgent(RhythmicAgent):
    """ProMP agent; by default ProMP-VM with 10 Gaussians on the windows (``f = 3``)."""

    @classmethod
    def _default_estimator(cls) -> ProMP:
        return promp_vm_mixture()
