"""Accelerations and pushes (poise.loads): against explicitly rotated scenes, a direct world-frame
oracle (tests/_direct.py), and regions computed one disturbance at a time."""

import json

import numpy as np
import pytest
from _direct import reserve, reserve_of, shrink

import poise
from poise.cli import main
from poise.loads import STANDARD_GRAVITY, effective_loads, rotation_to_vertical
from poise.testing import random_tame_tripod

G0 = STANDARD_GRAVITY


def _frame_with_up(u, spin):
    """An orthonormal rotation Q with Q u = |u| e, built from a basis (not poise's Rodrigues
    formula), turned by ``spin`` about the vertical afterwards."""
    w = np.asarray(u, float) / np.linalg.norm(u)
    a = np.array([1.0, 0.0, 0.0]) if abs(w[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(a, w)
    x /= np.linalg.norm(x)
    y = np.cross(w, x)
    q = np.vstack([x, y, w])  # rows: Q maps w to e
    c, s = np.cos(spin), np.sin(spin)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]) @ q


def _grid(poly, n=15, pad=0.3):
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    span = hi - lo
    xs = np.linspace(lo[0] - pad * span[0], hi[0] + pad * span[0], n)
    ys = np.linspace(lo[1] - pad * span[1], hi[1] + pad * span[1], n)
    return np.array([[x, y] for x in xs for y in ys])


def test_rotation_to_vertical():
    rng = np.random.default_rng(3)
    for u in [*rng.normal(size=(20, 3)), [0, 0, 2.0], [0, 0, -1.0], [1e-9, 0, 1]]:
        r = rotation_to_vertical(u)
        assert np.allclose(r @ r.T, np.eye(3), atol=1e-14) and np.linalg.det(r) == pytest.approx(1.0)
        assert np.allclose(r @ (np.asarray(u) / np.linalg.norm(u)), [0, 0, 1], atol=1e-14)
    assert (rotation_to_vertical([0, 0, 3.0]) == np.eye(3)).all()  # vertical: exactly no turn


def test_effective_loads_and_errors():
    f = effective_loads([G0, 0, -0.5 * G0], [[0.1, 0, 0], [0, 0, 0.2]])
    assert np.allclose(f, [[0.9, 0, 0.5], [1.0, 0, 0.3]])
    c = poise.scene("flat-tripod")
    with pytest.raises(poise.InputError, match="com_height"):
        poise.region(c, acceleration=[1.0, 0, 0])
    with pytest.raises(poise.InputError, match="no vertical part"):
        poise.region(c, acceleration=[1.0, 0, -G0])
    with pytest.raises(poise.InputError, match="acceleration"):
        poise.region(c, acceleration=[1.0, 0])
    with pytest.raises(poise.InputError, match="disturbances"):
        poise.region(c, disturbances=[[0.1, 0]])
    with pytest.raises(poise.InputError, match="gravity"):
        poise.equilibrium(c, [0.1, 0.1], gravity=-1)
    with pytest.raises(poise.InputError, match="com_height"):
        poise.equilibrium(c, [0.1, 0.1], acceleration=[0, 1.0, 0], com_height=float("nan"))


@pytest.mark.parametrize("name, acc, h", [("quadruped-rough", (1.8, -0.9, 0.7), 0.45),
                                          ("flat-tripod", (-2.5, 1.0, -1.0), 0.8),
                                          ("paper-experiment", (0.6, 0.4, 0.0), 0.25)])
def test_acceleration_equals_explicitly_rotated_scene(name, acc, h):
    """World region at height h == preimage of the static region of the scene turned so that
    g - a is vertical (a rotation built independently, with an extra spin about the vertical)."""
    c = poise.scene(name)
    acc = np.asarray(acc, float)
    load = np.array([0, 0, 1.0]) + acc / G0
    world = poise.region(c, acceleration=acc, com_height=h, method="numeric", tol=1e-6)
    q = _frame_with_up(load, spin=0.7)
    turned = poise.region(c.transformed(q), method="numeric", tol=1e-6)
    assert world.status == turned.status == "bounded"
    # areas: the affine map p -> (Q (p, h))_xy has determinant F_z / |F|
    det = load[2] / np.linalg.norm(load)
    assert world.area * det == pytest.approx(turned.area, rel=1e-5)
    pts = _grid(world.outer)
    q_xy = (np.column_stack([pts, np.full(len(pts), h)]) @ q.T)[:, :2]
    assert (~world.contains(pts) | turned.contains(q_xy, polygon="outer")).all()
    assert (~turned.contains(q_xy) | world.contains(pts, polygon="outer")).all()
    assert world.contains(pts).any() and (~world.contains(pts, polygon="outer")).any()


def test_accelerated_region_against_direct_world_oracle():
    c = poise.scene("quadruped-rough")
    acc, h = np.array([2.0, 1.0, -1.5]), 0.5
    load = np.array([0, 0, 1.0]) + acc / G0
    reg = poise.region(c, acceleration=acc, com_height=h)
    for p in shrink(reg.inner, 0.97):
        assert reserve_of(c, [p[0], p[1], h], load) > 1e-6
    for p in shrink(reg.outer, 1.03):
        assert reserve_of(c, [p[0], p[1], h], load) < -1e-6
    # the support points' witness forces balance the world's load (eq. 1 with F), unit weight
    for v in reg.vertices:
        com = np.array([v.xy[0], v.xy[1], h])
        assert np.allclose(v.forces.sum(axis=0), load, atol=1e-9)
        assert np.allclose(np.cross(c.points - com, v.forces).sum(axis=0), 0, atol=1e-9)
        # the outer line is a supporting line: no feasible point beyond it
        assert v.direction @ v.xy <= v.upper + 1e-12


def test_analytic_boundary_in_the_turned_frame():
    """Theorem 1 applied in the frame where g - a is vertical, mapped back: pieces' points and forces
    satisfy the world's balance, and the region agrees with the numeric one."""
    rng = np.random.default_rng(11)
    for _ in range(3):
        c = random_tame_tripod(rng, min_margin=0.3)
        acc, h = rng.normal(size=3) * 1.5, 0.7
        load = np.array([0, 0, 1.0]) + acc / G0
        ana = poise.region(c, acceleration=acc, com_height=h)
        assert ana.method == "analytic" and ana.pieces
        if ana.status != "bounded":
            continue
        num = poise.region(c, acceleration=acc, com_height=h, method="numeric", tol=1e-6)
        assert ana.area == pytest.approx(num.area, rel=1e-5)
        for piece in ana.pieces:
            for p, f in zip(piece.points, piece.forces):
                com = np.array([p[0], p[1], h])
                assert np.allclose(f.sum(axis=0), load, atol=1e-9)
                assert np.allclose(np.cross(c.points - com, f).sum(axis=0), 0, atol=1e-9)
                fn = np.einsum("ij,ij->i", f, c.normals)
                ft = np.linalg.norm(f - fn[:, None] * c.normals, axis=1)
                assert (ft <= c.mu * fn + 1e-9).all()
            for i, d in piece.sliding_directions.items():
                assert abs(d @ c.normals[i]) < 1e-9  # a sliding direction lies in the contact's tangent plane
        for p in shrink(ana.inner, 0.97)[::5]:
            assert reserve_of(c, [p[0], p[1], h], load) > 1e-7


def test_tameness_is_relative_to_the_turned_frame():
    # a tripod on a steep plane (normal 80 deg from vertical): tame for gravity, not once the effective
    # gravity crosses the base plane (nu . (g - a) changes sign)
    tilt = np.deg2rad(80)
    nu = np.array([0.0, -np.sin(tilt), np.cos(tilt)])
    u = np.array([1.0, 0, 0])
    w = np.cross(nu, u)
    pts = np.array([0 * u, 0.5 * u, 0.2 * u + 0.4 * w])
    c = poise.Contacts(pts, [nu] * 3, mu=0.3)
    assert c.is_tame
    acc = np.array([0, 3 * G0, 0])  # F = (0, 3, 1): nu . F < 0
    reg = poise.region(c, acceleration=acc, com_height=1.0)
    assert reg.method == "numeric"
    with pytest.raises(poise.NotTameError):
        poise.region(c, acceleration=acc, com_height=1.0, method="analytic")
    assert poise.region(c, acceleration=[0, 0.1, 0], com_height=1.0).method == "analytic"


def test_vertical_acceleration_needs_no_height():
    c = poise.scene("motivational")
    base = poise.region(c)
    up = poise.region(c, acceleration=[0, 0, 3.0])  # F vertical: the same prism
    assert np.allclose(up.inner, base.inner, atol=1e-12)
    r = poise.equilibrium(c, base.inner.mean(axis=0), acceleration=[0, 0, 3.0], weight=10.0)
    assert r.feasible and np.allclose(r.forces.sum(axis=0), [0, 0, 10.0 * (1 + 3.0 / G0)], atol=1e-8)


def test_equilibrium_under_acceleration_against_direct_oracle():
    c = poise.scene("hexapod-rough")
    acc, h, w = np.array([-1.0, 2.5, 1.0]), 0.4, 80.0
    load = np.array([0, 0, 1.0]) + acc / G0
    reg = poise.region(c, acceleration=acc, com_height=h, tol=1e-5)
    pts = _grid(reg.outer, n=9)
    res = poise.equilibrium(c, pts, acceleration=acc, com_height=h, weight=w)
    for p, ok, f in zip(pts, res.feasible, res.forces):
        r = reserve_of(c, [p[0], p[1], h], load)
        if abs(r) > 1e-6:
            assert ok == (r > 0)
        if ok:
            com = np.array([p[0], p[1], h])
            assert np.allclose(f.sum(axis=0), w * load, atol=1e-7 * w)
            assert np.allclose(np.cross(c.points - com, f).sum(axis=0), 0, atol=1e-7 * w)
    assert res.feasible.any() and not res.feasible.all()


def test_disturbances_equal_the_intersection_of_single_regions():
    c = poise.scene("quadruped-rough")
    h = 0.5
    dist = np.array([[0.12, 0.0, 0.0], [-0.05, 0.1, 0.05], [0.0, -0.08, -0.1]])
    both = poise.region(c, disturbances=dist, com_height=h)
    singles = [poise.region(c, disturbances=[d], com_height=h) for d in dist]
    pts = _grid(c.support_polygon, n=21)
    inside_all = np.all([s.contains(pts) for s in singles], axis=0)
    maybe_all = np.all([s.contains(pts, polygon="outer") for s in singles], axis=0)
    assert (~both.contains(pts) | maybe_all).all()
    assert (~inside_all | both.contains(pts, polygon="outer")).all()
    assert both.area <= min(s.area_outer for s in singles)
    assert both.area > 0 and both.area < 0.9 * min(s.area for s in singles)
    # against the direct oracle: inside holds against every vertex and a point of their hull's interior
    mix = dist.T @ np.array([0.2, 0.5, 0.3])
    for p in shrink(both.inner, 0.97)[::3]:
        for d in [*dist, mix]:
            assert reserve_of(c, [p[0], p[1], h], np.array([0, 0, 1.0]) - d) > 1e-7
    # outside fails against at least one vertex
    for p in shrink(both.outer, 1.03):
        assert min(reserve_of(c, [p[0], p[1], h], np.array([0, 0, 1.0]) - d) for d in dist) < -1e-7
    # the point test against every disturbance: one witness per vertex
    r = poise.equilibrium(c, both.inner.mean(axis=0), disturbances=dist, com_height=h, weight=2.0)
    assert r.feasible and r.forces.shape == (3, c.k, 3)
    for d, f in zip(dist, r.forces):
        assert np.allclose(f.sum(axis=0), 2.0 * (np.array([0, 0, 1.0]) - d), atol=1e-8)


def test_disturbance_is_an_acceleration():
    c = poise.scene("flat-tripod")
    d = np.array([0.05, -0.1, 0.02])
    a = poise.region(c, disturbances=[d], com_height=0.3)
    b = poise.region(c, acceleration=-G0 * d, com_height=0.3)
    assert np.allclose(a.inner, b.inner) and [p.type for p in a.pieces] == [p.type for p in b.pieces]


def test_direct_oracle_is_independent():
    """The test oracle itself against a case with a known answer: a flat tripod, CoM inside / outside."""
    pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    assert reserve(pts, [[0, 0, 1]] * 3, 0.5, [0.2, 0.2, 0.3]) > 0.1
    assert reserve(pts, [[0, 0, 1]] * 3, 0.5, [0.8, 0.8, 0.3]) < 0


def test_cli_acceleration(capsys):
    code = main(["region", "flat-tripod", "--acceleration", "1", "0", "0", "--com-height", "0.5", "--json", "-"])
    data = json.loads(capsys.readouterr().out)
    ref = poise.region(poise.scene("flat-tripod"), acceleration=[1, 0, 0], com_height=0.5)
    assert code == 0 and np.allclose(data["inner"], ref.inner)
    code = main(["check", "flat-tripod", "--com", "0.15", "0.1", "--acceleration", "1", "0", "0", "--com-height", "0.5",
                 "--json", "-"])
    data = json.loads(capsys.readouterr().out)
    assert code == 0 and data["feasible"] is True
    code = main(["check", "flat-tripod", "--com", "0.15", "0.1", "--acceleration", "1", "0", "0"])
    assert code == 2 and "com_height" in capsys.readouterr().err


def test_unbounded_region_under_acceleration():
    """A chimney stance (unbounded): clipped to the world's default box, rays mapped back, and the
    clipped inner polygon feasible by the direct oracle."""
    from poise.projection import _default_box

    c = poise.scene("chimney")
    acc, h = np.array([1.0, 0.5, 0.0]), 0.3
    load = np.array([0, 0, 1.0]) + acc / G0
    reg = poise.region(c, acceleration=acc, com_height=h)
    assert reg.status == "unbounded" and np.allclose(reg.box, _default_box(c))
    assert (reg.inner >= reg.box[0] - 1e-9).all() and (reg.inner <= reg.box[1] + 1e-9).all()
    assert np.allclose(np.linalg.norm(reg.unbounded_directions, axis=1), 1.0)
    for p in shrink(reg.inner, 0.97):
        assert reserve_of(c, [p[0], p[1], h], load) > 1e-7
    # every ray: moving far along it from a feasible point stays feasible
    start = reg.inner.mean(axis=0)
    for r in reg.unbounded_directions:
        p = start + 50.0 * c.scale * r
        assert reserve_of(c, [p[0], p[1], h], load) > 0
