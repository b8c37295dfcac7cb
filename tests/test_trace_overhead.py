"""The trace's per-arc and per-stance bookkeeping after its overhead cuts (branch ``trace``):
:func:`poise.boundary._sss_nodes._uneven`'s early exit, and the flat-built ``Geometry.MTAU`` and
unrolled :func:`poise.boundary._compact.scaled_geometry`, against independent computations."""

import numpy as np

from poise.boundary import _compact, _sss_nodes, sss
from poise.testing import random_wide_tripod


def _uneven_brute(nsub):
    """Both intervals of every neighbouring pair whose larger count is at least _UNEVEN_MIN and
    more than _UNEVEN times the smaller, by a plain loop."""
    sel = set()
    for i in range(len(nsub) - 1):
        a, b = int(nsub[i]), int(nsub[i + 1])
        if max(a, b) >= _sss_nodes._UNEVEN_MIN and max(a, b) > _sss_nodes._UNEVEN * min(a, b):
            sel |= {i, i + 1}
    return sorted(sel) or None


def test_uneven_matches_pairwise_definition():
    rng = np.random.default_rng(20261218)
    hit = miss = 0
    for trial in range(2000):
        m = int(rng.integers(1, 12))
        top = int(rng.choice([4, 15, 16, 17, 40, 400]))
        nsub = rng.integers(1, top + 1, size=m).astype(np.int64)
        got = _sss_nodes._uneven(nsub)
        want = _uneven_brute(nsub)
        if want is None:
            assert got is None
            miss += 1
        else:
            assert got is not None and got.tolist() == want
            hit += 1
    assert hit > 100 and miss > 100  # both branches exercised


def test_mtau_is_eq5_com_map():
    # eq. 5: the CoM (x, y) of unit weight is (-tau_y, tau_x), tau = sum_k x_k x f_k
    rng = np.random.default_rng(5)
    for i in range(20):
        c = random_wide_tripod(np.random.default_rng([11, 3, i]))
        geom, _, _ = _compact.scaled_geometry(c)
        F = rng.normal(size=(3, 3))  # (contact, component)
        tau = np.cross(geom.X, F).sum(axis=0)
        got = geom.MTAU @ F.T.reshape(9)  # forces laid out (component, contact)
        np.testing.assert_allclose(got, [-tau[1], tau[0]], rtol=1e-12, atol=1e-12)
        assert geom.MTAU.shape == (2, 9) and geom.MTAU.flags.c_contiguous


def test_scaled_geometry_is_the_numpy_expressions_bit_for_bit():
    for i in range(50):
        c = random_wide_tripod(np.random.default_rng([11, 3, i]))
        geom, x0, L = _compact.scaled_geometry(c)
        P = c.points
        assert np.array_equal(x0, P.mean(axis=0))
        assert L == c.scale
        assert np.array_equal(geom.X, (P - P.mean(axis=0)) / c.scale)
        ref = sss.Geometry((P - P.mean(axis=0)) / c.scale, c.normals, c.tangent_s, c.tangent_t, c.mu)
        for name in ("X", "N", "S", "T", "mu", "nu", "MTAU"):
            assert np.array_equal(getattr(geom, name), getattr(ref, name)), name
        assert geom.lists == ref.lists
