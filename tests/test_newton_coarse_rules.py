"""The coarse path's Newton kernel skips overdetermined active sets (``S + 3 T > 4``, see
:data:`poise._newton_kernel.OVERDETERMINED`), checked against independent computations:

* the rule's premise: on the coarse kernel's own Newton calls over wide stances, every such
  attempt, run alone and to the end by the unchanged iteration (``stall_from`` 0), fails the
  kernel's verification (the rule loses no answer those attempts would have given);
* with the rule on, each answer the kernel accepts is a certified optimum (numpy KKT check) and
  the same as the unchanged iteration's where both accept;
* the rule is off on the existing route (``stall_from`` 0): that iteration is unchanged;
* the fast path's regions stay right: certified gap within ``tol``, and their polygons sandwich the
  interior-point solver's region (``solver="clarabel"``).
"""

import numpy as np
import pytest

import poise
from poise import _coarse_kernel, _newton_kernel
from poise.testing import random_wide_stance

from test_newton_stall import _kkt_gap, _recorded_newton_calls, _run

needs_kernel = pytest.mark.skipif(_coarse_kernel.kernel() is None, reason="numba missing or disabled")


def _overdetermined(pattern) -> bool:
    return int((pattern == 1).sum()) + 3 * int((pattern == 2).sum()) > 4


def _one_alternative(call, q, alt, repairs=0):
    """Query ``q`` of a recorded call with only its alternative ``alt`` and ``repairs`` repairs."""
    a = list(call)
    a[0] = call[0][q : q + 1].copy()
    a[1] = call[1][q : q + 1, alt : alt + 1].copy()
    a[2] = call[2][q : q + 1, alt : alt + 1].copy()
    a[3] = call[3][q : q + 1, alt : alt + 1].copy()
    a[14] = repairs
    return tuple(a)


@needs_kernel
def test_overdetermined_attempts_never_verify(monkeypatch):
    calls = _recorded_newton_calls(monkeypatch, ks=(4, 12), n=5)
    n_over = 0
    for call in calls:
        pats = call[1]
        for q in range(pats.shape[0]):
            for alt in range(pats.shape[1]):
                p = pats[q, alt]
                if (p < 0).any() or not _overdetermined(p):
                    continue
                n_over += 1
                one = _one_alternative(call, q, alt)
                _, _, ok = _run(one, 0)  # the unchanged iteration, all its steps
                assert not ok[0]
                _, _, ok_skip = _run(one, 10)
                assert not ok_skip[0]
    assert n_over > 0  # (the wide stances do ask for such sets: the rule is exercised)


@needs_kernel
def test_rule_keeps_certified_optima_and_is_off_by_default(monkeypatch):
    calls = _recorded_newton_calls(monkeypatch, ks=(6, 12), n=4)
    n_ok = n_same = 0
    for call in calls:
        y0, v0, ok0 = _run(call)
        yz, vz, okz = _run(call, 0)
        assert np.array_equal(ok0, okz) and np.array_equal(y0, yz) and np.array_equal(v0, vz)
        y1, v1, ok1 = _run(call, 10)
        for q in np.flatnonzero(ok1):
            n_ok += 1
            assert _kkt_gap(call, q, y1[q], v1[q]) < 1e-9
            if ok0[q]:
                n_same += 1
                np.testing.assert_allclose(v1[q], v0[q], atol=1e-8)
    assert n_ok > 0 and n_same > 0.9 * n_ok


def _inside(poly, pts, slack):
    e = np.roll(poly, -1, axis=0) - poly
    nrm = np.column_stack([e[:, 1], -e[:, 0]])
    keep = np.hypot(nrm[:, 0], nrm[:, 1]) > 0
    nrm = nrm[keep] / np.hypot(nrm[keep, 0], nrm[keep, 1])[:, None]
    return bool(((pts @ nrm.T - np.einsum("ij,ij->i", nrm, poly[keep])) <= slack).all())


@needs_kernel
@pytest.mark.parametrize("k", [4, 12])
def test_fast_regions_sandwich_clarabel(k):
    for i in range(6):
        c = random_wide_stance(np.random.default_rng([23, k, i]), k)
        fast = poise.region(c, method="numeric", tol=1e-2)
        ref = poise.project(c, tol=1e-2, solver="clarabel")
        assert fast.status == ref.status == "bounded"
        assert fast.converged and fast.gap <= 1e-2
        slack = 1e-9 * c.scale
        # both contain the true region's inner polygons and lie in each other's outer ones
        assert _inside(ref.outer, fast.inner, slack) and _inside(fast.outer, ref.inner, slack)
