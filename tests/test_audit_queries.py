"""Audit: the region queries (margin, nearest, center) on stances outside the usual tests."""

import warnings

import numpy as np
import pytest

import poise

# Four nearly collinear contacts of a 7 m stance 6.6 km from the origin (a seeded draw of the
# audit's generator): its numeric inner polygon has edges down to 7e-12 m.
FAR_POINTS = [[-3195.37673311279, 5780.079706731742, 0.15320599576979638], [-3191.358963301872, 5777.747665216084, -0.45920430106285504], [-3191.8703825079706, 5778.0445173517755, -0.38127207738047814], [-3198.4740522189636, 5781.877438497568, 0.6254020726669357]]
FAR_NORMALS = [[-0.27562151635472015, 0.7631083748547525, 0.5845497309458482], [0.0, 0.0, 1.0], [-0.9209753380066125, 0.20155057617952366, 0.33343933784919233], [0.26013272593723985, -0.8575423473040978, 0.44379284297590815]]
FAR_MU = [0.06144543674549234, 1.3289599247592256, 0.1605282559060529, 0.48408054837438835]


def _box_chimney() -> poise.Contacts:
    """Eight wall contacts, two heights, on the four walls of a square shaft (mu = 1): the body can
    squeeze itself and hold any torque, so every CoM position is feasible."""
    pts, nor = [], []
    for z in (0.0, 1.0):
        for (x, y), (nx, ny) in (((1, 0), (-1, 0)), ((-1, 0), (1, 0)), ((0, 1), (0, -1)), ((0, -1), (0, 1))):
            pts.append([x, y, z])
            nor.append([nx, ny, 0.0])
    return poise.Contacts(pts, nor, 1.0)


def test_whole_plane_region_has_no_nearest_boundary_point():
    c = _box_chimney()
    r = poise.region(c)
    # independent check that the region is the whole plane: far CoMs in every direction balance
    far = 50.0 * np.column_stack([np.cos(np.arange(8) * np.pi / 4), np.sin(np.arange(8) * np.pi / 4)])
    assert np.asarray(poise.equilibrium(c, far).feasible).all()
    assert r.status == "unbounded"
    assert np.isposinf(r.margin([[0.0, 0.0], [3.0, -2.0]])).all()
    with pytest.raises(poise.InputError, match="no boundary"):
        r.nearest([0.0, 0.0])


def _segment_signed(poly, pts):
    """Independent signed distance to a counter-clockwise convex polygon: the distance to the
    nearest edge segment (no edge normals), positive where every edge turns left of the point."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    out = []
    for p in pts:
        t = np.clip(((p - a) * ab).sum(1) / (ab * ab).sum(1), 0.0, 1.0)
        dist = np.linalg.norm(a + t[:, None] * ab - p, axis=1).min()
        cross = ab[:, 0] * (p - a)[:, 1] - ab[:, 1] * (p - a)[:, 0]
        out.append(dist if (cross >= 0).all() else -dist)
    return np.array(out)


def test_margin_of_polygon_with_rounding_level_edges_far_from_the_origin():
    # A numeric region's inner polygon can repeat a vertex a hair apart (edges of 7e-12 m were seen
    # on a 7 m stance 6.6 km from the origin): such an edge's normal is set by rounding. Here: a
    # 400-gon of radius 1 m, 6.7 km out, every 7th vertex doubled 1e-11 m along the tangent with a
    # 2e-13 m radial wobble (convex to rounding).
    rng = np.random.default_rng(0)
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    rows = []
    for i, p in enumerate(np.column_stack([np.cos(t), np.sin(t)])):
        rows.append(p)
        if i % 7 == 0:
            rows.append(p + 1e-11 * np.array([-p[1], p[0]]) + 2e-13 * p * rng.choice([-1, 1]))
    poly = np.array(rows) + [6000.0, -3000.0]
    c = poise.Contacts([[6000.0, -3001.0, 0], [6001.0, -2999.0, 0], [5999.0, -2999.0, 0]], [[0, 0, 1]] * 3, 0.5)
    r = poise.Region("bounded", poly, poly, c)
    q = poly.mean(axis=0) + rng.normal(size=(400, 2)) * 1.5
    expected = _segment_signed(poly, q)
    assert np.abs(r.margin(q) - expected).max() <= 1e-9
    lower, upper = r.margin_bounds(q)
    assert np.abs(lower - expected).max() <= 1e-9 and np.abs(upper - expected).max() <= 1e-9
    xy, radius = r.center()
    assert abs(radius - _segment_signed(poly, xy[None])[0]) <= 1e-9


def test_margin_matches_segment_distances_on_a_far_near_collinear_stance():
    # a seeded draw of the audit's generator: four nearly collinear contacts, 7 m, 6.6 km out,
    # whose numeric inner polygon has edges down to 7e-12 m (margin was off by 1.2e-2 m)
    c = poise.Contacts(FAR_POINTS, FAR_NORMALS, FAR_MU)
    with warnings.catch_warnings():  # the gap may stop short of tol here (reported in Region.gap)
        warnings.simplefilter("ignore", poise.PoiseWarning)
        r = poise.region(c)
    rng = np.random.default_rng(1)
    q = r.inner.mean(axis=0) + rng.normal(size=(200, 2)) * np.ptp(r.inner, axis=0).max()
    assert np.abs(r.margin(q) - _segment_signed(r.inner, q)).max() <= 1e-9 * c.scale


@pytest.mark.parametrize("minor", [3e-7, 1e-9])
def test_center_of_a_sliver_is_the_deepest_point(minor):
    # a region can be a sliver (nearly collinear contacts): here a 200-gon inscribed in an ellipse
    # with semi-axes 0.2 m and `minor`. Its largest disc is centred on the ellipse's centre with a
    # radius between minor * cos(pi / 200) (the polygon's edge at the minor axis) and minor.
    # HiGHS's absolute tolerances (1e-7) used to leave the centre at 73 % of that for 3e-7.
    t = np.linspace(0, 2 * np.pi, 200, endpoint=False) + np.pi / 200
    poly = np.column_stack([0.2 * np.cos(t), minor * np.sin(t)]) + [0.03, -0.1]
    c = poise.Contacts([[-0.2, -0.1, 0], [0.3, -0.1, 0], [0.03, 0.2, 0]], [[0, 0, 1]] * 3, 0.5)
    r = poise.Region("bounded", poly, poly, c)
    xy, radius = r.center()
    assert minor * np.cos(np.pi / 200) * (1 - 1e-6) <= radius <= minor
    assert r.center().radius_upper >= radius
    assert abs(radius - float(r.margin(xy))) <= 1e-15


def test_unbounded_region_margin_and_nearest_beyond_the_clipping_box():
    # The chimney's region is a half-plane. Its polygons are clipped to a box of 10 stance sizes;
    # beyond it Region.margin measured points outside the region to the clipped edges (-47 m for a
    # point 4.7 m from the boundary) and Region.nearest returned a box corner. Checked against the
    # physics: the nearest point's neighbours just inside / outside along its normal balance / do
    # not, and the query itself balances exactly where its margin is positive.
    c = poise.scene("chimney")
    r = poise.region(c)
    assert r.status == "unbounded"
    eps = 1e-3 * c.scale
    rng = np.random.default_rng(0)
    queries = rng.uniform(-1, 1, (30, 2)) * [60.0, 8.0]  # the box spans about 6 m
    for p in queries:
        n = r.nearest(p)
        assert abs(abs(n.margin) - np.linalg.norm(n.point - p)) <= 1e-9 * c.scale
        assert abs(float(r.margin(n.point))) <= 1e-9 * c.scale
        feasible = poise.equilibrium(c, np.array([p, n.point - eps * n.normal, n.point + eps * n.normal])).feasible
        assert bool(feasible[0]) == (n.margin > 0) and feasible[1] and not feasible[2]
