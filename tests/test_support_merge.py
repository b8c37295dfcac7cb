"""The support merge (:meth:`poise._support._Support.add`, one gather per field) against its
definition: the answers of a stable sort, by direction angle, of the old answers followed by the
new ones (ties included: an old answer stays before a new one at the same angle), every field
with numpy's promoted dtype."""

import numpy as np
import pytest

from poise._conic import contact_states
from poise._oracle import _Batch
from poise._support import _Support


def _batch(rng, n, k):
    loc = rng.standard_normal((n, 3 * k))
    loc[:, 2::3] = np.abs(loc[:, 2::3]) + 0.1
    return _Batch(["optimal"] * n, rng.standard_normal((n, 2)), rng.standard_normal(n), None,
                  rng.standard_normal((n, 4)), loc)


def _reference(old: dict, th_new, b_new, level_new, k, mu):
    """Every field of the merge by a stable argsort of the concatenated answers."""
    th = np.concatenate([old["theta"], np.mod(th_new, 2 * np.pi)])
    order = np.argsort(th, kind="stable")
    new = {"theta": np.mod(th_new, 2 * np.pi), "xy": b_new.xy, "upper": b_new.upper, "y": b_new.y,
           "local": b_new.local, "level": np.full(len(th_new), level_new),
           "dirs": np.column_stack([np.cos(np.mod(th_new, 2 * np.pi)), np.sin(np.mod(th_new, 2 * np.pi))]),
           "pattern": contact_states(b_new.local.reshape(-1, k, 3), mu, tol_lift=1e-4, tol_slide=1e-3)}
    return {name: np.concatenate([old[name], new[name]])[order] for name in old}


@pytest.mark.parametrize("n_old, n_new", [(0, 7), (1, 1), (9, 25), (30, 3)])
@pytest.mark.parametrize("given", [False, True])
def test_merge_is_stable_sort_of_old_then_new(monkeypatch, n_old, n_new, given):
    monkeypatch.setattr(_Support, "_raise", lambda self, at_new: None)  # (the merge alone)
    rng = np.random.default_rng([41, n_old, n_new])
    k = 4
    mu = np.full(k, 0.6)
    s = _Support(k, 4, mu, np.eye(3 * k))
    grid = 2 * np.pi * np.arange(16) / 16  # (angles drawn from a grid: many ties, old with new)
    th0 = rng.choice(grid, n_old)
    if n_old:
        s.add(th0, _batch(rng, n_old, k), 2)
    old = {name: getattr(s, name).copy() for name in s.fields}
    th1 = rng.choice(grid, n_new) + rng.choice([0.0, 2 * np.pi], n_new)  # (and angles past 2 pi)
    b1 = _batch(rng, n_new, k)
    ref = _reference(old, th1, b1, 0, k, mu)
    at = None
    if given:
        # (positions are given only for new answers sorted in [0, 2 pi), sharing no angle: fresh ones)
        th1 = np.sort(rng.uniform(0, 2 * np.pi, n_new))
        b1 = _batch(rng, n_new, k)
        ref = _reference(old, th1, b1, 0, k, mu)
        merged = np.argsort(np.concatenate([old["theta"], th1]), kind="stable")
        at = (np.flatnonzero(merged >= n_old), np.flatnonzero(merged < n_old))
    s.add(th1, b1, 0, at=at)
    assert set(s.fields) == set(ref)
    for name in s.fields:
        got, want = getattr(s, name), ref[name]
        assert got.shape == want.shape and got.dtype == want.dtype, name
        assert got.tobytes() == want.tobytes(), name
    assert np.all(np.diff(s.theta) >= 0)


def test_merge_keeps_old_before_new_at_a_tie(monkeypatch):
    # one angle shared: the old answer (level 2) stays first, the new one (level 0) follows it
    monkeypatch.setattr(_Support, "_raise", lambda self, at_new: None)
    rng = np.random.default_rng(5)
    k = 3
    s = _Support(k, 4, np.full(k, 0.5), np.eye(3 * k))
    s.add(np.array([1.0, 2.0]), _batch(rng, 2, k), 2)
    s.add(np.array([2.0, 0.5]), _batch(rng, 2, k), 0)
    assert s.theta.tolist() == [0.5, 1.0, 2.0, 2.0]
    assert s.level.tolist() == [0, 2, 2, 0]
