"""Bad inputs to the stance helpers, and margins of CoMs far beyond the double range's square root.

``poise.support_polygon("x")`` (and ``base_plane``, ``tame_margins``, ``is_tame``, ``quasi_flat``,
the two Prop. 3.1 helpers) raised ``AttributeError: 'str' object has no attribute 'points'``; they
now raise :class:`poise.InputError` naming what they need. ``Region.margin`` of a CoM at
(1e155, 5e154) on paper-experiment was ``-inf`` (its squared distance overflowed).
"""

from __future__ import annotations

import numpy as np
import pytest

import poise
from poise import _polygon

HELPERS = ["support_polygon", "base_plane", "tame_margins", "is_tame", "quasi_flat",
           "region_inside_support_polygon", "support_polygon_inside_region"]


@pytest.mark.parametrize("name", HELPERS)
@pytest.mark.parametrize("bad", ["x", None, np.zeros((3, 3)), 3.0])
def test_stance_helpers_reject_non_contacts(name, bad):
    with pytest.raises(poise.InputError, match="poise.Contacts"):
        getattr(poise, name)(bad)


@pytest.mark.parametrize("name", HELPERS)
def test_stance_helpers_still_answer_contacts(name):
    getattr(poise, name)(poise.scene("paper-experiment"))


@pytest.mark.parametrize("scene", ["paper-experiment", "quadruped-rough"])
@pytest.mark.parametrize("x", [1e155, 1e200, 1e300])
def test_margin_of_a_huge_point_is_its_distance(scene, x):
    r = poise.region(poise.scene(scene))
    p = np.array([x, -0.5 * x])
    # independent: the distance to the nearest outer/inner vertex is within the region's size of |p|
    # (the polygon is a speck at this distance), computed without squaring
    size = float(np.abs(r.outer).max())
    expect = float(np.hypot(*(p / x))) * x
    m = float(r.margin(p))
    lo, hi = r.margin_bounds(p)
    assert np.isfinite(m) and np.isfinite(lo) and np.isfinite(hi)
    for v in (m, float(lo), float(hi)):
        assert -expect - 2 * size <= v <= -expect + 2 * size + 1e-12 * expect
    # and the ordinary points of the same call keep their ordinary margins
    inside = r.inner.mean(axis=0)
    both = r.margin([inside, p])
    assert both[0] == pytest.approx(float(_polygon.signed_distance(r.inner, inside[None])[0]), abs=1e-12)
    assert both[0] > 0 and both[1] < 0
