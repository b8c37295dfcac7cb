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


def test_cone_distance_against_the_nearest_point_on_sampled_cone_rays():
    from poise._conic import cone_distance

    rng = np.random.default_rng(0)
    phi = np.linspace(0, 2 * np.pi, 20001)
    for _ in range(300):
        mu = float(np.exp(rng.uniform(np.log(0.005), np.log(5.0))))
        f = rng.normal(size=3) * np.exp(rng.uniform(-10, 0))
        tan, fn = float(np.hypot(f[0], f[1])), float(f[2])
        # the cone is the union of the rays r(phi) = (mu cos, mu sin, 1); distance to a ray: to
        # its nearest point lambda r, lambda >= 0
        rays = np.stack([mu * np.cos(phi), mu * np.sin(phi), np.ones_like(phi)], axis=1)
        lam = np.maximum(rays @ f, 0.0) / (rays * rays).sum(axis=1)
        brute = np.linalg.norm(f - lam[:, None] * rays, axis=1).min()
        if tan <= mu * fn:
            brute = 0.0
        got = float(cone_distance(np.array(tan), np.array(fn), mu))
        assert abs(got - brute) <= 1e-6 * np.linalg.norm(f) + 1e-300


# two thin stances of the fuzz (seed 5, stances 1155 and 1930), with contacts of mu 0.01-0.04: the
# point test accepted CoMs 1e-6 of the region's span beyond its certified outer polygon with a
# normal force of -3e-8 (pulling), which the old cone residual |f_t| - mu f_n counted as 7e-10
_THIN = [
    dict(points=[[1.2753414930967593, 0.6527552424670781, -0.6633086778990585], [1.054696193015289, 0.5825481861707036, -0.6536535600658759],
                 [1.116025840224488, 0.46662675976876455, -0.6374898333696087], [1.0463911673823685, 0.6030877001875565, -0.6363514506274409],
                 [1.2448393818036887, 0.609353486780142, -0.6579715488861282], [1.0846169313416352, 0.47652495603011424, -0.7496585920479958],
                 [1.2887102419850152, 0.5197984105672647, -0.6625055287306179]],
         normals=[[-0.17257800515665292, -0.05396522659014363, 0.9835164393416232], [0.6530171732188179, 0.19269235014803274, 0.7324194356212376],
                  [0.38410037853172274, 0.3776141465842188, 0.8425404770758849], [-0.8965707021411645, -0.2522063696721837, 0.36407818275595294],
                  [0.09184876662520197, 0.8746510629986959, 0.475971976133764], [0.5929128129587344, 0.5189845259590068, 0.6157186516944778],
                  [0.659162870622103, 0.5032353545631815, 0.5588009376431808]],
         mu=[0.018762693214932534, 0.1603564461700735, 0.025809331516194783, 0.693203833668535, 0.0322429011486075,
             0.41113898111508856, 0.04274842652059014]),
    dict(points=[[-0.025822123953147327, 0.004115782506728775, 0.023586947613987257], [-0.03524259020933453, -0.00037222128177531624, 0.04943851561850987],
                 [0.060413759779932776, -0.0050575962206413526, 0.006235320772713399], [0.0358311805902355, -0.08077537425546909, 0.05161331087477548],
                 [-0.08137744843918265, -0.011679782946388963, 0.0034800856784539154]],
         normals=[[0.19758735807637723, 0.2480471848887677, 0.9483837988900671], [-0.25502691990642, -0.045625044561316594, 0.9658569383877834],
                  [-0.9015227800126479, -0.22468780398807398, 0.3698270783180753], [-0.522433493877805, -0.5232064359331916, 0.6732891428448231],
                  [-0.8585205529386888, 0.06597639681244674, 0.508517035354269]],
         mu=[0.010665941405084084, 1.6230611261026568, 0.01651289850864033, 0.01080236033792368, 0.012364828585964572]),
]


@pytest.mark.parametrize("j", range(len(_THIN)))
def test_no_pulling_witness_beyond_the_outer_polygon(j):
    c = poise.Contacts(**_THIN[j])
    r = poise.region(c, method="numeric", tol=1e-4)
    assert r.status == "bounded"
    a, b = r.outer, np.roll(r.outer, -1, axis=0)
    e = b - a
    ln = np.linalg.norm(e, axis=1)
    keep = ln > 0
    normal = np.column_stack([e[keep, 1], -e[keep, 0]]) / ln[keep, None]
    span = float(np.ptp(r.outer, axis=0).max())
    beyond = 0.5 * (a[keep] + b[keep]) + normal * (1e-6 * span + 1e-7 * c.scale)
    assert not r.contains(beyond, polygon="outer").any()
    res = poise.equilibrium(c, beyond)
    assert not res.feasible.any(), np.flatnonzero(res.feasible)
    assert poise.equilibrium(c, r.inner).feasible.all()
