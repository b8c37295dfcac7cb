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
        # (writable copies: numba compiles read-only arrays, such as a Contacts' own, as other
        # types, so the kernel cached for writable ones would be compiled again at a first call)
        self.X = np.array(X, dtype=float, order="C")
        self.N = np.array(N, dtype=float, order="C")
        self.S = np.array(S, dtype=float, order="C")
        self.T = np.array(T, dtype=float, order="C")
        self.mu = np.array(mu, dtype=float, order="C")
        #: ``(X, N, S, T, mu)`` as nested lists, for the plain-float code of the linear pieces
        self.lists = (self.X.tolist(), self.N.tolist(), self.S.tolist(), self.T.tolist(), self.mu.tolist())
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
        # (built flat: a nested list costs twice as much to convert)
        self.MTAU = np.array(
            (-z0, -z1, -z2, 0.0, 0.0, 0.0, x0, x1, x2, 0.0, 0.0, 0.0, -z0, -z1, -z2, y0, y1, y2)
        ).reshape(2, 9)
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

    Solves ``a + x_i x m = kappa_i eta_i(phi_i)`` (nine homogeneous equations) in closed form
    (:func:`_dual_from_phi_closed`), or by the null space of the 9 x 9 system
    (:func:`_dual_from_phi_svd`) where the closed form's residual is not at round-off; the scale
    makes ``|m_xy| = 1`` and ``kappa >= 0``.

    Returns
    -------
    y : ndarray, shape (4,)
    theta : float
    kappa : ndarray, shape (3,)
    """
    out = _dual_from_phi_closed(geom, phi)
    return out if out is not None else _dual_from_phi_svd(geom, phi)


#: Largest residual of ``a + x_i x m - kappa_i eta_i`` (the stance has unit size, ``|m_xy| = 1``),
#: relative to the largest of ``|a|, |m|, kappa_i |eta_i|``, at which the closed form is accepted.
_DUAL_RES = 1e-10


def _dual_from_phi_closed(geom: Geometry, phi):
    """:func:`dual_from_phi` in closed form on plain floats, or None where it is ill-conditioned.

    With ``c_i = kappa_i eta_i``: ``c_i - c_j = (x_i - x_j) x m`` holds for some ``m`` iff
    ``(x_i - x_j) . (c_i - c_j) = 0`` for the three pairs (three homogeneous equations in
    ``kappa``, singular exactly where eq. 10 holds): ``kappa`` is their null vector (the cross
    product of two rows). Then ``m = (v_1 x d_1) / |d_1|^2 + t d_1`` (``d_1 = x_1 - x_0``,
    ``v_1 = c_1 - c_0``) with ``t`` from the second pair, and ``a = c_0 - x_0 x m``.
    """
    X, N, S, T, mu = geom.lists
    E = []
    for i in range(3):
        m_ = mu[i]
        c, s_ = math.cos(float(phi[i])), math.sin(float(phi[i]))
        Si, Ti, Ni = S[i], T[i], N[i]
        E.append([-m_ * (c * Si[q] + s_ * Ti[q]) + m_ * m_ * Ni[q] for q in range(3)])
    x0, x1, x2 = X
    d1 = [x1[q] - x0[q] for q in range(3)]
    d2 = [x2[q] - x0[q] for q in range(3)]
    d12 = [x2[q] - x1[q] for q in range(3)]
    e0, e1, e2 = E
    rows = (
        (-_dot3(d1, e0), _dot3(d1, e1), 0.0),
        (-_dot3(d2, e0), 0.0, _dot3(d2, e2)),
        (0.0, -_dot3(d12, e1), _dot3(d12, e2)),
    )
    best, bn = None, 0.0
    for ra, rb in ((0, 1), (0, 2), (1, 2)):
        k = _cross3(rows[ra], rows[rb])
        kn = _dot3(k, k)
        if kn > bn:
            best, bn = k, kn
    if best is None or not math.isfinite(bn):
        return None
    kap = best
    C = [[kap[i] * E[i][q] for q in range(3)] for i in range(3)]
    v1 = [C[1][q] - C[0][q] for q in range(3)]
    v2 = [C[2][q] - C[0][q] for q in range(3)]
    dd1 = _dot3(d1, d1)
    mp = [w / dd1 for w in _cross3(v1, d1)]
    n12 = _cross3(d2, d1)
    nn = _dot3(n12, n12)
    if not nn > 0:
        return None
    r = _cross3(d2, mp)
    t = _dot3([v2[q] - r[q] for q in range(3)], n12) / nn
    m = [mp[q] + t * d1[q] for q in range(3)]
    mxy = math.hypot(m[0], m[1])
    if not (mxy > 0 and math.isfinite(mxy)):
        return None
    sc = (1.0 if kap[0] + kap[1] + kap[2] >= 0 else -1.0) / mxy  # kappa >= 0, |m_xy| = 1
    m = [q * sc for q in m]
    kap = [q * sc for q in kap]
    C = [[q * sc for q in ci] for ci in C]
    xm0 = _cross3(x0, m)
    a = [C[0][q] - xm0[q] for q in range(3)]
    # the residual of all nine equations: the closed form is accepted only at round-off
    scale = max(abs(v) for v in a + m + C[0] + C[1] + C[2])
    res = 0.0
    for i in range(3):
        xm = _cross3(X[i], m)
        for q in range(3):
            res = max(res, abs(a[q] + xm[q] - C[i][q]))
    if not res <= _DUAL_RES * scale:
        return None
    theta = math.atan2(m[0], -m[1])  # d = (-m_y, m_x)
    return np.array([a[0], a[1], a[2], -m[2]]), theta, np.array(kap)


def _dot3(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross3(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _dual_from_phi_svd(geom: Geometry, phi):
    """:func:`dual_from_phi` by the null space of the 9 x 9 system (SVD): the closed form's oracle
    and fallback."""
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


# (the continuation route lives in two modules of its own; their names stay importable from here)
from ._sss_loop import trace_loop  # noqa: E402, F401
from ._sss_newton import (  # noqa: E402, F401
    _PRIMAL_TOL,
    _batch,
    _core,
    _core_dtheta,
    _derivative,
    _eval,
    _forces_xy,
    _lambda_core,
    _polish_primal,
    _primal_residual,
    _put,
    _solve_blocks,
    newton,
    primal,
    solve_batch,
)
from ._sss_trace import (  # noqa: E402, F401
    _PROVISIONAL,
    _counts,
    _hermite,
    _hermite_coeffs,
    _horner,
    _march,
    _refine_levels,
    _sag_all,
    _two_levels,
    seed_dual,
    ssi_end_derivative,
    trace_arc,
)
