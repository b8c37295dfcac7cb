"""The numpy route's product of the generators' matrix by ``c_einsum`` at large batches
(:data:`poise.boundary._sss_newton._EINSUM_MIN`, issue 11): a batch on either side of the threshold
evaluates the SSS dual system (eq. 9-14) as the same points do one at a time (BLAS products), and
the traced arcs of the numpy route stay exact against an independent residual."""

from __future__ import annotations

import numpy as np
import pytest
from _arcs import arc_states, wide_tripods

from poise.boundary import _sss_newton as SN

_KEYS_JAC = ("F", "ctn", "K", "g", "R", "sJ", "Ft")


@pytest.fixture(scope="module")
def arc_points():
    states = arc_states(wide_tripods(6, 23))
    geom = states[0][0]
    theta = np.concatenate([t for g, t, _ in states if g is geom])
    y = np.concatenate([v for g, _, v in states if g is geom])
    return geom, theta, y


@pytest.mark.parametrize("size", [SN._EINSUM_MIN - 1, SN._EINSUM_MIN, 2 * SN._EINSUM_MIN + 7])
@pytest.mark.parametrize("jac", [True, False])
def test_batch_core_is_the_pointwise_core(arc_points, size, jac):
    """Each point of a batch of ``size`` points (perturbed states, so the residuals are not round-off)
    gets the values the batch of that point alone gives (matmul path), to round-off."""
    geom, theta, y = arc_points
    rng = np.random.default_rng(size)
    idx = rng.integers(0, len(theta), size=size)
    th = theta[idx]
    yy = y[idx] + rng.normal(scale=1e-2, size=(size, 4))
    kw = {"jac": True, "dtheta": True} if jac else {"jac": False}
    big = SN._core(geom, th, yy, **kw)
    keys = _KEYS_JAC if jac else ("F", "ctn", "K")
    for j in rng.choice(size, size=12, replace=False):
        one = SN._core(geom, th[j : j + 1], yy[j : j + 1], **kw)
        for key in keys:
            ref = one[key][..., 0]
            got = big[key][..., j]
            assert np.allclose(got, ref, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(ref).max())), key
        for a_ in range(3):
            assert np.allclose(big["u"][a_][:, j], one["u"][a_][:, 0], rtol=1e-12, atol=1e-13)


def test_einsum_product_matches_independent_generators(arc_points):
    """The generators ``u_k = n_k - mu_k c_t / |c_t|`` of a large batch, rebuilt here from the duals
    ``c_k`` by their definition (eq. 9's columns), equal :func:`_core`'s."""
    geom, theta, y = arc_points
    n = max(len(theta), SN._EINSUM_MIN)
    reps = -(-n // len(theta))
    th = np.tile(theta, reps)[:n]
    yy = np.tile(y, (reps, 1))[:n]
    assert len(th) >= SN._EINSUM_MIN
    o = SN._core(geom, th, yy, jac=False)
    ux, uy, uz = o["u"]
    # duals' components from geom.MP on (state, sin, cos), as :func:`_prep` and :func:`_core` build them
    Z = np.vstack([yy.T, np.sin(th), np.cos(th)])
    C = geom.MP @ Z  # (c.n, c.s, c.t) x 3 contacts
    cs, ct = C[3:6], C[6:9]
    nrm = np.hypot(cs, ct)
    N, S, T, mu = geom.N, geom.S, geom.T, geom.mu
    for k in range(3):
        u = N[k][:, None] - mu[k] * (cs[k] * S[k][:, None] + ct[k] * T[k][:, None]) / nrm[k]
        assert np.allclose(ux[k], u[0], atol=1e-12)
        assert np.allclose(uy[k], u[1], atol=1e-12)
        assert np.allclose(uz[k], u[2], atol=1e-12)
