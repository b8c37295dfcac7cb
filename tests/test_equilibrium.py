"""The exact equilibrium test (eq. 1, 2) against independent computations."""

import numpy as np
import pytest
from conftest import flat

import poise
from poise.errors import InputError


def _check_witness(c, com, f, weight):
    assert np.allclose(f.sum(axis=0), [0, 0, weight], atol=1e-8 * weight)
    tau = np.cross(c.points, f).sum(axis=0)
    assert np.allclose(tau, weight * np.cross([com[0], com[1], 0.0], [0, 0, 1]), atol=1e-8 * weight)
    fn = np.einsum("ij,ij->i", f, c.normals)
    ft = np.linalg.norm(f - fn[:, None] * c.normals, axis=1)
    assert (ft <= c.mu * fn + 1e-9 * weight).all()


def test_flat_ground_is_the_support_polygon():
    c = flat([[0, 0], [1, 0], [0, 1]], mu=0.2)
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.3, 1.3, size=(60, 2))
    res = poise.equilibrium(c, pts, weight=9.81)
    inside = (pts[:, 0] >= 0) & (pts[:, 1] >= 0) & (pts.sum(axis=1) <= 1)
    margin = np.minimum.reduce([pts[:, 0], pts[:, 1], (1 - pts.sum(axis=1)) / np.sqrt(2)])
    clear = np.abs(margin) > 1e-6
    assert (res.feasible[clear] == inside[clear]).all()
    for j in np.flatnonzero(res.feasible):
        _check_witness(c, pts[j], res.forces[j], 9.81)
    assert np.isnan(res.forces[~res.feasible]).all()


def test_single_and_batch_agree_and_forces_scale_with_weight(paper):
    pts = np.array([[0.0, 0.0], [0.01, -0.02], [0.2, 0.2]])
    batch = poise.equilibrium(paper, pts, weight=2.0)
    for j, p in enumerate(pts):
        one = poise.equilibrium(paper, p, weight=1.0)
        assert one.feasible == batch.feasible[j]
        if one.feasible:
            assert np.allclose(2.0 * one.forces, batch.forces[j], atol=1e-8)
            _check_witness(paper, p, one.forces, 1.0)


def test_agrees_with_the_region(paper):
    r = poise.region(paper, method="numeric", tol=1e-6)
    rng = np.random.default_rng(4)
    lo, hi = r.outer.min(axis=0), r.outer.max(axis=0)
    pts = rng.uniform(lo - 0.01, hi + 0.01, size=(150, 2))
    res = poise.equilibrium(paper, pts)
    assert (res.feasible[r.contains(pts)]).all()
    assert not (res.feasible[~r.contains(pts, polygon="outer")]).any()


@pytest.mark.parametrize(
    "com, kw, fragment",
    [([0.0], {}, "shape (2,) or (n, 2)"), ([[0, 0, 0]], {}, "shape (2,) or (n, 2)"), ([np.nan, 0], {}, "finite"),
     ([0, 0], {"weight": 0}, "weight must be a positive"), ([0, 0], {"weight": "x"}, "weight must be a positive"),
     ("ab", {}, "com_xy must be numbers")],
)
def test_bad_input(paper, com, kw, fragment):
    with pytest.raises(InputError) as info:
        poise.equilibrium(paper, com, **kw)
    assert fragment in str(info.value)


# -- the dedicated route against Clarabel (the general route) ------------------------------------

from poise import _dual  # noqa: E402
from poise._conic import ForceModel  # noqa: E402
from poise.equilibrium import _general_tests, _plain, _rhs  # noqa: E402
from poise.testing import random_stance, random_tame_tripod  # noqa: E402


def _wide_stances(seed, count=6):
    """Tripods and k = 4..12 stances with wide friction, tilts and sizes (5 cm .. 3 m)."""
    rng = np.random.default_rng(seed)
    out = []
    for j in range(count):
        size = float(np.exp(rng.uniform(np.log(0.05), np.log(3.0))))
        if j % 2 == 0:
            c = random_tame_tripod(rng, mu_range=(0.08, 0.9), max_tilt=np.deg2rad(45), height_spread=0.5, size=size)
        else:
            c = random_stance(rng, int(rng.choice([4, 6, 8, 12])), mu_range=(0.08, 0.9), max_tilt=np.deg2rad(45),
                              height_spread=0.25, size=size)
        shift = rng.uniform(-3, 3, size=3)
        shift[2] = 0.0
        out.append(c.transformed(translation=shift))
    return out


def _clarabel(c, pts):
    n = len(pts)
    feas, forces = np.zeros(n, dtype=bool), np.full((n, c.k, 3), np.nan)
    res = {key: np.full(n, np.nan) for key in ("force", "torque", "cone")}
    _general_tests(c, pts, feas, forces, res, np.full(n, "", dtype=object), np.arange(n))
    return feas, forces


def _points_around(c, n, rng):
    lo, hi = c.points[:, :2].min(axis=0), c.points[:, :2].max(axis=0)
    pad = 0.3 * (hi - lo).max()
    return rng.uniform(lo - pad, hi + pad, size=(n, 2))


def test_plain_rows_are_the_force_models_rows():
    for c in _wide_stances(1, 4):
        a, center, length = _dual.plain_rows(c.points[None], c.normals[None], c.tangent_s[None], c.tangent_t[None])
        model = ForceModel(c, "exact")
        assert np.allclose(a[0], np.vstack([model.force_rows, model.torque_rows]), atol=1e-14)
        assert np.allclose(center[0], model.norm.center) and np.isclose(length[0], model.norm.length)


@pytest.mark.parametrize("seed", [3, 4])
def test_dedicated_route_agrees_with_clarabel(seed):
    rng = np.random.default_rng(seed)
    for c in _wide_stances(seed):
        pts = _points_around(c, 40, rng)
        res = poise.equilibrium(c, pts)
        ref, ref_forces = _clarabel(c, pts)
        dual = res.route == "dual"
        assert dual.mean() > 0.9  # the fast route answers nearly everything
        assert (res.feasible == ref).all()
        for j in np.flatnonzero(res.feasible & dual):
            _check_witness(c, pts[j], res.forces[j], 1.0)
            # eq. 1 to ~1e-12 (relative to the weight, and to weight x size for torques)
            assert res.residual["force"][j] <= 1e-11 and res.residual["torque"][j] <= 1e-11 * c.scale
            assert res.residual["cone"][j] <= 1e-12
            # the least-norm witness is unique: Clarabel's answer is the same forces
            assert np.allclose(res.forces[j], ref_forces[j], atol=1e-4)


def test_infeasible_answers_carry_farkas_certificates():
    """A Farkas vector y proves infeasibility: b . y > 0 and every (A^T y)_i in the polar cone
    {g_n + mu |g_t| <= 0}; checked here with the force model's own rows, in world units."""
    rng = np.random.default_rng(8)
    seen = 0
    for c in _wide_stances(8):
        data = _plain(c)
        pts = _points_around(c, 40, rng)
        b = _rhs((pts - data.center[:2]) / data.length)
        status, _, y = _dual.point_tests(data.a, np.zeros(len(pts), dtype=np.int64), b, np.broadcast_to(c.mu, (len(pts), c.k)))
        model = ForceModel(c, "exact")
        rows = np.vstack([model.force_rows, model.torque_rows])
        ref, _ = _clarabel(c, pts)
        for j in np.flatnonzero(status == _dual.INFEASIBLE):
            g = (rows.T @ y[j]).reshape(c.k, 3)
            scale = np.abs(y[j]).max()
            assert b[j] @ y[j] > 1e-9 * scale
            assert (g[:, 2] + c.mu * np.hypot(g[:, 0], g[:, 1]) < -1e-12 * scale).all()
            assert not ref[j]
            seen += 1
    assert seen > 50


def test_compiled_and_numpy_routes_agree():
    rng = np.random.default_rng(5)
    for c in _wide_stances(5, 4):
        data = _plain(c)
        pts = _points_around(c, 60, rng)
        b = _rhs((pts - data.center[:2]) / data.length)
        m = np.broadcast_to(c.mu, (len(pts), c.k))
        w = np.zeros(len(pts), dtype=np.int64)
        s1, v1, _ = _dual.point_tests(data.a, w, b, m, compiled=None)
        s2, v2, _ = _dual.point_tests(data.a, w, b, m, compiled=False)
        both = (s1 >= 0) & (s2 >= 0)
        assert both.mean() > 0.9 and (s1[both] == s2[both]).all()
        yes = both & (s1 == 1)
        assert np.allclose(v1[yes], v2[yes], atol=1e-8)


def test_collinear_contacts_take_the_general_route():
    c = poise.Contacts([[0, 0, 0], [0.5, 0, 0], [1, 0, 0]], [[0, 0, 1]] * 3, mu=0.5)
    res = poise.equilibrium(c, [[0.3, 0.0], [0.3, 0.1]])
    assert res.feasible.tolist() == [True, False]
    assert (res.route == "clarabel").all()


def test_many_stances_equal_one_by_one():
    rng = np.random.default_rng(11)
    stances = _wide_stances(11, 10) + [flat([[0, 0], [1, 0], [0, 1]])]
    stances = [stances[i] for i in rng.integers(0, len(stances), 60)]
    coms = np.array([_points_around(c, 1, rng)[0] for c in stances])
    many = poise.equilibrium_many(stances, coms, weight=3.0)
    assert many.forces.shape == (60, max(c.k for c in stances), 3)
    for j, (c, p) in enumerate(zip(stances, coms)):
        one = poise.equilibrium(c, p, weight=3.0)
        assert many.feasible[j] == one.feasible
        if one.feasible:
            # the same route gives the same forces; Clarabel's least-norm forces agree to its accuracy
            same = many.route[j] == one.route == "dual"
            assert np.allclose(many.forces[j, : c.k], one.forces, atol=1e-9 if same else 1e-4)
            _check_witness(c, p, many.forces[j, : c.k], 3.0)
        assert np.isnan(many.forces[j, c.k :]).all()


def test_many_bad_input():
    c = flat([[0, 0], [1, 0], [0, 1]])
    with pytest.raises(InputError, match=r"stances\[1\] must be a poise.Contacts"):
        poise.equilibrium_many([c, "x"], [[0, 0], [0, 0]])
    with pytest.raises(InputError, match="one row per stance"):
        poise.equilibrium_many([c, c], [[0, 0]])
    with pytest.raises(InputError, match=r"shape \(n, 2\)"):
        poise.equilibrium_many([c], [0, 0])


@pytest.mark.parametrize("index", [172, 544])
def test_points_just_inside_steep_low_friction_regions_are_feasible(index):
    """Stances of the fuzz benchmark (seed 0; k = 10 and 9, normals 70-76 deg from vertical, mu
    down to 0.01, near the origin) where CoMs 1e-9 to 3e-8 of the stance size inside the certified
    inner polygon were rejected (2-14 of about 265 each): the friction reserve there is below
    Clarabel's default tolerances, so the point test now re-decides with tight ones. Checked at
    1e-8 of the stance size inside: at 1e-9 the answer still depends on the Clarabel release
    (0.10 rejects one of these points, 0.11 none)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import fuzz

    rng = np.random.default_rng(0)
    for _ in range(index):
        fuzz.random_stance(rng)
    _, pts, nrm, mu = fuzz.random_stance(rng)
    c = poise.Contacts(pts, nrm, mu)
    r = poise.region(c, tol=1e-4, method="numeric")
    xy = np.array([v.xy for v in r.vertices])
    to_c = xy.mean(axis=0) - xy
    inward = xy + 1e-8 * c.scale * to_c / np.linalg.norm(to_c, axis=1, keepdims=True)
    lower, _ = r.margin_bounds(inward)
    assert (lower > 0).all()  # certified inside (the inner polygon's vertices have witness forces)
    assert np.all(poise.equilibrium(c, inward).feasible)
