"""The compiled Newton kernel, the active-set repair and the Newton-first support queries, against
independent computations: the numpy Newton route, Clarabel's support values and the certificates'
own algebra (witness forces balance the weight inside their cones; every outer line holds)."""

import warnings

import numpy as np
import pytest

import poise
from poise import _newton_kernel
from poise._conic import LIFT, SLIDE, STICK
from poise._oracle import _oracle
from poise.testing import random_wide_stance, random_wide_tripod

needs_kernel = pytest.mark.skipif(_newton_kernel.kernel() is None, reason="numba missing or disabled")


def _stances():
    out = [random_wide_tripod(np.random.default_rng([7, 3, i])) for i in range(4)]
    for k in (4, 6, 8):
        out += [random_wide_stance(np.random.default_rng([7, k, i]), k) for i in range(3)]
    return out


STANCES = _stances()


def _seeded_queries(c, n=24):
    """Clarabel answers in ``n`` directions and, between consecutive ones, a query seeded by the
    first answer's pattern and forces (the projection's seeds): (oracle, dirs, patterns, y0, f0)."""
    o = _oracle(c, "exact", 16, solver="clarabel")
    t = 0.1 + 2 * np.pi * np.arange(n) / n
    b = o.query_many(np.column_stack([np.cos(t), np.sin(t)]))
    ok = np.array([s == "optimal" for s in b.status])
    o.newton = _oracle(c, "exact", 16).newton
    pat = o.newton.patterns(b.local, 1e-4, 1e-3)
    tm = t + np.pi / n
    return o, np.column_stack([np.cos(tm), np.sin(tm)])[ok], pat[ok], b.y[ok], b.local[ok]


@needs_kernel
@pytest.mark.parametrize("c", STANCES, ids=lambda c: f"k{c.k}")
def test_kernel_agrees_with_the_numpy_route(c):
    o, d, pat, y0, f0 = _seeded_queries(c)
    nw = o.newton
    ok_k, y_k, v_k = nw.solve_many(d, pat, y0, f0, repairs=0)
    for p in np.unique(pat, axis=0):
        rows = np.flatnonzero((pat == p).all(axis=1))
        if (p < 0).any():
            assert not ok_k[rows].any()
            continue
        nw.use_kernel = False
        ok_n, y_n, v_n = nw.solve(d[rows], tuple(p.tolist()), y0[rows], f0[rows].reshape(len(rows), c.k, 3))
        nw.use_kernel = True
        # same verdict (a query a hair from a verification margin may differ: allow one)
        assert (ok_n != ok_k[rows]).sum() <= 1
        both = ok_n & ok_k[rows]
        assert np.allclose(v_n[both], v_k[rows][both], atol=1e-9)
        assert np.allclose(y_n[both], y_k[rows][both], atol=1e-9)


def _check_optimal(o, d, v, y):
    """An answer the kernel accepted is optimal: balanced forces in the cones, and Clarabel's
    support value in that direction (an independent solve) matches ``d . Psi v``."""
    model = o.model
    k = model.k
    assert np.allclose(v @ model.balance.T, model.target, atol=1e-11)
    f = v.reshape(-1, k, 3)
    assert (o.contacts.mu * f[..., 2] - np.hypot(f[..., 0], f[..., 1]) >= -1e-12).all()
    ref = _oracle(o.contacts, "exact", 16, solver="clarabel").query_many(d)
    val = np.einsum("ij,ij->i", d, v @ model.psi.T)
    assert np.allclose(val, np.einsum("ij,ij->i", d, ref.xy), atol=1e-7)
    assert (val <= ref.upper + 1e-9).all()


@needs_kernel
@pytest.mark.parametrize("c", STANCES, ids=lambda c: f"k{c.k}")
def test_repaired_answers_are_optimal(c):
    """Seeds with a deliberately wrong pattern (the first sliding contact of the seed's pattern
    lifted instead): whatever the repair rule then accepts is the optimum (checked against Clarabel)."""
    o, d, pat, y0, f0 = _seeded_queries(c)
    wrong = pat.copy()
    rows = np.flatnonzero((pat == SLIDE).any(axis=1))
    wrong[rows, np.argmax(pat[rows] == SLIDE, axis=1)] = LIFT
    ok0, _, _ = o.newton.solve_many(d, wrong, y0, f0, repairs=0)
    ok, y, v = o.newton.solve_many(d, wrong, y0, f0, repairs=3)
    assert (ok >= ok0).all()  # repairs never lose an answer
    if ok.any():
        _check_optimal(o, d[ok], v[ok], y[ok])


def test_repair_rule_moves_each_violated_contact():
    """The numpy active-set rule on a hand-made iterate: a lifted contact with its dual outside
    the dual cone slides, a slide with negative normal force lifts, a stick outside its cone slides."""
    c = random_wide_stance(np.random.default_rng([7, 4, 0]), 4)
    nw = _oracle(c, "exact", 16).newton
    d = np.array([[1.0, 0.0]])
    y = np.zeros((1, 4))
    # duals g_i = B_i^T y - c_i: with y = 0 they are -c_i; the pattern's rule reads them off
    g = -np.tensordot(d, nw.psi_blocks, axes=([1], [1]))[0]
    dual_in = g[:, 2] / nw.mu - np.hypot(g[:, 0], g[:, 1])
    v = np.zeros((1, 4, 3))
    v[0, 1] = [0.0, 0.0, -0.1]  # slide with a negative normal force
    v[0, 2] = [1.0, 0.0, 0.1]  # stick outside its cone
    pattern = (LIFT, SLIDE, STICK, LIFT)
    new = nw.repair(d, pattern, y, v.reshape(1, -1))[0]
    if (new >= 0).all():
        assert new[1] == LIFT and new[2] == SLIDE
        for i in (0, 3):
            assert new[i] == (SLIDE if dual_in[i] < 0 else LIFT)


@pytest.mark.parametrize("c", STANCES[::2], ids=lambda c: f"k{c.k}")
def test_region_certificates_with_and_without_the_kernel(c, monkeypatch):
    """The region with the compiled kernel and with numpy only: both certified (inner vertices
    feasible with their witness forces, every outer line above every vertex), both within tol,
    and each inner polygon inside the other's outer one."""
    out = {}
    for use in (True, False):
        monkeypatch.setattr(_newton_kernel, "_STATE", {"tried": True, "kernel": _newton_kernel.kernel() if use else None})
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = poise.region(c, method="numeric", tol=1e-6)
        out[use] = r
        if r.status != "bounded":
            continue
        pts = r.vertices.xy
        f = r.vertices.forces
        assert np.allclose(f.sum(axis=1), [0, 0, 1], atol=1e-12)
        tau = np.cross(c.points[None], f).sum(axis=1)
        assert np.allclose(np.column_stack([-tau[:, 1], tau[:, 0]]), pts, atol=1e-12 * c.scale)
        fn = np.einsum("nij,ij->ni", f, c.normals)
        ft = np.linalg.norm(f - fn[..., None] * c.normals[None], axis=2)
        assert (ft <= c.mu * fn + 1e-13).all()
        assert (pts @ r.vertices.direction.T <= r.vertices.upper[None, :] + 1e-13 * c.scale).all()
        assert r.gap <= 1e-6
    a, b = out[True], out[False]
    assert a.status == b.status
    if a.status == "bounded":
        from poise import _polygon

        assert _polygon.distance_to_polygon(b.outer, a.inner).max() <= 1e-9 * c.scale
        assert _polygon.distance_to_polygon(a.outer, b.inner).max() <= 1e-9 * c.scale


@pytest.mark.skipif(__import__("poise._hull_kernel", fromlist=["kernel"]).kernel() is None, reason="numba missing or disabled")
def test_compiled_graham_scan_matches_the_python_loop(monkeypatch):
    """The compiled scan of star_hull_indices returns the same indices as the Python loop, on
    finely sampled boundaries with rounding-level wiggles (where exact signs matter)."""
    from poise import _hull_kernel, _polygon

    rng = np.random.default_rng(3)
    for _ in range(100):
        n = int(rng.integers(3, 300))
        th = np.sort(rng.uniform(0, 2 * np.pi, n))
        r = 1 + rng.uniform(-1, 1, n) * 10.0 ** rng.uniform(-16, -1)
        pts = np.column_stack([r * np.cos(th), r * np.sin(th)]) * 10.0 ** rng.uniform(-6, 3)
        fast = _polygon.star_hull_indices(pts, np.zeros(2))
        monkeypatch.setattr(_hull_kernel, "_STATE", {"tried": True, "kernel": None})
        slow = _polygon.star_hull_indices(pts, np.zeros(2))
        monkeypatch.undo()
        assert np.array_equal(fast, slow)
        # and it is the hull: every point on or inside every hull edge
        h = pts[slow]
        e = np.roll(h, -1, axis=0) - h
        cross = e[:, 0, None] * (pts[None, :, 1] - h[:, 1, None]) - e[:, 1, None] * (pts[None, :, 0] - h[:, 0, None])
        assert (cross >= -1e-12 * np.abs(pts).max() ** 2).all()
