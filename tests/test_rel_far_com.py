"""Point tests and required friction at CoMs very far from the contacts (1e9..1e300 m).

The cones are closed under positive scaling, so a far CoM's balance right-hand side can be divided
by its size before it is solved (``equilibrium.far_factors``); unscaled, the dual solver squared it
past the largest double and Clarabel failed. Seen on ``chimney`` (unbounded region): at a CoM
1e100 m up the chimney ``equilibrium`` raised ``SolverError`` (``POISE_NUMBA=0``), at 1e300 m it
said infeasible and ``required_friction`` 0; at 1e9 m ``required_friction`` was 0.323 instead of
0.1202. On ``paper-experiment`` ``required_friction`` at (1e300, 0) was 0 for a CoM no friction
holds.
"""

from __future__ import annotations

import numpy as np
import pytest

import poise

FAR = [1e9, 1e100, 1e160, 1e300]


def _recession_s_star(c):
    """``s*`` far up the chimney by an independent computation: the limit of the required friction
    along the recession direction, from HiGHS on inscribed / circumscribed pyramids at a moderate
    distance (10 m, where every route is well conditioned), bisected to 1e-3 relative."""
    from scipy.optimize import linprog

    def feasible(s, m, outer, com):
        cols = []
        ctr = c.points.mean(axis=0)
        for i in range(c.k):
            n, ts, tt = c.normals[i], c.tangent_s[i], c.tangent_t[i]
            mm = s * c.mu[i] / (np.cos(np.pi / m) if outer else 1.0)
            for ph in np.arange(m) * 2 * np.pi / m:
                g = n + mm * (np.cos(ph) * ts + np.sin(ph) * tt)
                cols.append(np.concatenate([g, np.cross(c.points[i] - ctr, g)]))
        a = np.array(cols).T
        b = np.concatenate([[0, 0, 1.0], np.cross(np.r_[com - ctr[:2], 0.0], [0, 0, 1.0])])
        return linprog(np.zeros(a.shape[1]), A_eq=a, b_eq=b, bounds=(0, None), method="highs").status == 0

    com = np.array([0.0, 10.0])
    lo, hi = 0.0, 1.0
    while hi - lo > 1e-4:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid, 256, False, com) else (mid, hi)
    return hi, com, feasible


def test_chimney_far_up_is_feasible_with_balancing_forces():
    c = poise.scene("chimney")
    for y in FAR:
        com = np.array([0.0, y])
        one = poise.equilibrium(c, com)
        many = poise.equilibrium(c, np.array([com, com]))
        stances = poise.equilibrium_many([c, c], np.array([com, [0.0, 0.1]]))
        assert one.feasible and many.feasible.all() and stances.feasible.all(), y
        assert stances.route[0] == "dual"  # (decided by the scaled dual, not left to Clarabel)
        f = one.forces
        # the witness balances the weight (eq. 1) to rounding relative to its size, inside the cones
        big = np.abs(f).max()
        assert np.isfinite(big)
        assert np.abs(f.sum(axis=0) - [0, 0, 1.0]).max() <= 1e-9 * big
        fs = f / big  # (the squares of 1e160 N overflow)
        local_n = np.einsum("ki,ki->k", fs, c.normals)
        local_t = np.linalg.norm(fs - local_n[:, None] * c.normals, axis=1)
        assert (local_t <= c.mu * local_n * (1 + 1e-9) + 1e-12).all()


def test_chimney_far_up_required_friction_is_the_recession_limit():
    c = poise.scene("chimney")
    s_ref, _, _ = _recession_s_star(c)
    for y in FAR:
        s = float(poise.required_friction(c, [0.0, y]))
        assert abs(s - s_ref) <= 2e-3 * s_ref, (y, s, s_ref)
        assert poise.equilibrium(c, [0.0, y]).feasible == (s <= 1)


@pytest.mark.parametrize("x", FAR)
def test_far_from_a_bounded_region_is_infeasible_everywhere(x):
    c = poise.scene("paper-experiment")
    r = poise.region(c)
    assert r.status == "bounded" and np.abs(r.outer).max() < 1.0  # so a CoM at x >= 1e9 m is outside
    assert not poise.equilibrium(c, [x, 0.0]).feasible
    assert not poise.equilibrium(c, [[x, 0.0], [0.0, -x]]).feasible.any()
    assert poise.required_friction(c, [x, 0.0]) == np.inf
    soft = poise.Contacts(c.points, c.normals, c.mu, torsional=0.01)
    assert not poise.equilibrium(soft, [x, 0.0]).feasible
    limited = poise.Contacts(c.points, c.normals, c.mu, max_normal_force=10.0)
    assert not poise.equilibrium(limited, [x, 0.0]).feasible
    assert not poise.equilibrium_many([c, limited], [[x, 0.0], [x, 0.0]]).feasible.any()


def test_force_limit_reach_is_a_true_bound():
    """Just inside the torque reach of the force limits a point test still runs the solvers (the
    pre-check must not reject feasible CoMs): a CoM of a limited stance inside its region."""
    c = poise.scene("paper-experiment")
    limited = poise.Contacts(c.points, c.normals, c.mu, max_normal_force=0.6)
    r = poise.region(limited)
    xy, rad = r.center()
    assert rad > 0
    assert poise.equilibrium(limited, xy).feasible


def test_soft_fingers_far_up_the_chimney():
    """The general route (soft fingers) far up the chimney: the collinearity pre-check squared the
    right-hand side (inf beyond 1e154 m) and called every such CoM off the balance rows' range,
    so infeasible; torsion only adds torques, so what plain contacts hold, soft fingers hold."""
    c = poise.scene("chimney")
    soft = poise.Contacts(c.points, c.normals, c.mu, torsional=0.01)
    for y in FAR:
        assert poise.equilibrium(c, [0.0, y]).feasible
        assert poise.equilibrium(soft, [0.0, y]).feasible, y
