"""The paper's motivational example (Fig. 2 and 3) as a built-in scene: each transition as mu falls
(issue 3), checked on the analytic boundary and on the certified numerical region."""

import numpy as np
import pytest

import poise
from poise import _polygon
from poise.boundary import analytic_region

MUS = (0.7, 0.5, 0.4, 0.2, 0.1)
EDGE = {(0, 1), (0, 2), (1, 2)}


@pytest.fixture(scope="module")
def regions():
    out = {}
    for mu in MUS:
        c = poise.scene("motivational", mu=mu)
        out[mu] = (c, analytic_region(c), poise.region(c, method="numeric", tol=1e-6))
    return out


def _two_contact(r):
    return {p.contacts: p.points for p in r.pieces if p.type == "two-contact"}


def _edge_len(c, e):
    return float(np.linalg.norm(c.points[e[0], :2] - c.points[e[1], :2]))


def _feasible(c, pts):
    return np.atleast_1d(poise.equilibrium(c, np.atleast_2d(pts)).feasible)


def _inward(c, e):
    """Unit normal of edge e pointing into the support polygon."""
    i, j = e
    k = 3 - i - j
    d = c.points[j, :2] - c.points[i, :2]
    n = np.array([-d[1], d[0]]) / np.linalg.norm(d)
    return n if n @ (c.points[k, :2] - c.points[i, :2]) > 0 else -n


def _edge_feasibility(c, e, fractions):
    """Point test on edge e at the given fractions from x~_i, nudged a hair into P~."""
    i, j = e
    pts = c.points[i, :2] + np.outer(fractions, c.points[j, :2] - c.points[i, :2]) + 1e-9 * c.scale * _inward(c, e)
    return _feasible(c, pts)


def _check_segment_ends(c, e, seg):
    """Numerically, the edge is feasible just inside the analytic segment and infeasible just outside."""
    i, j = e
    L = _edge_len(c, e)
    f = [np.linalg.norm(p - c.points[i, :2]) / L for p in seg]
    lo, hi = min(f), max(f)
    delta = 1e-5
    inside = [x for x in (lo + delta, hi - delta) if 0 < x < 1]
    outside = [x for x in (lo - delta, hi + delta) if delta < x < 1 - delta]
    assert _edge_feasibility(c, e, inside).all()
    if outside:
        assert not _edge_feasibility(c, e, outside).any()


def test_tame_up_to_mu_07_and_a_valid_scene():
    for mu in np.linspace(0.05, 0.7, 14):
        assert poise.scene("motivational", mu=mu).is_tame
    c = poise.scene("motivational")
    assert c.k == 3 and c.mu.tolist() == [0.5] * 3
    assert np.ptp(c.points[:, 2]) > 0.01  # uneven terrain


def test_mu_07_all_quasi_flat_region_is_the_support_polygon(regions):
    c, ra, rn = regions[0.7]
    assert c.quasi_flat.all()
    P = c.support_polygon
    area = abs(_polygon.area(P))
    assert [p.type for p in ra.pieces] == ["two-contact"] * 3
    assert ra.area == pytest.approx(area, rel=1e-12)
    assert rn.area <= area * (1 + 1e-9) and rn.area >= area * (1 - 1e-6)
    assert _feasible(c, c.points[:, :2]).all()


def test_mu_05_contact_3_stops_being_quasi_flat(regions):
    c, ra, rn = regions[0.5]
    assert c.quasi_flat.tolist() == [True, True, False]
    tc = _two_contact(ra)
    assert set(tc) == EDGE
    # edge x1-x2 fully on the boundary, parts of x1-x3 and x2-x3
    assert np.linalg.norm(tc[(0, 1)][1] - tc[(0, 1)][0]) == pytest.approx(_edge_len(c, (0, 1)), rel=1e-12)
    for e in ((0, 2), (1, 2)):
        length = np.linalg.norm(tc[e][1] - tc[e][0])
        assert 0.05 * _edge_len(c, e) < length < 0.95 * _edge_len(c, e)
        _check_segment_ends(c, e, tc[e])
    # numerically: x~1, x~2 feasible, x~3 not; the whole edge x1-x2 is feasible
    assert _feasible(c, c.points[:, :2]).tolist() == [True, True, False]
    # (not at the ends: 1e-9 inside the support polygon next to a corner can be 1e-10 outside R~,
    # where the region's corner is sharper than the polygon's; the point test decides those by rounding)
    assert _edge_feasibility(c, (0, 1), np.linspace(0, 1, 9)[1:-1]).all()
    assert rn.contains(c.points[2, :2], polygon="outer") == np.False_


def test_mu_04_edge_x2_x3_leaves_the_region(regions):
    c, ra, rn = regions[0.4]
    assert c.quasi_flat.tolist() == [True, True, False]
    # C~3 (the horizontal projection of cone 3) no longer contains x~2; at 0.5 it did
    n3 = c.normals[2]
    tilt = np.arccos(n3[2])
    d32 = c.points[1, :2] - c.points[2, :2]
    off = np.arccos(np.clip(d32 @ n3[:2] / (np.linalg.norm(d32) * np.linalg.norm(n3[:2])), -1, 1))
    half = {mu: np.arcsin(np.sin(np.arctan(mu)) / np.sin(tilt)) for mu in (0.4, 0.5)}
    assert half[0.4] < off < half[0.5]
    tc = _two_contact(ra)
    assert set(tc) == {(0, 1), (0, 2)}
    assert not _edge_feasibility(c, (1, 2), np.linspace(0.01, 0.99, 25)).any()
    # x1-x3 still contributes a segment; x1-x2 is still whole
    assert 0.05 * _edge_len(c, (0, 2)) < np.linalg.norm(tc[(0, 2)][1] - tc[(0, 2)][0]) < 0.95 * _edge_len(c, (0, 2))
    _check_segment_ends(c, (0, 2), tc[(0, 2)])
    # (not at the ends: 1e-9 inside the support polygon next to a corner can be 1e-10 outside R~,
    # where the region's corner is sharper than the polygon's; the point test decides those by rounding)
    assert _edge_feasibility(c, (0, 1), np.linspace(0, 1, 9)[1:-1]).all()
    # the numerical labels: support points on x1-x2 lift contact 3, none lifts contact 1
    lifts = {v.lift for v in rn.vertices if len(v.lift) == 1}
    assert (2,) in lifts and (0,) not in lifts


def test_mu_02_only_x1_quasi_flat(regions):
    c, ra, rn = regions[0.2]
    assert c.quasi_flat.tolist() == [True, False, False]
    tc = _two_contact(ra)
    assert set(tc) == {(0, 1), (0, 2)}
    for e in ((0, 1), (0, 2)):
        seg = tc[e]
        # parts of x1-x2 and x1-x3 that start at x~1
        assert min(np.linalg.norm(seg - c.points[0, :2], axis=1)) < 1e-12
        assert 0.05 * _edge_len(c, e) < np.linalg.norm(seg[1] - seg[0]) < 0.95 * _edge_len(c, e)
        _check_segment_ends(c, e, seg)
    assert _feasible(c, c.points[:, :2]).tolist() == [True, False, False]
    assert not _edge_feasibility(c, (1, 2), np.linspace(0.01, 0.99, 25)).any()


def test_mu_01_region_strictly_inside_support_polygon(regions):
    c, ra, rn = regions[0.1]
    assert not c.quasi_flat.any()
    assert sorted(p.type for p in ra.pieces) == ["SSI", "SSS"]
    P = c.support_polygon
    margin = 1e-3 * c.scale
    for poly in (ra.outer, rn.outer):
        depth = -np.max(
            [
                (poly - a) @ np.array([b[1] - a[1], a[0] - b[0]]) / np.linalg.norm(b - a)
                for a, b in zip(P, np.roll(P, -1, 0))
            ],
            axis=0,
        )
        assert depth.min() > margin  # every vertex well inside P~
    # the numerical support points: nothing lifts; SSI (two slide, one sticks) or SSS (all slide)
    for v in rn.vertices:
        assert v.lift == ()
        assert len(v.slide) >= 2


def test_transitions_analytic_and_numeric_agree(regions):
    for mu in MUS:
        c, ra, rn = regions[mu]
        d_in = _polygon.distance_to_polygon(rn.outer, ra.inner[::5]).max()
        d_out = _polygon.distance_to_polygon(ra.outer, rn.inner).max()
        assert d_in <= 1e-9 * c.scale and d_out <= 1e-9 * c.scale
        assert abs(ra.area - rn.area) <= rn.area_outer - rn.area + 1e-9 * ra.area
    areas = [regions[mu][1].area for mu in MUS]
    assert all(a > b for a, b in zip(areas, areas[1:]))  # R~ shrinks as mu falls
