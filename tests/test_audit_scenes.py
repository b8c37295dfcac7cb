"""Audit: scene files keep everything a Contacts holds (force limits, soft fingers)."""

import json

import numpy as np
import pytest

import poise
from poise.scenes import parse_scene, scene_to_dict

TRIPOD = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]


def test_force_limits_and_soft_fingers_survive_a_scene_file(tmp_path):
    c = poise.Contacts(TRIPOD, [[0, 0, 1]] * 3, [0.5, 0.6, 0.7], name="limited",
                       max_normal_force=[0.6, np.inf, 0.8], torsional=[0.0, 0.02, 0.01])
    path = tmp_path / "limited.json"
    path.write_text(json.dumps(scene_to_dict(c)))
    back = poise.load_scene(path)
    assert np.array_equal(back.points, c.points) and np.array_equal(back.mu, c.mu)
    assert np.array_equal(back.max_normal_force, c.max_normal_force)
    assert np.array_equal(back.torsional, c.torsional)


def test_scene_force_limit_gives_the_closed_form_region(tmp_path):
    # flat ground, equal heights: the normal forces are the CoM's barycentric weights, so the
    # limit t = 0.6 on every contact cuts three corner triangles of area (1 - t)^2 A off A
    data = {"name": "flat-limited", "mu": 0.5,
            "contacts": [{"position": p, "normal": [0, 0, 1], "max_normal_force": 0.6} for p in TRIPOD]}
    c = parse_scene(json.loads(json.dumps(data)))
    r = poise.region(c, tol=1e-8)
    expected = 0.5 * (1 - 3 * 0.4 ** 2)
    assert r.area <= expected * (1 + 1e-9) and r.area_outer >= expected * (1 - 1e-9)
    assert abs(r.area - expected) <= 1e-6 * expected
    # a point contact scene is unchanged: no extra keys written, none required
    plain = scene_to_dict(poise.Contacts(TRIPOD, [[0, 0, 1]] * 3, 0.5))
    assert all(set(entry) == {"position", "normal", "mu"} for entry in plain["contacts"])
    assert parse_scene(plain).max_normal_force is None and parse_scene(plain).torsional is None


def test_scene_extra_must_be_a_number():
    data = {"mu": 0.5, "contacts": [{"position": p, "normal": [0, 0, 1], "torsional": "soft"} for p in TRIPOD]}
    with pytest.raises(poise.InputError, match=r"contacts\[0\]\.torsional must be a number"):
        parse_scene(data, source="s.json")
