"""The general route of the point test (:func:`poise.equilibrium`): the least-norm program built
from the shared :class:`poise._conic.ForceModel` and solved with Clarabel, every answer checked in
world units, with the friction-reserve program and the witness polish (:mod:`poise._witness`) for
CoMs at the region's boundary. It answers every stance and every CoM the dedicated route does not,
and is the oracle the tests check the dedicated route against.
"""

from __future__ import annotations

import numpy as np

from ._conic import (
    ForceModel,
    clarabel_settings,
    cone_distance,
    cone_residual,
    cone_rows,
    csc,
    max_reserve,
    solver_failure,
    status_name,
)
from ._witness import polish_witness
from .contacts import Contacts
from .errors import SolverError

#: A witness is accepted when its balance and cone residuals are below this, relative to the
#: weight (forces) or weight times stance size (torques; plus eps times the stance's distance
#: from the origin, the rounding of its coordinates, which far from the origin is the larger).
#: A CoM accepted this way may lie outside a region's certified outer polygon by about this much
#: times the stance size (or that rounding).
FEASIBILITY_TOL = 1e-9



def clarabel_program(model: ForceModel):
    """The general route's least-norm program for one stance, built from the shared force model.

    ``minimize |v|^2 / 2`` subject to the balance rows of eq. 1 (``model.force_rows``,
    ``model.torque_rows``, reduced to an independent set) ``= b(com)`` and every force in its
    cone, soft fingers' 4-d cones and force limits (:func:`poise._conic.cone_rows`). Whatever the force model adds (new variables, new
    rows, new cones) is picked up here and nowhere else.

    Parameters
    ----------
    model : ForceModel
        With ``cone="exact"``.

    Returns
    -------
    solver : clarabel.DefaultSolver
        Set up for the CoM at the contacts' centroid; re-solve for another CoM with
        ``update(b=...)``.
    basis : ndarray, shape (6, r)
        Orthonormal basis of the range of the six balance rows (``r < 6`` for collinear contacts).
    rows : ndarray, shape (r, nvar)
        The reduced balance rows ``basis.T @ [force_rows; torque_rows]``.
    h : ndarray
        The constant part of the cone rows' right-hand side (the force limits; zero otherwise).
    """
    import clarabel

    rows = np.vstack([model.force_rows, model.torque_rows])  # (6, nvar)
    u, sv, _ = np.linalg.svd(rows, full_matrices=False)
    # (contacts collinear to the rounding of their coordinates, far from the origin, are collinear)
    rank = int((sv > max(1e-12, _rounding(model.norm)) * sv[0]).sum())
    basis = u[:, :rank]
    reduced = basis.T @ rows
    g, h = cone_rows(model)
    a = np.vstack([reduced, g])
    cones = [clarabel.ZeroConeT(rank)] + model.clarabel_cones()
    # least-norm witness: minimize |f|^2 / 2 (local frames are orthonormal; soft fingers' torques,
    # normalized by the weight and the stance size, count too)
    p = csc(np.eye(model.nvar))
    b = np.concatenate([basis.T @ np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0]), h])
    solver = clarabel.DefaultSolver(p, np.zeros(model.nvar), csc(a), b, cones, clarabel_settings())
    return solver, basis, reduced, h


def _rounding(norm, *xy) -> float:
    """The rounding of world coordinates in normalized units: 8 eps times the largest of the
    contacts' centroid and ``xy`` (absolute values) over the stance size."""
    far = max([float(np.abs(norm.center).max())] + [float(np.abs(np.asarray(v, dtype=float)).max()) for v in xy])
    return 8 * np.finfo(float).eps * far / norm.length


class _PointTester:
    """The general route for one stance: one Clarabel program (:func:`clarabel_program`); each CoM
    changes only the right-hand side (``update(b=)``).

    The six balance rows are rank deficient when the contacts are collinear (the torque about
    their line vanishes): the rows are reduced to an independent set once, and a CoM whose
    right-hand side leaves their range (off the contacts' line) is infeasible at once.
    """

    def __init__(self, contacts: Contacts):
        self.contacts = contacts
        self.model = ForceModel(contacts, "exact")
        self.solver, self.basis, self.rows, self._h = clarabel_program(self.model)
        self.rank = self.rows.shape[0]
        # without force limits every constraint is a cone: a right-hand side may be scaled (_scaled)
        self._cone = not np.any(self._h)
        self.torques = None  # the last witness's torsional torques (k,), unit weight [m]

    def _full(self, com_n: np.ndarray) -> np.ndarray:
        # normalized: force = e; torque = p' x e = (y', -x', 0)
        return np.array([0.0, 0.0, 1.0, com_n[1], -com_n[0], 0.0])

    def _scaled(self, full: np.ndarray):
        """``(full / t, t)``: a far CoM's right-hand side divided by its largest entry ``t`` when that
        exceeds ``equilibrium.FAR_RHS`` and every constraint is a cone (no force limits), else
        ``(full, 1)``. Forces solving the scaled rows, times ``t``, solve the original ones; at a CoM
        1e154 stance sizes away the unscaled programs failed (a ``SolverError``)."""
        from .equilibrium import FAR_RHS

        m = float(np.abs(full).max())
        if self._cone and m > FAR_RHS:
            return full / m, m
        return full, 1.0

    def _rhs(self, full: np.ndarray) -> np.ndarray:
        return np.concatenate([self.basis.T @ full, self._h])

    def _off_range(self, full: np.ndarray, com_xy) -> bool:
        """Whether the balance rows' right-hand side leaves their range (collinear contacts and a
        CoM off their line) by more than 1e-10 plus the rounding of the coordinates (:func:`_rounding`)."""
        m = max(float(np.abs(full).max()), 1.0)  # (measured on full / m: a far CoM's squares overflow)
        u = full / m
        return bool(np.linalg.norm(u - self.basis @ (self.basis.T @ u)) > (1e-10 + _rounding(self.model.norm, com_xy)) / m)

    def test(self, com_xy: np.ndarray):
        """``(feasible, forces or None, decided)`` from the least-norm program; ``decided`` is False
        where interior-point steps stalled (at the very edge of the region, or just outside it):
        the caller decides with the always-feasible friction-reserve program instead."""
        model = self.model
        full = self._full(model.norm.xy_from_world(com_xy))
        if self._off_range(full, com_xy):
            return False, None, True  # off the range of the balance rows: no forces at all balance it
        full, t = self._scaled(full)
        b = self._rhs(full)
        self.solver.update(b=b)
        sol = self.solver.solve()
        st = status_name(sol.status)
        if st == "failed":
            return False, None, False
        if st == "infeasible":
            return False, None, True
        if st != "optimal":
            raise solver_failure(f"equilibrium test at CoM {np.asarray(com_xy).tolist()}", sol.status)
        with np.errstate(over="ignore"):
            v = np.asarray(sol.x) * t
        if not np.isfinite(v).all():
            # forces beyond double range (a CoM ~1e300 m out on a squeezing stance): no witness
            # can be given; the friction-reserve program decides
            return False, None, False
        self.torques = model.torques(v)
        return True, model.forces(v), True

    def reserve_answer(self, com_xy: np.ndarray, *, tight: bool = False):
        """``(forces (k, 3) or None, r)``: the friction-reserve program's forces at ``com_xy`` and
        its reserve ``r`` (``r < 0``: the forces leave their cones by about ``-r``; ``None, -inf``
        when the CoM is off the balance rows' range). ``tight``: at Clarabel tolerances of
        :data:`_TIGHT_TOL` (for CoMs within about 1e-8 of the stance size of the boundary, where the
        default tolerances leave the reserve's sign to rounding)."""
        full = self._full(self.model.norm.xy_from_world(com_xy))
        if self._off_range(full, com_xy):
            return None, -np.inf
        full, t = self._scaled(full)
        rhs = self._rhs(full)[: self.rank]
        if tight:
            # (1e-14 with the KKT ratio too; where Clarabel cannot get there, 1e-12 as before)
            for tol, ratio in ((_TIGHT_TOL, _TIGHT_TOL), (1e-12, None)):
                settings = dict(tol_gap_abs=tol, tol_gap_rel=tol, tol_feas=tol, max_iter=300)
                if ratio is not None:
                    settings["tol_ktratio"] = ratio
                st, v, r = max_reserve(self.model, self.rows, rhs, **settings)
                if st in ("optimal", "infeasible"):
                    break
        else:
            settings = {}
            st, v, r = max_reserve(self.model, self.rows, rhs)
        if st not in ("optimal", "infeasible"):
            # without Clarabel's equilibration (its row scaling): on a far, nearly collinear stance
            # (tests/test_audit_region.py) every program failed on one machine's rounding at a CoM
            # whose reserve is 5e-11, and this solved it; the caller checks the answer's residuals
            st, v, r = max_reserve(self.model, self.rows, rhs, **settings, equilibrate_enable=False)
        if st == "infeasible":
            return None, -np.inf
        if st != "optimal":
            raise solver_failure("equilibrium test", st)
        with np.errstate(over="ignore"):
            v, r = np.asarray(v) * t, r * t
        if not np.isfinite(v).all():
            # the reserve's forces on the scaled load, scaled back, leave double range (the reserve
            # program does not minimize them: on poise.scenes' chimney at a CoM 1e300 m out they
            # are 2e8 times the least-norm ones): no representable witness, as before, and no
            # overflow warning from a right answer
            return None, r
        self.torques = self.model.torques(v)
        return self.model.forces(v), r


#: Clarabel's tolerances for the last word on a CoM at the boundary (see ``_PointTester.reserve_answer``;
#: its KKT ratio too: at 1e-12 with the default ratio of 1e-8, Clarabel stopped where the default
#: tolerances had, with a claimed reserve of 1.6e-9 and forces 4.8e-8 outside a cone, on a CoM 7e-9
#: of the stance inside the region; at 1e-14 they are 2.3e-10 outside, within FEASIBILITY_TOL).
_TIGHT_TOL = 1e-14


def _accept(r: dict, forces: np.ndarray, tol_force: float, tol_torque: float) -> bool:
    """Residuals small relative to the weight or to the largest force, whichever is larger."""
    big = max(1.0, float(np.abs(forces).max()))
    return r["force"] <= tol_force * big and r["torque"] <= tol_torque * big and r["cone"] <= tol_force * big


def _residuals(contacts: Contacts, forces: np.ndarray, com_xy: np.ndarray, weight: float, torques=None) -> dict:
    """Largest violations of eq. 1 (forces; torques about the contacts' centroid, so that far from
    the world origin the lever arms do not magnify rounding) and of the cones (and force limits).
    ``torques`` (k,): soft fingers' torques about their normals, part of the torque balance."""
    if torques is not None or contacts.has_force_limits:
        c = contacts.points.mean(axis=0)
        p = contacts.points - c
        fsum = forces.sum(axis=0) - np.array([0.0, 0.0, weight])
        com3 = np.array([com_xy[0] - c[0], com_xy[1] - c[1], 0.0])
        # torque balance: sum (x_i - c) x f_i (+ tau_i n_i) = (x - c) x (W e)
        tau = np.cross(p, forces).sum(axis=0) - weight * np.cross(com3, np.array([0.0, 0.0, 1.0]))
        if torques is not None:
            tau = tau + np.asarray(torques) @ contacts.normals
        return {
            "force": float(np.abs(fsum).max()),
            "torque": float(np.abs(tau).max()),
            "cone": float(cone_residual(contacts, forces, torques).max()),
        }
    r = _residuals_stack(contacts.points, contacts.normals, contacts.tangent_s, contacts.tangent_t, contacts.mu,
                         forces[None], np.asarray(com_xy, dtype=float)[None], weight)
    return {key: float(v[0]) for key, v in r.items()}


def _residuals_stack(points, normals, tan_s, tan_t, mu, forces, com_xy, weight) -> dict:
    """:func:`_residuals` vectorized: forces (n, k, 3), com_xy (n, 2); contacts (k, ...) or (n, k, ...).

    Returns arrays of shape (n,) (NaN where the forces are NaN).
    """
    c = points.mean(axis=-2)  # (3,) or (n, 3)
    p = points - c[..., None, :]
    fsum = forces.sum(axis=-2)
    fsum[..., 2] -= weight
    d = com_xy - c[..., :2]  # (n, 2)
    # torque balance: sum (x_i - c) x f_i = (x - c) x (W e) = W (d_y, -d_x, 0)
    px, py, pz = p[..., 0], p[..., 1], p[..., 2]
    fx, fy, fz = forces[..., 0], forces[..., 1], forces[..., 2]
    tau = np.stack([(py * fz - pz * fy).sum(axis=-1) - weight * d[..., 1],
                    (pz * fx - px * fz).sum(axis=-1) + weight * d[..., 0],
                    (px * fy - py * fx).sum(axis=-1)], axis=-1)
    fn = (forces * normals).sum(axis=-1)
    fs = (forces * tan_s).sum(axis=-1)
    ft = (forces * tan_t).sum(axis=-1)
    cone = cone_distance(np.hypot(fs, ft), fn, mu)
    return {"force": np.abs(fsum).max(axis=-1), "torque": np.abs(tau).max(axis=-1), "cone": cone.max(axis=-1)}


def _torque_reach(contacts: Contacts) -> float:
    """The largest horizontal torque about the contacts' centroid, per unit weight [m], that forces
    within every contact's force limit can apply (``inf`` unless every contact is limited).

    A force with normal part ``f_n <= t_i`` in its cone has ``|f| <= t_i sqrt(1 + mu_i^2)``, and a
    soft finger's torque ``|tau_i| <= e_i mu_i t_i``; a CoM farther than the sum of
    ``t_i (|x_i - x_0| sqrt(1 + mu_i^2) + e_i mu_i)`` from the centroid ``x_0`` (horizontally) needs
    more torque than that, so no forces balance it. (The conic solvers failed on such CoMs 1e154
    stance sizes away, where the forces cannot be scaled: the limits are not cones.)
    """
    t = contacts.max_normal_force
    if t is None or not np.isfinite(t).all():
        return np.inf
    r = np.linalg.norm(contacts.points - contacts.points.mean(axis=0), axis=1)
    e = np.zeros(contacts.k) if contacts.torsional is None else contacts.torsional
    return float(np.sum(t * (r * np.sqrt(1.0 + contacts.mu**2) + e * contacts.mu)))


def _general_tests(contacts: Contacts, coms: np.ndarray, feas, forces, res, route, index, torques=None) -> None:
    """The general route (Clarabel) for the CoMs ``coms[index]``, writing unit-weight answers in place
    (and soft fingers' torques into ``torques`` (n, k), if given)."""
    if not len(index):
        return
    tester = _PointTester(contacts)
    # (the polish models plain point contacts: Coulomb cones, no force limits, no torsion)
    polish = torques is None and not contacts.has_force_limits and not contacts.has_torsion
    tol_force = FEASIBILITY_TOL
    tol_torque = FEASIBILITY_TOL * contacts.scale + np.finfo(float).eps * float(np.abs(contacts.points.mean(axis=0)).max())
    reach = _torque_reach(contacts)
    centroid = contacts.points.mean(axis=0)[:2]
    for j in index:
        c = coms[j]
        route[j] = "clarabel"
        if np.hypot(*(c - centroid)) > 2.0 * reach + 1e-6 * contacts.scale:
            continue  # more torque than the force limits allow: infeasible (_torque_reach)
        ok, f, decided = tester.test(c)
        candidates = []
        if ok:
            r = _residuals(contacts, f, c, 1.0, None if torques is None else tester.torques)
            ok = _accept(r, f, tol_force, tol_torque)
            candidates.append(f)
        if not ok:
            # an interior-point answer that is only "almost" solved, or "infeasible" within the
            # solver's tolerance (a CoM on the boundary, large internal forces far from the
            # contacts, a stance far from the origin): decide with the always-feasible
            # friction-reserve program, at the default tolerances and, failing those, tight ones
            # (a reserve of 1e-11 is within the default tolerances' rounding: seen on steep,
            # low-friction stances with CoMs 1e-9 of the stance size inside the region)
            ok, f, r = _by_reserves(contacts, tester, c, candidates, tol_force, tol_torque, torques is not None, decided)
            if not ok and polish and candidates:
                # answers to the solver's tolerance only (a few 1e-9, seen on numeric regions'
                # inner vertices): polish each onto its active cones
                ok, f, r = _polished(contacts, candidates, c, tol_force, tol_torque)
            if not ok:
                continue
        feas[j] = True
        forces[j] = f
        if torques is not None:
            torques[j] = tester.torques
        for key in res:
            res[key][j] = r[key]


#: A friction reserve below this (relative to the weight or the largest force) decides "infeasible"
#: without the tight re-solve and the polish (uncertified regions of huge internal forces have
#: polishable answers with reserves down to -1e-7).
_RESERVE_CLEAR = 1e-6


def _by_reserves(contacts, tester, com, candidates, tol_force, tol_torque, torsion: bool, decided: bool = True):
    """The friction-reserve program at the default, then the tight tolerances: ``(True, forces,
    residuals)`` for the first answer with reserve ``>= -FEASIBILITY_TOL`` whose residuals pass;
    every answer near the cones is appended to ``candidates`` (for the polish). ``decided``: whether
    the least-norm program gave an answer; if it did not, and neither reserve program does, the
    solver's failure is raised (nothing decided the CoM)."""
    failure = None
    for tight in (False, True):
        try:
            f, res = tester.reserve_answer(com, tight=tight)
        except SolverError as exc:
            # (a second opinion that failed decides nothing: the least-norm answer stands, and
            # the polish may still certify what the solvers found)
            failure = exc
            continue
        decided = True
        if f is None or res < -_RESERVE_CLEAR * max(1.0, float(np.abs(f).max())):
            break
        candidates.append(f)
        if res >= -FEASIBILITY_TOL:
            r = _residuals(contacts, f, com, 1.0, tester.torques if torsion else None)
            if _accept(r, f, tol_force, tol_torque):
                return True, f, r
    if not decided:
        raise failure
    return False, None, None


def _polished(contacts: Contacts, candidates, com, tol_force: float, tol_torque: float):
    """``(True, forces, residuals)`` for the first of the solver's answers (each (k, 3), unit
    weight) that :func:`poise._witness.polish_witness` turns into an accepted witness at ``com``."""
    for f in candidates:
        g = polish_witness(contacts, f, com)
        if g is not None:
            r = _residuals(contacts, g, com, 1.0)
            if _accept(r, g, tol_force, tol_torque):
                return True, g, r
    return False, None, None
