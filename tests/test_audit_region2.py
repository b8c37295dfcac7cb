"""Audit (round 2): poise.region on stances outside the usual draws; failures in files the audit
does not own are strict xfails with the reason."""

import warnings

import numpy as np
import pytest

import poise

# Three contacts of a 1.3 cm stance, two of them stacked vertically 4.9 mm apart (the same xy to
# 2e-9 m; a seeded draw of the audit's generator, "a duplicate a hair apart").
STACKED_POINTS = [[0.006136599775458618, -0.0012610430596412738, 0.00047550941074422275],
                  [0.006136598816335496, -0.0012610449684885567, 0.005376159614075389],
                  [-0.006852332679150632, -0.002491905350976179, 0.0035274507086621295]]
STACKED_NORMALS = [[-0.005576051668164422, 0.10011427054103562, 0.9949603210590011],
                   [-0.36204700096821557, 0.7371349732040183, 0.5705733961283441],
                   [-0.16099668947147017, 0.915920737541602, 0.367653734539002]]
STACKED_MU = [0.7871298709195191, 0.8681883167147687, 1.230113957864903]


@pytest.mark.xfail(strict=True, raises=ValueError,
                   reason="oracle / projection (not the audit's files): one support point the oracle returns "
                          "on this stance fails poise.equilibrium and lies 0.010 (normalized) beyond another "
                          "direction's certified bound, so the inner polygon's mean is outside a half-plane and "
                          "_polygon.intersect_halfplanes raises a bare ValueError out of project()")
def test_region_of_a_vertically_stacked_pair_is_computed_and_certified():
    c = poise.Contacts(STACKED_POINTS, STACKED_NORMALS, STACKED_MU)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", poise.PoiseWarning)
        r = poise.region(c, method="numeric")
    # what a fix must give: the inner vertices (a hair inside) balance by the point test, and the
    # outer vertices (a hair outside) do not
    centre = r.inner.mean(axis=0)
    inner = r.inner + 1e-6 * (centre - r.inner)
    outer = r.outer + 1e-3 * (r.outer - centre)
    assert np.asarray(poise.equilibrium(c, inner).feasible).all()
    assert not np.asarray(poise.equilibrium(c, outer).feasible).any()
