"""The analytic route's fixed per-stance cost (issue 11): the region it builds from plain records
without checks (:func:`assemble._region_raw`, :meth:`Region._trusted`) is, array for array, the one
the generic path builds (:func:`assemble._region_of` of :func:`assemble._build`'s
:class:`BoundaryPiece` objects, through the checking constructors)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

import poise
from poise.boundary import analytic_region
from poise.boundary import assemble as A
from poise.region import FORCE_TOL, BoundaryPieces, LazyBoundary, Region, SupportPoints
from poise.testing import random_tame_tripod, random_wide_tripod


def _stances():
    rng = np.random.default_rng(1107)
    out = [poise.scene("paper-experiment")]
    out += [random_wide_tripod(rng) for _ in range(40)]
    out += [random_tame_tripod(rng, size=0.3, max_tilt=np.deg2rad(40)) for _ in range(30)]
    return out


def _same_array(a, b, what):
    assert type(a) is type(b), what
    if isinstance(a, np.ndarray):
        assert a.dtype == b.dtype and a.shape == b.shape, what
        np.testing.assert_array_equal(a, b, err_msg=what)
        assert not a.flags.writeable, what  # (the result's arrays are read-only)


def _same_encoding(a, b, what):
    if isinstance(a, tuple):
        assert isinstance(b, tuple) and len(a) == len(b), what
        for x, y in zip(a, b):
            _same_array(x, y, what)
    else:
        _same_array(a, b, what)


def _compare(c, tol):
    fast = analytic_region(c, tol=tol)
    res = A._build(c, tol)
    if res is None:
        assert fast.status == "empty"
        return "empty"
    pieces = [q for q, *_ in res]
    if len(pieces) == 1 and pieces[0].type == "two-contact" and np.allclose(pieces[0].points[0], pieces[0].points[1]):
        # a single point: the checking constructor, as before
        pt = pieces[0].points[:1]
        ref = Region("degenerate", pt, pt.copy(), c, method="analytic", pieces=tuple(pieces), tol=tol)
    else:
        ref = A._region_of(c, res, tol)
    assert type(fast) is Region
    assert list(fast.__dict__) == list(ref.__dict__)  # the same fields, in the same order
    for key in ("status", "method", "n_solves", "tol", "converged", "certified", "box"):
        assert getattr(fast, key) == getattr(ref, key), key
    assert fast.contacts is c
    assert isinstance(fast.__dict__["_inner"], LazyBoundary) == isinstance(ref.__dict__["_inner"], LazyBoundary)
    for name in ("inner", "outer", "unbounded_directions"):
        _same_array(getattr(fast, name), getattr(ref, name), name)
    assert isinstance(fast.vertices, SupportPoints)
    for name in SupportPoints.__slots__:
        _same_array(getattr(fast.vertices, name), getattr(ref.vertices, name), name)
    fp, rp = fast.pieces, ref.pieces
    assert isinstance(fp, BoundaryPieces)
    assert fp.types == rp.types and fp.force_codes == rp.force_codes and fp.normals == rp.normals
    assert fp.stance is rp.stance
    for name in ("contacts", "motion", "sliding", "starts", "ends", "body"):
        _same_array(getattr(fp, name), getattr(rp, name), name)
    for j in range(len(fp)):
        if fp.force_codes[j] != "arc":
            _same_encoding(fp.force_data[j], rp.force_data[j], f"force data {j}")
        np.testing.assert_array_equal(fp.forces_of(j), rp.forces_of(j))
        assert fp.motion_of(j) == rp.motion_of(j)
    # the pieces the public accessors build are the generic ones
    for a, b in zip(fp, A.boundary_pieces(c, tol=tol)):
        assert a.type == b.type and a.contacts == b.contacts and a.motion == b.motion
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_allclose(a.forces, b.forces, rtol=0, atol=FORCE_TOL)  # (SSS forces: encoded)
        assert a.sliding_directions.keys() == b.sliding_directions.keys()
        for key in a.sliding_directions:
            np.testing.assert_array_equal(a.sliding_directions[key], b.sliding_directions[key])
    return fast.status


@pytest.fixture(params=["numba", "numpy"])
def route(request):
    """The analytic kernels loaded (``numba``) or off (``numpy``) for the whole test (the lazy
    policy would otherwise load them midway, between the two regions compared)."""
    from poise.boundary import _kernels

    saved = dict(_kernels._STATE)
    if request.param == "numba":
        if _kernels.kernel() is None:
            pytest.skip("numba is not installed")
    else:
        _kernels._STATE.update(tried=True, kernel=None)
    yield request.param
    _kernels._STATE.update(saved)


@pytest.mark.parametrize("tol", [1e-1, 1e-3, 1e-7])
def test_fast_region_is_the_generic_one(tol, route):
    seen = {_compare(c, tol) for c in _stances()}
    assert "bounded" in seen


def test_fast_region_pickles_and_survives_the_checking_constructor():
    """A region of the fast route pickles to an equal one, and the checking constructor accepts its
    fields unchanged (what ``dataclasses.replace`` does)."""
    import dataclasses

    c = poise.scene("paper-experiment")
    r = analytic_region(c, tol=1e-3)
    back = pickle.loads(pickle.dumps(r))
    np.testing.assert_array_equal(back.inner, r.inner)
    np.testing.assert_array_equal(back.outer, r.outer)
    assert back.pieces.types == r.pieces.types
    again = dataclasses.replace(r, tol=r.tol)
    np.testing.assert_array_equal(again.inner, r.inner)
    np.testing.assert_array_equal(again.vertices.xy, r.vertices.xy)
    assert again.area == r.area and again.status == r.status


def test_empty_region_is_the_constructors():
    """An empty analytic region (shared read-only parts) equals ``Region("empty", ...)``."""
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.5)
    ref = Region("empty", np.zeros((0, 2)), np.zeros((0, 2)), c, method="analytic", tol=0.5)
    got = A._empty_region(c, 0.5)
    assert list(got.__dict__) == list(ref.__dict__)
    assert got.status == "empty" and got.is_empty and np.isnan(got.gap) and got.area == 0
    for name in ("inner", "outer", "unbounded_directions"):
        _same_array(getattr(got, name), getattr(ref, name), name)
    assert len(got.vertices) == 0 and len(got.pieces) == 0 and got.tol == 0.5
    assert got.to_dict() == ref.to_dict()


def test_empty_stances_take_the_fast_exit():
    """Empty stances of the wide sweep come back empty, as the generic path says."""
    rng = np.random.default_rng(5)
    empty = 0
    for _ in range(300):
        c = random_wide_tripod(rng)
        if A._build(c, 1e-3) is None:
            r = analytic_region(c, tol=1e-3)
            assert r.status == "empty" and r.inner.shape == (0, 2) and not r.contains([[0.0, 0.0]]).any()
            empty += 1
    assert empty > 0


def test_scaled_geometry_on_plain_floats_is_numpys():
    """``_compact.scaled_geometry`` computes the centroid, the scale and the scaled points of a
    tripod on plain floats: bit for bit numpy's ``mean``, ``Contacts.scale`` and ``(P - x0) / L``
    (a rebuilt compact arc solves the same equations as its trace)."""
    from poise.boundary import _compact

    rng = np.random.default_rng(77)
    cases = [random_wide_tripod(rng) for _ in range(200)]
    cases += [poise.Contacts(rng.normal(size=(3, 3)) * 10.0 ** rng.uniform(-3, 3), [[0, 0, 1]] * 3, mu=0.5)
              for _ in range(200)]
    for c in cases:
        geom, x0, L = _compact.scaled_geometry(c)
        ref_x0 = c.points.mean(axis=0)
        assert L == c.scale
        np.testing.assert_array_equal(x0, ref_x0)
        np.testing.assert_array_equal(geom.X, (c.points - ref_x0) / c.scale)
        for got, want in ((geom.N, c.normals), (geom.S, c.tangent_s), (geom.T, c.tangent_t), (geom.mu, c.mu)):
            np.testing.assert_array_equal(got, want)


def test_outer_polygon_of_wrapped_normals_is_the_numpy_one(route):
    """Normals that wrap round (an SSS arc from a two-contact corner past +-pi) are sorted as the
    numpy route sorts them, then the compiled kernel takes them: the same polygon as
    ``_outer_polygon_np`` (the oracle), on the stances where it happens."""
    from poise.boundary import _kernels

    seen = 0
    for c in _stances():
        raw = A._build_raw(c, 1e-1)
        if raw is None or len(raw[2]) < 2:
            continue
        x0, L, recs = raw
        pts = np.concatenate([r[4] for r in recs]) * L + x0[:2]
        th = np.concatenate([r[6] for r in recs])
        if not (th[1:] - th[:-1] < -1e-12).any():
            continue
        seen += 1
        got, ref = A._outer_polygon(pts, th), A._outer_polygon_np(pts, th)
        assert got.shape == ref.shape
        if route == "numba":
            assert _kernels.outer_kernel() is not None
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-14 * c.scale)
    assert seen > 0


def _shoelace(P):
    """Signed area of a polygon (n, 2), summed in exact rational arithmetic (an independent oracle)."""
    from fractions import Fraction

    Q = [(Fraction(x), Fraction(y)) for x, y in P.tolist()]
    return float(sum(Q[i][0] * Q[(i + 1) % len(Q)][1] - Q[i][1] * Q[(i + 1) % len(Q)][0] for i in range(len(Q))) / 2)


def test_ends_area_is_a_lower_bound_of_the_convex_polygons_area():
    """The status shortcut of :func:`_regions._ends_area`: on convex polygons (points of random
    ellipses in counter-clockwise order, far from the origin) the area through a subset of the
    vertices in order never exceeds the whole polygon's, and it is either 0 or positive only
    where the whole area is."""
    from poise.boundary import _regions as Rg

    rng = np.random.default_rng(2024)
    positive = 0
    for _ in range(200):
        n = int(rng.integers(3, 60))
        t = np.sort(rng.uniform(0, 2 * np.pi, n))
        a, b = rng.uniform(1e-6, 1, 2)
        rot = rng.uniform(0, np.pi)
        P = np.stack([a * np.cos(t), b * np.sin(t)], axis=1) @ np.array([[np.cos(rot), np.sin(rot)], [-np.sin(rot), np.cos(rot)]])
        P += rng.uniform(-1e3, 1e3, 2)
        sub = np.sort(rng.choice(n, size=int(rng.integers(2, n + 1)), replace=False))
        lb = Rg._ends_area(P[sub])
        whole = _shoelace(P)
        assert 0.5 * lb <= whole * (1 + 1e-9) + 1e-12
        if lb > 0:
            positive += 1
            assert whole > 0 and Rg._polygon_area(P) > 0
    assert positive > 50  # (the shortcut does fire)


def test_ends_area_proves_nothing_for_collinear_or_sliver_ends():
    from poise.boundary import _regions as Rg

    line = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [3.0, 3.0 + 1e-13], [4.0, 4.0]])
    assert Rg._ends_area(line) == 0.0
    assert Rg._ends_area(line[::-1]) == 0.0
    assert Rg._ends_area(np.array([[1.0, 2.0], [1.0, 2.0]])) == 0.0
    # a sliver of area 1e-12 over a unit extent: left to the full pass
    assert Rg._ends_area(np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 2e-12]])) == 0.0
    assert Rg._ends_area(np.array([[0.0, 0.0], [1.0, 0.0], [0.5, 0.5]])) == pytest.approx(0.5)
