"""Support oracles of the iterative projection (private): one query ``h(d) = max d . (x, y)``
over all balancing forces, answered with exact cones (Clarabel, and the batched Newton solver of
:mod:`poise._newton`) or with m-sided pyramids (HiGHS), each answer with a certified upper bound.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._conic import (
    ForceModel,
    clarabel_settings,
    csc,
    max_reserve,
    soc_rows,
    solver_failure,
    status_name,
)
from ._newton import ACCEPT_DEFAULT, ACCEPT_RESIDUAL, NewtonSolver
from ._start_kernel import force_bound_fast
from .contacts import Contacts

#: A contact whose witness force is below this fraction of the weight is labelled ``lift``.
#: Support-point forces are accurate to about the square root of the solver's gap (MATH.md:
#: ~1e-5 with Clarabel at 1e-10), so labels use tolerances well above that.
LABEL_TOL_LIFT = 1e-4
#: A contact whose friction reserve ``1 - |f_t| / (mu f_n)`` is below this is labelled ``slide``.
LABEL_TOL_SLIDE = 1e-3
#: A contact whose force is at most this (unit weight) and a hair outside its cone is set to zero
#: before a polish mixes with the answers' mean (see :meth:`_ExactOracle._drop_tiny`).
_TINY_FORCE = 1e-8
#: A contact carrying at most this (unit weight) in the friction-reserve program's answer, when that
#: program finds no reserve, is taken to carry no force in any equilibrium
#: (:meth:`_ExactOracle._interior_without_idle`; the answer is checked, never trusted).
_IDLE_FORCE = 1e-7
#: Relaxed Clarabel tolerances for a retry when a support query stalls (near-empty regions).
#: Label thresholds ``(tol_lift, tol_slide)`` tried in turn to read the contact states of an
#: interior-point answer for its Newton refinement (see :meth:`_ExactOracle._refine`).
_REFINE_THRESHOLDS = ((LABEL_TOL_LIFT, LABEL_TOL_SLIDE), (1e-6, 1e-3), (1e-6, 1e-5), (1e-8, 1e-6), (1e-3, 1e-2), (1e-2, 1e-1))
#: Newton retries per pattern group with the active set repaired (see :meth:`NewtonSolver.repair`)
#: before the queries it leaves go to Clarabel.
_REPAIRS = 2
#: Clarabel tolerance of the oracle's tight mode (see :meth:`_ExactOracle._tight_solver`).
TIGHT_TOL = 1e-14
_RELAXED = dict(tol_gap_abs=1e-8, tol_gap_rel=1e-8, tol_feas=1e-8, tol_infeas_abs=1e-8, tol_infeas_rel=1e-8)


@dataclass(frozen=True)
class Seeds:
    """Newton seeds for a batch of ``n`` support queries (see :meth:`_ExactOracle.query_many`).

    The arrays may also carry a third axis of ``A`` alternatives tried in turn (shapes (n, A, k),
    (n, A, 4), (n, A, 3k)), as :func:`poise._support._seeds` builds them.

    Attributes
    ----------
    pattern : ndarray of int, shape (n, k)
        The active set to try per query (LIFT / SLIDE / STICK per contact); a row with a negative
        entry has no seed (that query goes to the next alternative, or to Clarabel).
    y0 : ndarray, shape (n, 4)
        Seed multipliers of the balance rows.
    f0 : ndarray, shape (n, 3k)
        Seed forces in the contacts' local frames.
    """

    pattern: np.ndarray
    y0: np.ndarray
    f0: np.ndarray


def _alternatives(seeds, n: int, k: int, m: int) -> list:
    """``seeds`` as a list of :class:`Seeds` tried in turn: a :class:`Seeds`, a list of them, or
    the older per-query list of ``None`` or ``(pattern, y0, local0)``."""
    if isinstance(seeds, Seeds):
        return [seeds]
    seeds = list(seeds)
    if all(isinstance(sd, Seeds) for sd in seeds):
        return seeds
    pattern = np.full((n, k), -1, dtype=int)
    y0 = np.zeros((n, m))
    f0 = np.zeros((n, 3 * k))
    for j, sd in enumerate(seeds):
        if sd is not None:
            pattern[j] = sd[0]
            y0[j] = sd[1]
            f0[j] = np.asarray(sd[2], dtype=float).reshape(-1)
    return [Seeds(pattern, y0, f0)]


@dataclass
class _Batch:
    """Answers of a batch of support queries, in the oracle's normalized coordinates
    (positions relative to the contacts' centroid, divided by the stance size), unit weight."""

    status: list  # per query: optimal / infeasible / unbounded / failed
    xy: np.ndarray  # (n, 2) maximizers (NaN where not optimal)
    upper: np.ndarray  # (n,) certified bounds of d . xy over the region
    forces: np.ndarray  # (n, k, 3) world witness forces
    y: np.ndarray | None = None  # (n, r) multipliers of the balance rows (exact cones only)
    local: np.ndarray | None = None  # (n, 3k) forces in the contacts' local frames (exact cones only)


class _ExactOracle:
    """Support queries with exact cones: one Clarabel solver, re-solved with ``update(q=...)``,
    and the batched Newton solver for queries seeded by two neighbouring answers."""

    def __init__(self, contacts: Contacts, box: np.ndarray | None = None, use_newton: bool = True):
        self.model = model = ForceModel(contacts, "exact")
        self.norm = model.norm
        self.contacts = contacts
        k = contacts.k
        m = model.n_balance
        self.m = m
        self._n_soc = sum(model.cone_dims)  # rows of the second-order cones; nonnegative rows (box, limits) follow
        self.box = None
        if box is not None:
            lo = model.norm.xy_from_world(box[0])
            hi = model.norm.xy_from_world(box[1])
            self.box = np.array([lo, hi])
        # the program's rows (balance, cones, box, limits): their count now, the matrices
        # (:attr:`a`, :attr:`b`, :attr:`_cones`) when first asked (a fast-path stance may need none)
        self._n_rows = m + self._n_soc + (4 if box is not None else 0) + len(model.limited)
        self._ab = None
        self._solver = None  # built when first asked (a closed-form start may need no solve)
        # A direction strictly inside every dual cone bounds the forces: |f_i| <= v.e / kappa_i.
        self.force_bound = _force_bound(contacts)
        if len(model.limited):  # a limited contact's force is at most sqrt(1 + mu^2) fmax
            lim = np.full(k, np.inf)
            lim[model.limited] = np.sqrt(1.0 + contacts.mu[model.limited] ** 2) * model.limit_rhs
            self.force_bound = np.minimum(self.force_bound, lim)
        self.n_solves = 0
        # Least-norm correction onto the balance equations (eq. 4a, 4b).
        self._bal = model.balance
        self._target = model.target
        self._v0 = False  # interior force set, computed when first needed
        self._idle = None  # contacts that carry no force in any equilibrium, if _v0 needed them
        # the running sum and count of the answers' forces: their mean, a cheap interior point
        self._x_sum = np.zeros(model.nvar)
        self._x_count = 0
        self._gram_blocks = None  # per contact B_c B_c^T of the balance rows, flattened (k, m * m)
        #: The largest inward move [normalized] of a polished support point that may be bought with
        #: the mean of the answers instead of the friction-reserve solve (see :meth:`_polish`); the
        #: projection sets it from its line budget (a hundredth of it)
        self.polish_shift = 0.0
        #: A strictly feasible force set (nvar,) on the balance rows that a caller had at hand (the
        #: fast path's barrier point, :mod:`poise._coarse`): tried by :meth:`_polish` after the
        #: answers' mean, under the same budget
        self.interior_hint = None
        self.certified = True
        self.shift = np.zeros(2)
        self._fz = model.force_rows[2]  # sum of the vertical forces (= 1 on balanced forces)
        # the dedicated solver handles the plain problem (four independent balance rows, no box)
        # (not for force limits or soft fingers, which its optimality conditions do not model)
        self.newton = NewtonSolver(model) if box is None and use_newton and model.full_rank and model.plain else None
        self.n_newton = 0
        self.n_refined = 0
        #: Newton-refine interior-point answers (worth it only for gaps near their rounding floor)
        self.refine = False
        #: Solve with :data:`TIGHT_TOL` instead of :data:`~poise._conic.CLARABEL_TOL`: set by the
        #: projection when the lines must be closer than the default answers' rounding (thin
        #: regions, tol 1e-8); see :meth:`_tight_solver`
        self.tight = False
        self._tight = None

    @property
    def _bal_pinv(self) -> np.ndarray:
        """The balance rows' pseudo-inverse (SVD: rows that are nearly dependent, on a nearly
        collinear stance, stay well handled; the force model's own, computed when first asked)."""
        return self.model.balance_pinv

    def _build_rows(self):
        """``(a, b, cones)`` of the conic program (built once, when first asked)."""
        if self._ab is None:
            import clarabel

            model = self.model
            g = soc_rows(model)
            rows = [model.balance, g]
            rhs = [model.target, np.zeros(len(g))]
            cones = [clarabel.ZeroConeT(self.m)] + [clarabel.SecondOrderConeT(d) for d in model.cone_dims]
            if self.box is not None:
                lo, hi = self.box
                rows.append(np.vstack([model.psi, -model.psi]))
                rhs.append(np.array([hi[0], hi[1], -lo[0], -lo[1]]))
                cones.append(clarabel.NonnegativeConeT(4))
            if len(model.limited):  # force limits (ForceModel.limit_rows): fmax - f.n >= 0
                rows.append(model.limit_rows)
                rhs.append(model.limit_rhs)
                cones.append(clarabel.NonnegativeConeT(len(model.limited)))
            self._ab = (np.vstack(rows), np.concatenate(rhs), cones)
        return self._ab

    @property
    def a(self) -> np.ndarray:
        """The constraint rows (n_rows, nvar): balance (zero cone), cones, box, limits."""
        return self._build_rows()[0]

    @property
    def b(self) -> np.ndarray:
        """Their right-hand side (n_rows,)."""
        return self._build_rows()[1]

    @property
    def _cones(self) -> list:
        return self._build_rows()[2]

    @property
    def solver(self):
        """The Clarabel solver of the support program (default tolerances), re-solved with
        ``update(q=...)``; built when first needed."""
        if self._solver is None:
            import clarabel

            self._p = csc(np.zeros((self.model.nvar, self.model.nvar)))
            self._a = csc(self.a)
            self._solver = clarabel.DefaultSolver(self._p, -self.model.psi[0], self._a, self.b, self._cones,
                                                  clarabel_settings())
        return self._solver

    def _take_newton(self, good, ok_n, y_n, v_n, status, xs, zs) -> None:
        """Record the verified Newton answers ``good`` (indices of the queries; ``ok_n`` selects
        their rows of ``y_n``, ``v_n``) as optimal."""
        status[good] = "optimal"
        if len(good) == len(xs) == len(v_n):  # (every query of the batch: no fancy indexing)
            xs[:, : v_n.shape[1]] = v_n
            zs[:, : self.m] = y_n
        else:
            xs[good] = v_n[ok_n]
            zs[good, : self.m] = y_n[ok_n]
        self.n_newton += len(good)
        self.n_solves += len(good)

    def query_many(self, dirs: np.ndarray, seeds=None) -> _Batch:
        """Support answers for directions (n, 2). ``seeds`` (optional: a :class:`Seeds`, a list of
        them tried in turn, or per direction ``None`` or ``(pattern, y0, local0)``) lets the Newton
        solver try first; a query it cannot verify goes to the next alternative, then to Clarabel."""
        model = self.model
        n = len(dirs)
        # objective d . (xy - shift): on balanced forces the shift is constant (sum f_z = 1), and
        # it keeps the objective's magnitude at the region's size, so that Clarabel's relative
        # tolerance is fine enough for regions far smaller than their stance
        q_all = -(dirs @ model.psi) + (dirs @ self.shift)[:, None] * self._fz[None, :]
        xs = np.full((n, model.nvar), np.nan)
        zs = np.full((n, self._n_rows), np.nan)
        # (an object array: the per-query bookkeeping stays vectorized for rounds of thousands)
        status = np.full(n, "", dtype=object)
        if self.newton is not None and seeds is not None:
            # (a Seeds of 3-D arrays stacks its alternatives already: (n, A, k), (n, A, 4), (n, A, 3k))
            stacked = isinstance(seeds, Seeds) and np.ndim(seeds.pattern) == 3
            alts = [] if stacked else _alternatives(seeds, n, model.k, self.m)
            many = None
            if stacked:
                many = self.newton.solve_many(dirs, seeds.pattern, seeds.y0, seeds.f0, self.shift, _REPAIRS,
                                              self._accept)
            elif len(alts):
                # the compiled kernel: every pattern and alternative in one call
                many = self.newton.solve_many(dirs, np.stack([a_.pattern for a_ in alts], axis=1),
                                              np.stack([a_.y0 for a_ in alts], axis=1),
                                              np.stack([a_.f0 for a_ in alts], axis=1), self.shift, _REPAIRS,
                                              self._accept)
            if many is not None:
                ok_n, y_n, v_n = many
                self._take_newton(np.flatnonzero(ok_n), ok_n, y_n, v_n, status, xs, zs)
                alts = []
            elif stacked:  # (no compiled kernel: one Newton batch per alternative and pattern)
                alts = [Seeds(seeds.pattern[:, j], seeds.y0[:, j], seeds.f0[:, j]) for j in range(seeds.pattern.shape[1])]
            for alt in alts:
                # queries still open whose seed names a pattern: one Newton batch per pattern
                todo = np.flatnonzero((status == "") & (alt.pattern >= 0).all(axis=1))
                if not len(todo):
                    continue
                pats, inv = np.unique(alt.pattern[todo], axis=0, return_inverse=True)
                inv = inv.reshape(-1)
                for g in range(len(pats)):
                    idx = todo[inv == g]
                    pattern = tuple(pats[g].tolist())
                    y0, f0 = alt.y0[idx], alt.f0[idx]
                    for attempt in range(_REPAIRS + 1):
                        ok_n, y_n, v_n = self.newton.solve(dirs[idx], pattern, y0, f0.reshape(len(idx), model.k, 3),
                                                           self.shift)
                        self._take_newton(idx[ok_n], ok_n, y_n, v_n, status, xs, zs)
                        if attempt == _REPAIRS or ok_n.all():
                            break
                        # the failed queries: the active-set rule's next pattern, the most common first
                        # (one Newton batch per attempt, from the same seeds)
                        nxt = self.newton.repair(dirs[idx[~ok_n]], pattern, y_n[~ok_n], v_n[~ok_n], self.shift)
                        valid = (nxt >= 0).all(axis=1)
                        if not valid.any():
                            break
                        cand, counts = np.unique(nxt[valid], axis=0, return_counts=True)
                        best = cand[int(np.argmax(counts))]
                        sel = valid & (nxt == best).all(axis=1)
                        keep = np.flatnonzero(~ok_n)[sel]
                        idx, y0, f0, pattern = idx[keep], y0[keep], f0[keep], tuple(best.tolist())
        solver = self._tight_solver() if self.tight else self.solver
        clar: list[int] = []
        for j in np.flatnonzero(status == "").tolist():
            solver.update(q=q_all[j])
            sol = solver.solve()
            self.n_solves += 1
            st = status_name(sol.status)
            if solver is not self.solver and st == "optimal" and not self._consistent(np.asarray(sol.x)):
                st = "failed"  # a tight answer that lost feasibility (AlmostSolved on ill-posed rows)
            if st == "failed" and solver is not self.solver:
                # the tight tolerances are out of reach for this direction: the default answer
                self.solver.update(q=q_all[j])
                sol = self.solver.solve()
                self.n_solves += 1
                st = status_name(sol.status)
            if st == "failed":
                # an interior-point stall (regions at the edge of existing): retry once, looser
                sol = clarabel_retry(self._p, q_all[j], self._a, self.b, self._cones)
                self.n_solves += 1
                st = status_name(sol.status)
            status[j] = st
            if st == "optimal":
                xs[j] = sol.x
                zs[j] = sol.z
                clar.append(j)
        if self.newton is not None and clar and self.refine:
            self._refine(dirs, np.asarray(clar), xs, zs)
        ok = status == "optimal"
        status = status.tolist()
        n_ok = int(ok.sum())
        if n_ok == n:
            # (the common case: every query answered; no masked copies)
            v = self._post(dirs, q_all, xs, zs)
            return _Batch(status, v[1], v[2], v[3], zs[:, : self.m].copy(), v[0][:, : 3 * model.k])
        xy = np.full((n, 2), np.nan)
        upper = np.full(n, np.inf)
        forces = np.full((n, model.k, 3), np.nan)
        local = np.full((n, model.nvar), np.nan)
        if n_ok:
            local[ok], xy[ok], upper[ok], forces[ok] = self._post(dirs[ok], q_all[ok], xs[ok], zs[ok])
        return _Batch(status, xy, upper, forces, zs[:, : self.m].copy(), local[:, : 3 * model.k].copy())

    def _post(self, d, q, x, z):
        """The answered queries' witnesses and bounds: ``(local, xy, upper, forces)`` from the solver
        answers ``x`` (n, nvar) and duals ``z`` for directions ``d`` (n, 2) with objectives ``q``.

        By one compiled call where it applies (:mod:`poise._post_kernel`: the plain model, the
        kernels loaded), else by :meth:`_post_numpy`; the same steps and certificates."""
        from ._post_kernel import compiled_post

        got = compiled_post(self, d, q, x, z)
        if got is None:
            return self._post_numpy(d, q, x, z)
        v, xy, upper = got
        return v, xy, upper, (v @ self.model.to_force.T).reshape(-1, self.model.k, 3)

    def _post_numpy(self, d, q, x, z):
        """:meth:`_post` by the numpy methods: :meth:`_polish`, :meth:`_upper_bound`."""
        model = self.model
        if self._v0 is False and len(x) >= 3:
            self._v0 = self._interior_from(x)
        self._x_sum += x.sum(axis=0)
        self._x_count += len(x)
        v = self._polish(x)
        forces = (v @ model.to_force.T).reshape(-1, model.k, 3)
        xy = v @ model.psi.T
        bound = self._upper_bound(q, z, d) + d @ self.shift
        upper = np.maximum(bound, d[:, 0] * xy[:, 0] + d[:, 1] * xy[:, 1])
        return v, xy, upper, forces

    @property
    def _accept(self) -> float:
        """The largest Newton residual kept: an interior-point answer's accuracy at the default
        precision, ten times the Newton tolerance once answers are refined or solved tight."""
        return ACCEPT_RESIDUAL if (self.refine or self.tight) else ACCEPT_DEFAULT

    def _consistent(self, x: np.ndarray) -> bool:
        """Whether an answer satisfies the balance rows (and the box) to 1e-9."""
        m = self.m
        if not np.isfinite(x).all():
            return False
        if np.abs(self.a[:m] @ x - self.b[:m]).max() > 1e-9:
            return False
        nn = m + self._n_soc  # nonnegative rows (box, force limits) follow the cones
        if nn < self._n_rows and (self.a[nn:] @ x - self.b[nn:]).max() > 1e-9:
            return False
        return True

    def _tight_solver(self):
        """A second Clarabel solver with :data:`TIGHT_TOL` tolerances (built when first needed).

        Clarabel's default answers leave each outer line about 1e-10 (normalized) loose and put the
        polished inner point up to 1e-9 inside, because the cone violations of 1e-11 that the polish
        removes cost ``violation / reserve`` times the region's width, and a region far smaller
        than its stance has a small friction reserve. Three or four more interior-point iterations
        bring both to 1e-14 (``AlmostSolved`` is fine: the certificates do not trust the status).
        """
        if self._tight is None:
            import clarabel

            self.solver  # noqa: B018 (builds the shared matrices)
            tight = clarabel_settings(tol_gap_abs=TIGHT_TOL, tol_gap_rel=TIGHT_TOL, tol_feas=TIGHT_TOL,
                                      tol_ktratio=TIGHT_TOL, max_iter=100)
            self._tight = clarabel.DefaultSolver(self._p, -self.model.psi[0], self._a, self.b, self._cones, tight)
        return self._tight

    def recenter(self, xy: np.ndarray) -> None:
        """Measure support objectives from ``xy`` (normalized), a point near the region."""
        self.shift = np.asarray(xy, dtype=float).copy()

    def _refine(self, dirs, idx, xs, zs):
        """Newton steps from interior-point answers (MATH.md: their forces are accurate only to
        about the square root of the solver's tolerance). Where the contact states read off the
        answer are right, Newton converges to the exact optimum in a few steps, which tightens the
        outer line to rounding and makes the labels exact; elsewhere the answer stays as it was.

        The states are read at several label thresholds in turn (:data:`_REFINE_THRESHOLDS`): on a
        region far smaller than its stance, contacts carry forces of 1e-4 of the weight or less and
        sit a hair from sliding, where the labels' default thresholds read a slide as a lift. Each
        candidate is verified by the Newton solver (primal and dual feasibility), so a wrong guess
        costs a few vectorized steps, never a wrong answer.
        """
        model = self.model
        left = np.asarray(idx)
        tried: dict = {}
        for t_lift, t_slide in _REFINE_THRESHOLDS:
            if not len(left):
                break
            pat = self.newton.patterns(xs[left], t_lift, t_slide)
            groups: dict = {}
            for row, j in enumerate(left):
                key = tuple(pat[row].tolist())
                if (pat[row] >= 0).all() and key not in tried.setdefault(int(j), set()):
                    tried[int(j)].add(key)
                    groups.setdefault(key, []).append(j)
            done = []
            for pattern, js in groups.items():
                js = np.asarray(js)
                ok_n, y_n, v_n = self.newton.solve(dirs[js], pattern, zs[js, : self.m], xs[js].reshape(len(js), model.k, 3), self.shift)
                good = js[ok_n]
                xs[good] = v_n[ok_n]
                zs[good, : self.m] = y_n[ok_n]
                zs[good, self.m :] = np.nan
                done.extend(good.tolist())
                self.n_refined += len(good)
            left = np.setdiff1d(left, done)

    def _polish(self, v: np.ndarray) -> np.ndarray:
        """Make solver forces (n, 3k) exactly feasible, so each support point is a certified CoM.

        First the least-norm correction onto the balance equations (eq. 4a, 4b); a force then left
        outside its cone (by rounding-level amounts) is mixed with a strictly feasible force set
        ``v0``: the balance rows are linear, and each cone's ``mu f_n - |f_t|`` is concave, so
        ``(1 - t) v + t v0`` is feasible for the smallest ``t`` computed below. The CoM moves
        inward by ``t`` times its distance to ``v0``'s CoM.

        ``v0`` is the mean of the answers so far (:meth:`_mean_interior`, after
        :meth:`_drop_tiny`) where that moves no CoM by more than :attr:`polish_shift`
        (normalized), else the friction-reserve program's answer (:meth:`_interior`, one more
        conic solve, computed once). Both give exact witnesses; they differ only in how far
        inside the polished points land.
        """
        model = self.model
        # (repeated: on a nearly collinear stance the balance rows are nearly dependent and one
        # step with their explicit pseudo-inverse leaves residuals of 1e-8; each repeat squares it)
        for _ in range(3):
            v = v + (self._target - v @ self._bal.T) @ self._bal_pinv.T
        phi = model.slack(v)  # cones (and force limits): concave margins
        bad = (phi < 0).any(axis=1)
        if bad.any():
            mixed = None
            if self._v0 is False:
                # before paying for the friction-reserve program: the mean of the answers so far,
                # if it is strictly feasible and moves no point inward by more than polish_shift
                # (violations of rounding size, 1e-16 for Newton answers, need little reserve)
                # (then the caller's hint, a strictly feasible force set it had at hand)
                for cheap in (self._mean_interior(), self.interior_hint):
                    if cheap is None:
                        continue
                    # (a contact that carries next to nothing in every answer has next to no
                    # reserve in their mean: its rounding-level violations are removed first)
                    v_c, phi_c = self._drop_tiny(v, phi)
                    mixed = self._mix(v_c, phi_c, (phi_c < 0).any(axis=1), cheap)
                    shift = np.abs((mixed - v) @ model.psi.T).max()
                    if shift <= self.polish_shift:
                        break
                    mixed = None
            if mixed is None:
                v0 = self._interior()
                if v0 is not None and self._idle is not None:
                    # (a force set without reserve at the idle contacts: their forces go first)
                    v_c, phi_c = self._drop_tiny(v, phi, idle=self._idle)
                    mixed = self._mix(v_c, phi_c, (phi_c < 0).any(axis=1), v0)
                elif v0 is not None:
                    mixed = self._mix(v, phi, bad, v0)
            if mixed is not None:
                v = mixed
        return v

    def _drop_tiny(self, v, phi, every: bool = False, idle=None):
        """``(v, phi)`` (shapes (n, nvar), (n, k + q)) with, in every row where a contact that
        carries at most :data:`_TINY_FORCE` (unit weight) lies outside its cone (``every``: in
        every row with such a contact), all such contacts set to zero and the row put back on the
        balance rows (eq. 4a, 4b) with the other contacts' columns (least norm). Clarabel leaves
        a lifted contact's force of 1e-10 a hair outside its cone, where mixing with the answers'
        mean (which has no reserve there either) is not cheap. Rows whose other contacts cannot
        balance the weight stay as they were; models with soft fingers or force limits are
        returned unchanged. With ``idle`` (bool (k,), see :meth:`_interior_without_idle`) those
        contacts are set to zero in every row, whatever their force."""
        model = self.model
        k = model.k
        if not model.plain:
            return v, phi
        mag = np.linalg.norm(v[:, : 3 * k].reshape(len(v), k, 3), axis=2)
        tiny = mag <= _TINY_FORCE  # (all of them: the others' correction must not load them)
        if idle is not None:
            tiny = tiny | idle[None, :]
            rows = np.arange(len(v))
        else:
            rows = np.flatnonzero(tiny.any(axis=1) if every else (tiny & (phi[:, :k] < 0)).any(axis=1))
        if not len(rows):
            return v, phi
        # least-norm correction in the other contacts' columns, row by row (vectorized):
        # delta = W B^T (B W B^T)^-1 r with W the mask of kept columns; B W B^T is the sum of the
        # kept contacts' blocks B_c B_c^T
        if self._gram_blocks is None:
            blocks = self._bal.reshape(self.m, k, 3).transpose(1, 0, 2)  # (k, 4, 3)
            self._gram_blocks = np.einsum("cmi,cni->cmn", blocks, blocks).reshape(k, -1)
        drop = tiny[rows]
        keep = np.repeat(~drop, 3, axis=1)
        w = np.where(keep, v[rows], 0.0)
        if (drop == drop[0]).all():
            # (the common case: the same contacts carry nothing in every such row, one system)
            gram1 = ((~drop[0]).astype(float) @ self._gram_blocks).reshape(self.m, self.m)
            try:
                inv1 = np.linalg.inv(gram1)
            except np.linalg.LinAlgError:
                inv1 = np.linalg.pinv(gram1)  # (kept contacts that cannot balance: fails below)
            step = inv1.T @ (self._bal * keep[0][None, :])  # res -> the correction in kept columns
            for _ in range(3):
                w = w + (self._target - w @ self._bal.T) @ step
        else:
            gram = ((~drop).astype(float) @ self._gram_blocks).reshape(-1, self.m, self.m)
            try:
                gram_inv = np.linalg.inv(gram)
            except np.linalg.LinAlgError:
                # a row whose kept contacts cannot balance the weight alone: it fails the test below
                gram_inv = np.linalg.pinv(gram)
            for _ in range(3):
                res = self._target - w @ self._bal.T
                w = w + keep * (np.einsum("rmn,rn->rm", gram_inv, res) @ self._bal)
        good = np.isfinite(w).all(axis=1) & (np.abs(w @ self._bal.T - self._target).max(axis=1) <= 1e-13)
        v = v.copy()
        phi = phi.copy()
        v[rows[good]] = w[good]
        phi[rows[good]] = model.slack(w[good])  # (the margins of the rows that changed)
        return v, phi

    def _mix(self, v, phi, bad, v0):
        """``(1 - t) v + t v0`` per row of ``v`` with ``bad`` set: the smallest ``t`` that makes each
        concave margin ``phi`` nonnegative, given a strictly feasible ``v0`` (see :meth:`_polish`)."""
        rows = np.flatnonzero(bad)
        out = v.copy()
        if not len(rows):
            return out
        phi0 = self.model.slack(v0)
        pr = phi[rows]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(pr < 0, -pr / (phi0[None, :] - pr), 0.0).max(axis=1)
        t = np.minimum(t * (1 + 1e-6) + 1e-16, 1.0)
        out[rows] = (1 - t[:, None]) * v[rows] + t[:, None] * v0[None, :]
        return out

    def _mean_interior(self):
        """The mean of every answer so far (this batch's included), put on the balance rows, if it
        is strictly inside every cone (and force limit); else None."""
        if self._x_count < 2:
            return None
        v0 = self._on_balance(self._x_sum / self._x_count)
        phi0 = self.model.slack(v0)
        if phi0.min() > 0:
            return v0
        # a contact that carries next to nothing in every answer: zero it (a lifted contact is on
        # its cone's boundary, which the mixing tolerates where the polished row lifts it too)
        v0, phi0 = self._drop_tiny(v0[None], phi0[None], every=True)
        k = self.model.k
        loaded = np.linalg.norm(v0[0, : 3 * k].reshape(k, 3), axis=1) > 0
        ok = (phi0[0] >= 0).all() and (phi0[0, :k][loaded] > 0).all() and (phi0[0, k:] > 0).all()
        return v0[0] if ok else None

    def _on_balance(self, v0: np.ndarray) -> np.ndarray:
        """Forces (nvar,) moved onto the balance rows (eq. 4a, 4b) by their least-norm correction."""
        return v0 + self._bal_pinv @ (self._target - self._bal @ v0)

    def _interior_from(self, xs: np.ndarray):
        """The mean of several support answers, put on the balance equations, if it is strictly
        inside every cone (answers in different directions usually straddle each cone's inside);
        otherwise False, and :meth:`_interior` solves for one when needed."""
        v0 = self._on_balance(xs.mean(axis=0))
        # a small reserve would make the mixing weight t (violation / reserve) and so the inward
        # shift of polished points large: demand a reserve of at least 1% of the weight
        return v0 if self.model.slack(v0).min() > 1e-2 else False

    def _interior(self):
        """A strictly feasible force set (3k,) that balances the weight (the largest friction
        reserve), or None if the region has no interior."""
        if self._v0 is not False:
            return self._v0
        self._v0 = None
        st, v0, r = max_reserve(self.model, self._bal, self._target)
        if st == "optimal" and r > 1e-9:
            v0 = v0 + self._bal_pinv @ (self._target - self._bal @ v0)
            if self.model.slack(v0).min() > 0:
                self._v0 = v0
        elif st == "optimal" and self.model.plain:
            self._v0 = self._interior_without_idle(v0)
        return self._v0

    def _interior_without_idle(self, v0):
        """A force set with zero force at the contacts that carry (next to) none in the reserve
        program's answer ``v0``, strictly inside the others' cones; or None.

        A contact whose cone meets the balance rows only at its apex carries no force in any
        equilibrium, so the stance has no friction reserve although its region may have an
        interior (a contact on a wall whose friction cannot hold any torque-free push, next to a
        stacked pair). The support answers are then mixed with this force set after their forces at
        those contacts are set to zero (:meth:`_polish`); ``_idle`` records them."""
        k = self.model.k
        idle = np.linalg.norm(v0[: 3 * k].reshape(k, 3), axis=1) <= _IDLE_FORCE
        if not idle.any() or idle.all():
            return None
        st, v1, r1 = max_reserve(self.model, self._bal, self._target, idle=idle)
        if st != "optimal" or not r1 > 1e-9:
            return None
        v1, phi1 = self._drop_tiny(v1[None], self.model.slack(v1)[None], idle=idle)
        v1, phi1 = v1[0], phi1[0]
        if np.abs(self._bal @ v1 - self._target).max() > 1e-13 or not (phi1[:k][~idle] > 0).all():
            return None
        self._idle = idle
        return v1

    def reserve(self) -> float:
        """The largest friction reserve of any balancing force set (negative: the region is empty)."""
        st, _, r = max_reserve(self.model, self._bal, self._target)
        if st != "optimal":
            st, _, r = max_reserve(self.model, self._bal, self._target, **_RELAXED)
        if st != "optimal":
            raise solver_failure("deciding whether any CoM is feasible", st)
        return r

    def _upper_bound(self, q: np.ndarray, z: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Certified upper bounds of max(-q . v) from approximate duals z, shape (n,).

        Clarabel: min q.v s.t. A v + s = b, s in K; dual max -b.z s.t. A^T z + q = 0, z in K*.
        Free rows (balance) take z as given; the cone rows' z is recomputed from stationarity
        (each SOC block of A is invertible), so A^T z + q = 0 holds to rounding. Then for any
        feasible v, -q.v = b.z - z.s <= b.z + sum_i dist(z_i, K_i) |s_i|, with
        |s_i| <= sqrt(2) mu_i |f_i| and |f_i| bounded by :func:`_force_bound`.
        """
        k, m = self.model.k, self.m
        mu = self.contacts.mu
        z_eq = z[:, :m]
        r = -(q + z_eq @ self._bal)
        bound = z_eq @ self._target
        nn = m + self._n_soc  # nonnegative rows (box, force limits) follow the cones
        if self._n_rows > nn:
            z_box = np.maximum(z[:, nn:], 0.0)
            box_rows = self.a[nn:]
            r = r - z_box @ box_rows
            bound = bound + z_box @ self.b[nn:]
        rl = r[:, : 3 * k].reshape(-1, k, 3)
        # G_i^T z_i = r_i with G_i: (a, b, c) -> (-mu c, -a, -b)
        z0 = -rl[..., 2] / mu
        tan = np.hypot(rl[..., 0], rl[..., 1])
        if len(self.model.soft):
            # soft fingers: G_i also maps w = tau / e -> -w, so z_i's fourth entry is -r_w
            tan = tan.copy()
            tan[:, self.model.soft] = np.hypot(tan[:, self.model.soft], r[:, 3 * k :])
        viol = np.maximum(0.0, tan - z0)
        if np.isfinite(self.force_bound).all():
            bound = bound + (viol * np.sqrt(2.0) * mu * self.force_bound).sum(axis=1)
        elif (viol > 0).any():
            # No a-priori bound on the forces (a stance that can squeeze without limit): the
            # rounding-level dual violation cannot be bounded, so these lines are not certified.
            self.certified = False
        if self.box is not None:
            # the box itself bounds the clipped region: never report a looser line than that
            lo, hi = self.box - self.shift
            box_sup = np.maximum(d[:, 0] * lo[0], d[:, 0] * hi[0]) + np.maximum(d[:, 1] * lo[1], d[:, 1] * hi[1])
            bound = np.minimum(bound, box_sup)
        return bound


def clarabel_retry(p, q, a, b, cones):
    """One solve with :data:`_RELAXED` tolerances (a fresh solver)."""
    import clarabel

    return clarabel.DefaultSolver(p, q, a, b, cones, clarabel_settings(**_RELAXED)).solve()


def _force_bound(contacts: Contacts) -> np.ndarray:
    """Upper bounds of ``|f_i|`` over all balancing forces for unit weight, shape (k,) (inf if unknown).

    If ``v . f >= kappa_i |f|`` on every cone (``v`` strictly inside all dual cones: for a tame
    tripod, the base-plane normal), then ``sum_i v . f_i = v . e`` bounds every force.
    """
    # (the ufuncs and their reductions called directly: what .sum, .all, .min and np.clip
    # compute, without their Python wrappers; the same numbers)
    bp = contacts.base_plane if contacts.k == 3 else None  # (None for k != 3 without asking)
    got = force_bound_fast(contacts.normals, contacts.mu, None if bp is None else bp[0])
    if got is not None:
        # (compiled once the start's kernel is loaded: the same steps, the same numbers)
        return got
    vs = np.empty((3 if bp is not None else 2, 3))
    vs[0] = (0.0, 0.0, 1.0)
    np.add.reduce(contacts.normals, axis=0, out=vs[1])
    if bp is not None:
        vs[2] = bp[0]
    best = None
    best_min = 0.0
    # (every candidate at once: columns of (k, c) arrays)
    nv = np.sqrt(np.add.reduce(vs * vs, axis=1))
    live = nv > 0
    if not live.all():
        vs, nv = vs[live], nv[live]
    vs = vs / nv[:, None]
    ang = np.arccos(np.minimum(np.maximum(contacts.normals @ vs.T, -1.0), 1.0)) + np.arctan(contacts.mu)[:, None]
    kappa = np.cos(ang)
    ok = np.logical_and.reduce(ang < np.pi / 2, axis=0).tolist()
    kmin = np.minimum.reduce(kappa, axis=0).tolist()
    vz = vs[:, 2].tolist()
    for c in range(len(vz)):
        if ok[c] and kmin[c] > best_min and vz[c] > 0:
            best_min = kmin[c]
            best = c
    return np.full(contacts.k, np.inf) if best is None else vs[best, 2] / kappa[:, best]


def _oracle(contacts, cone, sides, box=None, solver="auto"):
    if cone == "exact":
        return _ExactOracle(contacts, box, use_newton=(solver == "auto"))
    from ._pyramid_oracle import _PyramidOracle

    return _PyramidOracle(contacts, cone, sides, box)
