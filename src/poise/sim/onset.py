"""Independent rigid-body checks of sliding onset (Newton-Euler from rest with Coulomb friction)."""

from __future__ import annotations

import numpy as np

from ..contacts import Contacts


def _skew(x: np.ndarray) -> np.ndarray:
    return np.array([[0, -x[2], x[1]], [x[2], 0, -x[0]], [-x[1], x[0], 0]])


def _ssi_modes(contacts: Contacts):
    """The rigid SSI sliding modes of a tripod: ``(k, i, j, w)`` with contact ``k`` fixed, ``i, j`` on their
    plates, the body turning about the unit axis ``w`` through ``x_k`` (both senses)."""
    P, N = contacts.points, contacts.normals
    for k in range(3):
        i, j = [m for m in range(3) if m != k]
        w = np.cross(np.cross(P[i] - P[k], N[i]), np.cross(P[j] - P[k], N[j]))
        norm = np.linalg.norm(w)
        if norm < 1e-12 * contacts.scale**2:
            continue
        for sign in (1.0, -1.0):
            yield k, i, j, sign * w / norm


def _mode_generators(contacts: Contacts, k: int, i: int, j: int, w: np.ndarray):
    """Friction locked against the slip: ``f_a = lam_a g_a``, ``g_a = n_a - mu_a v_a / |v_a|``, ``v_a = w x (x_a - x_k)``."""
    P, N, mu = contacts.points, contacts.normals, contacts.mu
    gens = []
    for a in (i, j):
        v = np.cross(w, P[a] - P[k])
        gens.append(N[a] - mu[a] * v / np.linalg.norm(v))
    return gens


def sliding_onset(
    contacts: Contacts, com_xy, *, mass: float, com: np.ndarray, inertia: np.ndarray, gravity: float = 9.81
):
    """Rigid-body sliding onsets from rest that Coulomb friction allows (an independent check of the simulator).

    For each SSI mode (contact ``k`` fixed, ``i`` and ``j`` sliding on their plates: the body turns
    about the axis ``w ~ ((x_i - x_k) x n_i) x ((x_j - x_k) x n_j)`` through ``x_k``), the
    Newton-Euler equations from rest with ``f_i = lam_i (n_i - mu_i v_i / |v_i|)`` (friction at its
    limit, against the slip ``v_i = w x (x_i - x_k)``) and ``f_k`` free are six linear equations in
    the angular acceleration ``alpha`` and ``(f_k, lam_i, lam_j)``. The onset is consistent when
    ``alpha > 0``, ``lam >= 0`` and ``f_k`` lies in its cone: the body can start sliding that way
    even where static equilibrium is also possible (Coulomb friction does not make the motion
    unique; the region of paper Prop. 2.1 is where *some* balancing forces exist).

    Parameters
    ----------
    contacts : Contacts
        Three contacts.
    com_xy : array_like, shape (2,)
        Horizontal CoM [m]; its height is taken from ``com``.
    mass : float
        [kg]
    com : array_like, shape (3,)
        The body's CoM [m] (its horizontal part is replaced by ``com_xy``).
    inertia : array_like, shape (3, 3)
        Inertia tensor about the CoM, world frame [kg m^2] (see :func:`poise.sim.body_inertia`).
    gravity : float
        [m/s^2]

    Returns
    -------
    list of dict
        One per consistent mode: ``{"fixed": k, "slide": (i, j), "axis": (3,), "alpha": [rad/s^2],
        "forces": (3, 3) [N]}``.
    """
    if contacts.k != 3:
        return []
    P, N, mu = contacts.points, contacts.normals, contacts.mu
    c = np.array([com_xy[0], com_xy[1], com[2]], dtype=float)
    inertia = np.asarray(inertia, dtype=float)
    out = []
    for k, i, j, w in _ssi_modes(contacts):
        gi, gj = _mode_generators(contacts, k, i, j, w)
        A = np.zeros((6, 6))
        A[:3, 0] = mass * np.cross(w, c - P[k])
        A[:3, 1:4] = -np.eye(3)
        A[:3, 4], A[:3, 5] = -gi, -gj
        A[3:, 0] = inertia @ w
        A[3:, 1:4] = -_skew(P[k] - c)
        A[3:, 4] = -_skew(P[i] - c) @ gi
        A[3:, 5] = -_skew(P[j] - c) @ gj
        b = np.zeros(6)
        b[2] = -mass * gravity
        try:
            x = np.linalg.solve(A, b)
        except np.linalg.LinAlgError:
            continue
        alpha, fk, li, lj = x[0], x[1:4], x[4], x[5]
        fn = fk @ N[k]
        ft = np.linalg.norm(fk - fn * N[k])
        if alpha > 0 and li >= 0 and lj >= 0 and fn >= 0 and ft <= mu[k] * fn:
            forces = np.zeros((3, 3))
            forces[k], forces[i], forces[j] = fk, li * gi, lj * gj
            out.append({"fixed": k, "slide": (i, j), "axis": w, "alpha": float(alpha), "forces": forces})
    return out


def _fibonacci_sphere(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    phi = np.pi * (3 - np.sqrt(5)) * i
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def sliding_onsets_all3(
    contacts: Contacts,
    com_xy,
    *,
    mass: float,
    com: np.ndarray,
    inertia: np.ndarray,
    gravity: float = 9.81,
    samples: int = 1500,
    tol: float = 1e-9,
):
    """Rigid-body onsets from rest in which all three contacts slide (the SSS family), by search.

    The twists ``xi = (v, w)`` (velocity of the CoM, angular velocity) that keep the three contacts
    on their plates form a 3-dimensional space ``T``; from rest the body accelerates along
    ``alpha xi``, ``xi`` a unit twist of ``T``, and each contact slips along
    ``v_i = v + w x (x_i - c)`` with friction ``mu_i f_n`` against it:
    ``f_i = lam_i (n_i - mu_i v_i / |v_i|)``. Newton-Euler (6 equations) in ``(alpha, lam)`` for a
    given ``xi`` is an overdetermined linear system; its residual is scanned over ``samples``
    directions of ``T`` and its roots refined (``scipy.optimize.least_squares``). A root with
    ``alpha > 0`` and ``lam >= 0`` is a Coulomb-consistent sliding onset.

    Returns
    -------
    list of dict
        ``{"twist": (6,), "alpha": [1/s^2], "forces": (3, 3) [N]}`` per distinct root.
    """
    if contacts.k != 3:
        return []
    from scipy.optimize import least_squares

    P, N, mu = contacts.points, contacts.normals, contacts.mu
    L = contacts.scale
    c = np.array([com_xy[0], com_xy[1], com[2]], dtype=float)
    inertia = np.asarray(inertia, dtype=float)
    r = P - c
    # contact-velocity map: v_i = v + w x r_i = v - r_i x w; twist scaled as (v, L w)
    rows = np.array([np.concatenate([N[i], np.cross(r[i], N[i]) / L]) for i in range(3)])
    _, _, vt = np.linalg.svd(rows)
    basis = vt[3:].T  # (6, 3) orthonormal basis of T
    target = np.concatenate([[0.0, 0.0, -mass * gravity], np.zeros(3)])

    def system(y):
        xi = basis @ y
        v, w = xi[:3], xi[3:] / L
        A = np.zeros((6, 4))
        A[:3, 0] = mass * v
        A[3:, 0] = inertia @ w
        ok = True
        for i in range(3):
            vi = v + np.cross(w, r[i])
            nv = np.linalg.norm(vi)
            if nv < 1e-12:
                ok = False
                nv = 1e-12
            g = N[i] - mu[i] * vi / nv
            A[:3, 1 + i] = -g
            A[3:, 1 + i] = -np.cross(r[i], g)
        return A, ok

    scale_rows = np.array([1.0, 1.0, 1.0, 1 / L, 1 / L, 1 / L])  # balance forces and torques

    def residual(z):
        y, x = z[:3], z[3:]
        A, _ = system(y / max(np.linalg.norm(y), 1e-300))
        return np.concatenate([(A @ x - target) * scale_rows / (mass * gravity), [np.dot(y, y) - 1.0]])

    dirs = _fibonacci_sphere(samples)
    cand = []
    for y in dirs:
        A, ok = system(y)
        if not ok:
            continue
        As = A * scale_rows[:, None]
        x, *_ = np.linalg.lstsq(As, target * scale_rows, rcond=None)
        res = np.linalg.norm(As @ x - target * scale_rows) / (mass * gravity)
        cand.append((res, y, x))
    cand.sort(key=lambda t: t[0])
    out = []
    for _res, y, x in cand[:12]:
        sol = least_squares(residual, np.concatenate([y, x]), xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=200)
        if np.linalg.norm(sol.fun) > tol**0.5:
            continue
        y = sol.x[:3] / np.linalg.norm(sol.x[:3])
        alpha, lam = sol.x[3], sol.x[4:]
        A, ok = system(y)
        if not ok or alpha <= 0 or (lam < -1e-9 * mass * gravity).any():
            continue
        xi = basis @ y
        if any(np.linalg.norm(xi - o["twist"]) < 1e-6 for o in out):
            continue
        forces = np.array([-A[:3, 1 + i] * lam[i] for i in range(3)])
        out.append({"twist": xi, "alpha": float(alpha), "forces": forces})
    return out


def sliding_onset_distance(contacts: Contacts, start, direction, *, sim_options: dict | None = None) -> float:
    """Distance along a ray to the first CoM where a rigid-body SSI sliding onset is consistent.

    For each SSI mode (see :func:`sliding_onset`), friction locked against the mode's slip leaves a
    line of CoM positions where the mode is in static balance (``alpha = 0``): the ray's crossing is
    found with one small conic program, and kept if just beyond it the onset is consistent
    (``alpha > 0``, with the simulated body's inertia). Returned is the nearest kept crossing, or
    ``inf``. Where it is shorter than the distance to the predicted boundary, Coulomb dynamics allow
    the body to start sliding before the weak-stability boundary is reached; the simulator then
    moves there.

    Parameters
    ----------
    contacts : Contacts
        Three contacts (``inf`` otherwise).
    start : array_like, shape (2,)
    direction : array_like, shape (2,)
    sim_options : dict, optional
        Mass model options of :func:`~poise.sim.simulate` (for the inertia).

    Returns
    -------
    float
        [m]
    """
    if contacts.k != 3:
        return float("inf")
    import clarabel
    import scipy.sparse as sp

    from .mujoco_model import body_inertia

    P, N, mu = contacts.points, contacts.normals, contacts.mu
    start = np.asarray(start, dtype=float)
    u = np.asarray(direction, dtype=float)
    scale = contacts.scale
    center = P.mean(axis=0)
    Pn = (P - center) / scale  # well-scaled coordinates for the conic program
    c0 = (start - center[:2]) / scale
    opts = dict(sim_options or {})
    best = float("inf")
    for k, i, j, w in _ssi_modes(contacts):
        gi, gj = _mode_generators(contacts, k, i, j, w)
        # variables: f_k (3), lam_i, lam_j, s; eq. 4a, 4b and the CoM map (eq. 5) along the ray
        n = 6
        F = np.zeros((3, n))
        F[:, :3] = np.eye(3)
        F[:, 3], F[:, 4] = gi, gj
        T = np.zeros((3, n))
        T[:, :3] = _skew(Pn[k])
        T[:, 3] = _skew(Pn[i]) @ gi
        T[:, 4] = _skew(Pn[j]) @ gj
        rx = -T[1].copy()
        rx[5] = -u[0]
        ry = T[0].copy()
        ry[5] = -u[1]
        rows = np.array([F[0], F[1], F[2], T[2], rx, ry])
        rhs = np.array([0.0, 0.0, 1.0, 0.0, c0[0], c0[1]])
        cone = np.zeros((3, n))
        cone[0, :3] = -mu[k] * N[k]
        cone[1, :3] = -contacts.tangent_s[k]
        cone[2, :3] = -contacts.tangent_t[k]
        nonneg = np.zeros((3, n))
        nonneg[0, 3] = nonneg[1, 4] = nonneg[2, 5] = -1.0
        A = sp.csc_matrix(np.vstack([rows, nonneg, cone]))
        b = np.concatenate([rhs, np.zeros(6)])
        q = np.zeros(n)
        q[5] = 1.0  # the balance line crosses the ray at most once
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        cones = [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(3), clarabel.SecondOrderConeT(3)]
        sol = clarabel.DefaultSolver(sp.csc_matrix((n, n)), q, A, b, cones, settings).solve()
        if str(sol.status) != "Solved":
            continue
        s = float(sol.x[5]) * scale
        if s >= best:
            continue
        beyond = start + (s + 1e-4 * scale) * u
        mass, com, inertia = body_inertia(contacts, beyond, **opts)
        if any(
            m["fixed"] == k and np.allclose(m["axis"], w)
            for m in sliding_onset(contacts, beyond, mass=mass, com=com, inertia=inertia)
        ):
            best = s
    return best
