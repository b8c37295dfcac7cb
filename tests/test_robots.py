"""Feet with area (soles) and URDF robot stances against Pinocchio's own kinematics."""

import json

import numpy as np
import pytest

import poise
from poise.errors import InputError

GO2_FEET = ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]


def _rot_y(a):
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def test_a_tilted_sole_is_its_four_corners_entered_by_hand():
    a = np.radians(20.0)
    centre = np.array([1.0, 2.0, 0.3])
    c = poise.Contacts.from_soles(centre, _rot_y(a), [0.1, 0.05], mu=0.4)
    x_axis = np.array([np.cos(a), 0.0, -np.sin(a)])
    y_axis = np.array([0.0, 1.0, 0.0])
    by_hand = [centre + 0.1 * x_axis + 0.05 * y_axis, centre - 0.1 * x_axis + 0.05 * y_axis,
               centre - 0.1 * x_axis - 0.05 * y_axis, centre + 0.1 * x_axis - 0.05 * y_axis]
    assert np.allclose(c.points, by_hand, atol=1e-15)
    assert np.allclose(c.normals, [np.sin(a), 0.0, np.cos(a)], atol=1e-15) and np.allclose(c.mu, 0.4)


def test_soles_errors():
    with pytest.raises(InputError, match="half_sizes must be finite and > 0"):
        poise.Contacts.from_soles([0, 0, 0], None, [0.1, 0.0], mu=0.5)
    with pytest.raises(InputError, match="rotation matrix"):
        poise.Contacts.from_soles([0, 0, 0], np.diag([1.0, 1.0, -1.0]), [0.1, 0.1], mu=0.5)


def test_a_flat_sole_holds_what_the_whole_patch_holds():
    """Exactness for a flat rigid patch: adding interior points of the two soles (same normal and
    mu) changes no equilibrium. Point tests (an LP/SOCP solved directly, not the region's
    projection) on a grid: the corners alone and corners plus interior points agree everywhere."""
    rot = _rot_y(np.radians(12.0))
    centres = [[0.0, 0.12, 0.0], [0.05, -0.12, 0.02]]
    soles = poise.Contacts.from_soles(centres, [rot, rot], [0.11, 0.05], mu=0.5)
    rng = np.random.default_rng(1)
    interior = []
    for ctr in centres:
        uv = rng.uniform(-1, 1, size=(6, 2)) * [0.11, 0.05]
        interior.append(np.asarray(ctr) + uv @ rot[:, :2].T)
    patch = poise.Contacts(np.vstack([soles.points, *interior]), np.vstack([soles.normals, np.repeat(soles.normals[:1], 12, 0)]), 0.5)
    grid = np.stack(np.meshgrid(np.linspace(-0.2, 0.25, 10), np.linspace(-0.25, 0.25, 10)), -1).reshape(-1, 2)
    corners = [poise.equilibrium(soles, p).feasible for p in grid]
    whole = [poise.equilibrium(patch, p).feasible for p in grid]
    assert corners == whole and 0 < sum(corners) < len(grid)


# -- URDF robots (extra "robots") ---------------------------------------------------------------

def _pin():
    return pytest.importorskip("pinocchio")


def _random_q(model, rng):
    pin = _pin()
    q = pin.neutral(model)
    q[:3] = rng.uniform(-0.3, 0.3, 3) + [0, 0, 0.4]
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    q[7:] = rng.uniform(-0.5, 0.5, model.nq - 7)
    return q


def test_go2_stance_matches_pinocchio_kinematics_and_com():
    pin = _pin()
    robot = poise.robots.load_robot("go2")
    model = robot.model
    data = model.createData()
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = _random_q(model, rng)
        st = poise.robots.stance("go2", q, GO2_FEET, mu=0.6)
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)
        feet = np.array([data.oMf[model.getFrameId(f)].translation for f in GO2_FEET])
        assert np.allclose(st.contacts.points, feet, atol=1e-12)
        assert np.allclose(st.contacts.normals, [0, 0, 1])
        assert np.allclose(st.com, pin.centerOfMass(model, data, q), atol=1e-12)
        assert st.mass == pytest.approx(sum(inertia.mass for inertia in model.inertias))


def test_stance_on_a_tilted_plane_is_placed_and_projected():
    _pin()
    xs = np.arange(41) * 0.05 - 1.0
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    slope = (0.05, -0.03)
    plane = poise.terrain.HeightMap(0.1 + slope[0] * X + slope[1] * Y, 0.05, (-1.0, -1.0))
    flat = poise.robots.stance("go2", "standing", GO2_FEET, mu=0.6)
    st = poise.robots.stance("go2", "standing", GO2_FEET, plane, mu=0.6)
    p = st.contacts.points
    assert np.allclose(p[:, :2], flat.contacts.points[:, :2])
    assert np.allclose(p[:, 2], 0.1 + slope[0] * p[:, 0] + slope[1] * p[:, 1], atol=1e-12)
    n = np.array([-slope[0], -slope[1], 1.0])
    assert np.allclose(st.contacts.normals, n / np.linalg.norm(n), atol=1e-12)
    # the base moved by the mean gap; each foot by its own rest
    gaps = flat.contacts.points[:, 2] - p[:, 2]
    assert st.base_shift == pytest.approx(-gaps.mean())
    assert np.allclose(st.offsets, -(gaps - gaps.mean()))
    assert np.allclose(st.com, flat.com + [0, 0, st.base_shift])
    steep = poise.terrain.HeightMap(0.4 * X, 0.05, (-1.0, -1.0))
    with pytest.raises(InputError, match="more than max_offset"):
        poise.robots.stance("go2", "standing", GO2_FEET, steep, mu=0.6)
    assert poise.robots.stance("go2", "standing", GO2_FEET, steep, mu=0.6, max_offset=None).contacts.k == 4


def test_talos_soles_on_a_tilted_mesh_lie_on_it():
    _pin()
    n = np.array([0.0, -np.sin(np.radians(10)), np.cos(np.radians(10))])
    xy = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float)
    z = 0.05 - (n[0] * xy[:, 0] + n[1] * xy[:, 1]) / n[2]
    mesh = poise.terrain.Mesh(np.column_stack([xy, z]), [[0, 1, 2], [0, 2, 3]])
    st = poise.robots.stance("talos", "half_sitting", ["left_sole_link", "right_sole_link"], mesh, mu=0.7,
                             soles=(0.1, 0.05))
    p = st.contacts.points
    assert st.contacts.k == 8 and st.feet == ("left_sole_link", "right_sole_link")
    assert st.contact_feet == ("left_sole_link",) * 4 + ("right_sole_link",) * 4 and st.offsets.shape == (2,)
    assert np.allclose(p @ n, 0.05 * n[2], atol=1e-12)  # every corner on the plane
    assert np.allclose(st.contacts.normals, n, atol=1e-12)
    # each sole keeps its size: the corners of one sole are 0.2 x 0.1 apart
    for j in (0, 4):
        assert np.linalg.norm(p[j] - p[j + 1]) == pytest.approx(0.2)
        assert np.linalg.norm(p[j + 1] - p[j + 2]) == pytest.approx(0.1)


def test_robot_errors():
    _pin()
    with pytest.raises(InputError, match="unknown robot 'nope'"):
        poise.robots.stance("nope", "standing", ["a"], mu=0.5)
    with pytest.raises(InputError, match="q must have 19 entries"):
        poise.robots.stance("go2", np.zeros(5), GO2_FEET, mu=0.5)
    q = np.array(poise.robots.load_robot("go2").references["standing"])
    q[6] = 2.0
    with pytest.raises(InputError, match="norm 1"):
        poise.robots.stance("go2", q, GO2_FEET, mu=0.5)
    with pytest.raises(InputError, match="no frame 'FL_fot'"):
        poise.robots.stance("go2", "standing", ["FL_fot"], mu=0.5)
    with pytest.raises(InputError, match="no reference configuration 'sitting'"):
        poise.robots.stance("go2", "sitting", GO2_FEET, mu=0.5)


def test_cli_stance_writes_an_ordinary_scene(tmp_path):
    _pin()
    from poise.cli import main

    qfile = tmp_path / "q.json"
    q = poise.robots.load_robot("go2").references["standing"]
    qfile.write_text(json.dumps({"q": [float(v) for v in q]}))
    out = tmp_path / "go2.json"
    assert main(["stance", "go2", "--q", str(qfile), "--feet", *GO2_FEET, "--mu", "0.5", "--out", str(out)]) == 0
    scene = poise.scene(str(out))
    direct = poise.robots.stance("go2", "standing", GO2_FEET, mu=0.5)
    assert np.allclose(scene.points, direct.contacts.points) and np.allclose(scene.mu, 0.5)
    assert main(["stance", "go2", "--q", "standing", "--feet", *GO2_FEET, "--out", str(out)]) == 2  # exists
    assert main(["region", str(out)]) == 0


def test_cli_stance_on_terrains_and_with_soles(tmp_path, capsys):
    _pin()
    from poise.cli import main

    xs = np.arange(41) * 0.05 - 1.0
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    np.save(tmp_path / "ramp.npy", 0.05 * X)
    terrain = poise.terrain.HeightMap(0.05 * X, 0.05, (-1.0, -1.0))
    direct = poise.robots.stance("go2", "standing", GO2_FEET, terrain, mu=0.6)
    out1 = tmp_path / "a.json"
    assert main(["stance", "go2", "--q", "standing", "--feet", *GO2_FEET, "--terrain", str(tmp_path / "ramp.npy"),
                 "--spacing", "0.05", "--origin", "-1", "-1", "--out", str(out1)]) == 0
    # the same terrain through a JSON terrain entry, its path relative to that file
    (tmp_path / "t.json").write_text(json.dumps({"heightmap": "ramp.npy", "spacing": 0.05, "origin": [-1, -1]}))
    out2 = tmp_path / "b.json"
    assert main(["stance", "go2", "--q", "standing", "--feet", *GO2_FEET, "--terrain", str(tmp_path / "t.json"),
                 "--out", str(out2)]) == 0
    for out in (out1, out2):
        c = poise.scene(str(out))
        assert np.allclose(c.points, direct.contacts.points) and np.allclose(c.normals, direct.contacts.normals)
    out3 = tmp_path / "soles.json"
    assert main(["stance", "talos", "--q", "half_sitting", "--feet", "left_sole_link", "right_sole_link",
                 "--sole", "0.1", "0.05", "--out", str(out3)]) == 0
    assert poise.scene(str(out3)).k == 8
    capsys.readouterr()
    assert main(["stance", "go2", "--q", "standing", "--feet", *GO2_FEET, "--terrain", str(tmp_path / "ramp.npy"),
                 "--out", str(tmp_path / "c.json")]) == 2
    assert "needs --spacing" in capsys.readouterr().err
    assert main(["stance", "go2", "--q", str(tmp_path / "nope.json"), "--feet", *GO2_FEET, "--out", str(tmp_path / "d.json")]) == 2
    assert "no such file" in capsys.readouterr().err
    assert main(["stance", "go2", "--q", "standing", "--feet", *GO2_FEET, "--out", str(tmp_path / "e.txt")]) == 2
    assert not (tmp_path / "c.json").exists() and not (tmp_path / "e.txt").exists()
