"""The compiled bookkeeping of an SSS arc's two levels (``_kernels_levels``) and the closed-form dual
of an SSS state (``sss._dual_from_phi_closed``), each against the numpy code it replaces."""

import numpy as np
import pytest
from _arcs import random_arc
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


@needs_numba
def test_coarse_guess_is_the_hermite_cubic_of_the_ends():
    coarse_guess = _levels()[0]
    rng = np.random.default_rng(3)
    for m in (2, 3, 17, 48):
        T, Y, _, D, *_ = random_arc(rng, 2)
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
            T, Y, XY, D, tc, yc, dc, lam, u = random_arc(rng, m)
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
    T, Y, XY, D, tc, yc, dc, lam, u = random_arc(np.random.default_rng(1), 4)
    Tn, _, _, nsub, tn, *_ = to_dense(geom.X, T, Y, XY, D, tc, yc, dc, lam, *u, 1e-12, 50)
    assert len(tn) == 0 and nsub.sum() > 50 and len(Tn) == 5


@needs_numba
def test_assemble_arc_matches_the_numpy_route(tame_tripods):
    assemble_arc = _levels()[2]
    rng = np.random.default_rng(9)
    geom = _geometry(tame_tripods[0])
    T, Y, XY, D, tn, yn, dn, lam, u = random_arc(rng, 12)
    FF = rng.normal(size=(2, 3, 3))
    To, Yo, XYo, Fo, Do = assemble_arc(geom.X, T, Y, XY, FF, D, tn, yn, dn, lam, *u)
    xn, fn = TR._forces_xy(geom, lam, tuple(u))
    assert np.array_equal(To, np.concatenate([T[:1], tn, T[1:]]))
    assert np.array_equal(Yo, np.concatenate([Y[:1], yn, Y[1:]]))
    assert np.array_equal(Do, np.concatenate([D[:1], dn, D[1:]]))
    assert np.allclose(XYo, np.concatenate([XY[:1], xn, XY[1:]]), rtol=1e-13, atol=1e-15)
    assert np.allclose(Fo, np.concatenate([FF[:1], fn, FF[1:]]), rtol=0, atol=1e-15)


@needs_numba
@pytest.mark.parametrize("walk", [np.inf, TR._WALK_SPAN])
def test_boundaries_with_and_without_the_compiled_levels_agree(monkeypatch, walk):
    """Whole boundaries of wide tripods (their fallbacks included: some arcs' coarse nodes need
    re-guessing) are the same curve, sampled to the same tolerance, with either bookkeeping.

    With ``walk`` infinite every coarse level is one batch from the cubic of the arc's ends (as the
    numpy route's), whose misses go to the numpy fallbacks; with the default the compiled route
    walks the long arcs' coarse levels (``_sss_trace._WALK_SPAN``), where those misses are rare."""
    monkeypatch.setattr(TR, "_WALK_SPAN", walk)
    rng = np.random.default_rng(23)
    cs = [random_wide_tripod(np.random.default_rng([11, 3, i])) for i in range(40)]
    fallback_counts(reset=True)
    compiled = [analytic_region(c, tol=1e-7) for c in cs]
    ran = fallback_counts(reset=True)
    if walk == np.inf:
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


def _order(c):
    P = c.points
    turn = (P[1, 0] - P[0, 0]) * (P[2, 1] - P[0, 1]) - (P[1, 1] - P[0, 1]) * (P[2, 0] - P[0, 0])
    return [0, 1, 2] if turn > 0 else [0, 2, 1]


@needs_numba
def test_compiled_linear_pieces_match_the_plain_float_closed_forms():
    """``_kernels_linear`` (compiled) and ``assemble._linear_pieces_py`` (plain floats: Prop. 2.2's
    two-contact segments, eq. 7-8's SSI segments) give the same pieces, in the same order, with the
    same end points, forces, duals and angles, on tame and wide tripods and on the quasi-flat
    thresholds where segments shrink to points or SSI candidates appear and vanish."""
    from test_boundary_assemble import _nearly_collinear, _quasi_flat_threshold

    assert _kernels.linear_kernel() is not None
    rng = np.random.default_rng(31)
    cs = [random_tame_tripod(rng) for _ in range(60)] + [random_wide_tripod(rng) for _ in range(60)]
    cs += [poise.scene("paper-experiment"), poise.scene("motivational"), poise.scene("flat-tripod")]
    # a contact's mu a hair either side of its quasi-flat threshold (segments shrink to points, SSI
    # candidates appear and vanish), and nearly collinear contacts
    cs += [_quasi_flat_threshold(rng) for _ in range(30)]
    cs += [c for c in (_nearly_collinear(rng) for _ in range(10)) if c.is_tame]
    kinds = set()
    for c in cs:
        geom = _geometry(c)
        a, da = A._linear_pieces(geom, _order(c))
        b, db = A._linear_pieces_py(geom, _order(c))
        assert [(p.kind, p.i, p.j, p.k) for p in a] == [(p.kind, p.i, p.j, p.k) for p in b]
        assert [d[2:] for d in da] == [d[2:] for d in db]
        for p, q in zip(a, b):
            kinds.add(p.kind)
            assert p.theta == pytest.approx(q.theta, abs=1e-13)
            for x, y in ((p.points, q.points), (p.forces, q.forces), (p.dual, q.dual)):
                x, y = np.asarray(x), np.asarray(y)
                assert np.array_equal(np.isnan(x), np.isnan(y))
                assert np.allclose(x[~np.isnan(x)], y[~np.isnan(y)], rtol=1e-12, atol=1e-13)
            if p.kind == "SSI":
                assert np.allclose(p.phi, q.phi, rtol=0, atol=1e-12)
        for d, e in zip(da, db):
            assert np.allclose(d[0], e[0], atol=1e-13) and np.allclose(d[1], e[1], atol=1e-13)
    assert kinds == {"two-contact", "SSI"}


@needs_numba
def test_compiled_end_states_match_the_plain_float_ones():
    """The SSS end states of two-contact corners (``_kernels_linear._corner``: eq. 10-11's tangent
    planes through ``z``, the closed-form dual) and the one-sided slopes at SSI ends
    (``_ssi_end_derivative``) against ``assemble._corner_state_py`` and
    ``_sss_trace.ssi_end_derivative_py``, and the corner states against the four SSS equations."""
    assert _kernels.corner_kernel() is not None and _kernels.ssi_end_kernel() is not None
    rng = np.random.default_rng(41)
    cs = [random_tame_tripod(rng) for _ in range(60)] + [random_wide_tripod(rng) for _ in range(60)]
    n_corner = n_ssi = 0
    for c in cs:
        geom = _geometry(c)
        lin, _ = A._linear_pieces_py(geom, _order(c))
        for p in lin:
            for end in (0, 1):
                if p.kind == "two-contact":
                    a, b = A._corner_state(geom, p, end), A._corner_state_py(geom, p, end)
                    assert (a is None) == (b is None)
                    if a is None:
                        continue
                    n_corner += 1
                    assert np.allclose(a[0], b[0], rtol=0, atol=1e-12)
                    assert np.allclose(a[1], b[1], rtol=1e-10, atol=1e-10)
                    assert a[2] == pytest.approx(b[2], abs=1e-12)
                    # independently: the dual state solves the SSS equations at that normal
                    assert np.abs(S._eval(geom, np.array([a[2]]), a[1][None, :])[0]).max() <= 1e-8
                else:
                    f = p.forces[end]
                    phi = p.phi.copy()
                    phi[p.k] = np.arctan2(f[p.k] @ geom.T[p.k], f[p.k] @ geom.S[p.k])
                    a = TR.ssi_end_derivative(geom, p.theta, p.dual, p.i, p.j, p.k, phi)
                    b = TR.ssi_end_derivative_py(geom, p.theta, p.dual, p.i, p.j, p.k, phi)
                    assert (a is None) == (b is None)
                    if a is not None:
                        n_ssi += 1
                        assert np.allclose(a, b, rtol=1e-9, atol=1e-9 * np.abs(b).max())
    assert n_corner > 30 and n_ssi > 30


@needs_numba
def test_emptiness_certificates_are_farkas_certificates():
    """``_kernels_linear._empty_proof`` on wide tripods without linear pieces (Corollary 4.1: one
    SSS loop, or nothing): each certificate it returns puts every ``c_i = a + b (-y_i, x_i, 0)`` in
    its dual cone with ``a_z < 0`` (checked here), the conic program of the loop's seed agrees that
    the region is empty, and it finds most of them. On stances with a region it finds none."""
    fast = _kernels.empty_kernel()
    assert fast is not None
    found = missed = 0
    for i in range(400):
        c = random_wide_tripod(np.random.default_rng([11, 3, i]))
        geom = _geometry(c)
        lin, dots = A._linear_pieces_py(geom, _order(c))
        if lin or dots:
            continue
        cert = np.empty(4)
        empty = fast(geom.X, geom.N, geom.S, geom.T, geom.mu, cert)
        conic_empty = TR.seed_dual(geom, 0.0) is None
        if empty:
            a, b = cert[:3], cert[3]
            assert a[2] < 0
            for k in range(3):
                ck = a + b * np.array([-geom.X[k, 1], geom.X[k, 0], 0.0])
                assert ck @ geom.N[k] > geom.mu[k] * np.hypot(ck @ geom.S[k], ck @ geom.T[k])
            assert conic_empty
            found += 1
        elif conic_empty:
            missed += 1
    assert found > 30 and missed <= 0.2 * found
    # on any stance (linear pieces or not) a certificate means no CoM at all: the numeric route agrees
    rng = np.random.default_rng(8)
    n_region = 0
    for c in [random_tame_tripod(rng) for _ in range(100)] + [poise.scene("paper-experiment")]:
        geom = _geometry(c)
        empty = fast(geom.X, geom.N, geom.S, geom.T, geom.mu, np.empty(4))
        numeric = poise.region(c, method="numeric", tol=1e-3).status
        assert numeric == "empty" or not empty
        n_region += numeric != "empty"
    assert n_region > 50


@needs_numba
def test_merge_arc_is_the_stable_sort_of_the_concatenation(tame_tripods):
    """``_kernels_levels._merge_arc`` (a refinement level merged into its arc in one pass) against
    ``_refine_levels``' numpy route: concatenate, stable argsort, gather; it declines (empty) where
    a new normal is not strictly inside its interval."""
    merge = _levels()[3]
    rng = np.random.default_rng(13)
    geom = _geometry(tame_tripods[1])
    n = 40
    T = np.cumsum(rng.uniform(0.01, 0.1, size=n))
    Y, D, XY = rng.normal(size=(n, 4)), rng.normal(size=(n, 4)), rng.normal(size=(n, 2))
    FF = rng.normal(size=(n, 3, 3))
    ia = np.sort(rng.choice(n - 1, size=12, replace=False))
    k = rng.integers(1, 5, size=12)
    at = np.repeat(ia, k)
    frac = np.concatenate([np.arange(1, q + 1) / (q + 1) for q in k])
    tn = T[at] + frac * (T[at + 1] - T[at])
    m = len(tn)
    yn, dn = rng.normal(size=(m, 4)), rng.normal(size=(m, 4))
    lam = rng.uniform(0.1, 1, size=(3, m))
    u = [np.ascontiguousarray(rng.normal(size=(3, m))) for _ in range(3)]
    To, Yo, XYo, Fo, Do = merge(geom.X, T, Y, XY, FF, D, at, tn, yn, dn, lam, *u)
    xn, fn = TR._forces_xy(geom, lam, tuple(u))
    order = np.argsort(np.concatenate([T, tn]), kind="stable")
    assert np.array_equal(To, np.concatenate([T, tn])[order])
    assert np.array_equal(Yo, np.concatenate([Y, yn])[order])
    assert np.array_equal(Do, np.concatenate([D, dn])[order])
    assert np.allclose(XYo, np.concatenate([XY, xn])[order], rtol=1e-13, atol=1e-15)
    assert np.allclose(Fo, np.concatenate([FF, fn])[order], rtol=0, atol=1e-15)
    bad = tn.copy()
    bad[3] = T[at[3] + 1]  # on the interval's end: left to the sort
    assert len(merge(geom.X, T, Y, XY, FF, D, at, bad, yn, dn, lam, *u)[0]) == 0
