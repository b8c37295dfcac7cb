"""The compiled layout pass of the analytic region (issue 11: :func:`._kernels_levels._raw_layout`
and :func:`._kernels_levels._raw_region` round it, one call instead of a few dozen numpy steps in
:func:`._regions._region_raw`) gives, bit for bit, the
arrays of the numpy steps it replaces, and the region built with it is the numpy route's."""

from __future__ import annotations

import numpy as np
import pytest

import poise
from poise.boundary import _kernels, _regions
from poise.boundary import assemble as A
from poise.boundary._regions import _outer_polygon_np
from poise.testing import random_tame_tripod, random_wide_tripod


@pytest.fixture
def layout():
    poise.load_kernels()
    lv = _kernels.levels_kernel()
    if lv is None:
        pytest.skip("numba kernels not available")
    return lv[10]


def _numpy_layout(P, theta, ends_at, L, ox, oy):
    """The numpy steps of ``_region_raw`` (as written there before the compiled pass)."""
    P = P * L
    P[:, 0] += ox
    P[:, 1] += oy
    monotone = not (theta[1:] - theta[:-1] < -1e-12).any()
    p = len(ends_at) // 2
    inner = np.concatenate([P[ends_at[2 * j] : ends_at[2 * j + 1]] for j in range(p)])
    ea = np.array(ends_at)
    return P, monotone, inner, P[ea], theta[ea]


def _run(layout, P, theta, ends_at, L, ox, oy):
    n, p = len(P), len(ends_at) // 2
    Q = P.copy()
    inner, xy_v, th_v, out = np.empty((n - p, 2)), np.empty((2 * p, 2)), np.empty(2 * p), np.empty((n, 2))
    m = layout(Q, theta, np.array(ends_at, dtype=np.int64), float(L), ox, oy, inner, xy_v, th_v, out)
    return Q, m, inner, xy_v, th_v, out[: max(m, 0)]


@pytest.mark.parametrize("seed", range(6))
def test_layout_is_the_numpy_steps_bit_for_bit(layout, seed):
    rng = np.random.default_rng([1118, seed])
    sizes = rng.integers(2, 40, size=rng.integers(1, 6))
    n = int(sizes.sum())
    ends_at, at = [], 0
    for m in sizes:
        ends_at += [at, at + int(m) - 1]
        at += int(m)
    P = rng.normal(size=(n, 2))
    theta = np.sort(rng.uniform(-np.pi, np.pi, n))
    if seed % 3 == 2:
        theta[n // 2] -= 0.5  # not monotone: no outer polygon
    L, ox, oy = rng.uniform(0.1, 3.0), float(rng.normal()), float(rng.normal())
    Q, m, inner, xy_v, th_v, outer = _run(layout, P, theta, ends_at, L, ox, oy)
    R, monotone, inner_r, xy_r, th_r = _numpy_layout(P, theta, ends_at, L, ox, oy)
    np.testing.assert_array_equal(Q, R)
    np.testing.assert_array_equal(inner, inner_r)
    np.testing.assert_array_equal(xy_v, xy_r)
    np.testing.assert_array_equal(th_v, th_r)
    assert (m >= 0) == monotone
    if monotone:
        np.testing.assert_array_equal(outer, _outer_polygon_np(R, theta))


def _arrays(r):
    return [np.asarray(r.inner), np.asarray(r.outer), r.vertices.xy, r.vertices.direction, r.vertices.upper,
            r.vertices.forces, r.vertices.state, r.pieces.starts, r.pieces.ends, r.pieces.sliding,
            r.pieces.motion, r.pieces.contacts]


def test_region_with_the_layout_pass_is_the_numpy_steps_one(layout, monkeypatch):
    rng = np.random.default_rng(1119)
    stances = [poise.scene("paper-experiment")] + [random_wide_tripod(rng) for _ in range(25)]
    stances += [random_tame_tripod(rng, size=0.3, max_tilt=np.deg2rad(40)) for _ in range(15)]
    raws = [(c, A._build_raw(c, 1e-7)) for c in stances]
    raws = [(c, r) for c, r in raws if r is not None and (len(r[2]) > 1 or r[2][0][0] != "two-contact")]
    assert len(raws) > 20
    fast = [_regions._region_raw(c, *r, 1e-7) for c, r in raws]
    monkeypatch.setattr(_kernels, "levels_kernel", lambda: None)
    slow = [_regions._region_raw(c, *r, 1e-7) for c, r in raws]
    for a, b in zip(fast, slow):
        assert a.status == b.status
        assert a.pieces.types == b.pieces.types and a.pieces.force_codes == b.pieces.force_codes
        for x, y in zip(_arrays(a), _arrays(b)):
            np.testing.assert_array_equal(x, y)
        for j in range(len(a.pieces)):
            np.testing.assert_array_equal(a.pieces.forces_of(j), b.pieces.forces_of(j))


def test_compiled_region_pass_sliding_directions_are_the_forces_tangential_parts(layout):
    """The sliding directions of the compiled pass (:func:`._kernels_levels._raw_region`) checked
    against their definition, independently of the numpy route: each sliding contact's direction
    is the unit vector against the tangential part ``f - (f . n) n`` of its force (the mean of an
    SSI segment's two ends, an SSS arc's middle point), NaN for the contacts that do not slide."""
    rng = np.random.default_rng(1120)
    stances = [random_wide_tripod(rng) for _ in range(30)]
    seen = set()
    for c in stances:
        raw = A._build_raw(c, 1e-3)
        if raw is None or len(raw[2]) < 2:
            continue
        r = _regions._region_raw(c, *raw, 1e-3)
        N = c.normals
        for j, rec in enumerate(raw[2]):
            kind, F = rec[0], rec[5]
            seen.add(kind)
            got = r.pieces.sliding[j]
            slide = {"two-contact": (), "SSI": (rec[1], rec[2]), "SSS": (0, 1, 2)}[kind]
            f = 0.5 * (F[0] + F[-1]) if kind == "SSI" else F[len(F) // 2]
            for q in range(3):
                if q not in slide:
                    assert np.isnan(got[q]).all()
                    continue
                ft = f[q] - (f[q] @ N[q]) * N[q]
                np.testing.assert_allclose(got[q], -ft / np.linalg.norm(ft), rtol=0, atol=1e-12)
                assert abs(got[q] @ N[q]) < 1e-12
            # the support points' normals and values are the pieces' ends' angles and d . x
            th = rec[6][[0, -1]]
            d = r.vertices.direction[2 * j : 2 * j + 2]
            np.testing.assert_allclose(d, np.c_[np.cos(th), np.sin(th)], rtol=0, atol=1e-15)
            np.testing.assert_allclose(r.vertices.upper[2 * j : 2 * j + 2], (d * r.vertices.xy[2 * j : 2 * j + 2]).sum(1),
                                       rtol=0, atol=1e-12 * c.scale)
    assert {"two-contact", "SSI", "SSS"} <= seen
