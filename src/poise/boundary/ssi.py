"""Three-contact SSI segments of Theorem 1 (item 2): eq. 7 and 8 in closed form.

Forces ``f_i = lambda_i u_i(phi_i)`` and ``f_j = lambda_j u_j(phi_j)`` on their cone boundaries and
``f_k`` inside ``C_k``. Eq. 7 asks the tangent planes ``Delta_i(phi_i)``, ``Delta_j(phi_j)`` to pass
through ``x_k``:

    eta_i(phi) . (x_i - x_k) = 0   <=>   cos(phi) s_i.r + sin(phi) t_i.r = mu_i n_i.r,   r = x_i - x_k

(with ``eta = u x u' = -mu cos(phi) s - mu sin(phi) t + mu^2 n``; the paper prints ``-mu^2 n``, a
typo), two roots each, so four pairs. Their common line ``l`` (direction ``eta_i x eta_j``) passes
through ``x_k``. All forces of ``C_i`` and ``C_j`` turn the same way about ``l`` exactly when the
pair passes the sign test (eq. 8); then the supporting hyperplane of the wrench cone is the pure
torque about ``l`` and the segment lies on the vertical plane through ``l``.

The dual certificate used here: ``c_q = a + x_q x m`` for ``q = i, j, k`` with ``m = sigma l^`` and
``a = -x_k x m`` gives ``c_k = 0`` (``f_k`` free inside ``C_k``) and ``c_i = kappa_i eta_i``,
``c_j = kappa_j eta_j``; ``kappa_i, kappa_j >= 0`` is eq. 8 in dual form. The CoM's outward normal
is ``d = (-m_y, m_x) / |m_xy|``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["SSISegment", "ssi_angles", "ssi_segments"]


@dataclass(frozen=True, eq=False)
class SSISegment:
    """One SSI segment of the boundary (contact ``k`` inside its cone, ``i, j`` on theirs).

    Attributes
    ----------
    i, j, k : int
        ``i, j`` slide (forces on the cone boundary), ``k`` rolls (force inside its cone).
    phi : ndarray, shape (2,)
        ``(phi_i, phi_j)`` solving eq. 7 and 8 [rad].
    line_direction : ndarray, shape (3,)
        Unit direction of the line ``l`` (through ``x_k``), ``eta_i x eta_j`` normalized.
    normal : ndarray, shape (2,)
        Outward unit normal of the region along the segment.
    points : ndarray, shape (2, 2)
        End points [m], counter-clockwise (the region on the left).
    forces : ndarray, shape (2, 3, 3)
        Contact forces at the two end points, unit weight.
    dual : ndarray, shape (4,)
        ``(a, b)`` of the support problem's dual at this normal, scaled so ``|m_xy| = 1``.
    """

    i: int
    j: int
    k: int
    phi: np.ndarray
    line_direction: np.ndarray
    normal: np.ndarray
    points: np.ndarray
    forces: np.ndarray
    dual: np.ndarray


def u_vec(n, s, t, mu, phi):
    """Generator ``u(phi) = mu cos(phi) s + mu sin(phi) t + n`` of the cone boundary (eq. 6)."""
    phi = np.asarray(phi)[..., None]
    return mu[..., None] * (np.cos(phi) * s + np.sin(phi) * t) + n


def eta_vec(n, s, t, mu, phi):
    """Inward normal ``eta(phi) = u x u' = -mu cos(phi) s - mu sin(phi) t + mu^2 n`` of ``Delta(phi)``."""
    phi = np.asarray(phi)[..., None]
    m = mu[..., None]
    return -m * (np.cos(phi) * s + np.sin(phi) * t) + m * m * n


def ssi_angles(x, n, s, t, mu, apex):
    """Roots of eq. 7 for one contact: the tangent planes of ``C`` at ``x`` through the point ``apex``.

    Parameters
    ----------
    x, n, s, t : ndarray, shape (3,)
        Contact point [m], normal and tangents.
    mu : float
    apex : ndarray, shape (3,)
        The point the tangent plane must pass through [m].

    Returns
    -------
    ndarray, shape (q,)
        ``q = 2`` roots [rad] when ``apex - x`` lies outside ``±C`` (always for tame arrangements),
        else ``q = 0``.
    """
    r = x - apex
    a, b, c = float(s @ r), float(t @ r), float(mu * (n @ r))
    rr = float(np.hypot(a, b))
    if rr <= 0 or abs(c) > rr:
        return np.zeros(0)
    base = np.arctan2(b, a)
    w = np.arccos(np.clip(c / rr, -1.0, 1.0))
    return np.array([base - w, base + w])


def ssi_segments(points, normals, tangent_s, tangent_t, mu, k: int) -> list[SSISegment]:
    """The SSI segments with contact ``k`` inside its cone (Theorem 1, item 2).

    Parameters
    ----------
    points, normals, tangent_s, tangent_t : ndarray, shape (3, 3)
    mu : ndarray, shape (3,)
    k : int
        The rolling contact (0-based).

    Returns
    -------
    list of SSISegment
        Up to four candidates of eq. 7 pass eq. 8; those whose force line meets
        ``lambda >= 0, f_k in C_k`` in more than a point are returned.
    """
    lists = [np.asarray(a, dtype=float).tolist() for a in (points, normals, tangent_s, tangent_t, mu)]
    return _ssi_segments_f(*lists, k)


def _ssi_segments_f(X, N, S, T, MU, k: int) -> list[SSISegment]:
    """:func:`ssi_segments` on nested lists (``X, N, S, T`` 3 x 3, ``MU`` 3)."""
    # Plain floats on 3-vectors: a dozen candidates per arrangement, where numpy's per-call cost
    # would dominate.
    i, j = [q for q in range(3) if q != k]
    xk = X[k]
    ri = _sub(X[i], xk)
    rj = _sub(X[j], xk)
    roots_i = _angles(ri, N[i], S[i], T[i], MU[i])
    roots_j = _angles(rj, N[j], S[j], T[j], MU[j])
    gens_j = [(pj, *_u_eta(N[j], S[j], T[j], MU[j], pj)) for pj in roots_j]
    rni, rnj = _cr(ri, N[i]), _cr(rj, N[j])
    out = []
    for pi in roots_i:
        ui, ei = _u_eta(N[i], S[i], T[i], MU[i], pi)
        for pj, uj, ej in gens_j:
            lvec = _cr(ei, ej)
            ln = _dot(lvec, lvec) ** 0.5
            if ln < 1e-14 * (_dot(ei, ei) * _dot(ej, ej)) ** 0.5:
                continue
            lhat = [v / ln for v in lvec]
            # eq. 8 (all forces of C_i, C_j turn the same way about l)
            si = _dot(lhat, rni)
            sj = _dot(lhat, rnj)
            if si == 0 or (si > 0) != (sj > 0):
                continue
            # dual: (x_q - x_k) x m = kappa_q eta_q with kappa_q > 0 picks the sign of m = sigma l^
            sigma = 1.0 if _dot(_cr(ri, lhat), ei) > 0 else -1.0
            mxy = math.hypot(lhat[0], lhat[1])
            if mxy < 1e-12:
                continue  # l vertical: no horizontal normal (degenerate)
            m = [sigma * v / mxy for v in lhat]
            a = _cr(m, xk)  # -(x_k x m)
            # eq. 4a-4b: f_k = e - lam_i u_i - lam_j u_j, e.((x_i-x_k) x u_i) lam_i + (same j) lam_j = 0
            ai = ri[0] * ui[1] - ri[1] * ui[0]
            aj = rj[0] * uj[1] - rj[1] * uj[0]
            l0, l1 = aj, -ai
            if l0 < 0 or l1 < 0:
                l0, l1 = -l0, -l1
            if l0 < 0 or l1 < 0 or max(abs(l0), abs(l1)) == 0:
                continue
            sc = max(abs(l0), abs(l1))
            l0, l1 = l0 / sc, l1 / sc
            w = [l0 * ui[q] + l1 * uj[q] for q in range(3)]
            iv = _cone_interval_f([0.0, 0.0, 1.0], w, N[k], MU[k])
            if iv is None or iv[1] - iv[0] <= 0:
                continue
            fl = []
            for tt in iv:
                fe = [None, None, None]
                fe[i] = [tt * l0 * v for v in ui]
                fe[j] = [tt * l1 * v for v in uj]
                fe[k] = [(1.0 if q == 2 else 0.0) - tt * w[q] for q in range(3)]
                fl.append(fe)
            ends_l = [_psi_f(X, fe) for fe in fl]
            # counter-clockwise: along the tangent (-normal_y, normal_x) = (-m_x, -m_y)
            if (ends_l[1][0] - ends_l[0][0]) * -m[0] + (ends_l[1][1] - ends_l[0][1]) * -m[1] < 0:
                ends_l, fl = ends_l[::-1], fl[::-1]
            ends, forces = np.array(ends_l), np.array(fl)
            normal = np.array([-m[1], m[0]])
            out.append(
                SSISegment(
                    i,
                    j,
                    k,
                    np.array([pi, pj]),
                    np.array(lhat),
                    normal,
                    ends,
                    forces,
                    np.array([a[0], a[1], a[2], -m[2]]),
                )
            )
    return out


def _psi_f(X, f):
    """Eq. 5: CoM ``(x, y) = (-tau_y, tau_x)`` of one set of three forces, on plain floats (unit weight)."""
    tx = ty = 0.0
    for x, fq in zip(X, f):
        tx += x[1] * fq[2] - x[2] * fq[1]
        ty += x[2] * fq[0] - x[0] * fq[2]
    return [-ty, tx]


def _sub(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def _dot(a, b):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cr(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _angles(r, n, s, t, mu):
    """Eq. 7 for one contact: ``cos(phi) s.r + sin(phi) t.r = mu n.r``, ``r = x_i - x_k``."""
    a, b, c = _dot(s, r), _dot(t, r), mu * _dot(n, r)
    rr = math.hypot(a, b)
    if rr <= 0 or abs(c) > rr:
        return []
    base = math.atan2(b, a)
    w = math.acos(max(-1.0, min(1.0, c / rr)))
    return [base - w, base + w]


def _u_eta(n, s, t, mu, phi):
    c, sn = math.cos(phi), math.sin(phi)
    tang = [c * s[q] + sn * t[q] for q in range(3)]
    u = [mu * tang[q] + n[q] for q in range(3)]
    eta = [-mu * tang[q] + mu * mu * n[q] for q in range(3)]
    return u, eta


def _cone_interval_f(e_vec, w, n, mu):
    """``{t >= 0 : e_vec - t w in C}`` for the cone ``C`` of ``(n, mu)``, on plain floats: an interval
    ``(lo, hi)`` (``hi`` may be inf) or None."""
    en, wn = _dot(e_vec, n), _dot(w, n)
    pe = [e_vec[q] - en * n[q] for q in range(3)]
    pw = [w[q] - wn * n[q] for q in range(3)]
    pee, pww, pew = _dot(pe, pe), _dot(pw, pw), _dot(pe, pw)

    def inside(t):
        fn = en - t * wn
        ft2 = pee - 2 * t * pew + t * t * pww
        return fn >= -1e-14 and math.sqrt(max(ft2, 0.0)) <= mu * fn + 1e-12 * (1 + abs(fn))

    alpha = mu * mu * wn * wn - pww
    beta = -2 * mu * mu * en * wn + 2 * pew
    gamma = mu * mu * en * en - pee
    roots = []
    if abs(alpha) > 1e-300:
        disc = beta * beta - 4 * alpha * gamma
        if disc >= 0:
            sq = math.sqrt(disc)
            qv = -0.5 * (beta + math.copysign(sq, beta))  # numerically stable pair of roots
            r1 = qv / alpha
            r2 = gamma / qv if qv != 0 else r1
            roots = [r1, r2]
    elif abs(beta) > 1e-300:
        roots = [-gamma / beta]
    br = sorted({0.0, *[r for r in roots if r > 0 and math.isfinite(r)]})
    far = (br[-1] + 1.0) * 2.0
    pts = br + [far]
    lo = hi = None
    for a_, b_ in zip(pts[:-1], pts[1:]):
        if inside(0.5 * (a_ + b_)):
            lo = a_ if lo is None else lo
            hi = b_
    if lo is None:
        return (0.0, 0.0) if inside(0.0) else None
    if hi == far:  # cannot happen for tame arrangements (-w is outside C); be safe
        return None
    return lo, hi


def _cross(a, b):
    """Cross product of (..., 3) arrays (numpy's ``cross`` is slow on small inputs)."""
    a = np.asarray(a)
    b = np.asarray(b)
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )
