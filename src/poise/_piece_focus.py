"""The local trace's pruning (:func:`poise.pieces.trace_window` with a query point, for
:meth:`poise.Region.nearest`): intervals of normals whose boundary stretch provably holds no point
nearest to the query are not refined (docs/conventions.md, "Nearest on numeric regions: the local
trace"). Split from :mod:`poise._piece_trace`, whose ``_refine`` asks ``tracer.focus.prune``.
"""

from __future__ import annotations

import numpy as np


class _Focus:
    """Pruning for a trace that serves one query point ``p`` (normalized): the boundary point
    nearest to ``p`` is the support point at the normals that minimize
    ``g(theta) = h(theta) - d(theta) . p`` (inside and outside alike; docs/conventions.md,
    "Nearest on numeric regions: the local trace").

    Two lower bounds for the stretch of boundary between two answers ``a`` and ``b`` (both in the
    region, at normals ``t_a < t_b``) against two upper bounds for the nearest distance:

    * every answer ``x`` at ``theta`` bounds ``min g <= d(theta) . (x - p)``, and between ``a``
      and ``b`` ``g >= max(d . (a - p), d . (b - p))`` at every normal;
    * the stretch lies in the triangle of the chord ``ab`` and the two supporting lines (for
      ``0 < t_b - t_a < pi / 2``), so its distance from ``p`` is at least the triangle's; every
      answer bounds the nearest distance by ``|x - p|`` (and, ``p`` inside, by ``g``).

    An interval that either bound puts farther than the best (plus ``slack``, the answers'
    suboptimality and the tracer's own tolerance) holds no nearest point: it is not refined (its
    pieces are left out).
    """

    __slots__ = ("p", "inside", "floor", "best", "best_dist", "slack", "n_pruned")

    def __init__(self, p, slack, inside, floor=True):
        self.p = np.asarray(p, dtype=float)
        self.inside = bool(inside)
        #: use the support-function floor (False: the distance test only, which keeps the pieces
        #: that meet at a nearest corner: their ends there are as near as the corner)
        self.floor = bool(floor)
        self.best = np.inf
        self.best_dist = np.inf
        self.slack = float(slack)
        self.n_pruned = 0

    def _g(self, s):
        return np.cos(s.theta) * (s.xy[0] - self.p[0]) + np.sin(s.theta) * (s.xy[1] - self.p[1])

    def _see(self, s):
        g = self._g(s)
        self.best = min(self.best, g)
        dist = float(np.hypot(s.xy[0] - self.p[0], s.xy[1] - self.p[1]))
        self.best_dist = min(self.best_dist, dist, g if self.inside else np.inf)

    def prune(self, a, b) -> bool:
        self._see(a)
        self._see(b)
        lo = _interval_floor(a.theta, b.theta, a.xy - self.p, b.xy - self.p) if self.floor else -np.inf
        if lo > self.best + self.slack or _triangle_distance(a, b, self.p) > self.best_dist + self.slack:
            self.n_pruned += 1
            return True
        return False


def _triangle_distance(a, b, p) -> float:
    """Distance from ``p`` to the triangle of the chord ``ab`` and the supporting lines at ``a``
    and ``b`` (0 inside it), or 0 when their angle step is not in ``(0, pi / 2)``."""
    dt = b.theta - a.theta
    if not (0 < dt < 0.5 * np.pi):
        return 0.0
    ta = np.array([-np.sin(a.theta), np.cos(a.theta)])
    db = np.array([np.cos(b.theta), np.sin(b.theta)])
    alpha = db @ (b.xy - a.xy) / np.sin(dt)
    if not (np.isfinite(alpha) and alpha >= 0):
        return 0.0
    o = a.xy + alpha * ta
    tri = np.array([a.xy, o, b.xy])
    # inside (or on) the triangle: no edge separates p from the third vertex
    sides = [(0, 1, 2), (1, 2, 0), (2, 0, 1)]
    def cross(u, v, w):
        return (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0])
    if all(cross(tri[i], tri[j], p) * cross(tri[i], tri[j], tri[m]) >= 0 for i, j, m in sides):
        return 0.0
    best = np.inf
    for i, j, _m in sides:
        e = tri[j] - tri[i]
        ee = float(e @ e)
        t = 0.0 if ee == 0 else min(1.0, max(0.0, float((p - tri[i]) @ e) / ee))
        q = tri[i] + t * e
        best = min(best, float(np.hypot(*(p - q))))
    return best


def _interval_floor(t0, t1, u, w) -> float:
    """``min over theta in [t0, t1] of max(d(theta) . u, d(theta) . w)``, exactly: at the ends, at
    the angles where the two are equal, or at the minimum of either one."""
    cand = [t0, t1]
    e = u - w
    if e @ e > 0:
        c = np.arctan2(e[1], e[0]) + 0.5 * np.pi  # d . e = 0
        cand += [c, c + np.pi]
    for v in (u, w):
        if v @ v > 0:
            cand.append(np.arctan2(v[1], v[0]) + np.pi)
    th = np.array(cand, dtype=float)
    # each candidate angle moved into [t0, t0 + 2 pi), kept if within the interval
    th = np.concatenate([th[:2], t0 + np.mod(th[2:] - t0, 2 * np.pi)])
    th = th[(th >= t0) & (th <= t1)]
    d = np.column_stack([np.cos(th), np.sin(th)])
    return float(np.maximum(d @ u, d @ w).min())
