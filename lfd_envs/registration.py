"""Registration of every task of the package, in one place: its env id and its bundle.

Each domain lists its tasks (:class:`~lfd_envs.bundle.TaskBundle`) in its ``bundle``
module's ``TASKS``; :data:`DOMAINS` names those modules, one line per domain.
Gymnasium 1.x has no entry-point plugin any more, so ``import lfd_envs`` calls
:func:`register_envs`; ``gym.make("lfd_envs:lfd/<Name>-v0")`` imports the package
first and therefore works without a prior import. Entry points are strings, so
``gym.make`` builds the env only when asked. A task defined elsewhere (a user's own
domain) joins with one :func:`register_task` call.

Versioning follows Gymnasium: an id's meaning (spaces, reward, dynamics that
change results) never changes; a change gets a new ``-vN``.
"""

from __future__ import annotations

import importlib
import inspect
from collections.abc import Callable
from typing import Any

import gymnasium as gym

from lfd_envs.bundle import TaskBundle

NAMESPACE = "lfd"
#: ``gym.make_vec``'s entry point of task ``name`` is ``lfd_envs.vector:<prefix><name>``.
VECTOR_PREFIX = "vector_"

#: The domains of the package: each module's ``TASKS`` are registered by ``import lfd_envs``.
DOMAINS: tuple[str, ...] = (
    "lfd_envs.domains.wiping.bundle",
    "lfd_envs.domains.pouring.bundle",
    "lfd_envs.domains.throwing.bundle",
)

_BUNDLES: dict[str, TaskBundle] = {}
#: Names of the package's own tasks (those of DOMAINS).
_PACKAGE: list[str] = []


def register_task(bundle: TaskBundle) -> TaskBundle:
    """Register ``bundle``'s env id with Gymnasium and the bundle under its name.

    Registering the same bundle again changes nothing; another bundle with a taken name
    or env id is refused.

    Raises
    ------
    ValueError
        If the name or the env id belongs to another bundle.
    TypeError
        If ``bundle`` is not a :class:`~lfd_envs.bundle.TaskBundle`.
    """
    if not isinstance(bundle, TaskBundle):
        raise TypeError(f"register_task expects a TaskBundle, found {type(bundle).__name__}")
    known = _BUNDLES.get(bundle.name)
    if known is not None:
        if known is bundle:
            return bundle
        raise ValueError(f"a task named {bundle.name!r} is registered already ({known.env_id})")
    taken = [b.name for b in _BUNDLES.values() if b.env_id == bundle.env_id]
    if taken:
        raise ValueError(f"{bundle.env_id} is registered already, by the task {taken[0]!r}")
    if bundle.env_id not in gym.registry:
        gym.register(
            id=bundle.env_id,
            entry_point=bundle.entry_point,
            kwargs=dict(bundle.env_kwargs),
            max_episode_steps=bundle.max_episode_steps,
            # A string (Gymnasium serialises specs only with string entry points):
            # lfd_envs.vector resolves the name to this bundle's vector env.
            vector_entry_point=f"lfd_envs.vector:{VECTOR_PREFIX}{bundle.name}",
        )
    _BUNDLES[bundle.name] = bundle
    return bundle


def register_envs() -> None:
    """Register every task of :data:`DOMAINS` (idempotent)."""
    for module in DOMAINS:
        for bundle in importlib.import_module(module).TASKS:
            register_task(bundle)
            if bundle.name not in _PACKAGE:
                _PACKAGE.append(bundle.name)


def unregister_task(name: str) -> None:
    """Remove a task registered by :func:`register_task` (and its env id from Gymnasium).

    Raises
    ------
    ValueError
        For an unknown name or one of the package's own tasks.
    """
    if name in _PACKAGE:
        raise ValueError(f"{name!r} is one of the package's tasks and cannot be unregistered")
    bundle = task_bundle(name)
    del _BUNDLES[bundle.name]
    gym.registry.pop(bundle.env_id, None)


def task_bundles() -> dict[str, TaskBundle]:
    """Every registered task, by name, in registration order."""
    return dict(_BUNDLES)


def task_bundle(name: str) -> TaskBundle:
    """The registered task ``name`` (e.g. ``"pouring1d"``) or the one of env id ``name``.

    Raises
    ------
    ValueError
        Naming the registered tasks, if there is none of that name.
    """
    if name in _BUNDLES:
        return _BUNDLES[name]
    for bundle in _BUNDLES.values():
        if bundle.env_id == name:
            return bundle
    raise ValueError(f"no task {name!r} is registered; the tasks are {sorted(_BUNDLES)}")


def registered_ids() -> list[str]:
    """Env ids of the package's own tasks, e.g. ``["lfd/PandaWiping-v0", ...]``."""
    return [_BUNDLES[name].env_id for name in _PACKAGE]


def entry_point(env_id: str) -> Callable[..., Any]:
    """The factory ``gym.make(env_id)`` calls (the spec's ``entry_point`` string, resolved).

    Raises
    ------
    ValueError
        If ``env_id`` is not one of :func:`registered_ids`, naming them.
    """
    if env_id not in registered_ids():
        raise ValueError(f"env_id must be one of {registered_ids()}, found {env_id!r}")
    target = gym.spec(env_id).entry_point
    if callable(target):
        return target
    module, _, name = str(target).partition(":")
    return getattr(importlib.import_module(module), name)


def describe(env_id: str) -> str:
    """The documentation of ``env_id``: its factory's docstring, in Gymnasium's manner.

    Spaces as tables, rewards, the episode's end and the arguments of
    ``gym.make(env_id, ...)``; the same text as ``lfd info <env_id>`` and the page
    ``docs/envs/<name>.md``. (``help(gym.spec(env_id).entry_point)`` shows only a string:
    Gymnasium keeps the entry point as ``"module:function"``.)
    """
    factory = entry_point(env_id)
    text = inspect.getdoc(factory) or ""
    where = f"{factory.__module__}.{factory.__qualname__}"
    return f"{env_id} (gym.make calls {where})\n\n{text}\n"
