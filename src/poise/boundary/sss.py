"""Three-contact SSS curves of Theorem 1 (item 3): eq. 9, 10, 11 and 14.

All three forces lie on their cone boundaries, ``f_i = lambda_i u_i(phi_i)``. Two routes are
implemented and checked against each other in the tests:

* **Continuation in the outward normal** (the fast route, used by :func:`poise.boundary.analytic_region`).
  The support problem ``max d . x`` has the dual ``min a_z`` over ``(a, b)`` subject to
  ``c_i = a + x_i x m in C_i*`` (``m = (d_y, -d_x, -b)``); on an SSS arc all three ``c_i`` lie on
  the boundary of the dual cones and the generator of ``C_i`` orthogonal to ``c_i`` is
  ``u_i = n_i - mu_i c_t / |c_t|``. The four equations

      h_i = c_i . n_i - mu_i |c_i,t| = 0  (i = 1, 2, 3),      det(eq. 9)(u_1, u_2, u_3) = 0

  in the four unknowns ``(a, b)`` are the KKT conditions of the (convex) dual, so a solution with
  ``lambda > 0`` (eq. 14) is *the* support point for ``d``: every sampled point is certified,
  and eq. 10 and 11 then hold (the tangent planes ``Delta_i`` meet at one point ``z`` of the base
  plane, with the sign agreement of eq. 11). The arcs are traced from the end points of the
  neighbouring linear pieces (Corollary 4.1): the dual at those ends (and its derivative in the
  normal angle) is known in closed form. An arc takes two batched levels (:func:`_two_levels`):
  up to 47 coarse normals from the Hermite cubic of the end states, then every point the
  tolerance asks for, one Newton step each from the coarse level's Hermite interpolant. The
  tolerance is certified: the chord of each interval is within the height of the triangle of the
  chord and its two supporting lines of the curve, and each interval gets as many points as that
  height's quadratic decay asks for. Whatever is left (points that did not converge, intervals
  still above the tolerance) is refined level by level, with damped Newton and sequential
  continuation as fallbacks. The plain Newton steps run in a compiled kernel when numba is
  installed (:mod:`._kernels`), else in numpy. With no linear piece at all, the single loop is
  seeded from one support point of a conic program.

* **Elimination with ``beta = tan(phi / 2)``** (the paper's route, :func:`sss_curve_beta`). Eq. 9 and
  eq. 10 are each of the form ``A cos(phi_3) + B sin(phi_3) + C = 0`` (the determinants are
  multilinear in the columns), so eliminating ``phi_3`` gives the resultant
  ``(B9 C10 - B10 C9)^2 + (A10 C9 - A9 C10)^2 - (A9 B10 - A10 B9)^2 = 0``, a trigonometric
  polynomial of degree 4 in ``phi_2``: for each ``phi_1`` an 8th-order polynomial in ``beta_2``,
  whose real roots are found for all ``phi_1`` at once (batched companion matrices).

Conventions: ``eta_i = u_i x u_i' = -mu cos(phi) s - mu sin(phi) t + mu^2 n`` (the paper prints
``-mu^2 n``: a typo), ``nu`` the base-plane normal with ``nu . e >= 0``.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import SolverError
from . import _kernels
from .ssi import eta_vec, u_vec

__all__ = [
    "sss_equations",
    "sss_lambdas",
    "sss_curve_beta",
    "dual_from_phi",
    "tangent_plane_angles",
    "trace_arc",
    "trace_loop",
]

# index tables of :class:`Geometry`'s constant matrices
_R1, _R2 = np.array([1, 2, 0]), np.array([2, 0, 1])
_MPW, _MPS = np.array([2, 0, 1]), np.array([-1.0, 1.0, -1.0])
_MPT, _MPTS = np.array([5, 4]), np.array([-1.0, 1.0])
_EXT, _E5 = np.array([0, 1, 2, 0, 1]), np.arange(5)
_COMP = np.array([0, 1, 3, 0, 1, 2, 0, 1])
_WKR = np.concatenate([np.arange(3), 3 + np.arange(3)] * 3)  # rows p_k, q_k
_WKA = np.repeat(np.arange(3), 6)  # component
_WKK = np.tile(np.arange(3), 6)  # contact
_WKC = 3 * _WKA + _WKK


class Geometry:
    """Arrays of a three-contact arrangement (already translated and scaled), for the hot paths.

    Besides the contact data it holds the constant matrices of the batched dual system (see
    :func:`_core`): ``MP`` (9, 6) maps ``Z = (a, b, sin theta, cos theta)`` to the components
    ``(c_k . n_k, c_k . s_k, c_k . t_k)`` of the duals ``c_k = a + x_k x m``; ``WE``, ``W0`` give the
    generators ``u_k`` (and their torque row ``g_k``) from the unit tangent directions of ``c_k``;
    ``WK``, ``MST``, ``MPT`` are the Jacobian's constant parts, ``MTAU`` the CoM map's. The
    matrices of the numpy route are built on first use (the compiled kernel needs none of them).
    """

    __slots__ = ("X", "N", "S", "T", "mu", "nu", "muc", "MTAU", "lists", "_mats")

    def __init__(self, X, N, S, T, mu):
        self.X = np.ascontiguousarray(X, dtype=float)
        self.N = np.ascontiguousarray(N, dtype=float)
        self.S = np.ascontiguousarray(S, dtype=float)
        self.T = np.ascontiguousarray(T, dtype=float)
        self.mu = np.ascontiguousarray(mu, dtype=float)
        #: ``(X, N, S, T, mu)`` as nested lists, for the plain-float code of the linear pieces
        self.lists = tuple(a.tolist() for a in (self.X, self.N, self.S, self.T, self.mu))
        (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = self.lists[0]
        e1 = (x1 - x0, y1 - y0, z1 - z0)
        e2 = (x2 - x0, y2 - y0, z2 - z0)
        nu = (e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0])
        sc = 1.0 / math.sqrt(nu[0] * nu[0] + nu[1] * nu[1] + nu[2] * nu[2])
        if nu[2] < 0:
            sc = -sc
        self.nu = np.array([nu[0] * sc, nu[1] * sc, nu[2] * sc])
        self.muc = self.mu[:, None]
        # eq. 5: CoM (x, y) = (-tau_y, tau_x) of forces laid out (component, contact)
        self.MTAU = np.array(
            [[-z0, -z1, -z2, 0.0, 0.0, 0.0, x0, x1, x2], [0.0, 0.0, 0.0, -z0, -z1, -z2, y0, y1, y2]]
        )
        self._mats = None

    def _build_mats(self):
        X, N, S, T, mu = self.X, self.N, self.S, self.T, self.mu
        B = np.stack([N, S, T])  # (basis, contact, 3)
        # v . c_k = v . a + m . (v x x_k) with m = (sin, -cos, -b): rows (n_k, s_k, t_k) for k,
        # columns Z = (a_x, a_y, a_z, b, sin, cos)
        w = B[..., _R1] * X[:, _R2] - B[..., _R2] * X[:, _R1]  # v x x_k, (basis, contact, 3)
        MP = np.concatenate([B, w[..., _MPW] * _MPS], axis=-1).reshape(9, 6)
        MPT = MP[:, _MPT] * _MPTS  # d(MP Z)/dtheta from (sin, cos)
        MST = np.concatenate([MP[3:6].T, -MP[6:9].T], axis=1)  # (6 Z columns, 6)
        # generator u_k = n_k - mu_k (p_k s_k + q_k t_k), (p_k, q_k) the unit tangent direction of
        # c_k; rows (component, contact) with the components (u_x, u_y, g, u_x, u_y, u_z, u_x, u_y),
        # g = x u_y - y u_x the torque row of eq. 9, and the contacts repeated as (0, 1, 2, 0, 1):
        # cyclic cross products over contacts and components are then products of plain slices.
        # The first 30 rows (components up to u_z) are all that eq. 9 and 14 need.
        g = X[:, 0] * B[..., 1] - X[:, 1] * B[..., 0]  # (basis, contact)
        Bg = np.concatenate([B, g[..., None]], axis=-1)  # components (x, y, z, g)
        L = Bg[:, _EXT][:, :, _COMP].transpose(0, 2, 1)  # (basis, component, extended contact)
        mue = mu[_EXT]
        WE = np.zeros((8, 5, 6))
        WE[:, _E5, _EXT] = -mue * L[1]
        WE[:, _E5, _EXT + 3] = -mue * L[2]
        # d(u_x, u_y, g)_k / d(p_k, q_k) on the cofactor layout (component, contact)
        WK = np.zeros((6, 9))
        WK[_WKR, _WKC] = WE[_WKA, _WKK, _WKR]
        self._mats = (MP, MPT, MST, WE.reshape(40, 6), L[0].reshape(40, 1), WK)
        return self._mats

    def _mat(self, i):
        return (self._mats or self._build_mats())[i]

    MP = property(lambda self: self._mat(0))
    MPT = property(lambda self: self._mat(1))
    MST = property(lambda self: self._mat(2))
    WE = property(lambda self: self._mat(3))
    W0 = property(lambda self: self._mat(4))
    WK = property(lambda self: self._mat(5))


# ---------------------------------------------------------------------------------------------
# phi-space equations (eq. 9, 10, 11, 14): used by the elimination route and as test oracles
# ---------------------------------------------------------------------------------------------
def _plane_basis(nu):
    a = np.eye(3)[np.argmin(np.abs(nu))]
    h1 = np.cross(nu, a)
    h1 /= np.linalg.norm(h1)
    return np.column_stack([h1, np.cross(nu, h1)])


def sss_equations(points, normals, tangent_s, tangent_t, mu, phi):
    """Evaluate eq. 9, eq. 10 and the eq. 11 signs at force angles ``phi``.

    Parameters
    ----------
    points, normals, tangent_s, tangent_t : ndarray, shape (3, 3)
    mu : ndarray, shape (3,)
    phi : array_like, shape (..., 3)
        Force angles [rad].

    Returns
    -------
    eq9, eq10 : ndarray, shape (...)
        The determinants of eq. 9 and eq. 10 (``H`` an orthonormal basis of the base plane).
    signs : ndarray, shape (..., 3)
        ``nu . ((x_i - z) x eta_i)`` of eq. 11, with ``z`` the common point of the planes
        ``Delta_1, Delta_2`` and the base plane.
    z : ndarray, shape (..., 3)
    """
    phi = np.asarray(phi, dtype=float)
    X, N, S, T = (np.asarray(a, dtype=float) for a in (points, normals, tangent_s, tangent_t))
    mu = np.asarray(mu, dtype=float)
    u = u_vec(N, S, T, mu, phi)  # (..., 3, 3)
    eta = eta_vec(N, S, T, mu, phi)
    g = np.cross(X, u)[..., 2]
    m9 = np.stack([u[..., 0], u[..., 1], g], axis=-2)
    eq9 = np.linalg.det(m9)
    nu = _plane(X)
    H = _plane_basis(nu)
    v = np.cross(nu, eta)  # directions of the lines Delta_i ∩ Delta
    m10 = np.concatenate([np.einsum("...ij,jk->...ki", v, H), (np.cross(X, v) @ nu)[..., None, :]], axis=-2)
    eq10 = np.linalg.det(m10)
    # z: Delta_1 ∩ Delta_2 ∩ Delta, by Cramer's rule (nan where the planes are parallel)
    r0, r1 = eta[..., 0, :], eta[..., 1, :]
    r2 = np.broadcast_to(nu, r0.shape)
    b0, b1, b2 = (r0 * X[0]).sum(-1), (r1 * X[1]).sum(-1), np.broadcast_to(nu @ X[0], r0.shape[:-1])
    c12, c20, c01 = np.cross(r1, r2), np.cross(r2, r0), np.cross(r0, r1)
    det = (r0 * c12).sum(-1)
    with np.errstate(all="ignore"):
        z = (b0[..., None] * c12 + b1[..., None] * c20 + b2[..., None] * c01) / det[..., None]
    signs = (np.cross(X - z[..., None, :], eta) * nu).sum(-1)
    return eq9, eq10, signs, z


def _plane(X):
    nu = np.cross(X[1] - X[0], X[2] - X[0])
    nu /= np.linalg.norm(nu)
    return nu if nu[2] >= 0 else -nu


def sss_lambdas(points, normals, tangent_s, tangent_t, mu, phi):
    """Eq. 14: force magnitudes on an SSS curve, normalized so that ``sum_i lambda_i e . u_i = 1``.

    Returns
    -------
    ndarray, shape (..., 3)
    """
    X = np.asarray(points, dtype=float)
    u = u_vec(
        np.asarray(normals, float),
        np.asarray(tangent_s, float),
        np.asarray(tangent_t, float),
        np.asarray(mu, float),
        np.asarray(phi, float),
    )
    return _null_lambda(X, u)


def _null_lambda(X, u):
    g = X[:, 0] * u[..., 1] - X[:, 1] * u[..., 0]
    r0, r1 = u[..., 0], u[..., 1]
    c = [np.cross(r0, r1), np.cross(r1, g), np.cross(g, r0)]
    nrm = np.stack([np.einsum("...i,...i->...", v, v) for v in c], axis=-1)
    best = np.argmax(nrm, axis=-1)
    lam = np.where((best == 0)[..., None], c[0], np.where((best == 1)[..., None], c[1], c[2]))
    scale = np.einsum("...i,...i->...", lam, u[..., 2])
    with np.errstate(divide="ignore", invalid="ignore"):
        return lam / scale[..., None]


# ---------------------------------------------------------------------------------------------
# the beta = tan(phi/2) elimination (the paper's route)
# ---------------------------------------------------------------------------------------------
def _col_coeffs_9(X, N, S, T, mu):
    """Columns of eq. 9's matrix as ``K0 + K1 cos(phi) + K2 sin(phi)``: shape (3 contacts, 3 basis, 3 rows)."""
    out = np.zeros((3, 3, 3))
    for i in range(3):
        for b, vec in enumerate((N[i], mu[i] * S[i], mu[i] * T[i])):
            out[i, b] = [vec[0], vec[1], X[i, 0] * vec[1] - X[i, 1] * vec[0]]
    return out


def _col_coeffs_10(X, N, S, T, mu, nu, H):
    out = np.zeros((3, 3, 3))
    for i in range(3):
        for b, vec in enumerate((mu[i] ** 2 * N[i], -mu[i] * S[i], -mu[i] * T[i])):
            v = np.cross(nu, vec)
            out[i, b] = [v @ H[:, 0], v @ H[:, 1], nu @ np.cross(X[i], v)]
    return out


def _trig_basis(phi):
    phi = np.asarray(phi, dtype=float)
    return np.stack([np.ones_like(phi), np.cos(phi), np.sin(phi)], axis=-1)


def sss_curve_beta(points, normals, tangent_s, tangent_t, mu, phi1, *, polish: bool = True):
    """All real solutions of eq. 9 and eq. 10 at given ``phi_1``, by elimination (``beta = tan(phi/2)``).

    Parameters
    ----------
    points, normals, tangent_s, tangent_t : ndarray, shape (3, 3)
    mu : ndarray, shape (3,)
    phi1 : array_like, shape (m,)
        Values of ``phi_1`` [rad].
    polish : bool
        Newton-refine ``(phi_2, phi_3)`` on eq. 9 and 10 at fixed ``phi_1`` (default ``True``).

    Returns
    -------
    phi : ndarray, shape (q, 3)
        Solutions ``(phi_1, phi_2, phi_3)``, all real roots for every given ``phi_1`` (``q`` up to
        ``8 m``), without the boundary test of eq. 11 (see :func:`sss_equations`). With ``polish``,
        only roots that solve eq. 9 and 10 to ``1e-9`` (relative) are kept.
    """
    X, N, S, T = (np.asarray(a, dtype=float) for a in (points, normals, tangent_s, tangent_t))
    mu = np.asarray(mu, dtype=float)
    nu = _plane(X)
    H = _plane_basis(nu)
    phi1 = np.atleast_1d(np.asarray(phi1, dtype=float))
    out = []
    for K in (_col_coeffs_9(X, N, S, T, mu), _col_coeffs_10(X, N, S, T, mu, nu, H)):
        col1 = np.einsum("mb,br->mr", _trig_basis(phi1), K[0])  # (m, 3)
        # det(c1, c2, c3) is multilinear: D[b2, b3] = det(col1, K2[b2], K3[b3]), shape (m, 3, 3)
        D = np.einsum("mr,bs,ct,rst->mbc", col1, K[1], K[2], _LEVI)
        out.append(D)
    D9, D10 = out
    # In phi_3: eq = A cos + B sin + C with A = D[:, :, 1] . basis2 etc.; coefficients as trig
    # polynomials in phi_2 (degree 1): arrays (m, 3 basis2)
    A9, B9, C9 = D9[:, :, 1], D9[:, :, 2], D9[:, :, 0]
    A10, B10, C10 = D10[:, :, 1], D10[:, :, 2], D10[:, :, 0]

    # products of degree-1 trig polys -> degree 2 in basis {1,c,s,c^2,cs,s^2}; do everything in
    # beta_2: cos = (1-b^2)/(1+b^2), sin = 2b/(1+b^2); a degree-1 trig poly p0 + p1 c + p2 s times
    # (1+b^2) is the quadratic (p0 + p1) + 2 p2 b + (p0 - p1) b^2.
    def quad(p):
        return np.stack([p[:, 0] + p[:, 1], 2 * p[:, 2], p[:, 0] - p[:, 1]], axis=-1)  # ascending powers

    def mul(p, q):
        r = np.zeros((p.shape[0], p.shape[1] + q.shape[1] - 1))
        for a_ in range(p.shape[1]):
            r[:, a_ : a_ + q.shape[1]] += p[:, a_ : a_ + 1] * q
        return r

    qa9, qb9, qc9, qa10, qb10, qc10 = (quad(p) for p in (A9, B9, C9, A10, B10, C10))
    t1 = mul(qb9, qc10) - mul(qb10, qc9)
    t2 = mul(qa10, qc9) - mul(qa9, qc10)
    t3 = mul(qa9, qb10) - mul(qa10, qb9)
    poly = mul(t1, t1) + mul(t2, t2) - mul(t3, t3)  # (m, 9) ascending powers of beta_2
    roots_all = _batched_real_roots(poly)
    for idx, roots in enumerate(roots_all):
        if len(roots) == 0:
            continue
        p2 = 2 * np.arctan(roots)
        b2 = _trig_basis(p2)
        a9, b9_, c9 = b2 @ A9[idx], b2 @ B9[idx], b2 @ C9[idx]
        a10, b10_, c10 = b2 @ A10[idx], b2 @ B10[idx], b2 @ C10[idx]
        det = a9 * b10_ - a10 * b9_
        with np.errstate(all="ignore"):
            cs = (-c9 * b10_ + c10 * b9_) / det
            sn = (-a9 * c10 + a10 * c9) / det
        p3 = np.arctan2(sn, cs)
        sol = np.column_stack([np.full(len(p2), phi1[idx]), p2, p3])
        out.append(sol[np.isfinite(sol).all(axis=1)])
    sols = np.concatenate(out[2:], axis=0) if len(out) > 2 else np.zeros((0, 3))
    if polish and len(sols):
        sols = _polish_phi23(X, N, S, T, mu, sols)
        # the resultant also vanishes where eq. 9 and 10 are both degenerate in phi_3 (no
        # solution there): keep the roots that solve both equations
        e9, e10, _, _ = sss_equations(X, N, S, T, mu, sols)
        L = max(float(np.ptp(X, axis=0).max()), 1e-300)
        sols = sols[(np.abs(e9) <= 1e-9 * L) & (np.abs(e10) <= 1e-9 * L * L)]
    return sols


_LEVI = np.zeros((3, 3, 3))
for _a, _b, _c in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
    _LEVI[_a, _b, _c] = 1.0
    _LEVI[_a, _c, _b] = -1.0


def _batched_real_roots(poly):
    """Real roots of many polynomials (ascending coefficients, shape (m, d+1)), as a list of arrays.

    Rows of full degree go through one batched eigenvalue call on their companion matrices (the
    8th-order polynomials in ``beta_2``, all ``phi_1`` at once); rows whose leading coefficient
    vanishes (a root at ``beta = inf``, i.e. ``phi = pi``) are solved one by one.
    """
    m, d1 = poly.shape
    deg = d1 - 1
    scale = np.abs(poly).max(axis=1, keepdims=True)
    scale[scale == 0] = 1
    p = poly / scale
    res: list = [None] * m
    full = np.abs(p[:, -1]) > 1e-13
    if full.any() and deg > 0:
        q = p[full]
        comp = np.zeros((len(q), deg, deg))
        comp[:, 1:, :-1] = np.eye(deg - 1)
        comp[:, :, -1] = -q[:, :-1] / q[:, -1:]  # companion matrix of the monic polynomial
        roots = np.linalg.eigvals(comp)
        for r_, i in zip(roots, np.flatnonzero(full)):
            res[i] = np.sort(r_[np.abs(r_.imag) <= 1e-7 * (1 + np.abs(r_.real))].real)
    for i in np.flatnonzero(~full):
        row = p[i]
        nz = np.flatnonzero(np.abs(row) > 1e-13)
        if len(nz) == 0 or nz[-1] == 0:
            res[i] = np.zeros(0)
            continue
        r_ = np.roots(row[: nz[-1] + 1][::-1])
        res[i] = np.sort(r_[np.abs(r_.imag) <= 1e-7 * (1 + np.abs(r_.real))].real)
    return res


def _polish_phi23(X, N, S, T, mu, sols, iters=6):
    """Newton on eq. 9 and 10 in (phi_2, phi_3) at fixed phi_1, batched; finite-difference Jacobian."""
    sols = sols.copy()
    h = 1e-7
    for _ in range(iters):
        e9, e10, _, _ = sss_equations(X, N, S, T, mu, sols)
        F = np.stack([e9, e10], axis=-1)
        J = np.empty(F.shape + (2,))
        for col in (1, 2):
            sp = sols.copy()
            sp[:, col] += h
            a9, a10, _, _ = sss_equations(X, N, S, T, mu, sp)
            J[:, 0, col - 1] = (a9 - e9) / h
            J[:, 1, col - 1] = (a10 - e10) / h
        with np.errstate(all="ignore"):  # 2x2 inverse: nan (skipped) where singular
            det = J[:, 0, 0] * J[:, 1, 1] - J[:, 0, 1] * J[:, 1, 0]
            step = np.column_stack(
                [
                    (J[:, 1, 1] * F[:, 0] - J[:, 0, 1] * F[:, 1]) / det,
                    (J[:, 0, 0] * F[:, 1] - J[:, 1, 0] * F[:, 0]) / det,
                ]
            )
        ok = np.isfinite(step).all(axis=1) & (np.abs(step).max(axis=1) < 0.1)
        sols[ok, 1:] -= step[ok]
    return sols


# ---------------------------------------------------------------------------------------------
# the z-parametrization (MATH.md): tangent planes through a line
# ---------------------------------------------------------------------------------------------
def tangent_plane_angles(x, n, s, t, mu, point):
    """Both ``phi`` with ``eta(phi) . (point - x) = 0``: the tangent planes of ``C`` containing ``point``.

    Vectorized over ``point`` of shape (..., 3); returns shape (..., 2) (``nan`` when none).
    """
    r = np.asarray(point, dtype=float) - x
    a, b, c = r @ s, r @ t, mu * (r @ n)
    rr = np.hypot(a, b)
    base = np.arctan2(b, a)
    with np.errstate(invalid="ignore", divide="ignore"):
        w = np.arccos(c / rr)
    return np.stack([base - w, base + w], axis=-1)


def dual_from_phi(geom: Geometry, phi):
    """Dual ``(a, b)`` and normal angle ``theta`` of an SSS state (eq. 10 must hold).

    Solves ``a + x_i x m = kappa_i eta_i(phi_i)`` (nine homogeneous equations) by its null space;
    the scale makes ``|m_xy| = 1`` and ``kappa >= 0``.

    Returns
    -------
    y : ndarray, shape (4,)
    theta : float
    kappa : ndarray, shape (3,)
    """
    # (plain floats to build the 9 x 9 matrix: numpy's per-call cost would dominate)
    X, N, S, T, mu = geom.lists
    rows = []
    for i in range(3):
        x, m_ = X[i], mu[i]
        c, s_ = math.cos(float(phi[i])), math.sin(float(phi[i]))
        eta = [-m_ * (c * S[i][q] + s_ * T[i][q]) + m_ * m_ * N[i][q] for q in range(3)]
        # a + [x_i]_x m - kappa_i eta_i = 0, columns (a, m, kappa)
        for q, xm in enumerate(((0.0, -x[2], x[1]), (x[2], 0.0, -x[0]), (-x[1], x[0], 0.0))):
            row = [0.0] * 9
            row[q] = 1.0
            row[3:6] = xm
            row[6 + i] = -eta[q]
            rows.append(row)
    M = np.array(rows)
    v = np.linalg.svd(M)[2][-1].tolist()
    mxy = math.hypot(v[3], v[4])
    if mxy < 1e-14:
        raise SolverError("SSS state with a vertical dual torque: no horizontal normal")
    sc = (1.0 if v[6] + v[7] + v[8] >= 0 else -1.0) / mxy  # kappa >= 0, |m_xy| = 1
    a0, a1, a2, m0, m1, m2, k0, k1, k2 = (q * sc for q in v)
    theta = math.atan2(m0, -m1)  # d = (-m_y, m_x)
    return np.array([a0, a1, a2, -m2]), theta, np.array([k0, k1, k2])


# ---------------------------------------------------------------------------------------------
# continuation in the outward normal (the fast route)
# ---------------------------------------------------------------------------------------------
def _core(geom: Geometry, theta, y, *, jac: bool = True, dtheta: bool = False):
    """The SSS dual system at normals ``theta`` (n,) and states ``y`` (n, 4), batched.

    Everything is a handful of numpy calls on all contacts and points at once (the cost at a few
    dozen points is numpy's per-call overhead): the dual components ``(c_k . n_k, c_k . s_k,
    c_k . t_k)`` are one product with ``geom.MP``, the generators ``u_k = n_k - mu_k c_t / |c_t|``
    (with their torque rows) one with ``geom.WE``; the cofactors of eq. 9's matrix give its
    determinant, its derivative and (their last component) the force magnitudes of eq. 14.

    Returns a dict with ``F`` (4, n), ``u`` (the generators' three components, each (3, n)), ``ctn``
    (3, n), ``K`` (3, 3, n) the cofactors ``q_{k+1} x q_{k+2}`` of eq. 9's columns ``q_k = (u_x, u_y,
    g)_k`` and, with ``jac``, the Jacobian blocks ``g`` (3, n), ``R`` (3, n), ``sJ`` (n,); with
    ``dtheta`` also ``Ft`` (4, n) = dF/dtheta.
    """
    n = len(theta)
    Z = np.empty((6, n))
    Z[:4] = y.T
    np.sin(theta, out=Z[4])
    np.cos(theta, out=Z[5])
    C = geom.MP @ Z  # (c.n, c.s, c.t) of the three duals
    cs, ct = C[3:6], C[6:9]
    ctn = np.sqrt(cs * cs + ct * ct)
    inv = 1.0 / ctn
    PQ = np.empty((6, n))
    np.multiply(cs, inv, out=PQ[:3])
    np.multiply(ct, inv, out=PQ[3:])
    rows = 40 if jac else 30
    VE = geom.WE[:rows] @ PQ
    VE += geom.W0[:rows]
    VE = VE.reshape(rows // 5, 5, n)  # (component, contact, point)
    F = np.empty((4, n))
    np.subtract(C[0:3], geom.muc * ctn, out=F[:3])  # h_k = c_k . n_k - mu_k |c_k,t|
    # eq. 9 determinant: cofactors K_k = q_{k+1} x q_{k+2} (component, contact), det = q_0 . K_0
    K = VE[1:4, 1:4] * VE[2:5, 2:5]
    K -= VE[2:5, 1:4] * VE[1:4, 2:5]
    F[3] = np.einsum("cn,cn->n", VE[0:3, 0], K[:, 0])
    out = {"F": F, "u": (VE[0, 0:3], VE[1, 0:3], VE[5, 0:3]), "ctn": ctn, "K": K, "VE": VE}
    if not jac:
        return out
    # d det / d(p_k, q_k) = K_k . dq_k/d(p_k, q_k); through (p, q) = (c.s, c.t) / |c_t| and MP
    DP = geom.WK @ K.reshape(9, n)
    p, q = PQ[:3], PQ[3:]
    beta = (DP[:3] * q - DP[3:] * p) * inv
    A6 = np.empty((6, n))
    np.multiply(beta, q, out=A6[:3])
    np.multiply(beta, p, out=A6[3:])
    Rz = geom.MST @ A6  # d det / dZ
    out["g"] = VE[2, 0:3]
    out["R"] = Rz[:3]
    out["sJ"] = Rz[3]
    out["_d"] = (Z, PQ, Rz)
    if dtheta:
        out["Ft"] = _core_dtheta(geom, out)
    return out


def _core_dtheta(geom: Geometry, o):
    """``dF/dtheta`` (4, n) at the states of a :func:`_core` result computed with ``jac``."""
    Z, PQ, Rz = o["_d"]
    dC = geom.MPT @ Z[4:6]
    Ft = np.empty((4, Z.shape[1]))
    w = PQ * dC[3:9]
    np.subtract(dC[0:3], geom.muc * (w[:3] + w[3:]), out=Ft[:3])
    Ft[3] = Rz[4] * Z[5] - Rz[5] * Z[4]
    return Ft


def _solve_blocks(o, rhs):
    """Solve ``J s = rhs`` (rhs (4, n)) with ``J = [[U, g], [R, sJ]]``, ``U`` rows ``u_k``.

    ``U^-1`` by its adjugate (columns ``u_{k+1} x u_{k+2}``), then the Schur complement. The
    factorization is kept in ``o``, so a second right-hand side costs a few products.
    """
    fac = o.get("fac")
    if fac is None:
        VE = o["VE"]
        C = VE[4:7, 1:4] * VE[5:8, 2:5]  # (component, contact, n)
        C -= VE[5:8, 1:4] * VE[4:7, 2:5]
        idet = 1.0 / np.einsum("cn,cn->n", VE[3:6, 0], C[:, 0])
        zg = np.einsum("kn,ckn->cn", o["g"], C) * idet
        R = o["R"]
        iden = 1.0 / (o["sJ"] - np.einsum("cn,cn->n", R, zg))
        fac = o["fac"] = (C, idet, zg, iden)
    C, idet, zg, iden = fac
    zf = np.einsum("kn,ckn->cn", rhs[:3], C) * idet
    sb = (rhs[3] - np.einsum("cn,cn->n", o["R"], zf)) * iden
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
    nrm = np.einsum("kn,kn->n", lam, lam)
    ref = np.einsum("kn,kn->n", ux, ux) * np.einsum("kn,kn->n", uy, uy)
    weak = nrm < 1e-6 * ref
    if weak.any():  # rows u_x, u_y nearly parallel: use the row of torques too
        alt = [lam[:, weak], K[0][:, weak], K[1][:, weak]]
        norms = np.stack([(v * v).sum(0) for v in alt])
        best = np.argmax(norms, axis=0)
        lam = lam.copy()
        lam[:, weak] = np.choose(best, alt)  # (3, w) per choice
    with np.errstate(all="ignore"):
        return lam / np.einsum("kn,kn->n", lam, uz)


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
        step = np.einsum("mij,mi->mj", J, np.linalg.solve(J @ np.transpose(J, (0, 2, 1)), r[..., None])[..., 0])
        lam -= step[:, :3].T
        phi -= step[:, 3:].T
    c, s_ = np.cos(phi)[..., None], np.sin(phi)[..., None]
    U = N[:, None, :] + mu[:, None, None] * (c * S[:, None, :] + s_ * T[:, None, :])
    return lam, (U[..., 0], U[..., 1], U[..., 2])


def _batch(geom: Geometry, theta, guess, *, iters: int, ftol: float, slopes: bool):
    """Plain Newton on the SSS dual system from accurate guesses, no damping (see :func:`solve_batch`).

    With numba (:mod:`._kernels`) each point iterates on its own in compiled code; otherwise the
    whole batch takes the same full steps in numpy (no per-point bookkeeping: at a few dozen
    points numpy's per-call cost dominates) until every point has converged or diverged.

    Returns ``(y (n, 4), ok (n,), lam (3, n), u (three (3, n) arrays), dy (n, 4) or None, pres (n,))``,
    ``pres`` the largest residual of eq. 4a-4b at the forces ``lam u`` (:func:`_primal_residual`).
    """
    theta = np.ascontiguousarray(theta, dtype=float)
    kern = _kernels.kernel()
    if kern is not None:
        y, ok, lam, u, dy, pres = kern(
            geom.X, geom.N, geom.S, geom.T, geom.mu, theta, np.ascontiguousarray(guess, dtype=float), iters, ftol, slopes
        )
        return y, ok, lam, (u[0], u[1], u[2]), (dy if slopes else None), pres
    y = np.array(guess, dtype=float, copy=True)
    with np.errstate(all="ignore"):
        for it in range(iters + 1):
            last = it == iters
            o = _core(geom, theta, y, jac=slopes or not last)
            F = o["F"]
            res = np.abs(F).max(axis=0)
            ctmin = o["ctn"].min(axis=0)
            conv = res <= np.maximum(ftol, 1e-16 / ctmin)
            if last or (conv | ~np.isfinite(res)).all():
                break
            step = _solve_blocks(o, F)
            o = F = None  # (a lower peak of memory: the next evaluation reuses it)
            y -= step.T
        lam = _lambda_core(geom, o)
        # (nan forces compare False; points that stopped on the relaxed test are left to the
        # caller's fallback, which polishes their forces)
        ok = (res <= ftol) & (lam > 0).all(axis=0) & (ctmin > 1e-10)
        dy = -_solve_blocks(o, _core_dtheta(geom, o)).T if slopes else None
    return y, ok, lam, o["u"], dy, _primal_residual(geom, lam, o["u"])


def _primal_residual(geom: Geometry, lam, u):
    """Largest residual of eq. 4a-4b (force balance for unit weight, vertical torque) at the forces
    ``lam_k u_k``; ``lam`` (3, n), ``u`` three (3, n) arrays. Shape (n,)."""
    ux, uy, uz = u
    g = geom.X[:, 0:1] * uy - geom.X[:, 1:2] * ux
    r = np.stack([(lam * ux).sum(0), (lam * uy).sum(0), (lam * uz).sum(0) - 1.0, (lam * g).sum(0)])
    return np.abs(r).max(axis=0)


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
    if ok.all() and (pres <= _PRIMAL_TOL).all():
        return y, ok, lam, u, dy
    lam = lam.copy()
    u = tuple(a_.copy() for a_ in u)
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
    if rough.any():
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
    xy = (geom.MTAU @ f.reshape(9, n)).T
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
    if _kernels.kernel() is not None:
        return _batch(geom, theta, y, iters=0, ftol=np.inf, slopes=True)[4]
    with np.errstate(all="ignore"):
        o = _core(geom, np.asarray(theta, dtype=float), np.asarray(y, dtype=float), dtheta=True)
        return -_solve_blocks(o, o["Ft"]).T


def _march(geom, ta, ya, da, tb, yb, *, max_steps: int = 400):
    """Sequential continuation from ``(ta, ya)`` towards ``tb`` (exclusive), adaptive steps.

    The fallback where batched guesses are too far off (long arcs with fast-turning forces).
    Returns the intermediate states ``(theta (q,), y (q, 4))``.
    """
    span = tb - ta
    h = span / 16
    t, y = ta, np.asarray(ya, dtype=float)
    d = None if (da is None or not np.isfinite(da).all()) else np.asarray(da, dtype=float)
    out_t, out_y = [], []
    for _ in range(max_steps):
        if out_t and tb - t <= 0.05 * span:
            break  # close to the end state: the next level refines the rest (it is short)
        if t + h >= tb - 1e-9 * span:
            if out_t or h <= 0.05 * span:
                break  # the end state is known: the next levels refine up to it
            h = 0.5 * (tb - t)
        if h <= 1e-6 * span:
            # continuation stalls (a dual c_k nearly vanishes along the way): seed a point halfway
            # to the end from the support problem's conic program, then continue from it
            tm = t + 0.5 * (tb - t)
            try:
                ys = seed_dual(geom, tm)
            except SolverError:
                ys = None
            if ys is None:
                break
            yn, ok = newton(geom, np.array([tm]), ys[None, :])
            if not ok[0]:
                break
            t, y = tm, yn[0]
            dd = _derivative(geom, np.array([t]), yn)[0]
            d = dd if np.isfinite(dd).all() else None
            out_t.append(t)
            out_y.append(y)
            h = 0.25 * (tb - t)
            continue
        if d is not None:
            guess = y + h * d
        else:
            guess = y + (h / (tb - t)) * (np.asarray(yb) - y)
        yn, ok = newton(geom, np.array([t + h]), guess[None, :])
        if ok[0]:
            t += h
            y = yn[0]
            dd = _derivative(geom, np.array([t]), yn)[0]
            d = dd if np.isfinite(dd).all() else None
            out_t.append(t)
            out_y.append(y)
            h *= 1.6
        else:
            h *= 0.35
    else:
        raise SolverError("SSS continuation did not reach the end of its arc")
    if not out_t:
        if tb - t > 1e-9 * span:
            raise SolverError("SSS continuation failed to converge")
        return np.zeros(0), np.zeros((0, 4))
    return np.array(out_t), np.array(out_y)


def ssi_end_derivative(geom: Geometry, theta: float, y, i: int, j: int, k: int, phi):
    """``dy/dtheta`` where an SSS arc leaves an SSI segment's end (``c_k = 0`` there).

    The SSS Jacobian is singular at that end (``c_k`` vanishes, so its direction is undefined);
    the one-sided derivative is regular: ``c_i, c_j`` stay on their dual-cone boundaries
    (``u_q . c_q' = 0``) and ``c_k`` grows along ``eta_k(phi_k)``, the generator the rolling
    contact's force reaches at that end. Five linear equations in ``(y', kappa_k')``.
    """
    # plain floats on 3-vectors (numpy's per-call cost would dominate), one 5x5 solve
    d1, d2 = math.cos(theta), math.sin(theta)
    X, N, S, T, mu = geom.lists

    def gen(q, sign, scale):  # scale n + sign mu (cos s + sin t): u_q (+1, 1) or eta_q (-1, mu_q^2)
        c, s_ = math.cos(float(phi[q])), math.sin(float(phi[q]))
        return [scale * N[q][a] + sign * mu[q] * (c * S[q][a] + s_ * T[q][a]) for a in range(3)]

    def xw(q):  # x_q x (d1, d2, 0)
        x = X[q]
        return [-x[2] * d2, x[2] * d1, x[0] * d2 - x[1] * d1]

    M = np.zeros((5, 5))
    r = np.zeros(5)
    for row, q in enumerate((i, j)):
        uq = gen(q, 1.0, 1.0)
        M[row, :3] = uq
        M[row, 3] = uq[1] * X[q][0] - uq[0] * X[q][1]
        w = xw(q)
        r[row] = -(uq[0] * w[0] + uq[1] * w[1] + uq[2] * w[2])
    eta_k = gen(k, -1.0, mu[k] * mu[k])  # -mu cos s - mu sin t + mu^2 n
    M[2, 0] = M[3, 1] = M[4, 2] = 1.0
    M[2:, 3] = (-X[k][1], X[k][0], 0.0)
    M[2:, 4] = [-v for v in eta_k]
    r[2:] = [-v for v in xw(k)]
    try:
        sol = np.linalg.solve(M, r)
    except np.linalg.LinAlgError:
        return None
    return sol[:4] if np.isfinite(sol).all() else None


def _hermite(t0, t1, y0, y1, d0, d1, t):
    """Cubic Hermite interpolation of ``y`` (n, 4) at ``t`` (n,) from both ends' values and slopes."""
    return _horner(_hermite_coeffs(t1 - t0, y0, y1, d0, d1), (t - t0) / (t1 - t0))


def _hermite_coeffs(h, y0, y1, d0, d1):
    """Coefficients ``(q, 4 powers of s, 4)`` of the cubic Hermite interpolants of :func:`_hermite`
    on ``q`` intervals of lengths ``h``, in the fraction ``s`` of the interval."""
    out = np.empty((len(h), 4, y0.shape[1]))
    dy = y1 - y0
    hd0 = h[:, None] * d0
    hd1 = h[:, None] * d1
    out[:, 0] = y0
    out[:, 1] = hd0
    out[:, 2] = 3 * dy - 2 * hd0 - hd1
    out[:, 3] = hd0 + hd1 - 2 * dy
    return out


def _horner(coef, s):
    """Evaluate Hermite coefficients ``(m, 4 powers, 4)`` at fractions ``s`` (m,)."""
    s = s[:, None]
    out = coef[:, 3] * s
    out += coef[:, 2]
    out *= s
    out += coef[:, 1]
    out *= s
    out += coef[:, 0]
    return out


def _sag_all(xy, t):
    """Distance from the tangent-line intersection to the chord, for consecutive support points
    ``xy`` (m, 2) at normals ``t`` (m,): a certified bound on the gap between the polygon through
    them and the convex curve between them, shape (m - 1,).

    With chord ``c = p_b - p_a`` and normals ``d_a, d_b``, the tangent lines meet at
    ``p_a + (d_b . c / sin(t_b - t_a)) d_a^perp``, at height ``|d_a . c| |d_b . c| / (|c| |sin(t_b - t_a)|)``
    above the chord.
    """
    c, s_ = np.cos(t), np.sin(t)
    ch = xy[1:] - xy[:-1]
    cx, cy = ch[:, 0], ch[:, 1]
    dt = t[1:] - t[:-1]
    cl = np.hypot(cx, cy)
    with np.errstate(all="ignore"):
        dist = np.abs((c[:-1] * cx + s_[:-1] * cy) * (c[1:] * cx + s_[1:] * cy) / (cl * np.sin(dt)))
    # The triangle chord / tangent lines has base angles summing to the turn dtheta, so its
    # height is at most chord * tan(dtheta / 2) / 2: a bound that stays sound where nearly parallel
    # tangents make the intersection ill-conditioned (round-off in the points moves it far off).
    # A turn of pi or more bounds nothing (the tangent lines do not close a triangle).
    adt = np.abs(dt)
    with np.errstate(all="ignore"):
        cap = 0.5 * cl * np.tan(0.5 * adt)
    sag = np.where(dist <= cap, dist, cap)  # (nan distances compare False)
    sag[adt >= np.pi] = np.inf
    return sag


def trace_arc(geom: Geometry, theta0, y0, x0, f0, theta1, y1, x1, f1, tol_abs, *, d0=None, d1=None, max_points=200_000):
    """Sample one SSS arc between two end states, certified to ``tol_abs`` (chord-to-curve).

    ``theta1 > theta0``; the end states come from the neighbouring linear pieces (Corollary 4.1),
    ``d0, d1`` their ``dy/dtheta`` when known. The common case takes two batched levels
    (:func:`_two_levels`); whatever is left (unknown end slopes, points that did not converge,
    intervals still above the tolerance) is refined level by level (:func:`_refine_levels`).

    Returns
    -------
    theta : ndarray, shape (n,)
    y : ndarray, shape (n, 4)
    xy : ndarray, shape (n, 2)
    forces : ndarray, shape (n, 3, 3)
        Including both end points.
    """
    T = np.array([theta0, theta1])
    Y = np.array([y0, y1], dtype=float)
    XY = np.array([x0, x1], dtype=float)
    FF = np.array([f0, f1], dtype=float)
    D = np.full((2, 4), np.nan)  # derivatives (nan where unknown: the end states)
    if d0 is not None:
        D[0] = d0
    if d1 is not None:
        D[1] = d1
    SAG = _sag_all(XY, T)
    if SAG[0] > tol_abs and np.isfinite(D).all():
        fast = _two_levels(geom, T, Y, XY, FF, D, SAG[0], tol_abs, max_points)
        if fast is not None:
            T, Y, XY, FF, D, SAG = fast
    return _refine_levels(geom, T, Y, XY, FF, D, SAG, tol_abs, max_points)


#: Largest residual of eq. 4a-4b (unit weight, scaled stance) left at a point's forces unpolished.
_PRIMAL_TOL = 1e-12

#: Residual at which a coarse node is good enough to seed the dense level (one Newton step there
#: squares its error; the dense level re-solves it to ``ftol``).
_PROVISIONAL = 1e-8


def _counts(sag, tol_abs, lo, hi):
    """New intervals per interval from the sag's quadratic decay, clipped to ``[lo, hi]``."""
    with np.errstate(all="ignore"):
        want = np.ceil(np.sqrt(np.maximum(sag, 0) / tol_abs) * 1.05)
    return np.clip(np.where(np.isfinite(want), want, hi), lo, hi).astype(int)


def _two_levels(geom: Geometry, T, Y, XY, FF, D, sag, tol_abs, max_points):
    """The common case of :func:`trace_arc`: both end slopes known, two batched levels.

    1. *Coarse*: up to 47 nodes, spaced evenly in the normal angle, from the Hermite cubic of the
       end states; plain Newton steps on the whole batch to a residual of :data:`_PROVISIONAL`,
       then their slopes (implicit function theorem) and support points.
    2. *Dense*: each coarse interval gets as many points as its sag's quadratic decay asks for
       (its left node included), all solved in one batch by one Newton step from their Hermite
       guesses and verified to ``ftol`` (:func:`solve_batch`; failures fall back to :func:`newton`
       and, failing that, are dropped for :func:`_refine_levels` to fill in).

    Returns ``(T, Y, XY, FF, D, SAG)`` of the sampled arc, or ``None`` where the coarse level
    does not converge (the caller then refines from the end states alone).
    """
    m = int(_counts(np.array([sag]), tol_abs, 2, 48)[0])
    t0, t1 = float(T[0]), float(T[1])
    span = t1 - t0
    s = np.arange(1, m) / m
    tc = t0 + s * span
    yc = _horner(np.repeat(_hermite_coeffs(np.array([span]), Y[:1], Y[1:], D[:1], D[1:]), m - 1, axis=0), s)
    yc, ok, lam, uc, dc, _ = _batch(geom, tc, yc, iters=8, ftol=_PROVISIONAL, slopes=True)
    if not (ok.all() and np.isfinite(dc).all()):
        return None
    xc, _ = _forces_xy(geom, lam, uc)
    Tn = np.concatenate([T[:1], tc, T[1:]])
    Yn = np.concatenate([Y[:1], yc, Y[1:]])
    Dn = np.concatenate([D[:1], dc, D[1:]])
    nsub = _counts(_sag_all(np.concatenate([XY[:1], xc, XY[1:]]), Tn), tol_abs, 1, max_points)
    total = int(nsub.sum())
    if total > max_points:
        raise SolverError("SSS arc needs too many points; the tolerance is too small for this arrangement")
    # interval q gets the fractions 0, 1/nsub_q, ..., (nsub_q - 1)/nsub_q (the arc's start excluded)
    rep = np.repeat(np.arange(m), nsub)
    start = np.cumsum(nsub) - nsub
    frac = (np.arange(total) - start[rep]) / nsub[rep]
    rep, frac = rep[1:], frac[1:]
    h = Tn[1:] - Tn[:-1]
    tn = Tn[rep] + frac * h[rep]
    coef = _hermite_coeffs(h, Yn[:-1], Yn[1:], Dn[:-1], Dn[1:])
    # the re-solved coarse nodes keep their slopes (for any further level's Hermite guesses)
    dn = np.full((len(tn), 4), np.nan)
    node = frac == 0
    dn[node] = Dn[rep[node]]
    yn, ok, lam, uu, _ = solve_batch(geom, tn, _horner(coef[rep], frac), iters=1, slopes=False)
    if not ok.all():
        tn, yn, dn, lam, uu = tn[ok], yn[ok], dn[ok], lam[:, ok], tuple(a_[:, ok] for a_ in uu)
    xn, fn = _forces_xy(geom, lam, uu)
    T = np.concatenate([T[:1], tn, T[1:]])
    XY = np.concatenate([XY[:1], xn, XY[1:]])
    Y = np.concatenate([Y[:1], yn, Y[1:]])
    return T, Y, XY, np.concatenate([FF[:1], fn, FF[1:]]), np.concatenate([D[:1], dn, D[1:]]), _sag_all(XY, T)


def _refine_levels(geom: Geometry, T, Y, XY, FF, D, SAG, tol_abs, max_points):
    """Refine a sampled arc level by level until every interval's sag is within ``tol_abs``.

    Each interval above the tolerance gets as many new normals as its sag's quadratic decay asks
    for (at most 48 with Hermite guesses, 8 with linear ones where a slope is unknown), all solved
    in one batch; intervals none of whose new points converge are marched through sequentially.
    """
    need = SAG > tol_abs  # per interval
    for _level in range(60):
        if not need.any():
            break
        # derivatives (for Hermite guesses) where an interval to refine lacks them
        ends_needed = np.zeros(len(T), dtype=bool)
        ends_needed[:-1] |= need
        ends_needed[1:] |= need
        fill = ends_needed & np.isnan(D).any(axis=1)
        fill[0] = fill[-1] = False  # the arc's own ends keep what the caller gave
        if fill.any():
            D[fill] = _derivative(geom, T[fill], Y[fill])
        ia = np.flatnonzero(need)
        ta, tb = T[ia], T[ia + 1]
        ya, yb = Y[ia], Y[ia + 1]
        da, db = D[ia], D[ia + 1]
        known = ~(np.isnan(da).any(1) | np.isnan(db).any(1))
        # Hermite guesses (both derivatives known) support long strides; linear ones do not
        nsub = np.minimum(_counts(SAG[ia], tol_abs, 2, 48), np.where(known, 48, 8))
        if nsub.sum() + len(T) > max_points:
            raise SolverError("SSS arc needs too many points; the tolerance is too small for this arrangement")
        rep = np.repeat(np.arange(len(ia)), nsub - 1)
        offs = np.cumsum(nsub - 1) - (nsub - 1)
        frac = (np.arange(len(rep)) - offs[rep] + 1) / nsub[rep]
        tn = ta[rep] + frac * (tb - ta)[rep]
        # guesses: Hermite where both derivatives are known, else linear
        herm_ok = known[rep]
        guess = ya[rep] + frac[:, None] * (yb - ya)[rep]
        if herm_ok.any():
            r_ = rep[herm_ok]
            guess[herm_ok] = _hermite(ta[r_], tb[r_], ya[r_], yb[r_], da[r_], db[r_], tn[herm_ok])
        yn, ok, lam, uu, dn = solve_batch(geom, tn, guess, iters=8, slopes=True)
        if not ok.all():
            tn, yn, lam, uu, dn = tn[ok], yn[ok], lam[:, ok], tuple(a_[:, ok] for a_ in uu), dn[ok]
        xn, fn = _forces_xy(geom, lam, uu)
        # intervals none of whose new points converged are marched through sequentially
        hit = np.zeros(len(ia), dtype=bool)
        hit[rep[ok]] = True
        for q in np.flatnonzero(~hit):
            mt, my = _march(geom, ta[q], ya[q], da[q], tb[q], yb[q])
            if len(mt):
                mx_, mf_ = primal(geom, mt, my)
                tn = np.concatenate([tn, mt])
                yn = np.concatenate([yn, my])
                xn = np.concatenate([xn, mx_])
                fn = np.concatenate([fn, mf_])
                dn = np.concatenate([dn, np.full((len(mt), 4), np.nan)])
        T = np.concatenate([T, tn])
        order = np.argsort(T, kind="stable")
        T = T[order]
        Y = np.concatenate([Y, yn])[order]
        XY = np.concatenate([XY, xn])[order]
        FF = np.concatenate([FF, fn])[order]
        D = np.concatenate([D, dn])[order]
        SAG = _sag_all(XY, T)
        need = SAG > tol_abs
    if need.any():
        raise SolverError("SSS continuation did not reach the requested tolerance")
    return T, Y, XY, FF


def seed_dual(geom: Geometry, theta: float):
    """Dual ``(a, b)`` of the support problem at normal ``theta`` from a small conic program.

    Seeds the single SSS loop (Corollary 4.1: no linear piece at all) -- the paper takes this
    seed from convex optimization too. ``min a_z`` over ``(a, b)`` subject to
    ``(c_i . n_i / mu_i, c_i . s_i, c_i . t_i) in SOC`` with ``c_i = a + x_i x m``.

    Returns
    -------
    y : ndarray of shape (4,), or None
        ``None`` when the dual is unbounded: the region is empty.
    """
    import clarabel
    import scipy.sparse as sp

    d1, d2 = np.cos(theta), np.sin(theta)
    m0 = np.array([d2, -d1, 0.0])
    A_rows, b_rows = [], []
    for i in range(3):
        R = np.vstack([geom.N[i] / geom.mu[i], geom.S[i], geom.T[i]])
        Ai = np.column_stack([np.eye(3), np.array([-geom.X[i, 1], geom.X[i, 0], 0.0])])  # c = Ai y + k
        k = np.cross(geom.X[i], m0)
        A_rows.append(-R @ Ai)
        b_rows.append(R @ k)
    A = sp.csc_matrix(np.vstack(A_rows))
    bb = np.concatenate(b_rows)
    q = np.array([0.0, 0.0, 1.0, 0.0])
    P = sp.csc_matrix((4, 4))
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = 1e-11
    sol = clarabel.DefaultSolver(P, q, A, bb, [clarabel.SecondOrderConeT(3)] * 3, st).solve()
    status = str(sol.status)
    if "Solved" not in status:
        if "Infeasible" in status:
            return None
        raise SolverError(f"the seed conic program failed: {status}")
    return np.array(sol.x)


def trace_loop(geom: Geometry, tol_abs, theta0: float = 0.0):
    """Sample the single SSS loop (no linear pieces), certified to ``tol_abs``.

    Returns
    -------
    (theta, y, xy, forces) of the closed loop (first point not repeated), or None when empty.
    """
    for start in (theta0, theta0 + 2.0, theta0 + 4.0):
        theta0 = start
        try:
            y0 = seed_dual(geom, theta0)
        except SolverError:
            continue
        if y0 is None:
            return None
        y, ok = newton(geom, np.array([theta0]), y0[None, :], iters=40)
        if ok[0]:
            break
    else:
        raise SolverError(
            "the boundary has no linear piece and the conic program for its seed support point failed: "
            "the stance may be at the very edge of having any feasible CoM (for example a mu within a hair "
            "of a contact's quasi-flat threshold)"
        )
    # coarse sequential continuation around the circle
    thetas, ys = [theta0], [y[0]]
    step = np.pi / 8
    t = theta0
    yc = y[0]
    while t < theta0 + 2 * np.pi - 1e-12:
        h = min(step, theta0 + 2 * np.pi - t)
        dy = _derivative(geom, np.array([t]), yc[None, :])[0]
        yn, okn = newton(geom, np.array([t + h]), (yc + h * dy)[None, :], iters=20)
        if okn[0]:
            t += h
            yc = yn[0]
            thetas.append(t)
            ys.append(yc)
            step = min(step * 1.5, np.pi / 4)
        else:
            step /= 2
            if step < 1e-6:
                raise SolverError("SSS loop continuation failed")
    T = np.array(thetas)
    Y = np.array(ys)
    Y[-1] = Y[0]  # the same state, one turn later
    XY, FF = primal(geom, T, Y)
    outT, outY, outX, outF = [], [], [], []
    for a in range(len(T) - 1):
        tt, yy, xx, ff = trace_arc(
            geom,
            T[a],
            Y[a],
            XY[a],
            FF[a],
            T[a + 1],
            Y[a + 1],
            XY[a + 1],
            FF[a + 1],
            tol_abs,
            d0=_derivative(geom, T[a : a + 1], Y[a : a + 1])[0],
            d1=_derivative(geom, T[a + 1 : a + 2], Y[a + 1 : a + 2])[0],
        )
        outT.append(tt[:-1])
        outY.append(yy[:-1])
        outX.append(xx[:-1])
        outF.append(ff[:-1])
    return np.concatenate(outT), np.concatenate(outY), np.concatenate(outX), np.concatenate(outF)
