"""Building the :class:`~poise.region.Region` of an analytic boundary (private; split from
:mod:`.assemble`): the stacked support points and typed pieces, the outer polygon of the supporting
lines, the compact SSS arcs. :func:`_region_raw` builds it from :func:`.assemble._build_raw`'s plain
records without the constructors' checks and copies (issue 11: the analytic route's fixed cost);
:func:`_region_of` from :class:`BoundaryPiece` objects is its oracle in the tests.
"""

from __future__ import annotations

import math

import numpy as np

from .._stacked import _SHORT, LazyBoundary, _Decoded
from ..contacts import Contacts
from ..region import BoundaryPieces, Region, SupportPoints, _encode_forces
from . import _compact, _kernels


def _sliding(forces, contacts_idx, N):
    """``{contact: unit direction (3,)}``: each sliding contact starts to slide against the
    tangential part of its force ``forces[c]`` (normals ``N``), on plain floats."""
    out = {}
    F, Nl = forces.tolist(), N.tolist()
    for c in contacts_idx:
        f, n = F[c], Nl[c]
        fn = f[0] * n[0] + f[1] * n[1] + f[2] * n[2]
        ft = [f[q] - fn * n[q] for q in range(3)]
        nt = math.sqrt(ft[0] * ft[0] + ft[1] * ft[1] + ft[2] * ft[2])
        if nt > 0:
            out[int(c)] = np.array([-v / nt for v in ft])
    return out




def _outer_polygon(points, theta):
    """:func:`_outer_polygon_np`, in one compiled pass when the kernel is loaded (normals in order)."""
    fast = _kernels.outer_kernel()
    th = np.ascontiguousarray(theta, dtype=float)
    if fast is None or len(th) < 2:
        return _outer_polygon_np(points, th)
    points = np.ascontiguousarray(points, dtype=float)
    if (th[1:] - th[:-1] < -1e-12).any():
        # normals that wrap round (an SSS arc from a two-contact corner past +-pi): sorted as the
        # numpy route sorts them, then the same arithmetic compiled
        th = np.mod(th, 2 * np.pi)
        order = np.argsort(th, kind="stable")
        th, points = th[order], points[order]
    out = np.empty((len(th), 2))
    m = fast(points, th, out)
    return out[:m]


def _outer_polygon_np(points, theta):
    """Polygon of the supporting lines ``d . x = d . p`` at the boundary points, ``d = (cos, sin)(theta)``.

    The points come counter-clockwise with increasing normal angles (any other order is sorted
    first); a repeated normal (two pieces' shared end) gives one line.
    """
    th = np.asarray(theta, dtype=float)
    if (th[1:] - th[:-1] < -1e-12).any():
        th = np.mod(th, 2 * np.pi)
        order = np.argsort(th, kind="stable")
        th, points = th[order], points[order]
    keep = np.empty(len(th), dtype=bool)
    keep[0] = True
    np.greater(th[1:] - th[:-1], 1e-12, out=keep[1:])
    if len(th) > 1 and (th[0] + 2 * np.pi - th[-1]) <= 1e-12:
        keep[-1] = False
    kept = np.flatnonzero(keep)  # (index arrays: a boolean mask on (n, 2) rows costs 3-4 times more)
    th, p = th.take(kept), points.take(kept, axis=0)
    # the line at b meets the line at a at p_a + alpha t_a, t_a = (-sin, cos)(theta_a) and
    # alpha = d_b . (p_b - p_a) / sin(theta_b - theta_a): accurate where consecutive normals are
    # close (dense sampling), unlike Cramer's rule on the two lines' offsets
    c, s_ = np.cos(th), np.sin(th)
    pb = np.concatenate([p[1:], p[:1]])
    ch = pb - p
    dt = np.concatenate([th[1:] - th[:-1], th[:1] + 2 * np.pi - th[-1:]])
    cb, sb = np.concatenate([c[1:], c[:1]]), np.concatenate([s_[1:], s_[:1]])
    sdt = np.sin(dt)
    with np.errstate(all="ignore"):
        alpha = (cb * ch[:, 0] + sb * ch[:, 1]) / sdt
    v = np.empty((len(th), 2))
    np.multiply(alpha, -s_, out=v[:, 0])
    np.multiply(alpha, c, out=v[:, 1])
    v += p
    # (lines that are parallel to round-off, or a single line, meet nowhere: keep the point)
    fin = np.isfinite(v)  # (both columns at once: numpy's reduction over rows of two is slow)
    bad = ~(fin[:, 0] & fin[:, 1]) | (np.abs(sdt) < 1e-14)
    if bad.any():
        v[bad] = p[bad]
    return v


#: ``(inner, outer, vertices, pieces)`` of an empty analytic region (read-only, shared by all).
_EMPTY = []


def _empty_region(contacts: Contacts, tol: float) -> Region:
    """``Region("empty", ...)`` of the analytic route, from shared read-only parts (no checks)."""
    if not _EMPTY:
        r = Region("empty", np.zeros((0, 2)), np.zeros((0, 2)), contacts, method="analytic", tol=tol)
        _EMPTY.append((r.inner, r.outer, r.vertices, r.pieces))
    inner, outer, vertices, pieces = _EMPTY[0]
    return Region._trusted("empty", inner, outer, contacts, vertices=vertices, pieces=pieces, method="analytic",
                           tol=tol)


#: Per record type and contact ``k`` (index ``3 type + k``): each contact's state at a support
#: point (0 lift, 1 slide, 2 stick: :attr:`SupportPoints.state`), its motion at the onset (the
#: index into ``MOTIONS``: lift, roll, slide) and whether it carries force, as in :func:`.assemble._piece_of`.
_TYPE_CODE = {"two-contact": 0, "SSI": 1}  # (SSS: index 6)
_STATE_TAB = np.array([[2, 2, 2]] * 9, dtype=np.int8)
_MOTION_TAB = np.ones((9, 3), dtype=np.int8)
_MEMBER_TAB = np.ones((9, 3), dtype=bool)
for _k in range(3):
    _STATE_TAB[_k, _k], _MOTION_TAB[_k, _k], _MEMBER_TAB[_k, _k] = 0, 0, False  # two-contact: k lifts
    _STATE_TAB[3 + _k] = 1  # SSI: i, j slide, k rolls
    _STATE_TAB[3 + _k, _k] = 2
    _MOTION_TAB[3 + _k] = 2
    _MOTION_TAB[3 + _k, _k] = 1
_STATE_TAB[6:], _MOTION_TAB[6:] = 1, 2  # SSS: every contact slides
del _k


def _region_raw(contacts: Contacts, x0, L, recs, tol: float) -> Region:
    """:func:`_region_of` of the records of :func:`_build_raw` (at least two points), without a
    :class:`BoundaryPiece` per piece and without the constructors' checks and copies
    (:meth:`Region._trusted`): the same arrays, built once (tests/test_boundary_fast.py compares the
    two). At a few points per piece numpy's cost is per call, so the per-piece bookkeeping is on
    plain Python values and each array is made in one call; with the compiled kernels every array
    step is one compiled pass (:func:`._kernels_levels._raw_region`)."""
    p = len(recs)
    npts = [len(r[4]) for r in recs]
    all_pts = np.concatenate([r[4] for r in recs])
    ox, oy = x0[:2].tolist()
    theta = np.concatenate([r[6] for r in recs])
    at = len(all_pts)
    key = tuple(6 if r[0] == "SSS" else 3 * _TYPE_CODE[r[0]] + r[3] for r in recs)
    tabs = _TABLES.get(key)
    if tabs is None:
        tabs = _tables(key)
    state, motion, members = tabs
    lv = _kernels.levels_kernel()
    if lv is not None:
        # the steps below in one compiled pass, the same arithmetic (issue 11: a few dozen numpy
        # calls and a Python loop over the pieces, of 1-5 us each): the forces it needs are each
        # piece's first and last point's, then each SSS arc's middle point's (its sliding directions)
        FE = np.concatenate([r[5][:: m - 1] for r, m in zip(recs, npts)]
                            + [r[5][m // 2 : m // 2 + 1] for r, m in zip(recs, npts) if r[0] == "SSS"])
        inner, xy_v, th_v = np.empty((at - p, 2)), np.empty((2 * p, 2)), np.empty(2 * p)
        direction, upper, f_v = np.empty((2 * p, 2)), np.empty(2 * p), np.empty((2 * p, 3, 3))
        sliding, starts, ends = np.empty((p, 3, 3)), np.empty(p + 1, dtype=np.int64), np.empty((p, 2))
        out = np.empty((at, 2))  # (and the outer polygon, _outer_lines, where the normals increase)
        m_out, area = lv[11](all_pts, theta, FE, np.array(npts + list(key), dtype=np.int64), contacts.normals,
                             float(L), ox, oy, inner, xy_v, th_v, direction, upper, f_v, sliding, starts, ends, out)
        monotone = m_out >= 0
    else:
        starts_l = [0] * (p + 1)
        ends_at = [0] * (2 * p)
        a0 = 0
        for j in range(p):
            m = npts[j]
            starts_l[j + 1] = starts_l[j] + m - 1
            ends_at[2 * j], ends_at[2 * j + 1] = a0, a0 + m - 1
            a0 += m
        ea = np.array(ends_at, dtype=np.int64)
        all_pts *= L
        # (x0[:2] + L * p, as _build's, column by column: numpy broadcasting a row of two over
        # (n, 2) runs an inner loop of length 2, 3-4 times slower)
        all_pts[:, 0] += ox
        all_pts[:, 1] += oy
        # whether the normal angles increase (as _outer_polygon checks): each record's own steps and
        # the steps between records are the steps of the concatenation, one numpy pass
        monotone = at < 2 or not (theta[1:] - theta[:-1] < -1e-12).any()
        # every point but each piece's last (the next piece's first): the pieces are contiguous
        # blocks, so slices of them (a boolean mask or an index array on (n, 2) rows costs more)
        inner = np.concatenate([all_pts[ends_at[2 * j] : ends_at[2 * j + 1]] for j in range(p)])
        xy_v, th_v = all_pts[ea], theta[ea]
        f_v = np.concatenate([r[5][:: npts[j] - 1] for j, r in enumerate(recs)])  # (each piece's first and last point's)
        flat = []
        Nl = contacts.normals.tolist()
        for r in recs:
            _sliding_rows(r, Nl, flat)
        sliding = np.array(flat).reshape(p, 3, 3)
        direction = np.empty((2 * p, 2))
        np.cos(th_v, out=direction[:, 0])
        np.sin(th_v, out=direction[:, 1])
        upper = direction[:, 0] * xy_v[:, 0] + direction[:, 1] * xy_v[:, 1]
        starts = np.array(starts_l, dtype=np.int64)
        ends = all_pts[ea[1::2]]
        area = _ends_area(xy_v)
    for a in (xy_v, direction, upper, f_v, sliding, starts, ends, inner):
        a.setflags(write=False)  # (arrays of their own: the results keep them, uncopied)
    vertices = SupportPoints._trusted(xy_v, direction, upper, f_v, state)
    status = "bounded" if area > 0 or _polygon_area(inner) > 0 else "degenerate"
    codes, data, arcs = [], [], []
    for j, r in enumerate(recs):
        F, Y = r[5], r[7]
        m = npts[j]
        if Y is not None and m > 2 * _compact.STRIDE:  # a long traced SSS arc: compact
            nodes = _compact.encode(m)
            arcs.append((j, nodes, Y[nodes], F[:: m - 1]))
            codes.append("arc")
            data.append(None)
            continue
        if m <= _SHORT:  # (what _encode_forces keeps: the forces as they are)
            if not F.flags.owndata:
                F = F.copy()  # (a view of the closed forms' output: keep only the piece's rows)
            F.setflags(write=False)
            codes.append("full")
            data.append(F)
            continue
        c_, enc = _encode_forces(F, contacts, r[0] == "SSS")
        codes.append(c_)
        data.append(_frozen(enc))
    fast = _kernels.outer_kernel()
    if lv is not None and monotone:
        outer = out[:m_out]
        if m_out != at:
            outer = outer.copy()
    elif monotone and fast is not None:
        out = np.empty((at, 2))
        outer = out[: fast(all_pts, theta, out)]
        if len(outer) != at:
            outer = outer.copy()
    else:
        outer = _outer_polygon(all_pts, theta)
    outer.setflags(write=False)
    if arcs:
        # the points that are not an arc's interior points: every other piece's, an arc's two ends
        kept, a0 = [], 0
        for j, m in enumerate(npts):
            if codes[j] == "arc":
                kept += [all_pts[a0 : a0 + 1], all_pts[a0 + m - 1 : a0 + m]]
            else:
                kept.append(all_pts[a0 : a0 + m])
            a0 += m
        kept = np.concatenate(kept)
        for a in (theta, kept):
            a.setflags(write=False)  # (after the kernel: it was compiled for writable arrays)
        for _, nodes, y, fe in arcs:
            for a in (nodes, y, fe):
                a.setflags(write=False)  # (arrays of their own: LazyBoundary keeps them, uncopied)
        na = np.array(npts, dtype=np.int64)
        na.setflags(write=False)
        lazy = LazyBoundary(contacts, theta, na, kept, arcs)
        forces = {j: recs[j][5] for j, *_ in arcs}
        for f in forces.values():
            f.setflags(write=False)
        lazy.seed(_Decoded(inner, outer, forces))  # (what was just computed: rebuilt only when evicted)
        inner = outer = lazy
    codes = tuple(codes)
    stacked = BoundaryPieces._trusted(
        tuple(r[0] for r in recs), members, motion, sliding, starts, inner, ends, codes, tuple(data), (None,) * p,
        contacts if "sss" in codes else None,
    )
    return Region._trusted(status, inner, outer, contacts, vertices=vertices, pieces=stacked, method="analytic",
                           tol=tol)


#: ``(state (2p, 3), motion (p, 3), members (p, 3))`` per sequence of piece codes (read-only
#: arrays shared by the regions of the same layout; a few dozen layouts occur).
_TABLES: dict = {}


def _tables(key):
    idx = list(key)
    out = (_STATE_TAB[[c for c in idx for _ in (0, 1)]], _MOTION_TAB[idx], _MEMBER_TAB[idx])
    for a in out:
        a.setflags(write=False)
    if len(_TABLES) < 512:
        _TABLES[key] = out
    return out


_NAN9 = [math.nan] * 9


def _sliding_rows(rec, Nl, out):
    """Append to ``out`` the nine values (3 x 3, row by row; NaN rows for contacts that do not
    slide) of a record's sliding directions, :func:`.assemble._piece_of`'s ``sliding_directions``: the same
    arithmetic as :func:`_sliding` (normals ``Nl`` as nested lists), unrolled on plain floats."""
    kind = rec[0]
    at = len(out)
    out += _NAN9
    if kind == "two-contact":
        return
    F = rec[5]
    if kind == "SSI":
        f0, f1 = F[:2].tolist()  # (the mean of the two ends, 0.5 * (F[0] + F[1]), on floats)
        which = (rec[1], rec[2])
    else:
        f0, f1 = F[len(F) // 2].tolist(), None
        which = (0, 1, 2)
    for c in which:
        if f1 is None:
            fx, fy, fz = f0[c]
        else:
            (ax, ay, az), (bx, by, bz) = f0[c], f1[c]
            fx, fy, fz = 0.5 * (ax + bx), 0.5 * (ay + by), 0.5 * (az + bz)
        nx, ny, nz = Nl[c]
        fn = fx * nx + fy * ny + fz * nz
        tx, ty, tz = fx - fn * nx, fy - fn * ny, fz - fn * nz
        nt = math.sqrt(tx * tx + ty * ty + tz * tz)
        if nt > 0:
            out[at + 3 * c : at + 3 * c + 3] = (-tx / nt, -ty / nt, -tz / nt)


def _frozen(enc):
    """A piece's encoded forces (:func:`_encode_forces`: an array, or a tuple of arrays) made
    read-only (in place: the arrays are the route's own)."""
    if isinstance(enc, tuple):
        return tuple(_frozen(a) for a in enc)
    if not enc.flags.owndata:
        enc = enc.copy()  # (a view: keep only what it shows, as BoundaryPieces' own constructor does)
    enc.setflags(write=False)
    return enc


def _region_of(contacts: Contacts, res, tol: float) -> Region:
    """The :class:`Region` of a boundary with at least two points, its support points and typed
    pieces stacked here (what :meth:`SupportPoints.from_points` and
    :meth:`BoundaryPieces.from_pieces` would build from one object per point and piece, the same
    arrays) instead of through one Python object each.

    Every piece's end points are support points, with the normals ``th`` of ``res`` at its ends;
    the polygon through every point but each piece's last (the next piece's first) is ``inner``.
    When a traced SSS arc has more than ``2 STRIDE`` points the boundary is kept as a
    :class:`LazyBoundary` (issue 14): the arcs' interior points as their normal angles and a few
    nodes' states (:mod:`._compact`), the polygons and the arcs' forces rebuilt on access.
    """
    p = len(res)
    pts = [q.points for q, *_ in res]
    npts = [len(x) for x in pts]
    inner = np.concatenate([x[:-1] for x in pts])
    all_pts = np.concatenate(pts)
    theta = np.concatenate([th for _, th, _ in res])
    ends = np.array([x[-1] for x in pts])
    starts = np.zeros(p + 1, dtype=np.int64)
    np.cumsum([n - 1 for n in npts], out=starts[1:])
    first = starts[:-1] + np.arange(p)  # each piece's first and last point in all_pts
    ends_at = np.empty(2 * p, dtype=np.int64)
    ends_at[0::2] = first
    ends_at[1::2] = first + np.array(npts) - 1
    xy_v, th_v = all_pts[ends_at], theta[ends_at]
    f_v = np.concatenate([q.forces[[0, -1]] for q, *_ in res])
    st_rows, mo_rows = [], []
    members = np.zeros((p, 3), dtype=bool)
    sliding = np.full((p, 3, 3), np.nan)
    for j, (q, *_) in enumerate(res):
        lift, slide = q.motion["lift"], q.motion["slide"]
        st = [0 if c in lift else (1 if c in slide else 2) for c in range(3)]
        st_rows += [st, st]
        mo_rows.append([0 if c in lift else (2 if c in slide else 1) for c in range(3)])
        members[j, list(q.contacts)] = True
        for c, d in q.sliding_directions.items():
            sliding[j, int(c)] = d
    state = np.array(st_rows, dtype=np.int8)
    motion = np.array(mo_rows, dtype=np.int8)
    direction = np.empty((2 * p, 2))
    np.cos(th_v, out=direction[:, 0])
    np.sin(th_v, out=direction[:, 1])
    upper = direction[:, 0] * xy_v[:, 0] + direction[:, 1] * xy_v[:, 1]
    for a in (xy_v, direction, upper, f_v, state, members, motion, sliding, starts, ends):
        a.setflags(write=False)  # (arrays of their own: the results keep them, uncopied)
    vertices = SupportPoints(xy_v, direction, upper, f_v, state)
    status = "bounded" if _polygon_area(inner) > 0 else "degenerate"
    codes, data, arcs = [], [], []
    interior = np.zeros(len(all_pts), dtype=bool)
    for j, (q, th, Y) in enumerate(res):
        if Y is not None and len(th) > 2 * _compact.STRIDE:  # a long traced SSS arc: compact
            nodes = _compact.encode(len(th))
            arcs.append((j, nodes, Y[nodes], q.forces[[0, -1]]))
            interior[first[j] + 1 : first[j] + npts[j] - 1] = True
            code, enc = "arc", None
        else:
            code, enc = _encode_forces(q.forces, contacts, all(v == 2 for v in mo_rows[j]))
        codes.append(code)
        data.append(enc)
    outer = _outer_polygon(all_pts, theta)
    inner.setflags(write=False)  # (a read-only array of its own: the Region keeps it, uncopied)
    if arcs:
        lazy = LazyBoundary(contacts, theta, npts, all_pts[~interior], arcs)
        outer.setflags(write=False)
        forces = {j: res[j][0].forces for j, *_ in arcs}
        for f in forces.values():
            f.setflags(write=False)
        lazy.seed(_Decoded(inner, outer, forces))  # (what was just computed: rebuilt only when evicted)
        inner = outer = lazy
    stacked = BoundaryPieces(
        [q.type for q, *_ in res], members, motion, sliding, starts, inner, ends, codes, data, [None] * p,
        contacts if "sss" in codes else None,
    )
    return Region(
        status,
        inner,
        outer,
        contacts,
        vertices=vertices,
        method="analytic",
        pieces=stacked,
        n_solves=0,
        tol=tol,
        converged=True,
    )


def _ends_area(xy):
    """A lower bound of :func:`_polygon_area` of the inner polygon from the pieces' end points
    ``xy`` (2p, 2), a subset of its vertices in order, on plain floats; 0 where it proves nothing.

    The inner polygon is convex (exact support points in the order of their normals), so its area
    is the area of the polygon through any subset of its vertices in order plus the areas of the
    convex caps cut off, each at least minus its round-off. A subset's area above ``1e-9`` of its
    extent squared (far above any round-off) thus proves the whole area positive without the
    pass over every point (a few microseconds at a thousand points); below it the caller takes
    that pass."""
    P = xy.tolist()
    x0, y0 = P[0]
    xs = [p[0] - x0 for p in P]
    ys = [p[1] - y0 for p in P]
    a = 0.0
    for q in range(1, len(P) - 1):
        a += xs[q] * ys[q + 1] - ys[q] * xs[q + 1]
    ext = max(max(xs) - min(xs), max(ys) - min(ys))
    return a if a > 2e-9 * ext * ext else 0.0


def _polygon_area(poly):
    if len(poly) < 3:
        return 0.0
    # shoelace, sum of x_i y_{i+1} - y_i x_{i+1} (cyclic), relative to the first vertex: in world
    # coordinates far from the origin the plain sum cancels to the wrong sign (a 1 cm tripod 2e5 m
    # out was called degenerate)
    x, y = poly[:, 0] - poly[0, 0], poly[:, 1] - poly[0, 1]
    return 0.5 * float(np.dot(x[:-1], y[1:]) - np.dot(y[:-1], x[1:]))
