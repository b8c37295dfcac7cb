"""The assembled analytic boundary (Theorem 1) against the certified numerical region (issue 3).

The judged properties: every analytic boundary point's forces satisfy eq. 1 to 1e-10 relative and
lie in their cones; on 300 seeded tame arrangements (random ones and near-degenerate ones: nearly
collinear contacts, mu just above or below a quasi-flat threshold, arrangements just inside the
tame limit) the analytic boundary lies between the numerical inner and outer polygons, the
Hausdorff distance is within the numerical gap's bound, and the piece types agree with the
numerical lift/slide/stick labels of the support points.
"""

import warnings

import numpy as np
import pytest

import poise
from poise._conic import label_forces
from poise.boundary import analytic_region, boundary_pieces
from poise.errors import InputError, NotTameError, SolverError
from poise.projection import LABEL_TOL_LIFT, LABEL_TOL_SLIDE
from poise.region import FORCE_TOL
from poise.testing import random_tame_tripod

#: Numerical regions of the sweep are computed to this relative area gap (fast, still certified).
NUM_TOL = 1e-5
#: Equilibrium residual allowed at analytic points, relative to the stance size (issue 3 asks for
#: 1e-10; the points' forces are polished to 1e-12).
EQ_TOL = 1e-11


# ------------------------------------------------------------------------------- helpers
def _seg_dist(pts, a, b):
    """Distances (n, m) from points (n, 2) to segments a[j]-b[j] (m, 2)."""
    ab = b - a
    ap = pts[:, None, :] - a[None, :, :]
    t = np.clip((ap * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-300), 0, 1)
    d = ap - t[..., None] * ab
    return np.sqrt((d * d).sum(-1))


def _clean(poly):
    """Drop vertices within 1e-9 (relative) of their predecessor: the direction of such a short
    edge is round-off, and inside tests built on it would be too."""
    if len(poly) < 3:
        return poly
    size = float(np.ptp(poly, axis=0).max())
    keep = np.linalg.norm(poly - np.roll(poly, 1, axis=0), axis=1) > 1e-9 * size
    return poly[keep] if keep.sum() >= 3 else poly


def _dist_to_polygon(poly, pts):
    """Distance from points to a convex ccw polygon (0 inside), vectorized."""
    pts = np.atleast_2d(pts)
    poly = _clean(poly)
    if len(poly) == 1:
        return np.linalg.norm(pts - poly[0], axis=1)
    a, b = poly, np.roll(poly, -1, axis=0)
    d = _seg_dist(pts, a, b).min(axis=1)
    if len(poly) >= 3:
        e = b - a
        cross = e[None, :, 0] * (pts[:, None, 1] - a[None, :, 1]) - e[None, :, 1] * (pts[:, None, 0] - a[None, :, 0])
        # inside: on the left of every edge, up to round-off (a polygon of 1e3 certified
        # vertices is convex only to round-off)
        slack = 1e-12 * np.linalg.norm(e, axis=1) * float(np.ptp(poly, axis=0).max())
        d[(cross >= -slack).all(axis=1)] = 0.0
    return d


def _signed_depth(poly, pts):
    """How deep points lie inside a convex ccw polygon (positive inside, negative outside) [m]."""
    poly = _clean(poly)
    a, b = poly, np.roll(poly, -1, axis=0)
    e = b - a
    n = np.column_stack([e[:, 1], -e[:, 0]]) / np.linalg.norm(e, axis=1, keepdims=True)
    return -((pts[:, None, :] - a[None]) * n[None]).sum(-1).max(axis=1)


def _check_forces(c, r):
    """Eq. 1 (force and torque balance, unit weight) and cone membership at every point."""
    scale = c.scale
    for p in r.pieces:
        f = p.forces  # (n, 3, 3)
        assert f.shape == (len(p.points), 3, 3)
        bal = f.sum(axis=1) - np.array([0, 0, 1.0])
        assert np.abs(bal).max() <= EQ_TOL
        tau = np.cross(c.points[None], f).sum(axis=1)
        want = np.column_stack([p.points[:, 1], -p.points[:, 0], np.zeros(len(p.points))])  # x x e
        assert np.abs(tau - want).max() <= EQ_TOL * scale
        fn = np.einsum("pij,ij->pi", f, c.normals)
        ft = np.linalg.norm(f - fn[..., None] * c.normals, axis=-1)
        assert (fn >= -1e-12).all()
        assert (ft <= c.mu * fn * (1 + 1e-10) + 1e-12).all()
        # the forces are on the cone boundary where the piece type says so
        slide = p.motion["slide"]
        if slide:
            inner = slice(1, -1) if len(p.points) > 2 else slice(None)
            assert np.allclose(ft[inner][:, slide], (c.mu * fn)[inner][:, slide], rtol=1e-8, atol=1e-12)
        for k in p.motion["lift"]:
            assert np.abs(f[:, k]).max() <= 1e-12


def _expected_labels(piece):
    if piece.type == "two-contact":
        return {"lift": tuple(piece.motion["lift"])}
    if piece.type == "SSI":
        return {"slide": tuple(piece.motion["slide"]), "stick": tuple(piece.motion["roll"])}
    return {"slide": (0, 1, 2)}


def compare_to_numeric(c, ra, rn, *, tol):
    """Assertions of the judged comparison; returns (hausdorff, bound, labels checked, label mismatches)."""
    assert rn.status == ra.status, (rn.status, ra.status)
    if ra.status != "bounded":
        return 0.0, 0.0, 0, 0
    size = float(np.ptp(ra.inner, axis=0).max())
    slack = 1e-8 * c.scale  # the numerical certificates hold to their solver precision
    # the analytic boundary lies between the numerical inner and outer polygons
    assert _dist_to_polygon(rn.outer, ra.inner).max() <= slack
    assert _signed_depth(rn.inner, ra.inner).max() <= slack
    # and the numerical polygons respect the analytic certificate
    assert _dist_to_polygon(ra.outer, rn.inner).max() <= slack
    # Hausdorff distance within the numerical gap's bound (plus the analytic sampling tolerance)
    haus = max(_dist_to_polygon(rn.inner, ra.inner).max(), _dist_to_polygon(ra.inner, rn.inner).max())
    bound = rn.hausdorff + tol * size + slack
    assert haus <= bound, (haus, bound)
    # piece types against the numerical labels, away from the junctions (labels switch there)
    ends = np.array([p.points[e] for p in ra.pieces for e in (0, -1)])
    checked = bad = 0
    for v in rn.vertices:
        if len(v.lift) >= 2:  # a support-polygon vertex: a junction
            continue
        if np.linalg.norm(ends - v.xy, axis=1).min() <= 1e-3 * size:
            continue
        dist = [_dist_to_polygon_open(p.points, v.xy) for p in ra.pieces]
        best = int(np.argmin(dist))
        if dist[best] > 1e-6 * size:
            continue
        piece = ra.pieces[best]
        want = _expected_labels(piece)
        got = {"lift": tuple(v.lift), "slide": tuple(v.slide), "stick": tuple(v.stick)}
        checked += 1
        if any(got[key] != val for key, val in want.items()):
            # a force within the numerical labelling thresholds of zero (or of its cone's
            # boundary) is labelled by the threshold: accept the label the analytic forces at the
            # nearest sample get under the same thresholds
            near = int(np.argmin(np.linalg.norm(piece.points - v.xy, axis=1)))
            lab = label_forces(c, piece.forces[near], tol_lift=LABEL_TOL_LIFT, tol_slide=LABEL_TOL_SLIDE)
            if (tuple(v.lift), tuple(v.slide), tuple(v.stick)) != lab:
                bad += 1
    return haus, bound, checked, bad


def _dist_to_polygon_open(polyline, pt):
    if len(polyline) == 1:
        return float(np.linalg.norm(polyline[0] - pt))
    return float(_seg_dist(np.atleast_2d(pt), polyline[:-1], polyline[1:]).min())


# ------------------------------------------------------------------------------- arrangements
def _nearly_collinear(rng):
    """Three contacts whose horizontal projections almost lie on a line (triangle height 1-4 %)."""
    for _ in range(1000):
        a, b = rng.uniform(-0.5, 0.5, 2), rng.uniform(-0.5, 0.5, 2)
        if np.linalg.norm(b - a) < 0.5:
            continue
        t = rng.uniform(0.2, 0.8)
        nrm = np.array([-(b - a)[1], (b - a)[0]]) / np.linalg.norm(b - a)
        eps = rng.uniform(0.01, 0.04)
        xy = np.array([a, b, a + t * (b - a) + eps * nrm])
        z = rng.uniform(-0.2, 0.2, 3) * eps
        tilt = rng.uniform(0, np.deg2rad(20), 3)
        az = rng.uniform(0, 2 * np.pi, 3)
        n = np.column_stack([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)])
        c = poise.Contacts(np.column_stack([xy, z]), n, rng.uniform(0.1, 0.9, 3))
        if c.is_tame:
            return c
    raise RuntimeError("no tame nearly collinear arrangement")


def _quasi_flat_threshold(rng):
    """A random tame tripod with one contact's mu set just above or just below ``tan(tilt)``."""
    while True:
        c = random_tame_tripod(rng)
        i = int(rng.integers(3))
        tilt = np.arccos(np.clip(c.normals[i, 2], -1, 1))
        if tilt < 0.05:
            continue
        mu = c.mu.copy()
        mu[i] = np.tan(tilt) * (1 + rng.choice([-1, 1]) * 10.0 ** rng.uniform(-7, -3))
        c2 = c.with_mu(mu)
        if c2.is_tame:
            return c2


def _tame_limit(rng):
    """A random tame tripod with one contact's tameness margin between 1e-3 and 2e-2 rad."""
    while True:
        c = random_tame_tripod(rng)
        i = int(rng.integers(3))
        nu = c.base_plane[0]
        ang = np.arccos(np.clip(c.normals[i] @ nu, -1, 1))
        mu = c.mu.copy()
        mu[i] = np.tan(np.pi / 2 - ang - rng.uniform(1e-3, 2e-2))
        if mu[i] > 0.02:
            c2 = c.with_mu(mu)
            if c2.is_tame:
                return c2


def _sweep():
    rng = np.random.default_rng(31337)
    out = [("random", random_tame_tripod(rng)) for _ in range(240)]
    out += [("collinear", _nearly_collinear(rng)) for _ in range(20)]
    out += [("quasi-flat", _quasi_flat_threshold(rng)) for _ in range(20)]
    out += [("tame-limit", _tame_limit(rng)) for _ in range(20)]
    return out


SWEEP = _sweep()


def _numeric(c):
    """The numeric region at NUM_TOL. What is asserted is what it certifies (inner within exact
    within outer, below), not that the solver lands on the tolerance to the last bit: a region
    that stops short must say so with the documented warning, naming its gap and the stance."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", poise.PoiseWarning)
        rn = poise.region(c, method="numeric", tol=NUM_TOL)
    said = [str(w.message) for w in caught if issubclass(w.category, poise.PoiseWarning)]
    if rn.status != "bounded":
        pass
    elif rn.converged:
        assert rn.gap <= 1.05 * NUM_TOL, rn.gap  # polygons in world units: rounding only
    else:
        assert any("did not reach" in m and "stance: k=3" in m for m in said), said
        assert np.isfinite(rn.gap) and rn.gap > 0
    return rn


@pytest.mark.parametrize("block", range(6))
def test_against_certified_numeric_region(block):
    """300 arrangements, in six blocks of 50 (each block mixes the kinds)."""
    total_checked = total_bad = skipped = 0
    cases = SWEEP[block::6]
    for _kind, c in cases:
        ra = analytic_region(c, tol=1e-7)
        _check_forces(c, ra)
        try:
            rn = _numeric(c)
        except SolverError:
            # the conic solver cannot certify some hair-thin (mu a hair below a quasi-flat
            # threshold) regions; the analytic side is still checked above
            skipped += 1
            continue
        _, _, checked, bad = compare_to_numeric(c, ra, rn, tol=1e-7)
        total_checked += checked
        total_bad += bad
    assert skipped <= 1
    assert total_checked > 5 * len(cases)
    # the numerical labels come from solver forces accurate to about sqrt(solver tol): a few
    # points right next to a junction may carry the neighbour's label
    assert total_bad <= 0.01 * total_checked, (total_bad, total_checked)


@pytest.mark.parametrize("tol", [1e-5, 1e-6])  # 1e-7 too (8,100 solves): benchmarks, not tests
def test_hair_thin_quasi_flat_tripod_reaches_tol(tol):
    """The stance of issue 10: mu a hair below a quasi-flat threshold, a region of 3.3e-9 m^2
    (2e-8 of its stance size squared) that stopped at gap 1.07e-5 for tol 1e-5 on one machine."""
    _, c = SWEEP[4::6][43]
    assert np.allclose(c.mu, [0.217, 0.193, 0.346], atol=1e-3)
    rn = poise.region(c, method="numeric", tol=tol)  # a PoiseWarning would fail the test
    assert rn.status == "bounded" and rn.converged and rn.gap <= 1.05 * tol
    assert rn.area < 1e-8
    ra = analytic_region(c, tol=1e-7)
    compare_to_numeric(c, ra, rn, tol=1e-7)


def test_sweep_has_every_kind_of_boundary():
    kinds = set()
    for _, c in SWEEP[::5]:
        kinds |= {p.type for p in analytic_region(c).pieces}
    assert kinds == {"two-contact", "SSI", "SSS"}


# ------------------------------------------------------------------------------- structure
def test_paper_experiment_shows_all_three_types(paper):
    r = analytic_region(paper)
    assert r.method == "analytic" and r.status == "bounded"
    assert {p.type for p in r.pieces} == {"two-contact", "SSI", "SSS"}
    _check_forces(paper, r)
    for p in r.pieces:
        if p.type == "two-contact":
            (k,) = p.motion["lift"]
            assert sorted(p.motion["roll"]) == sorted(set(range(3)) - {k}) and not p.motion["slide"]
            assert p.sliding_directions == {}
        elif p.type == "SSI":
            (k,) = p.motion["roll"]
            assert sorted(p.motion["slide"]) == sorted(set(range(3)) - {k})
        else:
            assert p.motion == {"lift": [], "roll": [], "slide": [0, 1, 2]}
        for c_idx, d in p.sliding_directions.items():
            # the middle of the piece: the middle sample, or the mean of a segment's two ends
            mid = p.forces[:, c_idx].mean(axis=0) if len(p.forces) == 2 else p.forces[len(p.forces) // 2, c_idx]
            n = paper.normals[c_idx]
            ft = mid - (mid @ n) * n
            assert abs(np.linalg.norm(d) - 1) < 1e-12 and abs(d @ n) < 1e-12
            assert np.allclose(d, -ft / np.linalg.norm(ft))  # against the friction force


def test_boundary_is_closed_counter_clockwise_and_convex(paper, tame_tripods):
    for c in [paper, *tame_tripods]:
        r = analytic_region(c)
        if r.status != "bounded":
            continue
        for a, b in zip(r.pieces, r.pieces[1:] + r.pieces[:1]):
            assert np.allclose(a.points[-1], b.points[0], atol=1e-12 * c.scale)
        P = r.inner
        e = np.roll(P, -1, axis=0) - P
        turn = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
        assert (turn >= -1e-15 * c.scale**2).all()  # convex, counter-clockwise
        assert r.area > 0 and r.area <= r.area_outer


def test_sampling_tolerance_is_certified(paper):
    for tol in (1e-4, 1e-7):
        r = analytic_region(paper, tol=tol)
        size = float(np.ptp(r.inner, axis=0).max())
        haus = _dist_to_polygon(r.inner, r.outer).max()
        assert haus <= tol * size
        assert haus >= 0.05 * tol * size  # not grossly oversampled either
    coarse, fine = analytic_region(paper, tol=1e-4), analytic_region(paper, tol=1e-7)
    assert len(coarse.inner) < len(fine.inner)


def test_sampling_tolerance_is_certified_on_the_sweep():
    """inner/outer within tol of the size, at coarse and fine tolerances, every kind of arrangement."""
    # an SSS arc shorter than 1e-3 of the size between two two-contact segments whose normals turn
    # by far more than the arc does (its chord's triangle must use the arc's own end normals)
    short = poise.Contacts(
        [
            [0.23770309834411396, -0.3780794975712892, -0.2495903693557418],
            [-0.09237436555182654, 0.2861252725138085, -0.042242734126792636],
            [-0.2489905080701842, -0.07429559372107175, -0.1439278312973387],
        ],
        [
            [0.4002014107533314, -0.210646264198357, 0.8918895571820085],
            [-0.510090239703766, -0.03344209122115712, 0.8594705195023914],
            [-0.42894959183809594, 0.017066550192294173, 0.9031671941154997],
        ],
        [0.5047917100276677, 0.9413205124184045, 0.5644106160356901],
    )
    for c in [short] + [c for _, c in SWEEP[::12]]:
        for tol in (1e-3, 1e-5, 1e-9):
            r = analytic_region(c, tol=tol)
            if r.status != "bounded":
                continue
            size = float(np.ptp(r.inner, axis=0).max())
            step = max(1, len(r.outer) // 300)
            assert _dist_to_polygon(r.inner, r.outer[::step]).max() <= tol * size * (1 + 1e-6)


def test_invariant_to_tangent_frames_relabelling_and_rigid_motions(tame_tripods):
    rng = np.random.default_rng(5)
    for c in tame_tripods[:6]:
        r = analytic_region(c)
        if r.status != "bounded":
            continue
        size = np.ptp(r.inner, axis=0).max()
        slack = 2e-7 * size
        variants = [c.with_tangent_rotation(rng.uniform(0, 2 * np.pi, 3)), c.permuted([2, 0, 1])]
        ang = rng.uniform(0, 2 * np.pi)
        R = np.array([[np.cos(ang), -np.sin(ang), 0], [np.sin(ang), np.cos(ang), 0], [0, 0, 1]])
        t = rng.normal(size=3)
        moved = c.transformed(R, t)
        for v in variants:
            rv = analytic_region(v)
            assert _dist_to_polygon(r.outer, rv.inner[::7]).max() <= slack
            assert _dist_to_polygon(rv.outer, r.inner[::7]).max() <= slack
            assert sorted(p.type for p in rv.pieces) == sorted(p.type for p in r.pieces)
        rm = analytic_region(moved)
        back = (rm.inner - t[:2]) @ R[:2, :2]
        assert _dist_to_polygon(r.outer, back[::7]).max() <= slack


def test_region_json_has_typed_pieces(paper):
    r = poise.region(paper, method="analytic")
    d = r.to_dict()
    assert d["method"] == "analytic"
    assert [p["type"] for p in d["pieces"]] == [p.type for p in r.pieces]
    for p in d["pieces"]:
        assert set(p) >= {"type", "contacts", "motion", "sliding_directions", "points"}
        assert set(p["motion"]) == {"lift", "roll", "slide"}


def test_boundary_pieces_matches_region(paper):
    pieces = boundary_pieces(paper)
    r = analytic_region(paper)
    assert [p.type for p in pieces] == [p.type for p in r.pieces]


# ------------------------------------------------------------------------------- special cases
def test_empty_region():
    # every contact tilted the same way with little friction: nothing balances
    n = [np.sin(0.5), 0, np.cos(0.5)]
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [n] * 3, mu=0.1)
    r = analytic_region(c)
    assert r.status == "empty" and r.inner.shape == (0, 2)
    assert poise.region(c, method="numeric").status == "empty"


def test_flat_ground_is_the_support_polygon():
    c = poise.Contacts([[0, 0, 0.3], [2, 0, 0.3], [0.5, 1.5, 0.3]], [[0, 0, 1]] * 3, mu=0.05)
    r = analytic_region(c)
    assert [p.type for p in r.pieces] == ["two-contact"] * 3
    assert np.isclose(r.area, abs(poise._polygon.area(c.support_polygon)), rtol=1e-12)


def test_not_tame_names_the_contact_and_margin():
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1], [0, 0, 1], [np.sin(1.2), 0, np.cos(1.2)]], mu=0.5)
    with pytest.raises(NotTameError) as info:
        analytic_region(c)
    err = info.value
    assert err.contact == 2 and err.margin == pytest.approx(c.tame_margins[2])
    assert "contact 2" in str(err) and 'method="numeric"' in str(err)
    assert np.degrees(-c.tame_margins[2]) == pytest.approx(float(str(err).split("by ")[1].split(" deg")[0]), rel=1e-3)


def test_other_inputs_are_refused():
    four = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], [[0, 0, 1]] * 4, mu=0.5)
    with pytest.raises(NotTameError, match="three contacts"):
        analytic_region(four)
    line = poise.Contacts([[0, 0, 0], [1, 0, 0], [2, 0, 0]], [[0, 0, 1]] * 3, mu=0.5)
    with pytest.raises(NotTameError, match="collinear"):
        analytic_region(line)
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.5)
    with pytest.raises(InputError):
        analytic_region(c, tol=0)
    with pytest.raises(InputError):
        analytic_region("paper-experiment")


def test_stacked_region_is_what_the_generic_constructors_build():
    """:func:`assemble._region_of` stacks the support points and pieces itself; the generic path
    (one :class:`SupportPoint` per piece end, :meth:`BoundaryPieces.from_pieces`) is the oracle."""
    import math

    from poise.boundary import assemble as A
    from poise.region import BoundaryPieces, SupportPoint, SupportPoints
    from poise.testing import random_wide_tripod

    rng = np.random.default_rng(21)
    cases = [poise.scene("paper-experiment")] + [random_wide_tripod(rng) for _ in range(12)]
    seen = set()
    for c in cases:
        res = A._build(c, 1e-6)
        if res is None or len(res) < 2:
            continue
        r = A._region_of(c, res, 1e-6)
        pts = []
        for p, th, _ in res:
            stick = tuple(q for q in range(3) if q not in p.motion["lift"] and q not in p.motion["slide"])
            for end in (0, -1):
                d = np.array([math.cos(th[end]), math.sin(th[end])])
                pts.append(SupportPoint(p.points[end], d, float(d @ p.points[end]), p.forces[end],
                                        tuple(p.motion["lift"]), tuple(p.motion["slide"]), stick))
        ref_v = SupportPoints.from_points(pts)
        np.testing.assert_array_equal(r.vertices.xy, ref_v.xy)
        np.testing.assert_allclose(r.vertices.direction, ref_v.direction, rtol=0, atol=1e-15)
        np.testing.assert_allclose(r.vertices.upper, ref_v.upper, rtol=0, atol=1e-14 * c.scale)
        np.testing.assert_array_equal(r.vertices.forces, ref_v.forces)
        np.testing.assert_array_equal(r.vertices.state, ref_v.state)
        inner = np.vstack([p.points[:-1] for p, *_ in res])
        np.testing.assert_array_equal(r.inner, inner)
        assert r.pieces.body is r.inner  # stored once
        ref_p = BoundaryPieces.from_pieces([p for p, *_ in res], share=inner, stance=c)
        assert r.pieces.types == ref_p.types
        # a long traced SSS arc is kept compact ("arc": rebuilt from its states, issue 14), the
        # generic path encodes its forces by cone angles ("sss"); everything else is the same
        arc = [code == "arc" for code in r.pieces.force_codes]
        assert [("sss" if a else code) for a, code in zip(arc, r.pieces.force_codes)] == list(ref_p.force_codes)
        assert all(len(res[j][1]) > 32 and res[j][2] is not None for j in range(len(res)) if arc[j])
        seen.update(ref_p.types)
        for name in ("contacts", "motion", "sliding", "starts", "body", "ends"):
            np.testing.assert_array_equal(getattr(r.pieces, name), getattr(ref_p, name), err_msg=name)
        for j in range(len(res)):
            if arc[j]:  # the traced forces themselves (a fresh region's are cached as computed)
                np.testing.assert_array_equal(r.pieces.forces_of(j), res[j][0].forces)
                np.testing.assert_allclose(r.pieces.forces_of(j), ref_p.forces_of(j), rtol=0, atol=FORCE_TOL)
            else:
                np.testing.assert_array_equal(r.pieces.forces_of(j), ref_p.forces_of(j))
            np.testing.assert_array_equal(r.pieces.points_of(j), ref_p.points_of(j))
            assert r.pieces.motion_of(j) == ref_p.motion_of(j)
        assert r.pieces.stance is ref_p.stance or ref_p.stance is c
    assert seen == {"two-contact", "SSI", "SSS"}  # every kind of piece was compared
