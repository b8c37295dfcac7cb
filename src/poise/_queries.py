"""Queries on a region (issue 12): margins, the nearest boundary point and its onset motion, the
deepest CoM (private: the public API is :class:`poise.Region`'s methods).

Conventions (see ``docs/conventions.md``, "Margins and the deepest CoM"):

* The margin is the signed distance ``d(p, S) = dist(p, complement of S) - dist(p, S)``, positive
  inside, of the inner polygon (the analytic boundary sampled to ``tol``; a certified lower bound
  for numeric regions).
* The onset motion of a boundary point follows from its contacts' motions (Sec. 4.3): no loaded
  contact slides -> ``"lift"`` (tip-over about the rolling contacts); some roll while others slide
  -> ``"roll"``; all loaded contacts slide -> ``"slide"``. For tripods that is two-contact ->
  lift, SSI -> roll, SSS -> slide.
"""

from __future__ import annotations

import numpy as np

from . import _polygon
from .errors import InputError
from .region import MOTIONS, Center, Nearest


def _points(points) -> tuple[np.ndarray, tuple]:
    try:
        pts = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"points must be numbers with shape (..., 2), got {points!r}") from None
    if pts.shape[-1:] != (2,):
        raise InputError(f"points must have shape (..., 2), got {pts.shape}")
    flat = pts.reshape(-1, 2)
    bad = ~np.isfinite(flat).all(axis=1)
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise InputError(f"points must be finite numbers [m]: point {j} is {flat[j].tolist()} "
                         f"({int(bad.sum())} of {len(flat)} have NaN or inf)")
    return flat, pts.shape[:-1]


def _eps(region) -> float:
    return 1e-9 * float(region.contacts.scale)


def _keep(region, poly: np.ndarray):
    """Edges that are real boundary (an unbounded region's box sides are not)."""
    if region.status != "unbounded" or region.box is None or len(poly) < 3:
        return None
    return _polygon.edge_keep_mask(poly, region.box, _eps(region))


#: An edge shorter than this times the polygon's largest coordinate has a normal whose direction
#: the vertices' rounding (2.2e-16 of that coordinate each) sets to worse than 1e-9 rad.
SHORT_EDGE = 1e-6


def _short_edges(poly: np.ndarray) -> bool:
    """Whether some edge of ``poly`` is nonzero but too short for its line's normal to be trusted."""
    length = np.linalg.norm(_polygon.roll1(poly, -1) - poly, axis=1)
    return bool(((length > 0) & (length < SHORT_EDGE * float(np.abs(poly).max()))).any())


#: Points with a coordinate beyond this [m] are measured in scaled coordinates (:func:`_signed`): the
#: squares of the plain route overflow from about 1.3e154 on (``margin`` was ``-inf`` there).
HUGE_POINT = 1e150


def _signed(region, poly: np.ndarray, pts: np.ndarray) -> np.ndarray:
    if region.status == "empty" or len(poly) == 0:
        return np.full(len(pts), -np.inf)
    huge = np.abs(pts).max(axis=1) > HUGE_POINT if len(pts) else np.zeros(0, dtype=bool)
    if huge.any() and region.status != "unbounded":
        # a bounded (or degenerate) polygon is far inside the double range: such a point is outside
        # it, at the distance to its nearest edge, measured about the polygon with both scaled by
        # the point's size (distances scale with it)
        out = np.empty(len(pts))
        rest = ~huge
        if rest.any():
            out[rest] = _signed(region, poly, pts[rest])
        ref = poly.mean(axis=0)
        for j in np.flatnonzero(huge):
            t = float(np.abs(pts[j] - ref).max())
            sp = (poly - ref) / t
            d = _polygon._segments_distance(sp, _polygon.roll1(sp, -1), ((pts[j] - ref) / t)[None])
            out[j] = -float(d[0]) * t
        return out
    if len(poly) < 3:
        return -_polygon.segment_distance(poly, pts)
    if region.status == "degenerate":  # zero area: no inside
        return -_polygon.boundary_distance(poly, pts)
    keep = _keep(region, poly)
    out = _polygon.signed_distance(poly, pts, keep=keep)
    if keep is not None and keep.any():
        outside = out < 0  # beyond the kept edges' half-planes: the distance to the real boundary,
        if outside.any():  # whose end edges go on as rays beyond the clipping box
            out[outside] = -_edges_distance(poly, keep, pts[outside])
    if keep is None and _short_edges(poly):  # (with box sides dropped, outside is by segments already)
        # The fast route measures through the edges' lines (inside) and the largest line violation
        # (outside): a rounding-level edge (a vertex repeated a hair apart, far from the origin) has
        # a normal off by up to a few degrees, and its line then decides wrongly (0.34 % of the
        # region's size seen). Distances to the edge segments need no normals: the same value
        # where the polygon is well conditioned, the exact one where it is not.
        d = _polygon._segments_distance(poly, _polygon.roll1(poly, -1), pts)
        out = np.where(out > 0, d, -d)
    return out


def _edge_params(poly: np.ndarray, keep):
    """The kept edges ``a -> b`` and their parameter ranges: ``[0, 1]``, opened to a ray at an end
    where the neighbouring edge is a side of the clipping box (not kept)."""
    nxt = _polygon.roll1(poly, -1)
    if keep is None:
        return poly, nxt, np.zeros(len(poly)), np.ones(len(poly))
    idx = np.flatnonzero(keep)
    lo = np.where(keep[(idx - 1) % len(poly)], 0.0, -np.inf)
    hi = np.where(keep[(idx + 1) % len(poly)], 1.0, np.inf)
    return poly[idx], nxt[idx], lo, hi


def _edges_distance(poly: np.ndarray, keep, pts: np.ndarray) -> np.ndarray:
    """Distance from each point to the kept edges (rays at the box ends), shape (n,)."""
    a, b, lo, hi = _edge_params(poly, keep)
    return _polygon._segments_distance(a, b, pts, lo=lo, hi=hi)


def margin(region, points) -> np.ndarray:
    pts, shape = _points(points)
    return _signed(region, region.inner, pts).reshape(shape)


def margin_bounds(region, points):
    pts, shape = _points(points)
    lower = _signed(region, region.inner, pts).reshape(shape)
    upper = _signed(region, region.outer, pts).reshape(shape)
    return lower, np.maximum(upper, lower)  # equal sets up to rounding: keep the order


def onset_of(motion: dict) -> str:
    """``"lift"``, ``"roll"`` or ``"slide"`` from a ``{"lift", "roll", "slide"}`` motion dict."""
    lift, roll, slide = (list(motion.get(key, [])) for key in MOTIONS)
    if not slide:
        return "lift"
    if roll:
        return "roll"
    return "slide"


def _outward(region, a: np.ndarray, b: np.ndarray, q: np.ndarray, p: np.ndarray, inside: bool) -> np.ndarray:
    """Outward unit normal at ``q`` on the edge ``a -> b`` of a counter-clockwise boundary."""
    e = b - a
    n = np.array([e[1], -e[0]])
    norm = float(np.hypot(*n))
    if norm > 0:
        return n / norm
    d = (p - q) if not inside else (q - p)
    dn = float(np.hypot(*d))
    return d / dn if dn > 0 else np.array([np.nan, np.nan])


#: How :meth:`poise.Region.nearest` finds the typed piece (docs/conventions.md, "Nearest on
#: numeric regions: the local trace").
TRACES = ("local", "full", "none")
#: Grid of outward-normal angles on which the local trace's window is found.
_WINDOW_GRID = 2048


def nearest(region, point, trace: str = "local") -> Nearest:
    try:
        p = np.asarray(point, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"point must be two numbers (x, y) [m], got {point!r}") from None
    if p.shape != (2,) or not np.isfinite(p).all():
        raise InputError(f"point must be two finite numbers (x, y) [m], got {point!r}")
    if not isinstance(trace, str) or trace not in TRACES:
        raise InputError(f"trace must be one of {TRACES} ('local': trace only the boundary stretch the "
                         f"answer can lie on; 'full': all typed pieces, cached; 'none': the support points' "
                         f"labels), got {trace!r}")
    if region.status == "empty" or len(region.inner) == 0:
        raise InputError("the region is empty: it has no boundary, so no nearest point (Region.margin is -inf)")
    m = float(margin(region, p))
    inside = m > 0
    if trace == "none":
        return _nearest_from_vertices(region, p, m, inside)
    untraced = region.__dict__.get("_pieces", ()) is None  # a numeric region whose pieces are not traced yet
    if trace == "local" and untraced:
        got = _windows(region, p)
        if got is not None:
            windows, gap = got
            local = _local_pieces(region, p, windows or [(0.0, 2 * np.pi)], inside)
            got = _on_pieces(region, p, m, inside, len(local), lambda j: local[j].points,
                             lambda j: local[j].motion, lambda j: local[j].type, None, gap) if local else None
            if got is not None:
                return got
            # (no piece found, or the pieces leave the nearest stretch uncovered: the full trace
            # answers, as before)
    pieces = region.pieces
    if len(pieces):
        got = _on_pieces(region, p, m, inside, len(pieces), pieces.points_of, pieces.motion_of,
                         lambda j: pieces.types[j], True, None)
        if got is not None:
            return got
    return _nearest_from_vertices(region, p, m, inside)


def _local_pieces(region, p, windows, inside) -> tuple:
    """The typed pieces (fragments) that can hold the boundary point nearest to ``p``: traced in
    ``windows`` with the query's pruning. A nearest point at a corner of the region (a range of
    normals at one point: a query outside, beyond it) leaves no piece there (the corner's normals
    can span most of the circle: 2.9 rad seen); then every normal is traced with the distance test
    only, which keeps the stretches of the pieces that meet at the corner next to it (either
    one's type is the answer's) and prunes the rest."""
    from .pieces import trace_window

    got = trace_window(region, windows, point=p, _inside=inside).pieces
    if not got:
        got = trace_window(region, [(0.0, 2 * np.pi)], point=p, _inside=inside, _floor=False).pieces
    return got


def _on_pieces(region, p, m, inside, n, points_of, motion_of, type_of, index, gap):
    """The nearest point on ``n`` pieces (their points ``points_of(j)``), or None when the pieces
    leave the nearest stretch of the boundary uncovered. ``index``: report the piece's index;
    ``gap``: a bound on the polygons' Hausdorff distance (None: :attr:`Region.hausdorff`)."""
    best = None
    keep_box = region.status == "unbounded" and region.box is not None
    for j in range(n):
        pts = points_of(j)
        if keep_box:
            pts = _drop_box_points(pts, region.box, _eps(region))
            if len(pts) == 0:
                continue
        q, seg, _t, d = _polygon.nearest_on_polyline(pts, p)
        if best is None or d < best[3]:
            best = (q, j, seg, d, pts)
    # the pieces lie within the polygons' Hausdorff distance of the inner boundary; a nearest
    # piece point farther than that beyond |margin| means the pieces leave the nearest stretch
    # of the boundary uncovered (a traced boundary can have a gap): then the polygon answers
    if gap is None:
        gap = region.hausdorff
    slack = (gap if np.isfinite(gap) else 0.0) + 1e-9 * float(region.contacts.scale)
    if best is None or (np.isfinite(m) and best[3] > abs(m) + slack):
        return None
    q, j, seg, _d, pts = best
    a, b = (pts[seg], pts[seg + 1]) if len(pts) > 1 else (pts[0], pts[0])
    motion = motion_of(j)
    normal = _outward(region, a, b, q, p, inside)
    dist = float(np.hypot(*(p - q)))
    if not inside and dist > _eps(region):
        # outside, the direction to the query is in the boundary's normal cone at the nearest
        # point (the region is convex): the chord's normal where the point is inside a chord, and
        # at a sample point (a piece's end, a corner, a junction, or a vertex of the polyline)
        # the one between the two chords' normals that is exact, as on the inner polygon's corners
        normal = (p - q) / dist
    return Nearest(q, m, normal, onset_of(motion), motion, type_of(j), j if index else None)


_GRID: list = []


def _grid():
    """The window grid's angles and their cosines and sines (computed once)."""
    if not _GRID:
        th = 2 * np.pi / _WINDOW_GRID * np.arange(_WINDOW_GRID)
        _GRID.extend((th, np.cos(th), np.sin(th)))
    return _GRID[0], _GRID[1], _GRID[2]


def _support_on_grid(poly: np.ndarray, th: np.ndarray, argmax: bool = False, cs=None):
    """``max over the vertices v of d(theta) . v`` for each angle of ``th`` (n,) [rad], of a convex
    counter-clockwise polygon (n_v, 2), in O(n + n_v log n_v): the maximizer at ``theta`` starts
    the first edge whose outward normal's angle is at least ``theta``; the two edges either side
    of it are checked too (rounding-level reflex vertices). ``argmax``: also the maximizing
    vertices (n, 2); ``cs``: ``(cos(th), sin(th))`` if at hand."""
    nxt = _polygon.roll1(poly, -1)
    e = nxt - poly
    ok = (e != 0).any(axis=1)
    if ok.sum() < 3:
        vals = np.column_stack([np.cos(th), np.sin(th)]) @ poly.T
        best = vals.max(axis=1)
        return (best, poly[np.argmax(vals, axis=1)]) if argmax else best
    a, b = poly[ok], nxt[ok]
    e = e[ok]
    phi = np.mod(np.arctan2(-e[:, 0], e[:, 1]), 2 * np.pi)
    order = np.argsort(phi, kind="stable")
    idx = np.searchsorted(phi[order], np.mod(th, 2 * np.pi))
    c, s = (np.cos(th), np.sin(th)) if cs is None else cs
    out = np.full(len(th), -np.inf)
    arg = np.zeros((len(th), 2)) if argmax else None
    m = len(order)
    ax, ay, bx, by = a[:, 0], a[:, 1], b[:, 0], b[:, 1]
    for shift in (-2, -1, 0, 1, 2):
        j = order[(idx + shift) % m]
        for vx, vy in ((ax, ay), (bx, by)):
            val = c * vx[j] + s * vy[j]
            if argmax:
                up = val > out
                arg[up, 0], arg[up, 1] = vx[j][up], vy[j][up]
            np.maximum(out, val, out=out)
    return (out, arg) if argmax else out


def _support_gap(th, h_out, h_in, v_in, cells) -> float:
    """An upper bound on ``max over theta of h_out - h_in`` over the grid cells ``cells`` (indices)
    from the support functions of nested convex sets on a uniform grid ``th`` and the inner
    maximizers ``v_in``: on a cell ``[t_j, t_j+1]`` the outer set lies in the wedge of its
    supporting lines at both ends (apex ``o_j``) and the inner one holds ``a = v_in(t_j)`` and
    ``b = v_in(t_j+1)``, so ``h_out - h_in <= min(d . (o_j - a), d . (o_j - b))``, maximized
    exactly over the cell (at its ends, where the two are equal, or at either one's maximum).
    Over every cell it bounds the sets' Hausdorff distance."""
    n = len(th)
    dt = float(th[1] - th[0])
    j, j1 = cells, (cells + 1) % n
    t0 = th[j]
    c, s, c1, s1 = np.cos(t0), np.sin(t0), np.cos(t0 + dt), np.sin(t0 + dt)
    h0, h1 = h_out[j], h_out[j1]
    det = c * s1 - s * c1  # sin(delta)
    o = np.column_stack([(h0 * s1 - h1 * s) / det, (c * h1 - c1 * h0) / det])
    u, w = o - v_in[j], o - v_in[j1]
    e = u - w
    cross = np.arctan2(e[:, 1], e[:, 0]) + 0.5 * np.pi
    cand = np.column_stack([cross, cross + np.pi, np.arctan2(u[:, 1], u[:, 0]), np.arctan2(w[:, 1], w[:, 0])])
    off = np.mod(cand - t0[:, None], 2 * np.pi)
    cand = np.where(off <= dt, t0[:, None] + off, t0[:, None])  # outside the cell: its start instead
    cand = np.column_stack([t0, t0 + dt, cand])
    dc, ds = np.cos(cand), np.sin(cand)
    val = np.minimum(dc * u[:, :1] + ds * u[:, 1:], dc * w[:, :1] + ds * w[:, 1:])
    return float(val.max())


def _cell_floor(th, u, w) -> np.ndarray:
    """Per grid cell ``[t_j, t_j + delta]``: ``min over theta of max(d . u_j, d . w_j)`` exactly (at
    the ends, where the two are equal, or at either one's minimum), shape (n,)."""
    dt = float(th[1] - th[0])
    e = u - w
    cross = np.arctan2(e[:, 1], e[:, 0]) + 0.5 * np.pi
    cand = np.column_stack([cross, cross + np.pi, np.arctan2(u[:, 1], u[:, 0]) + np.pi,
                            np.arctan2(w[:, 1], w[:, 0]) + np.pi])
    off = np.mod(cand - th[:, None], 2 * np.pi)
    cand = np.where(off <= dt, th[:, None] + off, th[:, None])  # outside the cell: its start instead
    cand = np.column_stack([th, th + dt, cand])
    dc, ds = np.cos(cand), np.sin(cand)
    return np.maximum(dc * u[:, :1] + ds * u[:, 1:], dc * w[:, :1] + ds * w[:, 1:]).min(axis=1)


def _windows(region, p: np.ndarray):
    """The angle windows ``[(t0, t1), ...]`` [rad] of the outward normals at which the boundary
    point nearest to ``p`` can lie and the largest gap between the polygons' support functions
    over them (it bounds how far the true distance is from ``|margin|``), or ``(None, gap)`` when
    the windows cover every direction (None when the region is not a bounded polygon pair).

    With ``g(theta) = h(theta) - d(theta) . p`` (``h`` the support function, ``d`` the unit
    normal), the nearest boundary point is the support point at the normals that minimize ``g``,
    inside (``min g`` is the distance) and outside (``-min g`` is it) alike. The inner and outer
    polygons bound ``h`` (``inner`` lies in the region, the region in ``outer``), so every
    minimizer has ``g_inner(theta) <= min g_outer``. On a grid of normals, ``min g`` is at most
    the least ``g_outer`` at a grid angle, and on each cell between two grid angles ``g`` is at
    least the larger of ``d . (a - p)`` and ``d . (b - p)`` (``a``, ``b`` the inner polygon's
    support vertices at the cell's ends, points of the region), minimized exactly over the cell
    (:func:`_cell_floor`); the windows are the runs of cells where that floor does not exceed the
    bound.
    """
    inner, outer = np.asarray(region.inner, dtype=float), np.asarray(region.outer, dtype=float)
    if region.status != "bounded" or len(inner) < 3 or len(outer) < 3:
        return None
    n = _WINDOW_GRID
    delta = 2 * np.pi / n
    th, cos, sin = _grid()
    dp = cos * p[0] + sin * p[1]
    h_in, v_in = _support_on_grid(inner, th, argmax=True, cs=(cos, sin))
    h_out = _support_on_grid(outer, th, cs=(cos, sin))
    # (the rounding of the maxima and products: a few ulps of the coordinates)
    slack = 1e-12 * (float(np.linalg.norm(outer - p, axis=1).max()) + float(np.abs(outer).max()))
    # cell j = [t_j, t_j+1]: the inner polygon holds v_in(t_j) and v_in(t_j+1), so g is at least
    # the larger of their two sinusoids there; min g is at most g_outer at any grid angle
    u, w = v_in - p, np.roll(v_in, -1, axis=0) - p
    cand = _cell_floor(th, u, w) <= (h_out - dp).min() + slack
    # |margin| and the true distance differ by at most the gap at the inner polygon's own nearest
    # normal, a candidate (its g_inner is at most min g): the gap over the candidate cells
    gap = _support_gap(th, h_out, h_in, v_in, np.flatnonzero(cand)) + slack
    if cand.all():
        return None, gap
    # runs of candidate cells on the circle (rolled to start on a non-candidate: none wraps)
    first = int(np.flatnonzero(~cand)[0])
    c2 = np.roll(cand, -first)
    starts = np.flatnonzero(c2 & ~np.roll(c2, 1))
    ends = np.flatnonzero(c2 & ~np.roll(c2, -1))
    out = [(float(th[(a + first) % n]), float(th[(a + first) % n] + (b - a + 1) * delta)) for a, b in zip(starts, ends)]
    return out, gap


def _drop_box_points(pts, box, eps):
    box = np.asarray(box, dtype=float)
    on = np.zeros(len(pts), dtype=bool)
    for axis in (0, 1):
        on |= np.abs(pts[:, axis] - box[0, axis]) <= eps
        on |= np.abs(pts[:, axis] - box[1, axis]) <= eps
    return pts[~on]


def _nearest_from_vertices(region, p, m, inside) -> Nearest:
    poly = region.inner
    if len(poly) >= 3:
        keep = _keep(region, poly)
        a_all, b_all, lo_t, hi_t = _edge_params(poly, keep)
        if len(a_all) == 0:  # every edge is a side of the clipping box: the region is the whole plane
            raise InputError("the region is unbounded in every direction (the whole plane): it has no boundary, "
                             "so no nearest point (Region.margin is +inf)")
        ab = b_all - a_all
        ab2 = (ab * ab).sum(axis=1)
        t_raw = np.where(ab2 > 0, ((p - a_all) * ab).sum(axis=1) / np.maximum(ab2, 1e-300), 0.0)
        # an unbounded region's boundary goes on beyond the clipping box: a real edge whose
        # neighbour is a box side is a ray there (as Region.margin measures it)
        t = np.clip(t_raw, lo_t, hi_t)
        qs = a_all + t[:, None] * ab
        j = int(np.argmin(np.linalg.norm(qs - p, axis=1)))
        q, a, b, tj = qs[j], a_all[j], b_all[j], float(np.clip(t[j], 0.0, 1.0)) if np.isfinite(t[j]) else 0.5
    else:
        q, seg, tj, _d = _polygon.nearest_on_polyline(poly, p)
        a, b = (poly[seg], poly[seg + 1]) if len(poly) > 1 else (poly[0], poly[0])
    verts = region.vertices
    if len(verts):
        # the support points at the edge's ends; on the edge's interior (a flat face of the region:
        # the forces there are convex combinations of the ends') a contact lifts or slides only if
        # it does at both ends, the others roll. At an end itself, that end's own labels.
        ends = [int(np.argmin(np.linalg.norm(verts.xy - x, axis=1))) for x in (a, b)]
        if tj <= 0.0 or tj >= 1.0 or len(poly) < 3:
            rows = [verts.state[ends[0] if tj <= 0.5 else ends[1]]]
        else:
            rows = [verts.state[ends[0]], verts.state[ends[1]]]
        lift = np.logical_and.reduce([row == 0 for row in rows])
        slide = np.logical_and.reduce([row == 1 for row in rows])
        roll = ~lift & ~slide & (rows[0] >= 0)
        motion = {"lift": [int(c) for c in np.flatnonzero(lift)],
                  "roll": [int(c) for c in np.flatnonzero(roll)],
                  "slide": [int(c) for c in np.flatnonzero(slide)]}
    else:  # no labels at all (a region built without support points): the contacts' roles are unknown
        motion = {"lift": [], "roll": [], "slide": []}
    normal = _outward(region, a, b, q, p, inside)
    if (tj <= 0.0 or tj >= 1.0) and not inside and float(np.hypot(*(p - q))) > 0:
        normal = (p - q) / float(np.hypot(*(p - q)))  # at a corner: the direction to the query
    return Nearest(q, m, normal, onset_of(motion), motion, None, None)


def center(region) -> Center:
    inner, outer = region.inner, region.outer
    if region.status == "empty" or len(inner) == 0:
        return Center(np.full(2, np.nan), -np.inf, -np.inf)
    if len(inner) < 3 or region.status == "degenerate":
        xy = inner.mean(axis=0) if len(inner) <= 2 else inner[[0, -1]].mean(axis=0)
        if len(inner) >= 3:  # a zero-area polygon: the midpoint of its two farthest vertices
            d = np.linalg.norm(inner[:, None] - inner[None], axis=-1)
            i, j = np.unravel_index(int(np.argmax(d)), d.shape)
            xy = 0.5 * (inner[i] + inner[j])
        up = 0.0 if len(outer) < 3 or abs(_polygon.area(outer)) == 0 else _chebyshev(outer)[2]
        return Center(np.array(xy, dtype=float), 0.0, float(up))
    box = region.box if region.status == "unbounded" else None
    # rounding-level reflex vertices dropped (see _polygon.convex_order): their lines cut the polygon
    inner, outer = inner[_polygon.convex_order(inner)], outer[_polygon.convex_order(outer)]
    keep_inner = _keep(region, inner)
    # (the polygons are convex in floating point now: every edge's line supports them, short or
    # not. Dropping the vertices after short edges instead, as before, made far-out polygons,
    # whose edges are all short next to their coordinates, lose whole arcs: radius 5.6 m of 8 m.)
    xy, _r, _up, status = _chebyshev(inner, keep=keep_inner, box=box)
    if status != "ok":
        return Center(xy, float("inf") if status == "unbounded" else -np.inf, float("inf"))
    if box is not None and _cone_has_interior(region.unbounded_directions):
        # the recession cone holds a disc of every radius: there is no deepest CoM
        return Center(np.full(2, np.nan), float("inf"), float("inf"))
    r = float(margin(region, xy))  # the centre's own margin: what it really has
    if len(outer) >= 3:
        keep_outer = _keep(region, outer)
        _xo, _ro, up, st = _chebyshev(outer, keep=keep_outer, box=box)
        up = float(up) if st == "ok" else float("inf")
    else:
        up = r
    return Center(np.asarray(xy, dtype=float), r, max(up, r))


def _chebyshev(poly: np.ndarray, *, keep=None, box=None):
    """:func:`poise._polygon.chebyshev_center` on the polygon scaled to unit width about its mean.

    HiGHS decides the LP to absolute tolerances (1e-7 on each row): on a sliver 6e-7 wide of a
    0.36 m region that left the centre at 73 % of the largest radius. Scaled so that the polygon's
    width (twice its area over its perimeter, about the inradius) is 1, the rows' tolerance is
    1e-7 of the width; centre and radii are scaled back.
    """
    o = poly.mean(axis=0)
    perimeter = float(np.linalg.norm(_polygon.roll1(poly, -1) - poly, axis=1).sum())
    width = 2.0 * abs(_polygon.area(poly)) / perimeter if perimeter > 0 else 0.0
    extent = float(np.abs(poly - o).max())
    if not (width > 0 and np.isfinite(width)) or width >= extent:
        return _polygon.chebyshev_center(poly, keep=keep, box=box)
    k = 1.0 / width
    sbox = None if box is None else (np.asarray(box, dtype=float) - o) * k
    xy, r, up, status = _polygon.chebyshev_center((poly - o) * k, keep=keep, box=sbox)
    if status == "ok" and box is None:
        xy, r = _polish_center((poly - o) * k, keep, xy, r)
    return xy / k + o, r / k, max(up, r) / k, status


def _polish_center(P: np.ndarray, keep, xy: np.ndarray, r: float):
    """The LP's centre walked to an exact vertex of the Chebyshev program.

    An optimal ``(p, r)`` of ``max r, a_j . p + r <= b_j`` is a vertex where three rows are
    active; HiGHS stops within its tolerances of one, which on a sliver can be far along it (its
    matrix entries below 1e-9 count as zero, and a sliver's long edges have normals that small
    along its length). From the current point, each triple among the eight rows with the least
    slack is solved exactly (3 x 3) and the one with the largest radius that satisfies every row
    (to 1e-12 of the polygon's extent) is taken, until none improves (at most 200 steps).
    Returns ``(xy, r)``, ``r`` the evaluated distance to the nearest line.
    """
    from itertools import combinations

    edges = _polygon.roll1(P, -1) - P
    n = np.column_stack([edges[:, 1], -edges[:, 0]])
    norm = np.linalg.norm(n, axis=1)
    sel = norm > 0 if keep is None else (norm > 0) & np.asarray(keep, dtype=bool)
    a = n[sel] / norm[sel, None]
    b = np.einsum("ij,ij->i", a, P[sel])
    if len(a) < 3:
        return xy, r
    tol = 1e-12 * float(np.abs(P).max())
    best_xy, best_r = np.asarray(xy, dtype=float), float(np.min(b - a @ xy))
    trips = np.array(list(combinations(range(min(8, len(a))), 3)))
    for _ in range(200):
        cand = np.argsort(b - a @ best_xy)[:8]
        rows = cand[trips]  # (t, 3)
        m = np.concatenate([a[rows], np.ones(rows.shape + (1,))], axis=2)
        ok = np.abs(np.linalg.det(m)) > 1e-12
        if not ok.any():
            break
        sol = np.linalg.solve(m[ok], b[rows[ok]][..., None])[..., 0]  # (t', 3): p, r
        rr = (b[None, :] - sol[:, :2] @ a.T).min(axis=1)
        good = rr >= sol[:, 2] - tol
        if not good.any():
            break
        j = int(np.argmax(np.where(good, rr, -np.inf)))
        if rr[j] <= best_r * (1 + 1e-15):
            break
        best_xy, best_r = sol[j, :2], float(rr[j])
    return best_xy, best_r


def _cone_has_interior(rays: np.ndarray) -> bool:
    rays = np.asarray(rays, dtype=float).reshape(-1, 2)
    if len(rays) < 2:
        return False
    cross = rays[:, None, 0] * rays[None, :, 1] - rays[:, None, 1] * rays[None, :, 0]
    return bool(np.abs(cross).max() > 1e-9)
