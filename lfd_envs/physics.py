"""Named queries on the MuJoCo state of a scene that contains the Panda.

:class:`PandaIndices` resolves the robot's names to MuJoCo indices once per model;
:class:`Physics` wraps a ``(model, data)`` pair and answers the questions that
controllers, tasks and oracles ask (tcp pose, Jacobians, arm mass matrix, stability),
in the spirit of dm_control's ``Physics``. Nothing here knows about tasks.
"""

from __future__ import annotations

import math
import platform
import weakref
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from lfd_envs.robot import panda
from lfd_envs.rotations import mat_to_quat

_WARNINGS_UNSTABLE = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADCTRL,
)
_WARNING_INDEX = np.array([int(w) for w in _WARNINGS_UNSTABLE], dtype=np.intp)


@dataclass(frozen=True)
class PandaIndices:
    """MuJoCo indices of the robot's joints, actuators, sites and bodies in one model."""

    arm_qpos: NDArray[np.intp]
    arm_dof: NDArray[np.intp]
    arm_actuators: NDArray[np.intp]
    gripper_actuator: int
    finger_qpos: NDArray[np.intp]
    finger_dof: NDArray[np.intp]
    tcp_site: int
    flange_site: int
    base_body: int
    hand_body: int
    #: Gains (7,) of the arm's joint servos (N m/rad, N m s/rad); None for torque motors.
    servo_stiffness: NDArray[np.float64] | None = None
    servo_damping: NDArray[np.float64] | None = None
    #: The Cartesian impedance law's actuators (13,) on ``panda.IMPEDANCE_TENDONS``, the
    #: indices (13, 7) of their tendons' joint coefficients in ``model.wrap_prm`` and the
    #: ``data.act`` entries (6,) of the stiffness actuators; None without them.
    impedance_actuators: NDArray[np.intp] | None = None
    impedance_wrap: NDArray[np.intp] | None = None
    impedance_act: NDArray[np.intp] | None = None

    @classmethod
    def of(cls, model: mujoco.MjModel) -> PandaIndices:
        """Indices for ``model``, cached per model object.

        Raises
        ------
        ValueError
            If the model does not contain the Panda's named parts.
        """
        cached = _INDEX_CACHE.get(model)
        if cached is not None:
            return cached

        def find(kind: mujoco.mjtObj, name: str) -> int:
            return element_id(
                model, kind, name, "; build scenes with lfd_envs.robot.make_panda_spec()"
            )

        joints = [find(mujoco.mjtObj.mjOBJ_JOINT, name) for name in panda.ARM_JOINTS]
        actuators = np.array(
            [find(mujoco.mjtObj.mjOBJ_ACTUATOR, name) for name in panda.ARM_ACTUATORS],
            dtype=np.intp,
        )
        servo = bool(np.all(model.actuator_biastype[actuators] == mujoco.mjtBias.mjBIAS_AFFINE))
        fingers = [find(mujoco.mjtObj.mjOBJ_JOINT, name) for name in panda.FINGER_JOINTS]
        impedance: dict[str, NDArray[np.intp]] = {}
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_TENDON, panda.IMPEDANCE_TENDONS[0]) >= 0:
            tendons = [find(mujoco.mjtObj.mjOBJ_TENDON, n) for n in panda.IMPEDANCE_TENDONS]
            impedance_actuators = np.array(
                [find(mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in panda.IMPEDANCE_TENDONS],
                dtype=np.intp,
            )
            impedance = {
                "impedance_actuators": impedance_actuators,
                "impedance_wrap": np.array(
                    [model.tendon_adr[t] + np.arange(panda.N_ARM_JOINTS) for t in tendons],
                    dtype=np.intp,
                ),
                "impedance_act": model.actuator_actadr[impedance_actuators[:6]].astype(np.intp),
            }
        indices = cls(
            arm_qpos=np.array([model.jnt_qposadr[j] for j in joints], dtype=np.intp),
            arm_dof=np.array([model.jnt_dofadr[j] for j in joints], dtype=np.intp),
            arm_actuators=actuators,
            gripper_actuator=find(mujoco.mjtObj.mjOBJ_ACTUATOR, panda.GRIPPER_ACTUATOR),
            finger_qpos=np.array([model.jnt_qposadr[j] for j in fingers], dtype=np.intp),
            finger_dof=np.array([model.jnt_dofadr[j] for j in fingers], dtype=np.intp),
            tcp_site=find(mujoco.mjtObj.mjOBJ_SITE, panda.TCP_SITE),
            flange_site=find(mujoco.mjtObj.mjOBJ_SITE, panda.FLANGE_SITE),
            base_body=find(mujoco.mjtObj.mjOBJ_BODY, panda.BASE_BODY),
            hand_body=find(mujoco.mjtObj.mjOBJ_BODY, panda.HAND_BODY),
            servo_stiffness=model.actuator_gainprm[actuators, 0].copy() if servo else None,
            servo_damping=-model.actuator_biasprm[actuators, 2].copy() if servo else None,
            **impedance,
        )
        _INDEX_CACHE[model] = indices
        return indices


_INDEX_CACHE: weakref.WeakKeyDictionary[mujoco.MjModel, PandaIndices] = weakref.WeakKeyDictionary()


def element_id(
    model: mujoco.MjModel, kind: mujoco.mjtObj, element: int | str, hint: str = ""
) -> int:
    """The id of ``model``'s element ``element`` (a name, or an id returned as is) of ``kind``.

    Raises
    ------
    ValueError
        If the model has no element of that kind and name (the message ends with ``hint``).
    """
    if not isinstance(element, str):
        return int(element)
    index = mujoco.mj_name2id(model, kind, element)
    if index < 0:
        raise ValueError(
            f"the model has no {kind.name.removeprefix('mjOBJ_').lower()} named {element!r}{hint}"
        )
    return int(index)


def simulation_platform() -> dict[str, str]:
    """The MuJoCo build and processor a simulation runs on, for the provenance of results.

    A MuJoCo simulation repeats bit for bit on one machine, but the same code and MuJoCo
    version on another machine can round differently (most likely the processor's SIMD
    and fused multiply-add paths), and in a chaotic scene such as the pour that changes the
    outcome: a 2D pouring run of chapter 4 made on one machine was not reproduced on
    another with MuJoCo 4.1.0 on both, while runs made on the second machine were. Experiment
    runs record this so that a result file combining runs from several machines
    (``--resume`` in another session) says so.

    Returns
    -------
    dict
        ``mujoco`` (version), ``machine`` (``platform.machine()``) and ``cpu`` (the first
        ``model name`` of ``/proc/cpuinfo`` where there is one, else
        ``platform.processor()``, else ``"unknown"``).
    """
    cpu = ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            cpu = next(
                (line.split(":", 1)[1].strip() for line in info if line.startswith("model name")),
                "",
            )
    except OSError:
        pass
    return {
        "mujoco": mujoco.__version__,
        "machine": platform.machine(),
        "cpu": cpu or platform.processor() or "unknown",
    }


def full_mass_matrix(model: mujoco.MjModel, data: mujoco.MjData) -> NDArray[np.float64]:
    """Dense joint-space inertia matrix, shape (nv, nv), from ``data.qM``.

    Works across MuJoCo versions (``mj_fullM`` changed its signature in 4.0).
    """
    matrix = np.zeros((model.nv, model.nv))
    try:
        mujoco.mj_fullM(model, data, matrix)
    except TypeError:  # MuJoCo 3.x: mj_fullM(m, dst, M)
        mujoco.mj_fullM(model, matrix, data.qM)
    return matrix


def arm_jacobian(
    model: mujoco.MjModel, data: mujoco.MjData, site: int, dofs: NDArray[np.intp]
) -> NDArray[np.float64]:
    """Jacobian (6, len(dofs)) of a site's linear and angular world velocity w.r.t. ``dofs``.

    Needs the kinematics of ``data`` to be current (after ``mj_forward`` or ``mj_step1``).
    """
    jacp = np.zeros((3, model.nv))
    jacr = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, jacr, site)
    return np.vstack([jacp, jacr])[:, dofs]


def _as_slice(indices: NDArray[np.intp]) -> slice | NDArray[np.intp]:
    """Contiguous indices as a slice (a view, no copy, when indexing), else the indices."""
    if indices.size and np.all(np.diff(indices) == 1):
        return slice(int(indices[0]), int(indices[-1]) + 1)
    return indices


class Physics:
    """A ``(model, data)`` pair with the named queries of the Panda scene.

    Parameters
    ----------
    model : mujoco.MjModel
        A model built from :func:`lfd_envs.robot.make_panda_spec` (plus a task scene).
    data : mujoco.MjData, optional
        Its data; a new one is created when omitted.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData | None = None) -> None:
        self.model = model
        self.data = mujoco.MjData(model) if data is None else data
        self.robot = PandaIndices.of(model)
        self._set_warning_counts(self._unstable_warning_counts())
        #: The arm's entries of ``qpos``, ``qvel`` and ``ctrl`` (slices: views, no copies).
        self.arm_q = _as_slice(self.robot.arm_qpos)
        self.arm_v = _as_slice(self.robot.arm_dof)
        self.arm_u = _as_slice(self.robot.arm_actuators)
        self._fingers = [int(i) for i in self.robot.finger_qpos]
        self._history_index: dict[
            tuple[int, ...], tuple[NDArray[np.intp], NDArray[np.intp]]
        ] = {}  # sensor_history's layouts

    # ------------------------------------------------------------------ state
    @property
    def time(self) -> float:
        """Simulated time (s)."""
        return float(self.data.time)

    @property
    def timestep(self) -> float:
        """Physics time step (s)."""
        return float(self.model.opt.timestep)

    def arm_qpos(self) -> NDArray[np.float64]:
        """Arm joint angles (rad), shape (7,), a copy."""
        return self.data.qpos[self.arm_q].copy()

    def arm_qvel(self) -> NDArray[np.float64]:
        """Arm joint velocities (rad/s), shape (7,), a copy."""
        return self.data.qvel[self.arm_v].copy()

    def gripper_opening(self) -> float:
        """Distance between the finger pads (m), 0 to 0.08."""
        qpos = self.data.qpos
        return float(qpos[self._fingers[0]] + qpos[self._fingers[1]])

    def set_arm_qpos(
        self, qpos: NDArray[np.float64], qvel: NDArray[np.float64] | None = None
    ) -> None:
        """Place the arm (and zero or set its velocity), then recompute kinematics."""
        self.data.qpos[self.robot.arm_qpos] = qpos
        self.data.qvel[self.robot.arm_dof] = 0.0 if qvel is None else qvel
        mujoco.mj_forward(self.model, self.data)

    def set_gripper(self, opening_per_finger: float) -> None:
        """Place both fingers at ``opening_per_finger`` (m, 0-0.04) and command them there."""
        value = float(np.clip(opening_per_finger, 0.0, panda.FINGER_STROKE))
        self.data.qpos[self.robot.finger_qpos] = value
        self.data.qvel[self.robot.finger_dof] = 0.0
        self.data.ctrl[self.robot.gripper_actuator] = value

    def command_gripper(self, opening_per_finger: float) -> None:
        """Set the gripper servo target (m per finger, clipped to 0-0.04)."""
        self.data.ctrl[self.robot.gripper_actuator] = float(
            np.clip(opening_per_finger, 0.0, panda.FINGER_STROKE)
        )

    # ------------------------------------------------------------- kinematics
    def site_pos(self, site: int | str) -> NDArray[np.float64]:
        """World position (m) of a site, shape (3,), a copy."""
        return self.data.site_xpos[self._site_id(site)].copy()

    def site_xmat(self, site: int | str) -> NDArray[np.float64]:
        """World orientation of a site, shape (3, 3), a copy."""
        return self.data.site_xmat[self._site_id(site)].reshape(3, 3).copy()

    def site_quat(self, site: int | str) -> NDArray[np.float64]:
        """World orientation of a site as a quaternion (w, x, y, z)."""
        return mat_to_quat(self.data.site_xmat[self._site_id(site)])

    def tcp_pos(self) -> NDArray[np.float64]:
        """World position of the tool centre point (m), shape (3,)."""
        return self.site_pos(self.robot.tcp_site)

    def tcp_quat(self) -> NDArray[np.float64]:
        """World orientation of the tool centre point (w, x, y, z)."""
        return self.site_quat(self.robot.tcp_site)

    def site_jacobian(self, site: int | str) -> NDArray[np.float64]:
        """Jacobian of a site's (linear; angular) world velocity w.r.t. the arm joints, (6, 7)."""
        return arm_jacobian(self.model, self.data, self._site_id(site), self.robot.arm_dof)

    def tcp_velocity(self) -> NDArray[np.float64]:
        """Linear (m/s) and angular (rad/s) world velocity of the tcp, shape (6,)."""
        return self.site_jacobian(self.robot.tcp_site) @ self.arm_qvel()

    def body_pose_in_base(self, body: int | str) -> NDArray[np.float64]:
        """Homogeneous pose (4, 4) of a body relative to the robot base body."""
        return self._relative_to_base(
            self.data.xpos[self._body_id(body)], self.data.xmat[self._body_id(body)]
        )

    def site_pose_in_base(self, site: int | str) -> NDArray[np.float64]:
        """Homogeneous pose (4, 4) of a site relative to the robot base body."""
        index = self._site_id(site)
        return self._relative_to_base(self.data.site_xpos[index], self.data.site_xmat[index])

    # --------------------------------------------------------------- dynamics
    def arm_mass_matrix(self) -> NDArray[np.float64]:
        """Joint-space inertia of the arm (fingers locked), shape (7, 7), armature included.

        Built column by column with ``mj_mulM`` (sparse), so its cost does not grow with
        the objects in the scene.
        """
        dofs = self.robot.arm_dof
        unit = np.zeros(self.model.nv)
        column = np.zeros(self.model.nv)
        matrix = np.empty((dofs.size, dofs.size))
        for j, dof in enumerate(dofs):
            unit[:] = 0.0
            unit[dof] = 1.0
            mujoco.mj_mulM(self.model, self.data, column, unit)
            matrix[:, j] = column[dofs]
        return matrix

    def arm_bias(self) -> NDArray[np.float64]:
        """Gravity, Coriolis and centrifugal torques on the arm joints (N m), shape (7,)."""
        return self.data.qfrc_bias[self.robot.arm_dof].copy()

    # --------------------------------------------------------------- stepping
    def forward(self) -> None:
        """Recompute every derived quantity of the current state (``mj_forward``)."""
        mujoco.mj_forward(self.model, self.data)

    def sensor_history(
        self, sensor: int | Sequence[int]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The stored samples of sensors with a history (``nsample`` > 0), oldest first.

        MuJoCo keeps, for such a sensor, a ring of its last ``nsample`` values and the
        simulation times of the states they describe (``data.history`` from
        ``model.sensor_historyadr``: two header entries, then the times, then the values,
        ``sensor_dim`` per sample). Every ``mj_step`` adds one sample (``mj_forward`` none),
        computed in that step from the state before its integration.

        Parameters
        ----------
        sensor : int or sequence of int
            One sensor, or several sampled together (the same ``nsample``: one call reads
            the rows of all, e.g. a body's pose and velocity at every step of a period).

        Returns
        -------
        times : ndarray of shape (nsample,)
            The samples' simulation times (s), increasing.
        values : ndarray
            Copies: of shape (nsample,) for one scalar sensor, else (nsample, total dim),
            the sensors' values side by side in the given order. A test checks the layout
            against per-step readings.

        Raises
        ------
        ValueError
            If a sensor has no history or the sensors' ``nsample`` differ.
        """
        sensors: tuple[int, ...]
        if isinstance(sensor, (int, np.integer)):
            single, sensors = True, (int(sensor),)
        else:
            single, sensors = False, tuple(int(k) for k in sensor)
        cached = self._history_index.get(sensors)
        if cached is None:
            cached = self._history_layout(sensors)
            self._history_index[sensors] = cached
        times_at, values_at = cached
        ring = self.data.history
        times = ring[times_at]
        order = np.argsort(times, kind="stable")
        values = ring[values_at[order]]
        if single and values.shape[1] == 1:
            values = values[:, 0]
        return times[order], values

    def _history_layout(
        self, sensors: tuple[int, ...]
    ) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        """Where ``sensors``' times (n,) and values (n, total dim) lie in ``data.history``."""
        model = self.model
        counts = {int(model.sensor_history[k, 0]) for k in sensors}
        n = counts.pop() if len(counts) == 1 else 0
        if n <= 0 or not sensors:
            found = [int(model.sensor_history[k, 0]) for k in sensors]
            raise ValueError(
                f"sensors {list(sensors)} must have histories of one length (nsample > 0), "
                f"found nsample {found}; give them the same nsample in the model"
            )
        columns = []
        for k in sensors:
            first = int(model.sensor_historyadr[k]) + 2
            dim = int(model.sensor_dim[k])
            columns.append(first + n + np.arange(n * dim).reshape(n, dim))
        first = int(model.sensor_historyadr[sensors[0]]) + 2
        return np.arange(first, first + n), np.hstack(columns)

    def unstable_reason(self) -> str | None:
        """Why the simulation is unstable since the last call, or None when it is fine.

        Unstable means a non-finite state or a new MuJoCo warning of bad
        ``qacc``/``qvel``/``qpos`` (after which MuJoCo silently resets the state) or of a
        bad control (NaN or huge ``ctrl``, which MuJoCo zeroes).
        """
        counts = self._unstable_warning_counts()
        # Lists of four ints compare faster than numpy's element-wise test and any().
        if counts.tolist() != self._warning_list:
            new = [
                warning.name.removeprefix("mjWARN_")
                for warning, now, before in zip(
                    _WARNINGS_UNSTABLE, counts, self._warning_counts, strict=True
                )
                if now > before
            ]
            self._set_warning_counts(counts)
            return "MuJoCo warning " + ", ".join(new)
        qpos, qvel = self.data.qpos, self.data.qvel
        # One sum is non-finite as soon as one entry is (or the state is absurdly large).
        if not math.isfinite(float(qpos @ qpos) + float(qvel @ qvel)):
            return "non-finite state"
        return None

    def reset_warnings(self) -> None:
        """Forget warnings raised so far (called after a reset)."""
        self._set_warning_counts(self._unstable_warning_counts())

    def _set_warning_counts(self, counts: NDArray[np.int32]) -> None:
        self._warning_counts = counts
        self._warning_list = counts.tolist()

    # ---------------------------------------------------------------- helpers
    def _unstable_warning_counts(self) -> NDArray[np.int32]:
        return self.data.warning.number[_WARNING_INDEX]

    def _relative_to_base(
        self, pos: NDArray[np.float64], xmat: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        base = self.robot.base_body
        base_rot = self.data.xmat[base].reshape(3, 3)
        pose = np.eye(4)
        pose[:3, :3] = base_rot.T @ np.asarray(xmat).reshape(3, 3)
        pose[:3, 3] = base_rot.T @ (np.asarray(pos) - self.data.xpos[base])
        return pose

    def _site_id(self, site: int | str) -> int:
        return element_id(self.model, mujoco.mjtObj.mjOBJ_SITE, site)

    def _body_id(self, body: int | str) -> int:
        return element_id(self.model, mujoco.mjtObj.mjOBJ_BODY, body)
