"""Regression tests for the slow stances of issue 11 (the wide distribution of
:func:`poise.testing.random_wide_tripod`): each cause of the Newton failures that were fixed is
exercised on a stance that hit it, and the boundary is checked against independent computations
(eq. 1 at every point's forces, and the certified numerical region); never timing.

Causes (see :mod:`poise.boundary._sss_trace`):

- *long arcs*: the coarse level's cubic guess over an arc turning by most of pi or more landed
  Newton on the non-physical roots (a force magnitude < 0); the nodes are now walked by
  continuation (``coarse_continuation``);
- *sharp bends inside an arc* (a dual nearly vanishing): dense points off Newton's basin are
  reached by continuation from their coarse node (``dense_continuation``);
- *arc ends*: one Newton step per dense point was not enough near an arc's end (up to four now);
- *the single loop*: traced as one arc from its seed round to itself; the second pass reuses the
  first's seed (one conic program per region).
"""

import numpy as np
import pytest
from test_boundary_assemble import NUM_TOL, _check_forces, _dist_to_polygon, compare_to_numeric

import poise
from poise.boundary import _kernels, analytic_region, fallback_counts
from poise.boundary import _sss_trace as ST
from poise.testing import random_wide_tripod

needs_numba = pytest.mark.skipif(_kernels.kernel() is None, reason="needs numba (the 'fast' extra)")

#: bench_wide.py's tripod i is random_wide_tripod(default_rng([11, 3, i])); these hit the causes
LONG_ARC = (8, 16, 21)
#: (on the compiled route the long arcs' coarse levels are walked by continuation from the start,
#: ``_sss_trace._WALK_SPAN``: the coarse fallback does not run on LONG_ARC there)
#: 33 and 35 left SHARP_BEND with the coarse nodes added where the dense counts jump
#: (``_sss_trace._uneven``: the cubics round the bend are good guesses now); 21 and 54 joined it
#: with the walked coarse levels (their coarse states, solved to the provisional residual along
#: another path, differ in the last digits: a few dense points by the bend miss the plain steps)
SHARP_BEND = (8, 21, 54)
#: ... on the numpy route (POISE_NUMBA=0), whose dense guesses are not the compiled route's linked
#: ones, the rescue runs on 8 and 21 (of the stances here)
SHARP_BEND_NUMPY = (8, 21)
#: were SHARP_BEND: the dense level's linked guesses reach every point there without the rescue now
#: (54 and 58 since the dense points are spread by the curvature, _sss_trace._node_density_np)
FORMER_SHARP_BEND = (33, 35, 39, 49, 58)
ARC_ENDS = (3, 14, 17)
#: a refinement level inside an arc whose new points miss Newton's basin (a sharp bend the dense
#: level under-sampled): reached by continuation from their interval's start
#: (``refine_continuation``), no longer by the damped numpy Newton (5 points on 374 before)
REFINE_BEND = (374,)
LOOP = (7,)
EMPTY = (4, 9)  # no linear piece and no loop: the seed's conic program proves it


def _stance(i):
    return random_wide_tripod(np.random.default_rng([11, 3, i]))


def _run(c, **kw):
    fallback_counts(reset=True)
    r = analytic_region(c, tol=1e-7, **kw)
    return r, fallback_counts(reset=True)


def _check(c, r):
    _check_forces(c, r)
    rn = poise.region(c, method="numeric", tol=NUM_TOL)
    compare_to_numeric(c, r, rn, tol=1e-7)


@pytest.mark.parametrize("i", sorted(set(LONG_ARC + SHARP_BEND + FORMER_SHARP_BEND + ARC_ENDS + LOOP + EMPTY + REFINE_BEND)))
def test_slow_stances_are_right(i):
    c = _stance(i)
    r, counts = _run(c)
    _check(c, r)
    if i in LONG_ARC:
        if _kernels.kernel() is None:
            assert counts.get("coarse_continuation", 0) >= 1
        else:
            assert counts.get("coarse_continuation", 0) == 0  # (walked: the cause is gone)
    if i in (SHARP_BEND if _kernels.kernel() is not None else SHARP_BEND_NUMPY):
        assert counts.get("dense_continuation", 0) >= 1
    if i in LOOP:
        assert [p.type for p in r.pieces] == ["SSS"]
        assert counts.get("loop_conic_seed", 0) == 1  # the second pass reuses the first's seed
        assert counts.get("loop_seed_damped", 0) == 0  # plain Newton from the conic dual sufficed
    if i in EMPTY:
        assert r.status == "empty"
    if i in REFINE_BEND and _kernels.kernel() is not None:
        assert counts.get("refine_continuation", 0) >= 1
        assert counts.get("damped_newton", 0) == 0, counts
    if _kernels.kernel() is not None:
        # the causes are fixed, not papered over by the damped numpy fallback (which ran on up to
        # a third of an arc's points before); it may still finish a point at an arc's very end,
        # where a vanishing dual limits the residual round-off can reach
        assert counts.get("damped_newton_points", 0) <= 2, counts


@pytest.mark.parametrize("i", (8, 7, 39))
def test_numpy_route_gives_the_same_boundary(i, numpy_only):
    c = _stance(i)
    r, _ = _run(c)
    _check_forces(c, r)
    assert _kernels.kernel() is None
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(_kernels._STATE, "tried", False)
        mp.setitem(_kernels._STATE, "kernel", None)
        ref = analytic_region(c, tol=1e-7)
    size = float(np.ptp(ref.inner, axis=0).max())
    # both are within 1e-7 of the size of the same convex region, each between its own polygons
    assert _dist_to_polygon(ref.outer, r.inner).max() <= 1e-9 * c.scale
    assert _dist_to_polygon(r.outer, ref.inner).max() <= 1e-9 * c.scale
    assert abs(r.area - ref.area) <= 4e-7 * size * size


@needs_numba
def test_compiled_continuation_matches_numpy_loop(monkeypatch):
    """:func:`_kernels._sss_continue` against the same loop on numpy batches of one point."""
    from poise.boundary import sss as S

    c = _stance(21)  # (a stance whose dense level still needs the rescue, which continues)
    got = []
    real = ST._continue

    def spy(geom, t0, y0, d0, theta, **kw):
        out = real(geom, t0, y0, d0, theta, **kw)
        got.append((geom, t0, y0, d0, theta, kw, out))
        return out

    monkeypatch.setattr(ST, "_continue", spy)
    analytic_region(c, tol=1e-7)
    assert got
    geom, t0, y0, d0, theta, kw, _ = got[0]
    # (the first continuation may be a walked coarse level, to a provisional residual: both loops
    # are compared on its inputs at the rescue's settings)
    y, ok, lam, u, dy, pres = real(geom, t0, y0, d0, theta, iters=20, ftol=1e-13)
    monkeypatch.setitem(_kernels._STATE, "tried", True)
    monkeypatch.setitem(_kernels._STATE, "kernel", None)
    yr, okr, lamr, ur, dyr, presr = real(geom, t0, y0, d0, theta, iters=20, ftol=1e-13)
    assert ok.all() and okr.all()
    # each node is the unique KKT point with lambda > 0 at its normal: the same state, whichever
    # path led there (up to the two runs' residuals, amplified by the Jacobian's conditioning)
    scale = np.abs(yr).max()
    assert np.abs(y - yr).max() <= 1e-6 * scale
    assert (lam > 0).all() and np.abs(lam - lamr).max() <= 1e-6 * np.abs(lamr).max()
    # and every node solves the four SSS equations (an independent evaluation)
    F = S._eval(geom, theta, yr)[0]
    assert np.abs(F).max() <= 1e-12


@needs_numba
@pytest.mark.parametrize("i", LONG_ARC)
def test_long_arcs_batched_still_take_the_coarse_fallback(i, monkeypatch):
    """With the compiled route's coarse walk off (every coarse level one batch from the cubic of the
    arc's ends, as before), the long arcs still need the coarse fallback, and it still gives the
    right boundary: the fallback stays exercised and correct though it rarely runs."""
    monkeypatch.setattr(ST, "_WALK_SPAN", np.inf)
    c = _stance(i)
    r, counts = _run(c)
    _check(c, r)
    assert counts.get("coarse_continuation", 0) >= 1


@pytest.mark.parametrize("i", LOOP)
def test_loop_seed_plain_newton_matches_damped(i):
    """The single loop's seed: plain Newton from the conic program's dual (``_sss_loop``) lands on
    the state the damped :func:`newton` finds from the same dual (the support point at that normal)."""
    from poise.boundary import _compact, _sss_newton
    from poise.boundary._sss_local import seed_dual

    geom = _compact.scaled_geometry(_stance(i))[0]
    y0 = seed_dual(geom, 0.0)
    yp, okp = _sss_newton._batch(geom, np.array([0.0]), y0[None, :], iters=12, ftol=1e-13, slopes=False)[:2]
    yd, okd = _sss_newton.newton(geom, np.array([0.0]), y0[None, :], iters=40)
    assert okp[0] and okd[0]
    assert np.abs(yp - yd).max() <= 1e-9 * (1.0 + np.abs(yd).max())
    # and it is a support point: its forces balance unit weight (eq. 4a-4b) to round-off
    xy, f = _sss_newton.primal(geom, np.array([0.0]), yp)
    assert np.abs(f[0].sum(axis=0) - [0.0, 0.0, 1.0]).max() <= 1e-10
