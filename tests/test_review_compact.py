"""Review of the compact analytic regions (issue 14): the shared cache of rebuilt boundaries
(_stacked.LazyBoundary) against garbage collection and threads, and the Region constructor's
checks of what it is given."""

import copyreg
import gc
import io
import pickle
import threading
import weakref

import numpy as np
import pytest

import poise
from poise import _stacked
from poise.boundary import analytic_region


def _lazy(r):
    value = r.__dict__.get("_inner")
    return value if isinstance(value, _stacked.LazyBoundary) else None


@pytest.fixture(scope="module")
def compact():
    r = analytic_region(poise.scene("paper-experiment"), tol=1e-7)
    assert _lazy(r) is not None
    return r


def _finalizers():
    return len(weakref.finalize._registry)


def test_rereading_evicted_regions_registers_nothing_new(compact, monkeypatch):
    """A region read again after leaving the cache must not leave one more callback behind each
    time (they accumulated: one ``weakref.finalize`` per rebuild, for the region's lifetime)."""
    other = analytic_region(poise.scene("paper-experiment"), tol=1e-6)
    assert _lazy(other) is not None
    monkeypatch.setattr(_stacked, "CACHE_SIZE", 1)
    _stacked._CACHE.clear()
    before = _finalizers()
    for _ in range(10):
        _ = compact.inner, other.inner  # each read evicts the other region
    assert _finalizers() - before <= 2
    assert len(_stacked._CACHE) == 1


def test_a_region_collected_while_the_cache_is_locked_does_not_deadlock():
    """The cache's clean-up runs from the garbage collector, which may run at any allocation,
    also inside the cache's own locked section: it must not wait for the lock there."""
    r = analytic_region(poise.scene("paper-experiment"), tol=1e-6)
    key = id(_lazy(r))
    _ = r.inner
    assert key in _stacked._CACHE
    cycle = {"region": r}
    cycle["self"] = cycle  # only the cycle collector frees it
    del r, cycle

    def collect_while_locked():
        with _stacked._CACHE_LOCK:
            gc.collect()

    t = threading.Thread(target=collect_while_locked, daemon=True)
    t.start()
    t.join(timeout=20)
    assert not t.is_alive(), "gc.collect() inside the cache lock deadlocked"
    _stacked._CACHE_LOCK.acquire(timeout=5)
    _stacked._CACHE_LOCK.release()
    # the dead region's entry goes at the next use of the cache at the latest
    _ = analytic_region(poise.scene("paper-experiment"), tol=1e-5).inner
    assert key not in _stacked._CACHE or _stacked._CACHE[key][0]() is not None


def test_the_constructor_refuses_two_different_compact_boundaries(compact):
    """``inner`` and ``outer`` are one boundary's two polygons: a Region given the compact
    boundaries of two different regions would pair one's inner with the other's outer."""
    other = analytic_region(poise.scene("paper-experiment"), tol=1e-6)
    a, b = _lazy(compact), _lazy(other)
    with pytest.raises(poise.InputError, match="same LazyBoundary"):
        poise.Region("bounded", a, b, compact.contacts, method="analytic")
    with pytest.raises(poise.InputError, match="same LazyBoundary"):
        poise.Region("bounded", a, compact.outer.copy(), compact.contacts, method="analytic")
    same = poise.Region("bounded", a, a, compact.contacts, method="analytic")
    assert same.inner is compact.inner and same.outer is compact.outer


class _OldPickler(pickle.Pickler):
    """Pickles regions as the previous release did: ``inner`` / ``outer`` in the Region's state
    and ``body`` among BoundaryPieces' attributes (both are properties now)."""

    def reducer_override(self, obj):
        if isinstance(obj, _stacked.BoundaryPieces):
            names = tuple("body" if a == "_body" else a for a in obj.__slots__)
            return (_stacked._rebuild, (_stacked.BoundaryPieces, names, tuple(getattr(obj, a) for a in names)))
        if isinstance(obj, poise.Region):
            state = {("inner" if k == "_inner" else "outer" if k == "_outer" else k): v for k, v in obj.__dict__.items()}
            state["inner"], state["outer"] = obj.inner, obj.outer
            return (copyreg.__newobj__, (poise.Region,), state)
        return NotImplemented


def test_regions_pickled_by_the_previous_release_load():
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0.2]], [[0, 0, 1], [0, 0, 1], [0, 0.3, 1]], mu=0.5)
    r = analytic_region(c, tol=1e-4)
    buf = io.BytesIO()
    _OldPickler(buf).dump(r)
    assert b"_body" not in buf.getvalue() and b"_inner" not in buf.getvalue()
    back = pickle.loads(buf.getvalue())
    np.testing.assert_array_equal(back.inner, r.inner)
    np.testing.assert_array_equal(back.outer, r.outer)
    assert back.pieces.body is back.inner  # still stored once
    assert [p.type for p in back.pieces] == [p.type for p in r.pieces]
    for a, b in zip(back.pieces, r.pieces):
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.forces, b.forces)


@pytest.mark.parametrize("bad", [np.zeros((4, 3)), np.zeros((3, 3)), [[0, 0], [1, 0], [0, np.nan]], [[0, 0], [1]],
                                 [["a", "b"]], np.zeros((2, 2, 2))])
@pytest.mark.parametrize("name", ["inner", "outer", "unbounded_directions"])
def test_the_constructor_refuses_polygons_that_are_not_points(name, bad):
    """A polygon of the wrong shape was reshaped into one silently ((4, 3) -> (6, 2)) or failed
    deep inside numpy; NaN vertices gave NaN areas."""
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.5)
    tri = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
    kw = {"inner": tri, "outer": tri, "unbounded_directions": np.zeros((0, 2))}
    kw[name] = bad
    with pytest.raises(poise.InputError, match=name):
        poise.Region("bounded", kw["inner"], kw["outer"], c, unbounded_directions=kw["unbounded_directions"])


def test_the_constructor_keeps_the_polygons_it_accepts():
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.5)
    tri = [[0, 0], [1, 0], [0, 1]]
    r = poise.Region("bounded", tri, np.array(tri, dtype=float), c, unbounded_directions=[])
    assert r.inner.shape == r.outer.shape == (3, 2) and r.unbounded_directions.shape == (0, 2)
    assert r.area == pytest.approx(0.5, rel=1e-15)
    point = poise.Region("degenerate", [0.2, 0.3], [0.2, 0.3], c)  # one point as a flat pair
    np.testing.assert_array_equal(point.inner, [[0.2, 0.3]])


def test_threads_reading_compact_regions_get_their_own_boundaries(monkeypatch):
    """Dask runs tasks in threads: with a cache of two and four regions read by four threads,
    every read rebuilds or finds the region's own boundary (never another region's)."""
    from poise.testing import random_tame_tripod

    rng = np.random.default_rng(3)
    regions = []
    while len(regions) < 4:
        r = analytic_region(random_tame_tripod(rng, size=0.3), tol=1e-5)
        if _lazy(r) is not None:
            regions.append((r, r.inner.copy(), len(r.outer)))
    monkeypatch.setattr(_stacked, "CACHE_SIZE", 2)
    _stacked._CACHE.clear()
    wrong, errors = [], []

    def read(i):
        try:
            for step in range(12):
                r, inner, n_outer = regions[(i + step) % len(regions)]
                got = r.inner
                if got.shape != inner.shape or np.abs(got - inner).max() > 1e-8 * r.contacts.scale:
                    wrong.append((i, step))
                if len(r.outer) != n_outer or r.pieces.body.shape != inner.shape:
                    wrong.append((i, step, "outer/body"))
        except Exception as e:  # noqa: BLE001 (reported below)
            errors.append(repr(e))

    threads = [threading.Thread(target=read, args=(i,)) for i in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert not errors and not wrong
    assert len(_stacked._CACHE) <= 2


def test_copies_of_a_compact_region_keep_one_boundary(compact):
    """dataclasses.replace gives plain arrays (the traced ones, from the cache); copy.copy shares the
    compact boundary; copy.deepcopy gets its own, rebuilt to the trace's tolerance. In each, inner,
    outer and the pieces' points stay one boundary."""
    import copy
    import dataclasses

    inner, outer = compact.inner.copy(), compact.outer.copy()
    scale = compact.contacts.scale
    plain = dataclasses.replace(compact)
    assert _lazy(plain) is None
    np.testing.assert_array_equal(plain.inner, inner)
    np.testing.assert_array_equal(plain.outer, outer)
    shallow = copy.copy(compact)
    assert _lazy(shallow) is _lazy(compact) and shallow.pieces.body is shallow.inner
    deep = copy.deepcopy(compact)
    assert _lazy(deep) is not None and _lazy(deep) is not _lazy(compact)
    assert deep.__dict__["_outer"] is _lazy(deep) and deep.pieces.body is deep.inner
    np.testing.assert_allclose(deep.inner, inner, rtol=0, atol=1e-8 * scale)
    assert deep.outer.shape == outer.shape
    for r in (plain, shallow, deep):
        pts = np.vstack([p.points[:-1] for p in r.pieces])
        np.testing.assert_array_equal(pts, r.inner)


def test_rebuilt_regions_keep_their_certificates():
    """After a rebuild (cache emptied, and after pickling) every inner vertex passes the exact
    point test, and points 1e-7 of the stance's size beyond the outer polygon's vertices fail it (100 times the point
    test's feasibility tolerance, FEASIBILITY_TOL = 1e-9: closer, it cannot tell)."""
    from poise.testing import random_tame_tripod

    rng = np.random.default_rng(41)
    stances = [poise.scene("paper-experiment")] + [random_tame_tripod(rng, size=0.3) for _ in range(6)]
    checked = 0
    for c in stances:
        r = analytic_region(c, tol=1e-6)
        if _lazy(r) is None:
            continue
        for region in (r, pickle.loads(pickle.dumps(r))):
            _stacked._CACHE.clear()
            inner, outer = region.inner, region.outer
            assert np.asarray(poise.equilibrium(c, inner).feasible).all()
            centre = inner.mean(axis=0)
            push = (outer - centre) / np.linalg.norm(outer - centre, axis=1, keepdims=True)
            assert not np.asarray(poise.equilibrium(c, outer + 1e-7 * c.scale * push).feasible).any()
        checked += 1
    assert checked >= 3
