"""Accelerations and pushes: the region and the point test under an effective gravity ``g - a``.

A body of mass ``m`` whose CoM accelerates by ``a`` [m/s^2] while a force ``W d`` (``d`` in units of
the weight ``W = m g0``) pushes at its CoM needs contact forces with

    sum_i f_i = W F,        sum_i x_i x f_i (+ sum_i tau_i n_i) = c x (W F),
    F = e + a / g0 - d      (the effective load, in units of the weight; static: F = e)

which is eq. 1 with ``e`` replaced by ``F``. Its solution set in ``c`` is a cylinder along ``F``
(Prop. 2.1's prism, tilted). In a frame turned by the rotation ``R`` with ``R F / |F| = e`` the
problem *is* eq. 1 for the turned contacts and the weight ``|F| W``, so every method of poise applies
unchanged there: the numeric projection, the point test and, for a tripod that is tame relative to
that frame (Definition 2 with ``e`` replaced by ``F / |F|``), Or and Rimon's Theorem 1. Force limits,
given in units of ``W``, become ``max_normal_force / |F|`` in units of the turned weight.

The world's answer is the cylinder's cross-section at the height ``com_height = h``: a world CoM
``(p, h)`` maps to the turned horizontal position ``q = (R (p, h))_xy = A p + b`` with
``A = R[:2, :2]``, ``b = h R[:2, 2]``, and ``det A = F_z / |F| != 0``. The world region is the
preimage of the turned one under this affine map, which carries inner polygons to inner polygons,
outer to outer, support lines to support lines and boundary pieces to boundary pieces.

Disturbances: for a fixed CoM the set of loads ``F`` it can hold is convex (the conditions are
jointly linear in the forces and ``F``, the cones and limits convex), so holding against every force
in the hull of ``d_1..d_m`` is holding against each vertex: the region is the intersection of the
vertices' regions, certified as the intersection of their inner (inside) and outer (outside) polygons.
"""

from __future__ import annotations

import numpy as np

from . import _polygon
from .contacts import Contacts, _as_float_array
from .errors import InputError
from .region import BoundaryPiece, Region, SupportPoint

__all__ = ["STANDARD_GRAVITY", "effective_loads", "rotation_to_vertical", "LoadFrame", "region_under_loads",
           "equilibrium_under_loads"]

#: The magnitude ``g0`` of gravity [m/s^2] unless a ``gravity`` keyword says otherwise.
STANDARD_GRAVITY = 9.81

#: An effective load whose vertical part is below this fraction of its size has no horizontal
#: cross-section (its cylinder is horizontal).
_MIN_VERTICAL = 1e-6


def _vector(name: str, value, shape: tuple, text: str) -> np.ndarray:
    arr = _as_float_array(name, value, text)
    if arr.shape != shape:
        raise InputError(f"{name} must have shape {text}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise InputError(f"{name} must be finite numbers, got {arr.tolist()}")
    return arr


def effective_loads(acceleration=None, disturbances=None, gravity: float = STANDARD_GRAVITY) -> np.ndarray:
    """The effective loads ``F = e + a / g0 - d`` the contacts must supply, in units of the weight.

    Parameters
    ----------
    acceleration : array_like, shape (3,), optional
        CoM acceleration ``a`` [m/s^2] in the world frame (z up). Default zero.
    disturbances : array_like, shape (m, 3), optional
        Forces ``d_j`` applied at the CoM, in units of the weight [-]. Default none.
    gravity : float
        ``g0`` [m/s^2], the magnitude of gravity (default :data:`STANDARD_GRAVITY`).

    Returns
    -------
    ndarray, shape (m, 3)
        One load per disturbance vertex (one row without disturbances).

    Raises
    ------
    InputError
        Bad shapes or values, or a load without vertical part (the contacts would have to hold the
        body against a horizontal or vanishing effective gravity).
    """
    try:
        g0 = float(gravity)
    except (TypeError, ValueError):
        raise InputError(f"gravity must be a positive number [m/s^2], got {gravity!r}") from None
    if not (np.isfinite(g0) and g0 > 0):
        raise InputError(f"gravity must be a positive number [m/s^2], got {gravity!r}")
    a = np.zeros(3) if acceleration is None else _vector("acceleration", acceleration, (3,), "(3,) [m/s^2]")
    if disturbances is None:
        d = np.zeros((1, 3))
    else:
        d = _as_float_array("disturbances", disturbances, "(m, 3)")
        if d.ndim == 1 and d.shape == (3,):
            d = d[None, :]
        if d.ndim != 2 or d.shape[1] != 3 or len(d) == 0:
            raise InputError(f"disturbances must have shape (m, 3) with m >= 1 (forces in units of the weight), got {d.shape}")
        if not np.isfinite(d).all():
            raise InputError("disturbances must be finite numbers")
    loads = np.array([0.0, 0.0, 1.0]) + a / g0 - d
    size = np.linalg.norm(loads, axis=1)
    bad = np.abs(loads[:, 2]) <= _MIN_VERTICAL * np.maximum(size, 1e-300)
    if bad.any():
        j = int(np.flatnonzero(bad)[0])
        raise InputError(
            f"the effective load F = e + a/g - d = {loads[j].tolist()} (units of the weight) has no vertical part: "
            "the feasible set is a horizontal cylinder with no cross-section at a height; reduce the "
            "acceleration or the disturbance"
        )
    return loads


def rotation_to_vertical(u) -> np.ndarray:
    """The rotation ``R`` (3, 3) of least angle with ``R u / |u| = e``; exactly the identity when
    ``u`` is vertical and points up. A turn by pi about the x axis when it points down."""
    u = np.asarray(u, dtype=float)
    u = u / np.linalg.norm(u)
    if u[0] == 0.0 and u[1] == 0.0:
        return np.eye(3) if u[2] > 0 else np.diag([1.0, -1.0, -1.0])
    # Rodrigues: axis u x e, cos = u . e
    axis = np.array([u[1], -u[0], 0.0])
    s = np.linalg.norm(axis)
    axis /= s
    c = u[2]
    kx = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)


class LoadFrame:
    """The turned frame of one effective load: contacts, the affine map of CoM positions, forces.

    Parameters
    ----------
    contacts : Contacts
        The stance in the world frame.
    load : array_like, shape (3,)
        The effective load ``F`` in units of the weight (see :func:`effective_loads`).
    com_height : float or None
        The CoM's world height ``h`` [m]; needed unless ``F`` is vertical.

    Attributes
    ----------
    rotation : ndarray, shape (3, 3)
        ``R`` with ``R F / |F| = e``.
    scale : float
        ``|F|``: the turned problem's weight in units of ``W``.
    contacts : Contacts
        The turned contacts (``R x_i``, ``R n_i``), force limits divided by ``|F|``.
    a, b : ndarray, shapes (2, 2) and (2,)
        World ``p`` -> turned ``q = a @ p + b`` (horizontal CoM positions at height ``h``).
    """

    def __init__(self, contacts: Contacts, load, com_height):
        load = np.asarray(load, dtype=float)
        self.world = contacts
        self.load = load
        self.scale = float(np.linalg.norm(load))
        self.rotation = rot = rotation_to_vertical(load)
        self.vertical = bool(load[0] == 0.0 and load[1] == 0.0 and load[2] > 0)
        if com_height is None and not self.vertical:
            raise InputError(
                f"com_height [m, world z] is required: the effective gravity (load {load.tolist()} in units of the "
                "weight) is not vertical, so the feasible CoM set is an oblique cylinder and its cross-section "
                "depends on the height"
            )
        h = 0.0 if com_height is None else float(com_height)
        self.height = h
        self.a = rot[:2, :2].copy()
        self.b = h * rot[:2, 2]
        self._a_inv = np.linalg.inv(self.a)
        fmax = contacts.max_normal_force
        self.contacts = contacts if self.vertical and self.scale == 1.0 else Contacts(
            contacts.points @ rot.T,
            contacts.normals @ rot.T,
            contacts.mu,
            name=contacts.name,
            max_normal_force=None if fmax is None else fmax / self.scale,
            torsional=contacts.torsional,
        )

    # -- world <-> turned ----------------------------------------------------------------------
    def to_turned(self, p) -> np.ndarray:
        """World horizontal CoM positions (..., 2) at height h -> turned ones (..., 2)."""
        return np.asarray(p, dtype=float) @ self.a.T + self.b

    def to_world(self, q) -> np.ndarray:
        """Turned horizontal CoM positions (..., 2) -> world ones at height h (..., 2)."""
        return (np.asarray(q, dtype=float) - self.b) @ self._a_inv.T

    def forces_to_world(self, f) -> np.ndarray:
        """Turned forces (..., 3) for unit turned weight -> world forces for unit weight ``W``."""
        return self.scale * (np.asarray(f, dtype=float) @ self.rotation)

    def line_to_world(self, d, upper):
        """A turned supporting line ``d . q <= upper`` as a world one ``(d_w, upper_w)``, ``d_w`` unit."""
        d = np.asarray(d, dtype=float)
        dw = d @ self.a
        nrm = np.linalg.norm(dw, axis=-1)
        return dw / nrm[..., None], (np.asarray(upper, dtype=float) - d @ self.b) / nrm

    def direction_to_world(self, d) -> np.ndarray:
        """Turned horizontal directions (recession rays) -> world unit directions."""
        w = np.asarray(d, dtype=float) @ self._a_inv.T
        return w / np.linalg.norm(w, axis=-1, keepdims=True)

    def polygon_to_world(self, poly) -> np.ndarray:
        poly = np.asarray(poly, dtype=float).reshape(-1, 2)
        if not len(poly):
            return poly.copy()
        w = self.to_world(poly)
        return w[::-1].copy() if np.linalg.det(self.a) < 0 else w  # keep counter-clockwise

    def region_to_world(self, reg: Region, box=None) -> Region:
        """The world region at height h from the turned region ``reg`` (see the module's text)."""
        if self.vertical and self.scale == 1.0:
            return reg
        verts = []
        for v in reg.vertices:
            if np.linalg.norm(v.direction) > 0:
                dw, up = self.line_to_world(v.direction, v.upper)
            else:
                dw, up = np.zeros(2), 0.0
            verts.append(SupportPoint(self.to_world(v.xy), dw, float(up), self.forces_to_world(v.forces),
                                      v.lift, v.slide, v.stick))
        if np.linalg.det(self.a) < 0:
            verts.reverse()
        pieces = []
        for p in reg.known_pieces():  # (a numeric region's pieces are not traced for a turned frame)
            pieces.append(BoundaryPiece(
                p.type, p.contacts, p.motion,
                {c: np.asarray(d, dtype=float) @ self.rotation for c, d in p.sliding_directions.items()},
                self.to_world(p.points), self.forces_to_world(p.forces),
                None if p.normals is None else self.line_to_world(p.normals, np.zeros(len(p.normals)))[0],
            ))
        inner, outer = self.polygon_to_world(reg.inner), self.polygon_to_world(reg.outer)
        rays = self.direction_to_world(reg.unbounded_directions) if len(reg.unbounded_directions) else reg.unbounded_directions
        if box is not None and reg.status == "unbounded":
            inner, outer = clip_to_box(inner, box), clip_to_box(outer, box)
        return Region(reg.status, inner, outer, self.world, vertices=tuple(verts), unbounded_directions=rays,
                      box=box if reg.status == "unbounded" else None, method=reg.method, pieces=tuple(pieces),
                      n_solves=reg.n_solves, tol=reg.tol, converged=reg.converged, certified=reg.certified)

    def turned_box(self, box) -> np.ndarray:
        """The turned axis-aligned box that contains the image of a world box."""
        box = np.asarray(box, dtype=float)
        corners = np.array([[box[i, 0], box[j, 1]] for i in (0, 1) for j in (0, 1)])
        q = self.to_turned(corners)
        return np.array([q.min(axis=0), q.max(axis=0)])


# -- convex polygons -------------------------------------------------------------------------------
def _clip_halfplane(poly: np.ndarray, d: np.ndarray, h: float) -> np.ndarray:
    """Sutherland-Hodgman: the part of a convex polygon (n, 2) with ``d . p <= h``."""
    if not len(poly):
        return poly
    s = poly @ d - h
    out = []
    n = len(poly)
    for i in range(n):
        j = (i + 1) % n
        if s[i] <= 0:
            out.append(poly[i])
        if (s[i] < 0 < s[j]) or (s[j] < 0 < s[i]):
            t = s[i] / (s[i] - s[j])
            out.append(poly[i] + t * (poly[j] - poly[i]))
    return np.array(out).reshape(-1, 2)


def clip_to_box(poly, box) -> np.ndarray:
    """A convex polygon (n, 2) clipped to ``[[xmin, ymin], [xmax, ymax]]``."""
    poly = np.asarray(poly, dtype=float).reshape(-1, 2)
    box = np.asarray(box, dtype=float)
    for d, h in (((1, 0), box[1, 0]), ((0, 1), box[1, 1]), ((-1, 0), -box[0, 0]), ((0, -1), -box[0, 1])):
        poly = _clip_halfplane(poly, np.array(d, dtype=float), h)
    return poly


def intersect_convex(p: np.ndarray, q: np.ndarray, *, outer: bool = False) -> np.ndarray:
    """The intersection of two convex counter-clockwise polygons (a polygon, possibly empty).

    ``outer``: the result must contain the intersection (outer polygons). Each edge of ``q`` clips
    along the line through its rounded end points; an edge as short as their rounding (a dense outer
    polygon far from the origin: 1e-12 m at 8.9 km) gives that line a direction wrong by up to
    ``2 eps |a| / |b - a|`` rad, which cut 3e-8 m off a feasible region 1.5 mm across. With
    ``outer`` each line is moved out by that angle times the reach of ``p`` from the edge (so a
    rounding-short edge does not clip at all, and its neighbours bound the result).
    """
    p = np.asarray(p, dtype=float).reshape(-1, 2)
    q = np.asarray(q, dtype=float).reshape(-1, 2)
    if len(q) < 3:
        return np.zeros((0, 2)) if len(q) == 0 or len(p) == 0 else _degenerate_in(q, p)
    eps = np.finfo(float).eps
    for i in range(len(q)):
        a, b = q[i], q[(i + 1) % len(q)]
        e = b - a
        d = np.array([e[1], -e[0]])  # outward normal of a counter-clockwise edge
        nd = np.linalg.norm(d)
        if nd == 0:
            continue
        h = float(d @ a) / nd
        if outer:
            size = max(float(np.abs(a).max()), float(np.abs(b).max()))
            reach = float(np.sqrt(((p - a) ** 2).sum(axis=1).max())) if len(p) else 0.0
            h += 4 * eps * size * (reach / nd + 1.0)
        p = _clip_halfplane(p, d / nd, h)
        if not len(p):
            break
    return p


def _degenerate_in(seg: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """The part of a point or segment inside a convex polygon (or the segment, if poly is one too)."""
    if len(poly) >= 3:
        return intersect_convex(seg, poly) if len(seg) >= 3 else _clip_segment(seg, poly)
    return seg[:0]


def _clip_segment(seg: np.ndarray, poly: np.ndarray) -> np.ndarray:
    pts = seg.copy()
    for i in range(len(poly)):
        a, b = poly[i], poly[(i + 1) % len(poly)]
        e = b - a
        d = np.array([e[1], -e[0]])
        nd = np.linalg.norm(d)
        if nd == 0:
            continue
        d, h = d / nd, float(d @ a) / nd
        s = pts @ d - h
        if (s > 1e-12).all():
            return pts[:0]
        if len(pts) == 2 and (s > 0).any():
            t = s[0] / (s[0] - s[1])
            cut = pts[0] + t * (pts[1] - pts[0])
            pts = np.array([pts[0], cut]) if s[1] > 0 else np.array([cut, pts[1]])
    return pts


def _ray_in_cone(r: np.ndarray, rays: np.ndarray) -> bool:
    """Whether direction ``r`` lies in the recession cone given by ``Region.unbounded_directions``."""
    tol = 1e-9
    if len(rays) == 0:
        return False
    if len(rays) >= 8:
        return True
    if len(rays) == 1:
        return bool(np.linalg.norm(r - rays[0]) <= 1e-6)
    if len(rays) == 2 and rays[0] @ rays[1] < -1 + 1e-9:  # a line (a strip-shaped region): its two rays only
        return bool(min(np.linalg.norm(r - rays[0]), np.linalg.norm(r - rays[1])) <= 1e-6)
    for a, b in zip(rays[:-1], rays[1:]):
        if a[0] * r[1] - a[1] * r[0] >= -tol and r[0] * b[1] - r[1] * b[0] >= -tol and (a + b) @ r > -tol:
            return True
    return False


def intersect_regions(regions, contacts: Contacts) -> Region:
    """The region where every one of ``regions`` holds: inner polygons intersected (certainly
    feasible for every load), outer ones intersected (contains the true intersection)."""
    regions = list(regions)
    if len(regions) == 1:
        return regions[0]
    n_solves = sum(r.n_solves for r in regions)
    common = dict(method="numeric", n_solves=n_solves, tol=max(r.tol for r in regions),
                  converged=all(r.converged for r in regions), certified=all(r.certified for r in regions))
    if any(r.status == "empty" for r in regions):
        return Region("empty", np.zeros((0, 2)), np.zeros((0, 2)), contacts, **common)
    inner, outer = regions[0].inner, regions[0].outer
    for r in regions[1:]:
        inner = intersect_convex(inner, r.inner) if len(inner) else inner
        outer = intersect_convex(outer, r.outer, outer=True) if len(outer) else outer
    if not len(outer):
        return Region("empty", np.zeros((0, 2)), np.zeros((0, 2)), contacts, **common)
    if all(r.status == "unbounded" for r in regions):
        rays = np.array([d for d in regions[0].unbounded_directions
                         if all(_ray_in_cone(d, r.unbounded_directions) for r in regions[1:])]).reshape(-1, 2)
        return Region("unbounded", inner, outer, contacts, unbounded_directions=rays, box=regions[0].box, **common)
    status = "bounded" if _polygon.area(outer) > 0 and _polygon.area(inner) > 0 else ("degenerate" if len(inner) else "bounded")
    if status == "bounded" and common["converged"]:
        # each vertex's region reached its tol, but their intersection is smaller than each, so its
        # relative gap can be larger (5.6e-8 at tol 1e-8 was seen): `converged` says gap <= tol
        a_in, a_out = _polygon.area(inner), _polygon.area(outer)
        common["converged"] = bool(a_in > 0 and (a_out - a_in) / a_in <= common["tol"])
    return Region(status, inner, outer, contacts, **common)


# -- the public entry points' loaded paths ---------------------------------------------------------
def region_under_loads(contacts: Contacts, plain_region, *, acceleration=None, com_height=None, disturbances=None,
                       gravity: float = STANDARD_GRAVITY, tol: float, method: str, **kwargs) -> Region:
    """The region under an acceleration and/or disturbances (see :func:`poise.region`).

    ``plain_region(contacts, tol=..., method=..., **kwargs)`` computes a static region (api's dispatcher).
    """
    h = _height(com_height)
    loads = effective_loads(acceleration, disturbances, gravity)
    frames = [LoadFrame(contacts, f, h) for f in loads]
    box = kwargs.pop("box", None)
    if box is not None:
        from .projection import _check_box

        box = _check_box(box)

    def one(fr: LoadFrame, world_box):
        kw = dict(kwargs)
        if world_box is not None:
            kw["box"] = fr.turned_box(world_box)
        reg = plain_region(fr.contacts, tol=tol, method=method, **kw)
        if reg.status == "unbounded" and world_box is None:
            # clip in the world: turn a world box into the turned frame and compute again
            from .projection import _default_box

            return one(fr, _default_box(contacts))
        return fr.region_to_world(reg, box=world_box)

    regions = [one(fr, box) for fr in frames]
    if len(regions) > 1 and any(r.status == "unbounded" for r in regions) and not all(r.status == "unbounded" for r in regions):
        # clip the unbounded ones to a box around the bounded ones' intersection, so that no part is lost
        common = None
        for r in regions:
            if r.status != "unbounded":
                common = r.outer if common is None else intersect_convex(common, r.outer, outer=True)
        if common is not None and len(common):
            pad = 1e-6 * contacts.scale
            wbox = np.array([common.min(axis=0) - pad, common.max(axis=0) + pad])
            regions = [one(fr, wbox) if r.status == "unbounded" else r for fr, r in zip(frames, regions)]
    return intersect_regions(regions, contacts)


def equilibrium_under_loads(contacts: Contacts, com, plain_equilibrium, *, weight: float, acceleration=None,
                            com_height=None, disturbances=None, gravity: float = STANDARD_GRAVITY):
    """The point test under an acceleration and/or disturbances (see :func:`poise.equilibrium`).

    Returns ``(feasible (n,), forces (n, m, k, 3) [N], torques (n, m, k) [N m], residual dict of (n,))``
    with one witness per load vertex (``m`` = number of disturbances, 1 without).
    """
    from ._conic import cone_residual

    h = _height(com_height)
    loads = effective_loads(acceleration, disturbances, gravity)
    frames = [LoadFrame(contacts, f, h) for f in loads]
    n, k, m = len(com), contacts.k, len(loads)
    feas = np.ones(n, dtype=bool)
    forces = np.full((n, m, k, 3), np.nan)
    torques = np.full((n, m, k), np.nan)
    res = {key: np.zeros(n) for key in ("force", "torque", "cone")}
    c0 = contacts.points.mean(axis=0)
    p = contacts.points - c0
    for j, fr in enumerate(frames):
        r = plain_equilibrium(fr.contacts, fr.to_turned(com), weight=weight * fr.scale)
        ok = np.asarray(r.feasible, dtype=bool)
        feas &= ok
        f_w = fr.forces_to_world(r.forces) / fr.scale  # turned forces are already in newtons
        forces[:, j] = f_w
        tq = r.torques if getattr(r, "torques", None) is not None else np.zeros((n, k))
        torques[:, j] = tq
        # residuals of the world's equations (eq. 1 with the load W F), for the witnesses found
        load = weight * fr.load
        com3 = np.column_stack([com - c0[:2], np.full(n, fr.height - c0[2])])
        fsum = f_w.sum(axis=1) - load
        tau = np.cross(p[None], f_w).sum(axis=1) + np.einsum("nk,kj->nj", np.nan_to_num(tq), contacts.normals)
        tau = tau - np.cross(com3, load[None, :])
        cone = cone_residual(contacts, f_w / weight, tq / weight).max(axis=1) * weight
        for key, val in (("force", np.abs(fsum).max(axis=1)), ("torque", np.abs(tau).max(axis=1)), ("cone", cone)):
            res[key] = np.maximum(res[key], np.where(ok, val, np.nan))
    for key in res:
        res[key] = np.where(feas, res[key], np.nan)
    forces[~feas] = np.nan
    torques[~feas] = np.nan
    return feas, forces, torques, res


def _height(com_height):
    if com_height is None:
        return None
    try:
        h = float(com_height)
    except (TypeError, ValueError):
        raise InputError(f"com_height must be a number [m, world z], got {com_height!r}") from None
    if not np.isfinite(h):
        raise InputError(f"com_height must be a finite number [m, world z], got {com_height!r}")
    return h
