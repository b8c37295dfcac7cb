"""Stances far from the origin: ``Region.converged`` holds for the world polygons the user is given.

Far from the origin, double-precision world coordinates are coarse (1.2e-10 m apart at 880 km): the
certified gap, reached in the normalized frame, can be smaller than the gap of the rounded world
polygons. Before, such regions said ``converged=True`` with ``Region.gap`` up to 9 times ``tol``
(9 of 80 regions below; one took 79,407 conic solves to refine below what the coordinates can show).
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

import poise
from poise.errors import PoiseWarning
from poise.testing import random_wide_stance


def _far_stance(i: int) -> poise.Contacts:
    # 3-10 cm stances about 1e6 m from the origin (uniform by area in the disc of that radius)
    return random_wide_stance(np.random.default_rng([77, i]), 3 + i % 4, side_range=(0.03, 0.1), max_offset=1e6)


def _region(c, tol):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = poise.region(c, method="numeric", tol=tol)
    return r, [str(w.message) for w in caught if issubclass(w.category, PoiseWarning)]


@pytest.mark.parametrize("tol", [1e-7, 1e-9])
def test_converged_means_the_world_polygons_reached_tol(tol):
    seen = 0
    for i in range(24):
        r, said = _region(_far_stance(i), tol)
        if r.status == "empty":
            continue
        seen += 1
        gap = (abs(poise._polygon.area(r.outer)) - abs(poise._polygon.area(r.inner))) / abs(poise._polygon.area(r.inner))
        assert gap == pytest.approx(r.gap, rel=1e-12, abs=1e-300)  # Region.gap is the given polygons' gap
        if r.converged:
            assert r.gap <= tol * (1 + 1e-9), (i, r.gap)
        else:
            assert any(f"did not reach tol={tol:g}" in m for m in said), (i, said)
    assert seen >= 12


def test_a_tol_below_the_coordinates_resolution_is_said_first_and_not_chased():
    # the stance, moved 9e5 m out, then back to the origin
    c = _far_stance(26)
    center = c.points.mean(axis=0)
    near = c.transformed(translation=-center)
    far = near.transformed(translation=(9e5, 0.0, 0.0))
    r, said = _region(far, 1e-10)
    floors = [re.search(r"refining to tol=(\S+) instead", m) for m in said if "from the origin" in m]
    assert floors and floors[0], said
    floor = float(floors[0].group(1))
    assert floor > 1e-10
    assert not r.converged and r.gap > 1e-10
    assert r.gap <= 3 * floor  # refined to about the floor it announced
    # near the origin the same stance has no such floor (whatever else it says of tol 1e-10)
    r0, said0 = _region(near, 1e-10)
    assert not any("refining to" in m and "from the origin" in m for m in said0), said0
    assert r0.gap < r.gap
    # the far region is the near one moved, to within the coordinates' resolution
    assert np.abs(r.area - r0.area) <= 3 * floor * r0.area


def test_analytic_converged_means_its_hausdorff_bound_holds_in_world_coordinates():
    # The analytic boundary's bound: the Hausdorff distance of inner and outer is at most tol times
    # the region's size. Its points are rounded to world coordinates; 1e6 m out that adds up to
    # about 1e-9 of a 5 cm region, and the bound failed (1.07 x at tol 1e-7) with converged=True.
    from poise.batch import hausdorff_nested
    from poise.testing import random_wide_tripod

    said_far = 0
    for i in range(30):
        far = random_wide_tripod(np.random.default_rng([78, i]), side_range=(0.03, 0.1), max_offset=1e6)
        near = far.transformed(translation=-far.points.mean(axis=0))
        for c, is_far in ((far, True), (near, False)):
            for tol in (1e-7, 1e-9):
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    r = poise.region(c, method="analytic", tol=tol)
                said = [str(w.message) for w in caught if issubclass(w.category, PoiseWarning)]
                if r.status != "bounded":
                    continue
                inner, outer = np.asarray(r.inner), np.asarray(r.outer)
                size = np.ptp(inner, axis=0).max()
                if r.converged:
                    assert hausdorff_nested(inner, outer) <= tol * size, (i, is_far, tol)
                    assert not said
                else:
                    assert is_far and any("world coordinates" in m for m in said), (i, is_far, tol, said)
                    said_far += 1
    assert said_far >= 10  # (the check is exercised)
