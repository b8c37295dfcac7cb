"""The compiled bookkeeping of an SSS arc's two levels (``_kernels_levels``) and the closed-form dual
of an SSS state (``sss._dual_from_phi_closed``), each against the numpy code it replaces."""

import numpy as np
import pytest
from test_boundary_assemble import _dist_to_polygon

import poise
from poise.boundary import _kernels, analytic_region, fallback_counts
from poise.boundary import _sss_trace as TR
from poise.boundary import assemble as A
from poise.boundary import sss as S
from poise.testing import random_tame_tripod, random_wide_tripod

needs_numba = pytest.mark.skipif(_kernels.kernel() is None, reason="needs numba (the 'fast' extra)")


def _geometry(c):
    x0 = c.points.mean(axis=0)
    return S.Geometry((c.points - x0) / c.scale, c.normals, c.tangent_s, c.tangent_t, c.mu)


def _levels():
    lv = _kernels.levels_kernel()
    assert lv is not None
    return lv


def _random_arc(rng, m):
    """Two end states and ``m - 1`` coarse nodes in between, with random (not physical) values."""
    T = np.sort(rng.uniform(-1, 2, size=2))
    Y, D = rng.normal(size=(2, 4)), rng.normal(size=(2, 4))
    XY = rng.normal(scale=0.3, size=(2, 2))
    tc = np.sort(rng.uniform(T[0], T[1], size=m - 1))
    yc, dc = rng.normal(size=(m - 1, 4)), rng.normal(size=(m - 1, 4))
    lam = rng.uniform(0.1, 1.0, size=(3, m - 1))
    u = [np.ascontiguousarray(rng.normal(size=(3, m - 1))) for _ in range(3)]
    return T, Y, XY, D, tc, yc, dc, lam, u


@needs_numba
def test_coarse_guess_is_the_hermite_cubic_of_the_ends():
    coarse_guess = _levels()[0]
    rng = np.random.default_rng(3)
    for m in (2, 3, 17, 48):
        T, Y, _, D, *_ = _random_arc(rng, 2)
        tc, yc = np.empty(m - 1), np.empty((m - 1, 4))
        coarse_guess(T, Y, D, m, tc, yc)
        s = np.arange(1, m) / m
        span = T[1] - T[0]
        ref = TR._horner(np.repeat(TR._hermite_coeffs(np.array([span]), Y[:1], Y[1:], D[:1], D[1:]), m - 1, axis=0), s)
        assert np.allclose(tc, T[0] + s * span, rtol=0, atol=1e-15)
        assert np.allclose(yc, ref, rtol=1e-14, atol=1e-14)
        # an independent check: the cubic takes the end values and slopes
        if m == 48:
            h = 1e-6
            near = TR._hermite(T[:1], T[1:], Y[:1], Y[1:], D[:1], D[1:], np.array([T[0] + h]))[0]
            assert np.allclose(near, Y[0] + h * D[0], atol=1e-10)


@needs_numba
def test_to_dense_matches_the_numpy_route(tame_tripods):
    """CoMs (eq. 5), sags, counts, dense normals, guesses, slopes, intervals and links as the numpy
    code of ``_two_levels`` computes them from the same coarse nodes."""
    to_dense = _levels()[1]
    rng = np.random.default_rng(5)
    for c in tame_tripods[:6]:
        geom = _geometry(c)
        for m in (2, 5, 30):
            T, Y, XY, D, tc, yc, dc, lam, u = _random_arc(rng, m)
            for tol in (1e-2, 1e-5):
                Tn, Yn, Dn, nsub, tn, guess, dn, rep, link = to_dense(geom.X, T, Y, XY, D, tc, yc, dc, lam, *u, tol, 10**6)
                xc, _ = TR._forces_xy(geom, lam, tuple(u))
                assert np.array_equal(Tn, np.concatenate([T[:1], tc, T[1:]]))
                assert np.array_equal(Yn, np.concatenate([Y[:1], yc, Y[1:]]))
                assert np.array_equal(Dn, np.concatenate([D[:1], dc, D[1:]]))
                sag = TR._sag_all_np(np.concatenate([XY[:1], xc, XY[1:]]), Tn)
                want = TR._counts(sag, tol, 1, 10**6)
                # (a count is a ceiling: round-off in the CoMs may move one across an integer)
                assert np.abs(nsub - want).max() <= 1 and (nsub == want).mean() > 0.9
                rtn, rguess, rdn, rrep = TR._dense_nodes_np(Tn, Yn, Dn, nsub)
                assert np.allclose(tn, rtn, rtol=0, atol=1e-15)
                assert np.allclose(guess, rguess, rtol=1e-13, atol=1e-13)
                assert np.array_equal(np.isnan(dn), np.isnan(rdn))
                assert np.array_equal(dn[~np.isnan(dn)], rdn[~np.isnan(rdn)])
                assert np.array_equal(rep, rrep)
                assert np.array_equal(link, TR._links(rrep))


@needs_numba
def test_to_dense_reports_too_many_points():
    to_dense = _levels()[1]
    geom = _geometry(poise.scene("paper-experiment"))
    T, Y, XY, D, tc, yc, dc, lam, u = _random_arc(np.random.default_rng(1), 4)
    Tn, _, _, nsub, tn, *_ = to_dense(geom.X, T, Y, XY, D, tc, yc, dc, lam, *u, 1e-12, 50)
    assert len(tn) == 0 and nsub.sum() > 50 and len(Tn) == 5


@needs_numba
def test_assemble_arc_matches_the_numpy_route(tame_tripods):
    assemble_arc = _levels()[2]
    rng = np.random.default_rng(9)
    geom = _geometry(tame_tripods[0])
    T, Y, XY, D, tn, yn, dn, lam, u = _random_arc(rng, 12)
    FF = rng.normal(size=(2, 3, 3))
    To, Yo, XYo, Fo, Do = assemble_arc(geom.X, T, Y, XY, FF, D, tn, yn, dn, lam, *u)
    xn, fn = TR._forces_xy(geom, lam, tuple(u))
    assert np.array_equal(To, np.concatenate([T[:1], tn, T[1:]]))
    assert np.array_equal(Yo, np.concatenate([Y[:1], yn, Y[1:]]))
    assert np.array_equal(Do, np.concatenate([D[:1], dn, D[1:]]))
    assert np.allclose(XYo, np.concatenate([XY[:1], xn, XY[1:]]), rtol=1e-13, atol=1e-15)
    assert np.allclose(Fo, np.concatenate([FF[:1], fn, FF[1:]]), rtol=0, atol=1e-15)


@needs_numba
def test_boundaries_with_and_without_the_compiled_levels_agree(monkeypatch):
    """Whole boundaries of wide tripods (their fallbacks included: some arcs' coarse nodes need
    re-guessing) are the same curve, sampled to the same tolerance, with either bookkeeping."""
    rng = np.random.default_rng(23)
    cs = [random_wide_tripod(np.random.default_rng([11, 3, i])) for i in range(40)]
    fallback_counts(reset=True)
    compiled = [analytic_region(c, tol=1e-7) for c in cs]
    ran = fallback_counts(reset=True)
    assert ran.get("coarse_continuation", 0) > 0  # (the compiled path hands over to the numpy fallbacks)
    monkeypatch.setattr(_kernels, "_LEVELS", None)
    assert _kernels.levels_kernel() is None
    for c, a in zip(cs, compiled):
        b = analytic_region(c, tol=1e-7)
        assert a.status == b.status
        if a.status != "bounded":
            continue
        size = float(np.ptp(b.inner, axis=0).max())
        assert abs(a.area - b.area) <= 1e-7 * size**2
        for p, q in ((a.inner, b.outer), (b.inner, a.outer)):  # each inner inside the other's outer
            pts = p[rng.permutation(len(p))[:200]]
            assert (_dist_to_polygon(q, pts) <= 1e-9 * size).all()
        assert len(a.inner) == pytest.approx(len(b.inner), rel=0.05)


def test_closed_form_dual_matches_the_null_space():
    """At the corner states of two-contact segments (where eq. 10 holds) the closed form gives the
    SVD's null vector; it solves the nine equations ``a + x_i x m = kappa_i eta_i``."""
    rng = np.random.default_rng(17)
    n = 0
    for c in [random_tame_tripod(rng) for _ in range(30)] + [random_wide_tripod(rng) for _ in range(30)]:
        geom = _geometry(c)
        P = c.points
        turn = (P[1, 0] - P[0, 0]) * (P[2, 1] - P[0, 1]) - (P[1, 1] - P[0, 1]) * (P[2, 0] - P[0, 0])
        lin, _ = A._linear_pieces(geom, [0, 1, 2] if turn > 0 else [0, 2, 1])
        for p in lin:
            if p.kind != "two-contact":
                continue
            for end in (0, 1):
                st = A._corner_state(geom, p, end)
                if st is None:
                    continue
                phi = st[0]
                got = S._dual_from_phi_closed(geom, phi)
                assert got is not None
                ref = S._dual_from_phi_svd(geom, phi)
                y, theta, kappa = got
                assert np.allclose(y, ref[0], rtol=1e-9, atol=1e-9)
                assert abs(np.angle(np.exp(1j * (theta - ref[1])))) <= 1e-9
                assert np.allclose(kappa, ref[2], rtol=1e-9, atol=1e-9)
                # the nine equations, independently: c_i = a + x_i x m with m = (sin, -cos, -b)
                m = np.array([np.sin(theta), -np.cos(theta), -y[3]])
                eta = np.array([S.eta_vec(geom.N[i], geom.S[i], geom.T[i], geom.mu[i], phi[i]) for i in range(3)])
                cs = y[:3] + np.cross(geom.X, m)
                assert np.allclose(cs, kappa[:, None] * eta, atol=1e-10)
                n += 1
    assert n > 20


def test_closed_form_dual_declines_where_eq_10_fails():
    """Off the SSS curve (random angles) the nine equations have no solution: the closed form
    returns None (the SVD fallback then gives the least-squares null vector, as before)."""
    rng = np.random.default_rng(2)
    geom = _geometry(poise.scene("paper-experiment"))
    declined = sum(S._dual_from_phi_closed(geom, rng.uniform(-np.pi, np.pi, size=3)) is None for _ in range(50))
    assert declined >= 48
    phi = rng.uniform(-np.pi, np.pi, size=3)
    y, theta, kappa = S.dual_from_phi(geom, phi)
    ref = S._dual_from_phi_svd(geom, phi)
    assert np.array_equal(y, ref[0]) and theta == ref[1]
