"""The recession cone of an unbounded feasible CoM region (private; used by :mod:`poise.projection`)."""

from __future__ import annotations

import numpy as np

from ._conic import ForceModel, clarabel_settings, csc, soc_rows, solver_failure, status_name
from .contacts import Contacts


def _unit(theta):
    return np.array([np.cos(theta), np.sin(theta)])


def _recession_rays(contacts: Contacts, samples: int = 8, max_steps: int = 60) -> np.ndarray:
    """Extreme rays of the recession cone ``K`` of ``R~`` (unit vectors, shape (q, 2)), by ray iteration.

    The same cone as :func:`_recession_rays_sampled` (see there for ``K``, ``Q`` and the rays'
    order), found from the support programs' *maximizers* instead of their values: the maximizer
    ``x`` of ``d . Psi(x)`` over ``Q`` gives a point ``p = Psi(x)`` of ``K``. ``samples`` evenly spaced
    directions give points of ``K``; the smallest arc holding their directions is an inner
    approximation of ``K`` (more than a half-turn: ``K`` is the plane). Each end ``beta`` of the arc
    is then pushed outward: with ``d`` the end's direction turned 90 degrees outward, either
    ``h_Q(d) <= eps`` (nothing of ``K`` lies beyond ``beta``: it is an extreme ray) or the
    maximizer's direction lies strictly beyond ``beta`` and becomes the new end. Where ``Q``'s image
    reaches the extreme ray away from 0 (a wedge), the step lands on the ray at once; where it only
    touches it at 0 (a half-plane bounded by a smooth curve through 0), each step halves the angle
    left. About 8 + 2 x 3 solves for a wedge against 72 + 2 x 45 for the sampled search, which stays
    as the fallback (a step limit, a solver failure) and as the tests' oracle.
    """
    try:
        return _ray_iteration(contacts, samples, max_steps)
    except _Fallback:
        return _recession_rays_sampled(contacts)


class _Fallback(Exception):
    """The ray iteration could not decide; the sampled search answers instead."""


def _support_program(contacts: Contacts):
    """``(model, h)``: the support function ``h(theta) -> (h_Q(d), Psi(x*))`` of the squeezing forces."""
    import clarabel

    model = ForceModel(contacts, "exact")
    g = soc_rows(model)  # the cones of the ForceModel (soft fingers' too)
    # a limited contact carries no force along a ray (its force is bounded): f.n = 0 there
    zero_rows = np.vstack([model.balance, model.limit_rows])
    m = len(zero_rows)
    a = np.vstack([zero_rows, g, _normal_row(model)])
    b = np.concatenate([np.zeros(m), np.zeros(len(g)), [1.0]])
    cones = [clarabel.ZeroConeT(m)] + [clarabel.SecondOrderConeT(d) for d in model.cone_dims] + [clarabel.NonnegativeConeT(1)]
    solver = clarabel.DefaultSolver(csc(np.zeros((model.nvar, model.nvar))), -model.psi[0], csc(a), b, cones, clarabel_settings())

    def h(theta):
        d = _unit(theta)
        solver.update(q=-(d @ model.psi))
        sol = solver.solve()
        if status_name(sol.status) != "optimal":
            raise solver_failure("recession cone of an unbounded region", sol.status)
        return -sol.obj_val, model.psi @ np.asarray(sol.x)

    return model, h


_EPS = 1e-9  # h_Q(d) at or below this counts as zero (the forces are normalized: sum f.n <= 1)
_SMALL = 1e-6  # a maximizer shorter than this fraction of the longest one has no reliable direction
_HALF_TURN = 1e-6  # arcs within this of pi (rad) are half-planes; beyond it by more, the plane


def _ray_iteration(contacts: Contacts, samples: int, max_steps: int) -> np.ndarray:
    _, h = _support_program(contacts)
    th = 2 * np.pi * np.arange(samples) / samples + 0.0321
    found = [h(t) for t in th]
    points = np.array([p for value, p in found if value > _EPS]).reshape(-1, 2)
    lengths = np.linalg.norm(points, axis=1)
    if not len(points):
        raise _Fallback  # no squeezing force moves the CoM: not an unbounded region
    small = _SMALL * lengths.max()
    points = points[lengths > small]
    a = np.sort(np.mod(np.arctan2(points[:, 1], points[:, 0]), 2 * np.pi))
    gaps = np.diff(np.concatenate([a, [a[0] + 2 * np.pi]]))
    j = int(np.argmax(gaps))
    if gaps[j] < np.pi - _HALF_TURN:
        return _whole_plane()  # the points of K are in no half-plane
    alpha = a[(j + 1) % len(a)]  # the arc runs counter-clockwise from alpha to beta
    beta = alpha + (2 * np.pi - gaps[j])
    for side in (+1.0, -1.0):  # push beta counter-clockwise, then alpha clockwise
        end = beta if side > 0 else alpha
        for _ in range(max_steps):
            value, p = h(end + side * np.pi / 2)
            if value <= _EPS or np.hypot(p[0], p[1]) <= small:
                break  # nothing of K beyond `end` (to the maximizers' resolution)
            end += side * np.mod(side * (np.arctan2(p[1], p[0]) - end), 2 * np.pi)  # d . p > 0: in (0, pi)
            if (end - alpha if side > 0 else beta - end) > np.pi + _HALF_TURN:
                return _whole_plane()  # more than a half-turn: K is the plane
        else:
            raise _Fallback
        if side > 0:
            beta = end
        else:
            alpha = end
    span = beta - alpha
    if span >= np.pi - _HALF_TURN:  # a half-plane: its boundary rays with the inward direction
        # The points found may all lie on its boundary line, and the arc be the wrong half: the
        # inward direction is the one whose opposite has support 0.
        mid = 0.5 * (alpha + beta)
        return _half_plane_or_line(h, mid + np.pi, _EPS + _HALF_TURN * lengths.max())
    if span <= 1e-7:
        return np.array([_unit(alpha)])  # a single ray
    return np.array([_unit(alpha), _unit(beta)])


def _half_plane_or_line(h, t0: float, eps: float) -> np.ndarray:
    """``K`` within a half-turn, with ``h_Q(t0) ~ 0``: a half-plane, or a line (a strip-shaped region).

    The outward normal of a half-plane is the one direction whose support is 0; a line has two,
    ``t0`` and ``t0 + pi``. ``t0`` may be either side's normal (the points found may all lie on the
    boundary line): whichever of ``t0``, ``t0 + pi`` has support 0 (at most ``eps``, which allows
    for ``t0``'s own error) is outward. A half-plane is its
    boundary rays with the inward direction between them; a line is its two opposite rays.
    """
    out_here, out_there = h(t0)[0] <= eps, h(t0 + np.pi)[0] <= eps
    if out_here and out_there:
        return np.array([_unit(t0 + np.pi / 2), _unit(t0 - np.pi / 2)])
    if not (out_here or out_there):
        return _whole_plane()
    inward = t0 + np.pi if out_here else t0
    return np.array([_unit(inward - np.pi / 2), _unit(inward), _unit(inward + np.pi / 2)])


def _whole_plane() -> np.ndarray:
    """Eight evenly spaced directions: the recession cone is the whole plane."""
    return np.array([_unit(t) for t in 2 * np.pi * np.arange(8) / 8 + 0.0321])


def _recession_rays_sampled(contacts: Contacts, samples: int = 72, iters: int = 45) -> np.ndarray:
    """Extreme rays of the recession cone ``K`` of ``R~`` (unit vectors, shape (q, 2)), by sampling.

    ``K`` is the image under ``Psi`` of the forces that balance nothing (``sum f = 0``,
    ``tau_z = 0``) inside the cones, the squeezing forces that move the CoM without limit. With
    ``sum_i f_i . n_i <= 1`` they form a compact set ``Q`` that contains 0, and ``K = cone(Q)``.
    Its polar ``{d : h_Q(d) = 0}`` is an arc of directions; the arc's ends are perpendicular to
    ``K``'s extreme rays. The rays come counter-clockwise, each consecutive pair spanning part of
    ``K``: one ray (``K`` a ray), two (a wedge), three (a half-plane: its boundary rays and the
    inward direction), or eight evenly spaced directions (``K`` the whole plane).
    """
    _, support = _support_program(contacts)

    def h(theta):
        return support(theta)[0]

    eps = _EPS
    th = 2 * np.pi * np.arange(samples) / samples + 0.0321
    hv = np.array([h(t) for t in th])
    zero = hv <= eps
    if not zero.any():
        j = int(np.argmin(hv))
        lo, hi = th[j] - 2 * np.pi / samples, th[j] + 2 * np.pi / samples
        for _ in range(iters):  # golden-section search for the smallest support value
            m1, m2 = lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo)
            if h(m1) <= h(m2):
                hi = m2
            else:
                lo = m1
        t0 = 0.5 * (lo + hi)
        if h(t0) > 1e-7:
            return _whole_plane()  # every direction is unbounded
        return _half_plane_or_line(support, t0, 1e-7)
    rays = []
    for i in range(samples):
        j = (i + 1) % samples
        if zero[i] != zero[j]:
            lo, hi = th[i], th[i] + np.mod(th[j] - th[i], 2 * np.pi)
            z_lo = zero[i]
            for _ in range(iters):
                mid = 0.5 * (lo + hi)
                if (h(mid) <= eps) == z_lo:
                    lo = mid
                else:
                    hi = mid
            t = 0.5 * (lo + hi)
            # At an end of the polar arc, d is perpendicular to an extreme ray r of K, and d turned
            # toward the arc's outside (where h > 0, so K has directions with d . r > 0) points
            # along r: leaving the arc counter-clockwise (z_lo), r is d turned +90 deg.
            rays.append(_unit(t + np.pi / 2 if z_lo else t - np.pi / 2))
    out: list[np.ndarray] = []
    for r in rays:
        if all(np.linalg.norm(r - o) > 1e-6 for o in out):
            out.append(r)
    if len(out) == 2 and out[0][0] * out[1][1] - out[0][1] * out[1][0] < 0:
        out.reverse()  # counter-clockwise: the cone spans from the first ray to the second
    return np.array(out)


def _normal_row(model: ForceModel) -> np.ndarray:
    """The row ``sum_i f_i . n_i`` in the exact cones' local variables (the third of each triple)."""
    row = np.zeros((1, model.nvar))
    row[0, 2 : 3 * model.k : 3] = 1.0
    return row
