"""Audit (round 2): margins far from the origin, where a numeric polygon can be convex only to
rounding (a vertex repeated a hair apart and a few ulps inside the line of its neighbours)."""

import warnings

import numpy as np
import pytest
from test_audit_queries import _segment_signed  # the independent oracle

import poise


def _dented(centre, radius=0.02, m=400, along=4e-12, inward=2e-12):
    """A regular m-gon far out, and the same with vertex 0 repeated ``along`` [m] on along the
    tangent and ``inward`` [m] inside: a rounding-level reflex vertex, edge 0 of length ~4e-12."""
    t = np.linspace(0, 2 * np.pi, m, endpoint=False)
    circle = np.column_stack([np.cos(t), np.sin(t)])
    clean = radius * circle + centre
    p0 = circle[0]
    extra = clean[0] + along * np.array([-p0[1], p0[0]]) - inward * p0
    return clean, np.vstack([clean[:1], extra[None], clean[1:]])


def _region(poly, centre):
    pts = [[centre[0] - 0.03, centre[1] - 0.03, 0], [centre[0] + 0.03, centre[1] - 0.03, 0],
           [centre[0], centre[1] + 0.04, 0]]
    c = poise.Contacts(pts, [[0, 0, 1]] * 3, 0.5)
    return poise.Region("bounded", poly, poly, c)


@pytest.mark.parametrize("centre", [(5798.0, -12.0), (-3.1e4, 2.2e4)])
def test_margin_with_a_rounding_level_reflex_vertex_far_out(centre):
    # Seen on a 4 cm stance 5.8 km out (seeded audit draw): the inner polygon's edge 0 was 3.9e-12 m
    # long and turned 3.5 degrees the wrong way; its line cut the polygon, and margin_bounds gave
    # lower = -0.0079 where the true margin is +0.0079 (upper - lower = 0.016 m, hausdorff 5e-7 m).
    clean, dented = _dented(np.array(centre))
    e = np.roll(dented, -1, axis=0) - dented
    turn = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    assert (turn < 0).any()  # the construction is reflex in floating point
    r = _region(dented, centre)
    rng = np.random.default_rng(3)
    # points around the tiny edge's line (where a wrong normal decides) and everywhere else
    tangent = np.array([0.0, 1.0])
    q = np.vstack([clean[0] + np.outer(rng.uniform(-0.04, 0.04, 300), tangent) + rng.normal(size=(300, 2)) * 2e-3,
                   np.array(centre) + rng.normal(size=(300, 2)) * 0.02])
    expected = _segment_signed(clean, q)  # the dent moves the boundary by ~1e-12 m
    tol = 1e-10
    assert np.abs(r.margin(q) - expected).max() <= tol
    lower, upper = r.margin_bounds(q)
    assert np.abs(lower - expected).max() <= tol and np.abs(upper - expected).max() <= tol
    inside = expected > tol
    assert r.contains(q[inside]).all() and not r.contains(q[expected < -tol]).any()
    xy, radius = r.center()
    assert abs(radius - float(_segment_signed(clean, xy[None])[0])) <= tol
    assert radius >= 0.02 * np.cos(np.pi / 400) - tol


def _stance(rng, offset):
    k = int(rng.integers(3, 7))
    size = 10 ** rng.uniform(-2, 0)
    xy = rng.uniform(-0.5, 0.5, (k, 2)) * size
    z = rng.uniform(0, 0.3, k) * size
    tilt, az = np.deg2rad(rng.uniform(0, 60, k)), rng.uniform(0, 2 * np.pi, k)
    n = np.column_stack([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)])
    mu = 10 ** rng.uniform(-1, 0.5, k)
    ang = rng.uniform(0, 2 * np.pi)
    off = offset * size * np.array([np.cos(ang), np.sin(ang)])
    return (poise.Contacts(np.column_stack([xy, z]), n, mu),
            poise.Contacts(np.column_stack([xy + off, z]), n, mu), off)


@pytest.mark.parametrize("seed", [0, 1, 3, 4, 5])  # seed 2 draws an unbounded region
def test_margin_bounds_of_a_far_stance_bracket_the_same_stance_at_the_origin(seed):
    # lower <= upper <= lower + hausdorff, and both bound the margin of the stance's translate at
    # the origin (the true margin is translation invariant); allowance: the far coordinates' rounding
    rng = np.random.default_rng(100 + seed)
    c0, c1, off = _stance(rng, 10 ** rng.uniform(3, 5.5))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", poise.PoiseWarning)
        r0, r1 = poise.region(c0), poise.region(c1)
    if r0.status != "bounded" or r1.status != "bounded":
        pytest.skip(f"draw is {r0.status} / {r1.status}")
    span = float(np.ptp(r0.outer, axis=0).max())
    q0 = np.vstack([r0.inner.mean(axis=0) + rng.normal(size=(300, 2)) * span * 0.6, r0.inner, r0.outer])
    q1 = q0 + off
    lo0, up0 = r0.margin_bounds(q0)
    lo1, up1 = r1.margin_bounds(q1)
    rnd = 1e3 * np.finfo(float).eps * float(np.abs(q1).max()) + 1e-9 * span
    assert (lo1 <= up1).all()
    assert (up1 - lo1 <= r1.hausdorff + rnd).all()
    assert (lo1 <= up0 + rnd).all() and (lo0 <= up1 + rnd).all()


def _ellipse_with_dense_arcs(a, b, centre):
    """A polygon on the ellipse with semi-axes a, b [m]: vertices 1 cm apart on the arcs about the
    minor axis's ends (|angle - 90 deg| < 45 deg) and 50 cm apart elsewhere."""
    ts, t = [], 0.0
    while t < 2 * np.pi:
        ts.append(t)
        step = 0.01 if np.pi / 4 < t % np.pi < 3 * np.pi / 4 else 0.5
        t += step / np.hypot(a * np.sin(t), b * np.cos(t))
    t = np.array(ts)
    return np.column_stack([a * np.cos(t), b * np.sin(t)]) + centre


@pytest.mark.parametrize("centre", [(0.0, 0.0), (-19717.7, -77172.3)])
def test_center_far_from_the_origin_is_the_deepest_point(centre):
    # Far out every edge is "short" next to the coordinates (1e-6 of 7.7e4 m is 7.7 cm), and the
    # centre's LP used to run on the polygon without the vertices after short edges: the 1 cm arcs
    # about the minor axis became chords, and the radius came out 5.64 m where the ellipse's centre
    # has a margin of 8 m (seen as 6.27 m against 7.36 m on a numeric region 7.7e4 m out).
    a, b = 23.0, 8.0
    poly = _ellipse_with_dense_arcs(a, b, np.array(centre))
    r = _region(poly, centre)
    xy, radius = r.center()
    # the deepest point is the ellipse's centre (symmetry), where the margin is the polygon's distance
    # to the minor axis's ends: b less the sagitta of a 1 cm chord (< 1e-6 m)
    m_centre = float(_segment_signed(poly, np.array([centre]))[0])
    assert b - 1e-6 <= m_centre <= b
    tol = 1e-9 * a + 1e3 * np.finfo(float).eps * float(np.abs(poly).max())
    assert radius >= m_centre - tol
    assert abs(radius - float(_segment_signed(poly, xy[None])[0])) <= tol
    assert r.center().radius_upper <= b + tol  # the outer polygon is the same: its bound is as tight


def test_convex_order_keeps_clockwise_and_flat_polygons_whole():
    from poise import _polygon

    _clean, dented = _dented(np.array([5798.0, -12.0]))
    assert len(_polygon.convex_order(dented)) == len(dented) - 1  # the reflex vertex goes
    assert len(_polygon.convex_order(dented[::-1])) == len(dented)  # clockwise: untouched
    flat = np.column_stack([np.linspace(0, 1, 6), np.zeros(6)])
    assert len(_polygon.convex_order(flat)) == 6
