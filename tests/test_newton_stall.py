"""The Newton kernel's stall test (``stall_from``, :data:`poise._newton_kernel.STALL_RATIO`), as
the coarse fast path's kernel uses it, against independent computations: every answer it accepts
is certified optimal by a numpy KKT check (balance rows, primal and dual cones, zero duality gap),
it agrees with the answer of the unstopped iteration where both are accepted, the test is off by
default (the existing route's iteration is unchanged), and it does stop some attempts."""

import numpy as np
import pytest

from poise import _coarse, _coarse_kernel, _newton_kernel
from poise.testing import random_wide_stance

needs_kernel = pytest.mark.skipif(_coarse_kernel.kernel() is None, reason="numba missing or disabled")


def _recorded_newton_calls(monkeypatch, ks=(4, 8, 12), n=6):
    """The Newton kernel's calls of the coarse kernel at tol 1e-2 on wide stances (recorded by
    re-running :func:`poise._coarse_kernel.coarse_refine` as Python on the compiled kernel's
    arguments), each as the tuple of its arguments without ``stall_from``."""
    real = _coarse_kernel.kernel()
    kernel_args = []

    def record_kernel(*a):
        kernel_args.append([x.copy() if isinstance(x, np.ndarray) else x for x in a])
        return real(*a)

    monkeypatch.setattr(_coarse, "_kernel", lambda: record_kernel)
    import poise

    for k in ks:
        for i in range(n):
            poise.region(random_wide_stance(np.random.default_rng([5, k, i]), k), method="numeric", tol=1e-2)
    monkeypatch.undo()
    nm = _coarse_kernel._nm
    calls = []

    def record_newton(*a):
        calls.append(tuple(x.copy() if isinstance(x, np.ndarray) else x for x in a[:19]))
        return nm(*a)

    monkeypatch.setattr(_coarse_kernel, "_nm", record_newton)
    for a in kernel_args:
        _coarse_kernel.coarse_refine(*a)
    monkeypatch.undo()
    return calls


def _run(call, *extra):
    a = list(call)
    n, k = a[0].shape[0], a[1].shape[2]
    y, v, ok = np.zeros((n, 4)), np.zeros((n, k, 3)), np.zeros(n, dtype=np.bool_)
    a[16], a[17], a[18] = y, v, ok
    _newton_kernel.kernel()(*a, *extra)
    return y, v, ok


def _kkt_gap(call, q, y, v):
    """Numpy certificate of query ``q``'s answer: the worst of the balance residual, the primal and
    dual cone violations, and the duality gap ``target . y - sum_i c_i . v_i`` (all zero at an
    optimum of ``max sum c_i . v_i`` s.t. ``sum_i B_i v_i = target``, ``mu v_n >= |v_t|``)."""
    dirs, B, psi, fz, shift, mu, target = call[0], call[4], call[5], call[6], call[7], call[8], call[9]
    d = dirs[q]
    c = d[0] * psi[:, 0, :] + d[1] * psi[:, 1, :] - (d @ shift) * fz
    balance = np.einsum("krj,kj->r", B, v) - target
    g = np.einsum("krj,r->kj", B, y) - c
    primal = np.hypot(v[:, 0], v[:, 1]) - mu * v[:, 2]
    dual = mu * np.hypot(g[:, 0], g[:, 1]) - g[:, 2]
    gap = target @ y - np.sum(c * v)
    return max(np.abs(balance).max(), primal.max(), dual.max(), abs(gap))


@needs_kernel
def test_stalled_newton_keeps_only_certified_optima(monkeypatch):
    calls = _recorded_newton_calls(monkeypatch)
    assert len(calls) > 50
    n_ok = n_both = n_changed = 0
    for call in calls:
        y0, v0, ok0 = _run(call)  # (stall_from omitted: the existing route's iteration)
        yz, vz, okz = _run(call, 0)
        y1, v1, ok1 = _run(call, 10)
        # off by default: omitted and 0 are the same iteration, to the bit
        assert np.array_equal(ok0, okz) and np.array_equal(y0, yz) and np.array_equal(v0, vz)
        for q in range(len(ok1)):
            if not ok1[q]:
                n_changed += not np.array_equal(y1[q], y0[q])
                continue
            n_ok += 1
            assert _kkt_gap(call, q, y1[q], v1[q]) < 1e-9
            if ok0[q]:
                n_both += 1
                np.testing.assert_allclose(v1[q], v0[q], atol=1e-8)
    assert n_ok > 0.5 * sum(c[0].shape[0] for c in calls) - 1
    assert n_both > 0.9 * n_ok
    # the test fires: some attempts stop earlier (their last iterates differ from the unstopped ones)
    assert n_changed > 0
