"""Typed boundary pieces for any number of contacts (issue 15, items 1 and 2).

Judged properties: on tame tripods the numeric pieces have the analytic route's types, contacts and
junctions (Theorem 1, an independent computation); for four and six contacts every piece point is a
support point (its forces balance the weight, lie in their cones, and have the piece's active set)
on the certified region's boundary (between project()'s inner and outer polygons); linear pieces are
straight and carry the closed forms (Prop. 2.2, eq. 7-8); the naming follows docs/conventions.md.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

import poise
from poise._conic import cone_residual, to_local
from poise.boundary import analytic_region
from poise.errors import InputError
from poise.pieces import piece_type, trace_pieces, typed_pieces
from poise.testing import random_tame_tripod

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
from census import stance  # noqa: E402  (the census' stance distribution)


def _flat(xy, mu=0.5):
    xy = np.asarray(xy, dtype=float)
    return poise.Contacts(np.column_stack([xy, np.zeros(len(xy))]), [[0, 0, 1]] * len(xy), mu)


def _cyclic_match(a, b):
    """The rotation r with b[r:] + b[:r] == a, or None."""
    if len(a) != len(b):
        return None
    for r in range(len(b)):
        if list(b[r:]) + list(b[:r]) == list(a):
            return r
    return None


def _balance_residual(contacts, forces, xy):
    """|sum f - e| and the torque residual of eq. 4 at CoM xy (unit weight), per point."""
    p = contacts.points
    out = []
    for f, c in zip(forces, xy):
        tot = f.sum(axis=0) - np.array([0.0, 0.0, 1.0])
        com = np.array([c[0], c[1], 0.0])
        tau = np.cross(p - com, f).sum(axis=0)
        # the CoM height does not matter: only the horizontal torque components about the CoM's
        # vertical line, and the vertical torque, must vanish
        out.append(max(np.abs(tot).max(), np.abs(tau).max() / contacts.scale))
    return np.array(out)


def test_piece_type_names():
    assert piece_type(2, 0) == "two-contact"
    assert piece_type(1, 2) == "SSI"
    assert piece_type(0, 3) == "SSS"
    assert piece_type(0, 4) == "R0S4"
    assert piece_type(1, 3) == "R1S3"


def test_flat_square_closed_form():
    """Flat square, mu 0.5: the region is the square itself, four two-contact edges whose ends are
    the feet exactly (Prop. 2.2), each tipping over one edge (the other two feet lift)."""
    c = _flat([[0, 0], [1, 0], [1, 1], [0, 1]])
    tr = trace_pieces(c)
    assert [p.type for p in tr.pieces] == ["two-contact"] * 4
    assert all(tr.linear) and all(tr.closed_form)
    edges = {tuple(p.contacts) for p in tr.pieces}
    assert edges == {(0, 1), (1, 2), (2, 3), (0, 3)}
    for p in tr.pieces:
        i, j = p.contacts
        ends = {tuple(np.round(e, 12)) for e in p.points}
        assert ends == {tuple(c.points[i, :2]), tuple(c.points[j, :2])}
        assert sorted(p.motion["lift"]) == sorted(set(range(4)) - {i, j})
        assert p.motion["roll"] == [i, j] and p.motion["slide"] == []


@pytest.mark.parametrize("seed", range(6))
def test_tripods_match_analytic_route(seed):
    """Types, contacts and junctions agree with Theorem 1's analytic pieces (boundary/assemble.py)."""
    rng = np.random.default_rng(1000 + seed)
    c = random_tame_tripod(rng, min_margin=0.05)
    ar = analytic_region(c)
    if ar.status != "bounded":
        pytest.skip("not a bounded region")
    tr = trace_pieces(c, tol=1e-6)
    a = [(p.type, tuple(p.contacts)) for p in ar.pieces]
    b = [(p.type, tuple(p.contacts)) for p in tr.pieces]
    r = _cyclic_match(a, b)
    assert r is not None, (a, b)
    got = list(tr.pieces[r:]) + list(tr.pieces[:r])
    for p, q in zip(got, ar.pieces):
        assert p.motion == q.motion
        # junctions: the ends of each piece
        assert np.abs(p.points[0] - q.points[0]).max() <= 1e-6 * c.scale
        assert np.abs(p.points[-1] - q.points[-1]).max() <= 1e-6 * c.scale
        for key, d in q.sliding_directions.items():
            if p.type != "SSS":  # (an SSS arc's middle point differs between the two samplings)
                assert np.dot(p.sliding_directions[key], d) > 1 - 1e-6


@pytest.mark.parametrize("k,seed", [(4, 0), (4, 1), (4, 2), (6, 0), (6, 1)])
def test_pieces_are_support_points_with_their_active_set(k, seed):
    rng = np.random.default_rng(seed)
    while True:
        c = stance(rng, k)
        if c.is_tame:
            break
    reg = poise.project(c, tol=1e-7)
    tr = trace_pieces(reg, tol=1e-5)
    _check_pieces(c, reg, tr)


def _check_pieces(c, reg, tr):
    """Every piece point a support point with the piece's active set, on the certified boundary."""
    assert tr.pieces
    size = float(np.ptp(reg.inner, axis=0).max())
    from poise import _polygon

    for p, lin in zip(tr.pieces, tr.linear):
        assert p.points.shape[1] == 2 and len(p.points) >= 2
        # feasible witnesses (eq. 1 and the cones) for the piece's points
        assert _balance_residual(c, p.forces, p.points).max() <= 1e-8
        assert cone_residual(c, p.forces).max() <= 1e-8
        # on the boundary: inside the outer polygon, and not inside the inner one by more than its gap
        assert reg.contains(p.points, polygon="outer").all() or (
            _polygon.distance_to_polygon(reg.outer, p.points).max() <= 1e-9 * size
        )
        assert _polygon.distance_to_polygon(reg.inner, p.points).max() <= reg.hausdorff + 1e-9 * size
        # the active set, read off the forces at the points away from the ends (for a linear piece,
        # the mean of its end forces holds its middle point: eq. 1 is linear and the cones convex)
        # (a curve of two points has none away from its ends: its ends' labels are the junctions')
        loc = to_local(c, p.forces[1:-1] if not lin and len(p.forces) > 2 else 0.5 * (p.forces[:1] + p.forces[-1:]))
        mag = np.linalg.norm(loc, axis=-1)
        for q in p.motion["lift"]:
            assert mag[:, q].max() <= 1e-3
        for q in p.motion["slide"]:
            t = np.hypot(loc[:, q, 0], loc[:, q, 1])
            assert np.abs(t - c.mu[q] * loc[:, q, 2]).max() <= 1e-3 * max(1.0, loc[:, q, 2].max())
        for q in p.motion["roll"] if p.type != "two-contact" else ():
            # (a two-contact segment's contacts roll, tipping about their line, even when one
            # force lies on its cone's boundary all along)
            assert (np.hypot(loc[:, q, 0], loc[:, q, 1]) < c.mu[q] * loc[:, q, 2] * (1 - 1e-4)).all()
        assert set(p.contacts) == set(p.motion["roll"]) | set(p.motion["slide"])
        if lin:
            e = p.points[-1] - p.points[0]
            nrm = np.array([e[1], -e[0]]) / np.linalg.norm(e)
            assert np.abs((p.points - p.points[0]) @ nrm).max() <= 1e-9 * size
        for q, d in p.sliding_directions.items():
            assert abs(np.linalg.norm(d) - 1) < 1e-12 and abs(d @ c.normals[q]) < 1e-9
    # the pieces go around the region: their points' hull matches the certified region
    pts = np.vstack([p.points for p in tr.pieces])
    assert _polygon.distance_to_polygon(reg.inner, pts).max() <= reg.hausdorff + 1e-6 * size


def test_pieces_close_up():
    """Consecutive pieces share their end points (around the whole boundary), to 1e-4 of the
    stance size: a junction next to an answer Newton could not verify is located by the
    interior-point labels only (see docs/conventions.md)."""
    rng = np.random.default_rng(3)
    while True:
        c = stance(rng, 4)
        if c.is_tame:
            break
    ps = typed_pieces(c, tol=1e-5)
    for p, q in zip(ps, ps[1:] + ps[:1]):
        assert np.linalg.norm(p.points[-1] - q.points[0]) <= 1e-4 * c.scale


def test_not_bounded_and_bad_input():
    empty = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[1, 0, 0], [1, 0, 0], [1, 0, 0]], mu=0.1)
    assert typed_pieces(empty) == ()
    reg = poise.project(empty)
    assert typed_pieces(reg) == ()
    with pytest.raises(InputError, match="Region or poise.Contacts"):
        typed_pieces([[0, 0, 0]])
    with pytest.raises(InputError, match="tol"):
        typed_pieces(_flat([[0, 0], [1, 0], [0, 1]]), tol=-1)


def test_docstring_examples():
    import doctest

    import poise.pieces

    result = doctest.testmod(poise.pieces, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0


def _slow_tail_stance():
    """The census' slow k = 6 stance (seed 1, the 268th draw: 157 s and 13018 solves before the
    closed-form ends of its short two-contact segment were ordered, see _closed_form)."""
    rng = np.random.default_rng(1)
    for _ in range(268):
        c = stance(rng, 6)
    assert c.is_tame
    return c


def test_closed_form_ends_keep_the_numeric_order_on_a_short_segment():
    """A two-contact segment shorter than the closed-form matching tolerance: its exact ends
    (Prop. 2.2: the two feet, flat ground) come back in the order of the numeric ends given, both
    ways round (the swapped order handed each neighbouring arc the far end of the segment)."""
    from poise._piece_trace import _closed_form, _Tracer

    c = _flat([[0, 0], [1, 0], [1, 5e-4], [0, 1]])
    tr = _Tracer(c, 1e-5, 20000)
    norm = tr.model.norm
    feet = norm.xy_from_world(c.points[1:3, :2])  # normalized, (2, 2)
    assert np.linalg.norm(feet[1] - feet[0]) < 1e-3  # shorter than _CLOSED_TOL
    tf = 0.0  # the segment x = 1 faces +x
    for order in ((0, 1), (1, 0)):
        numeric = feet[list(order)] + 1e-6  # numeric ends a hair off the exact ones
        xy, forces = _closed_form(tr, (0, 2, 2, 0), numeric, tf)
        assert np.abs(xy - feet[list(order)]).max() < 1e-12
        # each end's force is the whole weight on its own foot
        loaded = [int(np.argmax(np.linalg.norm(f, axis=1))) for f in forces]
        assert loaded == [1 + order[0], 1 + order[1]]


def test_slow_tail_stance_pieces_and_solve_budget():
    """The census' slowest stance: its typed pieces go around the certified region's boundary in
    order, each point a support point with the piece's active set (the checks of
    test_pieces_are_support_points_with_their_active_set), and the Clarabel solves stay within
    the budget of the method: 32 initial queries, and per piece the bisection of one junction from
    the initial step 2 pi / 32 down to THETA_TOL, at most two queries a halving (the points along
    curves come from Newton continuation, with Clarabel only where it fails). Before the fix this
    stance took 13018 solves against a budget of 1210."""
    from poise.pieces import THETA_TOL

    c = _slow_tail_stance()
    reg = poise.project(c, tol=1e-7)
    tr = trace_pieces(reg, tol=1e-5)
    _check_pieces(c, reg, tr)
    # in order: consecutive pieces share their ends (to 1e-4 of the stance, as test_pieces_close_up)
    # and their outward normals turn counter-clockwise, once around
    ps = tr.pieces
    for p, q in zip(ps, ps[1:] + ps[:1]):
        assert np.linalg.norm(p.points[-1] - q.points[0]) <= 1e-4 * c.scale
    th = np.unwrap(np.concatenate([np.arctan2(p.normals[:, 1], p.normals[:, 0]) for p in ps]))
    assert (np.diff(th) >= -1e-9).all()
    assert 2 * np.pi - 1e-3 <= th[-1] - th[0] <= 2 * np.pi
    # the short two-contact segment on feet 0 and 5 (normalized length under _CLOSED_TOL) is there,
    # with its closed-form ends: both feet carry weight, the others none
    seg = [i for i, p in enumerate(ps) if p.type == "two-contact" and tuple(p.contacts) == (0, 5)]
    assert len(seg) == 1 and tr.linear[seg[0]] and tr.closed_form[seg[0]]
    halvings = int(np.ceil(np.log2(2 * np.pi / 32 / THETA_TOL)))
    budget = 32 + 2 * halvings * len(ps)
    assert tr.n_solves <= budget, (tr.n_solves, budget)


@pytest.mark.parametrize("k,seed,draw", [(4, 0, 26), (6, 1, 219)])
def test_no_pieces_inside_a_segment(k, seed, draw):
    """Census stances where Clarabel's answers a hair off an SSI segment's normal landed inside
    the segment (its objective is flat along it): the neighbouring arc was sent back along the
    segment, leaving a curve at a single normal and the segment in two parts. Each linear piece is
    one piece, each curve turns its normal, and the pieces are support points in order."""
    rng = np.random.default_rng(seed)
    for _ in range(draw):
        c = stance(rng, k)
    reg = poise.project(c, tol=1e-7)
    tr = trace_pieces(reg, tol=1e-5)
    _check_pieces(c, reg, tr)
    seen = set()
    for p, lin in zip(tr.pieces, tr.linear):
        th = np.unwrap(np.arctan2(p.normals[:, 1], p.normals[:, 0]))
        if lin:
            key = (p.type, tuple(p.contacts), round(float(th[0]), 6))
            assert key not in seen
            seen.add(key)
        else:
            assert th[-1] - th[0] > 1e-6, (p.type, p.contacts, th[-1] - th[0])
    for p, q in zip(tr.pieces, tr.pieces[1:] + tr.pieces[:1]):
        assert np.linalg.norm(p.points[-1] - q.points[0]) <= 1e-4 * c.scale
