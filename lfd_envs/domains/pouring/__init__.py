"""Pouring (thesis chapter 4, Section 4.6.1): the Panda pours balls from a pitcher into a mug.

* :mod:`~lfd_envs.domains.pouring.scene`: constants, geometry and the scene builder;
* :mod:`~lfd_envs.domains.pouring.physics`: :class:`PouringPhysics`, the scene's queries
  (pitcher pose, ball counts);
* :mod:`~lfd_envs.domains.pouring.pitcher`: :class:`PitcherTask`, what both worlds share
  (contexts, spaces, the movement and its tcp reference, start pose, observation, reward,
  task cost and record from the amounts poured);
* :mod:`~lfd_envs.domains.pouring.task`: :class:`GranularPouringTask`, the balls' world
  (v0: the balls settled at reset and counted);
* :mod:`~lfd_envs.domains.pouring.oracle`: :class:`PouringOracle`, the scripted teacher;
* :mod:`~lfd_envs.domains.pouring.database`: the thesis's demonstration databases;
* :mod:`~lfd_envs.domains.pouring.liquid`, :mod:`~lfd_envs.domains.pouring.liquid_task`,
  :mod:`~lfd_envs.domains.pouring.liquid_oracle`: the liquid worlds (v1): a
  reduced-order liquid instead of the balls, its task and its teacher; the liquid's
  geometry in :mod:`~lfd_envs.domains.pouring.free_surface` (the pitcher box cut by a
  plane) and its outflow in :mod:`~lfd_envs.domains.pouring.weir` (the weir law).

The factories ``make_pouring_{1,2,3}d`` and ``make_liquid_pouring_{1,2,3}d`` below are the
entry points of ``lfd/PandaPouring{1,2,3}D-v0`` and ``-v1``; their docstrings are the
environments' documentation.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from lfd_envs.domains.pouring.database import (
    PouringDatabase,
    database_contexts,
    make_pouring_database,
    pouring_env_id,
)
from lfd_envs.domains.pouring.liquid_oracle import LiquidPouringOracle
from lfd_envs.domains.pouring.liquid_task import LiquidPouringTask
from lfd_envs.domains.pouring.oracle import (
    PouringOracle,
    TeleoperationVariability,
    demonstration_movement,
)
from lfd_envs.domains.pouring.physics import PouringPhysics
from lfd_envs.domains.pouring.pitcher import DEMONSTRATION_SAMPLES, PitcherTask
from lfd_envs.domains.pouring.scene import BallSettings
from lfd_envs.domains.pouring.task import GranularPouringTask
from lfd_envs.environment import LfdEnv

#: What each world's documentation calls its amounts, by world version: what is poured,
#: the pitcher's amount and the target of a context ``c``, and their unit.
_AMOUNTS = {
    0: ("balls", "``round(100 c)`` balls", "``round(50 c)`` balls", "balls"),
    1: ("liquid", "``100 c`` units", "``50 c`` units", "units"),
}
_ACTIONS = {
    False: "| 0 | tilt target ``(a + 1) / 2 * 2.8``, reached at <= 1.5 rad/s | rad | [-1, 1] |",
    True: "| 0-2 | pouring-edge target: start + 0.15 a, reached at <= 0.3 m/s | m | [-1, 1] |\n"
    "| 3-5 | roll, pitch, yaw target: start + 2.8 a, reached at <= 1.5 rad/s | rad | [-1, 1] |",
}
_MOVEMENTS = {
    False: "column ``tilt`` (rad, in [0, 2.8], accepted 0.2 rad beyond): the pitcher's tilt "
    "about its pouring edge, which stays above the mug",
    True: "columns ``pivot_x, pivot_y, pivot_z`` (m, the pouring edge) and ``roll, pitch, "
    "yaw`` (rad, extrinsic x-y-z angles of the pitcher frame, upright = 0; pouring is a "
    "negative pitch, about world y)",
}


#: The Context, Action Space and Observation Space sections, the same in both worlds.
_SPACES = """## Context
| index | meaning | unit | range |
|---|---|---|---|
{contexts}

## Action Space
``Box(-1, 1, ({n_action},), float32)``, one action per 0.04 s{as_v0}:

| index | meaning | unit | range |
|---|---|---|---|
{actions}

## Observation Space
``Box(({n_obs},), float32)``:

| index | meaning | unit | range |
|---|---|---|---|
| 0-2 | pouring-edge position (world) | m | [-1.5, 1.5] |
| 3-5 | pitcher roll, pitch, yaw (extrinsic x-y-z, upright = 0) | rad | [-pi, pi] |
| 6-8 | pouring-edge velocity (world) | m/s | [-5, 5] |
| 9-15 | joint angles joint1 ... joint7 | rad | joint limits |
| 16 | {amount} in the mug / 50 | 1 | [0, 2] |
| 17 | {amount} left in the pitcher / 100 | 1 | [0, 1] |
| 18 | {amount} spilled / 100 | 1 | [0, 1] |
| 19 | target / 50 | 1 | [0, 1] |
| {context_rows} | the context (see Context) | 1 | the context box |

"""

_GRANULAR_DOC = """\
``lfd/PandaPouring{dims}D-v0``: pour a desired amount of balls from a held pitcher.

## Description
The Panda holds a square pitcher (inner 8.4 x 8.4 x 15 cm, a lid with a 5 x 4.5 cm spout
notch) rigidly in its hand, filled with up to 100 rigid balls of 1 cm radius standing for
liquid, and pours them into a mug (inner radius 4 cm, height 7.5 cm; "full" = 50 balls,
about 60 reach the brim) on a stand in front of it. Thesis chapter 4, Section 4.6.1 (the
thesis used rigid spheres because PyBullet has no fluids). The pour of rigid balls is
chaotic: the count of one movement changes by a ball or two under 1e-6 rad perturbations.
The movement (``lfd_envs.execute``) is {movement}; the robot tracks it with the
Cartesian impedance controller. A movement lasts 6 s (100 samples in the databases), then
its last pose is held for 1 s before the balls are counted.

{spaces}## Rewards
``progress``: the decrease of ``|balls in mug - target| / 50`` during the step (in
``info["reward_progress"]``), so the return of an episode is ``(target - task_cost) / 50``.

## Starting State
The hand at one common start pose (1D, 2D: the pitcher upright, its pouring edge above the
mug's near rim; 3D: the same hand pose 10 cm further in +x, the pitcher held at the
context's grasp height), at rest; the balls settled in the pitcher (the same for every
episode with the same fill). The reset seed only samples a context when none is given.

## Episode End
Never terminated; truncated after 7 s (175 steps). Task cost: ``|balls in mug - target|``
(the thesis's l2 norm on the count). ``info`` at the end: ``balls_in_mug``,
``balls_spilled``, ``balls_left``, ``balls_lost`` (outside the world: 0 in a sound
simulation), ``target``, ``balls_initial``, ``is_success`` (within 2 balls).

## Arguments
``gym.make("lfd/PandaPouring{dims}D-v0", ball_settings=None, render_mode=None, width=480,
height=480, camera=None)``: ``ball_settings`` a ``BallSettings`` (ball joints, contacts,
solver, time step); the renderer's mode, image size and camera (``"task"`` by default: the
pitcher, the mug and the hand; ``"side"`` with the arm, ``"top"``, the robot's ``"front"``).
``reset(options={{"context": c}})`` sets the context.

## Version History
* v0: initial version (rigid balls).
* v1 (``lfd/PandaPouring{dims}D-v1``): the same world with a liquid, whose outcome is a
  smooth, deterministic function of the movement; v0 stays as the thesis-faithful
  granular world.
"""

_LIQUID_DOC = """\
``lfd/PandaPouring{dims}D-v1``: pour a desired volume of liquid from a pitcher.

## Description
The v0 world (``lfd/PandaPouring{dims}D-v0``: the Panda, the pitcher with its spout
notch held rigidly in its hand, the mug on its stand) with a liquid instead of the
balls: a reduced-order model (``lfd_envs.domains.pouring.liquid``) advanced once per
control period from the pitcher's measured pose and velocity at the period's middle: the
free surface a horizontal plane (the pitcher box cut by a plane), the outflow over the
notch by the weir law, the stream a ballistic jet from the lip that lands in the mug or
beside it, the mug overflowing at its brim. Units: 1 unit = 1/60 of the mug's brim
volume, so 50 units = a full mug and 100 = a full pitcher, as v0's balls. The outcome is
a smooth, deterministic function of the movement (v0's rigid balls are chaotic). The
movement (``lfd_envs.execute``) is {movement}; 6 s, then the last pose is held for 1 s.
Renders show the liquid in the pitcher and in the mug (levels that follow the volumes)
and the stream.

{spaces}## Rewards
``progress``: the decrease of ``|in mug - target| / 50`` during the step.

## Starting State
As v0, with ``100 c_0`` units in the pitcher and none in the mug.

## Episode End
Never terminated; truncated after 7 s (175 steps). Task cost: ``|in mug - target|`` in
units (continuous). ``info`` at the end: ``liquid_in_mug``, ``liquid_spilled``,
``liquid_left``, ``liquid_initial``, ``target``, ``shortfall`` (``max(0, target -
initial)``, the part of the cost no movement can avoid), ``is_success`` (within 1 unit).

## Arguments
``gym.make("lfd/PandaPouring{dims}D-v1", tau=0.0, render_mode=None, width=480,
height=480, camera=None)``: ``tau`` a first-order lag (s) of the outflow (the liquid's
inertia); the renderer's mode, image size and camera (``"task"`` by default; ``"side"``,
``"top"``, ``"front"``).
``reset(options={{"context": c}})`` sets the context.

## Version History
* v1: the liquid world (v0: rigid balls).
"""


def _context_rows(dims: int, version: int) -> str:
    """The rows of the Context table of ``dims`` context dimensions in world ``version``."""
    _, fill, target, unit = _AMOUNTS[version]
    if dims == 1:
        return f"| 0 | pitcher fill ({fill}; the target is a full mug, 50 {unit}) | 1 | [0.05, 1] |"
    rows = [
        f"| 0 | pitcher fill ({fill}) | 1 | [0.05, 1] |",
        f"| 1 | desired mug fill (target {target}) | 1 | [0.05, 1] |",
    ]
    if dims == 3:
        rows.append(
            "| 2 | grasp height (fraction of the pitcher's height from its base) | 1 | [0, 1] |"
        )
    return "\n".join(rows)


def _document(dims: int, version: int) -> str:
    """The documentation of ``lfd/PandaPouring{dims}D-v{version}``."""
    six_dof = dims == 3
    spaces = _SPACES.format(
        contexts=_context_rows(dims, version),
        n_action=6 if six_dof else 1,
        as_v0=", as v0" if version else "",
        actions=_ACTIONS[six_dof],
        n_obs=20 + dims,
        amount=_AMOUNTS[version][0],
        context_rows="20" if dims == 1 else f"20-{19 + dims}",
    )
    template = _LIQUID_DOC if version else _GRANULAR_DOC
    return template.format(dims=dims, movement=_MOVEMENTS[six_dof], spaces=spaces)


def make_liquid_pouring(context_dims: int, *, tau: float = 0.0, **env_kwargs: Any) -> LfdEnv:
    """A liquid pouring env (v1) with ``context_dims`` context dimensions (see below)."""
    return LfdEnv(
        LiquidPouringTask(context_dims, tau=tau), oracle=LiquidPouringOracle, **env_kwargs
    )


def make_pouring(
    context_dims: int, *, ball_settings: BallSettings | None = None, **env_kwargs: Any
) -> LfdEnv:
    """A pouring env with ``context_dims`` context dimensions (see the factories below)."""
    task = GranularPouringTask(context_dims, ball_settings=ball_settings)
    return LfdEnv(task, oracle=PouringOracle, **env_kwargs)


def _factory(dims: int, version: int) -> Callable[..., LfdEnv]:
    """The entry point of ``lfd/PandaPouring{dims}D-v{version}`` (documented by ``_document``)."""
    make = make_liquid_pouring if version else make_pouring

    def factory(**kwargs: Any) -> LfdEnv:
        return make(dims, **kwargs)

    factory.__name__ = factory.__qualname__ = f"make_{'liquid_' if version else ''}pouring_{dims}d"
    factory.__doc__ = _document(dims, version)
    return factory


make_pouring_1d = _factory(1, version=0)
make_pouring_2d = _factory(2, version=0)
make_pouring_3d = _factory(3, version=0)
make_liquid_pouring_1d = _factory(1, version=1)
make_liquid_pouring_2d = _factory(2, version=1)
make_liquid_pouring_3d = _factory(3, version=1)

__all__ = [
    "DEMONSTRATION_SAMPLES",
    "BallSettings",
    "GranularPouringTask",
    "LiquidPouringOracle",
    "LiquidPouringTask",
    "PouringDatabase",
    "PouringOracle",
    "PitcherTask",
    "PouringPhysics",
    "TeleoperationVariability",
    "database_contexts",
    "demonstration_movement",
    "make_liquid_pouring",
    "make_liquid_pouring_1d",
    "make_liquid_pouring_2d",
    "make_liquid_pouring_3d",
    "make_pouring",
    "make_pouring_1d",
    "make_pouring_2d",
    "make_pouring_3d",
    "make_pouring_database",
    "pouring_env_id",
]
