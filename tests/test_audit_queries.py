"""Audit: the region queries (margin, nearest, center) on stances outside the usual tests."""

import numpy as np
import pytest

import poise


def _box_chimney() -> poise.Contacts:
    """Eight wall contacts, two heights, on the four walls of a square shaft (mu = 1): the body can
    squeeze itself and hold any torque, so every CoM position is feasible."""
    pts, nor = [], []
    for z in (0.0, 1.0):
        for (x, y), (nx, ny) in (((1, 0), (-1, 0)), ((-1, 0), (1, 0)), ((0, 1), (0, -1)), ((0, -1), (0, 1))):
            pts.append([x, y, z])
            nor.append([nx, ny, 0.0])
    return poise.Contacts(pts, nor, 1.0)


def test_whole_plane_region_has_no_nearest_boundary_point():
    c = _box_chimney()
    r = poise.region(c)
    # independent check that the region is the whole plane: far CoMs in every direction balance
    far = 50.0 * np.column_stack([np.cos(np.arange(8) * np.pi / 4), np.sin(np.arange(8) * np.pi / 4)])
    assert np.asarray(poise.equilibrium(c, far).feasible).all()
    assert r.status == "unbounded"
    assert np.isposinf(r.margin([[0.0, 0.0], [3.0, -2.0]])).all()
    with pytest.raises(poise.InputError, match="no boundary"):
        r.nearest([0.0, 0.0])
