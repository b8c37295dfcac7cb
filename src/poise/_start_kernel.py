"""Compiled kernel of the closed-form start (:func:`poise._start.closed_form_start`; optional: needs
numba, ``pip install "poise[fast]"``).

The numpy start (:func:`poise._start.closed_form_start_numpy`, kept as this kernel's oracle) costs
about 0.1-0.2 ms per stance in numpy's per-call overheads: the support polygon's monotone chain, the
edge-torque dual certificates, one Prop. 2.2 segment (:func:`poise.boundary.planar._two_contact_f`)
per certified edge in Python floats, the witnesses' cone and balance checks. That is a large share
of a coarse numeric region (about 1 ms at tol 1e-2), so :func:`start_kernel` runs the same steps
in one compiled call, with the same formulas in the same order (no fast-math), on the arrays of the
force model (:class:`poise._conic.ForceModel`: its balance rows, ``Psi`` and force map, unchanged).
Its answers pass the same checks (witnesses in their cones, balancing to
:data:`poise._start.BALANCE_TOL`; dual certificates at :data:`poise._start.DUAL_MARGIN`), so they are
certified whatever the last bits of the trigonometric functions. ``POISE_NUMBA=0`` (see
:mod:`poise._jit`) keeps the numpy start.

With the kernel come the other per-stance steps of a coarse region that were a few dozen numpy
calls each (about 0.1 ms of a 1.2 ms region at tol 1e-2): the force model's arrays that need no
product (:func:`_model_rows`; its products stay numpy's), the a-priori force bound
(:func:`_bound_dirs`, :func:`_bound_pick`; the cosines by numpy's product), the spread test of
:func:`poise.projection._plainly_spread` (:func:`_spread_rows`) and the start's gap directions
(:func:`_gap_directions`). They repeat numpy's operations in numpy's order (its sums row by row,
left to right), so they give numpy's numbers wherever numpy's ``arccos``, ``arctan`` and ``cos``
are the C library's (as on this project's machines; tests/test_n14_setup_kernels.py).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import compile_kernel, load_once

_STATE = {"tried": False, "kernel": None}

#: the compiled :func:`_spread_rows`, :func:`_bound_dirs` and :func:`_bound_pick` (set with the
#: kernel; see :func:`plainly_spread_fast`, :func:`force_bound_fast`)
_spreadj = None
_bound_dirsj = None
_bound_pickj = None
#: the compiled :func:`_model_rows` (set with the kernel; see :func:`model_rows_fast`)
_model_rowsj = None
#: the compiled :func:`_gap_directions` (set with the kernel; see :func:`fill_gaps_fast`)
_gapsj = None

#: :func:`poise._polygon.hull_indices`' straight-turn tolerance (relative to the squared span).
HULL_EPS = 1e-12
#: :data:`poise.boundary.planar._ANGLE_TOL`.
ANGLE_TOL = 1e-11


def kernel():
    """The compiled :func:`start_kernel`, or ``None`` (no numba, ``POISE_NUMBA=0``, or it failed)."""
    return load_once(_STATE, _compile)


def _compile():
    def build(numba, cache):
        global _spreadj, _bound_dirsj, _bound_pickj, _model_rowsj, _gapsj
        jit = numba.njit(cache=cache, nogil=True)
        g = globals()
        for name in ("_in_sector", "_hull", "_planar_ends", "_gram_minors"):
            g[name + "_c"] = jit(g[name])
        fn = jit(start_kernel)
        args = _warmup_args()
        fn(*args)
        spread, dirs, pick = jit(_spread_rows), jit(_bound_dirs), jit(_bound_pick)
        pts = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.1]])
        pts.setflags(write=False)  # (the contacts' arrays are read-only: numba caches that signature)
        spread(pts, 64.0)
        vs = dirs(args[1], np.zeros(3), False)
        pick(np.ascontiguousarray(args[1] @ vs.T), args[4], vs)
        rows = jit(_model_rows)
        rows(pts, args[3], args[2], args[1], 1.0)
        gaps = jit(_gap_directions)
        gaps(np.array([0.5, 2.0]), np.array([4.0]), np.array([[1.0, 0.0], [0.0, 1.0]]), 8)
        _spreadj, _bound_dirsj, _bound_pickj, _model_rowsj, _gapsj = spread, dirs, pick, rows, gaps
        return fn

    return compile_kernel(build)


def _warmup_args():
    """A flat tripod's kernel arguments, with the read-only flags of the real call (the contacts'
    arrays are read-only, the force model's are not): numba caches that signature. (Built by hand:
    loading the cached kernel imports nothing more.)"""
    p = np.array([[-1.0, -1.0, 0.0], [2.0, -1.0, 0.0], [-1.0, 2.0, 0.0]]) / 3.0
    nrm, ts, tt = (np.tile(np.eye(3)[r], (3, 1)) for r in (2, 0, 1))
    mu = np.full(3, 0.5)
    frames = np.tile(np.eye(3), (3, 1, 1))
    to_force = np.eye(9)
    balance = np.zeros((4, 9))
    psi = np.zeros((2, 9))
    for c in range(3):
        balance[:3, 3 * c : 3 * c + 3] = np.eye(3)
        balance[3, 3 * c : 3 * c + 2] = -p[c, 1], p[c, 0]
        psi[0, 3 * c : 3 * c + 3] = -p[c, 2], 0.0, p[c, 0]
        psi[1, 3 * c : 3 * c + 3] = 0.0, -p[c, 2], p[c, 1]
    for a in (nrm, ts, tt, mu):
        a.setflags(write=False)
    return (p, nrm, ts, tt, mu, mu * (1.0 - 1e-12), frames, balance, np.array([0.0, 0.0, 1.0, 0.0]), psi, to_force,
            np.array([1e-12, 1e-15, 1e-12, HULL_EPS, ANGLE_TOL]))


def plainly_spread_fast(points, ulps: float):
    """:func:`_spread_rows` of the contacts' ``points`` (k, 3), k >= 4, where the compiled kernel is
    loaded; else ``None``."""
    if _spreadj is None:
        return None
    return _spreadj(points, float(ulps))


def _gram_minors(p, first, ox, oy, oz):
    """``(trace(G), M2)`` of the Gram matrix ``G = sum_i (p_i - o)(p_i - o)^T`` over the rows
    ``first..k-1`` of ``p`` (k, 3), ``M2`` the sum of its principal 2 x 2 minors (the tests of
    :func:`_spread_rows`; the entries summed row by row)."""
    a = 0.0
    b = 0.0
    c = 0.0
    e = 0.0
    f = 0.0
    g = 0.0
    for i in range(first, p.shape[0]):
        dx = p[i, 0] - ox
        dy = p[i, 1] - oy
        dz = p[i, 2] - oz
        a += dx * dx
        b += dx * dy
        c += dx * dz
        e += dy * dy
        f += dy * dz
        g += dz * dz
    return a + e + g, (a * e - b * b) + (a * g - c * c) + (e * g - f * f)


def _spread_rows(p, ulps):
    """Both Gram tests of :func:`poise.projection._plainly_spread` for k >= 4 points ``p`` (k, 3):
    :func:`poise.contacts._clearly_not_collinear` (the edges from the first point) and
    :func:`poise._region_build._clearly_off_a_line` (the points about their mean, at
    ``ulps`` spacings of their largest coordinate), by loops.

    Both are decisions with margins of many orders above the rounding of the Gram matrices (their
    entries here summed in another order than BLAS sums them): a stance both routes do not decide
    alike is one whose test quantity lies within rounding of a threshold ten orders above rounding,
    where either answer is true (the checks it skips would find the points spread)."""
    k = p.shape[0]
    tr, m2 = _gram_minors_c(p, 1, p[0, 0], p[0, 1], p[0, 2])
    if not tr > 0:
        return False
    if not m2 > 1e-6 * tr * tr:
        return False
    # the points about their mean (the sum over the rows divided by k)
    cx = 0.0
    cy = 0.0
    cz = 0.0
    big = 0.0
    for i in range(k):
        cx += p[i, 0]
        cy += p[i, 1]
        cz += p[i, 2]
        for j in range(3):
            big = max(big, abs(p[i, j]))
    cx /= k
    cy /= k
    cz /= k
    tr, m2 = _gram_minors_c(p, 0, cx, cy, cz)
    if not tr > 0:
        return False
    if not m2 > 1e-10 * tr * tr:
        return False
    dist = ulps * (np.nextafter(big, math.inf) - big)  # (np.spacing of a nonnegative number)
    return math.sqrt(m2 / (tr * k)) > 10.0 * dist


def model_rows_fast(points, tangent_s, tangent_t, normals, length: float):
    """:func:`_model_rows` where the compiled kernel is loaded, else ``None``."""
    if _model_rowsj is None:
        return None
    return _model_rowsj(points, tangent_s, tangent_t, normals, float(length))


def _model_rows(points, ts, tt, nrm, length):
    """The arrays of an exact-cone :class:`poise._conic.ForceModel` of point contacts that need no
    product, as its numpy steps compute them: ``(center, p, frames, to_force, torque_pre,
    force_rows)``: the contacts' mean (the rows summed in order, over ``k``) (3,), the points
    about it over ``length`` (k, 3), the frames (k, 3, 3) (columns s, t, n), the block-diagonal
    force map (3k, 3k), the rows ``[p_i x]`` side by side (3, 3k) that the torque rows are made of
    (by the caller's product with the force map), and the force rows (3, 3k): ``sum_rows @
    to_force``, whose every entry is one frame entry times one (plus zeros: a zero entry is
    ``+0.0`` as in that product, hence the ``+ 0.0``)."""
    k = points.shape[0]
    center = np.empty(3)
    for j in range(3):
        acc = points[0, j]
        for i in range(1, k):
            acc += points[i, j]
        center[j] = acc / k
    p = np.empty((k, 3))
    frames = np.empty((k, 3, 3))
    to_force = np.zeros((3 * k, 3 * k))
    torque_pre = np.zeros((3, 3 * k))
    force_rows = np.empty((3, 3 * k))
    for i in range(k):
        for j in range(3):
            p[i, j] = (points[i, j] - center[j]) / length
            frames[i, j, 0] = ts[i, j]
            frames[i, j, 1] = tt[i, j]
            frames[i, j, 2] = nrm[i, j]
        for a in range(3):
            for b in range(3):
                to_force[3 * i + a, 3 * i + b] = frames[i, a, b]
                force_rows[a, 3 * i + b] = frames[i, a, b] + 0.0
        torque_pre[0, 3 * i + 1] = -p[i, 2]
        torque_pre[0, 3 * i + 2] = p[i, 1]
        torque_pre[1, 3 * i] = p[i, 2]
        torque_pre[1, 3 * i + 2] = -p[i, 0]
        torque_pre[2, 3 * i] = -p[i, 1]
        torque_pre[2, 3 * i + 1] = p[i, 0]
    return center, p, frames, to_force, torque_pre, force_rows


def fill_gaps_fast(start, directions: int):
    """:func:`_gap_directions` of a closed-form start (:class:`poise._start.ClosedFormStart`) where
    the compiled kernel is loaded (and the start's arrays are C-ordered float64), else ``None``."""
    fn = _gapsj
    if fn is None:
        return None
    theta, open_theta, xy = start.theta, start.open_theta, start.xy
    for a in (theta, open_theta, xy):
        if a.dtype != np.float64 or not a.flags.c_contiguous or not a.flags.writeable:
            return None
    return fn(theta, open_theta, xy, int(directions))


def _gap_directions(theta, open_theta, xy, directions):
    """:func:`poise.projection._fill_gaps` for a start with answers at ``theta`` (n,) [rad] (their
    points ``xy`` (n, 2)) and open directions ``open_theta`` (m,), ``n + m >= 1``: the same
    operations in the same order (``%`` as Python's and numpy's, the stable sort, ``ceil``)."""
    two_pi = 2 * math.pi
    n1 = theta.shape[0]
    n_all = n1 + open_theta.shape[0]
    t0 = np.empty(n_all)
    x0 = np.full(n_all, np.nan)
    y0 = np.full(n_all, np.nan)
    for i in range(n1):
        t0[i] = theta[i] % two_pi
        x0[i] = xy[i, 0]
        y0[i] = xy[i, 1]
    for i in range(open_theta.shape[0]):
        t0[n1 + i] = open_theta[i] % two_pi
    order = np.argsort(t0, kind="mergesort")
    t = t0[order]
    px = x0[order]
    py = y0[order]
    step = two_pi / directions
    counts = np.zeros(n_all, dtype=np.int64)
    gaps = np.empty(n_all)
    total = 0
    for a in range(n_all):
        b = a + 1 if a + 1 < n_all else 0
        gap = (t[b] - t[a]) % two_pi if n_all > 1 else two_pi
        gaps[a] = gap
        dx = px[b] - px[a]
        dy = py[b] - py[a]
        if math.sqrt(dx * dx + dy * dy) <= 1e-12:  # (False where either is NaN)
            continue
        n = math.ceil(gap / step - 1e-9)
        if n > 1:
            counts[a] = n
            total += n - 1
    out = np.empty(total)
    q = 0
    for a in range(n_all):
        n = counts[a]
        for j in range(1, n):
            out[q] = t[a] + gaps[a] * j / n
            q += 1
    return out


def force_bound_fast(normals, mu, bp_normal):
    """:func:`poise._oracle._force_bound` (``bp_normal``: the base plane's normal (3,), or None)
    where the compiled kernel is loaded, else ``None``: the candidate directions and the choice
    among them by :func:`_bound_dirs` and :func:`_bound_pick`, the cosines between the normals and
    the candidates by numpy's product between them (the same numbers as numpy's function)."""
    if _bound_dirsj is None:
        return None
    has = bp_normal is not None
    vs = _bound_dirsj(normals, bp_normal if has else _ZERO3, has)
    return _bound_pickj(normals @ vs.T, mu, vs)


_ZERO3 = np.zeros(3)


def _bound_dirs(normals, bp_normal, has_bp):
    """The candidate directions of :func:`poise._oracle._force_bound`, normalized, shape (c, 3):
    the vertical, the normals' sum, the base plane's normal (with ``has_bp``); a zero one dropped.
    (numpy's sums: the normals' row by row, a row's three squares from left to right.)"""
    k = normals.shape[0]
    vs = np.zeros((3 if has_bp else 2, 3))
    vs[0, 2] = 1.0
    for j in range(3):
        acc = normals[0, j]
        for i in range(1, k):
            acc += normals[i, j]
        vs[1, j] = acc
    if has_bp:
        for j in range(3):
            vs[2, j] = bp_normal[j]
    nv = np.empty(vs.shape[0])
    n_live = 0
    for r in range(vs.shape[0]):
        nv[r] = math.sqrt(vs[r, 0] * vs[r, 0] + vs[r, 1] * vs[r, 1] + vs[r, 2] * vs[r, 2])
        if nv[r] > 0:
            n_live += 1
    out = np.empty((n_live, 3))
    q = 0
    for r in range(vs.shape[0]):
        if nv[r] > 0:
            for j in range(3):
                out[q, j] = vs[r, j] / nv[r]
            q += 1
    return out


def _bound_pick(dots, mu, vs):
    """The choice of :func:`poise._oracle._force_bound` among the candidates ``vs`` (c, 3) given
    ``dots = normals @ vs.T`` (k, c): the one with the largest ``min_i kappa_i`` (positive, every
    cone strictly on its side, pointing up), and the bounds ``vs[best, 2] / kappa[:, best]``; all
    ``inf`` where none qualifies."""
    k, nc = dots.shape
    best = -1
    best_min = 0.0
    kap = np.empty((k, nc))
    for cc in range(nc):
        ok = True
        kmin = math.inf
        for i in range(k):
            ang = math.acos(min(max(dots[i, cc], -1.0), 1.0)) + math.atan(mu[i])
            kap[i, cc] = math.cos(ang)
            if not ang < math.pi / 2:
                ok = False
            kmin = min(kmin, kap[i, cc])
        if ok and kmin > best_min and vs[cc, 2] > 0:
            best_min = kmin
            best = cc
    out = np.empty(k)
    for i in range(k):
        out[i] = math.inf if best < 0 else vs[best, 2] / kap[i, best]
    return out


def kernel_args(contacts, model, dual_margin, mu_shrink, bound_slack, balance_tol):
    """The arguments of :func:`start_kernel` for ``contacts`` and their force model."""
    p = (contacts.points - model.norm.center) / model.norm.length
    mu = contacts.mu
    return (p, contacts.normals, contacts.tangent_s, contacts.tangent_t, mu, mu * (1.0 - mu_shrink), model.frames,
            model.balance, model.target, model.psi, model.to_force,
            np.array([dual_margin, bound_slack, balance_tol, HULL_EPS, ANGLE_TOL]))


def _in_sector(v0, v1, center, half, angle_tol):
    """:func:`poise.boundary.planar._in_sector`."""
    if math.hypot(v0, v1) <= 1e-14:
        return True
    if half < 0:
        return False
    d = math.atan2(v1, v0) - center
    d = (d + math.pi) % (2 * math.pi) - math.pi  # (numba's float % is Python's: the sign of the divisor)
    return abs(d) <= half + angle_tol


def _hull(x, y, eps):
    """:func:`poise._polygon.hull_indices` (Andrew's monotone chain, the same turns): the hull's
    indices, counter-clockwise, and their number (0 where the hull has no area)."""
    k = x.shape[0]
    out = np.empty(2 * k + 2, dtype=np.int64)
    if k < 3:
        return out, 0
    span = max(x.max() - x.min(), y.max() - y.min())
    tol = eps * span * span
    # np.lexsort((y, x)): by x, then y, then index (a stable insertion sort)
    order = np.arange(k)
    for a in range(1, k):
        q = order[a]
        b = a - 1
        while b >= 0 and (x[order[b]] > x[q] or (x[order[b]] == x[q] and y[order[b]] > y[q])):
            order[b + 1] = order[b]
            b -= 1
        order[b + 1] = q
    part = np.empty(k, dtype=np.int64)
    n = 0
    for sweep in range(2):
        top = 0
        for s in range(k):
            q = order[s] if sweep == 0 else order[k - 1 - s]
            while top >= 2:
                o, a = part[top - 2], part[top - 1]
                turn = (x[a] - x[o]) * (y[q] - y[o]) - (y[a] - y[o]) * (x[q] - x[o])
                if turn <= tol:
                    top -= 1
                else:
                    break
            part[top] = q
            top += 1
        for s in range(top - 1):
            out[n] = part[s]
            n += 1
    if n < 3:
        return out, 0
    return out, n


def _planar_ends(x1, z1, x2, z2, c1, h1, c2, h2, angle_tol, res):
    """:func:`poise.boundary.planar._planar_ends` (the same candidates, in the same order): writes
    per end ``(finite, f_1xi, f_1zeta, f_2xi, f_2zeta)`` into ``res`` (2, 5); false when empty."""
    e0, e1 = 0.0, 1.0
    g0, g1 = -(z1 - z2), x1 - x2
    cand = np.empty((6, 2))
    nc = 0
    if _in_sector_c(e0, e1, c2, h2, angle_tol):
        cand[nc, 0], cand[nc, 1] = 0.0, 0.0
        nc += 1
    if _in_sector_c(e0, e1, c1, h1, angle_tol):
        cand[nc, 0], cand[nc, 1] = e0, e1
        nc += 1
    r1 = np.empty((2, 2))
    r2 = np.empty((2, 2))
    n1 = 0
    n2 = 0
    if h1 >= 0:
        r1[0, 0], r1[0, 1] = math.cos(c1 + -1.0 * h1), math.sin(c1 + -1.0 * h1)
        r1[1, 0], r1[1, 1] = math.cos(c1 + 1.0 * h1), math.sin(c1 + 1.0 * h1)
        n1 = 2
    if h2 >= 0:
        r2[0, 0], r2[0, 1] = math.cos(c2 + -1.0 * h2), math.sin(c2 + -1.0 * h2)
        r2[1, 0], r2[1, 1] = math.cos(c2 + 1.0 * h2), math.sin(c2 + 1.0 * h2)
        n2 = 2
    for a in range(n1):
        for b in range(n2):
            det = r1[a, 0] * r2[b, 1] - r1[a, 1] * r2[b, 0]
            if abs(det) < 1e-14:
                continue
            t = (e0 * r2[b, 1] - e1 * r2[b, 0]) / det
            s_ = (r1[a, 0] * e1 - r1[a, 1] * e0) / det
            if t >= -1e-14 and s_ >= -1e-14:
                t = max(t, 0.0)
                cand[nc, 0], cand[nc, 1] = t * r1[a, 0], t * r1[a, 1]
                nc += 1
    # recession directions of the force polygon: K1 ∩ (-K2)
    lo_inf = False
    hi_inf = False
    for side in range(2):
        rays = r1 if side == 0 else r2
        nr = n1 if side == 0 else n2
        for a in range(nr):
            if side == 0:
                if not _in_sector_c(-rays[a, 0], -rays[a, 1], c2, h2, angle_tol):
                    continue
                r0, r1_ = rays[a, 0], rays[a, 1]
            else:
                if not _in_sector_c(-rays[a, 0], -rays[a, 1], c1, h1, angle_tol):
                    continue
                r0, r1_ = -rays[a, 0], -rays[a, 1]
            slope = g0 * r0 + g1 * r1_
            if slope > 1e-14:
                hi_inf = True
            elif slope < -1e-14:
                lo_inf = True
    if nc == 0:
        return False
    ilo = 0
    ihi = 0
    vlo = x2 + g0 * cand[0, 0] + g1 * cand[0, 1]
    vhi = vlo
    for c in range(1, nc):
        v = x2 + g0 * cand[c, 0] + g1 * cand[c, 1]
        if v < vlo:
            vlo, ilo = v, c
        if v > vhi:
            vhi, ihi = v, c
    for end in range(2):
        inf = lo_inf if end == 0 else hi_inf
        idx = ilo if end == 0 else ihi
        if inf:
            res[end, 0] = 0.0
        else:
            res[end, 0] = 1.0
            res[end, 1], res[end, 2] = cand[idx, 0], cand[idx, 1]
            res[end, 3], res[end, 4] = e0 - cand[idx, 0], e1 - cand[idx, 1]
    return True


def start_kernel(p, nrm, ts, tt, mu, mu_s, frames, balance, target, psi, to_force, par):
    """The closed-form start's arrays (see :class:`poise._start.ClosedFormStart`), as
    :func:`poise._start.closed_form_start_numpy` computes them.

    Parameters
    ----------
    p, nrm, ts, tt : ndarray, shape (k, 3)
        Normalized positions, normals and tangents.
    mu, mu_s : ndarray, shape (k,)
        Friction coefficients, and the same shrunk by ``1 - MU_SHRINK`` (the segments').
    frames : ndarray, shape (k, 3, 3)
        The force model's frames (columns s, t, n).
    balance, target, psi, to_force : ndarray
        The force model's balance rows (4, 3k) and right side (4,), ``Psi`` (2, 3k), force map (3k, 3k).
    par : ndarray, shape (5,)
        ``DUAL_MARGIN, BOUND_SLACK, BALANCE_TOL``, the hull's and the sectors' tolerances.

    Returns
    -------
    (n_edges, edges, certified, theta_a, xy, up, local, forces, y_a, open_theta)
        ``n_edges`` 0 where the support polygon has no area (the other arrays then empty).
    """
    dual_margin, bound_slack, balance_tol, hull_eps, angle_tol = par[0], par[1], par[2], par[3], par[4]
    k = p.shape[0]
    nv = 3 * k
    hull, n_e = _hull_c(p[:, 0].copy(), p[:, 1].copy(), hull_eps)
    edges = np.empty((n_e, 2), dtype=np.int64)
    for e in range(n_e):
        edges[e, 0] = hull[e]
        edges[e, 1] = hull[(e + 1) % n_e]
    theta = np.empty(n_e)
    bound = np.empty(n_e)
    y = np.empty((n_e, 4))
    ok = np.zeros(n_e, dtype=np.bool_)
    # the pure-torque dual certificates (poise._start.edge_certificates)
    for e in range(n_e):
        i, j = edges[e, 0], edges[e, 1]
        d0, d1, d2 = p[j, 0] - p[i, 0], p[j, 1] - p[i, 1], p[j, 2] - p[i, 2]
        hn = math.hypot(d0, d1)
        u0, u1, u2 = d0 / hn, d1 / hn, d2 / hn
        theta[e] = math.atan2(-u0, u1)
        pi0, pi1, pi2 = p[i, 0], p[i, 1], p[i, 2]
        bound[e] = u1 * pi0 - u0 * pi1
        y[e, 0] = pi1 * u2 - pi2 * u1
        y[e, 1] = pi2 * u0 - pi0 * u2
        y[e, 2] = pi0 * u1 - pi1 * u0
        y[e, 3] = u2
        margin = np.inf
        nan = False
        for c in range(k):
            if c == i or c == j:
                continue
            r0, r1, r2 = p[c, 0] - pi0, p[c, 1] - pi1, p[c, 2] - pi2
            a0, a1, a2 = u1 * r2 - u2 * r1, u2 * r0 - u0 * r2, u0 * r1 - u1 * r0
            a_n = a0 * nrm[c, 0] + a1 * nrm[c, 1] + a2 * nrm[c, 2]
            a_t = math.hypot(a0 * ts[c, 0] + a1 * ts[c, 1] + a2 * ts[c, 2], a0 * tt[c, 0] + a1 * tt[c, 1] + a2 * tt[c, 2])
            m = a_n - mu[c] * a_t
            if m < margin:
                margin = m
            elif m != m:
                nan = True  # (numpy's min: NaN, and no certificate)
        ok[e] = (not nan) and margin >= dual_margin
    # the Prop. 2.2 segments' witnesses (poise.boundary.planar._two_contact_f), three per edge at most
    vv = np.zeros((3 * n_e, nv))
    row_edge = np.empty(3 * n_e, dtype=np.int64)
    n_rows = 0
    res = np.empty((2, 5))
    for e in range(n_e):
        if not ok[e]:
            continue
        i, j = edges[e, 0], edges[e, 1]
        hx, hy = p[j, 0] - p[i, 0], p[j, 1] - p[i, 1]
        hn = math.hypot(hx, hy)
        hx, hy = hx / hn, hy / hn
        xa, za = hx * p[i, 0] + hy * p[i, 1], p[i, 2]
        xb, zb = hx * p[j, 0] + hy * p[j, 1], p[j, 2]
        cen = np.empty(2)
        half = np.empty(2)
        for slot in range(2):
            c = i if slot == 0 else j
            px, pz = nrm[c, 0] * hx + nrm[c, 1] * hy, nrm[c, 2]
            rho = math.hypot(px, pz)
            cos_gamma = 1.0 / math.sqrt(1.0 + mu_s[c] ** 2)
            if rho <= cos_gamma * (1 + 1e-14) or rho == 0:
                cen[slot], half[slot] = 0.0, -1.0
            else:
                half[slot] = math.atan2(math.sqrt(max(rho * rho - cos_gamma * cos_gamma, 0.0)), cos_gamma)
                cen[slot] = math.atan2(pz, px)
        if not _planar_ends_c(xa, za, xb, zb, cen[0], half[0], cen[1], half[1], angle_tol, res):
            continue
        first = n_rows
        for end in range(2):
            if res[end, 0] == 0.0:
                continue
            fi0, fi1, fi2 = res[end, 1] * hx, res[end, 1] * hy, res[end, 2]
            fj0, fj1, fj2 = res[end, 3] * hx, res[end, 3] * hy, res[end, 4]
            if not (math.isfinite(fi0) and math.isfinite(fi1) and math.isfinite(fi2) and math.isfinite(fj0)
                    and math.isfinite(fj1) and math.isfinite(fj2)):
                continue
            for m in range(3):  # local = f @ frames[c]
                vv[n_rows, 3 * i + m] = fi0 * frames[i, 0, m] + fi1 * frames[i, 1, m] + fi2 * frames[i, 2, m]
                vv[n_rows, 3 * j + m] = fj0 * frames[j, 0, m] + fj1 * frames[j, 1, m] + fj2 * frames[j, 2, m]
            row_edge[n_rows] = e
            n_rows += 1
        if n_rows - first == 2:
            diff = 0.0
            for m in range(nv):
                diff = max(diff, abs(vv[first + 1, m] - vv[first, m]))
            if diff > 0:
                # the middle, both contacts loaded, between the two ends
                for m in range(nv):
                    vv[n_rows, m] = vv[first + 1, m]
                    vv[first + 1, m] = 0.5 * (vv[first, m] + vv[n_rows, m])
                row_edge[n_rows] = e
                n_rows += 1
    # every witness in its cones (poise._conic.ForceModel.slack) and on the balance rows
    good = np.zeros(n_rows, dtype=np.bool_)
    n_good = 0
    nb = balance.shape[0]
    for r in range(n_rows):
        fine = True
        for c in range(k):
            if not mu[c] * vv[r, 3 * c + 2] - math.hypot(vv[r, 3 * c], vv[r, 3 * c + 1]) >= 0:
                fine = False
        res_max = 0.0
        for b in range(nb):
            s = 0.0
            for m in range(nv):
                s += vv[r, m] * balance[b, m]
            res_max = max(res_max, abs(s - target[b]))
        if not res_max <= balance_tol:
            fine = False
        good[r] = fine
        if fine:
            n_good += 1
    certified = np.zeros(n_e, dtype=np.bool_)
    theta_a = np.empty(n_good)
    up = np.empty(n_good)
    y_a = np.empty((n_good, 4))
    local = np.empty((n_good, nv))
    xy = np.empty((n_good, 2))
    forces = np.empty((n_good, k, 3))
    q = 0
    for r in range(n_rows):
        if not good[r]:
            continue
        e = row_edge[r]
        certified[e] = True
        theta_a[q] = theta[e]
        for m in range(4):
            y_a[q, m] = y[e, m]
        for m in range(nv):
            local[q, m] = vv[r, m]
        for a in range(2):
            s = 0.0
            for m in range(nv):
                s += vv[r, m] * psi[a, m]
            xy[q, a] = s
        up[q] = max(bound[e] + bound_slack, math.cos(theta_a[q]) * xy[q, 0] + math.sin(theta_a[q]) * xy[q, 1])
        for a in range(nv):
            s = 0.0
            for m in range(nv):
                s += vv[r, m] * to_force[a, m]
            forces[q, a // 3, a % 3] = s
        q += 1
    n_open = 0
    for e in range(n_e):
        if not certified[e]:
            n_open += 1
    open_theta = np.empty(n_open)
    q = 0
    for e in range(n_e):
        if not certified[e]:
            open_theta[q] = theta[e]
            q += 1
    return n_e, edges, certified, theta_a, xy, up, local, forces, y_a, open_theta


_in_sector_c = _in_sector
_hull_c = _hull
_planar_ends_c = _planar_ends
_gram_minors_c = _gram_minors
