"""The contact model: validation at the door, frames, and the geometry of Definition 2 / Prop. 3.1."""

import numpy as np
import pytest

import poise
from poise.errors import InputError, PoiseError

P3 = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
N3 = [[0, 0, 1]] * 3


@pytest.mark.parametrize(
    "points, normals, mu, fragment",
    [
        ([], [], 0.5, "no contacts"),
        ([[0, 0], [1, 0]], [[0, 0, 1]] * 2, 0.5, "points must have shape (k, 3), got (2, 2)"),
        (P3, [[0, 0, 1]] * 2, 0.5, "normals must have shape (k, 3) = (3, 3)"),
        ([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]], N3, 0.5, "points[0]"),
        (P3, [[0, 0, 1], [0, 0, np.inf], [0, 0, 1]], 0.5, "normals[1]"),
        (P3, [[0, 0, 1], [0, 0, 0], [0, 0, 1]], 0.5, "normals[1] = [0.0, 0.0, 0.0] is zero"),
        (P3, N3, 0.0, "mu[0] = 0.0"),
        (P3, N3, [0.5, -1, 0.5], "mu[1] = -1.0"),
        (P3, N3, [0.5, 0.5], "mu must be a number or have shape (k,) = (3,)"),
        (P3, N3, [0.5, np.nan, 0.5], "mu[1]"),
        ([[0, 0, 0], [1, 0, 0], [0, 0, 0]], N3, 0.5, "contacts 0 and 2 coincide"),
        ([["a", 0, 0], [1, 0, 0], [0, 1, 0]], N3, 0.5, "points must be real numbers"),
        ([[0, 0, 1j], [1, 0, 0], [0, 1, 0]], N3, 0.5, "got complex numbers"),
        (P3, N3, "0.5", "got text"),
        (P3, N3, True, "got booleans"),
        ([[1e300, 0, 0], [1, 0, 0], [0, 1, 0]], N3, 0.5, "farther than 1e+09 m"),
    ],
)
def test_bad_input_is_rejected_with_a_clear_message(points, normals, mu, fragment):
    with pytest.raises(InputError) as info:
        poise.Contacts(points, normals, mu)
    assert fragment in str(info.value)
    assert isinstance(info.value, PoiseError) and isinstance(info.value, ValueError)


def test_normals_are_normalized_and_frames_are_right_handed():
    rng = np.random.default_rng(1)
    normals = rng.normal(size=(6, 3)) * 3
    c = poise.Contacts(rng.normal(size=(6, 3)), normals, 0.4)
    assert np.allclose(np.linalg.norm(c.normals, axis=1), 1)
    assert np.allclose(c.normals, normals / np.linalg.norm(normals, axis=1, keepdims=True))
    s, t, n = c.tangent_s, c.tangent_t, c.normals
    for a, b in ((s, t), (s, n), (t, n)):
        assert np.allclose(np.einsum("ij,ij->i", a, b), 0, atol=1e-15)
    assert np.allclose(np.cross(s, t), n)
    r = c.with_tangent_rotation(np.linspace(0, 3, 6))
    assert np.allclose(np.cross(r.tangent_s, r.tangent_t), n)
    assert not np.allclose(r.tangent_s, s)


def test_arrays_are_read_only_copies():
    pts = np.array(P3, dtype=float)
    c = poise.Contacts(pts, N3, 0.5)
    pts[0, 0] = 9
    assert c.points[0, 0] == 0
    with pytest.raises(ValueError):
        c.points[0, 0] = 1


def test_support_polygon_is_the_ccw_hull():
    from scipy.spatial import ConvexHull

    rng = np.random.default_rng(3)
    xy = rng.uniform(-1, 1, size=(9, 2))
    c = poise.Contacts(np.column_stack([xy, rng.uniform(-0.1, 0.1, 9)]), [[0, 0, 1]] * 9, 0.5)
    hull = xy[ConvexHull(xy).vertices]
    poly = c.support_polygon
    assert len(poly) == len(hull)
    assert {tuple(np.round(p, 12)) for p in poly} == {tuple(np.round(p, 12)) for p in hull}
    x, y = poly[:, 0], poly[:, 1]
    assert np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)) > 0  # counter-clockwise


def test_tame_definition_matches_an_independent_cone_sampling():
    """Definition 2 says every nonzero force of every cone has f . nu > 0: sample the cones."""
    rng = np.random.default_rng(5)
    checked = {True: 0, False: 0}
    for _ in range(60):
        pts = rng.uniform(-1, 1, size=(3, 3)) * [1, 1, 0.5]
        tilt = rng.uniform(0, np.deg2rad(75), 3)
        az = rng.uniform(0, 2 * np.pi, 3)
        n = np.column_stack([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)])
        c = poise.Contacts(pts, n, rng.uniform(0.1, 1.0, 3))
        nu, _ = c.base_plane
        phi = np.linspace(0, 2 * np.pi, 721)
        worst = np.inf
        for i in range(3):
            u = c.normals[i] + c.mu[i] * (np.cos(phi)[:, None] * c.tangent_s[i] + np.sin(phi)[:, None] * c.tangent_t[i])
            worst = min(worst, (u @ nu / np.linalg.norm(u, axis=1)).min())
        if abs(worst) < 1e-3:
            continue
        assert c.is_tame == (worst > 0)
        checked[worst > 0] += 1
    assert checked[True] > 5 and checked[False] > 5


def test_quasi_flat_threshold():
    mu = 0.3
    a = np.arctan(mu)
    for tilt, expected in ((a - 1e-6, True), (a + 1e-6, False)):
        n = [np.sin(tilt), 0, np.cos(tilt)]
        c = poise.Contacts(P3, [n] * 3, mu)
        assert c.quasi_flat.tolist() == [expected] * 3
    assert poise.support_polygon_inside_region(poise.Contacts(P3, N3, mu))


def test_tameness_of_more_contacts_uses_the_hull_triplets():
    sq = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 0.0]]
    c = poise.Contacts(sq, [[0, 0, 1]] * 5, 0.5)
    assert c.is_tame is True
    steep = [[0, 0, 1]] * 4 + [[np.sin(1.4), 0, np.cos(1.4)]]  # 80 deg: its cone crosses every plane
    assert poise.Contacts(sq, steep, 0.5).is_tame is False
    assert poise.Contacts(sq[:2], [[0, 0, 1]] * 2, 0.5).is_tame is None


def test_collinear_contacts_have_no_base_plane():
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [2, 0, 0]], N3, 0.5)
    assert c.is_collinear and c.base_plane is None and c.is_tame is None


def test_closed_form_tripod_geometry_matches_numpy():
    """The tripod's collinearity test and base-plane normal (closed forms) against numpy's SVD and
    cross product, on random and nearly collinear triples of every scale."""
    from poise.contacts import _collinear, _plane_normal

    rng = np.random.default_rng(12)
    seen = {True: 0, False: 0}
    for i in range(3000):
        p = rng.normal(size=(3, 3)) * 10 ** rng.uniform(-3, 3) + rng.normal(size=3) * 10 ** rng.uniform(0, 4)
        if i % 2:
            off = rng.normal(size=3) * 10 ** rng.uniform(-13, -5) * np.abs(p[1] - p[0]).max()
            p[2] = p[0] + (p[1] - p[0]) * rng.uniform(-2, 2) + off
        sv = np.linalg.svd(p[1:] - p[0], compute_uv=False)
        ratio = sv[1] / sv[0]
        if abs(ratio / 1e-9 - 1) < 1e-6:
            continue  # (at the threshold itself rounding decides)
        assert _collinear(p) == bool(ratio <= 1e-9), ratio
        seen[_collinear(p)] += 1
        if ratio > 1e-6:
            nu = np.cross(p[1] - p[0], p[2] - p[0])
            nu = nu / np.linalg.norm(nu) * (1 if nu[2] >= 0 else -1)
            np.testing.assert_allclose(_plane_normal(p), nu, rtol=0, atol=1e-14 / ratio)
    assert min(seen.values()) > 300
