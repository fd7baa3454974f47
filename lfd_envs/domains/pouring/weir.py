r"""The outflow over the pitcher's spout notch: the notch's heights in a pose, the weir law.

Pure Python/``math`` (called once or twice per step of
:meth:`~lfd_envs.domains.pouring.liquid.PouringLiquid.step`). All SI units.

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

with ``b_max = w d sqrt(1 - n_lid,z^2) / M`` (:func:`notch_geometry`).  ``r = 0`` (no roll)
reduces it to the formula above.  Yaw (about world z) and translations leave every height,
hence Q, unchanged.  The free-surface height ``z_s`` is that of
:func:`~lfd_envs.domains.pouring.free_surface.free_surface_height`.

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
[PJ]  The pouring scene, :mod:`lfd_envs.domains.pouring.scene` (the notch's geometry).
"""

from __future__ import annotations

import math

from numpy.typing import ArrayLike

from lfd_envs.domains.pouring import scene
from lfd_envs.domains.pouring.free_surface import A_HALF, H_IN, point_list, rotation_rows

W_NOTCH = scene.SPOUT_WIDTH  #: (m) spout notch width w (lateral) [PJ]
D_NOTCH = scene.SPOUT_DEPTH  #: (m) spout notch depth d (from the spout wall inward) [PJ]
G = 9.81  #: (m/s^2) gravity, MuJoCo's default ``option/gravity`` [MJ]
CD = 0.6  #: sharp-crested rectangular weir discharge coefficient, 0.59-0.61 [KC]

_SERIES_REL = 1.0e-3  # D_r G(x): midpoint series when r < 1e-3 x (error < 1e-15 relative)


def notch_geometry(R: ArrayLike, p: ArrayLike) -> tuple[float, float, float, float]:
    """Heights of the spout notch in the current pose.

    Returns ``(z_lip, M, r, b_max)``: the world height of the notch's lowest point (the
    lip), the vertical extents ``M = max(|u_z|, |v_z|)`` (``= d_eff = d sin(theta)`` for a
    pure tilt) and ``r = min(|u_z|, |v_z|)`` (zero without roll), with ``u = R (w, 0, 0)``
    and ``v = R (0, -d, 0)`` the notch's edge vectors, and the plateau chord
    ``b_max = w d sqrt(R_20^2 + R_21^2) / M`` (the opening's area times the horizontal part
    of its unit normal, divided by M; ``= w`` without roll).
    """
    r = rotation_rows(R)
    pz = point_list(p)[2]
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
    h1 : float
        Head (m) of the free surface above the lip (the notch's lowest point).
    M, r, bmax : float
        The notch's vertical extents (m) and plateau chord (m), :func:`notch_geometry`.
    cd : float, default CD
        Discharge coefficient [KC].
    g : float, default G
        Gravity (m/s^2) [MJ].

    Returns
    -------
    Q : float
        The discharge (m^3/s); 0 when the notch is dry.
    v_out : float
        The jet's outflow speed (m/s).

    Notes
    -----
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
