"""The results: a feasible CoM region with its certificate, its support points and boundary pieces.

A :class:`Region` stores stacked arrays (issue 14): its support points and boundary pieces are
sequences (:class:`SupportPoints`, :class:`BoundaryPieces`) that build each
:class:`SupportPoint` / :class:`BoundaryPiece` on demand. The queries (issue 12) --
:meth:`Region.margin`, :meth:`Region.margin_bounds`, :meth:`Region.nearest`,
:meth:`Region.center` -- live in :mod:`poise._queries`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from . import _polygon
from ._stacked import (  # noqa: F401  (re-exported: the public names of the results live here)
    _EZ,
    FORCE_TOL,
    MOTIONS,
    PIECE_TYPES,
    BoundaryPiece,
    BoundaryPieces,
    LazyBoundary,
    SupportPoint,
    SupportPoints,
    _decode_forces,
    _encode_forces,
    _freeze_in_place,
    _frozen_xy,
    _readonly,
    _rebuild,
    _sss_decode,
)
from .contacts import Contacts

__all__ = [
    "SupportPoint",
    "BoundaryPiece",
    "SupportPoints",
    "BoundaryPieces",
    "Region",
    "Nearest",
    "Center",
    "STATUSES",
    "PIECE_TYPES",
    "MOTIONS",
]

#: Possible values of :attr:`Region.status`.
STATUSES = ("bounded", "empty", "unbounded", "degenerate")
#: The ``unbounded_directions`` of the regions :meth:`Region._trusted` builds (read-only, shared).
_NO_DIRECTIONS = np.zeros((0, 2))
_NO_DIRECTIONS.setflags(write=False)


@dataclass(frozen=True)
class Nearest:
    """The boundary point nearest to a CoM, and how the posture would fail there
    (:meth:`Region.nearest`).

    Attributes
    ----------
    point : ndarray, shape (2,)
        The nearest point of the (sampled) boundary [m].
    margin : float
        Signed distance from the query to it [m], positive inside (``Region.margin`` of the query).
    normal : ndarray, shape (2,)
        Outward unit normal of the boundary there (the edge's; for a query outside a region with
        typed pieces, the direction from the point to the query, in the normal cone there); the
        direction of failure.
    onset : str
        ``"lift"`` (tip-over: a contact lifts, the others roll), ``"roll"`` (some contacts roll
        while others slide) or ``"slide"`` (every loaded contact slides).
    motion : dict
        ``{"lift": [...], "roll": [...], "slide": [...]}``: each contact's motion at the onset.
    type : str or None
        The type of the boundary piece (``"two-contact"``, ``"SSI"``, ``"SSS"``, ``"R<r>S<s>"``),
        None for a numeric region without typed pieces (its motion then comes from the support
        points).
    piece : int or None
        Index into :attr:`Region.pieces`, or None (no pieces, or a numeric region answered by the
        local trace: ``Region.nearest(point, trace="full")`` gives the index).
    """

    point: np.ndarray
    margin: float
    normal: np.ndarray
    onset: str
    motion: dict
    type: str | None = None
    piece: int | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: point, margin, normal, onset, motion, type, piece."""
        return {
            "point": [float(v) for v in self.point],
            "margin": float(self.margin),
            "normal": [float(v) for v in self.normal],
            "onset": self.onset,
            "motion": {key: [int(c) for c in self.motion.get(key, [])] for key in MOTIONS},
            "type": self.type,
            "piece": None if self.piece is None else int(self.piece),
        }


@dataclass(frozen=True)
class Center:
    """The deepest CoM (the Chebyshev centre) of a region (:meth:`Region.center`).

    Unpacks as ``xy, radius = region.center()``.

    Attributes
    ----------
    xy : ndarray, shape (2,)
        The centre [m] (NaN for an empty region).
    radius : float
        Its margin: the radius of the largest disc about ``xy`` inside the inner polygon [m], a
        certified lower bound of the largest margin (``-inf`` when empty, 0 when degenerate).
    radius_upper : float
        A certified upper bound of the largest margin, from the outer polygon [m].
    """

    xy: np.ndarray
    radius: float
    radius_upper: float

    def __iter__(self):
        return iter((self.xy, self.radius))

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: ``{"xy", "radius", "radius_upper"}`` (None for non-finite values)."""

        def num(v):
            v = float(v)
            return v if np.isfinite(v) else None

        return {"xy": [num(v) for v in self.xy], "radius": num(self.radius), "radius_upper": num(self.radius_upper)}


@dataclass(frozen=True, eq=False)
class Region:
    """The horizontal cross-section ``R~`` of the feasible CoM region, with its certificate.

    Attributes
    ----------
    status : str
        ``"bounded"``, ``"empty"``, ``"unbounded"`` or ``"degenerate"`` (zero area: a point or a
        segment).
    inner : ndarray, shape (n, 2)
        Counter-clockwise polygon whose every vertex is a feasible CoM with witness forces, so the
        whole polygon is feasible (``R~`` is convex) [m]. ``(0, 2)`` when empty.
    outer : ndarray, shape (m, 2)
        Counter-clockwise polygon that contains ``R~`` (intersection of certified supporting
        half-planes) [m]. For an unbounded region both polygons are clipped to :attr:`box`.
        An analytic region keeps both compactly (its SSS arcs as normal angles and a few dual
        states, issue 14) and rebuilds them on access; the constructor also takes the
        :class:`~poise._stacked.LazyBoundary` it keeps in place of both arrays.
    area : float
        Area of ``inner`` [m^2] (a certified lower bound; ``area_outer`` is the upper one).
    area_outer : float
    gap : float
        ``(area_outer - area) / area``; ``0`` for a degenerate region, ``nan`` when empty.
    hausdorff : float
        Hausdorff distance between ``inner`` and ``outer`` [m].
    vertices : SupportPoints
        The support points, counter-clockwise: a sequence of :class:`SupportPoint` built on
        demand from stacked arrays (``vertices.xy``, ``.forces``, ``.state``, ...). The
        constructor also takes a tuple of :class:`SupportPoint`.
    unbounded_directions : ndarray, shape (q, 2)
        Unit directions in which the region is unbounded (empty when it is not), counter-clockwise,
        consecutive pairs spanning the recession cone: one ray; two (a wedge, or a line when they
        are opposite); three (a half-plane: boundary, inward, boundary); eight (every way).
    box : ndarray or None, shape (2, 2)
        ``[[xmin, ymin], [xmax, ymax]]`` the polygons were clipped to, for unbounded regions.
    method : str
        ``"numeric"``, ``"analytic"`` or ``"pyramid-inner"``/``"pyramid-outer"`` (m-sided cones).
    pieces : BoundaryPieces
        The typed boundary, counter-clockwise: a sequence of :class:`BoundaryPiece` built on
        demand (slices give tuples). Analytic regions carry theirs; a bounded numeric region
        (exact cones, no loads) traces its own on first access with :func:`poise.typed_pieces`
        (issue 15: any k; that costs 8-10 times the region, so it happens only when asked for;
        :meth:`known_pieces` never traces). Empty for other regions. The constructor takes a
        tuple of :class:`BoundaryPiece`, or ``None`` to trace them on first access.
    contacts : Contacts
    n_solves : int
        Number of conic or linear programs solved.
    tol : float
        Requested relative area gap.
    converged : bool
        Whether ``gap <= tol`` was reached, measured on ``inner`` and ``outer`` as given (numeric);
        for the analytic boundary, whether its Hausdorff bound holds at ``tol`` in world
        coordinates (False, with a warning, only where their rounding far from the origin cannot
        resolve it).
    certified : bool
        Whether every outer line carries a rigorous dual bound. False only for stances whose
        forces have no a-priori bound (they can squeeze without limit, as in chimney climbing):
        there the lines are the solver's dual bounds, exact to its tolerance (about 1e-10).
    """

    status: str
    inner: np.ndarray
    outer: np.ndarray
    contacts: Contacts
    vertices: tuple = ()
    unbounded_directions: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    box: np.ndarray | None = None
    method: str = "numeric"
    pieces: tuple = ()
    n_solves: int = 0
    tol: float = 1e-6
    converged: bool = True
    certified: bool = True

    def __post_init__(self):
        from .errors import InputError

        if self.status not in STATUSES:
            raise InputError(f"status must be one of {STATUSES}, got {self.status!r}")
        for name in ("inner", "outer", "unbounded_directions"):
            arr = self.__dict__["_" + name] if name != "unbounded_directions" else self.unbounded_directions
            if isinstance(arr, LazyBoundary):  # an analytic region's compact boundary: rebuilt on access
                continue
            if _frozen_xy(arr) and np.isfinite(arr).all():  # read-only, its own memory: kept (the analytic route)
                continue
            object.__setattr__(self, name, _xy_array(name, arr))
        lazy = [isinstance(self.__dict__[key], LazyBoundary) for key in ("_inner", "_outer")]
        if any(lazy) and not (all(lazy) and self.__dict__["_inner"] is self.__dict__["_outer"]):
            raise InputError("inner and outer must both be arrays, or both the same LazyBoundary")
        if self.box is not None:
            box = np.array(self.box, dtype=float)
            box.setflags(write=False)
            object.__setattr__(self, "box", box)
        # stacked arrays instead of one object per vertex (issue 14); items are built on demand
        object.__setattr__(self, "vertices", SupportPoints.from_points(self.vertices))
        pieces = self.__dict__.get("_pieces")
        if pieces is not None and not isinstance(pieces, BoundaryPieces):  # (None: a numeric region's pieces,
            # traced on first use)
            object.__setattr__(self, "pieces", BoundaryPieces.from_pieces(pieces, share=self.inner,
                                                                          stance=self.contacts))

    @classmethod
    def _trusted(cls, status: str, inner, outer, contacts: Contacts, *, vertices: SupportPoints,
                 pieces: BoundaryPieces, method: str, tol: float, n_solves: int = 0, converged: bool = True,
                 certified: bool = True) -> Region:
        """The constructor without :meth:`__post_init__`'s checks and copies, for producers whose
        fields already are what it would make of them (the analytic route): ``inner`` and
        ``outer`` read-only finite float arrays (n, 2) of their own (or the same
        :class:`LazyBoundary`), stacked ``vertices`` and ``pieces``, no box, bounded. The instance
        has the same ``__dict__`` as the constructor's (tests/test_boundary_fast.py)."""
        obj = object.__new__(cls)
        obj.__dict__.update(status=status, _inner=inner, _outer=outer, contacts=contacts, vertices=vertices,
                            unbounded_directions=_NO_DIRECTIONS, box=None, method=method, _pieces=pieces,
                            n_solves=n_solves, tol=tol, converged=converged, certified=certified)
        return obj

    def known_pieces(self) -> BoundaryPieces | tuple:
        """:attr:`pieces` if they are at hand, without tracing a numeric region's pieces (then ``()``)."""
        value = self.__dict__.get("_pieces")
        return () if value is None else value

    def __setstate__(self, state):
        # unpickling: the arrays are the unpickler's own, so freeze them in place (no copies)
        for value in state.values():
            _freeze_in_place(value)
        for name in ("inner", "outer"):  # (pickled before the polygons became properties)
            if name in state:
                state["_" + name] = state.pop(name)
        self.__dict__.update(state)

    # -- queries (issue 12); the algorithms are in poise._queries -------------------------------

    def margin(self, points) -> np.ndarray:
        """Signed distance from each CoM position to the region's boundary [m], positive inside.

        It is the distance to the boundary of :attr:`inner`: for analytic regions that polygon
        is the exact boundary sampled with the certified chord tolerance ``tol`` (so the margin
        is exact to ``tol`` times the region's size); for numeric regions it is the inner
        polygon's margin, a certified lower bound of the true one (:meth:`margin_bounds` gives
        both bounds). Inside, the distance is ``min_j (b_j - a_j . p)`` over the edges' lines
        (one matrix product per chunk); outside, minus the distance to the nearest edge.

        Parameters
        ----------
        points : array_like, shape (..., 2)
            Horizontal CoM positions [m].

        Returns
        -------
        ndarray, shape (...)
            ``-inf`` for an empty region. A degenerate region (a point or a segment) has no
            inside: minus the distance to it (0 on it). For an unbounded region the polygons
            are clipped to :attr:`box`, whose sides are not boundary: distances are to the real
            edges inside the box, meaningful for points inside the box.

        Raises
        ------
        InputError
            Points that are not numbers of shape ``(..., 2)``.

        Examples
        --------
        >>> import poise
        >>> c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.5)
        >>> r = poise.region(c)
        >>> [round(float(m), 6) for m in r.margin([[0.25, 0.25], [1, 1]])]
        [0.25, -0.707107]
        """
        from . import _queries

        return _queries.margin(self, points)

    def margin_bounds(self, points) -> tuple[np.ndarray, np.ndarray]:
        """Certified bounds ``(lower, upper)`` of the true margin [m], shape (...) each.

        ``lower`` is the signed distance to the inner polygon (every point of it is feasible),
        ``upper`` the one to the outer polygon (it contains the region). The signed distance
        ``d(p, S) = dist(p, complement of S) - dist(p, S)`` grows with the set, so
        ``inner ⊆ R ⊆ outer`` gives ``lower <= margin_R <= upper`` in every case: a point inside
        both (two positive distances), between them (``lower < 0 <= upper``), or outside both
        (two negative ones). The two differ by at most :attr:`hausdorff`.
        """
        from . import _queries

        return _queries.margin_bounds(self, points)

    def nearest(self, point, *, trace: str = "local") -> Nearest:
        """The boundary point nearest to a CoM, the type of its piece and the motion that starts
        there: how the posture would fail from ``point``.

        With typed pieces (:attr:`pieces`: the analytic regions, and numeric ones that carry
        them) the point is on the nearest piece and the motion is that piece's (Sec. 4.3:
        two-contact -> ``"lift"``, SSI -> ``"roll"``, SSS -> ``"slide"``). Without pieces it is
        on the inner polygon, and the motion is the labels (lift / slide / stick, a sticking
        contact rolls) of the edge's end support point nearer to it.

        A bounded numeric region whose pieces are not traced yet traces, by default, only the
        stretch of its boundary the answer can lie on (``trace="local"``: the normals the inner
        and outer polygons leave possible, see docs/conventions.md, "Nearest on numeric regions:
        the local trace"): the same point, type and motion as the full trace, in milliseconds
        instead of a second, but ``piece`` is then None (no index into :attr:`pieces`, which stay
        untraced). Regions whose pieces are at hand use them whatever ``trace`` says.

        Parameters
        ----------
        point : array_like, shape (2,)
            A CoM position [m], inside or outside.
        trace : {"local", "full", "none"}, optional
            ``"local"`` (default) as above; ``"full"`` traces (and caches) all of :attr:`pieces`
            first, and reports the index of the nearest one; ``"none"`` never traces: the point is
            on the inner polygon and the motion the support points' labels (``type`` and ``piece``
            None unless the region carries pieces).

        Returns
        -------
        Nearest

        Raises
        ------
        InputError
            A point that is not two finite numbers, an empty region (it has no boundary), or an
            unknown ``trace``.
        """
        from . import _queries

        if trace == "none" and len(self.known_pieces()):
            trace = "full"  # (pieces at hand: they answer)
        return _queries.nearest(self, point, trace=trace)

    def center(self) -> Center:
        """The deepest CoM: the centre of the largest disc in the region (Chebyshev centre).

        A linear program (HiGHS) over the inner polygon's half-planes gives the centre; its
        ``radius`` is the centre's margin (exact up to ``tol`` for analytic regions, a certified
        lower bound for numeric ones), ``radius_upper`` the certified bound from the outer
        polygon (weak duality on the same program over the outer half-planes).

        Returns
        -------
        Center
            Unpacks as ``xy, radius``. Empty: NaN centre, ``-inf`` radii. Degenerate (a point or
            a segment): its midpoint, radius 0. Unbounded: when the recession cone has an
            interior (discs of any radius fit) NaN centre and infinite radii; otherwise (a strip)
            the centre is confined to :attr:`box`, whose sides are not boundary.

        Examples
        --------
        >>> import poise
        >>> c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.5)
        >>> xy, radius = poise.region(c).center()
        >>> [round(float(v), 6) for v in xy], round(radius, 6)
        ([0.292893, 0.292893], 0.292893)
        """
        from . import _queries

        return _queries.center(self)

    @property
    def area(self) -> float:
        """Area of the inner polygon [m^2]: a certified lower bound of the region's area."""
        return abs(_polygon.area(self.inner))

    @property
    def area_outer(self) -> float:
        """Area of the outer polygon [m^2]: a certified upper bound of the region's area."""
        return abs(_polygon.area(self.outer))

    @property
    def gap(self) -> float:
        """``(area_outer - area) / area``: the relative area between the two polygons."""
        if self.status == "empty":
            return float("nan")
        if self.status == "degenerate" or self.area == 0:
            return 0.0 if self.area_outer == 0 else float("inf")
        return (self.area_outer - self.area) / self.area

    @cached_property
    def hausdorff(self) -> float:
        """Hausdorff distance between the inner and outer polygons [m] (``nan`` when empty)."""
        if self.status == "empty":
            return float("nan")
        return _polygon.hausdorff(self.inner, self.outer)

    @property
    def is_empty(self) -> bool:
        """Whether no CoM position is feasible."""
        return self.status == "empty"

    def contains(self, points, *, polygon: str = "inner") -> np.ndarray:
        """Which CoM positions are feasible, vectorized.

        Parameters
        ----------
        points : array_like, shape (..., 2)
            Horizontal CoM positions [m].
        polygon : {"inner", "outer"}
            ``"inner"`` (default) answers "certainly feasible": the point lies in the inner
            polygon, whose every point has balancing forces. ``"outer"`` answers "possibly
            feasible": the point is not excluded by a certified supporting line. The two differ
            only within :attr:`hausdorff` of the boundary.

        Returns
        -------
        ndarray of bool, shape (...)
        """
        from .errors import InputError

        try:
            pts = np.asarray(points, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"points must be numbers with shape (..., 2), got {points!r}") from None
        if pts.shape[-1:] != (2,):
            raise InputError(f"points must have shape (..., 2), got {pts.shape}")
        if polygon not in ("inner", "outer"):
            raise InputError(f"polygon must be 'inner' or 'outer', got {polygon!r}")
        poly = self.inner if polygon == "inner" else self.outer
        if self.status == "degenerate":
            scale = self.contacts.scale
            return _polygon.contains(poly, pts, tol=1e-9 * scale)
        return _polygon.contains(poly, pts)

    def to_dict(self) -> dict[str, Any]:
        """The documented JSON form (see README, "Output of poise region")."""
        tame = self.contacts.is_tame

        def poly(p):
            return np.asarray(p, dtype=float).tolist()

        def num(v):
            v = float(v)
            return v if np.isfinite(v) else None

        out = {
            "status": self.status,
            "method": self.method,
            "tame": None if tame is None else bool(tame),
            "quasi_flat": [bool(q) for q in self.contacts.quasi_flat],
            "support_polygon": poly(self.contacts.support_polygon),
            "inner": poly(self.inner),
            "outer": poly(self.outer),
            "area": num(self.area),
            "area_outer": num(self.area_outer),
            "gap": num(self.gap),
            "hausdorff": num(self.hausdorff),
            "unbounded_directions": poly(self.unbounded_directions),
            "box": None if self.box is None else poly(self.box),
            "vertices": [v.to_dict() for v in self.vertices],
            "pieces": [p.to_dict() for p in self.pieces],
            "n_solves": int(self.n_solves),
            "tol": float(self.tol),
            "converged": bool(self.converged),
            "certified": bool(self.certified),
        }
        return out

    def to_json(self, **kwargs) -> str:
        """:meth:`to_dict` as JSON text (``kwargs`` go to :func:`json.dumps`)."""
        return json.dumps(self.to_dict(), **kwargs)

    def __repr__(self) -> str:
        return (
            f"<Region {self.status} method={self.method} area={self.area:.6g} m^2 gap={self.gap:.2e} "
            f"vertices={len(self.vertices)} pieces={len(self.known_pieces())} solves={self.n_solves}>"
        )


def _get_pieces(self) -> BoundaryPieces:
    value = self.__dict__.get("_pieces")
    if value is None:  # a static numeric region: trace its typed pieces now, once (poise.pieces)
        from .pieces import typed_pieces

        value = BoundaryPieces.from_pieces(typed_pieces(self), stance=self.contacts)
        self.__dict__["_pieces"] = value
    return value


def _set_pieces(self, value) -> None:
    self.__dict__["_pieces"] = value


def _xy_array(name: str, value) -> np.ndarray:
    """``value`` as a read-only float array of shape (n, 2) (a flat pair is one point), or an
    InputError naming the field."""
    from .errors import InputError

    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be finite numbers of shape (n, 2), got {value!r}") from None
    if arr.size == 0:
        arr = np.zeros((0, 2))
    elif arr.shape == (2,):
        arr = arr.reshape(1, 2)
    elif arr.ndim != 2 or arr.shape[1] != 2:
        raise InputError(f"{name} must have shape (n, 2) (x, y per row), got shape {arr.shape}")
    if not np.isfinite(arr).all():
        raise InputError(f"{name} must be finite numbers, got non-finite values in rows "
                         f"{np.flatnonzero(~np.isfinite(arr).all(axis=1)).tolist()[:5]}")
    arr.setflags(write=False)
    return arr


def _polygon_property(name: str, doc: str):
    key = "_" + name

    def get(self) -> np.ndarray:
        value = self.__dict__[key]
        if isinstance(value, LazyBoundary):  # issue 14: rebuilt on access, kept in a shared cache
            return getattr(value.decoded(), name)
        return value

    def put(self, value) -> None:
        self.__dict__[key] = value

    return property(get, put, doc=doc)


# ``inner`` and ``outer`` are dataclass fields (the constructor takes them) read through these
# properties, so that an analytic region can keep its boundary as a LazyBoundary (about 10 bytes
# per SSS point, issue 14) and rebuild the polygons when they are asked for.
Region.inner = _polygon_property("inner", "The inner polygon, shape (n, 2) [m] (see :class:`Region`).")
Region.outer = _polygon_property("outer", "The outer polygon, shape (m, 2) [m] (see :class:`Region`).")

# ``pieces`` is a dataclass field (the constructor takes it) read through this property, so that a
# numeric region's typed pieces (issue 15) are traced only when asked for: they cost 8-10 times the
# region itself. ``pieces=None`` in the constructor asks for that; ``()`` means "no pieces".
Region.pieces = property(_get_pieces, _set_pieces,
                         doc="The typed boundary pieces, counter-clockwise (:class:`BoundaryPieces`).")
