"""Audit: Contacts' validation at the edges of the input ranges."""

import numpy as np
import pytest

import poise

TRIPOD = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]


@pytest.mark.parametrize("mu", [1e-300, 1e-100, 1e-12, 1e12, 1e155, 1e300])
@pytest.mark.parametrize("normals", [[[0, 0, 1]] * 3, [[0.3, 0.1, 1], [-0.2, 0.3, 1], [0.1, -0.3, 1]]])
def test_friction_beyond_the_solvers_range_is_refused(mu, normals):
    # these raised ZeroDivisionError (boundary/ssi.py, mu <= 1e-100) or OverflowError
    # (boundary/planar.py, mu >= 1e155) from poise.region, or SolverError, or (mu = 1e-12 on a
    # tilted quadruped) a "degenerate" region whose vertices poise.equilibrium rejects
    with pytest.raises(poise.InputError, match=r"mu\[0\]"):
        poise.Contacts(TRIPOD, normals, mu)


@pytest.mark.parametrize("mu", [1e-6, 1e6])
def test_friction_at_the_ends_of_the_range_gives_consistent_regions(mu):
    # flat ground: the region is the support polygon whatever mu (the tripod rule), and its
    # vertices pass the exact point test
    c = poise.Contacts(TRIPOD, [[0, 0, 1]] * 3, mu)
    r = poise.region(c)
    assert r.status == "bounded"
    assert abs(r.area - 0.5) <= 1e-6 * 0.5
    assert np.asarray(poise.equilibrium(c, r.inner).feasible).all()


@pytest.mark.parametrize("order", [[0, 1, 2, 9], [0, 1], [0, 0, 1, 2], [0.0, 1.0, 2.0, 3.0], [-1, 0, 1, 2]])
def test_permuted_needs_a_permutation(order):
    # [0, 1, 2, 9] raised numpy's IndexError; [0, 1] silently dropped two contacts; -1 wrapped around
    c = poise.scene("quadruped-rough")
    with pytest.raises(poise.InputError, match="permutation of 0..3"):
        c.permuted(order)


def test_permuted_relabels_every_contact():
    c = poise.scene("quadruped-rough")
    p = c.permuted([2, 0, 3, 1])
    assert np.array_equal(p.points, c.points[[2, 0, 3, 1]]) and np.array_equal(p.mu, c.mu[[2, 0, 3, 1]])
