"""The closed-form start of the iterative projection (poise._start) against independent computations:
the point test, Clarabel's support values, and the certificates' own algebra."""

import warnings

import numpy as np
import pytest
from conftest import flat

import poise
from poise import _polygon, projection
from poise._oracle import _oracle
from poise._start import DUAL_MARGIN, closed_form_start, edge_certificate
from poise.testing import random_stance, random_tame_tripod, random_wide_stance, random_wide_tripod


def _stances():
    out = []
    for i in range(12):
        out.append(random_wide_tripod(np.random.default_rng([5, 3, i])))
        out.append(random_tame_tripod(np.random.default_rng([5, 30, i])))
    for k in (4, 5, 6, 8):
        for i in range(6):
            out.append(random_wide_stance(np.random.default_rng([5, k, i]), k))
            out.append(random_stance(np.random.default_rng([5, 10 * k, i]), k))
    return out


STANCES = _stances()


def _start(c):
    o = _oracle(c, "exact", 16, solver="clarabel")
    return o, closed_form_start(o)


def _world_xy(o, xy):
    return o.norm.xy_to_world(xy)


def test_the_start_exists_and_uses_certified_edges_on_the_sample():
    used = [_start(c)[1].certified.sum() for c in STANCES]
    assert all(s is not None for s in (_start(c)[1] for c in STANCES[:4]))
    # the sample exercises both branches: edges certified in closed form and edges left to Clarabel
    assert sum(used) >= 20
    assert sum(len(_start(c)[1].open_theta) for c in STANCES) >= 20


@pytest.mark.parametrize("idx", range(0, len(STANCES), 3))
def test_witness_forces_balance_the_weight_inside_their_cones(idx):
    c = STANCES[idx]
    o, s = _start(c)
    for xy, f in zip(_world_xy(o, s.xy), s.forces):
        # eq. 1 in world coordinates, unit weight: sum f = e, sum x_i x f_i = (y, -x, 0)
        assert np.abs(f.sum(axis=0) - [0, 0, 1]).max() <= 1e-12
        tau = np.cross(c.points, f).sum(axis=0)
        assert np.abs(tau - [xy[1], -xy[0], 0.0]).max() <= 1e-12 * max(1.0, float(np.abs(c.points).max()))
        fn = np.einsum("ij,ij->i", f, c.normals)
        ft = np.linalg.norm(f - fn[:, None] * c.normals, axis=1)
        assert (ft <= c.mu * fn).all() and (fn >= 0).all()
        # all but the two contacts of the edge lift
        assert (np.linalg.norm(f, axis=1) > 0).sum() <= 2


@pytest.mark.parametrize("idx", range(1, len(STANCES), 3))
def test_inner_points_pass_the_point_test(idx):
    c = STANCES[idx]
    o, s = _start(c)
    if not len(s.xy):
        return
    pts = _world_xy(o, s.xy)
    # the end points lie on the region's boundary, where a point test decides by rounding: test
    # them a hair (1e-8 of the stance size) towards their centroid, feasible by convexity (at 1e-9
    # the point test's answer can depend on the Clarabel release: see test_equilibrium.py)
    centre = pts.mean(axis=0)
    step = centre - pts
    nrm = np.linalg.norm(step, axis=1, keepdims=True)
    inward = pts + np.where(nrm > 0, step / np.maximum(nrm, 1e-300), 0.0) * np.minimum(nrm, 1e-8 * c.scale)
    res = poise.equilibrium(c, inward)
    assert np.all(res.feasible)


@pytest.mark.parametrize("idx", range(2, len(STANCES), 3))
def test_no_closed_form_bound_is_below_clarabels_support_value(idx):
    c = STANCES[idx]
    o, s = _start(c)
    if not len(s.theta):
        return
    d = np.column_stack([np.cos(s.theta), np.sin(s.theta)])
    ref = _oracle(c, "exact", 16, solver="clarabel").query_many(d)
    assert all(st == "optimal" for st in ref.status)
    # Clarabel's polished maximizer is feasible (to the rounding of its balance projection, about
    # 1e-11 of the stance size), so d . p <= h(d) <= the closed-form bound
    hd = np.einsum("ij,ij->i", d, ref.xy)
    assert (hd <= s.upper + 1e-10).all()
    # and the bound is tight: the segment's ends reach it
    assert np.abs(ref.upper - s.upper).max() <= 1e-7


def test_where_the_certificate_fails_the_region_can_cross_the_edge_line():
    """The dual test is not vacuous: among edges it rejects, Clarabel finds CoMs past the edge."""
    crossed = 0
    for c in STANCES:
        o, s = _start(c)
        p = (c.points - o.norm.center) / o.norm.length
        for i, j in s.edges.tolist():
            ok, theta, bound, _, margin = edge_certificate(p, c.normals, c.mu, c.tangent_s, c.tangent_t, i, j)
            d = np.array([[np.cos(theta), np.sin(theta)]])
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                ref = _oracle(c, "exact", 16, solver="clarabel").query_many(d)
            if ref.status[0] == "unbounded" or (ref.status[0] == "optimal" and float(d[0] @ ref.xy[0]) > bound + 1e-9):
                assert not ok and margin < DUAL_MARGIN
                crossed += 1
    assert crossed >= 3


@pytest.mark.parametrize("idx", range(0, len(STANCES), 4))
def test_the_dual_vector_is_dual_feasible_and_gives_the_bound(idx):
    """Check the certificate's algebra with the force model's own rows: per contact, the dual
    vector B_c^T y - Psi_c^T d lies in the dual cone {g : g_n >= mu |g_t|}, and y . target is d . x~_i."""
    c = STANCES[idx]
    o, s = _start(c)
    model = o.model
    p = (c.points - o.norm.center) / o.norm.length
    for i, j in s.edges.tolist():
        ok, theta, bound, y, _ = edge_certificate(p, c.normals, c.mu, c.tangent_s, c.tangent_t, i, j)
        d = np.array([np.cos(theta), np.sin(theta)])
        g = (model.balance.T @ y - model.psi.T @ d).reshape(c.k, 3)  # local (s, t, n) per contact
        assert abs(y @ model.target - bound) <= 1e-15
        assert np.abs(g[[i, j]]).max() <= 1e-14
        feasible = g[:, 2] - c.mu * np.hypot(g[:, 0], g[:, 1]) >= -1e-14
        if ok:
            assert feasible.all()
        else:
            assert not (g[:, 2] - c.mu * np.hypot(g[:, 0], g[:, 1]) >= DUAL_MARGIN - 1e-14).all()


@pytest.mark.parametrize("seed", range(3))
def test_flat_ground_is_answered_without_a_conic_solve(seed):
    rng = np.random.default_rng(seed)
    k = [3, 5, 8][seed]
    c = flat(rng.uniform(-1, 1, size=(k, 2)), mu=rng.uniform(0.05, 1.0), z=rng.uniform(-1, 1))
    r = poise.project(c, tol=1e-6)
    sp = c.support_polygon
    assert r.status == "bounded" and r.converged and r.n_solves == 0
    assert _polygon.hausdorff(r.inner, sp) <= 1e-12 * c.scale and _polygon.hausdorff(sp, r.outer) <= 1e-12 * c.scale
    assert r.gap <= 1e-12
    # each edge's middle is a vertex where only the edge's two contacts carry weight (the labels of
    # a two-contact segment), as an interior-point oracle would report it
    hull = _polygon.hull_indices(c.points[:, :2])
    for i, j in zip(hull, np.roll(hull, -1)):
        mid = 0.5 * (c.points[i, :2] + c.points[j, :2])
        v = min(r.vertices, key=lambda v: float(np.linalg.norm(v.xy - mid)))
        assert np.linalg.norm(v.xy - mid) <= 1e-12 * c.scale
        assert set(v.lift) == set(range(c.k)) - {int(i), int(j)}


def test_not_applicable_where_the_program_has_more_terms():
    base = flat([[0, 0], [1, 0], [0, 1]])
    limited = poise.Contacts(base.points, base.normals, base.mu, max_normal_force=[0.6, 0.6, 0.6])
    soft = poise.Contacts(base.points, base.normals, base.mu, torsional=[0.01, 0.01, 0.01])
    for c in (limited, soft):
        assert closed_form_start(_oracle(c, "exact", 16)) is None
        r = poise.project(c, tol=1e-4)
        assert r.status == "bounded" and r.n_solves > 0
    assert closed_form_start(_oracle(base, "exact", 16, box=np.array([[-1.0, -1.0], [2.0, 2.0]]))) is None


@pytest.mark.parametrize("idx", range(0, len(STANCES), 5))
def test_the_region_is_the_same_with_the_fixed_start(idx, monkeypatch):
    c = STANCES[idx]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        a = poise.project(c, tol=1e-5)
        monkeypatch.setattr(projection, "_USE_CLOSED_FORM_START", False)
        b = poise.project(c, tol=1e-5)
    assert a.status == b.status
    if a.status == "bounded":
        # each region's inner polygon lies in the other's outer one
        assert _polygon.distance_to_polygon(b.outer, a.inner).max() <= 1e-9 * c.scale
        assert _polygon.distance_to_polygon(a.outer, b.inner).max() <= 1e-9 * c.scale


def test_hull_indices_match_qhull():
    rng = np.random.default_rng(3)
    for _ in range(50):
        pts = rng.uniform(-1, 1, size=(rng.integers(3, 13), 2))
        idx = _polygon.hull_indices(pts)
        ref = _polygon.convex_hull(pts)
        assert len(idx) == len(ref)
        assert _polygon.area(pts[idx]) > 0  # counter-clockwise
        assert _polygon.hausdorff(pts[idx], ref) <= 1e-15 and _polygon.hausdorff(ref, pts[idx]) <= 1e-15
    assert _polygon.hull_indices(np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])) is None
