"""The coarse level of long SSS arcs (:func:`_sss_trace._coarse_fill`): the nodes the cubic of the
end states misses are re-guessed from their converged neighbours, the rest walked; checked against
continuation from the arc's start."""

from __future__ import annotations

import numpy as np
import pytest

from poise.boundary import _sss_trace as TR


@pytest.mark.parametrize("i", (16, 39))
def test_coarse_fill_matches_continuation_from_the_start(i, monkeypatch):
    """The coarse nodes :func:`_sss_trace._coarse_fill` recovers (from its neighbours' cubics, then
    walking what is left) are the states the continuation from the arc's start reaches: each is
    the unique KKT point with lambda > 0 at its normal, whichever guess led there."""
    from poise.boundary import analytic_region
    from poise.boundary import sss as S
    from poise.testing import random_wide_tripod

    got = []
    real = TR._coarse_fill

    def spy(geom, T, Y, D, tc, yc, ok, lam, uc, dc):
        out = real(geom, T, Y, D, tc, yc, ok, lam, uc, dc)
        got.append((geom, T, Y, D, tc, ok.copy(), out))
        return out

    monkeypatch.setattr(TR, "_coarse_fill", spy)
    analytic_region(random_wide_tripod(np.random.default_rng([11, 3, i])), tol=1e-7)
    assert got  # (these stances' long arcs defeat the cubic guess)
    for geom, T, Y, D, tc, ok0, out in got:
        if out is None:
            continue
        assert not ok0.all()
        yc, lam, uc, dc = out
        yr, okr, lamr, _, _, _ = TR._continue(geom, T[0], Y[0], D[0], tc, iters=20, ftol=1e-13)
        assert okr.all()
        scale = np.abs(yr).max()
        assert np.abs(yc - yr).max() <= 1e-6 * scale
        assert (lam > 0).all() and np.abs(lam - lamr).max() <= 1e-6 * np.abs(lamr).max()
        assert np.isfinite(dc).all()
        # every node solves the four SSS equations to the coarse level's tolerance (independent evaluation)
        assert np.abs(S._eval(geom, tc, yc)[0]).max() <= 10 * TR._PROVISIONAL
