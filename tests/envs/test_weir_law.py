"""The simulated flow is the weir law, and the jet leaves at Torricelli's speed.

``PouringLiquid.step`` is held at a pose for a vanishing step and its measured flow rate
and jet speed are compared with the law integrated independently over the notch: a
midpoint quadrature of ``Cd sqrt(2 g eta) dA_h`` over the notch rectangle (``eta`` the
depth below the free surface, ``dA_h`` the area projected on the vertical plane), not the
closed form the simulation uses. A wrong coefficient, a dropped submerged term, a wrong
chord under roll or a jet speed that is not the momentum-flux mean of ``sqrt(2 g eta)``
fails here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from lfd_envs.domains.pouring.free_surface import lip_tilt, tilt_rotation
from lfd_envs.domains.pouring.liquid import UNIT_M3, PouringLiquid
from lfd_envs.domains.pouring.weir import CD, D_NOTCH, W_NOTCH, G, notch_geometry, weir_discharge

N = 600  # quadrature points per side of the notch rectangle


def _held(units: float, beyond_lip: float, roll: float) -> tuple[PouringLiquid, np.ndarray]:
    liquid = PouringLiquid((5.0, 5.0), 0.0)  # a mug far away: the flow is what matters
    liquid.reset(units)
    rotation = tilt_rotation(lip_tilt(units * UNIT_M3) + beyond_lip, 0.0, roll)
    liquid.step(1e-7, rotation, np.zeros(3))
    return liquid, rotation


def _quadrature(head: float, rotation: np.ndarray) -> tuple[float, float]:
    """Discharge (m^3/s) and momentum-flux mean speed (m/s) integrated over the notch."""
    _, M, r, _ = notch_geometry(rotation, np.zeros(3))
    a = (np.arange(N) + 0.5) / N
    heights = a[:, None] * M + a[None, :] * r  # above the lip, over the rectangle
    depth = np.clip(head - heights, 0.0, None)
    horizontal = math.hypot(rotation[2, 0], rotation[2, 1])  # of the notch's unit normal
    area = W_NOTCH * D_NOTCH * horizontal
    flux = np.sqrt(depth).mean()
    discharge = CD * math.sqrt(2 * G) * area * flux
    speed = math.sqrt(2 * G) * depth.mean() / flux  # mean of sqrt(2 g eta), weighted by flow
    return discharge, speed


@pytest.mark.parametrize(
    ("units", "beyond_lip", "roll", "regime"),
    [
        (60.0, 0.05, 0.0, "free weir, held tilt"),
        (60.0, 0.05, 0.3, "free weir, rolled"),
        (100.0, 0.6, 0.0, "submerged notch"),
        (150.0, 0.9, 0.2, "submerged, rolled"),
        (60.0, -0.05, 0.6, "rolled, the surface below the second corner"),
        (120.0, 0.5, 1.0, "rolled, the surface between the third and the top corner"),
    ],
)
def test_the_simulated_flow_and_jet_are_the_weir_law_and_torricelli(
    units: float, beyond_lip: float, roll: float, regime: str
) -> None:
    liquid, rotation = _held(units, beyond_lip, roll)
    head = liquid.head
    _, M, r, _ = notch_geometry(rotation, np.zeros(3))
    assert head > 0 and (head > M + r) == regime.startswith("submerged")
    if "second corner" in regime:  # one corner wet: the chord still grows at the surface
        assert head < r
    if "third" in regime:  # the chord shrinks toward the top corner
        assert M < head < M + r
    discharge, speed = _quadrature(head, rotation)
    assert liquid.flow_rate * UNIT_M3 == pytest.approx(discharge, rel=2e-3)
    assert np.linalg.norm(liquid.jet_velocity) == pytest.approx(speed, rel=2e-3)


def test_the_closed_forms_of_the_limits() -> None:
    """A free weir of a held tilt passes ``Cd (2/3) w sqrt(2g) h^1.5`` at ``(3/4) sqrt(2 g h)``."""
    liquid, rotation = _held(60.0, 0.05, 0.0)
    h = liquid.head
    _, M, r, _ = notch_geometry(rotation, np.zeros(3))
    assert r == 0.0 and h < M
    width = W_NOTCH * D_NOTCH * math.hypot(rotation[2, 0], rotation[2, 1]) / M
    expected = CD * (2 / 3) * width * math.sqrt(2 * G) * h**1.5
    assert liquid.flow_rate * UNIT_M3 == pytest.approx(expected, rel=1e-12)
    assert np.linalg.norm(liquid.jet_velocity) == pytest.approx(0.75 * math.sqrt(2 * G * h))
    # Deeply submerged, the jet tends to Torricelli's speed at the notch's centre, and the
    # discharge to the orifice's Cd A sqrt(2 g h_centre), with errors of order (M / h)^2.
    M, area = 0.04, 0.04 * 0.05
    for ratio in (5.0, 20.0):
        head = ratio * M
        q, v = weir_discharge(head, M, 0.0, area / M)
        centre = math.sqrt(2 * G * (head - M / 2))
        assert v == pytest.approx(centre, rel=1 / ratio**2)
        assert q == pytest.approx(CD * area * centre, rel=1 / ratio**2)


def test_the_notch_geometry_is_that_of_its_corners() -> None:
    """The lip, the extents and the chord from the notch's four corners in world space.

    The notch is ``|x| <= w/2, a - d <= y <= a`` in the lid plane ``z = H`` of the pitcher
    frame; its corners' world heights, sorted ``z1 <= z2 <= z3 <= z4``, give the lip
    ``z1``, ``r = z2 - z1`` and ``M = z3 - z1``, and the chord of the plateau is the area
    ``w d`` times the horizontal part of the lid's unit normal, over ``M``. Random
    rotations tilt the spout edge above or below the inner edge, roll either way: a
    sign slip in one edge's contribution or extents taken in the wrong order fail.
    """
    from scipy.spatial.transform import Rotation

    from lfd_envs.domains.pouring.free_surface import A_HALF, H_IN

    corners = np.array(
        [[x, y, H_IN] for x in (-W_NOTCH / 2, W_NOTCH / 2) for y in (A_HALF - D_NOTCH, A_HALF)]
    )
    rng = np.random.default_rng(11)
    for rotation in Rotation.random(200, random_state=12).as_matrix():
        origin = rng.normal(size=3)
        heights = np.sort(origin[2] + corners @ rotation[2])
        z1, M, r, bmax = notch_geometry(rotation, origin)
        assert z1 == pytest.approx(heights[0], abs=1e-14)
        assert r == pytest.approx(heights[1] - heights[0], abs=1e-14)
        assert M == pytest.approx(heights[2] - heights[0], abs=1e-14)
        horizontal = math.sqrt(max(1.0 - rotation[2, 2] ** 2, 0.0))
        assert bmax == pytest.approx(W_NOTCH * D_NOTCH * horizontal / M, rel=1e-9)
    # Upright, the lid is level: no vertical extent, no chord, the lip at the lid's height.
    z1, M, r, bmax = notch_geometry(tilt_rotation(0.0), np.array([0.0, 0.0, 0.2]))
    assert (M, r, bmax) == (0.0, 0.0, 0.0) and z1 == pytest.approx(0.2 + H_IN, abs=1e-15)


def test_a_head_equal_to_the_notch_depth_is_the_free_weir() -> None:
    """``h = M`` without roll: the surface just reaches the notch's top edge.

    The strip law integrated over ``[0, h]`` gives ``Q = Cd (2/3) b sqrt(2 g) h^1.5`` and the
    momentum-flux mean speed ``(3/4) sqrt(2 g h)``; the submerged term vanishes at exactly
    zero, where a division by the roll ``r = 0`` would fail.
    """
    M, b = 0.03, 0.05
    q, v = weir_discharge(M, M, 0.0, b)
    assert q == pytest.approx(CD * (2 / 3) * b * math.sqrt(2 * G) * M**1.5, rel=1e-12)
    assert v == pytest.approx(0.75 * math.sqrt(2 * G * M), rel=1e-12)


def test_a_vanishing_head_passes_nothing() -> None:
    """``Q`` and ``v_out`` tend to 0 with the head: a head of 1e-300 m, whose integral
    underflows to zero, gives exactly no flow and no speed (not the 0 / 0 of the mean head).
    """
    for r in (0.0, 0.01):
        assert weir_discharge(1e-300, 0.04, r, 0.05) == (0.0, 0.0)
