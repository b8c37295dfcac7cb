"""Compiled kernel of the dedicated point test (optional: needs numba, ``pip install "poise[fast]"``).

The same algorithm as :func:`poise._dual.decide` -- damped semismooth Newton on the dual (D) of
the least-norm program, then a Farkas-certificate search, then Newton again -- problem by problem
in scalar code. The numpy route evaluates every problem of a batch in lockstep at a cost dominated
by numpy's per-call overhead; compiled, one tripod point test takes a few microseconds. The
certificates are checked in the same way (and the answers are tested against the numpy route and
Clarabel).

``POISE_NUMBA=0`` selects the numpy route (read once, on first use), as for
:mod:`poise.boundary._kernels`.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import compile_kernel, load_once

__all__ = ["kernel"]

_STATE = {"tried": False, "kernel": None}

# keep in step with poise._dual
_BALANCE_TOL = 1e-13
_CERT_MARGIN = 1e-11
_ARMIJO = 1e-4


def kernel():
    """The compiled :func:`_decide_all`, or ``None`` (no numba, ``POISE_NUMBA=0``, or it failed to compile)."""
    return load_once(_STATE, _compile)


def _compile():
    global _project_all, _gauss, _gram, _farkas1, _newton_d, _certify1

    def build(numba, cache):
        global _project_all, _gauss, _gram, _farkas1, _newton_d, _certify1
        _project_all = numba.njit(cache=cache, nogil=True)(_project_all_py)
        _gauss = numba.njit(cache=cache, nogil=True)(_gauss_py)
        _gram = numba.njit(cache=cache, nogil=True)(_gram_py)
        _farkas1 = numba.njit(cache=cache, nogil=True)(_farkas1_py)
        _newton_d = numba.njit(cache=cache, nogil=True)(_newton_d_py)
        _certify1 = numba.njit(cache=cache, nogil=True)(_certify1_py)
        fn = numba.njit(cache=cache, nogil=True)(_decide_all)
        a = np.zeros((1, 6, 9))
        for i in range(3):
            a[0, :3, 3 * i : 3 * i + 3] = np.eye(3)
        fn(a, np.zeros(1, dtype=np.int64), np.array([[0.0, 0, 1, 0, 0, 0]]), np.full((1, 3), 0.5),
           np.zeros(1, dtype=np.int64), np.zeros((1, 9)), np.zeros((1, 6)))
        return fn

    fn = compile_kernel(build)
    if fn is None:  # the helpers stay (or go back to) plain Python for the numpy route
        _project_all, _gauss, _gram, _farkas1, _newton_d, _certify1 = (
            _project_all_py, _gauss_py, _gram_py, _farkas1_py, _newton_d_py, _certify1_py)
    return fn


def _project_all_py(w, m, k, p, jac, want_jac):
    """Projection of ``w`` (3k,) onto the cones (coefficients ``m`` (k,), ``inf``: half-space)
    into ``p`` (3k,); with ``want_jac`` its Jacobian blocks into ``jac`` (k, 3, 3)."""
    for i in range(k):
        t0 = w[3 * i]
        t1 = w[3 * i + 1]
        nn = w[3 * i + 2]
        mi = m[i]
        if want_jac:
            for r_ in range(3):
                for c_ in range(3):
                    jac[i, r_, c_] = 0.0
        if math.isinf(mi):
            p[3 * i] = t0
            p[3 * i + 1] = t1
            p[3 * i + 2] = nn if nn > 0.0 else 0.0
            if want_jac:
                jac[i, 0, 0] = 1.0
                jac[i, 1, 1] = 1.0
                jac[i, 2, 2] = 1.0 if nn > 0.0 else 0.0
            continue
        r = math.hypot(t0, t1)
        if r <= mi * nn and nn >= 0.0:
            p[3 * i] = t0
            p[3 * i + 1] = t1
            p[3 * i + 2] = nn
            if want_jac:
                jac[i, 0, 0] = 1.0
                jac[i, 1, 1] = 1.0
                jac[i, 2, 2] = 1.0
        elif mi * r <= -nn:
            p[3 * i] = 0.0
            p[3 * i + 1] = 0.0
            p[3 * i + 2] = 0.0
        else:  # r > 0 here
            den = 1.0 + mi * mi
            alpha = (mi * r + nn) / den
            th0 = t0 / r
            th1 = t1 / r
            p[3 * i] = alpha * mi * th0
            p[3 * i + 1] = alpha * mi * th1
            p[3 * i + 2] = alpha
            if want_jac:
                u0 = mi * th0
                u1 = mi * th1
                curv = alpha * mi / r
                jac[i, 0, 0] = (u0 * u0) / den + curv * (1.0 - th0 * th0)
                jac[i, 0, 1] = (u0 * u1) / den - curv * th0 * th1
                jac[i, 1, 0] = jac[i, 0, 1]
                jac[i, 1, 1] = (u1 * u1) / den + curv * (1.0 - th1 * th1)
                jac[i, 0, 2] = u0 / den
                jac[i, 2, 0] = u0 / den
                jac[i, 1, 2] = u1 / den
                jac[i, 2, 1] = u1 / den
                jac[i, 2, 2] = 1.0 / den


def _gauss_py(mat, rhs, n):
    """Solve ``mat[:n, :n] x = rhs[:n]`` in place (partial pivoting); False if singular."""
    for c in range(n):
        piv = c
        best = abs(mat[c, c])
        for r in range(c + 1, n):
            if abs(mat[r, c]) > best:
                best = abs(mat[r, c])
                piv = r
        if not best > 0.0:
            return False
        if piv != c:
            for j in range(n):
                tmp = mat[c, j]
                mat[c, j] = mat[piv, j]
                mat[piv, j] = tmp
            tmp = rhs[c]
            rhs[c] = rhs[piv]
            rhs[piv] = tmp
        for r in range(c + 1, n):
            f = mat[r, c] / mat[c, c]
            if f != 0.0:
                for j in range(c, n):
                    mat[r, j] -= f * mat[c, j]
                rhs[r] -= f * rhs[c]
    for c in range(n - 1, -1, -1):
        s = rhs[c]
        for j in range(c + 1, n):
            s -= mat[c, j] * rhs[j]
        rhs[c] = s / mat[c, c]
    return True


def _gram_py(a, jac, k, hess):
    """``sum_i A_i J_i A_i^T`` into ``hess[:6, :6]`` (symmetric): the dual's Gauss-Newton matrix, with
    ``A_i`` contact ``i``'s three columns of ``a`` (6, 3k) and ``J_i = jac[i]`` (3, 3) the Jacobian
    of its cone projection. Returns the trace."""
    for r in range(6):
        for c in range(6):
            hess[r, c] = 0.0
    for i in range(k):
        for r in range(6):
            m0 = 0.0
            m1 = 0.0
            m2 = 0.0
            for q in range(3):
                arq = a[r, 3 * i + q]
                m0 += arq * jac[i, q, 0]
                m1 += arq * jac[i, q, 1]
                m2 += arq * jac[i, q, 2]
            for c in range(r, 6):
                hess[r, c] += m0 * a[c, 3 * i] + m1 * a[c, 3 * i + 1] + m2 * a[c, 3 * i + 2]
    tr = 0.0
    for r in range(6):
        for c in range(r):
            hess[r, c] = hess[c, r]
        tr += hess[r, r]
    return tr


def _farkas1_py(a, b, y, m, k, amax, g):
    """Whether ``y`` is a strict Farkas certificate (as :func:`poise._dual._farkas`)."""
    nv = 3 * k
    ymax = 0.0
    by = 0.0
    bmax = 0.0
    for r in range(6):
        ymax = max(ymax, abs(y[r]))
        bmax = max(bmax, abs(b[r]))
        by += b[r] * y[r]
    if not by > _CERT_MARGIN * bmax * ymax:
        return False
    for j in range(nv):
        s = 0.0
        for r in range(6):
            s += a[r, j] * y[r]
        g[j] = s
    need = _CERT_MARGIN * amax * ymax
    for i in range(k):
        gt = math.hypot(g[3 * i], g[3 * i + 1])
        if math.isinf(m[i]):
            slack = -g[3 * i + 2] if gt == 0.0 else -math.inf
        else:
            slack = -(g[3 * i + 2] + m[i] * gt)
        if not slack > need:
            return False
    return True


def _newton_d_py(a, b, m, k, amax, y, iters, halvings, p, jac, w, hess, rhs, yt, g, ybig):
    """Newton on (D) from ``y`` (updated in place): 1 feasible (``p`` the witness), 0 infeasible,
    -1 unknown (also as soon as ``|y| > ybig``: the dual running out along a ray, a sign of infeasibility)."""
    nv = 3 * k
    for _ in range(iters):
        ymax = 0.0
        for r in range(6):
            ymax = max(ymax, abs(y[r]))
        if ymax > ybig:
            return -1
        for j in range(nv):
            s = 0.0
            for r in range(6):
                s += a[r, j] * y[r]
            w[j] = s
        _project_all(w, m, k, p, jac, True)
        gmax = 0.0
        for r in range(6):
            s = b[r]
            for j in range(nv):
                s -= a[r, j] * p[j]
            rhs[r] = s
            gmax = max(gmax, abs(s))
        if gmax <= _BALANCE_TOL:
            return 1
        if _farkas1(a, b, y, m, k, amax, g):
            return 0
        grad0 = rhs[:6].copy()
        tr = _gram(a, jac, k, hess)
        for r in range(6):
            hess[r, r] += 1e-13 * (1.0 + tr)
        if not _gauss(hess, rhs, 6):
            return -1
        smax = 0.0
        ymax = 0.0
        for r in range(6):
            smax = max(smax, abs(rhs[r]))
            ymax = max(ymax, abs(y[r]))
        big = smax / (1.0 + ymax)
        if big > 1e3:
            for r in range(6):
                rhs[r] *= 1e3 / big
        pp = 0.0
        by = 0.0
        slope = 0.0
        for j in range(nv):
            pp += p[j] * p[j]
        for r in range(6):
            by += b[r] * y[r]
            slope += grad0[r] * rhs[r]
        phi0 = by - 0.5 * pp
        t = 1.0
        for _ls in range(halvings):
            for r in range(6):
                yt[r] = y[r] + t * rhs[r]
            for j in range(nv):
                s = 0.0
                for r in range(6):
                    s += a[r, j] * yt[r]
                w[j] = s
            _project_all(w, m, k, p, jac, False)
            pp = 0.0
            by = 0.0
            for j in range(nv):
                pp += p[j] * p[j]
            for r in range(6):
                by += b[r] * yt[r]
            if by - 0.5 * pp >= phi0 + _ARMIJO * t * slope - 1e-15 * abs(phi0):
                break
            if _ls < halvings - 1:
                t *= 0.5
        for r in range(6):
            y[r] += t * rhs[r]
    return -1


def _certify1_py(a, b, m, k, amax, y, iters, halvings, p, jac, w, hess, rhs, yt, g):
    """Farkas search from ``y`` (updated in place): min |Pi_K(A^T y + delta E)|^2 / 2 on b . y = 1
    (as :func:`poise._dual.certify`, with a Lagrange multiplier instead of a null-space basis)."""
    nv = 3 * k
    by = 0.0
    bb = 0.0
    for r in range(6):
        by += b[r] * y[r]
        bb += b[r] * b[r]
    ymax = 0.0
    for r in range(6):
        y[r] = y[r] / by if by > 0.0 else b[r] / bb
        ymax = max(ymax, abs(y[r]))
    for _ in range(iters):
        if _farkas1(a, b, y, m, k, amax, g):
            return True
        ymax = 0.0
        for r in range(6):
            ymax = max(ymax, abs(y[r]))
        delta = 1e-9 * amax * max(1.0, ymax)
        for j in range(nv):
            s = 0.0
            for r in range(6):
                s += a[r, j] * y[r]
            w[j] = s + (delta if j % 3 == 2 else 0.0)
        _project_all(w, m, k, p, jac, True)
        psi0 = 0.0
        for j in range(nv):
            psi0 += 0.5 * p[j] * p[j]
        hess[6, 6] = 0.0  # (its other entries of row and column 6 are set below)
        tr = _gram(a, jac, k, hess)
        by = 0.0
        for r in range(6):
            hess[r, r] += 1e-12 * (1.0 + tr)
            hess[r, 6] = b[r]
            hess[6, r] = b[r]
            s = 0.0
            for j in range(nv):
                s += a[r, j] * p[j]
            rhs[r] = -s
            by += b[r] * y[r]
        rhs[6] = 1.0 - by
        grad0 = -rhs[:6].copy()
        if not _gauss(hess, rhs, 7):
            return False
        slope = 0.0
        for r in range(6):
            slope += grad0[r] * rhs[r]
        t = 1.0
        for _ls in range(halvings):
            for r in range(6):
                yt[r] = y[r] + t * rhs[r]
            for j in range(nv):
                s = 0.0
                for r in range(6):
                    s += a[r, j] * yt[r]
                w[j] = s + (delta if j % 3 == 2 else 0.0)
            _project_all(w, m, k, p, jac, False)
            psi = 0.0
            for j in range(nv):
                psi += 0.5 * p[j] * p[j]
            if psi <= psi0 + _ARMIJO * t * slope:
                break
            if _ls < halvings - 1:
                t *= 0.5
        for r in range(6):
            y[r] += t * rhs[r]
    return _farkas1(a, b, y, m, k, amax, g)


#: As :data:`poise._dual.RUN_OFF` (the same schedule as :func:`poise._dual.decide`).
_RUN_OFF = 1e3


def _decide_all(a_all, which, b_all, m_all, status, v_all, y_all):
    """Point tests of problems ``j``: rows ``a_all[which[j]]``, right-hand side ``b_all[j]``, cone
    coefficients ``m_all[j]``; fills ``status`` (1 / 0 / -1), ``v_all`` (local witness forces)
    and ``y_all`` (last dual iterate, a certificate where 0)."""
    n = b_all.shape[0]
    nv = a_all.shape[2]
    k = nv // 3
    p = np.zeros(nv)
    jac = np.zeros((k, 3, 3))
    w = np.zeros(nv)
    hess = np.zeros((7, 7))
    rhs = np.zeros(7)
    yt = np.zeros(6)
    g = np.zeros(nv)
    y = np.zeros(6)
    y1 = np.zeros(6)
    for jj in range(n):
        a = a_all[which[jj]]
        b = b_all[jj]
        m = m_all[jj]
        amax = 0.0
        for r in range(6):
            for j in range(nv):
                amax = max(amax, abs(a[r, j]))
        # y0 = (A A^T)^-1 b
        for r in range(6):
            for c in range(6):
                s = 0.0
                for j in range(nv):
                    s += a[r, j] * a[c, j]
                hess[r, c] = s
            rhs[r] = b[r]
        if _gauss(hess, rhs, 6):
            for r in range(6):
                y[r] = rhs[r]
        else:
            for r in range(6):
                y[r] = b[r]
        y0max = 0.0
        for r in range(6):
            y0max = max(y0max, abs(y[r]))
        st = _newton_d(a, b, m, k, amax, y, 5, 4, p, jac, w, hess, rhs, yt, g, 1e8)
        if st == -1:
            # still undecided: a dual that has not run off (infeasible problems send it out along
            # a Farkas ray within a few steps) is most likely converging: more Newton steps first
            ymax = 0.0
            for r in range(6):
                ymax = max(ymax, abs(y[r]))
            if ymax <= _RUN_OFF * max(y0max, 1.0):
                st = _newton_d(a, b, m, k, amax, y, 20, 4, p, jac, w, hess, rhs, yt, g, 10 * _RUN_OFF * max(y0max, 1.0))
        if st == -1:
            for r in range(6):
                y1[r] = y[r]
            if _certify1(a, b, m, k, amax, y1, 100, 30, p, jac, w, hess, rhs, yt, g):
                st = 0
                for r in range(6):
                    y[r] = y1[r]
            else:
                st = _newton_d(a, b, m, k, amax, y, 40, 30, p, jac, w, hess, rhs, yt, g, math.inf)
        status[jj] = st
        for r in range(6):
            y_all[jj, r] = y[r]
        for j in range(nv):
            v_all[jj, j] = p[j] if st == 1 else math.nan
