"""The witness polish at the region's boundary (poise._witness): boundary CoMs that the regions
certify are feasible in poise.equilibrium too, and the polish never makes an infeasible CoM
feasible."""

import numpy as np
import pytest

import poise
from poise._witness import polish_witness
from poise.equilibrium import FEASIBILITY_TOL, _residuals
from poise.testing import random_tame_tripod, random_wide_stance


def _cone_margin(c, f):
    fn = np.einsum("kj,kj->k", f, c.normals)
    ft = np.hypot(np.einsum("kj,kj->k", f, c.tangent_s), np.einsum("kj,kj->k", f, c.tangent_t))
    return c.mu * fn - ft


# (seed, k) of random_wide_stance whose numeric region at tol 1e-2 has an inner vertex that the
# interior-point answer balanced only to 2-6e-9 (found by a scan of seeds 0..299, k = 3..8), and two
# ordinary ones
@pytest.mark.parametrize("seed,k", [(184, 6), (202, 5), (7, 3), (11, 8)])
def test_numeric_inner_vertices_pass_the_equilibrium_test(seed, k):
    c = random_wide_stance(np.random.default_rng(seed), k)
    r = poise.region(c, method="numeric", tol=1e-2)
    assert len(r.inner) >= 3
    e = poise.equilibrium(c, r.inner)
    assert e.feasible.all(), np.flatnonzero(~e.feasible)
    for key in ("force", "cone"):
        assert (e.residual[key] <= FEASIBILITY_TOL * np.maximum(1.0, np.abs(e.forces).max(axis=(1, 2)))).all()


def test_polish_puts_perturbed_boundary_forces_back_on_balance_and_cones():
    # the analytic boundary's forces are exact support witnesses (eq. 1 to 1e-12); perturbed by 1e-9
    # they fail the acceptance test, polished they pass it, and stay close to where they were
    rng = np.random.default_rng(5)
    n_done = 0
    for _ in range(6):
        c = random_tame_tripod(rng, size=0.4)
        r = poise.region(c, method="analytic", tol=1e-3)
        for piece in r.pieces:
            for xy, f in zip(piece.points[:: max(1, len(piece.points) // 3)], piece.forces[:: max(1, len(piece.points) // 3)]):
                noisy = f + 3e-9 * rng.standard_normal(f.shape)
                g = polish_witness(c, noisy, xy)
                assert g is not None
                res = _residuals(c, g, xy, 1.0)
                assert res["force"] <= 1e-12 and res["torque"] <= 1e-12 * c.scale
                assert (_cone_margin(c, g) >= -1e-12).all()
                assert np.abs(g - f).max() <= 1e-6
                n_done += 1
    assert n_done >= 20


@pytest.mark.parametrize("seed,k", [(202, 5), (3, 4), (19, 6)])
def test_polish_never_balances_a_com_outside_the_certified_outer_polygon(seed, k):
    # each outer edge is a certified upper bound (duality): a CoM beyond it by 1e-6 of the stance's
    # size has no balancing forces, so neither the polish (from the nearest vertex's witness, or from
    # the solver's forces) nor the test may find any
    c = random_wide_stance(np.random.default_rng(seed), k)
    r = poise.region(c, method="numeric", tol=1e-2)
    outer = r.outer
    edge = np.roll(outer, -1, axis=0) - outer
    normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1)
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    ccw = np.sign(np.sum(outer[:, 0] * np.roll(outer[:, 1], -1) - np.roll(outer[:, 0], -1) * outer[:, 1]))
    normal *= ccw  # outward for a counter-clockwise polygon
    beyond = 0.5 * (outer + np.roll(outer, -1, axis=0)) + 1e-6 * c.scale * normal
    assert not r.contains(beyond, polygon="outer").any()
    witness = poise.equilibrium(c, r.inner)
    for x in beyond:
        near = int(np.argmin(np.linalg.norm(r.inner - x, axis=1)))
        assert polish_witness(c, witness.forces[near], x) is None
    assert not poise.equilibrium(c, beyond).feasible.any()


def test_polish_refuses_bad_shapes_and_nan():
    c = random_tame_tripod(np.random.default_rng(1))
    assert polish_witness(c, np.zeros((2, 3)), [0.0, 0.0]) is None
    assert polish_witness(c, np.full((3, 3), np.nan), [0.0, 0.0]) is None


def _moved(c, size, offset):
    """The stance scaled to ``size`` [m] and moved by ``offset`` (3,) [m]."""
    p = (c.points - c.points.mean(axis=0)) * (size / c.scale) + offset
    return poise.Contacts(p, c.normals, c.mu)


@pytest.mark.parametrize("seed,k,size,dist", [(0, 4, 0.033, 3.8e4), (1, 8, 0.13, 2e5), (4, 3, 6.0, 8e5), (3, 6, 0.05, 8e5)])
def test_inner_vertices_pass_far_from_the_origin(seed, k, size, dist):
    # small stances tens to hundreds of km from the origin (the fuzz's distribution): Clarabel's
    # least-norm program called boundary CoMs "infeasible" within its tolerance there, while the
    # friction-reserve program and the region's witnesses balance them to 1e-11
    rng = np.random.default_rng(seed)
    az = rng.uniform(0, 2 * np.pi)
    c = _moved(random_wide_stance(rng, k), size, [dist * np.cos(az), dist * np.sin(az), 10.0])
    r = poise.region(c, method="numeric", tol=1e-4)
    assert r.status == "bounded"
    e = poise.equilibrium(c, r.inner)
    assert e.feasible.all(), f"{(~e.feasible).sum()} of {len(r.inner)} rejected"
    # and 1e-6 of the size beyond the outer polygon, nothing balances
    outer = r.outer
    edge = np.roll(outer, -1, axis=0) - outer
    normal = np.stack([edge[:, 1], -edge[:, 0]], axis=1) / np.linalg.norm(edge, axis=1)[:, None]
    beyond = 0.5 * (outer + np.roll(outer, -1, axis=0)) + 1e-6 * c.scale * normal
    assert not r.contains(beyond, polygon="outer").any()
    assert not poise.equilibrium(c, beyond).feasible.any()


@pytest.mark.parametrize("seed,k,size,dist", [(0, 4, 0.06, 1.1e5), (1, 6, 2.0, 6.7e4), (2, 6, 0.05, 4.4e5)])
def test_collinear_stance_far_from_the_origin(seed, k, size, dist):
    # contacts on one line, far away: their coordinates' rounding leaves them off the line by about
    # 1e-10 of their size, which made the point test keep the torque about the line as a sixth
    # independent balance row and reject the region's own (degenerate) vertices
    rng = np.random.default_rng(seed)
    u = np.array([rng.normal(), rng.normal(), 0.2])
    u /= np.linalg.norm(u)
    tilt, az = rng.uniform(0, 0.5, k), rng.uniform(0, 2 * np.pi, k)
    normals = np.column_stack([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)])
    off = rng.uniform(0, 2 * np.pi)
    points = np.outer(np.linspace(-0.5, 0.5, k), u) * size + [dist * np.cos(off), dist * np.sin(off), 0.0]
    c = poise.Contacts(points, normals, rng.uniform(0.3, 1.0, k))
    r = poise.region(c, method="numeric", tol=1e-4)
    assert r.status == "degenerate" and len(r.inner) >= 1
    assert poise.equilibrium(c, r.inner).feasible.all()
    # off the contacts' line by 1e-6 of the size, nothing balances (no torque about the line)
    side = np.array([-u[1], u[0]]) / np.hypot(u[0], u[1])
    assert not poise.equilibrium(c, r.inner + 1e-6 * size * side).feasible.any()
