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
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import compile_kernel, load_once

_STATE = {"tried": False, "kernel": None}

#: :func:`poise._polygon.hull_indices`' straight-turn tolerance (relative to the squared span).
HULL_EPS = 1e-12
#: :data:`poise.boundary.planar._ANGLE_TOL`.
ANGLE_TOL = 1e-11


def kernel():
    """The compiled :func:`start_kernel`, or ``None`` (no numba, ``POISE_NUMBA=0``, or it failed)."""
    return load_once(_STATE, _compile)


def _compile():
    def build(numba, cache):
        jit = numba.njit(cache=cache, nogil=True)
        g = globals()
        for name in ("_in_sector", "_hull", "_planar_ends"):
            g[name + "_c"] = jit(g[name])
        fn = jit(start_kernel)
        fn(*_warmup_args())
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
