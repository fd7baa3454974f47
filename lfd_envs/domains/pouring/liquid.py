r"""Reduced-order, deterministic liquid model for the pitcher -> mug pouring task.

Pure Python/``math`` in the hot path (one :meth:`PouringLiquid.step` per physics step),
numpy only for the vectorised reference of the volume formula and for input conversion.

Model (all SI units; "units" are mug units, see :data:`UNIT_M3`)
-----------------------------------------------------------------
*Container.*  The pitcher's liquid space is exactly the inner box
``[-a, a] x [-a, a] x [0, H]`` of the pitcher frame (origin at the inner bottom centre,
x lateral, y toward the spout, z up); the lid closes ``z = H`` except the spout notch
``|x| <= w/2, a - d <= y <= a`` (in the plane ``z = H``).

*Free surface.*  With ``R`` (world <- pitcher) and ``p`` (pitcher origin in world), the
world height of a pitcher point ``x`` is ``p_z + n . x`` with ``n = R[2, :]`` (world up
seen in the pitcher frame).  The liquid fills ``{x in box : n . x <= z_s - p_z}`` and the
free-surface height ``z_s`` solves ``V_box(n, z_s - p_z) = V`` (:func:`box_plane_volume`,
:func:`box_plane_offset`).

*Outflow (weir law).*  A horizontal strip of an opening at depth ``eta`` below the free
surface passes ``dQ = Cd sqrt(2 g eta) b(z) dz`` (Torricelli on the strip's projection on
the vertical plane normal to the horizontal outflow direction; ``b(z)`` is the horizontal
chord of the opening at height ``z``).  For the notch rectangle tilted about its width axis
``b = w`` on ``[z_lip, z_lip + d_eff]`` with ``d_eff = d |sin(theta)|`` and

    Q = Cd (2/3) w sqrt(2 g) [h^{3/2} - (h - d_eff)_+^{3/2}],   h = z_s - z_lip.

For any orientation (roll included) the chord ``b(z)`` of the rectangle is a trapezoid with
the corner heights ``z1 <= z2 <= z3 <= z4`` as breakpoints; writing it as a sum of ramps
gives the exact closed form (:func:`weir_discharge`)

    Q = Cd sqrt(2 g) (4/15) b_max [D_r G(h1) - D_r G(h1 - M)],  G(x) = x_+^{5/2},
    D_r G(x) = (G(x) - G(x - r)) / r,   r = z2 - z1, M = z3 - z1, h1 = z_s - z1,

with ``b_max = w d sqrt(1 - n_lid,z^2) / M``.  ``r = 0`` (no roll) reduces it to the formula
above.  Yaw (about world z) and translations leave every height, hence Q, unchanged.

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
[MJ]  MuJoCo XML reference, ``option/gravity`` default ``"0 0 -9.81"``,
      https://mujoco.readthedocs.io/en/stable/XMLreference.html#option (the project's
      models do not override it).
[KC]  Kindsvater, C.E. & Carter, R.W. (1957), "Discharge characteristics of rectangular
      thin-plate weirs", J. Hydraulics Div. ASCE 83(HY6), paper 1453: effective
      coefficient Ce = 0.602 + 0.075 h/P (full width) down to ~0.59 for contracted
      notches with b/B ~ 0.6.  Same law and range in the USBR Water Measurement Manual
      (3rd ed., 2001), ch. 7, and ISO 1438 (thin-plate weirs).
[SZ]  Scardovelli, R. & Zaleski, S. (2000), "Analytical relations connecting linear
      interfaces and volume fractions in rectangular grids", J. Comput. Phys. 164,
      228-237 (the piecewise-cubic volume of a box cut by a plane and its inverse).
[PJ]  The pouring scene, :mod:`lfd_envs.domains.pouring.scene` (pitcher, notch, mug geometry,
      units: 50 units = a full mug, 60 = to the brim, 100 = a full pitcher).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import numpy as np

from lfd_envs.domains.pouring import scene

__all__ = [
    "A_HALF",
    "H_IN",
    "T_WALL",
    "W_NOTCH",
    "D_NOTCH",
    "R_MUG",
    "H_MUG",
    "V_BRIM",
    "UNIT_M3",
    "G",
    "CD",
    "MUG_MARGIN",
    "BOX_VOLUME",
    "box_plane_volume",
    "box_plane_offset",
    "box_plane_volume_np",
    "free_surface_height",
    "notch_geometry",
    "weir_discharge",
    "volume_units",
    "units_volume",
    "flow_start_tilt",
    "tilt_rotation",
    "PouringLiquid",
]

# --------------------------------------------------------------------------- constants
A_HALF = scene.PITCHER_HALF_WIDTH  #: (m) pitcher inner half-width a [PJ]
H_IN = scene.PITCHER_HEIGHT  #: (m) pitcher inner height H [PJ]
T_WALL = scene.WALL  #: (m) wall thickness t [PJ]
W_NOTCH = scene.SPOUT_WIDTH  #: (m) spout notch width w (lateral) [PJ]
D_NOTCH = scene.SPOUT_DEPTH  #: (m) spout notch depth d (from the spout wall inward) [PJ]
R_MUG = scene.MUG_RADIUS  #: (m) mug inner radius [PJ]
H_MUG = scene.MUG_HEIGHT  #: (m) mug inner height (floor to brim) [PJ]
V_BRIM = math.pi * R_MUG * R_MUG * H_MUG  #: (m^3) mug volume to the brim [PJ]
UNIT_M3 = V_BRIM / 60.0  #: (m^3) one unit: 60 units fill the mug to the brim [PJ]
BOX_VOLUME = 4.0 * A_HALF * A_HALF * H_IN  #: (m^3) pitcher inner volume (168.45 units)
G = 9.81  #: (m/s^2) gravity, MuJoCo's default ``option/gravity`` [MJ]
CD = 0.6  #: sharp-crested rectangular weir discharge coefficient, 0.59-0.61 [KC]
#: (m) capture ramp at the mug rim: a jet landing deeper than ``R_MUG - MUG_MARGIN``
#: inside the rim is fully caught, one landing beyond the rim is fully spilled, linear in
#: between.  Design choice: half-thickness of a ~1 cm stream (no literature value).
MUG_MARGIN = 0.005

_SERIES_REL = 1.0e-3  # D_r G(x): midpoint series when r < 1e-3 x (error < 1e-15 relative)


# ======================================================================= box cut by plane
# Normalised problem: fraction f(s) = P(a U1 + b U2 + c U3 <= s), U_i ~ U[0, 1], with
# a >= b >= c >= 0 the box's extents along the normal (a_i = |n_i| L_i) and s measured
# from the box's lowest vertex.  f is the C^1 piecewise cubic of [SZ]; each piece is
# written in a form that never divides by a vanishing extent, so zero and tiny normal
# components are exact (no perturbation).  f(S - s) = 1 - f(s), S = a + b + c, so only
# s <= S/2 is evaluated:
#   0 <= s <= c      : f = s^3 / (6abc)
#   c <= s <= b      : f = (3 s (s - c) + c^2) / (6ab)
#   b <= s <= b + c  : f = (3 s (s - c) + c^2 - (s-b)^3/c - (s-a)_+^3/c) / (6ab)
#   b + c <= s <= a  : f = (2 s - b - c) / (2a)
# (the (s-a)_+ term only appears when a < b + c, then s - a <= c/2).


def _frac_low(s: float, a: float, b: float, c: float) -> float:
    """f(s) for 0 < s <= S/2 (see the table above); a >= b >= c >= 0, a > 0."""
    if s <= b:
        if s <= c:  # here c >= s > 0
            return (s / a) * (s / b) * (s / c) / 6.0
        return (3.0 * s * (s - c) + c * c) / (6.0 * a * b)
    bc = b + c
    if s <= bc:  # here 0 < s - b <= c, so c > 0
        u = s - b
        t = 3.0 * s * (s - c) + c * c - u * u * (u / c)
        if s > a:
            v = s - a
            t -= v * v * (v / c)
        return t / (6.0 * a * b)
    return (2.0 * s - bc) / (2.0 * a)


def _frac(sp: float, e0: float, e1: float, e2: float) -> float:
    """Fraction of the box below the plane, ``sp`` from the lowest vertex, extents e_i >= 0."""
    # sort descending: a >= b >= c
    if e0 < e1:
        e0, e1 = e1, e0
    if e1 < e2:
        e1, e2 = e2, e1
        if e0 < e1:
            e0, e1 = e1, e0
    S = e0 + e1 + e2
    if sp <= 0.0:
        return 0.0
    if sp >= S:
        return 1.0
    if sp + sp > S:
        return 1.0 - _frac_low(S - sp, e0, e1, e2)
    return _frac_low(sp, e0, e1, e2)


def _inv_low(phi: float, a: float, b: float, c: float) -> float:
    """S in [0, S/2] with f(s) = phi, 0 <= phi <= 1/2 (exact on the analytic pieces)."""
    if phi <= 0.0:
        return 0.0
    if b > 0.0:
        ab6 = 6.0 * a * b
        fb = (3.0 * b * (b - c) + c * c) / ab6
        if phi <= fb:
            if phi * ab6 <= c * c:  # phi <= f(c) = c^2 / (6ab): s^3 = 6abc phi
                return (phi * ab6 * c) ** (1.0 / 3.0)  # math.cbrt needs Python 3.11
            # 3 s^2 - 3 c s + c^2 - 6ab phi = 0, larger root
            return (3.0 * c + math.sqrt(max(12.0 * ab6 * phi - 3.0 * c * c, 0.0))) / 6.0
    bc = b + c
    S = a + bc
    if bc + bc <= S:  # b + c <= a: linear middle piece exists
        if c <= 0.0 or phi * 2.0 * a >= bc:  # phi >= f(b + c) = (b + c) / (2a)
            return a * phi + 0.5 * bc
        hi = bc
    else:
        hi = 0.5 * S
    # cubic piece on [b, hi] (c > 0 here): safeguarded Newton on the exact formula.
    lo = b
    target = phi * 6.0 * a * b
    f_lo = 3.0 * b * (b - c) + c * c
    u = hi - b
    f_hi = 3.0 * hi * (hi - c) + c * c - u * u * (u / c)
    if hi > a:
        v = hi - a
        f_hi -= v * v * (v / c)
    s = lo + (hi - lo) * (target - f_lo) / (f_hi - f_lo) if f_hi > f_lo else 0.5 * (lo + hi)
    tol = 1e-14 * a
    for _ in range(60):
        u = s - b
        g = 3.0 * s * (s - c) + c * c - u * u * (u / c) - target
        dg = 6.0 * s - 3.0 * c - 3.0 * u * (u / c)
        if s > a:
            v = s - a
            g -= v * v * (v / c)
            dg -= 3.0 * v * (v / c)
        if g > 0.0:
            hi = s
        elif g < 0.0:
            lo = s
        else:
            return s
        step = g / dg if dg > 0.0 else 2.0 * (hi - lo)
        if abs(step) <= tol:
            # f' <= 1/a (density of a sum containing U[0, a]): |ds| <= 1e-14 a bounds the
            # fraction error by 1e-14 (Newton's last step overestimates the error)
            return s - step
        s_new = s - step
        if s_new <= lo or s_new >= hi:
            s_new = 0.5 * (lo + hi)
        s = s_new
        if hi - lo <= tol:
            return s
    return s


def _inv(phi: float, e0: float, e1: float, e2: float) -> float:
    """Offset from the lowest vertex giving the fraction phi (clipped to [0, 1])."""
    if e0 < e1:
        e0, e1 = e1, e0
    if e1 < e2:
        e1, e2 = e2, e1
        if e0 < e1:
            e0, e1 = e1, e0
    S = e0 + e1 + e2
    if phi <= 0.0:
        return 0.0
    if phi >= 1.0:
        return S
    if phi > 0.5:
        return S - _inv_low(1.0 - phi, e0, e1, e2)
    return _inv_low(phi, e0, e1, e2)


def _box_setup(n: Sequence[float], lengths: Sequence[float], lo: Sequence[float]):
    n0, n1, n2 = (float(v) for v in n)
    L0, L1, L2 = (float(v) for v in lengths)
    if not (L0 > 0.0 and L1 > 0.0 and L2 > 0.0):
        raise ValueError("box lengths must be positive")
    if n0 == 0.0 and n1 == 0.0 and n2 == 0.0:
        raise ValueError("normal must be non-zero")
    l0, l1, l2 = (float(v) for v in lo)
    # lowest value of n.x over the box
    smin = (
        (n0 * l0 + min(n0 * L0, 0.0))
        + (n1 * l1 + min(n1 * L1, 0.0))
        + (n2 * l2 + min(n2 * L2, 0.0))
    )
    return abs(n0) * L0, abs(n1) * L1, abs(n2) * L2, smin, L0 * L1 * L2


def box_plane_volume(
    n: Sequence[float],
    s: float,
    lengths: Sequence[float],
    lo: Sequence[float] = (0.0, 0.0, 0.0),
) -> float:
    r"""Volume of ``{x in box : n . x <= s}``, box ``lo + [0, L0] x [0, L1] x [0, L2]``.

    Parameters
    ----------
    n : (3,) floats
        Plane normal (any non-zero vector; the result is invariant to ``(n, s) -> (k n, k s)``,
        ``k > 0``).  Zero or tiny components are handled exactly.
    s : float
        Plane offset.
    lengths, lo : (3,) floats
        Box edge lengths and lowest corner.

    Returns
    -------
    float
        ``V = L0 L1 L2 f(s - s_min)`` with ``s_min = min_box n . x`` and ``f`` the
        piecewise cubic [SZ] of the extents ``a_i = |n_i| L_i`` (sorted ``a >= b >= c``):

        .. math::
            f(\sigma) = \frac{1}{6abc}\sum_{v\in\{0,1\}^3} (-1)^{|v|}
                        (\sigma - v\cdot(a,b,c))_+^3,

        evaluated piecewise (module table) so that no piece divides by a vanishing
        extent, with ``f(S - \sigma) = 1 - f(\sigma)``.
    """
    e0, e1, e2, smin, vol = _box_setup(n, lengths, lo)
    return vol * _frac(float(s) - smin, e0, e1, e2)


def box_plane_offset(
    n: Sequence[float],
    volume: float,
    lengths: Sequence[float],
    lo: Sequence[float] = (0.0, 0.0, 0.0),
) -> float:
    r"""Inverse of :func:`box_plane_volume` in ``s`` (volume clipped to [0, box]).

    ``f`` is strictly increasing on ``[0, S]``; the piece holding the requested fraction is
    found from the breakpoint values ``f(c) = c^2/(6ab)``, ``f(b) = (3b^2 - 3bc + c^2)/(6ab)``,
    ``f(b + c) = (b + c)/(2a)``, then solved in closed form (cube root, quadratic, linear) or,
    on the cubic piece ``[b, min(b + c, S/2)]``, by Newton's method safeguarded by bisection
    on the exact formula.  Returns the smallest such ``s`` (unique for 0 < V < box).
    """
    e0, e1, e2, smin, vol = _box_setup(n, lengths, lo)
    return smin + _inv(float(volume) / vol, e0, e1, e2)


def box_plane_volume_np(n, s, lengths, lo=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Vectorised numpy reference of :func:`box_plane_volume`.

    ``n`` shape (..., 3), ``s`` broadcastable to ``n.shape[:-1]``.  Same piecewise formula,
    written with masked array operations (used by the tests and for batch analysis).
    """
    n = np.asarray(n, dtype=np.float64)
    s = np.asarray(s, dtype=np.float64)
    L = np.asarray(lengths, dtype=np.float64)
    lo = np.asarray(lo, dtype=np.float64)
    smin = np.sum(n * lo + np.minimum(n * L, 0.0), axis=-1)
    e = np.sort(np.abs(n) * L, axis=-1)[..., ::-1]
    a, b, c = e[..., 0], e[..., 1], e[..., 2]
    S = a + b + c
    sp = np.broadcast_to(s - smin, a.shape).astype(np.float64)
    upper = sp + sp > S
    x = np.where(upper, S - sp, sp)
    x = np.clip(x, 0.0, None)
    with np.errstate(divide="ignore", invalid="ignore"):
        p1 = (x / a) * (x / b) * (x / c) / 6.0
        p2 = (3.0 * x * (x - c) + c * c) / (6.0 * a * b)
        u = x - b
        vv = np.clip(x - a, 0.0, None)
        p3 = (3.0 * x * (x - c) + c * c - u * u * (u / c) - vv * vv * (vv / c)) / (6.0 * a * b)
        p4 = (2.0 * x - b - c) / (2.0 * a)
    f = np.select(
        [x <= 0.0, x <= c, x <= b, x <= b + c],
        [np.zeros_like(x), p1, p2, p3],
        default=p4,
    )
    f = np.where(upper, 1.0 - f, f)
    f = np.where(sp <= 0.0, 0.0, np.where(sp >= S, 1.0, f))
    return f * float(np.prod(L))


# ============================================================ pitcher-specific geometry
def _rows(R) -> list[float]:
    if isinstance(R, np.ndarray):
        return R.ravel().tolist()
    if len(R) == 9:
        return [float(v) for v in R]
    return [float(v) for row in R for v in row]


def _vec3(v) -> list[float]:
    if v is None:
        return [0.0, 0.0, 0.0]
    if isinstance(v, np.ndarray):
        return v.ravel().tolist()
    return [float(v[0]), float(v[1]), float(v[2])]


def free_surface_height(volume_m3: float, R, p) -> float:
    """World z of the horizontal free surface of ``volume_m3`` of liquid in the pitcher.

    Solves ``V_box(n, z_s - p_z) = V`` with ``n = R[2, :]`` (:func:`box_plane_offset`);
    the lid makes the container exactly the inner box.  ``R`` world <- pitcher (3x3 or
    flat 9), ``p`` the pitcher-frame origin (inner bottom centre) in world.
    """
    r = _rows(R)
    pz = _vec3(p)[2]
    return pz + box_plane_offset(
        (r[6], r[7], r[8]), volume_m3, (2 * A_HALF, 2 * A_HALF, H_IN), (-A_HALF, -A_HALF, 0.0)
    )


def notch_geometry(R, p) -> tuple[float, float, float, float]:
    """Heights of the spout notch in the current pose.

    Returns ``(z_lip, M, r, b_max)``: the world height of the notch's lowest point (the
    lip), the vertical extents ``M = max(|u_z|, |v_z|)`` (``= d_eff = d sin(theta)`` for a
    pure tilt) and ``r = min(|u_z|, |v_z|)`` (zero without roll), with ``u = R (w, 0, 0)``
    and ``v = R (0, -d, 0)`` the notch's edge vectors, and the plateau chord
    ``b_max = w d sqrt(R_20^2 + R_21^2) / M`` (the opening's area times the horizontal part
    of its unit normal, divided by M; ``= w`` without roll).
    """
    r = _rows(R)
    pz = _vec3(p)[2]
    r20, r21, r22 = r[6], r[7], r[8]
    uz = W_NOTCH * r20
    vz = -D_NOTCH * r21
    zc0 = pz - 0.5 * W_NOTCH * r20 + A_HALF * r21 + H_IN * r22
    z1 = zc0 + min(uz, 0.0) + min(vz, 0.0)
    au, av = abs(uz), abs(vz)
    M, rr = (au, av) if au >= av else (av, au)
    bmax = W_NOTCH * D_NOTCH * math.sqrt(r20 * r20 + r21 * r21) / M if M > 0.0 else 0.0
    return z1, M, rr, bmax


def _dg25(x: float, r: float) -> float:
    """D_r G(x) = (x_+^{5/2} - (x - r)_+^{5/2}) / r, robust for r -> 0 (limit 2.5 x^{3/2})."""
    if x <= 0.0:
        return 0.0
    y = x - r
    if y <= 0.0:
        return x * x * math.sqrt(x) / r
    if r <= _SERIES_REL * x:
        # mean of G' over [x - r, x]: G'(m) + r^2 G'''(m) / 24 + O(r^4), m = x - r/2
        m = x - 0.5 * r
        sm = math.sqrt(m)
        return 2.5 * m * sm + 0.078125 * r * r / sm
    return (x * x * math.sqrt(x) - y * y * math.sqrt(y)) / r


def _dg3(x: float, r: float) -> float:
    """D_r of x_+^3 (exact polynomial forms)."""
    if x <= 0.0:
        return 0.0
    if x <= r:
        return x * x * (x / r)
    return 3.0 * x * (x - r) + r * r


def weir_discharge(
    h1: float, M: float, r: float, bmax: float, cd: float = CD, g: float = G
) -> tuple[float, float]:
    r"""Weir discharge through the notch and the jet's outflow speed.

    Parameters
    ----------
    h1 : head of the free surface above the lip (lowest notch point), m.
    M, r, bmax : from :func:`notch_geometry`.

    Returns
    -------
    (Q, v_out) : m^3/s and m/s.

        .. math::
            I = \int b(z)\sqrt{\eta}\,dz
              = \tfrac{4}{15} b_{max}[D_rG_{5/2}(h_1) - D_rG_{5/2}(h_1 - M)],
            \quad Q = C_d\sqrt{2g}\, I,

            J = \int b(z)\,\eta\,dz = \tfrac{1}{6} b_{max}[D_rG_3(h_1) - D_rG_3(h_1 - M)],
            \quad v_{out} = \sqrt{2g}\,J/I = \sqrt{2 g h_{mean}},

        i.e. ``v_out`` is the momentum-flux mean of the Torricelli speed over the wetted
        opening (``h_mean = 9/16 h`` for a free weir, the depth of the centre for a deeply
        submerged orifice).  For ``r = 0``: ``Q = Cd (2/3) b_max sqrt(2g) [h^1.5 - (h-M)_+^1.5]``.
    """
    if h1 <= 0.0 or M <= 0.0:
        return 0.0, 0.0
    i = _dg25(h1, r) - _dg25(h1 - M, r)
    if i <= 0.0:
        return 0.0, 0.0
    j = _dg3(h1, r) - _dg3(h1 - M, r)
    s2g = math.sqrt(2.0 * g)
    return cd * s2g * (4.0 / 15.0) * bmax * i, s2g * (0.625 * j / i)  # (1/6)/(4/15) = 5/8


# ============================================================================== helpers
def volume_units(volume_m3: float) -> float:
    """m^3 -> units (1 unit = V_brim / 60)."""
    return volume_m3 / UNIT_M3


def units_volume(units: float) -> float:
    """Units -> m^3."""
    return units * UNIT_M3


def tilt_rotation(tilt: float, yaw: float = 0.0, roll: float = 0.0) -> np.ndarray:
    """Pitcher rotation (world <- pitcher) for a tilt about its lateral axis (spout down).

    ``R = Rz(yaw) R_upright Rx(-tilt) Ry(roll)`` with ``R_upright`` the project's upright
    pitcher (lateral = +y, spout = -x world), so ``yaw = roll = 0`` gives the project's
    ``Ry(-tilt) R_upright`` [PJ]; ``roll`` turns about the pitcher's spout axis.
    """
    c, s = math.cos(tilt), math.sin(tilt)
    rx = np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])  # Rx(-tilt)
    cr, sr = math.cos(roll), math.sin(roll)
    ry = np.array([[cr, 0.0, sr], [0.0, 1.0, 0.0], [-sr, 0.0, cr]])
    cy, sy = math.cos(yaw), math.sin(yaw)
    rz = np.array([[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]])
    upright = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return rz @ upright @ rx @ ry


def flow_start_tilt(fill: float) -> float:
    r"""Tilt (rad, about the lateral axis only) at which the free surface reaches the lip.

    Fill ``c`` holds ``V = 100 c`` units.  Flow starts when the volume below the horizontal
    plane through the lip edge ``(., a, H)`` equals ``V``; in the (y, z) section the empty
    part is a triangle at the lip, hence the closed form

    .. math::
        V_{lip}(\theta) = \begin{cases} 4a^2H - 4a^3\tan\theta & 2a\tan\theta \le H\\
                                        aH^2\cot\theta & \text{otherwise}\end{cases}

    (both ``= 2a^2H`` at ``tan(theta) = H/(2a)``), strictly decreasing from the box volume at
    ``theta = 0`` to 0 at ``pi/2``: the start tilt decreases with the fill.
    """
    V = 100.0 * fill * UNIT_M3
    if not (0.0 < V < BOX_VOLUME):
        raise ValueError("fill must give 0 < V < pitcher volume")
    a, H = A_HALF, H_IN
    if V >= 2.0 * a * a * H:
        return math.atan((4.0 * a * a * H - V) / (4.0 * a**3))
    return math.atan2(a * H * H, V)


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
        self._s2g = math.sqrt(2.0 * self.g)
        self._k = self.cd * self._s2g * (4.0 / 15.0)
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
        r = R.ravel().tolist() if isinstance(R, np.ndarray) else _rows(R)
        pp = p.tolist() if isinstance(p, np.ndarray) else [float(p[0]), float(p[1]), float(p[2])]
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
        avail = V - BOX_VOLUME * _frac(z1 - pz - smin, e0, e1, e2)
        Q = 0.0
        vout = 0.0
        h1 = 0.0
        if avail > 0.0:
            zs = pz + smin + _inv(V / BOX_VOLUME, e0, e1, e2)
            h1 = zs - z1
            if h1 > 0.0:
                au = abs(uz)
                av = abs(vz)
                if au >= av:
                    M, rr = au, av
                else:
                    M, rr = av, au
                if M > 0.0:
                    i = _dg25(h1, rr) - _dg25(h1 - M, rr)
                    if i > 0.0:
                        bmax = W_NOTCH * D_NOTCH * math.sqrt(r20 * r20 + r21 * r21) / M
                        Q = self._k * bmax * i
                        j = _dg3(h1, rr) - _dg3(h1 - M, rr)
                        vout = self._s2g * (0.625 * j / i)
            else:
                h1 = 0.0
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
        if v_lin is not None:
            vl = v_lin.tolist() if isinstance(v_lin, np.ndarray) else v_lin
            ux += vl[0]
            uy += vl[1]
            uzj += vl[2]
        if omega is not None:
            w_ = omega.tolist() if isinstance(omega, np.ndarray) else omega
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


# ============================================================================ benchmark
def _benchmark(dt: float = 0.002, duration: float = 7.0, repeats: int = 7) -> dict:
    """Microseconds per :meth:`PouringLiquid.step` in a scripted pour (best of ``repeats``).

    Numpy poses and velocities, as from MuJoCo.
    """
    pivot = np.array([0.05, 0.0, 0.3 + H_MUG + 0.03])
    pivot_in_pitcher = np.array([0.0, A_HALF + T_WALL, H_IN])
    poses = []
    for k in range(int(round(duration / dt))):
        t = k * dt
        if t < 3.0:
            th, thd = 2.0 * t / 3.0, 2.0 / 3.0
        elif t < 5.0:
            th, thd = 2.0, 0.0
        elif t < 6.0:
            th, thd = 2.0 * (6.0 - t), -2.0
        else:
            th, thd = 0.0, 0.0
        R = tilt_rotation(th)
        p = pivot - R @ pivot_in_pitcher
        w = np.array([0.0, -thd, 0.0])
        poses.append((R, p, np.cross(w, p - pivot), w))
    liq = PouringLiquid((0.0, 0.0), 0.3)
    best = float("inf")
    for _ in range(repeats):
        liq.reset(100.0)
        t0 = time.perf_counter()
        for R, p, v, w in poses:
            liq.step(dt, R, p, v, w)
        best = min(best, time.perf_counter() - t0)
    return {
        "steps": len(poses),
        "us_per_step": 1e6 * best / len(poses),
        "episode_ms": 1e3 * best,
        "in_mug": liq.in_mug,
        "spilled": liq.spilled,
        "left": liq.left,
    }


if __name__ == "__main__":
    for dt in (0.002, 0.004):
        print(f"dt={dt}:", _benchmark(dt))
