"""The teacher of the waste-throwing world (thesis 5.5.1): place the can, or throw it.

Both kinds of movement keep the arm in the vertical plane of the goal: joint 1 turns
toward the goal's azimuth, joints 3 and 5 stay at 0 and joint 7 at pi/4, and joints
2, 4 and 6 move in that plane. Every movement is piecewise quintic in joint space
(positions and velocities given at knots, zero accelerations there: smooth, with
continuous accelerations), sampled at 240 Hz over the 639 samples of the task, and
the gripper opens at the shared release step (1.75 s).

* **Placing** (goals within :data:`~lfd_envs.domains.throwing.task.PLACE_RADIUS` of the
  base): from the start posture to 12 cm above the goal at 1.2 s, down until the can's
  bottom is 5 mm above the floor at 1.65 s, held through the release.
* **Throwing** (goals beyond): an overhand throw. At the release the arm is near its
  top (joints 2, 4, 6 at :data:`RELEASE_POSTURE`), and the tcp moves forward and
  slightly up (:data:`RELEASE_ANGLE`) at a speed ``s``; the joint velocities are the
  limit-weighted least-norm solution for that tcp velocity. Before: from the start to
  a wind-up posture (the release posture minus ``0.275 s`` of that velocity) at 1.2 s;
  after: a stop ``0.25 s`` of that velocity beyond the release at 2.25 s. The release
  state is chosen by ballistics (the speed that lands the can's release point on the
  goal's distance, drag-free), then refined by a shooting search in the simulator:
  secant steps on the speed for the radial error and on joint 1 for the azimuth
  error, at most :attr:`ThrowingOracle.max_shots` rollouts, keeping the best.

Limits: joint positions are checked by the task; joint velocities by
:func:`movement_limits`; the speed is capped at 90 % of the joint velocity limits.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.context_box import validate_context
from lfd_envs.control.ik import solve_ik
from lfd_envs.domains.throwing.task import (
    CAN_HALF_HEIGHT,
    CAN_IN_TCP,
    CAN_RADIUS,
    CONTROL_RATE,
    N_MOVEMENT,
    PLACE_RADIUS,
    RELEASE_TIME,
    START_QPOS,
)
from lfd_envs.environment import unwrap
from lfd_envs.execution import execute
from lfd_envs.physics import PandaIndices, arm_jacobian
from lfd_envs.records import JOINT_COLUMNS, Demonstration, Rollout, Trajectory
from lfd_envs.robot import JOINT_LIMITS, VELOCITY_LIMITS, straight_down_quat

#: Joints 2, 4, 6 at the release of a throw (rad), found by a search for the longest
#: drag-free throw whose wind-up and stop stay 0.1 rad inside the joint limits.
RELEASE_POSTURE = np.array([-0.86, -1.05, 2.91])
RELEASE_ANGLE = 0.12  # (rad) of the release velocity above the horizontal
PLANAR = (1, 3, 5)  # indices of joints 2, 4, 6
WIND_UP_TIME = 1.2  # (s)
STOP_TIME = 2.25  # (s)
ABOVE_TIME = 1.15  # (s) placing: above the goal
PLACE_TIME = 1.65  # (s) placing: can just above the floor
ABOVE_HEIGHT = 0.12  # (m)
PLACE_GAP = 0.005  # (m) between the can's bottom and the floor at the release
WRIST = np.pi / 4  # joint 7 (rad)
SPEED_MARGIN = 0.9  # fraction of the joint velocity limits a throw may use


def movement_time() -> NDArray[np.float64]:
    """The 639 sample times of a movement (s)."""
    return np.arange(N_MOVEMENT) / CONTROL_RATE


def quintic_path(
    knots: list[tuple[float, NDArray[np.float64], NDArray[np.float64]]], times: ArrayLike
) -> NDArray[np.float64]:
    """Piecewise quintic through ``(time, position, velocity)`` knots, zero acceleration there.

    Before the first knot and after the last the position is held.
    """
    t = np.asarray(times, dtype=np.float64)
    out = np.empty((t.size, knots[0][1].size))
    out[:] = knots[0][1]
    for (t0, q0, v0), (t1, q1, v1) in zip(knots[:-1], knots[1:], strict=True):
        tau = t1 - t0
        inside = (t >= t0) & (t <= t1)
        s = ((t[inside] - t0) / tau)[:, None]
        # Quintic Hermite basis with zero end accelerations.
        h00 = 1 - 10 * s**3 + 15 * s**4 - 6 * s**5
        h10 = s - 6 * s**3 + 8 * s**4 - 3 * s**5
        h01 = 10 * s**3 - 15 * s**4 + 6 * s**5
        h11 = -4 * s**3 + 7 * s**4 - 3 * s**5
        out[inside] = h00 * q0 + h10 * tau * v0 + h01 * q1 + h11 * tau * v1
    out[t > knots[-1][0]] = knots[-1][1]
    return out


def movement_limits(movement: Trajectory) -> dict[str, float]:
    """Largest joint position excursion and speed of a movement, as fractions of the limits.

    ``position``: max over joints of the distance past the nearest limit's inside
    (<= 0 inside the range); ``velocity``: max |qd| / limit (finite differences).
    """
    q = movement[list(JOINT_COLUMNS)]
    excess = np.maximum(JOINT_LIMITS[:, 0] - q, q - JOINT_LIMITS[:, 1]).max()
    qd = np.gradient(q, movement.time, axis=0)
    return {"position": float(excess), "velocity": float(np.max(np.abs(qd) / VELOCITY_LIMITS))}


class ThrowingOracle:
    """Places the can on reachable goals and throws it to the others.

    Parameters
    ----------
    env : gymnasium.Env
        An environment of :class:`~lfd_envs.domains.throwing.task.ThrowingTask`.
    max_shots : int, default 8
        Rollouts of the shooting search of a throw.
    tolerance : float, default 0.01
        (m) the search stops once the can rests this close to the goal.
    """

    def __init__(self, env: gym.Env[Any, Any], *, max_shots: int = 8, tolerance: float = 0.01):
        self.env = env
        self.max_shots = int(max_shots)
        self.tolerance = float(tolerance)
        model = unwrap(env).model
        self._model = model
        self._data = mujoco.MjData(model)
        self._robot = PandaIndices.of(model)
        self._planar_ik: dict[tuple[float, float], NDArray[np.float64]] = {}

    # ----------------------------------------------------------- kinematics
    def _planar_posture(self, radius: float, height: float) -> NDArray[np.float64]:
        """Joint angles with the tcp at (radius, 0, height), tool down, arm in the x-z plane."""
        key = (round(radius, 9), round(height, 9))
        cached = self._planar_ik.get(key)
        if cached is not None:
            return cached.copy()
        result = solve_ik(self._model, [radius, 0.0, height], straight_down_quat(0.0))
        if not result.success:
            raise RuntimeError(
                f"no posture puts the tcp at radius {radius:.3f} m, height {height:.3f} m "
                f"(residual {result.position_error:.4f} m)"
            )
        q = result.qpos.copy()
        q[[0, 2, 4]] = 0.0  # planar by symmetry; remove the solver's round-off
        self._planar_ik[key] = q
        return q.copy()

    def release_state(self, speed: float, azimuth: float) -> tuple[NDArray, NDArray, NDArray]:
        """Release posture (7,), joint velocities (7,) and the tcp position of a throw."""
        q = np.array([azimuth, 0.0, 0.0, 0.0, 0.0, 0.0, WRIST])
        q[list(PLANAR)] = RELEASE_POSTURE
        data = self._data
        data.qpos[self._robot.arm_qpos] = q
        mujoco.mj_kinematics(self._model, data)
        mujoco.mj_comPos(self._model, data)
        jac = arm_jacobian(self._model, data, self._robot.tcp_site, self._robot.arm_dof)
        forward = np.array([np.cos(azimuth), np.sin(azimuth), 0.0])
        # Tcp velocity in the plane: forward and up; solve with joints 2, 4, 6 only.
        rows = np.vstack([forward @ jac[:3], jac[2]])[:, list(PLANAR)]
        weights = np.diag(VELOCITY_LIMITS[list(PLANAR)] ** 2)
        direction = np.array([np.cos(RELEASE_ANGLE), np.sin(RELEASE_ANGLE)])
        qd_planar = weights @ rows.T @ np.linalg.solve(rows @ weights @ rows.T, direction)
        qd = np.zeros(7)
        qd[list(PLANAR)] = speed * qd_planar
        return q, qd, data.site_xpos[self._robot.tcp_site].copy()

    def max_speed(self) -> float:
        """The fastest tcp release speed within :data:`SPEED_MARGIN` of the velocity limits."""
        _, qd, _ = self.release_state(1.0, 0.0)
        return float(SPEED_MARGIN / np.max(np.abs(qd) / VELOCITY_LIMITS))

    def ballistic_speed(self, radius: float) -> float:
        """Release speed that carries the can's centre to ``radius`` on the floor (no drag)."""
        _, _, tcp = self.release_state(1.0, 0.0)
        start_x, height = tcp[0], tcp[2] - CAN_IN_TCP - CAN_RADIUS
        g = 9.81

        def landing(speed: float) -> float:
            vx, vz = speed * np.cos(RELEASE_ANGLE), speed * np.sin(RELEASE_ANGLE)
            flight = (vz + np.sqrt(vz**2 + 2 * g * height)) / g
            return float(start_x + vx * flight)

        low, high = 0.05, self.max_speed()
        for _ in range(60):
            mid = 0.5 * (low + high)
            low, high = (mid, high) if landing(mid) < radius else (low, mid)
        return 0.5 * (low + high)

    # ------------------------------------------------------------ movements
    def place_movement(self, goal: ArrayLike) -> Trajectory:
        """The placing movement to ``goal`` (x, y)."""
        goal = np.asarray(goal, dtype=np.float64)
        radius, azimuth = float(np.hypot(*goal)), float(np.arctan2(goal[1], goal[0]))
        tcp_height = CAN_HALF_HEIGHT + PLACE_GAP + CAN_IN_TCP
        above = self._planar_posture(radius, tcp_height + ABOVE_HEIGHT)
        place = self._planar_posture(radius, tcp_height)
        above[0] = place[0] = azimuth
        zero = np.zeros(7)
        knots = [(0.0, START_QPOS, zero), (ABOVE_TIME, above, zero), (PLACE_TIME, place, zero)]
        time = movement_time()
        return Trajectory(time, quintic_path(knots, time), JOINT_COLUMNS)

    def throw_movement(self, speed: float, azimuth: float) -> Trajectory:
        """The throwing movement with release speed ``speed`` (m/s) toward ``azimuth`` (rad)."""
        q_release, qd, _ = self.release_state(speed, azimuth)
        zero = np.zeros(7)
        wind_up = q_release - qd * (RELEASE_TIME - WIND_UP_TIME) / 2
        stop = q_release + qd * (STOP_TIME - RELEASE_TIME) / 2
        knots = [
            (0.0, START_QPOS, zero),
            (WIND_UP_TIME, wind_up, zero),
            (RELEASE_TIME, q_release, qd),
            (STOP_TIME, stop, zero),
        ]
        time = movement_time()
        return Trajectory(time, quintic_path(knots, time), JOINT_COLUMNS)

    def first_movement(self, goal: ArrayLike) -> Trajectory:
        """The movement the teacher tries first at ``goal``, without simulating it.

        Its placing movement within :data:`~lfd_envs.domains.throwing.task.PLACE_RADIUS` of
        the base, else its drag-free ballistic throw toward the goal (:meth:`demonstrate`
        then corrects the throw's speed by trial shots).
        """
        goal = np.asarray(goal, dtype=np.float64)
        radius, azimuth = float(np.hypot(*goal)), float(np.arctan2(goal[1], goal[0]))
        if radius <= PLACE_RADIUS:
            return self.place_movement(goal)
        return self.throw_movement(self.ballistic_speed(radius), azimuth)

    # -------------------------------------------------------------- teacher
    def demonstrate(self, context: ArrayLike, rng: np.random.Generator) -> Demonstration:
        """A recorded placing or throwing movement to the goal ``context``.

        ``info`` adds ``oracle_mode`` ("place" or "throw"), ``shots`` and the throw's
        ``release_speed`` and ``release_azimuth``. ``rng`` is unused (deterministic).
        """
        base = unwrap(self.env)
        goal = validate_context(context, base.context_space, base.env_name)
        radius = float(np.hypot(*goal))
        if radius <= PLACE_RADIUS:
            rollout = execute(self.env, self.place_movement(goal), context=goal)
            return self._annotate(rollout, {"oracle_mode": "place", "shots": 1})
        return self._throw(goal, radius)

    def _throw(self, goal: NDArray[np.float64], radius: float) -> Demonstration:
        azimuth_goal = float(np.arctan2(goal[1], goal[0]))
        speed, azimuth = self.ballistic_speed(radius), azimuth_goal
        top = self.max_speed()
        best: tuple[float, Rollout, float, float] | None = None
        history: list[tuple[float, float]] = []  # (speed, landing radius)
        for shot in range(1, self.max_shots + 1):  # noqa: B007 - reported below
            rollout = execute(self.env, self.throw_movement(speed, azimuth), context=goal)
            final = np.asarray(rollout.info["final_position"])[:2]
            if best is None or rollout.task_cost < best[0]:
                best = (rollout.task_cost, rollout, speed, azimuth)
            if rollout.task_cost <= self.tolerance:
                break
            landed = float(np.hypot(*final))
            history.append((speed, landed))
            if len(history) >= 2 and abs(history[-1][1] - history[-2][1]) > 1e-4:
                (s0, r0), (s1, r1) = history[-2], history[-1]
                slope = (r1 - r0) / (s1 - s0) if abs(s1 - s0) > 1e-9 else 0.0
            else:
                slope = 0.0
            # Radial: secant step (a ballistic slope of ~0.5 s until there are two shots).
            slope = slope if slope > 0.05 else 0.5
            speed = float(np.clip(speed + (radius - landed) / slope, 0.05, top))
            azimuth += azimuth_goal - float(np.arctan2(final[1], final[0]))
        assert best is not None
        cost, rollout, speed, azimuth = best
        info = {
            "oracle_mode": "throw",
            "shots": shot,
            "release_speed": speed,
            "release_azimuth": azimuth,
        }
        return self._annotate(rollout, info)

    @staticmethod
    def _annotate(rollout: Rollout, extra: dict[str, Any]) -> Demonstration:
        return dataclasses.replace(rollout, info={**rollout.info, **extra})
