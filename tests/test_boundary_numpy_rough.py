"""The numpy route's extra Newton steps on points whose forces hold eq. 4a-4b only to more than
round-off (:func:`poise.boundary._sss_newton.repair`, issue 11): instead of the forces' polish, the
states are solved to 1 % of ``ftol`` as the compiled kernel's dense level does. Checked against
independent computations: eq. 1 and the cones re-evaluated at the returned forces, the same
boundary with the polish instead, and the compiled route."""

from __future__ import annotations

import numpy as np
import pytest
from _arcs import wide_tripods
from test_boundary_assemble import _check_forces

from poise.boundary import _kernels, analytic_region, fallback_counts
from poise.boundary import _sss_newton as SN

#: Stances of ``wide_tripods(40, 31)`` on which the numpy route takes the extra steps.
_ROUGH = (8, 17, 22, 24, 25, 28, 30, 37)


@pytest.fixture(scope="module")
def stances():
    cs = wide_tripods(40, 31)
    return [cs[i] for i in _ROUGH]


def _sss_points(r):
    return np.vstack([p.points for p in r.pieces if p.type == "SSS"])


def test_rough_steps_run_and_forces_hold_eq1(numpy_only, stances):
    fallback_counts(reset=True)
    for c in stances:
        r = analytic_region(c, tol=1e-7)
        _check_forces(c, r)
    counts = fallback_counts(reset=True)
    # the path is exercised here (else this test checks nothing of it) and replaces the polish
    assert counts.get("rough_steps", 0) >= len(stances) // 2
    assert counts.get("polish_forces", 0) < counts["rough_steps"]


def test_rough_steps_give_the_polished_boundary(numpy_only, stances, monkeypatch):
    """With the extra steps or with the polish the SSS points are the same support points (same
    normals, both converged): equal to far below the sampling tolerance."""
    with_steps = [analytic_region(c, tol=1e-7) for c in stances]
    monkeypatch.setattr(SN, "_ROUGH_STEPS", False)
    fallback_counts(reset=True)
    polished = [analytic_region(c, tol=1e-7) for c in stances]
    assert fallback_counts(reset=True).get("polish_forces", 0) > 0
    for c, a, b in zip(stances, with_steps, polished):
        pa, pb = _sss_points(a), _sss_points(b)
        assert pa.shape == pb.shape
        assert np.abs(pa - pb).max() <= 1e-9 * c.scale
        assert abs(a.area - b.area) <= 1e-9 * a.area


def test_rough_steps_match_the_compiled_route(stances):
    if _kernels.kernel() is None:
        pytest.skip("compiled kernel not available")
    compiled = [analytic_region(c, tol=1e-7) for c in stances]
    state = dict(_kernels._STATE)
    try:
        _kernels._STATE["tried"], _kernels._STATE["kernel"] = True, None
        numpy_ = [analytic_region(c, tol=1e-7) for c in stances]
    finally:
        _kernels._STATE.update(state)
    for a, b in zip(numpy_, compiled):
        assert abs(a.area - b.area) <= 1e-6 * b.area
        # each route's certified inner polygon lies inside the other's outer one
        assert a.area <= b.area_outer * (1 + 1e-12)
        assert b.area <= a.area_outer * (1 + 1e-12)
