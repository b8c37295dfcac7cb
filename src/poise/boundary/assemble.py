"""Assembly of Theorem 1's pieces into one closed, counter-clockwise, typed boundary.

The linear pieces come in closed form: two-contact segments (Prop. 2.2, :mod:`.planar`) and SSI
segments (eq. 7, 8, :mod:`.ssi`). Each has one outward normal. Sorted by that normal they go
around the region; where consecutive pieces do not share an end point, an SSS arc joins them
(Corollary 4.1) and is traced between their end states (:mod:`.sss`). At the end of a two-contact
segment the boundary has a corner: its SSS neighbour starts at the normal where the lifted
contact's dual ``c_k`` reaches its cone boundary, found from the point ``z`` where the tangent planes
of the two sliding forces cross the base plane (eq. 10).

Everything runs on the arrangement translated to its centroid and scaled to unit size, so that
the tolerances are relative; results are mapped back to metres.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..contacts import Contacts
from ..errors import InputError, NotTameError, SolverError
from ..region import BoundaryPiece, Region
from . import _compact, _kernels, _kernels_linear
from . import sss as _sss
from ._regions import (  # noqa: F401  (the region's construction; the tests reach it here)
    _empty_region,
    _outer_polygon,
    _outer_polygon_np,
    _polygon_area,
    _region_of,
    _region_raw,
    _sliding,
)
from .planar import _two_contact_f
from .ssi import _ssi_segments_f

__all__ = ["analytic_region", "boundary_pieces"]

#: Two piece ends closer than this (relative to the stance's size) are the same point.
_JOIN_TOL = 1e-9


class _Linear:
    """A linear piece in scaled coordinates, with what the SSS neighbours need."""

    __slots__ = ("kind", "i", "j", "k", "theta", "points", "forces", "dual", "phi", "corners")

    def __init__(self, kind, i, j, k, theta, points, forces, dual=None, phi=None, corners=None):
        self.kind, self.i, self.j, self.k = kind, i, j, k
        self.theta, self.points, self.forces, self.dual, self.phi = theta, points, forces, dual, phi
        #: a two-contact segment's :func:`_corner_state` at both ends, where the compiled linear
        #: pass computed them: ``(((status, angle), (status, angle)), its rows (2, 12) of that
        #: pass's ``corner`` output)``
        self.corners = corners


def _check_input(contacts) -> None:
    if not isinstance(contacts, Contacts):
        raise InputError(f"contacts must be a poise.Contacts, got {type(contacts).__name__}")
    if not contacts.point_contact_model:
        raise InputError(
            "the analytic boundary (Theorem 1) does not apply to contacts with force limits (max_normal_force) or "
            "soft fingers (torsional > 0); use poise.region(contacts, method=\"numeric\"), which is exact for them"
        )
    if contacts.k != 3:
        raise NotTameError(
            f"the analytic boundary (Theorem 1) is for three contacts, got k = {contacts.k}; "
            'use poise.region(contacts, method="numeric")'
        )
    fast = _kernels.margins_kernel()
    if fast is None:
        margins = _tame_margins3(contacts.points, contacts.normals, contacts.mu)
    else:
        out = np.empty(3)
        margins = out.tolist() if fast(contacts.points, contacts.normals, contacts.mu, out) else None
    if margins is None:
        raise NotTameError(
            "the three contacts are collinear: the base plane, and tameness, are undefined; "
            'use poise.region(contacts, method="numeric")'
        )
    if min(margins) > 0:
        return
    margins = contacts.tame_margins  # the library's own definition names the contact
    worst = int(np.argmin(margins))
    if margins[worst] <= 0:
        raise NotTameError(
            f"the arrangement is not tame (Definition 2): contact {worst}'s friction cone crosses the base "
            f"plane by {np.degrees(-margins[worst]):.4g} deg (angle(n, nu) + atan(mu) = "
            f"{np.degrees(np.pi / 2 - margins[worst]):.4g} deg >= 90 deg); "
            'use poise.region(contacts, method="numeric")',
            contact=worst,
            margin=float(margins[worst]),
        )


def _tame_margins3(P, N, mu):
    """Definition 2 margins ``90 deg - angle(n_i, nu) - atan(mu_i)`` (as ``Contacts.tame_margins``,
    without its general k > 3 machinery; a list of three, on plain floats), or None for collinear
    contacts."""
    (p0, p1, p2) = P.tolist()
    e1 = [p1[q] - p0[q] for q in range(3)]
    e2 = [p2[q] - p0[q] for q in range(3)]
    nu = _f_cross(e1, e2)
    nn = math.sqrt(_f_dot(nu, nu))
    d = math.sqrt(max(_f_dot(e1, e1), _f_dot(e2, e2)))
    if nn <= 1e-9 * d * d:
        return None
    sc = 1.0 / nn if nu[2] >= 0 else -1.0 / nn
    nu = [v * sc for v in nu]
    return [
        math.pi / 2 - math.acos(min(max(_f_dot(n, nu), -1.0), 1.0)) - math.atan(m)
        for n, m in zip(N.tolist(), mu.tolist())
    ]


def _angle(v) -> float:
    return float(np.arctan2(v[1], v[0]))


def _on_cone_boundary(f, n, mu) -> bool:
    fn = f[0] * n[0] + f[1] * n[1] + f[2] * n[2]
    ft = math.sqrt(sum((f[q] - fn * n[q]) ** 2 for q in range(3)))
    # relative: a force a hair above zero carries the round-off of its ray's direction
    return fn > 0 and abs(ft - mu * fn) <= 1e-6 * max(fn, 1e-300) * (1 + mu)


def _f_eta(n, s, t, mu, phi):
    """``eta(phi) = -mu cos(phi) s - mu sin(phi) t + mu^2 n`` on plain floats."""
    c, sn = math.cos(phi), math.sin(phi)
    return [-mu * (c * s[q] + sn * t[q]) + mu * mu * n[q] for q in range(3)]


def _f_cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _f_dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _f_sign(v):
    return (v > 0) - (v < 0)


def _corner_state(geom, seg: _Linear, end: int):
    """:func:`_corner_state_py`, in one compiled pass when the kernel is loaded (the plain-float
    route where the compiled closed-form dual declines: it then takes the SVD)."""
    cc = seg.corners
    if cc is not None:  # (computed with the linear pieces: _kernels_linear._linear_front)
        status, theta = cc[0][end]
        if status == 1:
            row = cc[1][end]
            return row[2:5], row[5:9], theta
        return None if status == 0 else _corner_state_py(geom, seg, end)
    fast = _kernels.corner_kernel()
    if fast is None:
        return _corner_state_py(geom, seg, end)
    phi, y, kappa = np.empty(3), np.empty(4), np.empty(3)
    status, theta = fast(geom.X, geom.N, geom.S, geom.T, geom.mu, geom.nu, seg.forces[end], seg.i, seg.j, seg.k,
                         phi, y, kappa)
    if status == 2:
        return _corner_state_py(geom, seg, end)
    return (phi, y, theta) if status == 1 else None


def _corner_state_py(geom, seg: _Linear, end: int):
    """SSS end state at the end ``end`` (0 start, 1 end) of a two-contact segment.

    The forces of ``i`` and ``j`` there lie on their cone boundaries (``phi_i, phi_j``); the lifted
    contact ``k`` joins with ``lambda_k = 0`` and the angle whose tangent plane passes through
    ``z = Delta_i ∩ Delta_j ∩ Delta`` with the sign of eq. 11 (Corollary 4.1).

    Returns ``(phi (3,), y (4,), theta)`` or ``None`` when that end is not an SSS junction.
    """
    # plain floats on 3-vectors: numpy's per-call cost would dominate
    i, j, k = seg.i, seg.j, seg.k
    X, N, S, T, mu = geom.lists
    nu = geom.nu.tolist()
    f = seg.forces[end].tolist()
    if not (_on_cone_boundary(f[i], N[i], mu[i]) and _on_cone_boundary(f[j], N[j], mu[j])):
        return None
    phi = [0.0, 0.0, 0.0]
    for q in (i, j):
        phi[q] = math.atan2(_f_dot(f[q], T[q]), _f_dot(f[q], S[q]))
    eta = {q: _f_eta(N[q], S[q], T[q], mu[q], phi[q]) for q in (i, j)}
    # z: Delta_i ∩ Delta_j ∩ Delta by Cramer's rule
    r0, r1, r2 = eta[i], eta[j], nu
    b0, b1, b2 = _f_dot(r0, X[i]), _f_dot(r1, X[j]), _f_dot(nu, X[0])
    c12, c20, c01 = _f_cross(r1, r2), _f_cross(r2, r0), _f_cross(r0, r1)
    det = _f_dot(r0, c12)
    if det == 0 or not math.isfinite(det):
        return None
    z = [(b0 * c12[q] + b1 * c20[q] + b2 * c01[q]) / det for q in range(3)]
    sig = [_f_sign(_f_dot(nu, _f_cross([X[q][c] - z[c] for c in range(3)], eta[q]))) for q in (i, j)]
    if sig[0] == 0 or sig[0] != sig[1]:
        return None
    # the two tangent planes of C_k through z (:func:`.sss.tangent_plane_angles`)
    r = [z[c] - X[k][c] for c in range(3)]
    a, b, c_ = _f_dot(r, S[k]), _f_dot(r, T[k]), mu[k] * _f_dot(r, N[k])
    rr = math.hypot(a, b)
    if rr == 0 or not abs(c_ / rr) <= 1.0:
        return None
    base, w = math.atan2(b, a), math.acos(c_ / rr)
    xkz = [X[k][c] - z[c] for c in range(3)]
    best = None
    for root in (base - w, base + w):
        ek = _f_eta(N[k], S[k], T[k], mu[k], root)
        if _f_sign(_f_dot(nu, _f_cross(xkz, ek))) == sig[0]:
            best = np.array(phi)
            best[k] = root
    if best is None:
        return None
    y, theta, kappa = _sss.dual_from_phi(geom, best)
    if (kappa < -1e-9 * np.abs(kappa).max()).any():
        return None
    return best, y, theta


#: The two orders of the contacts around the support polygon (writable arrays: the kernel's
#: compiled argument types; it does not write them).
_ORDERS = {(0, 1, 2): np.array([0, 1, 2], dtype=np.int64), (0, 2, 1): np.array([0, 2, 1], dtype=np.int64)}


def _linear_pieces(geom, order):
    """The linear pieces ``(pieces sorted by normal angle, zero-length two-contact segments)``:
    :func:`_linear_pieces_py`, in one compiled pass when the kernel is loaded."""
    fast = _kernels.front_kernel()
    if fast is None:
        return _linear_pieces_py(geom, order)
    out = _kernels.linear_outputs(corners=True)
    kind, ijk, theta, pts, frc, dual, phi, corner = out
    ords = _ORDERS.get(tuple(order))
    if ords is None:
        ords = np.array(order, dtype=np.int64)
    # the closed forms and, at both ends of each two-contact segment, the SSS end state
    # (_corner_state) in one compiled call
    n = fast(geom.X, geom.N, geom.S, geom.T, geom.mu, geom.nu, ords, *out)
    pieces, dots = [], []
    kinds, IJK, TH = kind[:n].tolist(), ijk[:n].tolist(), theta[:n].tolist()
    CS = corner[:n, :, :2].tolist()  # (status, angle) at both ends
    for r in range(n):
        i, j, k = IJK[r]
        if kinds[r] == _kernels_linear.DOT:
            dots.append((pts[r, 0], frc[r, 0], i, j, k))
        elif kinds[r] == _kernels_linear.TWO_CONTACT:
            pieces.append(_Linear("two-contact", i, j, k, TH[r], pts[r], frc[r], dual[r],
                                  corners=(CS[r], corner[r])))
        else:
            pieces.append(_Linear("SSI", i, j, k, TH[r], pts[r], frc[r], dual[r], phi[r]))
    pieces.sort(key=lambda p: p.theta)
    return pieces, dots


def _linear_pieces_py(geom, order):
    """The closed forms of :func:`_linear_pieces` on plain floats (the route without numba, and
    the compiled kernel's oracle)."""
    pieces, dots = [], []
    X, N, S, T, MU = geom.lists
    # two-contact segments on the support-polygon edges, counter-clockwise
    for a in range(3):
        i, j = order[a], order[(a + 1) % 3]
        k = 3 - i - j
        seg = _two_contact_f(X, N, MU, i, j)
        if seg is None:
            continue
        ends, forces = seg
        (p0x, p0y), (p1x, p1y) = ends
        if math.hypot(p1x - p0x, p1y - p0y) <= _JOIN_TOL:
            dots.append((np.array(ends[0]), np.array(forces[0]), i, j, k))
            continue
        xi, xj = X[i], X[j]
        # the dual of the pure torque about the edge, m = x_i - x_j (scaled to |m_xy| = 1)
        m = [xi[q] - xj[q] for q in range(3)]
        mxy = math.hypot(m[0], m[1])
        m = [v / mxy for v in m]
        a_vec = [-v for v in _f_cross(xi, m)]
        dual = np.array([a_vec[0], a_vec[1], a_vec[2], -m[2]])
        theta = math.atan2(m[0], -m[1])  # the angle of the normal (edge_y, -edge_x) = (-m_y, m_x)
        pieces.append(_Linear("two-contact", i, j, k, theta, np.array(ends), np.array(forces), dual))
    for k in range(3):
        for s in _ssi_segments_f(X, N, S, T, MU, k):
            # short SSI segments are kept: near a quasi-flat threshold one links a vertex of the
            # support polygon to the SSS arc that leaves it
            phi = np.zeros(3)
            phi[s.i], phi[s.j] = s.phi
            pieces.append(_Linear("SSI", s.i, s.j, s.k, _angle(s.normal), s.points, s.forces, s.dual, phi))
    pieces.sort(key=lambda p: p.theta)
    return pieces, dots


def _end_states(geom, lin, junctions):
    """``{a: [state at the end of lin[a], state at the start of lin[a + 1]]}`` (:func:`_end_state`'s
    states, lists, their slopes left for :func:`_arc`) for the junctions ``a``, or the
    :class:`SolverError` one of them raised: computed once, for the coarse pass of a small region
    and the trace."""
    n = len(lin)
    out = {}
    for a in junctions:
        try:
            out[a] = [list(_end_state(geom, lin[a], 1, slope=False)), list(_end_state(geom, lin[(a + 1) % n], 0, slope=False))]
        except SolverError as exc:
            out[a] = exc
    return out


def _arc(geom, lin, a, st, tol_abs):
    """``(theta, y, xy, forces)`` of the SSS arc at junction ``a`` (end states ``st`` of
    :func:`_end_states`): :func:`.sss.trace_arc`, which returns the two end states as they are when
    the chord between them is within ``tol_abs`` (the sag of the supporting lines at its ends); that
    case is answered here, before the slopes the trace would need are computed (most arcs of a
    coarse tolerance)."""
    (t0, y0, xa, fa, _), (t1, y1, xb, fb, _) = st
    while t1 <= t0:
        t1 += 2 * np.pi
    T = np.array([t0, t1])
    XY = np.array([xa, xb], dtype=float)
    if _sss._sag_all(XY, T)[0] <= tol_abs:
        return T, np.array([y0, y1], dtype=float), XY, np.array([fa, fb], dtype=float)
    n = len(lin)
    for q, (piece, end) in enumerate(((lin[a], 1), (lin[(a + 1) % n], 0))):
        if st[q][4] is _PENDING:
            st[q][4] = _slope(geom, piece, end, st[q])
    return _sss.trace_arc(geom, t0, y0, xa, fa, t1, y1, xb, fb, tol_abs, d0=st[0][4], d1=st[1][4])


#: :func:`_end_state`'s slope when it is left for later (:func:`_slope`).
_PENDING = object()


def _end_state(geom, piece: _Linear, end: int, slope: bool = True):
    """``(theta, y, x, forces, d)`` where an SSS arc leaves (``end = 1``) or reaches (``end = 0``) a
    piece; without ``slope``, ``d`` is :data:`_PENDING` (:func:`_slope` computes it)."""
    x = piece.points[end]
    f = piece.forces[end]
    if piece.kind == "SSI":
        state = (piece.theta, piece.dual, x, f, _PENDING)
    else:
        st = _corner_state(geom, piece, end)
        if st is None:
            raise SolverError(
                f"no SSS arc can start at the end of the two-contact segment on edge {piece.i}-{piece.j}; "
                'the arrangement may be degenerate: use method="numeric"'
            )
        _, y, theta = st
        state = (theta, y, x, f, _PENDING)
    if not slope:
        return state
    return state[:4] + (_slope(geom, piece, end, state),)


def _slope(geom, piece: _Linear, end: int, state):
    """``dy/dtheta`` at an end state of :func:`_end_state` (None where it is not finite)."""
    if piece.kind == "SSI":
        phi = piece.phi.copy()
        k = piece.k
        fk, sk, tk = state[3][k].tolist(), geom.lists[2][k], geom.lists[3][k]
        phi[k] = math.atan2(_f_dot(fk, tk), _f_dot(fk, sk))
        return _sss.ssi_end_derivative(geom, piece.theta, piece.dual, piece.i, piece.j, piece.k, phi)
    d = _sss._derivative(geom, np.array([state[0]]), state[1][None, :])[0]
    return d if all(map(math.isfinite, d.tolist())) else None


def boundary_pieces(contacts: Contacts, *, tol: float = 1e-7):
    """Typed pieces of the boundary of ``R~`` (Theorem 1), counter-clockwise.

    Parameters
    ----------
    contacts : Contacts
        A tame three-contact arrangement.
    tol : float
        Largest distance between the polygon through each piece's points and the curve, relative
        to the size of the region (its largest horizontal extent).

    Returns
    -------
    list of BoundaryPiece, or None when the region is empty

    Raises
    ------
    NotTameError, SolverError
    """
    res = _build(contacts, tol)
    return None if res is None else [p for p, *_ in res]


def _build(contacts: Contacts, tol: float):
    """``[(piece, angles of the outward normals at its points (n,), states)]`` counter-clockwise, or
    None when empty. The angles increase along the boundary (by ``2 pi`` in all); ``states`` (n, 4)
    are a traced SSS arc's dual states (for :mod:`._compact`), None for other pieces.

    The :class:`BoundaryPiece` form of :func:`_build_raw` (for :func:`boundary_pieces`, and the
    oracle of :func:`_region_raw` in the tests)."""
    raw = _build_raw(contacts, tol)
    if raw is None:
        return None
    x0, L, recs = raw
    N = contacts.normals
    return [(_piece_of(rec, x0[:2] + L * rec[4], N), rec[6], rec[7]) for rec in recs]


def _piece_of(rec, pts, N) -> BoundaryPiece:
    """The :class:`BoundaryPiece` of a record of :func:`_build_raw` (its points ``pts`` in metres)."""
    kind, i, j, k, _, forces = rec[:6]
    if kind == "two-contact":
        motion = {"lift": [k], "roll": sorted([i, j]), "slide": []}
        return BoundaryPiece("two-contact", tuple(sorted((i, j))), motion, {}, pts, forces.copy())
    if kind == "SSI":
        motion = {"lift": [], "roll": [k], "slide": sorted([i, j])}
        mid = 0.5 * (forces[0] + forces[1])
        return BoundaryPiece("SSI", (0, 1, 2), motion, _sliding(mid, (i, j), N), pts, forces.copy())
    motion = {"lift": [], "roll": [], "slide": [0, 1, 2]}
    return BoundaryPiece("SSS", (0, 1, 2), motion, _sliding(forces[len(forces) // 2], (0, 1, 2), N), pts, forces)


def _build_raw(contacts: Contacts, tol: float):
    """The boundary as plain records: ``(x0 (3,), L, records)`` or None when empty, with points
    ``x0[:2] + L * p`` in metres of the scaled points ``p``.

    Each record is ``(type, i, j, k, points (n, 2) scaled, forces (n, 3, 3), normal angles (n,),
    states (n, 4) or None)``, counter-clockwise: ``i, j`` the two contacts of a two-contact segment
    (``k`` lifts) or the two sliding contacts of an SSI segment (``k`` rolls); ``-1`` for an SSS
    arc. Its forces are arrays of its own (the result keeps them). A single zero-length two-contact
    segment (the region is a point) has NaN angles.
    """
    _check_input(contacts)
    try:
        ok = math.isfinite(tol) and tol > 0
    except TypeError:
        ok = False
    if not ok:
        raise InputError(f"tol must be a positive number, got {tol!r}")
    geom, x0, L = _compact.scaled_geometry(contacts)
    (p0x, p0y, _), (p1x, p1y, _), (p2x, p2y, _) = geom.lists[0]
    turn = (p1x - p0x) * (p2y - p0y) - (p1y - p0y) * (p2x - p0x)
    if abs(turn) <= 1e-12:  # (the scaled stance has unit size)
        raise NotTameError("the contacts' horizontal projections are collinear", contact=None, margin=None)
    order = [0, 1, 2] if turn > 0 else [0, 2, 1]  # counter-clockwise around the support polygon
    lin, dots = _linear_pieces(geom, order)
    if not lin and dots:
        # only zero-length two-contact segments: the region is that single point (a quasi-flat
        # contact whose neighbours cannot take any load)
        pt, f, i, j, k = dots[0]
        return x0, L, [("two-contact", i, j, k, np.array([pt, pt]), np.array([f, f]), np.full(2, np.nan), None)]
    if not lin:
        # Corollary 4.1: one SSS loop, or nothing. Most such stances have no feasible CoM at all:
        # a Farkas certificate proves it in compiled code (no conic program); failing one, the conic
        # program of the loop's seed decides.
        fast = _kernels.empty_kernel()
        if fast is not None and fast(geom.X, geom.N, geom.S, geom.T, geom.mu, np.empty(4)):
            return None
        # Corollary 4.1: one SSS loop; its size is not known before tracing, so bound the chord
        # error relative to the stance (a region far smaller than the stance is refined further).
        # A first pass at a coarse tolerance measures the region; the second, from the same seed
        # (no second conic program), samples it to ``tol`` of that size.
        loop = _sss.trace_loop(geom, 1e-3)
        if loop is None:
            return None
        T, Y, XY, FF = loop
        size = max(float(np.ptp(XY, axis=0).max()), 1e-9)
        if tol * size < 1e-3:
            T, Y, XY, FF = _sss.trace_loop(geom, tol * size, seed=(T[0], Y[0]))
        XY = np.vstack([XY, XY[:1]])
        FF = np.concatenate([FF, FF[:1]])
        T = np.concatenate([T, T[:1] + 2 * np.pi])
        return x0, L, [("SSS", -1, -1, -1, XY, FF, T, np.vstack([Y, Y[:1]]))]
    n = len(lin)
    # the pieces' end points, as plain floats
    E = [p.points.tolist() for p in lin]
    xs = [e[q][0] for e in E for q in (0, 1)]
    ys = [e[q][1] for e in E for q in (0, 1)]
    size = max(max(xs) - min(xs), max(ys) - min(ys), 1e-9)
    gaps = [math.hypot(E[(a + 1) % n][0][0] - E[a][1][0], E[(a + 1) % n][0][1] - E[a][1][1]) for a in range(n)]
    states = _end_states(geom, lin, [a for a in range(n) if gaps[a] > _JOIN_TOL])
    # arcs of the first pass below, by piece: where its tolerance is within the one asked for
    # (a coarse ``tol``), they are the answer (every interval's sag bound is at most the first
    # pass's tolerance, so at most ``tol_abs``) and are not traced a second time
    first: dict = {}
    if size < 0.25:
        # the linear pieces may cover a small part of the region (the stance has unit size here):
        # measure the region on a coarse pass first, so that the tolerance is relative to it
        pts = [np.array([xs, ys]).T]
        tol_pass = 1e-3 * size
        for a in range(n):
            if gaps[a] <= max(_JOIN_TOL, tol_pass):
                continue
            st = states[a]
            if isinstance(st, SolverError):
                raise st
            first[a] = _arc(geom, lin, a, st, tol_pass)
            pts.append(first[a][2])
        size = max(size, float(np.ptp(np.vstack(pts), axis=0).max()))
        if tol * size < tol_pass:
            first.clear()  # (finer than the first pass: traced again below)
    tol_abs = tol * size
    out = []
    for a in range(n):
        A, B = lin[a], lin[(a + 1) % n]
        out.append((A.kind, A.i, A.j, A.k, A.points, A.forces, np.array([A.theta, A.theta]), None))
        gap = gaps[a]
        if gap <= _JOIN_TOL:
            continue
        st = states[a]
        if not isinstance(st, SolverError):
            (t0, y0, *_), (t1, *_) = st
        else:
            if gap > tol_abs:
                raise st
            t0, t1 = A.theta, B.theta  # (the neighbours' own normals: supporting lines there too)
            y0 = None
        while t1 <= t0:
            t1 += 2 * np.pi
        if gap <= tol_abs:
            # an SSS arc shorter than the tolerance (a mu within a hair of a quasi-flat threshold):
            # the chord between the two known end points is within tolerance of it, if the
            # supporting lines at its ends close a triangle that low over it
            chord = np.array([A.points[1], B.points[0]])
            normals = np.array([t0, t1])
            if y0 is None or _sss._sag_all(chord, normals)[0] <= tol_abs:
                out.append(("SSS", -1, -1, -1, chord, np.array([A.forces[1], B.forces[0]]), normals, None))
                continue
        T, Y, XY, FF = first[a] if a in first else _arc(geom, lin, a, st, tol_abs)
        out.append(("SSS", -1, -1, -1, XY, FF, T, Y))
    return x0, L, out


def analytic_region(contacts: Contacts, *, tol: float = 1e-7) -> Region:
    """The exact region of a tame three-contact arrangement, with its typed boundary (Theorem 1).

    Parameters
    ----------
    contacts : Contacts
        Three contacts forming a tame arrangement (Definition 2).
    tol : float, optional
        Largest distance between the polygon through the boundary points and the true curve,
        relative to the region's size (default ``1e-7``). Every point is an exact support point
        (its forces satisfy eq. 1 and the cone constraints to round-off), so ``inner`` is
        feasible and ``outer`` (the supporting lines at the points) contains the region; the
        Hausdorff distance between them is at most ``tol`` times the size. Far from the origin,
        where world coordinates cannot resolve that (their rounding would add more than a
        twentieth of it), a :class:`~poise.errors.PoiseWarning` says so and ``converged`` is False.

    Returns
    -------
    Region
        ``method = "analytic"``, ``pieces`` counter-clockwise, ``inner`` the polygon through the
        points, ``outer`` the polygon of supporting lines; ``status`` ``"bounded"`` or ``"empty"``.

    Raises
    ------
    NotTameError
        ``k != 3``, collinear contacts, or a contact whose cone crosses the base plane (the message
        names it and the margin, and points to ``method="numeric"``).
    SolverError
        A degenerate arrangement the closed forms could not resolve.

    Examples
    --------
    >>> import poise
    >>> from poise.boundary import analytic_region
    >>> c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.5)
    >>> r = analytic_region(c)
    >>> r.status, [p.type for p in r.pieces], round(r.area, 12)
    ('bounded', ['two-contact', 'two-contact', 'two-contact'], 0.5)
    """
    t_start = time.perf_counter()
    try:
        raw = _build_raw(contacts, tol)
    finally:
        # start-up: the compiled kernel is loaded once this process has done enough analytic work
        _kernels.account(time.perf_counter() - t_start)
    if raw is None:
        return _empty_region(contacts, tol)
    x0, L, recs = raw
    if len(recs) == 1 and recs[0][0] == "two-contact":
        pts = x0[:2] + L * recs[0][4]
        if np.allclose(pts[0], pts[1]):
            pieces = (_piece_of(recs[0], pts, contacts.normals),)
            pt = pts[:1].copy()
            return Region("degenerate", pt, pt.copy(), contacts, method="analytic", pieces=pieces, tol=tol)
    return _resolved(_region_raw(contacts, x0, L, recs, tol), tol)


def _resolved(region: Region, tol: float) -> Region:
    """``region``, said not to reach ``tol`` where world coordinates cannot resolve it.

    Every point is an exact support point rounded to world coordinates, by up to half the spacing
    ``h`` of double-precision numbers there per coordinate, and so is every outer vertex: the
    Hausdorff distance of the two polygons is bounded by ``tol`` times the size plus up to
    ``2 sqrt(2) h``. Far from the origin (a 5 cm region 1e6 m out: ``h`` = 5.8e-11 m, 1.2e-9 of its
    size) that is more than a twentieth of ``tol`` times the size; then a :class:`PoiseWarning` says
    so and ``converged`` is False. (A check on the pieces' end points first, a few microseconds:
    the polygon is measured only where they cannot settle it.)"""
    xy = region.vertices.xy.tolist()
    xs, ys = [p[0] for p in xy], [p[1] for p in xy]
    reach = max(max(map(abs, xs)), max(map(abs, ys)))
    excess = 2.0 * math.sqrt(2.0) * 0.5 * math.ulp(2.0 * reach)
    if excess <= 0.05 * tol * max(max(xs) - min(xs), max(ys) - min(ys)):
        return region  # (the end points alone span enough)
    size = float(np.ptp(np.asarray(region.inner), axis=0).max())
    if excess <= 0.05 * tol * size:
        return region
    import warnings

    from ..errors import PoiseWarning

    warnings.warn(
        f"tol={tol:g} is below what world coordinates resolve here: the region ({size:.3g} m) lies "
        f"{math.hypot(*region.vertices.xy[0]):.3g} m from the origin, where double-precision numbers are "
        f"{math.ulp(2.0 * reach):.2g} m apart: rounding its points there adds up to {excess / size:.2g} of its "
        f"size to the Hausdorff distance of its polygons; coordinates nearer the origin give a finer answer",
        PoiseWarning,
        stacklevel=5,  # (the caller of poise.region)
    )
    object.__setattr__(region, "converged", False)  # (a region just built, not yet anyone else's)
    return region
