"""The fast path's certification entry that takes only the balance multipliers
(:func:`poise._post_kernel.post_answers_y`) against the one that takes full dual vectors
(:func:`poise._post_kernel.post_answers`), on both routes (compiled pass and numpy methods), and
its certified bounds against Clarabel's optimum."""

import numpy as np
import pytest

from poise import _post_kernel
from poise._oracle import _ExactOracle
from poise.testing import random_wide_stance


def _answers(c, n=12):
    """Clarabel's answers for ``n`` directions: ``(d, q, x, y, z)`` as the fast path passes them."""
    oracle = _ExactOracle(c, use_newton=False)
    th = np.linspace(0.1, 2 * np.pi + 0.1, n, endpoint=False)
    d = np.column_stack([np.cos(th), np.sin(th)])
    batch = oracle.query_many(d)
    if not all(s == "optimal" for s in batch.status):
        return None  # (an empty region, or one the fast path would not certify this way)
    model = oracle.model
    q = -(d @ model.psi) + (d @ oracle.shift)[:, None] * model.force_rows[2][None, :]
    x = np.asarray(batch.local, dtype=float).reshape(n, -1)
    y = np.asarray(batch.y, dtype=float)[:, : oracle.m].copy()
    z = np.full((n, oracle._n_rows), np.nan)
    z[:, : oracle.m] = y
    return d, q, x, y, z, batch


@pytest.mark.parametrize("route", ["compiled", "numpy"])
@pytest.mark.parametrize("k", [3, 6, 10])
def test_post_answers_y_is_post_answers(route, k, monkeypatch):
    if route == "numpy":
        monkeypatch.setattr(_post_kernel, "_compiled_post", lambda *a: None)
    elif _post_kernel.kernel() is None:
        pytest.skip("no compiled kernels (POISE_NUMBA=0 or no numba)")
    checked = 0
    for i in range(8):
        c = random_wide_stance(np.random.default_rng([23, k, i]), k)
        got = _answers(c)
        if got is None:
            continue
        checked += 1
        d, q, x, y, z, batch = got
        o1, o2 = _ExactOracle(c), _ExactOracle(c)
        if route == "numpy":
            a = o1._post_numpy(d, q, x, z)[:3]
        else:
            a = _post_kernel.post_answers(o1, d, q, x, z)
        b = _post_kernel.post_answers_y(o2, d, q, x, y)
        for u, v in zip(a, b):
            np.testing.assert_array_equal(u, v)
        np.testing.assert_array_equal(o1._x_sum, o2._x_sum)
        assert o1._x_count == o2._x_count
        # certified: each bound at least Clarabel's optimum in its direction, and each polished
        # point below its own bound (normalized coordinates)
        v, xy, upper = b
        opt = np.einsum("ij,ij->i", d, np.asarray(batch.xy))
        assert (upper >= opt - 1e-8).all()
        assert (upper >= np.einsum("ij,ij->i", d, xy)).all()
    assert checked >= 3
