"""The barrier kernel's Newton systems (poise._barrier_kernel: ``_system``, ``_solve_2``,
``_forces``) against independent computations: the gradient and Hessian of the dual barrier by
numpy (the per-contact formula summed with einsum, and central differences of the barrier's
value), the two-right-hand-side elimination against ``numpy.linalg.solve`` and the one-sided
elimination, the primal forces of a given step against the recovery that assembles its own
system and the balance rows; compiled and as Python."""

import numpy as np
import pytest
from _barrier_cases import PY_FUNCS, c_rows, wide_newtons

from poise import _barrier_kernel as bk
from poise import _coarse_kernel

needs_kernel = pytest.mark.skipif(_coarse_kernel.kernel() is None, reason="numba missing or disabled")


def _points():
    """(y, c rows, B, mu, target) at strictly dual-feasible points of wide stances' support
    queries: phase I's point and two points along the way to the optimum."""
    out = []
    for nw in wide_newtons(5):
        for theta in (0.4, 2.5, 4.9):
            cq = c_rows(nw, theta)
            B, mu, target = nw.bal_blocks, nw.mu, nw.target
            y = np.empty(4)
            if not bk._phase1(cq, B, mu, y):
                continue
            out.append((y.copy(), cq, B, mu, target))
            f = np.empty((len(mu), 3))
            for gap in (1.0, 1e-4):
                y2 = y.copy()
                if bk._barrier(y2, cq, B, mu, target, gap, f, False):
                    out.append((y2, cq, B, mu, target))
    return out


def _numpy_system(y, cq, B, mu, target, t):
    """The barrier's gradient and Hessian by numpy: ``t target - sum_i B_i grad(s_i) / s_i`` and
    ``sum_i B_i (-hess(s_i) / s_i + grad(s_i) grad(s_i)^T / s_i^2) B_i^T``."""
    g = np.einsum("krj,r->kj", B, y) - cq
    m2 = mu**2
    s = g[:, 2] ** 2 - m2 * (g[:, 0] ** 2 + g[:, 1] ** 2)
    ds = np.stack([-2 * m2 * g[:, 0], -2 * m2 * g[:, 1], 2 * g[:, 2]], axis=1)
    d2 = np.zeros((len(mu), 3, 3))
    d2[:, 0, 0] = d2[:, 1, 1] = -2 * m2
    d2[:, 2, 2] = 2
    u = np.einsum("krj,kj->kr", B, ds) / s[:, None]
    grad = t * target - u.sum(axis=0)
    hess = -np.einsum("kri,kij,kqj->rq", B, d2 / s[:, None, None], B) + u.T @ u
    return grad, hess


def _check_system(sysj, points):
    seen = 0
    for y, cq, B, mu, target in points:
        t = 7.0
        grad = np.empty(4)
        hess = np.empty((4, 4))
        sysj(y, cq, B, mu, target, t, grad, hess, np.empty(4))
        g_np, h_np = _numpy_system(y, cq, B, mu, target, t)
        scale = np.abs(h_np).max()
        np.testing.assert_allclose(grad, g_np, rtol=1e-9, atol=1e-9 * np.abs(g_np).max())
        np.testing.assert_allclose(hess, h_np, rtol=1e-9, atol=1e-9 * scale)
        assert np.array_equal(hess, hess.T)
        # the gradient is the barrier value's derivative (central differences inside the Dikin
        # ellipsoid, h = 1e-4 / sqrt(H_rr), so that every probe stays inside the cones; their error
        # is a small share of the gradient's natural size there, sqrt(H_rr))
        # (self-concordance bounds the truncation error by about H_rr^(3/2) h^2; the rounding of
        # the barrier's value adds about 1e-13 |value| / h)
        for r in range(4):
            h = min(1e-4 / np.sqrt(h_np[r, r]), 1e-4 * max(1.0, abs(y[r])))
            e = np.zeros(4)
            e[r] = h
            hi = bk._barrier_value(y + e, cq, B, mu, target, t)
            lo = bk._barrier_value(y - e, cq, B, mu, target, t)
            assert np.isfinite(hi) and np.isfinite(lo)
            fd = (hi - lo) / (2 * h)
            err = 1e-5 * np.sqrt(h_np[r, r]) + 1e-6 * abs(grad[r]) + 1e-13 * max(abs(hi), abs(lo), 1.0) / h
            assert abs(fd - grad[r]) <= err
        seen += 1
    assert seen >= 15


def test_system_is_the_barriers_gradient_and_hessian(monkeypatch):
    """``_system`` (as Python) against numpy's per-contact formula and central differences."""
    for name, fn in PY_FUNCS.items():
        monkeypatch.setattr(bk, name, fn)
    _check_system(bk._system, _points())


@needs_kernel
def test_compiled_system_is_the_barriers_gradient_and_hessian():
    """The compiled ``_system`` against numpy's per-contact formula and central differences."""
    _coarse_kernel.kernel()
    _check_system(bk._sysj, _points())


def _check_solve_2(solve_2, solve_n):
    rng = np.random.default_rng(2)
    for n in (3, 4, 5):
        for _ in range(30):
            h = rng.normal(size=(n, n))
            if rng.random() < 0.5:
                h = h @ h.T + 1e-3 * np.eye(n)  # (symmetric positive definite, as the barrier's)
            a = rng.normal(size=n)
            b = rng.normal(size=n)
            o1 = np.empty(n)
            o2 = np.empty(n)
            assert solve_2(h.copy(), a.copy(), b.copy(), o1, o2, n)
            np.testing.assert_allclose(h @ o1, a, rtol=1e-8, atol=1e-8 * np.abs(h).max() * np.abs(o1).max())
            np.testing.assert_allclose(h @ o2, b, rtol=1e-8, atol=1e-8 * np.abs(h).max() * np.abs(o2).max())
            o_one = np.empty(n)
            assert solve_n(h.copy(), a.copy(), o_one, n)
            assert np.array_equal(o1, o_one)  # (the same elimination, bit for bit)
        sing = np.ones((n, n))
        sing[:, 0] = 0.0
        assert not solve_2(sing, np.ones(n), np.ones(n), np.empty(n), np.empty(n), n)


def test_two_sided_solve_matches_numpy_and_the_one_sided_elimination():
    """``_solve_2`` (as Python): both solutions solve their systems, the first bit for bit
    ``_solve_n``'s; a singular matrix is refused."""
    _check_solve_2(bk._solve_2, bk._solve_n)


@needs_kernel
def test_compiled_two_sided_solve_matches_numpy_and_the_one_sided_elimination():
    """The compiled ``_solve_2``, as its Python test."""
    _coarse_kernel.kernel()
    _check_solve_2(bk._solve_2j, bk._solve_nj)


def _check_forces(frc, rec, sysj, solve_n, points):
    seen = 0
    for y, cq, B, mu, target in points:
        k = len(mu)
        t = 50.0
        grad = np.empty(4)
        hess = np.empty((4, 4))
        sysj(y, cq, B, mu, target, t, grad, hess, np.empty(4))
        h_np = hess.copy()
        step = np.empty(4)
        assert solve_n(hess, -grad, step, 4)
        f1 = np.empty((k, 3))
        f2 = np.empty((k, 3))
        assert frc(y, cq, B, mu, t, step, f1)
        assert rec(y, cq, B, mu, target, t, f2)
        assert np.array_equal(f1, f2)  # (the same step: bit for bit)
        # the Newton equations are the balance rows: the forces balance the weight (to the
        # step's rounding, scaled by the Hessian's condition number)
        cond = np.linalg.cond(h_np)
        assert np.abs(np.einsum("krj,kj->r", B, f1) - target).max() < 1e-8 + 1e-15 * cond
        seen += 1
    assert seen >= 15


def test_forces_of_a_step_are_the_recoverys(monkeypatch):
    """``_forces`` of the Newton step equal ``_recover``'s (which assembles and solves its own
    system) bit for bit, and balance the weight (as Python)."""
    for name, fn in PY_FUNCS.items():
        monkeypatch.setattr(bk, name, fn)
    _check_forces(bk._forces, bk._recover, bk._system, bk._solve_n, _points())


@needs_kernel
def test_compiled_forces_of_a_step_are_the_recoverys():
    """The compiled ``_forces`` and ``_recover``, as their Python test."""
    _coarse_kernel.kernel()
    _check_forces(bk._frcj, bk._recj, bk._sysj, bk._solve_nj, _points())
