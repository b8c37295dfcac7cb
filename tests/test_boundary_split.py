"""More coarse nodes where the dense counts jump (``_sss_trace._uneven``, ``_split_uneven``): the
rule against a direct loop, the compiled passes (``_kernels_levels._coarse_counts``, ``_split_guess``,
``_split_merge``) against the numpy code they replace, and whole boundaries with and without the
split (the same curve, each within its certified tolerance)."""

import numpy as np
import pytest
from _arcs import random_arc
from test_boundary_assemble import _dist_to_polygon

from poise.boundary import _kernels, analytic_region, fallback_counts
from poise.boundary import _sss_trace as TR
from poise.boundary import sss as S
from poise.testing import random_wide_tripod

needs_numba = pytest.mark.skipif(_kernels.kernel() is None, reason="needs numba (the 'fast' extra)")


def _levels():
    lv = _kernels.levels_kernel()
    assert lv is not None
    return lv


def _geometry(c):
    x0 = c.points.mean(axis=0)
    return S.Geometry((c.points - x0) / c.scale, c.normals, c.tangent_s, c.tangent_t, c.mu)


def _uneven_loop(nsub):
    """The rule of ``_uneven`` written out pair by pair."""
    out = set()
    for q in range(len(nsub) - 1):
        a, b = int(nsub[q]), int(nsub[q + 1])
        if max(a, b) >= TR._UNEVEN_MIN and max(a, b) > TR._UNEVEN * min(a, b):
            out.update((q, q + 1))
    return sorted(out)


def test_uneven_flags_both_intervals_of_every_jump():
    assert TR._uneven(np.array([20, 20, 40, 40, 20, 5, 5, 5])).tolist() == [1, 2, 3, 4, 5]
    assert TR._uneven(np.array([3, 12, 3, 1, 1])) is None  # (few points: a refinement level is cheaper)
    assert TR._uneven(np.array([100, 120, 140, 160, 150])) is None  # (smooth: the linear density fits)
    assert TR._uneven(np.array([500])) is None
    rng = np.random.default_rng(4)
    for _ in range(200):
        nsub = rng.integers(1, 80, size=rng.integers(1, 30))
        got = TR._uneven(nsub)
        assert (got.tolist() if got is not None else []) == _uneven_loop(nsub)


@needs_numba
def test_compiled_coarse_counts_are_the_numpy_ones(tame_tripods):
    counts = _levels()[5]
    rng = np.random.default_rng(8)
    for c in tame_tripods[:4]:
        geom = _geometry(c)
        for m in (2, 7, 40):
            T, Y, XY, D, tc, yc, dc, lam, u = random_arc(rng, m)
            for tol in (1e-2, 1e-6):
                sag, nsub = np.empty(m), np.empty(m, dtype=np.int64)
                total = counts(geom.X, T, XY, tc, lam, *u, tol, 10**7, TR._DENSE_MARGIN, sag, nsub)
                xc, _ = TR._forces_xy(geom, lam, tuple(u))
                ref = TR._sag_all_np(np.concatenate([XY[:1], xc, XY[1:]]), np.concatenate([T[:1], tc, T[1:]]))
                assert np.allclose(sag, ref, rtol=1e-12, atol=1e-15)
                want = TR._counts(ref, tol, 1, 10**7, TR._DENSE_MARGIN)
                # (a count is a ceiling: round-off in the CoMs may move one across an integer)
                assert np.abs(nsub - want).max() <= 1 and total == nsub.sum()


@needs_numba
def test_compiled_split_is_the_numpy_split(tame_tripods, monkeypatch):
    """``split_guess`` + ``split_merge`` (the compiled route) give the nodes, guesses and merged
    coarse level of ``_split_uneven`` (the numpy route), for the same Newton answers."""
    split_guess, split_merge = _levels()[6:8]
    rng = np.random.default_rng(12)
    geom = _geometry(tame_tripods[0])
    k = TR._SPLIT
    for m in (2, 9, 30):
        T, Y, XY, D, tc, yc, dc, lam, u = random_arc(rng, m)
        idx = np.sort(rng.choice(m, size=min(m, 4), replace=False)).astype(np.int64)
        n = len(idx) * (k - 1)
        tn, gs = np.empty(n), np.empty((n, 4))
        split_guess(T, Y, D, tc, yc, dc, idx, k, tn, gs)
        # independent: the new normals split their intervals evenly, and each guess is the cubic
        # Hermite interpolant of its interval's ends
        Tn = np.concatenate([T[:1], tc, T[1:]])
        Yn, Dn = np.concatenate([Y[:1], yc, Y[1:]]), np.concatenate([D[:1], dc, D[1:]])
        q = np.repeat(idx, k - 1)
        f = np.tile(np.arange(1, k) / k, len(idx))
        assert np.allclose(tn, Tn[q] + f * (Tn[q + 1] - Tn[q]), rtol=0, atol=1e-14)
        assert np.allclose(gs, TR._hermite(Tn[q], Tn[q + 1], Yn[q], Yn[q + 1], Dn[q], Dn[q + 1], tn), rtol=1e-12, atol=1e-12)
        # the Newton answers, made up: some nodes fail
        yb, db = rng.normal(size=(n, 4)), rng.normal(size=(n, 4))
        lb = rng.uniform(size=(3, n))
        ub = tuple(np.ascontiguousarray(rng.normal(size=(3, n))) for _ in range(3))
        okb = rng.uniform(size=n) < 0.7
        okb[0] = True
        db_nan = db.copy()
        db_nan[~okb] = np.nan  # (the numpy route rejects nodes without a finite slope)
        answers = (yb, np.ones(n, dtype=bool), lb, ub, db_nan, None)
        monkeypatch.setattr(TR, "_batch", lambda *a, _out=answers, **kw: _out)
        ref = TR._split_uneven(geom, Tn, Yn, Dn, idx, tc, yc, lam, tuple(u), dc)
        got = split_merge(tc, yc, dc, lam, *u, tn, yb, db, lb, *ub, okb)
        rt, ry, rl, ru, rd = ref
        assert np.array_equal(got[0], rt) and np.all(np.diff(got[0]) > 0)
        assert np.array_equal(got[1], ry) and np.array_equal(got[2], rd) and np.array_equal(got[3], rl)
        for a_, b_ in zip(got[4:], ru):
            assert np.array_equal(a_, b_)
        assert len(rt) == m - 1 + okb.sum()


_ROUNDS = TR._SPLIT_ROUNDS


@pytest.mark.parametrize("rounds", [0, _ROUNDS])
def test_boundaries_with_and_without_the_split_are_one_curve(monkeypatch, rounds):
    """Wide tripods whose arcs get more coarse nodes: each boundary certifies its tolerance (the
    outer polygon of supporting lines within ``tol`` of the inner one) and lies within ``tol`` of
    the boundary traced without the split (the same convex curve, sampled at other normals)."""
    tol = 1e-7
    cs = [random_wide_tripod(np.random.default_rng([11, 3, i])) for i in (7, 16, 135, 160, 230)]
    fallback_counts(reset=True)
    monkeypatch.setattr(TR, "_SPLIT_ROUNDS", rounds)
    got = [analytic_region(c, tol=tol) for c in cs]
    ran = fallback_counts(reset=True).get("coarse_split", 0)
    assert (ran > 0) == (rounds > 0)
    monkeypatch.setattr(TR, "_SPLIT_ROUNDS", 0 if rounds else _ROUNDS)
    other = [analytic_region(c, tol=tol) for c in cs]
    rng = np.random.default_rng(0)

    def some(p):  # (a sample of a polygon's vertices: the distance test is quadratic)
        return p[rng.choice(len(p), size=min(len(p), 300), replace=False)]

    for r, o in zip(got, other):
        assert r.status == o.status
        if len(r.inner) < 3:
            continue
        scale = max(float(np.ptp(r.outer, axis=0).max()), 1e-12)
        # certified: the outer polygon of supporting lines within tol of the inner one
        assert _dist_to_polygon(r.inner, some(r.outer)).max() <= 1.001 * tol * scale
        # one curve: each sampled polygon lies within the other's outer polygon and near its inner one
        assert _dist_to_polygon(o.outer, some(r.inner)).max() <= 1e-9 * scale
        assert _dist_to_polygon(r.outer, some(o.inner)).max() <= 1e-9 * scale
        assert _dist_to_polygon(o.inner, some(r.inner)).max() <= 1.001 * tol * scale


@needs_numba
def test_compiled_refinement_nodes_are_the_numpy_ones():
    """``refine_nodes``: counts (25 % margin, [2, 48], at most 8 without both slopes), normals and
    Hermite or linear guesses of one refinement level as ``_refine_nodes_np`` computes them."""
    refine_nodes = _levels()[9]
    rng = np.random.default_rng(21)
    for n in (2, 5, 60):
        T = np.sort(rng.uniform(-1, 2, size=n))
        Y, D = rng.normal(size=(n, 4)), rng.normal(size=(n, 4))
        D[rng.uniform(size=n) < 0.3] = np.nan  # (unknown slopes: linear guesses)
        tol = 1e-6
        SAG = tol * rng.uniform(0.5, 3000, size=n - 1)
        SAG[rng.uniform(size=n - 1) < 0.1] = np.inf
        ia = np.flatnonzero(SAG > tol)
        tn, guess, rep, nsub = refine_nodes(T, Y, D, SAG, ia, tol)
        rtn, rguess, rrep, rnsub = TR._refine_nodes_np(T, Y, D.copy(), SAG, ia, tol)
        assert np.array_equal(nsub, rnsub) and np.array_equal(rep, rrep)
        assert np.allclose(tn, rtn, rtol=0, atol=1e-15)
        assert np.allclose(guess, rguess, rtol=1e-12, atol=1e-12)
        # independent: each interval's new normals split it evenly, strictly inside
        for r, q in enumerate(ia):
            got = tn[rep == r]
            assert np.allclose(got, T[q] + np.arange(1, nsub[r]) / nsub[r] * (T[q + 1] - T[q]), rtol=0, atol=1e-15)
            assert nsub[r] <= (48 if np.isfinite(D[[q, q + 1]]).all() else 8)


@needs_numba
def test_merge_with_bounds_keeps_the_untouched_ones(tame_tripods):
    """``merge_arc_sag``: the merged arc of ``merge_arc`` with the bounds of ``_sag_all_np`` on it
    (kept, not recomputed, where no point went in: the same numbers either way)."""
    merge_sag = _levels()[8]
    rng = np.random.default_rng(31)
    geom = _geometry(tame_tripods[1])
    n = 40
    T = np.sort(rng.uniform(0, 2.5, size=n))
    Y, D = rng.normal(size=(n, 4)), rng.normal(size=(n, 4))
    XY = np.c_[np.cos(T), np.sin(T)] + rng.normal(scale=1e-3, size=(n, 2))
    FF = rng.normal(size=(n, 3, 3))
    SAG = TR._sag_all_np(XY, T)
    at = np.sort(rng.choice(n - 1, size=12))
    tn = np.empty(len(at))
    for q in np.unique(at):
        k = (at == q).sum()
        tn[at == q] = T[q] + np.arange(1, k + 1) / (k + 1) * (T[q + 1] - T[q])
    yn, dn = rng.normal(size=(len(at), 4)), rng.normal(size=(len(at), 4))
    lam = rng.uniform(0.1, 1, size=(3, len(at)))
    u = [np.ascontiguousarray(rng.normal(size=(3, len(at)))) for _ in range(3)]
    To, Yo, XYo, Fo, Do, So = merge_sag(geom.X, T, Y, XY, FF, D, SAG, at, tn, yn, dn, lam, *u)
    ref = _levels()[3](geom.X, T, Y, XY, FF, D, at, tn, yn, dn, lam, *u)
    for a_, b_ in zip((To, Yo, XYo, Fo, Do), ref):
        assert np.array_equal(a_, b_)
    order = np.argsort(np.concatenate([T, tn]), kind="stable")
    assert np.array_equal(To, np.concatenate([T, tn])[order])
    assert np.allclose(So, TR._sag_all_np(XYo, To), rtol=1e-12, atol=1e-18)
