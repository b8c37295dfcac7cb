"""A contact that carries no force in any equilibrium (its cone meets the torque-free pushes only at
its apex) leaves the stance without friction reserve; the oracle's witnesses must stay exact there,
and the polygons consistent (tests/test_audit_region2.py has the stance's region)."""

import warnings

import numpy as np
import pytest
from test_audit_region2 import STACKED_MU, STACKED_NORMALS, STACKED_POINTS

import poise
from poise import _polygon_kernel
from poise._conic import max_reserve
from poise._oracle import _ExactOracle


def _stacked():
    return poise.Contacts(STACKED_POINTS, STACKED_NORMALS, STACKED_MU)


def _world_check(c, forces, com_xy):
    """Independent residuals of witness forces (n, k, 3) [unit weight] for CoMs (n, 2) [m]: the
    largest balance error and the least cone margin mu f_n - |f_t|."""
    p, n, mu = np.asarray(c.points), np.asarray(c.normals), np.asarray(c.mu)
    com = np.column_stack([com_xy, np.zeros(len(com_xy))])
    total = forces.sum(axis=1) - [0.0, 0.0, 1.0]
    torque = np.cross(p[None] - com[:, None], forces).sum(axis=1) / c.scale
    fn = np.einsum("nki,ki->nk", forces, n)
    ft = np.linalg.norm(forces - fn[..., None] * n[None], axis=2)
    return max(np.abs(total).max(), np.abs(torque).max()), (mu * fn - ft).min()


def test_the_stance_has_no_reserve_but_its_other_contacts_have():
    oracle = _ExactOracle(_stacked())
    st, v, r = max_reserve(oracle.model, oracle._bal, oracle._target)
    assert st == "optimal" and r < 1e-9  # (why the friction-reserve program alone finds no interior)
    v0 = oracle._interior()
    assert v0 is not None and oracle._idle is not None and oracle._idle.tolist() == [False, False, True]
    f = v0[:9].reshape(3, 3)
    assert not f[2].any()  # exactly no force at the idle contact
    assert np.abs(oracle._bal @ v0 - oracle._target).max() <= 1e-13
    assert (oracle.model.slack(v0)[:2] > 1e-4).all()  # strictly inside the other cones


@pytest.mark.parametrize("newton", [True, False])
def test_support_witnesses_are_exact_on_a_stance_without_reserve(newton):
    c = _stacked()
    oracle = _ExactOracle(c, use_newton=newton)
    theta = np.linspace(0, 2 * np.pi, 48, endpoint=False)
    dirs = np.column_stack([np.cos(theta), np.sin(theta)])
    batch = oracle.query_many(dirs)
    ok = np.array([s == "optimal" for s in batch.status])
    assert ok.all()
    # the witnesses in world units, checked here from the contacts alone
    com = batch.xy[ok] * oracle.norm.length + oracle.norm.center[:2]
    balance, margin = _world_check(c, batch.forces[ok], com)
    assert balance <= 1e-12
    assert margin >= -1e-12  # (they were up to 9e-9 outside a cone: no force set to mix with)
    # and every support point is within every certified line (up to the lines' rounding)
    assert (dirs @ batch.xy[ok].T - batch.upper[ok][:, None]).max() <= 1e-9


@pytest.mark.parametrize("compiled", [True, False])
def test_outer_polygon_keeps_a_point_that_rounding_in_a_far_bound_cut(compiled, monkeypatch):
    # a thin region: a unit segment 2e-10 wide, one point poking 1e-10 through the top lines (a
    # dual bound's rounding, far in angle from the answer that gave the point)
    if not compiled:
        import poise._jit

        monkeypatch.setattr(poise._jit, "lazy", lambda *a, **k: None)
    t = np.linspace(0.0, 1.0, 9)
    xy = np.concatenate([np.column_stack([t, np.zeros(9)]), np.column_stack([t[::-1], np.full(9, 2e-10)])])
    xy[13, 1] = 3e-10
    theta = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    dirs = np.column_stack([np.cos(theta), np.sin(theta)])
    upper = (dirs @ np.array([[0, 0], [1, 0], [1, 2e-10], [0, 2e-10]]).T).max(axis=1)
    assert (dirs @ xy.T - upper[:, None]).max() > 5e-11  # (the inconsistency the polygons face)
    inner, outer = _polygon_kernel.outer_and_inner(xy, dirs, upper)
    # the outer polygon holds every support point, to rounding of its vertices
    e = np.roll(outer, -1, axis=0) - outer
    rel = xy[:, None, :] - outer[None]
    cross = (e[None, :, 0] * rel[..., 1] - e[None, :, 1] * rel[..., 0]) / np.linalg.norm(e, axis=1)[None]
    assert cross.min() >= -1e-15


@pytest.mark.parametrize("seed", range(5))
def test_hull_support_is_the_largest_vertex_projection(seed):
    from poise._polygon import convex_hull, hull_support

    rng = np.random.default_rng(seed)
    # hulls from 4 to hundreds of vertices, some with nearly parallel edges (points on a circle)
    n = int(rng.integers(4, 400))
    pts = rng.normal(size=(n, 2)) if seed % 2 else np.column_stack([np.cos(t := rng.uniform(0, 7, n)), np.sin(t)])
    hull = convex_hull(pts * 10.0 ** rng.uniform(-6, 6) + rng.normal(size=2) * 1e3)
    theta = rng.uniform(-np.pi, np.pi, 500)
    dirs = np.column_stack([np.cos(theta), np.sin(theta)])
    brute = (dirs @ hull.T).max(axis=1)
    np.testing.assert_allclose(hull_support(hull, dirs), brute, rtol=0, atol=1e-12 * np.abs(hull).max())


_NUMPY_ROUTE = """
import json, sys, warnings
sys.path.insert(0, {tests!r})
from test_audit_region2 import STACKED_MU, STACKED_NORMALS, STACKED_POINTS
import poise
c = poise.Contacts(STACKED_POINTS, STACKED_NORMALS, STACKED_MU)
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    r = poise.region(c, method="numeric")
print(json.dumps(dict(status=r.status, converged=bool(r.converged), n=int(r.n_solves), inner=r.inner.tolist(),
                      outer=r.outer.tolist(), warned=[str(w.message) for w in caught if issubclass(w.category, poise.PoiseWarning)])))
"""


def test_numpy_route_stops_where_queries_no_longer_cut_the_gap():
    # On this stance the lines' certificates stay loose by far more than the region is wide (no
    # friction reserve), so the gap falls a few per cent per round while the rounds grow: the numpy
    # route ran to max_solves (about 8000 solves) where the compiled one stops after about 20. It
    # must stop early too, with the same kind of answer: certified, converged=False, a warning.
    import json
    import os
    import subprocess
    import sys
    from pathlib import Path

    env = dict(os.environ, POISE_NUMBA="0")
    code = _NUMPY_ROUTE.format(tests=str(Path(__file__).resolve().parent))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600, check=True)
    got = json.loads(out.stdout.strip().splitlines()[-1])
    c = _stacked()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", poise.PoiseWarning)
        compiled = poise.region(c, method="numeric")
    assert got["status"] == compiled.status == "bounded"
    assert got["converged"] is False and any("did not reach" in w for w in got["warned"])
    # (8021 before; the compiled route: 20; the numpy route took 80 on one machine and 1083 on
    # another: how many rounds still halve the gap before it stalls is the coordinates' rounding)
    assert got["n"] <= 2000
    inner, outer = np.array(got["inner"]), np.array(got["outer"])
    centre = inner.mean(axis=0)
    assert np.asarray(poise.equilibrium(c, inner + 1e-6 * (centre - inner)).feasible).all()
    assert not np.asarray(poise.equilibrium(c, outer + 1e-3 * (outer - centre)).feasible).any()


def test_slow_gap_stop_fires_only_on_a_gap_that_falls_slower_than_refinement():
    from poise.projection import _slow_gap

    n = [20, 40, 80, 160, 320, 640, 1280]
    curved = [(np.pi / k) ** 2 for k in n]  # a circle's polygons: gap ~ n^-2
    straight = [1.0, 0.5, 0.1, 1e-3, 1e-6, 1e-9, 1e-12]
    held = [1.6e6, 3.3e6, 2.6e6, 1.9e6, 1.4e6, 1.2e6, 1.06e6]  # the stacked pair's numpy route
    for r in range(2, len(n) + 1):
        assert not _slow_gap(curved[:r], n[:r]) and not _slow_gap(straight[:r], n[:r])
    assert [_slow_gap(held[:r], n[:r]) for r in range(2, len(n) + 1)] == [False, True, True, True, True, True]
