"""The conic programs behind every numerical answer (private).

All programs share one structure: contact forces ``f_i`` in friction cones (exact Coulomb cones,
or m-sided pyramids) and the linear balance conditions of eq. 1 / eq. 4,

    sum_i f_i = W e                       (4a)
    e . sum_i x_i x f_i = 0               (4b)
    (x, y) = (-tau_y, tau_x) / W          (5, the map Psi; MATH.md's plain projection)

Two extensions of the paper's contact model live here, once, for every program (docs/conventions.md):

* force limits ``f_i . n_i <= fmax_i W`` (``Contacts.max_normal_force``): one linear inequality per
  limited contact (:attr:`ForceModel.limit_rows`);
* soft fingers (``Contacts.torsional``, a length ``e_i``): contact ``i`` also transmits a torque
  ``tau_i`` about its normal; ``tau = sum_i x_i x f_i + sum_i tau_i n_i`` in eq. 4b and 5, and
  ``|(f.s, f.t, tau_i / e_i)| <= mu_i f.n`` a 4-d second-order cone. The decision variable appended
  after the forces is ``w_i = tau_i / e_i`` (a force), so the cone stays well scaled for any ``e_i``.

To keep the programs well scaled whatever the scene's units or position, positions are centred on the
contacts' centroid and divided by the stance's size ``L``; results are mapped back. Forces are for unit
weight. The exact programs are solved with Clarabel through its own API (one solver object per
problem, re-solved with ``update(q=...)`` or ``update(b=...)``), the pyramid ones with HiGHS.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._start_kernel import model_rows_fast
from .contacts import Contacts
from .errors import SolverError

#: Clarabel tolerances. Tighter than its defaults because support values feed a certified area gap
#: of 1e-6 and labels need forces accurate to about the square root of the gap (MATH.md).
CLARABEL_TOL = 1e-10


def _skew(p: np.ndarray) -> np.ndarray:
    """(k, 3, 3) matrices [p x] with [p x] v = p x v."""
    k = p.shape[0]
    m = np.zeros((k, 3, 3))
    m[:, 0, 1], m[:, 0, 2] = -p[:, 2], p[:, 1]
    m[:, 1, 0], m[:, 1, 2] = p[:, 2], -p[:, 0]
    m[:, 2, 0], m[:, 2, 1] = -p[:, 1], p[:, 0]
    return m


_SUM_ROWS: dict = {}


def _sum_rows(k: int) -> np.ndarray:
    """``np.tile(np.eye(3), (1, k))`` (3, 3k), the rows summing ``k`` world forces; made once per
    ``k`` and read-only."""
    got = _SUM_ROWS.get(k)
    if got is None:
        got = np.tile(np.eye(3), (1, k))
        got.setflags(write=False)
        _SUM_ROWS[k] = got
    return got


_BLOCK_DIAGONAL: dict = {}


def _block_diagonal(k: int) -> np.ndarray:
    """The flat indices of the ``k`` 3 x 3 diagonal blocks of a (3k, 3k) matrix, block by block and
    row by row (the order of a (k, 3, 3) array's entries); made once per ``k`` and read-only."""
    got = _BLOCK_DIAGONAL.get(k)
    if got is None:
        i, a, b = np.meshgrid(np.arange(k), np.arange(3), np.arange(3), indexing="ij")
        got = ((3 * i + a) * (3 * k) + 3 * i + b).ravel()
        got.setflags(write=False)
        _BLOCK_DIAGONAL[k] = got
    return got


@dataclass(frozen=True, eq=False)
class Normalization:
    """World <-> normalized coordinates: ``p' = (p - center) / length``."""

    center: np.ndarray  # (3,)
    length: float

    def xy_to_world(self, xy: np.ndarray) -> np.ndarray:
        return self.center[:2] + self.length * np.asarray(xy)

    def xy_from_world(self, xy: np.ndarray) -> np.ndarray:
        return (np.asarray(xy, dtype=float) - self.center[:2]) / self.length


def _clearly_full_rank(full: np.ndarray) -> bool:
    """Whether the balance rows ``full`` (4, n) certainly have rank 4 in the SVD test of
    :class:`ForceModel` (smallest singular value above ``1e-12`` times the largest), decided without
    the SVD from the Gram matrix ``G = full full^T``; False: not known (ask the SVD).

    With ``l1 >= .. >= l4`` the eigenvalues of ``G``, ``det G <= l1^3 l4`` and ``l1 <= tr G``, so
    ``(s4 / s1)^2 = l4 / l1 >= det G / tr(G)^4``. Where ``det G > 1e-6 tr(G)^4`` (orders above the
    rounding of ``G`` and of its determinant, a few ``n eps tr(G)^4``) the ratio is above
    ``1e-3``, far above the SVD test's ``1e-12``.
    """
    g = (full @ full.T).tolist()
    (a0, a1, a2, a3), (b0, b1, b2, b3), (c0, c1, c2, c3), (d0, d1, d2, d3) = g
    tr = a0 + b1 + c2 + d3
    if not tr > 0:
        return False
    # (the Laplace expansion along the first two rows: their 2 x 2 minors times the last two rows')
    s01, s02, s03 = a0 * b1 - a1 * b0, a0 * b2 - a2 * b0, a0 * b3 - a3 * b0
    s12, s13, s23 = a1 * b2 - a2 * b1, a1 * b3 - a3 * b1, a2 * b3 - a3 * b2
    c23, c13, c12 = c2 * d3 - c3 * d2, c1 * d3 - c3 * d1, c1 * d2 - c2 * d1
    c03, c02, c01 = c0 * d3 - c3 * d0, c0 * d2 - c2 * d0, c0 * d1 - c1 * d0
    det = s01 * c23 - s02 * c13 + s03 * c12 + s12 * c03 - s13 * c02 + s23 * c01
    return det > 1e-6 * (tr * tr) * (tr * tr)


class ForceModel:
    """Linear maps from the decision variables to world forces, balance rows and the CoM.

    Parameters
    ----------
    contacts : Contacts
    cone : {"exact", "pyramid-inner", "pyramid-outer"}
        Exact Coulomb cones (variables: each force in its local frame ``(f.s, f.t, f.n)``), or
        m-sided pyramids inscribed (``mu cos(pi/m)``) or circumscribed (``mu / cos(pi/m)``) in the
        exact cone (variables: nonnegative weights of the pyramid's edges).
    sides : int
        Number of pyramid edges ``m`` (pyramids only).

    Attributes
    ----------
    nvar : int
        Decision variables: ``3k`` local forces ``(f.s, f.t, f.n)`` then ``w_i = tau_i / e_i`` per
        soft-finger contact (:attr:`soft`; the torque about the normal over the torsional length,
        for unit weight), exact cones; ``k m`` edge weights, pyramids.
    soft : ndarray of int, shape (ks,)
        Soft-finger contacts (``torsional > 0``), in the order of their torque variables.
    soft_length : ndarray, shape (ks,)
        Their torsional lengths ``e_i / L`` (normalized).
    cone_dims : list of int
        Per contact, the dimension of its second-order cone (3, or 4 for a soft finger).
    limit_rows, limit_rhs : ndarray, shapes (q, nvar) and (q,)
        ``limit_rows @ v <= limit_rhs``: the normal force limits of the ``q`` limited contacts
        (:attr:`limited`), for unit weight.
    plain : bool
        No limits and no soft fingers: the paper's model, for which the dedicated solvers apply.
    """

    def __init__(self, contacts: Contacts, cone: str = "exact", sides: int = 16):
        self.contacts = contacts
        self.cone = cone
        k = contacts.k
        self.k = k
        length = contacts.scale
        got = None
        if cone == "exact" and contacts.torsional is None:
            # (point contacts, exact cones: the arrays below that need no product, in one compiled
            # call once the start's kernel is loaded; the same numbers)
            got = model_rows_fast(contacts.points, contacts.tangent_s, contacts.tangent_t, contacts.normals, length)
        if got is not None:
            center, _p, self.frames, self.to_force, torque_pre, self.force_rows = got
            self.norm = Normalization(center, length)
            self.soft = np.zeros(0, dtype=np.intp)
            self.soft_length = np.zeros(0)
            self.cone_dims = [3] * k
            self.nvar = 3 * k
            self.torque_rows = torque_pre @ self.to_force  # (3, nvar)
            self._limits_and_balance(contacts, cone, [])
            return
        # (the mean as np.mean computes it, the sum over the rows divided by k, without its wrappers)
        center = np.add.reduce(contacts.points, axis=0) / k
        self.norm = Normalization(center, length)
        p = (contacts.points - center) / length
        frames = np.empty((k, 3, 3))  # columns s t n (np.stack of the three, axis 2)
        frames[:, :, 0], frames[:, :, 1], frames[:, :, 2] = contacts.tangent_s, contacts.tangent_t, contacts.normals
        self.frames = frames
        if contacts.torsional is None:  # (point contacts: what the lines below give for zeros)
            self.soft = np.zeros(0, dtype=np.intp)
            self.soft_length = np.zeros(0)
            self.cone_dims = [3] * k
        else:
            tors = contacts.torsional
            self.soft = np.flatnonzero(tors > 0)
            self.soft_length = tors[self.soft] / length
            self.cone_dims = [4 if t > 0 else 3 for t in tors]
        if cone != "exact" and len(self.soft):
            from .errors import InputError

            raise InputError(
                "soft-finger contacts (torsional > 0) need exact cones: friction pyramids have no torsional "
                'model; use cone="exact"'
            )
        if cone == "exact":
            # world force of contact i = frames[i] @ (a, b, c)
            blocks = [frames[i] for i in range(k)] if len(self.soft) else None  # (else: _block_diagonal)
            self.nvar = 3 * k + len(self.soft)
        elif cone in ("pyramid-inner", "pyramid-outer"):
            if int(sides) < 3:
                raise ValueError("a friction pyramid needs at least 3 sides")
            m = int(sides)
            factor = np.cos(np.pi / m) if cone == "pyramid-inner" else 1.0 / np.cos(np.pi / m)
            ang = 2 * np.pi * np.arange(m) / m
            blocks = []
            for i in range(k):
                mu = contacts.mu[i] * factor
                gen = (
                    contacts.normals[i][:, None]
                    + mu * np.cos(ang)[None, :] * contacts.tangent_s[i][:, None]
                    + mu * np.sin(ang)[None, :] * contacts.tangent_t[i][:, None]
                )
                blocks.append(gen)  # (3, m)
            self.nvar = k * m
            self.sides = m
        else:
            raise ValueError(f"unknown cone model {cone!r}")
        # to_force: (3k, nvar) block diagonal (zero columns for the torsional torques)
        self.to_force = np.zeros((3 * k, self.nvar))
        col = 0
        starts = []
        if cone == "exact" and self.nvar == 3 * k:
            # (the frames' 3 x 3 blocks on the diagonal in one call: the loop's entries)
            np.put(self.to_force, _block_diagonal(k), frames)
        else:
            for i, blk in enumerate(blocks):
                self.to_force[3 * i : 3 * i + 3, col : col + blk.shape[1]] = blk
                starts.append((col, col + blk.shape[1]))
                col += blk.shape[1]
        # rows acting on world forces (3k,)
        force_rows = _sum_rows(k)  # sum f: np.tile(np.eye(3), (1, k))
        # tau = sum p_i x f_i  (3, 3k): the skew matrices [p_i x] side by side (_skew's entries,
        # np.concatenate(list(_skew(p)), axis=1))
        torque_rows = np.zeros((3, 3 * k))
        torque_rows[0, 1::3], torque_rows[0, 2::3] = -p[:, 2], p[:, 1]
        torque_rows[1, 0::3], torque_rows[1, 2::3] = p[:, 2], -p[:, 0]
        torque_rows[2, 0::3], torque_rows[2, 1::3] = -p[:, 1], p[:, 0]
        self.force_rows = force_rows @ self.to_force  # (3, nvar)
        self.torque_rows = torque_rows @ self.to_force  # (3, nvar)
        # soft fingers: + sum_i tau_i n_i in the torque of eq. 4b and 5, tau_i = e_i w_i (normalized)
        for j, i in enumerate(self.soft):
            self.torque_rows[:, 3 * k + j] = self.soft_length[j] * contacts.normals[i]
        self._limits_and_balance(contacts, cone, starts)

    def _limits_and_balance(self, contacts: Contacts, cone: str, starts: list) -> None:
        """The force limits' rows, ``Psi`` and the balance rows, from the force and torque rows
        (``starts``: each contact's first and last pyramid columns)."""
        # force limits: n_i . f_i <= fmax_i (exact: the local normal component; pyramid: every edge
        # has n . edge = 1, so the sum of the contact's edge weights)
        fmax = contacts.max_normal_force
        self.limited = np.flatnonzero(np.isfinite(fmax)) if fmax is not None else np.zeros(0, dtype=int)
        self.limit_rows = np.zeros((len(self.limited), self.nvar))
        for r, i in enumerate(self.limited):
            if cone == "exact":
                self.limit_rows[r, 3 * i + 2] = 1.0
            else:
                self.limit_rows[r, starts[i][0] : starts[i][1]] = 1.0
        self.limit_rhs = np.asarray(fmax[self.limited], dtype=float) if len(self.limited) else np.zeros(0)
        self.plain = not len(self.soft) and not len(self.limited)
        # Psi: (x, y) = (-tau_y, tau_x) for unit weight (eq. 5)
        self.psi = np.empty((2, self.nvar))  # (2, nvar)
        np.negative(self.torque_rows[1], out=self.psi[0])
        self.psi[1] = self.torque_rows[0]
        # eq. 4a + 4b, reduced to independent rows: for contacts on one vertical line the torque
        # about the vertical vanishes identically and its row is dropped
        full = np.empty((4, self.nvar))  # (4, nvar): the force rows over the vertical torque's
        full[:3] = self.force_rows
        full[3] = self.torque_rows[2]
        target = np.array([0.0, 0.0, 1.0, 0.0])
        self._full = full
        self._pinv = None
        if _clearly_full_rank(full):
            # (the common case, decided without the SVD: its rank would be 4 as well; the
            # pseudo-inverse, from the same SVD, when first asked: a stance the closed-form start
            # certifies needs none)
            self.full_rank = True
            self.balance, self.target = full, target
            self.n_balance = 4
            return
        u, sv, vt = np.linalg.svd(full, full_matrices=False)
        rank = int((sv > 1e-12 * sv[0]).sum())
        self.full_rank = rank == 4
        if self.full_rank:
            self.balance, self.target = full, target
            # the pseudo-inverse of the balance rows from the same SVD (what np.linalg.pinv computes,
            # with its cut-off 1e-15 relative; here every singular value is above 1e-12 relative)
            self._pinv = (vt.T / sv) @ u.T
        else:
            self.balance, self.target = u[:, :rank].T @ full, u[:, :rank].T @ target
            # rows u_r^T full = diag(sv_r) vt_r: their pseudo-inverse is vt_r^T diag(1 / sv_r)
            self._pinv = vt[:rank].T / sv[:rank]
        self.n_balance = rank

    @property
    def balance_pinv(self) -> np.ndarray:
        """The pseudo-inverse (nvar, n_balance) of :attr:`balance` (least-norm corrections onto
        eq. 4a, 4b), from the SVD of the balance rows, computed when first asked."""
        if self._pinv is None:
            u, sv, vt = np.linalg.svd(self._full, full_matrices=False)
            self._pinv = (vt.T / sv) @ u.T
        return self._pinv

    def forces(self, v: np.ndarray) -> np.ndarray:
        """World forces (k, 3) from decision variables."""
        return (self.to_force @ v).reshape(self.k, 3)

    def torques(self, v: np.ndarray) -> np.ndarray:
        """Torsional torques about each contact's normal, shape (..., k), for unit weight [m]
        (multiply by the weight for N m); zero for point contacts. ``v`` of shape (..., nvar)."""
        v = np.asarray(v, dtype=float)
        out = np.zeros(v.shape[:-1] + (self.k,))
        if len(self.soft) and self.cone == "exact":
            out[..., self.soft] = v[..., 3 * self.k :] * self.soft_length * self.norm.length
        return out

    def slack(self, v: np.ndarray) -> np.ndarray:
        """Margins of the inequality constraints, shape (..., k + q), nonnegative where feasible:
        per contact ``mu c - |(a, b, tau / e)|`` (exact cones), then ``fmax - c`` per limited contact.
        Each is concave in ``v``, so mixing with a strictly feasible point repairs violations."""
        v = np.asarray(v, dtype=float)
        k = self.k
        loc = v[..., : 3 * k].reshape(v.shape[:-1] + (k, 3))
        tan = np.hypot(loc[..., 0], loc[..., 1])
        if len(self.soft):
            tan[..., self.soft] = np.hypot(tan[..., self.soft], v[..., 3 * k :])
        cone = self.contacts.mu * loc[..., 2] - tan
        if not len(self.limited):
            return cone
        return np.concatenate([cone, self.limit_rhs - v @ self.limit_rows.T], axis=-1)

    def clarabel_cones(self) -> list:
        """Clarabel's cones of :func:`soc_rows` followed by the limit rows (nonnegative)."""
        import clarabel

        out = [clarabel.SecondOrderConeT(d) for d in self.cone_dims]
        if len(self.limited):
            out.append(clarabel.NonnegativeConeT(len(self.limited)))
        return out


def cone_distance(tan: np.ndarray, fn: np.ndarray, mu) -> np.ndarray:
    """Euclidean distance of forces with tangential norm ``tan`` and normal part ``fn`` to the cone
    ``{|f_t| <= mu f_n}`` [N]: ``0`` inside, ``|f|`` in its polar cone (``fn <= -mu tan``, a
    pulling force nearly along the normal), else ``(tan - mu fn) / sqrt(1 + mu^2)``.

    Unlike ``tan - mu fn``, a normal force of ``-x`` counts as ``x`` however small ``mu`` is.
    """
    mu = np.asarray(mu, dtype=float)
    out = np.maximum(0.0, tan - mu * fn) / np.sqrt(1.0 + mu * mu)
    polar = fn <= -mu * tan
    return np.where(polar, np.hypot(tan, fn), out)


def cone_residual(contacts: Contacts, forces: np.ndarray, torques: np.ndarray | None = None) -> np.ndarray:
    """Per contact, how far a force is outside its Coulomb cone [N]: the Euclidean distance to it
    (:func:`cone_distance`).

    With ``torques`` (..., k) [N m] about the normals and soft fingers, ``|(f_t, tau / e)|`` for
    them; with force limits, the excess ``max(0, f_n - fmax)`` counts too (forces for unit weight).
    """
    fn = np.einsum("...ij,ij->...i", forces, contacts.normals)
    fs = np.einsum("...ij,ij->...i", forces, contacts.tangent_s)
    ft = np.einsum("...ij,ij->...i", forces, contacts.tangent_t)
    tan = np.hypot(fs, ft)
    if torques is not None and contacts.has_torsion:
        e = contacts.torsional
        with np.errstate(divide="ignore", invalid="ignore"):
            tn = np.where(e > 0, np.asarray(torques) / np.where(e > 0, e, 1.0), 0.0)
        tan = np.hypot(tan, tn)
    out = cone_distance(tan, fn, contacts.mu)
    if contacts.has_force_limits:
        out = np.maximum(out, fn - contacts.max_normal_force)
    return out


LIFT, SLIDE, STICK = 0, 1, 2


def contact_states(local: np.ndarray, mu: np.ndarray, *, tol_lift: float, tol_slide: float) -> np.ndarray:
    """Per contact LIFT (0), SLIDE (1) or STICK (2) of forces given in the local frames.

    Parameters
    ----------
    local : ndarray, shape (..., k, 3)
        ``(f.s, f.t, f.n)`` per contact, for unit weight.
    mu : ndarray, shape (k,)

    Returns
    -------
    ndarray of int, shape (..., k)
        ``LIFT`` where ``|f_i| <= tol_lift``; ``SLIDE`` where the friction reserve
        ``1 - |f_t| / (mu f_n)`` is at most ``tol_slide``; ``STICK`` otherwise; -1 where not finite.
    """
    local = np.asarray(local, dtype=float)
    a, b, c = local[..., 0], local[..., 1], local[..., 2]
    mag = np.sqrt(a * a + b * b + c * c)  # (the Euclidean norm, as np.linalg.norm sums it)
    tan = np.hypot(a, b)
    with np.errstate(divide="ignore", invalid="ignore"):
        reserve = 1.0 - tan / np.maximum(mu * c, 1e-300)
    # (masked assignments in reverse priority: a refinement round labels thousands of answers)
    out = np.full(mag.shape, STICK)
    out[reserve <= tol_slide] = SLIDE
    out[mag <= tol_lift] = LIFT
    out[~(np.isfinite(a) & np.isfinite(b) & np.isfinite(c))] = -1
    return out


def to_local(contacts: Contacts, forces: np.ndarray) -> np.ndarray:
    """World forces (..., k, 3) in the contacts' local frames ``(f.s, f.t, f.n)``."""
    return np.stack(
        [
            np.einsum("...ij,ij->...i", forces, contacts.tangent_s),
            np.einsum("...ij,ij->...i", forces, contacts.tangent_t),
            np.einsum("...ij,ij->...i", forces, contacts.normals),
        ],
        axis=-1,
    )


def label_forces(contacts: Contacts, forces: np.ndarray, *, tol_lift: float, tol_slide: float):
    """Lift / slide / stick contact indices of one force set (k, 3) for unit weight."""
    st = contact_states(to_local(contacts, forces), contacts.mu, tol_lift=tol_lift, tol_slide=tol_slide)
    return tuple(tuple(int(i) for i in np.flatnonzero(st == m)) for m in (LIFT, SLIDE, STICK))


def max_reserve(model: ForceModel, rows: np.ndarray, rhs: np.ndarray, idle=None, **settings):
    """The friction-reserve program: maximize ``r <= 1`` with ``|f_t| <= mu f_n - r`` for every
    contact (``|(f_t, tau / e)|`` for soft fingers, and ``f_n <= fmax - r`` for limited contacts)
    and ``rows @ v = rhs``. Always strictly feasible when the rows are consistent, so
    interior-point steps do not stall where a feasibility program would.

    ``idle`` (optional, bool (k,)) names contacts whose local forces are fixed to zero and whose
    cones get no margin: the reserve of the others, where some contact can carry no force at all
    (a plain model's force columns are ``3 i .. 3 i + 2`` per contact).

    Returns
    -------
    (status, v, r)
        Clarabel's status name, the local forces (3k,) and the reserve (``r < 0``: no forces in the
        cones satisfy the rows).
    """
    import clarabel

    n, m = model.nvar, rows.shape[0]
    g, h = cone_rows(model, margin=True)
    eq = np.hstack([rows, np.zeros((m, 1))])
    eq_rhs = np.asarray(rhs, dtype=float)
    if idle is not None:
        cols = (3 * np.flatnonzero(idle)[:, None] + np.arange(3)).ravel()
        eq = np.vstack([eq, np.eye(n + 1)[cols]])
        eq_rhs = np.concatenate([eq_rhs, np.zeros(len(cols))])
        starts = np.cumsum([0] + list(model.cone_dims[:-1]))
        g[starts[np.asarray(idle, dtype=bool)], -1] = 0.0  # (no margin on an idle contact's cone)
    a = np.vstack([eq, g, np.eye(1, n + 1, n)])
    b = np.concatenate([eq_rhs, h, [1.0]])
    cones = [clarabel.ZeroConeT(len(eq))] + model.clarabel_cones() + [clarabel.NonnegativeConeT(1)]
    q = np.zeros(n + 1)
    q[-1] = -1.0
    sol = clarabel.DefaultSolver(csc(np.zeros((n + 1, n + 1))), q, csc(a), b, cones, clarabel_settings(**settings)).solve()
    st = status_name(sol.status)
    if st != "optimal":
        return st, None, None
    return st, np.asarray(sol.x[:n]), float(sol.x[-1])


def clarabel_settings(**overrides):
    """Clarabel settings for poise's small programs: quiet, no presolve or chordal decomposition
    (nothing to gain at this size), tolerances :data:`CLARABEL_TOL`; ``overrides`` set others."""
    import clarabel

    st = clarabel.DefaultSettings()
    st.verbose = False
    st.presolve_enable = False
    st.chordal_decomposition_enable = False
    st.tol_gap_abs = CLARABEL_TOL
    st.tol_gap_rel = CLARABEL_TOL
    st.tol_feas = CLARABEL_TOL
    st.tol_infeas_abs = CLARABEL_TOL
    st.tol_infeas_rel = CLARABEL_TOL
    st.tol_ktratio = 1e-8
    for key, val in overrides.items():
        setattr(st, key, val)
    return st


def soc_rows(model: ForceModel, margin: bool = False) -> np.ndarray:
    """Rows G with ``s = -G v`` in the product of second-order cones ``(mu c, a, b)``, one per
    contact in order, ``(mu c, a, b, w)`` with ``w = tau / e`` (dimension 4) for a soft finger
    (``model.cone_dims``).

    With ``margin``, one more column for a scalar ``r``: ``(mu c - r, a, b)``.
    """
    k = model.k
    ncol = model.nvar + (1 if margin else 0)
    g = np.zeros((sum(model.cone_dims), ncol))
    soft = {int(i): j for j, i in enumerate(model.soft)}
    row = 0
    for i in range(k):
        g[row, 3 * i + 2] = -model.contacts.mu[i]
        g[row + 1, 3 * i] = -1.0
        g[row + 2, 3 * i + 1] = -1.0
        if margin:
            g[row, -1] = 1.0
        if i in soft:
            g[row + 3, 3 * k + soft[i]] = -1.0
        row += model.cone_dims[i]
    return g


def cone_rows(model: ForceModel, margin: bool = False):
    """``(G, h)`` with ``h - G v`` in ``model.clarabel_cones()``: :func:`soc_rows`, then the force
    limits ``fmax - c >= 0`` (with ``margin``: ``fmax - c - r >= 0``)."""
    g = soc_rows(model, margin)
    h = np.zeros(g.shape[0])
    if len(model.limited):
        lim = model.limit_rows
        if margin:
            lim = np.hstack([lim, np.ones((len(lim), 1))])
        g = np.vstack([g, lim])
        h = np.concatenate([h, model.limit_rhs])
    return g, h


def status_name(status) -> str:
    """Map a Clarabel status to one of optimal / infeasible / unbounded / failed."""
    name = str(status).split(".")[-1]
    if name in ("Solved", "AlmostSolved"):
        return "optimal"
    if name in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
        return "infeasible"
    if name in ("DualInfeasible", "AlmostDualInfeasible"):
        return "unbounded"
    return "failed"


def solver_failure(context: str, status) -> SolverError:
    return SolverError(
        f"{context}: the conic solver stopped with status {status} even after a retry with looser "
        "tolerances; the stance may be at the very edge of having any feasible CoM. Please report the scene."
    )


def csc(a: np.ndarray):
    """Dense to CSC, built directly (scipy's dense constructor is slow for many tiny matrices)."""
    a = np.asarray(a, dtype=float)
    mask = a.T != 0
    counts = mask.sum(axis=1)
    indptr = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    rows = np.nonzero(mask)[1].astype(np.int64)
    data = a.T[mask]
    import scipy.sparse as sp  # here, not at import: scipy.sparse costs ~0.15 s of `import poise`

    return sp.csc_matrix((data, rows, indptr), shape=a.shape)
