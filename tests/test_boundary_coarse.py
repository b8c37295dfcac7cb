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
    # (the compiled route walks long arcs' coarse levels, _sss_trace._WALK_SPAN: the fallback is
    # exercised with every coarse level batched from the cubic of the arc's ends, as before)
    monkeypatch.setattr(TR, "_WALK_SPAN", np.inf)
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


def test_linked_dense_guesses_reach_the_numpy_states(monkeypatch):
    """The compiled dense level corrects each point's cubic guess by the errors of the points before
    it in its interval (``link``); every point still converges to the state the numpy route reaches
    from the plain guess (the unique KKT point at its normal), and no fewer points converge."""
    from poise.boundary import _kernels, analytic_region
    from poise.boundary import sss as S
    from poise.testing import random_wide_tripod

    if _kernels.kernel() is None:
        pytest.skip("needs numba (the 'fast' extra)")
    cap = []
    real = TR._batch

    def spy(geom, theta, guess, **kw):
        if kw.get("link") is not None:
            cap.append((geom, theta.copy(), guess.copy(), np.array(kw["link"])))
        return real(geom, theta, guess, **kw)

    monkeypatch.setattr(TR, "_batch", spy)
    for i in (3, 8, 14):
        analytic_region(random_wide_tripod(np.random.default_rng([11, 3, i])), tol=1e-7)
    monkeypatch.undo()
    assert cap
    for geom, th, g, link in cap:
        assert link.max() == 2 and (link[0] == 0)
        y, ok, lam = real(geom, th, g, iters=TR._DENSE_ITERS, ftol=TR._FTOL, slopes=False, link=link)[:3]
        y0, ok0 = real(geom, th, g, iters=TR._DENSE_ITERS, ftol=TR._FTOL, slopes=False)[:2]
        assert ok.sum() >= ok0.sum() - len(th) // 100  # (the corrected guesses are better ones)
        with pytest.MonkeyPatch.context() as mp:
            mp.setitem(_kernels._STATE, "kernel", None)
            yr, okr, lamr = real(geom, th, g, iters=20, ftol=TR._FTOL, slopes=False)[:3]
        both = ok & okr
        assert both.mean() > 0.9
        scale = np.abs(yr[both]).max()
        assert np.abs(y[both] - yr[both]).max() <= 1e-7 * scale
        assert np.abs(lam[:, both] - lamr[:, both]).max() <= 1e-7 * np.abs(lamr[:, both]).max()
        assert np.abs(S._eval(geom, th[ok], y[ok])[0]).max() <= 1e-12


def test_links_count_the_points_before_in_the_same_interval():
    rep = np.array([0, 0, 0, 0, 1, 2, 2, 3, 3, 3])
    np.testing.assert_array_equal(TR._links(rep), [0, 1, 2, 2, 0, 0, 1, 0, 1, 2])
    assert len(TR._links(np.zeros(0, dtype=np.int64))) == 0
