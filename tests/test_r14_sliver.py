"""What tests/test_audit_region.py's strict xfail sees (round 14 audit): on its 11-contact stance
the uncertified region is a sliver about 5e-7 m wide and 110 m long (1.9e-9 of the 65.6 m stance
size). Pushing an outer vertex 1e-4 of the size away from the centre moves it almost along the
sliver, so the CoMs ``poise.equilibrium`` accepts there are outside the outer polygon by only
5e-11..1.4e-10 m (about 2e-12 of the size): within the documented accuracy of uncertified lines
(the solver's dual bounds, about 1e-10 normalized), not a wrong answer. Their witnesses are checked
here independently (eq. 1 and the cones, eq. 2)."""

import warnings

import numpy as np

import poise
from poise._polygon import distance_to_polygon
from poise.equilibrium import FEASIBILITY_TOL
from test_audit_region import LINE_MU, LINE_NORMALS, LINE_POINTS


def test_accepted_comx_beyond_the_sliver_outer_polygon_are_within_its_accuracy():
    c = poise.Contacts(LINE_POINTS, LINE_NORMALS, LINE_MU)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", poise.PoiseWarning)
        r = poise.region(c)
    assert not r.certified
    centre = r.inner.mean(axis=0)
    push = (r.outer - centre) / np.linalg.norm(r.outer - centre, axis=1, keepdims=True)
    beyond = r.outer + push * 1e-4 * c.scale
    e = poise.equilibrium(c, beyond)
    p0 = c.points.mean(axis=0)
    # the point test's acceptance (poise.FEASIBILITY_TOL, relative to the weight; torques also the
    # rounding of the coordinates), doubled for this check's own rounding: the witnesses' residuals
    # land anywhere below it, by machine and library versions (1.1e-9 of cone excess on Python
    # 3.13's newest wheels, 1e-10 here)
    tol = 2 * FEASIBILITY_TOL
    far = np.finfo(float).eps * float(np.abs(p0).max())
    for j in np.flatnonzero(e.feasible):
        f, q = e.forces[j], beyond[j]
        big = max(1.0, float(np.abs(f).max()))
        # the witness, checked here: forces and torques (about the centroid) balance, cones hold
        assert np.abs(f.sum(axis=0) - [0, 0, 1]).max() <= tol * big
        tau = np.cross(c.points - p0, f).sum(axis=0) - np.cross(np.r_[q - p0[:2], 0.0], [0, 0, 1])
        assert np.abs(tau).max() <= (tol * c.scale + far) * big
        fn = (f * c.normals).sum(axis=1)
        ft = np.hypot((f * c.tangent_s).sum(axis=1), (f * c.tangent_t).sum(axis=1))
        # a force's cone residual is its distance to the cone
        assert ((ft - c.mu * fn) / np.sqrt(1 + c.mu**2)).max() <= tol * big
        # so the outer polygon misses an accepted CoM, but only by the uncertified lines' accuracy
        # (about 1e-10 normalized) plus what the point test accepts outside the region (about
        # FEASIBILITY_TOL of the size): measured 2e-12 of the size
        assert distance_to_polygon(r.outer, q[None])[0] <= (1e-10 + FEASIBILITY_TOL) * c.scale
