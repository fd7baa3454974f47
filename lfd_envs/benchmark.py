"""Speed of the environments against MuJoCo's raw step rate on their own trajectories.

    lfd bench [--seconds 2] [--rounds 3] [--vector-sizes 1 8 32] [--quick] [--out FILE]
    lfd bench --controllers [--out FILE]        the controllers' tracking instead
    python -m lfd_envs.benchmark ...            (the same)

Everything is measured in one run, in interleaved blocks: every subject runs for
``--seconds`` per round and the rounds cycle through the subjects, so that the load of a
shared machine falls on all of them alike. Printed and written, per registered id and for
Gymnasium's own ``Pusher-v5`` and ``Ant-v5`` as anchors (``gymnasium[mujoco]``, in the
``bench`` and ``dev`` extras):

* env steps per second with random actions (256 drawn before the clock starts, cycled;
  controller, task hooks and observations included), counting the time of ``step``
  only; ``reset`` (called when an episode ends) is timed apart, its own column (ms);
* the raw ``mj_step`` rate of the same model **on the env's own trajectory**: a
  recording pass (the same seed, actions and resets as the timed env, ``--record-steps``
  env steps) notes every physics step the env takes through ``mujoco.mj_step`` or
  ``mj_step2`` (after the env's own ``mj_step1``): the ``mjSTATE_INTEGRATION`` state at
  its start (time, positions, velocities, activations, the sensors' history, the solver's
  warm start, and the inputs: ``ctrl``, applied forces, equality switches, mocap) and
  the model parameters the env writes between steps (``wrap_prm``, ``actuator_gainprm``,
  ``actuator_biasprm``: the impedance law's tendon coefficients). Steps that follow one
  another with nothing written in between form a segment. The raw side replays the
  segments: per segment one ``mj_setState`` of its start state, the parameter entries
  that vary over the recording, then one ``mj_step(nstep)`` call; so it steps the env's
  own states with the env's own controls, contacts included. What the replay does not
  reproduce is the model's visual-only geometry (the liquid's level, the goal marker),
  held as the recording left it; the replay's deviation from the recording (largest
  absolute difference of positions, velocities and activations after each segment) is
  written as ``replay_max_state_error``: round-off where the env's impedance refresh
  sets the actuator velocities in numpy and the replay has MuJoCo compute them (about
  1e-5 at most in the deterministic worlds), any size in the chaotic granular pours;
* the ratio ``env steps/s x physics steps per env step / raw rate``, the Python
  overhead per env step ``1 / env rate - physics steps per env step / raw rate`` (also
  as a multiple of ``Pusher-v5``'s) and the real-time factor (simulated seconds per
  wall-clock second);
* for every ``lfd/`` id and every ``--vector-sizes`` N: the native vector env
  (``gym.make_vec(id, num_envs=N, vectorization_mode="vector_entry_point")``) stepped
  with random batches of actions (autoreset inside; only steps counted), its aggregate
  physics steps per second ``N x physics steps per env step x steps/s``, beside
  ``mujoco.rollout.Rollout(nthread=os.cpu_count())`` alone on the same model: N copies
  of the recording's first state, one env step's physics steps with the recorded
  controls per call; "no vector entry point" where the package has none;
* the speed targets of the step as measured ratio against target, passed or failed;
* when ``panda_gym`` is importable (the ``bench`` extra): ``PandaReach-v3`` and
  ``PandaPush-v3`` steps per second and real-time factor (0.04 s per step), and our
  real-time factor over theirs;
* the time of one 25-goal throwing evaluation (the 5 x 5 grid of the goal space, the
  oracle's placing movement or its drag-free ballistic throw at every goal) by
  ``evaluate_movements`` sequentially and, where it takes ``n_threads``, threaded, with the
  largest difference between the two sets of costs;
* the real-time factor of a 7-s ``lfd/PandaPouring1D-v0`` (and ``-v1``) episode with a
  full pitcher.

The module uses only the public API (``gym.make``, ``gym.make_vec``, ``lfd_envs.execute``,
``evaluate_movements``, the throwing oracle's movement builders, MuJoCo's own functions)
and the standard library's ``json``, so that the same file measures an older commit of
the package (``PYTHONPATH=<checkout> python <this file>``, run from outside the
repository).
"""

from __future__ import annotations

import argparse
import copy
import inspect
import json
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import gymnasium as gym
import mujoco
import mujoco.rollout
import numpy as np
from numpy.typing import NDArray

import lfd_envs
from lfd_envs import execute
from lfd_envs.control import performance
from lfd_envs.execution import evaluate_movements
from lfd_envs.records import Trajectory

PANDA_GYM_IDS = ("PandaReach-v3", "PandaPush-v3")
#: Gymnasium's own MuJoCo envs, the anchors of the overhead per step.
GYMNASIUM_IDS = ("Pusher-v5", "Ant-v5")
#: Simulated seconds per panda-gym step (timestep 0.002 s x 20 substeps).
PANDA_GYM_DT = 0.04
#: Everything one physics step reads from ``mjData``: the state and the inputs.
STEP_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
#: Model arrays an env may write between physics steps (the impedance law's tendons).
MODEL_PARAMETERS = ("wrap_prm", "actuator_gainprm", "actuator_biasprm")
#: The vector env's sizes by default.
VECTOR_SIZES = (1, 8, 32)
NO_VECTOR = "no vector entry point"

Block = Callable[[float], tuple[int, float]]


class EnvTimer:
    """A block runner of random actions on ``env``: ``timer(seconds) -> (steps, step s)``.

    The actions are drawn before the clock starts (``n_actions`` of them, cycled across
    calls), for every env alike: the rate is the env's, not that of ``Box.sample``. The
    env is reset when an episode ends; resets are timed apart (:attr:`resets`,
    :attr:`reset_s`) and do not count in the returned seconds, which are those of
    ``step`` alone. A block lasts ``seconds`` of wall time, resets included.

    Parameters
    ----------
    env : gymnasium.Env
        The env, reset here with ``seed``.
    seed : int, default 0
        Seeds the first reset and the action space.
    n_actions : int, default 256
        Number of actions drawn.
    """

    def __init__(self, env: gym.Env[Any, Any], seed: int = 0, n_actions: int = 256) -> None:
        self.env = env
        env.reset(seed=seed)
        env.action_space.seed(seed)
        self.actions = [env.action_space.sample() for _ in range(n_actions)]
        #: Steps taken so far (the index of the next action, modulo ``n_actions``).
        self.steps = 0
        self.resets = 0
        self.reset_s = 0.0

    def __call__(self, seconds: float) -> tuple[int, float]:
        """Step for ``seconds`` of wall time; returns (steps, seconds spent in ``step``)."""
        env, actions, clock = self.env, self.actions, time.perf_counter
        n, first, stepping = len(actions), self.steps, 0.0
        start = before = clock()
        while True:
            _, _, terminated, truncated, _ = env.step(actions[self.steps % n])
            self.steps += 1
            now = clock()
            stepping += now - before
            if terminated or truncated:
                env.reset()
                after = clock()
                self.reset_s += after - now
                self.resets += 1
                now = after
            before = now
            if now - start >= seconds:
                return self.steps - first, stepping

    @property
    def reset_ms(self) -> float:
        """Mean wall time of a reset so far (ms), NaN before the first."""
        return 1e3 * self.reset_s / self.resets if self.resets else float("nan")


def random_action_block(env: gym.Env[Any, Any], seed: int = 0) -> EnvTimer:
    """A block runner of random actions on ``env``: the :class:`EnvTimer` of ``env``."""
    return EnvTimer(env, seed)


def env_block(env_id: str, seed: int = 0) -> tuple[EnvTimer, dict[str, float]]:
    """The :class:`EnvTimer` of ``env_id`` and its control period and physics steps."""
    if env_id in PANDA_GYM_IDS:
        import panda_gym  # noqa: F401 (registers the ids)

        env = gym.make(env_id)
        dt, substeps = PANDA_GYM_DT, 20
    else:
        env = gym.make(env_id)
        dt, substeps = step_settings(env)
    return EnvTimer(env, seed), {"control_dt_s": dt, "physics_steps_per_env_step": substeps}


def step_settings(env: gym.Env[Any, Any]) -> tuple[float, int]:
    """(control period in s, physics steps per env step) of a MuJoCo env of ours or Gymnasium's."""
    base: Any = env.unwrapped
    if hasattr(base, "frame_skip"):  # Gymnasium's MujocoEnv
        return float(base.dt), int(base.frame_skip)
    return float(base.task.control_dt), int(base.n_substeps)


# ------------------------------------------------------------------ the raw side
@dataclass(frozen=True)
class Recording:
    """An env's physics steps, recorded in segments of steps with nothing written between.

    Attributes
    ----------
    starts : ndarray of shape (n_segments, n_state)
        ``mjSTATE_INTEGRATION`` state at each segment's first step (what it reads).
    lengths : ndarray of shape (n_segments,)
        Physics steps per segment.
    ends : ndarray of shape (n_segments, n_state)
        The state after each segment's last step.
    parameters : dict
        Per model array of :data:`MODEL_PARAMETERS` that varies over the recording:
        ``(first, stop, values)``, the flat index span and its values at every segment,
        an array of shape (n_segments, stop - first).
    episodes : ndarray of shape (n_episodes,)
        The first segment of every episode.
    episode_parameters : dict
        Per other model array that differs between episodes (what ``reset`` writes into
        the model, e.g. which balls collide), its flat values per episode, an array of
        shape (n_episodes, size).
    env_steps, physics_steps : int
        Env steps recorded and the physics steps they took.
    """

    starts: NDArray[np.float64]
    lengths: NDArray[np.intp]
    ends: NDArray[np.float64]
    parameters: dict[str, tuple[int, int, NDArray[np.float64]]]
    episodes: NDArray[np.intp]
    episode_parameters: dict[str, NDArray[Any]]
    env_steps: int
    physics_steps: int


class _StepRecorder:
    """Notes the state and parameters at every physics step of one ``MjData``."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        self.model, self.data = model, data
        self.size = mujoco.mj_stateSize(model, STEP_STATE)
        self.active = False
        self.starts: list[NDArray[np.float64]] = []
        self.ends: list[NDArray[np.float64]] = []
        self.params: list[NDArray[np.float64]] = []
        self.lengths: list[int] = []
        self._last: NDArray[np.float64] | None = None
        #: Set when an episode starts: its first step notes the model's arrays.
        self.new_episode = True
        self.episodes: list[tuple[int, dict[str, NDArray[Any]]]] = []

    def _state(self) -> NDArray[np.float64]:
        state = np.empty(self.size)
        mujoco.mj_getState(self.model, self.data, state, STEP_STATE)
        return state

    def _parameters(self) -> NDArray[np.float64]:
        return np.concatenate([getattr(self.model, name).ravel() for name in MODEL_PARAMETERS])

    def before(self) -> None:
        state, params = self._state(), self._parameters()
        last = self._last
        if (
            last is not None
            and np.array_equal(state, last)
            and np.array_equal(params, self.params[-1])
        ):
            self.lengths[-1] += 1
        else:
            self.starts.append(state)
            self.ends.append(state)
            self.params.append(params)
            self.lengths.append(1)
        if self.new_episode:
            self.new_episode = False
            model = self.model
            arrays = {
                name: np.array(getattr(model, name)).ravel()
                for name in dir(model)
                if not name.startswith("_")
                and name not in MODEL_PARAMETERS
                and isinstance(getattr(model, name, None), np.ndarray)
            }
            self.episodes.append((len(self.starts) - 1, arrays))

    def after(self) -> None:
        self._last = self.ends[-1] = self._state()


@contextmanager
def _recording_steps(recorder: _StepRecorder) -> Iterator[None]:
    """``mujoco.mj_step`` and ``mj_step2`` note the recorder's data while it is active."""
    step, step2 = mujoco.mj_step, mujoco.mj_step2

    def recorded_step(m: mujoco.MjModel, d: mujoco.MjData, nstep: int = 1) -> None:
        if not (recorder.active and d is recorder.data):
            step(m, d, nstep)
            return
        for _ in range(nstep):
            recorder.before()
            step(m, d)
            recorder.after()

    def recorded_step2(m: mujoco.MjModel, d: mujoco.MjData) -> None:
        if not (recorder.active and d is recorder.data):
            step2(m, d)
            return
        recorder.before()  # after the env's mj_step1 and what it wrote then
        step2(m, d)
        recorder.after()

    mujoco.mj_step, mujoco.mj_step2 = recorded_step, recorded_step2
    try:
        yield
    finally:
        mujoco.mj_step, mujoco.mj_step2 = step, step2


def record_physics(env: gym.Env[Any, Any], seed: int = 0, env_steps: int = 1000) -> Recording:
    """Record the physics of ``env_steps`` steps of :class:`EnvTimer`'s actions and resets.

    The same seed, actions and resets as ``EnvTimer(env, seed)``: the trajectory the timed
    env starts with. Only the physics of ``step`` is recorded (not that of ``reset``).

    Raises
    ------
    RuntimeError
        If the env took other than ``physics steps per env step`` physics steps per step
        through ``mujoco.mj_step`` / ``mj_step2`` (it steps its physics some other way).
    """
    base: Any = env.unwrapped
    substeps = step_settings(env)[1]
    timer = EnvTimer(env, seed)
    recorder = _StepRecorder(base.model, base.data)
    actions, n = timer.actions, len(timer.actions)
    with _recording_steps(recorder):
        for k in range(env_steps):
            recorder.active = True
            _, _, terminated, truncated, _ = env.step(actions[k % n])
            recorder.active = False
            if terminated or truncated:
                env.reset()
                recorder.new_episode = True
    lengths = np.asarray(recorder.lengths, dtype=np.intp)
    physics_steps = int(lengths.sum())
    if physics_steps != env_steps * substeps:
        raise RuntimeError(
            f"{env.spec.id if env.spec else env}: recorded {physics_steps} physics steps for "
            f"{env_steps} env steps, expected {env_steps * substeps} ({substeps} per step): "
            "the env steps its physics other than through mujoco.mj_step / mj_step2"
        )
    params = np.asarray(recorder.params)
    parameters: dict[str, tuple[int, int, NDArray[np.float64]]] = {}
    offset = 0
    for name in MODEL_PARAMETERS:
        size = getattr(base.model, name).size
        varies = np.flatnonzero(
            np.any(params[:, offset : offset + size] != params[0, offset : offset + size], axis=0)
        )
        if varies.size:
            first, stop = int(varies[0]), int(varies[-1]) + 1
            parameters[name] = (first, stop, params[:, offset + first : offset + stop].copy())
        offset += size
    first_arrays = recorder.episodes[0][1]
    episode_parameters = {
        name: np.asarray([arrays[name] for _, arrays in recorder.episodes])
        for name, values in first_arrays.items()
        if any(not np.array_equal(values, arrays[name]) for _, arrays in recorder.episodes)
    }
    return Recording(
        np.asarray(recorder.starts),
        lengths,
        np.asarray(recorder.ends),
        parameters,
        np.asarray([first for first, _ in recorder.episodes], dtype=np.intp),
        episode_parameters,
        env_steps,
        physics_steps,
    )


def _parameter_writes(
    model: mujoco.MjModel, recording: Recording
) -> list[tuple[NDArray[np.float64], slice, list[NDArray[np.float64]]]]:
    """(flat view of the model array, span, values per segment) of every varying parameter."""
    writes = []
    for name, (first, stop, values) in recording.parameters.items():
        flat = getattr(model, name).reshape(-1)
        writes.append((flat, slice(first, stop), list(values)))
    return writes


def _episode_writes(
    model: mujoco.MjModel, recording: Recording
) -> dict[int, list[tuple[NDArray[Any], NDArray[Any]]]]:
    """Per first segment of an episode: (flat view of the model array, values) to write."""
    writes: dict[int, list[tuple[NDArray[Any], NDArray[Any]]]] = {}
    for name, values in recording.episode_parameters.items():
        flat = getattr(model, name).reshape(-1)
        for first, episode_values in zip(recording.episodes.tolist(), values, strict=True):
            writes.setdefault(first, []).append((flat, episode_values))
    return writes


def replay_block(model: mujoco.MjModel, recording: Recording) -> Block:
    """A block runner of ``mj_step`` on the recorded segments: (physics steps, s) per call.

    Per segment: ``mj_setState`` of its start, the varying parameters written into
    ``model``, one ``mj_step(nstep)`` call; the segments cycle across calls.
    """
    data = mujoco.MjData(model)
    starts, lengths = list(recording.starts), recording.lengths.tolist()
    writes = _parameter_writes(model, recording)
    episode_writes = _episode_writes(model, recording)
    n, position = len(starts), [0]
    set_state, step = mujoco.mj_setState, mujoco.mj_step

    def block(seconds: float) -> tuple[int, float]:
        steps, i, clock = 0, position[0], time.perf_counter
        start = clock()
        while clock() - start < seconds:
            for _ in range(32):
                if i in episode_writes:
                    for flat, values in episode_writes[i]:  # noqa: B007
                        flat[:] = values
                set_state(model, data, starts[i], STEP_STATE)
                for flat, span, per_segment in writes:
                    flat[span] = per_segment[i]
                step(model, data, lengths[i])
                steps += lengths[i]
                i = i + 1 if i + 1 < n else 0
        position[0] = i
        return steps, clock() - start

    return block


def replay_error(model: mujoco.MjModel, recording: Recording) -> float:
    """Largest absolute difference between the replayed and the recorded segment ends.

    Over ``mjSTATE_PHYSICS`` (positions, velocities, activations, history): the env's
    refresh computes the actuator velocities in numpy, the replay in MuJoCo, so the two
    differ at round-off, which stiff contacts grow and the granular pour's balls make
    chaotic.
    """
    data, recorded = mujoco.MjData(model), mujoco.MjData(model)
    writes = _parameter_writes(model, recording)
    episode_writes = _episode_writes(model, recording)
    physics = mujoco.mjtState.mjSTATE_PHYSICS
    state, expected = (np.empty(mujoco.mj_stateSize(model, physics)) for _ in range(2))
    error = 0.0
    for i, (begin, length) in enumerate(zip(recording.starts, recording.lengths, strict=True)):
        for flat_episode, values_episode in episode_writes.get(i, []):
            flat_episode[:] = values_episode
        mujoco.mj_setState(model, data, begin, STEP_STATE)
        for flat, span, values in writes:
            flat[span] = values[i]
        mujoco.mj_step(model, data, int(length))
        mujoco.mj_getState(model, data, state, physics)
        mujoco.mj_setState(model, recorded, recording.ends[i], STEP_STATE)
        mujoco.mj_getState(model, recorded, expected, physics)
        error = max(error, float(np.max(np.abs(state - expected))))
    return error


# --------------------------------------------------------------- the vector side
def vector_block(
    env_id: str, n_envs: int, seed: int = 0, mode: str = "vector_entry_point"
) -> Block | None:
    """A block runner of ``vec.step`` with random batches: (vector steps, s) per call.

    ``vec = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode=mode)``; None where
    the id has no vector entry point. Autoresets happen inside ``step`` and are timed
    with it; only steps are counted.
    """
    try:
        vec = gym.make_vec(env_id, num_envs=n_envs, vectorization_mode=mode)
    except (gym.error.Error, ValueError, TypeError):
        return None
    vec.reset(seed=seed)
    vec.action_space.seed(seed)
    actions = [vec.action_space.sample() for _ in range(64)]
    count = [0]

    def block(seconds: float) -> tuple[int, float]:
        steps, clock = 0, time.perf_counter
        start = clock()
        while clock() - start < seconds:
            vec.step(actions[count[0] % 64])
            count[0] += 1
            steps += 1
        return steps, clock() - start

    return block


def rollout_block(
    model: mujoco.MjModel, recording: Recording, n_worlds: int, nstep: int
) -> tuple[Block, Callable[[], None]]:
    """``mujoco.rollout`` alone: N copies of the recording's first state, ``nstep`` steps.

    The controls are the recorded ones of the first ``nstep`` physics steps, on a copy of
    ``model`` with the first segment's parameters, in a ``Rollout`` of
    ``os.cpu_count()`` threads. Returns the block runner, (physics steps, s) per call,
    and the function that closes the rollout's threads.
    """
    model = copy.deepcopy(model)
    for flat, span, values in _parameter_writes(model, recording):
        flat[span] = values[0]
    for flat_episode, values_episode in _episode_writes(model, recording).get(0, []):
        flat_episode[:] = values_episode
    scratch = mujoco.MjData(model)
    controls = []
    for begin, length in zip(recording.starts, recording.lengths, strict=True):
        mujoco.mj_setState(model, scratch, begin, STEP_STATE)
        controls += [scratch.ctrl.copy()] * int(length)
        if len(controls) >= nstep:
            break
    mujoco.mj_setState(model, scratch, recording.starts[0], STEP_STATE)
    full = mujoco.mjtState.mjSTATE_FULLPHYSICS
    first = np.empty(mujoco.mj_stateSize(model, full))
    mujoco.mj_getState(model, scratch, first, full)
    threads = os.cpu_count() or 1
    runner = mujoco.rollout.Rollout(nthread=threads)
    models, datas = [model] * n_worlds, [mujoco.MjData(model) for _ in range(threads)]
    initial = np.tile(first, (n_worlds, 1))
    warmstart = np.tile(scratch.qacc_warmstart, (n_worlds, 1))
    control = np.tile(np.asarray(controls[:nstep]), (n_worlds, 1, 1))
    states = np.empty((n_worlds, nstep, first.size))
    sensors = np.empty((n_worlds, nstep, model.nsensordata))
    # One checked call: the shapes that the timed calls then pass unchecked.
    runner.rollout(
        models,
        datas,
        initial,
        control,
        initial_warmstart=warmstart,
        state=states,
        sensordata=sensors,
    )

    def block(seconds: float) -> tuple[int, float]:
        calls, clock = 0, time.perf_counter
        start = clock()
        while clock() - start < seconds:
            runner.rollout(
                models,
                datas,
                initial,
                control,
                skip_checks=True,  # shapes checked once, here: the rollout's own cost
                nstep=nstep,
                initial_warmstart=warmstart,
                state=states,
                sensordata=sensors,
            )
            calls += 1
        return calls * n_worlds * nstep, clock() - start

    return block, runner.close


def interleaved(blocks: dict[str, Block], seconds: float, rounds: int) -> dict[str, float]:
    """Steps per second of every block runner, measured in ``rounds`` interleaved rounds."""
    totals = {name: [0, 0.0] for name in blocks}
    for _ in range(rounds):
        for name, block in blocks.items():
            steps, wall = block(seconds)
            totals[name][0] += steps
            totals[name][1] += wall
    return {name: steps / wall for name, (steps, wall) in totals.items()}


def throwing_evaluation(quick: bool) -> dict[str, Any]:
    """Wall time of the 25-goal evaluation, sequential and threaded where available."""
    env = gym.make("lfd/PandaThrowing-v1")
    base: Any = env.unwrapped
    oracle = base.oracle
    space = base.context_space
    side = 3 if quick else 5
    axes = [np.linspace(lo, hi, side) for lo, hi in zip(space.low, space.high, strict=True)]
    goals = np.column_stack([m.ravel() for m in np.meshgrid(*axes, indexing="ij")])
    if not hasattr(oracle, "first_movement"):  # a checkout older than the method
        return {"goals": len(goals), "skipped": "the throwing oracle has no first_movement"}
    movements = {tuple(goal): oracle.first_movement(goal) for goal in goals}

    def movement_at(goal: np.ndarray) -> Trajectory:
        return movements[tuple(np.asarray(goal, dtype=np.float64))]

    parameters = inspect.signature(evaluate_movements).parameters
    threaded = "n_threads" in parameters
    out: dict[str, Any] = {"goals": len(goals), "threaded_available": threaded}
    start = time.perf_counter()
    kwargs = {"rollout": False} if "rollout" in parameters else {}
    sequential = evaluate_movements(env, movement_at, goals, **kwargs)
    out["sequential_s"] = time.perf_counter() - start
    out["mean_cost_m"] = float(np.mean(sequential))
    if threaded:
        start = time.perf_counter()
        parallel = evaluate_movements(env, movement_at, goals, n_threads=2)
        out["threaded_s"] = time.perf_counter() - start
        out["threaded_speedup"] = out["sequential_s"] / out["threaded_s"]
        out["max_cost_difference_m"] = float(np.max(np.abs(parallel - sequential)))
    env.close()
    return out


def pouring_episode(version: int = 0) -> dict[str, float]:
    """Real-time factor of a 7-s pour (a tilt ramp) with a full pitcher on v0 or v1."""
    env = gym.make(f"lfd/PandaPouring1D-v{version}")
    time_axis = np.arange(0.0, 6.0 + 1e-9, 0.04)
    tilt = np.interp(time_axis, [0.0, 5.0, 6.0], [0.0, 2.4, 2.4])[:, None]
    movement = Trajectory(time_axis, tilt, ("tilt",))
    execute(env, movement, context=[1.0])  # the first reset settles the balls: not timed
    start = time.perf_counter()
    rollout = execute(env, movement, context=[1.0])
    wall = time.perf_counter() - start
    simulated = float(rollout.trajectory.time[-1])
    env.close()
    return {"simulated_s": simulated, "wall_s": wall, "real_time_factor": simulated / wall}


def _plain(value: Any) -> Any:
    """JSON for numpy scalars (``json.dumps`` default)."""
    return value.item() if hasattr(value, "item") else str(value)


# ------------------------------------------------------------------- targets
def target_checks(envs: dict[str, Any], vectors: dict[str, Any]) -> list[dict[str, Any]]:
    """The speed targets as rows of ``check``, ``measured``, ``target`` and ``verdict``.

    ``measured`` is NaN and the verdict says why where a ratio was not measured.

    * ``lfd/PandaThrowing-v1``'s overhead per step <= 2 x ``Pusher-v5``'s;
    * env / raw >= 0.5 for wiping and the v1 pours, >= 0.75 for the v0 pours;
    * at N = 32 the vector env's aggregate physics steps/s >= 0.7 x ``mujoco.rollout``'s
      alone (every id), and >= 3 x the single env's physics steps/s (throwing).
    """
    rows: list[dict[str, Any]] = []

    def add(check: str, measured: float | None, op: str, bound: float, missing: str) -> None:
        if measured is None or not np.isfinite(measured):
            rows.append(
                {
                    "check": check,
                    "measured": float("nan"),
                    "target": f"{op} {bound:g}",
                    "verdict": f"not measured ({missing})",
                }
            )
            return
        passed = measured <= bound if op == "<=" else measured >= bound
        rows.append(
            {
                "check": check,
                "measured": float(measured),
                "target": f"{op} {bound:g}",
                "verdict": "pass" if passed else "fail",
            }
        )

    throwing = "lfd/PandaThrowing-v1"
    if throwing in envs:
        add(
            "throwing overhead per step / Pusher-v5's",
            envs[throwing].get("overhead_over_pusher"),
            "<=",
            2.0,
            "no Pusher-v5",
        )
    for env_id, row in envs.items():
        if env_id.startswith("lfd/") and ("Wiping" in env_id or "Pouring" in env_id):
            bound = 0.75 if "Pouring" in env_id and env_id.endswith("-v0") else 0.5
            add(f"{env_id} env / raw", row.get("env_over_raw"), ">=", bound, "no raw rate")
    for env_id, sizes in vectors.items():
        row = sizes.get("32")
        missing = "N = 32 not run" if row is None else NO_VECTOR
        measured = None if row is None else row.get("vector_over_rollout")
        add(f"{env_id} vector N=32 / rollout", measured, ">=", 0.7, missing)
        if env_id == throwing:
            measured = None if row is None else row.get("vector_over_single_env")
            add(f"{env_id} vector N=32 / single env", measured, ">=", 3.0, missing)
    return rows


def main(
    argv: list[str] | None = None,
    *,
    parser_class: type[argparse.ArgumentParser] = argparse.ArgumentParser,
) -> dict[str, Any]:
    """Run the benchmark with command-line ``argv``; print the tables, write the JSON.

    ``parser_class``: the argument parser's class (``lfd`` passes its own, whose errors
    are one line).
    """
    parser = parser_class(
        prog="lfd bench",
        description=(__doc__ or "").strip().splitlines()[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("--out", default="lfd-output/bench_envs.json", help="output file")
    parser.add_argument(
        "--quick",
        action="store_true",
        help="1 round of 0.25 s, 100 recorded steps, vector sizes 1 and 8 unless given, "
        "a 3 x 3 grid",
    )
    parser.add_argument("--seed", type=int, default=0, help="reset seed")
    parser.add_argument("--seconds", type=float, default=2.0, help="wall time per block")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds")
    parser.add_argument(
        "--record-steps",
        type=int,
        default=1200,
        help="env steps recorded for the raw replay (100 with --quick)",
    )
    parser.add_argument(
        "--vector-sizes",
        type=int,
        nargs="*",
        default=None,
        help=f"numbers of worlds of the vector envs (default {' '.join(map(str, VECTOR_SIZES))}; "
        "none: no vector rows)",
    )
    parser.add_argument(
        "--controllers",
        action="store_true",
        help="instead: the controllers' circle tracking and step responses "
        "(lfd_envs.control.performance), written to --out",
    )
    args = parser.parse_args(argv)
    if args.controllers:
        figures: dict[str, Any] = performance.main([])
        target = Path(args.out)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(json.dumps(figures, indent=2, default=_plain))
        print(f"wrote {target}")
        return figures
    if args.quick:
        seconds, rounds, record_steps = 0.25, 1, 100
        sizes = (1, 8) if args.vector_sizes is None else tuple(args.vector_sizes)
    else:
        seconds, rounds, record_steps = args.seconds, args.rounds, args.record_steps
        sizes = VECTOR_SIZES if args.vector_sizes is None else tuple(args.vector_sizes)
    for name, value in (("--record-steps", record_steps), *(("--vector-sizes", n) for n in sizes)):
        if value < 1:
            parser.error(f"{name} must be positive integers, found {value}")
    lfd_ids = list(lfd_envs.registered_ids())
    ids = list(lfd_ids)
    try:
        for env_id in GYMNASIUM_IDS:
            gym.make(env_id).close()
        ids += list(GYMNASIUM_IDS)
    except (ImportError, gym.error.DependencyNotInstalled) as error:
        print(f"Gymnasium's MuJoCo envs are unavailable ({error}): no Pusher-v5 anchor")
    try:
        import panda_gym  # noqa: F401

        ids += list(PANDA_GYM_IDS)
    except ImportError:
        print("panda_gym is not installed (pip install -e '.[bench]'): no panda-gym comparison")
    blocks: dict[str, Block] = {}
    timers: dict[str, EnvTimer] = {}
    settings: dict[str, dict[str, float]] = {}
    replay_errors: dict[str, float] = {}
    recordings: dict[str, tuple[mujoco.MjModel, Recording]] = {}
    closers: list[Callable[[], None]] = []
    for env_id in ids:
        timers[env_id], settings[env_id] = env_block(env_id, args.seed)
        blocks[env_id] = timers[env_id]
        if env_id not in PANDA_GYM_IDS:
            recorder_env = gym.make(env_id)
            model = recorder_env.unwrapped.model  # type: ignore[attr-defined]
            recording = record_physics(recorder_env, args.seed, record_steps)
            replay_errors[env_id] = replay_error(model, recording)
            recordings[env_id] = (model, recording)
            blocks[f"raw {env_id}"] = replay_block(model, recording)
    available: dict[str, dict[int, bool]] = {}
    for env_id in lfd_ids:
        available[env_id] = {}
        model, recording = recordings[env_id]
        nstep = int(settings[env_id]["physics_steps_per_env_step"])
        for n_envs in sizes:
            block = vector_block(env_id, n_envs, args.seed)
            available[env_id][n_envs] = block is not None
            if block is None:
                continue
            blocks[f"vector {env_id} N={n_envs}"] = block
            blocks[f"rollout {env_id} N={n_envs}"], close = rollout_block(
                model, recording, n_envs, nstep
            )
            closers.append(close)
    rates = interleaved(blocks, seconds, rounds)
    for close in closers:
        close()
    envs: dict[str, Any] = {}
    for env_id in ids:
        rate, info = rates[env_id], settings[env_id]
        timer = timers[env_id]
        row: dict[str, Any] = {
            "env_steps_per_s": rate,
            **info,
            "real_time_factor": rate * info["control_dt_s"],
            "resets": timer.resets,
            "reset_ms": timer.reset_ms,
        }
        if env_id not in PANDA_GYM_IDS:
            raw = rates[f"raw {env_id}"]
            row["raw_mj_step_per_s"] = raw
            row["env_over_raw"] = rate * info["physics_steps_per_env_step"] / raw
            physics_s = info["physics_steps_per_env_step"] / raw
            row["overhead_per_step_us"] = 1e6 * (1.0 / rate - physics_s)
            recording = recordings[env_id][1]
            row["recorded_env_steps"] = recording.env_steps
            row["recorded_segments"] = len(recording.lengths)
            row["replayed_parameters"] = sorted(recording.parameters)
            row["replay_max_state_error"] = replay_errors[env_id]
        envs[env_id] = row
    pusher = envs.get("Pusher-v5")
    if pusher is not None:
        for row in envs.values():
            if "overhead_per_step_us" in row:
                row["overhead_over_pusher"] = (
                    row["overhead_per_step_us"] / pusher["overhead_per_step_us"]
                )
    vectors: dict[str, Any] = {}
    for env_id in lfd_ids:
        vectors[env_id] = {}
        substeps = settings[env_id]["physics_steps_per_env_step"]
        single = envs[env_id]["env_steps_per_s"] * substeps
        for n_envs in sizes:
            if not available[env_id][n_envs]:
                vectors[env_id][str(n_envs)] = {"n_envs": n_envs, "skipped": NO_VECTOR}
                continue
            rate = rates[f"vector {env_id} N={n_envs}"]
            physics = n_envs * substeps * rate
            rollout = rates[f"rollout {env_id} N={n_envs}"]
            vectors[env_id][str(n_envs)] = {
                "n_envs": n_envs,
                "threads": os.cpu_count() or 1,
                "vector_steps_per_s": rate,
                "physics_steps_per_s": physics,
                "rollout_physics_steps_per_s": rollout,
                "vector_over_rollout": physics / rollout,
                "vector_over_single_env": physics / single,
            }
    results: dict[str, Any] = {
        "seconds": seconds,
        "rounds": rounds,
        "record_steps": record_steps,
        "vector_sizes": list(sizes),
        "envs": envs,
        "vectors": vectors,
    }
    reach = envs.get("PandaReach-v3")
    if reach is not None:
        results["real_time_factor_over_panda_reach"] = {
            env_id: row["real_time_factor"] / reach["real_time_factor"]
            for env_id, row in envs.items()
            if env_id.startswith("lfd/")
        }
    results["targets"] = target_checks(envs, vectors)
    results["throwing_evaluation"] = throwing_evaluation(args.quick)
    results["pouring_v0_full_pitcher"] = pouring_episode()
    if "lfd/PandaPouring1D-v1" in gym.registry:  # the liquid world (not in older checkouts)
        results["pouring_v1_full_pitcher"] = pouring_episode(1)
    results["versions"] = {"numpy": np.__version__, "mujoco": mujoco.__version__}
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2, default=_plain))
    print(f"wrote {out}")
    _print_tables(results)
    return results


def _print_tables(results: dict[str, Any]) -> None:
    """The env table, the vector table, the targets and the episode timings."""
    envs, nan = results["envs"], float("nan")
    header = ("env", "steps/s", "reset ms", "raw/s", "over µs", "env/raw", "RTF", "/Pusher")
    print(f"{header[0]:26s} " + " ".join(f"{h:>9s}" for h in header[1:]) + "  RTF/reach")
    over = results.get("real_time_factor_over_panda_reach", {})
    for env_id, row in envs.items():
        print(
            f"{env_id:26s} {row['env_steps_per_s']:9.1f} {row['reset_ms']:9.2f} "
            f"{row.get('raw_mj_step_per_s', nan):9.0f} "
            f"{row.get('overhead_per_step_us', nan):9.1f} {row.get('env_over_raw', nan):9.3f} "
            f"{row['real_time_factor']:9.2f} {row.get('overhead_over_pusher', nan):9.2f} "
            f"{over.get(env_id, nan):10.2f}"
        )
    if results["vectors"] and results["vector_sizes"]:
        print()
        columns = ("vector env", "N", "steps/s", "physics/s", "rollout/s", "/rollout", "/single")
        print(f"{columns[0]:26s} {columns[1]:>3s} " + " ".join(f"{h:>10s}" for h in columns[2:]))
        for env_id, sizes in results["vectors"].items():
            for row in sizes.values():
                if "skipped" in row:
                    print(f"{env_id:26s} {row['n_envs']:3d} {row['skipped']}")
                    continue
                print(
                    f"{env_id:26s} {row['n_envs']:3d} {row['vector_steps_per_s']:10.1f} "
                    f"{row['physics_steps_per_s']:10.0f} "
                    f"{row['rollout_physics_steps_per_s']:10.0f} "
                    f"{row['vector_over_rollout']:10.3f} {row['vector_over_single_env']:10.2f}"
                )
    print()
    print(f"{'target':48s} {'measured':>9s} {'target':>7s}  verdict")
    for row in results["targets"]:
        print(f"{row['check']:48s} {row['measured']:9.3f} {row['target']:>7s}  {row['verdict']}")
    print()
    evaluation = results["throwing_evaluation"]
    if "skipped" in evaluation:
        print(f"throwing evaluation skipped: {evaluation['skipped']}")
    else:
        line = (
            f"{evaluation['goals']}-goal throwing evaluation: "
            f"sequential {evaluation['sequential_s']:.2f} s"
        )
        if evaluation["threaded_available"]:
            line += (
                f", threaded {evaluation['threaded_s']:.2f} s "
                f"(x{evaluation['threaded_speedup']:.1f}, largest cost difference "
                f"{evaluation['max_cost_difference_m']:.2e} m)"
            )
        print(line)
    pour = results["pouring_v0_full_pitcher"]
    print(f"pouring v0, full pitcher, 7-s episode: real-time factor {pour['real_time_factor']:.2f}")
    if "pouring_v1_full_pitcher" in results:
        pour = results["pouring_v1_full_pitcher"]
        print(
            f"pouring v1 (liquid), full pitcher, 7-s episode: real-time factor "
            f"{pour['real_time_factor']:.2f}"
        )


if __name__ == "__main__":
    main()
