"""Compiled kernel of the Graham scan of :func:`poise._polygon.star_hull_indices` (optional: needs
numba, ``pip install "poise[fast]"``).

The scan is a Python loop over every support point, once or twice per refinement round and again
when the region is assembled: about 1 ms for the 1,000 to 3,000 points of a region at tol 1e-6.
The kernel runs the same loop, with the same exact cross-product signs (no fast-math), so it
returns the same indices. ``POISE_NUMBA=0`` (see :mod:`poise._jit`) keeps the Python loop.
"""

from __future__ import annotations

import numpy as np

from ._jit import compile_kernel, load_once

_STATE = {"tried": False, "kernel": None}


def kernel():
    """The compiled :func:`graham_scan`, or ``None`` (no numba, ``POISE_NUMBA=0``, or it failed)."""
    return load_once(_STATE, _compile)


def _compile():
    def build(numba, cache):
        fn = numba.njit(cache=cache, nogil=True)(graham_scan)
        fn(np.array([0.0, 1.0, 0.0]), np.array([-1.0, 0.0, 1.0]), np.array([0, 1, 2], dtype=np.int64))
        return fn

    return compile_kernel(build)


def graham_scan(px, py, order):
    """Indices (ccw) of the hull vertices of the points ``(px, py)`` visited in ``order`` (their
    angular order about an interior point, starting at the lowest): a point is kept while the
    turn to the next is strictly counter-clockwise."""
    n = order.shape[0]
    stack = np.empty(n + 1, dtype=np.int64)
    top = 0
    for step in range(n + 1):
        j = order[step] if step < n else order[0]
        while top >= 2:
            a = stack[top - 2]
            b = stack[top - 1]
            cr = (px[b] - px[a]) * (py[j] - py[a]) - (py[b] - py[a]) * (px[j] - px[a])
            if cr > 0:
                break
            top -= 1
        stack[top] = j
        top += 1
    return stack[: top - 1].copy()
