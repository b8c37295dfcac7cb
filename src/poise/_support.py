"""The support answers of the iterative projection and their bookkeeping (private).

Split from :mod:`poise.projection` (behaviour unchanged): :class:`_Support`, the answers gathered
so far in angular order with their certified lines, witness forces, multipliers and contact states;
:func:`_ask`, one batch of support queries; :func:`_seeds`, the Newton seeds for new directions
inside edges; :func:`_edge_gaps`, the gap each edge leaves between the inner and outer polygons.
"""

from __future__ import annotations

import numpy as np

from . import _polygon
from ._conic import solver_failure
from ._oracle import LABEL_TOL_LIFT, LABEL_TOL_SLIDE, Seeds, _Batch
from ._post_kernel import contact_states_fast, raise_fast, raise_near_fast

#: Edges between directions closer than this [rad] are not queried at all.
_MIN_NORMAL_ANGLE = 1e-9


class _Unbounded(Exception):
    pass


_FIELDS = ("theta", "dirs", "xy", "upper", "forces", "y", "local", "level", "pattern")
#: Each line is raised over the support points up to this many places either side of it.
_RAISE_REACH = 3


class _Support:
    """The support answers gathered so far (normalized coordinates), sorted by direction angle.

    With ``to_force`` (shape (3k, 3k): local forces to world forces, an exact-cone oracle's
    :attr:`ForceModel.to_force` restricted to the force columns), the world witness forces are not
    stored but computed from the local ones where asked for (:meth:`forces_at`): a refinement round
    then merges a third fewer numbers.
    """

    def __init__(self, k: int, m: int = 4, mu=None, to_force=None):
        self.mu = None if mu is None else np.asarray(mu, dtype=float)
        self.k = k
        self.to_force = None if to_force is None else np.asarray(to_force, dtype=float)
        self.fields = _FIELDS if to_force is None else tuple(f for f in _FIELDS if f != "forces")
        self.pattern = np.zeros((0, k), dtype=int)  # the answers' contact states (with mu), else -1
        self.theta = np.zeros(0)
        #: the unit directions ``(cos theta, sin theta)``, shape (n, 2), kept with the answers
        self.dirs = np.zeros((0, 2))
        self.xy = np.zeros((0, 2))
        self.upper = np.zeros(0)
        self.forces = np.zeros((0, k, 3))
        self.y = np.zeros((0, m))
        self.local = np.zeros((0, 3 * k))
        self.level = np.zeros(0, dtype=int)  # the oracle's precision level each answer came at
        self.polygons = None  # (answers, inner, outer) once computed exactly

    def drop(self, idx):
        """Forget the answers ``idx`` (re-asked at a finer precision)."""
        self.polygons = None
        keep = np.ones(len(self.theta), dtype=bool)
        keep[idx] = False
        for name in self.fields:
            setattr(self, name, getattr(self, name)[keep])

    def add(self, theta, batch: _Batch, level: int = 0, dirs=None, at=None):
        """Merge the answers ``batch`` for the angles ``theta`` (n,) [rad] into the sorted ones.

        ``dirs`` (n, 2), optional: ``(cos theta, sin theta)`` of the angles taken mod ``2 pi``,
        where the caller has them (the fast path's certification pass). ``at``, optional:
        ``(at_new, at_old)``, the rows (ascending) the new and the old answers take in the merged
        order, where the caller knows it (the new answers then given sorted by angle, and no angle
        shared with an old answer: the order of the stable merge)."""
        self.polygons = None
        n = len(batch.status)
        theta = np.mod(np.asarray(theta, dtype=float), 2 * np.pi)
        y = batch.y if batch.y is not None else np.full((n, self.y.shape[1]), np.nan)
        local = batch.local if batch.local is not None else np.full((n, self.local.shape[1]), np.nan)
        if self.mu is not None:
            # the contact states at the refinement's label thresholds, read once per answer
            # (compiled once the certification kernel is loaded: the same states)
            pat = contact_states_fast(local, self.mu, LABEL_TOL_LIFT, LABEL_TOL_SLIDE)
        else:
            pat = np.full((n, self.pattern.shape[1]), -1, dtype=int)
        if dirs is None:
            dirs = np.column_stack([np.cos(theta), np.sin(theta)])
        new = {"theta": theta, "dirs": dirs, "xy": batch.xy,
               "upper": batch.upper, "forces": batch.forces, "y": y, "local": local,
               "level": np.full(n, level, dtype=int), "pattern": pat}
        # Merge the new answers into the sorted ones (the order a stable sort of the old answers
        # followed by the new would give): new answer j (sorted) goes after every old answer with
        # theta <= its own, and the old answers move up by the new ones placed before them.
        n_old = len(self.theta)
        if at is not None:
            at_new, at_old = at
            self._merge(new, at_new, at_old, np.arange(n_old, n_old + n))
            self._raise(at_new)
            return
        order = np.argsort(theta, kind="stable")
        if n_old == 0:
            # (the first answers: the merge below is their stable sort)
            for name in self.fields:
                old, add = getattr(self, name), new[name]
                setattr(self, name, np.asarray(add[order], dtype=np.result_type(old, add)))
            self._raise(np.arange(n))
            return
        pos = np.searchsorted(self.theta, theta[order], side="right")
        at_new = pos + np.arange(n)
        at_old = np.arange(n_old) + np.searchsorted(pos, np.arange(n_old), side="right")
        self._merge(new, at_new, at_old, n_old + order)
        self._raise(at_new)

    def _merge(self, new: dict, at_new, at_old, take_new) -> None:
        """Every field merged with ``new``'s: old answer ``j`` to row ``at_old[j]``, new answer
        ``take_new[j]`` to row ``at_new[j]`` (``at_new`` and ``at_old`` together a permutation of the
        rows). One gather per field from the old rows followed by the new (the dtype
        ``np.result_type`` of both, as :func:`np.concatenate` promotes): the same copies as
        scattering the old and the new rows into an empty array, with two numpy calls a field
        instead of four."""
        n_old = len(at_old)
        gather = np.empty(n_old + len(at_new), dtype=np.intp)
        gather[at_old] = np.arange(n_old)
        gather[at_new] = take_new
        for name in self.fields:
            setattr(self, name, np.concatenate((getattr(self, name), new[name])).take(gather, axis=0))

    def forces_at(self, idx) -> np.ndarray:
        """World witness forces (len(idx), k, 3) of the answers ``idx``."""
        if self.to_force is None:
            return self.forces[idx]
        return (self.local[idx] @ self.to_force.T).reshape(-1, self.k, 3)

    def _raise(self, at_new):
        """Every support point is feasible, so each line may be raised to the largest d . p of the
        points near it in angle: this keeps rounding in a dual bound from cutting a feasible point.
        (Only the lines within :data:`_RAISE_REACH` places of a new answer see new neighbours; the
        others were raised over the same neighbours before, which leaves them as they are.)"""
        n_all = len(self.theta)
        reach = min(_RAISE_REACH, n_all - 1)
        if reach <= 0:
            return
        xy, dirs = self.xy, self.dirs
        # (compiled once the certification kernel is loaded: the mask below and the raise in one call)
        if raise_near_fast(xy, dirs, self.upper, reach, np.asarray(at_new)):
            return
        if len(at_new) * (2 * reach + 1) < n_all:
            near = np.zeros(n_all, dtype=bool)
            near[(at_new[:, None] + np.arange(-reach, reach + 1)[None, :]) % n_all] = True
        else:
            near = np.ones(n_all, dtype=bool)
        # (compiled once the certification kernel is loaded: the same products and maxima)
        if raise_fast(xy, dirs, self.upper, reach, near):
            return
        # the points padded cyclically by reach on both sides: neighbour s places away is a slice
        xp = np.concatenate([xy[n_all - reach :], xy, xy[:reach]])
        best = np.full(n_all, -np.inf)
        for s_ in range(1, reach + 1):
            for nb in (xp[reach - s_ : reach - s_ + n_all], xp[reach + s_ : reach + s_ + n_all]):
                best = np.maximum(best, dirs[:, 0] * nb[:, 0] + dirs[:, 1] * nb[:, 1])
        self.upper = np.maximum(self.upper, np.where(near, best, -np.inf))


def _ask(oracle, support: _Support, thetas, seeds=None) -> str:
    thetas = np.asarray(thetas, dtype=float)
    batch = oracle.query_many(np.column_stack([np.cos(thetas), np.sin(thetas)]), seeds)
    st = batch.status
    if "unbounded" in st:
        raise _Unbounded()
    if "failed" in st:
        raise solver_failure("support query", [s for s in st if s == "failed"][0])
    if "infeasible" in st:
        if all(s == "infeasible" for s in st):
            return "infeasible"
        raise solver_failure("support query", "infeasible in some directions and feasible in others")
    support.add(thetas, batch, _level(oracle))
    return "ok"


def _level(oracle) -> int:
    """The oracle's precision level: 0 default, 1 Newton-refined, 2 tight and refined."""
    return 2 if getattr(oracle, "tight", False) else 1 if getattr(oracle, "refine", False) else 0


#: Junction queries also try each end's pattern from the two end answers interpolated.
_JUNCTION_BLEND = True


def _seeds(oracle, support: _Support, edges, new_thetas, pat=None):
    """Newton seeds for new directions inside edges between consecutive answers: one
    :class:`~poise._oracle.Seeds` whose arrays stack the alternatives tried in turn (shapes
    (n, A, k), (n, A, 4), (n, A, 3k); a row of an alternative with a negative pattern entry is
    skipped, and its seed is left at zero).

    An edge whose two ends have their contacts in the same states lies on one smooth piece: the
    two end answers are interpolated, with that pattern. An edge across a junction (different
    states) is tried with the pattern of its nearer end, seeded by that end's answer, then with
    the other end's: a junction query usually lands at a corner or on one of the two pieces,
    where one of them is the active set. Newton verifies what
    it returns (primal and dual feasibility); a query no pattern solves goes to Clarabel.
    """
    newton = getattr(oracle, "newton", None)
    if newton is None or not len(edges):
        return None
    edges = np.asarray(edges)
    n_ans = len(support.theta)
    if pat is None:
        pat = support.pattern if support.mu is not None else newton.patterns(support.local, LABEL_TOL_LIFT, LABEL_TOL_SLIDE)
    a, b = edges, (edges + 1) % n_ans
    fin = np.isfinite(support.y).all(axis=1) & (pat >= 0).all(axis=1)
    same = (pat[a] == pat[b]).all(axis=1) & fin[a] & fin[b]
    span = np.mod(support.theta[b] - support.theta[a], 2 * np.pi)
    w = np.where(span > 0, np.mod(np.asarray(new_thetas) - support.theta[a], 2 * np.pi) / np.where(span > 0, span, 1), 0.5)
    # smooth edges: interpolate; junctions: the nearer end first, then the other
    near = np.where(w <= 0.5, a, b)
    far = np.where(w <= 0.5, b, a)
    second = ~same & fin[far]
    both = ~same & fin[a] & fin[b]
    blend = _JUNCTION_BLEND and bool(both.any())
    n_alt = 1 + int(second.any()) + 2 * int(blend)
    n, k = len(edges), pat.shape[1]
    ys, locs = support.y, support.local
    patterns = np.full((n, n_alt, k), -1, dtype=np.int64)
    y0 = np.zeros((n, n_alt, ys.shape[1]))
    f0 = np.zeros((n, n_alt, locs.shape[1]))
    w1 = np.where(same, w, (near == b).astype(float))[:, None]
    y0[:, 0] = (1 - w1) * ys[a] + w1 * ys[b]
    f0[:, 0] = (1 - w1) * locs[a] + w1 * locs[b]
    patterns[:, 0] = np.where((same | fin[near])[:, None], pat[near], -1)
    col = 1
    if second.any():
        r = np.flatnonzero(second)
        patterns[r, col] = pat[far[r]]
        y0[r, col] = ys[far[r]]
        f0[r, col] = locs[far[r]]
        col += 1
    if blend:
        # then each end's pattern from the two answers interpolated: the multipliers move with the
        # direction, and an end's own answer can be too far for Newton's steps to come back from
        r = np.flatnonzero(both)
        wr = w[r][:, None]
        ar, br = a[r], b[r]
        yw = (1 - wr) * ys[ar] + wr * ys[br]
        fw = (1 - wr) * locs[ar] + wr * locs[br]
        patterns[r, col], y0[r, col], f0[r, col] = pat[near[r]], yw, fw
        patterns[r, col + 1], y0[r, col + 1], f0[r, col + 1] = pat[far[r]], yw, fw
    return Seeds(patterns, y0, f0)


def _edge_gaps(support: _Support):
    """Per edge between consecutive directions: the triangle between the inner edge and the two
    supporting lines (the part of the outer polygon the edge does not cover), and the angle step."""
    th, pts, up, dirs = support.theta, support.xy, support.upper, support.dirs
    nxt = _polygon.roll1(np.arange(len(th)), -1)
    p0, p1 = pts, pts[nxt]
    d0, d1 = dirs, dirs[nxt]
    h0, h1 = up, up[nxt]
    det = d0[:, 0] * d1[:, 1] - d0[:, 1] * d1[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        ox = (h0 * d1[:, 1] - h1 * d0[:, 1]) / det
        oy = (d0[:, 0] * h1 - d1[:, 0] * h0) / det
        e = p1 - p0
        g = 0.5 * np.abs(e[:, 0] * (oy - p0[:, 1]) - e[:, 1] * (ox - p0[:, 0]))
    dth = np.mod(th[nxt] - th, 2 * np.pi)
    g = np.where(np.isfinite(g) & (det > 0), g, np.inf)
    # directions closer than this are never split again: their lines meet ill-conditioned
    g[dth < _MIN_NORMAL_ANGLE] = 0.0
    return g, dth, e


def _even_steps(counts) -> np.ndarray:
    """For each count ``q``, the fractions ``1 / (q + 1), ..., q / (q + 1)`` (``q`` evenly spaced
    interior points of an edge), concatenated: shape ``(sum(counts),)``."""
    counts = np.asarray(counts, dtype=int)
    total = int(counts.sum()) if len(counts) else 0
    if total == 0:
        return np.zeros(0)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    j = np.arange(total) - first + 1
    return j / np.repeat(counts + 1, counts)


def _nearest(theta: np.ndarray, t: float) -> int:
    d = np.abs(np.mod(theta - t + np.pi, 2 * np.pi) - np.pi)
    return int(np.argmin(d))
