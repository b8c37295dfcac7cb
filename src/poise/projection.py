"""The feasible CoM region for any number of contacts: certified iterative projection.

Bretl & Lall's iterative projection (the paper's refs [5, 6]) with exact Coulomb cones. The
support function ``h(d) = max d . (x, y)`` over all balancing forces (MATH.md, "Numerics for any
k") is one second-order-cone program per direction ``d``:

* its maximizer is a feasible CoM with witness forces: the hull of the maximizers is the **inner**
  polygon (every point of it is feasible, since ``R~`` is convex, Prop. 2.1);
* a dual-feasible point bounds ``h(d)`` from above: the half-planes ``d . p <= h_upper(d)``
  intersect in the **outer** polygon, which contains ``R~``.

Directions are added where the gap between the two polygons is largest, in batches, until
``(area_outer - area_inner) / area_inner <= tol``. Straight pieces of the boundary (most of it)
close with one query each; curved pieces need more.

The same engine, fed m-sided pyramids instead of cones, solves linear programs with HiGHS and
brackets the exact region from inside (inscribed pyramids) and outside (circumscribed ones).
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from . import _polygon, _polygon_kernel
from ._conic import (
    label_forces,
    solver_failure,
)
from ._oracle import LABEL_TOL_LIFT, LABEL_TOL_SLIDE, _Batch, _ExactOracle, _oracle
from ._recession import _recession_rays
from ._start_kernel import fill_gaps_fast, plainly_spread_fast
from ._region_build import (
    _ROUNDING_ULPS,
    _assemble,
    _clearly_off_a_line,
    _empty,
    _figures,
    _on_vertical_line,
    _warn_rounding_collinear,
    _world_spacing,
)
from ._support import _ask, _edge_gaps, _even_steps, _level, _nearest, _seeds, _Support, _Unbounded
from .contacts import Contacts, _clearly_not_collinear
from .errors import InputError, PoiseWarning, SolverError
from .region import Region, SupportPoint

__all__ = ["project", "default_max_solves", "LABEL_TOL_LIFT", "LABEL_TOL_SLIDE", "DEFAULT_BOX_FACTOR"]

#: Unbounded regions are clipped to a square box of this many stance sizes around the contacts.
DEFAULT_BOX_FACTOR = 10.0

_INITIAL_DIRECTIONS = 8
#: The closed-form start splits every open angular gap wider than ``2 pi / _FILL_DIRECTIONS``.
_FILL_DIRECTIONS = 8
#: The fixed start's first direction [rad]: not axis-aligned, where flat, axis-aligned stances tie.
_OFFSET = 0.1234
#: Share of the allowed gap (tol * area) that edges on smooth pieces are refined to in one go.
_SMOOTH_SHARE = 0.5
_MAX_PIECES = 256
_STAGE = 100.0
#: Rounds aiming at a relative gap of at least _COARSE aim at this share of it (the allocation of a
#: round is an estimate: aiming at tol itself often leaves a last round of two or three queries).
_AIM_COARSE = 0.5
_COARSE = 1e-3
#: Below this tol, interior-point answers are refined by Newton steps (see _ExactOracle._refine).
_REFINE_BELOW = 1e-8
#: Edges between directions closer than this [rad] are not split evenly again; they get only the
#: query along their inner edge's normal, when it falls strictly inside (a straight piece whose two
#: ends were found a hair either side of its normal: the triangle it leaves is about
#: ``length^2 * angle / 8``, 3e-9 for a normalized length 0.5 at 5e-8 rad, above tol 1e-8).
_MIN_QUERY_ANGLE = 2e-7
#: Junction edges (contacts in different states at the two ends) whose gap is far above their
#: share of the budget are also split evenly into at most this many pieces (1: Bretl's normal only).
_JUNCTION_SPLIT = 4
#: ... only in rounds aiming at a relative gap below this.
_JUNCTION_SPLIT_BELOW = 1e-3
#: Share of the line budget (see _set_precision) that polishing a support point with a cheap
#: interior point (the mean of the answers) may cost it, instead of a friction-reserve solve.
_POLISH_SHARE = 1e-2
#: The exact polygons are computed when the cheap gap is at most this many times the target. On
#: 425 confirmations (40 wide stances each of k = 4, 6, 8 at tol 1e-2 and 1e-6) the cheap gap was
#: 0.78 to 1.002 times the exact one, and no confirmation with a cheap gap above 1.5 times the
#: target passed; a cheap gap that overstates the exact one by more than this costs one round, never
#: a wrong answer (what is reported is always the exact polygons' gap).
_CONFIRM_BELOW = 1.25
#: Stop when this many rounds in a row have not cut the gap 2 % below its best so far.
_STALL_ROUNDS = 10
#: ... or when, at the oracle's finest precision, the last ``_STALL_SOLVES``-fold increase of the
#: solves (from at least ``_STALL_MIN_SOLVES``) has not halved the gap's best: refinement divides
#: the gap by about the square of that factor on a curved piece (16) and closes a straight piece or
#: a corner at once, so a gap that falls this slowly is held by its lines' own slack (certificates
#: loose by far more than the region is wide: a stance without friction reserve, tests/
#: test_idle_contacts.py), which further queries at the same precision do not remove.
_STALL_SOLVES = 4
_STALL_MIN_SOLVES = 16
#: ... or, on contacts collinear up to the rounding of their coordinates (a collinear stance far
#: from the origin, warned by :func:`poise._region_build._warn_rounding_collinear`), after this many
#: rounds: the region is a sliver as wide as that rounding, which holds the gap from the first
#: rounds on (one or two queries each, near the sliver's two ends), and ten rounds of nothing cost
#: more than the whole region did.
_STALL_ROUNDS_SLIVER = 3


def default_max_solves(tol: float) -> int:
    """The default cap on support queries for a relative area gap ``tol``.

    A boundary that is curved all round (three sliding contacts) closes like a circle's polygons:
    ``n`` directions leave a relative gap of about ``(pi / n)^2``, so ``tol`` needs about
    ``pi / sqrt(tol)`` of them, and the uneven allocation up to twice that. The cap is
    ``max(5000, 8 / sqrt(tol))``: 5000 down to tol 2.6e-6, 25,300 at 1e-7, 80,000 at 1e-8. Straight
    pieces and corners close with one query each, so most regions use far fewer.
    """
    return int(max(5000, np.ceil(8.0 / np.sqrt(tol))))


def _unit(theta):
    return np.array([np.cos(theta), np.sin(theta)])


#: A stance whose best friction reserve is below this (unit weight) holds no CoM with margin: when
#: the support programs stall there, the region is reported empty (it is at most a point).
_EDGE_RESERVE = 1e-7
#: Zero area (normalized units: the stance has size 1).
_TINY_AREA = 1e-14
#: A strip this thin (normalized) between two certified lines is a segment.
_TINY_WIDTH = 1e-12


#: The slack (normalized) of a line certified in double precision at best: the rounding of
#: ``d . Psi v`` and of the dual bound, a few units of 1e-16, doubled for the inner point.
_FLOOR_SLACK = 1e-15


def _perimeter(xy) -> float:
    """The closed polyline's length (normalized): the Euclidean norms of its steps summed, as
    ``np.linalg.norm(..., axis=1).sum()`` sums them, without its wrappers."""
    step = xy - _polygon.roll1(xy, 1)
    return float(np.add.reduce(np.sqrt(np.add.reduce(step * step, axis=1))))


def _precision_floor(a_in: float, xy, norm=None) -> float:
    """The smallest relative gap double-precision certificates can show for a region of area
    ``a_in`` (normalized) with the boundary through ``xy``: every line is loose by about
    :data:`_FLOOR_SLACK`, so the gap is at least the perimeter times that, over the area.

    With ``norm`` (the oracle's :class:`~poise._conic.Normalization`), also the gap the region's
    world polygons can show: their vertices are rounded to the spacing of double-precision numbers
    at their coordinates (:func:`_world_spacing`), by up to half of it per coordinate: half a
    spacing times the perimeter over the area (the worst case is about three times that, for the
    two polygons together, but the edges' errors mostly cancel). Far from the origin this is the
    larger term: a 7 cm stance 880 km out (spacing 1.2e-10 m) has a thin region of 5e-6 m^2 and
    43 mm of perimeter, floor 5e-7, where its world polygons' gap was measured at 1e-7 to 3e-7
    above the certified one; the certificates' own floor is 1e-9 there."""
    floor = 4.0 * _FLOOR_SLACK
    if norm is not None:
        floor = max(floor, 0.5 * _world_spacing(norm, xy) / norm.length)
    return floor * _perimeter(xy) / max(a_in, 1e-300)


#: Average line slack (normalized) below which interior-point answers are Newton-refined, and
#: below which they are solved with tight tolerances (see _set_precision).
_REFINE_LINE = 3e-9
_TIGHT_LINE = 1e-9


def _set_precision(oracle, tol, a_in, support):
    """Ask the oracle for the precision this round needs.

    The gap is the area between the inner and outer polygons, about the perimeter times the
    average slack of a supporting line past the region (the rounding of its certificate) plus the
    triangles between directions. So ``tol`` needs lines tighter than ``tol * area / perimeter``:
    1e-7 for an ordinary region at tol 1e-6, but 1e-13 for a region of width 1e-5 (normalized) at
    the same tol, far below the 1e-10 of an interior-point answer at its default tolerances. That
    budget, not tol, decides whether the answers are Newton-refined and solved tight; and so do
    the answers themselves: where a line is looser than a tenth of the budget (a dual violation of
    1e-10 costs up to ``1 / kappa`` times that, 1e3 on steep stances with little friction), the
    next precision level is taken, and :func:`_requery` asks those directions again.
    """
    if not hasattr(oracle, "tight"):
        return np.inf
    perim = _perimeter(support.xy)
    need = tol * a_in / perim if perim > 0 else 0.0
    slack = support.upper - np.einsum("ij,ij->i", support.dirs, support.xy)
    loose = slack > 0.1 * need
    level = _level(oracle)
    if need < _REFINE_LINE or (level == 0 and loose.any()):
        oracle.refine = True
    if need < _TIGHT_LINE or (level == 1 and (loose & (support.level == 1)).any()):
        oracle.tight = True
    return need


def _requery(oracle, support: _Support, need: float) -> bool:
    """Ask again, at the oracle's current precision, the directions answered at a coarser one
    whose line is looser than ``need`` (the first answers, before the region's size was known).
    Returns True if any was re-asked."""
    slack = support.upper - np.einsum("ij,ij->i", support.dirs, support.xy)
    redo = np.flatnonzero((support.level < _level(oracle)) & (slack > 0.1 * need))
    if not len(redo):
        return False
    thetas = support.theta[redo].copy()
    support.drop(redo)
    if _ask(oracle, support, thetas) == "infeasible":
        raise solver_failure("support query", "infeasible after feasible")
    return True


#: The precision level of closed-form answers (exact to rounding): never asked again.
_EXACT_LEVEL = 3


def _cheap_outer_area(support: _Support) -> float:
    """The area of the polygon where consecutive supporting lines meet (the refinement's cheap
    outer measure), the tighter of two nearly parallel lines kept (:func:`_polygon.drop_near_parallel`).

    The answers' angles are sorted: lines at one angle (the closed-form start's three answers per
    edge) keep their tightest bound, and where the remaining angles are all apart by more than the
    merge threshold nothing else is dropped (no angles recomputed, no scan)."""
    th, dirs, up = support.theta, support.dirs, support.upper
    if len(th) > 3:
        first = np.ones(len(th), dtype=bool)
        first[1:] = np.diff(th) > 0
        if not first.all():
            starts = np.flatnonzero(first)
            th, dirs, up = th[starts], dirs[starts], np.minimum.reduceat(up, starts)
        if len(th) > 3 and min(float(np.diff(th).min()), th[0] + 2 * np.pi - th[-1]) >= 2 * _polygon.MIN_LINE_ANGLE:
            return _polygon.area(_polygon.consecutive_intersections(dirs, up))
    keep = _polygon.drop_near_parallel(dirs, up, np.arange(len(dirs)))
    return _polygon.area(_polygon.consecutive_intersections(dirs[keep], up[keep]))


def _closed_form_start(oracle):
    """The closed-form start (:mod:`poise._start`) where it applies (exact cones, the paper's
    contact model, no box), else None: the fixed directions then start the refinement."""
    if not hasattr(oracle, "newton") or not _USE_CLOSED_FORM_START:
        return None
    from ._start import closed_form_start

    return closed_form_start(oracle)


def _fill_gaps(start, directions: int = _FILL_DIRECTIONS) -> np.ndarray:
    """Directions [rad] that split evenly every angular gap of the closed-form start wider than
    ``2 pi / _INITIAL_DIRECTIONS``, except between two closed-form answers at the same point (a
    corner of the support polygon that belongs to the region: nothing is left to find there). The
    start then has the fixed start's density where it matters, and refinement no more rounds to go.
    (``directions``: that density, ``2 pi / directions`` [rad]; the fast path's may be coarser.)"""
    # (in Python floats, a few dozen directions: the operations of the numpy formulation, element
    # by element -- ``%`` is ``np.mod``, ``sorted`` a stable sort, the norm summed as numpy sums it)
    two_pi = 2 * np.pi
    t = [a % two_pi for a in start.theta.tolist()] + [a % two_pi for a in start.open_theta.tolist()]
    n_all = len(t)
    if not n_all:
        return _OFFSET + 2 * np.pi * np.arange(_INITIAL_DIRECTIONS) / _INITIAL_DIRECTIONS
    got = fill_gaps_fast(start, directions)
    if got is not None:
        # (compiled once the start's kernel is loaded: the same operations)
        return got
    nan = float("nan")
    xy = start.xy.tolist() + [[nan, nan]] * len(start.open_theta)
    order = sorted(range(n_all), key=t.__getitem__)
    t = [t[i] for i in order]
    xy = [xy[i] for i in order]
    step = two_pi / directions
    out = []
    for a in range(n_all):
        b = a + 1 if a + 1 < n_all else 0
        gap = (t[b] - t[a]) % two_pi if n_all > 1 else two_pi
        dx, dy = xy[b][0] - xy[a][0], xy[b][1] - xy[a][1]
        if math.sqrt(dx * dx + dy * dy) <= 1e-12:  # (False where either is NaN)
            continue
        n = math.ceil(gap / step - 1e-9)
        out.extend(t[a] + gap * j / n for j in range(1, n))
    return np.array(out) if out else np.zeros(0)


#: Start from the closed-form answers (False: the fixed directions, as before; for comparisons).
_USE_CLOSED_FORM_START = True
#: Answer a box-clipped unbounded region's queries by the unclipped program (Newton) where its
#: maximizer lies in the box (:mod:`poise._boxed`; False: every query with the box rows, as before).
_USE_BOXED_NEWTON = True
#: Stop a refinement whose gap falls far slower than its solves grow (:data:`_STALL_SOLVES`; False:
#: only the rounds' stall test, as before; for comparisons and tests).
_USE_SLOW_GAP_STOP = True
#: Stop a rounding sliver's refinement after :data:`_STALL_ROUNDS_SLIVER` rounds without gain (False:
#: after :data:`_STALL_ROUNDS`, as before; for comparisons and tests).
_USE_SLIVER_STALL = True
#: Try the compiled fast path (:mod:`poise._coarse`) first (False: the existing route only; for
#: comparisons and tests).
_USE_FAST_PATH = True


def _slow_gap(history, solves) -> bool:
    """Whether the gap's best so far (``history``, one entry per round, after ``solves`` solves) is
    more than half its best ``_STALL_SOLVES`` times fewer solves ago (from at least
    ``_STALL_MIN_SOLVES``): see :data:`_STALL_SOLVES`."""
    if not _USE_SLOW_GAP_STOP or len(history) < 2:
        return False
    then = [j for j in range(len(history) - 1) if _STALL_MIN_SOLVES <= solves[j] <= solves[-1] / _STALL_SOLVES]
    return bool(then) and min(history) > 0.5 * min(history[: then[-1] + 1])


#: Distance (normalized; the default box is 10 wide) within which a support point is on the box's
#: boundary: the clipped program's points meet the box rows to a few 1e-8.
_ON_BOX = 1e-6


def _on_box(xy, box) -> np.ndarray:
    """Whether each point (n, 2) lies on the boundary of ``box`` ``[[xmin, ymin], [xmax, ymax]]``
    (both normalized), to :data:`_ON_BOX`."""
    return ((np.abs(xy - box[0]) <= _ON_BOX) | (np.abs(xy - box[1]) <= _ON_BOX)).any(axis=1)


def _rounding_sliver(contacts: Contacts) -> bool:
    """Whether the contacts lie on a line up to the rounding of their coordinates, but not exactly
    (the test of :func:`poise._region_build._warn_rounding_collinear`, without its warning)."""
    from ._region_build import _ROUNDING_ULPS, _clearly_off_a_line

    p = contacts.points
    if contacts.k < 2 or contacts.is_collinear:
        return False
    rel = p - p.mean(axis=0)
    ulp = float(np.spacing(np.abs(p).max()))
    if _clearly_off_a_line(rel, _ROUNDING_ULPS * ulp):
        return False
    _, _, vt = np.linalg.svd(rel, full_matrices=False)
    return float(np.linalg.norm(rel - np.outer(rel @ vt[0], vt[0]), axis=1).max()) <= _ROUNDING_ULPS * ulp


def _iterate(oracle, tol: float, max_solves: int, on_progress=None, support=None):
    """Bretl-Lall refinement with certified polygons, in normalized coordinates.

    Returns ``(support, converged, status)`` with status ``bounded``, ``empty`` or ``degenerate``.

    Each round looks at the edges between consecutive support answers and the triangle each leaves
    between the inner and outer polygons (its gap):

    * an edge whose two ends have their contacts in different states spans a junction between
      boundary pieces (or a corner): it gets one query along its inner edge's normal (Bretl's rule,
      which closes a straight piece or a corner at once);
    * an edge whose ends are in the same states lies on one smooth piece, where splitting into
      ``n`` evenly spaced directions divides the gap by about ``n^2``: it gets its share of the
      remaining budget (the allocation that minimizes the total count, ``n_j ~ g_j^(1/3)``), so
      curved pieces converge in one or two rounds. Those queries are seeded by the two end
      answers and solved by the batched Newton solver where it is available.

    When the solve limit cuts a round short, the queries of the edges with the largest gaps go first.

    With ``support`` (the answers of :func:`poise._coarse.fast_start`, the oracle recentred on them)
    the refinement goes on from those instead of starting.
    """
    newton = getattr(oracle, "newton", None)
    if hasattr(oracle, "polish_shift"):
        # before the region's size is known: polished points may move inward by 1e-4 tol (the
        # line budget tol * area / perimeter is about tol / 10 for a region of normalized size 1)
        oracle.polish_shift = _POLISH_SHARE * 1e-2 * tol
    model = getattr(oracle, "model", None)
    k = oracle.contacts.k
    # (exact cones: the world forces follow from the local ones, not stored per answer)
    to_force = model.to_force[:, : 3 * k] if hasattr(oracle, "newton") else None
    resumed = support is not None
    if not resumed:
        support = _Support(k, getattr(oracle, "m", 4), newton.mu if newton is not None else None, to_force)
    start = None if resumed else _closed_form_start(oracle)
    if resumed:
        pass
    elif start is not None:
        if len(start.theta):
            n = len(start.theta)
            known = _Batch(["optimal"] * n, start.xy, start.upper, start.forces, start.y, start.local)
            support.add(start.theta, known, _EXACT_LEVEL)
        ask = np.concatenate([start.open_theta, _fill_gaps(start)])
        # (no Newton seeds here: the closed-form answers carry one or two contacts, far from the
        # active sets of the open directions, which Newton from them did not find)
        if len(ask) and _ask(oracle, support, ask) == "infeasible":
            if len(start.theta):
                raise solver_failure("support query", "infeasible where closed-form feasible points exist")
            return support, True, "empty"
    else:
        first = _OFFSET + 2 * np.pi * np.arange(_INITIAL_DIRECTIONS) / _INITIAL_DIRECTIONS
        if _ask(oracle, support, first) == "infeasible":
            return support, True, "empty"
    if hasattr(oracle, "recenter") and not resumed:
        center = support.xy.mean(axis=0)
        oracle.recenter(center)
        # the multipliers of the answers so far, to the shifted objective d . (xy - center): on
        # balanced forces the shift is (d . center) times the vertical-force row, which is the
        # balance row of eq. 4a's z component, so only that multiplier moves (Newton seeds)
        support.y[:, 2] -= support.dirs @ center
    newton = getattr(oracle, "newton", None)
    converged = False
    checked_thin = False
    history: list[float] = []
    solves: list[int] = []  # oracle.n_solves at each entry of history
    target = tol  # raised to the precision floor if that is above tol (warned first)
    support.floor = None
    while True:
        # Cheap areas while refining: the support points in angular order are (up to rounding) the
        # inner polygon, and consecutive supporting lines meet at the outer polygon's vertices.
        dirs = support.dirs
        a_in = _polygon.area(support.xy)
        if a_in <= _TINY_AREA:
            inner = _polygon.convex_hull(support.xy)
            a_in = abs(_polygon.area(inner))
            if a_in <= _TINY_AREA:
                if checked_thin:
                    return support, True, "degenerate"
                # zero area so far: query both normals of the points' line; a certified strip of
                # zero width makes the region a segment (or a point), otherwise refine on
                checked_thin = True
                spread = support.xy - support.xy.mean(axis=0)
                _, _, vt = np.linalg.svd(spread)
                nrm = vt[-1]
                t0 = np.arctan2(nrm[1], nrm[0])
                _ask(oracle, support, [t0, t0 + np.pi])
                width = support.upper[_nearest(support.theta, t0)] + support.upper[_nearest(support.theta, t0 + np.pi)]
                if width <= _TINY_WIDTH:
                    return support, True, "degenerate"
                continue
        need = _set_precision(oracle, target, a_in, support)  # (no finer than the floor, once known)
        if hasattr(oracle, "polish_shift"):
            oracle.polish_shift = _POLISH_SHARE * need
        if _requery(oracle, support, need):
            continue
        a_out = _cheap_outer_area(support)
        gap = (a_out - a_in) / a_in
        if support.floor is None and gap < 1.0:
            # the region's size is now known to a factor of two: say now if tol is out of reach
            norm = getattr(oracle, "norm", None)
            support.floor = _precision_floor(a_in, support.xy, norm)
            if support.floor > tol:
                target = support.floor
                if support.floor > _precision_floor(a_in, support.xy):
                    spacing = _world_spacing(norm, support.xy)
                    why = (f"the region lies {float(np.hypot(*norm.center[:2])):.3g} m from the origin, where "
                           f"double-precision coordinates are {spacing:.2g} m apart, so its world polygons show "
                           f"a relative gap only to about {support.floor:.2g} (coordinates nearer the origin "
                           "give a finer answer)")
                else:
                    why = (f"the region is so thin (area {a_in:.3g} x its stance size squared, about "
                           f"{2 * a_in / max(_perimeter(support.xy), 1e-300):.2g} wide) that rounding in the "
                           f"certificates leaves a relative gap of about {support.floor:.2g}")
                warnings.warn(
                    f"tol={tol:g} is below this region's double-precision floor: {why}; "
                    f"refining to tol={support.floor:.2g} instead [{_figures(oracle.contacts, tol)}]",
                    PoiseWarning,
                    stacklevel=4,
                )
        if gap <= _CONFIRM_BELOW * target:
            # confirm with the exact polygons (hull of the points, intersection of the half-planes):
            # the cheap measure counts outer vertices that lines further away cut off, so near the
            # target it can stay above it while the certified gap is below (and the other way:
            # an outer polygon pushed out by rounding, an inner one from a point a hair inside)
            # (compiled in the common case: poise._polygon_kernel, else _polygon's functions)
            inner, outer = _polygon_kernel.outer_and_inner(support.xy, dirs, support.upper)
            a_in = abs(_polygon.area(inner))
            gap = (abs(_polygon.area(outer)) - a_in) / a_in
            support.polygons = (len(support.theta), inner, outer)  # reused by _assemble
        if on_progress is not None:
            on_progress(oracle.n_solves, gap)
        if gap <= target:
            converged = gap <= tol
            break
        if oracle.n_solves >= max_solves:
            break
        history.append(gap)
        solves.append(oracle.n_solves)
        if len(history) > _STALL_ROUNDS and gap > 0.98 * min(history[: -_STALL_ROUNDS]):
            # the gap no longer shrinks: the certificates' rounding floor has been reached (a
            # region far smaller than its stance); report what is certified
            break
        if _slow_gap(history, solves) and (not hasattr(oracle, "tight") or oracle.tight):
            break  # (see _STALL_SOLVES)
        if (len(history) > _STALL_ROUNDS_SLIVER and gap > 0.98 * min(history[: -_STALL_ROUNDS_SLIVER])
                and _USE_SLIVER_STALL and _rounding_sliver(oracle.contacts)):
            break  # (see _STALL_ROUNDS_SLIVER)
        g, dth, e = _edge_gaps(support)
        th = support.theta
        n_ans = len(th)
        # Aim each round at most _STAGE times below the current gap: a capped run then ends at a
        # well-balanced intermediate tolerance instead of half of the boundary over-refined.
        # (coarse targets aim below tol: a round fewer costs more than the extra queries)
        budget = max((_AIM_COARSE if target >= _COARSE else 1.0) * target, gap / _STAGE) * a_in
        live = g > 0
        if newton is not None:
            pat = support.pattern
            nxt = _polygon.roll1(np.arange(n_ans), -1)
            same = (pat == pat[nxt]).all(axis=1) & (pat >= 0).all(axis=1)
            if getattr(oracle, "box", None) is not None:
                # (poise._boxed) answers on the box's boundary lie on its straight sides and
                # corners, whatever their contacts' states: Bretl's normal closes those at once
                on = _on_box(support.xy, oracle.box)
                same &= ~on & ~on[nxt]
        else:
            same = np.zeros(n_ans, dtype=bool)
        tiny = dth < _MIN_QUERY_ANGLE
        smooth = live & same & np.isfinite(g) & ~tiny
        mixed = live & ~smooth
        pieces = np.ones(n_ans, dtype=int)
        if smooth.any():
            cube = np.cbrt(np.where(smooth, g, 0.0))
            s_cube = cube.sum()
            want = np.floor(cube * np.sqrt(s_cube / (_SMOOTH_SHARE * budget)) + 0.5)
            pieces = np.where(smooth, np.clip(want, 1, _MAX_PIECES), 1).astype(int)
        share = (1 - _SMOOTH_SHARE) * budget / max(int(mixed.sum()), 1)
        bretl = mixed & ((g > share) | ~np.isfinite(g))
        if _JUNCTION_SPLIT > 1 and budget < _JUNCTION_SPLIT_BELOW * a_in:
            # a junction edge far above its share: split it evenly too (besides Bretl's normal),
            # about as a smooth piece would be, so corners close in fewer rounds (only for fine
            # targets: a coarse one is reached in a round or two, where the extra queries, many
            # of them interior-point solves, would cost more than the round they save)
            jn = bretl & np.isfinite(g) & ~tiny & (g > 8 * share)
            want_j = np.floor(np.cbrt(np.where(jn, g, 0.0) / share))
            pieces = np.where(jn, np.clip(want_j, 1, _JUNCTION_SPLIT), pieces).astype(int)
        if not bretl.any() and not (pieces > 1).any():
            bretl = g >= np.max(np.where(np.isfinite(g), g, 0.0))  # always make progress
            bretl |= ~np.isfinite(g)
        # Bretl: the normal of the inner edge, if it falls inside the edge's angular span
        sel = np.flatnonzero(bretl)
        nrm = np.column_stack([e[sel, 1], -e[sel, 0]])
        tn = th[sel] + np.mod(np.arctan2(nrm[:, 1], nrm[:, 0]) - th[sel], 2 * np.pi)
        # The normal of an edge spanning a straight piece is that piece's normal, which can lie very
        # close to one end of the span: keep it (a hair inside), don't fall back to the middle.
        margin = 0.25 * np.minimum(_MIN_QUERY_ANGLE, dth[sel])
        bad = ~np.isfinite(tn) | (np.hypot(nrm[:, 0], nrm[:, 1]) <= 1e-12) | (tn <= th[sel]) | (tn >= th[sel] + dth[sel])
        tn = np.where(bad, th[sel] + 0.5 * dth[sel], np.clip(tn, th[sel] + margin, th[sel] + dth[sel] - margin))
        # a tiny edge is queried only along a normal strictly inside its span
        ok_sel = ~(bad & tiny[sel])
        if not ok_sel.any() and not (pieces > 1).any():
            # only tiny edges were picked and none can be queried: the largest other gap instead
            g_other = np.where(tiny | ~np.isfinite(g), 0.0, g)
            j = int(np.argmax(g_other))
            if g_other[j] > 0:
                sel = np.array([j])
                tn = np.array([th[j] + 0.5 * dth[j]])
                ok_sel = np.array([True])
        sel, tn = sel[ok_sel], tn[ok_sel]
        # smooth pieces: evenly spaced
        multi = np.flatnonzero(pieces > 1)
        rep = np.repeat(multi, pieces[multi] - 1)
        steps = _even_steps(pieces[multi] - 1)
        ts = th[rep] + steps * dth[rep]
        new_theta = np.concatenate([tn, ts])
        new_edge = np.concatenate([sel, rep]).astype(int)
        if not len(new_theta):
            break
        room = max_solves - oracle.n_solves
        if len(new_theta) > room:
            # Not enough solves left for this round: junction edges by gap first, then the smooth
            # pieces' allocation scaled down evenly, so a capped run is refined all round.
            n_b = min(len(sel), max(room, 1))
            order_b = np.argsort(-np.where(np.isfinite(g[sel]), g[sel], np.inf), kind="stable")[:n_b]
            left = max(room - n_b, 0)
            if len(multi) and left:
                scaled = np.floor((pieces[multi] - 1) * left / max(len(rep), 1)).astype(int)
                if not scaled.any():
                    # more edges than solves left: one split each for the largest gaps
                    top = np.argsort(-g[multi], kind="stable")[:left]
                    scaled[top] = 1
                rep = np.repeat(multi, scaled)
                steps = _even_steps(scaled)
                ts = th[rep] + steps * dth[rep]
            else:
                rep, ts = rep[:0], ts[:0]
            new_theta = np.concatenate([tn[order_b], ts])
            new_edge = np.concatenate([sel[order_b], rep]).astype(int)
            if not len(new_theta):
                break
        seeds = _seeds(oracle, support, new_edge, np.mod(new_theta, 2 * np.pi), pat if newton is not None else None)
        if _ask(oracle, support, new_theta, seeds) == "infeasible":
            raise solver_failure("support query", "infeasible after feasible")
    return support, converged, "bounded"


def _is_real(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))


def _check_options(tol, max_solves, cone, sides):
    if not (_is_real(tol) and np.isfinite(tol) and tol > 0):
        raise InputError(f"tol must be a positive number (a relative area gap such as 1e-6), got {tol!r}")
    if max_solves is not None and not (isinstance(max_solves, (int, np.integer)) and not isinstance(max_solves, bool) and max_solves >= 8):
        raise InputError(f"max_solves must be an integer >= 8, got {max_solves!r}")
    if cone not in ("exact", "pyramid-inner", "pyramid-outer"):
        raise InputError(f"cone must be 'exact', 'pyramid-inner' or 'pyramid-outer', got {cone!r}")
    if cone != "exact" and not (isinstance(sides, (int, np.integer)) and not isinstance(sides, bool) and sides >= 3):
        raise InputError(f"sides must be an integer >= 3 for a friction pyramid, got {sides!r}")


def _check_box(box):
    try:
        arr = np.asarray(box, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"box must be [[xmin, ymin], [xmax, ymax]] numbers, got {box!r}") from None
    if arr.shape != (2, 2) or not np.isfinite(arr).all() or (arr[1] <= arr[0]).any():
        raise InputError(f"box must be [[xmin, ymin], [xmax, ymax]] with xmin < xmax and ymin < ymax, got {np.asarray(box).tolist()}")
    return arr


def project(
    contacts: Contacts,
    *,
    tol: float = 1e-6,
    cone: str = "exact",
    sides: int = 16,
    box=None,
    max_solves: int | None = None,
    tol_lift: float = LABEL_TOL_LIFT,
    tol_slide: float = LABEL_TOL_SLIDE,
    solver: str = "auto",
    on_progress=None,
) -> Region:
    """The feasible CoM region by certified iterative projection, for any number of contacts.

    Parameters
    ----------
    contacts : Contacts
    tol : float, optional
        Stop when ``(area_outer - area_inner) / area_inner <= tol``. Default 1e-6.
    cone : {"exact", "pyramid-inner", "pyramid-outer"}
        Exact Coulomb cones (SOCPs, Clarabel), or m-sided pyramids inscribed in / circumscribing
        them (LPs, HiGHS): their regions bracket the exact one from inside / outside.
    sides : int
        Pyramid sides ``m`` (pyramids only).
    box : array_like of shape (2, 2), optional
        ``[[xmin, ymin], [xmax, ymax]]`` [m] to clip an unbounded region to. Default: a square of
        ``DEFAULT_BOX_FACTOR`` stance sizes centred on the contacts. Only used when the region is
        unbounded (it is validated in any case).
    max_solves : int, optional
        Safety cap on the number of support queries; a region that hits it is returned with
        ``converged=False`` and a :class:`PoiseWarning`, refined first where its gap was largest.
        Default: :func:`default_max_solves` ``(tol)``, enough for a region whose whole boundary is
        curved (a smooth boundary needs about ``pi / sqrt(tol)`` directions).
    tol_lift, tol_slide : float
        Label tolerances (see :data:`LABEL_TOL_LIFT`, :data:`LABEL_TOL_SLIDE`).
    solver : {"auto", "clarabel"}
        Exact cones only. ``"auto"`` (default): queries between two support points whose contacts
        are in the same states are answered by a batched Newton solver on the optimality
        conditions (verified, and sent to Clarabel if it fails); the rest by Clarabel.
        ``"clarabel"``: every query by Clarabel. Both give certified polygons.
    on_progress : callable, optional
        Called as ``on_progress(n_solves, gap)`` after each refinement round.

    Returns
    -------
    Region
        ``status`` is ``"bounded"``, ``"empty"``, ``"unbounded"`` (polygons clipped to ``box``,
        ``unbounded_directions`` filled) or ``"degenerate"`` (a point or a segment).

    Raises
    ------
    InputError
        Bad options. :class:`~poise.errors.SolverError` if a conic program fails even after a
        retry with looser tolerances.

    Examples
    --------
    >>> import poise
    >>> flat = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.3)
    >>> r = poise.project(flat)
    >>> r.status, round(r.area, 6)
    ('bounded', 0.5)
    """
    if not isinstance(contacts, Contacts):
        raise InputError(f"contacts must be a poise.Contacts, got {type(contacts).__name__}")
    _check_options(tol, max_solves, cone, sides)
    if max_solves is None:
        max_solves = default_max_solves(tol)
    if solver not in ("auto", "clarabel"):
        raise InputError(f"solver must be 'auto' or 'clarabel', got {solver!r}")
    if box is not None:
        box = _check_box(box)
    method = "numeric" if cone == "exact" else cone
    labels = (tol_lift, tol_slide)
    if not _plainly_spread(contacts):  # (the common case skips the SVDs of the two checks)
        collinear = contacts.is_collinear  # (an SVD: asked once)
        if collinear and not _on_vertical_line(contacts):
            return _degenerate_region(contacts, cone, sides, method, tol, labels, box)
        _warn_rounding_collinear(contacts, tol, collinear)
    if cone == "exact" and solver == "auto" and _USE_FAST_PATH:
        fast = _fast().fast_region(contacts, tol, labels, max_solves, on_progress)
        if fast is not None:
            return fast
    resumed = None
    if cone == "exact" and solver == "auto" and _USE_FAST_PATH:
        resumed = _fast().fast_start(contacts, tol, max_solves)
        if resumed is not None and resumed[1] is None:
            return _empty(contacts, method, resumed[0].n_solves, tol)
    oracle, support0 = resumed if resumed is not None else (_oracle(contacts, cone, sides, solver=solver), None)
    # Clarabel's answers leave lines about 1e-10 (normalized) loose: below tol 1e-8 refine them
    oracle.refine = tol < _REFINE_BELOW
    try:
        support, converged, status = _iterate(oracle, tol, max_solves, on_progress, support=support0)
    except _Unbounded:
        return _unbounded_region(contacts, cone, sides, box, tol, max_solves, labels, oracle, method)
    except SolverError as err:
        # Interior-point steps stall where the region is about to vanish. Decide with the
        # friction-reserve program, which is always strictly feasible.
        if not hasattr(oracle, "reserve") or oracle.reserve() > _EDGE_RESERVE:
            raise SolverError(f"{err} [{_figures(contacts, tol, oracle.n_solves)}]") from err
        return _empty(contacts, method, oracle.n_solves, tol)
    if status == "empty":
        return _empty(contacts, method, oracle.n_solves, tol)
    return _assemble(contacts, support, oracle.norm, status, converged, method, oracle.n_solves, tol, labels,
                     certified=getattr(oracle, "certified", True), max_solves=max_solves)


_FAST_MODULE: list = []


def _fast():
    """:mod:`poise._coarse` (which imports this module: imported when first asked, then kept; an
    import statement in :func:`project` cost 7-9 us a region)."""
    if not _FAST_MODULE:
        from . import _coarse

        _FAST_MODULE.append(_coarse)
    return _FAST_MODULE[0]


def _plainly_spread(contacts: Contacts) -> bool:
    """Whether the contacts are certainly not collinear (``contacts.is_collinear`` is False) and
    certainly off every line by far more than the rounding of their coordinates (the warning of
    :func:`poise._region_build._warn_rounding_collinear` cannot fire), decided without an SVD from
    two 3 x 3 Gram matrices (:func:`poise.contacts._clearly_not_collinear`,
    :func:`poise._region_build._clearly_off_a_line`, whose margin of ten covers the rounding of the
    centroid); False: not known, and :func:`project` runs both checks."""
    p = contacts.points
    k = p.shape[0]
    if k >= 4:
        got = plainly_spread_fast(p, _ROUNDING_ULPS)
        if got is not None:
            # (compiled once the start's kernel is loaded: the same tests, one call)
            return got
    if k < 3 or not _clearly_not_collinear(p):
        return False
    return _clearly_off_a_line(p - p.sum(axis=0) / k, _ROUNDING_ULPS * float(np.spacing(np.abs(p).max())))


def _degenerate_region(contacts, cone, sides, method, tol, labels, box):
    """Contacts on one non-vertical spatial line: the region lies on its vertical projection
    (torque balance about the line), a segment, a point, or a ray or line (clipped)."""
    from .equilibrium import equilibrium

    p = contacts.points
    if contacts.k == 1:
        # one contact: its vertical line, if the contact can carry the weight alone
        res = equilibrium(contacts, p[0, :2])
        if not res.feasible:
            return _empty(contacts, method, 1, tol)
        lift, slide, stick = label_forces(contacts, res.forces, tol_lift=labels[0], tol_slide=labels[1])
        sp_ = SupportPoint(p[0, :2].copy(), np.zeros(2), 0.0, res.forces, lift, slide, stick)
        pt = p[:1, :2].copy()
        return Region("degenerate", pt, pt.copy(), contacts, vertices=(sp_,), method=method, n_solves=1, tol=tol)
    far = int(np.argmax(np.linalg.norm(p - p[0], axis=1)))
    line = p[far, :2] - p[0, :2]
    u = line / np.linalg.norm(line)
    theta = np.arctan2(u[1], u[0])
    oracle = _oracle(contacts, cone, sides)
    support = _Support(contacts.k, getattr(oracle, "m", 4))
    free = oracle.query_many(np.array([u, -u])).status
    if all(st == "infeasible" for st in free):
        return _empty(contacts, method, oracle.n_solves, tol)
    unbounded = [d for d, st in zip((u, -u), free) if st == "unbounded"]
    n_free = oracle.n_solves
    if unbounded:
        # a ray or a line along the contacts: clip it to the box, and say so
        box = _default_box(contacts) if box is None else box
        oracle = _oracle(contacts, cone, sides, box)
        support = _Support(contacts.k, getattr(oracle, "m", 4))
    if _ask(oracle, support, [theta, theta + np.pi]) == "infeasible":
        return _empty(contacts, method, n_free + oracle.n_solves, tol)
    reg = _assemble(contacts, support, oracle.norm, "degenerate", True, method, n_free + oracle.n_solves, tol, labels)
    if not unbounded:
        return reg
    return Region("unbounded", reg.inner, reg.outer, contacts, vertices=reg.vertices,
                  unbounded_directions=np.array(unbounded), box=box, method=method, n_solves=reg.n_solves, tol=tol)


def _default_box(contacts: Contacts) -> np.ndarray:
    c = contacts.points[:, :2].mean(axis=0)
    half = 0.5 * DEFAULT_BOX_FACTOR * contacts.scale
    return np.array([c - half, c + half])


def _finite_somewhere(rays) -> bool:
    """Whether a recession cone (its extreme rays, (q, 2)) leaves directions of finite unclipped
    support: a ray or a wedge, not a line, a half-plane or the plane (whose clipped regions have
    every answer on the box, where :mod:`poise._boxed` would only add work)."""
    return len(rays) == 1 or (len(rays) == 2 and float(rays[0] @ rays[1]) > -1.0 + 1e-6)


def _unbounded_region(contacts, cone, sides, box, tol, max_solves, labels, free_oracle, method):
    box = _default_box(contacts) if box is None else box
    rays = _recession_rays(contacts)
    n_free = free_oracle.n_solves  # (before the boxed oracle may reuse free_oracle)
    if _USE_BOXED_NEWTON and _finite_somewhere(rays) and cone == "exact" and getattr(free_oracle, "newton", None) is not None:
        # the queries whose unclipped maximizer lies in the box go to Newton (poise._boxed)
        from ._boxed import _BoxedOracle

        reuse = isinstance(free_oracle, _ExactOracle) and free_oracle.box is None
        oracle = _BoxedOracle(contacts, box, rays, free_oracle if reuse else None)
        oracle.refine = tol < _REFINE_BELOW
    else:
        oracle = _oracle(contacts, cone, sides, box)
    support, converged, status = _iterate(oracle, tol, max_solves)
    n = oracle.n_solves + n_free
    if status == "empty":  # the region misses the box
        return Region("unbounded", np.zeros((0, 2)), np.zeros((0, 2)), contacts, unbounded_directions=rays, box=box,
                      method=method, n_solves=n, tol=tol)
    return _assemble(contacts, support, oracle.norm, status, converged, method, n, tol, labels, box=box,
                     unbounded=rays, certified=getattr(oracle, "certified", True), max_solves=max_solves)
