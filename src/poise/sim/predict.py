"""What poise predicts along a ray of the virtual experiment: the crossing, its piece and motion."""

from __future__ import annotations

import numpy as np

from .. import _polygon
from ..contacts import Contacts
from .results import _predicted_seen_form, motion_type  # noqa: F401


def _ray_polygon_distance(poly: np.ndarray, start: np.ndarray, u: np.ndarray) -> float:
    """Largest ``s`` with ``start + s u`` in the convex polygon (start inside) [m]."""
    a, b = _polygon.halfplanes(poly)
    au = a @ u
    slack = b - a @ start
    with np.errstate(divide="ignore", invalid="ignore"):
        cand = np.where(au > 1e-15, slack / np.where(au > 1e-15, au, 1.0), np.inf)
    return float(cand.min())


def _edge_normal(poly: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Outward unit normal of the counter-clockwise polygon's edge nearest to ``p``."""
    best, arg = np.inf, None
    for a, b in zip(poly, np.roll(poly, -1, axis=0)):
        dist = float(_polygon.segment_distance(np.array([a, b]), p[None])[0])
        if dist < best:
            e = b - a
            best, arg = dist, np.array([e[1], -e[0]]) / max(np.linalg.norm(e), 1e-300)
    return arg


def _polyline_distance(points: np.ndarray, p: np.ndarray) -> float:
    pts = np.asarray(points, dtype=float)
    if len(pts) == 1:
        return float(np.linalg.norm(pts[0] - p))
    d = np.inf
    for a, b in zip(pts[:-1], pts[1:]):
        d = min(d, float(_polygon.segment_distance(np.array([a, b]), p[None])[0]))
    return d


def _slide_directions(contacts: Contacts, forces: np.ndarray, sliding) -> dict:
    """Unit direction each sliding contact starts to slide in: against its friction force's
    tangential part (Sec. 4.3), from witness forces (k, 3)."""
    out = {}
    for i in sliding:
        f = np.asarray(forces[i], dtype=float)
        n = contacts.normals[i]
        t = f - (f @ n) * n
        norm = np.linalg.norm(t)
        if norm > 0:
            out[int(i)] = -t / norm
    return out


def _nearest_forces(points: np.ndarray, forces, p: np.ndarray):
    """Witness forces of a piece at its point nearest to ``p``, interpolated linearly between the
    two samples around it (exact on SSI and two-contact segments, where the forces are affine along
    the segment), or None."""
    if forces is None:
        return None
    forces = np.asarray(forces, dtype=float)
    pts = np.asarray(points, dtype=float)
    if forces.ndim != 3 or len(forces) != len(pts) or len(pts) == 0:
        return None
    if len(pts) == 1:
        return forces[0]
    from ..motion import _nearest_on_polyline

    a, t = _nearest_on_polyline(pts, p)
    return (1 - t) * forces[a] + t * forces[a + 1]


def marker_motion(contacts: Contacts, velocities, label_fraction: float) -> dict:
    """The contacts' motion as the simulator's foot markers would label it at the onset.

    From rest the body's displacement at the onset is along its onset twist, so each foot's gap
    (normal) and slip (tangential) displacement are proportional to the normal and tangential parts
    of its velocity. :func:`~poise.sim.simulate` stops when some foot's gap or slip reaches
    ``move_tol`` and labels a foot ``lift`` when its gap exceeds ``label_fraction * move_tol``,
    else ``slide`` when its slip does, else ``stay``; this applies the same rule to the velocities
    (shape (k, 3), any common scale). A foot that leaves its plate at a shallow angle is therefore
    *seen* sliding although it lifts.
    """
    vel = np.asarray(velocities, dtype=float)
    un = np.einsum("ij,ij->i", vel, contacts.normals)
    ut = np.linalg.norm(vel - un[:, None] * contacts.normals, axis=1)
    top = float(max(np.maximum(un, 0.0).max(), ut.max()))
    out = {"lift": [], "slide": [], "stay": []}
    for i in range(contacts.k):
        if top > 0 and un[i] > label_fraction * top:
            out["lift"].append(i)
        elif top > 0 and ut[i] > label_fraction * top:
            out["slide"].append(i)
        else:
            out["stay"].append(i)
    return out


def _merge(active: dict, twist_motion: dict, k: int) -> dict:
    """The loaded contacts as the active set says (roll: stay; slide: slide), the zero-force ones as
    the twist moves them (lift, slide = dragged along the plate, or stay)."""
    out = {"lift": [], "slide": [], "stay": []}
    lift = {int(i) for i in active.get("lift", [])}
    for i in range(k):
        if i in lift:
            key = next(key for key in ("lift", "slide", "stay") if i in twist_motion[key])
        else:
            key = "slide" if i in active.get("slide", []) else "stay"
        out[key].append(i)
    return out


def _twist_prediction(out: dict, contacts: Contacts, at, label_fraction: float | None = None, **kw) -> None:
    """Add the onset twist's motion to a prediction (``twist``, ``twist_motion``,
    ``twist_seen_motion``, ``twist_sliding_directions``).

    The twist used is the unique consistent one, else the nearest kinematic one (status
    ``"inconsistent"``: the contacts stay on their plates, the slip directions miss the friction
    forces), else none (the motions are then None). It decides the zero-force contacts only (lift,
    dragged along the plate, stay); the loaded contacts move as the active set says: where no twist
    is consistent, the nearest one's speeds at loaded contacts are not a prediction."""
    from ..errors import PoiseError
    from ..motion import onset_twist

    out.update(twist=None, twist_motion=None, twist_seen_motion=None, twist_sliding_directions={})
    try:
        tw = onset_twist(contacts, at, **kw)
    except PoiseError:  # e.g. soft-finger contacts: a prediction without a twist is still one
        return
    out["twist"] = tw
    xi = tw.twist if tw.status == "unique" else (tw.nearest if tw.status == "inconsistent" else None)
    if tw.status == "none" and tw.nearest is not None and label_fraction is not None:
        # no rigid twist, but one that presses zero-force feet into their plates slower than the
        # markers' threshold (the soft contacts take that up): the feet it presses are dragged
        vel = tw.nearest[:3] + np.cross(tw.nearest[3:], contacts.points - tw.reference)
        top = float(np.linalg.norm(vel, axis=1).max())
        un = np.einsum("ij,ij->i", vel, contacts.normals)
        lift = list(tw.active["lift"])
        press = float(max(0.0, -un[lift].min())) / top if lift and top > 0 else 0.0
        out["twist_press"] = press
        if press <= label_fraction and tw.violation <= label_fraction * top:
            xi = tw.nearest
    if xi is None:
        return
    active = tw.active
    vel = xi[:3] + np.cross(xi[3:], contacts.points - tw.reference)
    kin = tw.motion if tw.status == "unique" else tw.nearest_motion
    out["twist_motion"] = _merge(active, kin, contacts.k)
    if label_fraction is not None:
        out["twist_seen_motion"] = _merge(active, marker_motion(contacts, vel, label_fraction), contacts.k)
    # slip directions: the twist's where it is exact, and for the feet it drags; a loaded foot's
    # under a twist that is only nearest is not a prediction (the friction force's is kept)
    dirs = {}
    lifted = set(active["lift"])
    for i in out["twist_motion"]["slide"]:
        if tw.status != "unique" and i not in lifted:
            if i in out["sliding_directions"]:
                dirs[int(i)] = np.asarray(out["sliding_directions"][i], dtype=float)
            continue
        v = vel[i] - (vel[i] @ contacts.normals[i]) * contacts.normals[i]
        if np.linalg.norm(v) > 0:
            dirs[int(i)] = v / np.linalg.norm(v)
    out["twist_sliding_directions"] = dirs


def _vertex_type(v) -> str:
    lift, slide = len(v.lift), len(v.slide)
    if lift and not slide:
        return "two-contact"
    if lift and slide:
        return "junction"
    if slide == 3:
        return "SSS"
    if slide == 2:
        return "SSI"
    return "?"


def predict_along_ray(region, start, direction, *, junction_tol: float = 1e-3, label_fraction: float | None = None):
    """Where and how the predicted boundary is crossed along one ray.

    Parameters
    ----------
    region : Region
        From ``poise.region`` (analytic pieces are used when present, else the support points'
        labels).
    start : array_like, shape (2,)
        A point inside the region [m].
    direction : array_like, shape (2,)
        Unit ray direction.
    junction_tol : float
        A hit within this distance [m] of another piece counts as near a junction.
    label_fraction : float, optional
        The simulator's foot-label threshold (:func:`~poise.sim.simulate`); when given,
        ``twist_seen_motion`` is the twist's motion as the foot markers would label it
        (:func:`marker_motion`), else None.

    Returns
    -------
    dict
        ``distance`` [m], ``xy`` (2,), ``type``, ``motion`` (``{"lift","slide","stay"}``),
        ``sliding_directions``, ``near_junction``, ``alternatives`` (motions of nearby pieces),
        and from the onset twist at the hit (:func:`poise.onset_twist`): ``twist``
        (:class:`~poise.motion.OnsetTwist` or None), ``twist_motion`` (the contacts' motion under
        the unique twist, or under the nearest kinematic twist when no twist slides every sliding
        contact against its friction force; None when no twist exists) and
        ``twist_seen_motion`` (the same, labelled by the foot markers' rule) and
        ``twist_sliding_directions`` (contact -> unit slip direction (3,) of that twist).
    """
    start = np.asarray(start, dtype=float)
    u = np.asarray(direction, dtype=float)
    k = region.contacts.k
    dist = _ray_polygon_distance(region.inner, start, u)
    hit = start + dist * u
    out = {
        "distance": dist,
        "xy": hit,
        "type": "?",
        "motion": {"lift": [], "slide": [], "stay": list(range(k))},
        "sliding_directions": {},
        "near_junction": False,
        "alternatives": (),
        "twist": None,
        "twist_motion": None,
        "twist_seen_motion": None,
        "twist_sliding_directions": {},
    }
    pieces = tuple(getattr(region, "pieces", ()) or ())
    if pieces:
        d = np.array([_polyline_distance(p.points, hit) for p in pieces])
        best = int(np.argmin(d))
        piece = pieces[best]
        out["type"] = piece.type
        out["motion"] = _predicted_seen_form(piece.motion, k)
        f_hit = _nearest_forces(piece.points, getattr(piece, "forces", None), hit)
        if f_hit is not None:  # at the hit, not the piece's middle (an SSS curve's directions vary)
            out["sliding_directions"] = _slide_directions(region.contacts, f_hit, out["motion"]["slide"])
        else:
            out["sliding_directions"] = {
                int(c): np.asarray(v, dtype=float) for c, v in piece.sliding_directions.items()
            }
        _twist_prediction(
            out, region.contacts, piece, label_fraction, xy=hit, direction=_edge_normal(region.inner, hit)
        )
        others = [i for i in range(len(pieces)) if i != best and d[i] <= junction_tol]
        out["near_junction"] = bool(others)
        out["alternatives"] = tuple(_predicted_seen_form(pieces[i].motion, k) for i in others)
        return out
    verts = tuple(region.vertices)
    if not verts:
        return out
    xy = np.array([v.xy for v in verts])
    order = np.argsort(np.linalg.norm(xy - hit, axis=1))
    types = [_vertex_type(verts[i]) for i in order]
    chosen = next((i for i, t in zip(order, types) if t not in ("junction", "?")), order[0])
    v = verts[chosen]
    ctype = _vertex_type(v)
    out["type"] = ctype
    out["motion"] = {"lift": sorted(v.lift), "slide": sorted(v.slide), "stay": sorted(v.stick)}
    out["sliding_directions"] = _slide_directions(region.contacts, v.forces, v.slide)
    _twist_prediction(out, region.contacts, v, label_fraction)
    near = [i for i in order if np.linalg.norm(xy[i] - hit) <= junction_tol and _vertex_type(verts[i]) != ctype]
    out["near_junction"] = bool(near)
    alts = []
    for i in near:
        w = verts[i]
        m = {"lift": sorted(w.lift), "slide": sorted(w.slide), "stay": sorted(w.stick)}
        if m not in alts:
            alts.append(m)
    out["alternatives"] = tuple(alts)
    return out
