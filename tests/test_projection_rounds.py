"""Fewer refinement rounds and fewer interior-point solves at tol 1e-6: junction edges split
evenly when far above their share, junction seeds from both ends, shorter Newton steps."""

import warnings

import numpy as np
import pytest

import poise
from poise import _newton, _polygon, projection
from poise._newton import NewtonSolver
from poise.testing import random_wide_stance

TOL = 1e-6


def _wide(i):
    return random_wide_stance(np.random.default_rng([7, 6, i]), 6)


def _run(c):
    rounds = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = poise.project(c, tol=TOL, on_progress=lambda n, g: rounds.append(g))
    return r, len(rounds)


def test_junction_split_needs_fewer_rounds_for_the_same_certified_gap(monkeypatch):
    stances = [_wide(i) for i in range(4)]
    counts = {}
    for split in (1, 4):
        monkeypatch.setattr(projection, "_JUNCTION_SPLIT", split)
        total = 0
        for c in stances:
            r, n = _run(c)
            assert r.status == "bounded" and r.converged and r.gap <= TOL
            # the certified polygons: every inner vertex inside the outer polygon
            assert _polygon.distance_to_polygon(r.outer, r.inner).max() <= 1e-12 * c.scale
            total += n
        counts[split] = total
    assert counts[4] < counts[1]


@pytest.fixture
def newton_counts(monkeypatch):
    """How many queries the Newton kernel was given and how many it solved."""
    seen = {"asked": 0, "solved": 0}
    real = NewtonSolver.solve_many

    def counting(self, *args, **kwargs):
        out = real(self, *args, **kwargs)
        if out is not None:
            seen["asked"] += len(out[0])
            seen["solved"] += int(out[0].sum())
        return out

    monkeypatch.setattr(NewtonSolver, "solve_many", counting)
    return seen


def test_shorter_newton_steps_leave_fewer_queries_to_clarabel(newton_counts, monkeypatch):
    if not NewtonSolver(poise._conic.ForceModel(_wide(0), "exact")).compiled:
        pytest.skip("the step cap applies to the compiled kernel")
    stances = [_wide(i) for i in range(3)]
    failed = {}
    for cap, iters in ((0.5, 25), (_newton.STEP_CAP, _newton.KERNEL_MAX_ITER)):
        monkeypatch.setattr(_newton, "STEP_CAP", cap)
        monkeypatch.setattr(_newton, "KERNEL_MAX_ITER", iters)
        newton_counts.update(asked=0, solved=0)
        for c in stances:
            r, _ = _run(c)
            assert r.converged and r.gap <= TOL
        failed[cap] = newton_counts["asked"] - newton_counts["solved"]
    assert failed[_newton.STEP_CAP] < failed[0.5]
