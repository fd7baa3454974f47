"""Generic tests that every registered environment id must pass.

The package's own ids come from ``lfd_envs.registered_ids()``; the example reach task
is registered by the test suite so that the generic machinery is always exercised.
"""

from __future__ import annotations

import re
import subprocess
import sys
import warnings
from types import SimpleNamespace
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env, env_render_passive_checker

import lfd_envs
from lfd_envs import execute
from lfd_envs.bundle import TaskBundle
from lfd_envs.control.reference import hold
from lfd_envs.records import Trajectory
from lfd_envs.registration import task_bundle
from lfd_envs.rendering import display_available
from tests.conftest import GENERIC_ENV_IDS


def _rollout(env_id: str, seed: int, n_steps: int = 8) -> tuple[list[np.ndarray], list[float]]:
    env = gym.make(env_id)
    obs, _ = env.reset(seed=seed)
    env.action_space.seed(seed)
    observations, rewards = [obs], []
    for _ in range(n_steps):
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        observations.append(obs)
        rewards.append(reward)
        if terminated or truncated:
            break
    env.close()
    return observations, rewards


@pytest.mark.parametrize("env_id", GENERIC_ENV_IDS)
def test_gymnasium_env_checker_passes_without_warnings(env_id: str) -> None:
    env = gym.make(env_id)
    # The render check makes an env for every declared mode, "human" included, which
    # needs a display; headless, the off-screen modes are checked one by one below.
    headless = not display_available()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # Gymnasium's own notice that a newer version (v1) of a v0 id exists: the pouring
        # v0 worlds are kept on purpose (the thesis's granular pour).
        warnings.filterwarnings("ignore", message=".*is out of date.*", category=DeprecationWarning)
        check_env(env.unwrapped, skip_render_check=headless)
        if headless:
            for mode in ("rgb_array", "depth_array"):
                rendering_env = gym.make(env_id, render_mode=mode, width=64, height=48)
                rendering_env.reset(seed=0)
                env_render_passive_checker(rendering_env.unwrapped)
                rendering_env.close()
    env.close()


@pytest.mark.parametrize("env_id", GENERIC_ENV_IDS)
def test_human_mode_without_display_fails_clearly(
    env_id: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    if display_available():
        pytest.skip("this platform is assumed to have a display")
    with pytest.raises(RuntimeError, match="needs a display"):
        gym.make(env_id, render_mode="human")


@pytest.mark.parametrize("env_id", GENERIC_ENV_IDS)
def test_stable_baselines3_env_checker_passes(env_id: str) -> None:
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(env.unwrapped, warn=True)
    env.close()


@pytest.mark.parametrize("env_id", GENERIC_ENV_IDS)
def test_same_seed_gives_bit_identical_reset_and_rollout(env_id: str) -> None:
    obs_a, rewards_a = _rollout(env_id, seed=11)
    obs_b, rewards_b = _rollout(env_id, seed=11)
    assert len(obs_a) == len(obs_b)
    for a, b in zip(obs_a, obs_b, strict=True):
        assert a.tobytes() == b.tobytes()
    assert rewards_a == rewards_b


@pytest.mark.parametrize("env_id", GENERIC_ENV_IDS)
def test_observations_are_finite_and_inside_the_space_and_share_no_memory(env_id: str) -> None:
    env = gym.make(env_id)
    obs, info = env.reset(seed=0)
    assert env.unwrapped.context_space.contains(
        np.asarray(info["context"], dtype=env.unwrapped.context_space.dtype)
    )
    env.action_space.seed(0)
    previous = obs
    for _ in range(10):
        obs, _, terminated, truncated, _ = env.step(env.action_space.sample())
        assert np.all(np.isfinite(obs))
        assert env.observation_space.contains(obs)
        assert not np.shares_memory(obs, previous)
        previous = obs
        if terminated or truncated:
            break
    env.close()


@pytest.mark.render
@pytest.mark.parametrize("env_id", GENERIC_ENV_IDS)
def test_rgb_array_frame_has_the_declared_size(env_id: str) -> None:
    env = gym.make(env_id, render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 0  # something was drawn
    env.close()
    depth_env = gym.make(env_id, render_mode="depth_array", width=64, height=48)
    depth_env.reset(seed=0)
    depth = depth_env.render()
    assert depth.shape == (48, 64) and np.all(np.isfinite(depth))
    depth_env.close()


@pytest.mark.parametrize("env_id", GENERIC_ENV_IDS)
def test_model_and_data_are_exposed(env_id: str) -> None:
    import mujoco

    env = gym.make(env_id)
    assert isinstance(env.unwrapped.model, mujoco.MjModel)
    assert isinstance(env.unwrapped.data, mujoco.MjData)
    for name in [f"joint{i}" for i in range(1, 8)]:
        assert mujoco.mj_name2id(env.unwrapped.model, mujoco.mjtObj.mjOBJ_JOINT, name) >= 0
    env.close()


@pytest.mark.parametrize("env_id", lfd_envs.registered_ids())
def test_the_bundle_describes_its_env(env_id: str) -> None:
    """A task's bundle states the env's contexts, movement, time limit and test contexts."""
    env = gym.make(env_id)
    bundle = task_bundle(env_id)
    space = env.unwrapped.context_space
    np.testing.assert_array_equal(bundle.context_box.low, space.low)
    np.testing.assert_array_equal(bundle.context_box.high, space.high)
    spec = env.unwrapped.task.movement_spec
    assert bundle.movement_spec.columns == spec.columns
    assert gym.spec(env_id).max_episode_steps == bundle.max_episode_steps
    test = bundle.test_contexts(None, _database(bundle))
    assert test.ndim == 2 and len(test) >= 1 and bundle.context_box.contains(test).all()
    env.close()


def _database(bundle: TaskBundle) -> Any:
    """A stand-in database of the bundle's kind where its test contexts need one."""
    if bundle.database is None:
        return None
    box = bundle.context_box
    contexts = box.grid(3)
    return SimpleNamespace(contexts=contexts, env_id=bundle.env_id)


def test_make_with_module_prefix_needs_no_prior_import() -> None:
    # In a fresh interpreter, "lfd_envs:" makes gymnasium import the package, which
    # registers every id; an unknown id then fails inside our namespace.
    code = (
        "import sys, gymnasium as gym\n"
        "from gymnasium import error\n"
        "ids = []\n"
        "try:\n"
        "    gym.make('lfd_envs:lfd/NoSuchEnv-v0')\n"
        "except (error.NameNotFound, error.NamespaceNotFound, error.UnregisteredEnv):\n"
        "    pass\n"
        "import lfd_envs\n"
        "assert 'lfd_envs' in sys.modules\n"
        "for env_id in lfd_envs.registered_ids():\n"
        "    subprocess_free = gym.make('lfd_envs:' + env_id)\n"
        "    subprocess_free.reset(seed=0)\n"
        "assert 'lfd_agents' not in sys.modules\n"
        "print(len(lfd_envs.registered_ids()))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    assert int(out.stdout.strip()) == len(GENERIC_ENV_IDS) - 1


# ------------------------------------------------------------- reliability
@pytest.mark.parametrize("env_id", GENERIC_ENV_IDS)
def test_unknown_reset_options_are_rejected_with_the_valid_keys(env_id: str) -> None:
    env = gym.make(env_id)
    valid = ["context", "episode_duration", *env.unwrapped.task.reset_options]
    with pytest.raises(ValueError, match=re.escape(f"['contxt']; the valid options are {valid}")):
        env.reset(options={"contxt": env.unwrapped.context_space.sample()})
    for duration in ("5", None):
        with pytest.raises(TypeError, match="episode_duration"):
            env.reset(options={"episode_duration": duration})


@pytest.mark.parametrize("env_id", GENERIC_ENV_IDS)
def test_non_finite_control_is_flagged_unstable_and_truncates(env_id: str) -> None:
    """A closed-loop reference with NaN targets: MuJoCo's bad-state warnings, not a NaN cost."""
    env = gym.make(env_id)
    base = env.unwrapped

    def nan_policy(b):
        if b.task.controller == "joint":
            return hold("joint", b.physics.arm_qpos() + np.nan, gripper=0.0)
        return hold("task", b.physics.tcp_pos() + np.nan, quat=b.physics.tcp_quat(), gripper=0.0)

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rollout = execute(env, nan_policy, seed=0)
    assert rollout.info["sim_unstable"] and rollout.info["unstable_reason"]
    assert rollout.task_cost == base.task.worst_cost and np.isfinite(rollout.task_cost)
    assert rollout.info["n_steps"] <= 1  # truncated at the first bad period


@pytest.mark.parametrize("env_id", GENERIC_ENV_IDS)
def test_movements_beyond_the_declared_bounds_name_the_column(env_id: str) -> None:
    env = gym.make(env_id)
    spec = env.unwrapped.task.movement_spec
    assert spec.low is not None and spec.high is not None, "every task bounds its movement"
    values = np.tile((spec.low + spec.high) / 2, (4, 1))
    values[2, -1] = spec.high[-1] + 1e6
    movement = Trajectory(np.linspace(0.0, 1.0, 4), values, spec.columns)
    with pytest.raises(ValueError, match=rf"{spec.columns[-1]} of the movement leaves its range"):
        execute(env, movement, seed=0)
    with pytest.raises(TypeError, match="trajectory must be a Trajectory"):
        execute(env, values, seed=0)


@pytest.mark.parametrize("env_id", GENERIC_ENV_IDS)
def test_an_episode_depends_only_on_its_own_reset(env_id: str) -> None:
    """The same reset after another episode gives a bit-identical episode."""
    space = gym.make(env_id).unwrapped.context_space
    first, other = space.low + 0.3 * (space.high - space.low), space.high

    def episode(env: gym.Env, context: np.ndarray) -> list[np.ndarray]:
        observation, _ = env.reset(seed=1, options={"context": context})
        env.action_space.seed(0)
        out = [observation]
        for _ in range(6):
            out.append(env.step(env.action_space.sample())[0])
        return out

    fresh = episode(gym.make(env_id), first)
    env = gym.make(env_id)
    episode(env, other)
    again = episode(env, first)
    for a, b in zip(fresh, again, strict=True):
        np.testing.assert_array_equal(a, b)


# --------------------------------------------- odd input, made once per env id
@pytest.fixture(scope="module", params=GENERIC_ENV_IDS)
def made_env(request: pytest.FixtureRequest) -> Any:
    """One env of each registered id, shared by the module's cheap input checks.

    Reset once: Gymnasium's passive checker (1.x) marks its first reset checked before
    calling it, so a first reset that raises makes its first ``step`` check fail.
    """
    env = gym.make(request.param)
    env.reset(seed=0)
    yield env
    env.close()


def test_strings_and_bools_are_not_numbers_at_any_entry(made_env: Any) -> None:
    """Contexts (reset, oracle) and actions given as strings or bools: a ``TypeError``.

    numpy would read them as numbers (``"0.8"`` as 0.8, ``True`` as 1.0); every entry goes
    through the shared validation, which refuses them by name before anything runs.
    """
    base = made_env.unwrapped
    space = base.context_space
    middle = [str(value) for value in (space.low + space.high) / 2]
    own = re.escape(base.env_name)
    refused = r"must be numbers \(an array-like of floats\), found (str|bool)"
    for context in (middle, [True] * space.shape[0], np.ones(space.shape, dtype=bool)):
        with pytest.raises(TypeError, match=rf"^{own}: context {refused}"):
            made_env.reset(options={"context": context})
        with pytest.raises(TypeError, match=rf"context {refused}"):
            base.oracle.demonstrate(context, np.random.default_rng(0))
    made_env.reset(seed=0)
    n_actions = made_env.action_space.shape[0]
    for action in (["0.5"] * n_actions, np.ones(n_actions, dtype=bool), np.full(n_actions, "0")):
        with pytest.raises(TypeError, match=rf"^{own}: action {refused}"):
            made_env.step(action)
    made_env.step(np.zeros(n_actions))  # the refusals left the episode running


@pytest.mark.parametrize("env_id", GENERIC_ENV_IDS)
def test_render_sizes_are_checked_at_construction(env_id: str) -> None:
    """Sizes MuJoCo cannot render are refused by ``gym.make``, naming the valid range.

    Before, ``width=-5`` failed at the first render inside MuJoCo (or aborted the process
    in its GLFW back-end) and ``width=0`` rendered an empty image. Independent evidence of
    the range: the model's own off-screen buffer.
    """
    model = gym.make(env_id).unwrapped.model
    limits = {"width": model.vis.global_.offwidth, "height": model.vis.global_.offheight}
    for name, limit in limits.items():
        for bad in (-5, 0, limit + 1):
            with pytest.raises(
                ValueError,
                match=rf"^{name} must be \[1, {limit}\] \(the model's off-screen buffer\) "
                rf"pixels, found {bad}$",
            ):
                gym.make(env_id, render_mode="rgb_array", **{name: bad})
        for bad_type in (True, 2.5, "64"):
            with pytest.raises(TypeError, match=rf"^{name} must be an integer, found"):
                gym.make(env_id, render_mode="depth_array", **{name: bad_type})
        with pytest.raises(ValueError, match=rf"^{name} must be >= 1 pixels, found 0$"):
            gym.make(env_id, **{name: 0})  # no render mode: the size is still checked
    edge = gym.make(env_id, render_mode="rgb_array", width=limits["width"], height=1)
    assert edge.unwrapped._renderer.width == limits["width"]  # the limit itself is valid
    assert gym.make(env_id, width=limits["width"] + 1).unwrapped.render_mode is None


def _bit_identical(a: Any, b: Any) -> bool:
    """Whether two step results are equal bit for bit (arrays by bytes, floats by bits)."""
    if isinstance(a, dict):
        return (
            isinstance(b, dict)
            and a.keys() == b.keys()
            and all(_bit_identical(a[key], b[key]) for key in a)
        )
    if isinstance(a, (list, tuple)):
        return type(a) is type(b) and len(a) == len(b) and all(map(_bit_identical, a, b))
    if isinstance(a, (np.ndarray, np.generic, float)):
        x, y = np.asarray(a), np.asarray(b)
        return x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes()
    return type(a) is type(b) and a == b


@pytest.mark.parametrize("how", ["deepcopy", "pickle"])
def test_a_copy_made_mid_episode_continues_it_bit_for_bit(made_env: Any, how: str) -> None:
    """The copy's remaining steps equal the original's: observations, rewards, flags, info.

    Before, a throwing env's copy drifted (7.6e-10 in return over an episode): its joint
    feed-forward, cached per physics object, was re-based at the copy's state.
    """
    import copy
    import pickle

    made_env.reset(seed=5)
    made_env.action_space.seed(5)
    actions = [made_env.action_space.sample() for _ in range(10)]
    for action in actions[:3]:
        made_env.step(action)
    twin = copy.deepcopy(made_env) if how == "deepcopy" else pickle.loads(pickle.dumps(made_env))
    for action in actions[3:]:
        original, copied = made_env.step(action), twin.step(action)
        assert _bit_identical(original, copied), (original, copied)
        if original[2] or original[3]:
            break
    twin.close()
