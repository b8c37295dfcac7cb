"""project()'s cheap pre-check (projection._plainly_spread) against the checks it skips:
Contacts.is_collinear (an SVD) and the rounding-collinear warning."""

import warnings

import numpy as np
import pytest

from poise._region_build import _warn_rounding_collinear
from poise.contacts import Contacts, _clearly_not_collinear, _collinear
from poise.errors import PoiseWarning
from poise.projection import _plainly_spread


def _near_lines():
    """Stances on a tilted line, pushed off it by 0 to 1 of their size, near and far from the origin."""
    rng = np.random.default_rng(17)
    out = []
    for _ in range(300):
        k = int(rng.integers(3, 13))
        t = np.sort(rng.uniform(-1, 1, k))
        t[1:] += 1e-3 * np.arange(1, k)  # (no coincident contacts)
        direction = rng.normal(size=3)
        direction /= np.linalg.norm(direction)
        off = 10.0 ** rng.uniform(-17, 0) * rng.normal(size=(k, 3)) * (rng.random() < 0.9)
        size = 10.0 ** rng.uniform(-3, 3)
        origin = rng.choice([0.0, 1e3, 1e5]) * rng.normal(size=3)
        pts = origin + size * (t[:, None] * direction + off)
        try:
            out.append(Contacts(pts, [[0, 0, 1]] * k, 0.5))
        except Exception:  # (contacts that coincide after rounding)
            continue
    return out


STANCES = _near_lines()


def _warns(c):
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        _warn_rounding_collinear(c, 1e-2, c.is_collinear)
    return any(issubclass(w.category, PoiseWarning) for w in got)


def test_a_plainly_spread_stance_is_neither_collinear_nor_warned_about():
    n_spread = n_not = 0
    for c in STANCES:
        if _plainly_spread(c):
            n_spread += 1
            assert not c.is_collinear
            assert not _warns(c)
        else:
            n_not += 1
    # the sample has both kinds, and the test is not decided on easy stances only
    assert n_spread >= 40 and n_not >= 40


def test_the_gram_test_never_contradicts_the_svd():
    n = 0
    for c in STANCES:
        if _clearly_not_collinear(c.points):
            n += 1
            assert not _collinear(c.points)
    assert n >= 40


@pytest.mark.parametrize("k", [3, 4, 7])
def test_collinear_stances_are_not_plainly_spread(k):
    pts = np.outer(np.arange(k, dtype=float), [1.0, 0.5, 0.2]) + [1e5, 0, 0]
    c = Contacts(pts, [[0, 0, 1]] * k, 0.5)
    assert c.is_collinear and not _plainly_spread(c) and not _clearly_not_collinear(c.points)
