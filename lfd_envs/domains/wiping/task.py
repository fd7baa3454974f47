"""Rhythmic world of thesis chapter 3: wiping ink off a whiteboard lying flat on a table.

The whiteboard lies **flat** on the table the robot stands on (board normal = world
+z), so that the impedance controller presses the eraser with a constant force
against gravity-free contact geometry and the "low rotational stiffness about the
board normal" of thesis 3.5.4 is a low stiffness about world z. The world is read through
:class:`~lfd_envs.domains.wiping.physics.WipingPhysics`.
"""

from __future__ import annotations

import math
from types import MappingProxyType
from typing import Any, cast

import mujoco
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from lfd_envs.control.ik import solve_ik
from lfd_envs.control.impedance import ImpedanceGains
from lfd_envs.control.reference import Reference, Setpoints
from lfd_envs.control.tracking import ControllerSettings
from lfd_envs.domains.wiping.physics import (
    BOARD_GEOM,
    ERASER_GEOM,
    INK_BODY,
    TOUCH_SENSOR,
    WipingPhysics,
)
from lfd_envs.physics import Physics
from lfd_envs.records import TCP_POSITION_COLUMNS, Trajectory
from lfd_envs.rendering import View
from lfd_envs.robot import HOME_QPOS, JOINT_LIMITS, VELOCITY_LIMITS, panda, straight_down_quat
from lfd_envs.robot.panda import PandaHandles
from lfd_envs.task import Context, ResetOptions, Task, observation_box
from lfd_envs.validation import as_float_array

BOARD_CENTER = np.array([0.5, 0.0])  # (m) world x, y of the board centre
BOARD_HALF_SIZE = np.array([0.17, 0.28, 0.01])  # (m) half extents of the board
BOARD_TOP = 2 * BOARD_HALF_SIZE[2]  # (m) height of the writing surface
INK_SHAPE = (20, 40)  # cells along world x and y
CELL_SIZE = 0.01  # (m)
#: World x and y of the ink area's lower corner; the area is 0.20 m x 0.40 m.
INK_ORIGIN = BOARD_CENTER - CELL_SIZE * np.array(INK_SHAPE) / 2
ERASER_HALF_SIZE = np.array([0.06, 0.025, 0.015])  # (m) long axis along the tool's x
#: Distance from the tcp to the eraser's wiping face along the tool axis (m).
ERASER_FACE_OFFSET = 2 * ERASER_HALF_SIZE[2]
#: Tcp height at which the eraser face touches the board (m).
CONTACT_HEIGHT = BOARD_TOP + ERASER_FACE_OFFSET
ERASE_FORCE = 2.0  # (N) pressure force above which the cells under the eraser are erased
#: (s) time constant of the eraser's pressure: the low-pass filtered contact force (the
#: felt spreads the force over the cells under it; the contact itself is steady, see
#: :data:`ERASER_SOLIMP`).
PRESSURE_TIME_CONSTANT = 0.01
ERASER_SOLREF = (0.05, 1.0)  # soft felt pad: a 50 ms contact time constant
#: MuJoCo impedance of the felt pad (dmin, dmax, width (m), midpoint, power): 0 at first
#: touch, rising (quadratically) to 0.95 at 1 mm of compression; MuJoCo's default but for
#: dmin (0.9 there, a nearly hard contact from the first micrometre).
#:
#: Why not the default: MuJoCo solves a contact's normal and friction forces as one
#: convex problem, ``min_f 1/2 f^T (A + R) f + f^T (a0 - a_ref)`` over the friction cone,
#: with the regulariser ``R ~ (1 - d) / d`` of the impedance ``d``. While the eraser
#: slides, the friction rows ask for far more than ``mu f_n`` (to stop the slide within
#: the reference's time constant: the arm's effective mass times ``v / 0.05 s``, tens of
#: N), and on the cone's bound more friction can only come with more normal force: the
#: solution raises ``f_n`` above what holds the eraser on the board, at a cost that
#: falls with ``R``. With ``d = 0.9`` at zero penetration that cost is small, so the
#: sliding eraser was kicked off the board (25-50 N for 2-6 physics steps at tens of
#: micrometres of penetration, then 15-20 ms in the air until the 10-N press brought it
#: back: a 35-80 Hz bounce, the force zero at 75 % of the steps). Without friction
#: (``condim=1``) the same stroke has no zero-force step, and the bounce grows with
#: ``mu``. With ``d -> 0`` at first touch, ``R`` is large at small compression, a raised
#: normal force costs more than the friction gains, and the normal force follows the
#: pad's compression (about 0.1 mm under the press) instead of the friction's demand.
#: The friction rows keep the same cone (the median friction-to-normal ratio while
#: sliding stays ~0.22-0.25 of the pyramid's ``mu = 0.3``).
#: ``scripts/diagnose_wiping_contact.py`` measures the raw force.
ERASER_SOLIMP = (0.0, 0.95, 0.001, 0.5, 2.0)
PRESS_FORCE = 10.0  # (N) pressing force added along -z by shifting the set-point
STIFFNESS = np.array([1500.0, 1500.0, 1000.0, 120.0, 120.0, 5.0])  # (N/m, N m/rad)
MAX_STEP = 0.02  # (m) largest set-point change per step (0.4 m/s at 20 Hz)
CONTEXT_LOW = np.array([0.35, -0.22, CONTACT_HEIGHT + 0.05])
CONTEXT_HIGH = np.array([0.65, 0.22, CONTACT_HEIGHT + 0.25])
#: Where a step-based action may move the tcp command (m): the ink's area and 10 cm
#: around it, from 1 cm below the contact height to the contexts' top.
_COMMAND_BOX = (
    np.array([INK_ORIGIN[0] - 0.1, INK_ORIGIN[1] - 0.1, CONTACT_HEIGHT - 0.01]),
    np.array([INK_ORIGIN[0] + 0.3, INK_ORIGIN[1] + 0.5, CONTEXT_HIGH[2]]),
)
COARSE_SHAPE = (4, 8)  # blocks of the ink summary in the observation
INK_RGBA = (0.05, 0.1, 0.45, 1.0)


def cell_centers() -> NDArray[np.float64]:
    """World (x, y) of every ink cell centre, shape (20, 40, 2)."""
    ix, iy = np.meshgrid(np.arange(INK_SHAPE[0]), np.arange(INK_SHAPE[1]), indexing="ij")
    return INK_ORIGIN + CELL_SIZE * (np.stack([ix, iy], axis=-1) + 0.5)


def random_ink(rng: np.random.Generator, shape: tuple[int, int] = INK_SHAPE) -> NDArray[np.bool_]:
    """A seeded pattern of marker strokes: 4-8 thick segments across the ink area.

    Returns
    -------
    ndarray of bool, shape ``shape``
        True where there is ink; at least 10 % of the cells are inked.
    """
    rows, cols = np.meshgrid(np.arange(shape[0]) + 0.5, np.arange(shape[1]) + 0.5, indexing="ij")
    points = np.stack([rows, cols], axis=-1)
    while True:
        ink = np.zeros(shape, dtype=bool)
        for _ in range(int(rng.integers(4, 9))):
            start = rng.uniform([0, 0], shape)
            end = rng.uniform([0, 0], shape)
            width = rng.uniform(1.0, 2.5)  # half-thickness in cells
            segment = end - start
            length2 = max(float(segment @ segment), 1e-9)
            along = np.clip(((points - start) @ segment) / length2, 0.0, 1.0)
            nearest = start + along[..., None] * segment
            ink |= np.linalg.norm(points - nearest, axis=-1) <= width
        if ink.mean() >= 0.1:
            return ink


def footprint(
    center: NDArray[np.float64],
    axis: NDArray[np.float64],
    half_size: NDArray[np.float64],
    centers: NDArray[np.float64] | None = None,
) -> NDArray[np.bool_]:
    """Cells whose centre lies under a rectangle on the board, shape (20, 40).

    Parameters
    ----------
    center : ndarray of shape (2,)
        World (x, y) of the rectangle's centre.
    axis : ndarray of shape (2,)
        Unit direction of the rectangle's first half-size in the board plane.
    half_size : ndarray of shape (2,)
        Half extents along ``axis`` and its perpendicular (m).
    centers : ndarray of shape (20, 40, 2), optional
        :func:`cell_centers` (computed when omitted).
    """
    under = np.zeros(INK_SHAPE, dtype=bool)
    grid = cell_centers() if centers is None else centers
    rows, cols = footprint_window(center, half_size)
    if rows.start >= rows.stop or cols.start >= cols.stop:
        return under
    offset = grid[rows, cols] - center
    perpendicular = np.array([-axis[1], axis[0]])
    under[rows, cols] = (np.abs(offset @ axis) <= half_size[0]) & (
        np.abs(offset @ perpendicular) <= half_size[1]
    )
    return under


def footprint_window(
    center: NDArray[np.float64], half_size: NDArray[np.float64]
) -> tuple[slice, slice]:
    """The rows and columns of the cells a rectangle centred at ``center`` can cover.

    Those within its circumradius (plus a cell) of the centre, whatever its orientation.
    """
    reach = math.hypot(float(half_size[0]), float(half_size[1])) + CELL_SIZE
    x, y = float(center[0]) - INK_ORIGIN[0], float(center[1]) - INK_ORIGIN[1]
    rows = slice(
        min(max(math.floor((x - reach) / CELL_SIZE), 0), INK_SHAPE[0]),
        min(max(math.ceil((x + reach) / CELL_SIZE), 0), INK_SHAPE[0]),
    )
    cols = slice(
        min(max(math.floor((y - reach) / CELL_SIZE), 0), INK_SHAPE[1]),
        min(max(math.ceil((y + reach) / CELL_SIZE), 0), INK_SHAPE[1]),
    )
    return rows, cols


def coarse_ink(ink: NDArray[np.bool_], initial: NDArray[np.bool_]) -> NDArray[np.float64]:
    """Fraction of each block's initial ink that is left, shape (4 * 8,).

    Blocks that had no ink report 0.
    """
    return _left_fractions(_block_counts(ink), _block_counts(initial))


def _left_fractions(left: NDArray[np.int64], total: NDArray[np.int64]) -> NDArray[np.float64]:
    """``left / total`` per block, 0 where a block had no ink, flattened."""
    return np.divide(left, total, out=np.zeros_like(left, dtype=float), where=total > 0).ravel()


def _block_counts(ink: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Inked cells per block of the coarse summary, shape (4, 8)."""
    by, bx = INK_SHAPE[0] // COARSE_SHAPE[0], INK_SHAPE[1] // COARSE_SHAPE[1]
    return ink.reshape(COARSE_SHAPE[0], by, COARSE_SHAPE[1], bx).sum(axis=(1, 3))


#: Height of the table the robot and the board stand on (m); its top is at z = 0.
TABLE_HEIGHT = 0.75


class WipingTask(Task):
    """Wipe the ink off a whiteboard with an eraser held by the Panda.

    The environment's documentation (spaces, rewards, episode end) is that of
    :func:`lfd_envs.domains.wiping.make_wiping`, the entry point of ``lfd/PandaWiping-v0``.

    Parameters
    ----------
    episode_duration : float, default 20
        Time limit of an episode (s).
    press_force : float, default 10
        Force (N, 0-40) with which the eraser is pressed on the board, by shifting every
        set-point down by ``press_force / 1000 N/m``.
    """

    name = "PandaWiping-v0"
    physics_type = WipingPhysics
    physics_dt = 0.002
    control_dt = 0.05
    substep_stride = 5
    controller = "task"
    worst_cost = 1.0
    default_camera = "task"
    #: ``task``: the board, its ink and the eraser from the front, over the table;
    #: ``side``: with the arm; ``top``: the board from above.
    views = MappingProxyType(
        {
            "task": View((0.5, 0.0, 0.08), 0.85, -30.0, 50.0),
            "side": View((0.4, 0.0, 0.2), 1.5, -90.0, 18.0),
            "top": View((0.5, 0.0, 0.0), 0.95, 0.0, 90.0),
        }
    )
    scene_objects = MappingProxyType(
        {"board": ("whiteboard",), "ink": ("ink_",), "eraser": ("eraser",)}
    )
    reset_options = ("ink",)

    def __init__(self, *, episode_duration: float = 20.0, press_force: float = PRESS_FORCE) -> None:
        if not episode_duration > 0:
            raise ValueError(f"episode_duration must be > 0 s, found {episode_duration}")
        if not 0 <= press_force <= 40:
            raise ValueError(f"press_force must be in [0, 40] N, found {press_force}")
        self.episode_duration = float(episode_duration)
        self.press_force = float(press_force)
        self.quat = straight_down_quat()
        self._gains = ImpedanceGains(stiffness=STIFFNESS)
        # The impedance law (in C) refreshed every 13 steps (26 ms), twice per control
        # period: the eraser's contact stays as steady as with 10 (steady-stroke force
        # std/mean 0.14, no zero-force step: scripts/diagnose_wiping_contact.py), while a
        # refresh per period (25) lets it bounce (std/mean up to 1.6); what it costs in
        # tracking: python scripts/bench_impedance_refresh.py --fidelity.
        self._settings = ControllerSettings(impedance=self._gains, dynamics_period=13)
        self._press_offset = self.press_force / STIFFNESS[2]
        self._centers = cell_centers()
        self.ink = np.zeros(INK_SHAPE, dtype=bool)
        self._set_initial_ink(np.zeros(INK_SHAPE, dtype=bool))
        #: The tool's orientation at both ends of a step-based action's segment.
        self._segment_quats = np.tile(self.quat, (2, 1))
        self._command = np.zeros(3)
        self._stats = np.zeros(4)  # steps, steps in contact, force sum, max force
        self._previous_left = 1.0
        self._pressure = 0.0  # (N) low-pass filtered contact force
        self._last_sample = -np.inf  # time of the last touch sample taken into the filter

    # ------------------------------------------------------------------ spaces
    @property
    def context_space(self) -> spaces.Box:  # noqa: D102
        return spaces.Box(CONTEXT_LOW, CONTEXT_HIGH, dtype=np.float64)

    @property
    def observation_space(self) -> spaces.Box:  # noqa: D102
        n_blocks = COARSE_SHAPE[0] * COARSE_SHAPE[1]
        return observation_box(
            (-1.5, 1.5, 3),
            (-5.0, 5.0, 3),
            (JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1]),
            (-3 * VELOCITY_LIMITS, 3 * VELOCITY_LIMITS),
            (0.0, 1.0, 1 + n_blocks),
        )

    @property
    def action_space(self) -> spaces.Box:  # noqa: D102
        return spaces.Box(-1.0, 1.0, (3,), dtype=np.float32)

    # ------------------------------------------------------------------- scene
    def build_scene(self, spec: mujoco.MjSpec, robot: PandaHandles) -> None:
        """Add the whiteboard and the eraser (a rigid part of the hand with a compliant felt pad).

        The pad's contact is that of :data:`ERASER_SOLREF` and :data:`ERASER_SOLIMP` (the
        eraser has the contact priority, so its parameters are the contact's).
        """
        # The robot and the board stand on a table (its top is the old floor, z = 0: the
        # task's heights are unchanged); the floor lies TABLE_HEIGHT below. The table is
        # drawn only (nothing of the task touches it, as nothing touched the floor), so
        # the step checks no more contacts than before.
        spec.geom("floor").pos = [0.0, 0.0, -TABLE_HEIGHT]
        spec.worldbody.add_geom(
            name="table",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.6, 0.6, TABLE_HEIGHT / 2],
            pos=[0.3, 0.0, -TABLE_HEIGHT / 2],
            rgba=[0.55, 0.42, 0.3, 1.0],
            contype=0,
            conaffinity=0,
        )
        board = spec.worldbody.add_body(name=BOARD_GEOM, pos=[*BOARD_CENTER, BOARD_HALF_SIZE[2]])
        board.add_geom(
            name=BOARD_GEOM,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(BOARD_HALF_SIZE),
            rgba=[0.97, 0.97, 0.99, 1.0],
            friction=[0.3, 0.005, 0.0001],
            contype=panda.WORLD_CONTYPE,
            conaffinity=panda.WORLD_CONAFFINITY,
        )
        hand = spec.body(robot.hand)
        eraser = hand.add_body(
            name=ERASER_GEOM, pos=[0.0, 0.0, panda.TCP_OFFSET + ERASER_HALF_SIZE[2]]
        )
        radius = ERASER_HALF_SIZE[2]
        half_length = ERASER_HALF_SIZE[0] - radius
        eraser.add_geom(
            name=ERASER_GEOM,
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[-half_length, 0.0, 0.0, half_length, 0.0, 0.0],
            size=[radius, 0.0, 0.0],
            rgba=[0.2, 0.35, 0.8, 1.0],
            mass=0.08,
            friction=[0.3, 0.005, 0.0001],
            condim=3,
            priority=1,
            solref=list(ERASER_SOLREF),
            solimp=list(ERASER_SOLIMP),
            contype=panda.ROBOT_CONTYPE,
            conaffinity=panda.ROBOT_CONAFFINITY,
        )
        eraser.add_site(name="eraser_face", pos=[0.0, 0.0, ERASER_HALF_SIZE[2]], size=[0.004, 0, 0])
        # The eraser touches only the board: the normal force of every contact inside
        # this box around it, with the last substep_stride values kept by MuJoCo.
        eraser.add_site(
            name=TOUCH_SENSOR,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(ERASER_HALF_SIZE + 0.01),
            group=4,
        )
        spec.add_sensor(
            name=TOUCH_SENSOR,
            type=mujoco.mjtSensor.mjSENS_TOUCH,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            objname=TOUCH_SENSOR,
            nsample=self.substep_stride,
        )
        # One visual tile per ink cell (no collision); its alpha shows the ink left.
        ink = spec.worldbody.add_body(name=INK_BODY)
        for ix, iy in np.ndindex(*INK_SHAPE):
            x, y = self._centers[ix, iy]
            ink.add_geom(
                name=f"ink_{ix}_{iy}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=[x, y, BOARD_TOP + 0.0003],
                size=[0.48 * CELL_SIZE, 0.48 * CELL_SIZE, 0.0003],
                rgba=list(INK_RGBA),
                contype=0,
                conaffinity=0,
                group=2,
            )

    def initialize_episode(
        self, physics: Physics, context: Context, rng: np.random.Generator, options: ResetOptions
    ) -> None:
        """Put the tcp at the context (IK, tool down) and lay out the ink."""
        wiping = cast(WipingPhysics, physics)
        if options.get("ink") is not None:
            cells = as_float_array(options["ink"], name="ink", owner=self.name, bools=True)
            if cells.shape != INK_SHAPE:
                raise ValueError(
                    f"ink has shape {cells.shape}, expected {INK_SHAPE} (cells along x, y)"
                )
            ink = cells.astype(bool)
            if not ink.any():
                raise ValueError("ink must mark at least one cell")
        else:
            ink = random_ink(rng)
        self.ink = ink.copy()
        self._set_initial_ink(ink)
        wiping.show_ink(self.ink)
        solution = solve_ik(wiping.model, context, self.quat, q_init=HOME_QPOS)
        if not solution.success:
            raise RuntimeError(f"no IK solution for the start position {context.tolist()}")
        wiping.set_arm_qpos(solution.qpos)
        wiping.set_gripper(0.0)
        wiping.forward()
        self._command = np.array(context, dtype=np.float64)
        self._stats = np.zeros(4)
        self._previous_left = 1.0
        self._pressure = 0.0
        # The touch history holds samples from before this episode: only later ones count.
        self._last_sample = wiping.time - 0.5 * wiping.timestep

    # -------------------------------------------------------------------- loop
    def controller_settings(self) -> ControllerSettings:  # noqa: D102
        return self._settings

    def _pressed(self, positions: NDArray[np.float64]) -> NDArray[np.float64]:
        shifted = np.array(positions, dtype=np.float64)
        shifted[:, 2] -= self._press_offset
        return shifted

    #: Its actions move a command of its own: the last set-point is not needed.
    action_uses_start = False

    def action_reference(
        self,
        physics: Physics,
        action: NDArray[np.float64],
        start: Setpoints | None,
        t0: float,
        t1: float,
    ) -> Reference:
        """Move the tcp command by ``action * 2 cm`` (kept inside the workspace) during the step."""
        begin = self._command.copy()
        low, high = _COMMAND_BOX
        self._command = np.clip(begin + MAX_STEP * np.asarray(action), low, high)
        positions = self._pressed(np.array([begin, self._command]))
        return Reference.segment(t0, t1, positions, self._segment_quats)

    def movement_action(self, physics: Physics, value: NDArray[np.float64]) -> NDArray[np.float64]:
        """The command step toward the tcp position ``value`` (at most 2 cm per axis)."""
        return np.clip((np.asarray(value, dtype=np.float64) - self._command) / MAX_STEP, -1.0, 1.0)

    def movement_reference(self, physics: Physics, movement: Trajectory) -> Reference:
        """Track the movement's tcp positions, pressed down by ``press_force``, tool down."""
        super().movement_reference(physics, movement)  # validates the columns
        positions = self._pressed(movement[list(TCP_POSITION_COLUMNS)])
        return Reference(
            Trajectory.trusted(movement.time, positions, TCP_POSITION_COLUMNS),
            default_quat=self.quat,
        )

    def after_substep(self, physics: Physics) -> None:
        """Erase the cells under the eraser while its pressure exceeds 2 N.

        Called every :attr:`substep_stride` physics steps (10 ms). The pressure is the
        contact force low-pass filtered (time constant ``PRESSURE_TIME_CONSTANT``) at
        every physics step, from the touch sensor's history of the last steps (MuJoCo
        records it in C); when it exceeded 2 N at any of them, the footprint at the
        eraser's current pose is erased (the eraser moves at most 4 mm, 0.4 m/s, between
        two calls: less than half a cell).
        """
        wiping = cast(WipingPhysics, physics)
        times, forces = wiping.touch_history()
        fresh = times > self._last_sample
        if not fresh.any():
            return
        self._last_sample = float(times[-1])
        blend = min(wiping.timestep / PRESSURE_TIME_CONSTANT, 1.0)
        pressure, pressed = self._pressure, False
        steps, in_contact, force_sum, force_max = self._stats.tolist()
        for force in forces[fresh].tolist():  # Python floats: the same arithmetic, cheaper
            pressure += blend * (force - pressure)
            steps += 1
            if pressure > ERASE_FORCE:
                pressed = True
                in_contact += 1
                force_sum += pressure
                force_max = max(force_max, pressure)
        self._stats[:] = (steps, in_contact, force_sum, force_max)
        self._pressure = pressure
        if not pressed:
            return
        center = wiping.eraser_center()
        rows, cols = footprint_window(center, ERASER_HALF_SIZE[:2])
        # Nothing left to erase near the eraser: the footprint cannot change the ink.
        if not self.ink[rows, cols].any():
            return
        under = footprint(center, wiping.eraser_axis(), ERASER_HALF_SIZE[:2], self._centers)
        if np.any(self.ink & under):
            self.ink &= ~under
            wiping.show_ink(self.ink)

    def _set_initial_ink(self, ink: NDArray[np.bool_]) -> None:
        """The episode's initial ink (a read-only copy) and its counts, read every step."""
        self.initial_ink = ink.copy()
        self.initial_ink.setflags(write=False)
        self._initial_count = max(int(self.initial_ink.sum()), 1)
        self._initial_blocks = _block_counts(self.initial_ink)

    def ink_fraction(self) -> float:
        """Fraction of the initial ink that is left."""
        return float(self.ink.sum() / self._initial_count)

    def get_observation(self, physics: Physics) -> NDArray[np.float64]:  # noqa: D102
        return np.concatenate(
            [
                physics.tcp_pos(),
                physics.tcp_velocity()[:3],
                physics.arm_qpos(),
                physics.arm_qvel(),
                [self.ink_fraction()],
                self._coarse_ink(),
            ]
        )

    def _coarse_ink(self) -> NDArray[np.float64]:
        """:func:`coarse_ink` of the episode, the initial blocks' counts computed once."""
        return _left_fractions(_block_counts(self.ink), self._initial_blocks)

    def get_reward(self, physics: Physics) -> dict[str, float]:
        """Fraction of the initial ink erased since the previous step."""
        left = self.ink_fraction()
        erased = self._previous_left - left
        self._previous_left = left
        return {"erased": erased}

    def task_cost(self, physics: Physics) -> float:  # noqa: D102
        return self.ink_fraction()

    def outcome(self, physics: Physics) -> dict[str, Any]:  # noqa: D102
        steps, in_contact, force_sum, force_max = self._stats
        return {
            "ink_left": int(self.ink.sum()),
            "ink_initial": int(self.initial_ink.sum()),
            "contact_fraction": float(in_contact / max(steps, 1)),
            "mean_contact_force": float(force_sum / in_contact) if in_contact else 0.0,
            "max_contact_force": float(force_max),
            "is_success": bool(self.ink_fraction() <= 0.05),
        }

    record_columns = (*Task.record_columns, "ink_left", "contact_force")

    def record(self, physics: Physics) -> NDArray[np.float64]:
        """Robot state plus the ink left (fraction) and the eraser's pressure (N)."""
        row = self.robot_record(physics, 2)
        row[11] = self.ink_fraction()
        row[12] = self._pressure
        return row
