"""The numpy route's force polish (``_polish_primal_np``) on a batch holding a point whose
``J J^T`` is exactly singular: no exception for the batch, the singular point left ``nan`` (as the
compiled :func:`poise.boundary._kernels._sss_polish` leaves it, so the caller drops it), every other
point polished as the compiled kernel polishes it and holding eq. 4a-4b to round-off."""

import math

import numpy as np
import pytest

from poise.boundary import _kernels
from poise.boundary._sss_newton import _polish_primal_np
from poise.boundary.sss import Geometry

MU = 0.5


def _flat_tripod():
    """Three contacts on flat ground at radius 1 around the origin (normals up, tangents x, y)."""
    alpha = np.array([0.3, 0.3 + 2 * math.pi / 3, 0.3 + 4 * math.pi / 3])
    X = np.stack([np.cos(alpha), np.sin(alpha), np.zeros(3)], axis=1)
    N = np.tile([0.0, 0.0, 1.0], (3, 1))
    S = np.tile([1.0, 0.0, 0.0], (3, 1))
    T = np.tile([0.0, 1.0, 0.0], (3, 1))
    return Geometry(X, N, S, T, np.full(3, MU)), alpha


def _u(phi):
    """Generators ``n + mu (cos phi s + sin phi t)`` of the flat tripod, three (3, m) arrays
    (component, contact, point); ``phi`` (3, m)."""
    return (MU * np.cos(phi), MU * np.sin(phi), np.ones_like(phi))


def _batch():
    """Point 0: forces pointing inward, magnitudes 1/3 (an exact solution of eq. 4a-4b), perturbed
    by 1e-3; point 1: zero magnitudes with every generator along ``s`` (``phi = 0``): the rows of
    ``J`` for the ``y`` force component are then exactly zero, so ``J J^T`` is singular."""
    geom, alpha = _flat_tripod()
    phi = np.stack([alpha + math.pi + np.array([1e-3, -2e-3, 1.5e-3]), np.zeros(3)], axis=1)
    lam = np.stack([np.array([1 / 3 + 1e-3, 1 / 3 - 2e-3, 1 / 3 + 0.5e-3]), np.zeros(3)], axis=1)
    return geom, lam, _u(phi)


def _jjt(geom, lam, u, p):
    """``J J^T`` of the polish's first step at point ``p`` (built independently of the module)."""
    X = geom.X
    J = np.zeros((4, 6))
    for i in range(3):
        phi = math.atan2(u[1][i, p], u[0][i, p])
        U = np.array([MU * math.cos(phi), MU * math.sin(phi), 1.0])
        dU = np.array([-MU * math.sin(phi), MU * math.cos(phi), 0.0])
        J[:3, i] = U
        J[3, i] = X[i, 0] * U[1] - X[i, 1] * U[0]
        J[:3, 3 + i] = lam[i, p] * dU
        J[3, 3 + i] = lam[i, p] * (X[i, 0] * dU[1] - X[i, 1] * dU[0])
    return J @ J.T


def _eq4_residual(geom, lam, u):
    """Largest residual of eq. 4a-4b (sum of forces = unit weight, no vertical torque), (m,)."""
    f = np.stack(u)  # (component, contact, point)
    F = (f * lam).sum(axis=1)
    tz = (lam * (geom.X[:, 0:1] * u[1] - geom.X[:, 1:2] * u[0])).sum(axis=0)
    F[2] -= 1.0
    return np.maximum(np.abs(F).max(axis=0), np.abs(tz))


def test_case_is_genuinely_singular():
    geom, lam, u = _batch()
    A = _jjt(geom, lam, u, 1)
    assert np.all(A[1] == 0.0) and np.all(A[:, 1] == 0.0)
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(A, np.ones(4))
    with pytest.raises(np.linalg.LinAlgError):  # (so the batch, solved at once, raises too)
        np.linalg.solve(np.stack([_jjt(geom, lam, u, 0), A]), np.ones((2, 4, 1)))
    assert np.linalg.matrix_rank(_jjt(geom, lam, u, 0)) == 4
    assert _eq4_residual(geom, lam, u)[0] > 1e-4  # (point 0 does need the polish)


def _reference(geom, lam, u):
    """The compiled kernel's steps, as plain Python (the function ``_kernels`` compiles)."""
    m = lam.shape[1]
    uu = np.stack(u)
    lo, uo = np.empty((3, m)), np.empty((3, 3, m))
    with np.errstate(all="ignore"):
        _kernels._sss_polish(geom.X, geom.N, geom.S, geom.T, geom.mu, lam.copy(), uu, 4, lo, uo)
    return lo, uo


def test_singular_point_does_not_fail_the_batch():
    geom, lam, u = _batch()
    with np.errstate(all="ignore"):
        pl, pu = _polish_primal_np(geom, lam, u)
    assert np.isnan(pl[:, 1]).all()  # singular: dropped, as by the kernel
    assert np.isfinite(pl[:, 0]).all() and (pl[:, 0] > 0).all()
    assert _eq4_residual(geom, pl[:, :1], tuple(a[:, :1] for a in pu))[0] <= 1e-13
    # the polished generators stay on their cone boundaries: |u_t| = mu u_n, u_n = 1
    ux, uy, uz = (a[:, 0] for a in pu)
    np.testing.assert_allclose(np.hypot(ux, uy), MU, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(uz, 1.0)
    lo, uo = _reference(geom, lam, u)
    assert np.isnan(lo[:, 1]).all()
    np.testing.assert_allclose(pl[:, 0], lo[:, 0], rtol=0, atol=1e-14)
    for a in range(3):
        np.testing.assert_allclose(pu[a][:, 0], uo[a][:, 0], rtol=0, atol=1e-14)


def test_agrees_with_compiled_kernel():
    _kernels.kernel()  # (compiles, or loads, the kernels: polish_kernel is None before)
    fast = _kernels.polish_kernel()
    if fast is None:
        pytest.skip("compiled kernels not active (POISE_NUMBA=0 or no numba)")
    geom, lam, u = _batch()
    m = lam.shape[1]
    lo, uo = np.empty((3, m)), np.empty((3, 3, m))
    with np.errstate(all="ignore"):
        fast(geom.X, geom.N, geom.S, geom.T, geom.mu, lam.copy(), np.stack(u), 4, lo, uo)
        pl, pu = _polish_primal_np(geom, lam, u)
    np.testing.assert_array_equal(np.isnan(pl), np.isnan(lo))
    np.testing.assert_allclose(pl[:, 0], lo[:, 0], rtol=0, atol=1e-14)
    for a in range(3):
        np.testing.assert_allclose(pu[a][:, 0], uo[a][:, 0], rtol=0, atol=1e-14)
