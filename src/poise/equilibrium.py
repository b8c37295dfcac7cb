"""The exact equilibrium test: can these contacts hold the body still with its CoM here? (eq. 1)

For a CoM position ``(x, y)`` the balance conditions of eq. 1 are six linear equations in the
contact forces,

    sum_i f_i = W e,        sum_i x_i x f_i = W (y, -x, 0),

and each force must lie in its exact Coulomb cone (eq. 2). poise answers with the balancing forces
of least norm (a unique, physically tame witness), found by one of two routes:

* the **dedicated route** (:mod:`poise._dual`, compiled by :mod:`poise._dual_kernel` with numba):
  semismooth Newton on the six-dimensional dual of the least-norm program. Every answer carries a
  certificate that is checked exactly: a witness in the cones with balance residual below 1e-13
  (unit weight and size), or a Farkas vector separating the CoM from every balancing force set.
  It handles plain point contacts (:func:`dedicated_applies`) that are not collinear;
* the **general route** (:func:`clarabel_program`): the same program built from the shared
  :class:`poise._conic.ForceModel` and solved with Clarabel. It answers every problem the
  dedicated route does not, and every point that route cannot certify (within about 1e-9 of the
  region's boundary). It is also the oracle the tests check the dedicated route against. At the
  boundary its interior-point answer can balance the CoM only to its own tolerance (a few 1e-9);
  such an answer is polished onto the balance equations with each contact kept on its active
  part of the cone (:mod:`poise._witness`) before it is accepted or rejected.

Many CoMs of one stance are screened first by the Farkas certificates found so far: each is a
certified outer half-plane of the CoM plane (:func:`poise._dual.screened_tests`), so most
infeasible CoMs of a batch cost one matrix product instead of a Newton solve.

:func:`equilibrium_many` tests many stances, one CoM each, grouped by the number of contacts and
vectorized across stances.
"""

from __future__ import annotations

import dataclasses
import weakref
from dataclasses import dataclass

import numpy as np

from . import _dual
from ._conic import cone_distance
from ._general import (  # noqa: F401  (clarabel_program, _PointTester, _accept, _residuals: re-exported)
    FEASIBILITY_TOL,
    _accept,
    _general_tests,
    _PointTester,
    _residuals,
    _residuals_stack,
    clarabel_program,
)
from .contacts import Contacts, tangent_frames
from .errors import InputError

__all__ = ["EquilibriumResult", "ManyResult", "equilibrium", "equilibrium_many", "dedicated_applies", "FEASIBILITY_TOL"]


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
        ``"cone"`` [N]: largest distance of a force to its cone (:func:`poise._conic.cone_distance`;
        a pulling force counts in full, whatever mu). Floats, or arrays of shape (n,). NaN
        where infeasible.
    com_xy : ndarray, shape (2,) or (n, 2)
        The CoM positions tested [m].
    weight : float
        ``W`` [N].
    route : str or ndarray of str, shape (n,)
        Which solver answered: ``"dual"`` (the dedicated route, certified) or ``"clarabel"``.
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
    route: str | np.ndarray = "clarabel"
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


#: The Contacts fields the dedicated route models: plain point contacts with Coulomb cones.
_PLAIN_FIELDS = ("points", "normals", "mu", "name", "tangent_s", "tangent_t", "_frame_angle")
_EXTRA_FIELDS = tuple(f for f in dataclasses.fields(Contacts) if f.name not in _PLAIN_FIELDS)


def dedicated_applies(contacts: Contacts) -> bool:
    """Whether the dedicated solver models this stance: plain point contacts with Coulomb cones.

    Any :class:`Contacts` field beyond points, normals and mu (force limits, torsional friction,
    ...) that is set to something other than ``None`` or its default sends the stance to the
    general route, which builds its program from the shared force model. A new feature that the
    dedicated solver learns to handle is added here; until then it is handled correctly, only
    more slowly. Collinear contacts also take the general route (their balance rows are rank
    deficient).
    """
    for f in _EXTRA_FIELDS:
        value = getattr(contacts, f.name, None)
        if value is None:
            continue
        if f.default is not dataclasses.MISSING and value is f.default:
            continue
        return False
    return contacts.k >= 3


class _Plain:
    """Cached dedicated-route data of one stance (balance rows, frames, collinearity)."""

    __slots__ = ("a", "center", "length", "frames", "ok", "p", "mu1", "scale", "work")

    def __init__(self, contacts: Contacts):
        pts, nrm = contacts.points[None], contacts.normals[None]
        ts, tt = contacts.tangent_s[None], contacts.tangent_t[None]
        self.a, center, length = _dual.plain_rows(pts, nrm, ts, tt)
        self.center, self.length = center[0], float(length[0])
        self.frames = np.stack([contacts.tangent_s, contacts.tangent_t, contacts.normals], axis=2)  # (k, 3, 3)
        self.ok = bool(dedicated_applies(contacts) and not _collinear_stack(pts)[0])
        self.p = contacts.points - contacts.points.mean(axis=0)  # about the centroid (residuals)
        self.mu1 = np.ascontiguousarray(contacts.mu[None], dtype=float)
        self.scale = contacts.scale
        k = contacts.k
        # one-point work arrays for the compiled kernel: which, status, v, y
        self.work = (np.zeros(1, dtype=np.int64), np.zeros(1, dtype=np.int64), np.zeros((1, 3 * k)), np.zeros((1, 6)))


#: Without the compiled kernel, batches smaller than this take the general route.
_NUMPY_MIN_BATCH = 8


def _compiled() -> bool:
    from . import _dual_kernel
    from ._jit import lazy

    return lazy(_dual_kernel._STATE, _dual_kernel.kernel) is not None


_NAN_RES = {"force": float("nan"), "torque": float("nan"), "cone": float("nan")}


def _single_dedicated(contacts: Contacts, data: _Plain, com: np.ndarray, weight: float):
    """The dedicated route for one CoM with as few array operations as possible (the planner's
    single call); ``None`` if it cannot certify the answer (the general route then decides)."""
    from ._dual_kernel import kernel

    fn = kernel()  # (the caller checked that it exists)
    q0 = (com[0] - data.center[0]) / data.length
    q1 = (com[1] - data.center[1]) / data.length
    if max(abs(q0), abs(q1)) > FAR_RHS:
        return None  # (the batched route scales its right-hand side: far_factors)
    b = np.array([[0.0, 0.0, 1.0, q1, -q0, 0.0]])
    which, status, v, y = data.work
    fn(data.a, which, b, data.mu1, status, v, y)
    st, v = int(status[0]), v[0].reshape(-1, 3)
    k = contacts.k
    if st == _dual.INFEASIBLE:
        return EquilibriumResult(False, np.full((k, 3), np.nan), dict(_NAN_RES), com.copy(), weight, "dual")
    if st != _dual.FEASIBLE:
        return None
    f = np.einsum("kab,kb->ka", data.frames, v)
    # eq. 1 residuals (as _residuals_stack): forces, torques about the centroid, cones
    fsum = f.sum(axis=0)
    fsum[2] -= 1.0
    p = data.p
    tau = (p[:, [1, 2, 0]] * f[:, [2, 0, 1]] - p[:, [2, 0, 1]] * f[:, [1, 2, 0]]).sum(axis=0)
    c = contacts.points.mean(axis=0)
    tau[0] -= com[1] - c[1]
    tau[1] += com[0] - c[0]
    local = np.einsum("ki,kij->kj", f, data.frames)
    r_force = float(np.abs(fsum).max())
    r_torque = float(np.abs(tau).max())
    r_cone = float(cone_distance(np.hypot(local[:, 0], local[:, 1]), local[:, 2], contacts.mu).max())
    big = max(1.0, float(np.abs(f).max()))
    if r_force > _DUAL_TOL * big or r_torque > _DUAL_TOL * data.scale * big or r_cone > _DUAL_TOL * big:
        return None
    res = {"force": r_force * weight, "torque": r_torque * weight, "cone": r_cone * weight}
    return EquilibriumResult(True, f * weight, res, com.copy(), weight, "dual")


_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _plain(contacts: Contacts) -> _Plain:
    try:
        return _CACHE[contacts]
    except KeyError:
        data = _CACHE[contacts] = _Plain(contacts)
        return data


def _collinear_stack(points: np.ndarray) -> np.ndarray:
    """Per stance (n, k, 3), whether the contacts lie on one line (relative tolerance 1e-9)."""
    p = points - points.mean(axis=1, keepdims=True)
    cov = np.einsum("nki,nkj->nij", p, p)
    # rank <= 1 iff the sum of the principal 2x2 minors (lambda1 lambda2 + ...) vanishes next to trace^2
    e2 = (cov[:, 0, 0] * cov[:, 1, 1] - cov[:, 0, 1] ** 2 + cov[:, 0, 0] * cov[:, 2, 2] - cov[:, 0, 2] ** 2
          + cov[:, 1, 1] * cov[:, 2, 2] - cov[:, 1, 2] ** 2)
    tr = cov[:, 0, 0] + cov[:, 1, 1] + cov[:, 2, 2]
    return e2 <= 1e-18 * tr * tr


#: Balance right-hand sides whose largest entry (a CoM's distance from the contacts' centroid over the
#: stance size) exceeds this are divided by it before they are solved (see :func:`far_factors`).
FAR_RHS = 1e6


def far_factors(b: np.ndarray) -> np.ndarray:
    """Per right-hand side (n, 6), the factor it is divided by before it is solved: 1, or its largest
    entry when that exceeds :data:`FAR_RHS`.

    The cones are closed under positive scaling, so ``A f = b`` has a solution in them exactly when
    ``A f = b / t`` has (with ``f`` scaled by ``t``), and a Farkas vector of one is one of the other.
    A CoM 1e154 stance sizes from the contacts squared its right-hand side past the largest double
    inside the dual solver (a ``SolverError``, or ``required_friction`` 0 for a CoM no friction holds).
    """
    m = np.abs(b).max(axis=1) if len(b) else np.zeros(0)
    return np.where(m > FAR_RHS, m, 1.0)


def _far(data: _Plain, coms: np.ndarray) -> bool:
    """Whether a CoM (n, 2) is more than :data:`FAR_RHS` stance sizes from the contacts' centroid
    (the general route's conic solver fails there: the dedicated route, scaled, decides it)."""
    return bool((np.abs(coms - data.center[:2]) > FAR_RHS * data.length).any())


def _rhs(com_n: np.ndarray) -> np.ndarray:
    """Right-hand sides (n, 6) of the six balance rows for normalized CoMs (n, 2)."""
    b = np.zeros((len(com_n), 6))
    b[:, 2] = 1.0
    b[:, 3] = com_n[:, 1]
    b[:, 4] = -com_n[:, 0]
    return b


def _check_weight(weight) -> float:
    try:
        weight = float(weight)
    except (TypeError, ValueError) as exc:
        raise InputError(f"weight must be a positive number [N], got {weight!r}") from exc
    if not (np.isfinite(weight) and weight > 0):
        raise InputError(f"weight must be a positive number [N], got {weight!r}")
    return weight


def _check_coms(com_xy, name: str = "com_xy", allow_single: bool = True) -> np.ndarray:
    shape_text = "(2,) or (n, 2)" if allow_single else "(n, 2)"
    try:
        com = np.asarray(com_xy, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"{name} must be numbers with shape {shape_text}, got {com_xy!r}") from exc
    if com.shape[-1:] != (2,) or com.ndim > 2 or (not allow_single and com.ndim != 2):
        raise InputError(f"{name} must have shape {shape_text}, got {com.shape}")
    if not np.isfinite(com).all():
        raise InputError(f"{name} must be finite numbers")
    return com


def _dedicated_tests(contacts: Contacts, data: _Plain, coms: np.ndarray, feas, forces, res, route) -> np.ndarray:
    """The dedicated route for every CoM; returns the indices it could not certify."""
    n, k = len(coms), contacts.k
    b = _rhs((coms - data.center[:2]) / data.length)
    fac = far_factors(b)
    b /= fac[:, None]
    if n >= _SCREEN_MIN_BATCH:
        # one stance: the Farkas certificates found so far screen the points not yet decided
        status, v, _ = _dual.screened_tests(data.a[0], b, contacts.mu)
    else:
        status, v, _ = _dual.point_tests(data.a, np.zeros(n, dtype=np.int64), b, np.broadcast_to(contacts.mu, (n, k)))
    yes = status == _dual.FEASIBLE
    f = np.einsum("kab,nkb->nka", data.frames, v[yes] * fac[yes, None, None])
    r = _residuals_stack(contacts.points, contacts.normals, contacts.tangent_s, contacts.tangent_t, contacts.mu,
                         f, coms[yes], 1.0)
    big = np.maximum(1.0, np.abs(f).max(axis=(1, 2))) if len(f) else np.zeros(0)
    good = (r["force"] <= _DUAL_TOL * big) & (r["torque"] <= _DUAL_TOL * contacts.scale * big) & (r["cone"] <= _DUAL_TOL * big)
    idx = np.flatnonzero(yes)
    feas[idx[good]] = True
    forces[idx[good]] = f[good]
    for key in res:
        res[key][idx[good]] = r[key][good]
    no = status == _dual.INFEASIBLE
    decided = no.copy()
    decided[idx[good]] = True
    route[decided] = "dual"
    return np.flatnonzero(~decided)


#: Batches of at least this many CoMs are screened by cached Farkas certificates
#: (:func:`poise._dual.screened_tests`); ``inf`` turns the screen off (benchmarks compare both).
_SCREEN_MIN_BATCH = 2 * _dual.SCREEN_FIRST


#: World residuals of a dedicated-route witness (relative to the weight, or weight times size for
#: torques) above which it is re-solved by the general route; the solver's own tolerance is 1e-13.
_DUAL_TOL = 1e-11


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
        Scalars for one position, arrays (leading axis n) for many. Plain, non-collinear point
        contacts take the dedicated route (certified Newton on the dual, vectorized over the
        points); every point it cannot certify, and every other stance, takes the general route
        (Clarabel, one solver object re-solved for each position). ``route`` says which answered.
        In a batch, a CoM that a Farkas certificate found for another CoM of the batch already
        proves infeasible is answered from it (route ``"dual"``; docs/conventions.md, "Batched
        point tests over one stance").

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
    com = _check_coms(com_xy)
    weight = _check_weight(weight)
    single = com.ndim == 1
    if acceleration is not None or disturbances is not None or com_height is not None or gravity is not None:
        return _loaded(contacts, com, weight, single, acceleration, com_height, disturbances, gravity)
    data = _plain(contacts)
    compiled = _compiled()
    if single and data.ok and compiled:
        fast = _single_dedicated(contacts, data, com, weight)
        if fast is not None:
            return fast
    coms = com.reshape(-1, 2)
    n, k = len(coms), contacts.k
    feas = np.zeros(n, dtype=bool)
    forces = np.full((n, k, 3), np.nan)
    res = {key: np.full(n, np.nan) for key in ("force", "torque", "cone")}
    route = np.full(n, "clarabel", dtype="<U8")  # ("dual" or "clarabel"; an object array costs 0.5 us a point to convert)
    torques = np.full((n, k), np.nan) if contacts.has_torsion else None
    # without numba the numpy route pays about 1.5 ms of array overhead per call: worth it from a
    # few points on, where it beats Clarabel's 0.4 ms per point
    if data.ok and (compiled or n >= _NUMPY_MIN_BATCH or _far(data, coms)):
        rest = _dedicated_tests(contacts, data, coms, feas, forces, res, route)
    else:
        rest = np.arange(n)
    _general_tests(contacts, coms, feas, forces, res, route, rest, torques)
    forces *= weight
    for key in res:
        res[key] *= weight
    if torques is not None:
        torques *= weight
    route = route.astype(str)
    if single:
        return EquilibriumResult(bool(feas[0]), forces[0], {key: float(v[0]) for key, v in res.items()}, com.copy(),
                                 weight, str(route[0]), None if torques is None else torques[0])
    return EquilibriumResult(feas, forces, res, coms.copy(), weight, route, torques)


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
        return EquilibriumResult(bool(feas[0]), forces[0], {key: float(v[0]) for key, v in res.items()}, com.copy(),
                                 weight, torques=None if torques is None else torques[0])
    return EquilibriumResult(feas, forces, res, coms.copy(), weight, torques=torques)


@dataclass(frozen=True, eq=False)
class ManyResult:
    """Answer of :func:`equilibrium_many`: one CoM per stance.

    Attributes
    ----------
    feasible : ndarray of bool, shape (n,)
    forces : ndarray, shape (n, kmax, 3)
        Witness contact forces [N] of stance ``j`` in ``forces[j, :k_j]`` (least-norm balancing
        set); NaN where infeasible and in the padding beyond ``k_j``.
    residual : dict of ndarray, shape (n,)
        ``"force"`` [N], ``"torque"`` [N m], ``"cone"`` [N] as in :class:`EquilibriumResult`.
    com_xy : ndarray, shape (n, 2)
        The CoM positions tested [m].
    weight : float
        ``W`` [N].
    route : ndarray of str, shape (n,)
        ``"dual"`` or ``"clarabel"``, as in :class:`EquilibriumResult`.
    """

    feasible: np.ndarray
    forces: np.ndarray
    residual: dict
    com_xy: np.ndarray
    weight: float
    route: np.ndarray


def equilibrium_many(stances, coms, *, weight: float = 1.0) -> ManyResult:
    """Exact equilibrium tests of many stances, one CoM each (a planner's query; eq. 1, 2).

    Stances of plain point contacts are grouped by their number of contacts ``k``; each group's
    balance rows are built and solved at once, vectorized across stances, by the dedicated route
    (as in :func:`equilibrium`, with the same certificates). Every other stance, and every answer
    the dedicated route cannot certify, takes the general route (Clarabel) one by one.

    Parameters
    ----------
    stances : iterable of Contacts, length n
        Any mix of sizes ``k``.
    coms : array_like, shape (n, 2)
        One horizontal CoM position per stance [m].
    weight : float, optional
        The body's weight ``W`` [N]. Default 1.

    Returns
    -------
    ManyResult

    Raises
    ------
    InputError
        A stance that is not a ``Contacts`` (with its index), ``coms`` not of shape (n, 2) for n
        stances or not finite, ``weight`` not positive.

    Examples
    --------
    >>> import poise
    >>> flat = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.3)
    >>> poise.equilibrium_many([flat, flat], [[0.2, 0.2], [0.8, 0.8]]).feasible.tolist()
    [True, False]
    """
    stances = list(stances)
    for j, c in enumerate(stances):
        if not isinstance(c, Contacts):
            raise InputError(f"stances[{j}] must be a poise.Contacts, got {type(c).__name__}")
    com = _check_coms(coms, "coms", allow_single=False)
    if len(com) != len(stances):
        raise InputError(f"coms must have one row per stance: {len(stances)} stances, got coms of shape {com.shape}")
    weight = _check_weight(weight)
    n = len(stances)
    ks = np.array([c.k for c in stances], dtype=int)
    kmax = int(ks.max()) if n else 0
    feas = np.zeros(n, dtype=bool)
    forces = np.full((n, kmax, 3), np.nan)
    res = {key: np.full(n, np.nan) for key in ("force", "torque", "cone")}
    route = np.full(n, "clarabel", dtype=object)
    plain = np.array([dedicated_applies(c) for c in stances], dtype=bool)
    rest = list(np.flatnonzero(~plain))
    for k in np.unique(ks[plain]):
        idx = np.flatnonzero(plain & (ks == k))
        pts = np.stack([stances[i].points for i in idx])
        keep = ~_collinear_stack(pts)
        rest.extend(idx[~keep])
        idx, pts = idx[keep], pts[keep]
        if not len(idx):
            continue
        nrm = np.stack([stances[i].normals for i in idx])
        mu = np.stack([stances[i].mu for i in idx])
        # the least-norm witness does not depend on the tangent frames: build them at once
        ts, tt = (x.reshape(nrm.shape) for x in tangent_frames(nrm.reshape(-1, 3)))
        a, center, length = _dual.plain_rows(pts, nrm, ts, tt)
        b = _rhs((com[idx] - center[:, :2]) / length[:, None])
        fac = far_factors(b)
        b /= fac[:, None]
        status, v, _ = _dual.point_tests(a, np.arange(len(idx), dtype=np.int64), b, mu)
        frames = np.stack([ts, tt, nrm], axis=3)
        f = np.einsum("gkab,gkb->gka", frames, v * fac[:, None, None])
        r = _residuals_stack(pts, nrm, ts, tt, mu, f, com[idx], 1.0)
        big = np.maximum(1.0, np.nan_to_num(np.abs(f).max(axis=(1, 2)), nan=1.0))
        good = (status == _dual.FEASIBLE) & (r["force"] <= _DUAL_TOL * big) & (r["cone"] <= _DUAL_TOL * big)
        good &= r["torque"] <= _DUAL_TOL * length * big
        sel = idx[good]
        feas[sel] = True
        forces[sel, :k] = f[good]
        for key in res:
            res[key][sel] = r[key][good]
        decided = good | (status == _dual.INFEASIBLE)
        route[idx[decided]] = "dual"
        rest.extend(idx[~decided])
    for j in sorted(int(i) for i in rest):
        c = stances[j]
        fe, fo = np.zeros(1, dtype=bool), np.full((1, c.k, 3), np.nan)
        rr = {key: np.full(1, np.nan) for key in res}
        ro = np.full(1, "clarabel", dtype=object)
        _general_tests(c, com[j : j + 1], fe, fo, rr, ro, [0])
        feas[j] = fe[0]
        forces[j, : c.k] = fo[0]
        for key in res:
            res[key][j] = rr[key][0]
        route[j] = ro[0]
    forces *= weight
    for key in res:
        res[key] *= weight
    return ManyResult(feas, forces, res, com.copy(), weight, route.astype(str))
