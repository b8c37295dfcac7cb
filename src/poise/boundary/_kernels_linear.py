"""Compiled closed forms of the linear pieces (numba, the ``fast`` extra).

:func:`_linear_closed` is, in one compiled pass, what ``assemble._linear_pieces`` computes on plain
Python floats: the two-contact segments of the three support-polygon edges (Prop. 2.2,
``planar._two_contact_f`` and ``planar._planar_ends``) and the SSI segments of the three rolling
contacts (eq. 7, 8, ``ssi._ssi_segments_f`` and ``ssi._cone_interval_f``), with the same arithmetic,
the same candidates in the same order and the same tests. On a wide tripod the Python closed forms
cost about 0.15 ms, most of it the interpreter's; compiled they cost a few microseconds.

The Python functions stay the route without numba and the oracle of the tests. This module imports
nothing compiled: ``_kernels._compile`` compiles it with the other analytic kernels.
"""

from __future__ import annotations

import math

import numpy as np

#: Rows of :func:`_linear_closed`'s output: three edges, four SSI candidates per rolling contact.
MAX_PIECES = 15
#: Piece kinds in :func:`_linear_closed`'s output.
TWO_CONTACT, SSI, DOT = 0, 1, 2

_ANGLE_TOL = 1e-11  # planar._ANGLE_TOL
_JOIN_TOL = 1e-9  # assemble._JOIN_TOL


def _in_sector(vx, vy, center, half):
    """``planar._in_sector``."""
    if math.hypot(vx, vy) <= 1e-14:
        return True
    if half < 0:
        return False
    d = math.atan2(vy, vx) - center
    d = (d + math.pi) % (2 * math.pi) - math.pi  # (numba's float % is Python's)
    return abs(d) <= half + _ANGLE_TOL


def _planar_ends(x1, z1, x2, z2, c1, h1, c2, h2, out_val, out_f, out_inf):
    """``planar._planar_ends`` on one edge: the two ends' ``xi`` into ``out_val`` (2,), ``f_1``
    (``(xi, zeta)``) into ``out_f`` (2, 2), whether an end is infinite into ``out_inf`` (2,).
    Returns False where the segment is empty."""
    gx, gz = -(z1 - z2), x1 - x2
    cand = np.empty((6, 2))
    nc = 0
    if _in_sector(0.0, 1.0, c2, h2):
        cand[nc, 0], cand[nc, 1] = 0.0, 0.0
        nc += 1
    if _in_sector(0.0, 1.0, c1, h1):
        cand[nc, 0], cand[nc, 1] = 0.0, 1.0
        nc += 1
    r1 = np.empty((2, 2))
    r2 = np.empty((2, 2))
    n1 = 0 if h1 < 0 else 2
    n2 = 0 if h2 < 0 else 2
    for q in range(n1):
        s = -1.0 if q == 0 else 1.0
        r1[q, 0], r1[q, 1] = math.cos(c1 + s * h1), math.sin(c1 + s * h1)
    for q in range(n2):
        s = -1.0 if q == 0 else 1.0
        r2[q, 0], r2[q, 1] = math.cos(c2 + s * h2), math.sin(c2 + s * h2)
    for a in range(n1):
        for b in range(n2):
            det = r1[a, 0] * r2[b, 1] - r1[a, 1] * r2[b, 0]
            if abs(det) < 1e-14:
                continue
            t = (0.0 * r2[b, 1] - 1.0 * r2[b, 0]) / det
            s_ = (r1[a, 0] * 1.0 - r1[a, 1] * 0.0) / det
            if t >= -1e-14 and s_ >= -1e-14:
                t = max(t, 0.0)
                cand[nc, 0], cand[nc, 1] = t * r1[a, 0], t * r1[a, 1]
                nc += 1
    lo_inf = False
    hi_inf = False
    for q in range(n1 + n2):
        if q < n1:
            rx, ry = r1[q, 0], r1[q, 1]
            use = _in_sector(-rx, -ry, c2, h2)
        else:
            rx, ry = -r2[q - n1, 0], -r2[q - n1, 1]
            use = _in_sector(rx, ry, c1, h1)
        if use:
            slope = gx * rx + gz * ry
            if slope > 1e-14:
                hi_inf = True
            elif slope < -1e-14:
                lo_inf = True
    if nc == 0:
        return False
    ilo = 0
    ihi = 0
    vlo = x2 + gx * cand[0, 0] + gz * cand[0, 1]
    vhi = vlo
    for q in range(1, nc):
        v = x2 + gx * cand[q, 0] + gz * cand[q, 1]
        if v < vlo:
            vlo, ilo = v, q
        if v > vhi:
            vhi, ihi = v, q
    for e in range(2):
        inf = lo_inf if e == 0 else hi_inf
        idx = ilo if e == 0 else ihi
        out_inf[e] = inf
        if inf:
            out_val[e] = -math.inf if e == 0 else math.inf
        else:
            out_val[e] = vlo if e == 0 else vhi
            out_f[e, 0], out_f[e, 1] = cand[idx, 0], cand[idx, 1]
    return True


def _two_contact(X, N, mu, i, j, ends, forces):
    """``planar._two_contact_f``: the segment's ends into ``ends`` (2, 2), forces into ``forces``
    (2, 3, 3) (zero for the lifted contact, nan at an infinite end). False where it is empty."""
    hx, hy = X[j, 0] - X[i, 0], X[j, 1] - X[i, 1]
    hn = math.hypot(hx, hy)
    hx, hy = hx / hn, hy / hn
    px1, pz1 = hx * X[i, 0] + hy * X[i, 1], X[i, 2]
    px2, pz2 = hx * X[j, 0] + hy * X[j, 1], X[j, 2]
    sec = np.empty((2, 2))
    for slot in range(2):
        c = i if slot == 0 else j
        px, pz = N[c, 0] * hx + N[c, 1] * hy, N[c, 2]
        rho = math.hypot(px, pz)
        cos_gamma = 1.0 / math.sqrt(1.0 + mu[c] ** 2)
        if rho <= cos_gamma * (1 + 1e-14) or rho == 0:
            sec[slot, 0], sec[slot, 1] = 0.0, -1.0
        else:
            half = math.atan2(math.sqrt(max(rho * rho - cos_gamma * cos_gamma, 0.0)), cos_gamma)
            sec[slot, 0], sec[slot, 1] = math.atan2(pz, px), half
    val = np.empty(2)
    f1 = np.empty((2, 2))
    inf = np.empty(2, dtype=np.bool_)
    if not _planar_ends(px1, pz1, px2, pz2, sec[0, 0], sec[0, 1], sec[1, 0], sec[1, 1], val, f1, inf):
        return False
    lo_x, hi_x = px1, px2
    for e in range(2):
        a = min(max(val[e], lo_x), hi_x) - lo_x
        ends[e, 0], ends[e, 1] = X[i, 0] + a * hx, X[i, 1] + a * hy
        for k in range(3):
            for q in range(3):
                forces[e, k, q] = 0.0
        for slot in range(2):
            c = i if slot == 0 else j
            if inf[e]:
                fx, fz = math.nan, math.nan
            elif slot == 0:
                fx, fz = f1[e, 0], f1[e, 1]
            else:
                fx, fz = 0.0 - f1[e, 0], 1.0 - f1[e, 1]
            forces[e, c, 0], forces[e, c, 1], forces[e, c, 2] = fx * hx, fx * hy, fz
    return True


def _angles(r, n, s, t, mu, out):
    """``ssi._angles`` (eq. 7 for one contact) into ``out`` (2,); returns their number (0 or 2)."""
    a = s[0] * r[0] + s[1] * r[1] + s[2] * r[2]
    b = t[0] * r[0] + t[1] * r[1] + t[2] * r[2]
    c = mu * (n[0] * r[0] + n[1] * r[1] + n[2] * r[2])
    rr = math.hypot(a, b)
    if rr <= 0 or abs(c) > rr:
        return 0
    base = math.atan2(b, a)
    w = math.acos(max(-1.0, min(1.0, c / rr)))
    out[0], out[1] = base - w, base + w
    return 2


def _u_eta(n, s, t, mu, phi, u, eta):
    """``ssi._u_eta``: the generator ``u(phi)`` and ``eta(phi)`` into ``u``, ``eta`` (3,)."""
    c, sn = math.cos(phi), math.sin(phi)
    for q in range(3):
        tang = c * s[q] + sn * t[q]
        u[q] = mu * tang + n[q]
        eta[q] = -mu * tang + mu * mu * n[q]


def _inside(t, en, wn, pee, pww, pew, mu):
    fn = en - t * wn
    ft2 = pee - 2 * t * pew + t * t * pww
    return fn >= -1e-14 and math.sqrt(max(ft2, 0.0)) <= mu * fn + 1e-12 * (1 + abs(fn))


def _cone_interval(w, n, mu, out):
    """``ssi._cone_interval_f`` for ``e_vec = e_z``: ``{t >= 0 : e_z - t w in C}`` into ``out`` (2,);
    False where it is empty (or unbounded)."""
    en = n[2]
    wn = w[0] * n[0] + w[1] * n[1] + w[2] * n[2]
    pe0, pe1, pe2 = -en * n[0], -en * n[1], 1.0 - en * n[2]
    pw0, pw1, pw2 = w[0] - wn * n[0], w[1] - wn * n[1], w[2] - wn * n[2]
    pee = pe0 * pe0 + pe1 * pe1 + pe2 * pe2
    pww = pw0 * pw0 + pw1 * pw1 + pw2 * pw2
    pew = pe0 * pw0 + pe1 * pw1 + pe2 * pw2
    alpha = mu * mu * wn * wn - pww
    beta = -2 * mu * mu * en * wn + 2 * pew
    gamma = mu * mu * en * en - pee
    roots = np.empty(2)
    nr = 0
    if abs(alpha) > 1e-300:
        disc = beta * beta - 4 * alpha * gamma
        if disc >= 0:
            sq = math.sqrt(disc)
            qv = -0.5 * (beta + math.copysign(sq, beta))
            r1 = qv / alpha
            r2 = gamma / qv if qv != 0 else r1
            roots[0], roots[1] = r1, r2
            nr = 2
    elif abs(beta) > 1e-300:
        roots[0] = -gamma / beta
        nr = 1
    # the sorted distinct break points {0} and the positive finite roots, then a far point
    br = np.empty(4)
    br[0] = 0.0
    nb = 1
    for q in range(nr):
        r = roots[q]
        if r > 0 and math.isfinite(r):
            dup = False
            for p in range(nb):
                if br[p] == r:
                    dup = True
            if not dup:
                br[nb] = r
                nb += 1
    for p in range(1, nb):  # (insertion sort of at most three values)
        v = br[p]
        q = p - 1
        while q >= 0 and br[q] > v:
            br[q + 1] = br[q]
            q -= 1
        br[q + 1] = v
    far = (br[nb - 1] + 1.0) * 2.0
    br[nb] = far
    found = False
    lo = 0.0
    hi = 0.0
    for p in range(nb):
        a_, b_ = br[p], br[p + 1]
        if _inside(0.5 * (a_ + b_), en, wn, pee, pww, pew, mu):
            if not found:
                lo = a_
                found = True
            hi = b_
    if not found:
        if _inside(0.0, en, wn, pee, pww, pew, mu):
            out[0], out[1] = 0.0, 0.0
            return True
        return False
    if hi == far:
        return False
    out[0], out[1] = lo, hi
    return True


def _ssi(X, N, S, T, MU, k, row, kind, ijk, theta, pts, frc, dual, phi):
    """``ssi._ssi_segments_f`` for the rolling contact ``k``: each segment into row ``row`` on of the
    outputs of :func:`_linear_closed`; returns the next free row."""
    i = 1 if k == 0 else 0
    j = 1 if k == 2 else 2
    ri = np.empty(3)
    rj = np.empty(3)
    for q in range(3):
        ri[q] = X[i, q] - X[k, q]
        rj[q] = X[j, q] - X[k, q]
    roots_i = np.empty(2)
    roots_j = np.empty(2)
    ni = _angles(ri, N[i], S[i], T[i], MU[i], roots_i)
    nj = _angles(rj, N[j], S[j], T[j], MU[j], roots_j)
    ui = np.empty(3)
    ei = np.empty(3)
    uj = np.empty(3)
    ej = np.empty(3)
    w = np.empty(3)
    iv = np.empty(2)
    rni0 = ri[1] * N[i, 2] - ri[2] * N[i, 1]
    rni1 = ri[2] * N[i, 0] - ri[0] * N[i, 2]
    rni2 = ri[0] * N[i, 1] - ri[1] * N[i, 0]
    rnj0 = rj[1] * N[j, 2] - rj[2] * N[j, 1]
    rnj1 = rj[2] * N[j, 0] - rj[0] * N[j, 2]
    rnj2 = rj[0] * N[j, 1] - rj[1] * N[j, 0]
    for a in range(ni):
        pi = roots_i[a]
        _u_eta(N[i], S[i], T[i], MU[i], pi, ui, ei)
        for b in range(nj):
            pj = roots_j[b]
            _u_eta(N[j], S[j], T[j], MU[j], pj, uj, ej)
            l0 = ei[1] * ej[2] - ei[2] * ej[1]
            l1 = ei[2] * ej[0] - ei[0] * ej[2]
            l2 = ei[0] * ej[1] - ei[1] * ej[0]
            ln = (l0 * l0 + l1 * l1 + l2 * l2) ** 0.5
            eie = ei[0] * ei[0] + ei[1] * ei[1] + ei[2] * ei[2]
            eje = ej[0] * ej[0] + ej[1] * ej[1] + ej[2] * ej[2]
            if ln < 1e-14 * (eie * eje) ** 0.5:
                continue
            h0, h1, h2 = l0 / ln, l1 / ln, l2 / ln
            si = h0 * rni0 + h1 * rni1 + h2 * rni2
            sj = h0 * rnj0 + h1 * rnj1 + h2 * rnj2
            if si == 0 or (si > 0) != (sj > 0):
                continue
            c0 = ri[1] * h2 - ri[2] * h1
            c1 = ri[2] * h0 - ri[0] * h2
            c2 = ri[0] * h1 - ri[1] * h0
            sigma = 1.0 if c0 * ei[0] + c1 * ei[1] + c2 * ei[2] > 0 else -1.0
            mxy = math.hypot(h0, h1)
            if mxy < 1e-12:
                continue
            m0, m1, m2 = sigma * h0 / mxy, sigma * h1 / mxy, sigma * h2 / mxy
            xk0, xk1, xk2 = X[k, 0], X[k, 1], X[k, 2]
            a0 = m1 * xk2 - m2 * xk1
            a1 = m2 * xk0 - m0 * xk2
            a2 = m0 * xk1 - m1 * xk0
            ai = ri[0] * ui[1] - ri[1] * ui[0]
            aj = rj[0] * uj[1] - rj[1] * uj[0]
            g0, g1 = aj, -ai
            if g0 < 0 or g1 < 0:
                g0, g1 = -g0, -g1
            if g0 < 0 or g1 < 0 or max(abs(g0), abs(g1)) == 0:
                continue
            sc = max(abs(g0), abs(g1))
            g0, g1 = g0 / sc, g1 / sc
            for q in range(3):
                w[q] = g0 * ui[q] + g1 * uj[q]
            if not _cone_interval(w, N[k], MU[k], iv) or iv[1] - iv[0] <= 0:
                continue
            for e in range(2):
                tt = iv[e]
                for q in range(3):
                    frc[row, e, i, q] = tt * g0 * ui[q]
                    frc[row, e, j, q] = tt * g1 * uj[q]
                    frc[row, e, k, q] = (1.0 if q == 2 else 0.0) - tt * w[q]
                tx = 0.0
                ty = 0.0
                for c in range(3):  # eq. 5 (ssi._psi_f)
                    tx += X[c, 1] * frc[row, e, c, 2] - X[c, 2] * frc[row, e, c, 1]
                    ty += X[c, 2] * frc[row, e, c, 0] - X[c, 0] * frc[row, e, c, 2]
                pts[row, e, 0], pts[row, e, 1] = -ty, tx
            if (pts[row, 1, 0] - pts[row, 0, 0]) * -m0 + (pts[row, 1, 1] - pts[row, 0, 1]) * -m1 < 0:
                for q in range(2):
                    pts[row, 0, q], pts[row, 1, q] = pts[row, 1, q], pts[row, 0, q]
                for c in range(3):
                    for q in range(3):
                        frc[row, 0, c, q], frc[row, 1, c, q] = frc[row, 1, c, q], frc[row, 0, c, q]
            kind[row] = SSI
            ijk[row, 0], ijk[row, 1], ijk[row, 2] = i, j, k
            theta[row] = math.atan2(m0, -m1)  # the angle of the normal (-m_y, m_x)
            dual[row, 0], dual[row, 1], dual[row, 2], dual[row, 3] = a0, a1, a2, -m2
            phi[row, 0] = phi[row, 1] = phi[row, 2] = 0.0
            phi[row, i], phi[row, j] = pi, pj
            row += 1
    return row


def _linear_closed(X, N, S, T, MU, order, kind, ijk, theta, pts, frc, dual, phi):
    """The linear pieces of ``assemble._linear_pieces`` before its sort, in its order: the
    two-contact segments of the edges ``order[a] -> order[a + 1]`` (kind :data:`DOT` where one has
    zero length), then the SSI segments of ``k = 0, 1, 2``. Writes up to :data:`MAX_PIECES` rows of
    ``kind`` (n,), ``ijk`` (n, 3), ``theta`` (n,: the outward normal's angle), ``pts`` (n, 2, 2),
    ``frc`` (n, 2, 3, 3), ``dual`` (n, 4) and ``phi`` (n, 3, SSI only); returns their number."""
    row = 0
    for a in range(3):
        i, j = order[a], order[(a + 1) % 3]
        k = 3 - i - j
        if not _two_contact(X, N, MU, i, j, pts[row], frc[row]):
            continue
        ijk[row, 0], ijk[row, 1], ijk[row, 2] = i, j, k
        if math.hypot(pts[row, 1, 0] - pts[row, 0, 0], pts[row, 1, 1] - pts[row, 0, 1]) <= _JOIN_TOL:
            kind[row] = DOT
            row += 1
            continue
        # the dual of the pure torque about the edge, m = x_i - x_j (scaled to |m_xy| = 1)
        m0, m1, m2 = X[i, 0] - X[j, 0], X[i, 1] - X[j, 1], X[i, 2] - X[j, 2]
        mxy = math.hypot(m0, m1)
        m0, m1, m2 = m0 / mxy, m1 / mxy, m2 / mxy
        xi0, xi1, xi2 = X[i, 0], X[i, 1], X[i, 2]
        dual[row, 0] = -(xi1 * m2 - xi2 * m1)
        dual[row, 1] = -(xi2 * m0 - xi0 * m2)
        dual[row, 2] = -(xi0 * m1 - xi1 * m0)
        dual[row, 3] = -m2
        theta[row] = math.atan2(m0, -m1)
        kind[row] = TWO_CONTACT
        row += 1
    for k in range(3):
        row = _ssi(X, N, S, T, MU, k, row, kind, ijk, theta, pts, frc, dual, phi)
    return row


def _eta(N, S, T, MU, q, phi, out):
    """``eta_q(phi) = -mu cos(phi) s - mu sin(phi) t + mu^2 n`` into ``out`` (3,) (``assemble._f_eta``)."""
    c, sn = math.cos(phi), math.sin(phi)
    mu = MU[q]
    for a in range(3):
        out[a] = -mu * (c * S[q, a] + sn * T[q, a]) + mu * mu * N[q, a]


def _sign(v):
    return (v > 0) - (v < 0)


def _on_cone_boundary(f, n, mu):
    """``assemble._on_cone_boundary``."""
    fn = f[0] * n[0] + f[1] * n[1] + f[2] * n[2]
    ft = math.sqrt((f[0] - fn * n[0]) ** 2 + (f[1] - fn * n[1]) ** 2 + (f[2] - fn * n[2]) ** 2)
    return fn > 0 and abs(ft - mu * fn) <= 1e-6 * max(fn, 1e-300) * (1 + mu)


def _sigma(nu, X, q, z, e):
    """``sign(nu . ((x_q - z) x e))``."""
    r0, r1, r2 = X[q, 0] - z[0], X[q, 1] - z[1], X[q, 2] - z[2]
    c0 = r1 * e[2] - r2 * e[1]
    c1 = r2 * e[0] - r0 * e[2]
    c2 = r0 * e[1] - r1 * e[0]
    return _sign(nu[0] * c0 + nu[1] * c1 + nu[2] * c2)


#: ``sss._DUAL_RES``: the closed-form dual's acceptance residual.
_DUAL_RES = 1e-10


def _dual_closed(X, N, S, T, MU, phi, y, kap):
    """``sss._dual_from_phi_closed`` (the same steps): ``y`` (4,) and ``kappa`` (3,) filled, the
    normal angle returned; nan where the closed form declines (the caller then takes the SVD)."""
    E = np.empty((3, 3))
    for q in range(3):
        _eta(N, S, T, MU, q, phi[q], E[q])
    d1 = np.empty(3)
    d2 = np.empty(3)
    d12 = np.empty(3)
    for a in range(3):
        d1[a] = X[1, a] - X[0, a]
        d2[a] = X[2, a] - X[0, a]
        d12[a] = X[2, a] - X[1, a]
    R = np.zeros((3, 3))
    R[0, 0] = -(d1[0] * E[0, 0] + d1[1] * E[0, 1] + d1[2] * E[0, 2])
    R[0, 1] = d1[0] * E[1, 0] + d1[1] * E[1, 1] + d1[2] * E[1, 2]
    R[1, 0] = -(d2[0] * E[0, 0] + d2[1] * E[0, 1] + d2[2] * E[0, 2])
    R[1, 2] = d2[0] * E[2, 0] + d2[1] * E[2, 1] + d2[2] * E[2, 2]
    R[2, 1] = -(d12[0] * E[1, 0] + d12[1] * E[1, 1] + d12[2] * E[1, 2])
    R[2, 2] = d12[0] * E[2, 0] + d12[1] * E[2, 1] + d12[2] * E[2, 2]
    bn = 0.0
    k0 = k1 = k2 = 0.0
    for p in range(3):
        ra = 0 if p < 2 else 1
        rb = 1 if p == 0 else 2
        c0 = R[ra, 1] * R[rb, 2] - R[ra, 2] * R[rb, 1]
        c1 = R[ra, 2] * R[rb, 0] - R[ra, 0] * R[rb, 2]
        c2 = R[ra, 0] * R[rb, 1] - R[ra, 1] * R[rb, 0]
        kn = c0 * c0 + c1 * c1 + c2 * c2
        if kn > bn:
            bn, k0, k1, k2 = kn, c0, c1, c2
    if not (bn > 0 and math.isfinite(bn)):
        return math.nan
    kk = np.empty(3)
    kk[0], kk[1], kk[2] = k0, k1, k2
    C = np.empty((3, 3))
    for q in range(3):
        for a in range(3):
            C[q, a] = kk[q] * E[q, a]
    v1 = np.empty(3)
    v2 = np.empty(3)
    for a in range(3):
        v1[a] = C[1, a] - C[0, a]
        v2[a] = C[2, a] - C[0, a]
    dd1 = d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2]
    mp0 = (v1[1] * d1[2] - v1[2] * d1[1]) / dd1
    mp1 = (v1[2] * d1[0] - v1[0] * d1[2]) / dd1
    mp2 = (v1[0] * d1[1] - v1[1] * d1[0]) / dd1
    n0 = d2[1] * d1[2] - d2[2] * d1[1]
    n1 = d2[2] * d1[0] - d2[0] * d1[2]
    n2 = d2[0] * d1[1] - d2[1] * d1[0]
    nn = n0 * n0 + n1 * n1 + n2 * n2
    if not nn > 0:
        return math.nan
    r0 = d2[1] * mp2 - d2[2] * mp1
    r1 = d2[2] * mp0 - d2[0] * mp2
    r2 = d2[0] * mp1 - d2[1] * mp0
    t = ((v2[0] - r0) * n0 + (v2[1] - r1) * n1 + (v2[2] - r2) * n2) / nn
    m = np.empty(3)
    m[0], m[1], m[2] = mp0 + t * d1[0], mp1 + t * d1[1], mp2 + t * d1[2]
    mxy = math.hypot(m[0], m[1])
    if not (mxy > 0 and math.isfinite(mxy)):
        return math.nan
    sc = (1.0 if kk[0] + kk[1] + kk[2] >= 0 else -1.0) / mxy
    for a in range(3):
        m[a] *= sc
        kap[a] = kk[a] * sc
        for q in range(3):
            C[q, a] *= sc
    a0 = C[0, 0] - (X[0, 1] * m[2] - X[0, 2] * m[1])
    a1 = C[0, 1] - (X[0, 2] * m[0] - X[0, 0] * m[2])
    a2 = C[0, 2] - (X[0, 0] * m[1] - X[0, 1] * m[0])
    scale = max(abs(a0), abs(a1), abs(a2), abs(m[0]), abs(m[1]), abs(m[2]))
    for q in range(3):
        for a in range(3):
            scale = max(scale, abs(C[q, a]))
    res = 0.0
    for q in range(3):
        x0, x1, x2 = X[q, 0], X[q, 1], X[q, 2]
        res = max(res, abs(a0 + (x1 * m[2] - x2 * m[1]) - C[q, 0]))
        res = max(res, abs(a1 + (x2 * m[0] - x0 * m[2]) - C[q, 1]))
        res = max(res, abs(a2 + (x0 * m[1] - x1 * m[0]) - C[q, 2]))
    if not res <= _DUAL_RES * scale:
        return math.nan
    y[0], y[1], y[2], y[3] = a0, a1, a2, -m[2]
    return math.atan2(m[0], -m[1])


def _corner(X, N, S, T, MU, nu, f, i, j, k, phi, y, kap):
    """``assemble._corner_state`` at the forces ``f`` (3, 3) of a two-contact segment's end: the SSS
    end state's ``phi`` (3,), ``y`` (4,) and ``kappa`` (3,) filled. Returns ``(status, theta)``:
    status 1 a junction, 0 none, 2 the closed-form dual declined (the caller redoes it in Python)."""
    if not (_on_cone_boundary(f[i], N[i], MU[i]) and _on_cone_boundary(f[j], N[j], MU[j])):
        return 0, 0.0
    phi[0] = phi[1] = phi[2] = 0.0
    for q in (i, j):
        phi[q] = math.atan2(f[q, 0] * T[q, 0] + f[q, 1] * T[q, 1] + f[q, 2] * T[q, 2],
                            f[q, 0] * S[q, 0] + f[q, 1] * S[q, 1] + f[q, 2] * S[q, 2])
    ei = np.empty(3)
    ej = np.empty(3)
    _eta(N, S, T, MU, i, phi[i], ei)
    _eta(N, S, T, MU, j, phi[j], ej)
    # z: Delta_i ∩ Delta_j ∩ Delta by Cramer's rule
    b0 = ei[0] * X[i, 0] + ei[1] * X[i, 1] + ei[2] * X[i, 2]
    b1 = ej[0] * X[j, 0] + ej[1] * X[j, 1] + ej[2] * X[j, 2]
    b2 = nu[0] * X[0, 0] + nu[1] * X[0, 1] + nu[2] * X[0, 2]
    c12 = np.empty(3)
    c20 = np.empty(3)
    c01 = np.empty(3)
    c12[0], c12[1], c12[2] = ej[1] * nu[2] - ej[2] * nu[1], ej[2] * nu[0] - ej[0] * nu[2], ej[0] * nu[1] - ej[1] * nu[0]
    c20[0], c20[1], c20[2] = nu[1] * ei[2] - nu[2] * ei[1], nu[2] * ei[0] - nu[0] * ei[2], nu[0] * ei[1] - nu[1] * ei[0]
    c01[0], c01[1], c01[2] = ei[1] * ej[2] - ei[2] * ej[1], ei[2] * ej[0] - ei[0] * ej[2], ei[0] * ej[1] - ei[1] * ej[0]
    det = ei[0] * c12[0] + ei[1] * c12[1] + ei[2] * c12[2]
    if det == 0 or not math.isfinite(det):
        return 0, 0.0
    z = np.empty(3)
    for a in range(3):
        z[a] = (b0 * c12[a] + b1 * c20[a] + b2 * c01[a]) / det
    s0 = _sigma(nu, X, i, z, ei)
    s1 = _sigma(nu, X, j, z, ej)
    if s0 == 0 or s0 != s1:
        return 0, 0.0
    # the two tangent planes of C_k through z
    r0, r1, r2 = z[0] - X[k, 0], z[1] - X[k, 1], z[2] - X[k, 2]
    a = r0 * S[k, 0] + r1 * S[k, 1] + r2 * S[k, 2]
    b = r0 * T[k, 0] + r1 * T[k, 1] + r2 * T[k, 2]
    c_ = MU[k] * (r0 * N[k, 0] + r1 * N[k, 1] + r2 * N[k, 2])
    rr = math.hypot(a, b)
    if rr == 0 or not abs(c_ / rr) <= 1.0:
        return 0, 0.0
    base = math.atan2(b, a)
    w = math.acos(c_ / rr)
    ek = np.empty(3)
    found = False
    best = 0.0
    for e in range(2):
        root = base - w if e == 0 else base + w
        _eta(N, S, T, MU, k, root, ek)
        if _sigma(nu, X, k, z, ek) == s0:  # (x_k - z) x e_k
            best = root
            found = True
    if not found:
        return 0, 0.0
    phi[k] = best
    theta = _dual_closed(X, N, S, T, MU, phi, y, kap)
    if theta != theta:
        return 2, 0.0
    kmax = max(abs(kap[0]), abs(kap[1]), abs(kap[2]))
    for q in range(3):
        if kap[q] < -1e-9 * kmax:
            return 0, 0.0
    return 1, theta


def _ssi_end_derivative(X, N, S, T, MU, theta, i, j, k, phi, out):
    """``_sss_trace.ssi_end_derivative``: ``dy/dtheta`` (4,) into ``out``; False where the 5 x 5
    system is singular or its solution not finite."""
    d1, d2 = math.cos(theta), math.sin(theta)
    M = np.zeros((5, 6))  # (the right-hand side in the last column)
    for row in range(2):
        q = i if row == 0 else j
        c, s_ = math.cos(phi[q]), math.sin(phi[q])
        u0 = N[q, 0] + MU[q] * (c * S[q, 0] + s_ * T[q, 0])
        u1 = N[q, 1] + MU[q] * (c * S[q, 1] + s_ * T[q, 1])
        u2 = N[q, 2] + MU[q] * (c * S[q, 2] + s_ * T[q, 2])
        M[row, 0], M[row, 1], M[row, 2] = u0, u1, u2
        M[row, 3] = u1 * X[q, 0] - u0 * X[q, 1]
        w0, w1, w2 = -X[q, 2] * d2, X[q, 2] * d1, X[q, 0] * d2 - X[q, 1] * d1
        M[row, 5] = -(u0 * w0 + u1 * w1 + u2 * w2)
    ek = np.empty(3)
    c, s_ = math.cos(phi[k]), math.sin(phi[k])
    mk = MU[k]
    for a in range(3):
        ek[a] = mk * mk * N[k, a] - mk * (c * S[k, a] + s_ * T[k, a])
    M[2, 0] = M[3, 1] = M[4, 2] = 1.0
    M[2, 3], M[3, 3], M[4, 3] = -X[k, 1], X[k, 0], 0.0
    for a in range(3):
        M[2 + a, 4] = -ek[a]
    M[2, 5] = X[k, 2] * d2
    M[3, 5] = -X[k, 2] * d1
    M[4, 5] = -(X[k, 0] * d2 - X[k, 1] * d1)
    # Gaussian elimination with partial pivoting
    for col in range(5):
        piv = col
        big = abs(M[col, col])
        for r in range(col + 1, 5):
            if abs(M[r, col]) > big:
                big, piv = abs(M[r, col]), r
        if not (big > 0.0) or not math.isfinite(big):
            return False
        if piv != col:
            for c6 in range(6):
                M[col, c6], M[piv, c6] = M[piv, c6], M[col, c6]
        inv = 1.0 / M[col, col]
        for r in range(col + 1, 5):
            fct = M[r, col] * inv
            if fct != 0.0:
                for c6 in range(col, 6):
                    M[r, c6] -= fct * M[col, c6]
    sol = np.empty(5)
    for r in range(4, -1, -1):
        acc = M[r, 5]
        for c6 in range(r + 1, 5):
            acc -= M[r, c6] * sol[c6]
        sol[r] = acc / M[r, r]
    for r in range(5):
        if not math.isfinite(sol[r]):
            return False
    for r in range(4):
        out[r] = sol[r]
    return True


def _linear_front(X, N, S, T, mu, nu, order, kind, ijk, theta, pts, frc, dual, phi, corner):
    """:func:`_linear_closed` (the same arguments and rows, returns their number), then
    :func:`_corner` at both ends ``e`` of every two-contact row ``r`` (the SSS end states that may
    start there, ``assemble._corner_state``), in the same call, into ``corner[r, e]`` (12,): its
    status (1 a junction, 0 none, 2 the closed-form dual declined), the normal angle [rad], then
    ``phi`` (3,), ``y`` (4,) and ``kappa`` (3,). ``nu`` (3,) is the base plane's unit normal."""
    n = _linear_closed(X, N, S, T, mu, order, kind, ijk, theta, pts, frc, dual, phi)
    for r in range(n):
        if kind[r] != TWO_CONTACT:
            continue
        for e in range(2):
            out = corner[r, e]
            st, th = _corner(X, N, S, T, mu, nu, frc[r, e], ijk[r, 0], ijk[r, 1], ijk[r, 2], out[2:5], out[5:9],
                             out[9:12])
            out[0] = st
            out[1] = th
    return n

def _tame_margins3(P, N, MU, out):
    """``assemble._tame_margins3`` (the same arithmetic): Definition 2's margins
    ``90 deg - angle(n_i, nu) - atan(mu_i)`` [rad] of the contacts ``P`` (3, 3) with normals ``N``
    (3, 3) and friction ``MU`` (3,) into ``out`` (3,); returns False (``out`` unset) for collinear
    contacts, where the base plane's normal ``nu`` is undefined."""
    e10, e11, e12 = P[1, 0] - P[0, 0], P[1, 1] - P[0, 1], P[1, 2] - P[0, 2]
    e20, e21, e22 = P[2, 0] - P[0, 0], P[2, 1] - P[0, 1], P[2, 2] - P[0, 2]
    n0 = e11 * e22 - e12 * e21
    n1 = e12 * e20 - e10 * e22
    n2 = e10 * e21 - e11 * e20
    nn = math.sqrt(n0 * n0 + n1 * n1 + n2 * n2)
    d = math.sqrt(max(e10 * e10 + e11 * e11 + e12 * e12, e20 * e20 + e21 * e21 + e22 * e22))
    if nn <= 1e-9 * d * d:
        return False
    sc = 1.0 / nn if n2 >= 0 else -1.0 / nn
    n0, n1, n2 = n0 * sc, n1 * sc, n2 * sc
    for q in range(3):
        c = N[q, 0] * n0 + N[q, 1] * n1 + N[q, 2] * n2
        out[q] = math.pi / 2 - math.acos(min(max(c, -1.0), 1.0)) - math.atan(MU[q])
    return True

PY_HELPERS = {
    "_in_sector": _in_sector,
    "_planar_ends": _planar_ends,
    "_two_contact": _two_contact,
    "_angles": _angles,
    "_u_eta": _u_eta,
    "_inside": _inside,
    "_cone_interval": _cone_interval,
    "_ssi": _ssi,
    "_eta": _eta,
    "_sign": _sign,
    "_on_cone_boundary": _on_cone_boundary,
    "_sigma": _sigma,
    "_dual_closed": _dual_closed,
    "_linear_closed": _linear_closed,
    "_corner": _corner,
}

# (split out, re-exported: the empty region's certificate and the 4 x 4 solve)
from ._kernels_empty import _empty_proof, _slack, _solve4  # noqa: E402, F401
