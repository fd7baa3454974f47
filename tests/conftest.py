"""Shared fixtures. Rendering tests need an OpenGL back-end: EGL works headless."""

from __future__ import annotations

import os
import threading

os.environ.setdefault("MUJOCO_GL", "egl")
# One OpenMP/BLAS thread per process (before numpy and torch load): pytest-xdist runs a
# worker per core already, and the tests' subprocesses (experiments' --jobs workers, the
# README's examples) inherit this. Torch's default of a thread per core in every process
# oversubscribed the cores: SAC on quick 1D pouring beside one busy core took 100 s of
# CPU with it and 41 s without (the RL tests were the suite's longest).
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import gymnasium as gym  # noqa: E402
import pytest  # noqa: E402
from hypothesis import settings  # noqa: E402
from tqdm import tqdm  # noqa: E402

import lfd_envs  # noqa: E402
from lfd_envs import LfdEnv  # noqa: E402
from lfd_envs.domains.reach import ReachOracle, ReachTask

# tqdm's default lock is a multiprocessing semaphore shared with every forked child: a
# child killed while it holds it (mutmut runs each mutant in a fork and kills the slow
# ones) leaves the others waiting for ever, recorded as timeouts. A thread lock per process
# serialises the progress bars of one test process just as well.
tqdm.set_lock(threading.RLock())

# No Hypothesis deadline: the machines are shared and the tests run on every core at once
# (pytest-xdist), so a slow example is load, not a failure.
settings.register_profile("lfd", deadline=None)
settings.load_profile("lfd")

#: The example task, registered for the tests only (the package registers none of it).
TEST_REACH_ID = "lfd_test/PandaReach-v0"


def make_reach_env(**kwargs: object) -> LfdEnv:
    return LfdEnv(ReachTask(), oracle=ReachOracle, **kwargs)  # type: ignore[arg-type]


if TEST_REACH_ID not in gym.registry:
    gym.register(id=TEST_REACH_ID, entry_point=make_reach_env, max_episode_steps=60)

#: Every env id the generic tests run on: the package's own and the test example.
GENERIC_ENV_IDS = [*lfd_envs.registered_ids(), TEST_REACH_ID]


@pytest.fixture
def reach_env() -> LfdEnv:
    env = make_reach_env()
    yield env
    env.close()
