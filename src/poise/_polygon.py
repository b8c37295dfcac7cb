"""Small, exact-as-floats tools for convex polygons in the plane (private).

Polygons are ``(n, 2)`` arrays of vertices in counter-clockwise order, without the closing
repeat. An empty polygon is a ``(0, 2)`` array.
"""

from __future__ import annotations

import numpy as np


def roll1(a: np.ndarray, shift: int) -> np.ndarray:
    """``np.roll(a, shift, axis=0)`` for ``shift`` = +1 or -1, without np.roll's general set-up
    (several times faster on the few-dozen-row arrays of a refinement round)."""
    a = np.asarray(a)
    if shift == -1:
        return np.concatenate((a[1:], a[:1]))
    return np.concatenate((a[-1:], a[:-1]))


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull, counter-clockwise, collinear points dropped.

    Degenerate input gives a segment ``(2, 2)`` or a point ``(1, 2)``.
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    idx = convex_hull_indices(pts)
    if idx is not None:
        return pts[idx]
    return _monotone_chain(pts)


def convex_hull_indices(pts: np.ndarray):
    """Indices of the hull's vertices, counter-clockwise (Qhull), or None for degenerate input."""
    if len(pts) < 3:
        return None
    from scipy.spatial import ConvexHull, QhullError

    try:
        hull = ConvexHull(pts)
    except (QhullError, ValueError):
        return None
    span = float(np.ptp(pts, axis=0).max())
    if hull.volume <= 1e-14 * span * span:
        return None
    return hull.vertices


def hull_indices(pts: np.ndarray, eps: float = 1e-12):
    """Indices of the convex hull's vertices, counter-clockwise, collinear points dropped
    (Andrew's monotone chain on a handful of points: no Qhull set-up), or None when the hull has
    no area (fewer than three vertices).

    Parameters
    ----------
    pts : ndarray, shape (k, 2)
    eps : float
        A turn whose cross product is at most ``eps * span^2`` counts as straight.
    """
    pts = np.asarray(pts, dtype=float)
    if len(pts) < 3:
        return None
    span = float(np.ptp(pts, axis=0).max())
    tol = eps * span * span
    order = np.lexsort((pts[:, 1], pts[:, 0])).tolist()
    xy = pts.tolist()

    def turn(o, a, b):
        return (xy[a][0] - xy[o][0]) * (xy[b][1] - xy[o][1]) - (xy[a][1] - xy[o][1]) * (xy[b][0] - xy[o][0])

    chain: list = []
    for seq in (order, order[::-1]):
        part: list = []
        for q in seq:
            while len(part) >= 2 and turn(part[-2], part[-1], q) <= tol:
                part.pop()
            part.append(q)
        chain += part[:-1]
    if len(chain) < 3:
        return None
    return np.array(chain, dtype=int)


def _monotone_chain(pts: np.ndarray) -> np.ndarray:
    """Andrew's monotone chain (exact fallback for degenerate input)."""
    if len(pts) == 0:
        return np.zeros((0, 2))
    pts = np.unique(pts, axis=0)
    if len(pts) <= 2:
        return pts.copy()
    span = float(np.ptp(pts, axis=0).max())
    eps = 1e-12 * span * span

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower: list = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= eps:
            lower.pop()
        lower.append(p)
    upper: list = []
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= eps:
            upper.pop()
        upper.append(p)
    hull = np.array(lower[:-1] + upper[:-1])
    if len(hull) < 2:  # all points equal up to eps
        return pts[:1].copy()
    return hull


def drop_repeats(poly: np.ndarray, eps: float) -> np.ndarray:
    """Drop vertices closer than ``eps`` to their predecessor (corners where several supporting
    lines meet give repeated vertices; a zero-length edge has no direction)."""
    if len(poly) < 2:
        return poly
    # (the Euclidean norms as ``np.linalg.norm(..., axis=1)`` computes them, without its wrappers)
    step = poly - roll1(poly, 1)
    keep = np.sqrt(np.add.reduce(step * step, axis=1)) > eps
    if np.count_nonzero(keep) < min(3, len(poly)):
        return poly
    return poly[keep]


def area(poly: np.ndarray) -> float:
    """Signed area (positive for counter-clockwise) [m^2]."""
    if len(poly) < 3:
        return 0.0
    # relative to the first vertex: far from the origin the plain shoelace sum cancels badly
    x, y = poly[:, 0] - poly[0, 0], poly[:, 1] - poly[0, 1]
    return 0.5 * float(np.dot(x, roll1(y, -1)) - np.dot(y, roll1(x, -1)))


def centroid(poly: np.ndarray) -> np.ndarray:
    """Area centroid (2,) [m] of a simple polygon (n, 2); the vertices' mean when it has no area."""
    if len(poly) < 3:
        return poly.mean(axis=0)
    # relative to the first vertex, like :func:`area`
    o = poly[0]
    x, y = poly[:, 0] - o[0], poly[:, 1] - o[1]
    x1, y1 = roll1(x, -1), roll1(y, -1)
    cross = x * y1 - x1 * y
    a3 = 3.0 * cross.sum()
    if a3 == 0:
        return poly.mean(axis=0)
    return o + np.array([((x + x1) * cross).sum(), ((y + y1) * cross).sum()]) / a3


def halfplanes(poly: np.ndarray):
    """Outward unit normals ``a`` and offsets ``b`` of the edges: inside is ``a @ p <= b``."""
    edges = roll1(poly, -1) - poly
    a = np.column_stack([edges[:, 1], -edges[:, 0]])
    norm = np.linalg.norm(a, axis=1)
    keep = norm > 0
    a = a[keep] / norm[keep, None]
    b = np.einsum("ij,ij->i", a, poly[keep])
    return a, b


def contains(poly: np.ndarray, points: np.ndarray, tol: float = 0.0) -> np.ndarray:
    """Which points lie in a convex polygon (boundary included, widened by ``tol`` [m]).

    Raises :class:`poise.InputError` for points with NaN or inf coordinates.

    Vectorized with a binary search on the fan around the first vertex: ``O(n log m)``.
    """
    pts = np.asarray(points, dtype=float)
    out_shape = pts.shape[:-1]
    pts = pts.reshape(-1, 2)
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():  # NaN compares False everywhere: it would read as "outside", silently
        from .errors import InputError

        j = int(np.flatnonzero(bad)[0])
        raise InputError(f"points must be finite numbers [m]: point {j} is {pts[j].tolist()} "
                         f"({int(bad.sum())} of {len(pts)} have NaN or inf)")
    m = len(poly)
    if m == 0:
        return np.zeros(out_shape, dtype=bool)
    if m < 3:
        # a point or a segment: distance test
        return (segment_distance(poly, pts) <= tol).reshape(out_shape)
    idx = convex_order(poly)  # a rounding-level reflex vertex would turn the fan's wedges
    if len(idx) < m:
        poly, m = poly[idx], len(idx)
    if tol > 0:
        a, b = halfplanes(poly)
        # A widened polygon: exact for the halfplane form; only used with small m in practice.
        return ((pts @ a.T) <= b + tol).all(axis=1).reshape(out_shape)
    o = poly[0]
    v = poly[1:] - o  # fan directions, angles increasing ccw
    q = pts - o
    # cross(v_j, q) >= 0 means q is left of (or on) ray j; the fan is sorted by angle, so a
    # binary search finds the wedge between rays j and j+1 that holds q.
    lo = np.zeros(len(q), dtype=int)
    hi = np.full(len(q), m - 2)
    inside_wedge = (v[0, 0] * q[:, 1] - v[0, 1] * q[:, 0] >= 0) & (v[-1, 0] * q[:, 1] - v[-1, 1] * q[:, 0] <= 0)
    for _ in range(int(np.ceil(np.log2(max(m - 1, 2)))) + 1):
        mid = (lo + hi + 1) // 2
        c = v[mid, 0] * q[:, 1] - v[mid, 1] * q[:, 0]
        left = c >= 0
        lo = np.where(left, mid, lo)
        hi = np.where(left, hi, mid - 1)
    j = np.minimum(lo, m - 3)
    a_ = v[j]
    b_ = v[j + 1]
    e = b_ - a_
    r = q - a_
    cross_edge = e[:, 0] * r[:, 1] - e[:, 1] * r[:, 0]
    return (inside_wedge & (cross_edge >= 0)).reshape(out_shape)


def segment_distance(seg: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Distance from points to a point (shape (1, 2)) or a segment (shape (2, 2))."""
    if len(seg) == 1:
        return np.linalg.norm(pts - seg[0], axis=1)
    a, b = seg[0], seg[1]
    ab = b - a
    t = np.clip(((pts - a) @ ab) / max(float(ab @ ab), 1e-300), 0.0, 1.0)
    return np.linalg.norm(pts - (a + t[:, None] * ab), axis=1)


def _segments_distance(a: np.ndarray, b: np.ndarray, pts: np.ndarray, chunk: int = 512, lo=0.0, hi=1.0) -> np.ndarray:
    """Distance from each point to the nearest of the segments ``a[j] -> b[j]``, vectorized in
    chunks of points (memory ``chunk x len(a)``); ``lo``, ``hi`` (scalars or (m,)) the parameter
    range of each, ``a + t (b - a)`` (``-inf`` / ``inf`` for rays and lines)."""
    ab = b - a
    ab2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    out = np.empty(len(pts))
    if len(a) == 0:
        out[:] = np.inf
        return out
    for s in range(0, len(pts), chunk):
        p = pts[s : s + chunk]
        ap = p[:, None, :] - a[None]
        t = np.clip((ap * ab).sum(axis=-1) / ab2, lo, hi)
        d = ap - t[..., None] * ab
        out[s : s + chunk] = np.sqrt((d * d).sum(axis=-1)).min(axis=1)
    return out


def distance_to_polygon(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Euclidean distance from each point to a convex polygon (0 inside)."""
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    if len(poly) < 3:
        return segment_distance(poly, pts)
    d = _segments_distance(poly, roll1(poly, -1), pts)
    d[contains(poly, pts)] = 0.0
    return d


def hausdorff(inner: np.ndarray, outer: np.ndarray) -> float:
    """Hausdorff distance between two nested convex polygons (``inner ⊆ outer``) [m].

    For nested convex sets it is attained at a vertex of the outer one.
    """
    if len(outer) == 0 or len(inner) == 0:
        return float("nan") if len(outer) or len(inner) else 0.0
    return float(distance_to_polygon(inner, outer).max())


def boundary_distance(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Distance from each point to the boundary of a convex polygon (``>= 0`` everywhere)."""
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    if len(poly) < 2:
        return segment_distance(poly, pts)
    return _segments_distance(poly, roll1(poly, -1), pts)


def intersect_halfplanes(normals: np.ndarray, offsets: np.ndarray, interior: np.ndarray) -> np.ndarray:
    """Vertices (ccw) of the bounded polygon ``{p : normals[j] . p <= offsets[j]}``.

    ``interior`` must be a point strictly inside every half-plane. By polar duality about it, a
    half-plane ``d . p <= h`` is the point ``d / (h - d . interior)``; the non-redundant half-planes
    are the vertices of the convex hull of these points, in the same angular order. O(n log n).
    """
    d = np.asarray(normals, dtype=float)
    h = np.asarray(offsets, dtype=float) - d @ np.asarray(interior, dtype=float)
    if (h <= 0).any():
        raise ValueError("interior point is not strictly inside every half-plane")
    dual = d / h[:, None]
    # bounded iff the dual points surround the origin: no angular gap of pi or more between the
    # normals (an O(n log n) test instead of a Qhull set-up)
    ang = np.sort(np.arctan2(d[:, 1], d[:, 0]))
    if len(ang) < 3 or np.diff(np.append(ang, ang[0] + 2 * np.pi)).max() >= np.pi:
        raise ValueError("half-planes do not bound a polygon")
    # the dual points are in the normals' angular order about the origin, inside their hull
    idx = star_hull_indices(dual, np.zeros(2))
    idx = drop_near_parallel(d, h, np.asarray(idx))
    verts = consecutive_intersections(d[idx], h[idx])
    # An edge far shorter than the polygon has a direction that is all rounding, which would
    # spoil point-in-polygon tests: drop its line (its neighbours then meet just outside it, so the
    # polygon still contains everything the half-planes do). So is an edge of negative length: a
    # line the dual hull kept by rounding (nearly parallel neighbours) though it is redundant, whose
    # intersections with its neighbours would cut the polygon inside the half-planes.
    size = float(np.ptp(verts, axis=0).max()) if len(verts) else 0.0
    while len(idx) > 3:
        # signed length of the edge on line idx[j], from verts[j - 1] to verts[j] (ccw along it)
        step = verts - roll1(verts, 1)
        edge = d[idx, 0] * step[:, 1] - d[idx, 1] * step[:, 0]
        j = int(np.argmin(edge))
        if edge[j] > MIN_EDGE * size:
            break
        idx = np.delete(idx, j)
        verts = consecutive_intersections(d[idx], h[idx])
    verts = _push_outward(d[idx], h[idx], verts)
    return verts + np.asarray(interior, dtype=float)


def _push_outward(d: np.ndarray, h: np.ndarray, verts: np.ndarray) -> np.ndarray:
    """Move each vertex ``verts[j]`` (lines ``j`` and ``j + 1`` meet there) along the bisector of
    the two normals until it is on or outside both lines. Two nearly parallel lines meet at a point
    computed with an error of about the rounding of ``h`` over their angle (1e-16 / 3e-8 rad = 3e-9
    for a straight piece queried a hair either side of its normal), in any direction; a vertex that
    landed inside a line would make the outer polygon cut the region it must contain."""
    d2 = roll1(d, -1)
    h2 = roll1(h, -1)
    inside_a = h - np.einsum("ij,ij->i", d, verts)
    inside_b = h2 - np.einsum("ij,ij->i", d2, verts)
    bad = (inside_a > 0) | (inside_b > 0)
    if not bad.any():
        return verts
    u = d + d2
    u = u / np.linalg.norm(u, axis=1, keepdims=True)
    t = np.maximum(np.maximum(inside_a / np.einsum("ij,ij->i", d, u), inside_b / np.einsum("ij,ij->i", d2, u)), 0.0)
    t = np.where(bad, t * (1 + 1e-9) + 4e-16 * (1.0 + np.abs(verts).max(axis=1)), 0.0)
    verts = verts + t[:, None] * u
    # A pushed vertex can leave a neighbour reflex (next to a short edge): the convex hull of the
    # vertices contains the pushed polygon, so it still contains everything the half-planes do,
    # and it is convex (the outer polygon is documented as convex; edge-line tests rely on it).
    return verts[star_hull_indices(verts, np.zeros(2))]


#: Consecutive lines closer than this in angle [rad] meet at an ill-conditioned point (its error is
#: the lines' rounding divided by the angle): keep only the tighter of the two.
MIN_LINE_ANGLE = 1e-9
#: Outer edges shorter than this, relative to the polygon's size, are merged into a vertex.
MIN_EDGE = 1e-10


def drop_near_parallel(d: np.ndarray, h: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Among consecutive nearly parallel lines keep the tighter one: fewer half-planes bound a
    larger set, so the polygon still contains everything the original half-planes do."""
    if len(idx) <= 3:
        return idx
    ang = np.arctan2(d[idx, 1], d[idx, 0])
    steps = np.mod(np.diff(np.concatenate([ang, ang[:1]])), 2 * np.pi)
    if steps.min() >= MIN_LINE_ANGLE:
        return idx  # the common case: nothing to merge
    # Chains of nearly parallel lines (line j + 1 within MIN_LINE_ANGLE of line j; steps[j] is
    # from j to j + 1) are merged one chain at a time; between chains every line is kept. (A
    # chain starts after a step of at least MIN_LINE_ANGLE, so it is merged as the scan over all
    # lines would merge it.)
    small = np.flatnonzero(steps[:-1] < MIN_LINE_ANGLE)  # j -> j + 1 without the wrap-around
    keep_mask = np.ones(len(idx), dtype=bool)
    hv = h[idx]
    a = 0
    while a < len(small):
        b = a
        while b + 1 < len(small) and small[b + 1] == small[b] + 1:
            b += 1
        first, last = int(small[a]), int(small[b]) + 1  # the chain's lines first..last
        kept = [first]
        for j in range(first + 1, last + 1):
            if np.mod(ang[j] - ang[kept[-1]], 2 * np.pi) < MIN_LINE_ANGLE:
                keep_mask[kept[-1] if hv[j] < hv[kept[-1]] else j] = False
                if hv[j] < hv[kept[-1]]:
                    kept[-1] = j
            else:
                kept.append(j)
        a = b + 1
    keep = np.flatnonzero(keep_mask).tolist()
    if len(keep) > 3 and np.mod(ang[keep[0]] - ang[keep[-1]], 2 * np.pi) < MIN_LINE_ANGLE:
        if h[idx[keep[-1]]] < h[idx[keep[0]]]:
            keep[0] = keep[-1]
        keep.pop()
    return idx[keep] if len(keep) >= 3 else idx


def consecutive_intersections(d: np.ndarray, h: np.ndarray) -> np.ndarray:
    d2 = roll1(d, -1)
    h2 = roll1(h, -1)
    det = d[:, 0] * d2[:, 1] - d[:, 1] * d2[:, 0]
    x = (h * d2[:, 1] - h2 * d[:, 1]) / det
    y = (d[:, 0] * h2 - d2[:, 0] * h) / det
    return np.column_stack([x, y])


# --- margins and Chebyshev centres (used by Region.margin / Region.center) ------------------------


def edge_keep_mask(poly: np.ndarray, box, eps: float) -> np.ndarray:
    """Which edges ``poly[j] -> poly[j + 1]`` are real boundary: False for edges on a side of
    ``box`` (``[[xmin, ymin], [xmax, ymax]]``, an unbounded region's clipping box) and for
    zero-length edges."""
    nxt = roll1(poly, -1)
    keep = np.linalg.norm(nxt - poly, axis=1) > 0
    if box is not None:
        box = np.asarray(box, dtype=float)
        for axis in (0, 1):
            for side in (box[0, axis], box[1, axis]):
                keep &= ~((np.abs(poly[:, axis] - side) <= eps) & (np.abs(nxt[:, axis] - side) <= eps))
    return keep


def convex_order(poly: np.ndarray) -> np.ndarray:
    """Indices of the vertices of a counter-clockwise polygon that is convex up to rounding,
    without the vertices that turn the wrong way (reflex in floating point) or repeat their
    predecessor exactly, shape (m',), increasing.

    Far from the origin a numeric polygon can repeat a vertex a hair apart and a few ulps inside
    its neighbours' line: that edge is picometres long and turns degrees the wrong way, and its
    line cuts the polygon (margins wrong by a fraction of the region's size). Without those
    vertices the polygon is convex, a superset of the given one by the dents' depth (rounding),
    and every edge's line supports it. Turns are computed relative to the vertices' mean, where
    the differences of neighbouring vertices are exact. Nothing is dropped below 3 vertices, nor
    from a polygon whose signed area is not positive (clockwise, or without area).
    """
    m = len(poly)
    idx = np.arange(m)
    if m < 4 or not area(poly) > 0:  # clockwise or without area: not a polygon this applies to
        return idx
    P = poly - poly.mean(axis=0)
    for _ in range(m):
        Q = P[idx]
        e = roll1(Q, -1) - Q  # edge leaving each vertex
        ep = roll1(e, 1)  # edge arriving at it
        turn = ep[:, 0] * e[:, 1] - ep[:, 1] * e[:, 0]
        bad = (turn < 0) | ~ep.any(axis=1)
        if not bad.any():
            break
        drop = bad & ~roll1(bad, 1)  # never two neighbours at once: each removal changes the next turn
        if not drop.any():
            drop = bad & (np.arange(len(bad)) == int(np.argmax(bad)))
        if len(idx) - int(drop.sum()) < 3:
            break
        idx = idx[~drop]
    return idx


def _merge_keep(keep: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """Per-edge flags of the polygon on the vertices ``idx`` (increasing): an edge
    ``idx[i] -> idx[i + 1]`` replaces the original edges between them and is kept if one is."""
    keep = np.asarray(keep, dtype=bool)
    if len(idx) == len(keep):
        return keep
    rolled = np.roll(keep, -int(idx[0]))
    return np.logical_or.reduceat(rolled, idx - idx[0])


def signed_distance(poly: np.ndarray, pts: np.ndarray, *, keep=None, chunk: int = 2048) -> np.ndarray:
    """Signed distance from each point to the boundary of a convex polygon, positive inside [m].

    Inside a convex polygon the distance to the boundary is the smallest distance to an edge's
    line, ``min_j (b_j - a_j . p)``, one matrix product per chunk of points; outside it is the
    distance to the nearest edge segment. ``keep`` (bool, per edge) drops edges that are not
    boundary (an unbounded region's box sides): the set is then the intersection of the kept
    edges' half-planes (it goes on beyond the box), and distances are to the kept edges.
    A point or a segment (fewer than 3 vertices) has no inside: minus the distance to it.
    """
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    m = len(poly)
    if m == 0:
        return np.full(len(pts), -np.inf)
    if m < 3:
        return -segment_distance(poly, pts)
    idx = convex_order(poly)  # rounding-level reflex vertices dropped: every edge's line supports
    if len(idx) < m:
        poly = poly[idx]
        if keep is not None:
            keep = _merge_keep(keep, idx)
    o = poly.mean(axis=0)  # work relative to the polygon: far from the origin a . p - b cancels
    P = poly - o
    Q = pts - o
    nxt = roll1(P, -1)
    edges = nxt - P
    if keep is None:
        keep = np.linalg.norm(edges, axis=1) > 0
    a = np.column_stack([edges[:, 1], -edges[:, 0]])
    norm = np.linalg.norm(a, axis=1)
    real = norm > 0
    a = a[real] / norm[real, None]
    b = np.einsum("ij,ij->i", a, P[real])
    kept = keep[real]
    all_kept = bool(kept.all())
    ak, bk = a[kept], b[kept]
    sa, sb = P[keep], nxt[keep]
    if all_kept and len(P) == len(a):
        return _signed_distance_fast(P, a, b, Q, chunk)
    if not all_kept:  # only the real edges bound (the region goes on beyond its clipping box)
        a, b = ak, bk
    out = np.empty(len(Q))
    for s in range(0, len(Q), chunk):
        q = Q[s : s + chunk]
        if len(a) == 0:
            out[s : s + chunk] = np.inf
            continue
        g = q @ a.T
        g -= b
        viol = g.max(axis=1)
        val = -viol
        outside = viol > 0
        if outside.any():
            val[outside] = -_segments_distance(sa, sb, q[outside]) if len(sa) else -np.inf
        out[s : s + chunk] = val
    return out


def _signed_distance_fast(P, a, b, Q, chunk):
    """Signed distance for a polygon without zero-length edges, two matrix products per chunk.

    Outside, ``dist(p, P) = max_u (u . p - h(u))`` over unit ``u`` (``h`` the support function):
    it is ``max_j (a_j . p - b_j)`` when the projection of ``p`` is inside an edge, and
    ``|p - v|`` when it is a vertex ``v`` -- then the nearest vertex, with ``p - v`` in its normal
    cone. So: the nearest vertex (by ``-2 p . v + |v|^2``), its cone test (and its neighbours',
    against ties between vertices a hair apart), else the largest edge violation.
    """
    from . import _margin_kernel
    from ._jit import lazy
    from ._margin_kernel import BLOCK, blocks, pruned_kernel

    fn = lazy(_margin_kernel._STATE, _margin_kernel.kernel)
    if fn is not None:
        out = np.empty(len(Q))
        P_, a_, b_, Q_ = (np.ascontiguousarray(x) for x in (P, a, b, Q))
        pruned = pruned_kernel()
        # (building the blocks costs about what the plain kernel does on a thousand points: a
        # single query, as Region.nearest asks, is 300 times faster without them; the same values)
        if pruned is not None and len(P) >= 4 * BLOCK and len(Q) >= 1024:
            pruned(P_, a_, b_, *blocks(P_, a_, b_), Q_, out)
        else:
            fn(P_, a_, b_, Q_, out)
        return out
    m = len(P)
    V2 = (P * P).sum(axis=1)
    e_next = roll1(P, -1) - P  # e_j = v_{j+1} - v_j
    e_prev = roll1(e_next, 1)  # v_j - v_{j-1}
    out = np.empty(len(Q))
    for s in range(0, len(Q), chunk):
        q = Q[s : s + chunk]
        g = q @ a.T
        g -= b
        viol = g.max(axis=1)
        val = -viol
        outside = np.flatnonzero(viol > 0)
        if len(outside):
            qo = q[outside]
            dv = qo @ (-2.0 * P.T)
            dv += V2
            j0 = dv.argmin(axis=1)
            best = viol[outside].copy()
            found = np.zeros(len(outside), dtype=bool)
            for shift in (0, -1, 1):
                j = (j0 + shift) % m
                r = qo - P[j]
                cone = ((r * e_prev[j]).sum(axis=1) >= 0) & ((r * e_next[j]).sum(axis=1) <= 0) & ~found
                d = np.sqrt((r * r).sum(axis=1))
                best = np.where(cone, d, best)
                found |= cone
            val[outside] = -best
        out[s : s + chunk] = val
    return out


def nearest_on_polyline(points: np.ndarray, p: np.ndarray):
    """The point of the polyline ``points[0] -> points[1] -> ...`` nearest to ``p``.

    Returns ``(q (2,), segment index, t in [0, 1], distance)``.
    """
    a = points[:-1] if len(points) > 1 else points
    b = points[1:] if len(points) > 1 else points
    ab = b - a
    ab2 = (ab * ab).sum(axis=1)
    t = np.where(ab2 > 0, ((p - a) * ab).sum(axis=1) / np.maximum(ab2, 1e-300), 0.0)
    t = np.clip(t, 0.0, 1.0)
    q = a + t[:, None] * ab
    d = np.linalg.norm(q - p, axis=1)
    j = int(np.argmin(d))
    return q[j], j, float(t[j]), float(d[j])


def chebyshev_center(poly: np.ndarray, *, keep=None, box=None):
    """Largest disc inside a convex polygon: a linear program (HiGHS).

    ``max r`` subject to ``a_j . p + r <= b_j`` over the edges' unit outward normals ``a_j``
    (only the edges in ``keep``; the centre is then confined to ``box``, the clipping box of an
    unbounded region), solved relative to the polygon's mean for conditioning.

    Returns
    -------
    (xy (2,), r, r_upper, status)
        The centre [m]; ``r`` its own distance to the kept edges' lines (evaluated, not the
        LP's value, so it is the margin the centre really has); ``r_upper`` a rigorous upper bound
        of the largest radius from the dual multipliers (weak duality: for ``y >= 0``,
        ``sum y = 1``, every feasible ``(p, r)`` has ``r <= y . b - (a^T y) . p``, and ``|p|`` is
        at most the polygon's extent). ``status`` is ``"ok"``, ``"unbounded"`` (no largest disc)
        or ``"infeasible"``.
    """
    from scipy.optimize import linprog

    poly = np.asarray(poly, dtype=float)
    o = poly.mean(axis=0)
    P = poly - o
    nxt = roll1(P, -1)
    edges = nxt - P
    n = np.column_stack([edges[:, 1], -edges[:, 0]])
    norm = np.linalg.norm(n, axis=1)
    sel = norm > 0 if keep is None else (norm > 0) & np.asarray(keep, dtype=bool)
    a = n[sel] / norm[sel, None]
    h = np.einsum("ij,ij->i", a, P[sel])
    if box is None:
        var_bounds = [(None, None), (None, None), (0, None)]
        extent = float(np.linalg.norm(P, axis=1).max())
    else:
        lo, hi = np.asarray(box, dtype=float) - o
        var_bounds = [(lo[0], hi[0]), (lo[1], hi[1]), (0, None)]
        extent = float(np.linalg.norm(np.array([lo, hi, [lo[0], hi[1]], [hi[0], lo[1]]]), axis=1).max())
    if len(a) == 0:
        return np.full(2, np.nan), np.inf, np.inf, "unbounded"
    A = np.column_stack([a, np.ones(len(a))])
    res = linprog([0.0, 0.0, -1.0], A_ub=A, b_ub=h, bounds=var_bounds, method="highs")
    if res.status == 3:
        return np.full(2, np.nan), np.inf, np.inf, "unbounded"
    if res.status != 0:
        return np.full(2, np.nan), -np.inf, -np.inf, "infeasible"
    xy = np.asarray(res.x[:2], dtype=float)
    r = float(np.min(h - a @ xy))
    y = np.maximum(-np.asarray(res.ineqlin.marginals, dtype=float), 0.0)
    if y.sum() > 0 and box is None:
        y = y / y.sum()
        e = a.T @ y
        upper = float(y @ h) + float(np.linalg.norm(e)) * extent
    else:  # a box-limited centre: the dual also involves the box, bound by the LP's value
        upper = float(-res.fun)
    return xy + o, r, max(upper, r), "ok"

def star_hull_indices(pts: np.ndarray, center: np.ndarray) -> np.ndarray:
    """Indices of the convex hull's vertices (ccw) of points given in counter-clockwise angular
    order about ``center``, a point strictly inside their hull.

    A Graham scan from the lowest point, in the given order: O(n), and no tolerance, so unlike
    Qhull it never merges nearly collinear points of a boundary sampled finely (Qhull's merging
    drops tight support lines of a region far smaller than its coordinates, which makes the outer
    polygon looser than its certificates). Only exact cross-product signs are used.
    """
    pts = np.asarray(pts, dtype=float) - np.asarray(center, dtype=float)
    n = len(pts)
    if n < 3:
        return np.arange(n)
    ang = np.arctan2(pts[:, 1], pts[:, 0])
    order = np.argsort(ang, kind="stable")
    start = int(np.argmin(pts[order, 1]))
    order = np.roll(order, -start)
    from . import _hull_kernel
    from ._jit import lazy

    scan = lazy(_hull_kernel._STATE, _hull_kernel.kernel)
    if scan is not None:
        return scan(np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1]), order.astype(np.int64)).astype(int)
    stack: list[int] = []
    px, py = pts[:, 0].tolist(), pts[:, 1].tolist()
    for j in order.tolist() + [int(order[0])]:
        while len(stack) >= 2:
            a, b = stack[-2], stack[-1]
            cr = (px[b] - px[a]) * (py[j] - py[a]) - (py[b] - py[a]) * (px[j] - px[a])
            if cr > 0:
                break
            stack.pop()
        stack.append(j)
    stack.pop()  # the closing repeat of the start
    return np.asarray(stack, dtype=int)


def convex_hull_sorted(points: np.ndarray) -> np.ndarray:
    """:func:`convex_hull` without Qhull's merging of nearly collinear points (see
    :func:`star_hull_indices`); degenerate input as in :func:`convex_hull`."""
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) < 3:
        return convex_hull(pts)
    # the mean is strictly inside a hull of positive area; a hull of (nearly) zero area is
    # degenerate input, handled as Qhull's threshold in convex_hull_indices decides
    hull = pts[star_hull_indices(pts, pts.mean(axis=0))]
    span = float(np.ptp(pts, axis=0).max())
    if len(hull) < 3 or area(hull) <= 1e-14 * span * span:
        return convex_hull(pts)
    return hull


#: The largest cut of a support point by a certified line that :func:`raised_bounds` takes for
#: rounding (normalized: the stance has size 1; Clarabel's lines are about 1e-10 loose).
RAISE_MAX = 1e-8
#: :func:`raised_bounds` looks for cut points only where the inner polygon's mean is within this of a
#: line (normalized): a thin region, where a cut by rounding matters.
RAISE_CHECK = 1e-6


def hull_support(hull: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """``max_v d . v`` over the vertices ``v`` of a convex polygon ``hull`` (h, 2), ccw, for each
    unit direction ``d`` of ``dirs`` (n, 2): shape (n,). O((n + h) log h).

    Vertex ``i`` is extreme for the directions between the outward normals of its two edges; the
    normals' angles increase around a ccw polygon, so one sorted search finds it, and its two
    neighbours are compared as well (rounding in the angles of nearly parallel edges)."""
    hull = np.asarray(hull, dtype=float).reshape(-1, 2)
    dirs = np.asarray(dirs, dtype=float).reshape(-1, 2)
    h = len(hull)
    if h < 4:
        return (dirs @ hull.T).max(axis=1)
    e = roll1(hull, -1) - hull
    ang = np.arctan2(-e[:, 0], e[:, 1])  # outward normal (e_y, -e_x) of edge i -> i + 1
    rel = np.maximum.accumulate(np.mod(ang - ang[0], 2 * np.pi))
    t = np.mod(np.arctan2(dirs[:, 1], dirs[:, 0]) - ang[0], 2 * np.pi)
    j = np.searchsorted(rel, t)  # (edges j - 1 and j meet at vertex j)
    cand = np.mod(j[:, None] + np.arange(-1, 2)[None, :], h)
    return np.einsum("nci,ni->nc", hull[cand], dirs).max(axis=1)


def raised_bounds(hull: np.ndarray, dirs: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """Certified bounds ``upper`` (n,) of the lines ``dirs`` (n, 2), each raised to the support of
    the inner polygon ``hull`` (its vertices are certified CoMs, so the region reaches them): rounding
    in a dual bound can leave a line 1e-10 inside a point far away in angle, on a region that thin,
    where the support points' own raise looks only at neighbours
    (:meth:`poise._support._Support._raise`). ``upper`` itself where no line is below.

    Only where the inner polygon's mean is within :data:`RAISE_CHECK` of a line (a thin region), and
    only a rounding-sized cut (at most :data:`RAISE_MAX`, normalized) is raised: a larger one is a
    wrong point or a wrong bound, which the caller must see (:func:`intersect_halfplanes` then raises
    for an interior point outside a line)."""
    # (the mean as a product: numpy's mean over the long axis of an (h, 2) array costs 30x more)
    if not len(hull) or (upper - dirs @ (np.ones(len(hull)) @ hull / len(hull))).min() > RAISE_CHECK:
        return upper  # (a region this wide: a far cut of 1e-10 moves no line past its mean)
    best = hull_support(hull, dirs)
    if (best <= upper).all():
        return upper
    return np.where(best - upper <= RAISE_MAX, np.maximum(upper, best), upper)
