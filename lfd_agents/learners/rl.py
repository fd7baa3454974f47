"""Reinforcement-learning baselines with stable-baselines3, step-based and episodic.

* **Step-based**: every registered env trains as it is (actions are already in
  ``[-1, 1]``; rewards are dense and sum to the task cost up to a constant, see each
  task's docstring). :func:`make_step_env` adds Gymnasium's ``RescaleObservation`` to
  map the declared observation bounds to ``[-1, 1]``; :func:`make_vec_env` builds
  SB3 vector envs, by default over the id's native vector env (one process, the
  worlds' physics in MuJoCo's threads). :class:`StepPolicy` runs a trained model as a
  closed-loop movement through :func:`lfd_envs.execute`, so it is evaluated by the
  same :func:`lfd_envs.execution.evaluate_movements` as every learner.
* **Episodic** (black-box, as fancy_gym): :class:`EpisodicEnv` turns a task env into a
  one-step contextual problem; the observation is the context (rescaled to
  ``[-1, 1]``), one action is the weight vector of a ProMP (the normalised RBFs of
  :mod:`lfd_agents.primitives.basis`: by default evenly spread as
  :class:`~lfd_agents.BayesianProMP`'s, or any basis matrix such as chapter 5's; one block
  of ``n_basis`` weights per movement column),
  mapped affinely as ``weights = mean + scale * action``; the whole movement is executed
  through ``execute`` and the reward is minus the task cost.
  :meth:`EpisodicEnv.from_demonstrations` sets ``mean`` and ``scale`` from the ridge
  weights of demonstrations (their mean and ``spread`` standard deviations), so that
  ``action = 0`` is the demonstrations' mean movement.

``stable_baselines3`` is imported only where it is needed (the ``rl`` extra).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import RescaleObservation
from gymnasium.wrappers.utils import rescale_box
from numpy.typing import ArrayLike, NDArray

from lfd_agents._validation import seed_from
from lfd_agents.primitives.basis import (
    evenly_spread_rbf_basis,
    ridge_weights,
    trajectories_from_weights,
)
from lfd_envs.context_box import ContextBox
from lfd_envs.control.joint import ServoSchedule
from lfd_envs.control.reference import Reference
from lfd_envs.environment import LfdEnv, unwrap
from lfd_envs.execution import execute
from lfd_envs.records import Trajectory

ALGORITHMS = ("PPO", "SAC", "TD3")


def make_step_env(env_id: str, **kwargs: Any) -> gym.Env[Any, Any]:
    """``gym.make(env_id)`` with observations rescaled from their bounds to ``[-1, 1]``."""
    env = gym.make(env_id, **kwargs)
    shape = env.observation_space.shape
    assert shape is not None
    return RescaleObservation(
        env, np.full(shape, -1.0, np.float32), np.full(shape, 1.0, np.float32)
    )


#: How :func:`make_vec_env` runs its worlds.
VEC_BACKENDS = ("native", "subprocess", "dummy")


def make_vec_env(
    env_id: str, n_envs: int = 2, *, backend: str = "native", seed: int = 0, **kwargs: Any
) -> Any:
    """An SB3 vector env of ``n_envs`` worlds of ``env_id``, observations in ``[-1, 1]``.

    ``backend="native"`` (default): the id's native vector env in this process
    (:class:`~lfd_agents.learners.sb3_vector.NativeVecEnv` over ``gym.make_vec``: the worlds'
    physics in MuJoCo's threads, their per-period Python in one loop; it runs inside the
    runner's worker processes, where a ``SubprocVecEnv`` cannot start). ``"subprocess"``:
    SB3's ``SubprocVecEnv`` of :func:`make_step_env`, one process per world;
    ``"dummy"``: SB3's ``DummyVecEnv`` of it. World ``i`` is seeded ``seed + i`` in every
    backend, and the three give the same transitions. ``kwargs`` go to ``gym.make_vec``
    (native) or to ``gym.make`` (the others).
    """
    if backend not in VEC_BACKENDS:
        raise ValueError(f"backend must be one of {VEC_BACKENDS}, found {backend!r}")
    if backend == "native":
        from lfd_agents.learners.sb3_vector import NativeVecEnv

        env = NativeVecEnv(env_id, n_envs, **kwargs)
        env.seed(seed)
        return env
    from stable_baselines3.common.env_util import make_vec_env as sb3_make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    return sb3_make_vec_env(
        make_step_env,
        n_envs=n_envs,
        seed=seed,
        env_kwargs={"env_id": env_id, **kwargs},
        vec_env_cls=SubprocVecEnv if backend == "subprocess" else DummyVecEnv,
    )


def make_model(algorithm: str, env: Any, *, seed: int = 0, **kwargs: Any) -> Any:
    """An SB3 ``PPO``, ``SAC`` or ``TD3`` with an MLP policy on ``env``."""
    import stable_baselines3 as sb3

    if algorithm not in ALGORITHMS:
        raise ValueError(f"algorithm must be one of {ALGORITHMS}, found {algorithm!r}")
    return getattr(sb3, algorithm)("MlpPolicy", env, seed=seed, verbose=0, **kwargs)


def rescale_observation(observation: ArrayLike, space: gym.spaces.Box) -> NDArray[np.float32]:
    """The map of :func:`make_step_env` (Gymnasium's ``rescale_box``) onto ``[-1, 1]``."""
    ones = np.ones(space.shape, np.float32)
    _, forward, _ = rescale_box(space, -ones, ones)
    return np.asarray(forward(np.asarray(observation, dtype=space.dtype)), dtype=np.float32)


class StepPolicy:
    """A step-based SB3 model as a closed-loop movement for :func:`lfd_envs.execute`.

    ``policy(env)`` rescales the env's last observation like :func:`make_step_env`,
    asks the model for a deterministic action and returns the env's reference for it
    (:meth:`LfdEnv.action_reference`). :meth:`movement_at` gives it the shape of a
    learner's ``predict`` (the context is already in the observation).
    """

    def __init__(self, model: Any) -> None:
        self.model = model

    def __call__(self, env: LfdEnv) -> Reference | ServoSchedule:  # noqa: D102
        observation = rescale_observation(env.last_observation, env.observation_space)
        action, _ = self.model.predict(observation, deterministic=True)
        return env.action_reference(action)

    def movement_at(
        self, context: NDArray[np.float64]
    ) -> Callable[[LfdEnv], Reference | ServoSchedule]:
        """The closed-loop movement for ``context``: this policy."""
        return self


class EpisodicEnv(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """One-step contextual episodes: ProMP weights in, minus the task cost out.

    Parameters
    ----------
    env : gymnasium.Env
        A task environment (wrappers are looked through for ``execute``).
    columns : sequence of str
        The task's movement columns.
    time : array-like of shape (T,)
        Sample times of the movement (s).
    mean, scale : array-like of shape (n_basis * len(columns),)
        ``weights = mean + scale * action``; ``scale > 0``.
    n_basis : int, default 20
        RBFs per column (evenly spread, as :class:`~lfd_agents.BayesianProMP`'s).
    basis : array-like of shape (T, n_basis), optional
        Another basis (e.g. ``rbf_basis(T, 30)``, chapter 5's); overrides ``n_basis``.
    movement_low, movement_high : array-like of shape (len(columns),), optional
        Bounds the movement is clipped to before execution; by default the task's
        declared movement bounds (``task.movement_spec``) when ``columns`` are the task's
        movement columns, so that no action commands a target the task refuses.

    Attributes
    ----------
    basis : ndarray of shape (T, n_basis)
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        env: gym.Env[Any, Any],
        columns: Sequence[str],
        time: ArrayLike,
        mean: ArrayLike,
        scale: ArrayLike,
        *,
        n_basis: int = 20,
        basis: ArrayLike | None = None,
        movement_low: ArrayLike | None = None,
        movement_high: ArrayLike | None = None,
    ) -> None:
        self.env = env
        self.columns = tuple(columns)
        self.time = np.asarray(time, dtype=np.float64)
        if self.time.ndim != 1 or self.time.size < 2 or np.any(np.diff(self.time) <= 0):
            raise ValueError("time must be increasing sample times, at least 2")
        if basis is None:
            self.basis = evenly_spread_rbf_basis(self.time.size, int(n_basis))
        else:
            self.basis = np.asarray(basis, dtype=np.float64)
            if self.basis.ndim != 2 or self.basis.shape[0] != self.time.size:
                raise ValueError(
                    f"basis must have shape (T = {self.time.size}, n_basis), "
                    f"found {self.basis.shape}"
                )
        self.n_basis = self.basis.shape[1]
        size = self.n_basis * len(self.columns)
        self.mean = np.asarray(mean, dtype=np.float64)
        self.scale = np.asarray(scale, dtype=np.float64)
        if self.mean.shape != (size,) or self.scale.shape != (size,):
            raise ValueError(
                f"mean and scale must have shape ({size},) = n_basis x columns, found "
                f"{self.mean.shape} and {self.scale.shape}"
            )
        if np.any(~(self.scale > 0)):
            raise ValueError("scale must be > 0")
        spec = unwrap(env).task.movement_spec
        default = spec.columns == self.columns
        self.movement_low = spec.low if movement_low is None and default else movement_low
        self.movement_high = spec.high if movement_high is None and default else movement_high
        space = unwrap(env).context_space
        self.context_box = ContextBox.from_space(space, "EpisodicEnv")
        self.context_low, self.context_high = self.context_box.low, self.context_box.high
        self.observation_space = gym.spaces.Box(-1.0, 1.0, space.shape, dtype=np.float32)
        self.action_space = gym.spaces.Box(-1.0, 1.0, (size,), dtype=np.float32)
        self.context = (self.context_low + self.context_high) / 2

    @classmethod
    def from_demonstrations(
        cls,
        env: gym.Env[Any, Any],
        trajectories: ArrayLike,
        columns: Sequence[str],
        time: ArrayLike,
        *,
        n_basis: int = 20,
        basis: ArrayLike | None = None,
        spread: float = 2.0,
        floor: float = 1e-3,
        **kwargs: Any,
    ) -> EpisodicEnv:
        """Action scaling from demonstrations (n, T, len(columns)) sampled at ``time``.

        ``mean`` = the mean ridge weights (ridge 1e-6); ``scale`` = ``spread`` times
        their standard deviation, at least ``floor`` (units of the movement).
        """
        data = np.asarray(trajectories, dtype=np.float64)
        time = np.asarray(time, dtype=np.float64)
        if data.ndim != 3 or data.shape[1:] != (time.size, len(columns)) or len(data) < 1:
            raise ValueError(
                f"trajectories must have shape (n >= 1, T = {time.size}, {len(columns)}), "
                f"found {data.shape}"
            )
        if not np.all(np.isfinite(data)):
            raise ValueError("trajectories must be finite")
        phi = (
            evenly_spread_rbf_basis(time.size, n_basis)
            if basis is None
            else np.asarray(basis, dtype=np.float64)
        )
        weights = ridge_weights(phi, data, 1e-6)
        std = weights.std(axis=0) if len(weights) > 1 else np.zeros(weights.shape[1])
        return cls(
            env,
            columns,
            time,
            weights.mean(axis=0),
            np.maximum(spread * std, floor),
            basis=phi,
            **kwargs,
        )

    # ------------------------------------------------------------- mapping
    def weights(self, action: ArrayLike) -> NDArray[np.float64]:
        """The ProMP weights of an action (clipped to the action space)."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape or not np.all(np.isfinite(a)):
            raise ValueError(
                f"action must be {self.action_space.shape} finite values, found shape {a.shape}"
                + ("" if a.shape != self.action_space.shape else " with NaN or inf")
            )
        return self.mean + self.scale * np.clip(a, -1.0, 1.0)

    def movement(self, action: ArrayLike) -> Trajectory:
        """The movement an action encodes: ``Phi w`` per column, clipped to the bounds."""
        values = trajectories_from_weights(self.basis, self.weights(action))
        if self.movement_low is not None or self.movement_high is not None:
            values = np.clip(values, self.movement_low, self.movement_high)
        return Trajectory(self.time, values, self.columns)

    def observe(self, context: ArrayLike) -> NDArray[np.float32]:
        """The observation of a context: rescaled from the context box to ``[-1, 1]``."""
        return np.clip(self.context_box.to_unit(context), -1.0, 1.0).astype(np.float32)

    # ------------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Draw a context (or take ``options["context"]``) and observe it."""
        super().reset(seed=seed)
        options = dict(options or {})
        if options.get("context") is not None:
            self.context = self.context_box.validate(options["context"])
        else:
            self.context = self.context_box.sample(self.np_random)
        self._seed = seed_from(self.np_random)
        return self.observe(self.context), {"context": self.context.copy()}

    def step(
        self, action: ArrayLike
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Execute the whole movement of ``action``; reward = minus the task cost."""
        if not hasattr(self, "_seed"):
            raise RuntimeError("call reset() first")
        rollout = execute(self.env, self.movement(action), context=self.context, seed=self._seed)
        info = {k: v for k, v in rollout.info.items() if np.isscalar(v)}
        info["task_cost"] = rollout.task_cost
        return self.observe(self.context), -float(rollout.task_cost), True, False, info

    def movement_at(self, model: Any) -> Callable[[NDArray[np.float64]], Trajectory]:
        """``context -> movement`` of a trained SB3 model, for ``evaluate_movements``."""

        def policy(context: NDArray[np.float64]) -> Trajectory:
            action, _ = model.predict(self.observe(context), deterministic=True)
            return self.movement(action)

        return policy
