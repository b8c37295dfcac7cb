"""The kinematically consistent onset twist at a boundary point (issue 15, item 5).

At a point of the region's boundary the witness forces name an active set (lift: zero force;
roll: inside the cone; slide: on the cone's boundary, Sec. 4.3). The forces alone do not say how
the body starts to move: a zero-force contact may separate or stay on its plate and be dragged
along, and a sliding contact must slide *against* its friction force. :func:`onset_twist` finds the
rigid twist ``(v, omega)`` of the body that is consistent with the active set:

* a rolling contact does not move: ``u_i = 0`` (3 equations);
* a sliding contact stays on its plate, ``n_i . u_i = 0``, and slides against the tangential part
  ``t_i`` of its friction force: ``u_i = -lam_i t_i / |t_i|`` with ``lam_i >= 0`` (one more
  equation, ``(n_i x t_i) . u_i = 0``, and one inequality);
* a zero-force contact does not enter its plate: ``n_i . u_i >= 0``;
* the sense is the one in which the CoM crosses the boundary: with ``d`` the outward normal of the
  supporting line, ``omega . (e x d) >= 0`` (see below),

where ``u_i = v + omega x (x_i - x_ref)`` is the velocity of the body point at contact ``i`` and
``v`` that of the body point at the reference ``x_ref`` (the contacts' centroid).

Why not the dual certificate. The dual of the support problem ``max d . c`` at that point is also a
twist: its stationarity in ``c`` fixes ``omega_xy = (e x d)_xy / W`` (so the sense above is the
dual's), and complementary slackness gives ``u_i = 0`` at rolling contacts, ``n_i . u_i >= 0`` with
``u_i`` in the dual cone at zero-force ones, and at a sliding contact ``u_i`` along the normal of the
cone's tangent plane at the force, ``eta_i = mu_i n_i - t_i / |t_i|`` (MATH.md, eq. 6 with the sign
fixed): against the friction force, but *leaving* the plate at the rate ``mu_i |u_t|`` (the
associated flow rule; Coulomb friction is non-associated). So the dual twist is the exact onset of
a tip-over (only rolling and zero-force contacts: both constructions give the rotation about the
edge through the two rolling contacts) but not of sliding, where it is the twist above that keeps
the sliding contacts on their plates.

Energy. For a twist that satisfies the equations above, the virtual power of the balanced forces
(eq. 4a, 4b) gives ``W e . v_com = sum_i f_i . u_i = -sum_i lam_i |t_i|``: the CoM does not rise, it
sinks at the rate the friction dissipates. Moving the CoM by ``eps d`` outward adds
``eps W omega . (e x d)`` to the power of gravity, which is why the sense is fixed by that sign.

Existence and uniqueness. Rolling and on-plate conditions are linear; their null space has
dimension ``m``. Generically the direction equations over-determine it: for a tripod's SSS point
they are 6 homogeneous equations in 6 unknowns, for an SSI point 7, so an exact twist exists only
on special stances (e.g. horizontal plates level with the rolling contact, or isolated points of
an SSS curve). The result then has ``status="inconsistent"`` and no ``twist``; ``nearest`` is the
twist that meets the rolling, on-plate and non-penetration conditions exactly and the direction
conditions in least squares, with the angles it misses them by (``misalignment``). Statuses:

``"unique"``
    One twist (up to a positive factor) meets every condition: ``twist``, ``velocities``, ``motion``.
``"ambiguous"``
    Several independent twists do (e.g. a contact set that lets the body move in two ways); no
    ``twist`` is returned.
``"inconsistent"``
    Twists keep the contacts on their plates but none slides every sliding contact against its
    friction force: ``nearest`` and ``misalignment`` only.
``"none"``
    No nonzero twist meets the conditions: the rolling and on-plate conditions lock the body, or
    every twist they allow presses a zero-force contact into its plate (or slides a contact along
    its friction force). ``nearest`` is then the allowed twist that breaks the inequalities least
    and ``violation`` the rate at which it does (a soft contact model can follow it).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .contacts import Contacts
from .errors import InputError

__all__ = ["OnsetTwist", "onset_twist", "RANK_TOL", "MOTION_TOL"]

#: Relative singular-value threshold for the null spaces: the witness forces of analytic and
#: Newton-verified pieces are exact to about 1e-12, so 1e-7 separates "exactly consistent" from the
#: generic case (misses of 1e-4 and more on the scenes measured) with a wide margin.
RANK_TOL = 1e-7
#: A contact whose speed is below this fraction of the largest contact speed stays; one whose normal
#: speed is above it lifts; the others slide.
MOTION_TOL = 1e-3

_E = np.array([0.0, 0.0, 1.0])


@dataclass(frozen=True, eq=False)
class OnsetTwist:
    """The onset twist at one boundary point (see the module docstring for the conditions).

    Attributes
    ----------
    status : str
        ``"unique"``, ``"ambiguous"``, ``"inconsistent"`` or ``"none"``.
    twist : ndarray, shape (6,), or None
        ``(v, omega)`` in the world frame: ``v`` the velocity of the body point at ``reference``
        [m/s], ``omega`` the angular velocity [rad/s], scaled so that ``|(v, L omega)| = 1`` with
        ``L = contacts.scale`` [m]. Only when ``status == "unique"``.
    reference : ndarray, shape (3,)
        The reference point (the contacts' centroid) [m].
    velocities : ndarray, shape (k, 3), or None
        Velocity of the body point at each contact for ``twist`` [m/s].
    motion : dict or None
        ``{"lift": [...], "slide": [...], "stay": [...]}`` (0-based) read from ``velocities``: stay
        below :data:`MOTION_TOL` of the largest contact speed, lift with a normal speed above it,
        slide otherwise (a zero-force contact the twist drags along its plate slides).
    active : dict
        The active set used, ``{"lift", "roll", "slide"}``.
    nearest : ndarray, shape (6,), or None
        The twist that meets the rolling, on-plate and non-penetration conditions exactly and the
        sliding directions in least squares (equal to ``twist`` when unique); with status
        ``"none"``, the kinematic twist that breaks the inequalities least (see ``violation``);
        None when no nonzero twist keeps the rolling contacts fixed and the sliding ones on their
        plates.
    nearest_motion : dict or None
        ``motion`` of ``nearest``.
    misalignment : dict
        Sliding contact -> angle [rad] between the slip of ``nearest`` and ``-t_i`` (0 when exact;
        ``pi`` when the contact does not move).
    residual : float
        The direction misfit of ``nearest``: the norm of ``((n_i x t_i) . u_i)_i`` over the sliding
        contacts for the unit scaled twist (positions in units of ``L``) [-]; 0 for an exact twist,
        NaN when there is no nearest twist.
    violation : float
        With ``status == "none"``: ``nearest`` is the kinematic twist that breaks the inequalities
        least, and this is the largest rate at which it does (a zero-force contact's speed into its
        plate, or a sliding contact's speed along its friction force, per unit twist). 0 otherwise.
    """

    status: str
    twist: np.ndarray | None
    reference: np.ndarray
    velocities: np.ndarray | None
    motion: dict | None
    active: dict
    nearest: np.ndarray | None = None
    nearest_motion: dict | None = None
    misalignment: dict = field(default_factory=dict)
    residual: float = 0.0
    violation: float = 0.0

    def velocity_at(self, point, *, nearest: bool = False) -> np.ndarray:
        """Velocity [m/s] of the body point at ``point`` (shape (..., 3)) for ``twist`` (or ``nearest``)."""
        xi = self.nearest if nearest else self.twist
        if xi is None:
            raise InputError(f"no twist to evaluate: the onset twist's status is {self.status!r}")
        p = np.asarray(point, dtype=float)
        return xi[:3] + np.cross(xi[3:], p - self.reference)

    def to_dict(self) -> dict:
        def arr(a):
            return None if a is None else [float(v) for v in np.ravel(a)]

        return {
            "status": self.status,
            "twist": arr(self.twist),
            "reference": arr(self.reference),
            "motion": self.motion,
            "nearest": arr(self.nearest),
            "nearest_motion": self.nearest_motion,
            "misalignment_deg": {str(i): float(np.degrees(a)) for i, a in self.misalignment.items()},
            "residual": float(self.residual),
            "violation": float(self.violation),
        }


def _null_space(a: np.ndarray, n: int, tol: float) -> np.ndarray:
    """Orthonormal basis (n, m) of the null space of ``a`` (rows normalized to unit length first)."""
    if a.shape[0] == 0:
        return np.eye(n)
    _, s, vt = np.linalg.svd(a)
    rank = int((s > tol * max(s[0], 1.0)).sum())
    return vt[rank:].T


def _active_from(contacts: Contacts, forces: np.ndarray):
    from ._conic import label_forces
    from ._oracle import LABEL_TOL_LIFT, LABEL_TOL_SLIDE

    lift, slide, stick = label_forces(contacts, forces, tol_lift=LABEL_TOL_LIFT, tol_slide=LABEL_TOL_SLIDE)
    return {"lift": sorted(int(i) for i in lift), "roll": sorted(int(i) for i in stick),
            "slide": sorted(int(i) for i in slide)}


def _floats(name: str, value, text: str) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be numbers of shape {text}, got {value!r}") from None


def _indices(active, k: int) -> dict:
    """An active set ``{"lift": [...], ...}`` with each entry a list of contact indices."""
    from collections.abc import Mapping

    if not isinstance(active, Mapping):
        raise InputError(f'active must be a dict {{"lift": [...], "roll": [...], "slide": [...]}} of contact '
                         f"indices, got {type(active).__name__}")
    out = {}
    for key, val in active.items():
        try:
            vals = list(np.atleast_1d(np.asarray(val)).ravel()) if not isinstance(val, (str, bytes)) else None
        except (TypeError, ValueError):
            vals = None
        if vals is None or not all(isinstance(i, (int, np.integer)) or (isinstance(i, (float, np.floating))
                                                                        and float(i).is_integer()) for i in vals):
            raise InputError(f"active[{key!r}] must be a list of contact indices 0..{k - 1}, got {val!r}")
        out[key] = [int(i) for i in vals]
    return out


def _resolve(contacts, at, xy, forces, active, direction):
    """(forces (k, 3), active set, outward normal (2,) or None) from the ``at`` argument."""
    from .region import BoundaryPiece, SupportPoint

    if isinstance(at, SupportPoint):
        f = np.asarray(at.forces, dtype=float)
        act = {"lift": list(at.lift), "roll": list(at.stick), "slide": list(at.slide)}
        d = np.asarray(at.direction, dtype=float)
        if d.shape == (2,) and np.isfinite(d).all() and not d.any():
            d = None  # a degenerate region's point (one contact): no outward normal, the sense stays open
    elif isinstance(at, BoundaryPiece):
        if xy is None:
            raise InputError("a BoundaryPiece needs xy=: the boundary point (2,) [m] at which to take its forces")
        p = _floats("xy", xy, "(2,) [m]")
        if p.shape != (2,) or not np.isfinite(p).all():
            raise InputError(f"xy must be a finite point of shape (2,), got {xy!r}")
        pts = np.asarray(at.points, dtype=float)
        fs = np.asarray(at.forces, dtype=float)
        j, t = _nearest_on_polyline(pts, p)
        f = fs[j] if t == 0.0 or len(pts) == 1 else (1 - t) * fs[j] + t * fs[j + 1]
        m = at.motion
        act = {"lift": list(m.get("lift", [])), "roll": list(m.get("roll", [])), "slide": list(m.get("slide", []))}
        if at.normals is not None and len(at.normals) == len(pts):
            nr = np.asarray(at.normals, dtype=float)
            d = nr[j] if t == 0.0 or len(pts) == 1 else (1 - t) * nr[j] + t * nr[j + 1]
        elif len(pts) >= 2:
            e = pts[min(j + 1, len(pts) - 1)] - pts[min(j, len(pts) - 2)]
            d = np.array([e[1], -e[0]])  # counter-clockwise pieces: outward is to the right
        else:
            d = None
    else:
        if forces is None and at is None:
            raise InputError("give a SupportPoint, a BoundaryPiece with xy=, or forces= (k, 3)")
        f = _floats("forces" if forces is not None else "at (witness forces)", at if forces is None else forces,
                    f"({contacts.k}, 3)")
        act = None
        d = None
    if f.shape != (contacts.k, 3) or not np.isfinite(f).all():
        raise InputError(f"forces must be finite with shape ({contacts.k}, 3), got shape {np.shape(f)}")
    if active is not None:
        active = _indices(active, contacts.k)
        act = {key: sorted(int(i) for i in active.get(key, [])) for key in ("lift", "roll", "slide")}
        # a "stay"/"stick" key (the simulator's or SupportPoint's name) counts as rolling
        act["roll"] = sorted(set(act["roll"]) | {int(i) for key in ("stay", "stick") for i in active.get(key, [])})
    if act is None:
        act = _active_from(contacts, f)
    seen = act["lift"] + act["roll"] + act["slide"]
    if sorted(seen) != list(range(contacts.k)):
        raise InputError(
            f"the active set must name each of the {contacts.k} contacts exactly once (lift, roll, slide), got {act!r}"
        )
    if direction is not None:
        d = _floats("direction", direction, "(2,)")
    if d is not None:
        if d.shape != (2,) or not np.isfinite(d).all() or np.linalg.norm(d) == 0:
            given = direction if direction is not None else f"{d.tolist()} (the support point's direction)"
            raise InputError(f"direction must be a nonzero outward normal of shape (2,), got {given!r}")
        d = d / np.linalg.norm(d)
    return f, {key: sorted(int(i) for i in v) for key, v in act.items()}, d


def _nearest_on_polyline(pts: np.ndarray, p: np.ndarray):
    if len(pts) == 1:
        return 0, 0.0
    best, arg = np.inf, (0, 0.0)
    for a in range(len(pts) - 1):
        ab = pts[a + 1] - pts[a]
        t = float(np.clip((p - pts[a]) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0))
        dist = float(np.linalg.norm(pts[a] + t * ab - p))
        if dist < best:
            best, arg = dist, (a, t)
    return arg


def _motion_of(contacts: Contacts, vel: np.ndarray, tol: float) -> dict:
    speed = np.linalg.norm(vel, axis=1)
    top = float(speed.max()) if len(speed) else 0.0
    out = {"lift": [], "slide": [], "stay": []}
    for i in range(contacts.k):
        un = float(vel[i] @ contacts.normals[i])
        if speed[i] <= tol * top:
            out["stay"].append(i)
        elif un > tol * top:
            out["lift"].append(i)
        else:
            out["slide"].append(i)
    return out


def onset_twist(
    contacts: Contacts,
    at=None,
    *,
    xy=None,
    forces=None,
    active: dict | None = None,
    direction=None,
    rank_tol: float = RANK_TOL,
    motion_tol: float = MOTION_TOL,
) -> OnsetTwist:
    """The kinematically consistent onset twist at a boundary point (any k, point contacts).

    Parameters
    ----------
    contacts : Contacts
    at : SupportPoint, BoundaryPiece or array_like of shape (k, 3), optional
        The boundary point: a support point (its forces, labels and direction), a typed piece
        (with ``xy``: its forces interpolated at the point of the piece nearest to ``xy``, its
        motion as the active set, its normal as the direction), or the witness forces themselves
        (for unit weight [-]; same as ``forces=``).
    xy : array_like, shape (2,), optional
        With a piece: the boundary point [m].
    forces : array_like, shape (k, 3), optional
        Witness forces [-] (instead of ``at``).
    active : dict, optional
        ``{"lift": [...], "roll": [...], "slide": [...]}`` (0-based; ``"stay"``/``"stick"`` read as
        roll). Default: the piece's motion, the support point's labels, or the forces labelled with
        the support oracle's tolerances.
    direction : array_like, shape (2,), optional
        Outward normal ``d`` of the supporting line; fixes the sense of the twist
        (``omega . (e x d) >= 0``). Without it (and without one from ``at``) a twist whose sense
        the other conditions leave open is ``"ambiguous"``.
    rank_tol : float
        Relative singular-value threshold of the null spaces (:data:`RANK_TOL`).
    motion_tol : float
        Relative speed threshold of the per-contact motion (:data:`MOTION_TOL`).

    Returns
    -------
    OnsetTwist

    Raises
    ------
    InputError
        Forces of the wrong shape, an active set that does not name every contact once, a piece
        without ``xy``, a zero direction, or soft-finger contacts (point contacts only).

    Examples
    --------
    A tripod tipping over its edge ``x0 x1``: the twist turns about that edge, ``x2`` lifts.

    >>> import numpy as np, poise
    >>> c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.5)
    >>> f = np.array([[0, 0, 0.5], [0, 0, 0.5], [0, 0, 0]])
    >>> t = poise.onset_twist(c, forces=f, direction=[0, -1])
    >>> t.status, t.motion
    ('unique', {'lift': [2], 'slide': [], 'stay': [0, 1]})
    >>> (np.round(t.twist[3:] / np.linalg.norm(t.twist[3:]), 12) + 0.0).tolist()
    [1.0, 0.0, 0.0]
    """
    if not isinstance(contacts, Contacts):
        raise InputError(f"contacts must be a poise.Contacts, got {type(contacts).__name__}")
    if contacts.torsional is not None and np.any(contacts.torsional > 0):
        raise InputError("onset_twist handles point contacts only; these contacts have torsional friction")
    f, act, d = _resolve(contacts, at, xy, forces, active, direction)
    P, N = contacts.points, contacts.normals
    L = float(contacts.scale)
    ref = P.mean(axis=0)
    R = (P - ref) / L

    def row(i, a):  # a . u_i on the scaled twist (v, L omega): a . v + (r_i x a) . (L omega)
        return np.concatenate([a, np.cross(R[i], a)])

    eq, dirs, ineq = [], [], []
    tdir = {}
    for i in act["roll"]:
        eq += [row(i, a) for a in np.eye(3)]
    for i in act["slide"]:
        n = N[i]
        t = f[i] - (f[i] @ n) * n
        nt = np.linalg.norm(t)
        eq.append(row(i, n))
        if nt <= 1e-12 * max(np.linalg.norm(f[i]), 1e-300):
            continue  # no tangential force: nothing to slide against (cannot be on a cone's boundary)
        t = t / nt
        tdir[i] = t
        dirs.append(row(i, np.cross(n, t)))
        ineq.append(row(i, -t))
    for i in act["lift"]:
        ineq.append(row(i, N[i]))
    weight = float(f[:, 2].sum())
    has_descent = d is not None and weight > 0
    if has_descent:
        # the CoM just beyond the boundary, c + eps d, does not rise (eq. 5 gives c from the forces):
        # -e . v_com = -e . v - (L omega) . ((c + eps d - x_ref) / L x e) >= 0; at a tip-over the
        # first term vanishes and the second is eps omega . (e x d), the dual certificate's sense
        tau = np.cross(P, f).sum(axis=0)
        com = np.array([-tau[1], tau[0]]) / weight + MOTION_TOL * L * d
        r = np.array([com[0] - ref[0], com[1] - ref[1], 0.0]) / L
        ineq.append(np.concatenate([-_E, -np.cross(r, _E)]))
    eq = np.array(eq).reshape(-1, 6)
    dirs = np.array(dirs).reshape(-1, 6)
    ineq = np.array(ineq).reshape(-1, 6)

    def unscale(y):
        return np.concatenate([y[:3], y[3:] / L])

    def finish(status, xi, near, resid, mis, viol=0.0):
        vel = None if xi is None else xi[:3] + np.cross(xi[3:], P - ref)
        vnear = None if near is None else near[:3] + np.cross(near[3:], P - ref)
        return OnsetTwist(
            status=status,
            twist=xi,
            reference=ref,
            velocities=vel,
            motion=None if vel is None else _motion_of(contacts, vel, motion_tol),
            active=act,
            nearest=near,
            nearest_motion=None if vnear is None else _motion_of(contacts, vnear, motion_tol),
            misalignment=mis,
            residual=float(resid),
            violation=float(viol),
        )

    B = _null_space(eq, 6, rank_tol)  # twists meeting rolling and on-plate conditions
    m = B.shape[1]
    if m == 0:
        return finish("none", None, None, np.nan, {})
    QB = dirs @ B
    if QB.shape[0]:
        _, s, wt = np.linalg.svd(QB, full_matrices=True)
        sv = np.zeros(m)
        sv[: len(s)] = s
        order = np.argsort(sv)
        sv, W = sv[order], wt[order].T  # columns: directions in the null space, by misfit
    else:
        sv, W = np.zeros(m), np.eye(m)
    exact = sv <= rank_tol
    G = ineq @ B
    G = G / np.maximum(np.linalg.norm(ineq, axis=1), 1e-300)[:, None] if G.shape[0] else G
    tol_g = rank_tol * 10

    def misalign(y):
        xi = unscale(B @ y)
        out = {}
        for i, t in tdir.items():
            u = xi[:3] + np.cross(xi[3:], P[i] - ref)
            nu = np.linalg.norm(u)
            out[int(i)] = float(np.pi) if nu <= 1e-12 else float(np.arccos(np.clip(-(u @ t) / nu, -1.0, 1.0)))
        return out

    def normed(y):
        xi = unscale(B @ y)
        return xi / np.linalg.norm(np.concatenate([xi[:3], L * xi[3:]]))

    p = int(exact.sum())
    if p >= 1:
        ray = _single_ray(G @ W[:, :p], tol_g)
        if ray is None:
            return finish("ambiguous", None, None, 0.0, {})
        if not isinstance(ray, str):
            y = W[:, :p] @ ray
            return finish("unique", normed(y), normed(y), 0.0, misalign(y))
    # no exact twist: the one that meets the kinematic conditions and the inequalities exactly
    # and the sliding directions in least squares
    y, resid = _nearest(QB, G, tol_g)
    if y is None:
        # no twist meets the inequalities: the one that violates them least (a rigid body cannot
        # move so; a soft contact model may, by pressing a foot into its plate at that rate)
        y, viol = _least_violation(G, n_hard=1 if has_descent else 0)
        return finish("none", None, normed(y), np.nan, misalign(y), viol)
    return finish("inconsistent", None, normed(y), resid, misalign(y))


def _least_violation(g: np.ndarray, n_hard: int = 0):
    """The unit ``y`` that maximizes ``min_j (g y)_j`` (rows of ``g`` unit), and
    ``-min_j (g y)_j``: the largest rate (per unit twist) at which it breaks an inequality. The last
    ``n_hard`` rows (the CoM's descent: what makes it an onset) are kept, not traded.

    The problem is homogeneous, so it is solved on the unit sphere of the (small) null space by
    enumeration: both signs for one dimension, 3600 directions for two, a Fibonacci sphere of 4000
    for three, 4000 seeded random directions beyond (a diagnostic, not a certificate)."""
    m = g.shape[1]
    if m == 1:
        cand = np.array([[1.0], [-1.0]])
    elif m == 2:
        a = np.linspace(0, 2 * np.pi, 3600, endpoint=False)
        cand = np.column_stack([np.cos(a), np.sin(a)])
    elif m == 3:
        i = np.arange(4000) + 0.5
        z = 1 - 2 * i / 4000
        rho = np.sqrt(1 - z * z)
        phi = np.pi * (3 - np.sqrt(5)) * i
        cand = np.column_stack([rho * np.cos(phi), rho * np.sin(phi), z])
    else:
        cand = np.random.default_rng(0).standard_normal((4000, m))
        cand /= np.linalg.norm(cand, axis=1)[:, None]
    gy = cand @ g.T
    soft = gy[:, : g.shape[0] - n_hard]
    worst = soft.min(axis=1) if soft.shape[1] else np.zeros(len(cand))
    if n_hard:
        keep = (gy[:, g.shape[0] - n_hard :] >= -RANK_TOL * 10).all(axis=1)
        if keep.any():
            worst = np.where(keep, worst, -np.inf)
    j = int(np.argmax(worst))
    return cand[j], float(max(0.0, -gy[j].min()))


def _nearest(qb: np.ndarray, g: np.ndarray, tol: float):
    """``min |qb y|`` over unit ``y`` with ``g y >= 0``: on each face of the cone (some rows of ``g``
    held at zero) the minimizers are eigenvectors of ``qb^T qb`` on that face's subspace, so all
    faces' eigenvectors (both signs) are tried and the best feasible one kept. Returns
    ``(y, misfit)`` or ``(None, nan)`` when the cone is ``{0}``."""
    from itertools import combinations

    m = qb.shape[1]
    rows = g.shape[0]
    best, arg = np.inf, None
    for size in range(0, min(rows, m - 1) + 1):
        for face in combinations(range(rows), size):
            basis = _null_space(g[list(face)], m, RANK_TOL) if face else np.eye(m)
            if basis.shape[1] == 0:
                continue
            h = qb @ basis
            if h.shape[0]:
                _, s, vt = np.linalg.svd(h, full_matrices=True)
                sv = np.zeros(basis.shape[1])
                sv[: len(s)] = s
                vecs = vt.T
            else:
                sv, vecs = np.zeros(basis.shape[1]), np.eye(basis.shape[1])
            for j in range(basis.shape[1]):
                for sgn in (1.0, -1.0):
                    y = sgn * basis @ vecs[:, j]
                    if rows and not (g @ y >= -tol).all():
                        continue
                    if sv[j] < best - 1e-15:
                        best, arg = float(sv[j]), y
    if arg is None:
        return None, float("nan")
    return arg, best


def _single_ray(g: np.ndarray, tol: float):
    """For the cone ``{z : g z >= 0}`` (``z`` in R^p, p >= 2): a unit ``z`` if it is one ray,
    ``"none"`` if it is ``{0}``, None if it is larger."""
    from scipy.optimize import linprog

    p = g.shape[1]
    if g.shape[0] == 0:
        return None
    # the cone is {0} iff no z with g z >= 0 and sum(g z) = 1 exists and g has full column rank
    if np.linalg.matrix_rank(g, tol=tol) < p:
        return None  # a line of twists meets every inequality with equality
    found = []
    for sgn in (1.0, -1.0):
        for k in range(p):
            c = np.zeros(p)
            c[k] = -sgn
            res = linprog(c, A_ub=-g, b_ub=np.zeros(g.shape[0]), bounds=[(-1, 1)] * p, method="highs")
            if res.status == 0 and np.linalg.norm(res.x) > 1e-9:
                found.append(res.x / np.linalg.norm(res.x))
    if not found:
        return "none"
    z0 = found[0]
    if all(np.linalg.norm(z - z0) <= 1e-6 for z in found):
        return z0
    return None
