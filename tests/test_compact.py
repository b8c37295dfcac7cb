"""Compact analytic regions (issue 14): a long SSS arc is kept as its normal angles and every 16th
dual state (boundary/_compact.py, _stacked.LazyBoundary), and rebuilt on access.

The oracle is the trace itself: a region rebuilt from its compact form (the shared cache emptied,
or after pickling) must give the traced points, forces and outer polygon to the solver's
tolerance, and its forces must satisfy eq. 1 and the cones on their own (an independent check).
"""

import gc
import pickle

import numpy as np
import pytest
from test_boundary_assemble import _check_forces, compare_to_numeric
from test_boundary_wide import ARC_ENDS, LONG_ARC, LOOP, SHARP_BEND, _stance
from test_region import SIZE_LIMIT, deep_sizeof

import poise
from poise import _polygon, _stacked
from poise.boundary import _compact, analytic_region
from poise.errors import SolverError
from poise.testing import random_tame_tripod, random_wide_stance

#: A rebuilt point's support value ``d . x`` in its direction ``d`` against the traced one's,
#: relative to the stance's size: the equations solved again (their forces hold eq. 1 to 1e-12).
SUPPORT_TOL = 1e-11
#: A rebuilt point against the traced one, relative to the stance's size. Along the boundary the
#: support point is ill-conditioned where the curvature is small (it moves by the radius of
#: curvature per radian of normal): the rebuilt and the traced point may differ there by 1e-10.
REBUILD_TOL = 1e-8


def _assert_same_boundary(r, got, traced):
    """``got`` (inner polygon) is the traced one: each point a support point with the same support
    value in its stored normal direction, and within REBUILD_TOL of the traced point."""
    lazy = _lazy(r)
    scale = r.contacts.scale
    starts = np.concatenate([[0], np.cumsum(lazy.npts)])
    keep = np.ones(int(starts[-1]), dtype=bool)
    keep[starts[1:] - 1] = False
    th = lazy.theta[keep]
    d = np.column_stack([np.cos(th), np.sin(th)])
    assert got.shape == traced.shape
    np.testing.assert_allclose(np.einsum("ij,ij->i", d, got), np.einsum("ij,ij->i", d, traced), rtol=0,
                               atol=SUPPORT_TOL * scale)
    np.testing.assert_allclose(got, traced, rtol=0, atol=REBUILD_TOL * scale)


def _lazy(r):
    value = r.__dict__.get("_inner")
    return value if isinstance(value, _stacked.LazyBoundary) else None


def _stances():
    rng = np.random.default_rng(314)
    out = [poise.scene("paper-experiment")] + [_stance(i) for i in LONG_ARC + SHARP_BEND + ARC_ENDS + LOOP]
    out += [random_tame_tripod(rng, size=0.3) for _ in range(10)]
    return out


@pytest.fixture(scope="module")
def compact_regions():
    out = []
    for c in _stances():
        r = analytic_region(c, tol=1e-7)
        if _lazy(r) is not None:
            traced = (r.inner.copy(), r.outer.copy(), [p.forces.copy() for p in r.pieces])
            out.append((c, r, traced))
    assert len(out) >= 12
    return out


def _rebuilt(r):
    _stacked._CACHE.clear()
    return r.inner, r.outer, [p.forces for p in r.pieces]


def test_rebuilt_boundary_is_the_traced_one(compact_regions):
    for c, r, (inner, outer, forces) in compact_regions:
        got_inner, got_outer, got_forces = _rebuilt(r)
        _assert_same_boundary(r, got_inner, inner)
        assert got_outer.shape == outer.shape
        assert _polygon.hausdorff(got_outer, outer) <= REBUILD_TOL * c.scale
        for a, b in zip(got_forces, forces):
            np.testing.assert_allclose(a, b, rtol=0, atol=REBUILD_TOL)
        # and not by keeping them: most of the arcs' points are rebuilt from a sixteenth of the states
        lazy = _lazy(r)
        kept = len(lazy.kept) + sum(len(nodes) for _, nodes, _, _ in lazy.arcs)
        assert kept < 0.2 * int(lazy.npts.sum())


def test_rebuilt_boundary_balances_and_contains_the_region(compact_regions):
    """Independent of the trace: eq. 1 and the cones at every rebuilt point, and the rebuilt
    polygons nest around the numeric region's."""
    for i, (c, r, _) in enumerate(compact_regions):
        _rebuilt(r)
        _check_forces(c, r)
        if i < 4:
            compare_to_numeric(c, r, poise.region(c, method="numeric", tol=1e-5), tol=1e-7)


def test_rebuilt_on_numpy_alone(compact_regions, numpy_only):  # noqa: F811
    from poise.boundary import _kernels

    assert _kernels.active() is None
    for _c, r, (inner, _, forces) in compact_regions[:6]:
        got_inner, _, got_forces = _rebuilt(r)
        _assert_same_boundary(r, got_inner, inner)
        for a, b in zip(got_forces, forces):
            np.testing.assert_allclose(a, b, rtol=0, atol=REBUILD_TOL)


def test_pickled_region_rebuilds_the_same_arrays(compact_regions):
    for _c, r, (inner, _, _) in compact_regions[:6]:
        back = pickle.loads(pickle.dumps(r))
        assert _lazy(back) is not None  # shipped compact
        _assert_same_boundary(back, back.inner, inner)
        np.testing.assert_array_equal(back.inner, _rebuilt(r)[0])  # one deterministic rebuild
        assert back.pieces.body is back.inner
        assert not back.inner.flags.writeable and not back.outer.flags.writeable
        assert back.status == r.status and back.tol == r.tol
        assert [p.type for p in back.pieces] == [p.type for p in r.pieces]


def test_tame_tripods_fit_in_30_kB():
    """Issue 14's limit on 150 random tame tripods at tol 1e-6 (the batch benchmark measures 2000):
    pickled and in memory, while the region keeps its hundreds of boundary points."""
    rng = np.random.default_rng(2718)
    points = []
    for _ in range(150):
        c = random_tame_tripod(rng, size=0.3)
        r = poise.region(c, tol=1e-6)
        if r.status != "bounded":
            continue
        assert len(pickle.dumps(r)) <= SIZE_LIMIT
        assert deep_sizeof(r) <= SIZE_LIMIT
        points.append(len(r.inner))
    assert max(points) > 600  # (the large ones did come up: 56 bytes a point would exceed the limit)


def test_cache_is_bounded_and_forgets_dead_regions():
    rng = np.random.default_rng(5)
    regions = []
    while len(regions) < _stacked.CACHE_SIZE + 8:
        r = poise.region(random_tame_tripod(rng, size=0.3), tol=1e-6)
        if _lazy(r) is not None:
            regions.append((r, r.inner.copy()))
    assert len(_stacked._CACHE) <= _stacked.CACHE_SIZE
    first, inner = regions[0]
    assert id(_lazy(first)) not in _stacked._CACHE  # evicted: rebuilt on access
    _assert_same_boundary(first, first.inner, inner)
    keys = {id(_lazy(q)) for q, _ in regions}
    del regions, first, r
    gc.collect()
    assert not keys & set(_stacked._CACHE)


def test_a_point_newton_misses_is_found_from_its_neighbour(compact_regions, monkeypatch):
    from poise.boundary import _sss_newton

    c, r, (inner, _, _) = compact_regions[0]
    real = _sss_newton.solve_batch
    calls = []

    def flaky(geom, theta, guess, **kw):  # the first batch "fails" at its fifth point
        out = list(real(geom, theta, guess, **kw))
        if not calls:
            out[1] = out[1].copy()
            out[1][4] = False
        calls.append(len(theta))
        return tuple(out)

    monkeypatch.setattr(_sss_newton, "solve_batch", flaky)
    _assert_same_boundary(r, _rebuilt(r)[0], inner)
    assert calls[1] == 1  # that point alone, from its neighbour's state

    def broken(geom, theta, guess, **kw):
        out = list(real(geom, theta, guess, **kw))
        out[1] = np.zeros_like(out[1])
        return tuple(out)

    monkeypatch.setattr(_sss_newton, "solve_batch", broken)
    _stacked._CACHE.clear()
    with pytest.raises(SolverError, match="could not be rebuilt"):
        _ = r.inner


def test_nodes_are_every_stride_th_point_and_the_last():
    for n in range(2, 120):
        nodes = _compact.encode(n)
        want = sorted(set(range(0, n, _compact.STRIDE)) | {n - 1})
        assert nodes.tolist() == want, n


def test_interpolation_is_exact_on_cubics():
    rng = np.random.default_rng(8)
    tn = np.sort(rng.uniform(0, 3, 9))
    coef = rng.normal(size=(4, 2))

    def f(t):
        return np.stack([np.polyval(coef[:, j], t) for j in range(2)], axis=1)
    t = np.linspace(tn[0], tn[-1], 101)
    np.testing.assert_allclose(_compact.interpolate(tn, f(tn), t), f(t), rtol=0, atol=1e-11)
    # two nodes: the chord, between them too (at the nodes alone any weights summing to 1 pass)
    ends = tn[[0, -1]]
    w = (t - ends[0]) / (ends[1] - ends[0])
    chord = (1 - w)[:, None] * f(ends[:1]) + w[:, None] * f(ends[1:])
    np.testing.assert_allclose(_compact.interpolate(ends, f(ends), t), chord, rtol=0, atol=1e-12)
    # three nodes: the parabola through them
    three = tn[[0, 4, -1]]
    par = np.stack([np.polyval(np.polyfit(three, f(three)[:, j], 2), t) for j in range(2)], axis=1)
    np.testing.assert_allclose(_compact.interpolate(three, f(three), t), par, rtol=0, atol=1e-10)


def test_wide_tripods_rebuild():
    """The wide distribution of issue 11 at tol 1e-6: every compact region rebuilds to its trace."""
    rng = np.random.default_rng(77)
    n = 0
    for _ in range(60):
        c = random_wide_stance(rng, k=3, tame=True)
        r = analytic_region(c, tol=1e-6)
        if _lazy(r) is None:
            continue
        inner = r.inner.copy()
        _assert_same_boundary(r, _rebuilt(r)[0], inner)
        n += 1
    assert n >= 20
