"""Tests of the liquid model (free_surface.py, weir.py, liquid.py): independent references
(polygon clipping + exact quadrature, Monte Carlo, the classical vertex formula, numerical
integration of the weir law, a rigorous drain bound) and scripted pours."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lfd_envs.domains.pouring import liquid as lq
from lfd_envs.domains.pouring import weir
from lfd_envs.domains.pouring.free_surface import (
    A_HALF,
    BOX_VOLUME,
    H_IN,
    box_plane_offset,
    box_plane_volume,
    box_plane_volume_np,
    free_surface_height,
    tilt_rotation,
)
from lfd_envs.domains.pouring.liquid import (
    H_MUG,
    UNIT_M3,
    PouringLiquid,
    edge_pose,
    flow_start_tilt,
    scripted_tilt,
)
from lfd_envs.domains.pouring.weir import (
    CD,
    D_NOTCH,
    W_NOTCH,
    G,
    notch_geometry,
    weir_discharge,
)

PITCHER_L = (2 * A_HALF, 2 * A_HALF, H_IN)
PITCHER_LO = (-A_HALF, -A_HALF, 0.0)

# ============================================================ independent references


def clip_area(n1: float, n2: float, t: float, L1: float, L2: float) -> float:
    """Area of {(x, y) in [0,L1]x[0,L2] : n1 x + n2 y <= t}: Sutherland-Hodgman + shoelace."""
    poly = [(0.0, 0.0), (L1, 0.0), (L1, L2), (0.0, L2)]
    out = []
    for i in range(4):
        P, Q = poly[i], poly[(i + 1) % 4]
        fp, fq = n1 * P[0] + n2 * P[1] - t, n1 * Q[0] + n2 * Q[1] - t
        if fp <= 0:
            out.append(P)
        if (fp < 0 < fq) or (fq < 0 < fp):
            lam = fp / (fp - fq)
            out.append((P[0] + lam * (Q[0] - P[0]), P[1] + lam * (Q[1] - P[1])))
    if len(out) < 3:
        return 0.0
    return 0.5 * abs(
        sum(
            out[i][0] * out[(i + 1) % len(out)][1] - out[(i + 1) % len(out)][0] * out[i][1]
            for i in range(len(out))
        )
    )


_GL_X, _GL_W = np.polynomial.legendre.leggauss(3)


def slice_volume(n, s, L) -> float:
    """Exact reference: integrate the clipped-polygon area over z.

    A(z) = clip_area(n0, n1, s - n2 z) is a quadratic between the z where s - n2 z crosses
    a rectangle-corner value, so 3-point Gauss-Legendre per piece is exact."""
    n0, n1, n2 = n
    L1, L2, L3 = L
    if n2 == 0.0:
        return L3 * clip_area(n0, n1, s, L1, L2)
    corners = [0.0, n0 * L1, n1 * L2, n0 * L1 + n1 * L2]
    zs = sorted({0.0, L3, *[min(max((s - c) / n2, 0.0), L3) for c in corners]})
    total = 0.0
    for z0, z1 in zip(zs[:-1], zs[1:], strict=False):
        if z1 <= z0:
            continue
        m, h = 0.5 * (z0 + z1), 0.5 * (z1 - z0)
        total += h * sum(
            w * clip_area(n0, n1, s - n2 * (m + h * x), L1, L2)
            for x, w in zip(_GL_X, _GL_W, strict=False)
        )
    return total


def vertex_formula(n, s, L) -> float:
    """Classical inclusion-exclusion over the 8 vertices (needs all |n_i| well away from 0)."""
    tot = 0.0
    for i in (0, 1):
        for j in (0, 1):
            for k in (0, 1):
                v = n[0] * i * L[0] + n[1] * j * L[1] + n[2] * k * L[2]
                tot += (-1) ** (i + j + k) * max(s - v, 0.0) ** 3
    return tot / (6 * n[0] * n[1] * n[2])


def random_normals(rng, k):
    """Random unit normals incl. axis-aligned, one/two-zero and near-axis-aligned ones."""
    out = []
    for i in range(k):
        n = rng.normal(size=3)
        kind = i % 6
        if kind == 1:
            n[rng.integers(3)] = 0.0
        elif kind == 2:
            n[rng.integers(3)] = rng.choice([1e-300, -1e-18, 1e-12, -1e-7])
        elif kind == 3:
            j = rng.integers(3)
            n[:] = 0.0
            n[j] = rng.choice([-1.0, 1.0])
        elif kind == 4:
            j = rng.integers(3)
            n *= 1e-9
            n[j] = 1.0
        out.append(n / np.linalg.norm(n))
    return out


def s_range(n, L):
    lo = sum(min(n[i] * L[i], 0.0) for i in range(3))
    hi = sum(max(n[i] * L[i], 0.0) for i in range(3))
    return lo, hi


def zero_component_planes(seed, count, L, margin=0.0):
    """``count`` seeded planes ``(n, k, s)``, ``n[k] = 0``, ``s`` in the box's range +- margin."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        n = rng.normal(size=3)
        k = rng.integers(3)
        n[k] = 0.0
        lo, hi = s_range(n, L)
        yield n, k, rng.uniform(lo - margin, hi + margin)


# ============================================================== box cut by a plane
L_TEST = (1.0, 2.0, 0.5)


def test_axis_aligned_exact():
    L = L_TEST
    for ax in range(3):
        for sign in (1.0, -1.0):
            n = [0.0, -0.0, 0.0]
            n[ax] = sign
            for frac in (-0.1, 0.0, 0.123, 0.5, 0.999, 1.0, 1.3):
                s = sign * frac * L[ax]  # sign < 0:  -x <= -frac L  <=>  x >= frac L
                kept = min(max(frac, 0.0), 1.0)
                if sign < 0:
                    kept = 1.0 - kept
                exact = kept * L[0] * L[1] * L[2]
                assert box_plane_volume(n, s, L) == pytest.approx(exact, abs=1e-15)


def test_one_zero_component_equals_polygon_area_times_length():
    L = L_TEST
    for n, k, s in zero_component_planes(1, 200, L, margin=0.1):
        idx = [i for i in range(3) if i != k]
        ref = L[k] * clip_area(n[idx[0]], n[idx[1]], s, L[idx[0]], L[idx[1]])
        assert box_plane_volume(n, s, L) == pytest.approx(ref, abs=1e-14)


def test_against_exact_slice_integration():
    rng = np.random.default_rng(2)
    L = L_TEST
    vol = L[0] * L[1] * L[2]
    worst = 0.0
    for n in random_normals(rng, 600):
        lo, hi = s_range(n, L)
        for s in rng.uniform(lo - 0.05, hi + 0.05, size=3):
            err = abs(box_plane_volume(n, s, L) - slice_volume(n, s, L))
            worst = max(worst, err)
    assert worst <= 1e-13 * vol


def test_against_monte_carlo():
    rng = np.random.default_rng(3)
    L = L_TEST
    vol = L[0] * L[1] * L[2]
    N = 200_000
    pts = rng.random((N, 3)) * L
    for n in random_normals(rng, 60):
        lo, hi = s_range(n, L)
        s = rng.uniform(lo, hi)
        p_hat = float(np.mean(pts @ n <= s))
        v = box_plane_volume(n, s, L) / vol
        sigma = math.sqrt(max(v * (1 - v), 1e-12) / N)
        assert abs(p_hat - v) <= 5 * sigma + 1e-9


def test_vertex_formula_where_well_conditioned():
    rng = np.random.default_rng(4)
    L = L_TEST
    for _ in range(300):
        n = rng.normal(size=3)
        if np.min(np.abs(n)) < 0.2:
            continue
        lo, hi = s_range(n, L)
        s = rng.uniform(lo, hi)
        assert box_plane_volume(n, s, L) == pytest.approx(vertex_formula(n, s, L), abs=1e-12)


def test_numpy_reference_matches_scalar():
    rng = np.random.default_rng(5)
    L = L_TEST
    ns = np.array(random_normals(rng, 3000))
    lo = np.minimum(ns * L, 0).sum(1)
    hi = np.maximum(ns * L, 0).sum(1)
    s = rng.uniform(lo - 0.1, hi + 0.1)
    vec = box_plane_volume_np(ns, s, L)
    scal = np.array([box_plane_volume(n, si, L) for n, si in zip(ns, s, strict=False)])
    assert np.max(np.abs(vec - scal)) <= 1e-15
    # the centred pitcher box too
    vec = box_plane_volume_np(ns, s * 0.1, PITCHER_L, PITCHER_LO)
    scal = np.array(
        [box_plane_volume(n, si * 0.1, PITCHER_L, PITCHER_LO) for n, si in zip(ns, s, strict=False)]
    )
    assert np.max(np.abs(vec - scal)) <= 1e-18


@pytest.mark.parametrize("eps", [1e-300, 1e-30, 1e-17, 1e-12, 1e-6])
def test_tiny_component_sandwich(eps):
    """Exactness for tiny components without perturbation: adding eps to n_k moves n.x by at
    most eps L_k on the box, so V(n, s - eps L_k) <= V(n + eps e_k, s) <= V(n, s + eps L_k)."""
    L = L_TEST
    for n, k, s in zero_component_planes(6, 300, L):
        m = n.copy()
        m[k] = eps
        v = box_plane_volume(m, s, L)
        assert box_plane_volume(n, s - eps * L[k], L) - 1e-15 <= v
        assert v <= box_plane_volume(n, s + eps * L[k], L) + 1e-15


comp = st.one_of(
    st.floats(-1.0, 1.0, allow_nan=False),
    st.sampled_from([0.0, -0.0, 1e-300, -1e-300, 1e-17, -1e-12, 1e-8, 1.0, -1.0]),
)
normals = st.tuples(comp, comp, comp).filter(lambda n: max(abs(v) for v in n) > 1e-3)
lengths = st.tuples(*[st.floats(0.01, 10.0)] * 3)
unit = st.floats(-0.2, 1.2)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(normals, lengths, unit)
def test_prop_complement_symmetry(n, L, u):
    lo, hi = s_range(n, L)
    s = lo + u * (hi - lo)
    vol = L[0] * L[1] * L[2]
    tot = box_plane_volume(n, s, L) + box_plane_volume([-v for v in n], -s, L)
    assert tot == pytest.approx(vol, rel=1e-12, abs=0)


@settings(max_examples=300, deadline=None)
@given(normals, lengths, unit, unit)
def test_prop_monotone_in_s(n, L, u1, u2):
    lo, hi = s_range(n, L)
    s1, s2 = sorted((lo + u1 * (hi - lo), lo + u2 * (hi - lo)))
    vol = L[0] * L[1] * L[2]
    v1, v2 = box_plane_volume(n, s1, L), box_plane_volume(n, s2, L)
    assert 0.0 <= v1 <= v2 + 1e-14 * vol and v2 <= vol * (1 + 1e-15)


@settings(max_examples=400, deadline=None)
@given(normals, lengths, st.floats(0.0, 1.0))
def test_prop_inverse_round_trip(n, L, frac):
    vol = L[0] * L[1] * L[2]
    V = frac * vol
    s = box_plane_offset(n, V, L)
    assert box_plane_volume(n, s, L) == pytest.approx(V, abs=1e-12 * vol)
    lo, hi = s_range(n, L)
    assert lo - 1e-12 * (hi - lo) <= s <= hi + 1e-12 * (hi - lo)


@settings(max_examples=200, deadline=None)
@given(normals, lengths, unit, st.floats(0.1, 10.0), st.permutations([0, 1, 2]))
def test_prop_scale_and_permutation_invariance(n, L, u, k, perm):
    lo, hi = s_range(n, L)
    s = lo + u * (hi - lo)
    v = box_plane_volume(n, s, L)
    vol = L[0] * L[1] * L[2]
    assert box_plane_volume([k * x for x in n], k * s, L) == pytest.approx(v, abs=1e-12 * vol)
    assert box_plane_volume([n[i] for i in perm], s, [L[i] for i in perm]) == pytest.approx(
        v, abs=1e-12 * vol
    )


@pytest.mark.parametrize(
    ("normal", "scale", "lengths"),
    [((1.0, 1.0, 0.0), 1e-170, (1.0, 1.0, 1.0)), ((3.0, -2.0, 1.0), 1e-200, L_TEST)],
)
def test_a_tiny_normal_gives_the_results_of_its_direction(
    normal: tuple[float, float, float], scale: float, lengths: tuple[float, float, float]
) -> None:
    """``(n, s) -> (k n, k s)`` leaves the volume unchanged, for tiny ``k`` too.

    The extents' products (``a b`` of the pieces) underflowed to zero for such normals and
    the volume and its inverse divided by it (``ZeroDivisionError``).  Reference: the
    results of the unscaled normal, scaled.
    """
    tiny = [scale * v for v in normal]
    vol = lengths[0] * lengths[1] * lengths[2]
    lo, hi = s_range(normal, lengths)
    for frac in (0.1, 0.5, 0.9):
        s = box_plane_offset(normal, frac * vol, lengths)
        assert box_plane_offset(tiny, frac * vol, lengths) == pytest.approx(s * scale, rel=1e-12)
        u = lo + frac * (hi - lo)
        assert box_plane_volume(tiny, u * scale, lengths) == pytest.approx(
            box_plane_volume(normal, u, lengths), rel=1e-12
        )


def test_a_subnormal_component_is_a_zero_one() -> None:
    """``n = (0, 5e-324, 1)`` (found by hypothesis): the box ``1 x 1 x 1/16`` cut at half height.

    The subnormal component moves ``n . x`` on the box by less than ``5e-324``, so volume
    and offset are those of ``n = (0, 0, 1)``: half the box below ``s = 1/32``.  Its extent
    times the others underflowed to zero and the pieces divided by it.
    """
    normal, lengths = (0.0, 5e-324, 1.0), (1.0, 1.0, 0.0625)
    assert box_plane_offset(normal, 0.5 * 0.0625, lengths) == pytest.approx(1 / 32, rel=1e-15)
    assert box_plane_volume(normal, 1 / 32, lengths) == pytest.approx(0.5 * 0.0625, rel=1e-15)
    assert box_plane_volume(normal, 5e-324, lengths) == pytest.approx(0.0, abs=1e-300)
    # a normal whose extents all underflow: the box is a plane at its lowest vertex
    assert box_plane_offset((5e-324, 0.0, 0.0), 0.5 * 0.01, (0.01, 1.0, 1.0)) == 0.0


def test_free_surface_height_holds_the_volume():
    """World z_s from an arbitrary pose: the exact slice reference in the pitcher frame
    (box shifted to the origin) recovers the volume."""
    rng = np.random.default_rng(7)
    for _ in range(200):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        w, x, y, z = q
        R = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
            ]
        )
        p = rng.normal(size=3)
        V = rng.uniform(0, BOX_VOLUME)
        zs = free_surface_height(V, R, p)
        n = R[2]
        s_shift = zs - p[2] - n @ np.array(PITCHER_LO)
        assert slice_volume(tuple(n), s_shift, PITCHER_L) == pytest.approx(V, abs=1e-15)


# ======================================================================= weir law
def test_weir_pure_tilt_is_the_spec_formula():
    for th in np.linspace(0.05, math.pi - 0.05, 25):
        R = tilt_rotation(th, yaw=0.7)
        z1, M, r, bmax = notch_geometry(R, np.zeros(3))
        assert r == pytest.approx(0.0, abs=1e-17)
        assert M == pytest.approx(D_NOTCH * math.sin(th), rel=1e-12)
        assert bmax == pytest.approx(W_NOTCH, rel=1e-12)
        for h in np.linspace(1e-5, 0.12, 40):
            q, _ = weir_discharge(h, M, r, bmax)
            spec = (
                CD
                * (2 / 3)
                * W_NOTCH
                * math.sqrt(2 * G)
                * (h**1.5 - max(h - D_NOTCH * math.sin(th), 0.0) ** 1.5)
            )
            assert q == pytest.approx(spec, rel=1e-12)
    assert weir_discharge(0.0, 0.04, 0.0, W_NOTCH) == (0.0, 0.0)
    assert weir_discharge(-0.01, 0.04, 0.0, W_NOTCH) == (0.0, 0.0)


def weir_numeric(R, h1, n_beta=4000):
    """Q = Cd sqrt(2g) |n_h| w d int_0^1 int_0^1 sqrt((z_s - z(alpha, beta))_+) dalpha dbeta,
    inner integral analytic, outer midpoint rule (independent of the ramp-sum formula)."""
    r = np.asarray(R).ravel()
    uz, vz = W_NOTCH * r[6], -D_NOTCH * r[7]
    zmin = min(uz, 0) + min(vz, 0)
    nh = math.hypot(r[6], r[7])
    assert vz > 0  # spout edge (beta = 0) lowest; only beta < h1 / vz is wetted
    bmax = min(1.0, h1 / vz)
    beta = bmax * (np.arange(n_beta) + 0.5) / n_beta
    c = h1 + zmin - beta * vz  # sqrt(c - uz alpha)
    if abs(uz) < 1e-300:
        inner = np.sqrt(np.clip(c, 0, None))
    else:
        F = lambda x: (2 / 3) * np.clip(x, 0, None) ** 1.5  # noqa: E731
        inner = (F(c) - F(c - uz)) / uz
    return CD * math.sqrt(2 * G) * nh * W_NOTCH * D_NOTCH * bmax * float(np.mean(inner))


@pytest.mark.parametrize("th,roll", [(1.0, 0.3), (1.3, -0.6), (1.9, 0.9), (0.8, 1.2), (1.2, 1e-5)])
def test_weir_rolled_matches_numerical_integration(th, roll):
    R = tilt_rotation(th, roll=roll)
    z1, M, r, bmax = notch_geometry(R, np.zeros(3))
    for h in (0.3 * r, r, 0.5 * (r + M), M, M + r, 1.5 * (M + r), 0.002):
        if h <= 0:
            continue
        q, _ = weir_discharge(h, M, r, bmax)
        assert q == pytest.approx(weir_numeric(R, h), rel=2e-5)


def test_weir_continuous_in_roll_and_across_the_series_switch():
    th = 1.2
    z1, M, r0, b0 = notch_geometry(tilt_rotation(th), np.zeros(3))
    h = 0.02
    q0, v0 = weir_discharge(h, M, r0, b0)
    for roll in (1e-12, 1e-9, 1e-6):
        _, M1, r1, b1 = notch_geometry(tilt_rotation(th, roll=roll), np.zeros(3))
        q1, v1 = weir_discharge(h, M1, r1, b1)
        assert abs(q1 - q0) <= 10 * roll * q0 + 1e-18
        assert abs(v1 - v0) <= 10 * roll * v0 + 1e-15
    # D_r G around r = 1e-3 x (series <-> direct): smooth to ~1e-12 relative
    x = 0.01
    rs = x * 1e-3 * (1 + np.linspace(-1e-6, 1e-6, 11))
    vals = np.array([weir._dg25(x, r) for r in rs])
    d = np.diff(vals)  # the true slope is ~ -G''/2; a branch jump would show in d
    assert np.max(np.abs(d - np.median(d))) <= 1e-12 * vals[0]


def test_yaw_and_translation_do_not_change_the_flow():
    R0 = tilt_rotation(1.3, roll=0.2)
    g0 = notch_geometry(R0, np.zeros(3))
    zs0 = free_surface_height(4e-4, R0, np.zeros(3))
    for yaw in (0.5, 2.0, -3.0):
        R = tilt_rotation(1.3, yaw=yaw, roll=0.2)
        p = np.array([0.3, -0.2, 0.7])
        g1 = notch_geometry(R, p)
        zs1 = free_surface_height(4e-4, R, p)
        assert zs1 - g1[0] == pytest.approx(zs0 - g0[0], abs=1e-14)
        assert g1[1:] == pytest.approx(g0[1:], rel=1e-12)


# ============================================================= scripted test scene
MUG_FLOOR = 0.3
PIVOT = np.array([0.05, 0.0, MUG_FLOOR + H_MUG + 0.03])  # 1 cm outside the rim, 3 cm above


def pose(theta, theta_dot, pivot=PIVOT):
    """Pitcher turning about its pouring edge fixed at ``pivot``; spout toward the mug (-x)."""
    return edge_pose(theta, theta_dot, pivot)


def profile(t, delta=0.0):
    """The scripted pour (0 -> 2.0 rad over 3 s, ...), its tilt offset by ``delta``."""
    th, thd = scripted_tilt(t)
    return th + delta, thd


def run_pour(fill, dt=0.002, T=7.0, delta=0.0, pivot=PIVOT, tau=0.0, record=False):
    liq = PouringLiquid((0.0, 0.0), MUG_FLOOR, tau=tau)
    liq.reset(100.0 * fill)
    hist = []
    for k in range(int(round(T / dt))):
        th, thd = profile(k * dt, delta)
        liq.step(dt, *pose(th, thd, pivot))
        if record:
            hist.append((liq.left, liq.in_mug, liq.spilled, liq.flow_rate, liq.capture))
    return liq, hist


def test_tilt_rotation_matches_project_convention():
    for th in (0.0, 0.7, 2.1):
        c, s = math.cos(-th), math.sin(-th)
        ry = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
        upright = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        assert np.allclose(tilt_rotation(th), ry @ upright, atol=1e-15)
    # the spout goes down and toward -x
    assert tilt_rotation(0.5)[:, 1] @ np.array([0, 0, 1.0]) < 0


def test_angular_velocity_of_the_scripted_pose():
    th, thd, h = 1.1, 0.7, 1e-6
    R0, p0, v, w = pose(th, thd)
    R1, p1, _, _ = pose(th + thd * h, thd)
    Wm = (R1 - R0) / h @ R0.T  # skew(omega)
    assert np.allclose([Wm[2, 1], Wm[0, 2], Wm[1, 0]], w, atol=1e-5)
    assert np.allclose((p1 - p0) / h, v, atol=1e-5)


@pytest.mark.parametrize("fill", [0.05, 0.5, 0.75, 1.0])
def test_conservation_every_step(fill):
    liq, hist = run_pour(fill, record=True)
    init = 100.0 * fill
    for left, mug, sp, _, _ in hist:
        assert abs(left + mug + sp - init) <= 1e-9
        assert left >= 0.0 and 0.0 <= mug <= 60.0 and sp >= 0.0


def test_conservation_and_lip_in_random_3d_motion():
    rng = np.random.default_rng(8)
    for trial in range(3):
        liq = PouringLiquid((0.02, -0.01), 0.25, tau=0.03 * trial)
        liq.reset(float(rng.uniform(5, 100)))
        A = rng.uniform(-1, 1, size=(6, 3))
        dt = 0.003
        prev = None
        for k in range(2000):
            t = k * dt
            f = np.sin(np.array([0.7, 1.3, 2.1]) * t + A[0])
            th = 1.2 + 0.9 * f[0]
            R = tilt_rotation(th, yaw=0.6 * f[1], roll=0.5 * f[2])
            p = np.array([0.1, 0.0, 0.5]) + 0.1 * np.sin(A[1] * t + A[2])
            v = np.zeros(3) if prev is None else (p - prev) / dt
            prev = p
            z1 = notch_geometry(R, p)[0]
            head = free_surface_height(liq.left * UNIT_M3, R, p) - z1  # before the step
            liq.step(dt, R, p, v, np.zeros(3))
            assert abs(liq.left + liq.in_mug + liq.spilled - liq.initial) <= 1e-9
            # the reported head: the surface above the lip at the step's start, else 0
            assert liq.head == pytest.approx(max(head, 0.0), abs=1e-12)
            if liq.left > 0 and liq.stream_on:
                # whatever left this step, the surface is not below the lip plane
                assert free_surface_height(liq.left * UNIT_M3, R, p) >= z1 - 1e-12


def test_the_mug_receives_the_pour():
    liq, _ = run_pour(0.5)
    assert liq.in_mug >= 45.0  # 50 poured; only the low-head dribble at start/end misses
    assert liq.left == pytest.approx(0.0, abs=1e-9)


def test_full_mug_overflows():
    liq, _ = run_pour(1.0)
    assert liq.in_mug == 60.0
    assert liq.spilled == pytest.approx(100.0 - 60.0 - liq.left, abs=1e-9)
    assert liq.spilled > 35.0
    # a pre-filled mug
    liq = PouringLiquid((0.0, 0.0), MUG_FLOOR)
    liq.reset(30.0, mug_units=55.0)
    for k in range(3500):
        liq.step(0.002, *pose(*profile(k * 0.002)))
    assert liq.in_mug == 60.0 and liq.spilled >= 25.0 - 1e-9
    assert liq.left + liq.in_mug + liq.spilled == pytest.approx(85.0, abs=1e-9)


def test_pitcher_far_from_the_mug_spills_everything():
    liq, _ = run_pour(0.6, pivot=PIVOT + np.array([0.0, 0.3, 0.0]))
    assert liq.in_mug == 0.0
    assert liq.spilled == pytest.approx(60.0 - liq.left, abs=1e-9)
    assert liq.spilled > 59.0


def test_smooth_in_the_tilt_profile():
    base, _ = run_pour(0.5)
    for delta in (1e-6, -1e-6):
        pert, _ = run_pour(0.5, delta=delta)
        assert abs(pert.in_mug - base.in_mug) <= 1e-3
    # also with lag and a fuller pitcher
    base, _ = run_pour(0.55, tau=0.05, dt=0.004)
    pert, _ = run_pour(0.55, tau=0.05, dt=0.004, delta=1e-6)
    assert base.in_mug < 60.0  # not hidden by the brim cap
    assert abs(pert.in_mug - base.in_mug) <= 1e-3


def test_the_head_of_a_lagged_pour_is_the_surface_above_the_lip() -> None:
    """Every step of the scripted lagged pour of ``test_smooth_in_the_tilt_profile``: the
    reported head is the free surface of the volume held at the step's start above the lip,
    0 when it is not above (also where rounding leaves a sliver above the lip plane while
    the surface is computed at the lip: a made-up head there fails)."""
    dt = 0.004
    for delta in (0.0, 1e-6):
        liq = PouringLiquid((0.0, 0.0), MUG_FLOOR, tau=0.05)
        liq.reset(100.0 * 0.55)
        for k in range(int(round(7.0 / dt))):
            R, p, v, w = pose(*profile(k * dt, delta))
            head = free_surface_height(liq.left * UNIT_M3, R, p) - notch_geometry(R, p)[0]
            liq.step(dt, R, p, v, w)
            assert liq.head == pytest.approx(max(head, 0.0), abs=1e-12)


def test_the_flow_scales_as_cd_sqrt_g() -> None:
    """The weir law ``Q = Cd sqrt(2 g) I(h)``: at one pose and volume (the head is geometry
    only), the flow is proportional to ``cd`` and to ``sqrt(g)``; a coefficient or a gravity
    not passed on to the weir law fails."""
    R = tilt_rotation(1.4, 0.2, 0.3)
    base = held_step(60.0, R, np.zeros(3)).flow_rate
    for cd, g in ((0.3, G), (CD, 2.5), (0.9, 20.0)):
        liq = PouringLiquid(FAR, 0.0, cd=cd, g=g)
        liq.reset(60.0)
        liq.step(1e-9, R, np.zeros(3))
        assert liq.flow_rate == pytest.approx(base * (cd / CD) * math.sqrt(g / G), rel=1e-12)


def test_bitwise_determinism():
    a, ha = run_pour(0.8, record=True)
    b, hb = run_pour(0.8, record=True)
    assert ha == hb
    assert (a.left, a.in_mug, a.spilled) == (b.left, b.in_mug, b.spilled)


def test_jet_lands_on_the_brim_plane():
    liq = PouringLiquid((0.0, 0.0), MUG_FLOOR)
    liq.reset(80.0)
    R, p, v, w = pose(1.3, 0.5)
    assert liq.step(0.002, R, p, v, w) > 0
    o, u, t = liq.jet_origin, liq.jet_velocity, liq.landing_time
    assert o[2] + u[2] * t - 0.5 * G * t * t == pytest.approx(liq.brim_z, abs=1e-12)
    assert liq.landing_point[:2] == pytest.approx((o[0] + u[0] * t, o[1] + u[1] * t), abs=1e-15)
    # origin = pouring edge (lateral centre), horizontal launch toward the mug (-x)
    assert np.allclose(o, PIVOT, atol=1e-15)
    assert u[0] < 0 and abs(u[1]) < 1e-15
    pts = liq.stream_points(8)
    assert pts.shape == (8, 3) and pts[-1, 2] == pytest.approx(liq.brim_z, abs=1e-12)
    # the drawn lip is the notch's lowest point, the surface above it
    assert liq.lip_point[2] == pytest.approx(notch_geometry(R, p)[0], abs=1e-15)
    assert liq.free_surface_z > liq.lip_point[2]


# ================================================================ drain to the lip
K_WEIR = CD * (2 / 3) * W_NOTCH * math.sqrt(2 * G)
A_MAX = 2 * A_HALF * math.hypot(2 * A_HALF, H_IN)  # largest horizontal section of the box


@pytest.mark.parametrize("tau,dt", [(0.0, 0.004), (0.1, 0.004), (0.0, 0.05), (0.2, 0.02)])
def test_held_tilt_drains_to_the_lip_plane_and_stops(tau, dt):
    """Bound: while h <= d_eff, Q = k h^{3/2} and each step lowers h by >= Q dt / A_max;
    by convexity of h^{-1/2} that gives h(T) <= (2 A_max / (k (T - t1)))^2 (tau = 0)."""
    th = 1.2
    R, p, _, _ = pose(th, 0.0)
    z_lip, M, _, _ = notch_geometry(R, p)
    liq = PouringLiquid((0.0, 0.0), MUG_FLOOR, tau=tau)
    liq.reset(80.0)
    T = 30.0
    n = int(round(T / dt))
    t1 = None
    heads = []
    h = free_surface_height(liq.left * UNIT_M3, R, p) - z_lip
    for k in range(n):
        liq.step(dt, R, p)
        # the reported head is that of the volume held at the step's start, 0 at the lip
        assert liq.head == pytest.approx(max(h, 0.0), abs=1e-12)
        h = free_surface_height(liq.left * UNIT_M3, R, p) - z_lip
        heads.append(h)
        assert h >= -1e-12  # never below the lip plane
        if t1 is None and h <= M:
            t1 = (k + 1) * dt
    heads = np.array(heads)
    assert np.all(np.diff(heads) <= 1e-12)  # the head only falls
    h_end = heads[-1]
    if tau == 0.0:
        assert h_end <= (2 * A_MAX / (K_WEIR * (T - t1))) ** 2
    assert h_end <= 1e-3
    # it stops at the lip plane: volume below the lip plane is never drawn
    v_lip = box_plane_volume(R[2], z_lip - p[2], PITCHER_L, PITCHER_LO) / UNIT_M3
    assert liq.left >= v_lip - 1e-9
    left = liq.left
    for _ in range(int(5.0 / dt)):
        liq.step(dt, R, p)
    assert left - liq.left <= A_MAX * max(h_end, 0.0) / UNIT_M3 + 1e-12
    # tilting back a little: no flow at all
    R2, p2, _, _ = pose(th - 0.05, 0.0)
    for _ in range(20):
        liq.step(dt, R2, p2)
    assert liq.flow_rate == 0.0 and not liq.stream_on  # lag included: nothing above the lip


def test_held_tilt_past_90_degrees_empties_in_finite_time():
    R, p, _, _ = pose(2.0, 0.0)
    liq = PouringLiquid((0.0, 0.0), MUG_FLOOR)
    liq.reset(40.0)
    for _ in range(2500):
        liq.step(0.004, R, p)
        assert liq.left >= 0.0
    assert liq.left == 0.0


def test_flow_start_tilt():
    fills = np.linspace(0.05, 1.0, 40)
    th = np.array([flow_start_tilt(f) for f in fills])
    assert np.all(np.diff(th) < 0)  # fuller pitcher: smaller tilt
    for f, t in zip(fills, th, strict=False):
        R = tilt_rotation(t)
        z_lip = notch_geometry(R, np.zeros(3))[0]
        # the general box-plane volume agrees with the closed form
        v = box_plane_volume(R[2], z_lip, PITCHER_L, PITCHER_LO)
        assert v == pytest.approx(100 * f * UNIT_M3, rel=1e-12)
        # and the simulation: no flow just below, flow just above
        for dth, flows in ((-1e-4, False), (1e-3, True)):
            Rk, pk, _, _ = pose(t + dth, 0.0)
            liq = PouringLiquid((0.0, 0.0), MUG_FLOOR)
            liq.reset(100 * f)
            assert (liq.step(0.002, Rk, pk) > 0) == flows
    assert flow_start_tilt(1.0) == pytest.approx(
        math.atan((BOX_VOLUME - 100 * UNIT_M3) / (4 * A_HALF**3))
    )


def test_flow_starts_earlier_when_fuller_in_the_scripted_pour():
    starts = []
    for fill in (0.2, 0.5, 0.9):
        liq = PouringLiquid((0.0, 0.0), MUG_FLOOR)
        liq.reset(100 * fill)
        for k in range(2000):
            th, thd = profile(k * 0.002)
            if liq.step(0.002, *pose(th, thd)) > 0:
                starts.append(th)
                break
    assert starts[0] > starts[1] > starts[2]


def test_lag_delays_but_conserves():
    fast, hf = run_pour(0.5, record=True)
    slow, hs = run_pour(0.5, tau=0.2, record=True)
    kf = next(i for i, h in enumerate(hf) if h[3] > 10.0)
    ks = next(i for i, h in enumerate(hs) if h[3] > 10.0)
    assert ks > kf
    assert slow.left + slow.in_mug + slow.spilled == pytest.approx(50.0, abs=1e-9)


def test_units_helpers_and_reset_checks():
    assert lq.volume_units(lq.units_volume(37.5)) == pytest.approx(37.5, rel=1e-15)
    assert lq.units_volume(60.0) == pytest.approx(lq.V_BRIM, rel=1e-15)
    assert BOX_VOLUME / UNIT_M3 == pytest.approx(168.45, abs=0.01)
    liq = PouringLiquid()
    with pytest.raises(ValueError):
        liq.reset(200.0)
    with pytest.raises(ValueError):
        flow_start_tilt(2.0)


# ================================================== free surface: the remaining pieces
@pytest.mark.parametrize("normal", [(0.9, 0.6, 0.3), (0.9, 0.6, 0.32), (0.5, 0.45, 0.2)])
def test_offset_on_the_cubic_piece_near_b_plus_c_equal_a(normal):
    """Extents with ``b + c`` at or just beyond ``a``: the inverse lands on the cubic piece.

    The offset of each fraction, integrated independently (slice reference), holds that
    fraction. A root finder started from a wrong bracket value there converges elsewhere.
    """
    L = (1.0, 1.0, 1.0)
    for frac in np.linspace(0.01, 0.99, 99):
        s = box_plane_offset(normal, frac, L)
        assert slice_volume(normal, s, L) == pytest.approx(frac, abs=1e-12)


def test_box_and_normal_are_checked():
    for L in ((0.0, 1.0, 1.0), (1.0, 0.0, 1.0), (1.0, 1.0, 0.0), (1.0, -1.0, 1.0)):
        with pytest.raises(ValueError, match="^box lengths must be positive$"):
            box_plane_volume((0.3, 0.2, 0.1), 0.1, L)
        with pytest.raises(ValueError, match="^box lengths must be positive$"):
            box_plane_offset((0.3, 0.2, 0.1), 0.1, L)
    with pytest.raises(ValueError, match="^normal must be non-zero$"):
        box_plane_volume((0.0, -0.0, 0.0), 0.1, (1.0, 1.0, 1.0))


def test_numpy_reference_on_any_batch_shape_and_at_the_breakpoints():
    """One normal (3,), a (2, 2, 3) batch, and planes through the pieces' breakpoints.

    At ``s - s_min`` in ``{0, c, b, b + c, S/2, S}`` of normals with zero components the
    pieces meet (and some divide 0 by 0): the reference must pick the defined one, as the
    scalar does, and return floats.
    """
    L = (1.0, 2.0, 0.5)
    one = box_plane_volume_np(np.array([0.3, -0.5, 0.8]), 0.1, L)
    assert one.shape == () and one == pytest.approx(box_plane_volume((0.3, -0.5, 0.8), 0.1, L))
    rng = np.random.default_rng(9)
    batch = rng.normal(size=(2, 2, 3))
    s = rng.uniform(-0.5, 0.5, size=(2, 2))
    vec = box_plane_volume_np(batch, s, L, (0.1, -0.2, 0.3))
    assert vec.shape == (2, 2) and vec.dtype == np.float64
    for i in range(2):
        for j in range(2):
            scalar = box_plane_volume(batch[i, j], s[i, j], L, (0.1, -0.2, 0.3))
            assert vec[i, j] == pytest.approx(scalar, rel=1e-14)
    unit = (1.0, 1.0, 1.0)
    for normal in (
        (1.0, 1.0, 0.0),
        (2.0, 1.0, 0.0),
        (1.0, 0.0, 0.0),
        (2.0, 1.0, 1.0),
        (1.0, 1.0, 1.0),
    ):
        a, b, c = sorted(normal, reverse=True)
        S = a + b + c
        for s in sorted({0.0, c, b, b + c, S / 2, S - b, S - c, S}):
            vec = box_plane_volume_np(np.array(normal), s, unit)
            assert vec.dtype == np.float64
            assert float(vec) == pytest.approx(slice_volume(normal, s, unit), abs=1e-15)


def test_points_and_rotation_rows():
    from lfd_envs.domains.pouring.free_surface import point_list, rotation_rows

    assert point_list(None) == [0.0, 0.0, 0.0]
    assert point_list(np.arange(7)) == [0.0, 1.0, 2.0]  # a position followed by a quaternion
    assert rotation_rows(np.eye(3)) == [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    R = tilt_rotation(1.1, roll=0.2)
    assert free_surface_height(3e-4, R, None) == free_surface_height(3e-4, R, np.zeros(3))
    assert notch_geometry(R, None) == notch_geometry(R, np.zeros(3))


def test_tilt_rotation_composes_yaw_about_world_z_and_roll_about_the_spout_axis():
    """Against scipy's rotations: ``R(tilt, yaw, roll) = Rz(yaw) R(tilt) Ry(roll)``."""
    from scipy.spatial.transform import Rotation

    for tilt, yaw, roll in ((0.7, 0.4, -0.3), (1.9, -2.0, 1.1), (0.0, 1.0, 0.5)):
        R = tilt_rotation(tilt, yaw, roll)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-15)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-15)
        yawed = Rotation.from_rotvec([0.0, 0.0, yaw]).as_matrix()
        rolled = Rotation.from_rotvec([0.0, roll, 0.0]).as_matrix()
        np.testing.assert_allclose(R, yawed @ tilt_rotation(tilt) @ rolled, atol=1e-15)


def test_lip_tilt_needs_a_volume_inside_the_pitcher():
    from lfd_envs.domains.pouring.free_surface import lip_tilt

    for bad in (0.0, -1e-6, BOX_VOLUME, 2 * BOX_VOLUME):
        message = (
            rf"^volume_m3 must be in \(0, 0\.00105\d+\) m\^3 \(the pitcher's\), found {bad!r}$"
        )
        with pytest.raises(ValueError, match=message):
            lip_tilt(bad)
    # Half the box: the surface through the lip edge is the box's diagonal plane.
    assert lip_tilt(BOX_VOLUME / 2) == pytest.approx(math.atan(H_IN / (2 * A_HALF)), rel=1e-14)


# ================================================ the model's step, piece by piece
# Poses given directly (no MuJoCo): the spout's edge held at a point, or a pose with a
# vanishing step so that the state is the one before the step.
FAR = (5.0, 5.0)  # a mug centre far from every pour: the flow alone matters


def test_scripted_tilt_is_its_profile_and_the_rate_its_forward_slope() -> None:
    """0 -> 2 rad over 3 s, held 2 s, back to 0 in 1 s, at rest: values from the profile.

    The rate is the slope on ``[t, t + h)``, the one a forward integration of the pour uses,
    also at the breakpoints 3, 5 and 6 s: a piece taken on the wrong side of one gives the
    neighbour's slope there.
    """
    profile_values = {
        0.0: 0.0,
        1.5: 1.0,
        3.0: 2.0,
        3.5: 2.0,
        5.0: 2.0,
        5.5: 1.0,
        6.0: 0.0,
        6.5: 0.0,
    }
    for t, tilt in profile_values.items():
        assert scripted_tilt(t)[0] == pytest.approx(tilt, abs=1e-12)
    h = 1e-7
    for t in (0.0, 1.0, 3.0, 4.5, 5.0, 5.25, 6.0, 8.0):
        slope = (scripted_tilt(t + h)[0] - scripted_tilt(t)[0]) / h
        assert scripted_tilt(t)[1] == pytest.approx(slope, abs=1e-6)


def test_the_checks_of_the_parameters_and_of_reset() -> None:
    """Each bound is inclusive or exclusive as documented; the message names the ranges."""
    bounds = "tau >= 0, margin > 0, cd > 0, g > 0 required"
    for bad in ({"tau": -1e-9}, {"margin": 0.0}, {"cd": 0.0}, {"g": 0.0}):
        with pytest.raises(ValueError, match=f"^{bounds}$"):
            PouringLiquid(**bad)
    tiny = PouringLiquid(margin=1e-9, cd=1e-9, g=1e-9)  # every positive value is accepted
    assert (tiny.margin, tiny.cd, tiny.g) == (1e-9, 1e-9, 1e-9)
    new = PouringLiquid()  # the defaults: the mug's floor at z = 0 on the axis, both empty
    assert new.mug_center == (0.0, 0.0) and new.brim_z == H_MUG
    assert (new.left, new.in_mug, new.spilled, new.initial) == (0.0, 0.0, 0.0, 0.0)
    liq = PouringLiquid(tau=0.0)
    full = BOX_VOLUME / UNIT_M3
    for initial, mug in ((0.0, 0.0), (full, 60.0), (10.0, 0.0)):
        liq.reset(initial, mug)  # the closed ends are accepted
        assert (liq.left, liq.in_mug, liq.initial) == (initial, mug, initial + mug)
    for initial in (-1e-9, full * (1 + 1e-12)):
        with pytest.raises(
            ValueError, match=r"^initial volume must be in \[0, pitcher volume = 168\.45 units\]$"
        ):
            liq.reset(initial)
    for mug in (-1e-9, 60.0 + 1e-9):
        with pytest.raises(ValueError, match=r"^mug_units must be in \[0, 60\]$"):
            liq.reset(10.0, mug)


def test_reset_forgets_the_last_pour() -> None:
    """After a lagged pour, ``reset`` gives the state of a new model: no pose, no stream,
    and a lag starting from rest (the first steps repeat those of a fresh model)."""
    R, p, v, w = pose(1.4, 0.0)
    fresh = PouringLiquid((0.0, 0.0), MUG_FLOOR, tau=0.05)
    fresh.reset(70.0, 5.0)
    reference = [fresh.step(0.01, R, p, v, w) for _ in range(3)]
    used = PouringLiquid((0.0, 0.0), MUG_FLOOR, tau=0.05)
    used.reset(80.0)
    for _ in range(30):
        used.step(0.01, R, p, v, w)
    assert used.stream_on and used.flow_rate > 0.0
    used.reset(70.0, 5.0)
    assert (used.left, used.in_mug, used.spilled, used.initial) == (70.0, 5.0, 0.0, 75.0)
    assert (used.flow_rate, used.head, used.landing_time, used.capture) == (0.0,) * 4
    assert used.stream_on is False
    assert used.jet_origin is None and used.jet_velocity is None and used.landing_point is None
    assert used.free_surface_z is None and used.lip_point is None
    assert used.stream_points() is None
    assert [used.step(0.01, R, p, v, w) for _ in range(3)] == reference


def test_the_lag_is_the_exact_first_order_response() -> None:
    """Held at a pose over a time far shorter than the drain, ``Q`` is constant and the
    lagged outflow is ``Q (1 - exp(-t / tau))`` whatever the step (integrated exactly):
    Euler steps, a wrong sign or a lag that does not start from rest fail."""
    tau = 1e-5
    R = tilt_rotation(lip_tilt_of(60.0) + 0.05)
    unlagged = PouringLiquid(FAR, 0.0)
    unlagged.reset(60.0)
    unlagged.step(1e-9, R, np.zeros(3))
    Q = unlagged.flow_rate
    for dt, steps in ((1e-6, 30), (3e-6, 10), (1.5e-5, 2)):
        lagged = PouringLiquid(FAR, 0.0, tau=tau)
        lagged.reset(60.0)
        lagged.step(dt, tilt_rotation(0.0), np.zeros(3))  # upright, nothing flows: still at rest
        for k in range(1, steps + 1):
            lagged.step(dt, R, np.zeros(3))
            assert lagged.flow_rate == pytest.approx(Q * (1 - math.exp(-k * dt / tau)), rel=1e-4)


def test_a_clipped_step_leaves_the_lag_at_the_rate_it_emitted() -> None:
    """Anti-windup: when the lip plane clips a step, the lag's state becomes the rate that
    actually left (``dV / dt``). Tilted further at the next step, the lag then moves from
    that rate toward the new ``Q`` (the documented update); a state left at the unclipped
    value or lost fails."""
    tau, dt = 0.05, 0.02
    liq = PouringLiquid(FAR, 0.0, tau=tau)
    liq.reset(80.0)
    for _ in range(10):  # the lag is up to a strong flow
        liq.step(dt, tilt_rotation(lip_tilt_of(80.0) + 0.3), np.zeros(3))
    # tilted back to just beyond the lip: far less is above it than the lagged q dt
    R1 = tilt_rotation(lip_tilt_of(liq.left) + 0.002)
    above = (
        liq.left
        - box_plane_volume(R1[2], notch_geometry(R1, np.zeros(3))[0], PITCHER_L, PITCHER_LO)
        / UNIT_M3
    )
    before = liq.flow_rate
    liq.step(dt, R1, np.zeros(3))
    assert liq.flow_rate * dt == pytest.approx(above, rel=1e-9)  # clipped: all of it left
    assert liq.flow_rate < 0.5 * before
    emitted = liq.flow_rate
    R2 = tilt_rotation(lip_tilt_of(60.0) + 0.2)
    twin = PouringLiquid(FAR, 0.0)
    twin.reset(liq.left)
    twin.step(1e-9, R2, np.zeros(3))
    Q = twin.flow_rate
    liq.step(dt, R2, np.zeros(3))
    expected = emitted + (1 - math.exp(-dt / tau)) * (Q - emitted)
    assert liq.flow_rate == pytest.approx(expected, rel=1e-6)


def lip_tilt_of(units: float) -> float:
    """The tilt at which ``units`` reach the lip (closed form of free_surface.lip_tilt)."""
    return flow_start_tilt(units / 100.0)


def held_step(units: float, R: np.ndarray, p: np.ndarray, **step: object) -> PouringLiquid:
    """A model holding ``units`` stepped once, for 1e-9 s, at the pose ``(R, p)``."""
    liq = PouringLiquid(FAR, 0.0)
    liq.reset(units)
    liq.step(1e-9, R, p, **step)
    return liq


def crest_origin(units: float, R: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Brute force: the midpoint of the wetted part of the notch's lower crest edge.

    The crest edges are ``y = a`` (the spout's) and ``y = a - d`` at ``z = H``; the lower
    one's points below the free surface are sampled finely; from the spout's edge the
    stream leaves at the wall's outer face ``y = a + t``.
    """
    surface = free_surface_height(units * UNIT_M3, R, p)
    x = np.linspace(-W_NOTCH / 2, W_NOTCH / 2, 400_001)

    def heights(y: float) -> np.ndarray:
        return p[2] + R[2, 0] * x + R[2, 1] * y + R[2, 2] * H_IN

    spout, inner = A_HALF, A_HALF - D_NOTCH
    y = spout if heights(spout).mean() <= heights(inner).mean() else inner
    wet = x[heights(y) < surface]
    assert 0 < len(wet)
    y_out = A_HALF + lq.T_WALL if y == spout else inner
    return p + R @ np.array([0.5 * (wet[0] + wet[-1]), y_out, H_IN])


@pytest.mark.parametrize(
    ("units", "tilt", "roll", "partly_wet"),
    [
        (60.0, 1.2, 0.5, True),  # 60 units reach the lip at 1.19 rad
        (60.0, 1.2, -0.5, True),
        (60.0, 1.5, 0.4, False),
        (60.0, 1.5, -0.4, False),
        (150.0, -1.0, 0.0, False),  # tilted backwards: the inner edge y = a - d is lowest
        (150.0, -0.8, 0.3, True),
        (100.0, 0.0, 1.2, False),  # rolled sideways: both crest edges level, the spout's used
    ],
)
def test_the_stream_leaves_from_the_middle_of_the_wetted_crest(
    units: float, tilt: float, roll: float, partly_wet: bool
) -> None:
    """Rolled, the notch's crest is wet on one side only: the jet's origin is that part's
    midpoint (brute force over the edge), on the lower crest edge (the spout's or, tilted
    backwards, the inner one). A wetted range from the wrong end, on the wrong edge or
    not moved out to the wall's face fails."""
    R = tilt_rotation(tilt, 0.7, roll)
    p = np.array([0.1, -0.2, 0.5])
    liq = held_step(units, R, p)
    assert liq.stream_on
    _, M, r, _ = notch_geometry(R, p)
    assert (liq.head < r) == partly_wet  # the surface is below the crest's upper end
    np.testing.assert_allclose(liq.jet_origin, crest_origin(units, R, p), atol=2e-7)


@pytest.mark.parametrize(("tilt", "roll"), [(1.3, 0.0), (1.1, 0.4), (2.0, 0.0), (2.2, -0.3)])
def test_the_stream_leaves_along_the_lids_normal_without_its_upward_part(
    tilt: float, roll: float
) -> None:
    """Direction of the jet of a still pitcher: the lid's outward normal ``R e_z``, its
    upward component removed (kept when it points down, past a quarter turn); the speed
    is the weir's ``v_out``. A sign slip, a dropped component or a kept upward one fails."""
    R = tilt_rotation(tilt, 0.9, roll)
    p = np.array([0.0, 0.3, 0.4])
    liq = held_step(80.0, R, p)  # 80 units reach the lip at 1.08 rad
    assert liq.stream_on
    normal = R[:, 2].copy()
    normal[2] = min(normal[2], 0.0)
    _, M, r, bmax = notch_geometry(R, p)
    speed = weir_discharge(liq.head, M, r, bmax)[1]
    np.testing.assert_allclose(
        liq.jet_velocity, speed * normal / np.linalg.norm(normal), atol=1e-14
    )


def test_a_nearly_upright_full_pitcher_pours_along_the_spout() -> None:
    """A full pitcher tilted by 1e-13 rad: the lid's normal has (almost) no horizontal part
    and the jet leaves horizontally along the spout's axis, as it does at 1e-11 rad where the
    normal's horizontal part is used: the direction is continuous across the switch."""
    full = BOX_VOLUME / UNIT_M3
    for tilt in (1e-13, 1e-11):
        R = tilt_rotation(tilt, 0.5)
        liq = held_step(full, R, np.zeros(3))
        assert liq.stream_on
        _, M, r, bmax = notch_geometry(R, np.zeros(3))
        speed = weir_discharge(liq.head, M, r, bmax)[1]
        spout = np.array([R[0, 1], R[1, 1], 0.0])  # the pitcher's y axis, toward the spout
        spout /= np.linalg.norm(spout)
        np.testing.assert_allclose(liq.jet_velocity, speed * spout, rtol=1e-9, atol=1e-22)


def test_the_jet_adds_the_rigid_body_velocity_of_its_origin() -> None:
    """Moving pitcher: the jet's velocity is the still pitcher's plus ``v + omega x (o - p)``
    of the origin point ``o`` (computed here with numpy's cross product). Any swapped
    component, sign or index of that sum fails. Lists and nested rows give the same step
    as arrays."""
    p = np.array([0.21, -0.13, 0.47])
    v = np.array([0.3, -0.5, 0.7])
    w = np.array([1.1, -0.9, 0.4])
    for R in (tilt_rotation(2.0, 0.6, 0.2), tilt_rotation(1.2, 0.6, 0.2)):  # past 90 deg too
        still = held_step(80.0, R, p)
        moving = held_step(80.0, R, p, v_lin=v, omega=w)
        o = np.array(moving.jet_origin)
        np.testing.assert_allclose(o, still.jet_origin, atol=0)
        rigid = v + np.cross(w, o - p)
        np.testing.assert_allclose(
            np.subtract(moving.jet_velocity, still.jet_velocity), rigid, atol=1e-14
        )
    listed = held_step(80.0, R.tolist(), tuple(p), v_lin=v.tolist(), omega=w.tolist())
    assert listed.jet_origin == moving.jet_origin
    assert listed.jet_velocity == moving.jet_velocity
    assert (listed.left, listed.head) == (moving.left, moving.head)
    # float32 velocities: the same sum in float64 (a float32 component would round it)
    v32, w32 = v.astype(np.float32), w.astype(np.float32)
    single = held_step(80.0, R, p, v_lin=v32, omega=w32)
    double = held_step(80.0, R, p, v_lin=v32.astype(float), omega=w32.astype(float))
    assert single.jet_velocity == double.jet_velocity


def test_the_captured_fraction_is_the_ramp_at_the_rim() -> None:
    """``phi = clip((R_m - r_land) / margin, 0, 1)``: the mug centre moved so that the
    (unchanged) landing point lies at chosen distances from its axis; the mug receives
    ``phi`` of the poured units and the rest is spilled."""
    R, p, v, w = pose(1.3, 0.4)
    probe = PouringLiquid((0.0, 0.0), MUG_FLOOR)
    probe.reset(60.0)
    probe.step(0.002, R, p, v, w)
    landing = np.array(probe.landing_point[:2])
    for margin in (lq.MUG_MARGIN, 0.02):
        for depth in (-0.01, -0.25, 0.0, 0.25, 0.5, 0.75, 1.0, 1.5):  # in margins
            distance = lq.R_MUG - depth * margin
            centre = landing + distance * np.array([math.cos(0.7), math.sin(0.7)])
            liq = PouringLiquid(tuple(centre), MUG_FLOOR, margin=margin)
            liq.reset(60.0)
            poured = liq.step(0.002, R, p, v, w)
            assert liq.landing_point[:2] == pytest.approx(tuple(landing), abs=1e-15)
            phi = min(max(depth, 0.0), 1.0)
            assert liq.capture == pytest.approx(phi, abs=1e-9)
            assert liq.in_mug == pytest.approx(phi * poured, rel=1e-9, abs=1e-15)
            assert liq.spilled == pytest.approx((1 - phi) * poured, rel=1e-9, abs=1e-15)


def test_a_stream_starting_below_the_brim() -> None:
    """Origin below the brim: a level or slowly rising jet never reaches the brim plane and
    lands where it starts (time 0, the origin); one thrown up fast enough comes down
    through the brim plane at the later root of the ballistic height (numpy's roots)."""
    R, p, _, _ = pose(1.3, 0.0)
    o = PIVOT
    # the brim is 2 cm above: an upward speed above sqrt(2 g 0.02) = 0.63 m/s reaches it
    for up, reaches in ((0.0, False), (0.3, False), (-2.0, False), (0.8, True), (2.0, True)):
        liq = PouringLiquid((o[0], o[1]), o[2] - H_MUG + 0.02)  # the brim 2 cm above o
        liq.reset(60.0)
        liq.step(0.002, R, p, np.array([0.0, 0.0, up]), np.zeros(3))
        assert liq.jet_origin == pytest.approx(tuple(o), abs=1e-15)
        u = liq.jet_velocity
        if not reaches:
            assert liq.landing_time == 0.0
            assert liq.landing_point == liq.jet_origin
            assert liq.capture == 1.0  # right above the axis
            continue
        roots = np.roots([-0.5 * G, u[2], o[2] - liq.brim_z])
        t = float(max(roots.real))
        assert liq.landing_time == pytest.approx(t, rel=1e-12)
        expected = (o[0] + u[0] * t, o[1] + u[1] * t, liq.brim_z)
        assert liq.landing_point == pytest.approx(expected, abs=1e-12)


def test_the_drawn_lip_is_the_notchs_lowest_corner() -> None:
    """The lip point against the notch's four corners (brute force): the lowest one, or the
    spout edge's midpoint when two are lowest together (no roll, upright included)."""
    from scipy.spatial.transform import Rotation

    corners = np.array(
        [[x, y, H_IN] for x in (-W_NOTCH / 2, W_NOTCH / 2) for y in (A_HALF - D_NOTCH, A_HALF)]
    )
    liq = PouringLiquid(FAR, 0.0)
    p = np.array([0.3, -0.1, 0.6])
    for R in Rotation.random(50, random_state=4).as_matrix():
        liq.reset(1.0)
        liq.step(1e-9, R, p)
        world = p + corners @ R.T
        np.testing.assert_allclose(liq.lip_point, world[np.argmin(world[:, 2])], atol=1e-15)
    for tilt in (0.0, 0.8, -0.8):
        R = tilt_rotation(tilt, 0.3)
        liq.reset(1.0)
        liq.step(1e-9, R, p)
        edge = A_HALF if tilt >= 0.0 else A_HALF - D_NOTCH  # the lower (or the spout's) edge
        np.testing.assert_allclose(liq.lip_point, p + R @ [0.0, edge, H_IN], atol=1e-15)


def test_the_drawn_stream_is_the_ballistic_arc() -> None:
    """From the origin to the landing point, ``n`` (default 16) points equally spaced in
    time: constant horizontal velocity, vertical second differences ``-g dt^2``. After the
    flow stops, nothing is drawn."""
    R, p, v, w = pose(1.3, 0.4)
    liq = PouringLiquid((0.0, 0.0), MUG_FLOOR)
    liq.reset(60.0)
    liq.step(0.002, R, p, v + np.array([0.05, -0.2, 0.1]), w)
    points = liq.stream_points()
    assert points.shape == (16, 3)
    np.testing.assert_allclose(points[0], liq.jet_origin, atol=1e-15)
    np.testing.assert_allclose(points[-1], liq.landing_point, atol=1e-12)
    dt = liq.landing_time / 15
    np.testing.assert_allclose(
        np.diff(points[:, :2], axis=0),
        np.tile(np.array(liq.jet_velocity[:2]) * dt, (15, 1)),
        atol=1e-14,
    )
    np.testing.assert_allclose(np.diff(points[:, 2], 2), -G * dt * dt, atol=1e-14)
    assert liq.stream_points(5).shape == (5, 3)
    R0, p0, _, _ = pose(0.0, 0.0)
    assert liq.step(0.002, R0, p0) == 0.0 and liq.jet_origin is not None
    assert liq.stream_points() is None


def test_a_zero_step_and_an_inverted_pitcher_move_nothing() -> None:
    """``dt = 0`` only records the pose; an exactly inverted pitcher (the lid level, facing
    down) has an opening with no vertical extent: the weir law passes nothing."""
    R, p, _, _ = pose(1.3, 0.0)
    liq = PouringLiquid((0.0, 0.0), MUG_FLOOR, tau=0.1)
    liq.reset(60.0)
    for rotation, head in ((tilt_rotation(0.0), 0.0), (R, None)):
        assert liq.step(0.0, rotation, p) == 0.0
        assert liq.left == 60.0 and not liq.stream_on and liq.free_surface_z is not None
        if head is not None:  # upright: the surface below the lip, no head
            assert liq.head == head
        assert liq.stream_on is False and liq.capture == 0.0  # nothing left: nothing caught
    fresh = PouringLiquid((0.0, 0.0), MUG_FLOOR, tau=0.1)
    fresh.reset(60.0)
    assert liq.step(0.01, R, p) == fresh.step(0.01, R, p)  # the lag still at rest
    inverted = tilt_rotation(0.0) @ np.diag([1.0, -1.0, -1.0])  # pi about the lateral axis
    for tau in (0.0, 0.1):
        liq = PouringLiquid(FAR, 0.0, tau=tau)
        liq.reset(60.0)
        assert liq.step(0.01, inverted, np.zeros(3)) == 0.0
        assert liq.left == 60.0 and liq.head > 0.0 and not liq.stream_on
    # turned over while a lagged flow runs: that flow decays as exp(-t / tau) toward Q = 0,
    # without a weir speed (the jet only falls)
    liq = PouringLiquid(FAR, 0.0, tau=0.1)
    liq.reset(60.0)
    for _ in range(20):
        liq.step(0.01, *pose(1.5, 0.0)[:2])
    running = liq.flow_rate
    liq.step(0.01, inverted, np.zeros(3))
    assert liq.flow_rate == pytest.approx(running * math.exp(-0.1), rel=1e-9)
    assert liq.jet_velocity == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("units", "tilt", "roll"),
    [
        (60.0, 1.25, 0.4),
        (60.0, 1.25, -0.4),
        (80.0, 2.1, 0.3),
        (150.0, -0.9, 0.3),
        (150.0, -0.9, -0.3),
    ],
)
def test_the_head_is_the_free_surface_above_the_lip(units: float, tilt: float, roll: float) -> None:
    """``head = z_s - z_lip`` from the free surface of the volume held (the box cut by a
    plane, tested above) and the notch's lowest corner (tested against the corners), and
    the outflow is the weir law of that head: rolled either way, past a quarter turn and
    tilted backwards. A wrong extent of the box along the normal, a wrong lowest vertex or a
    lip on the wrong corner moves the head."""
    R = tilt_rotation(tilt, 0.3, roll)
    p = np.array([-0.2, 0.1, 0.8])
    liq = held_step(units, R, p)
    z1, M, r, bmax = notch_geometry(R, p)
    head = free_surface_height(units * UNIT_M3, R, p) - z1
    assert head > 0.0 and liq.stream_on
    assert liq.head == pytest.approx(head, rel=1e-12)
    assert liq.flow_rate * UNIT_M3 == pytest.approx(weir_discharge(head, M, r, bmax)[0], rel=1e-9)


def test_rows_and_points_are_floats_and_the_reference_computes_in_float64() -> None:
    """Integer rows and points come back as Python floats (as documented); float32 lengths
    give the numpy reference the float64 volume of the same values (the box's volume taken
    in float32 is off by ~1e-7)."""
    from lfd_envs.domains.pouring.free_surface import point_list, rotation_rows

    rows = rotation_rows(np.eye(3, dtype=int))
    assert rows == [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    assert all(type(v) is float for v in rows)
    assert all(type(v) is float for v in point_list(np.arange(3)))
    lengths = np.array([0.3, 0.7, 1.1], dtype=np.float32)
    normal = np.array([0.2, -0.5, 0.4])
    exact = box_plane_volume(normal, 0.1, [float(v) for v in lengths])
    assert float(box_plane_volume_np(normal, 0.1, lengths)) == pytest.approx(exact, rel=1e-15)
    # extents that underflow to zero: n . x <= 0 holds on the face x = 0 only (no volume),
    # at s > 0 on the whole box; the reference agrees with the scalar function
    for s, expected in ((0.0, 0.0), (1e-300, 0.01)):
        tiny = ((5e-324, 0.0, 0.0), s, (0.01, 1.0, 1.0))
        assert box_plane_volume(*tiny) == float(box_plane_volume_np(*tiny)) == expected


def _poured_along_the_scripted_pour(
    fill: float, speed: float, period: float, steps: int, how: str
) -> np.ndarray:
    """Units out of the pitcher after each ``period`` of :func:`scripted_tilt` run ``speed``
    times faster: ``steps`` steps of :meth:`step` per period (``how="steps"``, each from its
    start's pose) or one from the period's middle (``"period"``: :meth:`advance_period`;
    ``"start-head"``: :meth:`step` of the whole period, the head at its start)."""
    liquid = PouringLiquid((0.0, 0.0), 0.0)
    liquid.reset(fill)
    edge = np.array([0.05, 0.0, liquid.brim_z + 0.03])
    poured = []
    for k in range(round(7.0 / speed / period)):
        t = k * period
        if how == "steps":
            for j in range(steps):
                tilt, rate = scripted_tilt((t + j * period / steps) * speed)
                liquid.step(period / steps, *edge_pose(tilt, rate * speed, edge))
        else:
            tilt, rate = scripted_tilt((t + period / 2) * speed)
            advance = liquid.advance_period if how == "period" else liquid.step
            advance(period, *edge_pose(tilt, rate * speed, edge))
        poured.append(liquid.in_mug + liquid.spilled)
    return np.array(poured)


@pytest.mark.parametrize("fill", [20.0, 60.0, 100.0])
@pytest.mark.parametrize("speed", [1.0, 3.0])
def test_one_midpoint_step_per_period_pours_as_fine_steps(fill: float, speed: float) -> None:
    """The worlds' liquid takes one step per 40-ms period (:meth:`advance_period`): along a
    scripted pour, up to 3x faster than the model's tests, the units poured after every
    period stay within 0.1 unit of 1-ms steps (closer than 4-ms steps, measured 0.04-0.16);
    the same step with the head at the period's start strays by more than 0.4 (measured
    0.43-1.80), so the test sees the midpoint."""
    fine = _poured_along_the_scripted_pour(fill, speed, 0.04, 40, "steps")
    period = _poured_along_the_scripted_pour(fill, speed, 0.04, 1, "period")
    start_head = _poured_along_the_scripted_pour(fill, speed, 0.04, 1, "start-head")
    assert fine[-1] > 0.9 * min(fill, 60.0)  # it poured
    assert np.abs(period - fine).max() <= 0.1
    assert np.abs(start_head - fine).max() > 0.4


def test_advance_period_refuses_velocities_of_the_wrong_shape() -> None:
    liquid = PouringLiquid((0.0, 0.0), MUG_FLOOR)
    liquid.reset(50.0)
    with pytest.raises(ValueError, match=r"velocity must have shape \(3,\)"):
        liquid.advance_period(0.04, np.eye(3), np.zeros(3), np.zeros((2, 3)))
    with pytest.raises(ValueError, match=r"omega must have shape \(3,\)"):
        liquid.advance_period(0.04, np.eye(3), np.zeros(3), None, np.zeros(4))
    assert liquid.advance_period(0.04, np.eye(3).ravel(), np.zeros(3), np.zeros(3)) == 0.0


def test_a_plane_just_below_the_top_of_a_box_with_a_tiny_extent_cuts_almost_all() -> None:
    """Hypothesis found it: extents (0, 1e-12, 3) scaled by the largest round the plane's
    offset up to the total, and the top piece divided 0 by 0; the whole box is below."""
    n, L = (0.0, -1e-12, 1.0), (1.0, 1.0, 3.0)
    lo, hi = s_range(n, L)
    s = lo + 0.9999999999999999 * (hi - lo)
    assert box_plane_volume(n, s, L) == pytest.approx(3.0, rel=1e-12)
