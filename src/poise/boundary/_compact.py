"""Compact SSS arcs (issue 14: a tame tripod's region within 30 kB): an arc's points are kept as
their outward-normal angles only, with the dual states of a few nodes, and rebuilt on demand.

Every point of an SSS arc is the support point of the region in the direction ``theta`` of its
outward normal: the solution ``y(theta)`` of the four SSS dual equations (:mod:`.sss`, eq. 9-14)
on the arc's branch. The trace (:func:`._sss_trace.trace_arc`) chose the angles and solved for
``y``; the arc keeps the angles, which the outer polygon needs anyway, and ``y`` at the nodes
:func:`encode` picks (every :data:`STRIDE`-th point); :func:`decode` solves the same equations at the same angles from the
cubic through those nodes, so the rebuilt points and forces are the traced ones to the solver's
tolerance, not an approximation of them: on 43 compact regions of random tame and wide tripods at
tol 1e-7 the support values ``d . x`` agreed to ``3e-13`` of the stance's size in the median and
``3e-12`` at worst, the points to ``8e-13`` and ``4e-11`` (along the boundary a support point is
ill-conditioned where the curvature is small; tests/test_compact.py allows 1e-11 and 1e-8).

Per point this keeps 8 bytes (the angle) plus a node's 32 bytes every 16 points or so, against 56
bytes for the point, the outer polygon's vertex and the three cone angles of its forces.
"""

from __future__ import annotations

import numpy as np

from ..errors import SolverError

#: The dual states of every this many points of an arc are kept (:func:`encode`).
STRIDE = 16


def scaled_geometry(contacts):
    """The SSS geometry of a tripod in the trace's coordinates: ``(geom, x0, L)`` with points
    ``(p - x0) / L`` (``x0`` the contacts' centroid, ``L`` their scale), the same arithmetic as the
    trace's, so that a rebuilt arc is solved on bit-for-bit the same equations."""
    from . import sss as _sss

    P = contacts.points
    if len(P) != 3:
        x0 = P.mean(axis=0)
        L = contacts.scale
        return _sss.Geometry((P - x0) / L, contacts.normals, contacts.tangent_s, contacts.tangent_t, contacts.mu), x0, L
    # on plain floats (numpy's per-call cost would dominate), bit for bit the numpy expressions
    # ``P.mean(axis=0)`` (the rows summed in order, then divided by 3), ``Contacts.scale`` and
    # ``(P - x0) / L`` (tests/test_boundary_fast.py)
    # (unrolled: the comprehensions cost more than the arithmetic)
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = P.tolist()
    m0, m1, m2 = (a0 + b0 + c0) / 3, (a1 + b1 + c1) / 3, (a2 + b2 + c2) / 3
    ext = max(max(a0, b0, c0) - min(a0, b0, c0), max(a1, b1, c1) - min(a1, b1, c1))
    L = ext if ext > 0 else 1.0
    X = [[(a0 - m0) / L, (a1 - m1) / L, (a2 - m2) / L], [(b0 - m0) / L, (b1 - m1) / L, (b2 - m2) / L],
         [(c0 - m0) / L, (c1 - m1) / L, (c2 - m2) / L]]
    geom = _sss.Geometry(X, contacts.normals, contacts.tangent_s, contacts.tangent_t, contacts.mu)
    return geom, np.array((m0, m1, m2)), L


def interpolate(tn: np.ndarray, yn: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Cubic Lagrange interpolation of states ``yn`` (m, d) at increasing nodes ``tn`` (m,), at
    ``t`` (n,) within ``[tn[0], tn[-1]]``: each ``t`` from the four nodes around it (fewer when the
    arc has fewer nodes). Returns shape (n, d)."""
    m = len(tn)
    w = min(4, m)
    # the stencil's first node, per interval of the nodes, then per point
    first = np.clip(np.searchsorted(tn, t, side="right") - 2, 0, m - w)
    x = [tn[first + a] for a in range(w)]
    dt = [t - xa for xa in x]
    out = np.zeros((len(t), yn.shape[1]))
    for a in range(w):
        weight = np.ones(len(t))
        for b in range(w):
            if a != b:
                weight *= dt[b] / (x[a] - x[b])
        out += weight[:, None] * yn[first + a]
    return out


def encode(n: int) -> np.ndarray:
    """The nodes kept of an arc of ``n`` points: every :data:`STRIDE`-th point and the last (their
    states are what the arc keeps, with every point's angle).

    Their cubic guesses every other point's state to about ``1e-6`` in the median and ``1e-2`` at
    worst (measured on 244 arcs of 400 random tame and wide tripods at tol 1e-7, 275,000 points),
    from where Newton's method found every point again. Whatever it finds is the traced point:
    the SSS equations with positive forces hold only at the support point in direction
    ``theta``, a KKT point of the convex program, which is unique.

    Parameters
    ----------
    n : int
        The arc's number of points (both ends included), at least 2.

    Returns
    -------
    ndarray of int32, shape (m,)
        Increasing indices ``0, STRIDE, 2 STRIDE, ..., n - 1``.
    """
    nodes = np.arange(0, n + STRIDE - 1, STRIDE, dtype=np.int32)
    nodes[-1] = n - 1
    return nodes


def decode(geom, T: np.ndarray, nodes: np.ndarray, yn: np.ndarray):
    """The interior points of an arc encoded by :func:`encode`, in the trace's coordinates.

    Parameters
    ----------
    geom : Geometry
        From :func:`scaled_geometry`.
    T : ndarray, shape (n,)
        The arc's normal angles (both ends included).
    nodes, yn : ndarray, shapes (m,) and (m, 4)
        The nodes and their states.

    Returns
    -------
    xy : ndarray, shape (n - 2, 2)
        CoM positions (eq. 5) of points ``1 .. n - 2``.
    forces : ndarray, shape (n - 2, 3, 3)
        Their forces for unit weight (eq. 14).

    Raises
    ------
    SolverError
        A point Newton's method did not find again, from the cubic guess nor from its neighbours'
        states (not seen).
    """
    from ._sss_newton import _count, _forces_xy, solve_batch
    from ._sss_trace import _FTOL

    t = T[1:-1]
    if not len(t):
        return np.zeros((0, 2)), np.zeros((0, 3, 3))
    guess = interpolate(T[nodes], yn, t)
    y, ok, lam, u, _ = solve_batch(geom, t, guess, iters=8, slopes=False, ftol=_FTOL)
    if not ok.all():
        # (not seen) continue from the nearest point found, one point at a time
        _count("compact_continuation")
        for i in np.flatnonzero(~ok):
            for near in (i - 1, i + 1):
                if 0 <= near < len(t) and ok[near]:
                    one = solve_batch(geom, t[i : i + 1], y[near : near + 1], iters=30, slopes=False, ftol=_FTOL)
                    if one[1][0]:
                        y[i], ok[i], lam[:, i] = one[0][0], True, one[2][:, 0]
                        for a_, b_ in zip(u, one[3]):
                            a_[:, i] = b_[:, 0]
                        break
        if not ok.all():
            raise SolverError(f"{int((~ok).sum())} of {len(t)} points of a stored SSS arc could not be rebuilt; "
                              "please report this stance (poise.region computes the region again)")
    return _forces_xy(geom, lam, u)
