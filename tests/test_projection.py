"""The numeric region (certified iterative projection) against independent computations."""

import numpy as np
import pytest
from conftest import flat

import poise
from poise import _polygon
from poise.errors import InputError
from poise.testing import assert_regions_close, random_tame_tripod

TOL = 1e-6


def _inside(outer_region, inner_region, slack):
    """Every inner vertex of one region lies in the other's outer polygon (within slack)."""
    d = _polygon.distance_to_polygon(outer_region.outer, inner_region.inner)
    return float(d.max()) <= slack


def _check_certificates(c, r):
    """Each vertex is feasible with its witness forces; each outer line holds for every vertex."""
    for v in r.vertices:
        f = v.forces
        assert np.allclose(f.sum(axis=0), [0, 0, 1], atol=1e-12)
        tau = np.cross(c.points, f).sum(axis=0)
        assert abs(tau[2]) <= 1e-12 * c.scale
        assert np.allclose([-tau[1], tau[0]], v.xy, atol=1e-12 * c.scale)
        fn = np.einsum("ij,ij->i", f, c.normals)
        ft = np.linalg.norm(f - fn[:, None] * c.normals, axis=1)
        assert (ft <= c.mu * fn + 1e-13).all()
    pts = np.array([v.xy for v in r.vertices])
    for v in r.vertices:
        assert (pts @ v.direction <= v.upper + 1e-13 * c.scale).all()


@pytest.mark.parametrize("seed", range(4))
def test_flat_ground_gives_the_support_polygon_for_any_mu(seed):
    rng = np.random.default_rng(seed)
    k = [3, 4, 5, 7][seed]
    xy = rng.uniform(-1, 1, size=(k, 2))
    c = flat(xy, mu=rng.uniform(0.05, 1.5), z=rng.uniform(-2, 2))
    r = poise.project(c, tol=TOL)
    sp = c.support_polygon
    assert r.status == "bounded"
    assert abs(r.area - abs(_polygon.area(sp))) <= 1e-9 * abs(_polygon.area(sp))
    assert _polygon.hausdorff(r.inner, sp) <= 1e-7 and _polygon.hausdorff(sp, r.outer) <= 1e-6
    _check_certificates(c, r)


def test_certificates_and_gap(paper, tame_tripods, stances):
    for c in [paper, *tame_tripods[:6], *stances]:
        r = poise.project(c, tol=TOL)
        if r.status != "bounded":
            continue
        assert r.converged and 0 <= r.gap <= TOL
        assert r.certified
        assert r.hausdorff < 1e-2 * c.scale
        _check_certificates(c, r)


def test_brute_force_grid_agrees(paper):
    """A grid of exact point tests (a different program: six balance rows, least-norm forces)."""
    r = poise.project(paper, tol=1e-5)
    lo, hi = paper.support_polygon.min(axis=0), paper.support_polygon.max(axis=0)
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 17), np.linspace(lo[1], hi[1], 17))
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    feas = poise.equilibrium(paper, pts).feasible
    dist = _polygon.boundary_distance(r.outer, pts)
    clear = dist > 2 * r.hausdorff + 1e-9
    assert clear.sum() > 200
    assert (feas[clear] == r.contains(pts[clear])).all()
    assert (feas[clear] == r.contains(pts[clear], polygon="outer")).all()


def test_two_contacts_give_the_planar_segment_of_prop_2_2():
    """Two contacts: R~ is a segment on their line; its ends from a bisection of point tests."""
    for tilt_deg, mu in ((0, 0.3), (25, 0.3), (40, 0.5), (25, 0.6)):
        t = np.deg2rad(tilt_deg)
        c = poise.Contacts([[0, 0, 0], [1, 0, 0.2]], [[np.sin(t), 0, np.cos(t)], [-np.sin(t), 0, np.cos(t)]], mu)
        r = poise.project(c)
        assert r.status in ("degenerate", "empty")
        if r.status == "empty":
            assert not poise.equilibrium(c, [0.5, 0.0]).feasible
            continue
        xs = np.sort(r.inner[:, 0])
        assert np.allclose(r.inner[:, 1], 0, atol=1e-9)

        def feasible(x, c=c):
            return bool(poise.equilibrium(c, [x, 0.0]).feasible)

        for end, outside in ((xs[0], xs[0] - 0.5), (xs[-1], xs[-1] + 0.5)):
            a, b = (end + (0.5 * (xs[0] + xs[-1]) - end) * 1e-3), outside
            assert feasible(a) and not feasible(b)
            for _ in range(40):
                m = 0.5 * (a + b)
                a, b = (m, b) if feasible(m) else (a, m)
            assert abs(a - end) < 1e-6


def test_prop_3_1_on_random_tame_tripods(tame_tripods):
    for c in tame_tripods:
        r = poise.project(c, tol=1e-5)
        if r.status == "empty":
            continue
        sp = c.support_polygon
        # tame: R~ inside P~
        assert _polygon.distance_to_polygon(sp, r.inner).max() <= 1e-9 * c.scale
    rng = np.random.default_rng(11)
    n_flat = 0
    while n_flat < 4:
        c = random_tame_tripod(rng, mu_range=(0.6, 1.2), max_tilt=np.deg2rad(25))
        if not c.quasi_flat.all():
            continue
        n_flat += 1
        r = poise.project(c, tol=1e-5)
        # all quasi-flat too: R~ = P~
        assert _polygon.hausdorff(r.inner, c.support_polygon) <= 1e-6 * c.scale


def _rotz(a):
    return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])


def test_invariances(paper, tame_tripods):
    for c in (paper, tame_tripods[1], tame_tripods[2]):
        base = poise.project(c, tol=TOL)
        if base.status != "bounded":
            continue
        a = 0.7
        rot = poise.project(c.transformed(_rotz(a), [0.3, -2.0, 5.0]), tol=TOL)
        back = (rot.inner - [0.3, -2.0]) @ _rotz(a)[:2, :2]  # undo: rotate by -a
        moved = poise.Region("bounded", back, (rot.outer - [0.3, -2.0]) @ _rotz(a)[:2, :2], c)
        assert_regions_close(base, moved, 1e-9 * c.scale)
        for other in (c.permuted([2, 0, 1]), c.with_tangent_rotation([0.3, 2.0, -1.0]), c.transformed(translation=[0, 0, -3.0])):
            assert_regions_close(base, poise.project(other, tol=TOL), 1e-9 * c.scale)


def test_region_grows_with_mu(paper):
    regions = [poise.project(paper.with_mu(m), tol=1e-5) for m in (0.15, 0.26, 0.4)]
    for small, big in zip(regions, regions[1:]):
        assert _inside(big, small, 1e-12)
        assert small.area < big.area


def test_pyramids_bracket_the_exact_region(paper, tame_tripods):
    for c in (paper, tame_tripods[3]):
        exact = poise.project(c, tol=TOL)
        for m in (4, 8, 16):
            inner = poise.project(c, cone="pyramid-inner", sides=m, tol=1e-9)
            outer = poise.project(c, cone="pyramid-outer", sides=m, tol=1e-9)
            assert _inside(exact, inner, 1e-10 * c.scale)
            assert _inside(outer, exact, 1e-10 * c.scale)
            assert inner.area <= exact.area <= outer.area


def test_newton_and_clarabel_give_the_same_certified_region(tame_tripods, stances):
    for c in tame_tripods[:5] + stances[:2]:
        a = poise.project(c, tol=TOL)
        b = poise.project(c, tol=TOL, solver="clarabel")
        if a.status != "bounded":
            assert a.status == b.status
            continue
        # both certified: each one's inner polygon lies in the other's outer (to rounding, which
        # is largest where two supporting lines are nearly parallel)
        assert _inside(a, b, 1e-10 * c.scale) and _inside(b, a, 1e-10 * c.scale)


def test_empty_region():
    # all three plates steeper than their friction angle, tilted the same way: nothing holds
    n = [np.sin(0.6), 0, np.cos(0.6)]
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [n] * 3, 0.2)
    r = poise.project(c)
    assert r.status == "empty" and r.inner.shape == (0, 2) and r.outer.shape == (0, 2)
    assert not r.contains([[0.2, 0.2]]).any()
    assert not poise.equilibrium(c, [0.2, 0.2]).feasible


def test_unbounded_region_reports_directions_and_box():
    c = poise.scene("chimney")
    r = poise.project(c, tol=1e-5)
    assert r.status == "unbounded" and r.box is not None and len(r.unbounded_directions)
    # far out along every reported direction, the body is still held; against the half-plane's
    # inward direction it is not
    centre = r.inner.mean(axis=0)
    for d in r.unbounded_directions:
        assert poise.equilibrium(c, centre + 50 * c.scale * d).feasible
    assert len(r.unbounded_directions) == 3
    inward = r.unbounded_directions[1]
    assert not poise.equilibrium(c, centre - 50 * c.scale * inward).feasible
    assert np.allclose(np.linalg.norm(r.unbounded_directions, axis=1), 1)


def test_degenerate_regions():
    one = poise.project(flat([[0.2, 0.3]]))
    assert one.status == "degenerate" and np.allclose(one.inner, [[0.2, 0.3]])
    two = poise.project(flat([[0, 0], [1, 0]]))
    assert two.status == "degenerate" and len(two.inner) == 2
    assert np.allclose(np.sort(two.inner[:, 0]), [0, 1], atol=1e-7)
    three = poise.project(flat([[0, 0], [1, 1], [2, 2]]))
    assert three.status == "degenerate" and np.allclose(np.sort(three.inner[:, 0]), [0, 2], atol=1e-7)
    assert three.contains([[1.0, 1.0]])[0] and not three.contains([[1.0, 1.1]])[0]


def test_labels_on_flat_ground():
    """On flat ground with vertical normals a support point at a vertex carries the weight alone."""
    c = flat([[0, 0], [1, 0], [0, 1]], mu=0.5)
    r = poise.project(c)
    for v in r.vertices:
        j = int(np.argmin(np.linalg.norm(c.points[:, :2] - v.xy, axis=1)))
        if np.linalg.norm(c.points[j, :2] - v.xy) < 1e-9:
            assert v.stick == (j,) and set(v.lift) == {0, 1, 2} - {j}


def test_contains_is_vectorized_and_matches_a_halfplane_test(paper):
    r = poise.project(paper, tol=1e-5)
    rng = np.random.default_rng(2)
    pts = rng.uniform(-0.1, 0.1, size=(2000, 2))
    a, b = _polygon.halfplanes(r.inner)
    expected = ((pts @ a.T) <= b).all(axis=1)
    assert (r.contains(pts) == expected).all()
    assert r.contains(pts.reshape(40, 50, 2)).shape == (40, 50)


@pytest.mark.parametrize(
    "kw, fragment",
    [({"tol": 0}, "tol must be a positive"), ({"tol": float("nan")}, "tol must be"), ({"cone": "cube"}, "cone must be"),
     ({"cone": "pyramid-inner", "sides": 2}, "sides must be"), ({"max_solves": 3}, "max_solves"),
     ({"solver": "mosek"}, "solver must be")],
)
def test_bad_options(paper, kw, fragment):
    with pytest.raises(InputError) as info:
        poise.project(paper, **kw)
    assert fragment in str(info.value)


def test_region_rejects_unknown_method(paper):
    with pytest.raises(InputError, match="method must be"):
        poise.region(paper, method="magic")
    with pytest.raises(InputError, match="poise.Contacts"):
        poise.region([[0, 0, 0]])


def test_random_stances_of_every_kind_agree_with_point_tests():
    """Seeded fuzzing over k = 1..7, any normals (also non-tame, empty, unbounded, degenerate)."""
    rng = np.random.default_rng(123)
    seen = set()
    for _ in range(60):
        k = int(rng.integers(1, 8))
        pts = rng.uniform(-1, 1, (k, 3)) * [1, 1, rng.uniform(0, 1)]
        n = rng.normal(size=(k, 3))
        n[:, 2] += rng.uniform(0, 3)
        c = poise.Contacts(pts, n, rng.uniform(0.05, 1.5, k))
        r = poise.project(c, tol=1e-4, max_solves=3000)
        seen.add(r.status)
        for v in r.vertices:
            assert np.allclose(v.forces.sum(axis=0), [0, 0, 1], atol=1e-9)
        if r.status not in ("bounded", "unbounded"):
            continue
        p = rng.uniform(r.outer.min(0) - 0.1, r.outer.max(0) + 0.1, (20, 2))
        if r.box is not None:
            p = p[((p >= r.box[0]) & (p <= r.box[1])).all(axis=1)]
        feas = poise.equilibrium(c, p).feasible
        clear = _polygon.boundary_distance(r.outer, p) > 1e-7 * c.scale
        assert not (r.contains(p) & ~feas & clear).any()
        assert not (~r.contains(p, polygon="outer") & feas & clear).any()
    assert seen == {"bounded", "unbounded", "empty", "degenerate"}


# -- regressions from the core review (issue 2) ------------------------------------------------


@pytest.mark.parametrize("offset", [[5e5, 5e6, 100.0], [2e4, 2e4, 0.0], [1e4, -1e4, 1e4]])
def test_far_from_the_origin_the_region_is_the_same(paper, offset):
    base = poise.project(paper, tol=TOL)
    far = poise.project(paper.transformed(None, offset), tol=TOL)
    assert far.converged and 0 <= far.gap <= TOL
    assert abs(far.area - base.area) <= 1e-6 * base.area
    moved = poise.Region("bounded", base.inner + offset[:2], base.outer + offset[:2], far.contacts)
    assert_regions_close(far, moved, 1e-8)
    # and the point test agrees there (torque residuals are taken about the contacts)
    inside = far.inner.mean(axis=0)
    assert poise.equilibrium(far.contacts, inside).feasible


def test_unbounded_wedge_and_ray_point_the_right_way(paper):
    p = paper.points
    # the third foot pushes up against a ceiling: a wedge of unbounded directions
    c = poise.Contacts(p, [[0, 0, 1], [0, 0, 1], [0, 0, -1]], 0.5)
    r = poise.project(c, tol=1e-5)
    assert r.status == "unbounded" and len(r.unbounded_directions) == 2
    centre = r.inner.mean(axis=0)
    for d in r.unbounded_directions:
        assert poise.equilibrium(c, centre + 100 * d).feasible
        assert not poise.equilibrium(c, centre - 100 * d).feasible
    mid = r.unbounded_directions.sum(axis=0)
    assert poise.equilibrium(c, centre + 100 * mid / np.linalg.norm(mid)).feasible


def test_contacts_on_a_vertical_line_hold_a_two_dimensional_region():
    pole = poise.Contacts([[0, 0, 0.5], [0, 0, 1.0]], [[1, 0, 0], [-1, 0, 0]], 0.8)
    r = poise.project(pole, tol=1e-5)
    assert r.status == "unbounded" and r.area > 0
    assert poise.equilibrium(pole, [0.6, 0.0]).feasible and r.contains([[0.6, 0.0]], polygon="outer")[0]
    assert not poise.equilibrium(pole, [-0.6, 0.0]).feasible and not r.contains([[-0.6, 0.0]])[0]


@pytest.mark.parametrize("eps", [3e-4, 1e-4, 1e-5])
def test_thin_slivers_are_not_called_degenerate(eps):
    # the thinnest sliver's 1e-6 relative gap is about 1e-12 m wide; its precision floor (about
    # 4e-15 perimeter / area = 2e-9) is far below tol, so it must converge, with no warning
    for a in np.linspace(0, np.pi, 5):
        rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
        s = poise.Contacts(np.array([[0, 0, 0], [1, 0, 0], [0.5, eps, 0]]) @ rot.T, [[0, 0, 1]] * 3, 0.5)
        r = poise.project(s)
        assert r.status == "bounded" and r.converged
        assert abs(r.area - 0.5 * eps) <= 1e-6 * 0.5 * eps
        assert r.contains(r.inner.mean(axis=0)[None], polygon="outer")[0]


def test_a_smaller_tol_is_never_worse_even_when_capped():
    c = poise.scene("hexapod-rough")
    coarse = poise.project(c, tol=1e-6)
    with pytest.warns(poise.PoiseWarning):
        capped = poise.project(c, tol=1e-9, max_solves=1500)
    assert not capped.converged
    assert capped.gap <= coarse.gap and capped.hausdorff <= coarse.hausdorff


def test_tiny_regions_converge_with_newton_as_with_clarabel():
    """A region 1e-4 of its stance across: both solvers certify it, and agree."""
    w = poise.Contacts([[0, 0, 0], [1, 0, 0.5], [0, 1, 0.5]], [[0, 0, 1], [1, 0, 0], [1, 0, 0]], [1e-3, 0.1, 0.1])
    a = poise.project(w, tol=1e-5)
    b = poise.project(w, tol=1e-5, solver="clarabel")
    assert a.converged and b.converged and a.area < 1e-7
    assert _inside(a, b, 1e-13) and _inside(b, a, 1e-13)


def test_the_solve_limit_stops_with_a_warning():
    w = poise.Contacts([[0, 0, 0], [1, 0, 0.5], [0, 1, 0.5]], [[0, 0, 1], [1, 0, 0], [1, 0, 0]], [1e-3, 0.1, 0.1])
    with pytest.warns(poise.PoiseWarning, match="did not reach"):
        r = poise.project(w, tol=1e-12, max_solves=600)
    assert not r.converged and r.n_solves <= 600 and 0 < r.gap < 1e-3


def test_a_stance_at_the_edge_of_holding_anything():
    """Right at the friction below which nothing holds, the answer is empty only if the best
    friction reserve of any balancing force set is (numerically) zero."""
    from poise._conic import ForceModel, max_reserve

    c = poise.scene("motivational", mu=0.05478515625)
    r = poise.project(c)
    assert r.status in ("empty", "bounded", "degenerate")
    if r.status == "empty":
        m = ForceModel(c)
        _, _, reserve = max_reserve(m, m.balance, m.target)
        assert reserve <= 1e-7


def test_pyramid_lps_print_nothing(paper, capfd):
    poise.project(paper, cone="pyramid-inner", sides=8)
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_region_routes_numeric_options(paper):
    r = poise.region(paper, cone="pyramid-inner", sides=8)
    assert r.method == "pyramid-inner"
    with pytest.raises(InputError, match="belong to method='numeric'"):
        poise.region(paper, method="analytic", sides=8)


# -- reliability (issue 10) -----------------------------------------------------------------------


def test_default_solve_cap_grows_as_a_curved_boundary_needs():
    from poise.projection import default_max_solves

    assert default_max_solves(1e-4) == 5000
    # a circle's polygons with n sides leave a relative gap of about (pi / n)^2
    for tol in (1e-7, 1e-8, 1e-9):
        assert default_max_solves(tol) >= 2 * np.pi / np.sqrt(tol)


def test_a_tol_below_the_precision_floor_is_warned_before_the_work():
    sliver = poise.Contacts([[0, 0, 0], [1, 0, 0], [0.5, 1e-5, 0]], [[0, 0, 1]] * 3, 0.5)
    seen = []
    with pytest.warns(poise.PoiseWarning, match="double-precision floor") as rec:
        r = poise.project(sliver, tol=1e-13, on_progress=lambda n, g: seen.append(n))
    first = str(rec[0].message)
    assert "double-precision floor" in first and "stance: k=3" in first and "tol 1e-13" in first
    floor = float(first.split("refining to tol=")[1].split()[0])
    assert 1e-13 < floor < 1e-6
    # warned early (after a few dozen of the solves), refined to the floor, certified as ever
    assert not r.converged and r.gap <= 1.05 * floor
    assert abs(r.area - 0.5e-5) <= 1e-9 * 0.5e-5
    _check_certificates(sliver, r)


def test_warnings_name_the_stance():
    c = poise.scene("hexapod-rough")
    with pytest.warns(poise.PoiseWarning, match="did not reach") as rec:
        r = poise.project(c, tol=1e-9, max_solves=200)
    msg = [str(w.message) for w in rec if "did not reach" in str(w.message)][0]
    assert f"k={c.k}" in msg and "from the origin" in msg and "max_solves=200" in msg
    assert f"{r.n_solves} solves" in msg and f"gap {r.gap:.3g}" in msg


def test_sorted_hull_matches_qhull():
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(4)
    for _ in range(20):
        pts = rng.normal(size=(200, 2)) * rng.uniform(1e-6, 1e3) + rng.normal(size=2) * 10.0
        mine = _polygon.convex_hull_sorted(pts)
        ref = pts[ConvexHull(pts).vertices]
        assert abs(_polygon.area(mine) - _polygon.area(ref)) <= 1e-12 * _polygon.area(ref)
        assert _polygon.area(mine) > 0  # counter-clockwise
        assert {tuple(p) for p in mine} == {tuple(p) for p in ref}


def test_a_stance_collinear_up_to_rounding_is_warned_before_the_work():
    # three contacts drawn on a line (benchmarks/fuzz.py, seed 0), 6.5e5 m from the origin: their
    # coordinates round to 1e-10 m, so they are off the line by rounding only, and the region is a
    # sliver that wide, which no certificate resolves to tol 1e-4
    pts = [[-647429.1776824575, -14812.629188683217, 6.5024700403524625],
           [-647429.1757206337, -14812.627341241616, 6.502131891979491],
           [-647429.1736861441, -14812.625425370818, 6.501781218598568]]
    nrm = [[0.08241952895087203, -0.2613889144315209, 0.9617083012326698],
           [-0.5707410305970773, 0.7395367099144013, 0.3568474893872294],
           [-0.00571013269952765, -0.03938820320269765, 0.9992076680215264]]
    c = poise.Contacts(pts, nrm, [0.03448256513835798, 0.025093736402512997, 0.4019113118269838])
    assert not c.is_collinear
    seen = []
    with pytest.warns(poise.PoiseWarning) as rec:
        poise.project(c, tol=1e-4, max_solves=300, on_progress=lambda n, g: seen.append(n))
    first = str(rec[0].message)
    assert "up to the rounding of their coordinates" in first and "stance: k=3" in first
    # the same stance near the origin is no sliver: no warning (they are errors in the tests)
    near = poise.Contacts(np.asarray(pts) - np.asarray(pts[0]) + [0.01, 0.02, 0.0], nrm, c.mu)
    poise.project(near, tol=1e-4)


def _beyond_edge_lines(P, Q=None):
    """The largest distance of a point of ``Q`` (default: the vertices of ``P``) beyond the line of
    one of the edges of ``P`` (<= 0 for the vertices of a convex polygon, and for points inside it)."""
    Q = P if Q is None else Q
    e = np.roll(P, -1, axis=0) - P
    n = np.column_stack([e[:, 1], -e[:, 0]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    return float((Q @ n.T - np.einsum("ij,ij->i", n, P)).max())


@pytest.mark.parametrize("k", [4, 12])
def test_outer_polygon_is_convex(k):
    """Vertices pushed outward (against rounding) must not leave a neighbour reflex: code that
    tests a point against each outer edge's line relies on the polygon being convex."""
    from poise.testing import random_wide_stance

    for seed in range(12):
        c = random_wide_stance(np.random.default_rng(seed), k)
        r = poise.region(c, method="numeric", tol=1e-6)
        if r.status != "bounded":
            continue
        assert _beyond_edge_lines(r.outer) <= 1e-12 * c.scale, seed
        # and it still contains the certified inner polygon (whose vertices may lie on its edges)
        assert _beyond_edge_lines(r.outer, r.inner) <= 1e-12 * c.scale, seed
