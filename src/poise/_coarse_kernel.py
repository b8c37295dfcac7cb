"""Compiled kernel of the coarse fast path of the iterative projection (optional: needs numba,
``pip install "poise[fast]"``; see :mod:`poise._coarse`).

One call runs the whole Bretl-Lall refinement of a stance from its closed-form start
(:mod:`poise._start`): the open directions of the start and every refinement round are answered
by the batched Newton support solver (:func:`poise._newton_kernel._newton_many`, the same compiled
iteration and verification, with its stall test and its coarse-path rules: no overdetermined active
set, no retry of a set already converged on, :data:`~poise._newton_kernel.OVERDETERMINED`,
:data:`~poise._newton_kernel.CONVERGED_ONCE`), the gap of each edge between consecutive answers is the triangle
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

from . import _barrier_kernel, _newton_kernel
from ._barrier_kernel import GAP_FALLBACK_FACTOR  # noqa: F401 (re-exported)
from ._jit import compile_kernel, load_once

_STATE = {"tried": False, "kernel": None}

#: Status codes of :func:`coarse_refine`.
OK, NEED_SOLVES, TOO_MANY, NO_AREA, TOO_MANY_ROUNDS = 0, 1, 2, 3, 4
#: Steps of the walk to a query that no seed solves (see :func:`_walk`).
WALK_STEPS = 4
#: Alternatives per query (near end, far end, and both patterns from the blended answers).
N_ALT = 4
#: Directions that no combination of known answers starts begin the barrier from the last barrier
#: answer plus one shared point per stance, scaled (:func:`poise._barrier_kernel._scaled_start`),
#: not from a phase I each.
SHARED_START = True

# the compiled helpers the kernel calls (set by _compile before the kernel is compiled)
_nm = None
_st = None
_sortj = None
_xyj = None
_bj = None
_p1j = None
_intj = None
_dsj = None
_onej = None
_ssj = None
#: the compiled :func:`_merge_order` (set with the kernel; see :func:`merge_order`)
_mergej = None


def kernel():
    """The compiled :func:`coarse_refine`, or ``None`` (no numba, ``POISE_NUMBA=0``, or it failed)."""
    return load_once(_STATE, _compile)


def _compile():
    def build(numba, cache):
        global _nm, _st, _sortj, _xyj, _bj, _dsj, _p1j, _intj, _onej, _ssj, _mergej
        # (the Newton kernel's own compiled dispatcher: one compile of it, shared)
        _nm = _newton_kernel.kernel()
        if _nm is None:
            raise RuntimeError("the Newton kernel did not compile")
        _bj, _dsj, _p1j, _intj, _ssj = _barrier_kernel.jit_all(numba, cache)
        _st = numba.njit(cache=cache, nogil=True)(_states)
        _sortj = numba.njit(cache=cache, nogil=True)(_sort_answers)
        _xyj = numba.njit(cache=cache, nogil=True)(_xy_of)
        _onej = numba.njit(cache=cache, nogil=True)(_one_query)
        merge = numba.njit(cache=cache, nogil=True)(_merge_order)
        merge(np.array([0.5, 1.0, 2.0]), np.array([0, 1, 0], dtype=np.int64), 3, np.array([0.5, 2.0]),
              np.zeros(3, dtype=np.int64))
        fn = numba.njit(cache=cache, nogil=True)(coarse_refine)
        _warm(fn)
        _mergej = merge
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
       np.array([1e-4, 1e-3, 1e-9, 1e-12, 0.1, 1e-13, 2e-7, 0.5, 1e-7, 1e-10]), np.array([40, 3, 30, 10], dtype=np.int64), np.zeros(cap), np.zeros((k, 3)),
       np.zeros(1, dtype=np.int64))


#: Codes of :func:`_merge_order`: the new answers' angles outside ``[0, 2 pi)`` (or NaN); inside,
#: the order not the stable merge's; inside and the stable merge's order.
MERGE_OUTSIDE, MERGE_OTHER, MERGE_STABLE = 0, 1, 2


def _merge_order(th, src, n, old_theta, old_out):
    """How the kernel's ``n`` answers (angles ``th``, ``src == 1``: its own new answers, else the
    support's old ones) merge into the support whose angles are ``old_theta``: ``(code, sorted)``.

    ``sorted``: the angles ``th[:n]`` ascending (no NaN). ``code``: :data:`MERGE_OUTSIDE` where a
    new answer's angle is not in ``[0, 2 pi)``; :data:`MERGE_STABLE` where, besides, the angles are
    sorted, no new angle equals a neighbour's, and the old rows (written to ``old_out``, ascending)
    carry exactly ``old_theta``: the rows a stable merge of the new answers into the old gives;
    else :data:`MERGE_OTHER`. The comparisons of :func:`poise._coarse._refine`'s numpy test, in
    one pass."""
    two_pi = 2 * np.pi
    srt = True
    for i in range(1, n):
        if not th[i] >= th[i - 1]:
            srt = False
            break
    for i in range(n):
        if src[i] == 1 and not (th[i] >= 0.0 and th[i] < two_pi):
            return MERGE_OUTSIDE, srt
    if n < 2 or not srt:
        return MERGE_OTHER, srt
    m = 0
    for i in range(n):
        if src[i] == 1:
            if (i < n - 1 and th[i + 1] == th[i]) or (i > 0 and th[i] == th[i - 1]):
                return MERGE_OTHER, srt
        else:
            if m >= old_theta.shape[0] or not th[i] == old_theta[m]:
                return MERGE_OTHER, srt
            old_out[m] = i
            m += 1
    if m != old_theta.shape[0]:
        return MERGE_OTHER, srt
    return MERGE_STABLE, srt


def _sort_answers(n, th, xy, up, ys, loc, pat, src):
    """Sort the first ``n`` answers by angle, in place (stable: a new answer after an equal old one)."""
    order = np.argsort(th[:n], kind="mergesort")
    th[:n] = th[:n][order].copy()
    xy[:n] = xy[:n][order].copy()
    up[:n] = up[:n][order].copy()
    ys[:n] = ys[:n][order].copy()
    loc[:n] = loc[:n][order].copy()
    pat[:n] = pat[:n][order].copy()
    src[:n] = src[:n][order].copy()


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


def _one_query(t, pat0, pat1, f, y, one_dir, one_pat, one_y, one_f):
    """The Newton kernel's arrays for one direction ``t`` [rad] with two alternatives: contact
    states ``pat0`` and ``pat1`` (k,), both seeded by the forces ``f`` (k, 3) and multipliers
    ``y`` (4,)."""
    one_dir[0, 0] = math.cos(t)
    one_dir[0, 1] = math.sin(t)
    for i in range(f.shape[0]):
        one_pat[0, 0, i] = pat0[i]
        one_pat[0, 1, i] = pat1[i]
        for j in range(3):
            one_f[0, 0, i, j] = f[i, j]
            one_f[0, 1, i, j] = f[i, j]
    for r in range(4):
        one_y[0, 0, r] = y[r]
        one_y[0, 1, r] = y[r]


def _xy_of(loc, psi, out):
    """The CoM (eq. 5) of local forces (k, 3): ``out`` (2,)."""
    for r in range(2):
        acc = 0.0
        for i in range(loc.shape[0]):
            for j in range(3):
                acc += psi[i, r, j] * loc[i, j]
        out[r] = acc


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
        are written to ``v0_out`` and the flag set to 1 (the caller's interior point for polishing).
    ipar : (Newton iterations, repairs, rounds[, Newton's stall test from this iteration, 0: off;
        see :data:`poise._newton_kernel.STALL_RATIO`]).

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
    stall_from = ipar[3] if ipar.shape[0] > 3 else 0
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
    pat_tmp2 = np.empty(k, dtype=np.int64)
    xy_tmp = np.empty(2)
    n_fail = 0
    seed_gap = fpar[8]
    gap_tol = fpar[9]
    cq = np.empty((k, 3))
    yb = np.empty(4)
    y_v0 = np.empty(4)
    fb = np.empty((k, 3))
    # one strictly dual-feasible point of the zero objective per stance, scaled to each direction
    # that no combination of known answers starts (see :func:`poise._barrier_kernel._scaled_start`)
    y_sh = np.zeros(4)
    y_sh_state = np.zeros(1, dtype=np.int64)
    # (and the last barrier answer's multipliers, the base of the next such start)
    y_last = np.zeros(4)
    has_last = False
    # (answers added by the caller since the last call: sorted here)
    _sortj(n, th, xy, up, ys, loc, pat, src)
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
                step_cap, y_out, v_out, ok_out, stall_from)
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
                if (_dsj(q_th[q], a, b, n, th, ys, B, psi, fz, shift, mu, cq, yb)
                        or (SHARED_START and _ssj(cq, B, mu, y_sh, y_sh_state, y_last, has_last, yb)) or _p1j(cq, B, mu, yb)):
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
                        for r in range(4):
                            y_last[r] = yb[r]
                        has_last = True
                        # Newton from the barrier's answer, for the exact optimum (else the barrier's own)
                        _st(fb, mu, lift_tol, slide_tol, pat_tmp)
                        _st(fb, mu, 1e-6, 1e-5, pat_tmp2)
                        _onej(q_th[q], pat_tmp, pat_tmp2, fb, yb, one_dir, one_pat, one_y, one_f)
                        _nm(one_dir, one_pat, one_y, one_f, B, psi, fz, shift, mu, target, max_iter, res_tol, accept,
                            margin, repairs, step_cap, one_yo, one_vo, one_ok, stall_from)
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
                    _onej(t, pat_tmp, pat[other], cur_f, cur_y, one_dir, one_pat, one_y, one_f)
                    _nm(one_dir, one_pat, one_y, one_f, B, psi, fz, shift, mu, target, max_iter, res_tol, accept,
                        margin, repairs, step_cap, one_yo, one_vo, one_ok, stall_from)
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
            _sortj(n, th, xy, up, ys, loc, pat, src)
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
