"""A dedicated point-test solver: semismooth Newton on the dual of the least-norm program (private).

The exact equilibrium test at a CoM ``c`` (eq. 1, 2; eq. 4a/4b with ``c = Psi(f)``, eq. 5) asks for
local contact forces ``v = (v_1, ..., v_k)``, ``v_i = (f.s_i, f.t_i, f.n_i)``, with

    A v = b(c),    v_i in K_i = {|(v_s, v_t)| <= m_i v_n},

where ``A`` (6, 3k) stacks the force rows ``sum_i f_i`` and the torque rows ``sum_i p_i x f_i``
(positions ``p_i`` centred on the contacts' centroid and divided by the stance's size, forces for
unit weight) and ``b = (0, 0, 1, c_y, -c_x, 0)``. :func:`poise.equilibrium` returns the balancing
forces of least norm, the solution of

    minimize |v|^2 / 2   subject to   A v = b,  v in K.                       (P)

Its Lagrange dual is the unconstrained, concave, once-differentiable problem in ``y`` (6,)

    maximize  phi(y) = b . y - |Pi_K(A^T y)|^2 / 2,                          (D)

with gradient ``b - A Pi_K(A^T y)`` and generalized Hessian ``-A J A^T`` (``J`` the Jacobian of the
projection ``Pi_K`` onto the cones, closed form per contact). Damped Newton on (D), vectorized over
many problems, converges in a handful of steps where (P) is strictly feasible, and each iterate
carries its own certificate, checked exactly:

* **feasible**: ``v = Pi_K(A^T y)`` is in the cones by construction; it is accepted when
  ``|A v - b|_inf <= BALANCE_TOL``. At the optimum it is (P)'s unique least-norm solution.
* **infeasible** (Farkas): a ``y`` with ``b . y > 0`` and every ``(A^T y)_i`` strictly inside the
  polar cone ``K_i° = {g : g_n + m_i |g_t| <= 0}`` proves that no ``v`` exists, since then
  ``0 < b . y = v . A^T y <= 0``. It is accepted only with margins far above the rounding of
  ``A^T y``. Where (P) is infeasible, (D) is unbounded and the iterates run out along such rays.

A problem certified neither way within :data:`MAX_ITER` steps (a CoM within about 1e-9 of the
region's boundary, where neither certificate has room) is reported ``UNKNOWN``; the caller then
asks Clarabel. The cone coefficients ``m_i`` may be 0 (frictionless: the cone is the normal ray)
or ``inf`` (the half-space ``v_n >= 0``): :mod:`poise.friction` uses both ends.
"""

from __future__ import annotations

import numpy as np

FEASIBLE, INFEASIBLE, UNKNOWN = 1, 0, -1

#: Accept a witness when the largest balance residual (unit weight, unit stance size) is below this.
BALANCE_TOL = 1e-13
#: Newton steps before a problem is handed back as UNKNOWN.
MAX_ITER = 40
#: Relative margins of a Farkas certificate (far above the rounding of ``A^T y``, about 1e-15).
CERT_MARGIN = 1e-11

_ARMIJO = 1e-4


def plain_rows(points: np.ndarray, normals: np.ndarray, tan_s: np.ndarray, tan_t: np.ndarray):
    """The balance rows ``A`` of point contacts, vectorized over stances (normalized units).

    The same maps as :class:`poise._conic.ForceModel` (``force_rows``, ``torque_rows`` for the
    exact cones; a test checks that they agree), built for a stack of stances at once.

    Parameters
    ----------
    points, normals, tan_s, tan_t : ndarray, shape (n, k, 3)
        Contact positions [m], unit normals and tangents ``s, t`` (``s x t = n``).

    Returns
    -------
    A : ndarray, shape (n, 6, 3k)
        Rows ``sum_i f_i`` (3) and ``sum_i p_i x f_i`` (3) acting on local forces.
    center : ndarray, shape (n, 3)
        The contacts' centroids [m].
    length : ndarray, shape (n,)
        Stance sizes [m] (:attr:`poise.Contacts.scale`).
    """
    n, k = points.shape[:2]
    center = points.mean(axis=1)
    if k > 1:
        ext = np.ptp(points[:, :, :2], axis=1).max(axis=1)
        length = np.where(ext > 0, ext, 1.0)
    else:
        length = np.ones(n)
    p = (points - center[:, None, :]) / length[:, None, None]
    blocks = np.empty((n, k, 6, 3))
    px, py, pz = p[..., 0, None], p[..., 1, None], p[..., 2, None]
    for j, col in enumerate((tan_s, tan_t, normals)):  # local axis j: world column s, t or n
        blocks[:, :, :3, j] = col
        cx, cy, cz = col[..., 0:1], col[..., 1:2], col[..., 2:3]
        blocks[:, :, 3:, j] = np.concatenate([py * cz - pz * cy, pz * cx - px * cz, px * cy - py * cx], axis=-1)
    a = np.transpose(blocks, (0, 2, 1, 3)).reshape(n, 6, 3 * k)
    return a, center, length


def project(w: np.ndarray, m: np.ndarray):
    """Projection onto the cones ``K_i`` and its Jacobian.

    Parameters
    ----------
    w : ndarray, shape (..., k, 3)
        Points in the local frames ``(s, t, n)``.
    m : ndarray, shape (..., k)
        Cone coefficients ``>= 0``, ``inf`` for the half-space ``v_n >= 0``.

    Returns
    -------
    p : ndarray, shape (..., k, 3)
        ``Pi_K(w)``.
    jac : ndarray, shape (..., k, 3, 3)
        A generalized Jacobian of the projection (symmetric, positive semidefinite).
    """
    t = w[..., :2]
    nrm = w[..., 2]
    r = np.hypot(t[..., 0], t[..., 1])
    finite = np.isfinite(m)
    mf = np.where(finite, m, 0.0)
    inside = (r <= mf * nrm) & (nrm >= 0) & finite
    polar = (mf * r <= -nrm) & finite
    edge = finite & ~inside & ~polar
    denom = 1.0 + mf * mf
    alpha = (mf * r + nrm) / denom
    safe_r = np.where(r > 0, r, 1.0)
    th = t / safe_r[..., None]
    p = np.zeros_like(w)
    p[..., :2] = np.where(edge[..., None], (alpha * mf)[..., None] * th, 0.0)
    p[..., 2] = np.where(edge, alpha, 0.0)
    p = np.where(inside[..., None], w, p)
    # half-spaces (m = inf): tangential part free, normal part clipped
    half = ~finite
    if half.any():
        p[..., :2] = np.where(half[..., None], t, p[..., :2])
        p[..., 2] = np.where(half, np.maximum(nrm, 0.0), p[..., 2])
    u = np.concatenate([mf[..., None] * th, np.ones_like(r)[..., None]], axis=-1) / np.sqrt(denom)[..., None]
    jac = u[..., :, None] * u[..., None, :]
    curv = np.where(edge & (r > 0), alpha * mf / safe_r, 0.0)
    jac[..., :2, :2] += curv[..., None, None] * (np.eye(2) - th[..., :, None] * th[..., None, :])
    jac = np.where(edge[..., None, None], jac, 0.0)
    jac = np.where(inside[..., None, None], np.eye(3), jac)
    if half.any():
        hj = np.zeros(jac.shape)
        hj[..., 0, 0] = hj[..., 1, 1] = 1.0
        hj[..., 2, 2] = (nrm > 0).astype(float)
        jac = np.where(half[..., None, None], hj, jac)
    return p, jac


def _farkas(a: np.ndarray, b: np.ndarray, y: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Whether each ``y`` (n, 6) is a strict Farkas certificate of infeasibility (see the module doc)."""
    return _farkas_b(b, y) & _farkas_polar(a, y, m)


def _farkas_b(b: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The CoM part of :func:`_farkas`: ``b . y`` (n,) above its margin (b, y of shape (n, 6))."""
    by = np.einsum("ij,ij->i", b, y)
    return by > CERT_MARGIN * np.abs(b).max(axis=1) * np.abs(y).max(axis=1)


def _farkas_polar(a: np.ndarray, y: np.ndarray, m: np.ndarray) -> np.ndarray:
    """The stance part of :func:`_farkas`: every ``(A^T y)_i`` inside its polar cone with margin.

    ``a`` (n, 6, 3k), ``y`` (n, 6), ``m`` (n, k); returns (n,) of bool. It does not depend on the
    CoM: a ``y`` that passes it certifies every CoM whose ``b`` passes :func:`_farkas_b`.
    """
    n, k = m.shape
    g = np.matmul(y[:, None, :], a)[:, 0, :].reshape(n, k, 3)
    scale = np.abs(y).max(axis=1) * np.abs(a).max(axis=(1, 2))
    gt = np.hypot(g[..., 0], g[..., 1])
    finite = np.isfinite(m)
    slack = np.where(finite, -(g[..., 2] + np.where(finite, m, 0.0) * gt), np.where(gt == 0, -g[..., 2], -np.inf))
    # infinite m: the polar of the half-space is the ray g_t = 0, g_n <= 0; the rows are then
    # checked exactly only when g_t vanishes, which never happens in floating point: treat as no
    # certificate unless it is exactly zero.
    return slack.min(axis=1) > CERT_MARGIN * scale


def solve(a: np.ndarray, b: np.ndarray, m: np.ndarray, *, y0: np.ndarray | None = None, max_iter: int = MAX_ITER,
          max_halvings: int = 30, y_big: float = np.inf):
    """Damped semismooth Newton on (D) for a batch of problems.

    Parameters
    ----------
    a : ndarray, shape (n, 6, 3k)
        Balance rows (full row rank; :func:`plain_rows`).
    b : ndarray, shape (n, 6)
        Right-hand sides ``(0, 0, 1, c_y, -c_x, 0)`` (normalized CoMs).
    m : ndarray, shape (n, k)
        Cone coefficients (``mu_i``, possibly scaled, 0 or ``inf``).
    y0 : ndarray, shape (n, 6), optional
        Warm start; default ``(A A^T)^{-1} b`` (the unconstrained least-norm multipliers).
    max_iter, max_halvings : int
        Newton steps, and halvings of a step in its line search.
    y_big : float or ndarray of shape (n,)
        Give up on a problem (UNKNOWN) once ``|y|_inf`` exceeds this: the dual running out along a
        ray, a sign of infeasibility better settled by :func:`certify`.

    Returns
    -------
    status : ndarray of int, shape (n,)
        :data:`FEASIBLE`, :data:`INFEASIBLE` or :data:`UNKNOWN`.
    v : ndarray, shape (n, k, 3)
        Local witness forces (unit weight) where feasible, else NaN.
    y : ndarray, shape (n, 6)
        The last dual iterate (a Farkas certificate where infeasible).
    """
    n, _, nv = a.shape
    k = nv // 3
    status = np.full(n, UNKNOWN, dtype=int)
    v_out = np.full((n, k, 3), np.nan)
    if y0 is None:
        y = least_norm_dual(a, b)
    else:
        y = np.array(y0, dtype=float)
    y_out = y.copy()
    y_big = np.broadcast_to(np.asarray(y_big, dtype=float), (n,))  # (a bound per problem, or one for all)
    idx = np.arange(n)
    eye6 = np.eye(6)
    for _ in range(max_iter):
        if not len(idx):
            break
        aa, bb, mm = a[idx], b[idx], m[idx]
        at = np.swapaxes(aa, 1, 2)
        w = np.matmul(at, y[:, :, None])[..., 0].reshape(len(idx), k, 3)
        p, jac = project(w, mm)
        pv = p.reshape(len(idx), nv)
        grad = bb - np.matmul(aa, pv[:, :, None])[..., 0]
        done = np.abs(grad).max(axis=1) <= BALANCE_TOL
        cert = ~done & _farkas(aa, bb, y, mm)
        if done.any():
            status[idx[done]] = FEASIBLE
            v_out[idx[done]] = p[done]
        if cert.any():
            status[idx[cert]] = INFEASIBLE
        y_out[idx] = y
        keep = ~(done | cert) & (np.abs(y).max(axis=1) <= y_big[idx])
        if not keep.all():
            idx, y, aa, bb, mm, at, p, jac, pv, grad = (
                idx[keep], y[keep], aa[keep], bb[keep], mm[keep], at[keep], p[keep], jac[keep], pv[keep], grad[keep])
            if not len(idx):
                break
        nn = len(idx)
        # generalized Hessian A J A^T (block diagonal J), regularized where J is singular
        ab = aa.reshape(nn, 6, k, 3).transpose(0, 2, 1, 3)  # (nn, k, 6, 3)
        mj = np.matmul(ab, jac)  # (nn, k, 6, 3)
        hess = np.einsum("nkab,nkcb->nac", mj, ab)
        tr = np.trace(hess, axis1=1, axis2=2)
        hess = hess + (1e-13 * (1.0 + tr))[:, None, None] * eye6
        step = np.linalg.solve(hess, grad[..., None])[..., 0]
        # keep steps bounded where phi is locally linear (all forces zero)
        big = np.abs(step).max(axis=1) / (1.0 + np.abs(y).max(axis=1))
        step = step * np.minimum(1.0, 1e3 / np.maximum(big, 1e-300))[:, None]
        phi0 = np.einsum("ij,ij->i", bb, y) - 0.5 * np.einsum("ij,ij->i", pv, pv)
        slope = np.einsum("ij,ij->i", grad, step)
        tstep = np.ones(nn)
        pending = np.ones(nn, dtype=bool)
        for _ls in range(max_halvings):
            yt = y[pending] + tstep[pending, None] * step[pending]
            wt = np.matmul(at[pending], yt[:, :, None])[..., 0].reshape(len(yt), k, 3)
            pt, _ = _project_only(wt, mm[pending])
            pvt = pt.reshape(len(yt), nv)
            phit = np.einsum("ij,ij->i", bb[pending], yt) - 0.5 * np.einsum("ij,ij->i", pvt, pvt)
            ok = phit >= phi0[pending] + _ARMIJO * tstep[pending] * slope[pending] - 1e-15 * np.abs(phi0[pending])
            sel = np.flatnonzero(pending)
            pending[sel[ok]] = False
            if not pending.any():
                break
            tstep[pending] *= 0.5
        y = y + tstep[:, None] * step
    if len(idx):
        y_out[idx] = y
    return status, v_out, y_out


def _project_only(w, m):
    """:func:`project` without the Jacobian (line searches)."""
    t = w[..., :2]
    nrm = w[..., 2]
    r = np.hypot(t[..., 0], t[..., 1])
    finite = np.isfinite(m)
    mf = np.where(finite, m, 0.0)
    inside = (r <= mf * nrm) & (nrm >= 0) & finite
    polar = (mf * r <= -nrm) & finite
    edge = finite & ~inside & ~polar
    alpha = (mf * r + nrm) / (1.0 + mf * mf)
    safe_r = np.where(r > 0, r, 1.0)
    p = np.zeros_like(w)
    p[..., :2] = np.where(edge[..., None], (alpha * mf / safe_r)[..., None] * t, 0.0)
    p[..., 2] = np.where(edge, alpha, 0.0)
    p = np.where(inside[..., None], w, p)
    half = ~finite
    if half.any():
        p[..., :2] = np.where(half[..., None], t, p[..., :2])
        p[..., 2] = np.where(half, np.maximum(nrm, 0.0), p[..., 2])
    return p, None


def certify(a: np.ndarray, b: np.ndarray, m: np.ndarray, y0: np.ndarray, *, max_iter: int = 30, max_halvings: int = 30):
    """Search for strict Farkas certificates of infeasibility, starting from ``y0`` (n, 6).

    Minimizes the convex, piecewise quadratic ``psi(y) = |Pi_K(A^T y + delta E)|^2 / 2`` over the
    hyperplane ``b . y = 1`` (``E`` stacks the local normals ``(0, 0, 1)``), by damped Newton in
    the hyperplane's coordinates. ``psi = 0`` exactly where every ``(A^T y)_i`` is inside its
    polar cone with margin ``delta``: a certificate, which :func:`_farkas` then checks. ``delta``
    is ``1e-9 |A| |y|`` (updated at every step), a hundred times the margin the check demands.

    Returns
    -------
    ok : ndarray of bool, shape (n,)
    y : ndarray, shape (n, 6)
    """
    n, _, nv = a.shape
    k = nv // 3
    ok = np.zeros(n, dtype=bool)
    by = np.einsum("ij,ij->i", b, y0)
    bb2 = np.einsum("ij,ij->i", b, b)
    y = np.where((by > 0)[:, None], y0 / np.where(by > 0, by, 1.0)[:, None], b / bb2[:, None])
    # orthonormal basis of b's orthogonal complement: rows 1..5 of V^T in the SVD of b
    _, _, vt = np.linalg.svd(b[:, None, :])
    nb = np.swapaxes(vt[:, 1:, :], 1, 2)  # (n, 6, 5)
    amax = np.abs(a).max(axis=(1, 2))
    shift = np.zeros((n, k, 3))
    y_out = y.copy()
    idx = np.arange(n)
    eye5 = np.eye(5)
    for _ in range(max_iter):
        if not len(idx):
            break
        aa, mm, nn_ = a[idx], m[idx], nb[idx]
        at = np.swapaxes(aa, 1, 2)
        # the margin follows |y| (the certificate's scale), a hundred times what _farkas demands
        shift[idx, :, 2] = (1e-9 * amax[idx] * np.maximum(1.0, np.abs(y).max(axis=1)))[:, None]
        w = np.matmul(at, y[:, :, None])[..., 0].reshape(len(idx), k, 3) + shift[idx]
        p, jac = project(w, mm)
        good = _farkas(aa, b[idx], y, mm)
        ok[idx[good]] = True
        y_out[idx] = y
        keep = ~good
        idx, y, aa, mm, nn_, at, p, jac = idx[keep], y[keep], aa[keep], mm[keep], nn_[keep], at[keep], p[keep], jac[keep]
        if not len(idx):
            break
        cnt = len(idx)
        an = np.matmul(np.swapaxes(nn_, 1, 2), aa)  # (cnt, 5, 3k)
        pv = p.reshape(cnt, nv)
        grad = np.matmul(an, pv[:, :, None])[..., 0]
        ab = an.reshape(cnt, 5, k, 3).transpose(0, 2, 1, 3)
        hess = np.einsum("nkab,nkcb->nac", np.matmul(ab, jac), ab)
        tr = np.trace(hess, axis1=1, axis2=2)
        hess = hess + (1e-12 * (1.0 + tr))[:, None, None] * eye5
        dz = -np.linalg.solve(hess, grad[..., None])[..., 0]
        step = np.matmul(nn_, dz[:, :, None])[..., 0]
        psi0 = 0.5 * np.einsum("ij,ij->i", pv, pv)
        slope = np.einsum("ij,ij->i", grad, dz)
        tstep = np.ones(cnt)
        pending = np.ones(cnt, dtype=bool)
        for _ls in range(max_halvings):
            yt = y[pending] + tstep[pending, None] * step[pending]
            wt = np.matmul(at[pending], yt[:, :, None])[..., 0].reshape(len(yt), k, 3) + shift[idx[pending]]
            pt, _ = _project_only(wt, mm[pending])
            pvt = pt.reshape(len(yt), nv)
            psit = 0.5 * np.einsum("ij,ij->i", pvt, pvt)
            good_ls = psit <= psi0[pending] + _ARMIJO * tstep[pending] * slope[pending]
            sel = np.flatnonzero(pending)
            pending[sel[good_ls]] = False
            if not pending.any():
                break
            tstep[pending] *= 0.5
        y = y + tstep[:, None] * step
    if len(idx):
        y_out[idx] = y
    return ok, y_out


def least_norm_dual(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The first dual iterate of every problem: ``(A A^T)^-1 b`` (the dual of the least-norm forces
    that balance ``b``), or ``b`` itself where ``A A^T`` is singular, as in the compiled kernel
    (:mod:`poise._dual_kernel`).

    Parameters
    ----------
    a : ndarray, shape (n, 6, 3k)
        Balance rows of each problem (eq. 1).
    b : ndarray, shape (n, 6)
        Right-hand sides (unit weight).

    Returns
    -------
    ndarray, shape (n, 6)

    Contacts collinear up to the rounding of their coordinates far from the origin can make
    ``A A^T`` exactly singular in floating point; one such problem must not fail the batch (numpy's
    batched solve raises for all), so the batch is then solved problem by problem.
    """
    aat = np.matmul(a, np.swapaxes(a, 1, 2))
    try:
        return np.linalg.solve(aat, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        y = np.array(b, dtype=float)
        for j in range(len(y)):
            try:
                y[j] = np.linalg.solve(aat[j], b[j])
            except np.linalg.LinAlgError:
                pass  # (singular: start from b, as the kernel does)
        return y


#: A dual iterate this many times larger than the first (after the first Newton steps) is taken as
#: running off along a Farkas ray: the infeasibility certificate is sought at once (else Newton
#: goes on first: on wide stances feasible CoMs near the boundary often need 6-25 steps).
RUN_OFF = 1e3


def decide(a: np.ndarray, b: np.ndarray, m: np.ndarray):
    """Point tests for a batch: :func:`solve` briefly, more :func:`solve` steps where the dual
    has not run off, :func:`certify` what is left, then :func:`solve` again, warm, for what none
    settled.

    Parameters and returns as :func:`solve` (``y`` is a Farkas certificate where INFEASIBLE).
    """
    y0 = least_norm_dual(a, b)
    status, v, y = solve(a, b, m, y0=y0, max_iter=5, max_halvings=4, y_big=1e8)
    # undecided with a dual that has not run off (infeasible problems send it out along a Farkas
    # ray within a few steps): most likely converging, so more Newton steps come first
    left = np.flatnonzero(status == UNKNOWN)
    slow = left[np.abs(y[left]).max(axis=1) <= RUN_OFF * np.maximum(np.abs(y0[left]).max(axis=1), 1.0)]
    if len(slow):
        big = 10 * RUN_OFF * np.maximum(np.abs(y0[slow]).max(axis=1), 1.0)  # (per problem)
        s1, v1, y1 = solve(a[slow], b[slow], m[slow], y0=y[slow], max_iter=20, max_halvings=4, y_big=big)
        status[slow], v[slow], y[slow] = s1, v1, y1
    left = np.flatnonzero(status == UNKNOWN)
    if len(left):
        ok, yc = certify(a[left], b[left], m[left], y[left], max_iter=100, max_halvings=30)
        status[left[ok]] = INFEASIBLE
        y[left[ok]] = yc[ok]
        left = left[~ok]
    if len(left):
        s2, v2, y2 = solve(a[left], b[left], m[left], y0=y[left], max_iter=MAX_ITER)
        status[left], v[left], y[left] = s2, v2, y2
    return status, v, y


def point_tests(a_stack: np.ndarray, which: np.ndarray, b: np.ndarray, m: np.ndarray, *, compiled: bool | None = None):
    """:func:`decide` for problems that share rows: problem ``j`` has rows ``a_stack[which[j]]``.

    Uses the compiled kernel of :mod:`poise._dual_kernel` when numba is available: with
    ``compiled=True`` loaded (or compiled) now; with ``None`` once it pays (:func:`poise._jit.lazy`);
    else, and with ``False``, the numpy route.

    Parameters
    ----------
    a_stack : ndarray, shape (s, 6, 3k)
    which : ndarray of int, shape (n,)
    b : ndarray, shape (n, 6)
    m : ndarray, shape (n, k)

    Returns
    -------
    status (n,), v (n, k, 3), y (n, 6)
    """
    n, nv = len(b), a_stack.shape[2]
    fn = None
    if compiled is not False:
        from . import _dual_kernel
        from ._jit import lazy

        fn = _dual_kernel.kernel() if compiled else lazy(_dual_kernel._STATE, _dual_kernel.kernel)
    if fn is None:
        return decide(a_stack[which], b, m)
    status = np.empty(n, dtype=np.int64)
    v = np.empty((n, nv))
    y = np.empty((n, 6))
    fn(np.ascontiguousarray(a_stack, dtype=float), np.ascontiguousarray(which, dtype=np.int64),
       np.ascontiguousarray(b, dtype=float), np.ascontiguousarray(m, dtype=float), status, v, y)
    return status, v.reshape(n, nv // 3, 3), y


#: :func:`screened_tests`: the first block's size (decided without a screen; its certificates seed
#: the cache), the growth of later blocks, and the most certificates kept.
SCREEN_FIRST = 16
SCREEN_GROWTH = 2
SCREEN_CACHE = 512
#: How many of the most useful certificates are tried on a whole block before the rest.
_SCREEN_FRONT = 16


def screened_tests(a: np.ndarray, b: np.ndarray, m: np.ndarray, *, compiled: bool | None = None,
                   first: int = SCREEN_FIRST, growth: int = SCREEN_GROWTH, cache: int = SCREEN_CACHE):
    """:func:`point_tests` for many CoMs of ONE stance, screened by the certificates found so far.

    The rows ``A`` and the cones are the stance's; only ``b = b(c)`` depends on the CoM, affinely
    (eq. 4a/4b with ``c = Psi(f)``, eq. 5). So the stance part of a strict Farkas certificate
    ``y`` (:func:`_farkas_polar`: every ``(A^T y)_i`` strictly inside its polar cone) holds for
    every CoM at once, and ``y`` proves infeasible every CoM ``c'`` with ``b(c') . y`` above the
    margin (:func:`_farkas_b`): each certificate is a certified outer half-plane
    ``c'_y y_3 - c'_x y_4 > -y_2 + margin`` of the CoM plane.

    The CoMs are taken in a fixed pseudo-random order (a sorted or gridded batch still seeds the
    cache from all over), in blocks: the first (``first`` points) is decided by
    :func:`point_tests`; each later one (``growth`` times larger) is first tested against every
    cached certificate with one matrix product, and only the CoMs none of them covers are decided
    by :func:`point_tests`, whose new certificates join the cache (the newest ``cache`` are kept).
    A screened CoM gets exactly what the route would report for an infeasible one: status
    :data:`INFEASIBLE`, NaN forces, and as ``y`` a certificate that passes :func:`_farkas` for its
    own ``b`` (both parts re-checked by the same numpy expressions, so the answer does not hinge on
    the matrix product's rounding). Feasible CoMs are decided one by one as before (their witness
    is the least-norm force set, which a combination of other CoMs' witnesses is not).

    Parameters
    ----------
    a : ndarray, shape (6, 3k)
        The stance's balance rows (:func:`plain_rows`).
    b : ndarray, shape (n, 6)
        Right-hand sides (normalized CoMs).
    m : ndarray, shape (k,)
        The stance's cone coefficients.
    compiled : bool or None
        As :func:`point_tests`.
    first, growth, cache : int
        The block schedule and the cache size (defaults :data:`SCREEN_FIRST`,
        :data:`SCREEN_GROWTH`, :data:`SCREEN_CACHE`).

    Returns
    -------
    status (n,), v (n, k, 3), y (n, 6), as :func:`point_tests`.
    """
    n, nv = len(b), a.shape[1]
    k = nv // 3
    a1 = np.ascontiguousarray(a[None], dtype=float)
    m1 = np.ascontiguousarray(m, dtype=float)
    status = np.empty(n, dtype=np.int64)
    v = np.full((n, k, 3), np.nan)
    y = np.empty((n, 6))
    order = np.random.default_rng(0).permutation(n) if n > first else np.arange(n)
    bmax = np.abs(b).max(axis=1)
    cols = np.flatnonzero(np.abs(b).max(axis=0) > 0) if n else np.zeros(0, dtype=int)  # (2, 3, 4 for b(c))
    certs = np.empty((0, 6))  # raw certificates (they passed _farkas_polar)
    unit = np.empty((0, 6))  # the same divided by |y|_inf, for the screen
    hits = np.empty(0, dtype=np.int64)  # CoMs each has covered (the most useful are tried first)
    start, size = 0, max(1, int(first))
    while start < n:
        idx = order[start : start + size]
        start += size
        size *= max(1, int(growth))
        if len(certs):
            # the few most useful certificates first, then all of them for what those left
            rank = np.argsort(-hits, kind="stable")
            for part in (rank[:_SCREEN_FRONT], rank[_SCREEN_FRONT:]):
                if not (len(part) and len(idx)):
                    continue
                # b . y / |y| > margin |b|, the CoM part of _farkas, for these y at once
                score = _products(b, idx, cols, unit[part])  # (block, part)
                best = np.argmax(score, axis=1)
                hit = score[np.arange(len(idx)), best] > CERT_MARGIN * bmax[idx]
                if hit.any():
                    cand = part[best[hit]]
                    hit[hit] = _farkas_b(b[idx[hit]], certs[cand])  # the exact check, as the route does it
                    cand = part[best[hit]]
                    status[idx[hit]] = INFEASIBLE
                    y[idx[hit]] = certs[cand]
                    np.add.at(hits, cand, 1)
                idx = idx[~hit]
        if not len(idx):
            continue
        st, vv, yy = point_tests(a1, np.zeros(len(idx), dtype=np.int64), b[idx], np.broadcast_to(m1, (len(idx), k)),
                                 compiled=compiled)
        status[idx], v[idx], y[idx] = st, vv, yy
        new = yy[st == INFEASIBLE]
        if len(new):
            new = new[_farkas_polar(np.broadcast_to(a1, (len(new), 6, nv)), new, np.broadcast_to(m1, (len(new), k)))]
            certs = np.concatenate([certs, new])
            unit = np.concatenate([unit, new / np.abs(new).max(axis=1)[:, None]])
            hits = np.concatenate([hits, np.ones(len(new), dtype=np.int64)])
            if len(certs) > cache:  # drop the least useful (among equals, the oldest)
                keep = np.sort(np.argsort(-hits[::-1], kind="stable")[:cache])
                keep = np.sort(len(certs) - 1 - keep)
                certs, unit, hits = certs[keep], unit[keep], hits[keep]
    return status, v, y


def _products(b: np.ndarray, idx: np.ndarray, cols: np.ndarray, u: np.ndarray) -> np.ndarray:
    """``b[idx] @ u.T`` (len(idx), len(u)) summed over the columns ``cols`` where ``b`` is not zero.

    Written out, because for these thin shapes a BLAS product was measured 10 times slower (median
    8 ms against 0.8 ms for 10,000 x 16 on two shared cores); its rounding does not matter, since
    each hit is re-checked by :func:`_farkas_b`.
    """
    out = np.zeros((len(idx), len(u)))
    for r in cols:
        out += b[idx, r][:, None] * u[None, :, r]
    return out
