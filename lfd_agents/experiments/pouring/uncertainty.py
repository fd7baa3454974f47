"""Aleatoric and epistemic uncertainty on toys (thesis Section 4.5, Figs. 4.3 and 4.4).

* :func:`toy_dataset`: ``y = x`` with a noisy and a precise cluster (Fig. 4.3a);
* :func:`toy_uncertainties`: a BGMM's MAP, aleatoric and epistemic standard deviations
  and entropies (Figs. 4.3b-e);
* :func:`toy_gp`: a GP on the same data (Fig. 4.4);
* :func:`coin_entropies`: the coin example of Section 4.5.1.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.exceptions import ConvergenceWarning
from sklearn.gaussian_process import GaussianProcessRegressor
from sklearn.gaussian_process.kernels import RBF, ConstantKernel, WhiteKernel
from sklearn.mixture import BayesianGaussianMixture

from lfd_agents.maths.mixtures import gmm_entropy_lower_bound
from lfd_agents.primitives.bayesian_promp import t_mixture_from_bgmm


def toy_dataset(seed: int = 0, n_per_cluster: int = 30) -> tuple[NDArray[np.float64], ...]:
    """Fig. 4.3a: ``y = x`` with high noise for x in [-4, -1] and low noise in [2, 5]."""
    rng = np.random.default_rng(seed)
    x_left = rng.uniform(-4.0, -1.0, n_per_cluster)
    x_right = rng.uniform(2.0, 5.0, n_per_cluster)
    y_left = x_left + rng.normal(0.0, 1.0, n_per_cluster)
    y_right = x_right + rng.normal(0.0, 0.1, n_per_cluster)
    return np.concatenate([x_left, x_right]), np.concatenate([y_left, y_right])


def toy_uncertainties(
    x: ArrayLike, y: ArrayLike, query: ArrayLike, seed: int = 0
) -> dict[str, NDArray[np.float64]]:
    """Figs. 4.3b-e: a 2-component BGMM on (x, y); MAP, aleatoric/epistemic std, entropies.

    The entropies are the closed-form lower bounds of the aleatoric, epistemic and full
    (aleatoric + epistemic) conditionals, each moment-matched to a GMM.
    """
    data = np.column_stack([np.asarray(x, float), np.asarray(y, float)])
    bgmm = BayesianGaussianMixture(n_components=2, covariance_type="full", random_state=seed)
    mixture, _ = t_mixture_from_bgmm(bgmm.fit(data))
    q = np.asarray(query, dtype=np.float64)[:, None]
    conditional = mixture.condition([0], q)
    weights, means = conditional.weights, conditional.means
    factor = conditional.dofs / (conditional.dofs - 2)
    aleatoric = factor[None, :, None, None] * conditional.aleatoric()
    _, _, epistemic = conditional.epistemic_gmm()
    best = np.argmax(weights, axis=1)
    rows = np.arange(len(q))
    return {
        "query": q[:, 0],
        "map": means[rows, best, 0],
        "aleatoric_std": np.sqrt(np.einsum("mk,mk->m", weights, aleatoric[:, :, 0, 0])),
        "epistemic_std": np.sqrt(np.einsum("mk,mk->m", weights, epistemic[:, :, 0, 0])),
        "entropy_aleatoric": gmm_entropy_lower_bound(weights, means, aleatoric),
        "entropy_epistemic": gmm_entropy_lower_bound(weights, means, epistemic),
        "entropy_total": gmm_entropy_lower_bound(weights, means, aleatoric + epistemic),
        "component_means": mixture.means,
        "component_covariances": mixture.covariances(),
    }


def toy_gp(
    x: ArrayLike, y: ArrayLike, query: ArrayLike, noise_std: float
) -> dict[str, NDArray[np.float64]]:
    """Fig. 4.4: a GP (squared-exponential, zero mean, fixed noise) on the toy data.

    The kernel's amplitude and length scale are fitted by marginal likelihood within
    bounds (length scale 0.5-20) for the given noise, as the thesis does not state them.
    """
    kernel = ConstantKernel(1.0, (1e-2, 1e3)) * RBF(2.0, (0.5, 20.0)) + WhiteKernel(
        noise_std**2, "fixed"
    )
    with warnings.catch_warnings():
        # With the low noise the length scale goes to its bound to fit the noisy cluster:
        # that is the point of the figure, not a problem to report.
        warnings.simplefilter("ignore", ConvergenceWarning)
        gp = GaussianProcessRegressor(kernel, random_state=0).fit(np.asarray(x, float)[:, None], y)
    mean, std = gp.predict(np.asarray(query, float)[:, None], return_std=True)
    return {"query": np.asarray(query, float), "mean": mean, "std": std, "kernel": str(gp.kernel_)}


def coin_entropies() -> dict[str, float]:
    """Section 4.5.1: outcome entropies of the fair gold coin and the tricked silver coin."""

    def entropy(p: Sequence[float]) -> float:
        q = np.asarray(p, dtype=np.float64)
        return float(-np.sum(q * np.log(q)))

    gold = entropy([0.5, 0.5])
    silver = 0.5 * entropy([0.6, 0.4]) + 0.5 * entropy([0.7, 0.3])
    return {"gold": gold, "silver": silver}
