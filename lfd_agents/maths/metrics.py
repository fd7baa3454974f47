"""Evaluation metrics of thesis chapter 3: trajectory heat-maps, KL divergences, limit cycles.

Heat-maps (thesis 3.5.3) are normalised 2-D histograms of trajectory points on one
grid. We project 3-D points onto the demonstrations' principal plane (the first two
principal components of all demonstration points), use a ``bins x bins`` grid over
the demonstrations' bounding box in that plane enlarged by ``margin`` on each side,
smooth each histogram with a Gaussian kernel of ``smoothing`` cells, and add
``floor`` times the uniform distribution before normalising so that every KL is
finite. Defaults: 60 x 60 cells, 10 % margin, 1 cell of smoothing, floor 1e-6.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.ndimage import gaussian_filter
from scipy.spatial import cKDTree

from lfd_envs.signals import fundamental_bin


def kl_divergence(p: ArrayLike, q: ArrayLike) -> float:
    """``D_KL(p || q) = sum p log(p / q)`` of two discrete distributions on the same cells.

    Cells where ``p`` is zero contribute nothing; ``q`` must be positive where ``p`` is.
    """
    pa = np.asarray(p, dtype=np.float64).ravel()
    qa = np.asarray(q, dtype=np.float64).ravel()
    if pa.shape != qa.shape:
        raise ValueError(f"p and q must have the same shape, found {pa.shape} and {qa.shape}")
    if np.any(pa < 0) or np.any(qa < 0):
        raise ValueError("p and q must be non-negative")
    pa, qa = pa / pa.sum(), qa / qa.sum()
    support = pa > 0
    if np.any(qa[support] == 0):
        return float("inf")
    return float(np.sum(pa[support] * np.log(pa[support] / qa[support])))


@dataclass(frozen=True)
class HeatmapGrid:
    """A fixed projection and grid on which heat-maps are compared.

    Built from the demonstrations with :meth:`from_demonstrations`; see the module
    docstring for the defaults.
    """

    origin: NDArray[np.float64]
    axes: NDArray[np.float64]  # (2, D) projection rows
    edges: tuple[NDArray[np.float64], NDArray[np.float64]]
    smoothing: float = 1.0
    floor: float = 1e-6

    @classmethod
    def from_demonstrations(
        cls,
        demonstrations: ArrayLike,
        *,
        bins: int = 60,
        margin: float = 0.1,
        smoothing: float = 1.0,
        floor: float = 1e-6,
    ) -> HeatmapGrid:
        """The grid of the demonstrations (n, T, D); 2-D data are used as is (no projection)."""
        points = np.asarray(demonstrations, dtype=np.float64).reshape(
            -1, np.shape(demonstrations)[-1]
        )
        origin = points.mean(axis=0)
        if points.shape[1] == 2:
            axes = np.eye(2)
        else:
            _, _, vt = np.linalg.svd(points - origin, full_matrices=False)
            axes = vt[:2]
        projected = (points - origin) @ axes.T
        low, high = projected.min(axis=0), projected.max(axis=0)
        pad = margin * (high - low)
        edges = tuple(np.linspace(low[k] - pad[k], high[k] + pad[k], bins + 1) for k in range(2))
        return cls(origin, axes, edges, smoothing, floor)  # type: ignore[arg-type]

    def heatmap(self, trajectories: ArrayLike) -> NDArray[np.float64]:
        """Normalised, smoothed, floored histogram of all points of ``trajectories`` (n, T, D)."""
        points = np.asarray(trajectories, dtype=np.float64).reshape(-1, self.axes.shape[1])
        projected = (points - self.origin) @ self.axes.T
        counts, _, _ = np.histogram2d(projected[:, 0], projected[:, 1], bins=self.edges)
        if counts.sum() == 0:
            raise ValueError("no trajectory point falls on the heat-map grid")
        density = gaussian_filter(counts / counts.sum(), self.smoothing, mode="constant")
        density = density / density.sum()
        density = density + self.floor / density.size
        return density / density.sum()


def forward_and_reverse_kl(
    model: NDArray[np.float64], truth: NDArray[np.float64]
) -> tuple[float, float]:
    """The thesis's pair (3.5.3): forward ``D_KL(P || Q)`` and reverse ``D_KL(Q || P)``.

    ``P`` is the model's heat-map, ``Q`` the demonstrations'.
    """
    return kl_divergence(model, truth), kl_divergence(truth, model)


def limit_cycle_distance(
    trajectory: ArrayLike, demonstration_points: ArrayLike, *, last: int
) -> float:
    """Mean distance of the last ``last`` samples of a trajectory to the demonstrations.

    ``trajectory`` (n, D); ``demonstration_points`` (m, D). The distance of each sample is
    to its nearest demonstration point: how far a generated movement is from the
    demonstrated limit cycle.
    """
    trajectory = np.asarray(trajectory, dtype=np.float64)
    tree = cKDTree(np.asarray(demonstration_points, dtype=np.float64))
    distances, _ = tree.query(trajectory[-last:])
    return float(np.mean(distances))


def cycle_to_cycle_spread(trajectory: ArrayLike, period: int, *, skip: int = 0) -> float:
    """Mean ``||y_t - y_{t - period}||`` over ``t >= skip + period``: variability between cycles."""
    trajectory = np.asarray(trajectory, dtype=np.float64)[skip:]
    if trajectory.shape[0] <= period:
        raise ValueError(f"need more than {period} samples after skip, found {trajectory.shape[0]}")
    return float(np.mean(np.linalg.norm(trajectory[period:] - trajectory[:-period], axis=1)))


def fundamental_period(signal: ArrayLike) -> int:
    """Period (samples) of the fundamental frequency of a (n, D) signal.

    The fundamental is :func:`lfd_envs.signals.fundamental_bin` of the power summed
    over dimensions (the lowest bin with at least a quarter of the peak power).
    """
    values = np.asarray(signal, dtype=np.float64)
    power = np.abs(np.fft.rfft(values - values.mean(axis=0), axis=0)) ** 2
    return int(round(values.shape[0] / fundamental_bin(power.sum(axis=1))))
