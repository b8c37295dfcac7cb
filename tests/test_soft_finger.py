"""Soft-finger contacts (Contacts.torsional): a direct SOCP with 4-d cones (tests/_direct.py), the
point-contact limit e = 0, monotonicity in e, and the refusals."""

import numpy as np
import pytest
from _direct import reserve_of, shrink

import poise
from poise.loads import STANDARD_GRAVITY
from poise.testing import assert_regions_close


def _soft(c, e, **kw):
    return poise.Contacts(c.points, c.normals, c.mu, torsional=e, **kw)


@pytest.fixture(scope="module")
def paper():
    return poise.scene("paper-experiment")  # mu = 0.26: friction binds, torsion can help


def test_zero_torsion_is_the_point_contact_model(paper):
    z = _soft(paper, 0.0)
    assert z.point_contact_model and not z.has_torsion
    assert poise.region(z).method == "analytic"
    assert_regions_close(poise.region(z, method="numeric"), poise.region(paper, method="numeric"), 1e-9)


def test_region_against_direct_socp(paper):
    e = 0.2 * paper.scale
    c = _soft(paper, e)
    soft = poise.region(c, tol=1e-6)
    plain = poise.region(paper, method="numeric", tol=1e-6)
    assert soft.method == "numeric" and soft.status == "bounded"
    assert soft.area > 1.01 * plain.area_outer  # the torques about the normals enlarge the region
    assert plain.contains(shrink(plain.inner, 0.999)).all()
    assert soft.contains(shrink(plain.inner, 0.999), polygon="outer").all()
    for p in shrink(soft.inner, 0.97):
        assert reserve_of(c, [p[0], p[1], 0.0]) > 1e-7
    for p in shrink(soft.outer, 1.03):
        assert reserve_of(c, [p[0], p[1], 0.0]) < -1e-7
    # an outer vertex of the point-contact region that the soft fingers hold (the direct oracle agrees)
    gained = [p for p in shrink(plain.outer, 1.02) if soft.contains(p[None])[0]]
    assert gained and all(reserve_of(c, [p[0], p[1], 0.0]) > 0 for p in gained)


def test_point_test_and_witness_torques(paper):
    e = np.array([0.01, 0.03, 0.02])
    c = _soft(paper, e)
    reg = poise.region(c, tol=1e-5)
    lo, hi = reg.outer.min(axis=0), reg.outer.max(axis=0)
    pts = np.random.default_rng(2).uniform(lo - 0.2 * (hi - lo), hi + 0.2 * (hi - lo), size=(40, 2))
    w = 25.0
    res = poise.equilibrium(c, pts, weight=w)
    assert res.torques.shape == (40, 3)
    agree = 0
    for p, ok, f, tq in zip(pts, res.feasible, res.forces, res.torques):
        r = reserve_of(c, [p[0], p[1], 0.0])
        if abs(r) > 1e-6:
            assert ok == (r > 0)
            agree += 1
        if ok:
            com = np.array([p[0], p[1], 0.0])
            # eq. 1 with the torsional torques: sum (x_i - c) x f_i + sum tau_i n_i = 0
            tau = np.cross(c.points - com, f).sum(axis=0) + tq @ c.normals
            assert np.allclose(tau, 0, atol=1e-8 * w) and np.allclose(f.sum(axis=0), [0, 0, w], atol=1e-8 * w)
            fn = np.einsum("ij,ij->i", f, c.normals)
            ft = np.linalg.norm(f - fn[:, None] * c.normals, axis=1)
            assert (np.hypot(ft, tq / e) <= c.mu * fn + 1e-8 * w).all()
    assert agree > 30 and res.feasible.any() and not res.feasible.all()
    one = poise.equilibrium(c, reg.inner.mean(axis=0))
    assert one.feasible and one.torques.shape == (3,)
    assert poise.equilibrium(paper, reg.inner.mean(axis=0)).torques is None


def test_region_grows_with_the_torsional_length(paper):
    areas = [poise.region(_soft(paper, e), method="numeric", tol=1e-6).area for e in (0.0, 0.005, 0.02, 0.05)]
    assert all(a < b for a, b in zip(areas, areas[1:]))


def test_with_limits_and_acceleration_against_direct_socp():
    q = poise.scene("quadruped-rough")
    c = poise.Contacts(q.points, q.normals, q.mu, torsional=0.03, max_normal_force=[0.5, 0.45, 0.4, 0.6])
    acc, h = np.array([2.0, -1.0, 0.5]), 0.45
    load = np.array([0, 0, 1.0]) + acc / STANDARD_GRAVITY
    reg = poise.region(c, acceleration=acc, com_height=h, tol=1e-5)
    for p in shrink(reg.inner, 0.97):
        assert reserve_of(c, [p[0], p[1], h], load) > 1e-7
    for p in shrink(reg.outer, 1.03):
        assert reserve_of(c, [p[0], p[1], h], load) < -1e-7


def test_refusals_and_validation(paper):
    c = _soft(paper, 0.01)
    with pytest.raises(poise.InputError, match="does not apply"):
        poise.region(c, method="analytic")
    with pytest.raises(poise.InputError, match="exact cones"):
        poise.region(c, cone="pyramid-inner")
    for bad in (-0.01, float("inf"), [0.01, 0.02]):
        with pytest.raises(poise.InputError, match="torsional"):
            _soft(paper, bad)
    assert c.permuted([1, 2, 0]).torsional.tolist() == [0.01] * 3


def test_check_json_has_the_torques(capsys):
    import json

    from poise.cli import main

    code = main(["check", "paper-experiment", "--com", "0", "0", "--torsional", "0.01", "--json", "-"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and len(data["torques"]) == 3
    code = main(["check", "paper-experiment", "--com", "0", "0", "--json", "-"])
    assert "torques" not in json.loads(capsys.readouterr().out)
