"""The lean pieces of the fast path's set-up and glue (round 10) against the general code they
stand in for: the compiled contact states (poise._post_kernel.contact_states_fast) give exactly
numpy's states (poise._conic.contact_states), at and around the thresholds too; a support merge
given its directions is the one that computes them."""

import numpy as np
import pytest

from poise import _conic, _post_kernel
from poise._oracle import _Batch
from poise._support import _Support

needs_kernel = pytest.mark.skipif(_post_kernel.kernel() is None, reason="numba missing or disabled")


def _hard_forces(rng, n, k, mu, tol_lift, tol_slide):
    """Local forces (n, 3k) of every kind: random at several scales, on and a hair either side of
    both label thresholds, zero, negative normals, and non-finite entries."""
    loc = rng.standard_normal((n, k, 3)) * rng.choice([1e-9, 1e-5, 1e-4, 1.0, 1e3], size=(n, k, 1))
    # exactly at the slide threshold: |f_t| = (1 - tol_slide) mu f_n, then a few ulps either side
    ang = rng.uniform(0, 2 * np.pi, (n // 4, k))
    fn = rng.uniform(1e-3, 2.0, (n // 4, k))
    tan = (1.0 - tol_slide) * mu[None, :] * fn
    for j, step in enumerate((-2, -1, 0, 1, 2)):
        rows = slice(j * (n // 20), (j + 1) * (n // 20))
        t = tan[rows]
        for _ in range(abs(step)):
            t = np.nextafter(t, np.inf if step > 0 else -np.inf)
        loc[rows, :, 0] = t * np.cos(ang[rows])
        loc[rows, :, 1] = t * np.sin(ang[rows])
        loc[rows, :, 2] = fn[rows]
    # at the lift threshold: |f| = tol_lift, and next to it
    r0 = n // 4
    u = rng.standard_normal((n // 8, k, 3))
    u /= np.linalg.norm(u, axis=2, keepdims=True)
    scale = np.array([np.nextafter(tol_lift, 0), tol_lift, np.nextafter(tol_lift, 1)])
    loc[r0 : r0 + n // 8] = u * rng.choice(scale, size=(n // 8, k, 1))
    loc[r0 + n // 8 : r0 + n // 8 + 5] = 0.0
    loc[-3, k - 1, 2] = np.nan
    loc[-2, 0, 0] = np.inf
    loc[-1, k // 2, 1] = -np.inf
    return loc.reshape(n, 3 * k)


@needs_kernel
@pytest.mark.parametrize("k", [1, 3, 4, 12])
@pytest.mark.parametrize("labels", [(1e-4, 1e-3), (1e-6, 1e-5), (1e-2, 1e-1)])
def test_compiled_states_are_numpys(k, labels):
    rng = np.random.default_rng([5, k])
    mu = rng.uniform(0.05, 1.2, k)
    loc = _hard_forces(rng, 4000, k, mu, *labels)
    ref = _conic.contact_states(loc.reshape(-1, k, 3), mu, tol_lift=labels[0], tol_slide=labels[1])
    got = _post_kernel.contact_states_fast(loc, mu, *labels)
    assert got.dtype == ref.dtype and got.shape == ref.shape == (4000, k)
    assert np.array_equal(got, ref)
    # every state occurs (the test exercises each branch)
    assert {-1, 0, 1, 2} <= set(np.unique(got).tolist())
    # a (n, k, 3) input, a non-contiguous one and an empty one
    assert np.array_equal(_post_kernel.contact_states_fast(loc.reshape(-1, k, 3), mu, *labels), ref)
    assert np.array_equal(_post_kernel.contact_states_fast(loc[::2], mu, *labels), ref[::2])
    assert _post_kernel.contact_states_fast(loc[:0], mu, *labels).shape == (0, k)


def test_states_without_kernel_are_numpys(monkeypatch):
    # (the numpy route: no compiled states)
    monkeypatch.setattr(_post_kernel, "_statesj", None)
    monkeypatch.setattr(_post_kernel, "_STATE", {"tried": True, "kernel": None})
    rng = np.random.default_rng(9)
    mu = rng.uniform(0.1, 1.0, 4)
    loc = _hard_forces(rng, 400, 4, mu, 1e-4, 1e-3)
    ref = _conic.contact_states(loc.reshape(-1, 4, 3), mu, tol_lift=1e-4, tol_slide=1e-3)
    assert np.array_equal(_post_kernel.contact_states_fast(loc, mu, 1e-4, 1e-3), ref)


def _random_support(rng, n_old, n_new, k):
    def batch(n):
        loc = rng.standard_normal((n, 3 * k))
        loc[:, 2::3] = np.abs(loc[:, 2::3]) + 1.0
        return _Batch(["optimal"] * n, rng.standard_normal((n, 2)), rng.standard_normal(n) * 0.5, None,
                      rng.standard_normal((n, 4)), loc)

    mu = np.full(k, 0.6)
    return mu, rng.uniform(0, 2 * np.pi, n_old), batch(n_old), rng.uniform(0, 2 * np.pi, n_new), batch(n_new)


@pytest.mark.parametrize("n_old", [0, 1, 9])
def test_support_add_given_dirs_is_add(n_old):
    rng = np.random.default_rng([3, n_old])
    k = 4
    mu, th0, b0, th1, b1 = _random_support(rng, n_old, 25, k)
    sups = []
    for given in (False, True):
        s = _Support(k, 4, mu, np.eye(3 * k))
        if n_old:
            s.add(th0, b0, 2)
        dirs = np.column_stack([np.cos(th1), np.sin(th1)]) if given else None
        s.add(th1, b1, 0, dirs=dirs)
        sups.append(s)
    a, b = sups
    for name in a.fields:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and np.array_equal(x, y), name
    # and the states are the contact states of the merged forces
    assert np.array_equal(a.pattern, _conic.contact_states(a.local.reshape(-1, k, 3), mu, tol_lift=1e-4,
                                                           tol_slide=1e-3))
    assert np.all(np.diff(a.theta) >= 0) and len(a.theta) == n_old + 25


@pytest.mark.parametrize("n", [0, 1, 2, 3, 7, 30])
def test_polish_budget_is_area_over_perimeter(n):
    # the fast path's polish budget (_coarse._set_polish_shift, its own area and perimeter sums)
    # against _polygon.area and projection._perimeter
    from poise import _coarse, _polygon, projection

    class _O:
        polish_shift = None

    rng = np.random.default_rng([8, n])
    ang = np.sort(rng.uniform(0, 2 * np.pi, n))
    xy = np.column_stack([np.cos(ang), np.sin(ang)]) * rng.uniform(0.5, 2.0) + rng.standard_normal(2) * 1e3
    for tol in (1e-2, 1e-4):
        o = _O()
        _coarse._set_polish_shift(o, None, tol, xy)
        a = _polygon.area(xy) if n >= 3 else 0.0
        p = projection._perimeter(xy) if n >= 2 else 0.0
        want = projection._POLISH_SHARE * (tol * a / p if a > 0 and p > 0 else 1e-2 * tol)
        assert o.polish_shift == want


@needs_kernel
@pytest.mark.parametrize("n_old", [0, 1, 2, 5, 40])
def test_compiled_raise_is_numpys(monkeypatch, n_old):
    # the support's lines raised over their neighbours (_Support._raise) by the compiled pass and
    # by numpy: the same bits, for first answers, a few new ones among many, and NaN points
    rng = np.random.default_rng([17, n_old])
    k = 3
    raised = 0
    for trial in range(20):
        mu, th0, b0, th1, b1 = _random_support(rng, n_old, int(rng.integers(1, 12)), k)
        if trial % 5 == 4:
            b1.xy[0] = np.nan
        got = []
        for compiled in (True, False):
            if not compiled:
                monkeypatch.setattr(_post_kernel, "_raisej", None)
            s = _Support(k, 4, mu, np.eye(3 * k))
            if n_old:
                s.add(th0, b0, 0)
            s.add(th1, b1, 0)
            got.append(s.upper)
            monkeypatch.undo()
        assert got[0].tobytes() == got[1].tobytes()
        # (how many lines were raised: above every bound the batches brought)
        own = np.concatenate([b0.upper[:n_old], b1.upper])
        raised += int((~np.isin(got[0], own)).sum())
    assert raised > 0
    # the lines are at least each neighbour's d . p (independently: the definition)
    s = _Support(k, 4, mu, np.eye(3 * k))
    s.add(th1, b1, 0)
    n = len(s.theta)
    reach = min(3, n - 1)
    for i in range(n):
        for j in range(-reach, reach + 1):
            p = s.xy[(i + j) % n]
            if j and np.isfinite(p).all() and np.isfinite(s.upper[i]):
                assert s.upper[i] >= s.dirs[i] @ p - 1e-12


def _fill_gaps_reference(start, directions):
    """projection._fill_gaps as it was written before it was made lean (one ``np.arange`` per
    split gap, ``np.linalg.norm``, ``np.append``): the reference of its bits."""
    theta = np.concatenate([start.theta, start.open_theta])
    if not len(theta):
        return 0.1234 + 2 * np.pi * np.arange(8) / 8
    xy = np.concatenate([start.xy, np.full((len(start.open_theta), 2), np.nan)])
    t = np.mod(theta, 2 * np.pi)
    order = np.argsort(t, kind="stable")
    t, xy = t[order], xy[order]
    nxt = np.append(np.arange(1, len(t)), 0)
    gaps = np.mod(t[nxt] - t, 2 * np.pi)
    if len(t) == 1:
        gaps[:] = 2 * np.pi
    closed = np.linalg.norm(xy[nxt] - xy, axis=1) <= 1e-12
    n = np.where(closed, 1, np.ceil(gaps / (2 * np.pi / directions) - 1e-9)).astype(int)
    out = [t[a] + gaps[a] * np.arange(1, n[a]) / n[a] for a in np.flatnonzero(n > 1)]
    return np.concatenate(out) if out else np.zeros(0)


def test_fill_gaps_is_its_reference():
    # the start directions of both routes (projection._fill_gaps, lean) against the plain
    # formulation it replaced, bit for bit, on the closed-form starts of many stances and on
    # hand-made ones (corner answers, open normals only, a single answer, none)
    from poise import _start, projection
    from poise._oracle import _ExactOracle
    from poise.testing import random_wide_stance

    starts = []
    for k in (3, 4, 5, 8, 12):
        for i in range(8):
            st = _start.closed_form_start(_ExactOracle(random_wide_stance(np.random.default_rng([29, k, i]), k=k)))
            if st is not None:
                starts.append(st)
    base = starts[0]
    rng = np.random.default_rng(4)
    for m in (0, 1, 2, 3, 6):
        for n_open in (0, 1, 2):
            th = np.sort(rng.uniform(-1.0, 7.0, m))
            xy = rng.standard_normal((m, 2))
            if m:
                xy[-1] = xy[0]  # two answers at one point (a corner)
            starts.append(_start.ClosedFormStart(th, xy, np.zeros(m), np.zeros((m, 3)), np.zeros((m, 1, 3)),
                                                 np.zeros((m, 4)), rng.uniform(0, 6.3, n_open), base.edges,
                                                 base.certified))
    n_split = 0
    for st in starts:
        for dirs in (3, 8, 16):
            want = _fill_gaps_reference(st, dirs)
            got = projection._fill_gaps(st, dirs)
            assert got.dtype == want.dtype and got.tobytes() == want.tobytes()
            n_split += len(got)
    assert n_split > 0


@pytest.mark.parametrize("n_old", [1, 9])
def test_support_add_given_positions_is_add(n_old):
    rng = np.random.default_rng([13, n_old])
    k = 4
    mu, th0, b0, th1, b1 = _random_support(rng, n_old, 25, k)
    order = np.argsort(th1)
    th1s = th1[order]
    b1s = _Batch(b1.status, b1.xy[order], b1.upper[order], None, b1.y[order], b1.local[order])
    merged = np.argsort(np.concatenate([np.sort(th0), th1s]), kind="stable")
    at_new = np.flatnonzero(merged >= n_old)
    at_old = np.flatnonzero(merged < n_old)
    sups = []
    for at in (None, (at_new, at_old)):
        s = _Support(k, 4, mu, np.eye(3 * k))
        s.add(th0, b0, 2)
        s.add(th1s, b1s, 0, at=at)
        sups.append(s)
    for name in sups[0].fields:
        x, y = getattr(sups[0], name), getattr(sups[1], name)
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), name


@pytest.mark.skipif(_post_kernel.kernel() is None, reason="numba missing or disabled")
def test_fast_path_support_is_general_add(monkeypatch):
    # the fast path's final merge (directions and positions handed over) against the general one
    # on the same answers, on real kernel answers
    import warnings

    import poise
    from poise import _coarse
    from poise.testing import random_wide_stance

    seen = []
    orig = _Support.add

    def spy(self, theta, batch, level=0, dirs=None, at=None):
        if at is None and dirs is None:
            return orig(self, theta, batch, level)
        ref = _Support(self.k, self.y.shape[1], self.mu, self.to_force)
        for name in self.fields:
            setattr(ref, name, getattr(self, name).copy())
        orig(ref, theta, batch, level)
        orig(self, theta, batch, level, dirs=dirs, at=at)
        seen.append(at is not None)
        for name in self.fields:
            assert getattr(self, name).tobytes() == getattr(ref, name).tobytes(), name

    monkeypatch.setattr(_Support, "add", spy)
    for k in (3, 4, 8):
        for i in range(4):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                poise.region(random_wide_stance(np.random.default_rng([31, k, i]), k=k), method="numeric", tol=1e-2)
    assert sum(seen) >= 6 and _coarse.COUNTS.get("fast", 0) > 0


def test_lean_polygon_sums_are_their_references():
    # poise._polygon's area and repeated-vertex drop and projection's perimeter (lean: the ufuncs
    # called directly) against the plain numpy formulations they replaced (np.roll,
    # np.linalg.norm, np.sum): the same numbers, bit for bit
    from poise import _polygon, projection

    def area_ref(p):
        x, y = p[:, 0] - p[0, 0], p[:, 1] - p[0, 1]
        return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))

    def drop_ref(p, eps):
        keep = np.linalg.norm(p - np.roll(p, 1, axis=0), axis=1) > eps
        return p if keep.sum() < min(3, len(p)) else p[keep]

    rng = np.random.default_rng(21)
    n_drop = 0
    for n in (0, 1, 2, 3, 5, 12, 40):
        for scale in (1e-6, 1.0, 1e5):
            ang = np.sort(rng.uniform(0, 2 * np.pi, n))
            p = np.column_stack([np.cos(ang), np.sin(ang)]) * scale + rng.standard_normal(2) * scale
            if n >= 4:
                p[2] = p[1] + 1e-13 * scale  # a repeated vertex
                p[n - 1] = p[n - 2]
            if n >= 3:
                assert _polygon.area(p) == area_ref(p)
            if n >= 2:
                assert projection._perimeter(p) == float(np.linalg.norm(p - np.roll(p, 1, axis=0), axis=1).sum())
                for eps in (0.0, 1e-12, 1e-9):
                    want = drop_ref(p, eps)
                    got = _polygon.drop_repeats(p, eps)
                    assert got.tobytes() == want.tobytes() and got.shape == want.shape
                    n_drop += len(p) - len(want)
    assert n_drop > 0
