"""The fast path's lean glue (poise._coarse) against the general code it stands in for: the
trusted region assembly gives the same region, field by field, as _region_build._assemble on the same
answers (with the refinement's labels and with the caller's own)."""

import warnings

import numpy as np
import pytest

import poise
from poise import _coarse, _coarse_kernel, _region_build
from poise.testing import random_wide_stance

needs_kernel = pytest.mark.skipif(_coarse_kernel.kernel() is None, reason="numba missing or disabled")


def _same_region(fast, ref):
    assert fast.__dict__.keys() == ref.__dict__.keys()
    for key, a in fast.__dict__.items():
        b = ref.__dict__[key]
        if key == "vertices":
            for name in ("xy", "direction", "upper", "forces", "state"):
                x, y = getattr(a, name), getattr(b, name)
                assert x.dtype == y.dtype and x.shape == y.shape, name
                assert np.array_equal(x, y), name
                assert not x.flags.writeable, name
        elif isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and np.array_equal(a, b), key
            assert not a.flags.writeable, key
        else:
            assert a == b, (key, a, b)


@needs_kernel
@pytest.mark.parametrize("labels", [None, (1e-6, 1e-3)])
def test_trusted_assembly_is_projection_assemble(monkeypatch, labels):
    seen = []
    orig = _coarse._assemble_trusted

    def spy(contacts, support, norm, inner_n, outer_n, n_solves, tol, lab, certified):
        got = orig(contacts, support, norm, inner_n, outer_n, n_solves, tol, lab, certified)
        ref = _region_build._assemble(contacts, support, norm, "bounded", True, "numeric", n_solves, tol, lab,
                                   certified=certified)
        seen.append((got, ref))
        return got

    monkeypatch.setattr(_coarse, "_assemble_trusted", spy)
    kw = {} if labels is None else {"tol_lift": labels[0], "tol_slide": labels[1]}
    for k in (3, 4, 6, 8, 12):
        for i in range(3):
            c = random_wide_stance(np.random.default_rng([23, k, i]), k=k)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                r = poise.region(c, method="numeric", tol=1e-2, **kw)
            if seen and seen[-1][0] is r:
                # the region returned is the one compared, and its labels are the caller's
                _same_region(*seen[-1])
    assert len(seen) >= 10


# -- the compiled exact polygons (poise._polygon_kernel) against poise._polygon -------------------

from poise import _polygon, _polygon_kernel  # noqa: E402

needs_polygon_kernel = pytest.mark.skipif(_polygon_kernel.kernel() is None, reason="numba missing or disabled")


def _numpy_polygons(xy, d, up):
    inner = _polygon.convex_hull_sorted(xy)
    return inner, _polygon.intersect_halfplanes(d, up, inner.mean(axis=0))


def _kern(xy, d, up):
    """The kernel's status for support points ``xy``, directions ``d``, bounds ``up``."""
    c = xy.mean(axis=0)
    return _polygon_kernel.kernel()(np.ascontiguousarray(xy), c, np.arctan2(xy[:, 1] - c[1], xy[:, 0] - c[0]),
                                    np.ascontiguousarray(d), np.ascontiguousarray(up), _polygon.MIN_EDGE,
                                    _polygon.MIN_LINE_ANGLE)[0]


def _support_of_ellipse(rng, n, jitter):
    """Support points of a random ellipse in ``n`` sorted directions, the lines loosened by up to
    ``jitter`` (and some points pulled inside), as a refinement leaves them."""
    th = rng.uniform(0, 2 * np.pi) + 2 * np.pi * (np.arange(n) + rng.uniform(-0.2, 0.2, n)) / n
    d = np.column_stack([np.cos(th), np.sin(th)])
    a, b = rng.uniform(0.2, 2.0, 2)
    c = rng.normal(size=2)
    # the maximizer of d . p over the ellipse ((x / a)^2 + (y / b)^2 <= 1)
    w = np.column_stack([a * a * d[:, 0], b * b * d[:, 1]])
    xy = c + w / np.sqrt(a * a * d[:, 0] ** 2 + b * b * d[:, 1] ** 2)[:, None]
    up = np.einsum("ij,ij->i", d, xy) + jitter * rng.uniform(0, 1, n)
    xy = xy - jitter * rng.uniform(0, 1, (n, 1)) * d
    return xy, d, up


@needs_polygon_kernel
@pytest.mark.parametrize("jitter", [0.0, 1e-15, 1e-9, 1e-3])
def test_compiled_polygons_are_numpys(jitter):
    rng = np.random.default_rng([29, int(-np.log10(jitter)) if jitter else 0])
    n_ok = 0
    for n in (3, 4, 7, 30, 200):
        for _ in range(20):
            xy, d, up = _support_of_ellipse(rng, n, jitter)
            n_ok += _kern(xy, d, up) == _polygon_kernel.OK
            inner, outer = _polygon_kernel.outer_and_inner(xy, d, up)
            ref_in, ref_out = _numpy_polygons(xy, d, up)
            assert np.array_equal(inner, ref_in)
            # the same vertices, up to rounding (a vertex a hair inside its line is pushed out, and
            # the polygon then starts at its lowest vertex, on the rounding of that test)
            assert outer.shape == ref_out.shape
            err = min(np.abs(np.roll(outer, s, axis=0) - ref_out).max() for s in range(len(outer)))
            assert err <= 1e-12 * (1 + np.abs(ref_out).max())
            # the outer polygon's vertices are on or outside each of their two lines' (a polygon
            # that contains every point of the half-planes' intersection), and inside all others
            h = d @ outer.T - up[:, None]  # (lines, vertices)
            assert (h <= 1e-9 * (1 + np.abs(outer).max())).all()
    assert n_ok >= 90  # (the kernel's own answer, not numpy's, in the common case)


@needs_polygon_kernel
def test_compiled_polygons_leave_the_rare_branches_to_numpy():
    rng = np.random.default_rng(31)
    xy, d, up = _support_of_ellipse(rng, 12, 0.0)
    # two lines 1e-12 rad apart (drop_near_parallel merges them)
    th = np.arctan2(d[:, 1], d[:, 0])
    th[5] = th[4] + 1e-12
    d2 = np.column_stack([np.cos(th), np.sin(th)])
    for shift in (0.0, 1e-13, -1e-13):
        up2 = up + 1e-3
        up2[5] = up2[4] + shift
        st = _kern(xy, d2, up2)
        assert st in (_polygon_kernel.OK, _polygon_kernel.NEAR_PARALLEL)
        inner, outer = _polygon_kernel.outer_and_inner(xy, d2, up2)
        ref_in, ref_out = _numpy_polygons(xy, d2, up2)
        assert np.array_equal(inner, ref_in) and outer.shape == ref_out.shape
        assert min(np.abs(np.roll(outer, s, axis=0) - ref_out).max() for s in range(len(outer))) <= 1e-12
    # points on a line (no area): numpy's Qhull route, and its error for half-planes with a gap
    line = np.column_stack([np.linspace(0, 1, 5), np.zeros(5)])
    st = _kern(line, d[:5], up[:5])
    assert st == _polygon_kernel.INNER_DEGENERATE
    # an interior point outside a line: intersect_halfplanes' ValueError, as before
    with pytest.raises(ValueError):
        _polygon_kernel.outer_and_inner(xy, d, up - 10.0)


# -- the compiled certification pass (poise._post_kernel) against the oracle's _post -------------

import copy  # noqa: E402

from poise import _post_kernel  # noqa: E402

needs_post_kernel = pytest.mark.skipif(_post_kernel.kernel() is None, reason="numba missing or disabled")


def _captured_posts(monkeypatch, ks=(3, 4, 6, 8, 12), n=4):
    """(oracle copy before the pass, d, q, x, z) of the fast path's certification passes."""
    got = []
    orig = _post_kernel.post_answers_y

    def spy(oracle, d, q, x, y):
        # (the fast path passes the balance multipliers alone: the dual vectors it passed before,
        # NaN on the cone rows, rebuilt for the comparisons below)
        o2 = copy.copy(oracle)
        o2._x_sum = oracle._x_sum.copy()
        z = np.full((len(x), oracle._n_rows), np.nan)
        z[:, : y.shape[1]] = y
        got.append((o2, d.copy(), q.copy(), x.copy(), z))
        return orig(oracle, d, q, x, y)

    monkeypatch.setattr(_post_kernel, "post_answers_y", spy)
    for k in ks:
        for i in range(n):
            c = random_wide_stance(np.random.default_rng([37, k, i]), k=k)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                poise.region(c, method="numeric", tol=1e-2)
    monkeypatch.setattr(_post_kernel, "post_answers_y", orig)
    return got


@needs_post_kernel
def test_compiled_post_certifies_as_the_oracle_does(monkeypatch):
    cases = _captured_posts(monkeypatch)
    assert len(cases) >= 15
    for o, d, q, x, z in cases:
        o_np = copy.copy(o)
        o_np._x_sum = o._x_sum.copy()
        v_np, xy_np, up_np, _ = o_np._post_numpy(d, q, x, z)
        o_k = copy.copy(o)
        o_k._x_sum = o._x_sum.copy()
        v, xy, up = _post_kernel.post_answers(o_k, d, q, x, z)
        model = o.model
        # witnesses: on the balance rows (eq. 4a, 4b) and inside every cone, to rounding
        assert np.abs(v @ model.balance.T - model.target).max() <= 1e-12
        assert model.slack(v).min() >= -1e-15
        assert np.abs(xy - v @ model.psi.T).max() <= 1e-14
        # the certified bounds are the oracle's (the same dual algebra), each over its own point
        assert np.abs(up - up_np).max() <= 1e-12
        assert (up >= np.einsum("ij,ij->i", d, xy)).all()
        # the polished points differ from the oracle's by at most the polish budget (the rounding
        # of a row's cone test can pick another mixing), mostly not at all
        assert np.abs(xy - xy_np).max() <= 2 * o.polish_shift + 1e-12
        # the oracle's state moves as _post moves it
        assert o_k._x_count == o_np._x_count
        assert np.allclose(o_k._x_sum, o_np._x_sum, rtol=0, atol=1e-12)
        assert (o_k._v0 is False) == (o_np._v0 is False)


@needs_post_kernel
def test_compiled_post_asks_the_friction_reserve_program_where_numpy_would(monkeypatch):
    cases = _captured_posts(monkeypatch, ks=(6,), n=2)
    o, d, q, x, z = cases[0]
    model = o.model
    x = x.copy()
    x[0, 0] += 1.0  # far outside its cone: no cheap interior point moves it by less than the budget
    kern = _post_kernel.kernel()
    st = kern(x, q, np.ascontiguousarray(z[:, : o.m]), d, np.asarray(o.shift, float), model.balance, o._bal_pinv,
              model.target, o.contacts.mu, o.force_bound, model.psi, o._x_sum, int(o._x_count), _post_kernel.V0_UNSET,
              np.zeros(model.nvar), False, np.zeros(model.nvar), 0.0, 1e-8)[0]
    assert st == _post_kernel.NEED_RESERVE
    o_k = copy.copy(o)
    o_k._x_sum = o._x_sum.copy()
    o_k._v0 = False
    o_k.polish_shift = 0.0
    o_k.interior_hint = None
    o_np = copy.copy(o_k)
    o_np._x_sum = o._x_sum.copy()
    v, xy, up = _post_kernel.post_answers(o_k, d, q, x, z)
    # the friction-reserve program's interior point (solved once, kept by the oracle), every row
    # repaired with it, as the numpy methods do
    assert o_k._v0 is not False and o_k._v0 is not None
    assert model.slack(v).min() >= -1e-15
    assert np.abs(v @ model.balance.T - model.target).max() <= 1e-12
    v_np, xy_np, up_np, _ = o_np._post_numpy(d, q, x, z)
    assert np.abs(xy - xy_np).max() <= 1e-12
    assert np.abs(up - up_np).max() <= 1e-12
