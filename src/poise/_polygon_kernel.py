"""Compiled kernel of the fast path's exact polygons (optional: needs numba, ``pip install
"poise[fast]"``): the inner hull of the support points and the outer intersection of their
certified half-planes, in one call (:func:`exact_polygons`).

It runs the common case of :func:`poise._polygon.convex_hull_sorted` and
:func:`poise._polygon.intersect_halfplanes` with the same operations (the same angles: numpy's
before the call, or the C library's ``atan2`` in :func:`_outer_inner`, which are numpy's wherever
numpy's ``arctan2`` is the C library's -- on this project's machines; elsewhere a tie in angle
within an ulp may be ordered otherwise, the hull then the same up to rounding -- the same stable angular sort, the same Graham scan with exact cross-product
signs, the same line intersections and outward pushes, no fast-math) and gives up, returning a
flag, wherever those functions take a rarer branch: a hull of nearly zero area (Qhull's threshold),
an interior point not strictly inside every half-plane, an angular gap of pi or more between the
normals, consecutive nearly parallel lines to merge, or lines whose intersections are not finite.
The caller then runs the numpy functions (:func:`outer_and_inner`). The outer polygon's short
edges (below :data:`poise._polygon.MIN_EDGE` of its size) are merged and its vertices pushed
outward (``_polygon._push_outward``) as numpy does.
``POISE_NUMBA=0`` (see :mod:`poise._jit`) keeps numpy.
"""

from __future__ import annotations

import math

import numpy as np

from . import _polygon
from ._hull_kernel import graham_scan
from ._jit import compile_kernel, lazy, load_once

_STATE = {"tried": False, "kernel": None}

#: :func:`exact_polygons`' status: both polygons computed; else the branch the numpy functions take
OK, INNER_DEGENERATE, NOT_INTERIOR, UNBOUNDED, NEAR_PARALLEL, NOT_FINITE = 0, 1, 2, 3, 4, 5


def kernel():
    """The compiled :func:`exact_polygons`, or ``None`` (no numba, ``POISE_NUMBA=0``, or it failed)."""
    return load_once(_STATE, _compile)


# the compiled helpers the kernel calls (set by _compile before the kernel is compiled)
_scanj = None
_starj = None
_intj = None
_exactj = None
#: the compiled :func:`_outer_inner` (set with the kernel; see :func:`outer_and_inner`)
_outer_innerj = None


def _compile():
    def build(numba, cache):
        global _scanj, _starj, _intj, _exactj, _outer_innerj
        _scanj = numba.njit(cache=cache, nogil=True)(graham_scan)
        _starj = numba.njit(cache=cache, nogil=True)(_star_order)
        _intj = numba.njit(cache=cache, nogil=True)(_intersections)
        fn = numba.njit(cache=cache, nogil=True)(exact_polygons)
        th = 2 * np.pi * np.arange(6) / 6 + 0.1
        d = np.column_stack([np.cos(th), np.sin(th)])
        fn(np.ascontiguousarray(0.5 * d), np.zeros(2), np.arctan2(d[:, 1], d[:, 0]), d, np.ones(6), 1e-10, 1e-9)
        _exactj = fn
        both = numba.njit(cache=cache, nogil=True)(_outer_inner)
        both(np.ascontiguousarray(0.5 * d), d, np.ones(6), 1e-10, 1e-9, 1e-6)
        _outer_innerj = both
        return fn

    return compile_kernel(build)


def _star_order(px, py, ang):
    # (as _polygon.star_hull_indices: stable angular order, rolled to start at the lowest point)
    order = np.argsort(ang, kind="mergesort")
    n = order.shape[0]
    start = 0
    low = py[order[0]]
    for s in range(1, n):
        if py[order[s]] < low:
            low = py[order[s]]
            start = s
    rolled = np.empty(n, dtype=np.int64)
    for s in range(n):
        rolled[s] = order[(s + start) % n]
    return _scanj(px, py, rolled)


def _intersections(d, h, idx):
    """:func:`poise._polygon.consecutive_intersections` of the lines ``idx``: vertex ``s`` where
    lines ``idx[s]`` and ``idx[s + 1]`` meet."""
    p = idx.shape[0]
    verts = np.empty((p, 2))
    for s in range(p):
        t = (s + 1) % p
        a0, a1, b0, b1 = d[idx[s], 0], d[idx[s], 1], d[idx[t], 0], d[idx[t], 1]
        ha, hb = h[idx[s]], h[idx[t]]
        det = a0 * b1 - a1 * b0
        verts[s, 0] = (ha * b1 - hb * a1) / det
        verts[s, 1] = (a0 * hb - b0 * ha) / det
    return verts


def exact_polygons(xy, center, ang, d, offsets, min_edge, min_line_angle):
    """Both exact polygons of the fast path (normalized coordinates), or a status other than OK.

    Parameters
    ----------
    xy : ndarray, shape (n, 2)
        The support points, ``center`` (2,) their mean and ``ang`` (n,) their angles about it
        (numpy's ``mean`` and ``arctan2``: the same angular order as numpy's hull).
    d : ndarray, shape (n, 2)
        Their unit directions; ``offsets`` (n,) the certified bounds of the lines.
    min_edge, min_line_angle : float
        :data:`poise._polygon.MIN_EDGE`, :data:`poise._polygon.MIN_LINE_ANGLE`.

    Returns
    -------
    (status, hull_idx, line_idx, verts, interior)
        The inner hull's vertex indices (ccw) into the points; the outer polygon's lines (ccw)
        and its vertices relative to ``interior`` (lines ``j`` and ``j + 1`` meet at vertex
        ``j``), the inner hull's mean, the point the half-planes are dualized about.
    """
    n = xy.shape[0]
    empty_i = np.zeros(0, dtype=np.int64)
    empty_v = np.zeros((0, 2))
    interior = np.zeros(2)
    if n < 3:
        return INNER_DEGENERATE, empty_i, empty_i, empty_v, interior
    # the points about their mean (numpy's, as convex_hull_sorted takes it)
    cx = center[0]
    cy = center[1]
    rx = np.empty(n)
    ry = np.empty(n)
    for j in range(n):
        rx[j] = xy[j, 0] - cx
        ry[j] = xy[j, 1] - cy
    hull = _starj(rx, ry, ang)
    m = hull.shape[0]
    if m < 3:
        return INNER_DEGENERATE, hull, empty_i, empty_v, interior
    rel = xy  # (the area test below is relative to the first vertex, as _polygon.area)
    # the degenerate-hull test of convex_hull_sorted (area relative to the first vertex, the
    # span of the points): left to numpy wherever it is anywhere near its threshold
    x0 = rel[hull[0], 0]
    y0 = rel[hull[0], 1]
    a2 = 0.0
    for s in range(m):
        t = (s + 1) % m
        a2 += (rel[hull[s], 0] - x0) * (rel[hull[t], 1] - y0) - (rel[hull[s], 1] - y0) * (rel[hull[t], 0] - x0)
    span = max(rel[:, 0].max() - rel[:, 0].min(), rel[:, 1].max() - rel[:, 1].min())
    if not 0.5 * a2 > 1e-12 * span * span:
        return INNER_DEGENERATE, hull, empty_i, empty_v, interior
    for s in range(m):
        interior[0] += xy[hull[s], 0]
        interior[1] += xy[hull[s], 1]
    interior[0] /= m
    interior[1] /= m
    d_ang = np.arctan2(d[:, 1], d[:, 0])
    # the outer polygon: polar duality about the interior point (intersect_halfplanes)
    h = np.empty(n)
    for j in range(n):
        h[j] = offsets[j] - (d[j, 0] * interior[0] + d[j, 1] * interior[1])
        if not h[j] > 0:
            return NOT_INTERIOR, hull, empty_i, empty_v, interior
    ang_s = np.sort(d_ang)
    gap = ang_s[0] + 2 * np.pi - ang_s[n - 1]
    for j in range(n - 1):
        gap = max(gap, ang_s[j + 1] - ang_s[j])
    if gap >= np.pi:
        return UNBOUNDED, hull, empty_i, empty_v, interior
    qx = np.empty(n)
    qy = np.empty(n)
    for j in range(n):
        qx[j] = d[j, 0] / h[j]
        qy[j] = d[j, 1] / h[j]
    q_ang = np.arctan2(qy, qx)
    idx = _starj(qx, qy, q_ang)
    p = idx.shape[0]
    if p < 3:
        return UNBOUNDED, hull, idx, empty_v, interior
    if p > 3:
        # drop_near_parallel's test (its common case: nothing to merge)
        for s in range(p):
            t = (s + 1) % p
            step = (d_ang[idx[t]] - d_ang[idx[s]]) % (2 * np.pi)
            if step < min_line_angle:
                return NEAR_PARALLEL, hull, idx, empty_v, interior
    verts = _intj(d, h, idx)
    if not np.isfinite(verts).all():
        return NOT_FINITE, hull, idx, empty_v, interior
    size = max(verts[:, 0].max() - verts[:, 0].min(), verts[:, 1].max() - verts[:, 1].min())
    # intersect_halfplanes' loop: drop the line of the shortest edge while it is below min_edge of
    # the size (the edge on line idx[s] runs from vertex s - 1 to vertex s)
    while idx.shape[0] > 3:
        p = idx.shape[0]
        jmin = 0
        emin = np.inf
        for s in range(p):
            r = (s - 1) % p
            edge = d[idx[s], 0] * (verts[s, 1] - verts[r, 1]) - d[idx[s], 1] * (verts[s, 0] - verts[r, 0])
            if edge < emin or s == 0:
                emin = edge
                jmin = s
        if emin > min_edge * size:
            break
        idx = np.concatenate((idx[:jmin], idx[jmin + 1 :]))
        verts = _intj(d, h, idx)
    # _push_outward: a vertex inside either of its lines (rounding) moves out along the bisector
    p = idx.shape[0]
    pushed = False
    for s in range(p):
        t = (s + 1) % p
        a0, a1, b0, b1 = d[idx[s], 0], d[idx[s], 1], d[idx[t], 0], d[idx[t], 1]
        in_a = h[idx[s]] - (a0 * verts[s, 0] + a1 * verts[s, 1])
        in_b = h[idx[t]] - (b0 * verts[s, 0] + b1 * verts[s, 1])
        if in_a > 0 or in_b > 0:
            pushed = True
            ux = a0 + b0
            uy = a1 + b1
            nu = np.sqrt(ux * ux + uy * uy)
            ux = ux / nu
            uy = uy / nu
            tt = max(max(in_a / (a0 * ux + a1 * uy), in_b / (b0 * ux + b1 * uy)), 0.0)
            tt = tt * (1 + 1e-9) + 4e-16 * (1.0 + max(abs(verts[s, 0]), abs(verts[s, 1])))
            verts[s, 0] = verts[s, 0] + tt * ux
            verts[s, 1] = verts[s, 1] + tt * uy
    if pushed:
        # (the convex hull of the pushed vertices, about the interior point, as _push_outward)
        keep = _starj(verts[:, 0].copy(), verts[:, 1].copy(), np.arctan2(verts[:, 1], verts[:, 0]))
        out = np.empty((keep.shape[0], 2))
        for s in range(keep.shape[0]):
            out[s, 0] = verts[keep[s], 0]
            out[s, 1] = verts[keep[s], 1]
        verts = out
    return OK, hull, idx, verts, interior



def _outer_inner(xy, dirs, upper, min_edge, min_line_angle, raise_check):
    """:func:`exact_polygons` with the steps of :func:`outer_and_inner` around it: the points'
    mean (their rows summed in order, over ``n``: numpy's ``mean(axis=0)``) and their angles
    about it (``atan2``, numpy's), and where both polygons are computed, the inner one gathered,
    the outer one moved back from the interior point, and whether no line is within a safe
    margin of :data:`poise._polygon.RAISE_CHECK` (``raise_check``) of the inner polygon's mean
    (then :func:`poise._polygon.raised_bounds` returns ``upper`` itself; its own test, whose
    products BLAS sums, is left to the caller wherever the loops' value is within ``1e-9``).

    Returns
    -------
    (status, hull_idx, inner, outer, wide)
        ``inner``, ``outer`` (normalized) and ``wide`` only where ``status`` is :data:`OK`.
    """
    n = xy.shape[0]
    center = np.empty(2)
    ang = np.empty(n)
    if n >= 1:
        cx = xy[0, 0]
        cy = xy[0, 1]
        for j in range(1, n):
            cx += xy[j, 0]
            cy += xy[j, 1]
        center[0] = cx / n
        center[1] = cy / n
        for j in range(n):
            ang[j] = math.atan2(xy[j, 1] - center[1], xy[j, 0] - center[0])
    st, hull_idx, _, verts, interior = _exactj(xy, center, ang, dirs, upper, min_edge, min_line_angle)
    h = hull_idx.shape[0]
    if st != OK:
        return st, hull_idx, np.zeros((0, 2)), np.zeros((0, 2)), False
    inner = np.empty((h, 2))
    mx = 0.0
    my = 0.0
    for s in range(h):
        inner[s, 0] = xy[hull_idx[s], 0]
        inner[s, 1] = xy[hull_idx[s], 1]
        mx += inner[s, 0]
        my += inner[s, 1]
    mx /= h
    my /= h
    outer = np.empty((verts.shape[0], 2))
    for s in range(verts.shape[0]):
        outer[s, 0] = verts[s, 0] + interior[0]
        outer[s, 1] = verts[s, 1] + interior[1]
    wide = h > 0
    for j in range(upper.shape[0]):
        if not upper[j] - (dirs[j, 0] * mx + dirs[j, 1] * my) > raise_check + 1e-9:
            wide = False
            break
    return st, hull_idx, inner, outer, wide


def outer_and_inner(xy: np.ndarray, dirs: np.ndarray, upper: np.ndarray):
    """``(inner, outer)`` polygons (normalized, ccw) of support points ``xy`` (n, 2) with unit
    directions ``dirs`` (n, 2) and certified bounds ``upper`` (n,): by the kernel in the common
    case, else (or without the kernel) by :func:`poise._polygon.convex_hull_sorted` and
    :func:`poise._polygon.intersect_halfplanes` (whose errors propagate)."""
    kern = lazy(_STATE, kernel)
    if kern is not None and len(xy) >= 3 and _outer_innerj is not None:
        # (the steps below in one compiled call: the same numbers)
        xy = np.ascontiguousarray(xy, dtype=float)
        dirs = np.ascontiguousarray(dirs, dtype=float)
        upper = np.ascontiguousarray(upper, dtype=float)
        st, hull_idx, inner, outer, wide = _outer_innerj(xy, dirs, upper, _polygon.MIN_EDGE, _polygon.MIN_LINE_ANGLE,
                                                         _polygon.RAISE_CHECK)
        if st == OK:
            if wide:
                return inner, outer
            up = _polygon.raised_bounds(inner, dirs, upper)
            if up is upper:
                return inner, outer
            return inner, _polygon.intersect_halfplanes(dirs, up, inner.mean(axis=0))
        if st != INNER_DEGENERATE:
            inner = xy[hull_idx]
            return inner, _polygon.intersect_halfplanes(dirs, _polygon.raised_bounds(inner, dirs, upper),
                                                        inner.mean(axis=0))
    elif kern is not None and len(xy) >= 3:
        xy = np.ascontiguousarray(xy, dtype=float)
        center = xy.mean(axis=0)
        rel = xy - center
        st, hull_idx, _, verts, interior = kern(xy, center, np.arctan2(rel[:, 1], rel[:, 0]),
                                                np.ascontiguousarray(dirs, dtype=float),
                                                np.ascontiguousarray(upper, dtype=float), _polygon.MIN_EDGE,
                                                _polygon.MIN_LINE_ANGLE)
        if st == OK:
            inner = xy[hull_idx]
            up = _polygon.raised_bounds(inner, dirs, upper)
            if up is upper:
                return inner, verts + interior
            return inner, _polygon.intersect_halfplanes(dirs, up, inner.mean(axis=0))
        if st != INNER_DEGENERATE:
            inner = xy[hull_idx]
            return inner, _polygon.intersect_halfplanes(dirs, _polygon.raised_bounds(inner, dirs, upper),
                                                        inner.mean(axis=0))
    inner = _polygon.convex_hull_sorted(xy)
    return inner, _polygon.intersect_halfplanes(dirs, _polygon.raised_bounds(inner, dirs, upper), inner.mean(axis=0))

