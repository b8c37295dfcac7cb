"""The numpy route's fewer numpy calls (issue 11, item 2): each shortcut against the plain computation
it replaces, which must give the same bits (the numpy route's regions did not change).

- a small Newton batch decides "step again" from its worst residual, and a batch without slopes is
  evaluated without the Jacobian after its first step (:func:`_sss_newton._batch_np`): against a
  plain whole-batch Newton written out here;
- the geometry's constant matrices cut once per geometry (:func:`_sss_newton._consts`): against
  the Geometry's own, with geometries alternating;
- the sag bound of two points on plain floats (:func:`_sag._sag_pair_np`): against the
  array arithmetic, and against the tangent lines' intersection solved here;
- the dense level's Hermite guesses (:func:`_sss_trace._dense_nodes_np`): against
  ``_horner(coef[rep], frac)``;
- the outer polygon's non-finite rows (:func:`_regions._outer_polygon_np`).
"""

from __future__ import annotations

import numpy as np
import pytest
from _arcs import arc_states, wide_tripods

from poise.boundary import _regions
from poise.boundary import _sss_newton as SN
from poise.boundary import _sss_trace as ST


def _plain_batch(geom, theta, y, *, iters, ftol, slopes):
    """Whole-batch Newton without shortcuts: every evaluation with the Jacobian, the per-point stop
    test at every step (what :func:`_sss_newton._batch_np` does on a small batch)."""
    y = y.copy()
    with np.errstate(all="ignore"):
        for it in range(iters + 1):
            o = SN._core(geom, theta, y)
            F = o["F"]
            res = np.abs(F).max(axis=0)
            ctmin = o["ctn"].min(axis=0)
            stop = (res <= np.maximum(ftol, 1e-16 / ctmin)) | ~np.isfinite(res)
            if it == iters or stop.all():
                break
            y -= SN._solve_blocks(o, F).T
        lam = SN._lambda_core(geom, o)
        dy = -SN._solve_blocks(o, SN._core_dtheta(geom, o)).T if slopes else None
    return y, res, ctmin, lam, o["u"], dy


@pytest.mark.parametrize("slopes", [False, True])
def test_small_batch_takes_the_plain_newton_steps(numpy_only, slopes):
    """Small batches (at most ``_COMPACT_MIN`` points) from guesses a few steps away, some beyond
    Newton's reach: the same states, residuals, forces and slopes as the plain whole-batch Newton,
    to the bit, on converging and diverging batches alike."""
    states = arc_states(wide_tripods(6, 31))
    rng = np.random.default_rng(7)
    seen = {"converged": 0, "not": 0}
    for geom, theta, y in states:
        for n, scale, iters in ((3, 1e-4, 8), (47, 1e-3, 8), (SN._COMPACT_MIN, 3e-6, 4), (20, 0.3, 3)):
            if len(theta) < n:
                continue
            pick = np.sort(rng.choice(len(theta), size=n, replace=False))
            t, guess = theta[pick], y[pick] + rng.normal(scale=scale, size=(n, 4))
            ftol = 1e-8 if slopes else 1e-13
            with np.errstate(all="ignore"):
                got = SN._batch_np(geom, t, guess.copy(), iters=iters, ftol=ftol, slopes=slopes)
            ref = _plain_batch(geom, t, guess, iters=iters, ftol=ftol, slopes=slopes)
            for a, b in zip(got[:4], ref[:4]):
                assert np.array_equal(a, b, equal_nan=True)
            for a, b in zip(got[4], ref[4]):
                assert np.array_equal(a, b, equal_nan=True)
            if slopes:
                assert np.array_equal(got[5], ref[5], equal_nan=True)
            else:
                assert got[5] is None
            seen["converged" if (ref[1] <= ftol).all() else "not"] += 1
    assert seen["converged"] >= 6 and seen["not"] >= 1  # (both kinds of batch were exercised)


def test_constant_matrices_follow_the_geometry(numpy_only):
    """``_prep``'s cached slices are those of the geometry at hand, with geometries alternating."""
    geoms = []
    for geom, *_ in arc_states(wide_tripods(5, 32)):
        if all(geom is not g for g in geoms):
            geoms.append(geom)
    assert len(geoms) >= 2
    theta = np.linspace(-1.0, 2.0, 9)
    for geom in geoms + geoms[::-1] + geoms:
        C0, sc, MPy, WEa, WK, MST = SN._prep(geom, theta)
        MP = geom.MP
        assert np.array_equal(sc, np.stack([np.sin(theta), np.cos(theta)]))
        assert np.allclose(C0, MP[:, 4:] @ sc, rtol=1e-15, atol=1e-15)
        assert np.array_equal(MPy, MP[:, :4]) and MPy.flags.c_contiguous
        assert np.array_equal(WEa, np.hstack([geom.WE, geom.W0]))
        assert WK is geom.WK and MST is geom.MST


def _sag_by_intersection(xy, t):
    """Height over the chord of the tangent lines' intersection, the lines ``d . x = d . p`` at both
    points solved as a 2 x 2 system (independent of the closed form)."""
    d = np.stack([np.cos(t), np.sin(t)], axis=1)  # rows: the two normals
    z = np.linalg.solve(d, (d * xy).sum(axis=1))
    ch = xy[1] - xy[0]
    return abs(ch[0] * (z[1] - xy[0, 1]) - ch[1] * (z[0] - xy[0, 0])) / np.hypot(*ch)


def test_sag_of_two_points_is_the_array_bound():
    rng = np.random.default_rng(8)
    n_geo = 0
    for i in range(4000):
        xy = rng.normal(size=(3, 2)) * 10.0 ** rng.uniform(-6, 2)
        t0 = rng.uniform(-4, 4)
        turn = [rng.uniform(0, 3), 10.0 ** rng.uniform(-10, 0), 0.0, np.pi, 4.0][i % 5]
        t = np.array([t0, t0 + turn, t0 + turn + 0.5])
        if i % 7 == 0:
            xy[1] = xy[0]  # (a zero chord)
        got = ST._sag_pair_np(xy[:2], t[:2])
        assert got.shape == (1,)
        ref = ST._sag_all_np(xy, t)[0]  # (three points: the array arithmetic)
        assert np.array_equal(got[0], ref, equal_nan=True)
        if 0.05 < turn < 2.5 and i % 7:
            # points on a convex curve: a circle of radius rho, normals at the angles t
            rho = 10.0 ** rng.uniform(-3, 1)
            c = rng.normal(size=2)
            on = c + rho * np.stack([np.cos(t[:2]), np.sin(t[:2])], axis=1)
            sag = ST._sag_pair_np(on, t[:2])[0]
            assert np.isclose(sag, _sag_by_intersection(on, t[:2]), rtol=1e-7, atol=1e-12 * rho)
            n_geo += 1
    assert n_geo > 200


def test_dense_guesses_are_the_hermite_cubics(numpy_only):
    rng = np.random.default_rng(9)
    for m in (1, 2, 5, 48):
        Tn = np.sort(rng.uniform(-1, 2, size=m + 1))
        Yn, Dn = rng.normal(size=(m + 1, 4)), rng.normal(size=(m + 1, 4))
        nsub = rng.integers(1, 40, size=m)
        wn = rng.uniform(0.2, 3.0, size=m + 1)
        for w in (None, wn):
            tn, guess, dn, rep = ST._dense_nodes_np(Tn, Yn, Dn, nsub, w)
            h = Tn[1:] - Tn[:-1]
            frac = (tn - Tn[rep]) / h[rep]
            coef = ST._hermite_coeffs(h, Yn[:-1], Yn[1:], Dn[:-1], Dn[1:])
            # the same polynomial as the plain gather, to round-off in frac (recovered from tn)
            assert np.allclose(guess, ST._horner(coef[rep], frac), rtol=1e-9, atol=1e-9)
            node = np.flatnonzero(tn == Tn[rep])
            assert np.array_equal(guess[node], Yn[rep[node]])  # at a coarse node: its state exactly
            assert np.array_equal(dn[node], Dn[rep[node]]) and np.isnan(np.delete(dn, node, axis=0)).all()


def test_outer_polygon_keeps_the_points_where_lines_meet_nowhere():
    """A repeated normal (within 1e-12) gives one line; where consecutive lines meet nowhere (a
    non-finite point) the vertex is the boundary point itself; elsewhere the two lines' intersection."""
    th = np.array([0.0, 1e-15, 2.0, 4.0])
    pts = np.array([[1.0, 0.0], [1.0, 1e-16], [np.cos(2.0), np.sin(2.0)], [np.cos(4.0), np.sin(4.0)]])
    v = _regions._outer_polygon_np(pts, th)
    assert v.shape == (3, 2)  # (the repeated normal: one line)
    # unit circle: the lines at angles a, b meet at distance 1 / cos((b - a) / 2) along the mean angle
    for a, b, row in ((0.0, 2.0, 0), (2.0, 4.0, 1), (4.0, 2 * np.pi, 2)):
        m = 0.5 * (a + b)
        assert np.allclose(v[row], np.array([np.cos(m), np.sin(m)]) / np.cos(0.5 * (b - a)), atol=1e-12)
    pts2 = pts.copy()
    pts2[2] = [np.inf, 0.0]
    with np.errstate(all="ignore"):
        v2 = _regions._outer_polygon_np(pts2, th)
    assert np.array_equal(v2[0], pts2[0])  # (its next line's point is not finite)
    assert np.array_equal(v2[1], pts2[2])  # (the non-finite point's own line)
    assert np.array_equal(v2[2], v[2])  # (two finite lines: unchanged)
