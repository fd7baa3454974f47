"""The native vector envs: N worlds per step, each the single env's transitions."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import lfd_envs
from lfd_envs.vector import LfdVectorEnv, RolloutStepper

IDS = lfd_envs.registered_ids()


def _single_run(env_id: str, seed: int, actions: np.ndarray, max_steps: int, context=None):
    """Observations and rewards of one single env fed ``actions``, next-step autoreset."""
    env = gym.make(env_id, max_episode_steps=max_steps)
    options = None if context is None else {"context": context}
    observation, _ = env.reset(seed=seed, options=options)
    observations, rewards, ends, done = [observation], [], [], False
    for action in actions:
        if done:
            observation, _ = env.reset()
            reward, done = 0.0, False
            end = False
        else:
            observation, reward, terminated, truncated, _ = env.step(action)
            done = end = terminated or truncated
        observations.append(observation)
        rewards.append(reward)
        ends.append(end)
    env.close()
    return np.array(observations), np.array(rewards), np.array(ends)


@pytest.mark.parametrize("env_id", IDS)
def test_every_world_gives_the_single_envs_transitions(env_id: str) -> None:
    """3 worlds, 9 steps with a 4-step time limit (two autoresets per world): each world
    equals ``gym.make(env_id)`` reset with ``seed + i`` and the same actions, to 1e-9."""
    n, steps, limit, seed = 3, 9, 4, 20
    vector = gym.make_vec(env_id, num_envs=n, max_episode_steps=limit)
    assert isinstance(vector.unwrapped, LfdVectorEnv)
    vector.unwrapped.min_batch = 1  # a task's batched step (throwing) for these few worlds
    space = vector.single_action_space
    actions = np.random.default_rng(0).uniform(space.low, space.high, (steps, n, *space.shape))
    observation, _ = vector.reset(seed=seed)
    observations, rewards, ends = [observation], [], []
    for action in actions:
        observation, reward, terminated, truncated, _ = vector.step(action)
        observations.append(observation)
        rewards.append(reward)
        ends.append(terminated | truncated)
    vector.close()
    observations, rewards, ends = np.array(observations), np.array(rewards), np.array(ends)
    assert ends.sum() == 2 * n  # the time limit ended two episodes of every world
    for i in range(n):
        single = _single_run(env_id, seed + i, actions[:, i], limit)
        single_obs, single_rewards, single_ends = single
        np.testing.assert_allclose(observations[:, i], single_obs, rtol=0, atol=1e-9)
        np.testing.assert_allclose(rewards[:, i], single_rewards, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(ends[:, i], single_ends)


def test_contexts_per_world_reset_mask_and_infos() -> None:
    vector = gym.make_vec("lfd/PandaThrowing-v1", num_envs=3)
    contexts = np.array([[1.0, 0.2], [0.6, -0.3], [1.25, 0.0]])
    _, info = vector.reset(seed=0, options={"context": contexts})
    np.testing.assert_array_equal(np.stack(info["context"]), contexts)
    assert info["_context"].all()
    worlds = vector.unwrapped.envs
    np.testing.assert_array_equal(worlds[1].context, contexts[1])
    # Only world 1 is reset, to a new context; the others keep theirs.
    _, info = vector.reset(
        options={"context": np.array([1.2, 0.1]), "reset_mask": np.array([False, True, False])}
    )
    assert info["_context"].tolist() == [False, True, False]
    np.testing.assert_array_equal(worlds[1].context, [1.2, 0.1])
    np.testing.assert_array_equal(worlds[0].context, contexts[0])
    _, _, _, _, info = vector.step(np.zeros((3, *vector.single_action_space.shape)))
    assert info["_tracking_error"].all() and info["tracking_error"].shape == (3,)
    vector.close()


def test_bad_input_is_refused_by_name() -> None:
    vector = gym.make_vec("lfd/PandaThrowing-v1", num_envs=2)
    with pytest.raises(RuntimeError, match="call reset"):
        vector.step(np.zeros((2, 7)))
    vector.reset(seed=0)
    with pytest.raises(ValueError, match=r"actions must have shape \(2, 7\)"):
        vector.step(np.zeros((3, 7)))
    with pytest.raises(ValueError, match=r"must have shape \(2, 2\)"):
        vector.reset(options={"context": np.zeros((3, 2))})
    with pytest.raises(ValueError, match="reset_mask"):
        vector.reset(options={"reset_mask": np.zeros(2, dtype=bool)})
    with pytest.raises(ValueError, match="seed: expected 2 seeds"):
        vector.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="outside|range|context"):
        vector.reset(options={"context": np.array([[9.0, 0.0], [1.0, 0.0]])})
    vector.close()
    with pytest.raises(ValueError, match="num_envs must be a positive integer"):
        gym.make_vec("lfd/PandaThrowing-v1", num_envs=0)


def test_stepper_equals_mj_step_and_falls_back_on_an_unstable_world() -> None:
    """The rollout run equals ``mj_step(count)`` bit for bit; a world that blows up in the
    rollout is re-run by ``mj_step`` from its own state, so it carries MuJoCo's warnings;
    the stepper reports which worlds it checked in the rollout (the others are checked by
    ``unstable_reason``), and a lone world runs by ``mj_step``, unchecked."""
    worlds = [gym.make("lfd/PandaThrowing-v1").unwrapped for _ in range(3)]
    references = [gym.make("lfd/PandaThrowing-v1").unwrapped for _ in range(3)]
    for k, (world, reference) in enumerate(zip(worlds, references, strict=True)):
        world.reset(seed=k)
        reference.reset(seed=k)
        world.data.ctrl[:7] = reference.data.ctrl[:7] = 0.3 * (k + 1)
    worlds[2].data.qvel[0] = np.nan  # blows up in the rollout
    references[2].data.qvel[0] = np.nan
    stepper = RolloutStepper(worlds[0].model, n_threads=2)
    checked = stepper.step(worlds, 6)
    for world, reference in zip(worlds, references, strict=True):
        mujoco.mj_step(reference.model, reference.data, 6)
        np.testing.assert_array_equal(world.data.qpos, reference.data.qpos)
        np.testing.assert_array_equal(world.data.time, reference.data.time)
    assert checked.tolist() == [True, True, False]
    assert [world.physics.unstable_reason() is None for world in worlds] == [True, True, False]
    assert stepper.step(worlds[:1], 2).tolist() == [False]
    stepper.close()


@pytest.mark.parametrize(
    "env_id", ["lfd/PandaWiping-v0", "lfd/PandaPouring1D-v0", "lfd/PandaPouring2D-v1"]
)
def test_batched_evaluation_gives_the_sequential_costs(env_id: str) -> None:
    """evaluate_movements in batches of worlds (n_threads=2) = execute() one by one, to the
    bit, for open-loop movements and for a closed-loop policy."""
    from lfd_envs.execution import evaluate_movements
    from lfd_envs.records import Trajectory

    env = gym.make(env_id)
    base = env.unwrapped
    space = base.context_space
    contexts = np.random.default_rng(1).uniform(space.low, space.high, (3, space.shape[0]))
    if base.task.movement_columns == ("tilt",):
        time = np.linspace(0.0, 4.0, 50)

        def movement_at(context):  # a pour that tilts further for fuller pitchers
            return Trajectory(time, (0.8 + context[0]) * np.sin(time / 2.6)[:, None], ("tilt",))
    else:
        action = np.full(base.action_space.shape, 0.3)

        def movement_at(context):  # a closed-loop policy: a constant action
            return lambda world: world.action_reference(action * context[0])

    sequential = evaluate_movements(env, movement_at, contexts, n_threads=1)
    batched = evaluate_movements(env, movement_at, contexts, n_threads=2)
    np.testing.assert_array_equal(batched, sequential)
    assert len(base.batch_worlds(3)) == 3  # kept for the next call


def test_throwing_worlds_through_release_landing_and_rest() -> None:
    """The batched throwing step (ThrowingBatch) over whole episodes: release, flight,
    landing, rest and the episode's end, with outcome infos, as the single env."""
    n, steps = 2, 1250  # 1200 steps at most per episode (5 s)
    vector = gym.make_vec("lfd/PandaThrowing-v1", num_envs=n)
    assert vector.unwrapped.batch is not None
    vector.unwrapped.min_batch = 1
    space = vector.single_action_space
    actions = np.random.default_rng(3).uniform(space.low, space.high, (steps, n, 7))
    vector.reset(seed=7)
    ends: list[tuple[int, int, float, float]] = []
    for k, action in enumerate(actions):
        _, _, terminated, truncated, info = vector.step(action)
        for i in np.flatnonzero(terminated | truncated):
            ends.append((i, k, info["task_cost"][i], info["landing_time"][i]))
    vector.close()
    assert {i for i, *_ in ends} == {0, 1}
    for i in range(n):
        env = gym.make("lfd/PandaThrowing-v1")
        env.reset(seed=7 + i)
        expected, done = [], False
        for k, action in enumerate(actions[:, i]):
            if done:
                env.reset()
                done = False
                continue
            _, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
            if done:
                expected.append((i, k, info["task_cost"], info["landing_time"]))
        assert [e for e in ends if e[0] == i] == expected


def test_an_unstable_world_ends_its_episode_as_the_single_env_does() -> None:
    """A world that blows up (a huge velocity: MuJoCo's bad-qacc reset) reports
    ``sim_unstable`` and a truncation with the task's worst cost, as a single env does; the
    other world steps on."""
    vector = gym.make_vec("lfd/PandaThrowing-v1", num_envs=2)
    vector.unwrapped.min_batch = 1
    single = gym.make("lfd/PandaThrowing-v1")
    vector.reset(seed=0)
    single.reset(seed=1)
    for env in (vector.unwrapped.envs[1], single.unwrapped):
        env.data.qvel[:7] = 1e12
    action = np.zeros((2, 7))
    _, rewards, terminated, truncated, info = vector.step(action)
    _, reward, single_terminated, single_truncated, single_info = single.step(action[1])
    assert info["sim_unstable"].tolist() == [False, True] == [False, single_info["sim_unstable"]]
    assert truncated.tolist() == [False, single_truncated] and not terminated.any()
    assert rewards[1] == reward == 0.0
    assert info["task_cost"][1] == single_info["task_cost"] and info["_task_cost"].tolist() == [
        False,
        True,
    ]
    vector.close()
