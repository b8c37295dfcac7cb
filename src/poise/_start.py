"""A closed-form start for the iterative projection, any number of contacts (private).

What is known about ``R~`` without a conic solve (the paper's third future direction):

* **Inner points.** On every edge ``x~_i x~_j`` of the support polygon, the two-contact segment of
  Prop. 2.2 (MATH.md item 1, :func:`poise.boundary.planar._two_contact_f`) with every other contact
  lifted: its end points are feasible CoMs whose witness forces (in the vertical plane ``V_ij``)
  come in closed form; so is its middle, with the mean of the two force sets.
* **Outer half-planes.** For the edge's outward normal ``d``, the pure torque about the spatial
  line ``L`` through ``x_i, x_j`` is a dual vector of the support program (eq. 4a, 4b, 5). With
  ``u = (x_j - x_i) / |x~_j - x~_i|`` (its horizontal part is the unit edge direction), the
  multipliers ``y = (x_i x u, u_z)`` of the balance rows give, for a force ``f`` at contact ``c``,

      B_c^T y - Psi_c^T d  :  f  ->  u . ((x_c - x_i) x f) = f . a_c,    a_c = u x (x_c - x_i)

  (the moment of ``f`` about ``L``), and the dual value ``y . (0, 0, 1, 0) = d . x~_i``. The
  certificate holds when every ``a_c`` lies in the dual cone ``C_c^* = {a : a.n >= mu |a_t|}``:
  no force of contact ``c`` can turn the body the wrong way about ``L`` (contacts ``i, j`` on the
  line contribute nothing). Then ``d . p <= d . x~_i`` on all of ``R~`` (weak duality). ``a_c`` is
  the upward normal of the plane through ``x_i, x_j, x_c``, so the test is the tameness of that
  triplet at contact ``c`` (Definition 2).

Both are computed in the projection's normalized coordinates. Where the certificate fails, or the
segment is empty, the edge's normal is left to the oracle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _polygon, _start_kernel
from ._jit import lazy
from .boundary.planar import _two_contact_f

#: The dual test accepts ``a_c`` when ``a.n - mu |a_t| >= DUAL_MARGIN`` (normalized: ``|a_c|`` is
#: at most about 2). The rounding of ``a_c`` and of the contact frames is a few 1e-16, so this
#: margin makes the exact dual vector of the floating-point stance feasible.
DUAL_MARGIN = 1e-12
#: Added to each closed-form bound ``d . x~_i`` (normalized): its rounding (a few 1e-17 for
#: positions of unit size), and that of the unit direction ``(cos theta, sin theta)`` (a few
#: 1e-17 rad) times the region's extent (a few units), with a margin of ten: the same slack as the
#: projection's double-precision floor (``projection._FLOOR_SLACK``).
BOUND_SLACK = 1e-15
#: The segments are computed with ``mu (1 - MU_SHRINK)``: their witness forces are then strictly
#: inside the true cones by far more than their own rounding (a few 1e-16 of the weight), so the
#: cone test in floating point cannot reject a good witness.
MU_SHRINK = 1e-12
#: Witness forces must balance the weight to this (unit weight, normalized torques).
BALANCE_TOL = 1e-12


@dataclass(frozen=True, eq=False)
class ClosedFormStart:
    """The closed-form support answers of a stance (normalized coordinates, unit weight).

    Attributes
    ----------
    theta : ndarray, shape (n,)
        Direction angle [rad] of each answer: the outward normal of its hull edge (three answers
        per certified edge, in counter-clockwise order: the segment's ends and its middle, where
        both contacts carry weight; one where the segment is a point).
    xy : ndarray, shape (n, 2)
        The answers' feasible CoMs.
    upper : ndarray, shape (n,)
        Certified bounds of ``d(theta) . p`` over ``R~``.
    local : ndarray, shape (n, 3k)
        Witness forces in the contacts' local frames ``(f.s, f.t, f.n)``.
    forces : ndarray, shape (n, k, 3)
        The same in world coordinates.
    y : ndarray, shape (n, 4)
        The dual multipliers of the balance rows (eq. 4a, 4b) that certify ``upper``, in the sign
        convention of Clarabel's ``z`` for those rows with the objective unshifted (the Newton
        solver's seeds).
    open_theta : ndarray, shape (m,)
        Normals of the hull edges left to the oracle (no certificate, or no segment).
    edges : ndarray of int, shape (p, 2)
        The support polygon's edges ``(i, j)``, counter-clockwise.
    certified : ndarray of bool, shape (p,)
        Per edge, whether its closed-form answers are used: the certificate holds, the segment is
        nonempty and at least one of its witnesses passed the checks.
    """

    theta: np.ndarray
    xy: np.ndarray
    upper: np.ndarray
    local: np.ndarray
    forces: np.ndarray
    y: np.ndarray
    open_theta: np.ndarray
    edges: np.ndarray
    certified: np.ndarray


def edge_certificates(p: np.ndarray, normals: np.ndarray, mu: np.ndarray, tan_s: np.ndarray, tan_t: np.ndarray,
                      edges: np.ndarray):
    """The pure-torque dual certificates of support-polygon edges (see the module text).

    Parameters
    ----------
    p : ndarray, shape (k, 3)
        Contact positions (normalized).
    normals, tan_s, tan_t : ndarray, shape (k, 3)
        The contacts' frames.
    mu : ndarray, shape (k,)
    edges : ndarray of int, shape (E, 2)
        Edges ``(i, j)``, counter-clockwise (the polygon's inside on their left).

    Returns
    -------
    (ok, theta, bound, y, margin)
        Per edge: whether the certificate holds (every other contact's margin ``a.n - mu |a_t|``
        at least :data:`DUAL_MARGIN`), shape (E,); the outward normal's angle [rad]; the bound
        ``d . x~_i`` (without :data:`BOUND_SLACK`); the multipliers ``y`` (E, 4); the smallest
        margin (``inf`` for ``k = 2``).
    """
    edges = np.asarray(edges, dtype=int).reshape(-1, 2)
    ii, jj = edges[:, 0], edges[:, 1]
    pi = p[ii]
    delta = p[jj] - pi
    u = delta / np.hypot(delta[:, 0], delta[:, 1])[:, None]
    theta = np.arctan2(-u[:, 0], u[:, 1])  # outward normal (u_y, -u_x)
    bound = u[:, 1] * pi[:, 0] - u[:, 0] * pi[:, 1]
    y = np.column_stack([pi[:, 1] * u[:, 2] - pi[:, 2] * u[:, 1], pi[:, 2] * u[:, 0] - pi[:, 0] * u[:, 2],
                         pi[:, 0] * u[:, 1] - pi[:, 1] * u[:, 0], u[:, 2]])
    r = p[None, :, :] - pi[:, None, :]  # (E, k, 3)
    ue = u[:, None, :]
    a = np.stack([ue[..., 1] * r[..., 2] - ue[..., 2] * r[..., 1], ue[..., 2] * r[..., 0] - ue[..., 0] * r[..., 2],
                  ue[..., 0] * r[..., 1] - ue[..., 1] * r[..., 0]], axis=-1)  # u x (x_c - x_i)
    a_n = np.einsum("ekc,kc->ek", a, normals)
    a_t = np.hypot(np.einsum("ekc,kc->ek", a, tan_s), np.einsum("ekc,kc->ek", a, tan_t))
    marg = a_n - mu[None, :] * a_t
    rows = np.arange(len(edges))
    marg[rows, ii] = np.inf  # contacts on the line: no moment about it
    marg[rows, jj] = np.inf
    margin = marg.min(axis=1)
    return margin >= DUAL_MARGIN, theta, bound, y, margin


def edge_certificate(p, normals, mu, tan_s, tan_t, i: int, j: int):
    """:func:`edge_certificates` for one edge ``(i, j)``: ``(ok, theta, bound, y, margin)`` as scalars
    (``y`` of shape (4,))."""
    ok, theta, bound, y, margin = edge_certificates(p, normals, mu, tan_s, tan_t, np.array([[i, j]]))
    return bool(ok[0]), float(theta[0]), float(bound[0]), y[0], float(margin[0])


def closed_form_start(oracle) -> ClosedFormStart | None:
    """The closed-form start for an exact-cone oracle (:class:`poise._oracle._ExactOracle`), or
    None where it does not apply: force limits or soft fingers (their programs have more terms
    than the paper's), a clipping box, dependent balance rows, or contacts whose horizontal
    projections have no two-dimensional hull.

    Every witness is kept only if it lies in its cones (exactly, in floating point: the segments
    are computed with :data:`MU_SHRINK`) and balances the weight to :data:`BALANCE_TOL`; an edge
    none of whose witnesses passed is left to the oracle.

    Computed by the compiled :func:`poise._start_kernel.start_kernel` where the lazy policy of
    :mod:`poise._jit` has loaded it, else by :func:`closed_form_start_numpy` (its oracle): the
    same steps and checks.
    """
    model = oracle.model
    if not model.plain or not model.full_rank or getattr(oracle, "box", None) is not None:
        return None
    kern = lazy(_start_kernel._STATE, _start_kernel.kernel)
    if kern is None:
        return closed_form_start_numpy(oracle)
    n_e, edges, certified, theta_a, xy, up, local, forces, y_a, open_theta = kern(*_start_kernel.kernel_args(
        oracle.contacts, model, DUAL_MARGIN, MU_SHRINK, BOUND_SLACK, BALANCE_TOL))
    if n_e == 0:
        return None
    return ClosedFormStart(theta_a, xy, up, local, forces, y_a, open_theta, edges, certified)


def closed_form_start_numpy(oracle) -> ClosedFormStart | None:
    """:func:`closed_form_start` in numpy and Python floats (the compiled kernel's oracle, and the
    route where no kernel is loaded)."""
    return _closed_form_start_numpy(oracle)


def _closed_form_start_numpy(oracle) -> ClosedFormStart | None:
    model = oracle.model
    if not model.plain or not model.full_rank or getattr(oracle, "box", None) is not None:
        return None
    contacts = oracle.contacts
    k = contacts.k
    p = (contacts.points - model.norm.center) / model.norm.length
    hull = _polygon.hull_indices(p[:, :2])
    if hull is None:
        return None
    nrm, ts, tt, mu = contacts.normals, contacts.tangent_s, contacts.tangent_t, contacts.mu
    frames = model.frames  # (k, 3, 3), columns s t n: local = f @ frames[c]
    n_edges = len(hull)
    edges = np.column_stack([hull, _polygon.roll1(hull, -1)])
    ok, theta, bound, y, _ = edge_certificates(p, nrm, mu, ts, tt, edges)
    certified = np.zeros(n_edges, dtype=bool)
    rows_edge, rows_v = [], []
    plist, nlist, mulist = p.tolist(), nrm.tolist(), (mu * (1.0 - MU_SHRINK)).tolist()
    for e, (i, j) in enumerate(edges.tolist()):
        if not ok[e]:
            continue
        seg = _two_contact_f([plist[i], plist[j]], [nlist[i], nlist[j]], [mulist[i], mulist[j]], 0, 1)
        if seg is None:
            continue
        ends = []
        for f_end in seg[1]:
            fi, fj = np.asarray(f_end[0]), np.asarray(f_end[1])
            if not (np.isfinite(fi).all() and np.isfinite(fj).all()):
                continue  # an infinite end (not on a certified edge in exact arithmetic)
            v = np.zeros(3 * k)
            v[3 * i : 3 * i + 3] = fi @ frames[i]
            v[3 * j : 3 * j + 3] = fj @ frames[j]
            ends.append(v)
        if len(ends) == 2 and np.abs(ends[1] - ends[0]).max() > 0:
            # and the middle, both contacts loaded (feasible by convexity): the point an
            # interior-point oracle reports for the edge's normal, whose labels name the segment
            ends.insert(1, 0.5 * (ends[0] + ends[1]))
        rows_edge += [e] * len(ends)
        rows_v += ends
    if rows_v:
        v = np.array(rows_v)
        good = (model.slack(v) >= 0).all(axis=1) & (np.abs(v @ model.balance.T - model.target).max(axis=1) <= BALANCE_TOL)
        rows_edge = np.array(rows_edge)[good]
        certified[rows_edge] = True
        v = v[good]
        theta_a, up, y_a = theta[rows_edge], bound[rows_edge] + BOUND_SLACK, y[rows_edge]
    else:
        v, theta_a, up, y_a = np.zeros((0, 3 * k)), np.zeros(0), np.zeros(0), np.zeros((0, 4))
    open_theta = theta[~certified]
    xy = v @ model.psi.T
    d = np.column_stack([np.cos(theta_a), np.sin(theta_a)])
    up = np.maximum(up, np.einsum("ij,ij->i", d, xy))
    forces = (v @ model.to_force.T).reshape(-1, k, 3)
    return ClosedFormStart(theta_a, xy, up, v, forces, y_a, open_theta, edges, certified)
