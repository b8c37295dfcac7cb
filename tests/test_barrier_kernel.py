"""The fast path's log-barrier support solver (poise._barrier_kernel) against independent
computations: its exact line search against the barrier evaluated along the line by numpy, the
start weight against the Newton decrement minimized over a grid, and the compiled functions
against the same functions run by Python (the oracle the compiled code must stay in step with)."""

import numpy as np
import pytest
from _barrier_cases import PY_FUNCS, c_rows, wide_newtons

from poise import _barrier_kernel as bk
from poise import _coarse_kernel

needs_kernel = pytest.mark.skipif(_coarse_kernel.kernel() is None, reason="numba missing or disabled")

_PY = PY_FUNCS


@pytest.fixture
def python_barrier(monkeypatch):
    """The module's functions calling one another as Python (the compiled ones are unaffected)."""
    for name, fn in _PY.items():
        monkeypatch.setattr(bk, name, fn)
    return bk


def _problems(n_dirs=4):
    """(c rows (k, 3), B (k, 4, 3), mu (k,), target (4,)) of support queries on wide stances."""
    return [(c_rows(nw, t), nw.bal_blocks, nw.mu, nw.target) for nw in wide_newtons(7)
            for t in np.linspace(0.2, 6.0, n_dirs)]


def _slacks(y, cq, B, mu):
    g = np.einsum("krj,r->kj", B, y) - cq
    return g[:, 2] ** 2 - mu**2 * (g[:, 0] ** 2 + g[:, 1] ** 2), g[:, 2]


def test_line_search_finds_the_barriers_minimum_along_the_step(python_barrier):
    """From a strictly feasible point along random steps: the returned step keeps every dual
    strictly inside its cone and its barrier value is the least of a fine grid over the feasible
    part of the line (within the grid's resolution), or, where the barrier falls without bound
    along the step, larger than 1."""
    rng = np.random.default_rng(1)
    seen = 0
    for cq, B, mu, target in _problems(2):
        y = np.empty(4)
        if not bk._phase1(cq, B, mu, y):
            continue
        for _ in range(3):
            step = rng.normal(size=4)
            t = float(rng.uniform(0.5, 50.0))
            def phi0(a, y=y, step=step, t=t, cq=cq, B=B, mu=mu, target=target):
                return t * target @ (y + a * step) - np.log(_slacks(y + a * step, cq, B, mu)[0]).sum()

            def feasible(al, y=y, step=step, cq=cq, B=B, mu=mu):
                s, gn = _slacks(y + al * step, cq, B, mu)
                return bool((s > 0).all() and (gn > 0).all())

            h = 1e-7
            grad0 = (phi0(h) - phi0(-h)) / (2 * h)
            if not (grad0 < 0):
                continue
            a = bk._line_min(y, step, cq, B, mu, target, t, -grad0)
            assert a > 0 and feasible(a)
            # (the barrier still falls at the step, and it is at least the damped step's decrease)
            da = a * 1e-7
            assert (phi0(a + da) - phi0(a - da)) / (2 * da) <= 1e-6 * abs(grad0)
            damped = 1.0 / (1.0 + np.sqrt(-grad0))
            assert phi0(a) <= min(phi0(damped), phi0(0.0)) + 1e-9 * abs(phi0(0.0))
            # against the least of a grid over the feasible part of the line (numpy bisection)
            hi = 1.0
            while feasible(hi) and hi < 1e6:
                hi *= 2
            lo = 0.0
            for _ in range(80):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
            if lo > 5e5:  # (unbounded along the step)
                assert a > 1.0
                continue
            vals = np.array([phi0(g) for g in np.linspace(0, lo, 4001)[1:-1]])
            # (convexity: phi(a) - min <= |phi'(a)| (x* - a), phi'(a) in [-0.05 dec, 0])
            assert phi0(a) <= vals.min() + 0.05 * -grad0 * lo + 1e-9 * abs(vals.min()) or a == lo
            seen += 1
    assert seen >= 20


def test_start_weight_minimizes_the_newton_decrement(python_barrier):
    """The start weight is the least of the Newton decrement ``(t a + b)^T H^-1 (t a + b)`` over t
    (a quadratic in t, checked against a grid), with ``b``, ``H`` the barrier's own by numpy."""
    seen = 0
    for cq, B, mu, target in _problems(2):
        y = np.empty(4)
        if not bk._phase1(cq, B, mu, y):
            continue
        g = np.einsum("krj,r->kj", B, y) - cq
        m2 = mu**2
        s = g[:, 2] ** 2 - m2 * (g[:, 0] ** 2 + g[:, 1] ** 2)
        ds = np.column_stack([-2 * m2 * g[:, 0], -2 * m2 * g[:, 1], 2 * g[:, 2]])  # (k, 3)
        d2 = np.zeros((len(mu), 3, 3))
        d2[:, 0, 0] = d2[:, 1, 1] = -2 * m2
        d2[:, 2, 2] = 2
        u = np.einsum("krj,kj->kr", B, ds) / s[:, None]
        b = -u.sum(axis=0)
        H = -np.einsum("kri,kij,kqj->rq", B, d2 / s[:, None, None], B) + u.T @ u
        t0 = bk._start_weight(y, cq, B, mu, target)
        def lam2(t, target=target, b=b, H=H):
            return (t * target + b) @ np.linalg.solve(H, t * target + b)

        ts = np.linspace(max(0.0, t0 - 1.0), t0 + 1.0, 2001)
        assert lam2(t0) <= min(lam2(tt) for tt in ts) * (1 + 1e-9) + 1e-12
        seen += 1
    assert seen >= 10


@needs_kernel
def test_compiled_barrier_matches_the_python_one(monkeypatch):
    """Phase I and the barrier to the seed gap, compiled and as Python: the same verdicts, the same
    strictly feasible multipliers and bound (to round-off), and primal forces that balance."""
    _coarse_kernel.kernel()
    probs = _problems()
    compiled = []
    for cq, B, mu, target in probs:  # (compiled first: the dispatchers compile on their first call)
        y = np.empty(4)
        f = np.empty((len(mu), 3))
        ok1 = _coarse_kernel._p1j(cq, B, mu, y)
        y1 = y.copy()
        ok2 = ok1 and _coarse_kernel._bj(y, cq, B, mu, target, 1e-7, f, False)
        compiled.append((ok1, y1, ok2, y, f))
    for name, fn in _PY.items():
        monkeypatch.setattr(bk, name, fn)
    seen = 0
    for (cq, B, mu, target), (ok1, y1, ok2, y_c, f_c) in zip(probs, compiled):
        k = len(mu)
        y_p = np.empty(4)
        assert bk._phase1(cq, B, mu, y_p) == ok1
        if not ok1:
            continue
        np.testing.assert_allclose(y1, y_p, rtol=1e-7, atol=1e-9)
        f_p = np.empty((k, 3))
        assert bk._barrier(y_p, cq, B, mu, target, 1e-7, f_p, False) == ok2
        if not ok2:
            continue
        seen += 1
        assert abs(y_c[2] - y_p[2]) <= 1e-8 * max(1.0, abs(y_p[2]))
        for y in (y_c, y_p):
            s, gn = _slacks(y, cq, B, mu)
            assert (s > 0).all() and (gn > 0).all()
        for y, f in ((y_c, f_c), (y_p, f_p)):
            assert np.abs(np.einsum("krj,kj->r", B, f) - target).max() < 1e-10
            # weak duality: the bound is at least the primal value of the forces, within the gap
            assert -1e-9 <= y[2] - float((cq * f).sum()) <= k * 1e-7 * bk.GAP_FALLBACK_FACTOR
    assert seen >= 20


@needs_kernel
def test_feasibility_test_is_where_the_barrier_is_finite():
    """``_feasible`` (no logarithms) is True exactly where ``_barrier_value`` is below inf, on points
    inside, outside and on the boundary of the dual cones (and at non-finite points), compiled and
    as Python."""
    _coarse_kernel.kernel()
    rng = np.random.default_rng(3)
    seen = {True: 0, False: 0}
    for cq, B, mu, target in _problems(2):
        y = np.empty(4)
        if not bk._phase1(cq, B, mu, y):
            continue
        for _ in range(40):
            trial = y + rng.normal(size=4) * 10.0 ** rng.uniform(-6, 1)
            if rng.random() < 0.05:
                trial[rng.integers(4)] = rng.choice([np.inf, -np.inf, np.nan])
            want = bk._barrier_value(trial, cq, B, mu, target, 1.0) < np.inf
            assert bk._feasible(trial, cq, B, mu) == want
            assert bk._fsj(trial, cq, B, mu) == want
            seen[bool(want)] += 1
    assert seen[True] > 20 and seen[False] > 20
