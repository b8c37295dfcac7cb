"""Tracing the SSS curves of :mod:`.sss`: certified sampling of an arc between two known end states
(two batched levels, then level-by-level refinement), sequential continuation, the derivative at an
SSI end, and the single loop seeded from a conic program.

Split out of :mod:`.sss` (behaviour unchanged); :mod:`.sss` re-exports every name. The local
pieces (Hermite interpolation, the slope at an SSI end, the conic seed) are in :mod:`._sss_local`,
the single loop in :mod:`._sss_loop`, where the points go (counts, densities, guesses) in
:mod:`._sss_nodes`.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SolverError
from . import _kernels
from ._sag import _sag_pair_np
from ._sss_local import (  # noqa: F401 (split out; importable here as before)
    _hermite,
    _hermite_coeffs,
    _horner,
    seed_dual,
    ssi_end_derivative,
    ssi_end_derivative_py,
)
from ._sss_nodes import (  # noqa: F401 (split out; importable here as before)
    _END_RATIO,
    _UNEVEN,
    _UNEVEN_MIN,
    _count_one,
    _counts,
    _dense_nodes,
    _dense_nodes_np,
    _graded_fracs,
    _links,
    _node_density_np,
    _refine_nodes_np,
    _uneven,
)
from ._sss_newton import (
    _PRIMAL_TOL,
    _batch,
    _count,
    _derivative,
    _forces_xy,
    newton,
    primal,
    repair,
)

if TYPE_CHECKING:
    from .sss import Geometry


def _march(geom, ta, ya, da, tb, yb, *, max_steps: int = 400):
    """Sequential continuation from ``(ta, ya)`` towards ``tb`` (exclusive), adaptive steps.

    The fallback where batched guesses are too far off (long arcs with fast-turning forces).
    Returns the intermediate states ``(theta (q,), y (q, 4))``.
    """
    _count("march")
    span = tb - ta
    h = span / 16
    t, y = ta, np.asarray(ya, dtype=float)
    d = None if (da is None or not np.isfinite(da).all()) else np.asarray(da, dtype=float)
    out_t, out_y = [], []
    for _ in range(max_steps):
        if out_t and tb - t <= 0.05 * span:
            break  # close to the end state: the next level refines the rest (it is short)
        if t + h >= tb - 1e-9 * span:
            if out_t or h <= 0.05 * span:
                break  # the end state is known: the next levels refine up to it
            h = 0.5 * (tb - t)
        if h <= 1e-6 * span:
            # continuation stalls (a dual c_k nearly vanishes along the way): seed a point halfway
            # to the end from the support problem's conic program, then continue from it
            tm = t + 0.5 * (tb - t)
            _count("march_conic_seed")
            try:
                ys = seed_dual(geom, tm)
            except SolverError:
                ys = None
            if ys is None:
                break
            yn, ok = newton(geom, np.array([tm]), ys[None, :])
            if not ok[0]:
                break
            t, y = tm, yn[0]
            dd = _derivative(geom, np.array([t]), yn)[0]
            d = dd if np.isfinite(dd).all() else None
            out_t.append(t)
            out_y.append(y)
            h = 0.25 * (tb - t)
            continue
        if d is not None:
            guess = y + h * d
        else:
            guess = y + (h / (tb - t)) * (np.asarray(yb) - y)
        yn, ok = newton(geom, np.array([t + h]), guess[None, :])
        if ok[0]:
            t += h
            y = yn[0]
            dd = _derivative(geom, np.array([t]), yn)[0]
            d = dd if np.isfinite(dd).all() else None
            out_t.append(t)
            out_y.append(y)
            h *= 1.6
        else:
            h *= 0.35
    else:
        raise SolverError("SSS continuation did not reach the end of its arc")
    if not out_t:
        if tb - t > 1e-9 * span:
            raise SolverError("SSS continuation failed to converge")
        return np.zeros(0), np.zeros((0, 4))
    return np.array(out_t), np.array(out_y)


def _sag_all(xy, t):
    """:func:`_sag_all_np`, in one compiled pass when the kernel is loaded."""
    fast = _kernels.sag_kernel()
    if fast is None or len(t) < 2:
        return _sag_all_np(xy, t)
    out = np.empty(len(t) - 1)
    fast(np.ascontiguousarray(xy, dtype=float), np.ascontiguousarray(t, dtype=float), out)
    return out


def _sag_all_np(xy, t):
    """Distance from the tangent-line intersection to the chord, for consecutive support points
    ``xy`` (m, 2) at normals ``t`` (m,): a certified bound on the gap between the polygon through
    them and the convex curve between them, shape (m - 1,).

    With chord ``c = p_b - p_a`` and normals ``d_a, d_b``, the tangent lines meet at
    ``p_a + (d_b . c / sin(t_b - t_a)) d_a^perp``, at height ``|d_a . c| |d_b . c| / (|c| |sin(t_b - t_a)|)``
    above the chord.
    """
    if len(t) == 2:
        return _sag_pair_np(xy, t)
    c, s_ = np.cos(t), np.sin(t)
    ch = xy[1:] - xy[:-1]
    cx, cy = ch[:, 0], ch[:, 1]
    dt = t[1:] - t[:-1]
    cl = np.hypot(cx, cy)
    with np.errstate(all="ignore"):
        dist = np.abs((c[:-1] * cx + s_[:-1] * cy) * (c[1:] * cx + s_[1:] * cy) / (cl * np.sin(dt)))
    # The triangle chord / tangent lines has base angles summing to the turn dtheta, so its
    # height is at most chord * tan(dtheta / 2) / 2: a bound that stays sound where nearly parallel
    # tangents make the intersection ill-conditioned (round-off in the points moves it far off).
    # A turn of pi or more bounds nothing (the tangent lines do not close a triangle).
    adt = np.abs(dt)
    with np.errstate(all="ignore"):
        cap = 0.5 * cl * np.tan(0.5 * adt)
    sag = np.where(dist <= cap, dist, cap)  # (nan distances compare False)
    sag[adt >= np.pi] = np.inf
    return sag


def trace_arc(geom: Geometry, theta0, y0, x0, f0, theta1, y1, x1, f1, tol_abs, *, d0=None, d1=None, max_points=200_000):
    """Sample one SSS arc between two end states, certified to ``tol_abs`` (chord-to-curve).

    ``theta1 > theta0``; the end states come from the neighbouring linear pieces (Corollary 4.1),
    ``d0, d1`` their ``dy/dtheta`` when known. The common case takes two batched levels
    (:func:`_two_levels`); whatever is left (unknown end slopes, points that did not converge,
    intervals still above the tolerance) is refined level by level (:func:`_refine_levels`).

    Returns
    -------
    theta : ndarray, shape (n,)
    y : ndarray, shape (n, 4)
    xy : ndarray, shape (n, 2)
    forces : ndarray, shape (n, 3, 3)
        Including both end points.
    """
    T = np.array([theta0, theta1])
    Y = np.array([y0, y1], dtype=float)
    XY = np.array([x0, x1], dtype=float)
    FF = np.array([f0, f1], dtype=float)
    D = np.empty((2, 4))  # derivatives (nan where unknown: the end states)
    D[0] = np.nan if d0 is None else d0
    D[1] = np.nan if d1 is None else d1
    SAG = _sag_all(XY, T)
    if SAG[0] > tol_abs and np.isfinite(D).all():
        fast = _two_levels(geom, T, Y, XY, FF, D, SAG[0], tol_abs, max_points)
        if fast is not None:
            T, Y, XY, FF, D, SAG = fast
        else:
            _count("coarse_level_failed")
    return _refine_levels(geom, T, Y, XY, FF, D, SAG, tol_abs, max_points)


#: Residual at which a coarse node is good enough to seed the dense level (one Newton step there
#: squares its error; the dense level re-solves it to ``ftol``).
_PROVISIONAL = 1e-8


#: Most plain Newton steps per point of the dense level. One step from the Hermite guess is
#: enough in the middle of an arc; near its ends (a dual ``c_k`` vanishing) the guess is worse and
#: a single step left up to a third of an arc's points to the damped numpy :func:`newton` (issue
#: 11's slow stances). Points stop as soon as they converge (the compiled kernel checks each).
_DENSE_ITERS = 4


def _continue(geom: Geometry, t0, y0, d0, theta, *, iters: int, ftol: float, max_halvings: int = 12):
    """Sequential continuation from ``(t0, y0)`` (slope ``d0``) through the normals ``theta`` (m,)
    in order (tangent predictor, plain Newton corrector, halved steps where it fails); see
    :func:`._kernels._sss_continue`, compiled when numba is installed, else the same loop here
    on numpy batches of one point.

    Returns ``(y (m, 4), ok (m,), lam (3, m), u (three (3, m) arrays), dy (m, 4), pres (m,))``;
    after the first node that cannot be reached every later one has ``ok`` False.
    """
    theta = np.ascontiguousarray(theta, dtype=float)
    y0 = np.ascontiguousarray(y0, dtype=float)
    d0 = np.ascontiguousarray(d0, dtype=float)
    cont = _kernels.continuation()
    if cont is not None:
        y, ok, lam, u, dy, pres = cont(
            geom.X, geom.N, geom.S, geom.T, geom.mu, float(t0), y0, d0, theta, iters, ftol, max_halvings
        )
        return y, ok, lam, (u[0], u[1], u[2]), dy, pres
    m = len(theta)
    if m > 6:
        return _continue_strided(geom, t0, y0, d0, theta, iters=iters, ftol=ftol, max_halvings=max_halvings)
    return _continue_py(geom, t0, y0, d0, theta, iters=iters, ftol=ftol, max_halvings=max_halvings)


def _continue_strided(geom: Geometry, t0, y0, d0, theta, *, iters: int, ftol: float, max_halvings: int, stride=4):
    """The numpy route of :func:`_continue` on many nodes: walk every ``stride``-th node (and the
    last) sequentially, then solve the others in one batch from the Hermite cubics between the
    walked states (numpy's cost is per call, not per point); what that misses is walked from the
    walked node before it."""
    m = len(theta)
    walk = np.unique(np.concatenate([np.arange(stride - 1, m, stride), [m - 1]]))
    y, ok, lam, u, dy, pres = _continue_py(geom, t0, y0, d0, theta[walk], iters=iters, ftol=ftol, max_halvings=max_halvings)
    y_out = np.full((m, 4), np.nan)
    ok_out = np.zeros(m, dtype=bool)
    lam_out = np.full((3, m), np.nan)
    u_out = [np.full((3, m), np.nan) for _ in range(3)]
    dy_out = np.full((m, 4), np.nan)
    pres_out = np.full(m, np.inf)

    def put(idx, y_, ok_, lam_, u_, dy_, pres_):
        y_out[idx], ok_out[idx], lam_out[:, idx], dy_out[idx], pres_out[idx] = y_, ok_, lam_, dy_, pres_
        for a_ in range(3):
            u_out[a_][:, idx] = u_[a_]

    put(walk, y, ok, lam, u, dy, pres)
    if not ok.all():  # (the walk stopped: so does the continuation)
        first = walk[np.flatnonzero(~ok)[0]]
        ok_out[first:] = False
        return y_out, ok_out, lam_out, tuple(u_out), dy_out, pres_out
    rest = np.setdiff1d(np.arange(m), walk)
    kt = np.concatenate([[float(t0)], theta[walk]])
    ky = np.vstack([y0[None, :], y])
    kd = np.vstack([d0[None, :], dy])
    q = np.searchsorted(walk, rest)  # interval [kt[q], kt[q + 1]] holds node rest
    guess = _hermite(kt[q], kt[q + 1], ky[q], ky[q + 1], kd[q], kd[q + 1], theta[rest])
    yb, okb, lb, ub, db, pb = _batch(geom, theta[rest], guess, iters=iters, ftol=ftol, slopes=True)
    okb = okb & np.isfinite(db).all(axis=1)
    put(rest[okb], yb[okb], True, lb[:, okb], tuple(a_[:, okb] for a_ in ub), db[okb], pb[okb])
    for j in np.flatnonzero(~okb).tolist():
        qi = int(q[j])
        yj, okj, lj, uj, dj, pj = _continue_py(
            geom, kt[qi], ky[qi], kd[qi], theta[rest[j] : rest[j] + 1], iters=iters, ftol=ftol, max_halvings=max_halvings
        )
        if okj[0]:
            put(rest[j : j + 1], yj, True, lj, uj, dj, pj)
    if not ok_out.all():
        ok_out[int(np.flatnonzero(~ok_out)[0]) :] = False
    return y_out, ok_out, lam_out, tuple(u_out), dy_out, pres_out


def _continue_py(geom: Geometry, t0, y0, d0, theta, *, iters: int, ftol: float, max_halvings: int):
    """The numpy route of :func:`_continue`, node by node (batches of one point)."""
    m = len(theta)
    y_out = np.full((m, 4), np.nan)
    ok_out = np.zeros(m, dtype=bool)
    lam_out = np.full((3, m), np.nan)
    u_out = [np.full((3, m), np.nan) for _ in range(3)]
    dy_out = np.full((m, 4), np.nan)
    pres = np.full(m, np.inf)
    t, y, d = float(t0), y0.copy(), d0.copy()
    for j, tj in enumerate(theta.tolist()):
        h, fails, reached = tj - t, 0, False
        while fails <= max_halvings:
            tt = tj if (h > 0 and t + h > tj) or (h < 0 and t + h < tj) or h == 0 else t + h
            yy, ok, lam, u, dy, pr = _batch(geom, np.array([tt]), (y + (tt - t) * d)[None, :], iters=iters, ftol=ftol, slopes=True)
            if not (ok[0] and np.isfinite(dy[0]).all()):
                h *= 0.5
                fails += 1
                continue
            fails, t, y, d = 0, tt, yy[0], dy[0]
            if tt == tj:
                y_out[j], dy_out[j], ok_out[j], lam_out[:, j], pres[j] = y, d, True, lam[:, 0], pr[0]
                for a_ in range(3):
                    u_out[a_][:, j] = u[a_][:, 0]
                reached = True
                break
            h *= 2.0
        if not reached:
            break
    return y_out, ok_out, lam_out, tuple(u_out), dy_out, pres


def _rescue(geom: Geometry, Tn, Yn, Dn, rep, tn, out, *, key: str = "dense_continuation"):
    """Points of the dense level that Newton did not bring in from their Hermite guesses, reached
    by continuation instead, from the coarse node that starts their interval.

    Where a dual ``c_k`` nearly vanishes inside an arc (the contact almost stops sliding: its force
    turns fast), ``y(theta)`` bends sharply between two coarse nodes and the cubic through them is
    off by more than Newton's basin (issue 11's slow stances ran these points through the damped
    numpy Newton, about 30 steps each). ``out`` is :func:`_batch`'s output; returns it updated
    (with the slopes ``dy`` of the points reached, where ``out`` has slopes). ``key`` names the
    count (:func:`poise.boundary.fallback_counts`): the refinement levels use this too
    (``refine_continuation``, :func:`_refine_solve`).
    """
    # (``out``'s arrays are updated in place: they are :func:`_batch`'s, which no caller reads again.
    # Few numpy calls in the common case, the bad points all in one interval and all reached: at a
    # loose ``tol`` this is a sixth of a long arc's time, most of it numpy's cost per call)
    y, ok, lam, u, dy, pres = out
    bad = np.flatnonzero(~ok)
    _count(key)
    rb = rep[bad]
    q0 = int(rb[0])
    if q0 == int(rb[-1]) and (rb == q0).all():
        groups = ((q0, bad),)
    else:
        groups = tuple((q, bad[rb == q]) for q in np.unique(rb).tolist())
    for q, sel in groups:
        if not all(map(math.isfinite, Dn[q].tolist())):
            continue
        yq, okq, lq, uq, dq, pq = _continue(geom, Tn[q], Yn[q], Dn[q], tn[sel], iters=8, ftol=_FTOL)
        if okq.all():
            y[sel], ok[sel], lam[:, sel], pres[sel] = yq, True, lq, pq
            if dy is not None:
                dy[sel] = dq
            for a_, b_ in zip(u, uq):
                a_[:, sel] = b_
            continue
        g = sel[okq]
        y[g], ok[g], lam[:, g], pres[g] = yq[okq], True, lq[:, okq], pq[okq]
        if dy is not None:
            dy[g] = dq[okq]
        for a_, b_ in zip(u, uq):
            a_[:, g] = b_[:, okq]
    return y, ok, lam, u, dy, pres


def _refine_solve(geom: Geometry, T, Y, D, ia, rep, tn, guess):
    """The new points ``tn`` of a refinement level (:func:`_refine_levels`; interval ``ia[rep]`` of
    the arc ``T, Y, D`` each, Hermite or linear ``guess``), with their slopes: up to 8 plain Newton
    steps per point; those that do not converge are reached by continuation from the node that
    starts their interval (:func:`_rescue`) before :func:`repair`'s fallbacks (more plain steps, the
    damped :func:`newton`) see what is left. Returns ``(y, ok, lam, u, dy)`` as :func:`solve_batch`.

    A refinement level inside an arc is where the dense level missed a sharp bend (a dual ``c_k``
    nearly vanishing: the contact almost stops sliding and its force turns fast): the cubic through
    the interval's ends is then off by more than Newton's basin, and the damped numpy Newton took
    about 1 ms for a handful of points (issue 11's slowest stance for its size, 374 of
    ``bench_wide.py``); the walk from the interval's start takes tens of microseconds.
    """
    out = _batch(geom, tn, guess, iters=8, ftol=_FTOL, slopes=True)
    if not out[1].all():
        out = _rescue(geom, T[ia], Y[ia], D[ia], rep, tn, out, key="refine_continuation")
    return repair(geom, tn, guess, *out, ftol=_FTOL, slopes=True)


#: Residual at which a point of the sampled curve is accepted (see :func:`.newton`).
_FTOL = 1e-13


def _two_levels(geom: Geometry, T, Y, XY, FF, D, sag, tol_abs, max_points):
    """The common case of :func:`trace_arc`: both end slopes known, two batched levels.

    1. *Coarse*: up to 47 nodes (on both routes), spaced evenly in the normal angle, from the
       Hermite cubic of the end states; plain Newton steps on the whole batch to a residual of
       :data:`_PROVISIONAL`, then their slopes (implicit function theorem) and support points.
       Where the dense counts of two neighbouring intervals differ by more than :data:`_UNEVEN`
       (a curvature peak the linear density of step 2 would miss), both get :data:`_SPLIT` - 1
       more nodes (:func:`_uneven`, :func:`_split_uneven`; up to :data:`_SPLIT_ROUNDS` rounds).
    2. *Dense*: each coarse interval gets as many points as its sag's quadratic decay asks for
       (its left node included; :data:`_DENSE_MARGIN`), spread by the curvature the coarse sags
       show (:func:`_node_density_np`: about equal sags instead of equal turns, so about 15 %
       fewer points for the same ``tol`` on the wide tripods), all solved in one batch from their
       Hermite guesses, by up to
       :data:`_DENSE_ITERS` plain Newton steps (most points need one; those near an arc's end,
       where a dual ``c_k`` vanishes and ``y(theta)`` bends fast, need two or three) and verified
       to ``ftol`` (:func:`solve_batch`; failures fall back to :func:`newton` and, failing that,
       are dropped for :func:`_refine_levels` to fill in).

    Returns ``(T, Y, XY, FF, D, SAG)`` of the sampled arc, or ``None`` where the coarse level
    does not converge (the caller then refines from the end states alone).
    """
    lv = _kernels.levels_kernel()
    if lv is not None:
        return _two_levels_compiled(geom, lv, _count_one(sag, tol_abs, 2, 48), T, Y, XY, FF, D, tol_abs, max_points)
    m = _count_one(sag, tol_abs, 2, 48)
    t0, t1 = float(T[0]), float(T[1])
    span = t1 - t0
    s = np.arange(1, m) / m
    tc = t0 + s * span
    yc = _horner(np.repeat(_hermite_coeffs(np.array([span]), Y[:1], Y[1:], D[:1], D[1:]), m - 1, axis=0), s)
    yc, ok, lam, uc, dc, _ = _batch(geom, tc, yc, iters=8, ftol=_PROVISIONAL, slopes=True)
    if not (ok.all() and np.isfinite(dc).all()):
        # The cubic through the end states is a poor guess far from both ends of a long arc (one
        # turning by most of pi or more): Newton from it lands on the other, non-physical
        # solutions of the four equations (a force magnitude < 0) or diverges. The nodes that did
        # converge are support points all the same (each accepted state is a KKT point of the
        # convex dual): guess the others again from the cubics between their nearest converged
        # neighbours, and walk only what is still missing, each node from the last by its
        # tangent (issue 11's slow stances; the numpy route's walk costs a batch per node).
        filled = _coarse_fill(geom, T, Y, D, tc, yc, ok, lam, uc, dc)
        if filled is None:
            return None
        yc, lam, uc, dc = filled
    for _round in range(_SPLIT_ROUNDS + 1):
        xc, _ = _forces_xy(geom, lam, uc)
        Tn = np.concatenate([T[:1], tc, T[1:]])
        Yn = np.concatenate([Y[:1], yc, Y[1:]])
        Dn = np.concatenate([D[:1], dc, D[1:]])
        sagq = _sag_all(np.concatenate([XY[:1], xc, XY[1:]]), Tn)
        nsub = _counts(sagq, tol_abs, 1, max_points, _DENSE_MARGIN)
        idx = _uneven(nsub) if _round < _SPLIT_ROUNDS else None
        split = None if idx is None else _split_uneven(geom, Tn, Yn, Dn, idx, tc, yc, lam, uc, dc)
        if split is None:
            break
        tc, yc, lam, uc, dc = split
    total = int(nsub.sum())
    if total > max_points:
        raise SolverError("SSS arc needs too many points; the tolerance is too small for this arrangement")
    tn, guess, dn, rep = _dense_nodes_np(Tn, Yn, Dn, nsub, _node_density_np(Tn, sagq))
    out = _batch(geom, tn, guess, iters=_DENSE_ITERS, ftol=_FTOL, slopes=False, link=_links(rep))
    return _dense_done(geom, T, Y, XY, FF, D, Tn, Yn, Dn, tn, guess, dn, rep, out)


def _dense_done(geom: Geometry, T, Y, XY, FF, D, Tn, Yn, Dn, tn, guess, dn, rep, out):
    """The end of :func:`_two_levels`: the dense level's fallbacks on :func:`_batch`'s ``out``, then
    the arc's arrays with both ends (stacked in compiled code when the kernel is loaded)."""
    if not out[1].all():
        out = _rescue(geom, Tn, Yn, Dn, rep, tn, out)
    yn, ok, lam, uu, _ = repair(geom, tn, guess, *out, ftol=_FTOL, slopes=False)
    if not ok.all():
        tn, yn, dn, lam, uu = tn[ok], yn[ok], dn[ok], lam[:, ok], tuple(a_[:, ok] for a_ in uu)
    lv = _kernels.levels_kernel()
    if lv is not None:
        c_ = np.ascontiguousarray
        T, Y, XY, FF, D = lv[2](geom.X, c_(T, dtype=float), c_(Y, dtype=float), c_(XY, dtype=float),
                                c_(FF, dtype=float), c_(D, dtype=float), c_(tn), c_(yn), c_(dn), c_(lam),
                                *(c_(a_) for a_ in uu))
        return T, Y, XY, FF, D, _sag_all(XY, T)
    xn, fn = _forces_xy(geom, lam, uu)
    T = np.concatenate([T[:1], tn, T[1:]])
    XY = np.concatenate([XY[:1], xn, XY[1:]])
    Y = np.concatenate([Y[:1], yn, Y[1:]])
    return T, Y, XY, np.concatenate([FF[:1], fn, FF[1:]]), np.concatenate([D[:1], dn, D[1:]]), _sag_all(XY, T)


def _two_levels_compiled(geom: Geometry, lv, m, T, Y, XY, FF, D, tol_abs, max_points):
    """:func:`_two_levels` with the compiled kernel: the same steps, the bookkeeping between the two
    Newton batches in three compiled passes (:mod:`._kernels_levels`) instead of numpy calls; the
    fallbacks (coarse nodes that do not converge, dense points that need more than the plain
    steps, forces to polish) are the numpy route's. Two differences in how (not where) the coarse
    nodes are solved: arcs turning by more than :data:`_WALK_SPAN` walk them by continuation, and
    where the dense counts jump (:func:`_uneven`) the new coarse nodes of :func:`_split_uneven` are
    guessed and merged in compiled passes."""
    coarse_guess, assemble_arc, to_dense, counts, split_guess, split_merge = lv[0], lv[2], lv[4], lv[5], lv[6], lv[7]
    X = geom.X
    T = np.ascontiguousarray(T, dtype=float)
    Y = np.ascontiguousarray(Y, dtype=float)
    D = np.ascontiguousarray(D, dtype=float)
    XY = np.ascontiguousarray(XY, dtype=float)
    tc, yc = np.empty(m - 1), np.empty((m - 1, 4))
    coarse_guess(T, Y, D, m, tc, yc)
    if T[1] - T[0] > _WALK_SPAN:
        yc, ok, lam, uc, dc, _ = _continue(geom, T[0], Y[0], D[0], tc, iters=8, ftol=_PROVISIONAL)
    else:
        yc, ok, lam, uc, dc, _ = _batch(geom, tc, yc, iters=8, ftol=_PROVISIONAL, slopes=True)
    if not (ok.all() and np.isfinite(dc).all()):
        # (see :func:`_two_levels`)
        filled = _coarse_fill(geom, T, Y, D, tc, yc, ok, lam, uc, dc)
        if filled is None:
            return None
        yc, lam, uc, dc = filled
        yc, dc, lam = np.ascontiguousarray(yc), np.ascontiguousarray(dc), np.ascontiguousarray(lam)
        uc = tuple(np.ascontiguousarray(a_) for a_ in uc)
    for _round in range(_SPLIT_ROUNDS):
        # (the counts alone first: where they jump the coarse level gets more nodes, see _uneven)
        nsub = np.empty(len(tc) + 1, dtype=np.int64)
        counts(X, T, XY, tc, lam, *uc, tol_abs, max_points, _DENSE_MARGIN, np.empty(len(tc) + 1), nsub)
        idx = _uneven(nsub)
        if idx is None:
            break
        # (_split_uneven's numpy steps in two compiled passes)
        _count("coarse_split")
        tn, gs = np.empty(len(idx) * (_SPLIT - 1)), np.empty((len(idx) * (_SPLIT - 1), 4))
        split_guess(T, Y, D, tc, yc, dc, idx, _SPLIT, tn, gs)
        yb, okb, lb, ub, db, _ = _batch(geom, tn, gs, iters=8, ftol=_PROVISIONAL, slopes=True)
        okb &= np.isfinite(db).all(axis=1)
        if not okb.any():
            break
        tc, yc, dc, lam, *uc = split_merge(tc, yc, dc, lam, *uc, tn, yb, db, lb, *ub, okb)
    Tn, Yn, Dn, nsub, tn, guess, dn, rep, link = to_dense(X, T, Y, XY, D, tc, yc, dc, lam, *uc, tol_abs, max_points,
                                                          _DENSE_MARGIN, True)
    if len(tn) == 0 and int(nsub.sum()) > max_points:
        raise SolverError("SSS arc needs too many points; the tolerance is too small for this arrangement")
    out = _batch(geom, tn, guess, iters=_DENSE_ITERS, ftol=_FTOL, slopes=False, link=link)
    yn, ok, lam, u, _, pres = out
    if not (ok.all() and (pres <= _PRIMAL_TOL).all()):
        return _dense_done(geom, T, Y, XY, np.asarray(FF, dtype=float), D, Tn, Yn, Dn, tn, guess, dn, rep, out)
    T, Y, XY, FF, D = assemble_arc(X, T, Y, XY, np.ascontiguousarray(FF, dtype=float), D, tn, yn, dn, lam, u[0], u[1], u[2])
    return T, Y, XY, FF, D, _sag_all(XY, T)


#: Sub-intervals per split coarse interval, and rounds of splitting (:func:`_split_uneven`).
_SPLIT = 4
_SPLIT_ROUNDS = 2


def _split_uneven(geom: Geometry, Tn, Yn, Dn, idx, tc, yc, lam, uc, dc):
    """More coarse nodes in the intervals ``idx`` of the coarse nodes with the arc's ends ``Tn``
    (m + 1,) (states ``Yn``, slopes ``Dn``): :data:`_SPLIT` - 1 evenly spaced normals each, solved
    in one batch from the Hermite cubics of their intervals (to :data:`_PROVISIONAL`, with slopes)
    and merged in order into the coarse level ``tc (m - 1,), yc, lam, uc, dc`` (the arc's ends
    excluded). Nodes that do not converge are left out (the coarse level only places the dense
    one). Returns the merged ``(tc, yc, lam, uc, dc)``, or None when no new node converged."""
    _count("coarse_split")
    k = _SPLIT
    q = np.repeat(idx, k - 1)
    f = np.tile(np.arange(1, k) / k, len(idx))
    tn = Tn[q] + f * (Tn[q + 1] - Tn[q])
    guess = _hermite(Tn[q], Tn[q + 1], Yn[q], Yn[q + 1], Dn[q], Dn[q + 1], tn)
    yb, ok, lb, ub, db, _ = _batch(geom, tn, guess, iters=8, ftol=_PROVISIONAL, slopes=True)
    ok &= np.isfinite(db).all(axis=1)
    if not ok.any():
        return None
    order = np.argsort(np.concatenate([tc, tn[ok]]), kind="stable")
    c_ = np.ascontiguousarray
    tc = c_(np.concatenate([tc, tn[ok]])[order])
    yc = c_(np.concatenate([yc, yb[ok]])[order])
    dc = c_(np.concatenate([dc, db[ok]])[order])
    lam = c_(np.concatenate([lam, lb[:, ok]], axis=1)[:, order])
    uc = tuple(c_(np.concatenate([a_, b_[:, ok]], axis=1)[:, order]) for a_, b_ in zip(uc, ub))
    return tc, yc, lam, uc, dc


#: Arcs turning by more than this [rad] get their coarse level by sequential continuation
#: (:func:`_continue`) on the compiled route instead of one batch from the cubic of the end states.
#: Far from both ends of a long arc that cubic is a poor guess (``y(theta)`` is nothing like a cubic
#: over a turn of most of pi: its relative error there is of order one) and Newton from it lands on
#: the non-physical solutions or diverges: on issue 11's wide tripods a third of the arcs over 1 rad
#: went to :func:`_coarse_fill` (``coarse_continuation``). Compiled, a walk costs no more than the
#: batch: the tangent predictor over a coarse step (at most span / 48) is within a few Newton steps of
#: every node. Shorter arcs stay batched (their cubic is good; the walk's sequential halvings near a
#: sharp bend cost more there). The numpy route keeps the batch (its walk costs a batch per node).
_WALK_SPAN = 1.0


#: Rounds of :func:`_coarse_fill` that guess the coarse nodes left over from their converged
#: neighbours' cubics before the gaps are walked.
_FILL_ROUNDS = 2


def _coarse_fill(geom: Geometry, T, Y, D, tc, yc, ok, lam, uc, dc):
    """The coarse nodes ``tc`` (m,) of :func:`_two_levels` that did not converge from the cubic of
    the arc's end states (``T, Y, D``: the arc's two ends), solved from better guesses.

    Up to :data:`_FILL_ROUNDS` rounds re-guess every missing node from the Hermite cubic between
    its nearest converged neighbours (or the arc's ends) and solve them in one batch; the nodes
    still missing are reached by continuation (:func:`_continue`) from the converged node before
    each run of them. Returns ``(yc, lam, uc, dc)`` with every node converged, or ``None``.
    """
    # (the coarse level's fallback: "coarse_continuation" counts the arcs that needed it, whichever
    # way it then got there; "coarse_refill" its rounds from better guesses, "coarse_walk" the
    # arcs where some nodes still had to be walked)
    _count("coarse_continuation")
    good = ok & np.isfinite(dc).all(axis=1)
    yc, dc, lam = yc.copy(), dc.copy(), lam.copy()
    uc = tuple(a_.copy() for a_ in uc)

    def put(idx, y_, l_, u_, d_):
        yc[idx], lam[:, idx], dc[idx] = y_, l_, d_
        for a_, b_ in zip(uc, u_):
            a_[:, idx] = b_

    # the nodes with the arc's ends: index 0 is the start, m + 1 the end
    At = np.concatenate([T[:1], tc, T[1:]])
    for _round in range(_FILL_ROUNDS):
        if good.all():
            break
        _count("coarse_refill")
        known = np.concatenate([[True], good, [True]])
        kidx = np.flatnonzero(known)
        miss = np.flatnonzero(~good) + 1  # (in the numbering with the ends)
        q = np.searchsorted(kidx, miss)  # right neighbour kidx[q], left kidx[q - 1]
        left, right = kidx[q - 1], kidx[q]
        Ay = np.concatenate([Y[:1], yc, Y[1:]])
        Ad = np.concatenate([D[:1], dc, D[1:]])
        guess = _hermite(At[left], At[right], Ay[left], Ay[right], Ad[left], Ad[right], At[miss])
        yb, okb, lb, ub, db, _ = _batch(geom, At[miss], guess, iters=8, ftol=_PROVISIONAL, slopes=True)
        okb = okb & np.isfinite(db).all(axis=1)
        if not okb.any():
            break
        sel = miss[okb] - 1
        put(sel, yb[okb], lb[:, okb], tuple(a_[:, okb] for a_ in ub), db[okb])
        good[sel] = True
    if not good.all():
        _count("coarse_walk")
        bad = np.flatnonzero(~good)
        # runs of consecutive missing nodes, each walked from the converged node (or arc start) before it
        cut = np.flatnonzero(np.diff(bad) > 1) + 1
        for run in np.split(bad, cut):
            a = int(run[0]) - 1
            if a < 0:
                ta, ya, da = float(T[0]), Y[0], D[0]
            else:
                ta, ya, da = float(tc[a]), yc[a], dc[a]
            yr, okr, lr, ur, dr, _ = _continue(geom, ta, ya, da, tc[run], iters=8, ftol=_PROVISIONAL)
            if not (okr.all() and np.isfinite(dr).all()):
                return None
            put(run, yr, lr, ur, dr)
    return yc, lam, uc, dc


#: Margin of the dense level's counts (:func:`_counts`): with its points spread by the curvature
#: (:func:`_node_density_np`) 5 % is enough on the wide tripods of issue 11 (no more refinement
#: levels than evenly spaced points with 25 %, and about 15 % fewer points for the same ``tol``).
_DENSE_MARGIN = 1.05


def _refine_levels(geom: Geometry, T, Y, XY, FF, D, SAG, tol_abs, max_points):
    """Refine a sampled arc level by level until every interval's sag is within ``tol_abs``.

    Each interval above the tolerance gets as many new normals as its sag's quadratic decay asks
    for (at most 48 with Hermite guesses, 8 with linear ones where a slope is unknown), all solved
    in one batch; intervals none of whose new points converge are marched through sequentially.
    """
    need = SAG > tol_abs  # per interval
    for _level in range(60):
        if not need.any():
            break
        _count("refine_level")
        # derivatives (for Hermite guesses) where an interval to refine lacks them (looked for at
        # the ends of those intervals only: a long arc may have a few to refine among thousands)
        ia = np.flatnonzero(need)
        ends = np.concatenate([ia, ia + 1])
        ends = ends[(ends > 0) & (ends < len(T) - 1)]  # the arc's own ends keep what the caller gave
        fill = ends[np.isnan(D[ends]).any(axis=1)]
        if len(fill):
            fill = np.unique(fill)
            D[fill] = _derivative(geom, T[fill], Y[fill])
        lv = _kernels.levels_kernel()
        if lv is not None:
            c_ = np.ascontiguousarray
            tn, guess, rep, nsub = lv[9](c_(T), c_(Y), c_(D), c_(SAG, dtype=float), ia, float(tol_abs))
        else:
            tn, guess, rep, nsub = _refine_nodes_np(T, Y, D, SAG, ia, tol_abs)
        if nsub.sum() + len(T) > max_points:
            raise SolverError("SSS arc needs too many points; the tolerance is too small for this arrangement")
        yn, ok, lam, uu, dn = _refine_solve(geom, T, Y, D, ia, rep, tn, guess)
        if not ok.all():
            tn, yn, lam, uu, dn = tn[ok], yn[ok], lam[:, ok], tuple(a_[:, ok] for a_ in uu), dn[ok]
        # intervals none of whose new points converged are marched through sequentially
        hit = np.zeros(len(ia), dtype=bool)
        hit[rep[ok]] = True
        if lv is not None and hit.all():
            c_ = np.ascontiguousarray
            # (merged with the bounds of the new intervals only: the others keep theirs)
            merged = lv[8](geom.X, c_(T), c_(Y), c_(XY), c_(FF), c_(D), c_(SAG, dtype=float), ia[rep[ok]], c_(tn),
                           c_(yn), c_(dn), c_(lam), *(c_(a_) for a_ in uu))
            if len(merged[0]):
                T, Y, XY, FF, D, SAG = merged
                need = SAG > tol_abs
                continue
        xn, fn = _forces_xy(geom, lam, uu)
        for q in np.flatnonzero(~hit):
            a_ = ia[q]
            mt, my = _march(geom, T[a_], Y[a_], D[a_], T[a_ + 1], Y[a_ + 1])
            if len(mt):
                mx_, mf_ = primal(geom, mt, my)
                tn = np.concatenate([tn, mt])
                yn = np.concatenate([yn, my])
                xn = np.concatenate([xn, mx_])
                fn = np.concatenate([fn, mf_])
                dn = np.concatenate([dn, np.full((len(mt), 4), np.nan)])
        T = np.concatenate([T, tn])
        order = np.argsort(T, kind="stable")
        T = T[order]
        Y = np.concatenate([Y, yn])[order]
        XY = np.concatenate([XY, xn])[order]
        FF = np.concatenate([FF, fn])[order]
        D = np.concatenate([D, dn])[order]
        SAG = _sag_all(XY, T)
        need = SAG > tol_abs
    if need.any():
        raise SolverError("SSS continuation did not reach the requested tolerance")
    return T, Y, XY, FF
