"""A dedicated support-query solver: batched Newton steps on the optimality conditions (private).

Between two support points whose contacts are in the same state (each lifting, sliding or
sticking), the support problem's optimum moves smoothly with the direction ``d``, and its
optimality conditions for a known active set are a square, smooth system:

* ``y`` (4,): the multipliers of eq. 4a, 4b. Contact ``i``'s dual vector, in its local frame, is
  ``g_i = B_i^T y - c_i`` (``B_i`` its columns of the balance rows, ``c_i`` of ``d . Psi``);
  ``g_i`` must lie in the dual cone ``C_i^* = {g : g_n >= |g_t| / mu_i}``.
* a **sliding** contact: ``g_i`` on the dual cone's boundary, ``g_n / mu - |g_t| = 0``, and its
  force is the cone generator orthogonal to it, ``f_i = nu_i (-mu g_t / |g_t|, 1)``, ``nu_i >= 0``
  (the normal force);
* a **sticking** contact: ``g_i = 0`` and ``f_i`` free (3 unknowns);
* a **lifting** contact: ``f_i = 0`` (and ``g_i`` strictly inside the dual cone);
* the forces balance the weight: ``sum_i B_i f_i = (0, 0, 1, 0)``.

That is ``4 + S + 3T`` equations in as many unknowns. Newton's method, seeded by interpolating the
two neighbouring support answers and vectorized over every query of a refinement round, converges
in a few steps. Nothing is trusted blindly: an answer is kept only if its primal forces lie in
their cones and its dual is feasible, so the inner point and the outer line it yields are as
certified as an interior-point solver's (the caller bounds any rounding-level violation); every
other query goes to Clarabel.
"""

from __future__ import annotations

import numpy as np

from . import _newton_kernel
from ._conic import LIFT, SLIDE, STICK, contact_states
from ._jit import lazy

#: Newton stops when the largest residual is below this (normalized units: unit weight, unit size);
#: an answer is kept only if it reached this (it then widens an outer line by no more than the
#: rounding of an interior-point answer).
RESIDUAL_TOL = 1e-13
#: An answer is kept if its residual is at most this: ten times :data:`RESIDUAL_TOL`, where the
#: steps stagnate near a corner of the region (a sliding contact about to stick leaves a
#: Jacobian conditioned like ``1 / |g_t|``). Far below the 1e-10 an interior-point answer leaves;
#: and the certificates do not rest on it (the witness forces are put on the balance equations
#: exactly, and the outer line's bound charges any dual violation).
ACCEPT_RESIDUAL = 1e-12
#: The same at the oracle's default precision (no refinement, no tight mode): the 1e-10 that
#: Clarabel's own answers leave, so a stagnating corner query is kept instead of re-solved by it.
ACCEPT_DEFAULT = 1e-10
MAX_ITER = 8
#: Newton steps per attempt in the compiled kernel: a query stops at its own convergence there, so
#: more steps cost only the queries that need them (seeds far from a curved piece's optimum).
KERNEL_MAX_ITER = 40
#: The compiled kernel shortens Newton steps longer than this (max norm; the unknowns, unit-weight
#: forces and multipliers, are of order one): full steps from a poor seed run away. At 0.5, a
#: junction query seeded by its nearer end's answer, with the right active set, failed to converge
#: four times as often as at 0.1 (242 against 86 of 27,500 queries on 15 wide k = 6 stances at tol
#: 1e-6; each failure is a Clarabel solve); a query whose steps are short is not slowed at all.
STEP_CAP = 0.1
#: Verification margins: slides need |g_t| clear of 0; sticks and lifts strictly inside.
_MARGIN = 1e-9


class NewtonSolver:
    """Batched Newton support queries for one stance (normalized coordinates of a ForceModel)."""

    def __init__(self, model):
        self.model = model
        k = model.k
        self.k = k
        self.mu = np.array(model.contacts.mu, dtype=float)  # (a writable copy: one kernel signature)
        # B_i: (4, 3) columns of the balance rows for contact i (local coordinates)
        # (the columns 3i .. 3i + 2 of each row set, as (k, rows, 3) C-ordered copies)
        self.bal_blocks = np.ascontiguousarray(model.balance[:, : 3 * k].reshape(-1, k, 3).transpose(1, 0, 2))  # (k, 4, 3)
        self.psi_blocks = np.ascontiguousarray(model.psi[:, : 3 * k].reshape(2, k, 3).transpose(1, 0, 2))  # (k, 2, 3)
        self.fz_blocks = np.ascontiguousarray(model.force_rows[2], dtype=float).reshape(k, 3)  # sum of vertical forces, per contact
        self.target = np.array([0.0, 0.0, 1.0, 0.0])
        #: Run Newton in the compiled kernel when numba is available (False: the numpy route)
        self.use_kernel = True

    def patterns(self, local: np.ndarray, tol_lift: float, tol_slide: float) -> np.ndarray:
        """Active-set patterns (n, k) of LIFT/SLIDE/STICK for local forces (n, 3k); -1 where unknown."""
        return contact_states(local.reshape(len(local), self.k, 3), self.mu, tol_lift=tol_lift, tol_slide=tol_slide)

    def solve(self, dirs: np.ndarray, pattern: tuple, y0: np.ndarray, f0: np.ndarray, shift=None):
        """Newton on one pattern for a batch.

        Parameters
        ----------
        dirs : (n, 2) unit directions.
        pattern : per-contact LIFT/SLIDE/STICK.
        y0 : (n, 4) seed multipliers; f0 : (n, k, 3) seed local forces.

        Returns
        -------
        ok : (n,) bool, y : (n, 4), v : (n, 3k) local forces (valid where ok).
        """
        n = len(dirs)
        k = self.k
        mu = self.mu
        slides = [i for i in range(k) if pattern[i] == SLIDE]
        sticks = [i for i in range(k) if pattern[i] == STICK]
        s_n, t_n = len(slides), len(sticks)
        dim = 4 + s_n + 3 * t_n
        B = self.bal_blocks
        # c_i = (d . Psi) restricted to contact i: (n, k, 3)
        c = np.tensordot(dirs, self.psi_blocks, axes=([1], [1]))
        if shift is not None:
            # the same objective as the conic solver's: d . (xy - shift) (see _ExactOracle)
            c = c - (dirs @ shift)[:, None, None] * self.fz_blocks[None]
        kern = _kernel() if self.use_kernel else None
        if kern is not None:
            return self._solve_compiled(kern, dirs, pattern, y0, f0, shift, c, slides, sticks)
        y = y0.copy()
        nu = np.stack([np.maximum(f0[:, i, 2], 1e-6) for i in slides], axis=1) if s_n else np.zeros((n, 0))
        fs = np.stack([f0[:, i, :] for i in sticks], axis=1) if t_n else np.zeros((n, 0, 3))
        sl = np.asarray(slides, dtype=int)
        st = np.asarray(sticks, dtype=int)
        Bs = B[sl]  # (S, 4, 3)
        Bt = B[st]  # (T, 4, 3)
        Bs2 = Bs[:, :, :2]  # (S, 4, 2): tangential columns
        Bs2T = Bs2.transpose(0, 2, 1)  # (S, 2, 4)
        mu_s = mu[sl]  # (S,)
        ones = np.ones((n, s_n, 1))
        eye2 = np.eye(2)
        err = np.full(n, np.inf)
        for _ in range(MAX_ITER):
            res = np.zeros((n, dim))
            jac = np.zeros((n, dim, dim))
            bal = np.broadcast_to(-self.target, (n, 4)).copy()
            if s_n:
                gs = np.tensordot(y, Bs, axes=([1], [1])) - c[:, sl, :]  # (n, S, 3)
                gt = gs[..., :2]
                rho = np.maximum(np.hypot(gt[..., 0], gt[..., 1]), 1e-300)  # (n, S)
                gh = gt / rho[..., None]
                w = np.concatenate([-mu_s[None, :, None] * gh, ones], axis=2)  # (n, S, 3)
                bw = np.matmul(Bs, w[..., None])[..., 0]  # (n, S, 4)
                bal += (nu[..., None] * bw).sum(axis=1)
                proj = eye2 - gh[..., :, None] * gh[..., None, :]  # (n, S, 2, 2)
                # d w_t / d y = -mu (I - gh gh^T) / rho @ B_i[:, :2]^T
                dwt = -mu_s[None, :, None, None] * np.matmul(proj, Bs2T) / rho[..., None, None]  # (n, S, 2, 4)
                jac[:, :4, :4] += (nu[..., None, None] * np.matmul(Bs2, dwt)).sum(axis=1)
                jac[:, :4, 4 : 4 + s_n] = bw.transpose(0, 2, 1)
                res[:, 4 : 4 + s_n] = gs[..., 2] / mu_s - rho
                jac[:, 4 : 4 + s_n, :4] = Bs[:, :, 2][None] / mu_s[None, :, None] - np.matmul(Bs2, gh[..., None])[..., 0]
            if t_n:
                gk = np.tensordot(y, Bt, axes=([1], [1])) - c[:, st, :]  # (n, T, 3)
                bal += np.tensordot(fs, Bt, axes=([1, 2], [0, 2]))
                base = 4 + s_n
                jac[:, :4, base:] = Bt.transpose(1, 0, 2).reshape(4, 3 * t_n)[None]
                res[:, base:] = gk.reshape(n, 3 * t_n)
                jac[:, base:, :4] = Bt.transpose(0, 2, 1).reshape(3 * t_n, 4)[None]
            res[:, :4] = bal
            err = np.abs(res).max(axis=1)
            if (err <= RESIDUAL_TOL).all():
                break
            try:
                step = np.linalg.solve(jac, -res[..., None])[..., 0]
            except np.linalg.LinAlgError:
                step = np.zeros_like(res)
                for j in range(n):
                    try:
                        step[j] = np.linalg.solve(jac[j], -res[j])
                    except np.linalg.LinAlgError:
                        step[j] = np.nan
            y = y + step[:, :4]
            if s_n:
                nu = nu + step[:, 4 : 4 + s_n]
            if t_n:
                fs = fs + step[:, 4 + s_n :].reshape(n, t_n, 3)
        return self._verify(dirs, pattern, c, y, nu, fs, err, slides, sticks)

    def repair(self, dirs: np.ndarray, pattern, y: np.ndarray, v: np.ndarray, shift=None) -> np.ndarray:
        """Next active sets to try (n, k) for queries a pattern did not solve: the primal-dual
        active-set rule applied to the failed Newton iterate ``y`` (n, 4), ``v`` (n, 3k).

        A lifted contact whose dual ``g_i`` left its dual cone is made to slide (its force would
        turn the objective up); a sliding contact whose normal force went negative is lifted,
        and one whose dual tangential part vanished sticks; a sticking contact whose force left
        its cone slides, or lifts if its normal force went negative. Rows with a non-finite
        iterate are -1 (nothing to try). The caller verifies whatever the new pattern gives.
        """
        n, k, mu = len(dirs), self.k, self.mu
        c = np.tensordot(dirs, self.psi_blocks, axes=([1], [1]))
        if shift is not None:
            c = c - (dirs @ shift)[:, None, None] * self.fz_blocks[None]
        g = np.tensordot(y, self.bal_blocks, axes=([1], [1])) - c  # (n, k, 3) duals
        f = v.reshape(n, k, 3)
        pat = np.broadcast_to(np.asarray(pattern, dtype=int), (n, k)).copy()
        dual_in = g[..., 2] / mu - np.hypot(g[..., 0], g[..., 1])
        fn = f[..., 2]
        reserve = mu * fn - np.hypot(f[..., 0], f[..., 1])
        rho = np.hypot(g[..., 0], g[..., 1])
        new = pat.copy()
        new[(pat == LIFT) & (dual_in < 0)] = SLIDE
        new[(pat == SLIDE) & (fn < 0)] = LIFT
        new[(pat == SLIDE) & (fn >= 0) & (rho <= _MARGIN)] = STICK
        new[(pat == STICK) & (reserve < 0)] = SLIDE
        new[(pat == STICK) & (fn < 0)] = LIFT
        bad = ~(np.isfinite(y).all(axis=1) & np.isfinite(v).all(axis=1)) | (new == pat).all(axis=1)
        new[bad] = -1
        return new

    def _solve_compiled(self, kern, dirs, pattern, y0, f0, shift, c, slides, sticks):
        """:meth:`solve` by the compiled kernel (:mod:`poise._newton_kernel`), which verifies its
        answers with the same test as :meth:`_verify`."""
        n = len(dirs)
        pats = np.broadcast_to(np.asarray(pattern, dtype=np.int64), (n, self.k))
        return self._run_kernel(kern, dirs, pats[:, None], np.asarray(y0)[:, None], np.asarray(f0)[:, None], shift, 0)

    @property
    def compiled(self) -> bool:
        """Whether Newton runs in the compiled kernel (many alternatives per query are then cheap)."""
        return self.use_kernel and _kernel() is not None

    def solve_many(self, dirs: np.ndarray, patterns: np.ndarray, y0: np.ndarray, f0: np.ndarray, shift=None,
                   repairs: int = 0, accept: float = ACCEPT_RESIDUAL):
        """Newton with each query's own active sets, verified as :meth:`solve`.

        Parameters
        ----------
        dirs : (n, 2) unit directions.
        patterns : (n, k) or (n, A, k) per query one pattern or ``A`` alternatives tried in turn
            (a row with a negative entry is skipped).
        y0 : (n, 4) or (n, A, 4) seed multipliers; f0 : (n, 3k) or (n, A, 3k) seed local forces.
        repairs : int
            Retries per alternative with the active set of :meth:`repair` where one fails.
        accept : float
            Largest residual kept (default :data:`ACCEPT_RESIDUAL`).

        Returns
        -------
        ``(ok, y, v)`` as :meth:`solve`, or ``None`` without the compiled kernel (the caller then
        groups the queries by pattern for :meth:`solve`).
        """
        kern = _kernel() if self.use_kernel else None
        if kern is None:
            return None
        patterns = np.asarray(patterns, dtype=np.int64)
        if patterns.ndim == 2:
            patterns, y0, f0 = patterns[:, None], np.asarray(y0)[:, None], np.asarray(f0)[:, None]
        return self._run_kernel(kern, dirs, patterns, y0, f0, shift, repairs, accept)

    def _run_kernel(self, kern, dirs, patterns, y0, f0, shift, repairs, accept=ACCEPT_RESIDUAL):
        n, n_alt = patterns.shape[:2]
        sh = np.zeros(2) if shift is None else np.ascontiguousarray(shift, dtype=float)
        y = np.empty((n, 4))
        v = np.empty((n, self.k, 3))
        ok = np.empty(n, dtype=bool)
        kern(np.ascontiguousarray(dirs, dtype=float), np.ascontiguousarray(patterns, dtype=np.int64),
             np.ascontiguousarray(np.reshape(y0, (n, n_alt, 4)), dtype=float),
             np.ascontiguousarray(np.reshape(f0, (n, n_alt, self.k, 3)), dtype=float), self.bal_blocks,
             self.psi_blocks, self.fz_blocks, sh, self.mu, self.target, KERNEL_MAX_ITER, RESIDUAL_TOL, accept, _MARGIN,
             int(repairs), STEP_CAP, y, v, ok)
        return ok, y, v.reshape(n, 3 * self.k)

    def _verify(self, dirs, pattern, c, y, nu, fs, err, slides, sticks):
        """Assemble the local forces of a Newton iterate and keep it only where it is optimal:
        residual below tolerance, forces strictly in their cones, dual strictly feasible."""
        n, k, mu, B = len(dirs), self.k, self.mu, self.bal_blocks
        # assemble forces and verify
        g = np.tensordot(y, B, axes=([1], [1])) - c
        v = np.zeros((n, k, 3))
        ok = np.isfinite(y).all(axis=1) & (err <= ACCEPT_RESIDUAL)
        for col, i in enumerate(slides):
            gt = g[:, i, :2]
            rho = np.hypot(gt[:, 0], gt[:, 1])
            gh = gt / np.maximum(rho, 1e-300)[:, None]
            v[:, i, :2] = -mu[i] * gh * nu[:, col : col + 1]
            v[:, i, 2] = nu[:, col]
            ok &= (nu[:, col] > _MARGIN) & (rho > _MARGIN)
        for col, i in enumerate(sticks):
            f = fs[:, col, :]
            v[:, i] = f
            reserve = mu[i] * f[:, 2] - np.hypot(f[:, 0], f[:, 1])
            ok &= reserve > _MARGIN
        for i in range(k):
            if pattern[i] == LIFT:
                gi = g[:, i, :]
                ok &= gi[:, 2] / mu[i] - np.hypot(gi[:, 0], gi[:, 1]) > _MARGIN
        ok &= np.isfinite(v).all(axis=(1, 2))
        return ok, y, v.reshape(n, 3 * k)


def _kernel():
    """The compiled Newton kernel once it pays (:func:`poise._jit.lazy`), else ``None``."""
    return lazy(_newton_kernel._STATE, _newton_kernel.kernel)
