"""Coincident contacts are found by a direct all-pairs test for small k and a k-d tree for large k
(``poise.contacts._coincident_pair``), against scipy's k-d tree as the oracle."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

import poise
from poise.contacts import _PAIRS_DIRECT_MAX, _coincident_pair


def _oracle(points, tol):
    pairs = cKDTree(points).query_pairs(tol, output_type="ndarray")
    if len(pairs) == 0:
        return None
    i, j = sorted(pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))][0].tolist())
    return int(i), int(j)


@pytest.mark.parametrize("k", [2, 3, 5, 12, _PAIRS_DIRECT_MAX, _PAIRS_DIRECT_MAX + 1, 200])
@pytest.mark.parametrize("seed", range(6))
def test_first_coincident_pair_matches_the_kd_tree(k, seed):
    rng = np.random.default_rng(1000 * k + seed)
    scale = 10.0 ** rng.uniform(-2, 3)
    points = rng.uniform(-1, 1, (k, 3)) * scale + rng.uniform(-1e3, 1e3, 3)
    tol = 1e-9 * scale
    assert _coincident_pair(points, tol) == _oracle(points, tol) is None
    # copies of other contacts, moved by well under / well over tol (never near the threshold)
    for n_copies in (1, 3):
        p = points.copy()
        dst = rng.choice(k, size=min(n_copies, k - 1), replace=False)
        for d in dst:
            src = int(rng.integers(k))
            if src != d:
                p[d] = p[src] + rng.normal(size=3) * 0.1 * tol
        near = p.copy()
        if k > 1:
            far_i = int(rng.integers(k))
            near[far_i] = near[(far_i + 1) % k] + np.array([3.0 * tol, 0.0, 0.0])  # 3 tol apart: not coincident
        for q in (p, near):
            assert _coincident_pair(q, tol) == _oracle(q, tol)


def test_contacts_with_coincident_points_are_refused_at_any_k():
    for k in (3, _PAIRS_DIRECT_MAX + 5):
        ang = np.linspace(0, 2 * np.pi, k, endpoint=False)
        x = np.c_[np.cos(ang), np.sin(ang), np.zeros(k)]
        x[k - 1] = x[1]
        with pytest.raises(poise.InputError, match=f"contacts 1 and {k - 1} coincide"):
            poise.Contacts(x, np.tile([0.0, 0.0, 1.0], (k, 1)), 0.5)
