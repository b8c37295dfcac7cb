"""The refinement levels of the SSS trace merge new points in place (:func:`_sss_trace._insert_points`)
instead of concatenating and sorting every array; checked here against that sort, and against a
full recomputation of the chord-to-curve bounds."""

from __future__ import annotations

import numpy as np
import pytest

from poise.boundary import _sss_trace as TR


def _ellipse(t, a=2.0, b=0.7):
    """Support points of an ellipse at outward normals ``t`` (a convex curve with known normals)."""
    d = np.stack([np.cos(t), np.sin(t)], axis=1)
    h = np.sqrt((a * d[:, 0]) ** 2 + (b * d[:, 1]) ** 2)
    return np.stack([a * a * d[:, 0] / h, b * b * d[:, 1] / h], axis=1)


@pytest.mark.parametrize("seed", range(6))
def test_insert_points_equals_concatenate_and_sort(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(3, 60))
    T = np.sort(rng.uniform(0.0, 3.0, n))
    T[0], T[-1] = 0.0, 3.0
    XY = _ellipse(T)
    Y = rng.normal(size=(n, 4))
    FF = rng.normal(size=(n, 3, 3))
    if seed % 2:  # (the traced forces come laid out as a transposed view: any layout is merged)
        FF = np.asfortranarray(FF)
    D = rng.normal(size=(n, 4))
    D[rng.random(n) < 0.3] = np.nan
    SAG = TR._sag_all_np(XY, T)
    # new points in a random subset of the intervals, several per interval, increasing inside each
    touched = np.sort(rng.choice(n - 1, size=int(rng.integers(1, n)), replace=False))
    counts = rng.integers(1, 5, size=len(touched))
    at, tn = [], []
    for q, c in zip(touched.tolist(), counts.tolist()):
        fr = np.sort(rng.uniform(0.05, 0.95, c))
        tn.extend(T[q] + fr * (T[q + 1] - T[q]))
        at.extend([q + 1] * c)
    at, tn = np.array(at), np.array(tn)
    k = len(tn)
    yn, fn, dn = rng.normal(size=(k, 4)), rng.normal(size=(k, 3, 3)), rng.normal(size=(k, 4))
    xn = _ellipse(tn)
    tol = float(np.median(SAG))
    got = TR._insert_points(T, Y, XY, FF, D, SAG, touched, at, tn, yn, xn, fn, dn, tol)
    order = np.argsort(np.concatenate([T, tn]), kind="stable")
    ref = [np.concatenate([a, b])[order] for a, b in ((T, tn), (Y, yn), (XY, xn), (FF, fn), (D, dn))]
    for g, r in zip(got[:5], ref):
        np.testing.assert_array_equal(g, r)
    # every interval's bound equals a full recomputation (the kept ones were never touched)
    np.testing.assert_allclose(got[5], TR._sag_all_np(ref[2], ref[0]), rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(got[6], got[5] > tol)


def test_insert_points_nothing_to_insert():
    T = np.array([0.0, 1.0, 2.0])
    XY = _ellipse(T)
    SAG = TR._sag_all_np(XY, T)
    e = np.zeros(0)
    got = TR._insert_points(T, np.zeros((3, 4)), XY, np.zeros((3, 3, 3)), np.zeros((3, 4)), SAG,
                            np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64), e, np.zeros((0, 4)),
                            np.zeros((0, 2)), np.zeros((0, 3, 3)), np.zeros((0, 4)), 1e-3)
    assert got[0] is T and got[5] is SAG
    np.testing.assert_array_equal(got[6], SAG > 1e-3)


@pytest.mark.parametrize("i", (16, 39))
def test_coarse_fill_matches_continuation_from_the_start(i, monkeypatch):
    """The coarse nodes :func:`_sss_trace._coarse_fill` recovers (from its neighbours' cubics, then
    walking what is left) are the states the continuation from the arc's start reaches: each is
    the unique KKT point with lambda > 0 at its normal, whichever guess led there."""
    from poise.boundary import analytic_region
    from poise.boundary import sss as S
    from poise.testing import random_wide_tripod

    got = []
    real = TR._coarse_fill

    def spy(geom, T, Y, D, tc, yc, ok, lam, uc, dc):
        out = real(geom, T, Y, D, tc, yc, ok, lam, uc, dc)
        got.append((geom, T, Y, D, tc, ok.copy(), out))
        return out

    monkeypatch.setattr(TR, "_coarse_fill", spy)
    analytic_region(random_wide_tripod(np.random.default_rng([11, 3, i])), tol=1e-7)
    assert got  # (these stances' long arcs defeat the cubic guess)
    for geom, T, Y, D, tc, ok0, out in got:
        if out is None:
            continue
        assert not ok0.all()
        yc, lam, uc, dc = out
        yr, okr, lamr, _, _, _ = TR._continue(geom, T[0], Y[0], D[0], tc, iters=20, ftol=1e-13)
        assert okr.all()
        scale = np.abs(yr).max()
        assert np.abs(yc - yr).max() <= 1e-6 * scale
        assert (lam > 0).all() and np.abs(lam - lamr).max() <= 1e-6 * np.abs(lamr).max()
        assert np.isfinite(dc).all()
        # every node solves the four SSS equations to the coarse level's tolerance (independent evaluation)
        assert np.abs(S._eval(geom, tc, yc)[0]).max() <= 10 * TR._PROVISIONAL
