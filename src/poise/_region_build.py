"""From support answers to a :class:`~poise.region.Region` (private): the inner and outer polygons,
the support points with their contact labels, the empty region, and the checks of a stance's shape
that come before the work (contacts on a line, up to rounding or on a vertical pole).

Shared by the iterative projection (:mod:`poise.projection`) and its compiled fast path
(:mod:`poise._coarse`).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from . import _polygon
from ._conic import contact_states
from ._support import _Support
from .contacts import Contacts
from .errors import PoiseWarning
from .region import Region, SupportPoints


def _figures(contacts: Contacts, tol: float, n_solves=None, gap=None) -> str:
    """The stance's key figures, for warnings and errors a user can send in."""
    p = contacts.points
    tilt = np.degrees(np.arccos(np.clip(contacts.normals[:, 2], -1.0, 1.0)))
    parts = [
        f"k={contacts.k}",
        f"scale {contacts.scale:.3g} m",
        f"{float(np.linalg.norm(p.mean(axis=0))):.3g} m from the origin",
        f"mu {contacts.mu.min():.3g}..{contacts.mu.max():.3g}",
        f"normals up to {tilt.max():.1f} deg from vertical",
        f"tol {tol:g}",
    ]
    if n_solves is not None:
        parts.append(f"{n_solves} solves")
    if gap is not None:
        parts.append(f"gap {gap:.3g}")
    return "stance: " + ", ".join(parts)


def _support_points(contacts, support: _Support, norm, tol_lift, tol_slide) -> SupportPoints:
    """Support points in ccw order (world coordinates), one per distinct position (corners are
    found many times), stacked (the Region's own storage: no per-point objects)."""
    xy = support.xy
    n = len(xy)
    if n == 0:
        return SupportPoints.from_points(())
    step = np.linalg.norm(xy - _polygon.roll1(xy, 1), axis=1)
    keep = step > 1e-9
    if not keep.any():
        keep[0] = True
    idx = np.flatnonzero(keep)
    f = support.forces_at(idx)
    local = support.local[idx]
    if not np.isfinite(local).all():  # (pyramids: no local forces; read them off the world ones)
        from ._conic import to_local

        local = to_local(contacts, f)
    state = contact_states(local.reshape(len(idx), contacts.k, 3), contacts.mu, tol_lift=tol_lift, tol_slide=tol_slide)
    dirs_k = support.dirs[idx]
    upper_k = dirs_k @ norm.center[:2] + norm.length * support.upper[idx]
    return SupportPoints(norm.xy_to_world(xy[idx]), dirs_k, upper_k, f.copy(), state)


#: Contacts off their best-fit line by less than this many units in the last place of their
#: coordinates are collinear up to rounding (see _warn_rounding_collinear).
_ROUNDING_ULPS = 64


def _warn_rounding_collinear(contacts: Contacts, tol: float, collinear: bool | None = None) -> None:
    """Warn before the work when the contacts lie on a line up to the rounding of their coordinates
    (a collinear stance placed far from the origin): the region is then a sliver as wide as that
    rounding, and no certificate can resolve it to a relative gap near ``tol``. (``collinear``:
    ``contacts.is_collinear`` where the caller has it.)"""
    p = contacts.points
    if contacts.k < 2 or (contacts.is_collinear if collinear is None else collinear):
        return
    rel = p - p.mean(axis=0)
    ulp = float(np.spacing(np.abs(p).max()))
    if _clearly_off_a_line(rel, _ROUNDING_ULPS * ulp):
        return
    _, sv, vt = np.linalg.svd(rel, full_matrices=False)
    off = float(np.linalg.norm(rel - np.outer(rel @ vt[0], vt[0]), axis=1).max())
    if off <= _ROUNDING_ULPS * ulp:
        warnings.warn(
            f"the contacts lie on a line up to the rounding of their coordinates (off it by {off:.2g} m, "
            f"{off / ulp:.0f} units in the last place at {np.abs(p).max():.3g} m from the origin): the region "
            f"is a sliver about that wide, and its gap may stop far above tol={tol:g}; express the stance "
            f"near the origin, or make it exactly collinear [{_figures(contacts, tol)}]",
            PoiseWarning,
            stacklevel=3,
        )


def _clearly_off_a_line(rel: np.ndarray, dist: float) -> bool:
    """Whether the points ``rel`` (k, 3), centred on their mean, are certainly farther than ``dist``
    from their best-fit line at some point, without an SVD (a cheap test; False: not known).

    With ``l0 >= l1 >= l2`` the eigenvalues of ``G = rel^T rel``, the squared distances to the
    best-fit line sum to ``l1 + l2``, so the farthest point is at least ``sqrt((l1 + l2) / k)``
    away; and ``M2 = l0 l1 + l0 l2 + l1 l2`` (the sum of G's principal 2 x 2 minors) is at most
    ``trace(G) (l1 + l2)``, so ``l1 + l2 >= M2 / trace(G)``. ``M2`` is trusted only where it is far
    above its rounding (about ``eps trace(G)^2``)."""
    g = rel.T @ rel
    (a, b, c), (_, d, e), (_, _, f) = g.tolist()
    tr = a + d + f
    if not tr > 0:
        return False
    m2 = (a * d - b * b) + (a * f - c * c) + (d * f - e * e)
    if not m2 > 1e-10 * tr * tr:
        return False
    return math.sqrt(m2 / (tr * rel.shape[0])) > 10.0 * dist


def _on_vertical_line(contacts: Contacts) -> bool:
    """Two or more contacts stacked on one vertical line (a pole): their region is not a segment."""
    if contacts.k < 2:
        return False
    xy = contacts.points[:, :2]
    return bool(np.ptp(xy, axis=0).max() <= 1e-9 * max(1.0, float(np.ptp(contacts.points, axis=0).max())))


def _empty(contacts, method, n_solves, tol, **kw):
    return Region("empty", np.zeros((0, 2)), np.zeros((0, 2)), contacts, method=method, n_solves=n_solves, tol=tol, **kw)


def _assemble(contacts, support, norm, status, converged, method, n_solves, tol, labels, box=None, unbounded=None,
              certified=True, max_solves=None):
    cached = getattr(support, "polygons", None)
    if cached is not None and cached[0] == len(support.theta) and status != "degenerate":
        inner_n, outer_n = cached[1], cached[2]
    else:
        inner_n = _polygon.convex_hull_sorted(support.xy) if status != "degenerate" else _polygon.convex_hull(support.xy)
        if status == "degenerate":
            outer_n = inner_n.copy()  # a certified strip of zero width: the segment itself
        else:
            upper = _polygon.raised_bounds(inner_n, support.dirs, support.upper)
            outer_n = _polygon.intersect_halfplanes(support.dirs, upper, inner_n.mean(axis=0))
    # vertices a hair apart (normalized 1e-12) are one vertex: the polygons change by less than that
    inner = norm.xy_to_world(_polygon.drop_repeats(inner_n, 1e-12))
    # (outer vertices only where they coincide: dropping a vertex of a convex polygon cuts a corner,
    # by up to the eps, and the outer polygon must keep containing the region)
    outer = norm.xy_to_world(_polygon.drop_repeats(outer_n, 0.0))
    verts = _support_points(contacts, support, norm, labels[0], labels[1])
    world_short = converged and status != "degenerate" and not _world_gap(inner, outer) <= tol * (1 + 1e-9)
    if world_short:
        # the certified gap reached tol, but the world polygons, rounded to the coordinates'
        # spacing (far from the origin), show a larger one: what the user is given is what counts
        converged = False
    region = Region(
        status if unbounded is None else "unbounded",
        inner,
        outer,
        contacts,
        vertices=verts,
        unbounded_directions=np.zeros((0, 2)) if unbounded is None else unbounded,
        box=box,
        method=method,
        # a bounded exact-cone region of point contacts traces its typed pieces when first asked for
        pieces=None if (method == "numeric" and status == "bounded" and unbounded is None
                        and contacts.point_contact_model) else (),
        n_solves=n_solves,
        tol=tol,
        converged=converged,
        certified=certified,
    )
    if not converged:
        floor = getattr(support, "floor", None)
        why = (_why_world_short(norm, inner, inner_n) if world_short
               else f"the gap is at this region's double-precision floor (about {floor:.2g})" if floor is not None and floor > tol
               else f"the solve limit (max_solves={max_solves}) was reached" if max_solves is not None and n_solves >= max_solves
               else "the gap stopped shrinking")
        warnings.warn(
            f"the region did not reach tol={tol:g}: {why}; its certified gap {region.gap:.3g} is reported in "
            f"Region.gap [{_figures(contacts, tol, n_solves, region.gap)}]",
            PoiseWarning,
            stacklevel=3,
        )
    return region


def _world_gap(inner: np.ndarray, outer: np.ndarray) -> float:
    """:attr:`Region.gap` of the world polygons ``inner`` and ``outer`` (``inf`` without area)."""
    a_in = abs(_polygon.area(inner))
    return (abs(_polygon.area(outer)) - a_in) / a_in if a_in > 0 else math.inf


def _world_spacing(norm, xy) -> float:
    """The spacing of double-precision numbers at the world coordinates of the points ``xy``
    (normalized) [m]: the resolution of the region's world polygons."""
    reach = float(np.abs(norm.center[:2]).max()) + norm.length * float(np.abs(xy).max(initial=0.0))
    return float(np.spacing(reach))


def _why_world_short(norm, inner: np.ndarray, inner_n: np.ndarray) -> str:
    """Why the polygons as given show a larger gap than the certified one: the rounding of their
    vertices to world coordinates (far from the origin), or that of the area sums over very many
    vertices (about ``n eps`` relative: :func:`poise._polygon.area`), whichever is the larger.
    ``inner``: the world polygon; ``inner_n``: the same, normalized."""
    a_in = abs(_polygon.area(inner))
    perimeter = float(np.linalg.norm(inner - np.roll(inner, 1, axis=0), axis=1).sum())
    spacing = _world_spacing(norm, inner_n)
    coords = 0.5 * spacing * perimeter / a_in
    sums = 2.0 * len(inner) * np.finfo(float).eps
    if coords >= sums:
        return (f"its world coordinates, {float(np.hypot(*norm.center[:2])):.3g} m from the origin, are {spacing:.2g} m "
                f"apart, which moves its polygons' relative gap by up to about {coords:.2g}")
    return (f"the area sums over its {len(inner)} inner vertices round by about {sums:.2g} relative, "
            "more than the room the certified gap left below tol")
