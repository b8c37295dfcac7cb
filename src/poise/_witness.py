"""Polish of an approximate witness at a fixed CoM: onto the balance equations (eq. 1) with each
contact kept exactly on its active part of the cone (eq. 2).

An interior-point solver answers a CoM at the region's boundary with forces that satisfy eq. 1
and the cones only to its own tolerance: a few 1e-9 of the weight, which can be just over
:data:`poise.equilibrium.FEASIBILITY_TOL`, so that a CoM the region certifies as feasible (its
inner vertex) was reported infeasible. At the boundary the cones are active: some contacts lift
(``f_i = 0``), some slide (``f_i`` on the cone surface), the rest stick. With that pattern
fixed, each sliding force is parametrized on its cone surface,

    f_i = a_i (n_i + mu_i (cos phi_i s_i + sin phi_i t_i)),      a_i >= 0,

each sticking force by its three components, and the six balance equations are solved by
Gauss-Newton with least-norm steps from the solver's forces, halved where they overshoot (the system is square or
under-determined; a consistent one converges quadratically to a nearby solution). The answer is
a witness only if it passes the same residual checks as any other (the caller's), with every
sliding ``a_i >= 0`` and every sticking force inside its cone: a CoM outside the region has no
such solution, so the polish cannot turn an infeasible CoM into a feasible one.

Plain point contacts only (Coulomb cones, no force limits or torsional friction).
"""

from __future__ import annotations

import numpy as np

from .contacts import Contacts

#: Relative thresholds (of the largest force) for "lifted" (|f_i|) and "sliding"
#: (mu_i f_n - |f_t|), tried in turn: the solver's active set is blurred by its tolerance.
_PATTERN_THRESHOLDS = (1e-7, 1e-9, 1e-5, 1e-3)
_ITERATIONS = 40


def _balance_residual(p: np.ndarray, forces: np.ndarray, d: np.ndarray, length: float) -> np.ndarray:
    """Eq. 1 for unit weight, torques about the contacts' centroid divided by ``length`` (the
    torque rows are further weighted by the caller)."""
    r = np.empty(6)
    r[:3] = forces.sum(axis=0)
    r[2] -= 1.0
    tau = np.cross(p, forces).sum(axis=0)
    tau[0] -= d[1]
    tau[1] += d[0]
    r[3:] = tau / length
    return r


def polish_witness(contacts: Contacts, forces: np.ndarray, com_xy) -> np.ndarray | None:
    """Forces (k, 3) for unit weight that balance the CoM ``com_xy`` to round-off with every force
    in its cone, polished from the approximate ``forces`` (k, 3); ``None`` if no contact pattern
    near the given one yields such forces.

    The balance is solved to 1e-11 of the largest force, the torque rows weighted down by the
    rounding of the coordinates far from the origin (8 eps times their distance from it, per unit
    of the stance's size). The caller checks the answer's residuals like any other witness.
    """
    f0 = np.asarray(forces, dtype=float)
    if f0.shape != (contacts.k, 3) or not np.isfinite(f0).all():
        return None
    n, s, t, mu = contacts.normals, contacts.tangent_s, contacts.tangent_t, contacts.mu
    center = contacts.points.mean(axis=0)
    p = contacts.points - center
    d = np.asarray(com_xy, dtype=float) - center[:2]
    length = max(float(contacts.scale), 1e-300)
    big = max(1.0, float(np.abs(f0).max()))
    # far from the origin the CoM's and the contacts' coordinates round to eps times their
    # distance: the torque balance (about the centroid, per unit length) holds to that floor only
    # (relative to the largest force): the torque rows are weighted by 1e-13 / (1e-13 + floor),
    # so that what the coordinates cannot resolve lands on them and not on the force rows
    floor = 8 * np.finfo(float).eps * (np.abs(center).max() + np.abs(d).max()) / length
    weight = np.ones(6)
    weight[3:] = 1e-13 / (1e-13 + floor)
    accept = 1e-11 * big  # (as the dedicated route's witnesses; the caller checks the residuals too)
    fn = np.einsum("kj,kj->k", f0, n)
    fs, ft = np.einsum("kj,kj->k", f0, s), np.einsum("kj,kj->k", f0, t)
    norm = np.linalg.norm(f0 / big, axis=1) * big  # (squares of forces beyond 1e154 overflow)
    margin = mu * fn - np.hypot(fs, ft)
    tried = set()
    for thr in _PATTERN_THRESHOLDS:
        lift = norm <= thr * big
        slide = ~lift & (margin <= thr * big * (1.0 + mu))
        key = (tuple(lift), tuple(slide))
        if key in tried:
            continue
        tried.add(key)
        out = _solve_pattern(n, s, t, mu, p, d, length, f0, lift, slide, accept, weight)
        if out is not None:
            return out
    return None


def _solve_pattern(n, s, t, mu, p, d, length, f0, lift, slide, accept, weight):
    stick = ~lift & ~slide
    i_slide, i_stick = np.flatnonzero(slide), np.flatnonzero(stick)
    # parameters: (a, phi) per sliding contact, then the world force of each sticking contact
    fn = np.einsum("kj,kj->k", f0[i_slide], n[i_slide])
    a = np.maximum(fn, 0.0)
    phi = np.arctan2(np.einsum("kj,kj->k", f0[i_slide], t[i_slide]), np.einsum("kj,kj->k", f0[i_slide], s[i_slide]))
    g = f0[i_stick].copy()
    ns = len(i_slide)
    m = 2 * ns + 3 * len(i_stick)
    if m == 0:
        return None

    def assemble(a, phi, g):
        f = np.zeros_like(f0)
        u = np.cos(phi)[:, None] * s[i_slide] + np.sin(phi)[:, None] * t[i_slide]
        f[i_slide] = a[:, None] * (n[i_slide] + mu[i_slide, None] * u)
        f[i_stick] = g
        return f

    f = assemble(a, phi, g)
    r = np.abs(weight * _balance_residual(p, f, d, length)).max()
    for _ in range(_ITERATIONS):
        if r <= 1e-2 * accept:
            break
        # columns d(residual)/d(parameter), in the parameter order (a's, phi's, then each sticking
        # force's components): a force direction c at contact i gives (c, (p_i x c) / length)
        u = np.cos(phi)[:, None] * s[i_slide] + np.sin(phi)[:, None] * t[i_slide]
        du = -np.sin(phi)[:, None] * s[i_slide] + np.cos(phi)[:, None] * t[i_slide]
        dirs = np.concatenate([n[i_slide] + mu[i_slide, None] * u, (a * mu[i_slide])[:, None] * du,
                               np.tile(np.eye(3), (len(i_stick), 1))])
        at = np.concatenate([i_slide, i_slide, np.repeat(i_stick, 3)])
        cols = weight[:, None] * np.concatenate([dirs.T, (np.cross(p[at], dirs) / length).T])
        step = np.linalg.lstsq(cols, -weight * _balance_residual(p, f, d, length), rcond=1e-13)[0]
        # (at a boundary CoM the Jacobian is nearly singular, a fold: halve a step that overshoots)
        for _half in range(8):
            a_new, phi_new = a + step[:ns], phi + step[ns : 2 * ns]
            g_new = g + step[2 * ns :].reshape(-1, 3)
            f_new = assemble(a_new, phi_new, g_new)
            r_new = np.abs(weight * _balance_residual(p, f_new, d, length)).max()
            if r_new < r:
                break
            step = 0.5 * step
        if not r_new < r:  # no progress: the pattern has no solution near here
            break
        a, phi, g, f, r = a_new, phi_new, g_new, f_new, r_new
    if not r <= accept:
        return None
    if (a < 0).any():
        return None
    gn = np.einsum("kj,kj->k", g, n[i_stick])
    gt = np.hypot(np.einsum("kj,kj->k", g, s[i_stick]), np.einsum("kj,kj->k", g, t[i_stick]))
    if (mu[i_stick] * gn - gt < 0).any():
        return None
    return f
