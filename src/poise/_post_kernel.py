"""Compiled kernel of the certification pass of support answers (optional: needs numba, ``pip
install "poise[fast]"``): :meth:`poise._oracle._ExactOracle._post` for the plain model (point
contacts, no force limits, no box, independent balance rows, a finite a-priori force bound), in
one call -- the fast path's answers (:mod:`poise._coarse`) and every batch of
:meth:`~poise._oracle._ExactOracle.query_many` alike.

:func:`post` runs the same steps as the oracle's numpy methods, row by row:

* the interior point of the first batch (``_interior_from``: the answers' mean on the balance rows,
  kept if every cone's margin exceeds 1e-2);
* the polish (``_polish``): three least-norm corrections onto the balance rows (eq. 4a, 4b), then,
  for rows left outside a cone, the contacts that carry at most ``_TINY_FORCE`` zeroed and the row
  put back on the balance rows with the others (``_drop_tiny``), and the row mixed with a strictly
  feasible force set (``_mix``): the answers' mean (``_mean_interior``) or the caller's hint,
  whichever first moves no support point by more than the polish budget, or the oracle's
  interior point where it has one;
* the certified dual bound (``_upper_bound``: the cone rows' multipliers from stationarity, the
  violation charged with the force bound), and each line raised to its own point.

Where the numpy methods would go on to the friction-reserve program (a conic solve: no cheap
interior point within the budget), it returns :data:`NEED_RESERVE`, having changed nothing: the
caller solves it (``_ExactOracle._interior``, as ``_polish`` would) and calls again with its
answer. Where a kept contacts' Gram matrix is singular, it returns :data:`NEED_NUMPY` and the
caller runs the numpy methods (``_ExactOracle._post_numpy``). The
sums are written out (no BLAS): the answers agree with numpy's to rounding, and carry the same
certificates (witness forces on the balance rows and in their cones, certified bounds).
``POISE_NUMBA=0`` (see :mod:`poise._jit`) keeps numpy.
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import compile_kernel, lazy, load_once
from ._oracle import _TINY_FORCE, _ExactOracle

_STATE = {"tried": False, "kernel": None}

#: :func:`post`'s status: the answers are certified; the caller runs the numpy methods; the
#: caller solves the friction-reserve program (``_ExactOracle._interior``) and calls again with it.
OK, NEED_NUMPY, NEED_RESERVE = 0, 1, 2
#: The oracle's ``_v0`` as a code: not computed yet (``False``), none (``None``), a force set.
V0_UNSET, V0_NONE, V0_SET = 0, 1, 2

# the compiled helpers the kernel calls (set by _compile before the kernel is compiled)
_slackj = None
_dropj = None
_mixj = None
_onbj = None
_resj = None
_invj = None
#: the compiled :func:`_states_rows` (set with the kernel; see :func:`contact_states_fast`)
_statesj = None
#: the compiled :func:`_raise_rows` (set with the kernel; see :func:`raise_fast`)
_raisej = None
#: the compiled :func:`_raise_near_rows` (set with the kernel; see :func:`raise_near_fast`)
_raise_nearj = None
#: the compiled :func:`_layout_rows` (set with the kernel; see :func:`region_layout`)
_layoutj = None


def kernel():
    """The compiled :func:`post`, or ``None`` (no numba, ``POISE_NUMBA=0``, or it failed)."""
    return load_once(_STATE, _compile)


def _compile():
    def build(numba, cache):
        global _slackj, _dropj, _mixj, _onbj, _resj, _invj, _statesj, _raisej, _layoutj, _drop_worldj, _raise_nearj, _raise_rowsj
        _drop_worldj = numba.njit(cache=cache, nogil=True)(_drop_world)
        layout = numba.njit(cache=cache, nogil=True)(_layout_rows)
        sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
        layout(sq, sq.copy(), sq.copy(), 0.5, -0.5, 2.0)
        raise_rows = numba.njit(cache=cache, nogil=True)(_raise_rows)
        raise_rows(np.zeros((3, 2)), np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]), np.zeros(3), 2,
                   np.ones(3, dtype=np.bool_))
        _raise_rowsj = raise_rows
        raise_near = numba.njit(cache=cache, nogil=True)(_raise_near_rows)
        raise_near(np.zeros((3, 2)), np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]]), np.zeros(3), 1,
                   np.array([1], dtype=np.int64))
        states = numba.njit(cache=cache, nogil=True)(_states_rows)
        states(np.array([[0.0, 0.0, 1.0, 0.1, 0.0, 0.5]]), np.full(2, 0.5), 1e-4, 1e-3)
        _invj = numba.njit(cache=cache, nogil=True)(_inverse)
        _resj = numba.njit(cache=cache, nogil=True)(_residual)
        _onbj = numba.njit(cache=cache, nogil=True)(_on_balance)
        _slackj = numba.njit(cache=cache, nogil=True)(_slack)
        _dropj = numba.njit(cache=cache, nogil=True)(_drop_tiny)
        _mixj = numba.njit(cache=cache, nogil=True)(_mix)
        fn = numba.njit(cache=cache, nogil=True)(post)
        _warm(fn)
        _statesj = states
        _raisej = raise_rows
        _raise_nearj = raise_near
        _layoutj = layout
        return fn

    return compile_kernel(build)


def _warm(fn):
    # a flat tripod (unit weight, normalized), three answers with one rounding-level violation
    k = 3
    p = np.array([[1.0, 0.0], [-0.5, 0.8], [-0.5, -0.8]])
    bal = np.zeros((4, 3 * k))
    for c in range(k):
        bal[0, 3 * c], bal[1, 3 * c + 1], bal[2, 3 * c + 2] = 1.0, 1.0, 1.0
        bal[3, 3 * c], bal[3, 3 * c + 1] = -p[c, 1], p[c, 0]
    pinv = np.linalg.pinv(bal)
    psi = np.zeros((2, 3 * k))
    for c in range(k):
        psi[0, 3 * c + 2], psi[1, 3 * c + 2] = p[c, 0], p[c, 1]
    x = np.tile(np.array([0.0, 0.0, 1.0 / 3]), (3, k))
    x[0, 0] = 0.2
    d = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    q = -(d @ psi)
    fn(x, q, np.zeros((3, 4)), d, np.zeros(2), bal, pinv, np.array([0.0, 0.0, 1.0, 0.0]), np.full(k, 0.5),
       np.full(k, 2.0), psi, np.zeros(3 * k), 0, V0_UNSET, np.zeros(3 * k), False, np.zeros(3 * k), 1e-3, 1e-8)


def _states_rows(local, mu, tol_lift, tol_slide):
    """:func:`poise._conic.contact_states` of ``n`` answers' local forces ``local`` (n, 3k), by
    loops: the same operations in the same order (the Euclidean norm summed as numpy sums it,
    ``hypot``, the reserve ``1 - |f_t| / max(mu f_n, 1e-300)``), so the same states, shape (n, k)."""
    n = local.shape[0]
    k = mu.shape[0]
    out = np.empty((n, k), dtype=np.int64)
    for r in range(n):
        for i in range(k):
            a = local[r, 3 * i]
            b = local[r, 3 * i + 1]
            c = local[r, 3 * i + 2]
            st = 2  # STICK
            if not (abs(a) < math.inf and abs(b) < math.inf and abs(c) < math.inf):
                st = -1
            else:
                mag = math.sqrt(a * a + b * b + c * c)
                reserve = 1.0 - math.hypot(a, b) / max(mu[i] * c, 1e-300)
                if mag <= tol_lift:
                    st = 0  # LIFT
                elif reserve <= tol_slide:
                    st = 1  # SLIDE
            out[r, i] = st
    return out


def _raise_rows(xy, dirs, upper, reach, near):
    """:meth:`poise._support._Support._raise` by loops, in place: each line ``upper[i]`` with
    ``near[i]`` set raised to the largest ``dirs[i] . xy[j]`` over the ``reach`` answers either
    side of it (cyclically), each product summed as numpy sums it (``d_x x + d_y y``) and every
    maximum taken as ``np.maximum(a, b)`` takes it (``a`` where ``a >= b`` or ``a`` is NaN)."""
    n = xy.shape[0]
    for i in range(n):
        if not near[i]:
            continue
        best = -math.inf
        for s_ in range(1, reach + 1):
            for j in ((i - s_) % n, (i + s_) % n):
                cand = dirs[i, 0] * xy[j, 0] + dirs[i, 1] * xy[j, 1]
                if not (best >= cand or best != best):
                    best = cand
        u = upper[i]
        if not (u >= best or u != u):
            upper[i] = best


_raise_rowsj = _raise_rows  # (compiled by _compile before _raise_near_rows)


def _raise_near_rows(xy, dirs, upper, reach, at_new):
    """:func:`_raise_rows` with the lines within ``reach`` places (cyclically) of the rows
    ``at_new`` (int64), or every line where those would be ``n`` or more places counted with
    repeats: the mask :meth:`poise._support._Support._raise` builds, built here, then
    :func:`_raise_rows` on it."""
    n = xy.shape[0]
    near = np.zeros(n, dtype=np.bool_)
    if at_new.shape[0] * (2 * reach + 1) < n:
        for a in range(at_new.shape[0]):
            for o in range(-reach, reach + 1):
                near[(at_new[a] + o) % n] = True
    else:
        near[:] = True
    _raise_rowsj(xy, dirs, upper, reach, near)


def _drop_world(poly, eps, cx, cy, length):
    """``Normalization.xy_to_world(_polygon.drop_repeats(poly, eps))`` by loops: the vertices
    farther than ``eps`` from their predecessor (cyclically; every vertex where fewer than
    ``min(3, n)`` would be left), the norm summed as numpy sums it, mapped to ``c + L p``."""
    n = poly.shape[0]
    keep = np.ones(n, dtype=np.bool_)
    if n >= 2:
        cnt = 0
        for i in range(n):
            j = i - 1 if i > 0 else n - 1
            dx = poly[i, 0] - poly[j, 0]
            dy = poly[i, 1] - poly[j, 1]
            keep[i] = math.sqrt(dx * dx + dy * dy) > eps
            if keep[i]:
                cnt += 1
        if cnt < min(3, n):
            keep[:] = True
    m = 0
    for i in range(n):
        if keep[i]:
            m += 1
    out = np.empty((m, 2))
    q = 0
    for i in range(n):
        if keep[i]:
            out[q, 0] = cx + length * poly[i, 0]
            out[q, 1] = cy + length * poly[i, 1]
            q += 1
    return out


_drop_worldj = _drop_world  # (compiled by _compile before the kernel)


def _layout_rows(xy, inner, outer, cx, cy, length):
    """The array steps of :func:`poise._coarse._assemble_trusted` by loops: the support points
    apart from their predecessor by more than 1e-9 (the first one where none is; their indices
    and world positions), the inner polygon's vertices a hair apart (1e-12) and the outer's
    coinciding ones dropped, both mapped to world coordinates, and whether both are finite."""
    n = xy.shape[0]
    keep = np.empty(n, dtype=np.bool_)
    cnt = 0
    for i in range(n):
        j = i - 1 if i > 0 else n - 1
        dx = xy[i, 0] - xy[j, 0]
        dy = xy[i, 1] - xy[j, 1]
        keep[i] = math.sqrt(dx * dx + dy * dy) > 1e-9
        if keep[i]:
            cnt += 1
    if cnt == 0 and n > 0:
        keep[0] = True
        cnt = 1
    idx = np.empty(cnt, dtype=np.int64)
    pts = np.empty((cnt, 2))
    q = 0
    for i in range(n):
        if keep[i]:
            idx[q] = i
            pts[q, 0] = cx + length * xy[i, 0]
            pts[q, 1] = cy + length * xy[i, 1]
            q += 1
    inner_w = _drop_worldj(inner, 1e-12, cx, cy, length)
    outer_w = _drop_worldj(outer, 0.0, cx, cy, length)
    finite = True
    for poly in (inner_w, outer_w):
        for i in range(poly.shape[0]):
            if not (abs(poly[i, 0]) < math.inf and abs(poly[i, 1]) < math.inf):
                finite = False
    return idx, pts, inner_w, outer_w, finite


def region_layout(xy, inner, outer, norm):
    """:func:`_layout_rows` of the support points ``xy`` and the polygons ``inner``, ``outer``
    (normalized, (n, 2)) with the normalization ``norm``, where the compiled kernel is loaded;
    else ``None``."""
    if _layoutj is None and lazy(_STATE, kernel) is None:
        return None
    fn = _layoutj
    if fn is None:
        return None
    c = norm.center
    return fn(np.ascontiguousarray(xy, dtype=float), np.ascontiguousarray(inner, dtype=float),
              np.ascontiguousarray(outer, dtype=float), float(c[0]), float(c[1]), float(norm.length))


def raise_fast(xy, dirs, upper, reach: int, near) -> bool:
    """:func:`_raise_rows` on ``upper`` (n,) in place where the compiled kernel is loaded (and the
    arrays are float64 and C-ordered, ``near`` a bool (n,) mask); False (nothing done) otherwise."""
    fn = _raisej
    if fn is None or upper.dtype != np.float64 or not upper.flags.c_contiguous or not upper.flags.writeable:
        return False
    fn(np.ascontiguousarray(xy, dtype=float), np.ascontiguousarray(dirs, dtype=float), upper, int(reach), near)
    return True


def raise_near_fast(xy, dirs, upper, reach: int, at_new) -> bool:
    """:func:`_raise_near_rows` on ``upper`` (n,) in place where the compiled kernel is loaded (the
    conditions of :func:`raise_fast`, ``at_new`` an int64 array); False (nothing done) otherwise."""
    fn = _raise_nearj
    if (fn is None or upper.dtype != np.float64 or not upper.flags.c_contiguous or not upper.flags.writeable
            or at_new.dtype != np.int64):
        return False
    fn(np.ascontiguousarray(xy, dtype=float), np.ascontiguousarray(dirs, dtype=float), upper, int(reach),
       np.ascontiguousarray(at_new))
    return True


def contact_states_fast(local, mu, tol_lift: float, tol_slide: float) -> np.ndarray:
    """:func:`poise._conic.contact_states` of local forces (n, 3k) or (n, k, 3), shape (n, k): by
    the compiled :func:`_states_rows` once this module's kernel is loaded (a few microseconds
    instead of some twenty numpy calls), else by numpy; the same states either way."""
    local = np.asarray(local, dtype=float)
    mu = np.ascontiguousarray(mu, dtype=float)
    n, k = local.shape[0], mu.shape[0]
    if _statesj is not None or lazy(_STATE, kernel) is not None:
        fn = _statesj
        if fn is not None:
            return fn(np.ascontiguousarray(local.reshape(n, 3 * k)), mu, float(tol_lift), float(tol_slide))
    from ._conic import contact_states

    return contact_states(local.reshape(n, k, 3), mu, tol_lift=tol_lift, tol_slide=tol_slide)


def _residual(w, bal, target, res):
    """The balance rows' residual ``target - bal w`` (eq. 4a, 4b) into ``res`` (4,), by loops
    (numba's matrix-vector products call BLAS, whose set-up dwarfs these 4 x 3k products)."""
    m, nv = bal.shape
    for i in range(m):
        s = 0.0
        for col in range(nv):
            s += bal[i, col] * w[col]
        res[i] = target[i] - s


def _on_balance(w, bal, pinv, target):
    """``w + pinv (target - bal w)`` in place: one least-norm step onto the balance rows."""
    m, nv = bal.shape
    res = np.empty(m)
    _resj(w, bal, target, res)
    for col in range(nv):
        s = 0.0
        for i in range(m):
            s += pinv[col, i] * res[i]
        w[col] += s


def _slack(v, mu):
    """``ForceModel.slack`` of the plain model: per row and contact ``mu c - |(a, b)|``."""
    n = v.shape[0]
    k = mu.shape[0]
    out = np.empty((n, k))
    for r in range(n):
        for c in range(k):
            out[r, c] = mu[c] * v[r, 3 * c + 2] - math.hypot(v[r, 3 * c], v[r, 3 * c + 1])
    return out


def _drop_tiny(v, phi, every, bal, target, mu, tiny):
    """``_ExactOracle._drop_tiny`` of the plain model, row by row: ``(v, phi, ok)`` (copies; ``ok``
    false where a kept contacts' Gram matrix is singular: the numpy methods' pseudo-inverse)."""
    n, nv = v.shape
    k = mu.shape[0]
    m = bal.shape[0]
    v = v.copy()
    phi = phi.copy()
    # (the Gram matrix's inverse depends on the dropped contacts only: kept while they repeat)
    last = np.zeros(k, dtype=np.bool_)
    have = False
    ginv = np.empty((m, m))
    gram = np.empty((m, m))
    drop = np.zeros(k, dtype=np.bool_)
    res = np.empty(m)
    g = np.empty(m)
    for r in range(n):
        drop[:] = False
        hit = False
        for c in range(k):
            a, b, cc = v[r, 3 * c], v[r, 3 * c + 1], v[r, 3 * c + 2]
            if math.sqrt(a * a + b * b + cc * cc) <= tiny:
                drop[c] = True
                if every or phi[r, c] < 0:
                    hit = True
        if not hit:
            continue
        # least-norm correction in the kept columns: delta = W B^T (B W B^T)^-1 res
        same = have
        for c in range(k):
            if drop[c] != last[c]:
                same = False
        if not same:
            gram[:, :] = 0.0
            for c in range(k):
                if drop[c]:
                    continue
                for i in range(m):
                    for j in range(m):
                        s = 0.0
                        for e in range(3):
                            s += bal[i, 3 * c + e] * bal[j, 3 * c + e]
                        gram[i, j] += s
            if not _invj(gram, ginv):
                return v, phi, False
            last[:] = drop
            have = True
        w = v[r].copy()
        for c in range(k):
            if drop[c]:
                w[3 * c] = 0.0
                w[3 * c + 1] = 0.0
                w[3 * c + 2] = 0.0
        for _ in range(3):
            _resj(w, bal, target, res)
            for i in range(m):
                acc = 0.0
                for j in range(m):
                    acc += ginv[i, j] * res[j]
                g[i] = acc
            for col in range(nv):
                if col < 3 * k and drop[col // 3]:
                    continue
                s = 0.0
                for i in range(m):
                    s += g[i] * bal[i, col]
                w[col] += s
        _resj(w, bal, target, res)
        good = np.isfinite(w).all() and np.abs(res).max() <= 1e-13
        if good:
            v[r] = w
            phi[r] = _slackj(w.reshape(1, nv), mu)[0]
    return v, phi, True


def _inverse(a, out):
    """The inverse of the small matrix ``a`` (m, m) into ``out`` by Gauss-Jordan elimination with
    partial pivoting (no LAPACK set-up); False where a pivot is exactly zero (singular), as
    ``numpy.linalg.inv`` raises."""
    m = a.shape[0]
    w = a.copy()
    for i in range(m):
        for j in range(m):
            out[i, j] = 1.0 if i == j else 0.0
    for col in range(m):
        piv = col
        for r in range(col + 1, m):
            if abs(w[r, col]) > abs(w[piv, col]):
                piv = r
        if w[piv, col] == 0.0:
            return False
        if piv != col:
            for j in range(m):
                w[col, j], w[piv, j] = w[piv, j], w[col, j]
                out[col, j], out[piv, j] = out[piv, j], out[col, j]
        inv_p = 1.0 / w[col, col]
        for j in range(m):
            w[col, j] *= inv_p
            out[col, j] *= inv_p
        for r in range(m):
            if r != col and w[r, col] != 0.0:
                f = w[r, col]
                for j in range(m):
                    w[r, j] -= f * w[col, j]
                    out[r, j] -= f * out[col, j]
    return True


def _mix(v, phi, v0, mu):
    """``_ExactOracle._mix``: ``(1 - t) v + t v0`` per row with a negative margin, the smallest
    ``t`` (padded by ``1e-6`` relative and ``1e-16``) that makes every concave margin nonnegative."""
    n, nv = v.shape
    k = mu.shape[0]
    phi0 = _slackj(v0.reshape(1, nv), mu)[0]
    out = v.copy()
    for r in range(n):
        bad = False
        t = 0.0
        for c in range(k):
            pr = phi[r, c]
            if pr < 0:
                bad = True
                t = max(t, -pr / (phi0[c] - pr))
        if not bad:
            continue
        t = min(t * (1 + 1e-6) + 1e-16, 1.0)
        for col in range(nv):
            out[r, col] = (1 - t) * v[r, col] + t * v0[col]
    return out


def post(x, q, zeq, d, shift, bal, pinv, target, mu, fbound, psi, x_sum, x_count, v0_code, v0, has_hint, hint,
         polish_shift, tiny):
    """The certification pass (see the module text) of ``n`` kernel answers.

    Parameters
    ----------
    x : ndarray, shape (n, nvar)
        The answers' forces (local frames, unit weight); ``q`` (n, nvar) their objectives (with the
        oracle's shift); ``zeq`` (n, 4) the balance rows' multipliers; ``d`` (n, 2) the directions.
    shift : ndarray, shape (2,)
        The oracle's recentring (normalized).
    bal, pinv, target : ndarray, shapes (4, nvar), (nvar, 4), (4,)
        The balance rows (eq. 4a, 4b), their pseudo-inverse and right-hand side.
    mu, fbound : ndarray, shape (k,)
        Friction coefficients and the a-priori force bounds (finite).
    psi : ndarray, shape (2, nvar)
        The CoM map (eq. 5).
    x_sum, x_count, v0_code, v0, has_hint, hint, polish_shift, tiny
        The oracle's state: the running sum and count of its answers, its interior point
        (:data:`V0_UNSET`, :data:`V0_NONE`, :data:`V0_SET` with ``v0``), the caller's strictly
        feasible hint, the polish budget, ``_TINY_FORCE``.

    Returns
    -------
    (status, v, xy, upper, v0_code, v0)
        The polished forces (n, nvar), their CoMs (n, 2), the certified bounds (n,), and the
        oracle's interior point after the batch.
    """
    n, nv = x.shape
    k = mu.shape[0]
    m = bal.shape[0]
    # _interior_from (before this batch joins the running sums)
    if v0_code == V0_UNSET and n >= 3:
        mean = np.zeros(nv)
        for r in range(n):
            mean += x[r]
        mean /= n
        cand = mean.copy()
        _onbj(cand, bal, pinv, target)
        if _slackj(cand.reshape(1, nv), mu).min() > 1e-2:
            v0_code = V0_SET
            v0 = cand
    x_sum = x_sum.copy()
    for r in range(n):
        x_sum += x[r]
    x_count += n
    # _polish: onto the balance rows, three times (_on_balance's steps, its scratch hoisted)
    v = x.copy()
    res = np.empty(m)
    for _ in range(3):
        for r in range(n):
            if m == 4:
                # (the four rows' sums side by side: each in the order of the loop below, so the
                # same numbers, without waiting on one sum's additions at a time)
                s0 = 0.0
                s1 = 0.0
                s2 = 0.0
                s3 = 0.0
                for col in range(nv):
                    vc = v[r, col]
                    s0 += bal[0, col] * vc
                    s1 += bal[1, col] * vc
                    s2 += bal[2, col] * vc
                    s3 += bal[3, col] * vc
                res[0] = target[0] - s0
                res[1] = target[1] - s1
                res[2] = target[2] - s2
                res[3] = target[3] - s3
            else:
                for i in range(m):
                    s = 0.0
                    for col in range(nv):
                        s += bal[i, col] * v[r, col]
                    res[i] = target[i] - s
            for col in range(nv):
                s = 0.0
                for i in range(m):
                    s += pinv[col, i] * res[i]
                v[r, col] += s
    phi = _slackj(v, mu)
    if (phi < 0).any():
        mixed_ok = False
        if v0_code == V0_UNSET:
            # the cheap interior points: the answers' mean (_mean_interior), then the hint
            n_cand = 0
            cands = np.zeros((2, nv))
            if x_count >= 2:
                mean = x_sum / x_count
                c0 = mean.copy()
                _onbj(c0, bal, pinv, target)
                phi0 = _slackj(c0.reshape(1, nv), mu)
                if phi0.min() > 0:
                    cands[n_cand] = c0
                    n_cand += 1
                else:
                    c1, phi1, ok = _dropj(c0.reshape(1, nv), phi0, True, bal, target, mu, tiny)
                    if not ok:
                        return NEED_NUMPY, v, np.zeros((n, 2)), np.zeros(n), v0_code, v0
                    good = True
                    for c in range(k):
                        loaded = math.sqrt(c1[0, 3 * c] ** 2 + c1[0, 3 * c + 1] ** 2 + c1[0, 3 * c + 2] ** 2) > 0
                        if phi1[0, c] < 0 or (loaded and not phi1[0, c] > 0):
                            good = False
                    if good:
                        cands[n_cand] = c1[0]
                        n_cand += 1
            if has_hint:
                cands[n_cand] = hint
                n_cand += 1
            if n_cand:
                v_c, phi_c, ok = _dropj(v, phi, False, bal, target, mu, tiny)
                if not ok:
                    return NEED_NUMPY, v, np.zeros((n, 2)), np.zeros(n), v0_code, v0
                for j in range(n_cand):
                    mixed = _mixj(v_c, phi_c, cands[j], mu)
                    moved = 0.0
                    for r in range(n):
                        for a in range(2):
                            s = 0.0
                            for col in range(nv):
                                s += (mixed[r, col] - v[r, col]) * psi[a, col]
                            moved = max(moved, abs(s))
                    if moved <= polish_shift:
                        v = mixed
                        mixed_ok = True
                        break
            if not mixed_ok:
                # (the friction-reserve program: a conic solve, by the caller)
                return NEED_RESERVE, v, np.zeros((n, 2)), np.zeros(n), v0_code, v0
        elif v0_code == V0_SET:
            v = _mixj(v, phi, v0, mu)
        # (V0_NONE: the region has no interior point; the rows stay as they are, as in numpy)
    xy = np.empty((n, 2))
    for r in range(n):
        # (both sums side by side, each in its loop's order)
        sx = 0.0
        sy = 0.0
        for col in range(nv):
            vc = v[r, col]
            sx += vc * psi[0, col]
            sy += vc * psi[1, col]
        xy[r, 0] = sx
        xy[r, 1] = sy
    # _upper_bound: -q.v = b.z - z.s <= b.z + sum_i dist(z_i, K_i) |s_i| for every feasible v
    upper = np.empty(n)
    rv = np.empty(nv)
    for r in range(n):
        bound = 0.0
        for i in range(m):
            bound += zeq[r, i] * target[i]
        for col in range(nv):
            s = 0.0
            for i in range(m):
                s += zeq[r, i] * bal[i, col]
            rv[col] = -(q[r, col] + s)
        extra = 0.0
        for c in range(k):
            z0 = -rv[3 * c + 2] / mu[c]
            tan = math.hypot(rv[3 * c], rv[3 * c + 1])
            extra += max(0.0, tan - z0) * math.sqrt(2.0) * mu[c] * fbound[c]
        bound = bound + extra + (d[r, 0] * shift[0] + d[r, 1] * shift[1])
        upper[r] = max(bound, d[r, 0] * xy[r, 0] + d[r, 1] * xy[r, 1])
    return OK, v, xy, upper, v0_code, v0


#: The oracle methods the compiled pass stands in for (an oracle whose class has others -- a
#: subclass, or a test's instrumented method -- is certified by its own methods).
_STANDS_IN_FOR = ("_post_numpy", "_polish", "_interior", "_drop_tiny", "_mix", "_mean_interior", "_interior_from", "_upper_bound",
                  "_on_balance")
_ORIGINALS = {name: _ExactOracle.__dict__[name] for name in _STANDS_IN_FOR}


def _own_methods(oracle) -> bool:
    cls = type(oracle)
    return all(getattr(cls, name) is fn for name, fn in _ORIGINALS.items())


def compiled_post(oracle, d, q, x, z):
    """``(v, xy, upper)`` of :meth:`~poise._oracle._ExactOracle._post` by the compiled pass, the
    oracle's state updated as ``_post`` updates it; ``None`` where it does not apply (no kernel, a
    model other than the plain one, an oracle with other methods than its class's own, or a pass
    the numpy methods must finish), having changed nothing."""
    return _compiled_post(oracle, d, q, x, z[:, : oracle.m])


def _compiled_post(oracle, d, q, x, y):
    """:func:`compiled_post` given only the balance rows' multipliers ``y`` (n, m) of the answers'
    dual vectors (the rest of them is not read)."""
    model = oracle.model
    kern = lazy(_STATE, kernel)
    if not (kern is not None and len(x) and _own_methods(oracle) and model.plain and model.full_rank
            and oracle.box is None and model.nvar == 3 * model.k and np.isfinite(oracle.force_bound).all()):
        return None
    v0 = oracle._v0
    hint = oracle.interior_hint
    arrays = (np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(q, dtype=float),
              np.ascontiguousarray(y, dtype=float), np.ascontiguousarray(d, dtype=float),
              np.asarray(oracle.shift, dtype=float), model.balance, oracle._bal_pinv, model.target,
              np.asarray(oracle.contacts.mu, dtype=float), oracle.force_bound, model.psi, oracle._x_sum,
              int(oracle._x_count))
    rest = (hint is not None, np.zeros(model.nvar) if hint is None else hint, float(oracle.polish_shift),
            _TINY_FORCE)
    code = V0_UNSET if v0 is False else V0_NONE if v0 is None else V0_SET
    try:
        st, v, xy, upper, code, v0_new = kern(*arrays, code, np.zeros(model.nvar) if code != V0_SET else v0, *rest)
        if st == NEED_RESERVE:
            # as _polish: the friction-reserve program's force set (one conic solve, kept by the
            # oracle), then the same pass mixing with it (its first steps found nothing cheaper)
            v0 = oracle._interior()
            if oracle._idle is not None:  # (a force set without reserve at some contacts: numpy's pass)
                return None
            code = V0_NONE if v0 is None else V0_SET
            st, v, xy, upper, code, v0_new = kern(*arrays, code, np.zeros(model.nvar) if v0 is None else v0, *rest)
    except Exception:  # (a linear-algebra failure in the kernel: the numpy methods decide)
        return None
    if st != OK:
        return None
    if code == V0_SET and oracle._v0 is False:
        oracle._v0 = v0_new
    oracle._x_sum = oracle._x_sum + x.sum(axis=0)
    oracle._x_count += len(x)
    return v, xy, upper


def post_answers(oracle, d, q, x, z):
    """``(v, xy, upper)`` of :meth:`~poise._oracle._ExactOracle._post` for the fast path's answers
    (the world forces are not needed there)."""
    got = compiled_post(oracle, d, q, x, z)
    if got is not None:
        return got
    v, xy, upper, _ = oracle._post_numpy(d, q, x, z)
    return v, xy, upper


def post_answers_y(oracle, d, q, x, y):
    """:func:`post_answers` of answers whose dual vectors are known only on the balance rows,
    ``y`` (n, m), the cone rows' NaN (the fast path's: the compiled pass reads ``y`` alone; the
    full vectors are built only for the numpy methods)."""
    got = _compiled_post(oracle, d, q, x, y)
    if got is not None:
        return got
    z = np.full((len(x), oracle._n_rows), np.nan)
    z[:, : y.shape[1]] = y
    v, xy, upper, _ = oracle._post_numpy(d, q, x, z)
    return v, xy, upper
