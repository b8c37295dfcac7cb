"""The numpy route's batched SSS Newton (issue 11, item 2): large batches split off their unconverged
points (:func:`_sss_newton._batch_np`), matrix products in blocks below OpenBLAS' threading threshold
(:func:`_sss_newton._mm`), the normals' part of the system computed once per batch (``_prep``).
Each against an independent computation: the plain product, the unsplit batch, the residual of
eq. 4a-4b re-evaluated at the returned forces, point-by-point batches."""

from __future__ import annotations

import numpy as np
import pytest
from _arcs import arc_states, wide_tripods
from test_boundary_assemble import _check_forces

import poise
from poise.boundary import _kernels, analytic_region
from poise.boundary import _sss_newton as SN


@pytest.mark.parametrize("shape", [(40, 7), (30, 7), (9, 4), (6, 9), (6, 6), (2, 9), (9, 2)])
def test_block_product_is_the_plain_product(shape):
    rng = np.random.default_rng(shape[0] * 10 + shape[1])
    A = rng.normal(size=shape)
    step = SN._MM_WORK // (shape[0] * shape[1])
    for n in (1, step - 1, step, step + 1, 3 * step + 5):
        B = rng.normal(size=(shape[1], n))
        got = SN._mm(A, B)
        assert got.shape == (shape[0], n)
        # the same dot products (each element sums the same k terms): equal to round-off
        ref = np.einsum("mk,kn->mn", A, B)
        assert np.allclose(got, ref, rtol=1e-13, atol=1e-13 * np.abs(A).sum(axis=1, keepdims=True).max())
    # a transposed (column-major) right factor, as _core passes the states
    Y = rng.normal(size=(3 * step + 5, shape[1]))
    assert np.allclose(SN._mm(A, Y.T), np.einsum("mk,nk->mn", A, Y), rtol=1e-13, atol=1e-12)


def test_core_of_a_large_batch_is_the_core_of_its_parts(numpy_only):
    """A batch above ``_MM_SPLIT`` (block products) evaluates as its small pieces do (plain products)."""
    states = arc_states(wide_tripods(6, 21))
    geom = states[0][0]
    theta = np.concatenate([t for g, t, _ in states if g is geom])
    y = np.concatenate([v for g, _, v in states if g is geom])
    rng = np.random.default_rng(3)
    reps = -(-(3 * SN._MM_SPLIT) // len(theta))
    theta = np.tile(theta, reps)
    y = np.tile(y, (reps, 1)) + rng.normal(scale=1e-3, size=(len(theta), 4))
    assert len(theta) > 2 * SN._MM_SPLIT
    big = SN._core(geom, theta, y, dtheta=True)
    cut = SN._MM_SPLIT // 2
    for a in range(0, len(theta), cut):
        part = SN._core(geom, theta[a : a + cut], y[a : a + cut], dtheta=True)
        for key in ("F", "ctn", "K", "g", "R", "sJ", "Ft"):
            ref = part[key]
            got = big[key][..., a : a + cut]
            assert np.allclose(got, ref, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(ref).max())), key


def test_split_batch_converges_as_the_whole_batch_does(numpy_only, monkeypatch):
    """A dense-level batch (more than ``_COMPACT_MIN`` points from perturbed guesses) that splits off
    its unconverged points accepts the points the unsplit Newton accepts, at the same states, and
    its accepted forces hold eq. 4a-4b and the cone boundary (re-evaluated here)."""
    states = arc_states(wide_tripods(12, 22))
    rng = np.random.default_rng(4)
    calls = []
    real = SN._batch_np

    def spy(*args, **kwargs):
        calls.append(len(args[1]))
        return real(*args, **kwargs)

    n_pts = 0
    for geom, theta, y in states:
        if len(theta) <= SN._COMPACT_MIN:
            continue
        # most guesses close (one step converges them), some much further off (several steps)
        scale = np.where(rng.random(len(theta)) < 0.2, 3e-3, 3e-6)[:, None]
        guess = y + rng.normal(size=y.shape) * scale
        calls.clear()
        monkeypatch.setattr(SN, "_batch_np", spy)
        ys, oks, ls, us, ds, ps = SN._batch(geom, theta, guess, iters=6, ftol=1e-13, slopes=True)
        monkeypatch.setattr(SN, "_batch_np", real)
        assert len(calls) >= 2 and calls[1] < calls[0]  # the unconverged points went on alone
        monkeypatch.setattr(SN, "_COMPACT_MIN", 10**9)
        yw, okw, lw, uw, dw, pw = SN._batch(geom, theta, guess, iters=6, ftol=1e-13, slopes=True)
        monkeypatch.undo()
        monkeypatch.setitem(_kernels._STATE, "tried", True)
        monkeypatch.setitem(_kernels._STATE, "kernel", None)
        assert oks.mean() >= okw.mean() - 0.01 and oks.mean() > 0.9
        both = oks & okw
        assert np.abs(ys[both] - yw[both]).max() <= 1e-10
        good = both & np.isfinite(ds).all(axis=1) & np.isfinite(dw).all(axis=1)
        assert np.allclose(ds[good], dw[good], rtol=1e-6, atol=1e-8 * np.abs(dw[good]).max())
        # independently: the accepted states solve the system, their forces are eq. 14's there
        o = SN._core(geom, theta[oks], ys[oks], jac=False)
        assert np.abs(o["F"]).max() <= 2e-13
        assert np.allclose(ls[:, oks], SN._lambda_core(geom, o), rtol=1e-12, atol=1e-14)
        assert (ls[:, oks] > 0).all()
        f = [ls[:, oks] * us[a][:, oks] for a in range(3)]  # (component) (contact, point)
        assert np.abs(f[0].sum(0)).max() <= 1e-10 and np.abs(f[1].sum(0)).max() <= 1e-10
        assert np.abs(f[2].sum(0) - 1.0).max() <= 1e-10
        # each force on its cone's boundary: tangential part mu times the normal part
        for k in range(3):
            fk = np.stack([f[a][k] for a in range(3)])
            fn = geom.N[k] @ fk
            ft = np.linalg.norm(fk - np.outer(geom.N[k], fn), axis=0)
            assert np.allclose(ft, geom.mu[k] * fn, rtol=1e-9, atol=1e-12)
        n_pts += len(theta)
    assert n_pts > 2000


def test_batch_solves_each_point_as_a_batch_of_one_would(numpy_only):
    """The batch's points do not depend on each other: a large batch and the same points one by one."""
    states = arc_states(wide_tripods(4, 23))
    geom, theta, y = max(states, key=lambda s: len(s[1]))
    assert len(theta) > SN._COMPACT_MIN
    rng = np.random.default_rng(5)
    guess = y + rng.normal(scale=1e-5, size=y.shape)
    yb, okb, lb, *_ = SN._batch(geom, theta, guess, iters=6, ftol=1e-13, slopes=False)
    pick = rng.choice(len(theta), size=40, replace=False)
    for i in pick.tolist():
        y1, ok1, l1, *_ = SN._batch(geom, theta[i : i + 1], guess[i : i + 1], iters=6, ftol=1e-13, slopes=False)
        if ok1[0] and okb[i]:
            assert np.abs(y1[0] - yb[i]).max() <= 1e-10
            assert np.allclose(l1[:, 0], lb[:, i], rtol=1e-9)
    assert okb[pick].mean() > 0.9


def test_numpy_route_regions_hold_their_forces(numpy_only):
    """Wide tripods on the numpy route: every boundary point's forces balance unit weight with the
    CoM at the point, inside the cones (the split batches' points included)."""
    for c in wide_tripods(6, 24) + [poise.scene("paper-experiment")]:
        r = analytic_region(c)
        if r.status == "bounded":
            _check_forces(c, r)
