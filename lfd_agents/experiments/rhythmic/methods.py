"""The methods of thesis chapter 3's experiments as library functions (the study runs them).

* :func:`table_3_1`: 8-shape heat-map KL divergences of FMP and ProMP-VM-Mult.
* :func:`toy_point_to_point`: Fig. 3.3, symmetrised FMP against an RBF ProMP mixture.
* :func:`limit_cycles`: Figs. 3.5-3.7 and 3.10, generation from start positions
  inside and outside the demonstrations.
* :func:`generation_spread`: Fig. 3.11, 400-step generation in mean and sample mode.
* :func:`wiping_on_robot`: FMP learned from the oracle's wiping demonstration and
  executed on ``lfd/PandaWiping-v0``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike, NDArray

import lfd_envs  # noqa: F401
from lfd_agents.core.runner import run
from lfd_agents.learners.rhythmic import FMPAgent
from lfd_agents.maths.metrics import (
    HeatmapGrid,
    cycle_to_cycle_spread,
    forward_and_reverse_kl,
    fundamental_period,
    limit_cycle_distance,
)
from lfd_agents.primitives.fmp import FourierMP, Phase
from lfd_agents.primitives.promp import ProMP, promp_vm, promp_vm_mixture, promp_vm_mult
from lfd_envs.domains.wiping.bundle import wiping_starts
from lfd_envs.domains.wiping.dataset import RhythmicDataset, make_rhythmic_dataset
from lfd_envs.domains.wiping.oracle import RhythmicOracle
from lfd_envs.environment import unwrap
from lfd_envs.oracle import FixedDurationOracle
from lfd_envs.signals import cut_periods

# --------------------------------------------------------------------- Table 3.1


def table_3_1(
    seeds: Sequence[int] = (0, 1, 2, 3, 4),
    *,
    duration: float | None = None,
    n_samples: int = 10_000,
    datasets: Sequence[RhythmicDataset] | None = None,
) -> dict[str, Any]:
    """Forward and reverse KL of FMP and ProMP-VM-Mult against the 8-shape demonstrations.

    For every seed: a new 8-shape dataset (``make_rhythmic_dataset("eight", seed=s)``,
    3 minutes unless ``duration`` says otherwise) unless ``datasets`` are given, both
    models fitted with ``random_state = s`` (M = 10), ``n_samples`` trajectories from
    each, heat-maps on the demonstrations' grid (:class:`~lfd_agents.maths.metrics.HeatmapGrid`
    defaults: principal plane, 60 x 60 cells, 10 % margin, 1-cell smoothing).

    Returns
    -------
    dict
        ``per_seed`` (list of dicts), ``mean`` and ``std`` over seeds of each of
        ``fmp_forward``, ``fmp_reverse``, ``mult_forward``, ``mult_reverse``, and the
        heat-maps of the first seed under ``heatmaps``.
    """
    per_seed = []
    heatmaps: dict[str, NDArray[np.float64]] = {}
    for n, seed in enumerate(seeds):
        dataset = (
            datasets[n]
            if datasets is not None
            else make_rhythmic_dataset("eight", seed=seed, duration=duration)
        )
        windows = dataset.windows
        grid = HeatmapGrid.from_demonstrations(windows)
        truth = grid.heatmap(windows)
        row: dict[str, float] = {"seed": float(seed), "n_windows": float(windows.shape[0])}
        models: dict[str, FourierMP | ProMP] = {
            "fmp": FourierMP(n_components=10, random_state=seed),
            "mult": promp_vm_mult(n_components=10, random_state=seed),
        }
        for name, model in models.items():
            model.fit(windows)
            heat = grid.heatmap(model.sample(n_samples, random_state=seed))
            row[f"{name}_forward"], row[f"{name}_reverse"] = forward_and_reverse_kl(heat, truth)
            if n == 0:
                heatmaps[name] = heat
        if n == 0:
            heatmaps["demonstrations"] = truth
        per_seed.append(row)
    keys = ("fmp_forward", "fmp_reverse", "mult_forward", "mult_reverse")
    return {
        "per_seed": per_seed,
        "mean": {k: float(np.mean([r[k] for r in per_seed])) for k in keys},
        "std": {k: float(np.std([r[k] for r in per_seed])) for k in keys},
        "heatmaps": heatmaps,
        "n_samples": n_samples,
        "grid": (
            "principal plane of the demonstrations, 60 x 60 cells, 10 % margin, "
            "1-cell Gaussian smoothing, floor 1e-6"
        ),
    }


# ---------------------------------------------------------------- Fig. 3.3 toy


def toy_demonstrations(
    n_demos: int = 20, n_samples: int = 100, *, random_state: int | np.random.Generator | None = 0
) -> NDArray[np.float64]:
    """Non-aligned point-to-point toy movements like Fig. 3.3a, shape (n_demos, T, 1).

    A smooth step from 0 to ``1 +- 10 %`` whose onset time varies by +-20 % of the
    duration and whose steepness varies by a factor 2, plus a small bump.
    """
    rng = np.random.default_rng(random_state)
    t = np.linspace(0.0, 1.0, n_samples)
    onset = rng.uniform(0.3, 0.7, n_demos)
    steepness = rng.uniform(12.0, 24.0, n_demos)
    height = rng.uniform(0.9, 1.1, n_demos)
    bump = rng.uniform(0.05, 0.15, n_demos)
    curves = height[:, None] / (1.0 + np.exp(-steepness[:, None] * (t - onset[:, None])))
    curves += bump[:, None] * np.exp(-((t - onset[:, None] + 0.15) ** 2) / 0.005)
    return curves[:, :, None]


def _time_points(trajectories: NDArray[np.float64]) -> NDArray[np.float64]:
    n, T, _ = trajectories.shape
    time = np.broadcast_to(np.arange(T, dtype=np.float64)[None, :, None], (n, T, 1))
    return np.concatenate([time, trajectories[..., :1]], axis=-1)


def toy_point_to_point(
    *, n_demos: int = 20, n_samples: int = 100, n_draws: int = 10_000, seed: int = 0
) -> dict[str, Any]:
    """Fig. 3.3: symmetrised FMP (5 Gaussians) against a 20-RBF ProMP with 5 Gaussians.

    Both are scored with the KL of (time, position) heat-maps of ``n_draws`` samples
    against the demonstrations' (same grid conventions as Table 3.1, no projection).
    Also reports the RBF reconstruction error of the demonstrations (Fig. 3.3c).
    """
    demos = toy_demonstrations(n_demos, n_samples, random_state=seed)
    grid = HeatmapGrid.from_demonstrations(_time_points(demos))
    truth = grid.heatmap(_time_points(demos))
    fmp = FourierMP(n_components=5, symmetrize=True, random_state=seed).fit(demos)
    rbf = ProMP(basis="rbf", n_basis=20, n_components=5, random_state=seed).fit(demos)
    results: dict[str, Any] = {"demonstrations": demos}
    for name, model in (("fmp", fmp), ("rbf_promp", rbf)):
        samples = model.sample(n_draws, random_state=seed)
        heat = grid.heatmap(_time_points(samples))
        forward, reverse = forward_and_reverse_kl(heat, truth)
        results[name] = {"forward_kl": forward, "reverse_kl": reverse}
        results[f"{name}_samples"] = samples[:20]
    reconstruction = rbf.trajectory_from_weights(rbf.training_weights_)
    results["rbf_reconstruction_rmse"] = float(np.sqrt(np.mean((reconstruction - demos) ** 2)))
    results["rbf_reconstruction"] = reconstruction
    return results


# ---------------------------------------------------------- Figs. 3.5-3.7, 3.10


def default_starts(dataset: RhythmicDataset) -> dict[str, NDArray[np.float64]]:
    """Start positions: on the demonstrations, inside the pattern, and 10 and 20 cm outside."""
    positions = dataset.positions
    centre = positions.mean(axis=0)
    spread = positions.max(axis=0) - positions.min(axis=0)
    outward = np.zeros(3)
    outward[int(np.argmax(spread[:2]))] = 1.0
    edge = positions[np.argmax(positions @ outward)]
    return {
        "on the demonstrations": positions[len(positions) // 3],
        "centre of the pattern": centre,
        "10 cm outside": edge + 0.10 * outward + np.array([0.0, 0.0, 0.05]),
        "20 cm outside": edge + 0.20 * outward + np.array([0.0, 0.0, 0.10]),
    }


def limit_cycles(
    dataset: RhythmicDataset,
    *,
    starts: dict[str, ArrayLike] | None = None,
    n_steps: int = 240,
    seed: int = 0,
) -> dict[str, Any]:
    """Distance to the demonstrated limit cycle after generating from several starts.

    Models: FMP (M = 10, windows; ``"FMP"`` tracks from the start's estimated phase,
    the default, ``"FMP (window phase)"`` at its windows' phases as in the thesis:
    :attr:`~lfd_agents.primitives.fmp.FourierMP.phase`), ProMP-VM with alignment (one
    aligned period of 40 samples, f = 1, one Gaussian:
    :func:`~lfd_envs.signals.cut_periods`) and ProMP-VM with 10 Gaussians on the windows
    (f = periods per window). ProMPs are conditioned on the start (the most probable
    component's mean, extended periodically). The distance is
    :func:`~lfd_agents.maths.metrics.limit_cycle_distance` over the last period.
    """
    windows = dataset.windows
    period = fundamental_period(dataset.positions[: windows.shape[1]])
    periods_per_window = windows.shape[1] / period
    aligned = cut_periods(dataset.positions, length=period)
    models: dict[str, Any] = {
        "FMP": FourierMP(n_components=10, random_state=seed).fit(windows),
        "FMP (window phase)": FourierMP(n_components=10, phase="window", random_state=seed).fit(
            windows
        ),
        "ProMP-VM (aligned)": promp_vm(random_state=seed).fit(aligned),
        "ProMP-VM (10 Gaussians)": promp_vm_mixture(
            frequency=round(periods_per_window), n_components=10, random_state=seed
        ).fit(windows),
    }
    chosen: dict[str, ArrayLike] = dict(default_starts(dataset)) if starts is None else dict(starts)
    points = dataset.positions
    distances: dict[str, dict[str, float]] = {}
    trajectories: dict[str, dict[str, NDArray[np.float64]]] = {}
    for name, model in models.items():
        distances[name], trajectories[name] = {}, {}
        for label, start in chosen.items():
            trajectory = model.generate(np.asarray(start, dtype=np.float64), n_steps)
            distances[name][label] = limit_cycle_distance(trajectory, points, last=period)
            trajectories[name][label] = trajectory
    start_distance = {
        label: limit_cycle_distance(np.atleast_2d(s), points, last=1) for label, s in chosen.items()
    }
    return {
        "period": period,
        "distances": distances,
        "start_distance": start_distance,
        "trajectories": trajectories,
        "starts": {k: np.asarray(v).tolist() for k, v in chosen.items()},
    }


def generation_spread(
    dataset: RhythmicDataset,
    *,
    n_steps: int = 400,
    n_runs: int = 5,
    seed: int = 0,
    phase: Phase = "estimate",
) -> dict[str, Any]:
    """Fig. 3.11: FMP generations of ``n_steps`` samples in mean and in sample mode.

    ``phase`` is the FMP's (:attr:`~lfd_agents.primitives.fmp.FourierMP.phase`). Reports per
    mode the cycle-to-cycle spread (mean ``|y_t - y_{t-P}|`` after the first window) averaged
    over ``n_runs`` random states, and the spread across runs (mean over time of the per-sample
    standard deviation across runs).
    """
    model = FourierMP(n_components=10, phase=phase, random_state=seed).fit(dataset.windows)
    start = dataset.positions[0]
    period = fundamental_period(dataset.positions[: dataset.windows.shape[1]])
    out: dict[str, Any] = {"period": period}
    for mode in ("mean", "sample"):
        runs = np.stack(
            [
                model.generate(start, n_steps, mode=mode, random_state=seed + r)
                for r in range(n_runs)
            ]
        )
        out[mode] = {
            "cycle_to_cycle_spread": float(
                np.mean(
                    [
                        cycle_to_cycle_spread(run, period, skip=dataset.windows.shape[1])
                        for run in runs
                    ]
                )
            ),
            "across_runs_spread": float(np.mean(np.linalg.norm(runs.std(axis=0), axis=-1))),
        }
        out[f"{mode}_trajectory"] = runs[0]
    return out


# ------------------------------------------------------------------- robot


def wiping_on_robot(
    *,
    seed: int = 0,
    duration: float | None = None,
    starts: ArrayLike | None = None,
    mode: str = "mean",
    phase: Phase = "estimate",
) -> dict[str, Any]:
    """FMP learned from the oracle's wiping demonstration, executed from several starts.

    ``mode`` is the FMP agent's (mean or sample), ``phase`` its FMP's
    (:attr:`~lfd_agents.primitives.fmp.FourierMP.phase`: the start's estimated phase, or
    the windows' phases as in the thesis).

    Runs :func:`lfd_agents.run` with an :class:`~lfd_agents.learners.rhythmic.FMPAgent` (one
    DEMONSTRATION query: the 2-minute wiping demonstration unless ``duration`` says
    otherwise) and evaluates its 20 s movements on ``lfd/PandaWiping-v0`` at the start
    positions (each with a fresh seeded ink pattern).
    """
    env = gym.make("lfd/PandaWiping-v0")
    base = unwrap(env)
    teacher = RhythmicOracle(base)
    oracle: Any = teacher if duration is None else FixedDurationOracle(teacher, duration)
    test = wiping_starts() if starts is None else np.asarray(starts, dtype=np.float64)
    agent = FMPAgent(
        FourierMP(phase=phase),
        mode=mode,
        n_steps=int(round(base.task.episode_duration / base.task.control_dt)),
        random_state=seed,
    )
    history = run(agent, env, oracle, budget=1, test_contexts=test, seed=seed, evaluate_at=[1])
    demonstration = history.results[0]
    return {
        "history": history,
        "ink_left": history.eval_costs[-1].tolist(),
        "ink_erased": (1.0 - history.eval_costs[-1]).tolist(),
        "starts": test.tolist(),
        "demonstration_ink_erased": 1.0 - demonstration.task_cost,
        "n_windows": int(agent.windows_.shape[0]),
    }
