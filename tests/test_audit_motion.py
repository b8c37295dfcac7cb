"""Audit: the onset twist (poise.onset_twist) on the support points regions return."""

import numpy as np
import pytest

import poise


@pytest.mark.parametrize("normal", [[0, 0, 1], [0.3, 0.0, 1.0]])
def test_single_contact_support_point_gives_an_open_twist(normal):
    # a one-contact region is a point whose support point has direction (0, 0): onset_twist raised
    # "direction must be a nonzero outward normal ..., got None" although no direction was given
    c = poise.Contacts([[0.0, 0.0, 0.0]], [normal], 0.5)
    r = poise.region(c)
    assert r.status == "degenerate" and len(r.vertices) == 1
    v = r.vertices[0]
    assert not np.asarray(v.direction).any()
    tw = poise.onset_twist(c, v)
    # one rolling contact fixes a point of the body only: every rotation about it is a twist, so
    # the onset is not unique (independently: the rolling condition u_0 = 0 is 3 equations in 6)
    assert tw.active == {"lift": [], "roll": [0], "slide": []}
    assert tw.status == "ambiguous" and tw.twist is None
