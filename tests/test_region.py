"""The Region result: stacked arrays with vertices and pieces built on demand (issue 14 item 3),
pickling, read-only arrays, and its size."""

import pickle
import sys

import numpy as np
import pytest

import poise
from poise import _stacked
from poise.region import FORCE_TOL, BoundaryPiece, BoundaryPieces, Region, SupportPoint, SupportPoints

#: The size the issue asks for a tame tripod's region at tol 1e-6 [bytes].
SIZE_LIMIT = 30_000


def deep_sizeof(obj, seen=None) -> int:
    """Bytes held by ``obj`` and everything it references (numpy buffers once; interned strings
    and classes are shared, not counted)."""
    seen = set() if seen is None else seen
    if id(obj) in seen or obj is None or isinstance(obj, (str, type)):
        return 0
    seen.add(id(obj))
    size = sys.getsizeof(obj)
    if isinstance(obj, np.ndarray):
        return size + (deep_sizeof(obj.base, seen) if obj.base is not None else 0)
    if isinstance(obj, dict):
        return size + sum(deep_sizeof(k, seen) + deep_sizeof(v, seen) for k, v in obj.items())
    if isinstance(obj, (list, tuple, set, frozenset)):
        return size + sum(deep_sizeof(x, seen) for x in obj)
    if hasattr(obj, "__dict__"):
        size += deep_sizeof(obj.__dict__, seen)
    for cls in type(obj).__mro__:
        for name in getattr(cls, "__slots__", ()):
            if hasattr(obj, name):
                size += deep_sizeof(getattr(obj, name), seen)
    return size


def _original_pieces(region):
    """The pieces as the assembler made them (the constructor's input)."""
    return [BoundaryPiece(p.type, p.contacts, p.motion, p.sliding_directions, np.array(p.points), np.array(p.forces))
            for p in region.pieces]


def test_pieces_rebuild_what_was_given(paper, tame_tripods):
    for c in [paper] + tame_tripods[:6]:
        r = poise.region(c, tol=1e-6)
        given = _original_pieces(r)
        again = Region(r.status, r.inner, r.outer, c, vertices=tuple(r.vertices), method=r.method, pieces=given)
        assert isinstance(again.pieces, BoundaryPieces) and len(again.pieces) == len(given)
        for a, b in zip(again.pieces, given):
            assert a.type == b.type and a.contacts == b.contacts and a.motion == b.motion
            np.testing.assert_array_equal(a.points, b.points)
            np.testing.assert_allclose(a.forces, b.forces, rtol=0, atol=FORCE_TOL)
            assert a.sliding_directions.keys() == b.sliding_directions.keys()
            for key in a.sliding_directions:
                np.testing.assert_array_equal(a.sliding_directions[key], b.sliding_directions[key])
        # slicing and negative indices behave as on a tuple
        assert [p.type for p in again.pieces[1:] + again.pieces[:1]] == [p.type for p in given[1:] + given[:1]]
        assert again.pieces[-1].type == given[-1].type
        with pytest.raises(IndexError):
            again.pieces[len(given)]
        # the analytic boundary is stored once: the pieces' body is the inner polygon itself
        if r.method == "analytic" and r.status == "bounded":
            assert again.pieces.body is again.inner


def test_support_points_rebuild_what_was_given(stances):
    r = poise.region(stances[0], tol=1e-4)
    given = [SupportPoint(v.xy.copy(), v.direction.copy(), v.upper, v.forces.copy(), v.lift, v.slide, v.stick)
             for v in r.vertices]
    sp = SupportPoints.from_points(given)
    assert len(sp) == len(given)
    for a, b in zip(sp, given):
        np.testing.assert_array_equal(a.xy, b.xy)
        np.testing.assert_array_equal(a.forces, b.forces)
        assert (a.lift, a.slide, a.stick, a.upper) == (b.lift, b.slide, b.stick, b.upper)
        assert sorted(a.lift + a.slide + a.stick) == list(range(stances[0].k))


def test_pickle_round_trip_and_read_only(paper):
    for c in (paper, poise.scene("quadruped-rough"), poise.scene("chimney")):
        r = poise.region(c, tol=1e-6)
        back = pickle.loads(pickle.dumps(r))
        if isinstance(r.__dict__["_inner"], _stacked.LazyBoundary):
            # a compact analytic boundary (issue 14) ships its normals and nodes; both copies
            # rebuild the same arrays from them (the traced ones to the solver's tolerance:
            # tests/test_compact.py)
            _stacked._CACHE.clear()
        for name in ("inner", "outer", "unbounded_directions"):
            np.testing.assert_array_equal(getattr(back, name), getattr(r, name))
            assert not getattr(back, name).flags.writeable
        assert back.to_dict() == r.to_dict()
        for v in back.vertices:
            assert not v.xy.flags.writeable and not v.forces.flags.writeable
        for a, b in zip(back.pieces, r.pieces):
            np.testing.assert_array_equal(a.forces, b.forces)
            assert not a.points.flags.writeable or a.points.base is None
        if r.method == "analytic":  # (a numeric region's traced pieces are not its inner polygon)
            assert back.pieces.body is back.inner  # still stored once after a round trip
        with pytest.raises(ValueError):
            back.inner[0, 0] = 1.0


def test_tame_tripod_region_is_compact(paper):
    # issue 14: a tame tripod's region at tol 1e-6 at most 30 kB in memory and pickled
    for c in (paper, poise.scene("flat-tripod"), poise.scene("motivational")):
        r = poise.region(c, tol=1e-6)
        assert len(pickle.dumps(r)) <= SIZE_LIMIT
        assert deep_sizeof(r) <= SIZE_LIMIT
        # and not by dropping the boundary: it has a few hundred points
        assert sum(len(p.points) for p in r.pieces) >= (3 if c.name == "flat-tripod" else 200)


def test_deep_sizeof_counts_what_it_should():
    a = np.zeros(1000)
    assert deep_sizeof(a) >= 8000 and deep_sizeof([a, a]) < 2 * 8000


def test_sss_force_decoding_matches_a_linear_solve(paper, tame_tripods):
    """The compact SSS encoding (cone angles) rebuilds forces by Cramer's rule: the same as a
    pivoted linear solve of eq. 14, and forces that balance the weight on their cones' boundaries."""
    from poise.region import _sss_decode

    rng = np.random.default_rng(3)
    for c in [paper] + tame_tripods[:6]:
        phi = rng.uniform(-np.pi, np.pi, size=(50, 3))
        got = _sss_decode(phi, c)
        u = c.normals[None] + c.mu[None, :, None] * (np.cos(phi)[..., None] * c.tangent_s[None]
                                                     + np.sin(phi)[..., None] * c.tangent_t[None])
        lam = np.linalg.solve(np.swapaxes(u, 1, 2), np.broadcast_to([0.0, 0.0, 1.0], (50, 3))[..., None])[..., 0]
        cond = np.linalg.cond(np.swapaxes(u, 1, 2))
        ok = cond < 1e8
        np.testing.assert_allclose(got[ok], (lam[..., None] * u)[ok], rtol=0, atol=1e-15 * cond[ok].max() * 10)
        np.testing.assert_allclose(got[ok].sum(axis=1), np.broadcast_to([0.0, 0.0, 1.0], (ok.sum(), 3)), atol=1e-9)
        # each force on its cone's boundary: tangential part mu times the normal part
        fn = np.einsum("nkj,kj->nk", got[ok], c.normals)
        ft = np.linalg.norm(got[ok] - fn[..., None] * c.normals[None], axis=2)
        np.testing.assert_allclose(ft, np.abs(fn) * c.mu[None], rtol=1e-9, atol=1e-12)


def test_compiled_sss_encoder_matches_numpy(paper, tame_tripods, monkeypatch):
    """The compiled SSS encoder (boundary._kernels._sss_encode) gives numpy's cone angles, and the
    forces the numpy decoder rebuilds from them are the analytic route's to FORCE_TOL."""
    import importlib

    from poise.boundary import _kernels

    if _kernels.kernel() is None:
        pytest.skip("numba is not installed (the fast extra)")
    region_module = importlib.import_module("poise.region")
    checked = 0
    for c in [paper] + tame_tripods[:8]:
        r = poise.region(c, tol=1e-6)
        for p in r.pieces:
            if p.type != "SSS" or not (p.motion["slide"] == [0, 1, 2]) or len(p.points) <= _stacked._SHORT:
                continue  # (pieces of at most _SHORT points keep their forces as they are: "full")
            f = np.array(p.forces)
            code, (phi, rows, kept) = region_module._encode_forces(f, c, True)
            with monkeypatch.context() as mp:
                mp.setattr(_kernels, "_ENCODE", None)
                code0, (phi0, rows0, _) = region_module._encode_forces(f, c, True)
            assert code == code0 == "sss"
            good = np.setdiff1d(np.arange(len(f)), np.union1d(rows, rows0))
            np.testing.assert_allclose(phi[good], phi0[good], rtol=0, atol=1e-12)
            back = region_module._decode_forces(code, (phi, rows, kept), c)
            np.testing.assert_allclose(back, f, rtol=0, atol=FORCE_TOL)
            checked += 1
    assert checked >= 3
