"""The fast path's merge-order test (:func:`poise._coarse_kernel._merge_order`) against the numpy
expressions it replaced in :func:`poise._coarse._refine`, and the fast path's certified regions
against Clarabel's support values."""

import numpy as np
import pytest

import poise
from poise import _coarse_kernel
from poise._oracle import _ExactOracle
from poise.testing import random_wide_stance


def _numpy_order(th, src, n, old_theta):
    """The test as ``_refine`` wrote it in numpy (commit 61ae300): ``(same, sorted, at_old)``."""
    mine = np.flatnonzero(src[:n] == 1)
    srt = not (n > 1 and not (th[1:n] >= th[: n - 1]).all())
    th_m = th[mine]
    same = bool(((th_m >= 0.0) & (th_m < 2 * np.pi)).all())
    at = None
    th_n = th[:n]
    if same and n >= 2 and (th_n[1:] >= th_n[:-1]).all():
        tie = th_n[1:] == th_n[:-1]
        if not (tie[mine[mine < n - 1]].any() or tie[mine[mine > 0] - 1].any()):
            old = np.flatnonzero(src[:n] != 1)
            if len(old) == len(old_theta) and np.array_equal(th_n[old], old_theta):
                at = old
    return same, srt, at


def _cases(rng, count):
    """Random answer arrays: sorted or not, ties, angles outside [0, 2 pi), NaN, old angles that
    match the support's or not, spare rows past ``n``."""
    for _ in range(count):
        n = int(rng.integers(0, 12))
        cap = n + int(rng.integers(0, 3))
        th = np.sort(rng.uniform(0, 2 * np.pi, cap)) if rng.random() < 0.7 else rng.uniform(0, 2 * np.pi, cap)
        if n >= 2 and rng.random() < 0.3:  # a tie
            j = int(rng.integers(1, n))
            th[j] = th[j - 1]
        if n and rng.random() < 0.1:
            th[int(rng.integers(0, n))] = rng.choice([2 * np.pi, -1e-12, np.nan, 7.0])
        src = rng.choice([0, 1, 2], size=cap, p=[0.4, 0.4, 0.2]).astype(np.int64)
        old_theta = th[:n][src[:n] != 1].copy()
        r = rng.random()
        if r < 0.1 and len(old_theta):
            old_theta[int(rng.integers(0, len(old_theta)))] += 1e-3  # not the support's angles
        elif r < 0.15:
            old_theta = np.append(old_theta, 6.5)  # one old answer more than the kernel's rows
        elif r < 0.2 and len(old_theta):
            old_theta = old_theta[:-1]  # one fewer
        yield th, src, n, old_theta


@pytest.mark.parametrize("compiled", [False, True])
def test_merge_order_matches_numpy(compiled):
    if compiled:
        if _coarse_kernel.kernel() is None:
            pytest.skip("no compiled kernels (POISE_NUMBA=0 or no numba)")
        fn = _coarse_kernel._mergej
    else:
        fn = _coarse_kernel._merge_order
    rng = np.random.default_rng(5)
    seen = set()
    for th, src, n, old_theta in _cases(rng, 3000):
        old = np.full(len(th) + 1, -1, dtype=np.int64)
        code, srt = fn(th, src, n, old_theta, old)
        same, srt_np, at = _numpy_order(th, src, n, old_theta)
        assert bool(srt) == srt_np
        assert (code != _coarse_kernel.MERGE_OUTSIDE) == same
        assert (code == _coarse_kernel.MERGE_STABLE) == (at is not None)
        if at is not None:
            np.testing.assert_array_equal(old[: len(at)], at)
        seen.add(int(code))
    assert seen == {0, 1, 2}  # every outcome exercised


@pytest.mark.parametrize("k", [3, 5, 9])
def test_fast_region_lines_hold_against_clarabel(k):
    """Every outer line of a fast-path region is at least the support value Clarabel finds in its
    direction, and every inner vertex is below it (the certified sandwich), on wide stances."""
    poise.load_kernels()
    for i in range(6):
        c = random_wide_stance(np.random.default_rng([31, k, i]), k)
        r = poise.region(c, method="numeric", tol=1e-2)
        if r.status != "bounded":
            continue
        v = r.vertices
        oracle = _ExactOracle(c, use_newton=False)
        d = np.asarray(v.direction, dtype=float)
        batch = oracle.query_many(d)
        ok = np.array([s == "optimal" for s in batch.status])
        # the support value in world coordinates: h(d) = d . center + L * h_normalized(d)
        h = d @ oracle.norm.center[:2] + oracle.norm.length * np.asarray(batch.upper)
        lo = np.einsum("ij,ij->i", d, np.asarray(batch.xy) * oracle.norm.length + oracle.norm.center[:2])
        size = c.scale
        assert ok.any()
        # the outer line is above the program's optimum (its primal value, up to Clarabel's accuracy)
        assert (np.asarray(v.upper)[ok] >= lo[ok] - 1e-7 * size).all()
        # the inner vertices are feasible: none beyond the certified dual bound
        pts = np.asarray(r.inner, dtype=float)
        assert (pts @ d[ok].T <= h[ok][None, :] + 1e-7 * size).all()
