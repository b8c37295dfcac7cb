"""The fast path of the iterative projection (private): the whole refinement in one compiled call.

:func:`fast_region` runs :func:`poise._coarse_kernel.coarse_refine` from the closed-form start
(:mod:`poise._start`: the support polygon's edges, the Prop. 2.2 segments with their witness forces,
the edge-torque dual lines) and then certifies what it returns exactly as the existing route does:

* every kernel answer goes through the oracle's own post-processing
  (:meth:`poise._oracle._ExactOracle._post`): the witness forces are put on the balance rows
  (eq. 4a, 4b) and into their cones, and each line's bound is the certified dual bound of
  :meth:`~poise._oracle._ExactOracle._upper_bound`;
* the answers are gathered in the same :class:`poise._support._Support` (lines raised over their
  neighbours), and the gap is the exact polygons' (hull of the points, intersection of the
  half-planes), as :func:`poise.projection._iterate` confirms it.

Where anything is out of reach -- no compiled kernel (``POISE_NUMBA=0``, no numba, or before the
lazy policy of :mod:`poise._jit` loads kernels), no closed-form answer, force limits or soft fingers,
a query Newton cannot verify, a thin region near the precision floor, or a certified gap above
``tol`` -- it returns ``None`` and the caller takes the existing route, from scratch: the fast path
gives the same kind of answer, with the same certificates, sooner; never a different one.
"""

from __future__ import annotations

import math
import time

import numpy as np

from . import _coarse_kernel, _newton, _polygon, _polygon_kernel, _post_kernel, _region_build, _start, projection
from ._jit import lazy
from ._oracle import LABEL_TOL_LIFT, LABEL_TOL_SLIDE, _Batch, _ExactOracle
from ._post_kernel import contact_states_fast
from ._stacked import SupportPoints
from ._support import _Support
from .region import Region

#: The fast path is tried for ``tol`` at least this (coarse regions: a few rounds of queries).
FAST_TOL_MIN = 1e-4
#: The kernel aims its cheap gap at this share of ``tol``, so that the certified gap, confirmed
#: afterwards, is below ``tol``. (The existing route's coarse rounds aim at 0.5,
#: ``projection._AIM_COARSE``; the kernel's bounds are Newton's dual values, within a hair of the
#: certified ones on nearly every stance: at 0.7 the certified gap was at most 0.70 tol on 99% of
#: 1000 wide stances at tol 1e-2 and 1e-4, and above ``tol`` -- the existing route then -- on one
#: of 500 at 1e-4; 8% fewer queries than at 0.5 at tol 1e-2, 15% at 1e-4.)
AIM = 0.7
#: At most this many queries in the kernel (beyond it: the existing route).
MAX_QUERIES = 800
#: Refinement rounds in the kernel before it gives up.
MAX_ROUNDS = 30

#: The barrier method's duality gap (normalized, unit weight) for queries Newton's seeds miss, before
#: Newton refines its answer to the exact optimum (the contact states read off it need no more)...
BARRIER_SEED_GAP = 1e-5
# (1e-7 before: 1e-5 saves about one of the barrier's seven weights, and Newton still lands on the
# exact optimum from it; kernel time -4% at k = 8, 12, tol 1e-2, seeds 11 and 12.)
#: ... and where Newton fails: the accuracy of an interior-point answer (``_conic.CLARABEL_TOL``).
BARRIER_GAP = 1e-10
#: A fine refinement's first rounds run in the kernel to this relative gap (see :func:`fast_start`):
#: a cheap gap of ``AIM * START_TOL = 5e-4``, as with ``AIM = 0.5`` and 1e-3 before (a coarser start
#: leaves the fine refinement 5% more queries of its own at k = 8, 12, tol 1e-6).
START_TOL = 5e-4 / AIM
#: Without closed-form answers, the kernel's first directions (``projection._INITIAL_DIRECTIONS``).
INITIAL = 8
#: The closed-form start's angular gaps are split to at most ``2 pi / FILL`` [rad].
FILL = 8
#: The kernel's Newton attempts stop as stalled from this iteration on (0: never; see
#: :data:`poise._newton_kernel.STALL_RATIO`): their queries go to the barrier method sooner.
NEWTON_STALL_FROM = 10
#: Kernel calls (each after the interior-point solver answered what Newton could not).
MAX_CALLS = 6

#: Counts of the fast path's outcomes in this process (for benchmarks and tests): ``"fast"``,
#: ``"start"`` (a fine refinement's first rounds), ``"empty"``, per reason for falling back, the
#: directions sent to Clarabel (``"clarabel-dirs-*"``), and the wall seconds spent in the kernel
#: (``"kernel-s"``; ``time.perf_counter``: reading the process's CPU clock right after a kernel call
#: took 9 us in the median and up to milliseconds on this project's virtual machines, 0.1-0.2 ms per
#: region at tol 1e-2).
COUNTS: dict = {}


def _count(key: str) -> None:
    COUNTS[key] = COUNTS.get(key, 0) + 1


def _kernel():
    return lazy(_coarse_kernel._STATE, _coarse_kernel.kernel)


def fast_region(contacts, tol: float, labels, max_solves: int, on_progress=None):
    """The certified numeric region by the compiled fast path, or ``None`` (see the module text).

    Parameters
    ----------
    contacts : Contacts
    tol : float
        Relative area gap to reach (at least :data:`FAST_TOL_MIN`, else ``None``).
    labels : (float, float)
        ``(tol_lift, tol_slide)`` of the result's labels.
    max_solves : int
        The caller's cap on support queries (the kernel stays below it).
    on_progress : callable, optional
        Called once, as ``on_progress(n_solves, gap)``.

    Returns
    -------
    Region or None
    """
    if tol < FAST_TOL_MIN:
        return None
    got = _refine(contacts, tol, max_solves, resume=False)
    if got is None:
        return None
    oracle, support = got
    if support is None:
        return _region_build._empty(contacts, "numeric", oracle.n_solves, tol)
    # the exact polygons (compiled in the common case: poise._polygon_kernel)
    inner, outer = _polygon_kernel.outer_and_inner(support.xy, support.dirs, support.upper)
    a_in = abs(_polygon.area(inner))
    if not a_in > 0:
        _count("no-area")
        return None
    floor = projection._precision_floor(a_in, support.xy, oracle.norm)
    if floor > 0.1 * tol:
        _count("floor")
        return None
    gap = (abs(_polygon.area(outer)) - a_in) / a_in
    if not gap <= tol:
        _count("gap")
        return None
    support.polygons = (len(support.theta), inner, outer)
    support.floor = floor
    region = _assemble_trusted(contacts, support, oracle.norm, inner, outer, oracle.n_solves, tol, labels,
                               oracle.certified)
    if region is None:
        _count("not-finite")
        return None
    norm = oracle.norm
    cx, cy = norm.center[:2].tolist()
    if (0.5 * math.ulp(max(abs(cx), abs(cy)) + 4.0 * norm.length) / norm.length > 4.0 * projection._FLOOR_SLACK
            and not _region_build._world_gap(region.inner, region.outer) <= tol):
        # far from the origin, the world polygons' rounding can lift the gap above tol (see
        # projection._precision_floor): the slow path measures and says it
        _count("world-gap")
        return None
    if on_progress is not None:
        on_progress(oracle.n_solves, gap)
    _count("fast")
    return region


def _assemble_trusted(contacts, support, norm, inner_n, outer_n, n_solves: int, tol: float, labels, certified: bool):
    """The bounded, converged region of the fast path, built as :func:`poise._region_build._assemble`
    builds it (the same polygons, support points and labels) but with the trusted constructors
    (:meth:`Region._trusted`, :meth:`SupportPoints._trusted`): every array is made here, read-only
    and of its own memory, so the constructor's checks and copies are skipped. Where the labels are
    the refinement's own (:data:`~poise._oracle.LABEL_TOL_LIFT`, ``..._SLIDE``), the states are the
    ones :class:`~poise._support._Support` read off the same local forces."""
    # (Region, SupportPoints imported with the module: an import statement here cost 7-9 us a region)
    xy = support.xy
    got = _post_kernel.region_layout(xy, inner_n, outer_n, norm)
    if got is not None:
        # (the steps below in one compiled pass: the same numbers)
        idx, pts, inner, outer, finite = got
    else:
        # (as _region_build._support_points: one support point per distinct position)
        step = xy - _polygon.roll1(xy, 1)
        keep = np.sqrt(step[:, 0] ** 2 + step[:, 1] ** 2) > 1e-9
        if not keep.any():
            keep[0] = True
        idx = np.flatnonzero(keep)
        pts = norm.xy_to_world(xy[idx])
        # vertices a hair apart (normalized 1e-12) are one vertex (outer: only where they coincide)
        inner = norm.xy_to_world(_polygon.drop_repeats(inner_n, 1e-12))
        outer = norm.xy_to_world(_polygon.drop_repeats(outer_n, 0.0))
        finite = bool(np.isfinite(inner).all() and np.isfinite(outer).all())
    local = support.local[idx]
    forces = support.forces_at(idx)
    if not np.isfinite(local).all():
        return None
    if labels[0] == LABEL_TOL_LIFT and labels[1] == LABEL_TOL_SLIDE:
        state = support.pattern[idx].astype(np.int8)
    else:
        state = contact_states_fast(local, contacts.mu, labels[0], labels[1]).astype(np.int8)
    dirs = support.dirs[idx]
    upper = dirs @ norm.center[:2] + norm.length * support.upper[idx]
    arrays = (pts, dirs, upper, forces, state, inner, outer)
    for a in arrays:
        a.setflags(write=False)
    if not (finite and np.isfinite(forces).all()):
        return None
    verts = SupportPoints._trusted(pts, dirs, upper, forces, state)
    return Region._trusted("bounded", inner, outer, contacts, vertices=verts, pieces=None, method="numeric",
                           tol=tol, n_solves=n_solves, converged=True, certified=certified)


def fast_start(contacts, tol: float, max_solves: int):
    """The first rounds of a fine refinement (``tol`` below :data:`FAST_TOL_MIN`) by the kernel, to
    a cheap gap of about :data:`START_TOL`: ``(oracle, support)`` for
    :func:`poise.projection._iterate` to go on from (the oracle recentred, the answers certified as
    its own; ``support`` None: the region is empty), or ``None``."""
    if not START_TOL > tol or tol >= FAST_TOL_MIN:  # (at FAST_TOL_MIN and above: fast_region's)
        return None
    got = _refine(contacts, START_TOL, max_solves)
    if got is not None:
        _count("start")
    return got


def _refine(contacts, tol: float, max_solves: int, resume: bool = True):
    """The kernel's refinement to a cheap gap of ``AIM * tol``, its answers certified by a fresh
    exact-cone oracle: ``(oracle, support)`` (``support`` None where the interior-point solver found
    every first query infeasible: the region is empty), or ``None`` where it is out of reach.
    (``resume``: the oracle goes on refining, and gets its polish budget whatever the kernel
    answered; else only where its answers are certified here.)"""
    if not contacts.point_contact_model:
        return None
    kern = _kernel()
    if kern is None or _newton._kernel() is None:
        return None
    oracle = _ExactOracle(contacts)
    if not np.isfinite(oracle.force_bound).all():
        # no a-priori bound on the forces (a stance that can squeeze without limit, such as a far,
        # nearly collinear one): lines there may be uncertified, and the existing route's care for
        # them (and the vertices the point test was checked on) is kept
        _count("unbounded-forces")
        return None
    newton = oracle.newton
    if newton is None:
        _count("no-newton")
        return None
    start = _start.closed_form_start(oracle)
    model = oracle.model
    k = contacts.k
    max_q = int(min(MAX_QUERIES, max_solves))
    cap = 2 * max_q + 64  # (a walk stops where the arrays are full; its query then goes to Clarabel)
    arr = _Arrays(cap, k)
    support = _Support(k, 4, newton.mu, model.to_force[:, : 3 * k])
    if start is not None and len(start.theta) >= 2:
        center = start.xy.mean(axis=0)
        oracle.recenter(center)
        known = _Batch(["optimal"] * len(start.theta), start.xy, start.upper, start.forces, start.y, start.local)
        support.add(start.theta, known, projection._EXACT_LEVEL)
        support.y[:, 2] -= support.dirs @ center
        new_th = np.concatenate([start.open_theta, projection._fill_gaps(start, FILL)])
    else:
        # no closed-form answers: the fixed start's directions, by the kernel's barrier method
        # (objectives unshifted, as the existing route's first answers)
        new_th = projection._OFFSET + 2 * np.pi * np.arange(INITIAL) / INITIAL
    arr.put(support, newton.mu, src=0)
    new_th = np.mod(new_th, 2 * np.pi)
    # (the polish budget of the interior-point answers, set from the start's answers when first needed)
    shift_set = False
    fpar = np.array([LABEL_TOL_LIFT, LABEL_TOL_SLIDE, _newton._MARGIN, _newton.ACCEPT_RESIDUAL, _newton.STEP_CAP,
                     _newton.RESIDUAL_TOL, 2e-7, 0.5, BARRIER_SEED_GAP, BARRIER_GAP])
    ipar = np.array([_newton.KERNEL_MAX_ITER, 3, MAX_ROUNDS, NEWTON_STALL_FROM], dtype=np.int64)
    fail = np.empty(cap)  # (written by the kernel before it names them: n_fail)
    v0 = np.zeros((k, 3))
    v0_flag = np.zeros(1, dtype=np.int64)
    n = arr.n
    n_q_all = 0
    for _call in range(MAX_CALLS):
        t_k = time.perf_counter()
        n, status, n_q, _gap, n_fail = kern(arr.th, arr.xy, arr.up, arr.ys, arr.loc, arr.pat, arr.src, n, new_th,
                                            newton.bal_blocks, newton.psi_blocks, newton.fz_blocks, oracle.shift,
                                            newton.mu, newton.target, float(tol), AIM, max_q - n_q_all, fpar, ipar, fail,
                                            v0, v0_flag)
        n_q_all += int(n_q)
        COUNTS["kernel-s"] = COUNTS.get("kernel-s", 0.0) + time.perf_counter() - t_k
        if status != _coarse_kernel.NEED_SOLVES:
            break
        COUNTS[f"clarabel-dirs-{min(_call, 1)}"] = COUNTS.get(f"clarabel-dirs-{min(_call, 1)}", 0) + int(n_fail)
        # the directions Newton could not answer: by the interior-point solver (certified by the
        # oracle), then back to the kernel
        extra = _Support(k, 4, newton.mu, model.to_force[:, : 3 * k])
        if n + n_fail > cap:
            _count("full")
            return None
        ask = fail[:n_fail].copy()
        if not shift_set:
            _set_polish_shift(oracle, support, tol)
            shift_set = True
        if n == 0 and len(ask) > 1:
            # no answer yet: the force set does not depend on the direction, so one infeasible
            # query decides an empty region (an empty stance's 8 open directions cost 8 solves)
            got = _ask_clarabel(oracle, extra, ask[:1])
            if got == "ok":
                got = _ask_clarabel(oracle, extra, ask[1:])
                got = "other" if got == "infeasible" else got  # feasible in one direction only: not ours
        else:
            got = _ask_clarabel(oracle, extra, ask)
        if got == "infeasible" and n == 0:
            # no answer yet and the interior-point solver finds no balancing forces in any of the
            # directions: the existing route's verdict on the same queries (an empty region)
            _count("empty")
            return oracle, None
        if got != "ok":
            _count("clarabel")
            return None
        arr.n = n
        arr.put(extra, newton.mu, src=2)
        support.add(extra.theta, _Batch(["optimal"] * len(extra.theta), extra.xy, extra.upper, extra.forces_at(
            np.arange(len(extra.theta))), extra.y, extra.local), 0)
        n = arr.n
        new_th = np.zeros(0)
    else:
        status = -1
    if status != _coarse_kernel.OK:
        _count(f"status-{int(status)}")
        return None
    th, ys, loc, src = arr.th, arr.ys, arr.loc, arr.src
    # certify the kernel's answers exactly as the oracle certifies its own (polish, dual bound)
    mine = np.flatnonzero(src[:n] == 1)
    if resume or len(mine):
        # how the kernel's answers merge into the support's (one compiled pass: _merge_order)
        merge = _coarse_kernel._mergej or _coarse_kernel._merge_order
        old = np.empty(n, dtype=np.int64)
        order, srt = merge(th, src, n, support.theta, old)
        # (the kernel returns its answers sorted by angle: then the stable sort is the identity)
        xy_n = arr.xy[:n]
        if n > 1 and not srt:
            xy_n = xy_n[np.argsort(th[:n], kind="stable")]
        _set_polish_shift(oracle, support, tol, xy_n)
    oracle.n_solves += n_q_all
    oracle.n_newton += n_q_all
    if v0_flag[0]:
        # the barrier's first centred point: strictly inside every cone, on the balance rows (the
        # polish's cheap interior point, under its budget, before the friction-reserve program)
        cand = oracle._on_balance(v0.reshape(-1))
        if model.slack(cand).min() > 0:
            oracle.interior_hint = cand
    if len(mine):
        d = np.column_stack([np.cos(th[mine]), np.sin(th[mine])])
        q_all = -(d @ model.psi) + (d @ oracle.shift)[:, None] * model.force_rows[2][None, :]
        x = loc[mine].reshape(len(mine), 3 * k)
        # (compiled where it applies: poise._post_kernel; the world forces are not stored, the
        # support computes them from the local ones; the dual vectors are the kernel's multipliers
        # of the four balance rows, the cone rows' NaN: built only for the numpy methods)
        v, p_xy, p_up = _post_kernel.post_answers_y(oracle, d, q_all, x, ys[mine])
        # (the directions the answers were certified for, where they are the support's own: the
        # angles already in [0, 2 pi))
        th_m = th[mine]
        same = order != _coarse_kernel.MERGE_OUTSIDE
        # (and the merged order, where the kernel's is the stable merge's: the angles sorted, each
        # new one shared with no other answer, the old ones the support's)
        at = (mine, old[: n - len(mine)]) if order == _coarse_kernel.MERGE_STABLE else None
        support.add(th_m, _Batch(["optimal"] * len(mine), p_xy, p_up, None, ys[mine].copy(), v[:, : 3 * k]), 0,
                    dirs=d if same else None, at=at)
    return oracle, support


def _set_polish_shift(oracle, support, tol, xy=None) -> None:
    """The oracle's polish budget as the existing route sets it (``projection._POLISH_SHARE`` of
    the line budget ``tol * area / perimeter``, from the answers ``xy`` in angular order, or the
    support's), so that polishing an interior-point answer mixes with the answers' mean instead of
    paying for the friction-reserve program."""
    xy = support.xy if xy is None else xy
    n = len(xy)
    a_in = _polygon.area(xy) if n >= 3 else 0.0
    perim = projection._perimeter(xy) if n >= 2 else 0.0
    oracle.polish_shift = projection._POLISH_SHARE * (tol * a_in / perim if a_in > 0 and perim > 0 else 1e-2 * tol)


class _Arrays:
    """The kernel's answer arrays (capacity ``cap``; the first ``n`` rows in use, the others
    uninitialized: the kernel writes a row before it counts it)."""

    def __init__(self, cap: int, k: int):
        self.n = 0
        self.th = np.empty(cap)
        self.xy = np.empty((cap, 2))
        self.up = np.empty(cap)
        self.ys = np.empty((cap, 4))
        self.loc = np.empty((cap, k, 3))
        self.pat = np.empty((cap, k), dtype=np.int64)
        self.src = np.empty(cap, dtype=np.int64)

    def put(self, support: _Support, mu, src: int) -> None:
        """Append every answer of ``support`` (the kernel sorts them by angle)."""
        m = len(support.theta)
        if not m:
            return
        a, b = self.n, self.n + m
        if b > len(self.th):
            raise IndexError("fast path: answer arrays full")
        self.th[a:b] = support.theta
        self.xy[a:b] = support.xy
        self.up[a:b] = support.upper
        self.ys[a:b] = support.y[:, :4]
        loc = support.local.reshape(m, -1, 3)
        self.loc[a:b] = loc
        if support.mu is not None and np.array_equal(support.mu, mu):
            # (the states the support read off the same forces at the same thresholds)
            self.pat[a:b] = support.pattern
        else:
            self.pat[a:b] = contact_states_fast(loc, mu, LABEL_TOL_LIFT, LABEL_TOL_SLIDE)
        self.src[a:b] = src
        self.n = b


def _ask_clarabel(oracle, support: _Support, thetas) -> str:
    """Support answers for ``thetas`` by the oracle's interior-point solver, added to ``support``
    (the existing route's query, unseeded): ``"ok"``, ``"infeasible"`` where every query is
    infeasible, else ``"other"``."""
    thetas = np.asarray(thetas, dtype=float)
    batch = oracle.query_many(np.column_stack([np.cos(thetas), np.sin(thetas)]))
    if all(st == "infeasible" for st in batch.status):
        return "infeasible"
    if any(st != "optimal" for st in batch.status) or not np.isfinite(batch.y).all():
        return "other"
    support.add(thetas, batch, 0)
    return "ok"
