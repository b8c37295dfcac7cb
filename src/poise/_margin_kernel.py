"""Compiled kernel of the polygon signed distance (optional: needs numba, ``pip install "poise[fast]"``).

The same arithmetic as :func:`poise._polygon._signed_distance_fast` (and tested against it), point
by point in scalar code: numpy's route makes a few passes over a ``points x edges`` matrix, this one
a single pass in registers, and for polygons of many vertices (a sampled SSS curve) it skips the
blocks of consecutive edges and vertices that rigorous bounds rule out (:func:`blocks`), so the
result is the same minimum. ``POISE_NUMBA=0`` keeps numpy (read once, on first use).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import compile_kernel, load_once

_STATE = {"tried": False, "kernel": None, "pruned": None}
#: Edges (and vertices) per block of the pruned kernel.
BLOCK = 16


def pruned_kernel():
    """The compiled :func:`_signed_distance_pruned`, or ``None``."""
    kernel()
    return _STATE["pruned"] if _STATE["kernel"] is not None else None


def blocks(P, a, b, size: int = BLOCK):
    """Bounds per block of ``size`` consecutive edges and vertices, relative to the origin (the
    caller's polygon mean): for edge block ``k``, ``min_i (b_i - a_i . p) >= beta[k] - abar[k] . p
    - rho[k] |p|`` (``abar`` the block's mean normal, ``rho`` the largest ``|a_i - abar|``); for
    vertex block ``k``, ``|p - v_i| >= |p - cen[k]| - rad[k]``."""
    m = len(P)
    starts = np.arange(0, m, size)
    nb = len(starts)
    beta = np.empty(nb)
    abar = np.empty((nb, 2))
    rho = np.empty(nb)
    cen = np.empty((nb, 2))
    rad = np.empty(nb)
    for k, s in enumerate(starts):
        e = min(s + size, m)
        ab = a[s:e].mean(axis=0)
        abar[k] = ab
        rho[k] = np.linalg.norm(a[s:e] - ab, axis=1).max()
        beta[k] = b[s:e].min()
        c = 0.5 * (P[s:e].min(axis=0) + P[s:e].max(axis=0))
        cen[k] = c
        rad[k] = np.linalg.norm(P[s:e] - c, axis=1).max()
    # rounding of the bounds themselves: widen them by a hair of the polygon's size
    slack = 1e-12 * (float(np.abs(P).max()) + 1.0)
    return starts.astype(np.int64), beta - slack, abar, rho, cen, rad + slack


def kernel():
    """The compiled :func:`_signed_distance`, or ``None`` (no numba, ``POISE_NUMBA=0``, or it failed)."""
    return load_once(_STATE, _compile)


def _compile():
    def build(numba, cache):
        fn = numba.njit(cache=cache, nogil=True)(_signed_distance)
        sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
        a = np.array([[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
        fn(sq, a, np.array([0.0, 1.0, 1.0, 0.0]), np.zeros((1, 2)), np.zeros(1))
        pruned = numba.njit(cache=cache, nogil=True)(_signed_distance_pruned)
        pruned(sq, a, np.array([0.0, 1.0, 1.0, 0.0]), *blocks(sq, a, np.array([0.0, 1.0, 1.0, 0.0]), 2),
               np.zeros((1, 2)), np.zeros(1))
        _STATE["pruned"] = pruned
        return fn

    return compile_kernel(build)


def _signed_distance(P, a, b, Q, out):
    """Signed distance of each row of ``Q`` to the polygon ``P`` (ccw, no zero-length edge) with
    unit outward edge normals ``a`` and offsets ``b``: inside ``-max_j (a_j . q - b_j)``; outside
    the nearest vertex's distance if ``q`` is in its normal cone (or a neighbour's), else the
    largest edge violation (see ``_polygon._signed_distance_fast``)."""
    m = P.shape[0]
    for k in range(Q.shape[0]):
        x = Q[k, 0]
        y = Q[k, 1]
        viol = -math.inf
        for i in range(m):
            g = a[i, 0] * x + a[i, 1] * y - b[i]
            if g > viol:
                viol = g
        if viol <= 0.0:
            out[k] = -viol
            continue
        best2 = math.inf
        jb = 0
        for i in range(m):
            dx = x - P[i, 0]
            dy = y - P[i, 1]
            d2 = dx * dx + dy * dy
            if d2 < best2:
                best2 = d2
                jb = i
        res = viol
        for sh in (0, -1, 1):
            j = (jb + sh) % m
            jn = (j + 1) % m
            jp = (j - 1) % m
            rx = x - P[j, 0]
            ry = y - P[j, 1]
            prev = rx * (P[j, 0] - P[jp, 0]) + ry * (P[j, 1] - P[jp, 1])
            nxt = rx * (P[jn, 0] - P[j, 0]) + ry * (P[jn, 1] - P[j, 1])
            if prev >= 0.0 and nxt <= 0.0:
                res = math.sqrt(rx * rx + ry * ry)
                break
        out[k] = -res


def _signed_distance_pruned(P, a, b, starts, beta, abar, rho, cen, rad, Q, out):
    """:func:`_signed_distance` with blocks skipped by rigorous bounds (see :func:`blocks`): the
    minimum over the edges' ``b_i - a_i . q`` and the nearest vertex are the same, found visiting
    only the blocks whose lower bound is below the best value so far."""
    m = P.shape[0]
    nb = starts.shape[0]
    lb = np.empty(nb)
    for k in range(Q.shape[0]):
        x = Q[k, 0]
        y = Q[k, 1]
        r = math.sqrt(x * x + y * y)
        kbest = 0
        for blk in range(nb):
            lb[blk] = beta[blk] - (abar[blk, 0] * x + abar[blk, 1] * y) - rho[blk] * r
            if lb[blk] < lb[kbest]:
                kbest = blk
        dmin = math.inf
        for step in range(2):
            for blk in range(nb):
                if (step == 0 and blk != kbest) or (step == 1 and (blk == kbest or lb[blk] >= dmin)):
                    continue
                e = starts[blk + 1] if blk + 1 < nb else m
                for i in range(starts[blk], e):
                    d = b[i] - (a[i, 0] * x + a[i, 1] * y)
                    if d < dmin:
                        dmin = d
        viol = -dmin
        if viol <= 0.0:
            out[k] = dmin
            continue
        kbest = 0
        for blk in range(nb):
            dx = x - cen[blk, 0]
            dy = y - cen[blk, 1]
            lb[blk] = math.sqrt(dx * dx + dy * dy) - rad[blk]
            if lb[blk] < lb[kbest]:
                kbest = blk
        best2 = math.inf
        best = math.inf
        jb = 0
        for step in range(2):
            for blk in range(nb):
                if (step == 0 and blk != kbest) or (step == 1 and (blk == kbest or lb[blk] >= best)):
                    continue
                e = starts[blk + 1] if blk + 1 < nb else m
                for i in range(starts[blk], e):
                    dx = x - P[i, 0]
                    dy = y - P[i, 1]
                    d2 = dx * dx + dy * dy
                    if d2 < best2:
                        best2 = d2
                        best = math.sqrt(d2)
                        jb = i
        res = viol
        for sh in (0, -1, 1):
            j = (jb + sh) % m
            jn = (j + 1) % m
            jp = (j - 1) % m
            rx = x - P[j, 0]
            ry = y - P[j, 1]
            prev = rx * (P[j, 0] - P[jp, 0]) + ry * (P[j, 1] - P[jp, 1])
            nxt = rx * (P[jn, 0] - P[j, 0]) + ry * (P[jn, 1] - P[j, 1])
            if prev >= 0.0 and nxt <= 0.0:
                res = math.sqrt(rx * rx + ry * ry)
                break
        out[k] = -res


# -- Hausdorff distance between nested convex polygons (``poise.batch.hausdorff_nested``) ---------

_HAUSDORFF = {"tried": False, "kernel": None}


def hausdorff_kernel():
    """The compiled :func:`_hausdorff_nested`, or ``None`` (no numba, ``POISE_NUMBA=0``, or it failed)."""
    if not _HAUSDORFF["tried"]:
        _HAUSDORFF["tried"] = True

        def build(numba, cache):
            fn = numba.njit(cache=cache, nogil=True)(_hausdorff_nested)
            sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
            fn(sq, 2.0 * sq - 0.5)
            return fn

        _HAUSDORFF["kernel"] = compile_kernel(build)
    return _HAUSDORFF["kernel"]


def _hausdorff_nested(V, Q):
    """Scalar code of :func:`poise.batch.hausdorff_nested` (the same steps, vertex by vertex):
    ``V`` (n, 2) the inner polygon (ccw, convex), ``Q`` (m, 2) the outer polygon's vertices.
    Returns ``-1.0`` where the numpy route must decide (fewer than three distinct vertices, no
    area, or not ccw around its centroid)."""
    nv = V.shape[0]
    keep = np.empty(nv, dtype=np.int64)
    n = 0
    for i in range(nv):  # drop the vertices that repeat their successor (zero-length edges)
        j = (i + 1) % nv
        if V[j, 0] != V[i, 0] or V[j, 1] != V[i, 1]:
            keep[n] = i
            n += 1
    if n < 3 or Q.shape[0] < 3:
        return -1.0
    P = np.empty((n, 2))
    cx = 0.0
    cy = 0.0
    for i in range(n):
        P[i, 0] = V[keep[i], 0]
        P[i, 1] = V[keep[i], 1]
        cx += P[i, 0]
        cy += P[i, 1]
    cx /= n
    cy /= n
    area2 = 0.0
    for i in range(n):
        j = (i + 1) % n
        area2 += P[i, 0] * P[j, 1] - P[j, 0] * P[i, 1]
    if not abs(area2) > 0.0:
        return -1.0
    ang = np.empty(n)  # unwrapped angles about the centroid (as numpy.unwrap)
    for i in range(n):
        a_ = math.atan2(P[i, 1] - cy, P[i, 0] - cx)
        if i > 0:
            d = a_ - ang[i - 1]
            d = d - 2.0 * math.pi * math.floor((d + math.pi) / (2.0 * math.pi))
            a_ = ang[i - 1] + d
            if not a_ > ang[i - 1]:
                return -1.0
        ang[i] = a_
    ex = np.empty(n)
    ey = np.empty(n)
    l2 = np.empty(n)
    nx = np.empty(n)
    ny = np.empty(n)
    off = np.empty(n)
    for i in range(n):
        j = (i + 1) % n
        ex[i] = P[j, 0] - P[i, 0]
        ey[i] = P[j, 1] - P[i, 1]
        l2[i] = ex[i] * ex[i] + ey[i] * ey[i]
        ln = math.sqrt(l2[i])
        nx[i] = ey[i] / ln
        ny[i] = -ex[i] / ln
        off[i] = nx[i] * P[i, 0] + ny[i] * P[i, 1]
    two_pi = 2.0 * math.pi
    worst = 0.0
    for k in range(Q.shape[0]):
        x = Q[k, 0]
        y = Q[k, 1]
        aq = math.atan2(y - cy, x - cx) - ang[0]
        aq = ang[0] + (aq - math.floor(aq / two_pi) * two_pi)
        lo = 0
        hi = n  # the first index with ang > aq, minus one (searchsorted, side "right")
        while lo < hi:
            mid = (lo + hi) // 2
            if ang[mid] <= aq:
                lo = mid + 1
            else:
                hi = mid
        idx = (lo - 1) % n
        cur = nx[idx] * x + ny[idx] * y - off[idx]
        if not cur > 0.0:
            continue
        for _ in range(n):
            r = (idx + 1) % n
            left = (idx - 1) % n
            sr = nx[r] * x + ny[r] * y - off[r]
            sl = nx[left] * x + ny[left] * y - off[left]
            if sr > cur:
                idx = r
                cur = sr
            elif sl > cur:
                idx = left
                cur = sl
            else:
                break
        best = math.inf
        for sh in range(-2, 3):
            i = (idx + sh) % n
            t = ((x - P[i, 0]) * ex[i] + (y - P[i, 1]) * ey[i]) / l2[i]
            t = min(max(t, 0.0), 1.0)
            dx = x - (P[i, 0] + t * ex[i])
            dy = y - (P[i, 1] + t * ey[i])
            d = math.sqrt(dx * dx + dy * dy)
            if d < best:
                best = d
        if best > worst:
            worst = best
    return worst
