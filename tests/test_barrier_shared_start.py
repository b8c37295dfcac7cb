"""The fast path's shared barrier start (poise._barrier_kernel._scaled_start): one phase I per
stance for the zero objective, scaled to each direction, checked against the dual cones by numpy,
against the least power-of-two scale, and by the barrier's answer from it against the answer from
the direction's own phase I."""

import numpy as np
import pytest
from _barrier_cases import PY_FUNCS, c_rows, wide_newtons

from poise import _barrier_kernel as bk
from poise import _coarse_kernel

needs_kernel = pytest.mark.skipif(_coarse_kernel.kernel() is None, reason="numba missing or disabled")

_PY = PY_FUNCS


def _stances():
    """Per wide stance: (B (k, 4, 3), mu (k,), target (4,), [c rows (k, 3) of 8 directions])."""
    return [(nw.bal_blocks, nw.mu, nw.target, [c_rows(nw, t) for t in np.arange(8) * np.pi / 4 + 0.1])
            for nw in wide_newtons(5)]


def _inside(y, cq, B, mu):
    """Whether every ``B_i^T y - c_i`` is strictly inside its dual cone (numpy)."""
    g = np.einsum("krj,r->kj", B, y) - cq
    return bool((g[:, 2] > 0).all() and (g[:, 2] ** 2 - mu**2 * (g[:, 0] ** 2 + g[:, 1] ** 2) > 0).all())


def _check(stances, scaled):
    seen = 0
    for B, mu, target, cqs in stances:
        k = len(mu)
        y0 = np.zeros(4)
        state = np.zeros(1, dtype=np.int64)
        first = None
        base = None
        for cq in cqs:
            y = np.empty(4)
            ok = scaled(cq, B, mu, y0, state, np.zeros(4), False, y)
            assert state[0] in (1, -1)
            if state[0] < 0:
                assert not ok
                continue
            # the shared point: strictly inside for the zero objective, found once
            assert _inside(y0, np.zeros((k, 3)), B, mu)
            if first is None:
                first = y0.copy()
            np.testing.assert_array_equal(y0, first)
            assert ok
            assert _inside(y, cq, B, mu)
            lam = float(y @ y0 / (y0 @ y0))
            np.testing.assert_allclose(y, lam * y0, rtol=1e-12, atol=0)
            # the least power of two (from 1) that is feasible, times the margin
            lam_min = lam / bk.SCALE_MARGIN
            assert np.log2(lam_min) == pytest.approx(round(np.log2(lam_min)), abs=1e-9)
            assert _inside(lam_min * y0, cq, B, mu)
            assert lam_min == 1.0 or not _inside(0.5 * lam_min * y0, cq, B, mu)
            if base is not None:
                # from the last direction's barrier answer: base + the margin times the least
                # power of two from 1/1024, strictly inside (or, if none is found, as without it)
                yw = np.empty(4)
                assert scaled(cq, B, mu, y0, state, base, True, yw)
                assert _inside(yw, cq, B, mu)
                lw = float((yw - base) @ y0 / (y0 @ y0)) / bk.SCALE_MARGIN
                if np.allclose(yw - base, bk.SCALE_MARGIN * lw * y0, rtol=1e-9, atol=1e-12):
                    assert np.log2(lw) == pytest.approx(round(np.log2(lw)), abs=1e-6) and lw * 1024 > 1 - 1e-9
                    assert _inside(base + lw * y0, cq, B, mu)
                    assert abs(lw * 1024 - 1) < 1e-9 or not _inside(base + 0.5 * lw * y0, cq, B, mu)
                else:
                    np.testing.assert_allclose(yw, y, rtol=1e-12)
            # the barrier from it: the same bound as from the direction's own phase I
            y_p = np.empty(4)
            assert bk._p1j(cq, B, mu, y_p)
            f_s = np.empty((k, 3))
            f_p = np.empty((k, 3))
            ok_s = bk._bj(y, cq, B, mu, target, 1e-7, f_s, False)
            ok_p = bk._bj(y_p, cq, B, mu, target, 1e-7, f_p, False)
            if ok_s and ok_p:
                assert _inside(y, cq, B, mu)
                # both bound the same support value from above within their duality gaps
                assert abs(y[2] - y_p[2]) <= 2 * k * 1e-7 * bk.GAP_FALLBACK_FACTOR
                assert np.abs(np.einsum("krj,kj->r", B, f_s) - target).max() < 1e-10
                assert -1e-9 <= y[2] - float((cq * f_s).sum())
                base = y.copy()
                seen += 1
    return seen


def test_scaled_start_python(monkeypatch):
    for name, fn in _PY.items():
        monkeypatch.setattr(bk, name, fn)
    assert _check(_stances(), bk._scaled_start) >= 30


@needs_kernel
def test_scaled_start_compiled_matches_python(monkeypatch):
    """The compiled start, and the same multipliers as the Python one."""
    _coarse_kernel.kernel()
    stances = _stances()
    assert _check(stances, _coarse_kernel._ssj) >= 30
    outs = []
    for B, mu, _target, cqs in stances:
        y0, state, y = np.zeros(4), np.zeros(1, dtype=np.int64), np.empty(4)
        outs.append((_coarse_kernel._ssj(cqs[3], B, mu, y0, state, np.zeros(4), False, y), y.copy()))
    for name, fn in _PY.items():
        monkeypatch.setattr(bk, name, fn)
    for (B, mu, _target, cqs), (ok_c, y_c) in zip(stances, outs):
        y0, state, y = np.zeros(4), np.zeros(1, dtype=np.int64), np.empty(4)
        assert bk._scaled_start(cqs[3], B, mu, y0, state, np.zeros(4), False, y) == ok_c
        if ok_c:
            np.testing.assert_allclose(y, y_c, rtol=1e-7, atol=1e-9)


def test_no_shared_point_means_no_start():
    """Where the stance has no shared point (state -1) the start declines, untouched."""
    B, mu, _target, cqs = _stances()[0]
    y0, y = np.full(4, 7.0), np.full(4, 3.0)
    state = np.array([-1], dtype=np.int64)
    assert not bk._scaled_start(cqs[0], B, mu, y0, state, np.zeros(4), True, y)
    assert (y == 3.0).all() and (y0 == 7.0).all() and state[0] == -1
