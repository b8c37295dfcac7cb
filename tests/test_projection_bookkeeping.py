"""The iterative projection's bookkeeping, against direct recomputations (issue 11, numeric speed).

The merge of new support answers into the sorted ones, the raising of their lines, the contact
labels and the oracle's mixing are written for speed; each is checked here against the plain
computation it replaces (a stable sort of all answers, a loop over neighbours, ``np.linalg.norm``,
mixing every row), and the coarse route's regions keep their certificates.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import poise
from poise import _oracle
from poise._conic import LIFT, SLIDE, STICK, ForceModel, contact_states
from poise._oracle import _Batch
from poise._support import _FIELDS, _Support
from poise.testing import random_wide_stance


def _batch(rng, n, k):
    loc = rng.normal(size=(n, 3 * k))
    loc[:, 2::3] = np.abs(loc[:, 2::3]) + 0.5
    return _Batch(["optimal"] * n, rng.normal(size=(n, 2)), rng.normal(size=n) + 3.0, rng.normal(size=(n, k, 3)),
                  rng.normal(size=(n, 4)), loc)


def _reference_add(fields, theta, batch, k, mu, level):
    """The answers as a stable sort of old-then-new would order them, lines raised over the points
    up to three places either side (every line: raising is idempotent)."""
    n = len(theta)
    theta = np.mod(theta, 2 * np.pi)
    pat = contact_states(batch.local.reshape(n, k, 3), mu, tol_lift=_oracle.LABEL_TOL_LIFT,
                         tol_slide=_oracle.LABEL_TOL_SLIDE)
    new = {"theta": theta, "dirs": np.column_stack([np.cos(theta), np.sin(theta)]), "xy": batch.xy,
           "upper": batch.upper, "forces": batch.forces, "y": batch.y, "local": batch.local,
           "level": np.full(n, level), "pattern": pat}
    out = {name: np.concatenate([fields[name], new[name]]) for name in _FIELDS}
    order = np.argsort(out["theta"], kind="stable")
    out = {name: v[order] for name, v in out.items()}
    m = len(order)
    up = out["upper"].copy()
    for i in range(m):
        for s in range(1, min(3, m - 1) + 1):
            for j in ((i - s) % m, (i + s) % m):
                d, p = out["dirs"][i], out["xy"][j]
                up[i] = max(up[i], d[0] * p[0] + d[1] * p[1])
    out["upper"] = up
    return out


@pytest.mark.parametrize("seed", range(6))
def test_support_merge_matches_a_stable_sort(seed):
    rng = np.random.default_rng(seed)
    k = 3 + seed % 3
    mu = np.full(k, 0.6)
    sup = _Support(k, 4, mu)
    fields = {name: getattr(sup, name).copy() for name in _FIELDS}
    for step in range(4):
        n = int(rng.integers(1, 30))
        theta = rng.uniform(-1.0, 7.0, n)
        if step and len(sup.theta):
            # ties with old answers and among the new ones (re-asked directions, corners)
            theta[: n // 2] = rng.choice(sup.theta, n // 2)
            theta[-1] = theta[0]
        b = _batch(rng, n, k)
        want = _reference_add(fields, theta, b, k, mu, step)
        sup.add(theta, b, step)
        for name in _FIELDS:
            np.testing.assert_array_equal(getattr(sup, name), want[name], err_msg=name)
        fields = {name: getattr(sup, name).copy() for name in _FIELDS}
        assert np.all(np.diff(sup.theta) >= 0)
        # every line is at or above every support point within three places of it
        m = len(sup.theta)
        for s in range(1, min(3, m - 1) + 1):
            for sh in (s, -s):
                nb = np.roll(sup.xy, sh, axis=0)
                assert (sup.upper >= np.einsum("ij,ij->i", sup.dirs, nb)).all()


def test_support_drop_keeps_fields_aligned():
    rng = np.random.default_rng(7)
    sup = _Support(3, 4, np.full(3, 0.5))
    sup.add(rng.uniform(0, 6.2, 12), _batch(rng, 12, 3))
    keep_theta = np.delete(sup.theta, [2, 5])
    sup.drop([2, 5])
    np.testing.assert_array_equal(sup.theta, keep_theta)
    np.testing.assert_allclose(sup.dirs, np.column_stack([np.cos(sup.theta), np.sin(sup.theta)]), atol=0)
    assert all(len(getattr(sup, name)) == 10 for name in _FIELDS)


def test_contact_states_match_the_norm_definition():
    rng = np.random.default_rng(3)
    k = 5
    mu = rng.uniform(0.1, 1.0, k)
    loc = rng.normal(size=(400, k, 3)) * 10.0 ** rng.uniform(-7, 0, size=(400, k, 1))
    loc[..., 2] = np.abs(loc[..., 2])
    # on the cone, a hair inside, tiny, and not finite
    loc[::9, 1, 0] = mu[1] * loc[::9, 1, 2]
    loc[::9, 1, 1] = 0.0
    loc[::7, 2] *= 1e-6
    loc[::11, 3, 0] = np.nan
    loc[::13, 4, 2] = np.inf
    got = contact_states(loc, mu, tol_lift=1e-4, tol_slide=1e-3)
    mag = np.linalg.norm(loc, axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        reserve = 1.0 - np.hypot(loc[..., 0], loc[..., 1]) / np.maximum(mu * loc[..., 2], 1e-300)
    want = np.where(mag <= 1e-4, LIFT, np.where(reserve <= 1e-3, SLIDE, STICK))
    want[~np.isfinite(loc).all(axis=-1)] = -1
    np.testing.assert_array_equal(got, want)
    assert {LIFT, SLIDE, STICK, -1} <= set(np.unique(got).tolist())


def test_mix_changes_only_the_rows_that_need_it():
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0.2]], [[0, 0, 1], [0.1, 0, 1], [0, -0.1, 1]], mu=0.5)
    oracle = _oracle._oracle(c, "exact", 16)
    model = oracle.model
    v0 = oracle._interior()
    assert v0 is not None and model.slack(v0).min() > 0
    rng = np.random.default_rng(0)
    v = v0[None, :] + 0.3 * rng.normal(size=(40, model.nvar))
    v = v + (model.target - v @ model.balance.T) @ model.balance_pinv.T
    phi = model.slack(v)
    bad = (phi < 0).any(axis=1)
    assert bad.any() and (~bad).any()
    out = oracle._mix(v, phi, bad, v0)
    np.testing.assert_array_equal(out[~bad], v[~bad])
    assert (model.slack(out[bad]) >= 0).all()
    np.testing.assert_allclose(out @ model.balance.T, np.broadcast_to(model.target, (40, len(model.target))), atol=1e-12)
    # the formula applied to every row (where the row is bad), as before the speed-up
    phi0 = model.slack(v0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(phi < 0, -phi / (phi0[None, :] - phi), 0.0).max(axis=1)
    t = np.minimum(t * (1 + 1e-6) + 1e-16, 1.0)
    want = np.where(bad[:, None], (1 - t[:, None]) * v + t[:, None] * v0[None, :], v)
    np.testing.assert_array_equal(out, want)


@pytest.mark.parametrize("k", [4, 6, 8])
def test_coarse_regions_keep_their_certificates(k):
    """tol 1e-2 (rounds aimed below tol): the inner vertices' witness forces balance the weight and
    lie in their cones, the outer polygon contains the inner one, the gap is at most tol."""
    checked = 0
    for i in range(6):
        c = random_wide_stance(np.random.default_rng([11, k, i]), k)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", poise.PoiseWarning)
            r = poise.region(c, method="numeric", tol=1e-2)
        if r.status != "bounded":
            continue
        checked += 1
        assert r.converged and r.gap <= 1e-2
        model = ForceModel(c, "exact")
        for sp in r.vertices:
            f = np.asarray(sp.forces)
            wrench = np.concatenate([f.sum(axis=0), np.cross(c.points - np.r_[sp.xy, 0.0], f).sum(axis=0)])
            assert np.abs(wrench - np.array([0, 0, 1, 0, 0, 0])).max() <= 1e-9
            assert (poise._conic.cone_residual(c, f) <= 1e-12).all()
        assert poise._polygon.distance_to_polygon(r.outer, r.inner).max() <= 1e-9 * c.scale
        assert model.k == k
    assert checked >= 3


def test_drop_tiny_zeroes_the_tiny_contacts_and_rebalances():
    """Rows where a contact carries next to nothing a hair outside its cone: that contact is set to
    zero and the row put back on the balance rows with the others; one dropped pattern for the whole
    batch (one 4 x 4 system) and mixed patterns (one per row) give the same rows."""
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0.2], [1, 1, 0.1]],
                       [[0, 0, 1], [0.1, 0, 1], [0, -0.1, 1], [0, 0, 1]], mu=0.5)
    oracle = _oracle._oracle(c, "exact", 16)
    model = oracle.model
    v0 = oracle._interior()
    rng = np.random.default_rng(1)

    def rows_with_tiny(contact, n):
        v = v0[None, :] + 0.02 * rng.normal(size=(n, model.nvar))
        v[:, 3 * contact : 3 * contact + 3] = [1e-9, 0.0, 1e-12]  # tiny, outside its cone
        return v

    single = rows_with_tiny(0, 5)
    mixed = np.vstack([single, rows_with_tiny(2, 4)])
    out_s, phi_s = oracle._drop_tiny(single, model.slack(single))
    out_m, phi_m = oracle._drop_tiny(mixed, model.slack(mixed))
    for out, phi, v in ((out_s, phi_s, single), (out_m, phi_m, mixed)):
        np.testing.assert_allclose(out @ model.balance.T, np.broadcast_to(model.target, (len(v), 4)), atol=1e-13)
        np.testing.assert_array_equal(phi, model.slack(out))
    assert (out_s[:, 0:3] == 0).all() and (out_m[:5, 0:3] == 0).all() and (out_m[5:, 6:9] == 0).all()
    np.testing.assert_allclose(out_m[:5], out_s, rtol=0, atol=1e-14)
    # the least-norm correction: what changed in the kept columns is in the row space of their
    # balance rows (B_keep^T x for some x)
    b_keep = model.balance[:, 3:]
    delta = (out_s - single)[:, 3:]
    x, *_ = np.linalg.lstsq(b_keep.T, delta.T, rcond=None)
    np.testing.assert_allclose(b_keep.T @ x, delta.T, atol=1e-12)
