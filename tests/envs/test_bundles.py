"""Task bundles and their registration; the demonstration databases' one base."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import lfd_envs
from lfd_envs.database import load_database
from lfd_envs.domains.pouring import PouringDatabase
from lfd_envs.domains.throwing import TRAJECTORY_COLUMNS, ThrowingDatabase
from lfd_envs.domains.wiping import RhythmicDataset
from lfd_envs.records import Trajectory
from lfd_envs.registration import register_task, task_bundle, task_bundles, unregister_task
from lfd_envs.storage import dataset_digest


def test_every_package_env_has_one_bundle_and_the_database_files_differ() -> None:
    bundles = task_bundles()
    assert [b.env_id for b in bundles.values() if b.env_id in lfd_envs.registered_ids()] == (
        lfd_envs.registered_ids()
    )
    files = [
        b.database.file_name(quick) for b in bundles.values() if b.database for quick in (0, 1)
    ]
    assert len(files) == len(set(files))
    assert task_bundle("lfd/PandaThrowing-v1") is task_bundle("throwing")
    assert task_bundle("throwing").database.file_name(False) == "throwing-v4.npz"
    with pytest.raises(ValueError, match="no task 'nope' is registered; the tasks are"):
        task_bundle("nope")


def test_registration_refuses_a_taken_name_or_id_and_unregisters_cleanly() -> None:
    throwing = task_bundle("throwing")
    assert register_task(throwing) is throwing  # the same bundle again: nothing happens
    with pytest.raises(ValueError, match="a task named 'throwing' is registered already"):
        register_task(dataclasses.replace(throwing, env_id="lfd/Other-v0"))
    with pytest.raises(ValueError, match="registered already, by the task 'throwing'"):
        register_task(dataclasses.replace(throwing, name="copy"))
    with pytest.raises(TypeError, match="expects a TaskBundle"):
        register_task("throwing")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="one of the package's tasks"):
        unregister_task("throwing")
    mine = dataclasses.replace(throwing, name="mine", env_id="lfd/MineThrowing-v1")
    register_task(mine)
    assert gym.spec("lfd/MineThrowing-v1").max_episode_steps == throwing.max_episode_steps
    assert "lfd/MineThrowing-v1" not in lfd_envs.registered_ids()  # not the package's
    unregister_task("mine")
    assert "mine" not in task_bundles() and "lfd/MineThrowing-v1" not in gym.registry


def _databases() -> list:
    rng = np.random.default_rng(0)
    time = np.linspace(0.0, 1.0, 6)
    pouring = PouringDatabase(
        dims=2,
        contexts=rng.uniform(size=(7, 2)),
        time=time,
        columns=("tilt",),
        movements=rng.normal(size=(7, 6, 1)),
        task_costs=rng.uniform(size=7),
        outcomes={"balls_in_mug": rng.integers(0, 50, 7), "target": np.full(7, 25)},
        metadata={"version": 0, "seed": 3},
    )
    throwing = ThrowingDatabase(
        goals=rng.uniform(size=(5, 2)),
        time=time,
        columns=TRAJECTORY_COLUMNS,
        trajectories=rng.normal(size=(5, 6, len(TRAJECTORY_COLUMNS))),
        final_positions=rng.normal(size=(5, 3)),
        thrown=np.array([True, False, True, False, False]),
        task_costs=rng.uniform(size=5),
        metadata={"shots": [1, 2, 1, 1, 3]},
    )
    columns = ("tcp_x", "tcp_y", "tcp_z")
    recording = Trajectory(time, rng.normal(size=(6, 3)), columns, columns)
    rhythmic = RhythmicDataset(
        "eight", recording, rng.normal(size=(2, 3, 3)), {"start": [0.5, 0.0, 0.2], "task_cost": 0.3}
    )
    return [pouring, throwing, rhythmic]


@pytest.mark.parametrize("database", _databases(), ids=lambda d: type(d).__name__)
def test_database_round_trip_digest_and_nearest(database, tmp_path: Path) -> None:
    path = database.save(tmp_path / "db")
    assert database.digest() == dataset_digest(path)  # the same digest in memory and on disk
    loaded = load_database(path)  # by the kind its file names
    assert type(loaded) is type(database) and loaded.digest() == database.digest()
    np.testing.assert_array_equal(loaded.movements, database.movements)
    assert type(database).load(path).columns == database.columns
    contexts = np.asarray(database.contexts)
    rng = np.random.default_rng(1)
    scale = rng.uniform(0.5, 2.0, contexts.shape[1])
    for _ in range(5):
        query = rng.uniform(-0.5, 1.5, contexts.shape[1])
        brute = np.sqrt((((contexts - query) / scale) ** 2).sum(axis=1))
        index, distance = database.nearest(query, scale=scale)
        assert index == int(np.argmin(brute)) and distance == pytest.approx(brute.min())
    with pytest.raises(ValueError, match=f"context must be {contexts.shape[1]} finite values"):
        database.nearest(np.full(contexts.shape[1], np.nan))
    with pytest.raises(ValueError, match="scale must be"):
        database.nearest(contexts[0], scale=-scale)
    owner = type(database).__name__
    with pytest.raises(TypeError, match=rf"^{owner}: context must be numbers .* found str"):
        database.nearest([str(value) for value in contexts[0]])  # numpy would read "0.8"


def test_a_database_file_of_another_kind_is_refused(tmp_path: Path) -> None:
    pouring, throwing, _ = _databases()
    path = pouring.save(tmp_path / "pouring")
    with pytest.raises(ValueError, match="holds a 'pouring-2d' dataset, expected a 'throwing'"):
        ThrowingDatabase.load(path)
    assert throwing.save(tmp_path / "throwing").name == "throwing.npz"
