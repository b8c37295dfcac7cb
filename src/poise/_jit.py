"""The optional numba compiler, shared by the compiled kernels (private).

``POISE_NUMBA=0`` (or ``false``, ``no``, ``off``) keeps every route on numpy. A kernel is compiled
with numba's on-disk cache first and without it if that fails (an unwritable or stale cache); if
both fail, or numba is missing or unusable with this numpy, the caller's numpy route is used.
"""

from __future__ import annotations

import os
import warnings


def numba_disabled() -> bool:
    """Whether ``POISE_NUMBA`` asks for numpy only."""
    return os.environ.get("POISE_NUMBA", "1").strip().lower() in ("0", "false", "no", "off")


def compile_kernel(build):
    """``build(numba, cache)`` (compiles and warms up a kernel, returns it) with the cache, then
    without it; ``None`` when numba is disabled, missing, or both attempts fail."""
    if numba_disabled():
        return None
    try:
        import numba
    except Exception:  # not installed, or not for this numpy: the numpy route is used
        return None
    for cache in (True, False):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return build(numba, cache)
        except Exception:
            continue
    return None
