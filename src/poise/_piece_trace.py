"""The tracer behind :mod:`poise.pieces`: support samples in the oracle's normalized coordinates,
junctions located by bisection in the normal's angle, linear pieces detected and closed by their
closed forms, the pieces assembled (the algorithm is described in :mod:`poise.pieces`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .contacts import Contacts
from .region import BoundaryPiece

#: Junctions are bisected down to this step in the normal's angle [rad].
THETA_TOL = 1e-10
#: Two answers closer than this (normalized: the stance has unit size) are one point (a corner).
_POINT_TOL = 1e-9
#: The same for answers Newton could not verify (interior-point answers at corners).
_POINT_TOL_INEXACT = 1e-7
#: Pieces shorter than this (normalized) are dropped (junction round-off).
_MIN_PIECE = 1e-6
#: A support answer this close to a chord's line (normalized) lies on it (a linear piece).
_FACE_TOL = 1e-8
#: Two piece ends this close (normalized) are one point, when joining pieces.
_MATCH_TOL = 1e-5
#: Closed-form ends are used when their line's normal matches and they lie this close
#: (normalized) to the numeric ones (which may stop short of a junction next to an answer Newton
#: could not verify); neighbouring ends this close are moved onto them.
_CLOSED_TOL = 1e-3
_INITIAL = 32

_LIFT, _SLIDE, _STICK = 0, 1, 2


def piece_type(n_roll: int, n_slide: int) -> str:
    """The type name of an active set with ``n_roll`` rolling and ``n_slide`` sliding contacts.

    ``two-contact`` (2, 0), ``SSI`` (1, 2) and ``SSS`` (0, 3) keep the paper's names (Theorem 1);
    every other active set is ``"R<n_roll>S<n_slide>"``, e.g. ``"R0S4"`` (four contacts sliding).
    """
    named = {(2, 0): "two-contact", (1, 2): "SSI", (0, 3): "SSS"}
    return named.get((int(n_roll), int(n_slide)), f"R{int(n_roll)}S{int(n_slide)}")


@dataclass(frozen=True, eq=False)
class PieceTrace:
    """Typed pieces with how each was obtained.

    Attributes
    ----------
    pieces : tuple of BoundaryPiece
        Counter-clockwise; consecutive pieces share their end points (up to :data:`THETA_TOL`
        times the local radius of curvature), except across a corner, where both end at it.
    linear : tuple of bool
        Per piece: a straight segment (its maximizers at one normal) or a curve.
    closed_form : tuple of bool
        Per piece: its end points come from a closed form (Prop. 2.2 or eq. 7-8).
    exact : tuple of bool
        Per piece: every point is a Newton-verified support answer (or a closed form).
    n_solves : int
        Clarabel solves used.
    n_newton : int
        Newton solves used.
    """

    pieces: tuple
    linear: tuple
    closed_form: tuple
    exact: tuple
    n_solves: int
    n_newton: int


class _Sample:
    __slots__ = ("theta", "xy", "v", "y", "pat", "exact")

    def __init__(self, theta, xy, v, y, pat, exact):
        self.theta, self.xy, self.v, self.y, self.pat, self.exact = theta, xy, v, y, pat, exact

    def shifted(self, dt):
        return _Sample(self.theta + dt, self.xy, self.v, self.y, self.pat, self.exact)


class _Tracer:
    """The sampling state of one stance, in the oracle's normalized coordinates."""

    def __init__(self, contacts: Contacts, tol: float, max_solves: int):
        from ._oracle import LABEL_TOL_LIFT, LABEL_TOL_SLIDE, _ExactOracle

        self.contacts = contacts
        self.oracle = _ExactOracle(contacts, use_newton=True)
        self.model = self.oracle.model
        self.newton = self.oracle.newton
        self.k = contacts.k
        self.tol = tol
        self.max_solves = max_solves
        self.labels = (LABEL_TOL_LIFT, LABEL_TOL_SLIDE)
        self.n_newton = 0
        self.status = "bounded"
        #: the local trace's pruning (poise._piece_focus._Focus), or None
        self.focus = None
        #: linear pieces found with closed-form ends: (normal, start, end) samples
        self.faces = []

    # -- support answers ---------------------------------------------------------------------
    def _pattern(self, v):
        from ._conic import contact_states

        st = contact_states(v.reshape(1, self.k, 3), self.contacts.mu, tol_lift=self.labels[0], tol_slide=self.labels[1])
        return tuple(int(s) for s in st[0])

    def _newton(self, theta, pat, y0, v0):
        """A verified Newton answer at ``theta`` with active set ``pat``, or None."""
        return self._newton_many([theta], pat, [y0], [v0])[0]

    def _newton_many(self, thetas, pat, y0s, v0s):
        """Verified Newton answers (or None) at each of ``thetas`` with one active set ``pat``,
        seeded by ``y0s`` (n, 4) and ``v0s`` (n, 3k): one vectorized solve (the rows are
        independent)."""
        out = [None] * len(thetas)
        if self.newton is None or min(pat) < 0:
            return out
        if sum(q != _LIFT for q in pat) < 2:
            # one loaded contact (the CoM above its foot, a corner): its 4 balance rows act on 3
            # force unknowns, so the Newton system is singular and can never be verified
            return out
        rows = [j for j, y0 in enumerate(y0s) if y0 is not None and np.isfinite(y0).all()]
        if not rows:
            return out
        th = np.array([thetas[j] for j in rows], dtype=float)
        d = np.column_stack([np.cos(th), np.sin(th)])
        y0 = np.array([y0s[j] for j in rows])
        v0 = np.array([v0s[j] for j in rows]).reshape(len(rows), self.k, 3)
        ok, y, v = self.newton.solve(d, pat, y0, v0, self.oracle.shift)
        self.n_newton += len(rows)
        xy = v @ self.model.psi.T
        for r, j in enumerate(rows):
            if ok[r]:
                out[j] = _Sample(thetas[j], xy[r], v[r], y[r], tuple(pat), True)
        return out

    def _near(self, v, pat):
        """Active sets one label away from ``pat``: contacts whose force or friction reserve is
        within ten times its label tolerance switch (lift <-> slide, slide <-> stick), one at a
        time and all together. Near a junction the labels read off an interior-point answer can
        be off; Newton then verifies the true one."""
        loc = v.reshape(self.k, 3)
        mag = np.linalg.norm(loc, axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
            res = 1 - np.hypot(loc[:, 0], loc[:, 1]) / (self.contacts.mu * loc[:, 2])
        flips = []
        for i, st in enumerate(pat):
            if st == _LIFT and mag[i] <= 10 * self.labels[0]:
                flips.append((i, _SLIDE))
            elif st == _SLIDE and res[i] <= 10 * self.labels[1] and mag[i] > 10 * self.labels[0]:
                flips.append((i, _STICK))
            elif st == _SLIDE and mag[i] <= 10 * self.labels[0]:
                flips.append((i, _LIFT))
            elif st == _STICK and res[i] <= 10 * self.labels[1]:
                flips.append((i, _SLIDE))
        out = []
        for i, to in flips[:4]:
            q = list(pat)
            q[i] = to
            out.append(tuple(q))
        if len(flips) > 1:
            q = list(pat)
            for i, to in flips[:4]:
                q[i] = to
            out.append(tuple(q))
        return out

    def clarabel(self, theta, alt=()):
        """Clarabel's answer at ``theta``, made exact by Newton on its own active set or on one
        of ``alt`` (the neighbours' active sets: labels read near a junction can be off)."""
        d = np.array([[np.cos(theta), np.sin(theta)]])
        b = self.oracle.query_many(d)
        st = b.status[0]
        if st != "optimal":
            self.status = st
            raise _Stop(st)
        v, y = b.local[0], (b.y[0] if b.y is not None else None)
        pat = self._pattern(v)
        # (each candidate once: one direction and one seed give one Newton answer)
        for p in dict.fromkeys((pat, *alt, *self._near(v, pat))):
            s = self._newton(theta, p, y, v)
            if s is not None:
                return s
        return self._off_face(_Sample(theta, b.xy[0], v, y, pat, False))

    def _off_face(self, s):
        """An unverified answer ``s`` that lies strictly inside a linear piece found already (with
        closed-form ends) is moved onto the piece's end on its side of the piece's normal: a point
        inside a segment maximizes only the segment's own normal, so ``s`` is an answer at a normal
        a hair off it, where Clarabel's objective is flat along the segment to within its
        tolerance and its answer lands anywhere on it; the true answer is within (radius of
        curvature) x (normal offset) of that end. (Left there, it would send the neighbouring arc
        back along the segment.)"""
        for tf, lo, hi in self.faces:
            e = hi.xy - lo.xy
            ee = float(e @ e)
            r = s.xy - lo.xy
            # (on the line through the exact ends: tf, read off answers, is off by their rounding
            # over the piece's length)
            if ee > 0 and 0 < r @ e / ee < 1 and abs(e[0] * r[1] - e[1] * r[0]) <= _FACE_TOL * np.sqrt(ee):
                end = lo if np.mod(s.theta - tf + np.pi, 2 * np.pi) - np.pi < 0 else hi
                return _Sample(s.theta, end.xy.copy(), end.v.copy(), s.y, s.pat, False)
        return s

    def clarabel_many(self, thetas):
        """:meth:`clarabel` at each of ``thetas`` (no ``alt``): the same answers, with the Newton
        attempts of one rank (own active set first, then the near ones in order) batched by
        active set."""
        pend = []  # (index, v, y, pat, candidates)
        out = [None] * len(thetas)
        for j, theta in enumerate(thetas):
            b = self.oracle.query_many(np.array([[np.cos(theta), np.sin(theta)]]))
            if b.status[0] != "optimal":
                self.status = b.status[0]
                raise _Stop(b.status[0])
            v, y = b.local[0], (b.y[0] if b.y is not None else None)
            pat = self._pattern(v)
            out[j] = _Sample(theta, b.xy[0], v, y, pat, False)
            pend.append((j, v, y, pat, list(dict.fromkeys((pat, *self._near(v, pat))))))
        rank = 0
        while pend:
            groups: dict = {}
            for q in pend:
                if rank < len(q[4]):
                    groups.setdefault(q[4][rank], []).append(q)
            done = set()
            for p, qs in groups.items():
                got = self._newton_many([thetas[q[0]] for q in qs], p, [q[2] for q in qs], [q[1] for q in qs])
                for q, s in zip(qs, got):
                    if s is not None:
                        out[q[0]] = s
                        done.add(q[0])
            rank += 1
            pend = [q for q in pend if q[0] not in done and rank < len(q[4])]
        return out

    def between(self, a, b, theta):
        """An answer at ``theta`` between two answers: Newton on their active sets (seeded by
        interpolation) first, Clarabel if neither verifies."""
        w = (theta - a.theta) / (b.theta - a.theta)
        order = (a, b) if w <= 0.5 else (b, a)
        for s in order:
            if s.exact and s.y is not None:
                o = b if s is a else a
                if o.exact and o.pat == s.pat:
                    if s is order[1]:
                        break  # (the same Newton solve, seeded the same, has just failed)
                    y0, v0 = (1 - w) * a.y + w * b.y, (1 - w) * a.v + w * b.v
                else:
                    y0, v0 = s.y, s.v
                got = self._newton(theta, s.pat, y0, v0)
                if got is not None:
                    return got
        return self.clarabel(theta, alt=tuple({a.pat, b.pat}))

    @property
    def n_solves(self):
        return self.oracle.n_solves


class _Stop(Exception):
    pass


def _sag(a, b):
    """Height over the chord ``ab`` of the triangle its two supporting lines make (normalized)."""
    dt = b.theta - a.theta
    s = np.sin(dt)
    if abs(dt) < 1e-14 or s <= 0:
        return 0.0 if np.linalg.norm(b.xy - a.xy) <= _POINT_TOL else np.inf
    da = np.array([np.cos(a.theta), np.sin(a.theta)])
    db = np.array([np.cos(b.theta), np.sin(b.theta)])
    ta = np.array([-da[1], da[0]])
    alpha = db @ (b.xy - a.xy) / s
    o = a.xy + alpha * ta
    e = b.xy - a.xy
    ne = np.linalg.norm(e)
    if ne == 0:
        return 0.0
    return abs(e[0] * (o[1] - a.xy[1]) - e[1] * (o[0] - a.xy[0])) / ne


def _chord_normal(a, b):
    """The outward normal angle of the chord ``ab``, unwrapped into ``(a.theta, b.theta)`` if it
    falls there, else the middle angle."""
    e = b.xy - a.xy
    t = np.arctan2(-e[0], e[1])  # outward normal (e_y, -e_x) of a counter-clockwise chord
    t = a.theta + np.mod(t - a.theta, 2 * np.pi)
    if not (a.theta < t < b.theta):
        return 0.5 * (a.theta + b.theta), False
    return t, True


def _approach(tr, s, tf):
    """Follow the curve of the verified answer ``s`` by Newton continuation towards the normal
    ``tf`` (geometric steps), to the last verified answer: the limit of the curve where a linear
    piece starts. Unverified answers (corners) are returned as they are."""
    if not s.exact:
        return s
    gap = tf - s.theta
    cur = s
    for _ in range(40):
        if abs(gap) <= THETA_TOL:
            break
        gap *= 0.5
        nxt = tr._newton(tf - gap, s.pat, cur.y, cur.v)
        if nxt is None:
            continue
        cur = nxt
        gap = tf - cur.theta
    return cur


def _face_pattern(tr, c, a, b):
    """The active set of a linear piece from ``a`` to ``b`` whose middle answer is ``c``."""
    # the answer in the face's middle names it; when that answer reads like a curve's (an
    # interior-point answer at a normal a hair off the face's), the mean of the end forces does
    # (it holds the middle point: eq. 1 is linear and the cones convex)
    pat = c.pat if not _curve_ok(c.pat) else tr._pattern(0.5 * (a.v + b.v))
    if sum(q != _LIFT for q in pat) == 2:
        # two loaded contacts: the region's edge is a two-contact segment (Prop. 2.2), where the
        # body tips about the line through them and both roll, even when one force lies on its
        # cone's boundary all along (a narrow planar sector)
        pat = tuple(_STICK if q != _LIFT else _LIFT for q in pat)
    return pat


def _curve_ok(pat) -> bool:
    """Whether an active set can hold over an interval of normals with a moving point: no rolling
    contact and three or four sliding ones (see :func:`_assemble`)."""
    n_t, n_s = pat.count(_STICK), pat.count(_SLIDE)
    return n_t == 0 and 3 <= n_s <= 4


def _is_face(tr, c, a, b, tf, use_mid=False) -> bool:
    """``c`` (the answer at the chord's normal ``tf``) lies on the chord ``ab``, and the active set
    in the chord's middle (of ``c``, or of the mean of the end forces, which holds the middle point
    when the chord is on the boundary: eq. 1 is linear and the cones convex) is not a curve's."""
    if not _on_line(c, a, tf):
        return False
    if c.pat not in (a.pat, b.pat) or not _curve_ok(c.pat):
        return True
    # the mean of the end forces is only telling where the boundary jumps between two normals a
    # hair apart (on a flat stretch of a curve it is inside the cones too)
    return use_mid and tr._pattern(0.5 * (a.v + b.v)) not in (a.pat, b.pat)


def _on_line(c, a, theta):
    d = np.array([np.cos(theta), np.sin(theta)])
    return abs(d @ (c.xy - a.xy)) <= _FACE_TOL


def _trace(tr: _Tracer, window=None, size=None) -> PieceTrace:
    """The typed pieces of the whole boundary, or (``window = (t0, t1)``, ``t0 < t1 <= t0 + 2 pi``)
    of the stretch whose outward normals' angles lie in ``[t0, t1]`` [rad]: the same sampling,
    bisection and closing of linear pieces, started from samples spread over the window only (at
    the full trace's density, at least its two ends) and not wrapped around; its first and last pieces
    end at the window's ends. ``size`` (normalized) sets the sag and length tolerances (the
    full trace reads it off its first samples; a window's samples do not span the region)."""
    if window is None:
        th0 = 0.1234 + 2 * np.pi * np.arange(_INITIAL) / _INITIAL
    else:
        t0, t1 = float(window[0]), float(window[1])
        n0 = max(2, int(np.ceil(_INITIAL * (t1 - t0) / (2 * np.pi))) + 1)
        th0 = np.linspace(t0, t1, n0)
    samples = tr.clarabel_many(th0)
    if size is None:
        size = float(np.ptp(np.array([s.xy for s in samples]), axis=0).max())
    if size <= 1e-12:
        return PieceTrace((), (), (), (), tr.n_solves, tr.n_newton)
    tol_abs = tr.tol * size
    long_len = 1e-3 * size
    edges = []  # (kind, a, b, face_sample)
    stack = []
    n = len(samples)
    for i in range(n if window is None else n - 1):
        a = samples[i]
        b = samples[(i + 1) % n] if i + 1 < n else samples[0].shifted(2 * np.pi)
        stack.append((a, b))
    stack.reverse()

    def face_found(a, b, c, tf):
        """Record a linear piece at normal ``tf`` (its interior answer ``c``) between ``a`` and
        ``b`` (both on its line), its ends moved onto the limits of the neighbouring curves."""
        cf = _closed_form(tr, _face_pattern(tr, c, a, b), np.array([a.xy, b.xy]), tf)
        if cf is not None:
            # exact ends at once; the arcs from a to the start and from the end to b carry on
            # with the neighbours' active sets
            loc = np.einsum("kji,nkj->nki", tr.model.frames, cf[1]).reshape(2, -1)
            lo = _Sample(tf, cf[0][0], loc[0], a.y, a.pat, a.exact)
            hi = _Sample(tf, cf[0][1], loc[1], b.y, b.pat, b.exact)
            # Clarabel's answers at normals a hair off the piece's own land anywhere on it (the
            # objective is flat along it to within its tolerance): an unverified one strictly
            # between the exact ends is the end next to it (the support point there is within
            # (radius of curvature) x (normal offset) of it), not a point of the neighbouring arc
            # past the junction, which would send the arc back along the piece
            # (see _Tracer._off_face; a and b were found before the piece was)
            tr.faces.append((tf, lo, hi))
            for s in (a, b):
                t = s if s.exact else tr._off_face(s)
                if t is not s:
                    s.xy[...] = t.xy
                    s.v[...] = t.v
        else:
            lo, hi = _approach(tr, a, tf), _approach(tr, b, tf)
        edges.append(("face", lo, hi, c, tf))
        stack.append((hi, b))
        stack.append((a, lo))

    forced: set = set()
    for _round in range(8):
        _refine(tr, stack, edges, face_found, tol_abs, long_len, forced)
        # A short linear piece between two arcs of one active set (an SSI segment between SSS
        # arcs) hides inside one accepted edge: its chord stays long as its angle step shrinks.
        # Such an edge's apparent radius of curvature (chord / angle step) stands out from its
        # neighbours'; split it again, and test it for a linear piece once the step is tiny.
        edges.sort(key=lambda e: e[1].theta)
        curves = [i for i, e in enumerate(edges) if e[0] == "curve"]
        rho = {i: np.linalg.norm(edges[i][2].xy - edges[i][1].xy) / max(edges[i][2].theta - edges[i][1].theta, 1e-300)
               for i in curves}
        redo = []
        for i in curves:
            nb = [rho[j] for j in (i - 1, i + 1) if j in rho and edges[j][1].pat == edges[i][1].pat]
            a, b = edges[i][1], edges[i][2]
            if nb and rho[i] > 4.0 * max(nb) and (b.theta - a.theta) > THETA_TOL and id(a) not in forced:
                redo.append(i)
        if not redo:
            break
        for i in sorted(redo, reverse=True):
            _, a, b, _, _ = edges.pop(i)
            forced.add(id(a))
            stack.append((a, b))
    edges.sort(key=lambda e: e[1].theta)
    return _assemble(tr, edges, wrap=window is None)


def _refine(tr, stack, edges, face_found, tol_abs, long_len, forced):
    """Split the intervals on ``stack`` until each is a corner, a curve edge within ``tol_abs``,
    a linear piece or a junction (bisected to :data:`THETA_TOL`)."""
    while stack:
        if tr.n_solves > tr.max_solves:
            raise _Stop("max_solves")
        a, b = stack.pop()
        if tr.focus is not None and tr.focus.prune(a, b):
            continue
        dist = float(np.linalg.norm(b.xy - a.xy))
        dth = b.theta - a.theta
        if dist <= (_POINT_TOL if (a.exact and b.exact) else _POINT_TOL_INEXACT):
            edges.append(("corner", a, b, None, None))
            continue
        # one active set at both ends: one curve (answers Newton could not verify keep their
        # interior-point labels and positions, and the piece is reported inexact)
        same = a.pat == b.pat and _curve_ok(a.pat)
        if dth <= THETA_TOL:
            tf, inside = _chord_normal(a, b)
            if dist > long_len and inside:
                c = tr.clarabel(tf)
                if _is_face(tr, c, a, b, tf, use_mid=True):
                    edges.append(("face", a, b, c, tf))
                    continue
                if dist > 1e3 * _POINT_TOL_INEXACT:
                    # the boundary jumps between two normals a hair apart: a linear piece
                    edges.append(("face", a, b, c, tf))
                    continue
            edges.append(("curve" if same else "break", a, b, None, None))
            continue
        if same:
            sag = _sag(a, b)
            if id(a) in forced:
                # a suspected hidden linear piece: bisect down to a tiny step, then test it
                if dth <= 1e-8:
                    tf, inside = _chord_normal(a, b)
                    c = tr.clarabel(tf, alt=(a.pat,)) if inside else None
                    if c is not None and _is_face(tr, c, a, b, tf, use_mid=True):
                        face_found(a, b, c, tf)
                    else:
                        edges.append(("curve", a, b, None, None))
                    continue
                c = tr.between(a, b, 0.5 * (a.theta + b.theta))
                e = b.xy - a.xy
                if not _curve_ok(c.pat) and _is_face(tr, c, a, b, float(np.arctan2(-e[0], e[1]))):
                    face_found(a, b, c, 0.5 * (a.theta + b.theta))
                    continue
                nxt = b if np.linalg.norm(c.xy - a.xy) < np.linalg.norm(b.xy - c.xy) else a
                if nxt is b:
                    forced.discard(id(a))
                    forced.add(id(c))
                stack.append((c, b))
                stack.append((a, c))
                continue
            if sag <= tol_abs and dist <= long_len:
                edges.append(("curve", a, b, None, None))
                continue
            if sag <= tol_abs:
                tf, inside = _chord_normal(a, b)
                # Newton on the curve's active set first: an answer it verifies is the maximizer
                # at tf (the problem is convex), Clarabel's up to its rounding, with the same
                # active set; only if it fails does Clarabel answer (a linear piece or a junction
                # lies between)
                c = tr.between(a, b, tf)
                if inside and _is_face(tr, c, a, b, tf):
                    face_found(a, b, c, tf)
                    continue
                if c.pat == a.pat:
                    # a point of the same curve: both halves are within tolerance already
                    edges.append(("curve", a, c, None, None))
                    edges.append(("curve", c, b, None, None))
                    continue
            else:
                tm = 0.5 * (a.theta + b.theta)
                c = tr.between(a, b, tm)
            stack.append((c, b))
            stack.append((a, c))
            continue
        # different active sets (or an answer Newton could not verify): a junction, a corner or a
        # linear piece lies between
        if _curve_ok(a.pat) != _curve_ok(b.pat) and dist <= long_len and _sag(a, b) <= tol_abs:
            # a curve running into a corner (an answer with too few sliding contacts to move): the
            # corner is the curve's end, and the triangle of the two supporting lines holds the
            # arc between; no need to bisect for the junction
            if _curve_ok(a.pat):
                edges.append(("curve", a, _Sample(b.theta, b.xy, b.v, b.y, a.pat, False), None, None))
            else:
                edges.append(("curve", _Sample(a.theta, a.xy, a.v, a.y, b.pat, False), b, None, None))
            continue
        tf, inside = _chord_normal(a, b)
        e = b.xy - a.xy
        tn = float(np.arctan2(-e[0], e[1]))  # the chord's normal, even when outside the span
        if a.exact and b.exact:
            # bisect with Newton on the two active sets, unless a linear piece sits between
            c = tr.between(a, b, 0.5 * (a.theta + b.theta))
            if not c.exact and tf != c.theta:
                # (at the same normal Clarabel has just answered, inside between())
                c = tr.clarabel(tf, alt=(a.pat, b.pat))
        else:
            c = tr.clarabel(tf, alt=(a.pat, b.pat))
        if not (a.exact and b.exact and c.exact) and _is_face(tr, c, a, b, tn):
            # (answers on a linear piece's line, found at normals a hair off its own, land
            # anywhere on it: Clarabel's objective is flat there)
            face_found(a, b, c, tf if inside else 0.5 * (a.theta + b.theta))
            continue
        stack.append((c, b))
        stack.append((a, c))
    edges.sort(key=lambda e: e[1].theta)
    return _assemble(tr, edges)


def _assemble(tr: _Tracer, edges, wrap: bool = True) -> PieceTrace:
    """Group the edges into pieces: a run of curve edges with one active set is a curved piece;
    a face edge is a linear piece; corners and breaks end pieces. ``wrap=False``: the edges cover
    a window of normals (not the closed boundary), so the last and first are not joined."""
    # start after a break, a corner or a face, so no piece wraps around
    start = next((i for i, e in enumerate(edges) if e[0] != "curve"), None) if wrap else None
    if start is not None:
        edges = edges[start + 1 :] + edges[: start + 1]
    groups = []  # (kind, pattern, [samples], face_theta)
    cur = None
    for kind, a, b, c, tf in edges:
        if kind == "curve":
            if cur is not None and cur[1] == a.pat and cur[2][-1] is a:
                cur[2].append(b)
            else:
                cur = ["curve", a.pat, [a, b], None, a.exact and b.exact]
                groups.append(cur)
            cur[4] = cur[4] and b.exact
        elif kind == "face":
            # the answer in the face's middle names it; when that answer reads like a curve's
            # (an interior-point answer at a normal a hair off the face's), the mean of the end
            # forces does (it holds the middle point: eq. 1 is linear and the cones convex)
            groups.append(["face", _face_pattern(tr, c, a, b), [a, b], tf, a.exact and b.exact])
            cur = None
        elif kind == "break" and cur is not None and cur[1] == b.pat and cur[2][-1] is a:
            cur[2].append(b)  # one curve across an answer Newton could not verify
        else:
            cur = None
    # Counting the dual equations (docs/conventions.md): an active set can hold over an interval
    # of normals only if 3 (rolling) + (sliding) <= 4; with fewer than three loaded contacts the
    # point cannot move. A "curve" of any other active set is a misread label next to a junction
    # (a force below the lift tolerance, a reserve below the slide one): give its answers to the
    # neighbouring curve, or drop them next to a corner or a linear piece.
    i = 0
    while i < len(groups):
        g = groups[i]
        if g[0] != "curve" or _curve_ok(g[1]) or len(groups) == 1:
            i += 1
            continue
        nxt, prv = groups[(i + 1) % len(groups)], groups[i - 1]
        if not wrap:  # (a window's first and last groups are not neighbours)
            nxt = nxt if i + 1 < len(groups) else [None, None, [None]]
            prv = prv if i > 0 else [None, None, [None]]
        if nxt[0] == "curve" and _curve_ok(nxt[1]) and np.linalg.norm(nxt[2][0].xy - g[2][-1].xy) <= _MATCH_TOL:
            far = [q for q in g[2][:-1] if np.linalg.norm(q.xy - nxt[2][0].xy) > _POINT_TOL_INEXACT]
            nxt[2] = far + nxt[2]
            nxt[4] = nxt[4] and not far
        elif prv[0] == "curve" and _curve_ok(prv[1]) and np.linalg.norm(prv[2][-1].xy - g[2][0].xy) <= _MATCH_TOL:
            far = [q for q in g[2][1:] if np.linalg.norm(q.xy - prv[2][-1].xy) > _POINT_TOL_INEXACT]
            prv[2] = prv[2] + far
            prv[4] = prv[4] and not far
        groups.pop(i)
        if i > len(groups):
            i = 0
    # one curve split by answers Newton could not verify: rejoin consecutive curves of one active
    # set that meet with a continuous normal (a corner would turn it)
    def joins(g, h):
        p, q = g[2][-1], h[2][0]
        dt = np.mod(q.theta - p.theta + np.pi, 2 * np.pi) - np.pi
        return (g[0] == h[0] == "curve" and g[1] == h[1] and np.linalg.norm(q.xy - p.xy) <= _MATCH_TOL
                and abs(dt) <= 1e-4)

    def same_face(g, h):
        dt = np.mod(h[3] - g[3] + np.pi, 2 * np.pi) - np.pi if g[0] == h[0] == "face" else np.inf
        # (one active set's segment has one normal: eq. 7-8 or Prop. 2.2 give isolated lines)
        return g[1] == h[1] and abs(dt) <= 1e-4

    # pieces shorter than this (normalized) are junction round-off: a hair of a curve or a segment
    # between two pieces that meet there
    if len(groups) > 1:
        groups = [g for g in groups if np.linalg.norm(g[2][-1].xy - g[2][0].xy) > _MIN_PIECE] or groups[:1]
    merged = []
    for g in groups:
        if merged and same_face(merged[-1], g):
            # one linear piece found in parts (answers landing inside it)
            merged[-1][2] = [merged[-1][2][0], g[2][-1]]
            merged[-1][4] = merged[-1][4] and g[4]
        elif merged and joins(merged[-1], g):
            merged[-1][2] = merged[-1][2] + g[2][1:]
            merged[-1][4] = merged[-1][4] and g[4]
        else:
            merged.append(g)
    if wrap and len(merged) > 1 and same_face(merged[-1], merged[0]):
        last = merged.pop()
        merged[0][2] = [last[2][0], merged[0][2][-1]]
        merged[0][4] = merged[0][4] and last[4]
    if wrap and len(merged) > 1 and joins(merged[-1], merged[0]):
        last = merged.pop()
        merged[0][2] = last[2] + merged[0][2][1:]
        merged[0][4] = merged[0][4] and last[4]
    groups = merged
    pieces, linear, closed, exact = [], [], [], []
    norm = tr.model.norm
    k = tr.k
    for kind, pat, ss, tf, ex in groups:
        if len(pat) != k or min(pat) < 0:
            continue
        if kind == "face" and sum(q != _LIFT for q in pat) < 2:
            continue  # one loaded contact holds a single point: a corner misread as a segment
        xy = np.array([s.xy for s in ss])
        forces = np.array([(tr.model.to_force @ s.v).reshape(k, 3) for s in ss])
        if kind == "face":
            thetas = np.array([tf, tf])
            cf = _closed_form(tr, pat, xy, tf)
            if cf is not None:
                xy, forces = cf
                ex = True
        else:
            thetas = np.array([s.theta for s in ss])
            cf = None
        if kind == "curve" and np.linalg.norm(xy[-1] - xy[0]) <= _POINT_TOL * 10:
            continue
        pieces.append(_piece(tr.contacts, pat, norm.xy_to_world(xy), forces, thetas))
        linear.append(kind == "face")
        closed.append(cf is not None)
        exact.append(bool(ex))
    # snap neighbours' shared ends onto closed-form ends
    npc = len(pieces)
    for i in range(npc):
        if not closed[i]:
            continue
        for j, end, mine in (((i - 1) % npc, -1, 0), ((i + 1) % npc, 0, -1)):
            if j == i or closed[j] or (not wrap and abs(j - i) != 1):
                continue
            pj = pieces[j]
            if np.linalg.norm(pj.points[end] - pieces[i].points[mine]) <= _CLOSED_TOL * norm.length:
                pts, ff = np.array(pj.points), np.array(pj.forces)
                pts[end], ff[end] = pieces[i].points[mine], pieces[i].forces[mine]
                pieces[j] = BoundaryPiece(pj.type, pj.contacts, pj.motion, pj.sliding_directions, pts, ff, pj.normals)
    return PieceTrace(tuple(pieces), tuple(linear), tuple(closed), tuple(exact), tr.n_solves, tr.n_newton)


def _piece(contacts, pat, pts, forces, thetas) -> BoundaryPiece:
    lift = [i for i, s in enumerate(pat) if s == _LIFT]
    roll = [i for i, s in enumerate(pat) if s == _STICK]
    slide = [i for i, s in enumerate(pat) if s == _SLIDE]
    mid = forces[len(forces) // 2] if len(forces) > 2 else 0.5 * (forces[0] + forces[-1])
    sliding = {}
    for c in slide:
        f = mid[c]
        n = contacts.normals[c]
        ft = f - (f @ n) * n
        nt = np.linalg.norm(ft)
        if nt > 0:
            sliding[int(c)] = -ft / nt
    normals = np.column_stack([np.cos(thetas), np.sin(thetas)])
    return BoundaryPiece(
        piece_type(len(roll), len(slide)),
        tuple(sorted(roll + slide)),
        {"lift": lift, "roll": roll, "slide": slide},
        sliding,
        np.asarray(pts, dtype=float),
        np.asarray(forces, dtype=float),
        normals,
    )


def _closed_form(tr: _Tracer, pat, xy, tf):
    """Exact ends ``(xy (2, 2), forces (2, k, 3))`` of a linear piece from Prop. 2.2 (two rolling
    contacts, the others lifted) or eq. 7-8 (one rolling, two sliding, the others lifted), in
    normalized coordinates, or None when no closed form applies or it does not match."""
    from .boundary.planar import _two_contact_f
    from .boundary.ssi import _ssi_segments_f

    c = tr.contacts
    norm = tr.model.norm
    X = ((c.points - norm.center) / norm.length).tolist()
    N, S, T, MU = (a.tolist() for a in (c.normals, c.tangent_s, c.tangent_t, c.mu))
    roll = [i for i, s in enumerate(pat) if s == _STICK]
    slide = [i for i, s in enumerate(pat) if s == _SLIDE]
    cands = []  # (ends (2, 2), forces (2, k, 3) )
    if len(roll) == 2 and not slide:
        i, j = roll
        seg = _two_contact_f([X[i], X[j]], [N[i], N[j]], [MU[i], MU[j]], 0, 1)
        if seg is not None:
            ends, f3 = seg
            f = np.zeros((2, tr.k, 3))
            f[:, i], f[:, j] = np.array(f3)[:, 0], np.array(f3)[:, 1]
            cands.append((np.array(ends), f))
    elif len(roll) == 1 and len(slide) == 2:
        tri = [slide[0], slide[1], roll[0]]
        sub = [[A[q] for q in tri] for A in (X, N, S, T, MU)]
        for s in _ssi_segments_f(*sub, 2):
            f = np.zeros((2, tr.k, 3))
            for slot, q in enumerate(tri):
                f[:, q] = s.forces[:, slot]
            d = np.array([np.cos(tf), np.sin(tf)])
            if s.normal @ d > 1 - 1e-6:
                cands.append((np.array(s.points), f))
    for ends, f in cands:
        if not np.isfinite(ends).all() or not np.isfinite(f).all():
            continue
        # the order that puts each closed-form end next to its numeric one; on a piece shorter
        # than _CLOSED_TOL both orders pass the tolerance, and the swapped one would hand each
        # neighbouring arc the far end of the piece (an interval spanning the whole piece again,
        # found again and again at normals where the support objective is flat along it)
        dev = [np.abs(ends[list(o)] - xy[[0, -1]]).max() for o in ((0, 1), (1, 0))]
        order = [(0, 1), (1, 0)][int(dev[1] < dev[0])]
        if min(dev) <= _CLOSED_TOL:
            return ends[list(order)], f[list(order)]
    return None
