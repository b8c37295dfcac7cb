"""The compiled fast path of the numeric region (poise._coarse, poise._coarse_kernel) against
independent computations: the existing route (the oracle), the exact point test, Clarabel's support
values, and the certificates' own algebra (witness forces balance the weight inside their cones;
every outer line holds)."""

import warnings

import numpy as np
import pytest
from _subprocess import run_py

import poise
from poise import _coarse, _coarse_kernel, projection
from poise._oracle import _oracle
from poise.testing import random_wide_stance, random_wide_tripod

needs_kernel = pytest.mark.skipif(_coarse_kernel.kernel() is None, reason="numba missing or disabled")


def _stances():
    out = [random_wide_tripod(np.random.default_rng([5, 3, i])) for i in range(4)]
    for k in (4, 6, 8, 12):
        out += [random_wide_stance(np.random.default_rng([5, k, i]), k) for i in range(5)]
    return out


STANCES = _stances()


def _both(c, tol, monkeypatch, **kw):
    """(fast-path region or None if it fell back, existing route's region)."""
    before = _coarse.COUNTS.get("fast", 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fast = poise.region(c, method="numeric", tol=tol, **kw)
        took = _coarse.COUNTS.get("fast", 0) > before
        monkeypatch.setattr(projection, "_USE_FAST_PATH", False)
        old = poise.region(c, method="numeric", tol=tol, **kw)
        monkeypatch.setattr(projection, "_USE_FAST_PATH", True)
    return (fast if took else None), fast, old


def _inside(poly, pts, eps):
    """Whether points lie in a ccw convex polygon, up to ``eps`` [m]."""
    a, b = poly, np.roll(poly, -1, axis=0)
    e = b - a
    ln = np.hypot(e[:, 0], e[:, 1])
    cross = (e[None, :, 0] * (pts[:, None, 1] - a[None, :, 1]) - e[None, :, 1] * (pts[:, None, 0] - a[None, :, 0]))
    return (cross / ln[None, :] >= -eps).all(axis=1)


def _check_witnesses(c, region):
    """Every support point's forces balance the weight at its CoM and lie in their cones."""
    v = region.vertices
    f = np.asarray(v.forces)
    xy = np.asarray(v.xy)
    assert np.abs(f.sum(axis=1) - [0.0, 0.0, 1.0]).max() < 1e-9
    tau = np.cross(c.points[None], f).sum(axis=1)  # (n, 3): W (y, -x, 0)
    assert np.abs(tau[:, 0] - xy[:, 1]).max() < 1e-9 * max(1.0, c.scale)
    assert np.abs(tau[:, 1] + xy[:, 0]).max() < 1e-9 * max(1.0, c.scale)
    assert np.abs(tau[:, 2]).max() < 1e-9 * max(1.0, c.scale)
    fn = np.einsum("nkc,kc->nk", f, c.normals)
    ft = np.linalg.norm(f - fn[..., None] * c.normals[None], axis=2)
    assert (ft <= c.mu[None] * fn + 1e-12).all()


@needs_kernel
@pytest.mark.parametrize("tol", [1e-2, 1e-3, 1e-4])
def test_fast_path_gives_the_existing_routes_certified_answer(tol, monkeypatch):
    """On wide stances (k = 3..12) the fast path answers most, with the same status, a certified gap
    within tol, inner inside outer, and certified area brackets that overlap the existing route's
    (both contain the true region); each one's support points lie in the other's outer polygon."""
    taken = 0
    for c in STANCES:
        fast, got, old = _both(c, tol, monkeypatch)
        assert got.status == old.status
        if fast is None:
            continue
        taken += 1
        assert fast.status == "bounded" and fast.converged
        assert fast.gap <= tol
        eps = 1e-9 * c.scale
        assert _inside(fast.outer, fast.inner, eps).all()
        assert fast.area <= old.area_outer * (1 + 1e-9) and old.area <= fast.area_outer * (1 + 1e-9)
        assert abs(fast.area - old.area) <= 2 * tol * old.area
        assert _inside(fast.outer, np.asarray(old.vertices.xy), eps).all()
        assert _inside(old.outer, np.asarray(fast.vertices.xy), eps).all()
    assert taken >= 0.8 * len(STANCES)


@needs_kernel
def test_fast_path_witness_forces_and_outer_lines_hold():
    """Witness forces balance and lie in the cones to round-off; the exact point test finds the
    inner polygon's points feasible and points just outside the outer polygon infeasible."""
    rng = np.random.default_rng(3)
    for c in STANCES[::3]:
        before = _coarse.COUNTS.get("fast", 0)
        r = poise.region(c, method="numeric", tol=1e-2)
        if _coarse.COUNTS.get("fast", 0) == before:
            continue
        _check_witnesses(c, r)
        w = rng.dirichlet(np.ones(len(r.inner)), size=20)
        inner_pts = w @ r.inner
        assert poise.equilibrium(c, inner_pts).feasible.all()
        ctr = r.outer.mean(axis=0)
        out_pts = r.outer + 1e-6 * c.scale * (r.outer - ctr) / np.linalg.norm(r.outer - ctr, axis=1)[:, None]
        assert not poise.equilibrium(c, out_pts).feasible.any()


@needs_kernel
def test_barrier_matches_clarabels_support_value():
    """The kernel's log-barrier on the support program's dual, from its phase I: a strictly feasible
    dual (every contact's dual inside its dual cone), a bound within its duality gap of Clarabel's support
    value and never below its primal value, and primal forces that balance the weight in their cones."""
    _coarse_kernel.kernel()
    for c in STANCES[4::4]:
        o = _oracle(c, "exact", 16, solver="clarabel")
        nw = _oracle(c, "exact", 16).newton
        k = c.k
        for t in np.linspace(0.3, 6.0, 5):
            d = np.array([np.cos(t), np.sin(t)])
            cq = np.tensordot(d, nw.psi_blocks, axes=([0], [1]))
            y = np.empty(4)
            f = np.empty((k, 3))
            b = o.query_many(d[None])
            if b.status[0] != "optimal":
                continue
            assert _coarse_kernel._p1j(cq, nw.bal_blocks, nw.mu, y)
            assert _coarse_kernel._bj(y, cq, nw.bal_blocks, nw.mu, nw.target, 1e-10, f, False)
            g = np.einsum("krj,r->kj", nw.bal_blocks, y) - cq
            assert (g[:, 2] > nw.mu * np.hypot(g[:, 0], g[:, 1])).all()
            primal = float((cq * f).sum())
            assert y[2] >= float(b.xy[0] @ d) - 1e-9
            # (at most the barrier's gap: 1e-10, or where its Newton systems become too
            # ill-conditioned, GAP_FALLBACK_FACTOR times that)
            worst = _coarse_kernel.GAP_FALLBACK_FACTOR * 1e-10
            assert abs(y[2] - float(b.xy[0] @ d)) < worst
            assert 0 <= y[2] - primal < worst
            assert np.abs(np.einsum("krj,kj->r", nw.bal_blocks, f) - nw.target).max() < 1e-12
            assert (np.hypot(f[:, 0], f[:, 1]) <= nw.mu * f[:, 2] + 1e-12).all()


@needs_kernel
def test_stances_out_of_the_fast_paths_reach_take_the_existing_route(monkeypatch):
    """Force limits, soft fingers, pyramids and the Clarabel-only solver never take the fast path,
    and give the existing route's answer; a fine tolerance takes only its start."""
    c = STANCES[5]
    limited = poise.Contacts(c.points, c.normals, c.mu, max_normal_force=np.full(c.k, 0.8))
    soft = poise.Contacts(c.points, c.normals, c.mu, torsional=np.full(c.k, 0.01))
    cases = [(limited, {}), (soft, {}), (c, {"cone": "pyramid-inner", "sides": 8}), (c, {"solver": "clarabel"})]
    for cc, kw in cases:
        fast, got, old = _both(cc, 1e-2, monkeypatch, **kw)
        assert fast is None
        assert got.status == old.status
        np.testing.assert_allclose(got.area, old.area, rtol=1e-12)
    # (below FAST_TOL_MIN the kernel only starts the refinement: the answer is the existing rounds')
    starts = _coarse.COUNTS.get("start", 0)
    fast, got, old = _both(c, 1e-6, monkeypatch)
    assert fast is None and _coarse.COUNTS.get("start", 0) == starts + 1
    assert got.status == old.status and got.gap <= 1e-6
    assert got.area <= old.area_outer * (1 + 1e-9) and old.area <= got.area_outer * (1 + 1e-9)


@needs_kernel
def test_unbounded_and_empty_stances_fall_back(monkeypatch):
    """A stance with no feasible CoM and an unbounded one: the fast path cannot certify a region
    (its Newton and barrier answers need a bounded, nonempty one); the empty stance is reported
    empty, by the interior-point solver's verdict on the existing route's first queries, at both
    tolerances, and the unbounded one by the existing route."""
    flat = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]
    down = poise.Contacts(flat, [[0.0, 0.6, -0.8]] * 4, mu=0.1)  # normals pointing down: nothing holds
    for tol in (1e-2, 1e-6):
        fast, got, old = _both(down, tol, monkeypatch)
        assert fast is None and got.status == old.status == "empty"
    walls = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0.5], [1, 1, 0.5]],
                           [[0, 0, 1], [0, 0, 1], [0, -1, 0.2], [0, -1, 0.2]], mu=0.9)
    fast, got, old = _both(walls, 1e-2, monkeypatch)
    assert got.status == old.status
    if old.status == "unbounded":
        assert fast is None


@needs_kernel
def test_an_empty_stance_is_decided_by_one_solve(monkeypatch):
    """The force set does not depend on the direction: the fast path's first interior-point query
    that finds no balancing forces decides an empty region, as the existing route's 8 do."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import fuzz

    rng = np.random.default_rng(20261218)
    seen = 0
    while seen < 6:
        kind, p, n, mu = fuzz.random_stance(rng)
        if kind != "empty":
            continue
        _fast, got, old = _both(poise.Contacts(p, n, mu), 1e-2, monkeypatch)
        assert got.status == old.status
        assert got.n_solves <= old.n_solves
        if old.status == "empty" and len(n) >= 3:  # (two contacts are on a line: not the fast path's)
            seen += 1
            assert got.n_solves == 1 < old.n_solves


def test_numpy_only_route_takes_the_existing_path(tmp_path):
    """POISE_NUMBA=0: no compiled kernel, so the fast path is never tried; the region is certified."""
    code = (
        "import numpy as np, poise\n"
        "from poise import _coarse\n"
        "from poise.testing import random_wide_stance\n"
        "c = random_wide_stance(np.random.default_rng([5, 6, 0]), 6)\n"
        "poise.load_kernels()\n"
        "r = poise.region(c, method='numeric', tol=1e-2)\n"
        "print(r.status, r.gap <= 1e-2, _coarse.COUNTS.get('fast', 0))\n"
    )
    assert run_py(code, tmp_path, POISE_NUMBA="0").split() == ["bounded", "True", "0"]
