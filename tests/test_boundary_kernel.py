"""The compiled SSS kernel against the numpy route, and the two routes' boundaries against each other."""

import os
import subprocess
import sys

import numpy as np
import pytest
from _arcs import arc_states
from _subprocess import run_module, run_py
from test_boundary_assemble import (
    _check_forces,
    _dist_to_polygon,
    _nearly_collinear,
    _quasi_flat_threshold,
    _tame_limit,
)

import poise
from poise.boundary import _kernels, analytic_region
from poise.boundary import sss as S
from poise.testing import random_tame_tripod

needs_numba = pytest.mark.skipif(_kernels.kernel() is None, reason="needs numba (the 'fast' extra)")


def _both(geom, theta, y, **kw):
    state = dict(_kernels._STATE)
    try:
        _kernels._STATE.update(tried=True, kernel=None)
        ref = S._batch(geom, theta, y, **kw)
    finally:
        _kernels._STATE.update(state)
    return ref, S._batch(geom, theta, y, **kw)


@needs_numba
def test_kernel_evaluates_what_numpy_evaluates():
    """At the same states (no step): the same generators, forces and slopes to round-off."""
    rng = np.random.default_rng(11)
    n_pts = 0
    for c in [poise.scene("paper-experiment")] + [random_tame_tripod(rng) for _ in range(20)]:
        for geom, theta, y in arc_states([c]):
            # off the curve too: the residual, not only the solution, must agree
            y = y + rng.normal(scale=1e-3, size=y.shape) * rng.integers(0, 2, size=(len(y), 1))
            (ya, oka, la, ua, da, pa), (yb, okb, lb, ub, db, pb) = _both(geom, theta, y, iters=0, ftol=np.inf, slopes=True)
            assert np.array_equal(ya, yb)
            assert np.allclose(pa[np.isfinite(pa)], pb[np.isfinite(pa)], rtol=1e-6, atol=1e-12)
            fin = np.isfinite(la).all(axis=0)
            assert fin.mean() > 0.99
            assert np.allclose(la[:, fin], lb[:, fin], rtol=1e-9, atol=1e-12)
            for a_, b_ in zip(ua, ub):
                assert np.allclose(a_, b_, rtol=0, atol=1e-12)  # unit-sized generators: ~1e-13 apart across numpy versions
            good = np.isfinite(da).all(axis=1)
            scale = np.abs(da[good]).max()
            assert np.allclose(da[good], db[good], rtol=1e-7, atol=1e-9 * scale)
            assert np.array_equal(oka[fin], okb[fin])
            n_pts += len(theta)
    assert n_pts > 5000


@needs_numba
def test_kernel_newton_converges_where_numpy_does():
    rng = np.random.default_rng(12)
    for c in [random_tame_tripod(rng) for _ in range(15)]:
        for geom, theta, y in arc_states([c]):
            guess = y + rng.normal(scale=1e-4, size=y.shape)
            (ya, oka, *_), (yb, okb, lb, ub, _, _) = _both(geom, theta, guess, iters=6, ftol=1e-13, slopes=False)
            assert okb.mean() >= oka.mean() - 0.01
            both = oka & okb
            assert np.abs(ya[both] - yb[both]).max() <= 1e-10
            # the kernel's accepted states solve the system: evaluate them with numpy (whose
            # arithmetic differs in the last bits)
            o = S._core(geom, theta[okb], yb[okb], jac=False)
            assert np.abs(o["F"]).max() <= 2e-13
            assert (lb[:, okb] > 0).all()


def _sweep():
    rng = np.random.default_rng(99)
    out = [random_tame_tripod(rng) for _ in range(30)]
    out += [_nearly_collinear(rng) for _ in range(6)]
    out += [_quasi_flat_threshold(rng) for _ in range(6)]
    out += [_tame_limit(rng) for _ in range(6)]
    m = poise.scene("motivational")
    out += [poise.Contacts(m.points, m.normals, mu=mu) for mu in (0.7, 0.45, 0.3, 0.15, 0.08)]
    return out


@needs_numba
def test_numpy_route_gives_the_same_boundary(monkeypatch):
    cases = _sweep()
    fast = [analytic_region(c) for c in cases]
    monkeypatch.setitem(_kernels._STATE, "tried", True)
    monkeypatch.setitem(_kernels._STATE, "kernel", None)
    for c, rf in zip(cases, fast):
        rn = analytic_region(c)
        assert rn.status == rf.status
        if rn.status != "bounded":
            continue
        assert [p.type for p in rn.pieces] == [p.type for p in rf.pieces]
        size = np.ptp(rn.inner, axis=0).max()
        # both are within tol (1e-7 of the size) of the same curve
        assert abs(rn.area - rf.area) <= 4e-7 * size * np.hypot(*np.ptp(rn.inner, axis=0))
        # (every 7th point, against the other polygon's edges: both are dense)
        hd = max(_dist_to_polygon(rn.inner, rf.inner[::7]).max(), _dist_to_polygon(rf.inner, rn.inner[::7]).max())
        assert hd <= 2e-7 * size


def test_numpy_route_points_are_exact(numpy_only):
    assert _kernels.kernel() is None
    rng = np.random.default_rng(5)
    for c in [poise.scene("paper-experiment")] + [random_tame_tripod(rng) for _ in range(8)]:
        r = analytic_region(c)
        if r.status == "bounded":
            _check_forces(c, r)


def test_poise_numba_0_selects_numpy():
    env = dict(os.environ, POISE_NUMBA="0")
    code = "from poise.boundary import _kernels; print(_kernels.kernel() is None)"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"


def test_sag_bound_contains_the_curve():
    """The chord-to-curve bound of :func:`sss._sag_all` is never below the true distance (ellipses)."""
    rng = np.random.default_rng(3)
    for _ in range(40):
        a, b = rng.uniform(0.2, 3.0, 2)
        rot = rng.uniform(0, np.pi)

        def support(t, a=a, b=b, rot=rot):
            # the support point of the rotated ellipse in direction t
            c, s = np.cos(t - rot), np.sin(t - rot)
            den = np.sqrt(a * a * c * c + b * b * s * s)
            p = np.stack([a * a * c / den, b * b * s / den], axis=-1)
            R = np.array([[np.cos(rot), -np.sin(rot)], [np.sin(rot), np.cos(rot)]])
            return p @ R.T

        t = np.sort(np.concatenate([rng.uniform(0, 2 * np.pi, 12), rng.uniform(0, 0.1, 4)]))
        sag = S._sag_all(support(t), t)
        for q in range(len(t) - 1):
            fine = np.linspace(t[q], t[q + 1], 400)
            pts = support(fine)
            p0, p1 = pts[0], pts[-1]
            ch = p1 - p0
            dist = np.abs(ch[0] * (pts[:, 1] - p0[1]) - ch[1] * (pts[:, 0] - p0[0])) / np.hypot(*ch)
            assert sag[q] >= dist.max() * (1 - 1e-9) - 1e-15
            if t[q + 1] - t[q] < 0.2:  # (for small turns the triangle is about twice the sagitta)
                assert sag[q] <= 2.05 * dist.max() + 1e-12


def test_sag_bound_refuses_turns_of_pi_or_more():
    xy = np.array([[1.0, 0.0], [-1.0, 0.0], [1.0, 0.0]])
    assert np.isinf(S._sag_all(xy, np.array([0.0, np.pi, 2 * np.pi]))).all()
    # the same chord with a small turn is bounded
    assert np.isfinite(S._sag_all(xy[:2], np.array([0.0, 0.5])))[0]


def test_one_region_does_not_import_numba(tmp_path):
    """Start-up: a single analytic region (``poise region SCENE``) stays on the numpy route and never
    imports numba (its import alone outweighs the region), nor starts a background compile."""
    code = (
        "import sys, poise\n"
        "from poise.boundary import _kernels\n"
        "r = poise.region(poise.scene('paper-experiment'))\n"
        "print(r.method, _kernels.active() is None, 'numba' in sys.modules)\n"
    )
    assert run_py(code, tmp_path).split() == ["analytic", "True", "False"]
    assert not (tmp_path / "cache").exists() or not list((tmp_path / "cache").glob("*.lock"))


@needs_numba
def test_enough_work_loads_the_kernel_from_the_marked_cache(tmp_path):
    """Once a process has spent LOAD_AFTER_S in the analytic route and the marker says the kernel
    is cached, it is loaded; without a writable marker directory it is compiled in the foreground."""
    code = (
        "import poise\n"
        "from poise.boundary import _kernels\n"
        "_kernels.kernel()  # (compiles or loads; leaves the marker)\n"
        "print(sorted(p.suffix for p in _kernels._cache_dir().iterdir()))\n"
    )
    assert run_py(code, tmp_path).split() == ["['.ready']"]
    code = (
        "import poise\n"
        "from poise.boundary import _kernels\n"
        "c = poise.scene('paper-experiment')\n"
        "before = _kernels.active() is None\n"
        "_kernels.account(_kernels.LOAD_AFTER_S)\n"
        "print(before, _kernels.active() is not None)\n"
    )
    assert run_py(code, tmp_path).split() == ["True", "True"]
    blocker = tmp_path / "not-a-dir"
    blocker.write_text("")
    out = run_py(code, tmp_path, POISE_CACHE_DIR=str(blocker / "sub"))
    assert out.split() == ["True", "True"]


@needs_numba
def test_background_compile_entry_point_leaves_the_marker(tmp_path):
    marker = tmp_path / "kernel-test.ready"
    marker.with_suffix(".lock").write_text("1")
    run_module("poise.boundary._kernels", marker)
    assert marker.read_text().strip() == "compiled"
    assert not marker.with_suffix(".lock").exists()


def test_poise_numba_0_is_respected_when_work_accumulates(tmp_path):
    code = (
        "from poise.boundary import _kernels\n"
        "_kernels.account(10 * _kernels.LOAD_AFTER_S)\n"
        "print(_kernels.active() is None, _kernels._STATE['tried'])\n"
    )
    assert run_py(code, tmp_path, POISE_NUMBA="0").split() == ["True", "True"]


@needs_numba
def test_compiled_sag_bound_is_the_numpy_one():
    """The compiled :func:`_sss_trace._sag_all` against its numpy oracle, on random support points,
    turns of pi or more and zero-length chords (to rounding: cos, sin and tan are libm's)."""
    from poise.boundary import _sss_trace as TR

    rng = np.random.default_rng(11)
    for _ in range(60):
        m = int(rng.integers(2, 60))
        t = np.sort(rng.uniform(0.0, 8.0, m))
        xy = rng.normal(size=(m, 2))
        xy[rng.integers(0, m)] = xy[0]  # a repeated point (a zero chord)
        got, ref = TR._sag_all(xy, t), TR._sag_all_np(xy, t)
        assert got.shape == ref.shape == (m - 1,)
        assert np.array_equal(np.isinf(got), np.isinf(ref))
        fin = np.isfinite(ref)
        assert np.allclose(got[fin], ref[fin], rtol=1e-12, atol=1e-300)
    # a zero turn between distinct points: no triangle, the cap (0) bounds it
    assert TR._sag_all(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([0.3, 0.3]))[0] == 0.0


@needs_numba
def test_compiled_dense_nodes_are_the_numpy_ones():
    """The dense level's normals, Hermite guesses and slopes, compiled and in numpy: the same
    arithmetic in the same order, so the same numbers."""
    from poise.boundary import _sss_trace as TR

    rng = np.random.default_rng(12)
    for _ in range(60):
        m = int(rng.integers(1, 48))
        Tn = np.sort(rng.uniform(-1.0, 4.0, m + 1))
        Yn, Dn = rng.normal(size=(m + 1, 4)), rng.normal(size=(m + 1, 4))
        nsub = rng.integers(1, 30, m)
        got, ref = TR._dense_nodes(Tn, Yn, Dn, nsub), TR._dense_nodes_np(Tn, Yn, Dn, nsub)
        for a, b in zip(got, ref):
            assert a.shape == b.shape
            np.testing.assert_allclose(a, b, rtol=1e-15, atol=0, equal_nan=True)
        tn, _, dn, rep = got
        assert len(tn) == nsub.sum() - 1 and (np.diff(tn) > 0).all()
        assert (Tn[rep] <= tn).all() and (tn < Tn[rep + 1]).all()
        # the coarse nodes (fraction 0) keep their slopes, the others have none
        at_node = np.isin(tn, Tn)
        assert np.array_equal(~np.isnan(dn).any(axis=1), at_node)


@needs_numba
def test_compiled_outer_polygon_is_the_numpy_one():
    """The polygon of supporting lines, compiled and in numpy, on normals with repeats (shared
    piece ends), near-repeats, a closing repeat ``theta_0 + 2 pi`` and a single line."""
    from poise.boundary import assemble as A

    rng = np.random.default_rng(13)
    for trial in range(200):
        n = int(rng.integers(2, 80))
        th = np.sort(rng.uniform(0.0, 2 * np.pi, n))
        if trial % 3 == 0:
            th = np.sort(np.concatenate([th, th[rng.integers(0, n, n // 3 + 1)]]))
        if trial % 5 == 0:
            th[-1] = th[0] + 2 * np.pi
        if trial % 7 == 0 and len(th) > 3:
            th[2] = th[1] + 1e-13
        if trial % 11 == 0:
            th[:] = th[0]
        P = rng.normal(size=(len(th), 2))
        got, ref = A._outer_polygon(P, th), A._outer_polygon_np(P, th)
        assert got.shape == ref.shape
        np.testing.assert_allclose(got, ref, rtol=1e-11, atol=1e-12)
    # normals out of order take the numpy route's sort (both give the same polygon)
    th = np.array([0.5, 0.1, 3.0, 4.0])
    P = rng.normal(size=(4, 2))
    np.testing.assert_array_equal(A._outer_polygon(P, th), A._outer_polygon_np(P, th))


def test_outer_polygon_contains_a_convex_curve():
    """The supporting lines at support points of an ellipse: every vertex lies outside it (or on
    it) and on every line's inner side; the ellipse's support points lie inside the polygon."""
    from poise.boundary import assemble as A

    a, b = 2.0, 0.7
    t = np.sort(np.random.default_rng(4).uniform(0, 2 * np.pi, 40))
    c, s = np.cos(t), np.sin(t)
    den = np.sqrt(a * a * c * c + b * b * s * s)
    P = np.stack([a * a * c / den, b * b * s / den], axis=1)
    V = A._outer_polygon(P, t)
    assert len(V) == len(t)
    d = np.stack([c, s], axis=1)
    h = (d * P).sum(1)  # the support function at each normal
    assert ((V @ d.T) <= h[None, :] + 1e-12).all()  # every vertex within every half-plane
    assert ((V[:, 0] / a) ** 2 + (V[:, 1] / b) ** 2 >= 1 - 1e-12).all()  # outside the ellipse


@needs_numba
def test_compiled_force_polish_is_the_numpy_one():
    """The Gauss-Newton polish of eq. 4a-4b, compiled and in numpy, from SSS states whose dual
    residual was left at 1e-7 (forces off eq. 1 by about that): the same forces to rounding, on
    their cone boundaries, and balancing the weight to round-off."""
    from poise.boundary import _sss_newton as SN

    rng = np.random.default_rng(14)
    done = 0
    for c in [random_tame_tripod(rng) for _ in range(10)]:
        for geom, theta, y in arc_states([c]):
            if len(theta) < 8:
                continue
            pick = rng.choice(len(theta), 8, replace=False)
            _, _, lam, u, _, _ = S._batch(geom, theta[pick], y[pick] + 1e-7 * rng.normal(size=(8, 4)), iters=0,
                                          ftol=np.inf, slopes=False)
            got = SN._polish_primal(geom, lam, u)
            ref = SN._polish_primal_np(geom, lam, u)
            np.testing.assert_allclose(got[0], ref[0], rtol=1e-10, atol=1e-13)
            for a, b in zip(got[1], ref[1]):
                np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
            assert (SN._primal_residual(geom, *got) <= 1e-12).all()
            ux, uy, uz = got[1]
            for k in range(3):  # u_k = n_k + mu_k (unit tangent): on the cone boundary
                uk = np.stack([ux[k], uy[k], uz[k]], axis=1)
                un = uk @ geom.N[k]
                ut = np.linalg.norm(uk - un[:, None] * geom.N[k], axis=1)
                np.testing.assert_allclose(ut, geom.mu[k] * un, rtol=1e-12)
            done += 1
    assert done >= 5


@needs_numba
def test_kernel_rejects_a_vanishing_dual_instead_of_raising():
    """A state whose dual ``c_0`` has no tangential part (``|c_t| = 0``: its direction, and the
    generator, undefined) is a point that did not converge, on both routes -- not a
    ZeroDivisionError from compiled code."""
    e = np.eye(3)
    X = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])  # x_0 = 0: c_0 = a exactly
    geom = S.Geometry(X, np.tile(e[2], (3, 1)), np.tile(e[0], (3, 1)), np.tile(e[1], (3, 1)), np.full(3, 0.5))
    theta = np.array([0.3, 1.1])
    y = np.array([[0.0, 0.0, 1.0, 0.2], [0.0, 0.0, 2.0, -0.4]])  # a = (0, 0, a_z): c_0 = a along n_0
    for iters in (0, 3):
        ref, fast = _both(geom, theta, y, iters=iters, ftol=1e-13, slopes=True)
        assert not fast[1].any() and not ref[1].any()
