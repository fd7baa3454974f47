"""Wiping (thesis chapter 3): rhythmic wiping of a whiteboard, and the rhythmic teacher.

* :mod:`~lfd_envs.domains.wiping.physics`: :class:`WipingPhysics`, the scene's queries (the
  eraser's pose and contact force, the ink tiles);
* :mod:`~lfd_envs.domains.wiping.task`: :class:`WipingTask` (board, ink, eraser);
* :mod:`~lfd_envs.domains.wiping.oracle`: :class:`RhythmicOracle`, the kinesthetic teacher of
  polishing, 8-shape and wiping patterns;
* :mod:`~lfd_envs.domains.wiping.dataset`: the three rhythmic datasets of chapter 3;
* :mod:`~lfd_envs.domains.wiping.contact`: the eraser's raw contact force per physics step
  over a demonstration, and its statistics over the steady strokes.
"""

from __future__ import annotations

from typing import Any

from lfd_envs.domains.wiping.dataset import RhythmicDataset, make_rhythmic_dataset
from lfd_envs.domains.wiping.oracle import (
    DEFAULT_DURATIONS,
    KINDS,
    LEAD_IN,
    HumanVariability,
    RhythmicOracle,
    intended_path,
)
from lfd_envs.domains.wiping.physics import WipingPhysics
from lfd_envs.domains.wiping.task import WipingTask, random_ink
from lfd_envs.environment import LfdEnv


def make_wiping(
    *, episode_duration: float = 20.0, press_force: float = 10.0, **env_kwargs: Any
) -> LfdEnv:
    """``lfd/PandaWiping-v0``: wipe the ink off a whiteboard lying flat on the table.

    ## Description
    A 0.34 m x 0.56 m whiteboard lies flat on the table in front of the robot, its surface
    2 cm above the robot base. Ink covers cells of a 20 x 40 grid of 1 cm cells (0.20 m
    along x by 0.40 m along y) centred on the board. The robot holds a 12 cm x 5 cm felt
    eraser (its long axis along world x, its face 3 cm beyond the tcp; a capsule, so that
    it has no edges to catch, with a compliant pad that stays on the board while it slides).
    A cell is erased when its centre lies under the eraser's footprint while the eraser's
    pressure (the eraser-board normal force low-pass filtered with a 10 ms time constant)
    exceeds 2 N. Thesis chapter 3 (rhythmic skills, Fourier
    movement primitives). Control: Cartesian impedance of the tcp with the tool pointing
    down, stiffness 1500, 1500, 1000 N/m and 120, 120, **5** N m/rad (low about the board
    normal, thesis 3.5.4), critical damping; the task presses with ``press_force`` by
    shifting every set-point down. The movement (``lfd_envs.execute``) is tcp positions
    (columns ``tcp_x, tcp_y, tcp_z``, m) sampled at 20 Hz, splined by the env.

    ## Context
    | index | meaning | unit | range |
    |---|---|---|---|
    | 0-2 | initial tcp x, y, z | m | [0.35, 0.65] x [-0.22, 0.22] x [0.1, 0.3] |

    ## Action Space
    ``Box(-1, 1, (3,), float32)``, one action per 0.05 s:

    | index | meaning | unit | range |
    |---|---|---|---|
    | 0-2 | change of the tcp command (x, y, z), 0.4 m/s at most | 2 cm | [-1, 1] |

    ## Observation Space
    ``Box((53,), float32)``:

    | index | meaning | unit | range |
    |---|---|---|---|
    | 0-2 | tcp position | m | [-1.5, 1.5] |
    | 3-5 | tcp linear velocity | m/s | [-5, 5] |
    | 6-12 | joint angles joint1 ... joint7 | rad | joint limits |
    | 13-19 | joint velocities | rad/s | 3 x velocity limits |
    | 20 | fraction of the initial ink left | 1 | [0, 1] |
    | 21-52 | that fraction in each of 4 x 8 blocks of the grid (row-major) | 1 | [0, 1] |

    ## Rewards
    ``erased``: the fraction of the initial ink erased during the step (in
    ``info["reward_erased"]``); the return of an episode is ``1 - task_cost``.

    ## Starting State
    The tcp at the context with the tool pointing down (IK from the home posture), at rest;
    the ink from ``reset(options={"ink": bool array (20, 40)})`` or drawn from the reset
    seed (4-8 marker strokes, at least 10 % of the cells).

    ## Episode End
    Never terminated (a clean board stays clean); truncated after ``episode_duration``
    (20 s = 400 steps by default; ``reset(options={"episode_duration": s})`` changes one
    episode's). Task cost: the fraction of the initial ink left. ``info`` at the end adds
    ``ink_left`` and ``ink_initial`` (cells), ``contact_fraction`` (share of physics steps
    with a pressure above 2 N), ``mean_contact_force`` and ``max_contact_force`` (N),
    ``is_success`` (at most 5 % left).

    ## Arguments
    ``gym.make("lfd/PandaWiping-v0", episode_duration=20.0, press_force=10.0,
    render_mode=None, width=480, height=480, camera=None)``: the time limit (s), the
    pressing force (N, 0-40), and the renderer's mode, image size and camera
    (``"task"`` by default: the board, its ink and the eraser; ``"side"`` with the arm,
    ``"top"``, ``"front"``).

    ## Version History
    * v0: initial version.
    """
    task = WipingTask(episode_duration=episode_duration, press_force=press_force)
    return LfdEnv(task, oracle=RhythmicOracle, **env_kwargs)


__all__ = [
    "DEFAULT_DURATIONS",
    "KINDS",
    "LEAD_IN",
    "HumanVariability",
    "RhythmicDataset",
    "RhythmicOracle",
    "WipingPhysics",
    "WipingTask",
    "intended_path",
    "make_rhythmic_dataset",
    "make_wiping",
    "random_ink",
]
