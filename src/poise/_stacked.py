"""Stacked results (issue 14): support points and boundary pieces as arrays, built into
:class:`SupportPoint` / :class:`BoundaryPiece` objects on demand (private; the public names are
re-exported by :mod:`poise.region`).
"""

from __future__ import annotations

import threading
import weakref
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .contacts import Contacts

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
    """A read-only array of ``arr``: ``arr`` itself when it already is one that owns its memory
    (nobody can change it, as :func:`_frozen_xy` says), else a read-only copy."""
    if (isinstance(arr, np.ndarray) and arr.dtype == dtype and not arr.flags.writeable and arr.flags.owndata):
        return arr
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
    slots = cls.__slots__
    for name, value in zip(names, values):
        if name not in slots and "_" + name in slots:  # (pickled before it became a property: ``body``)
            name = "_" + name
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
    def _trusted(cls, xy, direction, upper, forces, state) -> SupportPoints:
        """The constructor without its checks and copies, for producers whose arrays already are
        what it would make of them: read-only, of the right dtypes and shapes ((n, 2), (n, 2),
        (n,), (n, k, 3), int8 (n, k)) and nobody else's (the analytic route)."""
        obj = object.__new__(cls)
        obj.xy, obj.direction, obj.upper, obj.forces, obj.state = xy, direction, upper, forces, state
        return obj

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
#: Pieces of at most this many points keep their forces as they are.
_SHORT = 8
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
    """The most compact encoding of a piece's forces (n, k, 3) that rebuilds them to FORCE_TOL
    (``"full"`` for pieces of at most :data:`_SHORT` points: a two-contact segment's two points
    would save 48 bytes for the cost of the check)."""
    k = f.shape[1]
    if len(f) <= _SHORT:
        return "full", f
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


class LazyBoundary:
    """An analytic region's boundary kept compactly (issue 14), its points rebuilt on demand.

    The points of the region's pieces (each piece's first to last point, counter-clockwise) are
    kept as they are, except the interior points of SSS arcs: of those only the normal angles and
    the dual states of a few nodes are kept (:mod:`poise.boundary._compact`), and
    :meth:`decoded` solves for them again. What it rebuilds (the polygons and the arcs' forces)
    is kept in a small cache shared by every region of the process (:data:`CACHE_SIZE` of them,
    the most recently used), not in the region: a region holds about 10 bytes per SSS point
    instead of 56.

    Attributes
    ----------
    stance : Contacts
    theta : ndarray, shape (N,)
        The outward normal angle at every point of every piece [rad] (a shared end counted in both
        pieces).
    npts : ndarray of int, shape (p,)
        Points per piece (both ends included).
    kept : ndarray, shape (N - e, 2)
        The points that are not interior points of an SSS arc [m], in order.
    arcs : tuple of (int, ndarray, ndarray, ndarray)
        Per SSS arc ``(piece, nodes (m,), states (m, 4), end forces (2, 3, 3))``.
    """

    __slots__ = ("stance", "theta", "npts", "kept", "arcs", "__weakref__")

    def __init__(self, stance, theta, npts, kept, arcs):
        self.stance = stance
        self.theta = _readonly(theta)
        self.npts = _readonly(npts, np.int64)
        self.kept = _readonly(kept).reshape(-1, 2)
        self.arcs = tuple((int(j), _readonly(nodes, np.int32), _readonly(y), _readonly(f)) for j, nodes, y, f in arcs)

    def decoded(self) -> _Decoded:
        """The rebuilt boundary (from the cache when it is there)."""
        key = id(self)
        with _CACHE_LOCK:
            _purge()
            hit = _CACHE.get(key)
            if hit is not None and hit[0]() is self:
                _CACHE.move_to_end(key)
                return hit[1]
        out = self._decode()
        self.seed(out)
        return out

    def seed(self, out: _Decoded) -> None:
        """Put the boundary ``out`` in the cache (the analytic route: the arrays it has just
        computed, so that reading a fresh region's polygons costs nothing)."""
        key = id(self)
        with _CACHE_LOCK:
            _purge()
            hit = _CACHE.get(key)
            if hit is not None and hit[0]() is self:
                ref = hit[0]
            else:  # (a dead region's entry under the same id is replaced, never served: ``ref() is self``)
                ref = weakref.ref(self, lambda _ref, key=key: _forget(key))
            _CACHE[key] = (ref, out)
            _CACHE.move_to_end(key)
            while len(_CACHE) > CACHE_SIZE:
                _CACHE.popitem(last=False)

    def _decode(self) -> _Decoded:
        from .boundary import _compact
        from .boundary.assemble import _outer_polygon

        starts = np.concatenate([[0], np.cumsum(self.npts)])
        interior = np.zeros(int(starts[-1]), dtype=bool)
        for j, *_ in self.arcs:
            interior[starts[j] + 1 : starts[j + 1] - 1] = True
        pts = np.empty((len(interior), 2))
        pts[~interior] = self.kept
        forces = {}
        if self.arcs:
            geom, x0, L = _compact.scaled_geometry(self.stance)
            for j, nodes, y, ends in self.arcs:
                T = self.theta[starts[j] : starts[j + 1]]
                xy, f = _compact.decode(geom, T, nodes, y)
                pts[starts[j] + 1 : starts[j + 1] - 1] = x0[:2] + L * xy
                forces[j] = np.concatenate([ends[:1], f, ends[1:]])
        keep = np.ones(len(pts), dtype=bool)
        keep[starts[1:] - 1] = False  # each piece's last point (the next one's first)
        inner = pts[keep]
        outer = _outer_polygon(pts, self.theta)
        for a in (inner, outer, *forces.values()):
            a.setflags(write=False)
        return _Decoded(inner, outer, forces)

    def __reduce__(self):
        return (_rebuild, (LazyBoundary, ("stance", "theta", "npts", "kept", "arcs"),
                           (self.stance, self.theta, self.npts, self.kept, self.arcs)))

    def __repr__(self) -> str:
        return f"<LazyBoundary points={int(self.npts.sum())} kept={len(self.kept)} arcs={len(self.arcs)}>"


@dataclass(frozen=True)
class _Decoded:
    inner: np.ndarray
    outer: np.ndarray
    forces: dict


#: How many regions' rebuilt boundaries :class:`LazyBoundary` keeps (the most recently used).
CACHE_SIZE = 64
_CACHE: OrderedDict = OrderedDict()
_CACHE_LOCK = threading.Lock()


_DEAD: list = []  # ids of collected LazyBoundaries whose entries are still to go


def _forget(key) -> None:
    """A cached region was collected (its weak reference's callback). The garbage collector may
    run this at any allocation, also inside the locked section of this or another thread, so it
    never waits for the lock: the entry goes now if the lock is free, else at the cache's next use.
    (An entry dropped from the cache takes its weak reference, and so this callback, with it.)"""
    _DEAD.append(key)
    if _CACHE_LOCK.acquire(blocking=False):
        try:
            _purge()
        finally:
            _CACHE_LOCK.release()


def _purge() -> None:
    """Drop the entries of collected regions (with :data:`_CACHE_LOCK` held)."""
    while _DEAD:
        key = _DEAD.pop()
        hit = _CACHE.get(key)
        if hit is not None and hit[0]() is None:
            del _CACHE[key]


class BoundaryPieces(_Stacked):
    """A region's typed boundary as stacked arrays; item ``j`` is a :class:`BoundaryPiece`, built
    on demand.

    Piece ``j``'s points are ``body[starts[j]:starts[j + 1]]`` followed by ``ends[j]`` (its last
    point, usually the next piece's first). When the bodies stacked equal the region's ``inner``
    polygon (the analytic regions) ``body`` *is* that array, so the boundary is stored once; an
    analytic region keeps it as a :class:`LazyBoundary` (compact SSS arcs) and ``body`` rebuilds it.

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
        cone matrix) that are kept as they are; ``None`` for ``"arc"`` (an SSS arc of a
        :class:`LazyBoundary`, whose forces are rebuilt with its points).
    normals : tuple of (ndarray or None)
    stance : Contacts or None
        The contacts (the ``"sss"`` encoding needs their cones).
    """

    __slots__ = ("types", "contacts", "motion", "sliding", "starts", "_body", "ends", "force_codes", "force_data",
                 "normals", "stance")
    _ITEM = "piece"

    def __init__(self, types, contacts, motion, sliding, starts, body, ends, force_codes, force_data, normals,
                 stance=None):
        self.types = tuple(str(t) for t in types)
        self.contacts = _readonly(contacts, bool)
        self.motion = _readonly(motion, np.int8)
        self.sliding = _readonly(sliding)
        self.starts = _readonly(starts, np.int64)
        if isinstance(body, LazyBoundary) or (isinstance(body, np.ndarray) and not body.flags.writeable):
            self._body = body
        else:
            self._body = _readonly(body)
        self.ends = _readonly(ends)
        self.force_codes = tuple(force_codes)
        self.force_data = tuple(None if x is None else
                                tuple(_readonly(y, np.asarray(y).dtype) for y in x) if isinstance(x, tuple) else _readonly(x)
                                for x in force_data)
        self.normals = tuple(None if x is None else _readonly(x) for x in normals)
        self.stance = stance

    @classmethod
    def _trusted(cls, types, contacts, motion, sliding, starts, body, ends, force_codes, force_data, normals,
                 stance=None) -> BoundaryPieces:
        """The constructor without its checks and copies, for producers whose arguments already
        are what it would make of them (tuples; read-only arrays of the right dtypes that are
        nobody else's; the analytic route)."""
        obj = object.__new__(cls)
        obj.types, obj.contacts, obj.motion, obj.sliding, obj.starts = types, contacts, motion, sliding, starts
        obj._body, obj.ends, obj.force_codes, obj.force_data = body, ends, force_codes, force_data
        obj.normals, obj.stance = normals, stance
        return obj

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

    @property
    def body(self) -> np.ndarray:
        """Every piece's points but its last, stacked, shape (n, 2) [m]: the region's ``inner``."""
        b = self._body
        return b.decoded().inner if isinstance(b, LazyBoundary) else b

    def points_of(self, j: int) -> np.ndarray:
        """Points of piece ``j``, shape (n_j, 2) [m] (without building the piece)."""
        return np.concatenate([self.body[self.starts[j] : self.starts[j + 1]], self.ends[j : j + 1]])

    def forces_of(self, j: int) -> np.ndarray:
        """Forces along piece ``j`` for unit weight, shape (n_j, k, 3)."""
        if self.force_codes[j] == "arc":  # an SSS arc of a LazyBoundary: rebuilt with its points
            return self._body.decoded().forces[j].copy()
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
