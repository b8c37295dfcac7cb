"""Two frictional contacts in a vertical plane: the planar formula of Prop. 2.2 (paper ref. [42]).

In a vertical plane with horizontal coordinate ``xi`` and vertical coordinate ``zeta``, two point
contacts with planar friction cones (sectors) ``K_1, K_2`` hold a body against gravity. The
feasible CoM region is a vertical strip, given by its horizontal interval. Prop. 2.2 writes it with
the strips ``Pi++ .. Pi--`` spanned by the intersections of the cones ``x_i + K_i`` and their
reflections; here the same interval is computed as the image of the force polygon

    { f_1 in K_1 : e - f_1 in K_2 }        (force balance f_1 + f_2 = e, weight 1)

under the linear map ``xi(f_1) = xi_2 + (xi_1 - xi_2) f_1z - (zeta_1 - zeta_2) f_1x`` (torque
balance), whose extremes lie at the polygon's vertices: that form gives the end points *and* the
forces that hold them, and it covers every case of Prop. 2.2 (including unbounded strips) at once.

The three-contact boundary uses it for the two-contact segments of Theorem 1 (item 1): with the third
force zero, both forces lie in the vertical plane through the two contacts, and the planar cones are
``C_i ∩ V_ij`` (see :func:`two_contact_segment`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError

__all__ = ["PlanarRegion", "planar_two_contact", "two_contact_segment", "TwoContactSegment"]

#: Relative tolerance for "this vector lies in this sector" [rad]; the vertices tested are
#: intersections of the sectors' own rays, so only round-off must be absorbed.
_ANGLE_TOL = 1e-11


@dataclass(frozen=True, eq=False)
class PlanarRegion:
    """The feasible CoM strip of two frictional contacts in a vertical plane.

    Attributes
    ----------
    status : str
        ``"bounded"``, ``"unbounded"`` or ``"empty"``.
    interval : ndarray, shape (2,)
        ``[xi_min, xi_max]`` of the horizontal CoM coordinate [m] (``±inf`` when unbounded,
        ``nan`` when empty).
    forces : ndarray, shape (2, 2, 2)
        ``forces[end, contact]`` = ``(f_xi, f_zeta)`` holding the CoM at ``interval[end]``, for unit
        weight (``nan`` for an infinite end).
    """

    status: str
    interval: np.ndarray
    forces: np.ndarray


def _sector(normal: np.ndarray, mu: float):
    """Center angle and half-angle of a planar cone given by its normal and friction coefficient."""
    return float(np.arctan2(normal[1], normal[0])), float(np.arctan(mu))


def _in_sector(v, center: float, half: float) -> bool:
    if math.hypot(v[0], v[1]) <= 1e-14:
        return True
    if half < 0:  # the cone is {0}
        return False
    d = math.atan2(v[1], v[0]) - center
    d = (d + math.pi) % (2 * math.pi) - math.pi
    return abs(d) <= half + _ANGLE_TOL


def _rays(center: float, half: float):
    if half < 0:
        return []
    return [(math.cos(center + s * half), math.sin(center + s * half)) for s in (-1.0, 1.0)]


def _planar_ends(pts, sectors):
    """Core of Prop. 2.2 with sectors given as ``(center, half_angle)``; ``half < 0`` means ``{0}``.

    Plain floats: this runs three times per three-contact boundary, where numpy's per-call cost
    would dominate. Returns None when empty, else the two ends ``(xi, forces)``, ``forces`` the
    pair ``((f_1xi, f_1zeta), (f_2xi, f_2zeta))`` or None at an infinite end.
    """
    (c1, h1), (c2, h2) = sectors
    (x1, z1), (x2, z2) = (float(pts[0][0]), float(pts[0][1])), (float(pts[1][0]), float(pts[1][1]))
    e = (0.0, 1.0)
    # xi(f1) = xi_2 + g . f1 with g = (-(zeta_1 - zeta_2), xi_1 - xi_2)
    g = (-(z1 - z2), x1 - x2)
    cand = []
    if _in_sector(e, c2, h2):
        cand.append((0.0, 0.0))  # f1 = 0, f2 = e
    if _in_sector(e, c1, h1):
        cand.append(e)  # f1 = e, f2 = 0
    r1s, r2s = _rays(c1, h1), _rays(c2, h2)
    for ra in r1s:
        for rb in r2s:
            # t ra + s rb = e, t, s >= 0: f1 = t ra on the boundary of K1, f2 = s rb on that of K2
            det = ra[0] * rb[1] - ra[1] * rb[0]
            if abs(det) < 1e-14:
                continue
            t = (e[0] * rb[1] - e[1] * rb[0]) / det
            s_ = (ra[0] * e[1] - ra[1] * e[0]) / det
            if t >= -1e-14 and s_ >= -1e-14:
                t = max(t, 0.0)
                cand.append((t * ra[0], t * ra[1]))
    # recession directions of the force polygon: K1 ∩ (-K2)
    lo_inf = hi_inf = False
    rec = [r for r in r1s if _in_sector((-r[0], -r[1]), c2, h2)] + [
        (-r[0], -r[1]) for r in r2s if _in_sector((-r[0], -r[1]), c1, h1)
    ]
    for r in rec:
        slope = g[0] * r[0] + g[1] * r[1]
        if slope > 1e-14:
            hi_inf = True
        elif slope < -1e-14:
            lo_inf = True
    if not cand:
        return None
    vals = [x2 + g[0] * f[0] + g[1] * f[1] for f in cand]
    ilo = min(range(len(vals)), key=vals.__getitem__)
    ihi = max(range(len(vals)), key=vals.__getitem__)
    ends = []
    for inf, idx, sgn in ((lo_inf, ilo, -1.0), (hi_inf, ihi, 1.0)):
        if inf:
            ends.append((sgn * math.inf, None))
        else:
            f = cand[idx]
            ends.append((vals[idx], (f, (e[0] - f[0], e[1] - f[1]))))
    return ends


def _planar_from_sectors(pts, sectors) -> PlanarRegion:
    """:func:`_planar_ends` as a :class:`PlanarRegion`."""
    ends = _planar_ends(pts, sectors)
    if ends is None:
        return PlanarRegion("empty", np.full(2, np.nan), np.full((2, 2, 2), np.nan))
    forces = np.full((2, 2, 2), np.nan)
    for end, (_, f) in enumerate(ends):
        if f is not None:
            forces[end] = f
    status = "bounded" if all(f is not None for _, f in ends) else "unbounded"
    return PlanarRegion(status, np.array([v for v, _ in ends]), forces)


def planar_two_contact(points, normals, mu) -> PlanarRegion:
    """Feasible CoM strip of a body held by two frictional contacts in a vertical plane (Prop. 2.2).

    Parameters
    ----------
    points : array_like, shape (2, 2)
        Contact positions ``(xi, zeta)`` [m]: horizontal, vertical (up).
    normals : array_like, shape (2, 2)
        Contact normals into the body (normalized on input).
    mu : float or array_like of shape (2,)
        Friction coefficients ``> 0``.

    Returns
    -------
    PlanarRegion
        Its ``interval`` is the horizontal extent of the feasible CoM strip; ``forces`` hold the
        two ends. The contacts need not point upward: a strip outside the contacts, or an
        unbounded one, comes out as such (the ``(Pi+- ∪ Pi-+) ∩ complement(Pi)`` part of eq. 3).

    Raises
    ------
    InputError
        Wrong shapes, non-finite values, a zero normal or ``mu <= 0``.

    Examples
    --------
    Two flat contacts 1 m apart with any friction: the strip is the segment between them.

    >>> r = planar_two_contact([[0, 0], [1, 0]], [[0, 1], [0, 1]], 0.5)
    >>> r.status, r.interval.tolist()
    ('bounded', [0.0, 1.0])
    """
    pts = np.asarray(points, dtype=float)
    nrm = np.asarray(normals, dtype=float)
    if pts.shape != (2, 2):
        raise InputError(f"points must have shape (2, 2), got {pts.shape}")
    if nrm.shape != (2, 2):
        raise InputError(f"normals must have shape (2, 2), got {nrm.shape}")
    mu_arr = np.broadcast_to(np.asarray(mu, dtype=float), (2,)) if np.ndim(mu) == 0 else np.asarray(mu, dtype=float)
    if mu_arr.shape != (2,):
        raise InputError(f"mu must be a number or have shape (2,), got shape {mu_arr.shape}")
    if not (np.isfinite(pts).all() and np.isfinite(nrm).all() and np.isfinite(mu_arr).all()):
        raise InputError("points, normals and mu must be finite numbers")
    if (mu_arr <= 0).any():
        raise InputError(f"mu must be > 0, got {mu_arr.tolist()}")
    nn = np.linalg.norm(nrm, axis=1)
    if (nn < 1e-12).any():
        raise InputError(f"normals must be nonzero, got {nrm.tolist()}")
    nrm = nrm / nn[:, None]
    return _planar_from_sectors(pts, [_sector(nrm[i], mu_arr[i]) for i in range(2)])


@dataclass(frozen=True, eq=False)
class TwoContactSegment:
    """The two-contact segment of Theorem 1 (item 1) on the support-polygon edge ``x~_i x~_j``.

    Attributes
    ----------
    i, j : int
        The contacts carrying the weight; the third one lifts.
    points : ndarray, shape (2, 2)
        End points [m], ordered from ``x~_i`` towards ``x~_j`` (``(0, 2)`` when empty).
    forces : ndarray, shape (2, 3, 3)
        Contact forces at the two ends (unit weight), all three contacts (the third is zero).
    """

    i: int
    j: int
    points: np.ndarray
    forces: np.ndarray


def two_contact_segment(points3, normals3, mu3, i: int, j: int) -> TwoContactSegment:
    """Two-contact segment on edge ``x~_i x~_j`` of a three-contact arrangement (Theorem 1, item 1).

    With ``f_k = 0``, torque balance about the line ``x_i x_j`` puts both forces in the vertical
    plane ``V_ij`` through the two contacts. ``C_i ∩ V_ij`` is a sector with axis the projection
    of ``n_i`` onto ``V_ij`` (length ``rho``) and half-angle ``arccos(cos(atan mu) / rho)``, or
    only ``{0}`` when ``V_ij`` misses the cone's interior; Prop. 2.2 then gives the segment.

    Parameters
    ----------
    points3, normals3 : ndarray, shape (3, 3)
        Contact points [m] and unit normals.
    mu3 : ndarray, shape (3,)
    i, j : int
        The edge's contacts (0-based).

    Returns
    -------
    TwoContactSegment
    """
    pts = np.asarray(points3, dtype=float).tolist()
    nrm = np.asarray(normals3, dtype=float).tolist()
    mus = np.asarray(mu3, dtype=float).tolist()
    seg = _two_contact_f(pts, nrm, mus, i, j)
    if seg is None:
        return TwoContactSegment(i, j, np.zeros((0, 2)), np.zeros((0, 3, 3)))
    ends, forces = seg
    return TwoContactSegment(i, j, np.array(ends), np.array(forces))


def _two_contact_f(X, N, mu, i: int, j: int):
    """:func:`two_contact_segment` on nested lists: ``(ends (2 x 2), forces (2 x 3 x 3))`` or None."""
    xi, xj = X[i], X[j]
    hx, hy = xj[0] - xi[0], xj[1] - xi[1]
    hn = math.hypot(hx, hy)
    hx, hy = hx / hn, hy / hn
    pts2 = ((hx * xi[0] + hy * xi[1], xi[2]), (hx * xj[0] + hy * xj[1], xj[2]))
    sectors = []
    for c in (i, j):
        n = N[c]
        px, pz = n[0] * hx + n[1] * hy, n[2]
        rho = math.hypot(px, pz)
        cos_gamma = 1.0 / math.sqrt(1.0 + mu[c] ** 2)
        if rho <= cos_gamma * (1 + 1e-14) or rho == 0:
            sectors.append((0.0, -1.0))
        else:
            # half-angle arccos(cos_gamma / rho), written to stay accurate when it is small
            half = math.atan2(math.sqrt(max(rho * rho - cos_gamma * cos_gamma, 0.0)), cos_gamma)
            sectors.append((math.atan2(pz, px), half))
    res = _planar_ends(pts2, sectors)
    if res is None:
        return None
    # tame arrangements keep the strip between the contacts (Prop. 3.1); clip round-off.
    # (an infinite end cannot occur there either: it is clipped to the contact, with no forces)
    lo_x, hi_x = pts2[0][0], pts2[1][0]
    ends, forces = [], []
    for val, f in res:
        a = min(max(val, lo_x), hi_x) - lo_x
        ends.append([xi[0] + a * hx, xi[1] + a * hy])
        fe = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
        for slot, c in enumerate((i, j)):
            f2 = f[slot] if f is not None else (math.nan, math.nan)
            fe[c] = [f2[0] * hx, f2[0] * hy, f2[1]]
        forces.append(fe)
    return ends, forces
