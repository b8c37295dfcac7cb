"""Far from the origin a region keeps its kind: a polygon's area and centroid are computed
relative to one of its vertices, not by the shoelace sum in world coordinates (which cancels)."""

import warnings

import numpy as np
import pytest

import poise
from poise import _polygon

# A tame 1 cm tripod 2e5 m from the origin (stance 56 of benchmarks/bench_extreme.py's seed 7):
# its analytic region (area 1.2e-5 m^2, an eighth of the stance's square) was called "degenerate"
FAR_POINTS = [[-199431.6022395506, -31518.276800881853, 80.73899876342104],
              [-199431.6018277617, -31518.26966961194, 80.7371771271571],
              [-199431.59217874793, -31518.27243636347, 80.73602978382546]]
FAR_NORMALS = [[-0.18783767986907698, 0.5009107805572213, 0.8448700467781761],
               [-0.016404825962193455, 0.055157597214588745, 0.9983428875665232],
               [-0.3050485276333413, 0.24127735567797753, 0.9212657778436001]]
FAR_MU = [0.20434573787375046, 0.6841858496468858, 0.0923829736032706]


def _quiet(c, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", poise.PoiseWarning)
        return poise.region(c, **kw)


def test_a_far_tripods_analytic_region_is_bounded_with_the_numeric_area():
    c = poise.Contacts(FAR_POINTS, FAR_NORMALS, FAR_MU)
    a = _quiet(c, method="analytic", tol=1e-6)
    n = _quiet(c, method="numeric", tol=1e-6)
    assert n.status == "bounded"
    assert a.status == "bounded"
    # both certified to 1e-6 of the area: they agree to about that
    assert a.area == pytest.approx(n.area, rel=1e-5)


@pytest.mark.parametrize("seed", range(6))
def test_moving_a_tripod_far_away_keeps_its_regions_kind_and_area(seed):
    rng = np.random.default_rng(seed)
    c = poise.testing.random_tame_tripod(rng, size=0.01)
    near = _quiet(c, method="analytic", tol=1e-6)
    shift = np.array([rng.uniform(-3e5, 3e5), rng.uniform(-3e5, 3e5), 0.0])
    moved = poise.Contacts(c.points + shift, c.normals, c.mu)
    far = _quiet(moved, method="analytic", tol=1e-6)
    assert far.status == near.status
    if near.status == "bounded":
        # rounding of the moved coordinates is 6e-11 m, on regions of a few mm
        assert far.area == pytest.approx(near.area, rel=1e-4)


def test_centroid_far_from_the_origin_is_the_translated_centroid():
    rng = np.random.default_rng(3)
    t = np.sort(rng.uniform(0, 2 * np.pi, 40))
    poly = np.column_stack([0.01 * np.cos(t) + 0.002, 0.004 * np.sin(t)])  # an ellipse, 1 cm
    # the independent value: the centroid of the fan of triangles from a vertex, near the origin
    o = poly[0]
    u, v = poly[1:-1] - o, poly[2:] - o
    tri_a = (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]) / 2
    expect = (tri_a[:, None] * (o + poly[1:-1] + poly[2:]) / 3).sum(axis=0) / tri_a.sum()
    assert np.allclose(_polygon.centroid(poly), expect, rtol=0, atol=1e-15)
    shift = np.array([2.5e5, -1.5e5])
    got = _polygon.centroid(poly + shift) - shift
    assert np.allclose(got, expect, rtol=0, atol=1e-9)  # the moved vertices' rounding is 3e-11 m
    assert _polygon.area(poly + shift) == pytest.approx(tri_a.sum(), rel=1e-6)
