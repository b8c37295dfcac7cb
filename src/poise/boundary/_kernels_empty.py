"""Compiled Farkas certificate of an empty region (numba, the ``fast`` extra; split from
:mod:`._kernels_linear`, which re-exports its names): :func:`_empty_proof` proves that no CoM of a
tripod without linear pieces is in equilibrium (Corollary 4.1's empty case) without a conic
program, with :func:`_solve4` its (and the SSS kernels') 4 x 4 solve.

The Python functions stay the route without numba and the oracle of the tests. This module imports
nothing compiled: ``_kernels._compile`` compiles it with the other analytic kernels.
"""

from __future__ import annotations

import math

import numpy as np


def _slack(X, N, S, T, MU, v, i):
    """``g_i = c_i . n_i - mu_i |c_i,t|`` of :func:`_empty_proof` at ``v = (a_x, a_y, b)``, ``a_z = -1``."""
    c0 = v[0] - v[2] * X[i, 1]
    c1 = v[1] + v[2] * X[i, 0]
    c2 = -1.0
    cs = c0 * S[i, 0] + c1 * S[i, 1] + c2 * S[i, 2]
    ct = c0 * T[i, 0] + c1 * T[i, 1] + c2 * T[i, 2]
    return c0 * N[i, 0] + c1 * N[i, 1] + c2 * N[i, 2] - MU[i] * math.sqrt(cs * cs + ct * ct)


def _empty_proof(X, N, S, T, MU, cert):
    """A Farkas certificate that no CoM is in equilibrium (the region is empty), or nothing.

    With ``c_i = a + b (-y_i, x_i, 0)`` in the dual cone ``{c : mu_i |c_t| <= c . n_i}`` of every
    contact and ``a_z < 0``, any forces ``f_i`` in the cones with ``sum f_i = e_z`` (unit weight) and
    no vertical torque would give ``0 <= sum_i c_i . f_i = a_z < 0``. This looks for one with
    ``a_z = -1`` by a small barrier method on ``max t`` subject to ``g_i(a_x, a_y, b) >= t``
    (``g_i = c_i . n_i - mu_i |c_i,t|``, concave; any start is strictly feasible for a low enough
    ``t``), stopping as soon as ``t > 0``. Returns True with ``cert = (a_x, a_y, a_z, b)`` where each
    ``g_i`` is positive when evaluated afresh; False where it finds none within 80 Newton steps (the
    region may be non-empty; or the certificate lies too far out): the caller then asks the conic
    program. (The barrier of ``g_i`` is not self-concordant, so its duality-gap bound is no proof of
    non-emptiness: only the certificate is trusted.)
    """
    v = np.zeros(3)
    g = np.empty(3)
    for i in range(3):
        g[i] = _slack(X, N, S, T, MU, v, i)
    t = min(g[0], g[1], g[2]) - 1.0
    mub = 1.0
    H = np.empty((4, 4))
    grad = np.empty(4)
    A = np.empty((4, 5))
    gi = np.empty(3)
    vn = np.empty(3)
    for _it in range(80):
        if t > 0.0:
            break
        # f = t + mub sum log(s_i), s_i = g_i(v) - t: gradient and Hessian in (v, t)
        for r in range(4):
            grad[r] = 0.0
            for c in range(4):
                H[r, c] = 0.0
        grad[3] = 1.0
        for i in range(3):
            c0 = v[0] - v[2] * X[i, 1]
            c1 = v[1] + v[2] * X[i, 0]
            cs = c0 * S[i, 0] + c1 * S[i, 1] - S[i, 2]
            ct = c0 * T[i, 0] + c1 * T[i, 1] - T[i, 2]
            nt = math.sqrt(cs * cs + ct * ct)
            if not nt > 1e-300:
                return False
            si = c0 * N[i, 0] + c1 * N[i, 1] - N[i, 2] - MU[i] * nt - t
            if not si > 0:
                return False
            # d c / d v: columns e_x, e_y, (-y_i, x_i, 0); d(cs, ct)/dv and d(c . n)/dv
            ds = (S[i, 0], S[i, 1], -X[i, 1] * S[i, 0] + X[i, 0] * S[i, 1])
            dt = (T[i, 0], T[i, 1], -X[i, 1] * T[i, 0] + X[i, 0] * T[i, 1])
            dn = (N[i, 0], N[i, 1], -X[i, 1] * N[i, 0] + X[i, 0] * N[i, 1])
            ps, pt = cs / nt, ct / nt
            for r in range(3):
                gi[r] = dn[r] - MU[i] * (ps * ds[r] + pt * dt[r])
            # grad of s_i in (v, t): (gi, -1); Hessian of g_i: -mu/|c_t| (w w^T), w the normal part
            for r in range(4):
                gr = gi[r] if r < 3 else -1.0
                grad[r] += mub * gr / si
                for c in range(4):
                    gc = gi[c] if c < 3 else -1.0
                    H[r, c] -= mub * gr * gc / (si * si)
            for r in range(3):
                wr = pt * ds[r] - ps * dt[r]
                for c in range(3):
                    wc = pt * ds[c] - ps * dt[c]
                    H[r, c] -= mub * MU[i] * wr * wc / (nt * si)
        # Newton step for the maximum: H d = -grad (H negative definite)
        for r in range(4):
            for c in range(4):
                A[r, c] = H[r, c]
            A[r, 4] = -grad[r]
        if not _solve4(A):
            return False
        # backtracking: stay strictly feasible and increase f
        f0 = t
        for i in range(3):
            f0 += mub * math.log(_slack(X, N, S, T, MU, v, i) - t)
        step = 1.0
        moved = False
        for _ in range(40):
            for r in range(3):
                vn[r] = v[r] + step * A[r, 4]
            tn = t + step * A[3, 4]
            f1 = tn
            ok = True
            for i in range(3):
                sl = _slack(X, N, S, T, MU, vn, i) - tn
                if not sl > 0:
                    ok = False
                    break
                f1 += mub * math.log(sl)
            if ok and f1 >= f0:
                moved = True
                break
            step *= 0.5
        if not moved:
            return False
        for r in range(3):
            v[r] = vn[r]
        t = tn
        # the decrement: once the Newton step is small the barrier's optimum is reached; then shrink
        dec = 0.0
        for r in range(4):
            dec -= grad[r] * A[r, 4]
        if abs(dec) < 0.5 * mub:
            mub *= 0.1
    for i in range(3):
        if not _slack(X, N, S, T, MU, v, i) > 1e-12 * (1.0 + abs(v[0]) + abs(v[1]) + abs(v[2])):
            return False
    cert[0], cert[1], cert[2], cert[3] = v[0], v[1], -1.0, v[2]
    return True


def _solve4(A):
    """Gaussian elimination with partial pivoting on the augmented ``A`` (4, 5) in place (the
    solution in ``A[:, 4]``); False where singular or not finite. (``_kernels`` compiles it too, for
    its own kernels.)"""
    for col in range(4):
        piv = col
        best = abs(A[col, col])
        for r in range(col + 1, 4):
            if abs(A[r, col]) > best:
                best, piv = abs(A[r, col]), r
        if not (best > 0.0) or not math.isfinite(best):
            return False
        if piv != col:
            for c in range(5):
                A[col, c], A[piv, c] = A[piv, c], A[col, c]
        inv = 1.0 / A[col, col]
        for r in range(col + 1, 4):
            f = A[r, col] * inv
            if f != 0.0:
                for c in range(col, 5):
                    A[r, c] -= f * A[col, c]
    for r in range(3, -1, -1):
        s = A[r, 4]
        for c in range(r + 1, 4):
            s -= A[r, c] * A[c, 4]
        A[r, 4] = s / A[r, r]
    return math.isfinite(A[0, 4]) and math.isfinite(A[1, 4]) and math.isfinite(A[2, 4]) and math.isfinite(A[3, 4])


#: The helpers the functions above call, as plain Python (``_kernels._compile`` rebinds their names
#: in this module to their compiled versions before it compiles the callers).


#: The helpers the functions above call, as plain Python (``_kernels._compile`` rebinds their names
#: in this module to their compiled versions before it compiles the callers).
PY_HELPERS = {
    "_slack": _slack,
    "_solve4": _solve4,
}
