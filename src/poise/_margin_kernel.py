"""Compiled kernel of the polygon signed distance (optional: needs numba, ``pip install "poise[fast]"``).

The same arithmetic as :func:`poise._polygon._signed_distance_fast` (and tested against it), point
by point in scalar code: numpy's route makes a few passes over a ``points x edges`` matrix, this one
a single pass in registers. ``POISE_NUMBA=0`` keeps numpy (read once, on first use).
"""

from __future__ import annotations

import math
import os
import warnings

import numpy as np

_STATE = {"tried": False, "kernel": None}


def kernel():
    """The compiled :func:`_signed_distance`, or ``None`` (no numba, ``POISE_NUMBA=0``, or it failed)."""
    if not _STATE["tried"]:
        _STATE["tried"] = True
        _STATE["kernel"] = _compile()
    return _STATE["kernel"]


def _compile():
    if os.environ.get("POISE_NUMBA", "1").strip().lower() in ("0", "false", "no", "off"):
        return None
    try:
        import numba
    except Exception:  # not installed, or not for this numpy: the numpy route is used
        return None
    for cache in (True, False):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                fn = numba.njit(cache=cache, nogil=True)(_signed_distance)
                sq = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
                a = np.array([[0.0, -1.0], [1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
                fn(sq, a, np.array([0.0, 1.0, 1.0, 0.0]), np.zeros((1, 2)), np.zeros(1))
            return fn
        except Exception:
            continue
    return None


def _signed_distance(P, a, b, Q, out):
    """Signed distance of each row of ``Q`` to the polygon ``P`` (ccw, no zero-length edge) with
    unit outward edge normals ``a`` and offsets ``b``: inside ``-max_j (a_j . q - b_j)``; outside
    the nearest vertex's distance if ``q`` is in its normal cone (or a neighbour's), else the
    largest edge violation (see ``_polygon._signed_distance_fast``)."""
    m = P.shape[0]
    for k in range(Q.shape[0]):
        x = Q[k, 0]
        y = Q[k, 1]
        viol = -math.inf
        for i in range(m):
            g = a[i, 0] * x + a[i, 1] * y - b[i]
            if g > viol:
                viol = g
        if viol <= 0.0:
            out[k] = -viol
            continue
        best2 = math.inf
        jb = 0
        for i in range(m):
            dx = x - P[i, 0]
            dy = y - P[i, 1]
            d2 = dx * dx + dy * dy
            if d2 < best2:
                best2 = d2
                jb = i
        res = viol
        for sh in (0, -1, 1):
            j = (jb + sh) % m
            jn = (j + 1) % m
            jp = (j - 1) % m
            rx = x - P[j, 0]
            ry = y - P[j, 1]
            prev = rx * (P[j, 0] - P[jp, 0]) + ry * (P[j, 1] - P[jp, 1])
            nxt = rx * (P[jn, 0] - P[j, 0]) + ry * (P[jn, 1] - P[j, 1])
            if prev >= 0.0 and nxt <= 0.0:
                res = math.sqrt(rx * rx + ry * ry)
                break
        out[k] = -res
