"""FourierMP: hyperparameters, tracking (Algorithm 4), generation and errors (thesis 3.3-3.5).

Small windows (T = 20, D = 2) keep it fast. Evidence: the documented defaults, closed
forms of the tracking rule (a rate of 1 jumps to the target in one step), Eq. (3.19)
written as an explicit matrix product, Eq. (3.15) solved directly, the brute-force cost of
Eq. (3.14). The larger tests of the thesis's properties: ``test_fmp_promp.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from lfd_agents import FourierMP

T, D = 20, 2


def windows(n: int = 16, seed: int = 0) -> np.ndarray:
    """Windows of two ellipses of random phase (two clusters of weights), (n, T, D)."""
    rng = np.random.default_rng(seed)
    t = np.arange(T)
    phase = rng.uniform(0, 2 * np.pi, n)[:, None]
    size = np.where(np.arange(n) % 2 == 0, 1.0, 2.0)[:, None]
    x = 0.1 * size * np.cos(2 * np.pi * t / T + phase)
    y = 0.2 * size * np.sin(2 * np.pi * t / T + phase)
    return np.stack([x, y], axis=-1) + 0.003 * rng.normal(size=(n, T, D))


@pytest.fixture(scope="module")
def model() -> FourierMP:
    return FourierMP(n_components=2, random_state=0).fit(windows())


@pytest.fixture(scope="module")
def jumper() -> FourierMP:
    """``tracking_rate = 1``: every gain is 1, tracking reaches its target in one step.

    The thesis's tracking (``phase="window"``): the target is the component's own mean.
    """
    return FourierMP(
        n_components=2, tracking_rate=1.0, remap_samples=4, phase="window", random_state=0
    ).fit(windows())


# ------------------------------------------------------------- hyperparameters


def test_defaults_are_the_documented_ones() -> None:
    assert FourierMP().get_params() == {
        "n_components": 10,
        "reg_covar": 1e-2,
        "lam": 1e-8,
        "tracking_rate": 0.05,
        "remap_samples": 10,
        "phase": "estimate",
        "symmetrize": False,
        "max_iter": 200,
        "random_state": None,
    }


def test_fit_keeps_the_lower_bound_and_accepts_the_edges_of_the_ranges() -> None:
    """One Gaussian from two windows; ``remap_samples = 1`` and ``tracking_rate = 1``."""
    one = FourierMP(n_components=1, remap_samples=1, tracking_rate=1.0).fit(windows(n=2))
    assert one.means_.shape == (1, T * D)
    assert isinstance(one.lower_bound_, float) and np.isfinite(one.lower_bound_)
    # One component: map_partial has a single candidate.
    _, component = one.map_partial(windows(n=1)[0, :3], [0, 1, 2])
    assert component == 0


def test_symmetrised_windows_are_the_demonstration_then_its_reverse() -> None:
    demos = windows(n=4)[:, :10]
    model = FourierMP(n_components=1, symmetrize=True, remap_samples=3).fit(demos)
    signals = model.basis_ @ model.training_weights_.reshape(4, D, 2 * 10).transpose(0, 2, 1)
    full = model.scale_ * signals
    np.testing.assert_allclose(full, np.concatenate([demos, demos[:, ::-1]], axis=1), atol=1e-10)


# ------------------------------------------------------------------ tracking


def test_tracking_gains_give_the_rate_to_the_most_variable_weight(model: FourierMP) -> None:
    """``min(rate * max(diag S) / S_ii, 1)``: rate at the most variable weight, 1/S_ii shape."""
    variances = np.diag(model.covariances_[0])
    gains = model.tracking_gains(0)
    assert gains[np.argmax(variances)] == pytest.approx(0.05, rel=1e-12)
    assert np.all((gains >= 0.05 - 1e-15) & (gains <= 1.0))
    below = gains < 1.0
    products = gains[below] * variances[below]
    np.testing.assert_allclose(products, products[0], rtol=1e-10)


def test_a_rate_of_one_jumps_to_the_target_and_covariances_follow_equation_3_19(
    jumper: FourierMP,
) -> None:
    start = windows(n=1, seed=3)[0, :3]
    result = jumper.track(start, [0, 1, 2])
    np.testing.assert_array_equal(result.indices, np.arange(3, T))
    mean = jumper.means_[result.component]
    np.testing.assert_allclose(result.weights, mean, rtol=1e-12)
    mean_path = jumper.trajectory_from_weights(mean)
    np.testing.assert_allclose(result.positions, mean_path[3:], rtol=1e-10, atol=1e-12)
    # Eq. (3.19) as a matrix product: rows kron(I_D, B_t) of the weights' covariance.
    cov = jumper.covariances_[result.component]
    for n, t in enumerate(result.indices):
        rows = np.kron(np.eye(D), jumper.basis_[t])
        expected = jumper.scale_**2 * rows @ cov @ rows.T
        np.testing.assert_allclose(result.covariances[n], expected, rtol=1e-10, atol=1e-14)
    assert np.all(np.linalg.eigvalsh(result.covariances) > 0)


def test_sampled_targets_are_seeded_cholesky_draws_of_the_component(jumper: FourierMP) -> None:
    """``mode="sample"`` tracks ``mu + chol(S) z``, ``z`` the generator's standard normals.

    The stream is pinned (seeded experiments reproduce their numbers); with a rate of 1
    the final weights are the sampled target itself.
    """
    start = windows(n=1, seed=4)[0, :1]
    sampled = jumper.track(start, [0], mode="sample", random_state=7)
    mean = jumper.means_[sampled.component]
    z = np.random.default_rng(7).standard_normal(T * D)
    chol = np.linalg.cholesky(jumper.covariances_[sampled.component])
    np.testing.assert_allclose(sampled.weights, mean + chol @ z, rtol=1e-10, atol=1e-12)
    again = jumper.track(start, [0], mode="sample", random_state=7)
    np.testing.assert_array_equal(again.positions, sampled.positions)
    with pytest.raises(ValueError, match=r"^mode must be 'mean' or 'sample', found 'median'$"):
        jumper.track(start, [0], mode="median")  # type: ignore[arg-type]


# ---------------------------------------------------------------- map_partial


@pytest.mark.parametrize("between", [0.0, 0.5])
def test_map_partial_solves_equation_3_15_and_minimises_equation_3_14(between: float) -> None:
    """A large ``lam`` (1), so that every term of the cost matters: brute force per component.

    The start is on component 0's mean path (``between = 0``) or half-way to component 1's;
    each component's weights come from Eq. (3.15) solved directly (explicit precision), its
    cost from Eq. (3.14) (misfit, ``- lam log pi_j``, the prior term), the choice from the
    lowest cost. Here a misfit written ``y + B w`` or a ``+ lam log pi_j`` choose the other.
    """
    model = FourierMP(n_components=2, lam=1.0, random_state=0).fit(windows())
    paths = model.trajectory_from_weights(model.means_)
    y = (1 - between) * paths[0, :1] + between * paths[1, :1]
    w, component = model.map_partial(y, [0])
    rows = np.kron(np.eye(D), model.basis_[[0]])
    target = y.T.reshape(-1) / model.scale_
    costs, solutions = [], []
    for j in range(2):
        precision = np.linalg.inv(model.covariances_[j])
        lhs = rows.T @ rows + precision
        solution = np.linalg.solve(lhs, rows.T @ target + precision @ model.means_[j])
        misfit, deviation = target - rows @ solution, solution - model.means_[j]
        costs.append(
            misfit @ misfit - np.log(model.mixture_weights_[j]) + deviation @ precision @ deviation
        )
        solutions.append(solution)
    assert component == int(np.argmin(costs))
    np.testing.assert_allclose(w, solutions[component], rtol=1e-6, atol=1e-9)


# ---------------------------------------------------------------- generation


def test_generate_tracks_the_first_window_from_index_0_and_has_the_asked_length(
    model: FourierMP,
) -> None:
    start = np.array([0.15, -0.1])
    trajectory = model.generate(start, T)
    np.testing.assert_array_equal(trajectory[0], start)
    np.testing.assert_allclose(trajectory[1:], model.track(start, [0]).positions, rtol=1e-12)
    # One sample beyond the first window needs a second window.
    assert model.generate(start, T + 1).shape == (T + 1, D)
    np.testing.assert_array_equal(model.generate(start, 1), start[None])


def test_sampled_generation_samples_every_window(jumper: FourierMP) -> None:
    """With a rate of 1 a mean window lies on a component's mean path; sampled ones do not."""
    start = np.array([0.1, 0.0])
    T_K = T - 4
    mean = jumper.generate(start, T + T_K)
    sampled = jumper.generate(start, T + T_K, mode="sample", random_state=2)
    paths = jumper.trajectory_from_weights(jumper.means_)  # (2, T, D)

    def distance_to_mean_paths(window: np.ndarray) -> float:
        return min(float(np.abs(window - p[-len(window) :]).max()) for p in paths)

    assert distance_to_mean_paths(mean[1:T]) < 1e-9
    assert distance_to_mean_paths(mean[T:]) < 1e-9
    assert distance_to_mean_paths(sampled[1:T]) > 1e-3
    assert distance_to_mean_paths(sampled[T:]) > 1e-3


# -------------------------------------------------------------------- errors


def test_errors_name_the_estimator_the_argument_and_the_valid_range(model: FourierMP) -> None:
    Y = windows(n=4)
    with pytest.raises(ValueError, match=r"^FourierMP: n_components must be >= 1, found 0$"):
        FourierMP(n_components=0).fit(Y)
    with pytest.raises(ValueError, match=r"^FourierMP: lam must be a finite number > 0"):
        FourierMP(n_components=2, lam=0.0).fit(Y)
    with pytest.raises(ValueError, match=r"^FourierMP: reg_covar must be a finite number >= 0"):
        FourierMP(n_components=2, reg_covar=-1.0).fit(Y)
    with pytest.raises(ValueError, match=r"^tracking_rate must be in \(0, 1\], found 1.5$"):
        FourierMP(n_components=2, tracking_rate=1.5).fit(Y)
    with pytest.raises(ValueError, match=r"^FourierMP\.fit: Y contains NaN or inf$"):
        FourierMP(n_components=2).fit(np.full((4, T, D), np.nan))
    with pytest.raises(
        ValueError,
        match=r"^FourierMP\.fit: Y has T = 20 samples per trajectory, so remap_samples must be "
        r"in \[1, T - 1\] = \[1, 19\], found 20$",
    ):
        FourierMP(n_components=2, remap_samples=T).fit(Y)
    with pytest.raises(ValueError, match=r"^w has 7 values in its last axis, expected T D = 40$"):
        model.trajectory_from_weights(np.zeros((2, 3, 7)))
    assert model.sample().shape == (1, T, D)
    with pytest.raises(ValueError, match=r"^FourierMP\.map_partial: y_partial has shape \(3,\)"):
        model.map_partial(np.zeros(3), [0])
    with pytest.raises(ValueError, match=r"^indices must be 3 integers, found array\(\[0, 1\]\)$"):
        model.map_partial(np.zeros((3, D)), [0, 1])
    with pytest.raises(ValueError, match=r"^indices must be 1 integers, found array\(\[0\.5\]\)$"):
        model.map_partial(np.zeros(D), [0.5])
    with pytest.raises(ValueError, match=r"^indices must lie in \[0, 19\], found \[-1\]$"):
        model.map_partial(np.zeros(D), [-1])
    with pytest.raises(ValueError, match=r"^FourierMP\.generate: start has shape \(3,\)"):
        model.generate(np.zeros(3), 5)
    with pytest.raises(
        ValueError, match=r"^FourierMP\.generate: start must be one position \(2,\)$"
    ):
        model.generate(np.zeros((2, D)), 5)
    for bad in (0, 2.5):
        with pytest.raises(ValueError, match=rf"^n_steps must be a positive integer, found {bad}$"):
            model.generate(np.zeros(D), bad)


# ------------------------------------------------------------- phase estimate


def _eight(t: np.ndarray, period: int = 40) -> np.ndarray:
    """The lemniscate of Gerono, one period every ``period`` samples, (n, 2)."""
    a = 2 * np.pi * np.asarray(t, dtype=float) / period
    return np.stack([np.sin(a), np.sin(2 * a) / 2], -1)


@pytest.fixture(scope="module")
def eights() -> np.ndarray:
    """Windows of 120 samples every 10 of a noisy 8-shape of period 40 (issue 29's case)."""
    rng = np.random.default_rng(0)
    signal = _eight(np.arange(2000)) + 0.01 * rng.normal(size=(2000, 2))
    return np.array([signal[s : s + 120] for s in range(0, 1880, 10)])


def _rmse_and_lag(model: FourierMP, start: float) -> tuple[float, float]:
    """RMSE of 240 generated samples to the clean cycle, and the shift that minimises it."""
    out = model.generate(_eight([start])[0], 240)
    rmse = float(np.sqrt(np.mean((out - _eight(start + np.arange(240))) ** 2)))
    shifts = np.linspace(-5, 5, 401)
    errors = [np.mean((out - _eight(start + s + np.arange(240))) ** 2) for s in shifts]
    return rmse, float(shifts[int(np.argmin(errors))])


def test_generation_follows_the_cycle_from_any_start_phase(eights: np.ndarray) -> None:
    """From 20 start phases between the windows' phases: no lag, the thesis's on-window RMSE.

    The yardstick is the thesis's generation started on a window's phase (10 and 30; 0
    and 20 are the 8's crossing, where one start point cannot tell the direction). Every
    phase has a lag below half a sample; the median RMSE is within 2x of the yardstick and
    the worst within 4x (the spread is that of the chosen component's mean, estimated from
    noisy windows: 0.0017-0.0077 here, against 0.52 for the thesis's between window phases).
    """
    thesis = FourierMP(random_state=0, phase="window").fit(eights)
    on_window = np.median([_rmse_and_lag(thesis, s)[0] for s in (10.0, 30.0)])
    model = FourierMP(random_state=0).fit(eights)
    found = [_rmse_and_lag(model, float(s)) for s in np.arange(20) * 2 + 1]
    rmse = np.array([r for r, _ in found])
    assert np.all(np.abs([lag for _, lag in found]) < 0.5), found
    assert np.median(rmse) < 2 * on_window and rmse.max() < 4 * on_window, (rmse, on_window)
    # The thesis's generation lags between window phases (the case the estimate fixes).
    between, lag = _rmse_and_lag(thesis, 5.0)
    assert between > 20 * on_window and abs(lag) > 2


def test_the_estimated_phase_is_the_shift_of_the_observed_samples(eights: np.ndarray) -> None:
    """Windows all at phase 0 (every 40 samples): a start at 7.3 samples is a shift of 7.3."""
    rng = np.random.default_rng(1)
    signal = _eight(np.arange(2000)) + 0.001 * rng.normal(size=(2000, 2))
    model = FourierMP(n_components=2, random_state=0).fit(
        np.array([signal[s : s + 120] for s in range(0, 1880, 40)])
    )
    observed = _eight(7.3 + np.arange(5))
    component, shift = model.estimate_phase(observed, np.arange(5))
    assert abs((shift - 7.3 + 20) % 40 - 20) < 0.05
    mean, covariance = model.shifted_component(component, shift)
    path = model.trajectory_from_weights(mean)
    np.testing.assert_allclose(path[:5], observed, atol=0.01)
    assert covariance.shape == (240, 240) and np.allclose(covariance, covariance.T)
    with pytest.raises(ValueError, match="phase must be one of"):
        FourierMP(n_components=2, phase="nearest").fit(eights[:4])
    # The phase estimate validates what tracking is given, as Algorithm 3 does.
    with pytest.raises(ValueError, match=r"indices must lie in \[0, 119\]"):
        model.track(observed[:1], [500])
    with pytest.raises(ValueError, match="indices must be 1 integers"):
        model.estimate_phase(observed[:1], [0, 1])
