"""``required_friction`` is exactly 0 where normal forces alone balance, on the general route too.

Stances the dedicated route does not model (k < 3, collinear contacts, force limits, soft fingers)
are bisected with Clarabel point tests, and a trial factor below ``MIN_MU / mu`` is undecided: on a
flat tripod with ``max_normal_force=0.5`` at the CoM (0.3, 0.3), on one flat contact under the CoM,
on two flat contacts with the CoM between them, ``required_friction`` was ``3.7e-9`` (the last
decided trial), not the documented 0.
"""

from __future__ import annotations

import numpy as np
import pytest

import poise

FLAT3 = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
UP = [[0, 0, 1]] * 3


def _barycentric(com):
    """Vertical forces on FLAT3 balancing the unit weight at ``com``: its barycentric coordinates."""
    x, y = com
    return np.array([1 - x - y, x, y])


CASES = [
    ("one contact under the CoM", poise.Contacts([[0, 0, 0]], [[0, 0, 1]], 0.5), [0.0, 0.0]),
    ("two contacts, CoM between", poise.Contacts([[0, 0, 0], [1, 0, 0]], UP[:2], 0.5), [0.3, 0.0]),
    ("three collinear", poise.Contacts([[0, 0, 0], [1, 0, 0], [2, 0, 0]], UP, 0.5), [1.5, 0.0]),
    ("flat, force limits", poise.Contacts(FLAT3, UP, 0.5, max_normal_force=0.5), [0.3, 0.3]),
    ("flat, soft fingers", poise.Contacts(FLAT3, UP, 0.5, torsional=0.01), [0.3, 0.3]),
]


@pytest.mark.parametrize("name, contacts, com", CASES, ids=[c[0] for c in CASES])
def test_zero_where_normal_forces_balance(name, contacts, com):
    if contacts.k == 3 and not contacts.is_collinear:
        lam = _barycentric(com)  # the independent frictionless witness
        limit = np.inf if contacts.max_normal_force is None else contacts.max_normal_force
        assert (lam >= 0).all() and (lam <= limit).all()
    lo, hi = poise.required_friction(contacts, com, bounds=True)
    assert lo == 0.0 and hi == 0.0
    assert poise.equilibrium(contacts.with_mu(contacts.mu * 1e-6), com).feasible


def test_not_zero_where_friction_is_needed():
    # one contact tilted by atan(0.3) under the CoM: the force must be vertical, so s* mu = 0.3
    c = poise.Contacts([[0, 0, 0]], [[0.3, 0, 1]], 0.5)
    assert float(poise.required_friction(c, [0.0, 0.0])) == pytest.approx(0.6, rel=1e-6)
    # flat with limits 0.5 at (0.05, 0.05): contact 0 would carry 0.9 > 0.5, and friction on flat
    # ground cannot shift the vertical forces' moments: no friction suffices
    lim = poise.Contacts(FLAT3, UP, 0.5, max_normal_force=0.5)
    assert _barycentric([0.05, 0.05])[0] > 0.5
    assert poise.required_friction(lim, [0.05, 0.05]) == np.inf
    # flat with limits 0.5 just inside the limit's line (contact 0 at 0.45): s* = 0
    assert poise.required_friction(lim, [0.3, 0.25]) == 0.0
