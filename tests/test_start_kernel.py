"""The compiled closed-form start (poise._start_kernel) against its numpy oracle
(poise._start.closed_form_start_numpy), and its answers against independent checks: the balance
equations in world coordinates, the Coulomb cones, Clarabel's support values."""

import numpy as np
import pytest

from poise import _start, _start_kernel
from poise._oracle import _ExactOracle, _oracle
from poise.contacts import Contacts
from poise.testing import random_stance, random_wide_stance, random_wide_tripod

kern = _start_kernel.kernel()
pytestmark = pytest.mark.skipif(kern is None, reason="numba unavailable or POISE_NUMBA=0")


def _rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


def _tilted(c, rng, max_tilt=0.6):
    """``c`` turned about a random horizontal axis by up to ``max_tilt`` [rad] (a slope)."""
    axis = np.array([*rng.normal(size=2), 0.0])
    axis /= np.linalg.norm(axis)
    a = rng.uniform(-max_tilt, max_tilt)
    kx = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    rot = np.eye(3) + np.sin(a) * kx + (1 - np.cos(a)) * kx @ kx
    return c.transformed(rot)


def _scaled(c, s, shift=(0.0, 0.0, 0.0)):
    return Contacts(c.points * s + np.asarray(shift), c.normals, c.mu)


def _cases():
    out = []
    for k in (3, 4, 5, 6, 8, 10, 12):
        for i in range(5):
            rng = np.random.default_rng([71, k, i])
            c = random_wide_tripod(rng) if k == 3 else random_wide_stance(rng, k)
            out.append((f"wide-k{k}-{i}", c))
            out.append((f"tilted-k{k}-{i}", _tilted(c, rng)))
            out.append((f"random-k{k}-{i}", random_stance(np.random.default_rng([72, k, i]), k)))
        rng = np.random.default_rng([73, k])
        c = random_wide_tripod(rng) if k == 3 else random_wide_stance(rng, k)
        out.append((f"far-k{k}", _scaled(c, 1.0, (1e5, -7e4, 30.0))))
        out.append((f"tiny-k{k}", _scaled(c, 1e-4)))
        out.append((f"huge-k{k}", _scaled(c, 1e4)))
        out.append((f"turned-k{k}", c.transformed(_rotation(rng) if k % 2 else np.eye(3), (3.0, -2.0, 1.0))))
    return out


CASES = _cases()


def _both(c):
    o = _ExactOracle(c)
    a = _start.closed_form_start_numpy(o)
    args = _start_kernel.kernel_args(c, o.model, _start.DUAL_MARGIN, _start.MU_SHRINK, _start.BOUND_SLACK,
                                     _start.BALANCE_TOL)
    return o, a, kern(*args)


@pytest.mark.parametrize("name,c", CASES, ids=[n for n, _ in CASES])
def test_the_kernel_gives_the_numpy_starts_answers(name, c):
    o, a, got = _both(c)
    n_e, edges, certified, theta, xy, up, local, forces, y, open_theta = got
    if a is None:
        assert n_e == 0
        return
    assert np.array_equal(edges, a.edges)
    # the certificates are decided at margins of 1e-12 (far from rounding on these stances): the same edges
    assert np.array_equal(certified, a.certified)
    assert theta.shape == a.theta.shape and local.shape == a.local.shape and forces.shape == a.forces.shape
    # the same formulas in the same order; only the last bits of the libm functions may differ
    for mine, ref in ((theta, a.theta), (xy, a.xy), (up, a.upper), (local, a.local), (forces, a.forces), (y, a.y),
                      (open_theta, a.open_theta)):
        assert np.allclose(mine, ref, rtol=0, atol=1e-12)


def test_the_sample_certifies_some_edges_and_leaves_others():
    n_cert = n_open = 0
    for _, c in CASES:
        _, _, got = _both(c)
        n_cert += int(got[2].sum())
        n_open += len(got[9])
    assert n_cert >= 100 and n_open >= 50


@pytest.mark.parametrize("name,c", CASES[::3], ids=[n for n, _ in CASES[::3]])
def test_the_kernels_witnesses_balance_inside_their_cones_and_bound_clarabel(name, c):
    o = _oracle(c, "exact", 16, solver="clarabel")
    s = _start.closed_form_start(o)  # (the kernel: loaded by conftest)
    if s is None:
        return
    size = max(1.0, float(np.abs(c.points).max()))
    xy_w = o.norm.xy_to_world(s.xy)
    for xy, f in zip(xy_w, s.forces):
        # eq. 1 in world coordinates, unit weight: sum f = e, sum x_i x f_i = (y, -x, 0)
        assert np.abs(f.sum(axis=0) - [0, 0, 1]).max() <= 1e-11
        tau = np.cross(c.points, f).sum(axis=0)
        assert np.abs(tau - [xy[1], -xy[0], 0.0]).max() <= 1e-11 * size
        fn = np.einsum("ij,ij->i", f, c.normals)
        ft = np.linalg.norm(f - fn[:, None] * c.normals, axis=1)
        assert (ft <= c.mu * fn + 1e-12).all() and (fn >= -1e-15).all()
    # the bounds are upper bounds of Clarabel's support values (weak duality), and the points reach them
    d = np.column_stack([np.cos(s.theta), np.sin(s.theta)])
    for th in np.unique(s.theta)[:4]:
        ans = o.query_many(np.array([[np.cos(th), np.sin(th)]]))
        if ans.status[0] != "optimal":
            continue
        val = float(np.array([np.cos(th), np.sin(th)]) @ ans.xy[0])
        rows = s.theta == th
        assert (s.upper[rows] >= val - 1e-8).all()
        assert (np.einsum("ij,ij->i", d[rows], s.xy[rows]) <= val + 1e-8).all()


def test_the_kernel_agrees_on_a_stance_without_area():
    line = Contacts([[0, 0, 0], [1, 0, 0.1], [2, 0, 0.2], [3, 0, 0.3]], [[0, 0, 1]] * 4, 0.5)
    o, a, got = _both(line)
    assert a is None and got[0] == 0
    assert _start.closed_form_start(o) is None


def test_the_hull_is_the_numpy_hull_on_ties_and_straight_runs():
    from poise import _polygon

    rng = np.random.default_rng(5)
    for _ in range(200):
        k = int(rng.integers(3, 14))
        pts = rng.integers(-3, 4, size=(k, 2)).astype(float)  # many ties and collinear runs
        if len(np.unique(pts, axis=0)) < k:
            continue
        ref = _polygon.hull_indices(pts)
        out, n = _start_kernel._hull_c(pts[:, 0].copy(), pts[:, 1].copy(), _start_kernel.HULL_EPS)
        if ref is None:
            assert n == 0
        else:
            assert out[:n].tolist() == ref.tolist()


@pytest.mark.parametrize("k", [3, 4, 6, 12])
def test_the_region_is_the_same_from_the_numpy_start(k, monkeypatch):
    import poise

    for i in range(3):
        rng = np.random.default_rng([74, k, i])
        c = random_wide_tripod(rng) if k == 3 else random_wide_stance(rng, k)
        fast = poise.region(c, method="numeric", tol=1e-2)
        with monkeypatch.context() as m:
            m.setattr(_start_kernel, "_STATE", {"tried": True, "kernel": None})  # (the numpy start)
            ref = poise.region(c, method="numeric", tol=1e-2)
        assert fast.status == ref.status and fast.certified == ref.certified
        size = float(np.ptp(c.points[:, :2], axis=0).max())
        if fast.n_solves != ref.n_solves:
            # the two starts' witnesses differ in their last bits, and where a certificate falls
            # within rounding of the gap's threshold one more query may follow (37 against 36 at
            # k = 12 on one machine): then both must be honest answers of the same region, each
            # inner polygon inside the other's outer one, both within tol
            assert abs(fast.n_solves - ref.n_solves) <= 2
            if fast.status == "bounded":
                for a, b in ((fast.inner, ref.outer), (ref.inner, fast.outer)):
                    assert _outside(a, b).max() <= 1e-9 * size
                assert fast.gap <= 1e-2 and ref.gap <= 1e-2
            continue
        if fast.status == "bounded":
            # the same polygons (a vertex on a straight run may be kept by one and dropped by the
            # other, as the rounding of its turn falls): every vertex on the other's boundary
            for a, b in ((fast.inner, ref.inner), (ref.inner, fast.inner), (fast.outer, ref.outer),
                         (ref.outer, fast.outer)):
                assert _to_boundary(a, b).max() <= 1e-9 * size
            assert abs(fast.area - ref.area) <= 1e-9 * ref.area


def _outside(pts, poly):
    """How far each of the points ``pts`` (n, 2) lies outside the convex counter-clockwise polygon
    ``poly`` (m, 2): the largest signed distance beyond its edges' lines (<= 0 inside)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    normal = np.column_stack([ab[:, 1], -ab[:, 0]]) / np.linalg.norm(ab, axis=1)[:, None]  # outward (CCW)
    return np.einsum("nmi,mi->nm", pts[:, None, :] - a[None], normal).max(axis=1)


def _to_boundary(pts, poly):
    """Distances of the points ``pts`` (n, 2) to the boundary of the closed polygon ``poly`` (m, 2)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    t = np.clip(np.einsum("nmi,mi->nm", pts[:, None, :] - a[None], ab) / np.einsum("mi,mi->m", ab, ab), 0.0, 1.0)
    near = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(pts[:, None, :] - near, axis=2).min(axis=1)


@pytest.mark.parametrize("directions", [8, 16])
def test_the_fill_directions_close_the_starts_gaps(directions):
    # projection._fill_gaps (the one implementation, used by both routes) on the kernel's and the
    # numpy route's starts: the same directions, and every gap left between neighbours is at most
    # 2 pi / directions, unless both answer one point
    from poise.projection import _fill_gaps

    n_dirs = 0
    for _, c in CASES:
        o = _ExactOracle(c)
        s = _start.closed_form_start(o)
        if s is None:
            continue
        fill = _fill_gaps(s, directions)
        ref = _fill_gaps(_start.closed_form_start_numpy(o), directions)
        assert fill.shape == ref.shape
        assert np.allclose(fill, ref, rtol=0, atol=1e-12)
        n_dirs += len(ref)
        th = np.mod(np.concatenate([s.theta, s.open_theta, fill]), 2 * np.pi)
        pts = np.vstack([s.xy, np.full((len(s.open_theta) + len(fill), 2), np.nan)])
        order = np.argsort(th, kind="stable")
        th, pts = th[order], pts[order]
        gaps = np.diff(np.append(th, th[0] + 2 * np.pi))
        same = np.linalg.norm(np.roll(pts, -1, axis=0) - pts, axis=1) <= 1e-12
        assert (gaps[~same] <= 2 * np.pi / directions + 1e-9).all()
    assert n_dirs >= 100
