"""Compiled bookkeeping of an SSS arc's two batched levels (numba, the ``fast`` extra).

The two levels of :func:`poise.boundary._sss_trace._two_levels` are two Newton batches (compiled in
:mod:`._kernels`) glued together by a few dozen small numpy calls: the coarse nodes' Hermite
guesses, their CoMs (eq. 5), the chord-to-curve bounds, the dense level's counts, normals, guesses
and links, and the arc's arrays stacked at the end. On a wide tripod those calls cost about as
much as the Newton steps themselves. The functions here do the same arithmetic in one pass each:

- :func:`_coarse_guess`: the coarse nodes' normals and Hermite guesses;
- :func:`_to_dense_graded`: from the converged coarse nodes to the dense level's normals, guesses,
  slopes, intervals and links (:func:`_sss_sag`, the counts of ``_sss_trace._counts``, the densities
  of :func:`_node_density`, :func:`_sss_dense_graded`; :func:`_to_dense` evenly spaced);
- :func:`_coarse_counts`: the coarse intervals' sags and dense counts alone (where to split);
- :func:`_assemble_arc`: the arc's normals, states, CoMs, forces and slopes, both ends included;
- :func:`_merge_arc` (:func:`_merge_arc_sag` with the bounds kept where no point was added): a further refinement level (``_sss_trace._refine_levels``) merged into the arc
  in one pass instead of concatenating, sorting and gathering every array.

The numpy code in :mod:`._sss_trace` stays the route without numba and the oracle of the tests.
This module imports nothing compiled: :func:`poise.boundary._kernels._compile` compiles these
functions (``cache=True``) with the rest of the analytic kernels, under the same loading policy.
"""

from __future__ import annotations

import math

import numpy as np


def _sss_sag(xy, t, out):
    """The chord-to-curve bound of ``poise.boundary._sss_trace._sag_all_np`` in one pass (the same
    arithmetic): for consecutive support points ``xy`` (m, 2) at normals ``t`` (m,), into ``out``
    (m - 1,) the height over the chord of the tangent lines' intersection, capped by
    ``chord * tan(dtheta / 2) / 2``; ``inf`` for a turn of pi or more."""
    m = t.shape[0]
    ca = math.cos(t[0])
    sa = math.sin(t[0])
    for q in range(m - 1):
        cb = math.cos(t[q + 1])
        sb = math.sin(t[q + 1])
        cx = xy[q + 1, 0] - xy[q, 0]
        cy = xy[q + 1, 1] - xy[q, 1]
        dt = t[q + 1] - t[q]
        cl = math.hypot(cx, cy)
        adt = abs(dt)
        cap = 0.5 * cl * math.tan(0.5 * adt)
        den = cl * math.sin(dt)
        num = (ca * cx + sa * cy) * (cb * cx + sb * cy)
        # (a zero or nan denominator gives inf or nan in numpy, which the cap replaces)
        if den != 0.0:
            dist = abs(num / den)
            out[q] = dist if dist <= cap else cap
        else:
            out[q] = cap
        if adt >= math.pi:
            out[q] = math.inf
        ca = cb
        sa = sb


def _sss_dense_nodes(Tn, Yn, Dn, nsub, tn, guess, dn, rep):
    """The dense level's normals and Hermite guesses (``poise.boundary._sss_trace._dense_nodes_np``,
    the same arithmetic): interval ``q`` of the coarse nodes ``Tn`` (m + 1,) with states ``Yn`` and
    slopes ``Dn`` (m + 1, 4) gets the fractions ``0, 1/nsub_q, ..., (nsub_q - 1)/nsub_q`` of its
    length (the arc's start excluded). Fills ``tn`` (n,), ``guess`` (n, 4), ``dn`` (n, 4: the coarse
    node's slope at fraction 0, else nan) and ``rep`` (n,: the interval), ``n = sum(nsub) - 1``."""
    _sss_dense_graded(Tn, Yn, Dn, nsub, np.ones(Tn.shape[0]), tn, guess, dn, rep)


def _graded_frac(f, a, b):
    """Fraction ``s`` of an interval at which the share ``f`` of the points of density ``a (1 - s) + b s``
    (linear in ``s``, ``a, b > 0``) lies: the root in [0, 1] of ``a s + (b - a) s^2 / 2 = f (a + b) / 2``,
    in the form without cancellation; ``f`` itself where ``a == b``."""
    if a == b:
        return f
    return f * (a + b) / (a + math.sqrt(a * a + (b - a) * (a + b) * f))


def _sss_dense_graded(Tn, Yn, Dn, nsub, wn, tn, guess, dn, rep):
    """:func:`_sss_dense_nodes` with the points of interval ``q`` spread by the density that runs
    linearly from ``wn[q]`` to ``wn[q + 1]`` (``wn`` (m + 1,) > 0, :func:`_node_density`): fraction
    :func:`_graded_frac` of ``j / nsub_q`` for its ``j``-th point (``poise.boundary._sss_trace.
    _dense_nodes_np`` with ``wn``, the same arithmetic)."""
    o = -1
    for q in range(nsub.shape[0]):
        t0 = Tn[q]
        h = Tn[q + 1] - t0
        m = nsub[q]
        a = wn[q]
        b = wn[q + 1]
        for j in range(m):
            if o < 0:
                o = 0
                continue
            s = _graded_frac(j / m, a, b)
            tn[o] = t0 + s * h
            rep[o] = q
            for c in range(4):
                y0 = Yn[q, c]
                dy = Yn[q + 1, c] - y0
                hd0 = h * Dn[q, c]
                hd1 = h * Dn[q + 1, c]
                c2 = 3 * dy - 2 * hd0 - hd1
                c3 = hd0 + hd1 - 2 * dy
                guess[o, c] = ((c3 * s + c2) * s + hd0) * s + y0
                dn[o, c] = Dn[q, c] if j == 0 else math.nan
            o += 1


#: Largest ratio between the density at an arc's end node and that of its end interval (the
#: extrapolation there has only one side to go by).
END_RATIO = 3.0


def _node_density(Tn, sag, wn):
    """Point densities at the coarse nodes ``Tn`` (m + 1,) from the sags ``sag`` (m,) of their
    intervals, into ``wn`` (m + 1,) (``poise.boundary._sss_trace._node_density_np``, the same
    arithmetic). A sag is ``rho h^2 / 4`` for a radius of curvature ``rho`` over a turn ``h``, so
    ``sqrt(sag) / h`` is proportional to ``sqrt(rho)``, the density of points that gives every
    interval the same sag; at an inner node the geometric mean of its two intervals', at the arc's
    ends the geometric extrapolation from the two end intervals (within a factor :data:`END_RATIO`
    of the end interval's). All ones (even spacing) with a single interval, or where a sag is zero,
    infinite or nan."""
    m = sag.shape[0]
    for q in range(m + 1):
        wn[q] = 1.0
    if m < 2:
        return
    w = np.empty(m)
    for q in range(m):
        w[q] = math.sqrt(sag[q]) / (Tn[q + 1] - Tn[q]) if sag[q] > 0.0 else 0.0
        if not (w[q] > 0.0 and math.isfinite(w[q])):
            return
    for q in range(1, m):
        wn[q] = math.sqrt(w[q - 1] * w[q])
    e0 = w[0] * w[0] / wn[1]
    e1 = w[m - 1] * w[m - 1] / wn[m - 1]
    wn[0] = min(max(e0, w[0] / END_RATIO), w[0] * END_RATIO)
    wn[m] = min(max(e1, w[m - 1] / END_RATIO), w[m - 1] * END_RATIO)


def _coarse_guess(T, Y, D, m, tc, yc):
    """The coarse level's nodes: the fractions ``1/m, ..., (m - 1)/m`` of the arc ``T`` (2,) into
    ``tc`` (m - 1,), and into ``yc`` (m - 1, 4) the cubic Hermite interpolant of the end states
    ``Y`` (2, 4) with slopes ``D`` (2, 4) there (``_sss_trace._hermite_coeffs`` and ``_horner``,
    the same arithmetic)."""
    span = T[1] - T[0]
    for j in range(m - 1):
        s = (j + 1) / m
        tc[j] = T[0] + s * span
        for c in range(4):
            y0 = Y[0, c]
            dy = Y[1, c] - y0
            hd0 = span * D[0, c]
            hd1 = span * D[1, c]
            c2 = 3 * dy - 2 * hd0 - hd1
            c3 = hd0 + hd1 - 2 * dy
            yc[j, c] = ((c3 * s + c2) * s + hd0) * s + y0


def _split_guess(T, Y, D, tc, yc, dc, idx, k, tn, guess):
    """New coarse nodes in the intervals ``idx`` of the coarse level ``tc`` (m - 1,) with the arc's
    ends ``T`` (2,) (states ``Y, yc``, slopes ``D, dc``): ``k - 1`` evenly spaced normals per interval
    into ``tn`` ((k - 1) len(idx),) and their Hermite guesses into ``guess`` (``_sss_trace.
    _split_uneven``'s numpy arithmetic: ``_hermite`` of the interval's ends)."""
    mc = tc.shape[0]
    o = 0
    for r in range(idx.shape[0]):
        q = idx[r]
        t0 = T[0] if q == 0 else tc[q - 1]
        t1 = T[1] if q == mc else tc[q]
        h = t1 - t0
        for j in range(1, k):
            s = j / k
            tn[o] = t0 + s * h
            for c in range(4):
                y0 = Y[0, c] if q == 0 else yc[q - 1, c]
                y1 = Y[1, c] if q == mc else yc[q, c]
                d0 = D[0, c] if q == 0 else dc[q - 1, c]
                d1 = D[1, c] if q == mc else dc[q, c]
                dy = y1 - y0
                hd0 = h * d0
                hd1 = h * d1
                c2 = 3 * dy - 2 * hd0 - hd1
                c3 = hd0 + hd1 - 2 * dy
                guess[o, c] = ((c3 * s + c2) * s + hd0) * s + y0
            o += 1


def _split_merge(tc, yc, dc, lam, ux, uy, uz, tn, yn, dn, lamn, uxn, uyn, uzn, ok):
    """The coarse level ``tc, yc, dc, lam, u`` (m - 1 nodes) with the new nodes ``tn`` (n,) (sorted,
    none equal to a node) whose ``ok`` is set merged in order: ``(tc, yc, dc, lam, ux, uy, uz)`` of
    the merged level (``_sss_trace._split_uneven``'s numpy stable sort of the concatenation)."""
    mc = tc.shape[0]
    n = tn.shape[0]
    nk = 0
    for p in range(n):
        if ok[p]:
            nk += 1
    mo = mc + nk
    to = np.empty(mo)
    yo = np.empty((mo, 4))
    do = np.empty((mo, 4))
    lo = np.empty((3, mo))
    uxo = np.empty((3, mo))
    uyo = np.empty((3, mo))
    uzo = np.empty((3, mo))
    i = 0
    p = 0
    for o in range(mo):
        while p < n and not ok[p]:
            p += 1
        new = p < n and (i >= mc or tn[p] < tc[i])
        if new:
            to[o] = tn[p]
            for c in range(4):
                yo[o, c] = yn[p, c]
                do[o, c] = dn[p, c]
            for kk in range(3):
                lo[kk, o] = lamn[kk, p]
                uxo[kk, o] = uxn[kk, p]
                uyo[kk, o] = uyn[kk, p]
                uzo[kk, o] = uzn[kk, p]
            p += 1
        else:
            to[o] = tc[i]
            for c in range(4):
                yo[o, c] = yc[i, c]
                do[o, c] = dc[i, c]
            for kk in range(3):
                lo[kk, o] = lam[kk, i]
                uxo[kk, o] = ux[kk, i]
                uyo[kk, o] = uy[kk, i]
                uzo[kk, o] = uz[kk, i]
            i += 1
    return to, yo, do, lo, uxo, uyo, uzo


def _com(X, lam, ux, uy, uz, p):
    """Eq. 5 for the forces ``lam_k u_k`` of point ``p``: CoM ``(x, y) = (-tau_y, tau_x)``."""
    cx = 0.0
    cy = 0.0
    for k in range(3):
        fx = lam[k, p] * ux[k, p]
        fy = lam[k, p] * uy[k, p]
        fz = lam[k, p] * uz[k, p]
        cx += X[k, 0] * fz - X[k, 2] * fx
        cy += X[k, 1] * fz - X[k, 2] * fy
    return cx, cy


def _coarse_counts(X, T, XY, tc, lam, ux, uy, uz, tol_abs, max_points, margin, sag, nsub):
    """The first half of :func:`_to_dense_graded`: the sags of the coarse intervals (the nodes
    ``tc`` (m - 1,) with CoMs by eq. 5 from their forces ``lam u``, between the arc's ends ``T, XY``)
    into ``sag`` (m,) and their dense counts ``ceil(margin sqrt(sag / tol_abs))`` (at least 1, at
    most ``max_points``; ``poise.boundary._sss_trace._counts``) into ``nsub`` (m,); returns their
    sum. ``_sss_trace._two_levels_compiled`` calls it alone to decide where the coarse level needs
    more nodes (``_sss_trace._uneven``) before the dense level is placed."""
    mc = tc.shape[0]
    Tn = np.empty(mc + 2)
    XYn = np.empty((mc + 2, 2))
    Tn[0] = T[0]
    Tn[mc + 1] = T[1]
    XYn[0, 0], XYn[0, 1] = XY[0, 0], XY[0, 1]
    XYn[mc + 1, 0], XYn[mc + 1, 1] = XY[1, 0], XY[1, 1]
    for p in range(mc):
        Tn[p + 1] = tc[p]
        XYn[p + 1, 0], XYn[p + 1, 1] = _com(X, lam, ux, uy, uz, p)
    _sss_sag(XYn, Tn, sag)
    total = 0
    hi = float(max_points)
    for q in range(mc + 1):
        s = sag[q]
        if s < 0.0:
            s = 0.0
        want = math.sqrt(s / tol_abs) * margin  # (nan and inf: as many as allowed)
        w = math.ceil(want) if math.isfinite(want) else hi
        w = min(max(w, 1.0), hi)
        nsub[q] = int(w)
        total += nsub[q]
    return total


def _to_dense(X, T, Y, XY, D, tc, yc, dc, lam, ux, uy, uz, tol_abs, max_points):
    """From the converged coarse nodes ``tc, yc, dc`` (forces ``lam`` (3, m - 1) along ``u``) of the
    arc ``T, Y, XY, D`` (its two ends) to the dense level of ``_sss_trace._two_levels``: the nodes
    with the ends ``Tn, Yn, Dn``, the counts ``nsub`` from the sags' quadratic decay (25 % margin,
    at least 1 each), and :func:`_sss_dense_nodes`' ``tn, guess, dn, rep`` with the ``link`` of
    ``_sss_trace._links``. Returns ``(Tn, Yn, Dn, nsub, tn, guess, dn, rep, link)``; ``tn`` is empty
    when the counts add up to more than ``max_points`` (the caller raises). Evenly spaced points:
    :func:`_to_dense_graded` with a margin of 1.25 and no grading."""
    return _to_dense_graded(X, T, Y, XY, D, tc, yc, dc, lam, ux, uy, uz, tol_abs, max_points, 1.25, False)


def _to_dense_graded(X, T, Y, XY, D, tc, yc, dc, lam, ux, uy, uz, tol_abs, max_points, margin, graded):
    """:func:`_to_dense` with the counts' ``margin`` (``ceil(margin sqrt(sag / tol_abs))`` points per
    interval) and, with ``graded``, the points spread within each interval by the density of
    :func:`_node_density` (:func:`_sss_dense_graded`) instead of evenly."""
    mc = tc.shape[0]
    Tn = np.empty(mc + 2)
    Yn = np.empty((mc + 2, 4))
    Dn = np.empty((mc + 2, 4))
    Tn[0] = T[0]
    Tn[mc + 1] = T[1]
    for c in range(4):
        Yn[0, c] = Y[0, c]
        Yn[mc + 1, c] = Y[1, c]
        Dn[0, c] = D[0, c]
        Dn[mc + 1, c] = D[1, c]
    for p in range(mc):
        Tn[p + 1] = tc[p]
        for c in range(4):
            Yn[p + 1, c] = yc[p, c]
            Dn[p + 1, c] = dc[p, c]
    sag = np.empty(mc + 1)
    nsub = np.empty(mc + 1, dtype=np.int64)
    total = _coarse_counts(X, T, XY, tc, lam, ux, uy, uz, tol_abs, max_points, margin, sag, nsub)
    if total > max_points:
        e4 = np.empty((0, 4))
        ei = np.empty(0, dtype=np.int64)
        return Tn, Yn, Dn, nsub, np.empty(0), e4, e4, ei, ei
    n = total - 1
    tn = np.empty(n)
    guess = np.empty((n, 4))
    dn = np.empty((n, 4))
    rep = np.empty(n, dtype=np.int64)
    wn = np.ones(mc + 2)
    if graded:
        _node_density(Tn, sag, wn)
    _sss_dense_graded(Tn, Yn, Dn, nsub, wn, tn, guess, dn, rep)
    link = np.zeros(n, dtype=np.int64)
    for i in range(1, n):
        if rep[i] == rep[i - 1]:
            link[i] = 2 if (i >= 2 and rep[i - 1] == rep[i - 2]) else 1
    return Tn, Yn, Dn, nsub, tn, guess, dn, rep, link


def _assemble_arc(X, T, Y, XY, FF, D, tn, yn, dn, lam, ux, uy, uz):
    """The arc of ``_sss_trace._two_levels`` with its dense points ``tn, yn, dn`` (forces ``lam`` (3,
    n) along ``u``) between its two ends ``T, Y, XY, FF, D``: ``(T, Y, XY, FF, D)`` of the n + 2
    points, CoMs by eq. 5, forces ``FF[p, k] = lam_k u_k``."""
    n = tn.shape[0]
    To = np.empty(n + 2)
    Yo = np.empty((n + 2, 4))
    Do = np.empty((n + 2, 4))
    XYo = np.empty((n + 2, 2))
    Fo = np.empty((n + 2, 3, 3))
    for e in range(2):
        r = 0 if e == 0 else n + 1
        To[r] = T[e]
        for c in range(4):
            Yo[r, c] = Y[e, c]
            Do[r, c] = D[e, c]
        XYo[r, 0], XYo[r, 1] = XY[e, 0], XY[e, 1]
        for k in range(3):
            for c in range(3):
                Fo[r, k, c] = FF[e, k, c]
    for p in range(n):
        r = p + 1
        To[r] = tn[p]
        for c in range(4):
            Yo[r, c] = yn[p, c]
            Do[r, c] = dn[p, c]
        XYo[r, 0], XYo[r, 1] = _com(X, lam, ux, uy, uz, p)
        for k in range(3):
            Fo[r, k, 0] = lam[k, p] * ux[k, p]
            Fo[r, k, 1] = lam[k, p] * uy[k, p]
            Fo[r, k, 2] = lam[k, p] * uz[k, p]
    return To, Yo, XYo, Fo, Do


def _merge_arc(X, T, Y, XY, FF, D, at, tn, yn, dn, lam, ux, uy, uz):
    """A refinement level of ``_sss_trace._refine_levels`` merged into its arc: new point ``p``
    (normal ``tn[p]``, state ``yn[p]``, slope ``dn[p]``, forces ``lam_k u_k`` and their CoM by eq. 5)
    goes right after the arc's point ``at[p]`` (``at`` non-decreasing, ``tn`` increasing within an
    interval): the stable sort of the concatenation, in one pass. Returns the merged
    ``(T, Y, XY, FF, D)``, or an empty ``T`` where a new normal is not strictly inside its interval
    or out of order (the caller then sorts)."""
    n = T.shape[0]
    m = tn.shape[0]
    for p in range(m):
        q = at[p]
        if not (T[q] < tn[p] < T[q + 1]):
            return np.empty(0), np.empty((0, 4)), np.empty((0, 2)), np.empty((0, 3, 3)), np.empty((0, 4))
        if p > 0 and (q < at[p - 1] or (q == at[p - 1] and tn[p] <= tn[p - 1])):
            return np.empty(0), np.empty((0, 4)), np.empty((0, 2)), np.empty((0, 3, 3)), np.empty((0, 4))
    To = np.empty(n + m)
    Yo = np.empty((n + m, 4))
    XYo = np.empty((n + m, 2))
    Fo = np.empty((n + m, 3, 3))
    Do = np.empty((n + m, 4))
    # the old points in blocks (contiguous copies) between the points where new ones go in
    o = 0
    p = 0
    i0 = 0
    while True:
        i1 = at[p] + 1 if p < m else n
        L = i1 - i0
        To[o : o + L] = T[i0:i1]
        Yo[o : o + L] = Y[i0:i1]
        Do[o : o + L] = D[i0:i1]
        XYo[o : o + L] = XY[i0:i1]
        Fo[o : o + L] = FF[i0:i1]
        o += L
        i0 = i1
        if p >= m:
            break
        q = at[p]
        while p < m and at[p] == q:
            To[o] = tn[p]
            for c in range(4):
                Yo[o, c] = yn[p, c]
                Do[o, c] = dn[p, c]
            XYo[o, 0], XYo[o, 1] = _com(X, lam, ux, uy, uz, p)
            for k in range(3):
                Fo[o, k, 0] = lam[k, p] * ux[k, p]
                Fo[o, k, 1] = lam[k, p] * uy[k, p]
                Fo[o, k, 2] = lam[k, p] * uz[k, p]
            o += 1
            p += 1
    return To, Yo, XYo, Fo, Do


def _sag_one(xa, ya, xb, yb, ta, tb):
    """The bound of :func:`_sss_sag` for one interval (the same arithmetic)."""
    ca = math.cos(ta)
    sa = math.sin(ta)
    cb = math.cos(tb)
    sb = math.sin(tb)
    cx = xb - xa
    cy = yb - ya
    dt = tb - ta
    cl = math.hypot(cx, cy)
    adt = abs(dt)
    if adt >= math.pi:
        return math.inf
    cap = 0.5 * cl * math.tan(0.5 * adt)
    den = cl * math.sin(dt)
    if den != 0.0:
        dist = abs((ca * cx + sa * cy) * (cb * cx + sb * cy) / den)
        return dist if dist <= cap else cap
    return cap


def _merge_arc_sag(X, T, Y, XY, FF, D, SAG, at, tn, yn, dn, lam, ux, uy, uz):
    """:func:`_merge_arc` and the merged arc's chord-to-curve bounds: an interval with no new point
    keeps its bound from ``SAG`` (n - 1,), the others get theirs (:func:`_sag_one`, the arithmetic of
    :func:`_sss_sag`): a refinement level of a long arc with a few intervals to refine then costs
    one pass of copies instead of the bounds of every interval again. Returns ``(T, Y, XY, FF, D,
    SAG)``, or an empty ``T`` as :func:`_merge_arc`."""
    To, Yo, XYo, Fo, Do = _merge_arc(X, T, Y, XY, FF, D, at, tn, yn, dn, lam, ux, uy, uz)
    no = To.shape[0]
    So = np.empty(max(no - 1, 0))
    if no == 0:
        return To, Yo, XYo, Fo, Do, So
    # interval i of the old arc is untouched when no new point follows point i
    m = tn.shape[0]
    o = 0
    p = 0
    for i in range(T.shape[0] - 1):
        k = 0
        while p < m and at[p] == i:
            k += 1
            p += 1
        if k == 0:
            So[o] = SAG[i]
        else:
            for r in range(o, o + k + 1):
                So[r] = _sag_one(XYo[r, 0], XYo[r, 1], XYo[r + 1, 0], XYo[r + 1, 1], To[r], To[r + 1])
        o += k + 1
    return To, Yo, XYo, Fo, Do, So


def _refine_nodes(T, Y, D, SAG, ia, tol_abs):
    """The new normals and guesses of one level of ``_sss_trace._refine_levels`` (its numpy
    arithmetic, :func:`poise.boundary._sss_trace._refine_nodes_np`): interval ``ia[r]`` of the arc
    ``T`` (n,) (states ``Y``, slopes ``D`` (n, 4), nan where unknown; bounds ``SAG`` (n - 1,)) gets
    ``nsub[r] = ceil(1.25 sqrt(sag / tol_abs))`` within [2, 48] (at most 8 where a slope at either end
    is unknown) parts, its ``nsub[r] - 1`` inner normals with the Hermite cubic of its ends as guess
    (linear where a slope is unknown). Returns ``(tn, guess, rep, nsub)``, ``rep`` the index into
    ``ia`` of each new point's interval."""
    k = ia.shape[0]
    nsub = np.empty(k, dtype=np.int64)
    known = np.empty(k, dtype=np.bool_)
    total = 0
    for r in range(k):
        q = ia[r]
        kn = True
        for c in range(4):
            if D[q, c] != D[q, c] or D[q + 1, c] != D[q + 1, c]:  # (nan: unknown)
                kn = False
        s = SAG[q]
        if s < 0.0:
            s = 0.0
        want = math.sqrt(s / tol_abs) * 1.25
        w = math.ceil(want) if math.isfinite(want) else 48
        w = min(max(w, 2), 48)
        if not kn:
            w = min(w, 8)
        nsub[r] = w
        known[r] = kn
        total += w - 1
    tn = np.empty(total)
    guess = np.empty((total, 4))
    rep = np.empty(total, dtype=np.int64)
    o = 0
    for r in range(k):
        q = ia[r]
        ta = T[q]
        h = T[q + 1] - ta
        n = nsub[r]
        for j in range(1, n):
            f = j / n
            t = ta + f * h
            tn[o] = t
            rep[o] = r
            if known[r]:
                sf = (t - ta) / h
                for c in range(4):
                    y0 = Y[q, c]
                    dy = Y[q + 1, c] - y0
                    hd0 = h * D[q, c]
                    hd1 = h * D[q + 1, c]
                    c2 = 3 * dy - 2 * hd0 - hd1
                    c3 = hd0 + hd1 - 2 * dy
                    guess[o, c] = ((c3 * sf + c2) * sf + hd0) * sf + y0
            else:
                for c in range(4):
                    guess[o, c] = Y[q, c] + f * (Y[q + 1, c] - Y[q, c])
            o += 1
    return tn, guess, rep, nsub


def _outer_lines(P, th, out):
    """The polygon of supporting lines of ``poise.boundary.assemble._outer_polygon_np`` (the same
    arithmetic) for normals ``th`` (n,) that never decrease: consecutive normals within ``1e-12``
    give one line, and the line at each kept point ``p_a`` meets the next one's at
    ``p_a + alpha (-sin, cos)(theta_a)``. Writes the kept vertices to ``out`` (n, 2) and returns
    their number."""
    n = th.shape[0]
    keep = np.empty(n, dtype=np.int64)
    m = 0
    for a in range(n):
        if a == 0 or th[a] - th[a - 1] > 1e-12:
            keep[m] = a
            m += 1
    if n > 1 and m > 1 and (th[0] + 2 * math.pi - th[n - 1]) <= 1e-12 and keep[m - 1] == n - 1:
        m -= 1
    # (each normal's cosine and sine are taken once: the next line's are this one's)
    c0 = math.cos(th[keep[0]]) if m > 0 else 0.0
    s0 = math.sin(th[keep[0]]) if m > 0 else 0.0
    cb = c0
    sb = s0
    for q in range(m):
        a = keep[q]
        b = keep[q + 1] if q + 1 < m else keep[0]
        ta = th[a]
        dt = th[b] - ta if q + 1 < m else (th[b] + 2 * math.pi - ta)
        ca = cb
        sa = sb
        if q + 1 < m:
            cb = math.cos(th[b])
            sb = math.sin(th[b])
        else:
            cb = c0
            sb = s0
        sd = math.sin(dt)
        vx = P[a, 0]
        vy = P[a, 1]
        if abs(sd) >= 1e-14:
            alpha = (cb * (P[b, 0] - P[a, 0]) + sb * (P[b, 1] - P[a, 1])) / sd
            wx = alpha * -sa + P[a, 0]
            wy = alpha * ca + P[a, 1]
            # (lines that are parallel to round-off meet nowhere: keep the point)
            if math.isfinite(wx) and math.isfinite(wy):
                vx = wx
                vy = wy
        out[q, 0] = vx
        out[q, 1] = vy
    return m


def _raw_layout(P, theta, ea, L, ox, oy, inner, xy_v, th_v, outer):
    """The array steps of ``poise.boundary._regions._region_raw`` in one pass (the same arithmetic):
    the concatenated piece points ``P`` (n, 2) scaled in place to world coordinates
    ``P * L + (ox, oy)`` [m]; into ``inner`` (n - p, 2) every point but each piece's last, into
    ``xy_v`` (2p, 2) and ``th_v`` (2p,) the points and normal angles ``theta`` (n,) [rad] at the
    piece ends ``ea`` (2p,: each piece's first and last index); where ``theta`` never decreases
    by more than ``1e-12`` (the precondition of :func:`_outer_lines`), its polygon into ``outer``
    (n, 2). Returns the number of that polygon's vertices, or -1 where ``theta`` decreases."""
    n = P.shape[0]
    for i in range(n):
        P[i, 0] = P[i, 0] * L + ox
        P[i, 1] = P[i, 1] * L + oy
    monotone = True
    for i in range(n - 1):
        if theta[i + 1] - theta[i] < -1e-12:
            monotone = False
    o = 0
    for j in range(ea.shape[0] // 2):
        for i in range(ea[2 * j], ea[2 * j + 1]):
            inner[o, 0] = P[i, 0]
            inner[o, 1] = P[i, 1]
            o += 1
    for e in range(ea.shape[0]):
        xy_v[e, 0] = P[ea[e], 0]
        xy_v[e, 1] = P[ea[e], 1]
        th_v[e] = theta[ea[e]]
    if not monotone:
        return -1
    return _outer_lines(P, theta, outer)



def _raw_region(P, theta, FE, meta, N, L, ox, oy, inner, xy_v, th_v, direction, upper, f_v, sliding, starts,
                ends, outer):
    """Every array step of ``poise.boundary._regions._region_raw`` in one pass (the same arithmetic):
    :func:`_raw_layout` on the concatenated piece points ``P`` (n, 2) and normal angles ``theta``
    (n,) [rad], with the pieces' ends found from ``meta`` (2p,: each piece's point count, then its
    code ``3 type + k``: 0-2 a two-contact segment on which ``k`` lifts, 3-5 an SSI segment on which
    ``k`` rolls, 6 an SSS arc); then the support points' unit normals ``direction`` (2p, 2) and
    support values ``upper`` (2p,) [m] (``d . x``), their forces ``f_v`` (2p, 3, 3) [N per unit
    weight] (``FE[:2p]``: each piece's first and last point's forces, as stacked by the caller, then
    the middle point's of each SSS arc in order), each piece's sliding directions ``sliding``
    (p, 3, 3: NaN rows for contacts that do not slide; :func:`poise.boundary._regions._sliding_rows`
    on normals ``N`` (3, 3)), its first index into ``inner`` ``starts`` (p + 1,) and its last point
    ``ends`` (p, 2) [m].

    Returns ``(m, area)``: the number of the outer polygon's vertices in ``outer`` (-1 where
    ``theta`` decreases, as :func:`_raw_layout`), and ``poise.boundary._regions._ends_area`` of
    ``xy_v`` (a lower bound of the inner polygon's area, 0 where it proves nothing)."""
    p = meta.shape[0] // 2
    ea = np.empty(2 * p, dtype=np.int64)
    at = 0
    starts[0] = 0
    for j in range(p):
        m = meta[j]
        starts[j + 1] = starts[j] + m - 1
        ea[2 * j] = at
        ea[2 * j + 1] = at + m - 1
        at += m
    m_out = _raw_layout(P, theta, ea, L, ox, oy, inner, xy_v, th_v, outer)
    for e in range(2 * p):
        c = math.cos(th_v[e])
        s = math.sin(th_v[e])
        direction[e, 0] = c
        direction[e, 1] = s
        upper[e] = c * xy_v[e, 0] + s * xy_v[e, 1]
        for a in range(3):
            for b in range(3):
                f_v[e, a, b] = FE[e, a, b]
    for j in range(p):
        ends[j, 0] = P[ea[2 * j + 1], 0]
        ends[j, 1] = P[ea[2 * j + 1], 1]
    mid = 2 * p
    for j in range(p):
        code = meta[p + j]
        for a in range(3):
            for b in range(3):
                sliding[j, a, b] = math.nan
        if code < 3:
            continue
        for c in range(3):
            if code < 6:
                if c == code - 3:
                    continue
                # (the mean of the SSI segment's two ends, 0.5 * (F[0] + F[1]))
                fx = 0.5 * (FE[2 * j, c, 0] + FE[2 * j + 1, c, 0])
                fy = 0.5 * (FE[2 * j, c, 1] + FE[2 * j + 1, c, 1])
                fz = 0.5 * (FE[2 * j, c, 2] + FE[2 * j + 1, c, 2])
            else:
                fx = FE[mid, c, 0]
                fy = FE[mid, c, 1]
                fz = FE[mid, c, 2]
            nx = N[c, 0]
            ny = N[c, 1]
            nz = N[c, 2]
            fn = fx * nx + fy * ny + fz * nz
            tx = fx - fn * nx
            ty = fy - fn * ny
            tz = fz - fn * nz
            nt = math.sqrt(tx * tx + ty * ty + tz * tz)
            if nt > 0:
                sliding[j, c, 0] = -tx / nt
                sliding[j, c, 1] = -ty / nt
                sliding[j, c, 2] = -tz / nt
        if code == 6:
            mid += 1
    # _ends_area: the shoelace sum over the ends relative to the first, against their extent
    x0 = xy_v[0, 0]
    y0 = xy_v[0, 1]
    area = 0.0
    for q in range(1, 2 * p - 1):
        area += (xy_v[q, 0] - x0) * (xy_v[q + 1, 1] - y0) - (xy_v[q, 1] - y0) * (xy_v[q + 1, 0] - x0)
    lox = hix = loy = hiy = 0.0
    for q in range(2 * p):
        dx = xy_v[q, 0] - x0
        dy = xy_v[q, 1] - y0
        lox = min(lox, dx)
        hix = max(hix, dx)
        loy = min(loy, dy)
        hiy = max(hiy, dy)
    ext = max(hix - lox, hiy - loy)
    return m_out, (area if area > 2e-9 * ext * ext else 0.0)

#: The helpers the functions above call, as plain Python (``_kernels._compile`` rebinds their names
#: in this module to their compiled versions before it compiles the callers).
PY_HELPERS = {"_sss_sag": _sss_sag, "_graded_frac": _graded_frac, "_sss_dense_graded": _sss_dense_graded,
              "_sss_dense_nodes": _sss_dense_nodes, "_node_density": _node_density, "_com": _com,
              "_coarse_counts": _coarse_counts, "_to_dense_graded": _to_dense_graded, "_merge_arc": _merge_arc,
              "_sag_one": _sag_one, "_outer_lines": _outer_lines, "_raw_layout": _raw_layout}
