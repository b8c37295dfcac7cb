"""A closed-form start for the iterative projection, any number of contacts (private).

What is known about ``R~`` without a conic solve (the paper's third future direction):

* **Inner points.** On every edge ``x~_i x~_j`` of the support polygon, the two-contact segment of
  Prop. 2.2 (MATH.md item 1, :func:`poise.boundary.planar._two_contact_f`) with every other contact
  lifted: its end points are feasible CoMs whose witness forces (in the vertical plane ``V_ij``)
  come in closed form.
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

from . import _polygon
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
#: inside the true cones by far more than the rounding of the balance projection that follows.
MU_SHRINK = 1e-12
#: Witness forces must balance the weight to this (unit weight, normalized torques).
BALANCE_TOL = 1e-12


@dataclass(frozen=True, eq=False)
class ClosedFormStart:
    """The closed-form support answers of a stance (normalized coordinates, unit weight).

    Attributes
    ----------
    theta : ndarray, shape (n,)
        Direction angle [rad] of each answer: the outward normal of its hull edge (two answers,
        the segment's ends in counter-clockwise order, per certified edge).
    xy : ndarray, shape (n, 2)
        The answers' feasible CoMs.
    upper : ndarray, shape (n,)
        Certified bounds of ``d(theta) . p`` over ``R~``.
    local : ndarray, shape (n, 3k)
        Witness forces in the contacts' local frames ``(f.s, f.t, f.n)``.
    forces : ndarray, shape (n, k, 3)
        The same in world coordinates.
    y : ndarray, shape (n, 4)
        The dual multipliers of the balance rows (eq. 4a, 4b) that certify ``upper``.
    open_theta : ndarray, shape (m,)
        Normals of the hull edges left to the oracle (no certificate, or no segment).
    edges : ndarray of int, shape (p, 2)
        The support polygon's edges ``(i, j)``, counter-clockwise.
    certified : ndarray of bool, shape (p,)
        Per edge, whether its outer half-plane is certified in closed form.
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


def edge_certificate(p: np.ndarray, normals: np.ndarray, mu: np.ndarray, tan_s: np.ndarray, tan_t: np.ndarray,
                     i: int, j: int):
    """The pure-torque dual certificate of the support-polygon edge ``(i, j)`` (see the module text).

    Parameters
    ----------
    p : ndarray, shape (k, 3)
        Contact positions (normalized).
    normals, tan_s, tan_t : ndarray, shape (k, 3)
        The contacts' frames.
    mu : ndarray, shape (k,)
    i, j : int
        The edge, counter-clockwise (the polygon's inside on its left).

    Returns
    -------
    (ok, theta, bound, y, margin)
        Whether the certificate holds (every other contact's margin ``a.n - mu |a_t|`` at least
        :data:`DUAL_MARGIN`), the outward normal's angle [rad], the bound ``d . x~_i`` (without
        :data:`BOUND_SLACK`), the multipliers ``y`` (4,) and the smallest margin (``inf`` for
        ``k = 2``).
    """
    delta = p[j] - p[i]
    hn = float(np.hypot(delta[0], delta[1]))
    u = delta / hn
    theta = float(np.arctan2(-u[0], u[1]))  # outward normal (u_y, -u_x)
    bound = float(u[1] * p[i, 0] - u[0] * p[i, 1])
    y = np.array([*np.cross(p[i], u), u[2]])
    others = np.array([c for c in range(len(p)) if c not in (i, j)], dtype=int)
    if not len(others):
        return True, theta, bound, y, np.inf
    a = np.cross(u, p[others] - p[i])
    a_n = np.einsum("ij,ij->i", a, normals[others])
    a_t = np.hypot(np.einsum("ij,ij->i", a, tan_s[others]), np.einsum("ij,ij->i", a, tan_t[others]))
    margin = float((a_n - mu[others] * a_t).min())
    return margin >= DUAL_MARGIN, theta, bound, y, margin


def _polish(model, v: np.ndarray) -> np.ndarray:
    """Least-norm corrections onto the balance rows (eq. 4a, 4b) of each force set (n, 3k), in the
    columns of its loaded contacts only: the lifted ones stay exactly zero. The corrections are
    rounding-sized, far inside the cones' :data:`MU_SHRINK` margin."""
    out = v.copy()
    for r in range(len(v)):
        cols = np.flatnonzero(np.repeat(np.abs(v[r].reshape(-1, 3)).max(axis=1) > 0, 3))
        b = model.balance[:, cols]
        pinv = np.linalg.pinv(b)
        for _ in range(2):
            out[r, cols] += pinv @ (model.target - b @ out[r, cols])
    return out


def closed_form_start(oracle) -> ClosedFormStart | None:
    """The closed-form start for an exact-cone oracle (:class:`poise._oracle._ExactOracle`), or
    None where it does not apply: force limits or soft fingers (their programs have more terms
    than the paper's), a clipping box, dependent balance rows, or contacts whose horizontal
    projections have no two-dimensional hull.

    Every witness is put on the balance rows (:func:`_polish`) and kept only if it then lies in its
    cones and balances the weight to :data:`BALANCE_TOL`.
    """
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
    n_edges = len(hull)
    edges = np.column_stack([hull, np.roll(hull, -1)])
    certified = np.zeros(n_edges, dtype=bool)
    rows_edge, rows_theta, rows_v, rows_up, rows_y = [], [], [], [], []
    open_theta = []
    plist, nlist, mulist = p.tolist(), nrm.tolist(), (mu * (1.0 - MU_SHRINK)).tolist()
    for e, (i, j) in enumerate(edges.tolist()):
        ok, theta, bound, y, _ = edge_certificate(p, nrm, mu, ts, tt, i, j)
        seg = _two_contact_f([plist[i], plist[j]], [nlist[i], nlist[j]], [mulist[i], mulist[j]], 0, 1) if ok else None
        v_ends = []
        if seg is not None:
            for f_end in seg[1]:
                fi, fj = np.asarray(f_end[0]), np.asarray(f_end[1])
                if not (np.isfinite(fi).all() and np.isfinite(fj).all()):
                    continue
                v = np.zeros(3 * k)
                v[3 * i : 3 * i + 3] = (ts[i] @ fi, tt[i] @ fi, nrm[i] @ fi)
                v[3 * j : 3 * j + 3] = (ts[j] @ fj, tt[j] @ fj, nrm[j] @ fj)
                v_ends.append(v)
        if not v_ends:
            open_theta.append(theta)
            continue
        for v in v_ends:
            rows_edge.append(e)
            rows_theta.append(theta)
            rows_v.append(v)
            rows_up.append(bound + BOUND_SLACK)
            rows_y.append(y)
    if rows_v:
        v = _polish(model, np.array(rows_v))
        good = (model.slack(v) >= 0).all(axis=1) & (np.abs(v @ model.balance.T - model.target).max(axis=1) <= BALANCE_TOL)
        rows_edge = np.array(rows_edge)
        certified[rows_edge[good]] = True
        # an edge none of whose witnesses passed goes to the oracle
        for e in np.setdiff1d(rows_edge, rows_edge[good]):
            open_theta.append(rows_theta[int(np.flatnonzero(rows_edge == e)[0])])
        v, theta_a = v[good], np.array(rows_theta)[good]
        up = np.array(rows_up)[good]
        y_a = np.array(rows_y)[good]
    else:
        v, theta_a, up, y_a = np.zeros((0, 3 * k)), np.zeros(0), np.zeros(0), np.zeros((0, 4))
    xy = v @ model.psi.T
    d = np.column_stack([np.cos(theta_a), np.sin(theta_a)])
    up = np.maximum(up, np.einsum("ij,ij->i", d, xy))
    forces = (v @ model.to_force.T).reshape(-1, k, 3)
    return ClosedFormStart(theta_a, xy, up, v, forces, y_a, np.array(open_theta, dtype=float), edges, certified)
