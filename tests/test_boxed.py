"""Box-clipped unbounded regions (:mod:`poise._boxed`): queries whose unclipped maximizer lies in the
box are answered by the unclipped program (Newton), the rest with the box rows. The region must be
the one every query with the box rows gives, within both regions' certificates, and certified
itself; and the box rows must answer only the box's sides, corners and the directions near the
recession cone, a few dozen queries where the old route sent all of them (600 to 1300 on these
stances, the slowest of ``benchmarks/bench_extreme.py``)."""

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import poise
from poise import _boxed, projection
from poise.testing import assert_regions_close

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import fuzz  # noqa: E402


def _fuzz_stance(i, seed=7):
    _, p, n, mu = fuzz.random_stance(np.random.default_rng([seed, i]))
    return poise.Contacts(p, n, mu)


def _project(c, monkeypatch, boxed, **kw):
    """``(region, the boxed oracle or None)`` with the new route on or off."""
    made = []
    real = _boxed._BoxedOracle.__init__

    def record(self, *a, **k):
        real(self, *a, **k)
        made.append(self)

    monkeypatch.setattr(projection, "_USE_BOXED_NEWTON", boxed)
    monkeypatch.setattr(_boxed._BoxedOracle, "__init__", record)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = poise.project(c, **kw)
    return r, (made[0] if made else None)


@pytest.mark.parametrize("i", [104, 894])
def test_boxed_region_matches_the_box_rows_route(i, monkeypatch):
    c = _fuzz_stance(i)
    new, oracle = _project(c, monkeypatch, True, tol=1e-6)
    old, none = _project(c, monkeypatch, False, tol=1e-6)
    assert none is None and oracle is not None
    assert new.status == old.status == "unbounded" and new.converged and old.converged
    assert fuzz.check_region(c, new) == []
    assert_regions_close(new, old, 0.0)
    np.testing.assert_allclose(new.unbounded_directions, old.unbounded_directions)
    # most answers came from the unclipped program; the box rows answered only a few dozen,
    # where the old route asked them every query
    assert oracle.n_free >= 0.8 * new.n_solves
    assert oracle.clipped.n_solves <= 80 < 0.2 * old.n_solves


def test_boxed_answers_are_the_clipped_programs():
    """Direction by direction, the boxed oracle's answers against the clipped program's: the same
    support value within both certificates, every point in the box and below the other's bound."""
    c = _fuzz_stance(894)
    box = projection._default_box(c)
    rays = projection._recession_rays(c)
    both = _boxed._BoxedOracle(c, box, rays)
    ref = poise._oracle._ExactOracle(c, box)
    th = 0.05 + 2 * np.pi * np.arange(64) / 64
    d = np.column_stack([np.cos(th), np.sin(th)])
    a, b = both.query_many(d), ref.query_many(d)
    assert a.status == b.status == ["optimal"] * 64
    lo, hi = both.box
    assert ((a.xy >= lo) & (a.xy <= hi)).all()
    va, vb = np.einsum("ij,ij->i", d, a.xy), np.einsum("ij,ij->i", d, b.xy)
    # (the clipped program's points satisfy the box rows to Clarabel's feasibility tolerance, a
    # few 1e-8 here, normalized; the boxed answers' bounds are never above the exact box's support)
    assert (va <= b.upper + 1e-12).all() and (vb <= a.upper + 1e-7).all()
    assert np.abs(va - vb).max() <= 1e-6
    # some of them were answered without the box rows, some with
    assert 0 < both.n_free < 64


@pytest.mark.parametrize("i", [15, 238])
def test_box_sides_close_like_the_box_rows_route(i, monkeypatch):
    # walls squeezed from all sides: the recession cone is the plane, the clipped region the box,
    # every answer on its sides or corners. Those answers share their contacts' states, but the
    # sides are straight: they must close by Bretl's normals (about 20 solves), not be split as
    # smooth pieces (240 solves before that was told apart)
    # (such a stance keeps the box rows' route, projection._finite_somewhere; here it is made to
    # take the boxed one, whose answers then all come from the clipped program)
    c = _fuzz_stance(i)
    plain, none = _project(c, monkeypatch, True, tol=1e-6)
    assert none is None and len(plain.unbounded_directions) == 8  # (the plane)
    monkeypatch.setattr(projection, "_finite_somewhere", lambda rays: True)
    new, oracle = _project(c, monkeypatch, True, tol=1e-6)
    old, _ = _project(c, monkeypatch, False, tol=1e-6)
    assert oracle is not None and oracle.n_free == 0
    assert new.status == old.status == "unbounded" and new.converged
    assert new.n_solves <= old.n_solves + 4
    assert fuzz.check_region(c, new) == []
    assert_regions_close(new, old, 0.0)
