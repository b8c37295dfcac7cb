"""The single SSS loop of a boundary without linear pieces (Corollary 4.1), traced as one arc of
:mod:`._sss_trace` from a seed support point round to itself.

Split out of :mod:`._sss_trace` (behaviour unchanged); :mod:`.sss` re-exports it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import SolverError
from ._sss_local import seed_dual
from ._sss_newton import _batch, _count, _forces_xy, newton
from ._sss_trace import _FTOL, trace_arc

if TYPE_CHECKING:
    from .sss import Geometry


def trace_loop(geom: Geometry, tol_abs, theta0: float = 0.0, *, seed=None):
    """Sample the single SSS loop (no linear pieces), certified to ``tol_abs``.

    The loop is one arc from a seed support point round to itself (normal ``theta0 + 2 pi``),
    traced by :func:`trace_arc` like any other arc: its end slopes are known, its coarse level
    walks the loop by continuation (the cubic through the two ends bounds nothing over a full turn).

    Parameters
    ----------
    seed : (theta, y) or None
        A converged state to start from (a previous trace's first one); by default it comes from
        a conic program (:func:`seed_dual`).

    Returns
    -------
    (theta, y, xy, forces) of the closed loop (first point not repeated), or None when empty.
    """
    if seed is not None:
        theta0, y = float(seed[0]), np.asarray(seed[1], dtype=float)[None, :]
    else:
        _count("loop_conic_seed")
        for start in (theta0, theta0 + 2.0, theta0 + 4.0):
            theta0 = start
            try:
                y0 = seed_dual(geom, theta0)
            except SolverError:
                continue
            if y0 is None:
                return None
            # plain Newton first (compiled where the kernel is loaded): the conic program's dual is
            # within a few steps of the state; the damped numpy Newton took about 1 ms on one point
            # (a sixth of a loop stance's time, issue 11), it stays for safety
            yp, okp = _batch(geom, np.array([theta0]), y0[None, :], iters=12, ftol=_FTOL, slopes=False)[:2]
            if okp[0] and np.isfinite(yp).all():
                y = yp
                break
            _count("loop_seed_damped")
            y, ok = newton(geom, np.array([theta0]), y0[None, :], iters=40)
            if ok[0]:
                break
        else:
            raise SolverError(
                "the boundary has no linear piece and the conic program for its seed support point failed: "
                "the stance may be at the very edge of having any feasible CoM (for example a mu within a hair "
                "of a contact's quasi-flat threshold)"
            )
    th = np.array([theta0, theta0 + 2 * np.pi])
    Y = np.vstack([y, y])
    # forces (eq. 14), CoM (eq. 5) and slope dy/dtheta at the seed in one evaluation (no Newton step;
    # compiled where the kernels are loaded: numpy's primal() took about 0.12 ms per call here)
    _, _, lam, u, dy, _ = _batch(geom, th, Y, iters=0, ftol=np.inf, slopes=True)
    XY, FF = _forces_xy(geom, lam, u)
    d = dy[0]
    if not np.isfinite(d).all():
        raise SolverError("SSS loop continuation failed: no slope at the seed support point")
    T, Y, XY, FF = trace_arc(geom, th[0], Y[0], XY[0], FF[0], th[1], Y[1], XY[1], FF[1], tol_abs, d0=d, d1=d)
    return T[:-1], Y[:-1], XY[:-1], FF[:-1]
