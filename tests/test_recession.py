"""The recession cone of unbounded regions (``Region.unbounded_directions``): the ray iteration
against the sampled search it replaced, and every reported cone against the exact point test far
out along and just outside its rays."""

import sys
from pathlib import Path

import numpy as np
import pytest

import poise
from poise import _recession
from poise.loads import _ray_in_cone

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import fuzz  # noqa: E402


def _unbounded(i, kind):
    """The fuzz benchmark's stances of ``kind`` whose region is unbounded, scale 1 m, at the origin."""
    rng = np.random.default_rng([20261217, i])
    while True:
        got, p, n, mu = fuzz.random_stance(rng)
        if got == kind:
            c = poise.Contacts(p, n, mu)
            c = poise.Contacts((p - p.mean(axis=0)) / c.scale, n, mu)
            if poise.region(c, tol=1e-2).status == "unbounded":
                return c


def _ceiling():
    """The paper's tripod with its third foot pushing up against a ceiling: a wedge."""
    p = poise.scene("paper-experiment").points
    return poise.Contacts(p, [[0, 0, 1], [0, 0, 1], [0, 0, -1]], 0.5)


# walls facing each other (strips, planes), general stances (wedges among them), a chimney (a half-plane)
STANCES = ([_unbounded(i, "unbounded") for i in range(12)] + [_unbounded(i, "general") for i in range(12)]
           + [poise.scene("chimney"), _ceiling()])


def _rot(v, a):
    c, s = np.cos(a), np.sin(a)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def _kind(rays):
    rays = np.asarray(rays)
    if len(rays) == 2 and rays[0] @ rays[1] < -1 + 1e-9:
        return "line"
    return {0: "none", 1: "ray", 2: "wedge", 3: "half-plane", 8: "plane"}[len(rays)]


def _same_cone(a, b, atol):
    if _kind(a) == "line":
        return _kind(b) == "line" and min(np.abs(a - b).max(), np.abs(a - b[::-1]).max()) <= atol
    return a.shape == b.shape and np.abs(a - b).max() <= atol


@pytest.mark.parametrize("i", range(len(STANCES)))
def test_ray_iteration_finds_the_sampled_cone(i):
    c = STANCES[i]
    new, old = _recession._recession_rays(c), _recession._recession_rays_sampled(c)
    if {_kind(new), _kind(old)} == {"wedge", "half-plane"}:
        # the sampled search calls wedges wider than about 175 degrees half-planes
        w = new if _kind(new) == "wedge" else old
        assert np.degrees(np.arccos(np.clip(w[0] @ w[1], -1, 1))) > 170
        return
    assert _same_cone(new, old, 1e-6), (new, old)


def test_the_sample_covers_every_kind_of_cone():
    kinds = {_kind(_recession._recession_rays(c)) for c in STANCES}
    assert {"wedge", "line", "half-plane", "plane"} <= kinds, kinds


def _held(c, xy):
    return poise.equilibrium(c, xy).feasible


@pytest.mark.parametrize("i", range(len(STANCES)))
def test_reported_cone_against_the_point_test(i):
    """Far out along each reported ray the CoM is held; just outside the cone it is not."""
    c = STANCES[i]
    reg = poise.region(c, tol=1e-2)
    assert reg.status == "unbounded"
    rays = reg.unbounded_directions
    x0 = reg.inner.mean(axis=0)
    # Held 100 sizes out along each ray (20 times the box): a strip of zero width (walls squeezing a
    # line of CoMs) allows its direction's error times the distance only; not held 1e4 sizes out
    # just outside the cone, 0.02 rad off it (200 sizes from it).
    near, far, off = 100.0, 1e4, 0.02
    kind = _kind(rays)
    for r in rays:
        assert _held(c, x0 + near * r), (kind, r)
    if kind == "plane":
        return
    if kind == "line":
        normal = _rot(rays[0], np.pi / 2)
        assert not _held(c, x0 + far * normal) and not _held(c, x0 - far * normal)
        return
    if kind == "half-plane":
        assert not _held(c, x0 - far * rays[1])
        ends = [(rays[0], -1), (rays[2], +1)]
    elif kind == "wedge":
        assert _held(c, x0 + near * (rays[0] + rays[1]) / np.linalg.norm(rays[0] + rays[1]))
        assert not _held(c, x0 - far * (rays[0] + rays[1]) / np.linalg.norm(rays[0] + rays[1]))
        ends = [(rays[0], -1), (rays[1], +1)]
    else:  # a single ray
        ends = [(rays[0], -1), (rays[0], +1)]
    for r, side in ends:  # the cone runs counter-clockwise: outside is clockwise of its first ray
        assert not _held(c, x0 + far * _rot(r, side * off)), (kind, r, side)


def test_the_fallback_is_the_sampled_search():
    c = STANCES[0]
    assert np.array_equal(_recession._recession_rays(c, max_steps=0), _recession._recession_rays_sampled(c))


def test_a_line_of_directions_is_two_rays_not_a_half_plane():
    line = np.array([[1.0, 0.0], [-1.0, 0.0]])
    assert _ray_in_cone(np.array([1.0, 0.0]), line) and _ray_in_cone(np.array([-1.0, 0.0]), line)
    assert not _ray_in_cone(np.array([0.0, 1.0]), line) and not _ray_in_cone(np.array([0.0, -1.0]), line)
    half = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    assert _ray_in_cone(np.array([0.0, 1.0]), half) and not _ray_in_cone(np.array([0.0, -1.0]), half)
