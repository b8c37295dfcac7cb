"""The support's line raise with its mask built in the compiled pass
(:func:`poise._post_kernel._raise_near_rows`) against the numpy expressions of
:meth:`poise._support._Support._raise`."""

import numpy as np
import pytest

from poise import _post_kernel


def _numpy_raise(xy, dirs, upper, reach, at_new):
    """``_Support._raise``'s numpy route (commit 61ae300), on a copy of ``upper``."""
    n_all = len(xy)
    if len(at_new) * (2 * reach + 1) < n_all:
        near = np.zeros(n_all, dtype=bool)
        near[(at_new[:, None] + np.arange(-reach, reach + 1)[None, :]) % n_all] = True
    else:
        near = np.ones(n_all, dtype=bool)
    xp = np.concatenate([xy[n_all - reach:], xy, xy[:reach]])
    best = np.full(n_all, -np.inf)
    for s_ in range(1, reach + 1):
        for nb in (xp[reach - s_: reach - s_ + n_all], xp[reach + s_: reach + s_ + n_all]):
            best = np.maximum(best, dirs[:, 0] * nb[:, 0] + dirs[:, 1] * nb[:, 1])
    return np.maximum(upper, np.where(near, best, -np.inf))


@pytest.mark.parametrize("compiled", [False, True])
def test_raise_near_matches_numpy(compiled):
    if compiled:
        if _post_kernel.kernel() is None:
            pytest.skip("no compiled kernels (POISE_NUMBA=0 or no numba)")
        fn = _post_kernel._raise_nearj
    else:
        fn = _post_kernel._raise_near_rows
    rng = np.random.default_rng(11)
    raised = 0
    for _ in range(1500):
        n = int(rng.integers(2, 40))
        reach = min(3, n - 1)
        th = np.sort(rng.uniform(0, 2 * np.pi, n))
        dirs = np.column_stack([np.cos(th), np.sin(th)])
        xy = rng.standard_normal((n, 2))
        # lines a little above or below the points' support: some are raised, some not
        upper = np.einsum("ij,ij->i", dirs, xy) + rng.normal(0, 0.3, n)
        if rng.random() < 0.1:
            upper[int(rng.integers(0, n))] = np.nan
        at_new = np.sort(rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False)).astype(np.int64)
        want = _numpy_raise(xy, dirs, upper, reach, at_new)
        got = upper.copy()
        fn(xy, dirs, got, reach, at_new)
        np.testing.assert_array_equal(got, want)
        raised += int(np.sum(got != upper))
    assert raised > 100  # the raise did something on many lines
