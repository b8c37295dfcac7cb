"""The sag bound of :func:`._sss_trace._sag_all_np` for a single interval, on plain floats (private).

Every traced SSS arc asks for it twice on the numpy route (:func:`.assemble._arc`'s chord test and
:func:`._sss_trace.trace_arc`'s first bound), where the array arithmetic costs about 25 us in
numpy's per-call overhead; this costs about 4 us and gives the same bits (the same operations in
the same order, the functions of the angles numpy's own).
"""

from __future__ import annotations

import math

import numpy as np


def _sag_pair_np(xy, t):
    """:func:`._sss_trace._sag_all_np` of two points (every arc's first bound, and the chord test of
    :func:`.assemble._arc`) on plain floats: at one interval numpy's cost is per call (25 us). The
    same operations in the same order, the functions of the angles numpy's own (on scalars), so
    the bound is the same to the bit."""
    (xa, ya), (xb, yb) = xy.tolist()
    ta, tb = float(t[0]), float(t[1])
    cx, cy = xb - xa, yb - ya
    dt = tb - ta
    cl = float(np.hypot(cx, cy))
    num = (float(np.cos(ta)) * cx + float(np.sin(ta)) * cy) * (float(np.cos(tb)) * cx + float(np.sin(tb)) * cy)
    den = cl * float(np.sin(dt))
    if den != 0.0:
        dist = abs(num / den)
    else:  # (what numpy's division gives, without its warning)
        dist = math.nan if num == 0.0 or num != num else math.inf
    adt = abs(dt)
    cap = 0.5 * cl * float(np.tan(0.5 * adt))
    return np.array([math.inf if adt >= math.pi else (dist if dist <= cap else cap)])
