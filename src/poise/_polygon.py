"""Small, exact-as-floats tools for convex polygons in the plane (private).

Polygons are ``(n, 2)`` arrays of vertices in counter-clockwise order, without the closing
repeat. An empty polygon is a ``(0, 2)`` array.
"""

from __future__ import annotations

import numpy as np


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
    keep = np.linalg.norm(poly - np.roll(poly, 1, axis=0), axis=1) > eps
    if keep.sum() < min(3, len(poly)):
        return poly
    return poly[keep]


def area(poly: np.ndarray) -> float:
    """Signed area (positive for counter-clockwise) [m^2]."""
    if len(poly) < 3:
        return 0.0
    # relative to the first vertex: far from the origin the plain shoelace sum cancels badly
    x, y = poly[:, 0] - poly[0, 0], poly[:, 1] - poly[0, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def halfplanes(poly: np.ndarray):
    """Outward unit normals ``a`` and offsets ``b`` of the edges: inside is ``a @ p <= b``."""
    edges = np.roll(poly, -1, axis=0) - poly
    a = np.column_stack([edges[:, 1], -edges[:, 0]])
    norm = np.linalg.norm(a, axis=1)
    keep = norm > 0
    a = a[keep] / norm[keep, None]
    b = np.einsum("ij,ij->i", a, poly[keep])
    return a, b


def contains(poly: np.ndarray, points: np.ndarray, tol: float = 0.0) -> np.ndarray:
    """Which points lie in a convex polygon (boundary included, widened by ``tol`` [m]).

    Vectorized with a binary search on the fan around the first vertex: ``O(n log m)``.
    """
    pts = np.asarray(points, dtype=float)
    out_shape = pts.shape[:-1]
    pts = pts.reshape(-1, 2)
    m = len(poly)
    if m == 0:
        return np.zeros(out_shape, dtype=bool)
    if m < 3:
        # a point or a segment: distance test
        return (segment_distance(poly, pts) <= tol).reshape(out_shape)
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


def _segments_distance(a: np.ndarray, b: np.ndarray, pts: np.ndarray, chunk: int = 512) -> np.ndarray:
    """Distance from each point to the nearest of the segments ``a[j] -> b[j]``, vectorized in
    chunks of points (memory ``chunk x len(a)``)."""
    ab = b - a
    ab2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    out = np.empty(len(pts))
    for s in range(0, len(pts), chunk):
        p = pts[s : s + chunk]
        ap = p[:, None, :] - a[None]
        t = np.clip((ap * ab).sum(axis=-1) / ab2, 0.0, 1.0)
        d = ap - t[..., None] * ab
        out[s : s + chunk] = np.sqrt((d * d).sum(axis=-1)).min(axis=1)
    return out


def distance_to_polygon(poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Euclidean distance from each point to a convex polygon (0 inside)."""
    pts = np.asarray(pts, dtype=float).reshape(-1, 2)
    if len(poly) < 3:
        return segment_distance(poly, pts)
    d = _segments_distance(poly, np.roll(poly, -1, axis=0), pts)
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
    return _segments_distance(poly, np.roll(poly, -1, axis=0), pts)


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
    if convex_hull_indices(dual) is None:
        raise ValueError("half-planes do not bound a polygon")
    # the dual points are in the normals' angular order about the origin, inside their hull
    idx = star_hull_indices(dual, np.zeros(2))
    idx = drop_near_parallel(d, h, np.asarray(idx))
    verts = consecutive_intersections(d[idx], h[idx])
    # An edge far shorter than the polygon has a direction that is all rounding, which would
    # spoil point-in-polygon tests: drop its line (its neighbours then meet just outside it, so the
    # polygon still contains everything the half-planes do).
    size = float(np.ptp(verts, axis=0).max()) if len(verts) else 0.0
    while len(idx) > 3:
        edge = np.linalg.norm(verts - np.roll(verts, 1, axis=0), axis=1)  # edge on line idx[j]
        j = int(np.argmin(edge))
        if edge[j] > MIN_EDGE * size:
            break
        idx = np.delete(idx, j)
        verts = consecutive_intersections(d[idx], h[idx])
    return verts + np.asarray(interior, dtype=float)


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
    keep = [0]
    for j in range(1, len(idx)):
        step = np.mod(ang[j] - ang[keep[-1]], 2 * np.pi)
        if step < MIN_LINE_ANGLE:
            if h[idx[j]] < h[idx[keep[-1]]]:
                keep[-1] = j
        else:
            keep.append(j)
    if len(keep) > 3 and np.mod(ang[keep[0]] - ang[keep[-1]], 2 * np.pi) < MIN_LINE_ANGLE:
        if h[idx[keep[-1]]] < h[idx[keep[0]]]:
            keep[0] = keep[-1]
        keep.pop()
    return idx[keep] if len(keep) >= 3 else idx


def consecutive_intersections(d: np.ndarray, h: np.ndarray) -> np.ndarray:
    d2 = np.roll(d, -1, axis=0)
    h2 = np.roll(h, -1)
    det = d[:, 0] * d2[:, 1] - d[:, 1] * d2[:, 0]
    x = (h * d2[:, 1] - h2 * d[:, 1]) / det
    y = (d[:, 0] * h2 - d2[:, 0] * h) / det
    return np.column_stack([x, y])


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
    if convex_hull_indices(pts) is None:
        return convex_hull(pts)
    return pts[star_hull_indices(pts, pts.mean(axis=0))]
