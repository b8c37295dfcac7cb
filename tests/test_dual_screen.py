"""Batched point tests over one stance, screened by cached Farkas certificates (_dual.screened_tests).

Each strict certificate found for one CoM is an outer half-plane of the CoM plane; the screen
must give exactly the answers the route certifies point by point, checked here against one-by-one
calls, against Clarabel (the general route), against the certified polygons of the numeric
region (points 1e-8 of the stance size inside and outside), and the two routes (numba, numpy)
against each other.
"""

import numpy as np
import pytest
from _oracles import general_route_feasible

import poise
from poise import _dual
from poise._conic import ForceModel
from poise.equilibrium import _SCREEN_MIN_BATCH, FEASIBILITY_TOL, _plain, _rhs
from poise.testing import random_wide_stance


def _stances(seed, ks=(3, 4, 6, 8, 12)):
    rng = np.random.default_rng(seed)
    return [random_wide_stance(rng, k) for k in ks]


def _around(c, n, rng, pad=0.3):
    lo, hi = c.points[:, :2].min(axis=0), c.points[:, :2].max(axis=0)
    p = pad * (hi - lo).max()
    return rng.uniform(lo - p, hi + p, size=(n, 2))


def _far(c, n, rng):
    """CoMs 2 to 100 stance sizes from the contacts' centroid, in every direction."""
    ang = rng.uniform(0, 2 * np.pi, n)
    dist = c.scale * np.exp(rng.uniform(np.log(2.0), np.log(100.0), n))
    return c.points[:, :2].mean(axis=0) + dist[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])


def _boundary_points(c, rng, step=1e-8):
    """CoMs ``step`` stance sizes inside the certified inner polygon and outside the outer one (from
    the numeric region), each certified by the region's margin bounds; returns (points, feasible)."""
    r = poise.region(c, tol=1e-4, method="numeric")
    out = []
    for poly, sign in ((r.inner, -1.0), (r.outer, 1.0)):
        mid = poly.mean(axis=0)
        # vertices and edge midpoints, pushed along the ray from the polygon's centroid
        cand = np.vstack([poly, 0.5 * (poly + np.roll(poly, -1, axis=0))])
        ray = cand - mid
        out.append(cand + sign * step * c.scale * ray / np.linalg.norm(ray, axis=1, keepdims=True))
    inside, outside = out
    lower, _ = r.margin_bounds(inside)
    _, upper = r.margin_bounds(outside)
    assert (lower > 0).all() and (upper < 0).all()  # the test's premise: certified both ways
    pts = np.vstack([inside, outside])
    truth = np.concatenate([np.ones(len(inside), dtype=bool), np.zeros(len(outside), dtype=bool)])
    perm = rng.permutation(len(pts))
    return pts[perm], truth[perm]


def _batch(c, pts):
    """The screened batch, checked to be screened (at least twice the screen's threshold)."""
    assert len(pts) >= 2 * _SCREEN_MIN_BATCH
    return poise.equilibrium(c, pts)


@pytest.mark.parametrize("seed", [21, 22])
def test_screened_batch_equals_one_by_one_and_clarabel(seed):
    rng = np.random.default_rng(seed)
    for c in _stances(seed):
        edge, truth = _boundary_points(c, rng)
        body = np.vstack([_around(c, 300, rng), _far(c, 100, rng)])
        pts = np.vstack([body, edge])
        res = _batch(c, pts)
        near = np.arange(len(pts)) >= len(body)
        want = np.concatenate([np.zeros(len(body), dtype=bool), truth])
        # the certified truth 1e-8 of the stance size from the boundary: every certified answer
        # (route "dual") is right; the general route may accept a CoM that close outside with
        # residuals within FEASIBILITY_TOL (its documented tolerance), never one inside
        dual = res.route == "dual"
        assert (res.feasible[near & dual] == want[near & dual]).all()
        assert res.feasible[near & want].all()
        loose = near & ~want & res.feasible
        assert (res.residual["cone"][loose] <= FEASIBILITY_TOL).all()
        # one call per CoM: the same answers, the same least-norm forces where both are dual
        for j, p in enumerate(pts):
            one = poise.equilibrium(c, p)
            if one.route == "clarabel" and res.route[j] == "dual" and loose_ok(one, res, j, near[j] and not want[j]):
                continue  # the screen certified a CoM the single call left to the general route's tolerance
            assert one.feasible == res.feasible[j]
            if one.feasible and near[j] and one.route != res.route[j] and "dual" in (one.route, res.route[j]):
                # 1e-8 of the size from the boundary (the numpy route's single calls go to Clarabel):
                # the balancing forces are a sliver there, where Clarabel's polished witness is a valid
                # one but not the least-norm one; the dual route's certified least norm is no larger
                dual_f, other_f = (one.forces, res.forces[j]) if one.route == "dual" else (res.forces[j], one.forces)
                assert np.linalg.norm(dual_f) <= np.linalg.norm(other_f) * (1 + 1e-6)  # (Clarabel: to 1e-8)
            elif one.feasible:
                tol = 1e-12 if (one.route == res.route[j] == "dual") else 1e-4
                assert np.allclose(one.forces, res.forces[j], atol=tol, rtol=0)
            else:
                assert np.isnan(res.forces[j]).all() and np.isnan(res.residual["force"][j])
        # Clarabel on the uniform and far CoMs (near-boundary ones are left to the certified truth)
        assert (res.feasible[: len(body)] == general_route_feasible(c, body)).all()
        assert (res.route[: len(body)] == "dual").mean() > 0.9


def loose_ok(one, res, j, outside_near):
    """A single call answered feasible by the general route within its tolerance, the batch
    certified infeasible (a screened certificate): allowed only 1e-8 outside the outer polygon."""
    return outside_near and one.feasible and not res.feasible[j] and one.residual["cone"] <= FEASIBILITY_TOL


def test_screened_answers_carry_their_own_farkas_certificates():
    """Every INFEASIBLE answer's y passes the strict check for its own CoM's b, recomputed here
    with the force model's rows in world units; most of them are shared (the screen at work)."""
    rng = np.random.default_rng(23)
    shared_total = 0
    infeasible_total = 0
    for c in _stances(23):
        data = _plain(c)
        pts = np.vstack([_around(c, 400, rng), _far(c, 100, rng)])
        b = _rhs((pts - data.center[:2]) / data.length)
        status, v, y = _dual.screened_tests(data.a[0], b, c.mu)
        model = ForceModel(c, "exact")
        rows = np.vstack([model.force_rows, model.torque_rows])
        no = np.flatnonzero(status == _dual.INFEASIBLE)
        for j in no:
            g = (rows.T @ y[j]).reshape(c.k, 3)
            scale = np.abs(y[j]).max()
            assert b[j] @ y[j] > 1e-11 * np.abs(b[j]).max() * scale
            assert (g[:, 2] + c.mu * np.hypot(g[:, 0], g[:, 1]) < -1e-12 * scale).all()
        assert np.isnan(v[no]).all()
        assert _dual._farkas(np.broadcast_to(data.a, (len(no),) + data.a.shape[1:]), b[no], y[no],
                             np.broadcast_to(c.mu, (len(no), c.k))).all()
        _, counts = np.unique(y[no], axis=0, return_counts=True)
        shared_total += counts[counts > 1].sum()
        infeasible_total += len(no)
    assert infeasible_total > 1000
    assert shared_total > 0.8 * infeasible_total  # most infeasible CoMs were screened, not solved


@pytest.mark.parametrize("compiled", [None, False])
def test_screen_changes_no_answer_of_the_route(compiled):
    """Screened against unscreened, on each route: the same status wherever both decide, the same
    witness forces for feasible CoMs (bit for bit on the compiled route, which solves point by
    point), and the screen decides the points the route left UNKNOWN only as infeasible."""
    rng = np.random.default_rng(24)
    for c in _stances(24):
        data = _plain(c)
        pts = np.vstack([_around(c, 300, rng), _far(c, 60, rng)])
        b = _rhs((pts - data.center[:2]) / data.length)
        m = np.broadcast_to(c.mu, (len(pts), c.k))
        s0, v0, _ = _dual.point_tests(data.a, np.zeros(len(pts), dtype=np.int64), b, m, compiled=compiled)
        s1, v1, _ = _dual.screened_tests(data.a[0], b, c.mu, compiled=compiled)
        both = (s0 >= 0) & (s1 >= 0)
        assert both.mean() > 0.95 and (s0[both] == s1[both]).all()
        assert (s1[(s0 == _dual.UNKNOWN) & (s1 >= 0)] == _dual.INFEASIBLE).all()
        yes = (s0 == 1) & (s1 == 1)
        if compiled is None and _dual_kernel_available():
            assert np.array_equal(v0[yes], v1[yes])
        else:
            assert np.allclose(v0[yes], v1[yes], atol=1e-12, rtol=0)


def test_numba_and_numpy_screens_agree():
    if not _dual_kernel_available():
        pytest.skip("numba not installed (the poise[fast] extra)")
    rng = np.random.default_rng(25)
    for c in _stances(25):
        data = _plain(c)
        pts = np.vstack([_around(c, 300, rng), _far(c, 60, rng)])
        b = _rhs((pts - data.center[:2]) / data.length)
        s1, v1, _ = _dual.screened_tests(data.a[0], b, c.mu, compiled=None)
        s2, v2, _ = _dual.screened_tests(data.a[0], b, c.mu, compiled=False)
        both = (s1 >= 0) & (s2 >= 0)
        assert both.mean() > 0.95 and (s1[both] == s2[both]).all()
        yes = both & (s1 == 1)
        assert np.allclose(v1[yes], v2[yes], atol=1e-8)


def test_order_and_schedule_do_not_change_answers():
    """A gridded (sorted) batch, a shuffled one and any block schedule give the same answers."""
    rng = np.random.default_rng(26)
    c = _stances(26, ks=(8,))[0]
    data = _plain(c)
    lo, hi = c.points[:, :2].min(axis=0), c.points[:, :2].max(axis=0)
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 25), np.linspace(lo[1], hi[1], 25))
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    b = _rhs((pts - data.center[:2]) / data.length)
    ref, _, _ = _dual.screened_tests(data.a[0], b, c.mu, first=len(pts))  # one block: no screen
    for first, growth, cache in ((1, 2, 4), (16, 2, 512), (50, 3, 1)):
        s, _, _ = _dual.screened_tests(data.a[0], b, c.mu, first=first, growth=growth, cache=cache)
        both = (s >= 0) & (ref >= 0)
        assert (s[both] == ref[both]).all()
    perm = rng.permutation(len(pts))
    s, _, _ = _dual.screened_tests(data.a[0], b[perm], c.mu)
    both = (s >= 0) & (ref[perm] >= 0)
    assert (s[both] == ref[perm][both]).all()


def _dual_kernel_available():
    from poise._dual_kernel import kernel

    return kernel() is not None


def test_equilibrium_screens_batches_from_the_threshold_on(monkeypatch):
    """poise.equilibrium hands a batch of _SCREEN_MIN_BATCH CoMs or more to the screen, smaller ones
    straight to the route; the answers are the screen's."""
    calls = []
    real = _dual.screened_tests

    def spy(*args, **kw):
        out = real(*args, **kw)
        calls.append(out[0])
        return out

    monkeypatch.setattr(_dual, "screened_tests", spy)
    rng = np.random.default_rng(27)
    c = _stances(27, ks=(6,))[0]
    small = _around(c, _SCREEN_MIN_BATCH - 1, rng)
    poise.equilibrium(c, small)
    assert not calls
    pts = _around(c, 200, rng)
    res = poise.equilibrium(c, pts)
    assert len(calls) == 1
    status = calls[0]
    decided = status >= 0
    assert (res.feasible[decided] == (status[decided] == _dual.FEASIBLE)).all()


def test_general_route_accepts_every_certified_inside_point_near_the_boundary():
    # the general route alone (Clarabel and the friction-reserve program, no dedicated route), on
    # the CoMs 1e-8 of the stance inside the boundary that the screen test draws: every one is
    # inside the region's certified inner polygon, so it must be accepted. (At tight tolerances of
    # 1e-12 with Clarabel's default KKT ratio, one of seed 22's was rejected: its reserve answer
    # claimed 1.6e-9 with forces 4.8e-8 outside a cone: with POISE_NUMBA=0, whose regions give
    # these points.)
    for seed in (21, 22):
        rng = np.random.default_rng(seed)
        for c in _stances(seed):
            edge, truth = _boundary_points(c, rng)
            inside = edge[truth]
            lower, _ = poise.region(c).margin_bounds(inside)
            inside = inside[lower > 0]
            n = len(inside)
            feas = general_route_feasible(c, inside)
            assert feas.all(), f"{(~feas).sum()} of {n} certified inside points rejected"
