"""Oracle demonstrations as Minari datasets, for offline RL and behaviour cloning.

:func:`export_minari` (``lfd export-minari``) makes the env's scripted oracle demonstrate
at seeded contexts and replays each demonstration through the env's *step* interface,
recorded by Minari's ``DataCollector``: every control period, the action that commands
the demonstrated movement's value at the period's end
(:meth:`~lfd_envs.task.Task.movement_action`), until the episode ends. The dataset holds
the env's spec (``gym.make`` id and kwargs), so ``minari.load_dataset(...)
.recover_environment()`` rebuilds the env offline.

The replay tracks the demonstration piecewise linearly at the control rate where
:func:`~lfd_envs.execute` splines it, so the recorded states follow the oracle's own
rollout closely but not bit for bit (a test bounds the difference).

Minari is optional: ``pip install "lfd-panda[minari]"`` (``minari[hdf5,create]`` 0.5).
Infos are not recorded (their keys change at the end of an episode, which Minari's
storage does not allow). Nothing is downloaded.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from lfd_envs.context_box import ContextBox
from lfd_envs.environment import unwrap


@contextmanager
def _datasets_path(path: str | os.PathLike[str] | None) -> Iterator[None]:
    """Point ``MINARI_DATASETS_PATH`` at ``path`` for the duration (Minari reads it per call)."""
    if path is None:
        yield
        return
    previous = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(Path(path).resolve())
    try:
        yield
    finally:
        if previous is None:
            del os.environ["MINARI_DATASETS_PATH"]
        else:
            os.environ["MINARI_DATASETS_PATH"] = previous


def default_dataset_id(env_id: str) -> str:
    """``lfd/<EnvName>/oracle-v<version>`` for ``lfd/<EnvName>-v<version>``."""
    name, _, version = env_id.removeprefix("lfd/").rpartition("-v")
    return f"lfd/{name}/oracle-v{version or 0}"


def export_minari(
    env_id: str,
    *,
    n_episodes: int = 10,
    dataset_id: str | None = None,
    seed: int = 0,
    contexts: ArrayLike | None = None,
    path: str | os.PathLike[str] | None = None,
    overwrite: bool = False,
) -> Any:
    """Record ``n_episodes`` oracle demonstrations of ``env_id`` as a Minari dataset.

    Parameters
    ----------
    env_id : str
        A registered ``lfd/...`` id whose task replays movements through ``step``
        (throwing, pouring, wiping).
    n_episodes : int, default 10
    dataset_id : str, optional
        Minari id (``namespace/name-vN``); :func:`default_dataset_id` by default.
    seed : int, default 0
        Contexts (uniform in the context box unless ``contexts`` are given), the oracle's
        variability and the resets (episode ``k`` resets with ``seed + k``).
    contexts : array-like of shape (n_episodes, n_context), optional
    path : path, optional
        Root folder of the Minari datasets (``MINARI_DATASETS_PATH``; Minari's default
        ``~/.minari/datasets`` otherwise).
    overwrite : bool, default False
        Replace an existing dataset of the same id (refused otherwise).

    Returns
    -------
    minari.MinariDataset
    """
    try:
        import minari  # optional: pip install "lfd-panda[minari]"
    except ImportError as error:
        raise RuntimeError(
            'export_minari needs Minari: pip install "lfd-panda[minari]" (minari[hdf5,create] 0.5)'
        ) from error
    if int(n_episodes) != n_episodes or n_episodes < 1:
        raise ValueError(f"n_episodes must be a positive integer, found {n_episodes!r}")
    identifier = dataset_id or default_dataset_id(env_id)
    with _datasets_path(path):
        if identifier in minari.list_local_datasets():
            if not overwrite:
                raise ValueError(
                    f"a Minari dataset {identifier!r} exists already: pass overwrite=True "
                    "(--overwrite) or another dataset_id"
                )
            minari.delete_dataset(identifier)
        collector = minari.DataCollector(gym.make(env_id), record_infos=False)
        try:
            _record(collector, int(n_episodes), seed, contexts)
            dataset = collector.create_dataset(
                dataset_id=identifier,
                eval_env=env_id,
                algorithm_name="scripted oracle (lfd_envs), replayed through step()",
                author="lfd-panda",
                author_email="maintainers@lfd-panda.invalid",
                code_permalink="https://github.com/lfd-panda/lfd-panda",
                description=(
                    f"{n_episodes} demonstrations of {env_id}'s scripted oracle at seeded "
                    f"contexts (seed {seed}), recorded through the step interface"
                ),
            )
        finally:
            collector.close()
    return dataset


def _record(collector: Any, n_episodes: int, seed: int, contexts: ArrayLike | None) -> None:
    """Demonstrate and replay every episode through ``collector``."""
    base = unwrap(collector)
    if base.oracle is None:
        raise ValueError(f"{base.env_name} has no oracle to demonstrate")
    box = ContextBox.from_space(base.context_space, base.env_name)
    rng = np.random.default_rng([seed, 12])
    chosen = (
        box.sample(rng, n_episodes)
        if contexts is None
        else box.validate_many(contexts, name="contexts")
    )
    if len(chosen) != n_episodes:
        raise ValueError(f"contexts has {len(chosen)} rows, expected n_episodes = {n_episodes}")
    space = base.action_space
    for k, context in enumerate(chosen):
        demonstration = base.oracle.demonstrate(context, rng)
        movement = demonstration.commanded
        if movement is None:
            raise ValueError(f"{base.env_name}'s oracle gives no commanded movement to replay")
        columns = list(base.task.movement_columns)
        values = np.asarray(movement[columns]).reshape(len(movement.time), -1)
        collector.reset(seed=seed + k, options={"context": demonstration.context})
        done, period = False, 0
        while not done:
            period += 1
            t = period * base.task.control_dt
            target = np.array([np.interp(t, movement.time, v) for v in values.T])
            action = base.task.movement_action(base.physics, target)
            # In the space's own dtype, so that Minari's check of the action passes.
            _, _, terminated, truncated, _ = collector.step(action.astype(space.dtype))
            done = terminated or truncated
