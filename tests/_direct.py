"""An independent equilibrium oracle for the tests of loads, force limits and soft fingers.

Written from the equations (eq. 1 with an effective load, Coulomb cones, soft fingers, limits) in
world variables, with Clarabel called directly: none of poise's ForceModel, frames or turned frames.
"""

import clarabel
import numpy as np
import scipy.sparse as sp


def _tangents(n):
    a = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    s = np.cross(n, a)
    s /= np.linalg.norm(s)
    return s, np.cross(n, s)


def reserve(points, normals, mu, com3, load=(0.0, 0.0, 1.0), max_normal_force=None, torsional=None):
    """The largest ``r <= 1`` with contact forces ``f_i`` and torques ``tau_i`` about the normals such that

        sum f_i = F,   sum (x_i - c) x f_i + sum tau_i n_i = 0,
        |(f.s, f.t, tau_i / e_i)| <= mu_i f.n - r,   f.n <= fmax_i - r,

    for unit weight (``tau_i = 0`` where ``e_i = 0``). ``r > 0``: the CoM ``c`` is strictly feasible;
    ``r < 0``: it is not feasible.
    """
    p = np.asarray(points, float)
    n_ = np.asarray(normals, float)
    n_ = n_ / np.linalg.norm(n_, axis=1, keepdims=True)
    k = len(p)
    mu = np.broadcast_to(np.asarray(mu, float), (k,))
    e = np.zeros(k) if torsional is None else np.broadcast_to(np.asarray(torsional, float), (k,))
    fmax = None if max_normal_force is None else np.broadcast_to(np.asarray(max_normal_force, float), (k,))
    c = np.asarray(com3, float)
    nv = 4 * k + 1  # f_i (3 each), tau_i, r
    ir = 4 * k
    eq, rhs = [], []
    for j in range(3):  # force balance
        row = np.zeros(nv)
        row[[3 * i + j for i in range(k)]] = 1.0
        eq.append(row)
        rhs.append(load[j])
    for j in range(3):  # torque balance about the CoM
        row = np.zeros(nv)
        for i in range(k):
            arm = p[i] - c
            # (arm x f)_j = sum_l eps_jml arm_m f_l
            unit = np.eye(3)
            for ll in range(3):
                row[3 * i + ll] = np.cross(arm, unit[ll])[j]
            row[3 * k + i] = n_[i, j]
        eq.append(row)
        rhs.append(0.0)
    for i in range(k):
        if e[i] == 0:
            row = np.zeros(nv)
            row[3 * k + i] = 1.0
            eq.append(row)
            rhs.append(0.0)
    a_rows, b_rows, cones = [np.array(eq)], [np.array(rhs)], [clarabel.ZeroConeT(len(eq))]
    for i in range(k):
        s, t = _tangents(n_[i])
        dim = 4 if e[i] > 0 else 3
        g = np.zeros((dim, nv))
        g[0, 3 * i : 3 * i + 3] = -mu[i] * n_[i]
        g[0, ir] = 1.0
        g[1, 3 * i : 3 * i + 3] = -s
        g[2, 3 * i : 3 * i + 3] = -t
        if dim == 4:
            g[3, 3 * k + i] = -1.0 / e[i]
        a_rows.append(g)
        b_rows.append(np.zeros(dim))
        cones.append(clarabel.SecondOrderConeT(dim))
    lim = [] if fmax is None else [i for i in range(k) if np.isfinite(fmax[i])]
    if lim:
        g = np.zeros((len(lim), nv))
        for r, i in enumerate(lim):
            g[r, 3 * i : 3 * i + 3] = n_[i]
            g[r, ir] = 1.0
        a_rows.append(g)
        b_rows.append(fmax[lim])
        cones.append(clarabel.NonnegativeConeT(len(lim)))
    g = np.zeros((1, nv))
    g[0, ir] = 1.0
    a_rows.append(g)
    b_rows.append(np.ones(1))
    cones.append(clarabel.NonnegativeConeT(1))
    q = np.zeros(nv)
    q[ir] = -1.0
    st = clarabel.DefaultSettings()
    st.verbose = False
    sol = clarabel.DefaultSolver(sp.csc_matrix((nv, nv)), q, sp.csc_matrix(np.vstack(a_rows)), np.concatenate(b_rows),
                                 cones, st).solve()
    name = str(sol.status).split(".")[-1]
    if "Infeasible" in name:
        return -np.inf
    assert name in ("Solved", "AlmostSolved"), name
    return float(sol.x[ir])


def reserve_of(contacts, com3, load=(0.0, 0.0, 1.0)):
    """:func:`reserve` for a poise.Contacts (its force limits and torsional lengths)."""
    return reserve(contacts.points, contacts.normals, contacts.mu, com3, load, contacts.max_normal_force, contacts.torsional)


def shrink(poly, factor):
    """A polygon scaled about its vertex centroid (factor < 1: inside, > 1: outside)."""
    poly = np.asarray(poly, float)
    c = poly.mean(axis=0)
    return c + factor * (poly - c)
