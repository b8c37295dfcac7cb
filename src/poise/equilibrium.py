"""The exact equilibrium test: can these contacts hold the body still with its CoM here? (eq. 1)

For a CoM position ``(x, y)`` the balance conditions of eq. 1 are six linear equations in the
contact forces,

    sum_i f_i = W e,        sum_i x_i x f_i = W (y, -x, 0),

and each force must lie in its exact Coulomb cone (eq. 2). poise solves the second-order-cone
program that, among all balancing forces, finds the one of least norm (a unique, physically tame
witness), with Clarabel. Infeasibility comes with Clarabel's certificate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._conic import (
    ForceModel,
    clarabel_settings,
    cone_residual,
    cone_rows,
    csc,
    max_reserve,
    solver_failure,
    status_name,
)
from .contacts import Contacts
from .errors import InputError

__all__ = ["EquilibriumResult", "equilibrium", "FEASIBILITY_TOL"]

#: A witness is accepted when its balance and cone residuals are below this, relative to the
#: weight (forces) or weight times stance size (torques). A CoM accepted this way may lie outside
#: a region's certified outer polygon by about this much times the stance size.
FEASIBILITY_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class EquilibriumResult:
    """Answer of :func:`equilibrium`.

    Attributes
    ----------
    feasible : bool or ndarray of bool, shape (n,)
        Whether balancing forces exist in the cones.
    forces : ndarray, shape (k, 3) or (n, k, 3)
        Witness contact forces [N] (for ``weight`` in newtons), the least-norm balancing set; NaN
        where infeasible.
    residual : dict
        ``"force"`` [N] and ``"torque"`` [N m]: largest violation of eq. 1's force and torque rows
        (torques about the contacts' centroid);
        ``"cone"`` [N]: largest ``max(0, |f_t| - mu f_n)``. Floats, or arrays of shape (n,). NaN
        where infeasible.
    com_xy : ndarray, shape (2,) or (n, 2)
        The CoM positions tested [m].
    weight : float
        ``W`` [N].
    torques : ndarray of shape (k,) or (n, k), or None
        Soft-finger contacts: the witness torques about each contact's normal [N m] (zero for point
        contacts); ``None`` when no contact is a soft finger.

    With ``disturbances``, ``forces`` (and ``torques``) gain an axis after ``n``: one witness per
    disturbance vertex, shape (m, k, 3) or (n, m, k, 3), and the residuals are the largest over them.
    """

    feasible: bool | np.ndarray
    forces: np.ndarray
    residual: dict
    com_xy: np.ndarray
    weight: float
    torques: np.ndarray | None = None

    def to_dict(self) -> dict:
        """The JSON form of ``poise check --json``: feasible, forces, residual, com_xy, weight (and
        torques [N m] for soft fingers)."""

        def clean(a):
            a = np.asarray(a, dtype=float)
            return np.where(np.isfinite(a), a, np.nan).tolist() if a.ndim else (float(a) if np.isfinite(a) else None)

        forces = np.asarray(self.forces, dtype=float)
        return {
            "feasible": np.asarray(self.feasible).tolist(),
            "com_xy": np.asarray(self.com_xy, dtype=float).tolist(),
            "weight": float(self.weight),
            "forces": None if not np.isfinite(forces).all() and np.asarray(self.feasible).ndim == 0 else _nan_to_none(forces),
            "residual": {key: clean(v) for key, v in self.residual.items()},
            **({} if self.torques is None else {"torques": _nan_to_none(np.asarray(self.torques, dtype=float))}),
        }


def _nan_to_none(a: np.ndarray):
    if a.ndim == 0:
        return float(a) if np.isfinite(a) else None
    return [_nan_to_none(x) for x in a]


class _PointTester:
    """One Clarabel problem for a stance; each CoM changes only the right-hand side (``update(b=)``).

    The six balance rows are rank deficient when the contacts are collinear (the torque about
    their line vanishes): the rows are reduced to an independent set once, and a CoM whose
    right-hand side leaves their range (off the contacts' line) is infeasible at once.
    """

    def __init__(self, contacts: Contacts):
        import clarabel

        self.contacts = contacts
        self.model = model = ForceModel(contacts, "exact")
        rows = np.vstack([model.force_rows, model.torque_rows])  # (6, nvar)
        u, sv, _ = np.linalg.svd(rows, full_matrices=False)
        rank = int((sv > 1e-12 * sv[0]).sum())
        self.basis = u[:, :rank]  # (6, r): range of the balance rows
        self.rows = self.basis.T @ rows
        # the cones, soft fingers' 4-d cones and force limits of the shared ForceModel
        g, self._h = cone_rows(model)
        a = np.vstack([self.rows, g])
        self.rank = rank
        cones = [clarabel.ZeroConeT(rank)] + model.clarabel_cones()
        n = model.nvar
        # least-norm witness: minimize |f|^2 / 2 (local frames are orthonormal; soft fingers'
        # torques, normalized by the weight and the stance size, count too)
        self._p = csc(np.eye(n))
        self._a = csc(a)
        self._cones = cones
        self.torques = None  # the last witness's torsional torques (k,), unit weight [m]
        self.solver = clarabel.DefaultSolver(self._p, np.zeros(n), self._a, self._rhs(self._full(np.zeros(2))), cones, clarabel_settings())

    def _full(self, com_n: np.ndarray) -> np.ndarray:
        # normalized: force = e; torque = p' x e = (y', -x', 0)
        return np.array([0.0, 0.0, 1.0, com_n[1], -com_n[0], 0.0])

    def _rhs(self, full: np.ndarray) -> np.ndarray:
        return np.concatenate([self.basis.T @ full, self._h])

    def test(self, com_xy: np.ndarray):
        model = self.model
        full = self._full(model.norm.xy_from_world(com_xy))
        if np.linalg.norm(full - self.basis @ (self.basis.T @ full)) > 1e-10:
            return False, None  # off the range of the balance rows: no forces at all balance it
        b = self._rhs(full)
        self.solver.update(b=b)
        sol = self.solver.solve()
        st = status_name(sol.status)
        if st == "failed":
            # At the very edge of the region (or just outside it) interior-point steps can stall on
            # the least-norm program. Decide with the friction-reserve program instead, which is
            # always strictly feasible: maximize r with |f_t| <= mu f_n - r (r <= 1).
            return self._by_reserve(b)
        if st == "infeasible":
            return False, None
        if st != "optimal":
            raise solver_failure(f"equilibrium test at CoM {np.asarray(com_xy).tolist()}", sol.status)
        v = np.asarray(sol.x)
        self.torques = model.torques(v)
        return True, model.forces(v)

    def reserve_test(self, com_xy: np.ndarray):
        full = self._full(self.model.norm.xy_from_world(com_xy))
        return self._by_reserve(self._rhs(full))

    def _by_reserve(self, b: np.ndarray):
        st, v, r = max_reserve(self.model, self.rows, b[: self.rank])
        if st == "infeasible":
            return False, None
        if st != "optimal":
            raise solver_failure("equilibrium test", st)
        if r < -FEASIBILITY_TOL:
            return False, None
        self.torques = self.model.torques(v)
        return True, self.model.forces(v)


def _accept(r: dict, forces: np.ndarray, tol_force: float, tol_torque: float) -> bool:
    """Residuals small relative to the weight or to the largest force, whichever is larger."""
    big = max(1.0, float(np.abs(forces).max()))
    return r["force"] <= tol_force * big and r["torque"] <= tol_torque * big and r["cone"] <= tol_force * big


def _residuals(contacts: Contacts, forces: np.ndarray, com_xy: np.ndarray, weight: float, torques=None) -> dict:
    """Largest violations of eq. 1 (forces; torques about the contacts' centroid, so that far from
    the world origin the lever arms do not magnify rounding) and of the cones (and force limits).
    ``torques`` (k,): soft fingers' torques about their normals, part of the torque balance."""
    c = contacts.points.mean(axis=0)
    p = contacts.points - c
    fsum = forces.sum(axis=0) - np.array([0.0, 0.0, weight])
    com3 = np.array([com_xy[0] - c[0], com_xy[1] - c[1], 0.0])
    # torque balance: sum (x_i - c) x f_i = (x - c) x (W e)
    tau = np.cross(p, forces).sum(axis=0) - weight * np.cross(com3, np.array([0.0, 0.0, 1.0]))
    if torques is not None:
        tau = tau + np.asarray(torques) @ contacts.normals
    return {
        "force": float(np.abs(fsum).max()),
        "torque": float(np.abs(tau).max()),
        "cone": float(cone_residual(contacts, forces, torques).max()),
    }


def equilibrium(contacts: Contacts, com_xy, *, weight: float = 1.0, acceleration=None, com_height=None,
                disturbances=None, gravity: float | None = None) -> EquilibriumResult:
    """Exact equilibrium test at one or many CoM positions, with witness forces (eq. 1, 2).

    Parameters
    ----------
    contacts : Contacts
        Point contacts, or with force limits / soft fingers (exact in the same program).
    com_xy : array_like, shape (2,) or (n, 2)
        Horizontal CoM position(s) [m]. The CoM height does not matter (Prop. 2.1) unless the
        effective gravity is tilted.
    weight : float, optional
        The body's weight ``W`` [N] the forces are scaled to. Default 1.
    acceleration, com_height, disturbances, gravity : optional
        The CoM's acceleration (3,) [m/s^2], its height [m, world z] (required when ``g - a`` or a
        disturbance tilts the effective gravity), forces at the CoM (m, 3) in units of the weight
        (feasible means feasible against each, so against their convex hull), and ``g0`` [m/s^2]
        (default :data:`poise.loads.STANDARD_GRAVITY`). See :func:`poise.region` and
        docs/conventions.md, "Accelerations and pushes".

    Returns
    -------
    EquilibriumResult
        Scalars for one position, arrays (leading axis n) for many. The solver object is built once
        and re-solved for each position.

    Raises
    ------
    InputError
        ``com_xy`` of the wrong shape or not finite, ``weight`` not positive.

    Examples
    --------
    >>> import poise
    >>> flat = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.3)
    >>> poise.equilibrium(flat, [0.2, 0.2]).feasible, poise.equilibrium(flat, [0.8, 0.8]).feasible
    (True, False)
    """
    if not isinstance(contacts, Contacts):
        raise InputError(f"contacts must be a poise.Contacts, got {type(contacts).__name__}")
    try:
        com = np.asarray(com_xy, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"com_xy must be numbers with shape (2,) or (n, 2), got {com_xy!r}") from exc
    if com.shape[-1:] != (2,) or com.ndim > 2:
        raise InputError(f"com_xy must have shape (2,) or (n, 2), got {com.shape}")
    if not np.isfinite(com).all():
        raise InputError("com_xy must be finite numbers")
    try:
        weight = float(weight)
    except (TypeError, ValueError) as exc:
        raise InputError(f"weight must be a positive number [N], got {weight!r}") from exc
    if not (np.isfinite(weight) and weight > 0):
        raise InputError(f"weight must be a positive number [N], got {weight!r}")
    single = com.ndim == 1
    if acceleration is not None or disturbances is not None or com_height is not None or gravity is not None:
        return _loaded(contacts, com, weight, single, acceleration, com_height, disturbances, gravity)
    tester = _PointTester(contacts)
    coms = com.reshape(-1, 2)
    n, k = len(coms), contacts.k
    feas = np.zeros(n, dtype=bool)
    forces = np.full((n, k, 3), np.nan)
    soft = contacts.has_torsion
    torques = np.full((n, k), np.nan) if soft else None
    res = {key: np.full(n, np.nan) for key in ("force", "torque", "cone")}
    tol_force = FEASIBILITY_TOL
    tol_torque = FEASIBILITY_TOL * contacts.scale
    for j, c in enumerate(coms):
        ok, f = tester.test(c)
        if not ok:
            continue
        r = _residuals(contacts, f, c, 1.0, tester.torques if soft else None)
        if not _accept(r, f, tol_force, tol_torque):
            # an interior-point answer that is only "almost" solved (large internal forces far from
            # the contacts): decide with the always-feasible friction-reserve program
            ok, f = tester.reserve_test(c)
            if not ok:
                continue
            r = _residuals(contacts, f, c, 1.0, tester.torques if soft else None)
            if not _accept(r, f, tol_force, tol_torque):
                continue
        feas[j] = True
        forces[j] = f * weight
        if soft:
            torques[j] = tester.torques * weight
        for key in res:
            res[key][j] = r[key] * weight
    if single:
        return EquilibriumResult(bool(feas[0]), forces[0], {key: float(v[0]) for key, v in res.items()}, com.copy(), weight,
                                 None if torques is None else torques[0])
    return EquilibriumResult(feas, forces, res, coms.copy(), weight, torques)


def _loaded(contacts, com, weight, single, acceleration, com_height, disturbances, gravity) -> EquilibriumResult:
    """The point test under an effective gravity (poise.loads): each load vertex in its turned frame."""
    from .loads import STANDARD_GRAVITY, equilibrium_under_loads

    coms = com.reshape(-1, 2)
    feas, forces, torques, res = equilibrium_under_loads(
        contacts, coms, equilibrium, weight=weight, acceleration=acceleration, com_height=com_height,
        disturbances=disturbances, gravity=STANDARD_GRAVITY if gravity is None else gravity)
    if disturbances is None:  # one load: no vertex axis
        forces, torques = forces[:, 0], torques[:, 0]
    if not contacts.has_torsion:
        torques = None
    if single:
        return EquilibriumResult(bool(feas[0]), forces[0], {key: float(v[0]) for key, v in res.items()}, com.copy(), weight,
                                 None if torques is None else torques[0])
    return EquilibriumResult(feas, forces, res, coms.copy(), weight, torques)
