"""Audit (round 2): the queries refuse non-finite and non-numeric input with an InputError (NaN
used to come back as a NaN margin or a silent False)."""

import numpy as np
import pytest

import poise

BAD_POINTS = [[np.nan, 0.0], [np.inf, 0.1], [[0.2, 0.2], [0.1, -np.inf]]]


@pytest.fixture(scope="module")
def regions():
    tri = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.5)
    quad = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.2]], [[0, 0, 1]] * 3 + [[0.3, 0, 1]], 0.5)
    return tri, poise.region(tri), poise.region(quad)


@pytest.mark.parametrize("bad", BAD_POINTS)
@pytest.mark.parametrize("query", ["margin", "margin_bounds", "contains", "contains_outer"])
def test_region_queries_refuse_non_finite_points(regions, query, bad):
    for r in regions[1:]:
        call = {"margin": r.margin, "margin_bounds": r.margin_bounds, "contains": r.contains,
                "contains_outer": lambda p, r=r: r.contains(p, polygon="outer")}[query]
        with pytest.raises(poise.InputError, match="finite"):
            call(bad)
        # the same call on finite points answers (the check is not a blanket refusal)
        good = np.nan_to_num(np.asarray(bad, dtype=float), nan=0.1, posinf=0.2, neginf=0.3)
        call(good)


def test_margin_of_finite_points_is_unchanged_by_the_check(regions):
    _c, r, _r4 = regions
    m = r.margin([[0.25, 0.25], [1.0, 1.0]])
    assert abs(m[0] - 0.25) <= 1e-12 and abs(m[1] + np.sqrt(0.5)) <= 1e-12


@pytest.mark.parametrize("kwargs", [
    {"at": "abc"},
    {"forces": [["a", 0, 1]] * 3},
    {"forces": [[0, 0, 0.5], [0, 0, 0.5], [0, 0, 0]], "direction": "down"},
    {"forces": [[0, 0, 0.5], [0, 0, 0.5], [0, 0, 0]], "direction": [np.nan, 1.0]},
    {"forces": [[0, 0, 0.5], [0, 0, 0.5], [0, 0, 0]], "active": {"lift": ["two"], "roll": [0, 1]}},
    {"forces": [[0, 0, 0.5], [0, 0, 0.5], [0, 0, 0]], "active": [[2], [0, 1], []]},
    {"forces": [[0, 0, 0.5], [0, 0, 0.5], [0, 0, 0]], "active": {"lift": [2.5], "roll": [0, 1]}},
])
def test_onset_twist_refuses_malformed_arguments(regions, kwargs):
    c = regions[0]
    with pytest.raises(poise.InputError):
        poise.onset_twist(c, **kwargs)


def test_onset_twist_with_a_piece_refuses_a_non_numeric_point(regions):
    _c, r, _r4 = regions
    piece = r.pieces[0] if len(r.pieces) else None
    if piece is None:
        pytest.skip("no typed pieces")
    with pytest.raises(poise.InputError, match="xy"):
        poise.onset_twist(regions[0], piece, xy="centre")
