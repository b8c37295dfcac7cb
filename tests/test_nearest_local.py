"""Region.nearest on numeric regions by the local trace (docs/conventions.md, "Nearest on numeric
regions: the local trace"), against the full trace of every typed piece as the oracle, and
against the exact point test on either side of the answer."""

import dataclasses

import numpy as np
import pytest

import poise
from poise import _polygon, _queries
from poise.testing import random_wide_stance


def _size(r):
    return float(np.ptp(r.outer, axis=0).max())


def _queries_of(r, rng):
    """Points inside (half-way and 97 % of the way from the deepest CoM to a vertex of the inner
    polygon) and outside (130 %), towards four random vertices."""
    ctr = r.center().xy
    verts = r.inner[rng.choice(len(r.inner), 4, replace=False)]
    return [ctr + f * (v - ctr) for v in verts for f in (0.5, 0.97, 1.3)]


@pytest.fixture(scope="module")
def wide_cases():
    """Bounded numeric regions of wide stances (tilted normals up to 45 degrees, feet up to 3 m
    from the origin, mu 0.08 to 0.9), at tol 1e-6 and two at a planner's coarse 1e-2 (wider
    polygons: wider windows), with the local answers taken before any full trace."""
    cases = []
    for k, i, tol in [(4, 0, 1e-6), (4, 1, 1e-6), (6, 0, 1e-6), (6, 1, 1e-6), (8, 0, 1e-6), (12, 0, 1e-6),
                      (6, 2, 1e-2), (12, 1, 1e-2)]:
        c = random_wide_stance(np.random.default_rng([31, k, i]), k)
        r = poise.region(c, method="numeric", tol=tol)
        assert r.status == "bounded"
        pts = _queries_of(r, np.random.default_rng([31, k, i, 1]))
        local = [r.nearest(p) for p in pts]
        untraced = len(r.known_pieces()) == 0  # (before trace="full" below)
        full = [r.nearest(p, trace="full") for p in pts]
        cases.append((c, r, pts, local, full, untraced))
    return cases


def test_local_nearest_leaves_the_pieces_untraced(wide_cases):
    for _c, r, _pts, local, full, untraced in wide_cases:
        assert untraced  # the local answers did not trace the whole boundary
        assert len(r.known_pieces()) > 0  # trace="full" did, and cached them
        assert all(n.piece is None for n in local)
        assert all(f.piece is not None and f.type == r.pieces[f.piece].type for f in full)


def test_local_nearest_agrees_with_the_full_trace(wide_cases):
    n_points = n_typed_apart = 0
    for _c, r, pts, local, full, _ in wide_cases:
        size = _size(r)
        for p, a, b in zip(pts, local, full):
            n_points += 1
            assert a.margin == b.margin  # the inner polygon's, either way
            # both points are on polylines through boundary points whose chords are within the
            # tracer's sag (1e-7 of the size) of the boundary: their distances agree to twice that
            da, db = np.linalg.norm(p - a.point), np.linalg.norm(p - b.point)
            assert abs(da - db) <= 2e-7 * size
            # and both are within the polygons' Hausdorff distance of the margin's distance
            assert abs(da - abs(a.margin)) <= r.hausdorff + 1e-9 * size
            # (the points themselves may slide along a boundary that is nearly level with the
            # query's circle: a distance change of 1e-8 moves them by up to 1e-4)
            apart = float(np.linalg.norm(a.point - b.point))
            if a.type != b.type or a.motion != b.motion:
                # either type is right only next to a junction: one between the two answers, so
                # the full answer is no farther from its piece's end than from the local answer
                ends = r.pieces[b.piece].points[[0, -1]]
                assert np.linalg.norm(ends - b.point, axis=1).min() <= apart + 1e-9 * size
                n_typed_apart += 1
            else:
                assert a.onset == b.onset
                # the normals: outside, both the direction to the query from points that agree to
                # 1e-4 of the size; inside, two chords' normals, each within its angle step of the
                # true one (the local chord's step is the full trace's, by the same sag rule)
                pc = r.pieces[b.piece]
                _q, seg, _t, _d = _polygon.nearest_on_polyline(pc.points, b.point)
                th = np.unwrap(np.arctan2(pc.normals[:, 1], pc.normals[:, 0]))
                step = float(np.abs(np.diff(th[max(seg - 1, 0) : seg + 3])).max(initial=0.0))
                angle = float(np.arccos(np.clip(a.normal @ b.normal, -1.0, 1.0)))
                if a.margin < 0:
                    assert angle <= 2e-4 * size / np.linalg.norm(p - b.point) + 1e-9
                else:
                    assert angle <= 2 * step + 1e-6
    assert n_points == 96
    assert n_typed_apart <= 0.1 * n_points


def test_local_nearest_is_on_the_boundary_by_the_point_test(wide_cases):
    """Independent of both traces: just inside the answer along its normal the CoM balances,
    just outside it does not, and the query balances exactly where its margin is positive."""
    for c, r, pts, local, _full, _ in wide_cases:
        eps = 1e-5 * _size(r)
        probes = []
        for p, n in zip(pts, local):
            probes += [p, n.point - eps * n.normal, n.point + eps * n.normal]
        ok = poise.equilibrium(c, np.array(probes)).feasible.reshape(-1, 3)
        for (query, inner, outer), n in zip(ok, local):
            assert bool(query) == (n.margin > 0) and inner and not outer


def test_windows_hold_the_full_answers_normal(wide_cases):
    """The windows the polygons leave possible hold the full trace's nearest normal: outside, the
    direction from the nearest point to the query (exact, also at a corner); inside, the chord's
    normal (within the trace's angle step of the true one)."""
    for _c, r, pts, _local, full, _ in wide_cases:
        for p, b in zip(pts, full):
            wins, gap = _queries._windows(r, p)
            # the gap over the windows bounds how far the true distance is from |margin|
            # (the full answer's is within the sag, 1e-7 of the size, of the true one)
            da = float(np.linalg.norm(p - b.point))
            assert gap >= 0
            assert abs(da - abs(b.margin)) <= gap + 1e-7 * _size(r)
            u = b.normal if b.margin > 0 else p - b.point
            t = np.arctan2(u[1], u[0])
            inside = [np.mod(t - t0 + 0.02, 2 * np.pi) <= (t1 - t0) + 0.04 for t0, t1 in wins]
            assert any(inside)
            assert sum(t1 - t0 for t0, t1 in wins) < np.pi  # a stretch, not the whole boundary


def test_support_on_grid_against_every_vertex(wide_cases):
    th = np.linspace(0, 2 * np.pi, 4096, endpoint=False)
    d = np.column_stack([np.cos(th), np.sin(th)])
    for _c, r, *_ in wide_cases:
        for poly in (r.inner, r.outer):
            brute = (d @ poly.T).max(axis=1)
            got = _queries._support_on_grid(np.asarray(poly), th)
            assert np.abs(got - brute).max() <= 1e-15 * (1 + float(np.abs(poly).max()))
    # a square with repeated vertices (zero-length edges) and one a hair off a straight edge
    sq = np.array([[0, 0], [1, 0], [1, 0], [1, 1], [0.5, 1 + 1e-17], [0, 1]], dtype=float)
    assert np.abs(_queries._support_on_grid(sq, th) - (d @ sq.T).max(axis=1)).max() <= 1e-15


def test_trace_keyword_and_the_label_route():
    c = poise.scene("quadruped-rough")
    r = poise.region(c, tol=1e-6)
    p = r.center().xy + np.array([0.05, 0.02])
    with pytest.raises(poise.InputError, match="trace must be one of"):
        r.nearest(p, trace="partial")
    # "none": the support points' labels, the same answer as a region without pieces
    bare = dataclasses.replace(r, pieces=())
    a, b = r.nearest(p, trace="none"), bare.nearest(p)
    assert a.type is None and a.piece is None and a.onset == b.onset and a.motion == b.motion
    np.testing.assert_array_equal(a.point, b.point)
    assert len(r.known_pieces()) == 0
    loc = r.nearest(p)
    assert loc.type is not None and loc.piece is None and len(r.known_pieces()) == 0
    full = r.nearest(p, trace="full")
    assert full.type == r.pieces[full.piece].type == loc.type
    # pieces at hand answer whatever trace says (with their index)
    assert r.nearest(p).piece == full.piece == r.nearest(p, trace="none").piece


def test_corner_answers_take_a_piece_meeting_there():
    """Beyond a corner of the region (the nearest point has a range of normals) no piece lies in
    the windows; they are widened and the answer is the corner, typed by a piece that ends there."""
    found = 0
    for k, i in [(8, 2), (12, 0)]:
        c = random_wide_stance(np.random.default_rng([31, k, i]), k)
        r = poise.region(c, method="numeric")
        size = _size(r)
        pts = _queries_of(r, np.random.default_rng([31, k, i, 1]))[2::3]  # the outside ones
        local = [r.nearest(p) for p in pts]
        for p, a in zip(pts, local):
            b = r.nearest(p, trace="full")
            assert abs(np.linalg.norm(p - a.point) - np.linalg.norm(p - b.point)) <= 2e-7 * size
            meet = [q.type for q in r.pieces
                    if np.linalg.norm(q.points[[0, -1]] - b.point, axis=1).min() <= 1e-9 * size]
            if len(meet) >= 2:  # a corner: either piece's type
                found += 1
                assert a.type in meet
            else:
                assert a.type == b.type
    assert found >= 1
