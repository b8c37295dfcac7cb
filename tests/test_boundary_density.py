"""The dense level's points spread by the curvature (``_sss_trace._node_density_np`` and the graded
fractions; compiled in ``_kernels_levels``): each against an independent computation, and the
compiled stages against their numpy oracles."""

import numpy as np
import pytest
from _arcs import random_arc

from poise.boundary import _kernels, analytic_region
from poise.boundary import _sss_trace as TR
from poise.boundary import sss as S
from poise.testing import random_wide_tripod

needs_numba = pytest.mark.skipif(_kernels.kernel() is None, reason="needs numba (the 'fast' extra)")


def _ellipse(t, a, b):
    """Support points (n, 2) of the ellipse ``x^2/a^2 + y^2/b^2 = 1`` at outward normals ``t`` (n,)."""
    d = np.sqrt(a * a * np.cos(t) ** 2 + b * b * np.sin(t) ** 2)
    return np.stack([a * a * np.cos(t) / d, b * b * np.sin(t) / d], axis=1)


def _dense_normals(Tn, nsub, wn):
    tn = TR._dense_nodes_np(Tn, np.zeros((len(Tn), 4)), np.zeros((len(Tn), 4)), nsub, wn)[0]
    return np.concatenate([Tn[:1], tn, Tn[-1:]])


def test_graded_fractions_split_the_density_evenly():
    """Fraction ``s`` for share ``f``: the integral of the density ``a (1 - s) + b s`` up to ``s`` is
    ``f`` of the whole (checked by the closed-form integral), increasing, from 0 and below 1."""
    rng = np.random.default_rng(4)
    a, b = rng.uniform(0.05, 20.0, 500), rng.uniform(0.05, 20.0, 500)
    for n in (1, 2, 7, 40):
        f = np.arange(n)[:, None] / n * np.ones(500)
        s = TR._graded_fracs(f, a, b)
        integral = a * s + 0.5 * (b - a) * s * s
        np.testing.assert_allclose(integral, f * 0.5 * (a + b), rtol=1e-12, atol=1e-15)
        assert (s[0] == 0).all() and (s < 1).all()
        if n > 1:
            assert (np.diff(s, axis=0) > 0).all()
    # equal densities: even spacing, exactly
    f = np.arange(9) / 9
    assert np.array_equal(TR._graded_fracs(f, np.full(9, 2.5), np.full(9, 2.5)), f)


def test_graded_points_meet_the_tolerance_where_even_ones_do_not():
    """On an ellipse (radius of curvature varying 125-fold), with the dense level's counts at its
    5 % margin: the points spread by the node densities leave a smaller largest sag than the same
    counts evenly spaced, and within the tolerance once the coarse nodes resolve the curvature."""
    for a, b in ((1.0, 0.2), (1.0, 0.5), (1.0, 0.05)):
        for m in (8, 20, 47):
            Tn = np.linspace(0.05, 2.9, m + 1)
            sag = TR._sag_all_np(_ellipse(Tn, a, b), Tn)
            for tol in (1e-5, 1e-7):
                nsub = TR._counts(sag, tol, 1, 10**7, TR._DENSE_MARGIN)
                worst = {}
                for graded in (True, False):
                    tt = _dense_normals(Tn, nsub, TR._node_density_np(Tn, sag) if graded else None)
                    assert len(tt) == nsub.sum() + 1 and (np.diff(tt) > 0).all()
                    worst[graded] = TR._sag_all_np(_ellipse(tt, a, b), tt).max() / tol
                assert worst[True] < worst[False]
                if b >= 0.2 and m >= 20:
                    assert worst[True] <= 1.0 < worst[False] or worst[True] <= worst[False] <= 1.0


def test_node_density_follows_the_curvature():
    """The density wanted is ``sqrt(rho)`` (points ``1 / sqrt(rho)`` apart give equal sags); on the
    ellipse ``rho(theta) = a^2 b^2 / (a^2 cos^2 + b^2 sin^2)^(3/2)`` in closed form: the node
    densities are proportional to it to within the coarse intervals' resolution."""
    a, b = 1.0, 0.3
    Tn = np.linspace(0.1, 2.8, 41)
    wn = TR._node_density_np(Tn, TR._sag_all_np(_ellipse(Tn, a, b), Tn))
    rho = a * a * b * b / (a * a * np.cos(Tn) ** 2 + b * b * np.sin(Tn) ** 2) ** 1.5
    ratio = wn / np.sqrt(rho)
    assert np.ptp(ratio[1:-1]) / ratio.mean() < 0.02
    assert np.ptp(ratio) / ratio.mean() < 0.06
    # undefined densities (a zero or infinite sag, one interval): even spacing
    assert np.array_equal(TR._node_density_np(Tn[:2], np.array([1e-3])), np.ones(2))
    for bad in (0.0, np.inf, np.nan):
        sag = np.full(40, 1e-4)
        sag[7] = bad
        assert np.array_equal(TR._node_density_np(Tn, sag), np.ones(41))


@needs_numba
def test_compiled_node_density_is_the_numpy_one():
    from poise.boundary import _kernels_levels as KL

    rng = np.random.default_rng(8)
    for _ in range(80):
        m = int(rng.integers(1, 48))
        Tn = np.sort(rng.uniform(-1.0, 4.0, m + 1))
        sag = rng.uniform(1e-9, 1e-3, m) ** rng.uniform(0.5, 2.0)
        if rng.uniform() < 0.2:
            sag[int(rng.integers(m))] = rng.choice([0.0, np.inf, np.nan])
        got = np.empty(m + 1)
        KL._node_density(Tn, sag, got)  # (compiled: _compile rebinds the module's helpers)
        np.testing.assert_allclose(got, TR._node_density_np(Tn, sag), rtol=1e-15, atol=0)


@needs_numba
def test_compiled_graded_dense_level_is_the_numpy_one(tame_tripods):
    """``to_dense_graded``: counts at the dense margin, node densities and graded normals, guesses,
    slopes, intervals and links as the numpy code of ``_two_levels`` computes them."""
    to_dense = _kernels.levels_kernel()[4]
    rng = np.random.default_rng(15)
    for c in tame_tripods[:6]:
        x0 = c.points.mean(axis=0)
        geom = S.Geometry((c.points - x0) / c.scale, c.normals, c.tangent_s, c.tangent_t, c.mu)
        for m in (2, 5, 30):
            T, Y, XY, D, tc, yc, dc, lam, u = random_arc(rng, m)
            for tol in (1e-2, 1e-5):
                Tn, Yn, Dn, nsub, tn, guess, dn, rep, link = to_dense(
                    geom.X, T, Y, XY, D, tc, yc, dc, lam, *u, tol, 10**6, TR._DENSE_MARGIN, True
                )
                xc, _ = TR._forces_xy(geom, lam, tuple(u))
                assert np.array_equal(Tn, np.concatenate([T[:1], tc, T[1:]]))
                sag = TR._sag_all_np(np.concatenate([XY[:1], xc, XY[1:]]), Tn)
                want = TR._counts(sag, tol, 1, 10**6, TR._DENSE_MARGIN)
                assert np.abs(nsub - want).max() <= 1 and (nsub == want).mean() > 0.9
                rtn, rguess, rdn, rrep = TR._dense_nodes_np(Tn, Yn, Dn, nsub, TR._node_density_np(Tn, sag))
                np.testing.assert_allclose(tn, rtn, rtol=0, atol=1e-12)
                np.testing.assert_allclose(guess, rguess, rtol=1e-11, atol=1e-11)
                assert np.array_equal(np.isnan(dn), np.isnan(rdn))
                assert np.array_equal(rep, rrep)
                assert np.array_equal(link, TR._links(rrep))
                assert (np.diff(tn) > 0).all() and (Tn[rep] <= tn).all() and (tn < Tn[rep + 1]).all()


@pytest.mark.parametrize("i", (0, 3, 16, 33))
def test_graded_boundary_matches_evenly_spaced_one(i, monkeypatch):
    """The boundary with graded points and the one with the former even spacing (25 % margin) are
    the same curve: each one's points lie within the tolerance of the other's polygon (both are
    inscribed in the same convex curve, certified to ``tol`` of it), with fewer points graded."""
    from test_boundary_assemble import _dist_to_polygon

    c = random_wide_tripod(np.random.default_rng([11, 3, i]))
    r = analytic_region(c, tol=1e-7)
    monkeypatch.setattr(TR, "_DENSE_MARGIN", 1.25)
    monkeypatch.setattr(TR, "_node_density_np", lambda Tn, sag: None)
    monkeypatch.setitem(_kernels._STATE, "kernel", None)  # (the numpy route: the monkeypatched code)
    monkeypatch.setitem(_kernels._STATE, "tried", True)
    r_even = analytic_region(c, tol=1e-7)
    assert r.status == r_even.status == "bounded"
    size = float(np.ptp(r.inner, axis=0).max())
    assert _dist_to_polygon(r.inner, r_even.inner).max() <= 1e-7 * size * 1.01 + 1e-12
    assert _dist_to_polygon(r_even.inner, r.inner).max() <= 1e-7 * size * 1.01 + 1e-12
    # (both areas lie within perimeter x tol below the curve's)
    perimeter = float(np.linalg.norm(np.diff(r.inner, axis=0, append=r.inner[:1]), axis=1).sum())
    assert abs(r.area - r_even.area) <= perimeter * 1e-7 * size * 1.01
    assert len(r.inner) < len(r_even.inner)
