"""Shared helpers of the SSS-arc tests: the states of every traced arc, and random arc inputs."""

import numpy as np

from poise.boundary import analytic_region
from poise.boundary import sss as S
from poise.testing import random_wide_stance


def wide_tripods(n, seed):
    """``n`` wide tame tripods of issue 11's distribution, seeded ``[seed, i]``."""
    return [random_wide_stance(np.random.default_rng([seed, i]), k=3, tame=True) for i in range(n)]


def arc_states(cases):
    """``(geometry, theta, y)`` of every traced SSS arc of ``analytic_region(c)`` for each stance
    ``c`` of ``cases`` (the arcs' end points dropped)."""
    got = []
    real = S.trace_arc

    def spy(geom, *args, **kwargs):
        out = real(geom, *args, **kwargs)
        got.append((geom, out[0][1:-1], out[1][1:-1]))
        return out

    S.trace_arc = spy
    try:
        for c in cases:
            analytic_region(c)
    finally:
        S.trace_arc = real
    return got


def random_arc(rng, m):
    """Two end states and ``m - 1`` sorted coarse nodes between, with random (not physical) values:
    ``(T, Y, XY, D, tc, yc, dc, lam, u)``."""
    T = np.sort(rng.uniform(-1, 2, size=2))
    Y, D = rng.normal(size=(2, 4)), rng.normal(size=(2, 4))
    XY = rng.normal(scale=0.3, size=(2, 2))
    tc = np.sort(rng.uniform(T[0], T[1], size=m - 1))
    yc, dc = rng.normal(size=(m - 1, 4)), rng.normal(size=(m - 1, 4))
    lam = rng.uniform(0.1, 1.0, size=(3, m - 1))
    u = [np.ascontiguousarray(rng.normal(size=(3, m - 1))) for _ in range(3)]
    return T, Y, XY, D, tc, yc, dc, lam, u
