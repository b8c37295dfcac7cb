"""The recession cone of an unbounded feasible CoM region (private; used by :mod:`poise.projection`)."""

from __future__ import annotations

import numpy as np

from ._conic import ForceModel, clarabel_settings, csc, soc_rows, solver_failure, status_name
from .contacts import Contacts


def _unit(theta):
    return np.array([np.cos(theta), np.sin(theta)])


def _recession_rays(contacts: Contacts, samples: int = 72, iters: int = 45) -> np.ndarray:
    """Extreme rays of the recession cone ``K`` of ``R~`` (unit vectors, shape (q, 2)).

    ``K`` is the image under ``Psi`` of the forces that balance nothing (``sum f = 0``,
    ``tau_z = 0``) inside the cones, the squeezing forces that move the CoM without limit. With
    ``sum_i f_i . n_i <= 1`` they form a compact set ``Q`` that contains 0, and ``K = cone(Q)``.
    Its polar ``{d : h_Q(d) = 0}`` is an arc of directions; the arc's ends are perpendicular to
    ``K``'s extreme rays. The rays come counter-clockwise, each consecutive pair spanning part of
    ``K``: one ray (``K`` a ray), two (a wedge), three (a half-plane: its boundary rays and the
    inward direction), or eight evenly spaced directions (``K`` the whole plane).
    """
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
        return -sol.obj_val

    eps = 1e-9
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
            return np.array([_unit(t) for t in th[:: samples // 8]])  # every direction is unbounded
        # a half-plane: its two boundary rays with the inward direction between them
        return np.array([_unit(t0 + np.pi / 2), _unit(t0 + np.pi), _unit(t0 - np.pi / 2)])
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
