"""Refinements that cannot improve their gap stop early (projection._STALL_ROUNDS_SLIVER): contacts
collinear up to the rounding of their coordinates leave a sliver as wide as that rounding, whose gap
is held from the first rounds on. The early stop must give the region the longer run gives, within
the coordinates' rounding, certified, with the same kind of answer."""

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import poise
from poise import _polygon, projection

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import fuzz  # noqa: E402


def _fuzz_stance(i, seed=7):
    _, p, n, mu = fuzz.random_stance(np.random.default_rng([seed, i]))
    return poise.Contacts(p, n, mu)


def _run(c, monkeypatch, sliver, **kw):
    monkeypatch.setattr(projection, "_USE_SLIVER_STALL", sliver)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = poise.region(c, method="numeric", **kw)
    return r, [str(w.message) for w in caught if issubclass(w.category, poise.PoiseWarning)]


@pytest.mark.parametrize("i", [710, 67])
def test_rounding_sliver_stops_after_a_few_rounds_without_gain(i, monkeypatch):
    c = _fuzz_stance(i)
    assert projection._rounding_sliver(c)
    # (with the world coordinates' floor, a sliver this far out stops sooner still, told before the
    # work: measured at the end; the stall itself is measured without that floor)
    floored, _ = _run(c, monkeypatch, True, tol=1e-2)
    monkeypatch.setattr(projection, "_world_spacing", lambda norm, xy: 0.0)
    new, warned_new = _run(c, monkeypatch, True, tol=1e-2)
    old, warned_old = _run(c, monkeypatch, False, tol=1e-2)
    assert new.status == old.status == "bounded" and not new.converged and not old.converged
    assert any("did not reach" in w for w in warned_new) and any("did not reach" in w for w in warned_old)
    # fewer solves: the ten rounds of nothing are three
    assert new.n_solves <= old.n_solves - 5
    assert fuzz.check_region(c, new) == []
    # the same sliver: each region's inner polygon within the other's outer one, to a few units in
    # the last place of the coordinates (the sliver is about that wide)
    ulp = float(np.spacing(np.abs(c.points).max()))
    assert _polygon.distance_to_polygon(old.outer, new.inner).max() <= 4 * ulp
    assert _polygon.distance_to_polygon(new.outer, old.inner).max() <= 4 * ulp
    assert floored.n_solves <= new.n_solves and not floored.converged
    assert fuzz.check_region(c, floored) == []


def test_rounding_sliver_test_is_the_warnings():
    # the stop's test is the rounding-collinear warning's: on these stances one holds where the other does
    for i in [710, 67, 0, 1, 2, 3, 4, 5]:
        c = _fuzz_stance(i)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            projection._warn_rounding_collinear(c, 1e-2)
        assert projection._rounding_sliver(c) == any("up to the rounding" in str(w.message) for w in caught)
