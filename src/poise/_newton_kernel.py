"""Compiled kernel of the batched Newton support solver (optional: needs numba, ``pip install "poise[fast]"``).

:meth:`poise._newton.NewtonSolver.solve` runs the same Newton iteration vectorized in numpy, where
each of the ~30 array operations of a step costs its Python overhead once per batch, whatever the
batch's size: about 1 ms per pattern group and round, the largest share of a region at tol 1e-6.
This kernel runs the iteration query by query in compiled code (a dense Gaussian elimination
with partial pivoting on the ``(4 + S + 3T)``-square system), stopping each query as soon as *its*
residual is below the tolerance. The answers are verified afterwards by the same numpy code as the
numpy route's, so the kernel changes the cost, never what is certified.

``POISE_NUMBA=0`` (see :mod:`poise._jit`) keeps the numpy route.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import compile_kernel, load_once

_STATE = {"tried": False, "kernel": None}

#: With ``stall_from > 0`` (the coarse fast path's kernel, :mod:`poise._coarse_kernel`), an attempt
#: stops as unconverged at an iteration ``it >= stall_from`` where its residual is above
#: ``STALL_RATIO`` times its residual ``STALL_WINDOW`` iterations earlier: a seed on the wrong side
#: of a kink of the slide conditions cycles at a residual of about 0.3 until ``max_iter`` (half the
#: kernel's Newton iterations at k = 12), while converging attempts shrink theirs every few steps.
STALL_WINDOW = 5
STALL_RATIO = 0.9
#: With ``stall_from > 0`` (the coarse path) an alternative whose active set is
#: that of an earlier alternative of the same query whose first attempt converged (and was then not
#: verified) is skipped: Newton from another seed solves the same equations, and on 20 wide stances
#: each of k = 4 and 12 at tol 1e-2 (the coarse kernel's blended seeds, tried after the end answers'
#: own) such a retry gave a verified answer in 0.15 of 4.4 cases per stance at k = 12, for 64 Newton
#: iterations per stance; the query goes to the barrier method instead, as any failed query. (False:
#: every alternative is tried, as before; for comparisons. Read when the kernel compiles.)
CONVERGED_ONCE = True
#: With ``stall_from > 0`` (the coarse path) an active set with more conditions
#: on the four balance multipliers ``y`` than ``y`` has entries (``S + 3 T > 4``: each sliding contact
#: adds one, each sticking contact three) is not tried: its Newton system ``[[A, U], [V, 0]]``
#: (``V`` of ``S + 3 T`` rows in ``y`` alone) has rank at most 8, below its size, and the conditions
#: ``V``'s rows linearize have no common solution unless the stance is degenerate. On 20 wide stances
#: each of k = 4 and 12 at tol 1e-2, such attempts (10% of them at k = 12) never gave a verified
#: answer and took 14% of the kernel's Newton iterations, at up to 40 unknowns each; the query goes to
#: the next alternative, then to the barrier method, as any failed attempt. (False: tried, as before;
#: for comparisons. Read when the kernel compiles.)
OVERDETERMINED = True


def kernel():
    """The compiled :func:`_newton_many`, or ``None`` (no numba, ``POISE_NUMBA=0``, or it failed)."""
    return load_once(_STATE, _compile)


def _compile():
    def build(numba, cache):
        fn = numba.njit(cache=cache, nogil=True)(_newton_many)
        # warm up on a flat tripod (compiles the one signature)
        k = 3
        bal = np.zeros((k, 4, 3))
        bal[:, 2, 2] = 1.0
        fn(np.array([[1.0, 0.0]]), np.array([[[0, 1, 2]]], dtype=np.int64), np.zeros((1, 1, 4)), np.ones((1, 1, k, 3)),
           bal, np.zeros((k, 2, 3)), np.zeros((k, 3)), np.zeros(2), np.full(k, 0.5), np.array([0.0, 0.0, 1.0, 0.0]),
           8, 1e-13, 1e-12, 1e-9, 2, 0.5, np.zeros((1, 4)), np.zeros((1, k, 3)), np.zeros(1, dtype=np.bool_))
        return fn

    return compile_kernel(build)


def _newton_many(dirs, patterns, y0, f0, B, psi, fz, shift, mu, target, max_iter, tol, accept, margin, repairs,
                 step_cap, y_out, v_out, ok_out, stall_from=0):
    """Newton on the optimality conditions of each query's own active sets (``patterns``
    (n, A, k): ``A`` alternatives tried in turn, per contact 0 lift, 1 slide, 2 stick, a row with
    a negative entry skipped; see :mod:`poise._newton`), verified, and repaired up to ``repairs``
    times where it fails.

    ``dirs`` (n, 2); seeds ``y0`` (n, A, 4), ``f0`` (n, A, k, 3) local forces per alternative; ``B`` (k, 4, 3) the balance
    columns, ``psi`` (k, 2, 3) the CoM map, ``fz`` (k, 3) the vertical-force row, per contact;
    ``shift`` (2,) the objective's origin; ``margin`` the verification margin; ``step_cap`` the
    largest step (max norm) taken. Writes ``y_out``
    (n, 4), ``v_out`` (n, k, 3) local forces and ``ok_out`` (n,): Newton stops at a residual of
    ``tol``; the iterate is kept if its residual is at most ``accept``, every sliding contact has ``nu > margin`` and ``|g_t| > margin``, every sticking
    force a friction reserve above ``margin``, every lifted contact's dual ``g_n / mu - |g_t|``
    above ``margin`` (:meth:`poise._newton.NewtonSolver._verify`, the same test in numpy).

    With ``stall_from > 0`` an attempt also stops, unconverged, at an iteration ``it >= stall_from``
    whose residual is above :data:`STALL_RATIO` times the one :data:`STALL_WINDOW` iterations
    before (off by default: the existing route's iteration is unchanged).

    A failed query's next active set is the primal-dual rule of
    :meth:`poise._newton.NewtonSolver.repair` applied to its last iterate, tried from the same seed.
    """
    n = dirs.shape[0]
    n_alt = patterns.shape[1]
    k = patterns.shape[2]
    dmax = 4 + 3 * k
    res = np.empty(dmax)
    jac = np.empty((dmax, dmax))
    c = np.empty((k, 3))
    g = np.empty((k, 3))
    y = np.empty(4)
    nu = np.empty(k)
    fs = np.empty((k, 3))
    pattern = np.empty(k, dtype=np.int64)
    slides = np.empty(k, dtype=np.int64)
    sticks = np.empty(k, dtype=np.int64)
    errs = np.empty(max_iter + 1)
    # (per alternative of the current query: whether its first attempt converged)
    conv_first = np.zeros(max(n_alt, 1), dtype=np.bool_)
    for q in range(n):
        ok_out[q] = False
        dx = dirs[q, 0]
        dy = dirs[q, 1]
        ds = dx * shift[0] + dy * shift[1]
        for i in range(k):
            for j in range(3):
                c[i, j] = dx * psi[i, 0, j] + dy * psi[i, 1, j] - ds * fz[i, j]
        for alt in range(n_alt):
            conv_first[alt] = False
        for alt in range(n_alt):
            if ok_out[q]:
                break
            valid = True
            for i in range(k):
                pattern[i] = patterns[q, alt, i]
                if pattern[i] < 0 or pattern[i] > 2:
                    valid = False
            if not valid:
                continue
            if stall_from > 0 and CONVERGED_ONCE:
                # (the coarse path: an active set whose first attempt from an earlier seed of this
                # query converged, and was not verified, is not tried again; see CONVERGED_ONCE)
                again = False
                for prev in range(alt):
                    if conv_first[prev]:
                        same = True
                        for i in range(k):
                            if patterns[q, prev, i] != pattern[i]:
                                same = False
                        if same:
                            again = True
                if again:
                    continue
            for attempt in range(repairs + 1):
                s_n = 0
                t_n = 0
                for i in range(k):
                    if pattern[i] == 1:
                        slides[s_n] = i
                        s_n += 1
                    elif pattern[i] == 2:
                        sticks[t_n] = i
                        t_n += 1
                dim = 4 + s_n + 3 * t_n
                if stall_from > 0 and OVERDETERMINED and s_n + 3 * t_n > 4:
                    # (the coarse path: more conditions on y than its four entries -- each slide
                    # one, each stick three -- leave the Jacobian singular and the system
                    # generically without a solution; see OVERDETERMINED)
                    break
                for r in range(4):
                    y[r] = y0[q, alt, r]
                for s in range(s_n):
                    nu[s] = max(f0[q, alt, slides[s], 2], 1e-6)
                for t in range(t_n):
                    for j in range(3):
                        fs[t, j] = f0[q, alt, sticks[t], j]
                err = math.inf
                for it in range(max_iter + 1):
                    for r in range(dim):
                        res[r] = 0.0
                        for col in range(dim):
                            jac[r, col] = 0.0
                    for r in range(4):
                        res[r] = -target[r]
                    for s in range(s_n):
                        i = slides[s]
                        g0 = -c[i, 0]
                        g1 = -c[i, 1]
                        g2 = -c[i, 2]
                        for r in range(4):
                            g0 += B[i, r, 0] * y[r]
                            g1 += B[i, r, 1] * y[r]
                            g2 += B[i, r, 2] * y[r]
                        rho = max(math.hypot(g0, g1), 1e-300)
                        h0 = g0 / rho
                        h1 = g1 / rho
                        w0 = -mu[i] * h0
                        w1 = -mu[i] * h1
                        # proj = I - h h^T; d w_t / d y = -mu proj B_t^T / rho
                        p00 = 1.0 - h0 * h0
                        p01 = -h0 * h1
                        p11 = 1.0 - h1 * h1
                        f = -mu[i] / rho * nu[s]
                        for r in range(4):
                            bw = B[i, r, 0] * w0 + B[i, r, 1] * w1 + B[i, r, 2]
                            res[r] += nu[s] * bw
                            jac[r, 4 + s] = bw
                            # row r of B_t (1x2) times proj (2x2) times B_t^T (2x4)
                            u0 = B[i, r, 0] * p00 + B[i, r, 1] * p01
                            u1 = B[i, r, 0] * p01 + B[i, r, 1] * p11
                            for col in range(4):
                                jac[r, col] += f * (u0 * B[i, col, 0] + u1 * B[i, col, 1])
                        res[4 + s] = g2 / mu[i] - rho
                        for col in range(4):
                            jac[4 + s, col] = B[i, col, 2] / mu[i] - (B[i, col, 0] * h0 + B[i, col, 1] * h1)
                    base = 4 + s_n
                    for t in range(t_n):
                        i = sticks[t]
                        for j in range(3):
                            gg = -c[i, j]
                            for r in range(4):
                                gg += B[i, r, j] * y[r]
                                res[r] += B[i, r, j] * fs[t, j]
                                jac[r, base + 3 * t + j] = B[i, r, j]
                                jac[base + 3 * t + j, r] = B[i, r, j]
                            res[base + 3 * t + j] = gg
                    err = 0.0
                    for r in range(dim):
                        e = abs(res[r])
                        if not (e <= err):  # NaN propagates as inf
                            err = e if e == e else math.inf
                    if err <= tol or it == max_iter:
                        break
                    errs[it] = err
                    if stall_from > 0 and it >= stall_from and it >= STALL_WINDOW \
                            and not (err <= STALL_RATIO * errs[it - STALL_WINDOW]):
                        break
                    # Gaussian elimination with partial pivoting: jac step = -res (in place)
                    for r in range(dim):
                        res[r] = -res[r]
                    singular = False
                    for col in range(dim):
                        piv = col
                        best = abs(jac[col, col])
                        for r in range(col + 1, dim):
                            v = abs(jac[r, col])
                            if v > best:
                                best = v
                                piv = r
                        if not (best > 0.0):
                            singular = True
                            break
                        if piv != col:
                            for j in range(col, dim):
                                tmp = jac[col, j]
                                jac[col, j] = jac[piv, j]
                                jac[piv, j] = tmp
                            tmp = res[col]
                            res[col] = res[piv]
                            res[piv] = tmp
                        inv = 1.0 / jac[col, col]
                        for r in range(col + 1, dim):
                            fct = jac[r, col] * inv
                            if fct != 0.0:
                                for j in range(col + 1, dim):
                                    jac[r, j] -= fct * jac[col, j]
                                res[r] -= fct * res[col]
                    if singular:
                        err = math.inf
                        break
                    for r in range(dim - 1, -1, -1):
                        acc = res[r]
                        for j in range(r + 1, dim):
                            acc -= jac[r, j] * res[j]
                        res[r] = acc / jac[r, r]
                    # a step longer than STEP_CAP (unit weight and size: the unknowns are of order
                    # one) is shortened to it: from a seed on the far side of a kink of the
                    # slide conditions, full steps run away instead of converging
                    big = 0.0
                    for r in range(dim):
                        if abs(res[r]) > big:
                            big = abs(res[r])
                    scale = 1.0 if big <= step_cap else step_cap / big
                    for r in range(4):
                        y[r] += scale * res[r]
                    for s in range(s_n):
                        nu[s] += scale * res[4 + s]
                    for t in range(t_n):
                        for j in range(3):
                            fs[t, j] += scale * res[base + 3 * t + j]
                if attempt == 0:
                    conv_first[alt] = err <= tol
                # the iterate: local forces and duals, then the verification
                ok = err <= accept
                for r in range(4):
                    if not (abs(y[r]) < math.inf):
                        ok = False
                for i in range(k):
                    for j in range(3):
                        acc = -c[i, j]
                        for r in range(4):
                            acc += B[i, r, j] * y[r]
                        g[i, j] = acc
                        v_out[q, i, j] = 0.0
                for s in range(s_n):
                    i = slides[s]
                    rho = math.hypot(g[i, 0], g[i, 1])
                    rr = max(rho, 1e-300)
                    v_out[q, i, 0] = -mu[i] * g[i, 0] / rr * nu[s]
                    v_out[q, i, 1] = -mu[i] * g[i, 1] / rr * nu[s]
                    v_out[q, i, 2] = nu[s]
                    if not (nu[s] > margin and rho > margin):
                        ok = False
                for t in range(t_n):
                    i = sticks[t]
                    for j in range(3):
                        v_out[q, i, j] = fs[t, j]
                    if not (mu[i] * fs[t, 2] - math.hypot(fs[t, 0], fs[t, 1]) > margin):
                        ok = False
                for i in range(k):
                    if pattern[i] == 0 and not (g[i, 2] / mu[i] - math.hypot(g[i, 0], g[i, 1]) > margin):
                        ok = False
                    for j in range(3):
                        if not (abs(v_out[q, i, j]) < math.inf):
                            ok = False
                for r in range(4):
                    y_out[q, r] = y[r]
                if ok:
                    ok_out[q] = True
                    break
                if attempt == repairs or not (err < math.inf):
                    break
                # the primal-dual active-set rule (NewtonSolver.repair)
                changed = False
                for i in range(k):
                    p = pattern[i]
                    gt = math.hypot(g[i, 0], g[i, 1])
                    fn = v_out[q, i, 2]
                    if p == 0:
                        if g[i, 2] / mu[i] - gt < 0.0:
                            pattern[i] = 1
                    elif p == 1:
                        if fn < 0.0:
                            pattern[i] = 0
                        elif gt <= margin:
                            pattern[i] = 2
                    else:
                        if fn < 0.0:
                            pattern[i] = 0
                        elif mu[i] * fn - math.hypot(v_out[q, i, 0], v_out[q, i, 1]) < 0.0:
                            pattern[i] = 1
                    if pattern[i] != p:
                        changed = True
                if not changed:
                    break
