"""Compiled kernel of the coarse fast path of the iterative projection (optional: needs numba,
``pip install "poise[fast]"``; see :mod:`poise._coarse`).

One call runs the whole Bretl-Lall refinement of a stance from its closed-form start
(:mod:`poise._start`): the open directions of the start and every refinement round are answered
by the batched Newton support solver (:func:`poise._newton_kernel._newton_many`, the same compiled
iteration and verification), the gap of each edge between consecutive answers is the triangle
between the inner edge and the two supporting lines (:func:`poise._support._edge_gaps`), and new
directions go where the gap is largest (Bretl's normal on junction edges, evenly spaced directions
on smooth pieces, as :func:`poise.projection._iterate`). A query no seed solves is walked to from
its nearer answer in a few steps, each seeded by the last; if that fails too, or anything else is
out of the kernel's reach (no area, too many queries or rounds), it returns a status and the caller
takes the existing route. The kernel's bounds are Newton's dual values, not yet certified: the
caller certifies every answer with the oracle's own post-processing (:meth:`_ExactOracle._post`)
and confirms the gap with the exact polygons.

``POISE_NUMBA=0`` (see :mod:`poise._jit`) keeps the existing route.
"""

from __future__ import annotations

import math

import numpy as np

from . import _newton_kernel
from ._jit import compile_kernel, load_once

_STATE = {"tried": False, "kernel": None}

#: Status codes of :func:`coarse_refine`.
OK, NEED_SOLVES, TOO_MANY, NO_AREA, TOO_MANY_ROUNDS = 0, 1, 2, 3, 4
#: Steps of the walk to a query that no seed solves (see :func:`_walk`).
WALK_STEPS = 4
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
#: Alternatives per query (near end, far end, and both patterns from the blended answers).
N_ALT = 4

# the compiled helpers the kernel calls (set by _compile before the kernel is compiled)
_nm = None
_st = None
_xyj = None
_bj = None
_solve_nj = None
_p1j = None
_sysj = None
_recj = None
_intj = None
_bvj = None
_dsj = None


def kernel():
    """The compiled :func:`coarse_refine`, or ``None`` (no numba, ``POISE_NUMBA=0``, or it failed)."""
    return load_once(_STATE, _compile)


def _compile():
    def build(numba, cache):
        global _nm, _st, _xyj, _bj, _solve_nj, _bvj, _dsj, _p1j, _sysj, _recj, _intj
        # (the Newton kernel's own compiled dispatcher: one compile of it, shared)
        _nm = _newton_kernel.kernel()
        if _nm is None:
            raise RuntimeError("the Newton kernel did not compile")
        _solve_nj = numba.njit(cache=cache, nogil=True)(_solve_n)
        _bvj = numba.njit(cache=cache, nogil=True)(_barrier_value)
        _bj = numba.njit(cache=cache, nogil=True)(_barrier)
        _dsj = numba.njit(cache=cache, nogil=True)(_dual_start)
        _p1j = numba.njit(cache=cache, nogil=True)(_phase1)
        _sysj = numba.njit(cache=cache, nogil=True)(_system)
        _recj = numba.njit(cache=cache, nogil=True)(_recover)
        _intj = numba.njit(cache=cache, nogil=True)(_interior)
        _st = numba.njit(cache=cache, nogil=True)(_states)
        _xyj = numba.njit(cache=cache, nogil=True)(_xy_of)
        fn = numba.njit(cache=cache, nogil=True)(coarse_refine)
        _warm(fn)
        return fn

    return compile_kernel(build)


def _warm(fn):
    """Compile the one signature on a flat unit tripod's arrays (any answer will do)."""
    k = 3
    bal = np.zeros((k, 4, 3))
    bal[:, 2, 2] = 1.0
    cap = 8
    th = np.zeros(cap)
    fn(th, np.zeros((cap, 2)), np.zeros(cap), np.zeros((cap, 4)), np.zeros((cap, k, 3)),
       np.zeros((cap, k), dtype=np.int64), np.zeros(cap, dtype=np.int64), 1, np.array([1.0]), bal, np.zeros((k, 2, 3)),
       np.zeros((k, 3)), np.zeros(2), np.full(k, 0.5), np.array([0.0, 0.0, 1.0, 0.0]), 1e-2, 0.5, 2,
       np.array([1e-4, 1e-3, 1e-9, 1e-12, 0.1, 1e-13, 2e-7, 0.5, 1e-7, 1e-10]), np.array([40, 3, 30], dtype=np.int64), np.zeros(cap), np.zeros((k, 3)),
       np.zeros(1, dtype=np.int64))


def _states(loc, mu, lift_tol, slide_tol, out):
    """:func:`poise._conic.contact_states` of one answer's local forces (k, 3) into ``out`` (k,)."""
    for i in range(loc.shape[0]):
        a = loc[i, 0]
        b = loc[i, 1]
        c = loc[i, 2]
        mag = math.sqrt(a * a + b * b + c * c)
        tan = math.hypot(a, b)
        reserve = 1.0 - tan / max(mu[i] * c, 1e-300)
        st = 2
        if reserve <= slide_tol:
            st = 1
        if mag <= lift_tol:
            st = 0
        if not (abs(a) < math.inf and abs(b) < math.inf and abs(c) < math.inf):
            st = -1
        out[i] = st


def _xy_of(loc, psi, out):
    """The CoM (eq. 5) of local forces (k, 3): ``out`` (2,)."""
    for r in range(2):
        acc = 0.0
        for i in range(loc.shape[0]):
            for j in range(3):
                acc += psi[i, r, j] * loc[i, j]
        out[r] = acc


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


def _barrier_value(y, c, B, mu, target, t):
    """The dual barrier ``t target . y - sum_i log(g_n^2 - mu^2 |g_t|^2)``, ``g_i = B_i^T y - c_i``
    (``y`` (m,), ``B`` (k, m, 3)); ``inf`` outside the dual cones' interior."""
    m = y.shape[0]
    val = 0.0
    for r in range(m):
        val += t * target[r] * y[r]
    for i in range(c.shape[0]):
        g0 = -c[i, 0]
        g1 = -c[i, 1]
        g2 = -c[i, 2]
        for r in range(m):
            g0 += B[i, r, 0] * y[r]
            g1 += B[i, r, 1] * y[r]
            g2 += B[i, r, 2] * y[r]
        sc = g2 * g2 - mu[i] * mu[i] * (g0 * g0 + g1 * g1)
        if not (g2 > 0.0 and sc > 0.0):
            return math.inf
        val -= math.log(sc)
    return val


def _system(y, c, B, mu, target, t, grad, hess):
    """The barrier's gradient (m,) and Hessian (m, m) at ``y`` (see :func:`_barrier`): per contact
    ``-grad(s)/s`` and ``-hess(s)/s + grad(s) grad(s)^T / s^2``, mapped by ``B_i``."""
    m = y.shape[0]
    u = np.empty(m)
    for r in range(m):
        grad[r] = t * target[r]
        for q in range(m):
            hess[r, q] = 0.0
    for i in range(c.shape[0]):
        m2 = mu[i] * mu[i]
        g0 = -c[i, 0]
        g1 = -c[i, 1]
        g2 = -c[i, 2]
        for r in range(m):
            g0 += B[i, r, 0] * y[r]
            g1 += B[i, r, 1] * y[r]
            g2 += B[i, r, 2] * y[r]
        sc = g2 * g2 - m2 * (g0 * g0 + g1 * g1)
        d0 = -2.0 * m2 * g0
        d1 = -2.0 * m2 * g1
        d2 = 2.0 * g2
        for r in range(m):
            u[r] = (B[i, r, 0] * d0 + B[i, r, 1] * d1 + B[i, r, 2] * d2) / sc
            grad[r] -= u[r]
        for r in range(m):
            for q in range(m):
                hess[r, q] += (2.0 * m2 * (B[i, r, 0] * B[i, q, 0] + B[i, r, 1] * B[i, q, 1])
                               - 2.0 * B[i, r, 2] * B[i, q, 2]) / sc + u[r] * u[q]


def _recover(y, c, B, mu, target, t, f_out):
    """The primal forces (local, (k, 3)) of the barrier's Newton step at ``y`` and ``t`` (see
    :func:`_barrier`) into ``f_out``; False if the Newton system is singular."""
    k = c.shape[0]
    m = y.shape[0]
    grad = np.empty(m)
    hess = np.empty((m, m))
    step = np.empty(m)
    rhs = np.empty(m)
    _sysj(y, c, B, mu, target, t, grad, hess)
    for r in range(m):
        rhs[r] = -grad[r]
    if not _solve_nj(hess, rhs, step, m):
        return False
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
    y_good = y.copy()
    t_good = 0.0
    t = 1.0
    if not (_bvj(y, c, B, mu, target, t) < math.inf):
        return False
    for _outer in range(40):
        failed = False
        for _it in range(60):
            _sysj(y, c, B, mu, target, t, grad, hess)
            for r in range(m):
                trial[r] = -grad[r]
            if not _solve_nj(hess, trial, step, m):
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
                break
            # damped Newton (the barrier is self-concordant: a step of 1 / (1 + lambda) stays
            # strictly feasible), full steps once lambda < 1/4; no comparisons of barrier values,
            # whose rounding (t target . y is large) hides the decrease near the end
            lam = math.sqrt(dec)
            alpha = 1.0 if lam < 0.25 else 1.0 / (1.0 + lam)
            moved = False
            for _ls in range(30):
                for r in range(m):
                    trial[r] = y[r] + alpha * step[r]
                if _bvj(trial, c, B, mu, target, 0.0) < math.inf:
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
            return _recj(y, c, B, mu, target, t, f_out)
        # predictor: the central path is about y* + a / t, so step along its tangent in 1 / t,
        # dy = (1 / t' - 1 / t) t^2 H^-1 target (cut back to stay strictly feasible)
        _sysj(y, c, B, mu, target, t, grad, hess)
        for r in range(m):
            trial[r] = target[r]
        if _solve_nj(hess, trial, step, m):
            scale = -(1.0 - 1.0 / T_FACTOR) * t
            for _ls in range(30):
                for r in range(m):
                    trial[r] = y[r] + scale * step[r]
                if _bvj(trial, c, B, mu, target, 0.0) < math.inf:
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


def _dual_start(t, a, b, n, th, ys, B, psi, fz, shift, mu, c_out, y_out):
    """A strictly dual-feasible ``y`` (4,) for direction ``t`` [rad] into ``y_out``, and the
    objective's per-contact rows ``c_i`` into ``c_out`` (k, 3); False if none is found.

    ``c_i`` is linear in the direction, and every known answer's multipliers are dual feasible for
    its own direction, so ``y = alpha y_a + beta y_b + eps sum_c y_c`` is dual feasible for
    ``d = alpha d_a + beta d_b + eps sum_c d_c`` with every weight positive; and strictly so where
    each contact is strictly inside its dual cone in one of the answers (a closed-form answer's
    edge torque leaves only the edge's two contacts on the boundary)."""
    k = mu.shape[0]
    dx = math.cos(t)
    dy = math.sin(t)
    ds = dx * shift[0] + dy * shift[1]
    for i in range(k):
        for j in range(3):
            c_out[i, j] = dx * psi[i, 0, j] + dy * psi[i, 1, j] - ds * fz[i, j]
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
            if _bvj(y_out, c_out, B, mu, np.zeros(4), 0.0) < math.inf:
                return True
        eps *= 0.5
    return False


def _interior(t, B, psi, fz, shift, mu, target, c_out, y_tmp, v0_out, v0_flag):
    """A strictly feasible force set (local, (k, 3)) that balances the weight, into ``v0_out``: the
    primal of the barrier's first centred point for direction ``t`` [rad] (weight 1: far inside
    every cone), from phase I; ``v0_flag[0]`` set to 1 if found."""
    k = mu.shape[0]
    dx = math.cos(t)
    dy = math.sin(t)
    ds = dx * shift[0] + dy * shift[1]
    for i in range(k):
        for j in range(3):
            c_out[i, j] = dx * psi[i, 0, j] + dy * psi[i, 1, j] - ds * fz[i, j]
    if not _p1j(c_out, B, mu, y_tmp):
        return
    if not _bj(y_tmp, c_out, B, mu, target, 2.0 * k, v0_out, False):
        return
    for i in range(k):
        if not (mu[i] * v0_out[i, 2] - math.hypot(v0_out[i, 0], v0_out[i, 1]) > 0.0):
            return
    v0_flag[0] = 1


def coarse_refine(th, xy, up, ys, loc, pat, src, n0, new_th, B, psi, fz, shift, mu, target, tol, aim, max_q,
                  fpar, ipar, fail_out, v0_out, v0_flag):
    """Refine from ``n0`` start answers until the cheap relative gap is at most ``aim * tol``.

    Parameters (normalized coordinates, unit weight; the arrays ``th`` .. ``src`` have a capacity
    ``N`` of at least ``n0 + max_q`` rows and are filled in place)
    ----------
    th : (N,) direction angles [rad] in [0, 2 pi); the first ``n0`` sorted (the start answers).
    xy : (N, 2) support points; up : (N,) their lines' bounds (raised over every answer).
    ys : (N, 4) multipliers (objective shifted by ``shift``); loc : (N, k, 3) local forces.
    pat : (N, k) contact states; src : (N,) 0 for a start answer, 1 for a kernel answer.
    new_th : (m,) the first round's directions (the start's open ones) [rad].
    B, psi, fz : the Newton solver's per-contact blocks (k, 4, 3), (k, 2, 3), (k, 3).
    shift : (2,) the objective's origin; mu : (k,); target : (4,) the balance right-hand side.
    tol, aim : stop at a cheap gap of ``aim * tol``; max_q : the most queries allowed.
    fpar : (lift_tol, slide_tol, newton margin, accept, step_cap, residual tol, min query angle,
        smooth share, the barrier's duality gap before Newton refines its answer, and where Newton
        fails)
    v0_out, v0_flag : (k, 3), (1,) int: where ``v0_flag[0]`` is 0 and a barrier runs, the primal
        forces of its first centred point (weight 1: far inside every cone, balancing the weight)
        are written to ``v0_out`` and the flag set to 1 (the caller's interior point for polishing).; ipar : (Newton iterations, repairs, rounds).

    Returns
    -------
    (n, status, n_queries, gap, n_fail)
        Answers kept (sorted by ``th``), a status code (:data:`OK` ...), the queries asked, the
        last cheap relative gap, and with :data:`NEED_SOLVES` the number of directions written to
        ``fail_out`` that Newton could not answer (the caller answers them by the interior-point
        solver, adds them to the arrays and calls again).
    """
    k = mu.shape[0]
    lift_tol = fpar[0]
    slide_tol = fpar[1]
    margin = fpar[2]
    accept = fpar[3]
    step_cap = fpar[4]
    res_tol = fpar[5]
    min_angle = fpar[6]
    smooth_share = fpar[7]
    max_iter = ipar[0]
    repairs = ipar[1]
    max_rounds = ipar[2]
    cap = th.shape[0]
    two_pi = 2.0 * math.pi
    n = n0
    n_q = 0
    gap = math.inf
    # the current round's queries: angle and the edge (its lower answer) it lies in
    q_th = np.empty(cap)
    q_edge = np.empty(cap, dtype=np.int64)
    n_new = 0
    for j in range(new_th.shape[0]):
        q_th[n_new] = new_th[j] % two_pi
        q_edge[n_new] = -1
        n_new += 1
    # per-round work arrays
    g = np.empty(cap)
    dth = np.empty(cap)
    one_dir = np.empty((1, 2))
    one_pat = np.empty((1, 2, k), dtype=np.int64)
    one_y = np.empty((1, 2, 4))
    one_f = np.empty((1, 2, k, 3))
    one_yo = np.empty((1, 4))
    one_vo = np.empty((1, k, 3))
    one_ok = np.empty(1, dtype=np.bool_)
    pat_tmp = np.empty(k, dtype=np.int64)
    xy_tmp = np.empty(2)
    n_fail = 0
    seed_gap = fpar[8]
    gap_tol = fpar[9]
    cq = np.empty((k, 3))
    yb = np.empty(4)
    y_v0 = np.empty(4)
    fb = np.empty((k, 3))
    # (answers added by the caller since the last call: sorted here)
    order = np.argsort(th[:n], kind="mergesort")
    th[:n] = th[:n][order].copy()
    xy[:n] = xy[:n][order].copy()
    up[:n] = up[:n][order].copy()
    ys[:n] = ys[:n][order].copy()
    loc[:n] = loc[:n][order].copy()
    pat[:n] = pat[:n][order].copy()
    src[:n] = src[:n][order].copy()
    for rnd in range(max_rounds + 1):
        if n_new:
            if n_q + n_new > max_q or n + n_new > cap:
                return n, TOO_MANY, n_q, gap, 0
            # each query's edge (a, b) and its place w in it
            dirs = np.empty((n_new, 2))
            pats = np.full((n_new, N_ALT, k), -1, dtype=np.int64)
            y0 = np.zeros((n_new, N_ALT, 4))
            f0 = np.zeros((n_new, N_ALT, k, 3))
            ea = np.empty(n_new, dtype=np.int64)
            eb = np.empty(n_new, dtype=np.int64)
            ww = np.empty(n_new)
            for q in range(n_new):
                t = q_th[q]
                dirs[q, 0] = math.cos(t)
                dirs[q, 1] = math.sin(t)
                a = q_edge[q]
                if n == 0:  # (no answers yet: every query to the barrier, from phase I)
                    ea[q] = -1
                    eb[q] = -1
                    ww[q] = 0.5
                    continue
                if a < 0:  # the last answer at or below t (cyclically)
                    a = n - 1
                    for i in range(n):
                        if th[i] <= t:
                            a = i
                b = (a + 1) % n
                span = (th[b] - th[a]) % two_pi
                if n == 1:
                    span = two_pi
                w = 0.5
                if span > 0:
                    w = ((t - th[a]) % two_pi) / span
                ea[q] = a
                eb[q] = b
                ww[q] = w
                if q_edge[q] < 0:
                    # the start's open directions: the nearest answers are far (the closed-form
                    # ones carry one or two contacts), where Newton's seeds miss; the barrier answers
                    continue
                same = True
                for i in range(k):
                    if pat[a, i] != pat[b, i] or pat[a, i] < 0:
                        same = False
                near = a if w <= 0.5 else b
                far = b if w <= 0.5 else a
                if same:
                    for i in range(k):
                        pats[q, 0, i] = pat[a, i]
                        for j in range(3):
                            f0[q, 0, i, j] = (1 - w) * loc[a, i, j] + w * loc[b, i, j]
                    for r in range(4):
                        y0[q, 0, r] = (1 - w) * ys[a, r] + w * ys[b, r]
                else:
                    for i in range(k):
                        pats[q, 0, i] = pat[near, i]
                        pats[q, 1, i] = pat[far, i]
                        pats[q, 2, i] = pat[near, i]
                        pats[q, 3, i] = pat[far, i]
                        for j in range(3):
                            f0[q, 0, i, j] = loc[near, i, j]
                            f0[q, 1, i, j] = loc[far, i, j]
                            bl = (1 - w) * loc[a, i, j] + w * loc[b, i, j]
                            f0[q, 2, i, j] = bl
                            f0[q, 3, i, j] = bl
                    for r in range(4):
                        y0[q, 0, r] = ys[near, r]
                        y0[q, 1, r] = ys[far, r]
                        bl = (1 - w) * ys[a, r] + w * ys[b, r]
                        y0[q, 2, r] = bl
                        y0[q, 3, r] = bl
            y_out = np.empty((n_new, 4))
            v_out = np.empty((n_new, k, 3))
            ok_out = np.empty(n_new, dtype=np.bool_)
            _nm(dirs, pats, y0, f0, B, psi, fz, shift, mu, target, max_iter, res_tol, accept, margin, repairs,
                step_cap, y_out, v_out, ok_out)
            n_q += n_new
            n_old = n
            for q in range(n_new):
                if ok_out[q]:
                    m_ = n
                    th[m_] = q_th[q]
                    for r in range(4):
                        ys[m_, r] = y_out[q, r]
                    for i in range(k):
                        for j in range(3):
                            loc[m_, i, j] = v_out[q, i, j]
                    src[m_] = 1
                    n += 1
                    continue
                a = ea[q]
                b = eb[q]
                w = ww[q]
                # the barrier method, from a strictly dual-feasible combination of known answers
                if _dsj(q_th[q], a, b, n, th, ys, B, psi, fz, shift, mu, cq, yb) or _p1j(cq, B, mu, yb):
                    if v0_flag[0] == 0:
                        for r in range(4):
                            y_v0[r] = yb[r]
                        if _bj(y_v0, cq, B, mu, target, 2.0 * k, v0_out, False):
                            inside = True
                            for i in range(k):
                                if not (mu[i] * v0_out[i, 2] - math.hypot(v0_out[i, 0], v0_out[i, 1]) > 0.0):
                                    inside = False
                            if inside:
                                v0_flag[0] = 1
                    if _bj(yb, cq, B, mu, target, seed_gap, fb, False):
                        n_q += 1
                        # Newton from the barrier's answer, for the exact optimum (else the barrier's own)
                        one_dir[0, 0] = math.cos(q_th[q])
                        one_dir[0, 1] = math.sin(q_th[q])
                        _st(fb, mu, lift_tol, slide_tol, pat_tmp)
                        for i in range(k):
                            one_pat[0, 0, i] = pat_tmp[i]
                        _st(fb, mu, 1e-6, 1e-5, pat_tmp)
                        for i in range(k):
                            one_pat[0, 1, i] = pat_tmp[i]
                            for j in range(3):
                                one_f[0, 0, i, j] = fb[i, j]
                                one_f[0, 1, i, j] = fb[i, j]
                        for r in range(4):
                            one_y[0, 0, r] = yb[r]
                            one_y[0, 1, r] = yb[r]
                        _nm(one_dir, one_pat, one_y, one_f, B, psi, fz, shift, mu, target, max_iter, res_tol, accept,
                            margin, repairs, step_cap, one_yo, one_vo, one_ok)
                        # (Newton missed: the barrier's own answer, at an interior-point answer's accuracy)
                        if one_ok[0] or _bj(yb, cq, B, mu, target, gap_tol, fb, False):
                            m_ = n
                            th[m_] = q_th[q]
                            for r in range(4):
                                ys[m_, r] = one_yo[0, r] if one_ok[0] else yb[r]
                            for i in range(k):
                                for j in range(3):
                                    loc[m_, i, j] = one_vo[0, i, j] if one_ok[0] else fb[i, j]
                            src[m_] = 1
                            n += 1
                            continue
                # the walk: from the nearer answer in WALK_STEPS steps, each seeded by the last
                if a < 0:
                    fail_out[n_fail] = q_th[q]
                    n_fail += 1
                    continue
                e = a if w <= 0.5 else b
                other = b if w <= 0.5 else a
                t0 = th[e]
                dt = ((q_th[q] - t0 + math.pi) % two_pi) - math.pi
                for i in range(k):
                    pat_tmp[i] = pat[e, i]
                cur_y = ys[e].copy()
                cur_f = loc[e].copy()
                done = False
                for s in range(1, WALK_STEPS + 1):
                    t = (t0 + dt * s / WALK_STEPS) % two_pi
                    one_dir[0, 0] = math.cos(t)
                    one_dir[0, 1] = math.sin(t)
                    for i in range(k):
                        one_pat[0, 0, i] = pat_tmp[i]
                        one_pat[0, 1, i] = pat[other, i]
                        for j in range(3):
                            one_f[0, 0, i, j] = cur_f[i, j]
                            one_f[0, 1, i, j] = cur_f[i, j]
                    for r in range(4):
                        one_y[0, 0, r] = cur_y[r]
                        one_y[0, 1, r] = cur_y[r]
                    _nm(one_dir, one_pat, one_y, one_f, B, psi, fz, shift, mu, target, max_iter, res_tol, accept,
                        margin, repairs, step_cap, one_yo, one_vo, one_ok)
                    n_q += 1
                    if not one_ok[0] or n >= cap:
                        break
                    m_ = n
                    th[m_] = t
                    for r in range(4):
                        ys[m_, r] = one_yo[0, r]
                        cur_y[r] = one_yo[0, r]
                    for i in range(k):
                        for j in range(3):
                            loc[m_, i, j] = one_vo[0, i, j]
                            cur_f[i, j] = one_vo[0, i, j]
                    src[m_] = 1
                    n += 1
                    _st(cur_f, mu, lift_tol, slide_tol, pat_tmp)
                    if s == WALK_STEPS:
                        done = True
                if not done:
                    fail_out[n_fail] = q_th[q]
                    n_fail += 1
            # the new answers' points, bounds (Newton's dual value) and states
            for m_ in range(n_old, n):
                _xyj(loc[m_], psi, xy_tmp)
                xy[m_, 0] = xy_tmp[0]
                xy[m_, 1] = xy_tmp[1]
                c_ = math.cos(th[m_])
                s_ = math.sin(th[m_])
                up[m_] = ys[m_, 2] + c_ * shift[0] + s_ * shift[1]
                _st(loc[m_], mu, lift_tol, slide_tol, pat_tmp)
                for i in range(k):
                    pat[m_, i] = pat_tmp[i]
            # sort every answer by angle (stable: the new ones after equal old ones)
            order = np.argsort(th[:n], kind="mergesort")
            th[:n] = th[:n][order].copy()
            xy[:n] = xy[:n][order].copy()
            up[:n] = up[:n][order].copy()
            ys[:n] = ys[:n][order].copy()
            loc[:n] = loc[:n][order].copy()
            pat[:n] = pat[:n][order].copy()
            src[:n] = src[:n][order].copy()
            if n_fail:
                return n, NEED_SOLVES, n_q, gap, n_fail
        n_new = 0
        if n < 3:
            return n, NO_AREA, n_q, gap, 0
        # every line raised over every answer (each is feasible)
        for i in range(n):
            c_ = math.cos(th[i])
            s_ = math.sin(th[i])
            for j in range(n):
                v = c_ * xy[j, 0] + s_ * xy[j, 1]
                if v > up[i]:
                    up[i] = v
        # the inner area and the edge gaps (poise._support._edge_gaps)
        a_in = 0.0
        total = 0.0
        for i in range(n):
            nx = (i + 1) % n
            a_in += 0.5 * (xy[i, 0] * xy[nx, 1] - xy[nx, 0] * xy[i, 1])
            c0 = math.cos(th[i])
            s0 = math.sin(th[i])
            c1 = math.cos(th[nx])
            s1 = math.sin(th[nx])
            det = c0 * s1 - s0 * c1
            dth[i] = (th[nx] - th[i]) % two_pi
            if n == 1:
                dth[i] = two_pi
            gi = math.inf
            if det > 0:
                ox = (up[i] * s1 - up[nx] * s0) / det
                oy = (c0 * up[nx] - c1 * up[i]) / det
                ex = xy[nx, 0] - xy[i, 0]
                ey = xy[nx, 1] - xy[i, 1]
                gi = 0.5 * abs(ex * (oy - xy[i, 1]) - ey * (ox - xy[i, 0]))
                if not (gi < math.inf):
                    gi = math.inf
            if dth[i] < 1e-9:
                gi = 0.0
            g[i] = gi
            total += gi
        if not (a_in > 1e-14):
            return n, NO_AREA, n_q, gap, 0
        gap = total / a_in
        if gap <= aim * tol:
            if v0_flag[0] == 0:
                _intj(th[0], B, psi, fz, shift, mu, target, cq, y_v0, v0_out, v0_flag)
            return n, OK, n_q, gap, 0
        if rnd == max_rounds:
            break
        # the round's queries (poise.projection._iterate, coarse: no junction splits)
        budget = aim * tol * a_in
        s_cube = 0.0
        n_mixed = 0
        for i in range(n):
            if g[i] > 0:
                nx = (i + 1) % n
                same = True
                for c in range(k):
                    if pat[i, c] != pat[nx, c] or pat[i, c] < 0:
                        same = False
                if same and g[i] < math.inf and dth[i] >= min_angle:
                    s_cube += g[i] ** (1.0 / 3.0)
                else:
                    n_mixed += 1
        share = (1 - smooth_share) * budget / max(n_mixed, 1)
        for i in range(n):
            if not (g[i] > 0):
                continue
            nx = (i + 1) % n
            same = True
            for c in range(k):
                if pat[i, c] != pat[nx, c] or pat[i, c] < 0:
                    same = False
            if same and g[i] < math.inf and dth[i] >= min_angle:
                want = math.floor(g[i] ** (1.0 / 3.0) * math.sqrt(s_cube / (smooth_share * budget)) + 0.5)
                pieces = int(min(max(want, 1.0), 256.0))
                for j in range(1, pieces):
                    if n_new < cap:
                        q_th[n_new] = (th[i] + dth[i] * j / pieces) % two_pi
                        q_edge[n_new] = i
                        n_new += 1
            elif g[i] > share:
                # Bretl: the normal of the inner edge, if it falls inside the edge's span
                ex = xy[nx, 0] - xy[i, 0]
                ey = xy[nx, 1] - xy[i, 1]
                tn = th[i] + (math.atan2(-ex, ey) - th[i]) % two_pi
                mg = 0.25 * min(min_angle, dth[i])
                if math.hypot(ex, ey) <= 1e-12 or not (tn > th[i] and tn < th[i] + dth[i]):
                    if dth[i] < min_angle:
                        continue
                    tn = th[i] + 0.5 * dth[i]
                else:
                    tn = min(max(tn, th[i] + mg), th[i] + dth[i] - mg)
                if n_new < cap:
                    q_th[n_new] = tn % two_pi
                    q_edge[n_new] = i
                    n_new += 1
        if n_new == 0:
            # always make progress: the largest gap's middle
            best = -1
            for i in range(n):
                if g[i] > 0 and dth[i] >= min_angle and (best < 0 or g[i] > g[best]):
                    best = i
            if best < 0:
                break
            q_th[0] = (th[best] + 0.5 * dth[best]) % two_pi
            q_edge[0] = best
            n_new = 1
    return n, TOO_MANY_ROUNDS, n_q, gap, 0
