"""Required friction: the smallest friction factor under which a CoM position is in equilibrium.

For a CoM ``c`` and friction coefficients scaled by ``s >= 0``, let ``F(s)`` say whether balancing
forces exist in the cones ``|f_t,i| <= s mu_i f_n,i`` (eq. 1, 2 with ``mu_i -> s mu_i``). The cones
grow with ``s``, so ``F`` is monotone and

    s*(c) = inf { s >= 0 : F(s) }  =  min over balancing f of  max_i |f_t,i| / (mu_i f_n,i)    (RF)

is a quasi-convex program (a min-max of ratios; it is not a second-order-cone program in any
variables we know of: the cone condition is bilinear in ``s`` and ``f_n``). poise brackets
``s*`` between certified bounds, each exact point test (:mod:`poise._dual`) tightening the
bracket by more than bisection would:

* a **witness** ``f`` feasible at ``s`` is feasible at ``s' = max_i |f_t,i| / (mu_i f_n,i) <= s``,
  so ``s* <= s'``;
* a **Farkas vector** ``y`` proving infeasibility at ``s`` (``b . y > 0``, ``g = A^T y`` in the polar
  cones) proves it for every ``s' <= min_i -g_n,i / (mu_i |g_t,i|)`` (``>= s``), so ``s*`` is at
  least that (less the certificate's rounding margin).

The first tests are at ``s = 0`` (frictionless: ``s* = 0`` where normal forces alone balance, as
on flat ground inside the support polygon) and ``s = 1`` (the scene's friction); then ``s`` grows
geometrically until a witness appears, and the bracket is halved (geometric mean while it spans
more than a factor 2, then arithmetic) until ``upper - lower <= rtol * upper``. Where the
dedicated route cannot certify a test (from about 1e-7 relative of ``s*`` on, on some stances), the
friction-reserve program ``max r`` s.t. ``|f_t,i| <= s mu_i f_n,i - w_i r`` decides it
(:class:`_ReserveTests`): first a weighted Dinkelbach descent from the best witness so far (each
step just below the last witness's ratio, each contact's margin weighted by its last
``mu_i f_n,i``: Crouzeix, Ferland and Schaible's method for min-max ratios, a few steps to
``rtol``), whose witnesses, put back on the balance rows, are exact upper bounds, and whose
infeasible step is the lower end; then, if the bracket is still open, the same program per
bisection step. A reserve within 1e-12 of 0 even at tight tolerances leaves the test to the
general point test (:func:`poise.equilibrium` at friction ``s mu``). The lower end is then
Clarabel's decision, accurate to its tolerances (cone residuals up to 1e-9 at the default ones,
which near ``s*`` can move the answer by about 1e-6 relative where the feasible forces pinch to a
single set).

``s* = inf`` is reported where no friction suffices: certified lower bounds beyond
:data:`S_MAX` (flat ground outside the support polygon gives exact certificates, whose bound is
infinite). On uneven ground ``s*`` is finite almost everywhere: with unbounded friction a
sloped contact can pull down.
"""

from __future__ import annotations

import numpy as np

from . import _dual
from .contacts import Contacts
from .errors import InputError

__all__ = ["required_friction", "S_MAX", "S_MIN"]

#: Friction factors beyond this count as "no friction suffices" (``inf``).
S_MAX = 1e12
#: Where no witness is found up to this factor, a linear program decides whether any friction
#: suffices (cones replaced by the half-spaces ``f_n >= 0``); its witness bounds ``s*``.
S_LP = 1e3
#: The bracket also stops once its upper end is below this (``s*`` is then 0 to within it; the
#: dedicated route proves ``s* = 0`` exactly with a frictionless witness).
S_MIN = 1e-13
_MAX_ROUNDS = 200
#: The upper end of a bracket that has no witness yet but must be finite (an undecided linear program).
_NO_WITNESS = 2 * S_MAX


def required_friction(contacts: Contacts, com, *, rtol: float = 1e-10, bounds: bool = False):
    """The smallest factor ``s >= 0`` such that the CoM is in equilibrium with friction ``s * mu_i``.

    Parameters
    ----------
    contacts : Contacts
    com : array_like, shape (2,) or (n, 2)
        Horizontal CoM position(s) [m].
    rtol : float, optional
        Relative width of the certified bracket at which to stop (default 1e-10; at least 1e-13).
        The bracket can end wider where the point tests near ``s*`` stop deciding (about 3e-7
        relative on the motivational scene's plateau ``s* = 12.385``, shared by many CoMs; see the
        module notes): ``bounds=True`` shows the width reached.
    bounds : bool, optional
        Return the certified bracket ``(lower, upper)`` instead of ``upper``.

    Returns
    -------
    float or ndarray, shape (n,), or a pair of them
        ``s*`` [-] (the bracket's upper end: at friction ``upper * mu_i`` a balancing force set
        exists). 0 where normal forces alone balance; ``inf`` where no friction suffices (see the
        module notes). ``s* <= 1`` exactly where :func:`poise.equilibrium` says feasible.

    Raises
    ------
    InputError
        ``com`` of the wrong shape or not finite, ``rtol`` not in [1e-13, 1).

    Examples
    --------
    >>> import poise
    >>> flat = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.3)
    >>> float(poise.required_friction(flat, [0.2, 0.2])), float(poise.required_friction(flat, [0.8, 0.8]))
    (0.0, inf)
    """
    from .equilibrium import _check_coms, _plain, _rhs, far_factors

    if not isinstance(contacts, Contacts):
        raise InputError(f"contacts must be a poise.Contacts, got {type(contacts).__name__}")
    com = _check_coms(com, "com")
    try:
        rtol = float(rtol)
    except (TypeError, ValueError) as exc:
        raise InputError(f"rtol must be a number in [1e-13, 1), got {rtol!r}") from exc
    if not (1e-13 <= rtol < 1):
        raise InputError(f"rtol must be a number in [1e-13, 1), got {rtol!r}")
    single = com.ndim == 1
    coms = com.reshape(-1, 2)
    data = _plain(contacts)
    if data.ok:
        b = _rhs((coms - data.center[:2]) / data.length)
        b /= far_factors(b)[:, None]  # (every bound below is invariant under scaling b)
        lo, hi = _bracket(contacts, data.a[0], b, coms, rtol)
    else:
        lo, hi = _bracket_general(contacts, coms, rtol)
    if single:
        lo, hi = float(lo[0]), float(hi[0])
    return (lo, hi) if bounds else hi


def _witness_bound(v: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """``max_i |f_t,i| / (mu_i f_n,i)`` of local witnesses (n, k, 3): the scale they are feasible at."""
    t = np.hypot(v[..., 0], v[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(t > 0, t / (mu * v[..., 2]), 0.0)
    # no witness (NaN forces, e.g. an undecided linear program) bounds nothing: inf, not the 0 that
    # ``t > 0`` being False for NaN would give
    ratio = np.where(np.isnan(ratio) | ~np.isfinite(v).all(axis=-1), np.inf, ratio)
    return ratio.max(axis=-1)


def _certificate_bound(a: np.ndarray, y: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """The largest ``s`` at which the Farkas vectors ``y`` (n, 6) still prove infeasibility (rows ``a`` (6, 3k))."""
    n, k = len(y), len(mu)
    g = (y @ a).reshape(n, k, 3)
    gt = np.hypot(g[..., 0], g[..., 1])
    margin = _dual.CERT_MARGIN * np.abs(a).max() * np.abs(y).max(axis=1)
    num = -g[..., 2] - margin[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(gt > 0, num / (mu * gt), np.where(num > 0, np.inf, -np.inf))
    return np.maximum(s.min(axis=1), 0.0)


def _general_feasible(contacts: Contacts, com: np.ndarray, s: float) -> bool:
    """Clarabel's answer (the general route of :func:`poise.equilibrium`) at friction ``s * mu``."""
    from .equilibrium import equilibrium
    from .errors import SolverError

    if s <= 0 or not np.isfinite(s):
        raise AssertionError("general tests are for finite positive scales")
    from .contacts import MAX_MU, MIN_MU

    scaled = contacts.mu * s
    if (scaled < MIN_MU).any() or (scaled > MAX_MU).any():
        return None  # beyond the coefficients Contacts accepts (and the solvers decide): undecided
    try:
        return bool(equilibrium(contacts.with_mu(contacts.mu * s), com).feasible)
    except SolverError:
        return None  # undecided even by Clarabel: the bracket stays as it is


#: The friction-reserve program decides a test where its reserve is at least this (unit weight) in
#: either direction at Clarabel's default tolerances, else at :data:`_TIGHT_TOL`.
_RESERVE_DECIDES = 1e-8
_TIGHT_TOL = 1e-12
#: At most this many weighted Dinkelbach steps (:meth:`_ReserveTests.descend`).
_DESCENT_STEPS = 12
#: The least weight of a contact's margin in a Dinkelbach step (relative to the largest).
_WEIGHT_FLOOR = 1e-3


class _ReserveTests:
    """The friction-reserve program ``max r`` s.t. ``A v = b``, ``|v_t,i| <= s mu_i v_n,i - r``,
    ``r <= 1`` (local forces, the dedicated route's rows ``A`` (6, 3k)) at one CoM: the tests of the
    bracket that the dedicated route leaves undecided near ``s*``, about 10 times cheaper than a
    general point test (:func:`poise.equilibrium` on a copy of the stance at friction ``s mu``).

    ``r > 0`` is a feasible verdict, and its forces, put back on the balance rows, are a witness
    whose ratio bounds ``s*`` from above (exactly, to rounding); ``r < 0`` an infeasible verdict
    (Clarabel's, as the general test's). A reserve within :data:`_RESERVE_DECIDES` of 0 is solved
    again at tight tolerances; still within ``1e-12`` of 0, the test is left to the general one."""

    def __init__(self, a: np.ndarray, b: np.ndarray, mu: np.ndarray):
        self.a, self.b, self.mu = a, b, mu
        self.pinv = np.linalg.pinv(a)
        n6, n = a.shape
        k = n // 3
        self.k = k
        g = np.zeros((n6 + 3 * k + 1, n + 1))
        h = np.zeros(n6 + 3 * k + 1)
        g[:n6, :n] = a
        h[:n6] = b
        rows = n6 + 3 * np.arange(k)
        g[rows, n] = 1.0  # (the normal-force entries -s mu_i are set per test)
        g[rows + 1, 3 * np.arange(k)] = -1.0
        g[rows + 2, 3 * np.arange(k) + 1] = -1.0
        g[-1, n] = 1.0
        h[-1] = 1.0
        self.g, self.h, self.rows = g, h, rows

    def _solve(self, s: float, tol: float | None, weights=None):
        import clarabel
        import scipy.sparse as sp

        from ._conic import clarabel_settings, status_name

        n = self.g.shape[1]
        g = self.g.copy()
        g[self.rows, 3 * np.arange(self.k) + 2] = -s * self.mu
        if weights is not None:
            g[self.rows, n - 1] = weights
        q = np.zeros(n)
        q[-1] = -1.0
        cones = [clarabel.ZeroConeT(self.a.shape[0])] + [clarabel.SecondOrderConeT(3)] * self.k
        cones.append(clarabel.NonnegativeConeT(1))
        settings = clarabel_settings() if tol is None else clarabel_settings(
            tol_gap_abs=tol, tol_gap_rel=tol, tol_feas=tol, tol_ktratio=tol, max_iter=200)
        sol = clarabel.DefaultSolver(sp.csc_matrix((n, n)), q, sp.csc_matrix(g), self.h, cones, settings).solve()
        if status_name(sol.status) != "optimal":
            return None, None
        x = np.asarray(sol.x)
        return float(x[-1]), x[:-1]

    def _witness(self, v):
        """The bound on ``s*`` of forces ``v`` (3k,) put back on the balance rows (after zeroing
        contacts that carry next to nothing, whose ratio would be rounding), and their normal
        forces; ``inf`` where they are not a witness."""
        k = self.k
        f = v.reshape(k, 3)
        mag = np.linalg.norm(f, axis=1)
        idle = mag <= 1e-10 * mag.max()
        pinv = self.pinv
        if idle.any():
            keep = np.repeat(~idle, 3)
            v = np.where(keep, v, 0.0)
            pinv = np.zeros_like(self.pinv)
            pinv[keep] = np.linalg.pinv(self.a[:, keep])
        v = v + pinv @ (self.b - self.a @ v)
        if np.abs(self.a @ v - self.b).max() > 1e-13:
            return np.inf, None
        return float(_witness_bound(v.reshape(1, k, 3), self.mu)[0]), v.reshape(k, 3)[:, 2]

    def _verdict(self, s: float, weights=None):
        """``(verdict, v)`` of the (weighted) reserve program at ``s``: True / False / None."""
        r, v = self._solve(s, None, weights)
        if r is not None and abs(r) < _RESERVE_DECIDES:
            r, v = self._solve(s, _TIGHT_TOL, weights)
        if r is None or abs(r) <= 1e-12:
            return None, None
        return r > 0, v

    def descend(self, upper: float, rtol: float):
        """From a witness's bound ``upper`` on ``s*``: ``(upper, lower)`` after weighted Dinkelbach
        steps (Crouzeix, Ferland and Schaible's method for min-max ratios). Each step is the
        reserve program just below ``upper``, each contact's margin weighted by its last
        ``mu_i f_n,i``: infeasible there, and ``lower`` is found; else its witness has a smaller
        ratio, the new ``upper`` (superlinear: a few steps to 1e-10). ``lower`` is 0 where no
        step proved infeasibility."""
        w = None
        for _ in range(_DESCENT_STEPS):
            s = upper * (1.0 - 0.5 * rtol)
            ok, v = self._verdict(s, w)
            if ok is None:
                break
            if not ok:
                return upper, s
            rho, fn = self._witness(v)
            if not rho < upper:
                break
            upper = rho
            w = np.maximum(self.mu * fn, 0.0)
            # (floored: a contact that carried next to nothing keeps some margin, so that the next
            # witness's ratio is below s at every contact)
            w = np.maximum(w / w.max(), _WEIGHT_FLOOR) if w.max() > 0 else None
        return upper, 0.0

    def test(self, s: float):
        """``(verdict, upper)``: True / False / None (undecided), and a witness's bound on ``s*``
        (``inf`` if none)."""
        ok, v = self._verdict(s)
        if not ok:
            return ok, np.inf
        return True, self._witness(v)[0]


def _bracket(contacts: Contacts, a: np.ndarray, b: np.ndarray, coms: np.ndarray, rtol: float):
    """Certified brackets ``(lower, upper)`` of ``s*`` for many CoMs of one stance (dedicated route)."""
    n, k = len(b), contacts.k
    mu = contacts.mu
    lo = np.zeros(n)
    hi = np.full(n, np.inf)
    grow = np.ones(n)  # next trial while no witness is known
    active = np.arange(n)
    stuck = np.zeros(n, dtype=bool)  # no solver could decide the last trial: keep the bracket
    reserve: dict = {}  # per CoM, the friction-reserve tests (set up at its first undecided test)
    descended: set = set()  # the CoMs whose Dinkelbach descent ran (once each)
    for rnd in range(_MAX_ROUNDS):
        if not len(active):
            break
        if rnd == 0:
            s = np.zeros(len(active))
        else:
            l_, h_ = lo[active], hi[active]
            geo = np.sqrt(np.maximum(l_, 1e-300) * h_)
            mid = np.where((l_ > 0) & (h_ > 2 * l_), geo, 0.5 * (l_ + h_))
            mid = np.where(l_ <= 0, 0.5 * h_, mid)
            s = np.where(np.isfinite(h_), mid, np.maximum(grow[active], 2 * l_))
        status, v, y = _dual.point_tests(a[None], np.zeros(len(active), dtype=np.int64), b[active], s[:, None] * mu)
        yes = status == _dual.FEASIBLE
        no = status == _dual.INFEASIBLE
        unk = ~(yes | no)
        if yes.any():
            ia = active[yes]
            hi[ia] = np.minimum(hi[ia], np.minimum(_witness_bound(v[yes], mu), s[yes]))
        if no.any():
            ib = active[no]
            lo[ib] = np.maximum(lo[ib], np.maximum(_certificate_bound(a, y[no], mu), s[no]))
        for j in np.flatnonzero(unk):
            i = active[j]
            if s[j] <= 0:
                continue  # frictionless test undecided: the bracket starts at 0 anyway
            if i not in reserve:
                reserve[i] = _ReserveTests(a, b[i], mu)
            if i not in descended and np.isfinite(hi[i]):
                # near s* (the dedicated route no longer decides): walk down from the best witness
                # so far, then one test just below it
                descended.add(i)
                upper, lower = reserve[i].descend(hi[i], rtol)
                hi[i] = min(hi[i], upper)
                lo[i] = max(lo[i], lower)
                if hi[i] - lo[i] <= rtol * hi[i] or not lo[i] <= s[j] <= hi[i]:
                    continue  # (decided, or this trial is outside the new bracket)
            ok, bound = reserve[i].test(s[j])
            if ok is None:
                ok = _general_feasible(contacts, coms[i], s[j])
            if ok and np.isfinite(bound):
                hi[i] = min(hi[i], bound)  # (an exact witness: its ratio, at most s)
            if ok is None:
                stuck[i] = True
            elif ok:
                hi[i] = min(hi[i], s[j])
            else:
                lo[i] = max(lo[i], s[j])
        grow[active] = np.where(rnd == 0, 1.0, 4.0 * np.maximum(s, 0.25))
        # beyond S_LP the conic tests grow ill-conditioned: settle "is any friction enough?" by
        # the linear program with half-space cones f_n >= 0 (HiGHS)
        far = active[~np.isfinite(hi[active]) & (grow[active] > S_LP)]
        for i in far:
            ok, v = _half_space_lp(a, b[i], k)
            if not ok:
                lo[i] = hi[i] = np.inf
                continue
            bound = _witness_bound(v[None], mu)[0]
            # no usable witness: a placeholder beyond S_MAX, so that certified lower bounds can reach
            # S_MAX (-> inf) and the placeholder is never reported as a witness's bound
            hi[i] = bound if np.isfinite(bound) else _NO_WITNESS
        h_, l_ = hi[active], lo[active]
        with np.errstate(invalid="ignore"):
            done = (np.isfinite(h_) & (h_ - l_ <= rtol * h_)) | (l_ >= S_MAX) | (h_ <= S_MIN) | np.isinf(l_) | stuck[active]
        active = active[~done]
    hi[hi == _NO_WITNESS] = np.inf
    lo = np.minimum(lo, hi)
    big = lo >= S_MAX
    lo[big] = hi[big] = np.inf
    return lo, hi


def _half_space_lp(a: np.ndarray, b: np.ndarray, k: int):
    """Whether ``A v = b`` has a solution with every ``v_n,i >= 0`` (unbounded friction), by HiGHS.

    Returns ``(feasible, v)`` with ``v`` (k, 3) local forces where feasible (checked: balance
    residual below 1e-10).
    """
    from scipy.optimize import linprog

    bounds = [(None, None), (None, None), (0.0, None)] * k
    res = linprog(np.zeros(3 * k), A_eq=a, b_eq=b, bounds=bounds, method="highs")
    if res.status == 2:
        return False, None
    if res.status != 0 or res.x is None or np.abs(a @ res.x - b).max() > 1e-10:
        return True, np.full((k, 3), np.nan)  # undecided: treat as finite, bound by growth
    return True, res.x.reshape(k, 3)


def _frictionless_balance(contacts: Contacts, com: np.ndarray) -> bool:
    """Whether normal forces ``f_i = l_i n_i``, ``0 <= l_i <= max_normal_force_i``, balance the unit
    weight at ``com`` (eq. 1 without friction; a soft finger's torque needs friction too), by HiGHS
    with the witness checked to :data:`poise._general.FEASIBILITY_TOL` (in units about the centroid
    over the stance size). Such forces are feasible at every friction factor, so ``s* = 0``.

    The bisection of the general route cannot get there: a trial factor below ``MIN_MU / mu`` is
    undecided, so ``required_friction`` of a flat stance with force limits was ``3.7e-9``, not 0.
    """
    from scipy.optimize import linprog

    from ._general import FEASIBILITY_TOL

    pts = contacts.points
    center = pts.mean(axis=0)
    length = max(float(np.ptp(pts, axis=0).max()), float(contacts.scale), 1e-300)
    p = (pts - center) / length
    q = np.array([(com[0] - center[0]) / length, (com[1] - center[1]) / length, 0.0])
    n = contacts.normals
    a = np.vstack([n.T, np.cross(p - q, n).T])  # (6, k)
    b = np.array([0.0, 0.0, 1.0, 0.0, 0.0, 0.0])
    limits = contacts.max_normal_force
    upper = [None] * contacts.k if limits is None else [None if not np.isfinite(t) else float(t) for t in limits]
    res = linprog(np.zeros(contacts.k), A_eq=a, b_eq=b, bounds=list(zip([0.0] * contacts.k, upper)), method="highs")
    if res.status != 0 or res.x is None:
        return False
    lam = np.maximum(np.asarray(res.x), 0.0)
    if limits is not None:
        lam = np.minimum(lam, limits)
    return bool(np.abs(a @ lam - b).max() <= FEASIBILITY_TOL * max(1.0, float(lam.max())))


def _bracket_general(contacts: Contacts, coms: np.ndarray, rtol: float):
    """Bisection with Clarabel point tests, for stances the dedicated route does not model."""
    n = len(coms)
    lo = np.zeros(n)
    hi = np.full(n, np.inf)
    for i, c in enumerate(coms):
        if _frictionless_balance(contacts, c):
            hi[i] = 0.0  # normal forces alone balance: s* = 0 exactly
            continue
        s = 1.0
        while not np.isfinite(hi[i]) and s < S_MAX:
            ok = _general_feasible(contacts, c, s)
            if ok is None:
                break
            if ok:
                hi[i] = s
            else:
                lo[i] = s
                s *= 4.0
        if not np.isfinite(hi[i]):
            lo[i] = np.inf
            continue
        while hi[i] - lo[i] > rtol * hi[i] and hi[i] > S_MIN:
            mid = np.sqrt(lo[i] * hi[i]) if lo[i] > 0 and hi[i] > 2 * lo[i] else 0.5 * (lo[i] + hi[i])
            ok = _general_feasible(contacts, c, mid)
            if ok is None:
                break
            if ok:
                hi[i] = mid
            else:
                lo[i] = mid
    return lo, hi
