r"""Reduced-order, deterministic liquid model for the pitcher -> mug pouring task.

Pure Python/``math`` in the hot path, numpy only for input conversion:
:meth:`PouringLiquid.step` advances by a step from the pose at its start,
:meth:`PouringLiquid.advance_period` by a control period from the pose and the head at its
middle (the worlds' liquid, once per period).

Model (all SI units; "units" are mug units, see :data:`UNIT_M3`)
-----------------------------------------------------------------
*Container and free surface.*  The liquid fills the pitcher's inner box below a
horizontal plane: :mod:`~lfd_envs.domains.pouring.free_surface` (the volume of a box cut
by a plane and its inverse, the free-surface height).

*Outflow.*  Over the spout notch by the weir law, from the head of the free surface above
the notch's lowest point: :mod:`~lfd_envs.domains.pouring.weir`
(:func:`~lfd_envs.domains.pouring.weir.weir_discharge`).

*Stream.*  A ballistic jet from the pouring edge (the midpoint of the wetted part of the
notch's crest edge ``y = a``, moved out by ``t`` to the outer face of the spout wall, where
the liquid leaves the pitcher); speed ``sqrt(2 g h_mean)`` where
``h_mean`` is the momentum-flux mean head of the opening, along the opening's outward
normal with its upward part removed, plus the edge's rigid-body velocity.  The fraction of
the emitted volume entering the mug is ``clip((R_m - r_land) / margin, 0, 1)`` with
``r_land`` the radial distance of the landing point at brim height.  Transfer is
instantaneous; the mug is capped at its brim volume, the excess is spilled.

References (cited at each constant)
-----------------------------------
[PJ]  The pouring scene, :mod:`lfd_envs.domains.pouring.scene` (mug geometry, units:
      50 units = a full mug, 60 = to the brim, 100 = a full pitcher).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from lfd_envs.domains.pouring import scene
from lfd_envs.domains.pouring.free_surface import (
    A_HALF,
    BOX_VOLUME,
    H_IN,
    T_WALL,
    fraction_below,
    fraction_offset,
    free_surface_height,
    lip_tilt,
    rotation_rows,
    tilt_rotation,
)
from lfd_envs.domains.pouring.weir import CD, D_NOTCH, W_NOTCH, G, notch_geometry, weir_discharge

R_MUG = scene.MUG_RADIUS  #: (m) mug inner radius [PJ]
H_MUG = scene.MUG_HEIGHT  #: (m) mug inner height (floor to brim) [PJ]
V_BRIM = math.pi * R_MUG * R_MUG * H_MUG  #: (m^3) mug volume to the brim [PJ]
UNIT_M3 = V_BRIM / 60.0  #: (m^3) one unit: 60 units fill the mug to the brim [PJ]
#: (m) capture ramp at the mug rim: a jet landing deeper than ``R_MUG - MUG_MARGIN``
#: inside the rim is fully caught, one landing beyond the rim is fully spilled, linear in
#: between.  Design choice: half-thickness of a ~1 cm stream (no literature value).
MUG_MARGIN = 0.005
#: The pouring edge in the pitcher frame (m): the outer top edge of the spout wall.
EDGE_IN_PITCHER = np.array([0.0, A_HALF + T_WALL, H_IN])


# ============================================================================== helpers
def volume_units(volume_m3: float) -> float:
    """m^3 -> units (1 unit = V_brim / 60)."""
    return volume_m3 / UNIT_M3


def units_volume(units: float) -> float:
    """Units -> m^3."""
    return units * UNIT_M3


def flow_start_tilt(fill: float) -> float:
    """Tilt (rad, about the lateral axis only) at which the liquid of a fill reaches the lip.

    Fill ``c`` holds ``V = 100 c`` units; the tilt is
    :func:`~lfd_envs.domains.pouring.free_surface.lip_tilt` of that volume.

    Raises
    ------
    ValueError
        Unless ``0 < V <`` the pitcher's volume.
    """
    return lip_tilt(100.0 * fill * UNIT_M3)


def scripted_tilt(t: float) -> tuple[float, float]:
    """The tilt (rad) and tilt rate (rad/s) at time ``t`` (s) of a scripted pour.

    0 -> 2 rad over 3 s, held 2 s, back to 0 in 1 s, then at rest: the pour of the
    model's tests and of ``scripts/bench_liquid.py``.
    """
    if t < 3.0:
        return 2.0 * t / 3.0, 2.0 / 3.0
    if t < 5.0:
        return 2.0, 0.0
    if t < 6.0:
        return 2.0 * (6.0 - t), -2.0
    return 0.0, 0.0


def edge_pose(
    tilt: float, tilt_rate: float, edge: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The pitcher turning about its pouring edge held at ``edge`` (world, m), spout down.

    Returns its rotation (world <- pitcher, 3 x 3, :func:`tilt_rotation`), its frame's
    origin (3,), the origin's velocity (3,, m/s) and the angular velocity (3,, rad/s), the
    arguments of :meth:`PouringLiquid.step` for a tilt (rad) and a tilt rate (rad/s).
    """
    rotation = tilt_rotation(tilt)
    origin = edge - rotation @ EDGE_IN_PITCHER
    omega = np.array([0.0, -tilt_rate, 0.0])  # d/dt of R_upright Rx(-tilt)
    return rotation, origin, np.cross(omega, origin - edge), omega


# ============================================================================== the model
class PouringLiquid:
    """State and step of the reduced-order liquid (pitcher -> stream -> mug / spill).

    Parameters
    ----------
    mug_center : (x, y) world position of the mug axis (m).
    mug_floor_z : world height of the mug's inner floor (m); the brim is ``+ H_MUG``.
    cd, g : weir coefficient [KC] and gravity [MJ].
    tau : first-order lag of the outflow (s), 0 = off:  ``dq/dt = (Q - q) / tau``
        (integrated exactly over a step: ``q += (1 - exp(-dt/tau)) (Q - q)``).
    margin : capture ramp width at the rim (m), see :data:`MUG_MARGIN`.

    State (units): ``left`` (pitcher), ``in_mug``, ``spilled``; ``left + in_mug + spilled``
    equals the initial volume to rounding at every step.

    Per step (explicit in the pose given to :meth:`step`):

    1. ``V_lip`` = volume below the lip plane; flow only if ``V > V_lip``
       (then ``z_s`` is solved, ``h = z_s - z_lip > 0``).
    2. ``Q`` from :func:`weir_discharge`, optionally lagged to ``q``.
    3. ``dV = min(q dt, V - V_lip)``: the pitcher can never drain below the lip plane,
       lag or large ``dt`` included (anti-windup: ``q = dV/dt`` when clipped).
    4. Jet -> capture fraction ``phi``; mug += phi dV, spilled += dV - phi dV;
       mug overflow above 60 units goes to spilled.
    """

    def __init__(
        self,
        mug_center: Sequence[float] = (0.0, 0.0),
        mug_floor_z: float = 0.0,
        *,
        cd: float = CD,
        g: float = G,
        tau: float = 0.0,
        margin: float = MUG_MARGIN,
    ) -> None:
        if tau < 0.0 or margin <= 0.0 or cd <= 0.0 or g <= 0.0:
            raise ValueError("tau >= 0, margin > 0, cd > 0, g > 0 required")
        self.mug_center = (float(mug_center[0]), float(mug_center[1]))
        self.mug_floor_z = float(mug_floor_z)
        self.brim_z = self.mug_floor_z + H_MUG
        self.cd = float(cd)
        self.g = float(g)
        self.tau = float(tau)
        self.margin = float(margin)
        self.reset(0.0)

    # ------------------------------------------------------------------ state
    def reset(self, initial_units: float, mug_units: float = 0.0) -> None:
        """Pitcher holds ``initial_units``, the mug ``mug_units`` (<= 60), nothing spilled."""
        if initial_units < 0.0 or initial_units * UNIT_M3 > BOX_VOLUME:
            raise ValueError("initial volume must be in [0, pitcher volume = 168.45 units]")
        if not 0.0 <= mug_units <= 60.0:
            raise ValueError("mug_units must be in [0, 60]")
        self._left = float(initial_units)
        self._mug = float(mug_units)
        self._spilled = 0.0
        self.initial = self._left + self._mug
        self._q = 0.0  # lagged outflow, m^3/s
        self._pose: tuple[list[float], list[float]] | None = None  # last (rows, p)
        self.flow_rate = 0.0  # units/s actually emitted during the last step
        self.stream_on = False
        self.head = 0.0  # m, z_s - z_lip (0 when no flow)
        Point = tuple[float, float, float]
        self.jet_origin: Point | None = None  # world (x, y, z) of the pouring edge point
        self.jet_velocity: Point | None = None
        self.landing_point: Point | None = None  # (x, y, brim_z), or the origin if below
        self.landing_time = 0.0
        self.capture = 0.0  # fraction of the last step's outflow that entered the mug

    @property
    def left(self) -> float:
        """Units left in the pitcher."""
        return self._left

    @property
    def in_mug(self) -> float:
        """Units in the mug (<= 60)."""
        return self._mug

    @property
    def spilled(self) -> float:
        """Units spilled (missed the mug or overflowed its brim)."""
        return self._spilled

    # -------------------------------------------------------------- drawing
    @property
    def free_surface_z(self) -> float | None:
        """World height of the pitcher's free surface at the last pose (None before a step)."""
        if self._pose is None:
            return None
        r, p = self._pose
        return free_surface_height(self._left * UNIT_M3, r, p)

    @property
    def lip_point(self) -> tuple[float, float, float] | None:
        """World position of the lip (lowest notch point; edge midpoint without roll)."""
        if self._pose is None:
            return None
        r, p = self._pose
        z1, M, rr, _ = notch_geometry(r, p)
        uz, vz = W_NOTCH * r[6], -D_NOTCH * r[7]
        x = 0.0 if uz == 0.0 else (-0.5 * W_NOTCH if uz > 0.0 else 0.5 * W_NOTCH)
        y = A_HALF if vz >= 0.0 else A_HALF - D_NOTCH
        return (
            p[0] + r[0] * x + r[1] * y + r[2] * H_IN,
            p[1] + r[3] * x + r[4] * y + r[5] * H_IN,
            p[2] + r[6] * x + r[7] * y + r[8] * H_IN,
        )

    def stream_points(self, n: int = 16) -> np.ndarray | None:
        """(n, 3) points of the ballistic stream from the pouring edge to the landing point."""
        if not self.stream_on or self.jet_origin is None or self.jet_velocity is None:
            return None
        o, u, T = self.jet_origin, self.jet_velocity, self.landing_time
        t = np.linspace(0.0, T, n)
        return np.stack(
            [o[0] + u[0] * t, o[1] + u[1] * t, o[2] + u[2] * t - 0.5 * self.g * t * t], axis=1
        )

    # ------------------------------------------------------------------ step
    def step(self, dt: float, R, p, v_lin=None, omega=None) -> float:
        """Advance by ``dt`` (s) with the pitcher's pose and velocity; the units poured.

        ``R`` (world <- pitcher, 3x3 or flat 9), ``p`` (pitcher origin, world), ``v_lin``
        (its velocity) and ``omega`` (angular velocity, world). Returns the units that left
        the pitcher in this step.
        """
        r = R.ravel().tolist() if isinstance(R, np.ndarray) else rotation_rows(R)
        pp = p.tolist() if isinstance(p, np.ndarray) else [float(p[0]), float(p[1]), float(p[2])]
        if v_lin is not None:
            v_lin = v_lin.tolist() if isinstance(v_lin, np.ndarray) else v_lin
        if omega is not None:
            omega = omega.tolist() if isinstance(omega, np.ndarray) else omega
        return self._step(dt, r, pp, v_lin, omega)

    def _flow(
        self,
        volume: float,
        floor: float,
        lip: float,
        box: tuple[float, float, float],
        M: float,
        rr: float,
        r20: float,
        r21: float,
    ) -> tuple[float, float, float]:
        """The head over the lip (m), the outflow (m^3/s) and its speed (m/s) at a volume.

        ``floor`` is the box's lowest point and ``lip`` the notch's (world heights, m),
        ``box`` the box's extents along the vertical; ``M``, ``rr`` the notch's slopes (see
        :func:`~lfd_envs.domains.pouring.weir.weir_discharge`). No flow: (0, 0, 0).
        """
        e0, e1, e2 = box
        head = floor + fraction_offset(volume / BOX_VOLUME, e0, e1, e2) - lip
        if head <= 0.0:
            return 0.0, 0.0, 0.0
        if M <= 0.0:
            return head, 0.0, 0.0
        bmax = W_NOTCH * D_NOTCH * math.sqrt(r20 * r20 + r21 * r21) / M
        Q, vout = weir_discharge(head, M, rr, bmax, self.cd, self.g)
        return head, Q, vout

    def advance_period(
        self,
        duration: float,
        rotation: ArrayLike,
        origin: ArrayLike,
        velocity: ArrayLike | None = None,
        omega: ArrayLike | None = None,
    ) -> float:
        """Advance through a control period of ``duration`` (s) in one step; the units poured.

        One step of :meth:`step` from the pitcher's pose and velocity at the period's
        middle (``rotation`` world <- pitcher (3, 3) or (9,), ``origin``, ``velocity``,
        ``omega`` (3,) as in :meth:`step`), with the head taken at the middle too: the
        volume after half the drain the head at the start gives (the midpoint rule in
        time and in volume, second order; :meth:`step` takes the head at the start).
        The liquid of a world advances so once per period (40 ms at the pouring worlds'
        rates): along the scripted pour, run up to 3x faster, what it pours stays within
        0.1 unit of 1-ms steps of :meth:`step` after every period, closer than 4-ms steps
        (0.04-0.16), where the head at the period's start strays by 0.4-1.8 units
        (``tests/envs/test_liquid.py``).
        """
        r = np.asarray(rotation, dtype=np.float64).reshape(9).tolist()
        pp = np.asarray(origin, dtype=np.float64).reshape(3).tolist()
        vl = None if velocity is None else _vector(velocity, "velocity")
        w = None if omega is None else _vector(omega, "omega")
        return self._step(duration, r, pp, vl, w, midpoint=True)

    def _step(
        self,
        dt: float,
        r: list[float],
        pp: list[float],
        vl: list[float] | None,
        w_: list[float] | None,
        midpoint: bool = False,
    ) -> float:
        """:meth:`step` of a pose and velocities given as lists of floats (rows of R).

        ``midpoint``: the head at the step's middle (:meth:`advance_period`).
        """
        self._pose = (r, pp)
        r20 = r[6]
        r21 = r[7]
        r22 = r[8]
        pz = pp[2]
        a = A_HALF
        H = H_IN
        # box extents along n = (r20, r21, r22) and the lowest value of n.x on the box
        e0 = 2.0 * a * abs(r20)
        e1 = 2.0 * a * abs(r21)
        e2 = H * abs(r22)
        smin = -0.5 * (e0 + e1) + (H * r22 if r22 < 0.0 else 0.0)
        # notch corner heights: z(alpha, beta) = zc0 + alpha uz + beta vz
        uz = W_NOTCH * r20
        vz = -D_NOTCH * r21
        zc0 = pz - 0.5 * W_NOTCH * r20 + a * r21 + H * r22
        z1 = zc0 + (uz if uz < 0.0 else 0.0) + (vz if vz < 0.0 else 0.0)
        V = self._left * UNIT_M3
        avail = V - BOX_VOLUME * fraction_below(z1 - pz - smin, e0, e1, e2)
        Q = 0.0
        vout = 0.0
        h1 = 0.0
        if avail > 0.0:
            au = abs(uz)
            av = abs(vz)
            if au >= av:
                M, rr = au, av
            else:
                M, rr = av, au
            box = (e0, e1, e2)
            floor = pz + smin
            h1, Q, vout = self._flow(V, floor, z1, box, M, rr, r20, r21)
            if midpoint and Q > 0.0:
                # The head at the step's middle: the volume after half the drain.
                drained = V - 0.5 * min(Q * dt, avail)
                middle = self._flow(drained, floor, z1, box, M, rr, r20, r21)
                if middle[1] > 0.0:
                    h1, Q, vout = middle
        self.head = h1
        # optional lag
        if self.tau > 0.0:
            q = self._q + (1.0 - math.exp(-dt / self.tau)) * (Q - self._q)
        else:
            q = Q
        dV = q * dt
        if dV > avail:  # never below the lip plane
            dV = avail if avail > 0.0 else 0.0
            q = dV / dt if dt > 0.0 else 0.0
        self._q = q
        if dV <= 0.0:
            self.flow_rate = 0.0
            self.stream_on = False
            self.capture = 0.0
            return 0.0
        # ---------------------------------------------------------------- jet
        # wetted part of the lower crest edge (beta = 0 spout edge if vz >= 0), midpoint
        if vz >= 0.0:
            ze0 = zc0
            y0 = a + T_WALL  # the stream leaves from the outer pouring edge
        else:
            ze0 = zc0 + vz
            y0 = a - D_NOTCH
        zs_eff = z1 + h1
        lo_a, hi_a = 0.0, 1.0
        if uz > 0.0:
            hi_a = min(1.0, max(0.0, (zs_eff - ze0) / uz))
        elif uz < 0.0:
            lo_a = max(0.0, min(1.0, (zs_eff - ze0) / uz))
        x0 = W_NOTCH * (0.5 * (lo_a + hi_a) - 0.5)
        r00, r01, r02, r10, r11, r12 = r[0], r[1], r[2], r[3], r[4], r[5]
        dx = r00 * x0 + r01 * y0 + r02 * H
        dy = r10 * x0 + r11 * y0 + r12 * H
        dz = r20 * x0 + r21 * y0 + r22 * H
        ox = pp[0] + dx
        oy = pp[1] + dy
        oz = pz + dz
        # direction: lid's outward normal with its upward part removed
        nz = r22 if r22 < 0.0 else 0.0
        nn = math.sqrt(r02 * r02 + r12 * r12 + nz * nz)
        if nn > 1e-12:
            inv = vout / nn
            ux, uy, uzj = r02 * inv, r12 * inv, nz * inv
        else:  # lid horizontal facing up: no outflow possible unless lag; use spout axis
            hn = math.sqrt(r01 * r01 + r11 * r11)
            ux, uy, uzj = (r01 * vout / hn, r11 * vout / hn, 0.0) if hn > 0.0 else (0.0, 0.0, 0.0)
        if vl is not None:
            ux += vl[0]
            uy += vl[1]
            uzj += vl[2]
        if w_ is not None:
            wx, wy, wz = w_[0], w_[1], w_[2]
            ux += wy * dz - wz * dy
            uy += wz * dx - wx * dz
            uzj += wx * dy - wy * dx
        g = self.g
        hb = oz - self.brim_z
        disc = uzj * uzj + 2.0 * g * hb
        if hb >= 0.0 or (uzj > 0.0 and disc >= 0.0):
            t = (uzj + math.sqrt(disc)) / g
        else:  # already below the brim: lands where it is
            t = 0.0
        lx = ox + ux * t
        ly = oy + uy * t
        ddx = lx - self.mug_center[0]
        ddy = ly - self.mug_center[1]
        phi = (R_MUG - math.sqrt(ddx * ddx + ddy * ddy)) / self.margin
        phi = 1.0 if phi >= 1.0 else (phi if phi > 0.0 else 0.0)
        # ------------------------------------------------------------ transfer
        du = dV / UNIT_M3
        if du > self._left:  # rounding of the m^3 <-> units conversion only
            du = self._left
        dm = phi * du
        self._left -= du
        mug = self._mug + dm
        sp = self._spilled + (du - dm)
        if mug > 60.0:
            sp += mug - 60.0
            mug = 60.0
        self._mug = mug
        self._spilled = sp
        self.flow_rate = du / dt
        self.stream_on = True
        self.capture = phi
        self.jet_origin = (ox, oy, oz)
        self.jet_velocity = (ux, uy, uzj)
        self.landing_point = (lx, ly, self.brim_z if t > 0.0 else oz)
        self.landing_time = t
        return du


def _vector(value: ArrayLike, name: str) -> list[float]:
    """``value`` as 3 floats, else a ``ValueError`` naming ``name``."""
    array = np.asarray(value, float)
    if array.shape != (3,):
        raise ValueError(f"{name} must have shape (3,), found {array.shape}")
    return array.tolist()
