"""Force limits (Contacts.max_normal_force): closed forms on flat ground, a direct SOCP
(tests/_direct.py), the limits of the model, and the refusal of the analytic method."""

import numpy as np
import pytest
from _direct import reserve_of, shrink

import poise
from poise.boundary import analytic_region
from poise.loads import STANDARD_GRAVITY
from poise.testing import assert_regions_close, random_stance

TRI = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]


@pytest.mark.parametrize("t", [0.5, 0.6, 0.8])
def test_flat_tripod_closed_form(t):
    """On flat ground the normal forces are the CoM's barycentric coordinates whatever the friction,
    so the region is the triangle minus three corners of size (1 - t): area A (1 - 3 (1 - t)^2)."""
    c = poise.Contacts(TRI, [[0, 0, 1]] * 3, mu=0.8, max_normal_force=t)
    r = poise.region(c)
    assert r.method == "numeric" and r.status == "bounded"
    assert r.area == pytest.approx(0.5 * (1 - 3 * (1 - t) ** 2), rel=1e-5)
    assert r.area_outer == pytest.approx(0.5 * (1 - 3 * (1 - t) ** 2), rel=1e-5)


def test_too_small_limits_hold_nothing():
    c = poise.Contacts(TRI, [[0, 0, 1]] * 3, mu=0.8, max_normal_force=0.3)  # 0.9 W in all < W
    assert poise.region(c).status == "empty"
    assert not poise.equilibrium(c, [1 / 3, 1 / 3]).feasible


def _limited_stances():
    rng = np.random.default_rng(5)
    out = []
    for k, fmax in ((4, [0.45, 0.5, 0.35, 0.6]), (5, 0.3), (6, [0.25, 0.3, np.inf, 0.2, 0.3, 0.25])):
        s = random_stance(rng, k)
        out.append(poise.Contacts(s.points, s.normals, s.mu, max_normal_force=fmax))
    return out


@pytest.mark.parametrize("c", _limited_stances(), ids=["k4", "k5", "k6-one-unlimited"])
def test_region_and_point_test_against_direct_socp(c):
    reg = poise.region(c, tol=1e-5)
    plain = poise.region(poise.Contacts(c.points, c.normals, c.mu), tol=1e-5)
    assert reg.status == "bounded" and reg.area < 0.98 * plain.area  # the limits bind
    for p in shrink(reg.inner, 0.97):
        assert reserve_of(c, [p[0], p[1], 0.0]) > 1e-7
    for p in shrink(reg.outer, 1.03):
        assert reserve_of(c, [p[0], p[1], 0.0]) < -1e-7
    lo, hi = reg.outer.min(axis=0), reg.outer.max(axis=0)
    pts = np.random.default_rng(1).uniform(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo), size=(40, 2))
    res = poise.equilibrium(c, pts, weight=3.0)
    agree = 0
    for p, ok, f in zip(pts, res.feasible, res.forces):
        r = reserve_of(c, [p[0], p[1], 0.0])
        if abs(r) > 1e-6:
            assert ok == (r > 0)
            agree += 1
        if ok:
            fn = np.einsum("ij,ij->i", f, c.normals)
            assert (fn <= 3.0 * c.max_normal_force + 1e-8).all()
    assert agree > 30 and res.feasible.any() and not res.feasible.all()


def test_huge_limits_equal_the_plain_model():
    for name in ("quadruped-rough", "paper-experiment"):
        c = poise.scene(name)
        big = poise.Contacts(c.points, c.normals, c.mu, max_normal_force=1e6)
        assert big.has_force_limits and not big.point_contact_model
        assert_regions_close(poise.region(big, tol=1e-6), poise.region(c, method="numeric", tol=1e-6), 1e-6 * c.scale)
    free = poise.Contacts(TRI, [[0, 0, 1]] * 3, 0.5, max_normal_force=np.inf)
    assert free.point_contact_model and poise.region(free).method == "analytic"


def test_region_does_not_depend_on_the_weight():
    c = _limited_stances()[0]
    reg = poise.region(c, tol=1e-5)
    pts = shrink(reg.inner, 0.9)
    a = poise.equilibrium(c, pts, weight=1.0)
    b = poise.equilibrium(c, pts, weight=640.0)
    assert a.feasible.all() and b.feasible.all()
    fn = np.einsum("nij,ij->ni", b.forces, c.normals)
    assert (fn <= 640.0 * c.max_normal_force + 1e-6).all()


def test_limits_scale_with_the_effective_load():
    """Accelerating upward at g doubles the load: limits in units of the weight then act like half."""
    c = _limited_stances()[0]
    up = poise.region(c, acceleration=[0, 0, STANDARD_GRAVITY], tol=1e-6)
    half = poise.region(poise.Contacts(c.points, c.normals, c.mu, max_normal_force=c.max_normal_force / 2), tol=1e-6)
    assert_regions_close(up, half, 1e-6)
    assert up.area < poise.region(c, tol=1e-6).area


def test_pyramids_bracket_the_exact_region():
    c = _limited_stances()[0]
    exact = poise.region(c, tol=1e-6)
    inner = poise.region(c, cone="pyramid-inner", sides=8)
    outer = poise.region(c, cone="pyramid-outer", sides=8)
    assert inner.area <= exact.area_outer and exact.area <= outer.area_outer
    assert inner.area < outer.area


def test_analytic_method_does_not_apply():
    c = poise.Contacts(TRI, [[0, 0, 1]] * 3, 0.5, max_normal_force=0.6)
    with pytest.raises(poise.InputError, match="does not apply"):
        poise.region(c, method="analytic")
    with pytest.raises(poise.InputError, match="does not apply"):
        analytic_region(c)
    assert poise.region(c).method == "numeric"


def test_validation_and_copies():
    for bad in (0.0, -1.0, [0.5, 0.5], float("nan"), "a"):
        with pytest.raises(poise.InputError, match="max_normal_force"):
            poise.Contacts(TRI, [[0, 0, 1]] * 3, 0.5, max_normal_force=bad)
    c = poise.Contacts(TRI, [[0, 0, 1]] * 3, 0.5, max_normal_force=[0.4, 0.5, 0.6])
    assert c.permuted([2, 0, 1]).max_normal_force.tolist() == [0.6, 0.4, 0.5]
    assert c.with_mu(0.7).max_normal_force.tolist() == [0.4, 0.5, 0.6]
    assert c.transformed(translation=(1, 2, 3)).max_normal_force.tolist() == [0.4, 0.5, 0.6]
    assert not c.max_normal_force.flags.writeable


def test_cli_options(capsys):
    import json

    from poise.cli import main

    code = main(["region", "flat-tripod", "--max-normal-force", "0.45", "--json", "-"])
    data = json.loads(capsys.readouterr().out)
    c = poise.scene("flat-tripod")
    ref = poise.region(poise.Contacts(c.points, c.normals, c.mu, max_normal_force=0.45))
    assert code == 0 and data["method"] == "numeric" and np.allclose(data["inner"], ref.inner)
    code = main(["region", "flat-tripod", "--max-normal-force", "0.45", "--torsional", "0.01"])
    out = capsys.readouterr().out
    assert code == 0 and "normal force limits" in out and "soft fingers" in out
    code = main(["check", "flat-tripod", "--com", "0.02", "0.02", "--max-normal-force", "0.45"])
    assert code == 0 and "NOT feasible" in capsys.readouterr().out  # near x1, whose force would exceed 0.45 W
    code = main(["region", "flat-tripod", "--max-normal-force", "-1"])
    assert code == 2 and "max_normal_force" in capsys.readouterr().err
