"""The compiled Newton of the SSS dual system and its sequential continuation (numba, the ``fast``
extra): :func:`_sss_newton` (plain Newton point by point), :func:`_sss_newton_into` (the same into
given outputs and work arrays) and :func:`_sss_continue` (continuation over it).

Split out of :mod:`._kernels` (behaviour unchanged); :mod:`._kernels` compiles these functions
(``cache=True``, the same loading policy), rebinding this module's :data:`_solve4` and
:data:`_newton_into` to their compiled versions first, and re-exports every name. This module
imports nothing compiled.
"""

from __future__ import annotations

import math

import numpy as np

from ._kernels_linear import _solve4 as _solve4_py  # (plain Python; compiled by _kernels._compile)


def _sss_continue(X, N, S, T, mu, t0, y0, d0, theta, iters, ftol, max_halvings):
    """Sequential continuation of the SSS dual state from ``(t0, y0)`` (slope ``d0``) through the
    normals ``theta`` (m,), in order: each node is reached from the last accepted state by tangent
    predictor steps (``y + h dy/dtheta``) and plain Newton (:func:`_sss_newton`), a step that does
    not converge to ``ftol`` with positive forces being halved (at most ``max_halvings`` times in a
    row; a converged step lets the next one double).

    Every accepted state is a KKT point of the convex dual with ``lambda > 0``, hence *the* support
    point of its normal: the path only supplies first guesses, it cannot pick a wrong branch.

    Returns ``(y, ok, lam, u, dy, pres)`` as :func:`_sss_newton`, for the nodes ``theta``; after
    the first node that cannot be reached every later one has ``ok`` False.
    """
    m = theta.shape[0]
    y_out = np.empty((m, 4))
    ok_out = np.zeros(m, dtype=np.bool_)
    lam_out = np.full((3, m), np.nan)
    u_out = np.full((3, 3, m), np.nan)
    dy_out = np.full((m, 4), np.nan)
    pres = np.full(m, np.inf)
    y = y0.copy()
    d = d0.copy()
    t = t0
    th1 = np.empty(1)
    g1 = np.empty((1, 4))
    nolink = np.zeros(0, dtype=np.int64)
    # one point per Newton call: its outputs and work arrays allocated once, here
    yy, ok, lam, u, dy, pr = np.empty((1, 4)), np.zeros(1, dtype=np.bool_), np.empty((3, 1)), np.empty((3, 3, 1)), \
        np.empty((1, 4)), np.empty(1)
    mats = (np.empty((4, 4)), np.empty((3, 3)), np.empty((3, 3)), np.empty((4, 5)))
    vecs = np.empty((12, 4))
    for j in range(m):
        tj = theta[j]
        h = tj - t
        fails = 0
        reached = False
        while fails <= max_halvings:
            tt = t + h
            if (h > 0.0 and tt > tj) or (h < 0.0 and tt < tj) or h == 0.0:
                tt = tj
            th1[0] = tt
            for r in range(4):
                g1[0, r] = y[r] + (tt - t) * d[r]
            dy[0, 0] = dy[0, 1] = dy[0, 2] = dy[0, 3] = np.nan
            _newton_into(X, N, S, T, mu, th1, g1, iters, ftol, True, nolink, yy, ok, lam, u, dy, pr, mats, vecs)
            good = ok[0]
            for r in range(4):
                good = good and math.isfinite(dy[0, r])
            if not good:
                h *= 0.5
                fails += 1
                continue
            fails = 0
            for r in range(4):
                y[r] = yy[0, r]
                d[r] = dy[0, r]
            t = tt
            if tt == tj:
                for r in range(4):
                    y_out[j, r] = y[r]
                    dy_out[j, r] = d[r]
                ok_out[j] = True
                for k in range(3):
                    lam_out[k, j] = lam[k, 0]
                    for c in range(3):
                        u_out[c, k, j] = u[c, k, 0]
                pres[j] = pr[0]
                reached = True
                break
            h = 2.0 * h
        if not reached:
            for jj in range(j, m):
                y_out[jj, 0] = y_out[jj, 1] = y_out[jj, 2] = y_out[jj, 3] = np.nan
            break
    return y_out, ok_out, lam_out, u_out, dy_out, pres


def _sss_newton(X, N, S, T, mu, theta, y0, iters, ftol, slopes, link):
    """Newton on the SSS dual system at fixed normals, one point at a time.

    Parameters
    ----------
    X, N, S, T : ndarray, shape (3, 3)
        Contact points (scaled), normals and tangents, one row per contact.
    mu : ndarray, shape (3,)
    theta : ndarray, shape (n,)
        Normal angles [rad].
    y0 : ndarray, shape (n, 4)
        Starting states ``(a_x, a_y, a_z, b)``.
    iters : int
        Most Newton steps per point.
    ftol : float
        A point has converged when ``max |F| <= max(ftol, 1e-16 / min_k |c_k,t|)``.
    slopes : bool
        Also return ``dy/dtheta`` at the final states.
    link : ndarray of int64, shape (n,) or (0,)
        Where ``link[i] >= 1`` (and point ``i - 1`` converged), point ``i``'s guess is corrected by
        the error point ``i - 1``'s guess turned out to have (its converged state minus its
        guess); with ``link[i] >= 2`` (and ``i - 2`` converged) by the linear extrapolation of the
        last two errors, ``2 e_{i-1} - e_{i-2}``. For consecutive points of one interval of the
        dense level, whose cubic guesses err smoothly along the interval: most then converge in
        one Newton step instead of two. With a link a point stops at ``ftol / 100`` (or the
        relaxed level), and is accepted at ``ftol`` as always. Empty: the guesses as given.

    Returns
    -------
    y : ndarray, shape (n, 4)
    ok : ndarray of bool, shape (n,)
        ``max |F| <= ftol``, with positive finite force magnitudes (eq. 14) and no vanishing
        dual. (Points that stopped on the relaxed test are not ``ok``: the caller's fallback
        polishes their forces.)
    lam : ndarray, shape (3, n)
        Force magnitudes, ``sum_k lam_k u_k,z = 1``.
    u : ndarray, shape (3, 3, n)
        Generators ``u[component, contact, point]``.
    dy : ndarray, shape (n, 4)
        ``dy/dtheta`` (``nan`` unless ``slopes``).
    pres : ndarray, shape (n,)
        Largest residual of eq. 4a-4b (force balance, vertical torque) at the forces ``lam u``.
    """
    n = theta.shape[0]
    y_out = np.empty((n, 4))
    ok_out = np.zeros(n, dtype=np.bool_)
    lam_out = np.empty((3, n))
    u_out = np.empty((3, 3, n))
    dy_out = np.full((n, 4), np.nan)
    pres = np.empty(n)
    _newton_into(X, N, S, T, mu, theta, y0, iters, ftol, slopes, link, y_out, ok_out, lam_out, u_out, dy_out, pres,
                 (np.empty((4, 4)), np.empty((3, 3)), np.empty((3, 3)), np.empty((4, 5))), np.empty((12, 4)))
    return y_out, ok_out, lam_out, u_out, dy_out, pres


def _sss_newton_into(X, N, S, T, mu, theta, y0, iters, ftol, slopes, link, y_out, ok_out, lam_out, u_out, dy_out, pres,
                     mats, vecs):
    """:func:`_sss_newton` into given outputs (``dy_out`` is written only where a slope is found:
    the caller fills it with nan first), with given work arrays: ``mats`` the (4, 4), (3, 3), (3, 3),
    (4, 5) matrices, ``vecs`` (12, 4) the vectors (so that :func:`_sss_continue`, one point per
    call, allocates them once, not at every call)."""
    n = theta.shape[0]
    J, U, W, A = mats  # U[k] = u_k; W[k] = d F_3 / d c_k; A: augmented system for the solves
    F = vecs[0]
    Ft = vecs[1]
    G = vecs[2]  # torque rows g_k = x_k u_k,y - y_k u_k,x (the vectors: the first 3 or 4 entries of a row)
    P = vecs[3]
    Q = vecs[4]
    IC = vecs[5]  # 1 / |c_k,t|
    # per contact: torque rows of n, s, t (d c / d b = (-y, x, 0) gives the b-terms of c . v)
    GN = vecs[6]
    GS = vecs[7]
    GT = vecs[8]
    for k in range(3):
        GN[k] = X[k, 0] * N[k, 1] - X[k, 1] * N[k, 0]
        GS[k] = X[k, 0] * S[k, 1] - X[k, 1] * S[k, 0]
        GT[k] = X[k, 0] * T[k, 1] - X[k, 1] * T[k, 0]
    WN = vecs[9]
    WS = vecs[10]
    WT = vecs[11]
    # with linked guesses a point stops only at 1 % of ftol (accepted at ftol as ever): one step
    # from a corrected guess often lands just under ftol, where the second step of an unlinked
    # point would have gone on to round-off; the answers stay as accurate as before
    stop_tol = ftol * 0.01 if link.shape[0] > 0 else ftol
    for i in range(n):
        st = math.sin(theta[i])
        ct = math.cos(theta[i])
        # c_k = a + x_k x m, m = (sin, -cos, -b): the theta part w_k = x_k x (sin, -cos, 0)
        for k in range(3):
            x0, x1, x2 = X[k, 0], X[k, 1], X[k, 2]
            w0, w1, w2 = x2 * ct, x2 * st, -x0 * ct - x1 * st
            WN[k] = w0 * N[k, 0] + w1 * N[k, 1] + w2 * N[k, 2]
            WS[k] = w0 * S[k, 0] + w1 * S[k, 1] + w2 * S[k, 2]
            WT[k] = w0 * T[k, 0] + w1 * T[k, 1] + w2 * T[k, 2]
        a0, a1, a2, b = y0[i, 0], y0[i, 1], y0[i, 2], y0[i, 3]
        if link.shape[0] > 0 and link[i] >= 1 and ok_out[i - 1]:
            e0 = y_out[i - 1, 0] - y0[i - 1, 0]
            e1 = y_out[i - 1, 1] - y0[i - 1, 1]
            e2 = y_out[i - 1, 2] - y0[i - 1, 2]
            e3 = y_out[i - 1, 3] - y0[i - 1, 3]
            if link[i] >= 2 and ok_out[i - 2]:
                e0 += e0 - (y_out[i - 2, 0] - y0[i - 2, 0])
                e1 += e1 - (y_out[i - 2, 1] - y0[i - 2, 1])
                e2 += e2 - (y_out[i - 2, 2] - y0[i - 2, 2])
                e3 += e3 - (y_out[i - 2, 3] - y0[i - 2, 3])
            a0 += e0
            a1 += e1
            a2 += e2
            b += e3
        conv = False
        ctmin = 0.0
        res = np.inf
        for it in range(iters + 1):
            # -- evaluate F and J at (a, b) --------------------------------------------------
            ctmin = np.inf
            for k in range(3):
                cn = a0 * N[k, 0] + a1 * N[k, 1] + a2 * N[k, 2] + WN[k] + b * GN[k]
                cs = a0 * S[k, 0] + a1 * S[k, 1] + a2 * S[k, 2] + WS[k] + b * GS[k]
                cq = a0 * T[k, 0] + a1 * T[k, 1] + a2 * T[k, 2] + WT[k] + b * GT[k]
                ctn = math.sqrt(cs * cs + cq * cq)
                ctmin = min(ctmin, ctn)
                ic = 1.0 / ctn
                p = cs * ic
                q = cq * ic
                P[k], Q[k], IC[k] = p, q, ic
                mk = mu[k]
                F[k] = cn - mk * ctn
                for c in range(3):
                    U[k, c] = N[k, c] - mk * (p * S[k, c] + q * T[k, c])
                G[k] = GN[k] - mk * (p * GS[k] + q * GT[k])
                J[k, 0], J[k, 1], J[k, 2], J[k, 3] = U[k, 0], U[k, 1], U[k, 2], G[k]
            # eq. 9: det of the columns q_k = (u_x, u_y, g)_k; cofactor K_k = q_{k+1} x q_{k+2}
            kx = U[1, 1] * G[2] - G[1] * U[2, 1]
            ky = G[1] * U[2, 0] - U[1, 0] * G[2]
            kg = U[1, 0] * U[2, 1] - U[1, 1] * U[2, 0]
            F[3] = U[0, 0] * kx + U[0, 1] * ky + G[0] * kg
            res = max(abs(F[0]), abs(F[1]), abs(F[2]), abs(F[3]))
            conv = res <= max(stop_tol, 1e-16 / ctmin)
            stop = conv or it == iters or not math.isfinite(res)
            if stop and not slopes:
                break  # (the last row of J is needed only for a step or the slopes)
            for k in range(3):
                k1 = (k + 1) % 3
                k2 = (k + 2) % 3
                kx = U[k1, 1] * G[k2] - G[k1] * U[k2, 1]
                ky = G[k1] * U[k2, 0] - U[k1, 0] * G[k2]
                kg = U[k1, 0] * U[k2, 1] - U[k1, 1] * U[k2, 0]
                # d q_k / d p = -mu (s_x, s_y, x s_y - y s_x), the same with t for q
                mk = mu[k]
                dp = -mk * (kx * S[k, 0] + ky * S[k, 1] + kg * GS[k])
                dq = -mk * (kx * T[k, 0] + ky * T[k, 1] + kg * GT[k])
                beta = (dp * Q[k] - dq * P[k]) * IC[k]
                for c in range(3):
                    W[k, c] = beta * (Q[k] * S[k, c] - P[k] * T[k, c])
            J[3, 0] = W[0, 0] + W[1, 0] + W[2, 0]
            J[3, 1] = W[0, 1] + W[1, 1] + W[2, 1]
            J[3, 2] = W[0, 2] + W[1, 2] + W[2, 2]
            # d c_k / d b = (-y_k, x_k, 0)
            J[3, 3] = W[0, 1] * X[0, 0] - W[0, 0] * X[0, 1]
            J[3, 3] += W[1, 1] * X[1, 0] - W[1, 0] * X[1, 1]
            J[3, 3] += W[2, 1] * X[2, 0] - W[2, 0] * X[2, 1]
            if stop:
                break
            # -- Newton step: J s = F --------------------------------------------------------
            for r in range(4):
                for c in range(4):
                    A[r, c] = J[r, c]
                A[r, 4] = F[r]
            if not _solve4(A):
                break
            a0 -= A[0, 4]
            a1 -= A[1, 4]
            a2 -= A[2, 4]
            b -= A[3, 4]
        y_out[i, 0], y_out[i, 1], y_out[i, 2], y_out[i, 3] = a0, a1, a2, b
        # -- eq. 14: the null vector of the rows (u_x), (u_y), (g) over the contacts -----------
        l0 = U[1, 0] * U[2, 1] - U[2, 0] * U[1, 1]
        l1 = U[2, 0] * U[0, 1] - U[0, 0] * U[2, 1]
        l2 = U[0, 0] * U[1, 1] - U[1, 0] * U[0, 1]
        nrm = l0 * l0 + l1 * l1 + l2 * l2
        ref = (U[0, 0] ** 2 + U[1, 0] ** 2 + U[2, 0] ** 2) * (U[0, 1] ** 2 + U[1, 1] ** 2 + U[2, 1] ** 2)
        if nrm < 1e-6 * ref:  # rows u_x, u_y nearly parallel: use the row of torques too
            # r1 x r2 and r2 x r0 with r0 = u_x, r1 = u_y, r2 = g
            b0 = U[1, 1] * G[2] - U[2, 1] * G[1]
            b1 = U[2, 1] * G[0] - U[0, 1] * G[2]
            b2 = U[0, 1] * G[1] - U[1, 1] * G[0]
            c0 = G[1] * U[2, 0] - G[2] * U[1, 0]
            c1 = G[2] * U[0, 0] - G[0] * U[2, 0]
            c2 = G[0] * U[1, 0] - G[1] * U[0, 0]
            nb = b0 * b0 + b1 * b1 + b2 * b2
            nc = c0 * c0 + c1 * c1 + c2 * c2
            if nb > nrm and nb >= nc:
                l0, l1, l2 = b0, b1, b2
            elif nc > nrm:
                l0, l1, l2 = c0, c1, c2
        scale = l0 * U[0, 2] + l1 * U[1, 2] + l2 * U[2, 2]
        l0, l1, l2 = l0 / scale, l1 / scale, l2 / scale
        lam_out[0, i], lam_out[1, i], lam_out[2, i] = l0, l1, l2
        # eq. 4a-4b at these forces: force balance (unit weight) and the vertical torque
        pres[i] = max(
            abs(l0 * U[0, 0] + l1 * U[1, 0] + l2 * U[2, 0]),
            abs(l0 * U[0, 1] + l1 * U[1, 1] + l2 * U[2, 1]),
            abs(l0 * U[0, 2] + l1 * U[1, 2] + l2 * U[2, 2] - 1.0),
            abs(l0 * G[0] + l1 * G[1] + l2 * G[2]),
        )
        for c in range(3):
            for k in range(3):
                u_out[c, k, i] = U[k, c]
        fin = math.isfinite(l0) and math.isfinite(l1) and math.isfinite(l2)
        ok_out[i] = res <= ftol and fin and l0 > 0 and l1 > 0 and l2 > 0 and ctmin > 1e-10
        if slopes:
            # dy/dtheta = -J^-1 dF/dtheta, with d c_k / dtheta = x_k x (cos, sin, 0)
            Ft[3] = 0.0
            for k in range(3):
                x0, x1, x2 = X[k, 0], X[k, 1], X[k, 2]
                dx, dyy, dz = -x2 * st, x2 * ct, x0 * st - x1 * ct  # x_k x (cos, sin, 0)
                Ft[k] = U[k, 0] * dx + U[k, 1] * dyy + U[k, 2] * dz
                Ft[3] += W[k, 0] * dx + W[k, 1] * dyy + W[k, 2] * dz
            for r in range(4):
                for c in range(4):
                    A[r, c] = J[r, c]
                A[r, 4] = Ft[r]
            if _solve4(A):
                for r in range(4):
                    dy_out[i, r] = -A[r, 4]


#: The helpers the functions here call, rebound to their compiled versions by
#: :func:`._kernels._compile` (the plain functions otherwise).
_solve4 = _solve4_py
_newton_into = _sss_newton_into
