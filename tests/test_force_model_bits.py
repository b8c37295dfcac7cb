"""ForceModel's matrices, built with fewer numpy calls (round 10), are bit for bit the ones of its
earlier construction (np.stack, np.tile, np.vstack, the mean; kept here as the reference): the
exact and pyramid models, soft fingers, force limits, collinear and far stances."""

import numpy as np
import pytest

import poise
from poise._conic import ForceModel, _skew
from poise.testing import random_stance, random_wide_stance


def _reference(contacts, cone="exact", sides=16):
    """The matrices as the earlier ForceModel.__init__ built them (its code, verbatim)."""
    k = contacts.k
    length = contacts.scale
    center = contacts.points.mean(axis=0)
    p = (contacts.points - center) / length
    frames = np.stack([contacts.tangent_s, contacts.tangent_t, contacts.normals], axis=2)
    tors = contacts.torsional if contacts.torsional is not None else np.zeros(k)
    soft = np.flatnonzero(tors > 0)
    soft_length = tors[soft] / length
    if cone == "exact":
        blocks = [frames[i] for i in range(k)]
        nvar = 3 * k + len(soft)
    else:
        m = int(sides)
        factor = np.cos(np.pi / m) if cone == "pyramid-inner" else 1.0 / np.cos(np.pi / m)
        ang = 2 * np.pi * np.arange(m) / m
        blocks = []
        for i in range(k):
            mu = contacts.mu[i] * factor
            blocks.append(contacts.normals[i][:, None] + mu * np.cos(ang)[None, :] * contacts.tangent_s[i][:, None]
                          + mu * np.sin(ang)[None, :] * contacts.tangent_t[i][:, None])
        nvar = k * m
    to_force = np.zeros((3 * k, nvar))
    col = 0
    for i, blk in enumerate(blocks):
        to_force[3 * i : 3 * i + 3, col : col + blk.shape[1]] = blk
        col += blk.shape[1]
    skew = _skew(p)
    force_rows = np.tile(np.eye(3), (1, k)) @ to_force
    torque_rows = np.concatenate(list(skew), axis=1) @ to_force
    for j, i in enumerate(soft):
        torque_rows[:, 3 * k + j] = soft_length[j] * contacts.normals[i]
    psi = np.vstack([-torque_rows[1], torque_rows[0]])
    full = np.vstack([force_rows, torque_rows[2:3]])
    target = np.array([0.0, 0.0, 1.0, 0.0])
    u, sv, vt = np.linalg.svd(full, full_matrices=False)
    rank = int((sv > 1e-12 * sv[0]).sum())
    if rank == 4:
        balance, tgt, pinv = full, target, (vt.T / sv) @ u.T
    else:
        balance, tgt, pinv = u[:, :rank].T @ full, u[:, :rank].T @ target, vt[:rank].T / sv[:rank]
    return dict(center=center, frames=frames, to_force=to_force, force_rows=force_rows, torque_rows=torque_rows,
                psi=psi, balance=balance, target=tgt, balance_pinv=pinv)


def _stances():
    out = []
    for k in (1, 2, 3, 4, 6, 12):
        out.append(random_wide_stance(np.random.default_rng([41, k]), k=max(k, 3)) if k >= 3 else
                   random_stance(np.random.default_rng([41, k]), k))
    c = random_stance(np.random.default_rng(3), 4)
    out.append(poise.Contacts(c.points + 1e5, c.normals, c.mu))  # far
    out.append(poise.Contacts(c.points * 1e-4, c.normals, c.mu, torsional=[0.0, 1e-3, 0.0, 2e-2],
                              max_normal_force=[np.inf, 0.7, 0.9, np.inf]))
    out.append(poise.Contacts([[0, 0, 0], [1, 1, 0], [2, 2, 0.0]], [[0, 0, 1]] * 3, 0.5))  # collinear
    out.append(poise.Contacts([[0, 0, 0], [0, 0, 1.0], [0, 0, 2.0]], [[1, 0, 0], [0, 1, 0], [0, 0, 1]], 0.5))
    return out


@pytest.mark.parametrize("cone", ["exact", "pyramid-inner", "pyramid-outer"])
def test_force_model_matrices_bit_identical(cone):
    n = 0
    for c in _stances():
        if cone != "exact" and c.torsional is not None and (c.torsional > 0).any():
            continue
        ref = _reference(c, cone, 7)
        model = ForceModel(c, cone, 7)
        got = dict(center=model.norm.center, frames=model.frames, to_force=model.to_force,
                   force_rows=model.force_rows, torque_rows=model.torque_rows, psi=model.psi, balance=model.balance,
                   target=model.target, balance_pinv=model.balance_pinv)
        for name, a in ref.items():
            b = got[name]
            assert a.shape == b.shape and a.dtype == b.dtype, name
            # bit for bit (signed zeros included)
            assert a.tobytes() == b.tobytes(), (name, c)
        n += 1
    assert n >= 8


def _force_bound_reference(contacts):
    """poise._oracle._force_bound as it was written before round 10 (verbatim)."""
    cands = [np.array([0.0, 0.0, 1.0]), contacts.normals.sum(axis=0)]
    bp = contacts.base_plane
    if bp is not None:
        cands.append(bp[0])
    best = np.full(contacts.k, np.inf)
    best_min = 0.0
    vs = np.array(cands)
    nv = np.sqrt((vs * vs).sum(axis=1))
    live = nv > 0
    vs = vs[live] / nv[live, None]
    ang = np.arccos(np.clip(contacts.normals @ vs.T, -1, 1)) + np.arctan(contacts.mu)[:, None]
    kappa = np.cos(ang)
    ok = (ang < np.pi / 2).all(axis=0)
    kmin = kappa.min(axis=0)
    for c in range(len(vs)):
        if ok[c] and kmin[c] > best_min and vs[c, 2] > 0:
            best_min = kmin[c]
            best = vs[c, 2] / kappa[:, c]
    return best


def test_force_bound_bit_identical():
    from poise._oracle import _force_bound

    stances = _stances()
    # no candidate inside every dual cone: opposite walls (the bound is infinite), and normals
    # summing to zero with a horizontal plane through them
    stances.append(poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0.0]], [[1, 0, 0], [-1, 0, 0], [0, 0, 1]], 0.3))
    stances.append(poise.Contacts([[0, 0, 0], [1, 0, 0]], [[1, 0, 0.0], [-1, 0, 0]], 0.3))
    for i in range(40):
        stances.append(random_stance(np.random.default_rng([43, i]), 3 + i % 5))
    n_inf = 0
    for c in stances:
        ref, got = _force_bound_reference(c), _force_bound(c)
        assert ref.shape == got.shape == (c.k,) and ref.tobytes() == got.tobytes(), c
        n_inf += int(np.isinf(got).all())
    assert 1 <= n_inf < len(stances)
