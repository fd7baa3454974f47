"""An lfd native vector env as a stable-baselines3 ``VecEnv`` (imports ``stable_baselines3``).

:class:`NativeVecEnv` steps the N worlds of an :class:`~lfd_envs.vector.LfdVectorEnv` in
one process (their physics in MuJoCo's threads) with SB3's conventions: observations
rescaled from their bounds to ``[-1, 1]`` as :func:`~lfd_agents.learners.rl.make_step_env`
does, same-step autoreset (a finished world is reset at once; its last observation is
``info["terminal_observation"]``), ``info["TimeLimit.truncated"]`` for a truncated
episode, and the seeds of :meth:`seed` used at the next :meth:`reset` (world ``i`` of
``seed(s)`` gets ``s + i``, as SB3's ``DummyVecEnv``). Use it through
:func:`~lfd_agents.learners.rl.make_vec_env`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import gymnasium as gym
import numpy as np
from gymnasium.wrappers.utils import rescale_box
from numpy.typing import NDArray
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from lfd_envs.vector import LfdVectorEnv


class NativeVecEnv(VecEnv):
    """SB3's ``VecEnv`` over ``gym.make_vec(env_id, num_envs=n_envs)`` (see the module).

    Parameters
    ----------
    env_id : str
        A registered lfd id.
    n_envs : int
        Number of worlds.
    **kwargs
        Passed to ``gym.make_vec`` (e.g. ``n_threads``, ``max_episode_steps``).
    """

    def __init__(self, env_id: str, n_envs: int, **kwargs: Any) -> None:
        vector = gym.make_vec(
            env_id, num_envs=n_envs, vectorization_mode="vector_entry_point", **kwargs
        )
        if not isinstance(vector.unwrapped, LfdVectorEnv):
            raise TypeError(f"{env_id} has no lfd native vector env")
        self.vector: LfdVectorEnv = vector.unwrapped
        single = self.vector.single_observation_space
        assert isinstance(single, gym.spaces.Box)
        ones = np.ones(single.shape, np.float32)
        rescaled, self._rescale, _ = rescale_box(single, -ones, ones)
        self.render_mode = self.vector.render_mode
        super().__init__(n_envs, rescaled, self.vector.single_action_space)
        self._actions: NDArray[np.float64] | None = None

    def _observe(self, observations: NDArray[np.float32]) -> NDArray[np.float32]:
        return np.asarray(self._rescale(observations), dtype=np.float32)

    def reset(self) -> NDArray[np.float32]:
        """Reset every world with the seeds of :meth:`seed` (if any) and the options."""
        seeds = list(self._seeds)
        options = self._options[0] if self._options and self._options[0] else None
        observations, infos = self.vector.reset(
            seed=None if all(s is None for s in seeds) else seeds, options=options
        )
        self.reset_infos = _split_infos(infos, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return self._observe(observations)

    def step_async(self, actions: NDArray[Any]) -> None:  # noqa: D102
        shape = cast(tuple[int, ...], self.action_space.shape)
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs, *shape)

    def step_wait(self) -> tuple[NDArray[np.float32], NDArray[np.float32], NDArray[np.bool_], list]:
        """The step of :meth:`step_async`'s actions; finished worlds are reset at once."""
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        observations, rewards, terminated, truncated, infos = self.vector.step(self._actions)
        self._actions = None
        dones = terminated | truncated
        observed = self._observe(observations)
        split = _split_infos(infos, self.num_envs)
        if dones.any():
            reset_obs, reset_infos = self.vector.reset(options={"reset_mask": dones})
            fresh = self._observe(reset_obs)
            reset_split = _split_infos(reset_infos, self.num_envs)
            for i in np.flatnonzero(dones):
                split[i]["terminal_observation"] = observed[i].copy()
                split[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                self.reset_infos[i] = reset_split[i]
            observed[dones] = fresh[dones]
        return observed, rewards.astype(np.float32), dones, split

    def close(self) -> None:  # noqa: D102
        self.vector.close()

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:  # noqa: D102
        if attr_name == "render_mode":
            return [self.vector.render_mode] * len(self._indices(indices))
        return [getattr(self.vector.envs[i], attr_name) for i in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:  # noqa: D102
        for i in self._indices(indices):
            setattr(self.vector.envs[i], attr_name, value)

    def env_method(  # noqa: D102
        self, method_name: str, *method_args: Any, indices: Any = None, **method_kwargs: Any
    ) -> list[Any]:
        return [
            getattr(self.vector.envs[i], method_name)(*method_args, **method_kwargs)
            for i in self._indices(indices)
        ]

    def env_is_wrapped(self, wrapper_class: type, indices: Any = None) -> list[bool]:  # noqa: D102
        return [False] * len(self._indices(indices))

    def _indices(self, indices: Any) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices)


def _split_infos(infos: dict[str, Any], n: int) -> list[dict[str, Any]]:
    """Gymnasium's vector infos (arrays and ``_key`` masks) as one dict per world."""
    split: list[dict[str, Any]] = [{} for _ in range(n)]
    for key, values in infos.items():
        if key.startswith("_"):
            continue
        mask = infos.get(f"_{key}")
        for i in range(n):
            if mask is None or mask[i]:
                value = values[i]
                split[i][key] = value.item() if isinstance(value, np.generic) else value
    return split
