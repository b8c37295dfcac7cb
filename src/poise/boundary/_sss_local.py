"""Local pieces of the SSS trace (:mod:`._sss_trace`): cubic Hermite interpolation of the dual
states, the derivative where an SSS arc leaves an SSI segment's end, and the conic program that
seeds the single loop.

Split out of :mod:`._sss_trace` (behaviour unchanged); both it and :mod:`.sss` re-export every name.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SolverError
from . import _kernels

if TYPE_CHECKING:
    from .sss import Geometry


def ssi_end_derivative(geom: Geometry, theta: float, y, i: int, j: int, k: int, phi):
    """:func:`ssi_end_derivative_py`, compiled when the kernel is loaded."""
    fast = _kernels.ssi_end_kernel()
    if fast is None:
        return ssi_end_derivative_py(geom, theta, y, i, j, k, phi)
    out = np.empty(4)
    ok = fast(geom.X, geom.N, geom.S, geom.T, geom.mu, float(theta), int(i), int(j), int(k),
              np.ascontiguousarray(phi, dtype=float), out)
    return out if ok else None


def ssi_end_derivative_py(geom: Geometry, theta: float, y, i: int, j: int, k: int, phi):
    """``dy/dtheta`` where an SSS arc leaves an SSI segment's end (``c_k = 0`` there).

    The SSS Jacobian is singular at that end (``c_k`` vanishes, so its direction is undefined);
    the one-sided derivative is regular: ``c_i, c_j`` stay on their dual-cone boundaries
    (``u_q . c_q' = 0``) and ``c_k`` grows along ``eta_k(phi_k)``, the generator the rolling
    contact's force reaches at that end. Five linear equations in ``(y', kappa_k')``.
    """
    # plain floats on 3-vectors (numpy's per-call cost would dominate), one 5x5 solve
    d1, d2 = math.cos(theta), math.sin(theta)
    X, N, S, T, mu = geom.lists

    def gen(q, sign, scale):  # scale n + sign mu (cos s + sin t): u_q (+1, 1) or eta_q (-1, mu_q^2)
        c, s_ = math.cos(float(phi[q])), math.sin(float(phi[q]))
        return [scale * N[q][a] + sign * mu[q] * (c * S[q][a] + s_ * T[q][a]) for a in range(3)]

    def xw(q):  # x_q x (d1, d2, 0)
        x = X[q]
        return [-x[2] * d2, x[2] * d1, x[0] * d2 - x[1] * d1]

    M = np.zeros((5, 5))
    r = np.zeros(5)
    for row, q in enumerate((i, j)):
        uq = gen(q, 1.0, 1.0)
        M[row, :3] = uq
        M[row, 3] = uq[1] * X[q][0] - uq[0] * X[q][1]
        w = xw(q)
        r[row] = -(uq[0] * w[0] + uq[1] * w[1] + uq[2] * w[2])
    eta_k = gen(k, -1.0, mu[k] * mu[k])  # -mu cos s - mu sin t + mu^2 n
    M[2, 0] = M[3, 1] = M[4, 2] = 1.0
    M[2:, 3] = (-X[k][1], X[k][0], 0.0)
    M[2:, 4] = [-v for v in eta_k]
    r[2:] = [-v for v in xw(k)]
    try:
        sol = np.linalg.solve(M, r)
    except np.linalg.LinAlgError:
        return None
    return sol[:4] if np.isfinite(sol).all() else None


def _hermite(t0, t1, y0, y1, d0, d1, t):
    """Cubic Hermite interpolation of ``y`` (n, 4) at ``t`` (n,) from both ends' values and slopes."""
    return _horner(_hermite_coeffs(t1 - t0, y0, y1, d0, d1), (t - t0) / (t1 - t0))


def _hermite_coeffs(h, y0, y1, d0, d1):
    """Coefficients ``(q, 4 powers of s, 4)`` of the cubic Hermite interpolants of :func:`_hermite`
    on ``q`` intervals of lengths ``h``, in the fraction ``s`` of the interval."""
    out = np.empty((len(h), 4, y0.shape[1]))
    dy = y1 - y0
    hd0 = h[:, None] * d0
    hd1 = h[:, None] * d1
    out[:, 0] = y0
    out[:, 1] = hd0
    out[:, 2] = 3 * dy - 2 * hd0 - hd1
    out[:, 3] = hd0 + hd1 - 2 * dy
    return out


def _horner(coef, s):
    """Evaluate Hermite coefficients ``(m, 4 powers, 4)`` at fractions ``s`` (m,)."""
    s = s[:, None]
    out = coef[:, 3] * s
    out += coef[:, 2]
    out *= s
    out += coef[:, 1]
    out *= s
    out += coef[:, 0]
    return out


def seed_dual(geom: Geometry, theta: float):
    """Dual ``(a, b)`` of the support problem at normal ``theta`` from a small conic program.

    Seeds the single SSS loop (Corollary 4.1: no linear piece at all) -- the paper takes this
    seed from convex optimization too. ``min a_z`` over ``(a, b)`` subject to
    ``(c_i . n_i / mu_i, c_i . s_i, c_i . t_i) in SOC`` with ``c_i = a + x_i x m``.

    Returns
    -------
    y : ndarray of shape (4,), or None
        ``None`` when the dual is unbounded: the region is empty.
    """
    import clarabel
    import scipy.sparse as sp

    d1, d2 = math.cos(theta), math.sin(theta)
    X = geom.X
    # per contact i the rows R_i = (n_i / mu_i, s_i, t_i) of c_i = A_i y + k_i, with
    # A_i = [I | (-y_i, x_i, 0)] and k_i = x_i x m0, m0 = (sin, -cos, 0): rows -R_i A_i, offsets R_i k_i
    R = np.empty((3, 3, 3))  # (contact, row, component)
    R[:, 0] = geom.N / geom.mu[:, None]
    R[:, 1] = geom.S
    R[:, 2] = geom.T
    v = np.zeros((3, 3))
    v[:, 0], v[:, 1] = -X[:, 1], X[:, 0]
    k = np.empty((3, 3))  # x_i x (d2, -d1, 0)
    k[:, 0], k[:, 1], k[:, 2] = X[:, 2] * d1, X[:, 2] * d2, -X[:, 0] * d1 - X[:, 1] * d2
    dense = np.empty((9, 4))
    dense[:, :3] = -R.reshape(9, 3)
    dense[:, 3] = -np.einsum("irc,ic->ir", R, v).reshape(9)
    bb = np.einsum("irc,ic->ir", R, k).reshape(9)
    # the CSC form of ``dense`` (its nonzeros, column by column), without scipy's dense conversion
    nz = dense.T != 0
    cols, rows = np.nonzero(nz)
    A = sp.csc_matrix((dense.T[nz], rows, np.concatenate([[0], np.cumsum(nz.sum(axis=1))])), shape=(9, 4))
    q = np.array([0.0, 0.0, 1.0, 0.0])
    P = sp.csc_matrix((np.zeros(0), np.zeros(0, dtype=np.int64), np.zeros(5, dtype=np.int64)), shape=(4, 4))
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = 1e-11
    sol = clarabel.DefaultSolver(P, q, A, bb, [clarabel.SecondOrderConeT(3)] * 3, st).solve()
    status = str(sol.status)
    if "Solved" not in status:
        if "Infeasible" in status:
            return None
        raise SolverError(f"the seed conic program failed: {status}")
    return np.array(sol.x)
