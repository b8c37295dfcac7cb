"""Polishing support answers without the friction-reserve program (the answers' mean as the
strictly feasible force set), and zeroing the rounding-level forces of lifted contacts."""

import warnings

import numpy as np
import pytest

import poise
from poise import _oracle
from poise._conic import to_local
from poise.testing import random_wide_stance


def _wide(k, i):
    return random_wide_stance(np.random.default_rng([2026, k, i]), k)


def _check_witnesses(c, r):
    """Independent check of every inner vertex: its forces balance the unit weight (eq. 4a, 4b),
    put the CoM at the vertex (eq. 5) and lie in their cones, in world coordinates."""
    for v in r.vertices:
        f = v.forces
        assert np.abs(f.sum(axis=0) - [0, 0, 1]).max() <= 1e-12
        tau = np.cross(c.points, f).sum(axis=0)
        assert abs(tau[2]) <= 1e-12 * c.scale
        assert np.abs(np.array([-tau[1], tau[0]]) - v.xy).max() <= 1e-12 * c.scale
        fn = np.einsum("ij,ij->i", f, c.normals)
        ft = np.linalg.norm(f - fn[:, None] * c.normals, axis=1)
        assert (ft <= c.mu * fn + 1e-15).all()


@pytest.fixture
def reserve_calls(monkeypatch):
    calls = []
    real = _oracle.max_reserve

    def counting(*args, **kwargs):
        # (the friction-reserve program itself; a stance it finds without reserve solves it once
        # more without its idle contacts, see tests/test_idle_contacts.py)
        if kwargs.get("idle") is None:
            calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(_oracle, "max_reserve", counting)
    return calls


@pytest.mark.parametrize("k", [3, 6])
def test_coarse_regions_mostly_skip_the_reserve_solve_and_keep_their_certificates(k, reserve_calls):
    n = 10
    for i in range(n):
        c = _wide(k, i)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            r = poise.project(c, tol=1e-2)
        if r.status == "bounded":
            assert r.gap <= 1e-2
            _check_witnesses(c, r)
    # the old polish called it for nearly every stance (a Clarabel answer is always a hair out)
    assert len(reserve_calls) < n // 2


def test_a_zero_polish_budget_falls_back_to_the_reserve_solve(reserve_calls, monkeypatch):
    for i in range(10):  # a stance polished by the answers' mean
        c = _wide(6, i)
        ref = poise.project(c, tol=1e-2)
        if not reserve_calls:
            break
        reserve_calls.clear()
    assert not reserve_calls
    orig = _oracle._ExactOracle._polish

    def no_budget(self, v):
        self.polish_shift = 0.0
        return orig(self, v)

    monkeypatch.setattr(_oracle._ExactOracle, "_polish", no_budget)
    r = poise.project(c, tol=1e-2)
    assert reserve_calls
    _check_witnesses(c, r)
    # both are certified brackets of the same region: each inner polygon lies in the other's outer
    assert abs(r.area - ref.area) <= 1e-2 * ref.area


def test_drop_tiny_zeroes_lifted_contacts_and_rebalances():
    c = _wide(6, 1)
    o = _oracle._oracle(c, "exact", 16)
    model = o.model
    dirs = np.array([[np.cos(t), np.sin(t)] for t in np.linspace(0, 2 * np.pi, 7)[:-1]])
    b = o.query_many(dirs)
    v = b.local.copy()
    k = c.k
    # a force set whose least-loaded contact carries 1e-10 a hair outside its cone
    row = 0
    j = int(np.argmin(np.linalg.norm(v[row].reshape(k, 3), axis=1)))
    lift = np.array([1e-10, 0.0, 1e-12])  # tangential far beyond mu * normal
    v[row, 3 * j : 3 * j + 3] = lift
    v[row] += o._bal_pinv @ (o._target - o._bal @ v[row])
    phi = model.slack(v)
    assert phi[row, j] < 0
    w, phi_w = o._drop_tiny(v, phi)
    assert np.all(w[row, 3 * j : 3 * j + 3] == 0.0)
    assert np.abs(o._bal @ w[row] - o._target).max() <= 1e-13
    assert phi_w[row, j] == 0.0
    # rows without a tiny violator are untouched
    untouched = [r_ for r_ in range(len(v)) if not ((phi[r_] < 0) & (np.linalg.norm(v[r_].reshape(k, 3), axis=1) <= 1e-8)).any()]
    assert np.array_equal(w[untouched], v[untouched])
    # the world forces of the rebalanced row still put the CoM where Psi says (eq. 5)
    f = (w[row] @ model.to_force.T).reshape(k, 3)
    assert np.allclose(to_local(c, f).reshape(-1), w[row], atol=1e-15)
