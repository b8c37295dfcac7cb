"""The compiled per-region setup steps (issue 11, numeric region at tol 1e-2) give numpy's numbers.

Each compiled helper (:mod:`poise._start_kernel`: the force model's arrays, the a-priori force
bound, the spread test, the start's gap directions; :mod:`poise._polygon_kernel`: the exact
polygons' surrounding steps) is compared bit for bit with the numpy route it replaces, which runs
when the helper is unset (as before the kernels are loaded, or under ``POISE_NUMBA=0``).
"""

from __future__ import annotations

import numpy as np
import pytest

import poise
from poise import _conic, _oracle, _polygon_kernel, _start, _start_kernel, projection
from poise.testing import random_wide_stance, random_wide_tripod

pytestmark = pytest.mark.skipif(not poise.load_kernels(), reason="needs the compiled kernels (numba)")


def _stances():
    out = [random_wide_tripod(np.random.default_rng([5, 3, i])) for i in range(8)]
    for k in (4, 5, 8, 12):
        out += [random_wide_stance(np.random.default_rng([5, k, i]), k) for i in range(8)]
    return out


def _numpy_route(module, name, fn):
    """``fn()`` with ``module.name`` unset (the numpy route)."""
    saved = getattr(module, name)
    setattr(module, name, None)
    try:
        return fn()
    finally:
        setattr(module, name, saved)


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


_MODEL_ARRAYS = ("frames", "to_force", "force_rows", "torque_rows", "psi", "balance", "target", "limit_rows",
                 "limit_rhs", "soft", "soft_length")


@pytest.mark.parametrize("limits", [False, True])
def test_force_model_arrays_as_numpy(limits):
    assert _start_kernel._model_rowsj is not None
    for c in _stances():
        if limits:
            c = poise.Contacts(c.points, c.normals, c.mu, max_normal_force=np.full(c.k, 0.7))
        fast = _conic.ForceModel(c)
        slow = _numpy_route(_start_kernel, "_model_rowsj", lambda: _conic.ForceModel(c))
        for name in _MODEL_ARRAYS:
            assert _same(getattr(fast, name), getattr(slow, name)), name
        assert _same(fast.norm.center, slow.norm.center) and fast.norm.length == slow.norm.length
        assert (fast.nvar, fast.plain, fast.full_rank, fast.n_balance) == (slow.nvar, slow.plain, slow.full_rank,
                                                                          slow.n_balance)
        assert _same(fast.balance_pinv, slow.balance_pinv)


def test_force_bound_and_spread_as_numpy():
    for c in _stances():
        fast = _oracle._force_bound(c)
        slow = _numpy_route(_start_kernel, "_bound_dirsj", lambda: _oracle._force_bound(c))
        assert _same(fast, slow)
        assert np.isfinite(fast).all() == np.isfinite(slow).all()
        spread = projection._plainly_spread(c)
        assert spread == _numpy_route(_start_kernel, "_spreadj", lambda: projection._plainly_spread(c))
    # nearly collinear: neither route calls the points plainly spread
    p = np.array([[0.0, 0.0, 0.0], [1.0, 1e-7, 0.0], [2.0, 0.0, 1e-7], [3.0, 1e-7, 1e-7]])
    c = poise.Contacts(p, [[0.0, 0.0, 1.0]] * 4, mu=0.5)
    assert not projection._plainly_spread(c)
    assert not _numpy_route(_start_kernel, "_spreadj", lambda: projection._plainly_spread(c))


def test_polygons_and_gap_directions_as_numpy():
    seen = 0
    for c in _stances():
        oracle = _oracle._ExactOracle(c)
        start = _start.closed_form_start(oracle)
        if start is not None:
            fast = projection._fill_gaps(start, 8)
            slow = _numpy_route(_start_kernel, "_gapsj", lambda: projection._fill_gaps(start, 8))
            assert _same(fast, slow)
        r = poise.region(c, method="numeric", tol=1e-2)
        v = r.vertices
        if r.status != "bounded" or v is None or len(v.xy) < 3:
            continue
        xy, dirs = oracle.norm.xy_from_world(v.xy), np.ascontiguousarray(v.direction)
        upper = (v.upper - dirs @ oracle.norm.center[:2]) / oracle.norm.length
        fast = _polygon_kernel.outer_and_inner(xy, dirs, upper)
        slow = _numpy_route(_polygon_kernel, "_outer_innerj", lambda: _polygon_kernel.outer_and_inner(xy, dirs, upper))
        assert _same(fast[0], slow[0]) and _same(fast[1], slow[1])
        seen += 1
    assert seen >= 20
