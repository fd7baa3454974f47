r"""The free surface in the pitcher: the volume of a box below a plane, and its inverse.

Pure Python/``math``: the liquid's hot path
(:meth:`~lfd_envs.domains.pouring.liquid.PouringLiquid.step`) calls :func:`fraction_below`
and :func:`fraction_offset` once or twice per step; numpy only for the vectorised reference
:func:`box_plane_volume_np` and for input conversion. All SI units.

*Container.*  The pitcher's liquid space is exactly the inner box
``[-a, a] x [-a, a] x [0, H]`` of the pitcher frame (origin at the inner bottom centre,
x lateral, y toward the spout, z up); the lid closes ``z = H`` except the spout notch
``|x| <= w/2, a - d <= y <= a`` (in the plane ``z = H``, :mod:`~lfd_envs.domains.pouring.weir`).

*Free surface.*  With ``R`` (world <- pitcher) and ``p`` (pitcher origin in world), the
world height of a pitcher point ``x`` is ``p_z + n . x`` with ``n = R[2, :]`` (world up
seen in the pitcher frame).  The liquid fills ``{x in box : n . x <= z_s - p_z}`` and the
free-surface height ``z_s`` solves ``V_box(n, z_s - p_z) = V`` (:func:`box_plane_volume`,
:func:`box_plane_offset`, :func:`free_surface_height`).

References
----------
[SZ]  Scardovelli, R. & Zaleski, S. (2000), "Analytical relations connecting linear
      interfaces and volume fractions in rectangular grids", J. Comput. Phys. 164,
      228-237 (the piecewise-cubic volume of a box cut by a plane and its inverse).
[PJ]  The pouring scene, :mod:`lfd_envs.domains.pouring.scene` (pitcher geometry).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from lfd_envs.domains.pouring import scene

A_HALF = scene.PITCHER_HALF_WIDTH  #: (m) pitcher inner half-width a [PJ]
H_IN = scene.PITCHER_HEIGHT  #: (m) pitcher inner height H [PJ]
T_WALL = scene.WALL  #: (m) wall thickness t [PJ]
BOX_VOLUME = 4.0 * A_HALF * A_HALF * H_IN  #: (m^3) pitcher inner volume (168.45 units)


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


def _descending(e0: float, e1: float, e2: float) -> tuple[float, float, float]:
    """The three extents sorted in descending order (a >= b >= c)."""
    if e0 < e1:
        e0, e1 = e1, e0
    if e1 < e2:
        e1, e2 = e2, e1
        if e0 < e1:
            e0, e1 = e1, e0
    return e0, e1, e2


def _fraction_low(s: float, a: float, b: float, c: float) -> float:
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


def fraction_below(sp: float, e0: float, e1: float, e2: float) -> float:
    """Fraction of a box below a plane ``sp`` above its lowest vertex along the normal.

    ``e0, e1, e2`` (>= 0, in any order) are the box's extents along the plane's normal,
    ``|n_i| L_i``; ``sp`` is in the same units. The piecewise cubic ``f`` of [SZ] (the
    table above), exact for zero and tiny extents.
    """
    e0, e1, e2 = _descending(e0, e1, e2)
    S = e0 + e1 + e2
    if sp <= 0.0:
        return 0.0
    if sp >= S:
        return 1.0
    # f depends on the ratios only: in units of the largest extent the pieces' products
    # (a b) cannot underflow to zero for tiny extents
    sp, e1, e2, S = sp / e0, e1 / e0, e2 / e0, S / e0
    if sp >= S:  # the division rounded sp up to S (e.g. extents (3, 1e-12, 0))
        return 1.0
    if sp + sp > S:
        return 1.0 - _fraction_low(S - sp, 1.0, e1, e2)
    return _fraction_low(sp, 1.0, e1, e2)


def _offset_low(phi: float, a: float, b: float, c: float) -> float:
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


def fraction_offset(phi: float, e0: float, e1: float, e2: float) -> float:
    """The offset above the lowest vertex below which the fraction ``phi`` of the box lies.

    The inverse of :func:`fraction_below` (``phi`` clipped to [0, 1]; extents as there).
    """
    e0, e1, e2 = _descending(e0, e1, e2)
    S = e0 + e1 + e2
    if phi <= 0.0 or e0 <= 0.0:  # no extent: the whole box lies at its lowest vertex
        return 0.0
    if phi >= 1.0:
        return S
    # solved in units of the largest extent (see fraction_below)
    if phi > 0.5:
        return S - e0 * _offset_low(1.0 - phi, 1.0, e1 / e0, e2 / e0)
    return e0 * _offset_low(phi, 1.0, e1 / e0, e2 / e0)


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
    return vol * fraction_below(float(s) - smin, e0, e1, e2)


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
    return smin + fraction_offset(float(volume) / vol, e0, e1, e2)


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


# ============================================================ the pitcher's free surface
def rotation_rows(R: ArrayLike) -> list[float]:
    """A rotation (3x3, nested rows or flat 9) as its 9 entries row by row, floats."""
    rows: list[float] = np.asarray(R, dtype=np.float64).ravel().tolist()
    return rows


def point_list(v: ArrayLike | None) -> list[float]:
    """A point (3,) as a list of 3 floats; None: the origin."""
    if v is None:
        return [0.0, 0.0, 0.0]
    point: list[float] = np.asarray(v, dtype=np.float64).ravel()[:3].tolist()
    return point


def free_surface_height(volume_m3: float, R, p) -> float:
    """World z of the horizontal free surface of ``volume_m3`` of liquid in the pitcher.

    Solves ``V_box(n, z_s - p_z) = V`` with ``n = R[2, :]`` (:func:`box_plane_offset`);
    the lid makes the container exactly the inner box.  ``R`` world <- pitcher (3x3 or
    flat 9), ``p`` the pitcher-frame origin (inner bottom centre) in world.
    """
    r = rotation_rows(R)
    pz = point_list(p)[2]
    return pz + box_plane_offset(
        (r[6], r[7], r[8]), volume_m3, (2 * A_HALF, 2 * A_HALF, H_IN), (-A_HALF, -A_HALF, 0.0)
    )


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


def lip_tilt(volume_m3: float) -> float:
    r"""Tilt (rad, about the lateral axis only) at which the free surface reaches the lip.

    ``volume_m3`` is the liquid's volume ``V`` (m^3).  Flow starts when the volume below
    the horizontal plane through the lip edge ``(., a, H)`` equals ``V``; in the (y, z)
    section the empty part is a triangle at the lip, hence the closed form

    .. math::
        V_{lip}(\theta) = \begin{cases} 4a^2H - 4a^3\tan\theta & 2a\tan\theta \le H\\
                                        aH^2\cot\theta & \text{otherwise}\end{cases}

    (both ``= 2a^2H`` at ``tan(theta) = H/(2a)``), strictly decreasing from the box volume at
    ``theta = 0`` to 0 at ``pi/2``: the start tilt decreases with the volume.

    Raises
    ------
    ValueError
        Unless ``0 < volume_m3 <`` :data:`BOX_VOLUME`.
    """
    V = volume_m3
    if not (0.0 < V < BOX_VOLUME):
        raise ValueError(
            f"volume_m3 must be in (0, {BOX_VOLUME:.6g}) m^3 (the pitcher's), found {V!r}"
        )
    a, H = A_HALF, H_IN
    if V >= 2.0 * a * a * H:
        return math.atan((4.0 * a * a * H - V) / (4.0 * a**3))
    return math.atan2(a * H * H, V)
