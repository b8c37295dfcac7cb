"""Height maps and meshes against analytic surfaces, and terrain scene files."""

import json

import numpy as np
import pytest

import poise
from poise.errors import InputError
from poise.terrain import HeightMap, Mesh

A, KX, KY, SLOPE = 0.04, 2 * np.pi / 0.6, 2 * np.pi / 0.8, 0.15


def surface(x, y):
    return A * np.sin(KX * x) * np.cos(KY * y) + SLOPE * x


def surface_normal(x, y):
    hx = A * KX * np.cos(KX * x) * np.cos(KY * y) + SLOPE
    hy = -A * KY * np.sin(KX * x) * np.sin(KY * y)
    n = np.column_stack([-hx, -hy, np.ones_like(hx)])
    return n / np.linalg.norm(n, axis=1, keepdims=True)


def sampled(spacing, interpolation="bicubic", origin=(-0.5, -0.4)):
    xs = origin[0] + spacing * np.arange(int(round(1.0 / spacing)) + 1)
    ys = origin[1] + spacing * np.arange(int(round(0.8 / spacing)) + 1)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    return HeightMap(surface(X, Y), spacing, origin, interpolation=interpolation)


QUERY = np.random.default_rng(3).uniform([-0.45, -0.35], [0.45, 0.35], size=(200, 2))


def _errors(hm):
    pts, n = hm.query(QUERY)
    dz = np.abs(pts[:, 2] - surface(*QUERY.T)).max()
    angle = np.arccos(np.clip((n * surface_normal(*QUERY.T)).sum(axis=1), -1, 1)).max()
    return dz, angle


@pytest.mark.parametrize("interpolation, order", [("bicubic", 3.0), ("bilinear", 1.0)])
def test_height_map_normals_converge_to_the_analytic_surface(interpolation, order):
    """Halving the grid spacing shrinks the normal error at the interpolant's rate (the gradient
    of a bicubic spline is third-order accurate, a bilinear one's first-order)."""
    errs = [_errors(sampled(h, interpolation)) for h in (0.04, 0.02, 0.01)]
    angles = np.array([e[1] for e in errs])
    rates = np.log2(angles[:-1] / angles[1:])
    assert (rates > order - 0.5).all(), (angles, rates)
    if interpolation == "bicubic":
        assert errs[-1][0] < 1e-5 and angles[-1] < 1e-3  # at 1 cm: < 10 um, < 0.06 deg


def test_a_plane_is_reproduced_exactly():
    n_true = np.array([-0.2, 0.3, 1.0]) / np.linalg.norm([-0.2, 0.3, 1.0])
    xs, ys = np.arange(6) * 0.1, np.arange(5) * 0.1
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    for interp in ("bicubic", "bilinear"):
        hm = HeightMap(0.2 * X - 0.3 * Y + 1.0, 0.1, interpolation=interp)
        p, n = hm.query([[0.13, 0.27], [0.0, 0.0], [0.5, 0.4]])
        assert np.allclose(p[:, 2], 0.2 * p[:, 0] - 0.3 * p[:, 1] + 1.0, atol=1e-12)
        assert np.allclose(n, n_true, atol=1e-12)


def test_height_map_layout_and_errors():
    h = np.zeros((5, 4))
    h[4, :] = 1.0  # the last x row is high: x is the first index
    hm = HeightMap(h, (0.1, 0.2), origin=(1.0, 2.0), interpolation="bilinear")
    assert np.allclose(hm.extent, [[1.0, 1.4], [2.0, 2.6]])
    assert hm.height([[1.35, 2.3]])[0] == pytest.approx(0.5)
    with pytest.raises(InputError, match=r"outside the height map, which covers x in \[1, 1.4\]"):
        hm.height([[0.99, 2.1]])
    with pytest.raises(InputError, match="not finite"):
        HeightMap([[0, np.nan], [0, 0]], 0.1, interpolation="bilinear")
    with pytest.raises(InputError, match="at least 4 samples"):
        HeightMap(np.zeros((3, 5)), 0.1)
    with pytest.raises(InputError, match="spacing"):
        HeightMap(np.zeros((5, 5)), -0.1)


def _plane_mesh(normal_up, z0, half=1.0, flip=False):
    """Two triangles of the plane through (0, 0, z0) with upward normal ``normal_up``."""
    n = np.asarray(normal_up, float)
    xy = np.array([[-half, -half], [half, -half], [half, half], [-half, half]])
    z = z0 - (n[0] * xy[:, 0] + n[1] * xy[:, 1]) / n[2]
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    return np.column_stack([xy, z]), faces[:, ::-1] if flip else faces


def test_mesh_ray_cast_finds_the_highest_face_and_its_normal():
    n = np.array([0.3, -0.1, 1.0])
    v1, f1 = _plane_mesh(n, 0.0, flip=True)  # clockwise winding: the normal is still up
    v2, f2 = _plane_mesh([0, 0, 1], 0.2, half=0.3)  # a raised square over the middle
    mesh = Mesh(np.vstack([v1, v2]), np.vstack([f1, f2 + 4]))
    p, nn = mesh.query([[0.7, 0.5], [0.1, -0.2]])
    assert p[0, 2] == pytest.approx(-(0.3 * 0.7 - 0.1 * 0.5))
    assert np.allclose(nn[0], n / np.linalg.norm(n))
    assert p[1, 2] == pytest.approx(0.2) and np.allclose(nn[1], [0, 0, 1])
    with pytest.raises(InputError, match="off the mesh"):
        mesh.query([[1.5, 0.0]])
    c = mesh.contacts([[0.7, 0.5], [0.1, -0.2], [-0.5, 0.5]], mu=0.6)
    assert c.k == 3 and np.allclose(c.mu, 0.6)


def test_terrain_scene_files_resolve_paths_from_the_scene_folder(tmp_path, monkeypatch):
    xs = np.arange(21) * 0.05 - 0.5
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    folder = tmp_path / "scenes"
    folder.mkdir()
    np.save(folder / "ramp.npy", 0.1 * X + 0.05 * Y)
    scene = {"name": "ramp", "mu": 0.6, "terrain": {"heightmap": "ramp.npy", "spacing": 0.05, "origin": [-0.5, -0.5]},
             "feet": [[0.2, 0.1], [-0.2, 0.1], [0.0, -0.2]]}
    (folder / "s.json").write_text(json.dumps(scene))
    monkeypatch.chdir(tmp_path)  # not the scene's folder
    c = poise.scene(str(folder / "s.json"))
    assert np.allclose(c.points[:, 2], 0.1 * c.points[:, 0] + 0.05 * c.points[:, 1], atol=1e-12)
    assert np.allclose(c.normals, np.array([-0.1, -0.05, 1]) / np.linalg.norm([-0.1, -0.05, 1]))
    assert c.name == "ramp"


def test_mesh_scene_file(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    box = trimesh.creation.box(extents=[2.0, 2.0, 0.5])  # top face at z = 0.25
    box.export(tmp_path / "ground.stl")
    scene = {"mu": 0.5, "terrain": {"mesh": "ground.stl"}, "feet": [[0.1, 0.1], [-0.3, 0.2], [0.2, -0.4]]}
    (tmp_path / "m.json").write_text(json.dumps(scene))
    c = poise.scene(str(tmp_path / "m.json"))
    assert np.allclose(c.points[:, 2], 0.25) and np.allclose(c.normals, [0, 0, 1])


@pytest.mark.parametrize(
    "data, fragment",
    [
        ({"mu": 1, "feet": [[0, 0]]}, "'feet' needs 'terrain' too"),
        ({"mu": 1, "terrain": {"heightmap": "h.npy", "spacing": 0.1}}, "'terrain' needs 'feet' too"),
        ({"mu": 1, "terrain": {"heightmap": "h.npy", "spacing": 0.1, "orgin": [0, 0]}, "feet": [[0, 0]]}, "unknown key(s) ['orgin']"),
        ({"mu": 1, "terrain": {"heightmap": "h.npy"}, "feet": [[0, 0]]}, "needs 'spacing'"),
        ({"mu": 1, "terrain": {"heightmap": "missing.npy", "spacing": 0.1}, "feet": [[0, 0]]}, "does not exist"),
        ({"mu": 1, "terrain": {"heightmap": "h.npy", "spacing": 0.1}, "feet": [[5, 0]]}, "outside the height map"),
        ({"mu": 1, "terrain": {"heightmap": "h.npy", "spacing": 0.1}, "feet": [[0, 0, 0]]}, "list of [x, y]"),
        ({"terrain": {"heightmap": "h.npy", "spacing": 0.1}, "feet": [[0, 0]]}, "top-level 'mu'"),
        ({"mu": 1, "terrain": {"heightmap": "h.npy", "spacing": 0.1}, "feet": [[0, 0]],
          "contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1]}]}, "not both"),
    ],
)
def test_bad_terrain_scenes(tmp_path, data, fragment):
    np.save(tmp_path / "h.npy", np.zeros((5, 5)))
    f = tmp_path / "bad.json"
    f.write_text(json.dumps(data))
    with pytest.raises(InputError) as info:
        poise.scene(str(f))
    assert fragment in str(info.value) and "bad.json" in str(info.value)


def test_docstring_examples_of_terrain_and_soles():
    import doctest

    import poise.contacts
    import poise.terrain

    for mod in (poise.terrain, poise.contacts):
        result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
        assert result.attempted > 0 and result.failed == 0


def test_missing_extras_name_the_extra(monkeypatch, tmp_path):
    import sys

    from poise.errors import MissingExtraError

    (tmp_path / "g.stl").write_text("solid g\nendsolid g\n")
    monkeypatch.setitem(sys.modules, "trimesh", None)  # import trimesh now raises ImportError
    with pytest.raises(MissingExtraError, match=r"poise\[terrain\]"):
        Mesh.load(tmp_path / "g.stl")
    monkeypatch.setitem(sys.modules, "pinocchio", None)
    with pytest.raises(MissingExtraError, match=r"poise\[robots\]"):
        poise.robots.stance("go2", "standing", ["FL_foot"], mu=0.5)
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(MissingExtraError, match=r"poise\[sim\]"):
        poise.Contacts.from_mujoco(None, None)
