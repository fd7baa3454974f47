"""Native vector envs: N worlds of one task stepped together, their physics in MuJoCo's threads.

``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")`` (the default mode
for every ``lfd/`` id) returns an :class:`LfdVectorEnv`: a ``gymnasium.vector.VectorEnv``
whose step runs every world's control period (its :meth:`LfdEnv.period_loop
<lfd_envs.environment.LfdEnv.period_loop>`, the code of a single env's step) and, where the
loops ask for physics steps, runs the steps of all worlds in one ``mujoco.rollout`` call
(:class:`RolloutStepper`: a persistent ``Rollout`` with one thread per core; every world
keeps its own ``MjModel`` and ``MjData``, since the impedance law writes its tendon
coefficients into the model). World ``i`` gives the transitions of ``gym.make(id)`` reset
with seed ``seed + i`` and fed the same actions (tested on every id), with Gymnasium 1.x's
next-step autoreset.

Contexts per world: ``reset(options={"context": array of shape (N, d)})`` (a (d,) context
applies to every world); other options go to every world's ``reset`` unchanged;
``options={"reset_mask": bool array (N,)}`` resets only those worlds. Infos are Gymnasium's
vector infos: per key an array over the worlds and a ``_key`` mask of the worlds that gave it.

:class:`lfd_agents.learners.sb3_vector.NativeVecEnv` wraps an :class:`LfdVectorEnv` as a
stable-baselines3 ``VecEnv`` (SB3's conventions: same-step autoreset with
``terminal_observation`` in the info, ``TimeLimit.truncated``), so that PPO and SAC train on
N worlds in one process.
"""

from __future__ import annotations

import importlib
import os
from collections.abc import Callable, Mapping, Sequence
from typing import Any, cast

import gymnasium as gym
import mujoco
import mujoco.rollout
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import ArrayLike, NDArray

from lfd_envs.control.tracking import TrackingOutcome
from lfd_envs.environment import LfdEnv
from lfd_envs.registration import VECTOR_PREFIX, task_bundle

#: The MuJoCo state a rollout starts from (and returns at every step).
FULL_STATE = int(mujoco.mjtState.mjSTATE_FULLPHYSICS)
#: What a step reads besides the state: controls, applied forces, equality switches, mocap.
STEP_INPUTS = int(
    mujoco.mjtState.mjSTATE_CTRL
    | mujoco.mjtState.mjSTATE_QFRC_APPLIED
    | mujoco.mjtState.mjSTATE_XFRC_APPLIED
    | mujoco.mjtState.mjSTATE_EQ_ACTIVE
    | mujoco.mjtState.mjSTATE_MOCAP_POS
    | mujoco.mjtState.mjSTATE_MOCAP_QUAT
)


#: Worlds stepping at once from which a task's batched step is used (LfdVectorEnv.min_batch):
#: measured on throwing, 1 world 0.43x the single env's rate through the batch and 0.9x
#: through its own period; 8 worlds 1.03x through the batch.
MIN_BATCH = 4
#: Physics steps of a run (worlds x steps) from which the rollout threads are used.
THREADED_STEPS = 48


class RolloutStepper:
    """Runs the physics steps that many worlds' tracking loops ask for, in one rollout per run.

    Every world's loop (a generator of :func:`~lfd_envs.control.tracking.tracking_loop`'s
    protocol) runs its Python up to the point where it needs ``count`` physics steps; the
    steps of all worlds that asked for the same count then run together: the first
    ``count - 1`` in one ``mujoco.rollout`` call from each world's state with its inputs
    (``STEP_INPUTS``, held over the run as ``mj_step(count)`` holds them), the last one by
    ``mj_step`` on the world's own data, so that what the world's data holds afterwards
    (contacts, sensor readings, positions of the last step) is what ``mj_step(count)``
    leaves; all ``count`` in the rollout where no world's task reads more than the state
    (:attr:`Task.reads_step_data <lfd_envs.task.Task.reads_step_data>` False). The models
    disable the solver's warm start (``make_panda_spec``), so a step
    depends on the state alone and the runs equal ``mj_step(count)`` bit for bit. A world
    whose rollout ends at the wrong time or not finite (MuJoCo resets an unstable
    simulation) runs its ``count`` steps again by ``mj_step`` from its own state, which
    gives the single env's warnings and outcome.

    Parameters
    ----------
    model : mujoco.MjModel
        A model of the worlds (they share its sizes).
    n_threads : int, optional
        Rollout threads; ``os.cpu_count()`` by default (0: the calling thread).
    """

    def __init__(self, model: mujoco.MjModel, n_threads: int | None = None) -> None:
        threads = (os.cpu_count() or 1) if n_threads is None else int(n_threads)
        if threads < 0:
            raise ValueError(f"n_threads must be >= 0, found {n_threads}")
        self.n_threads = threads
        self._rollout = mujoco.rollout.Rollout(nthread=threads)
        self._serial = mujoco.rollout.Rollout(nthread=0)
        self._scratch = [mujoco.MjData(model) for _ in range(max(threads, 1))]
        self._nstate = mujoco.mj_stateSize(model, FULL_STATE)
        self._ninput = mujoco.mj_stateSize(model, STEP_INPUTS)
        self._nsensor = model.nsensordata
        self._buffers: dict[tuple[int, int], tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
        self._checked: set[tuple[int, int]] = set()

    def _outputs(self, n: int, steps: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The rollout's output arrays for ``n`` worlds and ``steps`` steps (kept, reused)."""
        key = (n, steps)
        buffers = self._buffers.get(key)
        if buffers is None:
            buffers = self._buffers[key] = (
                np.empty((n, steps, self._nstate)),
                np.empty((n, steps, self._nsensor)),
            )
        return buffers

    def close(self) -> None:
        """Stop the rollout threads."""
        self._rollout.close()
        self._serial.close()

    def run(self, worlds: Sequence[LfdEnv], loops: Sequence[Any]) -> list[TrackingOutcome]:
        """Drive ``loops[i]`` on ``worlds[i]`` to their ends; their return values."""
        outcomes: list[Any] = [None] * len(loops)
        pending: dict[int, int] = {}
        for i, loop in enumerate(loops):
            self._advance(i, loop, None, pending, outcomes, first=True)
        while pending:
            by_count: dict[int, list[int]] = {}
            for i, count in pending.items():
                by_count.setdefault(count, []).append(i)
            pending = {}
            for count, rows in by_count.items():
                self.step([worlds[i] for i in rows], count)
                for i in rows:
                    self._advance(i, loops[i], None, pending, outcomes, first=False)
        return outcomes

    @staticmethod
    def _advance(
        i: int,
        loop: Any,
        value: None,
        pending: dict[int, int],
        outcomes: list[Any],
        *,
        first: bool,
    ) -> None:
        try:
            pending[i] = next(loop) if first else loop.send(value)
        except StopIteration as stop:
            outcomes[i] = stop.value

    def step(self, worlds: Sequence[LfdEnv], count: int) -> NDArray[np.bool_]:
        """``count`` physics steps of every world (see the class docstring).

        Returns, per world, whether all its steps ran in the rollout and ended finite at
        the right time: its own data then stepped through none of them, so it has raised
        no MuJoCo warning and holds a finite state (``Physics.unstable_reason`` would say
        None). False where a world ran by ``mj_step`` (the fallback, a last step on its
        data, or a run of one world).
        """
        # The last step on the world's data unless no task reads what a step leaves there.
        last = int(any(world.task.reads_step_data for world in worlds))
        if count > last and len(worlds) > 1:
            n = len(worlds)
            states = np.empty((n, self._nstate))
            inputs = np.empty((n, 1, self._ninput))
            for k, world in enumerate(worlds):
                mujoco.mj_getState(world.model, world.data, states[k], FULL_STATE)
                mujoco.mj_getState(world.model, world.data, inputs[k, 0], STEP_INPUTS)
            steps = count - last
            # Threads pay off for enough work only (their wake-up costs some physics steps),
            # and with one chunk of worlds per thread (measured: 32 throwing worlds of 2
            # steps, 3.8 us per physics step in chunks of 16 on 2 threads, 4.8 in chunks of
            # 1, 6.0 on the calling thread; 8 worlds: 9.3 threaded, 6.4 on the caller).
            threaded = self.n_threads > 1 and n * steps >= THREADED_STEPS
            pool, scratch = (
                (self._rollout, self._scratch) if threaded else (self._serial, self._scratch[:1])
            )
            # Checked once per shape by the wrapper, then straight to MuJoCo's C (the
            # wrapper's checks loop over the models in Python).
            out, sensors = self._outputs(n, steps)
            pool.rollout(
                [world.model for world in worlds],
                scratch,
                states,
                np.repeat(inputs, steps, axis=1) if steps > 1 else inputs,
                control_spec=STEP_INPUTS,
                nstep=steps,
                state=out,
                sensordata=sensors,
                chunk_size=-(-n // max(self.n_threads, 1)) if threaded else 1,
                skip_checks=(n, steps) in self._checked,
            )
            self._checked.add((n, steps))
            final = out[:, -1]
            timestep = worlds[0].model.opt.timestep
            expected = states[:, 0] + (count - last) * timestep
            good = (np.abs(final[:, 0] - expected) <= 1e-9 * np.maximum(1.0, expected)) & (
                np.all(np.isfinite(final), axis=1)
            )
            for k, world in enumerate(worlds):
                if good[k]:
                    mujoco.mj_setState(world.model, world.data, final[k], FULL_STATE)
                    if last:
                        mujoco.mj_step(world.model, world.data, 1)
                else:
                    mujoco.mj_step(world.model, world.data, count)
            return good & (last == 0)
        for world in worlds:
            mujoco.mj_step(world.model, world.data, count)
        return np.zeros(len(worlds), dtype=bool)


class LfdVectorEnv(VectorEnv):
    """``num_envs`` worlds of one lfd task (see the module docstring).

    Parameters
    ----------
    make_env : callable
        Builds one world: ``make_env(**env_kwargs) -> LfdEnv`` (an id's entry point).
    num_envs : int
        Number of worlds (>= 1).
    max_episode_steps : int, optional
        Truncation after this many steps, as ``gym.make``'s ``TimeLimit`` (``gym.make_vec``
        passes the id's).
    n_threads : int, optional
        Threads of the physics (:class:`RolloutStepper`); one per core by default.
    **env_kwargs
        Passed to ``make_env`` (e.g. ``render_mode``).
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        make_env: Callable[..., gym.Env[Any, Any]],
        num_envs: int,
        *,
        max_episode_steps: int | None = None,
        n_threads: int | None = None,
        **env_kwargs: Any,
    ) -> None:
        if isinstance(num_envs, bool) or int(num_envs) != num_envs or num_envs < 1:
            raise ValueError(f"num_envs must be a positive integer, found {num_envs!r}")
        if max_episode_steps is not None and (
            int(max_episode_steps) != max_episode_steps or max_episode_steps < 1
        ):
            raise ValueError(
                f"max_episode_steps must be a positive integer or None, found {max_episode_steps!r}"
            )
        self.num_envs = int(num_envs)
        self.envs: list[LfdEnv] = []
        for _ in range(self.num_envs):
            env = make_env(**env_kwargs)
            if not isinstance(env, LfdEnv):
                raise TypeError(f"make_env must build an LfdEnv, found {type(env).__name__}")
            self.envs.append(env)
        first = self.envs[0]
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(first.observation_space, self.num_envs)
        self.action_space = batch_space(first.action_space, self.num_envs)
        self.context_space = first.context_space
        self.render_mode = first.render_mode
        self.metadata = {**first.metadata, "autoreset_mode": AutoresetMode.NEXT_STEP}
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.stepper = RolloutStepper(first.model, n_threads)
        #: The task's batched step (Task.period_batch), None: every world's own period.
        self.batch = None if self.render_mode == "human" else first.task.period_batch(self.envs)
        #: Worlds stepping from which the batch is used; fewer step through their own
        #: periods, which costs less for one or two worlds (both give the same transitions).
        self.min_batch = MIN_BATCH
        n = self.num_envs
        self._observations = np.zeros((n, *first.observation_space.shape), dtype=np.float32)
        self._elapsed = np.zeros(n, dtype=np.int64)
        self._autoreset = np.zeros(n, dtype=bool)
        self._started = np.zeros(n, dtype=bool)

    @property
    def env_name(self) -> str:
        """The id (for messages)."""
        return self.spec.id if self.spec is not None else self.envs[0].env_name

    # ---------------------------------------------------------------- gym API
    def reset(
        self,
        *,
        seed: int | Sequence[int | None] | None = None,
        options: Mapping[str, Any] | None = None,
    ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Reset every world (or those of ``options["reset_mask"]``).

        ``seed``: an int gives world ``i`` the seed ``seed + i``; a sequence gives one per
        world. ``options["context"]``: (N, d) contexts, one per world, or one (d,) for all.
        """
        n = self.num_envs
        seeds: list[int | None]
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        else:
            seeds = list(cast(Sequence[int | None], seed))
            if len(seeds) != n:
                raise ValueError(f"seed: expected {n} seeds (one per world), found {len(seeds)}")
        options = {} if options is None else dict(options)
        mask = options.pop("reset_mask", None)
        if mask is None:
            mask = np.ones(n, dtype=bool)
        else:
            mask = np.asarray(mask)
            if mask.shape != (n,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(
                    f"options['reset_mask'] must be a bool array of shape ({n},) with a True "
                    f"entry, found {mask!r:.80}"
                )
        contexts = self._contexts(options.pop("context", None))
        infos: dict[str, Any] = {}
        for i in np.flatnonzero(mask):
            world_options = dict(options)
            if contexts is not None:
                world_options["context"] = contexts[i]
            observation, info = self.envs[i].reset(seed=seeds[i], options=world_options)
            self._observations[i] = observation
            infos = self._add_info(infos, info, int(i))
        self._elapsed[mask] = 0
        self._autoreset[mask] = False
        self._started[mask] = True
        return self._observations.copy(), infos

    def step(
        self, actions: ArrayLike
    ) -> tuple[
        NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict
    ]:
        """One control period of every world; ended worlds are reset instead (next-step)."""
        if not self._started.all():
            raise RuntimeError("call reset() first: some worlds were never reset")
        n = self.num_envs
        action_array = np.asarray(actions, dtype=np.float64)
        expected = (n, *cast(tuple[int, ...], self.single_action_space.shape))
        if action_array.shape != expected:
            raise ValueError(f"actions must have shape {expected}, found {action_array.shape}")
        rewards = np.zeros(n)
        terminated = np.zeros(n, dtype=bool)
        truncated = np.zeros(n, dtype=bool)
        world_infos: list[dict[str, Any]] = [{} for _ in range(n)]
        stepping = np.flatnonzero(~self._autoreset)
        if stepping.size >= self.min_batch and self.batch is not None:
            obs, rew, term, trunc, step_infos = self.batch.step(
                stepping, action_array[stepping], self.stepper
            )
            self._observations[stepping] = obs
            rewards[stepping], terminated[stepping], truncated[stepping] = rew, term, trunc
            for i, info in zip(stepping, step_infos, strict=True):
                world_infos[i] = info
        elif stepping.size:
            loops = [
                self.envs[i].period_loop(self.envs[i].action_reference(action_array[i]))
                for i in stepping
            ]
            outcomes = self.stepper.run([self.envs[i] for i in stepping], loops)
            for i, outcome in zip(stepping, outcomes, strict=True):
                observation, reward, term_i, trunc_i, info = self.envs[i].finish_period(outcome)
                self._observations[i] = observation
                rewards[i], terminated[i], truncated[i] = reward, term_i, trunc_i
                world_infos[i] = info
        self._elapsed[stepping] += 1
        if self.max_episode_steps is not None:
            truncated[stepping] |= self._elapsed[stepping] >= self.max_episode_steps
        for i in np.flatnonzero(self._autoreset):
            observation, world_infos[i] = self.envs[i].reset()
            self._observations[i] = observation
            self._elapsed[i] = 0
        infos = merge_infos(world_infos)
        self._autoreset = terminated | truncated
        return self._observations.copy(), rewards, terminated, truncated, infos

    def render(self) -> tuple[Any, ...] | None:
        """Every world's render (None without a render mode)."""
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode to make_vec")
            return None
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        """Close the worlds and stop the physics threads."""
        for env in self.envs:
            env.close()
        self.stepper.close()

    # ---------------------------------------------------------------- helpers
    def _contexts(self, context: Any) -> NDArray[np.float64] | None:
        """(N, d) contexts from ``options["context"]`` ((N, d) or (d,)), or None."""
        if context is None:
            return None
        array = np.asarray(context, dtype=np.float64)
        d = self.context_space.shape[0]
        if array.shape == (d,):
            return np.broadcast_to(array, (self.num_envs, d))
        if array.shape != (self.num_envs, d):
            raise ValueError(
                f"{self.env_name}: options['context'] must have shape ({self.num_envs}, {d}) "
                f"(one context per world) or ({d},), found {array.shape}"
            )
        return array


class VectorEntryPoint:
    """The ``vector_entry_point`` of an id: builds :class:`LfdVectorEnv` of its entry point.

    ``gym.make_vec`` calls it with ``num_envs``, the id's ``max_episode_steps`` and the
    id's and the user's keyword arguments. Registered ids name it by a string,
    ``lfd_envs.vector:vector_<task name>``, which this module resolves (module
    ``__getattr__``) through the task's bundle.
    """

    def __init__(self, entry_point: str | Callable[..., gym.Env[Any, Any]]) -> None:
        self.entry_point = entry_point

    def __call__(self, num_envs: int = 1, **kwargs: Any) -> LfdVectorEnv:  # noqa: D102
        make_env = self.entry_point
        if isinstance(make_env, str):
            module, _, name = make_env.partition(":")
            make_env = getattr(importlib.import_module(module), name)
        return LfdVectorEnv(make_env, num_envs, **kwargs)

    def __repr__(self) -> str:
        return f"VectorEntryPoint({self.entry_point!r})"


def __getattr__(name: str) -> VectorEntryPoint:
    """``vector_<task name>``: the vector entry point of a registered task."""
    if name.startswith(VECTOR_PREFIX):
        bundle = task_bundle(name.removeprefix(VECTOR_PREFIX))
        return VectorEntryPoint(bundle.entry_point)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def merge_infos(infos: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One info dict per world as Gymnasium's vector infos: per key an array, a ``_key`` mask.

    Numbers and bools become float, int and bool arrays (0 where a world gave none), other
    values object arrays (None where a world gave none), as ``VectorEnv._add_info`` builds
    them, in one pass.
    """
    n = len(infos)
    merged: dict[str, Any] = {}
    keys: dict[str, None] = {}
    for info in infos:
        keys.update(dict.fromkeys(info))
    everyone = np.ones(n, dtype=bool)
    for key in keys:
        given = [key in info for info in infos]
        mask = everyone if all(given) else np.array(given)
        values = [info.get(key) for info in infos]
        present = [v for v, m in zip(values, given, strict=True) if m]
        kinds = {type(v) for v in present}
        if kinds <= _BOOLS:
            dtype: Any = np.bool_
        elif kinds <= _INTS:
            dtype = np.int64
        elif kinds <= _NUMBERS:
            dtype = np.float64
        else:
            dtype = None
        if dtype is not None:
            array = np.array([v if m else 0 for v, m in zip(values, given, strict=True)], dtype)
        else:
            array = np.empty(n, dtype=object)
            for i, (value, m) in enumerate(zip(values, given, strict=True)):
                if m:
                    array[i] = value
        merged[key] = array
        merged[f"_{key}"] = mask.copy() if mask is everyone else mask
    return merged


_BOOLS = {bool, np.bool_}
_INTS = {int, np.int32, np.int64}
_NUMBERS = _BOOLS | _INTS | {float, np.float32, np.float64}
