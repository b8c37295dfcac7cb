"""The log-barrier support solver of the fast path's kernel (private; compiled by
:mod:`poise._coarse_kernel`, split from it, behaviour unchanged).

A support query's dual ``min target . y`` s.t. ``B_i^T y - c_i(d)`` in each dual cone
``{g : g_n >= mu |g_t|}`` (4 unknowns, the multipliers of eq. 4a, 4b; ``c_i`` from eq. 5), by a
path-following log-barrier method from a strictly dual-feasible point: a positive combination of
known answers' multipliers (:func:`_dual_start`) or a phase I (:func:`_phase1`). Every iterate is
strictly dual feasible, so its ``target . y`` bounds the support value; the primal forces of the
last Newton step balance the weight exactly and lie in their cones near the central path.
"""

from __future__ import annotations

import math

import numpy as np

#: The barrier method may stop at this many times its duality-gap target where its Newton
#: systems become too ill-conditioned to go on (see :func:`_barrier`).
GAP_FALLBACK_FACTOR = 1e4
#: The barrier's centring stops at a Newton decrement (squared) below this: ``lambda ~ 3e-4``, where
#: the next step would change the barrier by ``lambda^2 / 2``, far below what the primal recovery
#: and the Newton refinement need (the bound is valid at any strictly feasible point).
CENTRED = 1e-7
#: ... and on the way to the last weight.
CENTRED_ON_THE_WAY = 1e-2
#: The barrier's weight grows by this factor between centrings.
T_FACTOR = 30.0
#: Damped Newton steps far from the centre go to the barrier's exact minimum along the step
#: (:func:`_line_min`) instead of the self-concordant step ``1 / (1 + lambda)``.
EXACT_LINE_SEARCH = True
#: The first weight is the one at which the start is nearest the central path (:func:`_start_weight`)
#: instead of 1.
START_WEIGHT = True

_STATE = {"tried": False, "kernel": None}


def kernel():
    """The compiled :func:`_barrier` (compiled with the fast path's kernel,
    :func:`poise._coarse_kernel.kernel`), or ``None``. (Listed in :data:`poise._jit.KERNEL_MODULES`
    so that its source keys the compiled-kernels marker.)"""
    from . import _coarse_kernel

    return _bj if _coarse_kernel.kernel() is not None else None


# the compiled functions these call one another by (set by :func:`jit_all`)
_solve_nj = None
_dgj = None
_bvj = None
_fsj = None
_sysj = None
_recj = None
_bj = None
_p1j = None
_objj = None
_lsj = None
_t0j = None
_solve_2j = None
_frcj = None


def jit_all(numba, cache):
    """Compile (lazily: at the caller's first call) every function of this module, and return
    ``(barrier, dual_start, phase1, interior, scaled_start)``, the ones :func:`poise._coarse_kernel.coarse_refine`
    calls."""
    global _solve_nj, _dgj, _bvj, _fsj, _sysj, _recj, _bj, _p1j, _objj, _lsj, _t0j, _solve_2j, _frcj
    jit = numba.njit(cache=cache, nogil=True)
    _lsj = jit(_line_min)
    _t0j = jit(_start_weight)
    _objj = jit(_objective)
    _solve_nj = jit(_solve_n)
    _solve_2j = jit(_solve_2)
    _frcj = jit(_forces)
    _dgj = jit(_dual_g)
    _bvj = jit(_barrier_value)
    _fsj = jit(_feasible)
    _sysj = jit(_system)
    _recj = jit(_recover)
    _bj = jit(_barrier)
    _p1j = jit(_phase1)
    return _bj, jit(_dual_start), _p1j, jit(_interior), jit(_scaled_start)


def _solve_n(h, rhs, out, n):
    """``out = h^-1 rhs`` for the leading ``n x n`` system (Gaussian elimination with partial
    pivoting; ``h`` and ``rhs`` are overwritten). Returns False if it is singular."""
    for col in range(n):
        piv = col
        best = abs(h[col, col])
        for r in range(col + 1, n):
            if abs(h[r, col]) > best:
                best = abs(h[r, col])
                piv = r
        if not (best > 0.0):
            return False
        if piv != col:
            for j in range(n):
                tmp = h[col, j]
                h[col, j] = h[piv, j]
                h[piv, j] = tmp
            tmp = rhs[col]
            rhs[col] = rhs[piv]
            rhs[piv] = tmp
        for r in range(col + 1, n):
            fct = h[r, col] / h[col, col]
            for j in range(col, n):
                h[r, j] -= fct * h[col, j]
            rhs[r] -= fct * rhs[col]
    for r in range(n - 1, -1, -1):
        acc = rhs[r]
        for j in range(r + 1, n):
            acc -= h[r, j] * out[j]
        out[r] = acc / h[r, r]
    return True


def _solve_2(h, rhs, rhs2, out, out2, n):
    """:func:`_solve_n` for two right-hand sides at once: ``out = h^-1 rhs``, ``out2 = h^-1 rhs2``
    (the same elimination, so ``out`` is bit for bit :func:`_solve_n`'s). Returns False if ``h`` is
    singular."""
    for col in range(n):
        piv = col
        best = abs(h[col, col])
        for r in range(col + 1, n):
            if abs(h[r, col]) > best:
                best = abs(h[r, col])
                piv = r
        if not (best > 0.0):
            return False
        if piv != col:
            for j in range(n):
                tmp = h[col, j]
                h[col, j] = h[piv, j]
                h[piv, j] = tmp
            tmp = rhs[col]
            rhs[col] = rhs[piv]
            rhs[piv] = tmp
            tmp = rhs2[col]
            rhs2[col] = rhs2[piv]
            rhs2[piv] = tmp
        for r in range(col + 1, n):
            fct = h[r, col] / h[col, col]
            for j in range(col, n):
                h[r, j] -= fct * h[col, j]
            rhs[r] -= fct * rhs[col]
            rhs2[r] -= fct * rhs2[col]
    for r in range(n - 1, -1, -1):
        acc = rhs[r]
        acc2 = rhs2[r]
        for j in range(r + 1, n):
            acc -= h[r, j] * out[j]
            acc2 -= h[r, j] * out2[j]
        out[r] = acc / h[r, r]
        out2[r] = acc2 / h[r, r]
    return True


def _dual_g(i, y, c, B):
    """Contact ``i``'s dual vector ``g_i = B_i^T y - c_i(d)`` (the barrier's cone argument)."""
    g0 = -c[i, 0]
    g1 = -c[i, 1]
    g2 = -c[i, 2]
    for r in range(y.shape[0]):
        g0 += B[i, r, 0] * y[r]
        g1 += B[i, r, 1] * y[r]
        g2 += B[i, r, 2] * y[r]
    return g0, g1, g2


def _barrier_value(y, c, B, mu, target, t):
    """The dual barrier ``t target . y - sum_i log(g_n^2 - mu^2 |g_t|^2)``, ``g_i = B_i^T y - c_i``
    (``y`` (m,), ``B`` (k, m, 3)); ``inf`` outside the dual cones' interior."""
    m = y.shape[0]
    val = 0.0
    for r in range(m):
        val += t * target[r] * y[r]
    for i in range(c.shape[0]):
        g0, g1, g2 = _dgj(i, y, c, B)
        sc = g2 * g2 - mu[i] * mu[i] * (g0 * g0 + g1 * g1)
        if not (g2 > 0.0 and sc > 0.0):
            return math.inf
        val -= math.log(sc)
    return val


def _feasible(y, c, B, mu):
    """Whether ``y`` (m,) is finite and strictly inside every dual cone (``g_n > 0`` and
    ``g_n^2 - mu^2 |g_t|^2 > 0``, ``g_i = B_i^T y - c_i``): exactly where :func:`_barrier_value`
    is below ``inf`` (for a finite objective), without its logarithms."""
    for r in range(y.shape[0]):
        if not (abs(y[r]) < math.inf):
            return False
    for i in range(c.shape[0]):
        g0, g1, g2 = _dgj(i, y, c, B)
        sc = g2 * g2 - mu[i] * mu[i] * (g0 * g0 + g1 * g1)
        if not (g2 > 0.0 and sc > 0.0):
            return False
    return True


def _system(y, c, B, mu, target, t, grad, hess, u):
    """The barrier's gradient (m,) and Hessian (m, m) at ``y`` (see :func:`_barrier`): per contact
    ``-grad(s)/s`` and ``-hess(s)/s + grad(s) grad(s)^T / s^2``, mapped by ``B_i``; ``u`` (m,) is
    scratch. Per contact, with ``s = g_n^2 - mu^2 |g_t|^2`` and ``w = grad(s) / s``, the Hessian's
    term is ``B_i (2 diag(mu^2, mu^2, -1) / s + w w^T) B_i^T``: one division per contact, the
    rows of ``B_i`` scaled once. (The upper triangle is summed and mirrored: the Hessian is
    exactly symmetric.)"""
    m = y.shape[0]
    for r in range(m):
        grad[r] = t * target[r]
        for q in range(m):
            hess[r, q] = 0.0
    for i in range(c.shape[0]):
        m2 = mu[i] * mu[i]
        g0, g1, g2 = _dgj(i, y, c, B)
        sc = g2 * g2 - m2 * (g0 * g0 + g1 * g1)
        inv = 1.0 / sc
        d0 = -2.0 * m2 * g0 * inv
        d1 = -2.0 * m2 * g1 * inv
        d2 = 2.0 * g2 * inv
        a_t = 2.0 * m2 * inv
        a_n = -2.0 * inv
        for r in range(m):
            u[r] = B[i, r, 0] * d0 + B[i, r, 1] * d1 + B[i, r, 2] * d2
            grad[r] -= u[r]
        for r in range(m):
            p0 = a_t * B[i, r, 0]
            p1 = a_t * B[i, r, 1]
            p2 = a_n * B[i, r, 2]
            ur = u[r]
            for q in range(r, m):
                hess[r, q] += p0 * B[i, q, 0] + p1 * B[i, q, 1] + p2 * B[i, q, 2] + ur * u[q]
    for r in range(m):
        for q in range(r):
            hess[r, q] = hess[q, r]


def _line_min(y, step, c, B, mu, target, t, dec):
    """The barrier's minimizer ``alpha`` along ``y + alpha step`` (0 if none is found): per contact
    ``s_i(alpha) = g_n^2 - mu^2 |g_t|^2`` is the quadratic ``q0 + 2 q1 alpha + q2 alpha^2``, so the
    line's derivative ``t target . step - sum_i (2 q1 + 2 q2 alpha) / s_i(alpha)`` and its second
    derivative are exact (no differences of large barrier values); safeguarded Newton on the
    derivative in ``(0, alpha_max)``, ``alpha_max`` the first root of any ``s_i`` (the cones are
    convex: the line leaves a cone's interior there). ``dec`` is the Newton decrement squared (the
    derivative at 0 is ``-dec``). Only points where the derivative is still <= 0 are returned (the
    barrier falls all the way there: at least as far down as any shorter step, such as the damped
    one), the first whose derivative is within ``0.05 dec`` of 0, else the farthest such point."""
    k = c.shape[0]
    m = y.shape[0]
    q = np.empty((k, 3))
    slope = 0.0
    for r in range(m):
        slope += t * target[r] * step[r]
    a_max = math.inf
    for i in range(k):
        m2 = mu[i] * mu[i]
        g0, g1, g2 = _dgj(i, y, c, B)
        b0 = 0.0
        b1 = 0.0
        b2 = 0.0
        for r in range(m):
            b0 += B[i, r, 0] * step[r]
            b1 += B[i, r, 1] * step[r]
            b2 += B[i, r, 2] * step[r]
        q0 = g2 * g2 - m2 * (g0 * g0 + g1 * g1)
        q1 = g2 * b2 - m2 * (g0 * b0 + g1 * b1)
        q2 = b2 * b2 - m2 * (b0 * b0 + b1 * b1)
        q[i, 0] = q0
        q[i, 1] = q1
        q[i, 2] = q2
        # the first positive root of q0 + 2 q1 a + q2 a^2 (q0 > 0)
        if q2 == 0.0:
            if q1 < 0.0:
                a_max = min(a_max, -q0 / (2.0 * q1))
        else:
            disc = q1 * q1 - q0 * q2
            if disc >= 0.0:
                sq = math.sqrt(disc)
                # roots (-q1 -+ sq) / q2, the smaller positive one, in the stable form
                if q1 < 0.0:
                    r1 = q0 / (-q1 + sq)
                else:
                    r1 = -(q1 + sq) / q2 if q2 < 0.0 else math.inf
                if r1 > 0.0:
                    a_max = min(a_max, r1)
            # (no real root: q2 > 0, the quadratic stays positive)
    lo = 0.0
    hi = a_max
    a = 1.0 if 1.0 < 0.5 * a_max else 0.5 * a_max
    if not (a > 0.0 and a < math.inf):
        return 0.0
    best = 0.0
    for _it in range(12):
        d1 = slope
        d2 = 0.0
        for i in range(k):
            sv = q[i, 0] + a * (2.0 * q[i, 1] + a * q[i, 2])
            if not (sv > 0.0):
                d1 = math.inf
                break
            ds = 2.0 * (q[i, 1] + a * q[i, 2])
            inv = 1.0 / sv
            d1 -= ds * inv
            d2 += (ds * ds * inv - 2.0 * q[i, 2]) * inv
        if not (d1 < math.inf):
            hi = a
            a = 0.5 * (lo + hi)
            continue
        if d1 <= 0.0:
            lo = a
            best = a
            if -d1 <= 0.05 * dec:
                return a
        else:
            hi = a
        nxt = a - d1 / d2 if d2 > 0.0 else -1.0
        if not (nxt > lo and nxt < hi):
            nxt = 0.5 * (lo + hi) if hi < math.inf else 2.0 * a
        if hi == math.inf and nxt > 4.0 * a:
            # (no cone bounds the line: at most quadruple per try, so that an unbounded
            # descent, as phase I's, ends at a finite step)
            nxt = 4.0 * a
        a = nxt
    return best


def _start_weight(y, c, B, mu, target):
    """The weight ``t`` at which ``y`` is nearest the barrier's central path: the least Newton
    decrement ``(t a + b)^T H^-1 (t a + b)``, ``a = target``, ``b`` and ``H`` the cones' barrier
    gradient and Hessian at ``y`` (so ``t = -a^T H^-1 b / a^T H^-1 a``); 0 if ``H`` is singular."""
    m = y.shape[0]
    grad = np.empty(m)
    hess = np.empty((m, m))
    h2 = np.empty((m, m))
    sol = np.empty(m)
    rhs = np.empty(m)
    _sysj(y, c, B, mu, target, 0.0, grad, hess, sol)
    for r in range(m):
        rhs[r] = target[r]
        for j in range(m):
            h2[r, j] = hess[r, j]
    if not _solve_nj(h2, rhs, sol, m):
        return 0.0
    num = 0.0
    den = 0.0
    for r in range(m):
        num -= grad[r] * sol[r]
        den += target[r] * sol[r]
    if not (den > 0.0):
        return 0.0
    return num / den


def _recover(y, c, B, mu, target, t, f_out):
    """The primal forces (local, (k, 3)) of the barrier's Newton step at ``y`` and ``t`` (see
    :func:`_barrier`) into ``f_out``; False if the Newton system is singular."""
    k = c.shape[0]
    m = y.shape[0]
    grad = np.empty(m)
    hess = np.empty((m, m))
    step = np.empty(m)
    rhs = np.empty(m)
    _sysj(y, c, B, mu, target, t, grad, hess, step)
    for r in range(m):
        rhs[r] = -grad[r]
    if not _solve_nj(hess, rhs, step, m):
        return False
    return _frcj(y, c, B, mu, t, step, f_out)


def _forces(y, c, B, mu, t, step, f_out):
    """The primal forces (local, (k, 3)) of the barrier's Newton step ``step`` (m,) at ``y`` and
    ``t`` into ``f_out`` (see :func:`_barrier`); False if any is not finite."""
    k = c.shape[0]
    m = y.shape[0]
    for i in range(k):
        m2 = mu[i] * mu[i]
        g0 = -c[i, 0]
        g1 = -c[i, 1]
        g2 = -c[i, 2]
        b0 = 0.0
        b1 = 0.0
        b2 = 0.0
        for r in range(m):
            g0 += B[i, r, 0] * y[r]
            g1 += B[i, r, 1] * y[r]
            g2 += B[i, r, 2] * y[r]
            b0 += B[i, r, 0] * step[r]
            b1 += B[i, r, 1] * step[r]
            b2 += B[i, r, 2] * step[r]
        sc = g2 * g2 - m2 * (g0 * g0 + g1 * g1)
        d0 = -2.0 * m2 * g0
        d1 = -2.0 * m2 * g1
        d2 = 2.0 * g2
        dd = (d0 * b0 + d1 * b1 + d2 * b2) / (sc * sc)
        f_out[i, 0] = (d0 / sc - (2.0 * m2 * b0 / sc + d0 * dd)) / t
        f_out[i, 1] = (d1 / sc - (2.0 * m2 * b1 / sc + d1 * dd)) / t
        f_out[i, 2] = (d2 / sc - (-2.0 * b2 / sc + d2 * dd)) / t
        if not (abs(f_out[i, 0]) < math.inf and abs(f_out[i, 1]) < math.inf and abs(f_out[i, 2]) < math.inf):
            return False
    return True


def _barrier(y, c, B, mu, target, gap_tol, f_out, phase1):
    """``min target . y`` s.t. ``B_i^T y - c_i`` in ``C_i^*`` by a log-barrier path-following method
    from a strictly feasible ``y`` (m,), updated in place; ``B`` (k, m, 3).

    For a support query (``m = 4``; eq. 4a, 4b, 5) this is its dual: every iterate stays strictly
    feasible, so ``target . y`` bounds the support value from above. Stops at a duality gap
    ``2 k / t`` below ``gap_tol`` (or, where the Newton systems become too ill-conditioned to go
    on -- a contact sticking alone at a corner makes them so like ``t^2`` -- at the last centred
    point if its gap is below ``GAP_FALLBACK_FACTOR * gap_tol``), with the primal forces of the
    Newton step there (local, into ``f_out`` (k, 3)): ``f_i = (grad s_i / s_i - H_i B_i^T dy) / t``
    (``s_i = g_n^2 - mu^2 |g_t|^2``, ``H_i`` the Hessian of ``-log s_i``), which balance the weight
    exactly (up to rounding: the Newton equations are the balance rows) and lie in their cones
    near the central path. With ``phase1`` (``m = 5``, the last variable a shift ``s`` of every
    dual's normal part, ``target = -e_5``) it stops as soon as ``s > 0``: the first four entries
    are then strictly feasible for the query. Returns False if it stalls."""
    k = c.shape[0]
    m = y.shape[0]
    grad = np.empty(m)
    hess = np.empty((m, m))
    step = np.empty(m)
    trial = np.empty(m)
    u = np.empty(m)
    # H^-1 target at the last Newton system (the predictor's direction), solved with the step
    tstep = np.empty(m)
    rhs2 = np.empty(m)
    y_good = y.copy()
    t_good = 0.0
    t = 1.0
    if not _fsj(y, c, B, mu):
        return False
    if START_WEIGHT and not phase1:
        # the weight at which the start is nearest the central path (least Newton decrement)
        t = max(1.0, min(_t0j(y, c, B, mu, target), 2.0 * k / gap_tol))
    for _outer in range(40):
        failed = False
        # (whether step and tstep are those of the Newton system at the current y and t)
        fresh = False
        for _it in range(60):
            _sysj(y, c, B, mu, target, t, grad, hess, u)
            for r in range(m):
                trial[r] = -grad[r]
                rhs2[r] = target[r]
            if not _solve_2j(hess, trial, rhs2, step, tstep, m):
                failed = True
                break
            dec = 0.0
            for r in range(m):
                dec -= grad[r] * step[r]
            if not (dec >= 0.0):
                failed = True
                break
            # (loose centring on the way, tight at the last weight: only its point is used)
            if dec < (CENTRED if 2.0 * k / t <= gap_tol else CENTRED_ON_THE_WAY):
                fresh = True
                break
            # damped Newton (the barrier is self-concordant: a step of 1 / (1 + lambda) stays
            # strictly feasible), full steps once lambda < 1/4; no comparisons of barrier values,
            # whose rounding (t target . y is large) hides the decrease near the end
            lam = math.sqrt(dec)
            alpha = 1.0 if lam < 0.25 else 1.0 / (1.0 + lam)
            if EXACT_LINE_SEARCH and lam >= 0.25:
                # (far from the centre: the barrier's minimum along the step, a convex scalar
                # problem solved exactly per cone, instead of the short damped step)
                a_ls = _lsj(y, step, c, B, mu, target, t, dec)
                if a_ls > alpha:
                    alpha = a_ls
            moved = False
            for _ls in range(30):
                for r in range(m):
                    trial[r] = y[r] + alpha * step[r]
                if _fsj(trial, c, B, mu):
                    moved = True
                    break
                alpha *= 0.5
            if not moved:
                failed = True
                break
            for r in range(m):
                y[r] = trial[r]
            if phase1 and y[m - 1] > 0.0:
                return True
        if failed:
            if phase1 or t_good == 0.0 or 2.0 * k / t_good > GAP_FALLBACK_FACTOR * gap_tol:
                return False
            for r in range(m):
                y[r] = y_good[r]
            return _recj(y, c, B, mu, target, t_good, f_out)
        for r in range(m):
            y_good[r] = y[r]
        t_good = t
        if 2.0 * k / t <= gap_tol:
            if phase1:
                return False  # the best shift is not positive: no strictly feasible dual
            if fresh:  # (the last Newton step, at this y and t)
                return _frcj(y, c, B, mu, t, step, f_out)
            return _recj(y, c, B, mu, target, t, f_out)
        # predictor: the central path is about y* + a / t, so step along its tangent in 1 / t,
        # dy = (1 / t' - 1 / t) t^2 H^-1 target (cut back to stay strictly feasible)
        ok_t = fresh
        if not fresh:
            _sysj(y, c, B, mu, target, t, grad, hess, u)
            for r in range(m):
                trial[r] = -grad[r]
                rhs2[r] = target[r]
            ok_t = _solve_2j(hess, trial, rhs2, step, tstep, m)
        if ok_t:
            for r in range(m):
                step[r] = tstep[r]
            scale = -(1.0 - 1.0 / T_FACTOR) * t
            for _ls in range(30):
                for r in range(m):
                    trial[r] = y[r] + scale * step[r]
                if _fsj(trial, c, B, mu):
                    for r in range(m):
                        y[r] = trial[r]
                    break
                scale *= 0.5
        t *= T_FACTOR
    return False


def _phase1(c, B, mu, y_out):
    """A strictly dual-feasible ``y`` (4,) for the objective rows ``c`` (k, 3) into ``y_out``, by
    :func:`_barrier`'s phase I from ``y = 0`` with every dual's normal part raised by ``-s``
    (feasible for ``s`` low enough). False if there is none (the support is unbounded, or the
    dual has no interior)."""
    k = c.shape[0]
    B5 = np.zeros((k, 5, 3))
    for i in range(k):
        for r in range(4):
            for j in range(3):
                B5[i, r, j] = B[i, r, j]
        B5[i, 4, 2] = -1.0
    lo = math.inf
    for i in range(k):
        v = -c[i, 2] - mu[i] * math.hypot(c[i, 0], c[i, 1])
        if v < lo:
            lo = v
    y5 = np.zeros(5)
    y5[4] = lo - 1.0
    tgt = np.zeros(5)
    tgt[4] = -1.0
    if not _bj(y5, c, B5, mu, tgt, 1e-9, np.empty((k, 3)), True):
        return False
    for r in range(4):
        y_out[r] = y5[r]
    return True


def _objective(t, psi, fz, shift, c_out):
    """The support program's objective for direction ``t`` [rad], per contact, into ``c_out``
    (k, 3): ``c_i(d) = d_x psi_i,x + d_y psi_i,y - (d . shift) fz_i`` (eq. 5 for the CoM, measured
    from the oracle's ``shift``; ``fz`` the vertical force rows, which sum to the unit weight)."""
    dx = math.cos(t)
    dy = math.sin(t)
    ds = dx * shift[0] + dy * shift[1]
    for i in range(c_out.shape[0]):
        for j in range(3):
            c_out[i, j] = dx * psi[i, 0, j] + dy * psi[i, 1, j] - ds * fz[i, j]


def _dual_start(t, a, b, n, th, ys, B, psi, fz, shift, mu, c_out, y_out):
    """A strictly dual-feasible ``y`` (4,) for direction ``t`` [rad] into ``y_out``, and the
    objective's per-contact rows ``c_i`` into ``c_out`` (k, 3); False if none is found.

    ``c_i`` is linear in the direction, and every known answer's multipliers are dual feasible for
    its own direction, so ``y = alpha y_a + beta y_b + eps sum_c y_c`` is dual feasible for
    ``d = alpha d_a + beta d_b + eps sum_c d_c`` with every weight positive; and strictly so where
    each contact is strictly inside its dual cone in one of the answers (a closed-form answer's
    edge torque leaves only the edge's two contacts on the boundary)."""
    dx = math.cos(t)
    dy = math.sin(t)
    _objj(t, psi, fz, shift, c_out)
    if n < 2 or a < 0 or b < 0:
        return False
    ca = math.cos(th[a])
    sa = math.sin(th[a])
    cb = math.cos(th[b])
    sb = math.sin(th[b])
    det = ca * sb - sa * cb
    if not (det > 1e-9):
        return False
    sx = 0.0
    sy = 0.0
    ysum = np.zeros(4)
    for c in range(n):
        if c == a or c == b:
            continue
        fin = True
        for r in range(4):
            if not (abs(ys[c, r]) < math.inf):
                fin = False
        if not fin:
            continue
        sx += math.cos(th[c])
        sy += math.sin(th[c])
        for r in range(4):
            ysum[r] += ys[c, r]
    eps = 1.0 / max(n, 1)
    for _h in range(40):
        rx = dx - eps * sx
        ry = dy - eps * sy
        al = (rx * sb - ry * cb) / det
        be = (ca * ry - sa * rx) / det
        if al > 0.0 and be > 0.0:
            for r in range(4):
                y_out[r] = al * ys[a, r] + be * ys[b, r] + eps * ysum[r]
            if _fsj(y_out, c_out, B, mu):
                return True
        eps *= 0.5
    return False


def _interior(t, B, psi, fz, shift, mu, target, c_out, y_tmp, v0_out, v0_flag):
    """A strictly feasible force set (local, (k, 3)) that balances the weight, into ``v0_out``: the
    primal of the barrier's first centred point for direction ``t`` [rad] (weight 1: far inside
    every cone), from phase I; ``v0_flag[0]`` set to 1 if found."""
    k = mu.shape[0]
    _objj(t, psi, fz, shift, c_out)
    if not _p1j(c_out, B, mu, y_tmp):
        return
    if not _bj(y_tmp, c_out, B, mu, target, 2.0 * k, v0_out, False):
        return
    for i in range(k):
        if not (mu[i] * v0_out[i, 2] - math.hypot(v0_out[i, 0], v0_out[i, 1]) > 0.0):
            return
    v0_flag[0] = 1


#: :func:`_scaled_start` takes this many times the least scale that makes the shared point
#: strictly feasible for the direction.
SCALE_MARGIN = 2.0


def _scaled_start(c, B, mu, y0, y0_state, y_base, has_base, y_out):
    """A strictly dual-feasible ``y`` (4,) for the objective rows ``c`` (k, 3) into ``y_out``, from
    ONE point per stance, ``y0`` (4,), strictly inside every dual cone for the zero objective
    (``B_i^T y0`` in the interior of ``C_i^*``), found by :func:`_phase1` at the first call
    (``y0_state[0]``: 0 not tried yet, 1 found, -1 none) and shared by every direction:
    ``y_base + lambda y0`` where ``has_base`` (``y_base`` (4,): the last barrier answer, whose
    direction's central path is near; least ``lambda`` from 1/1024 by doubling), else (or if no
    ``lambda`` is found) ``lambda y0`` (least ``lambda`` from 1); :data:`SCALE_MARGIN` times the
    least ``lambda`` is taken.

    ``B_i^T (y_base + lambda y0) - c_i`` is in the open cone for every ``lambda`` large enough
    (the cone's interior is open and ``B_i^T y0`` in it). False if there is no such ``y0`` or no
    scale is found (the caller then runs its own phase I for the direction)."""
    k = c.shape[0]
    if y0_state[0] == 0:
        zero = np.zeros((k, 3))
        y0_state[0] = 1 if _p1j(zero, B, mu, y0) else -1
    if y0_state[0] < 0:
        return False
    for base in range(1 if has_base else 0, -1, -1):
        lam = 1.0 / 1024.0 if base else 1.0
        for _d in range(90):
            for r in range(4):
                y_out[r] = lam * y0[r] + (y_base[r] if base else 0.0)
            if _fsj(y_out, c, B, mu):
                for r in range(4):
                    y_out[r] = SCALE_MARGIN * lam * y0[r] + (y_base[r] if base else 0.0)
                if _fsj(y_out, c, B, mu):
                    return True
                break
            lam *= 2.0
    return False
