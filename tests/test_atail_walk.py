"""The compiled walk :func:`poise.boundary._kernels._sss_continue` reuses one set of outputs and work
arrays for its per-node Newton calls (:func:`._kernels._sss_newton_into`): checked against a walk
written out here, whose every Newton call is a fresh :func:`._kernels._sss_newton` (own arrays), on
the coarse walks of real arcs and on walks whose long steps fail and are halved (where a stale slope
or flag left in a reused array would change the path)."""

import math

import numpy as np
import pytest

from poise.boundary import _kernels, _sss_trace, analytic_region
from poise.testing import random_wide_tripod

NOLINK = np.zeros(0, dtype=np.int64)


def _walks(n=12):
    """``(geom, t0, y0, d0, theta, iters, ftol)`` of the sequential walks the analytic route makes on
    ``n`` wide tripods (coarse levels of long arcs, rescued dense points)."""
    got = []
    orig = _sss_trace._continue

    def rec(geom, t0, y0, d0, theta, *, iters, ftol, **kw):
        got.append((geom, float(t0), np.array(y0, dtype=float), np.array(d0, dtype=float),
                    np.array(theta, dtype=float), iters, ftol))
        return orig(geom, t0, y0, d0, theta, iters=iters, ftol=ftol, **kw)

    _sss_trace._continue = rec
    try:
        for i in range(n):
            analytic_region(random_wide_tripod(np.random.default_rng([11, 3, i])), tol=1e-1)
    finally:
        _sss_trace._continue = orig
    return got


def _reference(newton, geom, t0, y0, d0, theta, iters, ftol, max_halvings=12):
    """The walk of :func:`._kernels._sss_continue`'s docstring: tangent predictor, Newton corrector,
    a failed step halved (at most ``max_halvings`` times in a row), a converged one doubled."""
    m = len(theta)
    y_out = np.full((m, 4), np.nan)
    ok_out = np.zeros(m, dtype=bool)
    dy_out = np.full((m, 4), np.nan)
    lam_out = np.full((3, m), np.nan)
    t, y, d = t0, y0.copy(), d0.copy()
    calls = 0
    for j in range(m):
        tj = float(theta[j])
        h, fails, reached = tj - t, 0, False
        while fails <= max_halvings:
            tt = t + h
            if (h > 0 and tt > tj) or (h < 0 and tt < tj) or h == 0:
                tt = tj
            g = (y + (tt - t) * d)[None, :]
            calls += 1
            yy, ok, lam, u, dy, pr = newton(geom.X, geom.N, geom.S, geom.T, geom.mu, np.array([tt]), g, iters, ftol,
                                            True, NOLINK)
            if not (ok[0] and all(math.isfinite(v) for v in dy[0])):
                h *= 0.5
                fails += 1
                continue
            fails, t, y, d = 0, tt, yy[0].copy(), dy[0].copy()
            if tt == tj:
                y_out[j], dy_out[j], ok_out[j], lam_out[:, j] = y, d, True, lam[:, 0]
                reached = True
                break
            h *= 2.0
        if not reached:
            break
    return y_out, ok_out, lam_out, dy_out, calls


def _kernel_and_newton():
    if _kernels.kernel() is not None:
        return _kernels.continuation(), _kernels._newton_jit
    # (no numba: the same functions, plain Python)
    return _kernels._sss_continue, _kernels._sss_newton


def _check(cont, newton, geom, t0, y0, d0, theta, iters, ftol):
    y, ok, lam, u, dy, pres = cont(geom.X, geom.N, geom.S, geom.T, geom.mu, t0, y0, d0, theta, iters, ftol, 12)
    ry, rok, rlam, rdy, calls = _reference(newton, geom, t0, y0, d0, theta, iters, ftol)
    np.testing.assert_array_equal(ok, rok)
    np.testing.assert_array_equal(y[ok], ry[ok])
    np.testing.assert_array_equal(dy[ok], rdy[ok])
    np.testing.assert_array_equal(lam[:, ok], rlam[:, ok])
    return int(ok.sum()), calls


@pytest.fixture(scope="module")
def walks():
    compiled = _kernels.kernel() is not None  # (loaded first: else the route loads it when it likes)
    w = _walks()
    # (the compiled route walks the coarse level of a long arc, 47 nodes; the numpy route only the
    # coarse nodes and dense points its batches miss)
    assert any(len(x[4]) >= (40 if compiled else 1) for x in w)
    return w


def test_walks_of_the_route_match_fresh_newton_calls(walks):
    cont, newton = _kernel_and_newton()
    reached = 0
    for geom, t0, y0, d0, theta, iters, ftol in walks[:6]:
        reached += _check(cont, newton, geom, t0, y0, d0, np.ascontiguousarray(theta), iters, ftol)[0]
    assert reached >= 1 + 39 * (_kernels.kernel() is not None)


def test_halved_steps_match_fresh_newton_calls(walks):
    """One long jump to each walk's last node and back to its first: the first tries fail (the
    tangent predictor is far off over most of an arc), are halved, then doubled again."""
    cont, newton = _kernel_and_newton()
    long = sorted(walks, key=lambda w: -len(w[4]))[:3]
    assert long
    halved = 0
    for geom, t0, y0, d0, theta, iters, ftol in long:
        th = np.array([theta[-1], theta[0]])
        reached, calls = _check(cont, newton, geom, t0, y0, d0, th, iters, ftol)
        assert reached >= 1
        halved += calls > 2  # (more Newton calls than nodes: some steps failed and were halved)
    assert halved
