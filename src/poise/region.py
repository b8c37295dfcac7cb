"""The results: a feasible CoM region with its certificate, its support points and boundary pieces.

A :class:`Region` stores stacked arrays (issue 14): its support points and boundary pieces are
sequences (:class:`SupportPoints`, :class:`BoundaryPieces`) that build each
:class:`SupportPoint` / :class:`BoundaryPiece` on demand. The queries (issue 12) --
:meth:`Region.margin`, :meth:`Region.margin_bounds`, :meth:`Region.nearest`,
:meth:`Region.center` -- live in :mod:`poise._queries`.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from . import _polygon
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
#: Types of boundary pieces of Theorem 1.
PIECE_TYPES = ("two-contact", "SSI", "SSS")
#: Contact motions at the onset of non-static motion (Sec. 4.3).
MOTIONS = ("lift", "roll", "slide")


@dataclass(frozen=True, eq=False)
class SupportPoint:
    """A feasible CoM position on the boundary, found as the maximizer in one direction.

    Attributes
    ----------
    xy : ndarray, shape (2,)
        The CoM position [m]; feasible, with ``forces`` as witness.
    direction : ndarray, shape (2,)
        Unit direction ``d`` it maximizes ``d . xy`` for.
    upper : float
        Certified upper bound of ``max d . xy`` over the region [m] (the outer polygon's line).
    forces : ndarray, shape (k, 3)
        Witness contact forces for unit weight [-] (multiply by the weight for newtons).
    lift, slide, stick : tuple of int
        0-based contacts whose force is zero, on its cone boundary, inside its cone.
    """

    xy: np.ndarray
    direction: np.ndarray
    upper: float
    forces: np.ndarray
    lift: tuple[int, ...]
    slide: tuple[int, ...]
    stick: tuple[int, ...]

    def to_dict(self) -> dict[str, Any]:
        """The JSON form: ``{"xy", "lift", "slide", "stick"}`` with 0-based contacts."""
        return {
            "xy": [float(v) for v in self.xy],
            "lift": list(self.lift),
            "slide": list(self.slide),
            "stick": list(self.stick),
        }


@dataclass(frozen=True, eq=False)
class BoundaryPiece:
    """One typed piece of the analytic boundary of Theorem 1.

    Attributes
    ----------
    type : str
        ``"two-contact"``, ``"SSI"`` or ``"SSS"``.
    contacts : tuple of int
        The contacts with nonzero force along the piece (0-based).
    motion : dict
        ``{"lift": [...], "roll": [...], "slide": [...]}``: each contact's motion at the onset
        when the CoM crosses this piece.
    sliding_directions : dict
        For each sliding contact (int key), the unit direction it starts to slide in, shape (3,)
        (against the tangential part of its friction force), at the piece's middle point.
    points : ndarray, shape (n, 2)
        Points of the piece in counter-clockwise order [m].
    forces : ndarray, shape (n, k, 3)
        The contact forces at each point, for unit weight.
    normals : ndarray, shape (n, 2), or None
        The outward unit normal of the region's supporting line at each point.
    """

    type: str
    contacts: tuple[int, ...]
    motion: dict
    sliding_directions: dict
    points: np.ndarray
    forces: np.ndarray
    normals: np.ndarray | None = None

    def to_dict(self) -> dict[str, Any]:
        """The JSON form of a piece (see README, "Output of poise region")."""
        return {
            "type": self.type,
            "contacts": [int(c) for c in self.contacts],
            "motion": {key: [int(c) for c in self.motion.get(key, [])] for key in MOTIONS},
            "sliding_directions": {str(int(c)): [float(v) for v in d] for c, d in self.sliding_directions.items()},
            "points": np.asarray(self.points, dtype=float).tolist(),
        }


def _readonly(arr, dtype=float) -> np.ndarray:
    out = np.array(arr, dtype=dtype)
    out.setflags(write=False)
    return out


def _freeze_in_place(value):
    if isinstance(value, np.ndarray):
        value.setflags(write=False)
    return value


def _frozen_xy(arr) -> bool:
    """Whether ``arr`` is a read-only float array of shape (n >= 1, 2) owning its memory: nobody can
    change it, so a result may keep it instead of a copy."""
    return (isinstance(arr, np.ndarray) and arr.dtype == np.float64 and arr.ndim == 2 and arr.shape[1] == 2
            and len(arr) > 0 and arr.flags.owndata and not arr.flags.writeable)


def _rebuild(cls, names, values):
    """Unpickle a stacked sequence without copying: the arrays are the unpickler's own (shared
    arrays, such as a region's ``inner`` and its pieces' ``body``, stay one array)."""
    obj = object.__new__(cls)
    for name, value in zip(names, values):
        if isinstance(value, tuple):
            for v in value:
                for w in v if isinstance(v, tuple) else (v,):
                    _freeze_in_place(w)
        object.__setattr__(obj, name, _freeze_in_place(value))
    return obj


#: Contact states in :attr:`SupportPoints.state` (the order of ``_conic.contact_states``).
_STATES = ("lift", "slide", "stick")


class _Stacked(Sequence):
    """A sequence of result objects kept as stacked arrays; subclasses build item ``j`` with
    ``_item(j)``. Slices give tuples; negative indices count from the end."""

    __slots__ = ()
    _ITEM = "item"  # the word in an index error

    def __getitem__(self, j):
        if isinstance(j, slice):
            return tuple(self._item(i) for i in range(len(self))[j])
        n = len(self)
        j = int(j)
        if not -n <= j < n:
            raise IndexError(f"{self._ITEM} index {j} out of range for {n}")
        return self._item(j % n)

    def __iter__(self):
        for j in range(len(self)):
            yield self._item(j)


class SupportPoints(_Stacked):
    """A region's support points as stacked arrays; item ``j`` is a :class:`SupportPoint`, built on
    demand (one Python object per vertex only while the caller holds it).

    Attributes
    ----------
    xy, direction : ndarray, shape (n, 2)
        Positions [m] and the unit directions they maximize.
    upper : ndarray, shape (n,)
        Certified upper bounds of ``max d . xy`` [m].
    forces : ndarray, shape (n, k, 3)
        Witness forces for unit weight [-].
    state : ndarray of int8, shape (n, k)
        Per contact 0 lift, 1 slide, 2 stick (-1 for a contact in none of the three lists).
    """

    __slots__ = ("xy", "direction", "upper", "forces", "state")
    _ITEM = "support point"

    def __init__(self, xy, direction, upper, forces, state):
        self.xy = _readonly(xy).reshape(-1, 2)
        self.direction = _readonly(direction).reshape(-1, 2)
        self.upper = _readonly(upper).reshape(-1)
        n = len(self.xy)
        self.forces = _readonly(forces).reshape(n, -1, 3) if n else _readonly(np.zeros((0, 0, 3)))
        self.state = _readonly(state, np.int8).reshape(n, -1) if n else _readonly(np.zeros((0, 0)), np.int8)

    @classmethod
    def from_points(cls, points) -> SupportPoints:
        """Stack a sequence of :class:`SupportPoint` (all with the same number of contacts)."""
        if isinstance(points, SupportPoints):
            return points
        points = tuple(points)
        if not points:
            return cls(np.zeros((0, 2)), np.zeros((0, 2)), np.zeros(0), np.zeros((0, 0, 3)), np.zeros((0, 0)))
        forces = np.stack([np.asarray(p.forces, dtype=float).reshape(-1, 3) for p in points])
        state = np.full(forces.shape[:2], -1, dtype=np.int8)
        for row, p in enumerate(points):
            for code, name in enumerate(_STATES):
                state[row, list(getattr(p, name))] = code
        return cls(
            np.array([p.xy for p in points], dtype=float),
            np.array([p.direction for p in points], dtype=float),
            np.array([p.upper for p in points], dtype=float),
            forces,
            state,
        )

    def __len__(self) -> int:
        return len(self.xy)

    def _item(self, j: int) -> SupportPoint:
        row = self.state[j]
        lab = [tuple(int(c) for c in np.flatnonzero(row == code)) for code in range(3)]
        return SupportPoint(self.xy[j], self.direction[j], float(self.upper[j]), self.forces[j], *lab)

    def __reduce__(self):
        return (_rebuild, (SupportPoints, self.__slots__, (self.xy, self.direction, self.upper, self.forces,
                                                           self.state)))

    def __repr__(self) -> str:
        return f"<SupportPoints n={len(self)}>"


#: Motion codes in :attr:`BoundaryPieces.motion`.
_MOTION_CODE = {name: code for code, name in enumerate(MOTIONS)}
#: A piece's forces are stored in a compact encoding only when it rebuilds them to this (unit
#: weight; the analytic boundary's forces satisfy eq. 1 to 1e-12 of the weight): ``"sss"`` keeps
#: each contact's cone angle ``phi_i`` (all three forces on their cone boundaries,
#: ``f_i = lambda_i u_i(phi_i)``, with ``lambda`` from the force balance, eq. 14), ``"balance"``
#: drops the last contact (``f_k = e_z - sum`` of the others, eq. 4a), ``"full"`` keeps all.
FORCE_TOL = 1e-12
_EZ = np.array([0.0, 0.0, 1.0])


def _sss_decode(phi: np.ndarray, contacts: Contacts) -> np.ndarray:
    """Forces (n, 3, 3) from cone angles (n, 3): ``u_i = n_i + mu_i (cos phi_i s_i + sin phi_i t_i)``
    and ``sum_i lambda_i u_i = e_z`` (eq. 14)."""
    c, s = np.cos(phi), np.sin(phi)
    ms = contacts.mu[:, None] * contacts.tangent_s  # (3, 3)
    mt = contacts.mu[:, None] * contacts.tangent_t
    u = np.empty(phi.shape + (3,))  # (n, 3, 3)
    for j in range(3):
        u[..., j] = contacts.normals[:, j] + ms[:, j] * c + mt[:, j] * s
    # Cramer's rule for [u_0 u_1 u_2] lambda = e_z: lambda_i = (u_j x u_k)_z / det, (i, j, k) cyclic
    # (a singular matrix gives inf / nan rows, which the encoder's check keeps as they are)
    # and one step of iterative refinement (the residual solved the same way), which brings the
    # rebuilt forces to the rounding of a pivoted solve
    x, y, z = u[..., 0], u[..., 1], u[..., 2]  # (n, 3) each
    cross = np.empty(u.shape)  # cross[:, i] = u_j x u_k
    for i, j, k in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
        cross[:, i, 0] = y[:, j] * z[:, k] - z[:, j] * y[:, k]
        cross[:, i, 1] = z[:, j] * x[:, k] - x[:, j] * z[:, k]
        cross[:, i, 2] = x[:, j] * y[:, k] - y[:, j] * x[:, k]
    det = u[:, 0, 0] * cross[:, 0, 0] + u[:, 0, 1] * cross[:, 0, 1] + u[:, 0, 2] * cross[:, 0, 2]
    lam = cross[:, :, 2] / det[:, None]
    res = lam[:, 0, None] * u[:, 0] + lam[:, 1, None] * u[:, 1] + lam[:, 2, None] * u[:, 2]  # M lambda
    res[:, 2] -= 1.0
    lam -= (cross[..., 0] * res[:, 0, None] + cross[..., 1] * res[:, 1, None] + cross[..., 2] * res[:, 2, None]) / det[:, None]
    return lam[..., None] * u


def _encode_forces(f: np.ndarray, contacts: Contacts | None, all_slide: bool):
    """The most compact encoding of a piece's forces (n, k, 3) that rebuilds them to FORCE_TOL."""
    k = f.shape[1]
    if all_slide and k == 3 and contacts is not None and contacts.k == 3 and len(f):
        from .boundary._kernels import encoder

        fast = encoder()
        if fast is not None:  # the same arithmetic in one compiled pass (half the tolerance: the
            # numpy decoder rebuilds the same forces to rounding, not bit for bit)
            # (writable C arrays: the types the kernel was compiled for, no new specialization)
            f = f if f.flags.c_contiguous and f.flags.writeable and f.dtype == float else np.array(f, dtype=float)
            phi, err = np.empty(f.shape[:2]), np.empty(len(f))
            frame = [np.array(a, dtype=float) for a in (contacts.normals, contacts.tangent_s, contacts.tangent_t, contacts.mu)]
            fast(f, *frame, phi, err)
            bad = ~(err <= 0.5 * FORCE_TOL)
        else:
            phi = np.arctan2(np.einsum("nkj,kj->nk", f, contacts.tangent_t), np.einsum("nkj,kj->nk", f, contacts.tangent_s))
            with np.errstate(all="ignore"):
                back = _sss_decode(phi, contacts)
            bad = ~(np.abs(back - f).max(axis=(1, 2)) <= FORCE_TOL)  # (NaN counts as bad)
        if bad.sum() <= 0.1 * len(f):
            # the few rows where the cone matrix is ill-conditioned are kept as they are
            return "sss", (phi, np.flatnonzero(bad), f[bad])
    if k >= 2 and len(f) and np.abs(f.sum(axis=1) - _EZ).max() <= FORCE_TOL:
        return "balance", f[:, :-1]
    return "full", f


def _decode_forces(code: str, data, contacts: Contacts | None) -> np.ndarray:
    if code == "sss":
        phi, rows, kept = data
        with np.errstate(all="ignore"):
            out = _sss_decode(phi, contacts)
        out[rows] = kept
        return out
    if code == "balance":
        return np.concatenate([data, (_EZ - data.sum(axis=1))[:, None, :]], axis=1)
    return np.array(data)


class BoundaryPieces(_Stacked):
    """A region's typed boundary as stacked arrays; item ``j`` is a :class:`BoundaryPiece`, built
    on demand.

    Piece ``j``'s points are ``body[starts[j]:starts[j + 1]]`` followed by ``ends[j]`` (its last
    point, usually the next piece's first). When the bodies stacked equal the region's ``inner``
    polygon (the analytic regions) ``body`` *is* that array, so the boundary is stored once.

    Attributes
    ----------
    types : tuple of str
    contacts : ndarray of bool, shape (p, k)
        The contacts with nonzero force along each piece.
    motion : ndarray of int8, shape (p, k)
        Per contact the index into :data:`MOTIONS` (-1: none).
    sliding : ndarray, shape (p, k, 3)
        Sliding directions (NaN rows for contacts that do not slide).
    starts : ndarray of int, shape (p + 1,)
    body, ends : ndarray, shape (n, 2) and (p, 2) [m]
    force_codes : tuple of str
        Each piece's force encoding (see :data:`FORCE_TOL`).
    force_data : tuple
        Each piece's encoded forces: an array with one row per point, or for ``"sss"`` the
        tuple ``(phi (n, 3), rows (e,), forces (e, 3, 3))`` with the few rows (an ill-conditioned
        cone matrix) that are kept as they are.
    normals : tuple of (ndarray or None)
    stance : Contacts or None
        The contacts (the ``"sss"`` encoding needs their cones).
    """

    __slots__ = ("types", "contacts", "motion", "sliding", "starts", "body", "ends", "force_codes", "force_data",
                 "normals", "stance")
    _ITEM = "piece"

    def __init__(self, types, contacts, motion, sliding, starts, body, ends, force_codes, force_data, normals,
                 stance=None):
        self.types = tuple(str(t) for t in types)
        self.contacts = _readonly(contacts, bool)
        self.motion = _readonly(motion, np.int8)
        self.sliding = _readonly(sliding)
        self.starts = _readonly(starts, np.int64)
        self.body = body if isinstance(body, np.ndarray) and not body.flags.writeable else _readonly(body)
        self.ends = _readonly(ends)
        self.force_codes = tuple(force_codes)
        self.force_data = tuple(tuple(_readonly(y, np.asarray(y).dtype) for y in x) if isinstance(x, tuple) else _readonly(x)
                                for x in force_data)
        self.normals = tuple(None if x is None else _readonly(x) for x in normals)
        self.stance = stance

    @classmethod
    def from_pieces(cls, pieces, share: np.ndarray | None = None, stance: Contacts | None = None) -> BoundaryPieces:
        """Stack a sequence of :class:`BoundaryPiece`; ``share`` is an array the stacked bodies
        may equal (the region's ``inner``), kept as the body instead of a copy; ``stance`` the
        contacts (for the compact force encodings)."""
        if isinstance(pieces, BoundaryPieces):
            return pieces
        pieces = tuple(pieces)
        p = len(pieces)
        pts = [np.asarray(q.points, dtype=float).reshape(-1, 2) for q in pieces]
        forces = [np.asarray(q.forces, dtype=float).reshape(len(x), -1, 3) for q, x in zip(pieces, pts)]
        k = max([f.shape[1] for f in forces] + [0])
        for q in pieces:
            k = max([k] + [int(c) + 1 for c in q.contacts] + [int(c) + 1 for key in MOTIONS for c in q.motion.get(key, [])])
        contacts = np.zeros((p, k), dtype=bool)
        motion = np.full((p, k), -1, dtype=np.int8)
        sliding = np.full((p, k, 3), np.nan)
        for j, q in enumerate(pieces):
            contacts[j, list(q.contacts)] = True
            for key in MOTIONS:
                motion[j, [int(c) for c in q.motion.get(key, [])]] = _MOTION_CODE[key]
            for c, d in q.sliding_directions.items():
                sliding[j, int(c)] = d
        starts = np.concatenate([[0], np.cumsum([len(x) - 1 for x in pts])]).astype(np.int64)
        body = np.concatenate([x[:-1] for x in pts]) if p else np.zeros((0, 2))
        ends = np.array([x[-1] for x in pts]) if p else np.zeros((0, 2))
        if share is not None and share.shape == body.shape and np.array_equal(share, body):
            body = share
        codes, data = [], []
        for j, f in enumerate(forces):
            all_slide = bool(k and (motion[j] == _MOTION_CODE["slide"]).all())
            code, enc = _encode_forces(f, stance, all_slide)
            codes.append(code)
            data.append(enc)
        normals = [None if q.normals is None else np.asarray(q.normals, dtype=float).reshape(-1, 2) for q in pieces]
        return cls([q.type for q in pieces], contacts, motion, sliding, starts, body, ends, codes, data, normals,
                   stance if "sss" in codes else None)

    def __len__(self) -> int:
        return len(self.types)

    def points_of(self, j: int) -> np.ndarray:
        """Points of piece ``j``, shape (n_j, 2) [m] (without building the piece)."""
        return np.concatenate([self.body[self.starts[j] : self.starts[j + 1]], self.ends[j : j + 1]])

    def forces_of(self, j: int) -> np.ndarray:
        """Forces along piece ``j`` for unit weight, shape (n_j, k, 3)."""
        return _decode_forces(self.force_codes[j], self.force_data[j], self.stance)

    def motion_of(self, j: int) -> dict:
        """``{"lift": [...], "roll": [...], "slide": [...]}`` of piece ``j``."""
        row = self.motion[j]
        return {name: [int(c) for c in np.flatnonzero(row == code)] for code, name in enumerate(MOTIONS)}

    def _item(self, j: int) -> BoundaryPiece:
        sliding = {int(c): self.sliding[j, c].copy() for c in range(self.sliding.shape[1])
                   if not np.isnan(self.sliding[j, c, 0])}
        contacts = tuple(int(c) for c in np.flatnonzero(self.contacts[j]))
        return BoundaryPiece(self.types[j], contacts, self.motion_of(j), sliding, self.points_of(j),
                             self.forces_of(j), self.normals[j])

    def __reduce__(self):
        return (_rebuild, (BoundaryPieces, self.__slots__, tuple(getattr(self, a) for a in self.__slots__)))

    def __repr__(self) -> str:
        return f"<BoundaryPieces {list(self.types)}>"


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
        Outward unit normal of the boundary there (the edge's); the direction of failure.
    onset : str
        ``"lift"`` (tip-over: a contact lifts, the others roll), ``"roll"`` (some contacts roll
        while others slide) or ``"slide"`` (every loaded contact slides).
    motion : dict
        ``{"lift": [...], "roll": [...], "slide": [...]}``: each contact's motion at the onset.
    type : str or None
        The type of the boundary piece (``"two-contact"``, ``"SSI"``, ``"SSS"``), None for a
        numeric region without typed pieces (its motion then comes from the support points).
    piece : int or None
        Index into :attr:`Region.pieces`, or None.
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
        Unit directions in which the region is unbounded (empty when it is not).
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
        Whether ``gap <= tol`` was reached.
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
            arr = getattr(self, name)
            if _frozen_xy(arr):  # read-only and its own memory: kept as it is (the analytic route)
                continue
            arr = np.array(arr, dtype=float).reshape(-1, 2) if len(arr) else np.zeros((0, 2))
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if self.box is not None:
            box = np.array(self.box, dtype=float)
            box.setflags(write=False)
            object.__setattr__(self, "box", box)
        # stacked arrays instead of one object per vertex (issue 14); items are built on demand
        object.__setattr__(self, "vertices", SupportPoints.from_points(self.vertices))
        if self.__dict__.get("_pieces") is not None:  # None: a numeric region's pieces, traced on first use
            object.__setattr__(self, "pieces", BoundaryPieces.from_pieces(self.__dict__["_pieces"], share=self.inner,
                                                                          stance=self.contacts))

    def known_pieces(self) -> BoundaryPieces | tuple:
        """:attr:`pieces` if they are at hand, without tracing a numeric region's pieces (then ``()``)."""
        value = self.__dict__.get("_pieces")
        return () if value is None else value

    def __setstate__(self, state):
        # unpickling: the arrays are the unpickler's own, so freeze them in place (no copies)
        for value in state.values():
            _freeze_in_place(value)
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

    def nearest(self, point) -> Nearest:
        """The boundary point nearest to a CoM, the type of its piece and the motion that starts
        there: how the posture would fail from ``point``.

        With typed pieces (:attr:`pieces`: the analytic regions, and numeric ones that carry
        them) the point is on the nearest piece and the motion is that piece's (Sec. 4.3:
        two-contact -> ``"lift"``, SSI -> ``"roll"``, SSS -> ``"slide"``). Without pieces it is
        on the inner polygon, and the motion is the labels (lift / slide / stick, a sticking
        contact rolls) of the edge's end support point nearer to it.

        Parameters
        ----------
        point : array_like, shape (2,)
            A CoM position [m], inside or outside.

        Returns
        -------
        Nearest

        Raises
        ------
        InputError
            A point that is not two finite numbers, or an empty region (it has no boundary).
        """
        from . import _queries

        return _queries.nearest(self, point)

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


# ``pieces`` is a dataclass field (the constructor takes it) read through this property, so that a
# numeric region's typed pieces (issue 15) are traced only when asked for: they cost 8-10 times the
# region itself. ``pieces=None`` in the constructor asks for that; ``()`` means "no pieces".
Region.pieces = property(_get_pieces, _set_pieces,
                         doc="The typed boundary pieces, counter-clockwise (:class:`BoundaryPieces`).")
