"""Registration of every environment of the package, in one place.

Gymnasium 1.x has no entry-point plugin any more, so ``import lfd_envs`` calls
:func:`register_envs`; ``gym.make("lfd_envs:lfd/<Name>-v0")`` imports the package
first and therefore works without a prior import. Entry points are strings, so
registering imports no task module.

Versioning follows Gymnasium: an id's meaning (spaces, reward, dynamics that
change results) never changes; a change gets a new ``-vN``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym

NAMESPACE = "lfd"

#: (name, entry point, kwargs, max_episode_steps) of every registered environment.
ENVIRONMENTS: tuple[tuple[str, str, dict[str, Any], int | None], ...] = (
    # 20 s at 20 Hz; execute() and oracles may lengthen an episode through reset options.
    ("PandaWiping-v0", "lfd_envs.domains.wiping:make_wiping", {}, 400),
    # 7 s at 25 Hz (a 6 s movement, then 1 s for the balls to settle).
    ("PandaPouring1D-v0", "lfd_envs.domains.pouring:make_pouring_1d", {}, 175),
    ("PandaPouring2D-v0", "lfd_envs.domains.pouring:make_pouring_2d", {}, 175),
    ("PandaPouring3D-v0", "lfd_envs.domains.pouring:make_pouring_3d", {}, 175),
    # The same worlds with a reduced-order liquid instead of the balls.
    ("PandaPouring1D-v1", "lfd_envs.domains.pouring:make_liquid_pouring_1d", {}, 175),
    ("PandaPouring2D-v1", "lfd_envs.domains.pouring:make_liquid_pouring_2d", {}, 175),
    ("PandaPouring3D-v1", "lfd_envs.domains.pouring:make_liquid_pouring_3d", {}, 175),
    # At most 5 s at 240 Hz: the 2.66 s movement, then the can's flight and roll.
    ("PandaThrowing-v1", "lfd_envs.domains.throwing:make_throwing", {}, 1200),
)


def register_envs() -> None:
    """Register every environment of :data:`ENVIRONMENTS` (idempotent)."""
    for name, entry_point, kwargs, max_episode_steps in ENVIRONMENTS:
        env_id = f"{NAMESPACE}/{name}"
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=entry_point,
            kwargs=kwargs,
            max_episode_steps=max_episode_steps,
        )


def registered_ids() -> list[str]:
    """Ids of this package's environments, e.g. ``["lfd/PandaWiping-v0"]``."""
    return [f"{NAMESPACE}/{name}" for name, *_ in ENVIRONMENTS]
