"""The SSS dual system of :mod:`.sss` solved by Newton's method, batched (numpy) or point by point
(the compiled kernel of :mod:`._kernels`): evaluation, Jacobian blocks, force magnitudes (eq. 14),
the damped fallback and the forces' polish.

Split out of :mod:`.sss` (behaviour unchanged); :mod:`.sss` re-exports every name.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from . import _kernels

try:
    # np.einsum without ``optimize`` is this call behind a Python wrapper that costs about 0.8 us,
    # as much as the contraction itself at a few dozen points; the numpy route's Newton makes about
    # 160 per stance (the same results: the wrapper only forwards its arguments)
    from numpy._core.multiarray import c_einsum as _einsum
except ImportError:  # pragma: no cover (numpy < 2, or a numpy that moved it)
    _einsum = np.einsum

if TYPE_CHECKING:
    from .sss import Geometry


#: How often each fallback of the analytic route ran (see :func:`poise.boundary.fallback_counts`).
FALLBACKS: dict[str, int] = {}


def _count(key: str, n: int = 1) -> None:
    FALLBACKS[key] = FALLBACKS.get(key, 0) + n


#: Largest residual of eq. 4a-4b (unit weight, scaled stance) left at a point's forces unpolished.
_PRIMAL_TOL = 1e-12

# ---------------------------------------------------------------------------------------------
# continuation in the outward normal (the fast route)
# ---------------------------------------------------------------------------------------------
#: Most multiply-adds of one matrix product on the numpy route (OpenBLAS' threshold, 4 x 65536): a
#: larger product runs on all of OpenBLAS' threads, and where the machine's cores are busy (other
#: processes, or the caller's own threads) each such call waits for them -- a (40, 7) x (7, 4500)
#: product took 26 ms instead of 0.09 ms on a loaded two-core machine. :func:`_mm` splits larger
#: products by columns, so that the numpy route needs no thread pinning (OPENBLAS_NUM_THREADS=1).
_MM_WORK = 1 << 18

#: Batches of more points than this take their matrix products through :func:`_mm`.
_MM_SPLIT = 936

#: Batches of at least this many points take :func:`_core`'s product of the generators' matrix
#: (40 or 30 rows, 7 columns) by ``c_einsum`` instead of BLAS: OpenBLAS is slow on this shape (a
#: short inner dimension and few rows against many columns): on the 2-core test machine it took
#: 56 / 270 / 570 us at 300 / 1000 / 2000 points, einsum 37 / 100 / 290 us (and single-threaded,
#: so no splitting by :func:`_mm`); below about 150 points BLAS is faster.
_EINSUM_MIN = 160


def _mm(A, B):
    """``A @ B`` (A (m, k), B (k, n)) in column blocks of at most :data:`_MM_WORK` multiply-adds
    each (one BLAS thread per block: see :data:`_MM_WORK`)."""
    m, k = A.shape
    n = B.shape[1]
    step = max(1, _MM_WORK // (m * k))
    if n <= step:
        return A @ B
    out = np.empty((m, n))
    for a in range(0, n, step):
        np.matmul(A, B[:, a : a + step], out=out[:, a : a + step])
    return out


def _prep(geom: Geometry, theta):
    """What :func:`_core` needs of the normals ``theta`` (n,) alone, computed once per batch: the
    part ``(c.n, c.s, c.t)`` of the duals that does not depend on the state (``MP``'s columns of
    ``sin, cos``, (9, n)), ``(sin theta, cos theta)`` (2, n), then the geometry's constant matrices
    of :func:`_consts` from ``MP``'s state columns on (``WE`` with ``W0`` as a seventh column (40,
    7): the generators' constant part added inside the matrix product)."""
    sc = np.empty((2, len(theta)))
    np.sin(theta, out=sc[0])
    np.cos(theta, out=sc[1])
    MPsc, *mats = _consts(geom)
    mm = _mm if len(theta) > _MM_SPLIT else np.matmul
    return (mm(MPsc, sc), sc, *mats)


#: ``(geometry's matrices, their slices of :func:`_prep`)`` of the last geometry seen: a stance's
#: batches (five to twenty) share one geometry, so its slices are cut once, not per batch. (One
#: tuple, replaced whole: a thread reads either the old pair or the new one.)
_LAST_CONSTS: tuple = (None, None)


def _consts(geom: Geometry):
    """``MP``'s columns of ``sin, cos`` and of the state (contiguous, (9, 2) and (9, 4)), ``WE``
    with ``W0`` as a seventh column (40, 7), ``WK`` and ``MST`` of ``geom`` (cached for the last
    geometry seen)."""
    global _LAST_CONSTS
    mats = geom._mats or geom._build_mats()
    last = _LAST_CONSTS
    if last[0] is not mats:
        MP = mats[0]
        last = _LAST_CONSTS = (
            mats,
            (np.ascontiguousarray(MP[:, 4:]), np.ascontiguousarray(MP[:, :4]), np.concatenate([mats[3], mats[4]], axis=1),
             mats[5], mats[2]),
        )
    return last[1]


def _take(pre, idx):
    """:func:`_prep`'s output for the points ``idx`` of its batch."""
    C0, sc, *mats = pre
    return (C0[:, idx], sc[:, idx], *mats)


def _core(geom: Geometry, theta, y, *, jac: bool = True, dtheta: bool = False, pre=None):
    """The SSS dual system at normals ``theta`` (n,) and states ``y`` (n, 4), batched.

    Everything is a handful of numpy calls on all contacts and points at once (the cost at a few
    dozen points is numpy's per-call overhead): the dual components ``(c_k . n_k, c_k . s_k,
    c_k . t_k)`` are one product with ``geom.MP``, the generators ``u_k = n_k - mu_k c_t / |c_t|``
    (with their torque rows) one with ``geom.WE``; the cofactors of eq. 9's matrix give its
    determinant, its derivative and (their last component) the force magnitudes of eq. 14.
    ``pre`` is :func:`_prep` of ``theta`` (a batch iterating at fixed normals computes it once).

    Returns a dict with ``F`` (4, n), ``u`` (the generators' three components, each (3, n)), ``ctn``
    (3, n), ``K`` (3, 3, n) the cofactors ``q_{k+1} x q_{k+2}`` of eq. 9's columns ``q_k = (u_x, u_y,
    g)_k`` and, with ``jac``, the Jacobian blocks ``g`` (3, n), ``R`` (3, n), ``sJ`` (n,) and ``UC``
    (the cofactors ``u_{k+1} x u_{k+2}`` (3, 3, n) of the generators' matrix and its determinant
    (n,), for :func:`_solve_blocks`); with ``dtheta`` also ``Ft`` (4, n) = dF/dtheta.
    """
    n = len(theta)
    C0, sc, MPy, WEa, WK, MST = _prep(geom, theta) if pre is None else pre
    mm = _mm if n > _MM_SPLIT else np.matmul
    C = mm(MPy, y.T)  # (c.n, c.s, c.t) of the three duals, (9, n)
    C += C0
    sq = C[3:9] * C[3:9]
    ctn = np.sqrt(sq[:3] + sq[3:])
    inv = 1.0 / ctn
    rows = 40 if jac else 30
    PQ = np.empty((7, n))  # (p_k, q_k) = (c.s, c.t) / |c_t|, and a row of ones for W0
    np.multiply(C[3:9].reshape(2, 3, n), inv, out=PQ[:6].reshape(2, 3, n))
    PQ[6] = 1.0
    if n >= _EINSUM_MIN:  # (see :data:`_EINSUM_MIN`)
        VE = _einsum("ij,jn->in", WEa[:rows], PQ).reshape(rows // 5, 5, n)  # (component, contact, point)
    else:
        VE = np.matmul(WEa[:rows], PQ).reshape(rows // 5, 5, n)
    F = np.empty((4, n))
    np.subtract(C[0:3], geom.muc * ctn, out=F[:3])  # h_k = c_k . n_k - mu_k |c_k,t|
    # eq. 9 determinant: cofactors K_k = q_{k+1} x q_{k+2} (component, contact), det = q_0 . K_0
    if not jac:
        K = VE[1:4, 1:4] * VE[2:5, 2:5]
        K -= VE[2:5, 1:4] * VE[1:4, 2:5]
        F[3] = _einsum("cn,cn->n", VE[0:3, 0], K[:, 0])
        return {"F": F, "u": (VE[0, 0:3], VE[1, 0:3], VE[5, 0:3]), "ctn": ctn, "K": K, "VE": VE}
    # with the Jacobian, the same products over components 1..6 give K (rows 0-2) and the cofactors
    # of the generators' matrix U (rows 3-5, u_{k+1} x u_{k+2}: :func:`_solve_blocks`) together, and
    # one contraction both determinants (the same sums, in the same order, as one at a time)
    KC = VE[1:7, 1:4] * VE[2:8, 2:5]
    KC -= VE[2:8, 1:4] * VE[1:7, 2:5]
    K = KC[0:3]
    dets = _einsum("gcn,gcn->gn", VE[0:6, 0].reshape(2, 3, n), KC[:, 0].reshape(2, 3, n))
    F[3] = dets[0]
    out = {"F": F, "u": (VE[0, 0:3], VE[1, 0:3], VE[5, 0:3]), "ctn": ctn, "K": K, "VE": VE,
           "UC": (KC[3:6], dets[1])}
    # d det / d(p_k, q_k) = K_k . dq_k/d(p_k, q_k); through (p, q) = (c.s, c.t) / |c_t| and MP
    DP = mm(WK, K.reshape(9, n))
    p, q = PQ[:3], PQ[3:6]
    beta = DP[:3] * q
    beta -= DP[3:] * p
    beta *= inv
    A6 = (PQ[:6].reshape(2, 3, n)[::-1] * beta).reshape(6, n)  # (beta q, beta p)
    Rz = mm(MST, A6)  # d det / dZ, Z = (a, b, sin theta, cos theta)
    out["g"] = VE[2, 0:3]
    out["R"] = Rz[:3]
    out["sJ"] = Rz[3]
    out["_d"] = (sc, PQ, Rz)
    if dtheta:
        out["Ft"] = _core_dtheta(geom, out)
    return out


def _core_dtheta(geom: Geometry, o):
    """``dF/dtheta`` (4, n) at the states of a :func:`_core` result computed with ``jac``."""
    sc, PQ, Rz = o["_d"]
    dC = (_mm if sc.shape[1] > _MM_SPLIT else np.matmul)(geom.MPT, sc)
    Ft = np.empty((4, sc.shape[1]))
    w = PQ[:6] * dC[3:9]
    np.subtract(dC[0:3], geom.muc * (w[:3] + w[3:]), out=Ft[:3])
    Ft[3] = Rz[4] * sc[1] - Rz[5] * sc[0]
    return Ft


def _solve_blocks(o, rhs):
    """Solve ``J s = rhs`` (rhs (4, n)) with ``J = [[U, g], [R, sJ]]``, ``U`` rows ``u_k``.

    ``U^-1`` by its adjugate (columns ``u_{k+1} x u_{k+2}``), then the Schur complement. The
    factorization is kept in ``o``, so a second right-hand side costs a few products.
    """
    fac = o.get("fac")
    if fac is None:
        C, det = o["UC"]  # (component, contact, n) and det U, from :func:`_core`
        idet = 1.0 / det
        zg = _einsum("kn,ckn->cn", o["g"], C) * idet
        R = o["R"]
        iden = 1.0 / (o["sJ"] - _einsum("cn,cn->n", R, zg))
        fac = o["fac"] = (C, idet, zg, iden)
    C, idet, zg, iden = fac
    zf = _einsum("kn,ckn->cn", rhs[:3], C) * idet
    sb = (rhs[3] - _einsum("cn,cn->n", o["R"], zf)) * iden
    out = np.empty_like(rhs)
    np.subtract(zf, zg * sb, out=out[:3])
    out[3] = sb
    return out


def _lambda_core(geom, o):
    """Eq. 14 from :func:`_core`'s cofactors: the null vector of eq. 9's matrix (rows ``u_x, u_y,
    g``), scaled to ``sum lambda u_z = 1``. The cofactors' rows are the rows' cross products:
    ``u_x x u_y``, unless those two rows are nearly parallel, then the largest of the three."""
    ux, uy, uz = o["u"]
    K = o["K"]
    lam = K[2]
    nrm = _einsum("kn,kn->n", lam, lam)
    uu = o["VE"][0:2, 0:3]  # (u_x, u_y: both squared norms in one contraction)
    sq = _einsum("gkn,gkn->gn", uu, uu)
    ref = sq[0] * sq[1]
    weak = nrm < 1e-6 * ref
    if weak.any():  # rows u_x, u_y nearly parallel: use the row of torques too
        alt = [lam[:, weak], K[0][:, weak], K[1][:, weak]]
        norms = np.stack([(v * v).sum(0) for v in alt])
        best = np.argmax(norms, axis=0)
        lam = lam.copy()
        lam[:, weak] = np.choose(best, alt)  # (3, w) per choice
    with np.errstate(all="ignore"):
        return lam / _einsum("kn,kn->n", lam, uz)


def _eval(geom: Geometry, theta, y, want_theta=False):
    """Residuals ``F (n, 4)`` and dense Jacobian ``J (n, 4, 4)`` (for tests and single points)."""
    o = _core(geom, np.asarray(theta, dtype=float), np.asarray(y, dtype=float), dtheta=want_theta)
    ux, uy, uz = o["u"]
    n = len(theta)
    J = np.empty((n, 4, 4))
    J[:, :3, 0], J[:, :3, 1], J[:, :3, 2] = ux.T, uy.T, uz.T
    J[:, :3, 3] = o["g"].T
    J[:, 3, 0], J[:, 3, 1], J[:, 3, 2] = o["R"]
    J[:, 3, 3] = o["sJ"]
    u = np.stack([ux.T, uy.T, uz.T], axis=-1)
    if want_theta:
        return o["F"].T, J, u, o["ctn"].T, o["Ft"].T
    return o["F"].T, J, u, o["ctn"].T


def newton(geom: Geometry, theta, y0, *, iters: int = 30, ftol: float = 1e-13, full: bool = False):
    """Batched Newton on the SSS dual system at fixed normals.

    A point is accepted when its residual is below ``ftol``, or when its last Newton step was
    below ``1e-7`` (quadratic convergence puts the residual after it near ``1e-14``); either way
    the residual at the returned state is checked (``<= 100 ftol``, relaxed by ``1e-15 / |c_t|``
    where a dual ``c_k`` nearly vanishes: round-off in its direction limits the precision there)
    and the force magnitudes must be positive (eq. 14).

    Returns
    -------
    y : ndarray, shape (n, 4)
    ok : ndarray of bool, shape (n,)
    lam, u : (with ``full``) force magnitudes (3, n) and generators (3 arrays (3, n)) at ``y``.
    """
    theta = np.asarray(theta, dtype=float)
    y = np.array(y0, dtype=float, copy=True)
    n = len(theta)
    idx = np.arange(n)  # points still iterating
    done = np.zeros(n, dtype=bool)  # converged, or last step tiny: evaluated and tested at the end
    prev = np.full(n, np.inf)
    ok = np.zeros(n, dtype=bool)
    lam_out = np.full((3, n), np.nan)
    u_out = np.full((3, 3, n), np.nan)
    dy_out = np.full((n, 4), np.nan)
    y_base = y.copy()
    last = np.zeros_like(y)
    alpha = np.ones(n)
    with np.errstate(all="ignore"):
        for it in range(iters + 1):
            whole = len(idx) == n
            o = _core(geom, theta if whole else theta[idx], y if whole else y[idx])
            F = o["F"]
            res = np.abs(F).max(axis=0)
            conv = res <= np.maximum(ftol, 1e-16 / np.maximum(o["ctn"].min(axis=0), 1e-300))
            if whole and it < iters and not conv.any() and (res < prev).all():
                # the common first iterations: every point improves (and is finite), none is done
                step = _solve_blocks(o, F)
                st = step.T
                if np.isfinite(st).all() and not (np.abs(step).max(axis=0) <= 1e-7).any():
                    prev = res
                    y_base[:] = y
                    last[:] = st
                    alpha[:] = 1.0
                    y -= st
                    continue
            done[idx[conv]] = True
            act = ~conv
            # damped Newton: a step that does not reduce the residual is halved (from its base)
            worse = act & (~np.isfinite(res) | (res >= prev[idx]))
            if worse.any():
                wi = idx[worse]
                alpha[wi] *= 0.5
                y[wi] = y_base[wi] - alpha[wi, None] * last[wi]
            better = act & ~worse
            keep_w = worse & (alpha[idx] >= 1e-4)
            if not better.any() and not keep_w.any() or it == iters:
                break
            bi = idx[better]
            prev[bi] = res[better]
            step = _solve_blocks(o, F)[:, better]
            fin = np.isfinite(step).all(axis=0)
            if not fin.all():
                bi, step = bi[fin], step[:, fin]
            st = step.T
            y_base[bi] = y[bi]
            last[bi] = st
            alpha[bi] = 1.0
            y[bi] -= st
            small = np.abs(step).max(axis=0) <= 1e-7
            done[bi[small]] = True
            live = np.zeros(n, dtype=bool)
            live[bi[~small]] = True
            live[idx[keep_w]] = True
            idx = np.flatnonzero(live)  # sorted: all of them is the whole batch, in order
            if len(idx) == 0:
                break
        ci = np.flatnonzero(done)
        if len(ci):
            # the accepted states, evaluated once more (all at once): residual test, forces, slopes
            whole = len(ci) == n
            o = _core(geom, theta if whole else theta[ci], y if whole else y[ci], jac=full, dtheta=full)
            res = np.abs(o["F"]).max(axis=0)
            ctmin = o["ctn"].min(axis=0)
            lam = _lambda_core(geom, o)
            u = o["u"]
            # near the end of an arc one dual c_k vanishes and the generator u_k = n_k - mu c_t/|c_t|
            # carries round-off amplified by 1/|c_t|: the achievable residual grows accordingly
            floor = 100 * ftol + 1e-15 / np.maximum(ctmin, 1e-300)
            fin = np.isfinite(lam).all(axis=0)
            rough = (res > ftol) & (res <= floor) & fin
            if rough.any():
                pl, pu = _polish_primal(geom, lam[:, rough], tuple(a_[:, rough] for a_ in u))
                lam = lam.copy()
                lam[:, rough] = pl
                u = tuple(_put(a_, rough, b_) for a_, b_ in zip(u, pu))
                fin = np.isfinite(lam).all(axis=0)
            ok[ci] = (res <= floor) & fin & (lam > 0).all(axis=0) & (ctmin > 1e-10)
            if full and whole:
                return y, ok, lam, u, -_solve_blocks(o, o["Ft"]).T
            lam_out[:, ci] = lam
            for a_ in range(3):
                u_out[a_][:, ci] = u[a_]
            if full:  # dy/dtheta (the Hermite guesses of the next level)
                dy_out[ci] = -_solve_blocks(o, o["Ft"]).T
    if full:
        return y, ok, lam_out, (u_out[0], u_out[1], u_out[2]), dy_out
    return y, ok


def _polish_primal(geom, lam, u, iters: int = 4):
    """:func:`_polish_primal_np`, point by point in compiled code when the kernel is loaded."""
    fast = _kernels.polish_kernel()
    if fast is None:
        return _polish_primal_np(geom, lam, u, iters)
    m = lam.shape[1]
    uu = np.empty((3, 3, m))
    for a_ in range(3):
        uu[a_] = u[a_]
    lam_out, u_out = np.empty((3, m)), np.empty((3, 3, m))
    with np.errstate(all="ignore"):
        fast(geom.X, geom.N, geom.S, geom.T, geom.mu, np.ascontiguousarray(lam, dtype=float), uu, iters, lam_out, u_out)
    return lam_out, (u_out[0], u_out[1], u_out[2])


def _solve_each(A, b):
    """``A^-1 b`` for a batch ``A`` (m, 4, 4), ``b`` (m, 4), ``nan`` where ``A`` is singular.

    numpy's batched solve raises for the whole batch if one matrix is singular; then the batch is
    solved matrix by matrix and a singular one gives ``nan``, as the compiled
    :func:`._kernels._sss_polish` leaves a point whose ``J J^T`` is singular (its caller drops it).
    """
    try:
        return np.linalg.solve(A, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        x = np.full(b.shape, np.nan)
        for j in range(len(b)):
            try:
                x[j] = np.linalg.solve(A[j], b[j])
            except np.linalg.LinAlgError:
                pass  # (singular: nan, as the compiled kernel)
        return x


def _polish_primal_np(geom, lam, u, iters: int = 4):
    """Gauss-Newton on the forces ``lambda_i u_i(phi_i)`` so that eq. 4a-4b hold to round-off.

    Used where the dual residual is limited by conditioning (a vanishing ``c_k``): the
    minimum-norm steps in ``(phi, lambda)`` keep the forces on their cone boundaries and move
    the CoM by about that residual, so the point stays feasible and on the boundary to that
    precision. ``lam`` (3, m), ``u`` three (3, m) arrays; returns the polished pair.
    """
    X, N, S, T, mu = geom.X, geom.N, geom.S, geom.T, geom.mu
    ux, uy, uz = u
    uu = np.stack([ux, uy, uz], axis=-1)  # (3, m, 3)
    phi = np.arctan2(np.einsum("imk,ik->im", uu, T), np.einsum("imk,ik->im", uu, S))  # (3, m)
    lam = lam.copy()
    for _ in range(iters):
        c, s_ = np.cos(phi)[..., None], np.sin(phi)[..., None]
        U = N[:, None, :] + mu[:, None, None] * (c * S[:, None, :] + s_ * T[:, None, :])  # (3, m, 3)
        dU = mu[:, None, None] * (-s_ * S[:, None, :] + c * T[:, None, :])
        g = X[:, None, 0] * U[..., 1] - X[:, None, 1] * U[..., 0]
        dg = X[:, None, 0] * dU[..., 1] - X[:, None, 1] * dU[..., 0]
        r = np.concatenate([(lam[..., None] * U).sum(0), (lam * g).sum(0)[:, None]], axis=1)  # (m, 4)
        r[:, 2] -= 1.0
        J = np.concatenate(
            [
                np.concatenate([U, g[..., None]], axis=-1),
                np.concatenate([lam[..., None] * dU, (lam * dg)[..., None]], axis=-1),
            ],
            axis=0,
        )  # (6, m, 4): d r / d (lam_1..3, phi_1..3)
        J = np.transpose(J, (1, 2, 0))  # (m, 4, 6)
        step = np.einsum("mij,mi->mj", J, _solve_each(J @ np.transpose(J, (0, 2, 1)), r))
        lam -= step[:, :3].T
        phi -= step[:, 3:].T
    c, s_ = np.cos(phi)[..., None], np.sin(phi)[..., None]
    U = N[:, None, :] + mu[:, None, None] * (c * S[:, None, :] + s_ * T[:, None, :])
    return lam, (U[..., 0], U[..., 1], U[..., 2])


_NOLINK = np.zeros(0, dtype=np.int64)


def _batch(geom: Geometry, theta, guess, *, iters: int, ftol: float, slopes: bool, link=None):
    """Plain Newton on the SSS dual system from accurate guesses, no damping (see :func:`solve_batch`).

    With numba (:mod:`._kernels`) each point iterates on its own in compiled code; otherwise the
    whole batch takes the same full steps in numpy (no per-point bookkeeping: at a few dozen
    points numpy's per-call cost dominates) until every point has converged or diverged, a large
    batch until most have (:func:`_batch_np`).

    ``link`` (n,) (compiled route only; the numpy route solves every point from its guess) lets
    each point correct its guess by the errors of the one or two before it (see
    :func:`._kernels._sss_newton`).

    Returns ``(y (n, 4), ok (n,), lam (3, n), u (three (3, n) arrays), dy (n, 4) or None, pres (n,))``,
    ``pres`` the largest residual of eq. 4a-4b at the forces ``lam u`` (:func:`_primal_residual`).
    """
    theta = np.ascontiguousarray(theta, dtype=float)
    kern = _kernels.active()
    if kern is not None:
        y, ok, lam, u, dy, pres = kern(
            geom.X, geom.N, geom.S, geom.T, geom.mu, theta, np.ascontiguousarray(guess, dtype=float), iters, ftol, slopes,
            _NOLINK if link is None else np.ascontiguousarray(link, dtype=np.int64),
        )
        return y, ok, lam, (u[0], u[1], u[2]), (dy if slopes else None), pres
    y = np.array(guess, dtype=float, copy=True)
    with np.errstate(all="ignore"):
        y, res, ctmin, lam, u, dy = _batch_np(geom, theta, y, iters=iters, ftol=ftol, slopes=slopes)
        # (nan forces compare False; points that stopped on the relaxed test are left to the
        # caller's fallback, which polishes their forces)
        ok = (res <= ftol) & (lam > 0).all(axis=0) & (ctmin > 1e-10)
    return y, ok, lam, u, dy, _primal_residual(geom, lam, u)


_ROUGH_STEPS = True

#: Batches larger than this are split by :func:`_batch_np` once most of their points have
#: converged: the rest iterate on their own.
_COMPACT_MIN = 256


def _batch_np(geom: Geometry, theta, y, *, iters: int, ftol: float, slopes: bool, pre=None):
    """The numpy route of :func:`_batch`: full Newton steps on the whole batch (``y`` (n, 4),
    updated in place) until every point has converged (residual below ``ftol``, relaxed by
    ``1e-16 / |c_t|``) or is not finite, or ``iters`` steps are done.

    A batch of more than :data:`_COMPACT_MIN` points (a dense level: hundreds or thousands) stops
    iterating as a whole once at least half of its points have converged (most need one step from
    their Hermite guesses): the forces of the whole batch are read off that evaluation at once, and
    the points still above the tolerance continue as a batch of their own (recursively), so the
    few near an arc's end that need two or three more steps cost numpy calls on a handful of
    points, not on the whole batch, and no point's results are gathered and scattered at every
    step. After its first step a batch is evaluated without the Jacobian (the forces need none; the
    rest of a large batch are evaluated again, with it, as a batch of their own, a small batch that
    has to step again is), unless ``slopes``: the same states and forces, one evaluation costing
    about half of one with the Jacobian.

    Returns ``(y, res, ctmin, lam, u, dy)``: the states, their residuals (n,), smallest ``|c_t|``
    (n,), force magnitudes (3, n) and generators (three (3, n)) at the states, and ``dy/dtheta``
    (n, 4) with ``slopes`` (else None). ``pre``: :func:`_prep` of ``theta``, if already known.
    """
    n = len(theta)
    if pre is None:
        pre = _prep(geom, theta)
    rest = None
    small = n <= _COMPACT_MIN  # (a small batch steps as a whole until every point stops)
    stepped = True  # whether the rest still need this evaluation's step (see ``lazy``)
    for it in range(iters + 1):
        last = it == iters
        # after the first step most points have converged: evaluate without the Jacobian, which
        # only the rest of a large batch (evaluated again on their own) or a further step need (a
        # small batch's rest batches mostly stop there; a step costs one more evaluation)
        lazy = it > 0 and not slopes
        o = _core(geom, theta, y, jac=not (last or lazy) or slopes, pre=pre)
        F = o["F"]
        if small and not last:
            # the common case, in three numpy calls instead of ten: the worst residual is finite and
            # above both thresholds of every point (``ftol`` and the relaxed ``1e-16 / |c_t|`` at
            # the smallest ``|c_t|`` of the batch), so that point has not converged and the whole
            # batch steps again (the full test below would decide the same)
            rmax, ctg = float(np.abs(F).max()), float(o["ctn"].min())
            if ftol < rmax < math.inf and ctg > 0.0 and rmax > 1e-16 / ctg:
                if lazy:
                    o = _core(geom, theta, y, pre=pre)
                y -= _solve_blocks(o, F).T
                continue
        res = np.abs(F).max(axis=0)
        ctmin = o["ctn"].min(axis=0)
        stop = (res <= np.maximum(ftol, 1e-16 / ctmin)) | ~np.isfinite(res)
        if last or stop.all():
            break
        if n > _COMPACT_MIN and 2 * np.count_nonzero(stop) >= n:
            rest = np.flatnonzero(~stop)
            stepped = not lazy
            break
        if lazy:  # (most points did not converge after all: the whole batch steps again)
            o = _core(geom, theta, y, pre=pre)
        y -= _solve_blocks(o, F).T
    lam = _lambda_core(geom, o)
    u = o["u"]
    dy = -_solve_blocks(o, _core_dtheta(geom, o)).T if slopes else None
    if rest is not None:
        if stepped:
            y_r, left = y[rest] - _solve_blocks(o, F)[:, rest].T, iters - it - 1
        else:
            y_r, left = y[rest], iters - it
        y_r, res_r, ct_r, lam_r, u_r, dy_r = _batch_np(
            geom, theta[rest], y_r, iters=left, ftol=ftol, slopes=slopes, pre=_take(pre, rest)
        )
        y[rest], res[rest], ctmin[rest], lam[:, rest] = y_r, res_r, ct_r, lam_r
        for a_, b_ in zip(u, u_r):
            a_[:, rest] = b_
        if slopes:
            dy[rest] = dy_r
    return y, res, ctmin, lam, u, dy


def _primal_residual(geom: Geometry, lam, u):
    """Largest residual of eq. 4a-4b (force balance for unit weight, vertical torque) at the forces
    ``lam_k u_k``; ``lam`` (3, n), ``u`` three (3, n) arrays. Shape (n,)."""
    ux, uy, uz = u
    g = geom.X[:, 0:1] * uy - geom.X[:, 1:2] * ux
    # (the four rows' sums over the contacts in one call; each adds its three terms in order, as
    # a (3, n) array's sum over its first axis does)
    r = np.stack([ux, uy, uz, g])
    r *= lam
    s = r.sum(axis=1)
    s[2] -= 1.0
    return np.abs(s, out=s).max(axis=0)


def solve_batch(geom: Geometry, theta, guess, *, iters: int, slopes: bool, ftol: float = 1e-13):
    """Newton on the SSS dual system from accurate guesses, verified, with a robust fallback.

    The fast path of :func:`trace_arc`: :func:`_batch` takes at most ``iters`` full Newton steps
    per point, until the residual is below the acceptance level of :func:`newton` (``ftol``,
    relaxed by ``1e-16 / |c_t|`` where a dual ``c_k`` nearly vanishes). The last evaluation gives
    the forces and, with ``slopes``, ``dy/dtheta``. Points that fail the test (or whose forces are
    not positive, eq. 14) are solved again by the damped :func:`newton` from their guesses.

    Returns
    -------
    y : ndarray, shape (n, 4)
    ok : ndarray of bool, shape (n,)
    lam : ndarray, shape (3, n)
        Force magnitudes.
    u : tuple of three ndarray, shape (3, n)
        The generators' components.
    dy : ndarray, shape (n, 4), or None
        ``dy/dtheta`` with ``slopes`` (``nan`` where unknown).
    """
    y, ok, lam, u, dy, pres = _batch(geom, theta, guess, iters=iters, ftol=ftol, slopes=slopes)
    return repair(geom, theta, guess, y, ok, lam, u, dy, pres, ftol=ftol, slopes=slopes)


def repair(geom: Geometry, theta, guess, y, ok, lam, u, dy, pres, *, ftol: float, slopes: bool):
    """The fallbacks of :func:`solve_batch` on the output of :func:`_batch`: points that did not
    converge get more compiled steps, then the damped :func:`newton`; forces that hold eq. 4a-4b
    only to more than round-off are polished. Returns ``(y, ok, lam, u, dy)``."""
    if ok.all() and (pres <= _PRIMAL_TOL).all():
        return y, ok, lam, u, dy
    lam = lam.copy()
    u = tuple(a_.copy() for a_ in u)
    if not ok.all() and _kernels.active() is not None:
        # first a few more compiled steps from where the plain steps got to (cheap: the damped
        # numpy route below costs tens of numpy calls per step)
        bad = np.flatnonzero(~ok & np.isfinite(y).all(axis=1))
        if len(bad):
            _count("more_plain_steps")
            yb, okb, lb, ub, db, pb = _batch(geom, theta[bad], y[bad], iters=12, ftol=ftol, slopes=slopes)
            good = bad[okb]
            y[good], ok[good], lam[:, good], pres[good] = yb[okb], True, lb[:, okb], pb[okb]
            for a_, b_ in zip(u, ub):
                a_[:, good] = b_[:, okb]
            if slopes:
                dy[good] = db[okb]
    if not ok.all():
        theta = np.asarray(theta, dtype=float)
        # from where the plain steps got to (near an arc's end the last digits need a few more
        # steps), then, for what still fails, from the guesses
        for start in (y, np.asarray(guess, dtype=float)):
            bad = np.flatnonzero(~ok)
            if len(bad) == 0:
                break
            y0 = start[bad]
            fin = np.isfinite(y0).all(axis=1)
            bad, y0 = bad[fin], y0[fin]
            if len(bad) == 0:
                continue
            _count("damped_newton")
            _count("damped_newton_points", len(bad))
            yb, okb, lb, ub, db = newton(geom, theta[bad], y0, ftol=ftol, full=True)
            y[bad] = np.where(okb[:, None], yb, y[bad])
            ok[bad] = okb
            lam[:, bad] = lb
            for a_, b_ in zip(u, ub):
                a_[:, bad] = b_
            pres[bad] = _primal_residual(geom, lb, ub)
            if slopes:
                dy[bad] = db
    # The forces of eq. 14 hold eq. 1 to the dual residual times the conditioning of eq. 9's
    # rows: where that leaves more than round-off, polish them (they stay on their cones).
    rough = ok & ~(pres <= _PRIMAL_TOL)
    if rough.any() and _kernels.active() is None and _ROUGH_STEPS:
        # numpy route: first Newton steps to 1 % of ftol (the compiled kernel's dense level stops
        # there, see :func:`._kernels._sss_newton`'s ``link``): the forces of eq. 14 then hold eq.
        # 4a-4b to round-off on most such points, for a few numpy calls instead of the polish
        ri = np.flatnonzero(rough)
        _count("rough_steps")
        with np.errstate(all="ignore"):
            yr = y[ri].copy()
            yr, rr, cr, lr, ur, dr = _batch_np(geom, np.asarray(theta, dtype=float)[ri], yr, iters=2,
                                               ftol=0.01 * ftol, slopes=slopes)
            pr = _primal_residual(geom, lr, ur)
        good = (rr <= ftol) & (lr > 0).all(axis=0) & (cr > 1e-10) & (pr <= _PRIMAL_TOL)
        if slopes:
            good &= np.isfinite(dr).all(axis=1)
        gi = ri[good]
        if len(gi):
            y[gi], lam[:, gi], pres[gi] = yr[good], lr[:, good], pr[good]
            for a_, b_ in zip(u, ur):
                a_[:, gi] = b_[:, good]
            if slopes:
                dy[gi] = dr[good]
            rough[gi] = False
    if rough.any():
        _count("polish_forces")
        pl, pu = _polish_primal(geom, lam[:, rough], tuple(a_[:, rough] for a_ in u))
        lam[:, rough] = pl
        for a_, b_ in zip(u, pu):
            a_[:, rough] = b_
        ok[rough] = np.isfinite(pl).all(axis=0) & (pl > 0).all(axis=0)
    return y, ok, lam, u, dy


def _put(a, mask, b):
    a = a.copy()
    a[:, mask] = b
    return a


def _forces_xy(geom, lam, u):
    """CoM (eq. 5) ``(n, 2)`` and forces ``(n, 3, 3)`` of magnitudes ``lam`` (3, n) along ``u``."""
    n = lam.shape[1]
    f = np.empty((3, 3, n))  # (component, contact, point)
    for a_ in range(3):
        np.multiply(lam, u[a_], out=f[a_])
    xy = (_mm if n > _MM_SPLIT else np.matmul)(geom.MTAU, f.reshape(9, n)).T
    return xy, f.transpose(2, 1, 0)


def primal(geom: Geometry, theta, y):
    """Forces (eq. 14) and CoM (eq. 5) of converged SSS dual states.

    Returns
    -------
    xy : ndarray, shape (n, 2)
    forces : ndarray, shape (n, 3, 3)
    """
    o = _core(geom, np.asarray(theta, dtype=float), np.asarray(y, dtype=float), jac=False)
    return _forces_xy(geom, _lambda_core(geom, o), o["u"])


def _derivative(geom, theta, y):
    """``dy/dtheta`` on the SSS solution branch (implicit function theorem), shape (n, 4)."""
    if _kernels.active() is not None:
        return _batch(geom, theta, y, iters=0, ftol=np.inf, slopes=True)[4]
    with np.errstate(all="ignore"):
        o = _core(geom, np.asarray(theta, dtype=float), np.asarray(y, dtype=float), dtheta=True)
        return -_solve_blocks(o, o["Ft"]).T

