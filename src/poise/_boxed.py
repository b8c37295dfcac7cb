"""Support queries of a box-clipped unbounded region, ``R~ ∩ B`` (private; used by :mod:`poise.projection`).

An unbounded region is clipped to a box ``B``; its support function ``h_{R∩B}(d)`` is one
support program with the four box rows added (:class:`poise._oracle._ExactOracle` with a
``box``), which only Clarabel solves: the batched Newton solver models the plain program. But
``R~ ∩ B ⊂ R~``, so wherever the unclipped program's maximizer ``p`` lies in ``B``, ``p`` is also
the clipped program's maximizer, with the same witness forces, and the unclipped certified bound
``h_upper(d) >= h_R(d) >= h_{R∩B}(d)`` bounds the clipped region too (the tighter of it and the
box's own support is kept). On a region clipped by a box of ten stance sizes most of the boundary
(its curved pieces) lies inside the box, and those queries go to Newton like a bounded region's;
only directions whose maximizer leaves the box (the box's sides and corners, the directions of
the recession cone) need the clipped program.
"""

from __future__ import annotations

import numpy as np

from ._oracle import Seeds, _Batch, _ExactOracle
from .contacts import Contacts

#: A direction is sent to the unclipped program first only if ``d . r <= -_POLAR_MARGIN`` for every
#: extreme ray ``r`` of the recession cone (``h_R(d)`` finite, with room for the rays' resolution);
#: the others are unbounded there, and the clipped program answers them at once.
_POLAR_MARGIN = 1e-6


class _BoxedOracle:
    """The exact-cone oracle of ``R~ ∩ box``: the unclipped oracle (Newton, then Clarabel) where its
    answer lies in the box, the clipped one (Clarabel with the box rows) elsewhere.

    Parameters
    ----------
    contacts : Contacts
    box : ndarray, shape (2, 2)
        ``[[xmin, ymin], [xmax, ymax]]`` [m], world coordinates.
    rays : ndarray, shape (q, 2)
        Extreme rays of the recession cone (:func:`poise._recession._recession_rays`): directions
        ``d`` with ``d . r >= 0`` for some ray are unbounded for the unclipped program.
    free : _ExactOracle, optional
        The unclipped oracle to reuse (a Newton solver, no box); default: a new one.
    """

    def __init__(self, contacts: Contacts, box: np.ndarray, rays: np.ndarray, free: _ExactOracle | None = None):
        # (``free``: the unclipped oracle that found the region unbounded, with its solver, interior
        # point and Newton solver built; its solves so far are not counted here)
        self.free = _ExactOracle(contacts) if free is None else free
        self._free0 = self.free.n_solves
        self.clipped = _ExactOracle(contacts, box)
        self.model = self.free.model
        self.norm = self.free.norm
        self.contacts = contacts
        self.m = self.free.m
        self.newton = self.free.newton
        self.box = self.clipped.box  # normalized (the closed-form start is skipped for a box)
        self.rays = np.asarray(rays, dtype=float).reshape(-1, 2)
        self.n_free = 0  # queries answered by the unclipped program (counted in n_solves)

    # precision and recentring apply to both programs
    def _both(self, name, value):
        setattr(self.free, name, value)
        setattr(self.clipped, name, value)

    refine = property(lambda self: self.clipped.refine, lambda self, v: self._both("refine", v))
    tight = property(lambda self: self.clipped.tight, lambda self, v: self._both("tight", v))
    polish_shift = property(lambda self: self.clipped.polish_shift, lambda self, v: self._both("polish_shift", v))

    @property
    def shift(self) -> np.ndarray:
        return self.clipped.shift

    def recenter(self, xy: np.ndarray) -> None:
        self.free.recenter(xy)
        self.clipped.recenter(xy)

    @property
    def n_solves(self) -> int:
        return self.free.n_solves - self._free0 + self.clipped.n_solves

    @property
    def certified(self) -> bool:
        return self.free.certified and self.clipped.certified

    def reserve(self) -> float:
        return self.clipped.reserve()

    def _in_box(self, xy: np.ndarray) -> np.ndarray:
        lo, hi = self.box
        return np.isfinite(xy).all(axis=1) & (xy >= lo).all(axis=1) & (xy <= hi).all(axis=1)

    def query_many(self, dirs: np.ndarray, seeds=None) -> _Batch:
        """Support answers of ``R~ ∩ box`` for directions (n, 2), in the oracle's normalized
        coordinates (see :meth:`poise._oracle._ExactOracle.query_many`; ``seeds`` are for the
        unclipped program's Newton solver)."""
        dirs = np.asarray(dirs, dtype=float)
        n = len(dirs)
        polar = (dirs @ self.rays.T <= -_POLAR_MARGIN).all(axis=1) if len(self.rays) else np.ones(n, dtype=bool)
        first = np.flatnonzero(polar)
        status = np.full(n, "", dtype=object)
        xy = np.full((n, 2), np.nan)
        upper = np.full(n, np.inf)
        k = self.model.k
        forces = np.full((n, k, 3), np.nan)
        y = np.full((n, self.m), np.nan)
        local = np.full((n, 3 * k), np.nan)
        if len(first):
            sub = seeds
            if seeds is not None and len(first) < n:
                sub = Seeds(seeds.pattern[first], seeds.y0[first], seeds.f0[first]) if isinstance(seeds, Seeds) else None
            got = self.free.query_many(dirs[first], sub)
            ok = (np.asarray(got.status, dtype=object) == "optimal") & self._in_box(got.xy)
            take = first[ok]
            self.n_free += len(take)
            status[take] = "optimal"
            xy[take], forces[take], local[take] = got.xy[ok], got.forces[ok], got.local[ok]
            y[take] = got.y[ok]
            # the unclipped bound holds for the clipped region; the box's own support may be tighter
            d = dirs[take]
            lo, hi = self.box
            box_sup = np.maximum(d[:, 0] * lo[0], d[:, 0] * hi[0]) + np.maximum(d[:, 1] * lo[1], d[:, 1] * hi[1])
            upper[take] = np.maximum(np.minimum(got.upper[ok], box_sup), np.einsum("ij,ij->i", d, got.xy[ok]))
        rest = np.flatnonzero(status == "")
        if len(rest):
            got = self.clipped.query_many(dirs[rest])
            status[rest] = np.asarray(got.status, dtype=object)
            xy[rest], upper[rest], forces[rest] = got.xy, got.upper, got.forces
            y[rest], local[rest] = got.y, got.local
        return _Batch(status.tolist(), xy, upper, forces, y, local)
