"""The first pass of :func:`poise.boundary.assemble._build_raw` (stances whose linear pieces are
small: the region is measured on arcs traced to ``1e-3`` of their size) is the answer where the
tolerance asked for is no finer: its arcs are not traced a second time, and the region keeps its
certificates (checked against the region at a much finer tolerance, an independent trace)."""

from __future__ import annotations

import numpy as np
import pytest

from poise import _polygon
from poise.boundary import analytic_region, assemble
from poise.testing import random_wide_tripod

#: wide tripods (issue 11's seeds ``[11, 3, i]``) whose linear pieces span less than a quarter of
#: the stance: the first pass runs on them
SMALL = (8, 89, 137, 154)


def _traced(monkeypatch, c, tol):
    """``(region, tolerances of the _arc calls)`` of ``analytic_region(c, tol=tol)``."""
    calls = []
    real = assemble._arc

    def spy(geom, lin, a, st, tol_abs):
        calls.append(tol_abs)
        return real(geom, lin, a, st, tol_abs)

    monkeypatch.setattr(assemble, "_arc", spy)
    r = analytic_region(c, tol=tol)
    monkeypatch.undo()
    return r, calls


@pytest.mark.parametrize("i", SMALL)
def test_coarse_tol_reuses_the_first_pass(i, monkeypatch):
    c = random_wide_tripod(np.random.default_rng([11, 3, i]))
    r, calls = _traced(monkeypatch, c, 1e-2)
    assert calls, "the stance has SSS arcs"
    # one tolerance only: the first pass's, each arc traced once
    assert len(set(calls)) == 1
    assert len(calls) == sum(p.type == "SSS" for p in r.pieces)
    # finer than the first pass: the arcs are traced again, at the finer tolerance
    r7, calls7 = _traced(monkeypatch, c, 1e-7)
    assert len(set(calls7)) == 2 and min(calls7) < 1e-3 * max(calls7)


@pytest.mark.parametrize("i", SMALL)
@pytest.mark.parametrize("tol", (1e-1, 1e-2, 1e-3))
def test_reused_first_pass_keeps_its_certificates(i, tol):
    """The coarse region's inner polygon lies inside the fine region's outer polygon and the fine
    inner polygon inside the coarse outer one (both sandwich the true region), and the coarse
    polygons are within the tolerance asked for of each other (the sags are certified)."""
    c = random_wide_tripod(np.random.default_rng([11, 3, i]))
    coarse = analytic_region(c, tol=tol)
    fine = analytic_region(c, tol=1e-9)
    assert coarse.status == fine.status == "bounded"
    size = float(np.ptp(fine.inner, axis=0).max())
    slack = 1e-9 * size
    assert _polygon.distance_to_polygon(np.asarray(fine.outer), np.asarray(coarse.inner)).max() <= slack
    assert _polygon.distance_to_polygon(np.asarray(coarse.outer), np.asarray(fine.inner)).max() <= slack
    # every outer vertex within tol * size of the inner polygon (Hausdorff of the sandwich)
    assert coarse.hausdorff <= tol * size * (1 + 1e-9)
    assert fine.area <= coarse.area_outer * (1 + 1e-12) and coarse.area <= fine.area_outer * (1 + 1e-12)
