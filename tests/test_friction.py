"""Required friction (issue 12, item 3) against bisection on exact point tests and closed forms."""

import numpy as np
import pytest
from conftest import flat

import poise
from poise.equilibrium import _general_tests
from poise.errors import InputError, SolverError
from poise.testing import random_stance, random_tame_tripod


def _clarabel_feasible(c, p, s):
    """Clarabel's exact point test (the general route) with friction s * mu; None if it fails."""
    cs = c.with_mu(c.mu * s)
    feas = np.zeros(1, dtype=bool)
    res = {key: np.full(1, np.nan) for key in ("force", "torque", "cone")}
    try:
        _general_tests(cs, np.asarray(p, dtype=float)[None], feas, np.full((1, c.k, 3), np.nan), res,
                       np.full(1, "", dtype=object), [0])
    except SolverError:
        return None
    return bool(feas[0])


def _bisect(c, p, lo=1e-4, hi=64.0, rounds=40):
    """Independent bisection (geometric) on Clarabel's point tests: a bracket ``(lo, hi)`` of s*,
    as narrow as Clarabel can decide; None if s* is not in the starting bracket."""
    if _clarabel_feasible(c, p, lo) is not False or not _clarabel_feasible(c, p, hi):
        return None
    for _ in range(rounds):
        mid = np.sqrt(lo * hi)
        ok = _clarabel_feasible(c, p, mid)
        if ok is None:
            break
        if ok:
            hi = mid
        else:
            lo = mid
    return lo, hi


def test_flat_ground_needs_no_friction_inside_and_cannot_hold_outside():
    c = flat([[0, 0], [1, 0], [0, 1]], mu=0.3)
    s = poise.required_friction(c, [[0.2, 0.2], [0.3, 0.6], [0.8, 0.8], [-0.1, 0.3]])
    assert s.tolist() == [0.0, 0.0, np.inf, np.inf]


@pytest.mark.parametrize("seed", [0, 1])
def test_against_bisection_on_exact_point_tests(seed, paper):
    rng = np.random.default_rng(seed)
    stances = [paper, random_tame_tripod(rng, mu_range=(0.08, 0.9), max_tilt=np.deg2rad(45)),
               random_stance(rng, 5, max_tilt=np.deg2rad(35))]
    checked = 0
    for c in stances:
        lo, hi = c.support_polygon.min(axis=0), c.support_polygon.max(axis=0)
        pts = rng.uniform(lo, hi, size=(6, 2))
        s = poise.required_friction(c, pts)
        for p, sj in zip(pts, s):
            ref = _bisect(c, p)
            if ref is None:
                continue
            # Clarabel accepts cone residuals up to 1e-9; where the feasible forces pinch to one
            # set as s -> s*, that moves its decisions by up to ~1e-6 relative (seen: 2e-6), so
            # its bracket, widened by 1e-5, must hold the answer
            a, b = ref
            assert a * (1 - 1e-5) <= sj <= b * (1 + 1e-5)
            checked += 1
    assert checked >= 8


def test_the_answer_separates_feasible_from_infeasible(paper):
    rng = np.random.default_rng(3)
    pts = rng.uniform(-0.05, 0.05, size=(20, 2))
    lo, hi = poise.required_friction(paper, pts, bounds=True)
    for p, a, b in zip(pts, lo, hi):
        if not np.isfinite(b) or b == 0:
            continue
        assert a <= b and b - a <= 1e-10 * b
        assert poise.equilibrium(paper.with_mu(paper.mu * b * (1 + 1e-6)), p).feasible
        assert not poise.equilibrium(paper.with_mu(paper.mu * a * (1 - 1e-6)), p).feasible


def test_at_most_one_exactly_where_the_point_test_says_feasible(paper):
    r = poise.region(paper, tol=1e-6)
    rng = np.random.default_rng(4)
    lo, hi = r.outer.min(axis=0), r.outer.max(axis=0)
    pts = rng.uniform(lo - 0.02, hi + 0.02, size=(80, 2))
    s = poise.required_friction(paper, pts)
    clear = r.contains(pts) | ~r.contains(pts, polygon="outer")
    inside = r.contains(pts)
    assert ((s <= 1)[clear] == inside[clear]).all()


def test_scales_inversely_with_friction_and_is_rigid_invariant(paper):
    pts = np.array([[0.0, 0.0], [0.02, -0.01], [-0.03, 0.02]])
    s = poise.required_friction(paper, pts)
    s2 = poise.required_friction(paper.with_mu(paper.mu * 2.0), pts)
    assert np.allclose(s2, s / 2.0, rtol=1e-8)
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    moved = paper.transformed(rotation=rot, translation=(1.0, 2.0, 0.5))
    s3 = poise.required_friction(moved, pts @ rot[:2, :2].T + [1.0, 2.0])
    assert np.allclose(s3, s, rtol=1e-8)


def test_single_point_gives_a_float(paper):
    s = poise.required_friction(paper, [0.0, 0.0])
    assert isinstance(s, float) and 0 < s < 10
    lo, hi = poise.required_friction(paper, [0.0, 0.0], bounds=True)
    assert lo <= hi == s


@pytest.mark.parametrize(
    "com, kw, fragment",
    [([0.0], {}, "shape (2,) or (n, 2)"), ([np.nan, 0], {}, "finite"), ([0, 0], {"rtol": 0}, "rtol"),
     ([0, 0], {"rtol": "x"}, "rtol")],
)
def test_bad_input(paper, com, kw, fragment):
    with pytest.raises(InputError) as info:
        poise.required_friction(paper, com, **kw)
    assert fragment in str(info.value)


@pytest.mark.parametrize("k", [3, 4, 6, 8, 12])
def test_wide_stances_against_bisection_on_clarabel(k):
    # the wide distribution of issue 11 (steep normals, mu 0.08-0.9, far from the origin), CoMs near
    # the boundary of the region, where the dedicated route leaves the last tests to the
    # friction-reserve program and its Dinkelbach descent (poise.friction._ReserveTests)
    from poise.testing import random_wide_stance

    checked = 0
    for i in range(6):
        c = random_wide_stance(np.random.default_rng([77, k, i]), k)
        r = poise.region(c, method="numeric", tol=1e-2)
        if r.status != "bounded":
            continue
        pts = 0.3 * r.inner.mean(axis=0) + 0.7 * r.inner[:2]
        lo, hi = poise.required_friction(c, pts, bounds=True)
        for p, a, b in zip(pts, lo, hi):
            assert a <= b and b - a <= 1e-10 * b
            ref = _bisect(c, p, lo=1e-3, hi=16.0)
            if ref is None:
                continue
            assert ref[0] * (1 - 1e-5) <= b and a <= ref[1] * (1 + 1e-5)
            checked += 1
    assert checked >= 4


def test_the_descent_brackets_by_an_exact_witness_and_one_infeasible_test():
    from poise import friction
    from poise.equilibrium import _plain, _rhs
    from poise.testing import random_wide_stance

    for i in range(4):
        c = random_wide_stance(np.random.default_rng([78, 6, i]), 6)
        r = poise.region(c, method="numeric", tol=1e-2)
        if r.status != "bounded":
            continue
        p = 0.3 * r.inner.mean(axis=0) + 0.7 * r.inner[0]
        data = _plain(c)
        b = _rhs(((p - data.center[:2]) / data.length)[None])[0]
        tests = friction._ReserveTests(data.a[0], b, c.mu)
        ok, start = tests.test(1.0)
        assert ok and start <= 1.0  # (the point is inside the region: feasible at the scene's friction)
        upper, lower = tests.descend(start, 1e-10)
        assert 0 <= lower <= upper <= start
        # independent: Clarabel's point test on copies of the stance at the two frictions (a lower
        # end of 0: no step proved infeasibility, seen with the oldest Clarabel we support)
        assert _clarabel_feasible(c, p, upper * (1 + 1e-7))
        if lower > 0:
            assert upper - lower <= 1e-10 * upper
            assert _clarabel_feasible(c, p, lower * (1 - 1e-7)) is False
        lo, hi = poise.required_friction(c, p, bounds=True)
        assert lo <= hi <= upper * (1 + 1e-9) and hi - lo <= 1e-10 * hi
