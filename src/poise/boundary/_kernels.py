"""Compiled kernel of the SSS dual system (optional: needs numba, ``pip install "poise[fast]"``).

:func:`_sss_newton` is plain Newton on the four equations of :func:`poise.boundary.sss._core`, point
by point in scalar code: the numpy route evaluates every point of a batch in lockstep, at a cost
dominated by numpy's per-call overhead (a few dozen calls per Newton step, whatever the batch
size). The arithmetic is the same (and is tested against it); :func:`_sss_continue` is sequential
continuation over it. The robust fallbacks (damped Newton) stay in numpy.

**When the kernel is used** (start-up, issue 11). Importing numba alone takes longer (0.3-0.5 s)
than a whole analytic region on the numpy route (a few ms), and compiling the kernel takes several
seconds; neither is worth paying for one region (``poise region SCENE`` on the command line). So a
process starts on the numpy route, and the analytic route tells :func:`account` how long it took;
once a process has spent :data:`LOAD_AFTER_S` there, the kernel pays for itself and is loaded:

- from numba's on-disk cache, when a marker file says a previous process compiled this kernel
  (same source, numba, numpy and Python): a fraction of a second, once;
- otherwise a detached background process (``python -m poise.boundary._kernels``) compiles and
  caches it, while this process carries on with numpy and looks again every :data:`LOAD_AFTER_S`.
  Where no marker can be written (no writable cache directory) it is compiled in the foreground.

numba's cache goes to the package's ``__pycache__`` where that is writable, else to numba's
user-wide cache directory (``~/.cache/numba``, or ``NUMBA_CACHE_DIR``); poise's marker goes to
``POISE_CACHE_DIR``, else ``$XDG_CACHE_HOME/poise``, else ``~/.cache/poise``.

:func:`kernel` loads (or compiles) the kernel at once and returns it: benchmarks and tests call it
to use the compiled route from the first region, and so may users (``poise.boundary.load_kernel``).
Set the environment variable ``POISE_NUMBA=0`` to use numpy only (read when the kernel would be
loaded).
"""

from __future__ import annotations

import math
import sys
import warnings
from pathlib import Path

import numpy as np

from .. import _jit
from .._jit import numba_disabled
from . import _kernels_empty, _kernels_levels, _kernels_linear
from ._kernels_levels import _outer_lines, _sss_dense_nodes, _sss_sag  # noqa: F401 (compiled here, importable here)
from ._kernels_linear import _solve4 as _solve4_py  # (plain Python; compiled by _compile)

__all__ = ["kernel", "active", "continuation", "account"]

_STATE = {"tried": False, "kernel": None}

#: Seconds of analytic work in a process after which loading the compiled kernel pays for itself.
LOAD_AFTER_S = 0.2

_BUDGET = {"spent": 0.0, "next": LOAD_AFTER_S}


def kernel():
    """The compiled :func:`_sss_newton`, loading or compiling it now if that was not yet tried; or
    ``None`` (no numba, ``POISE_NUMBA=0``, or it failed to compile).

    Cached on disk by numba where it can write (see the module's docstring), else in memory only.
    """
    if not _STATE["tried"]:
        _STATE["tried"] = True
        _STATE["kernel"] = _compile()
        if _STATE["kernel"] is not None:
            _write_marker()
    return _STATE["kernel"]


def active():
    """The compiled kernel if this process has loaded it, else ``None`` (never loads: the hot paths
    call this)."""
    return _STATE["kernel"]


def account(seconds: float) -> None:
    """Record ``seconds`` of analytic work; load the kernel once :data:`LOAD_AFTER_S` is reached
    (see the module's docstring)."""
    if _STATE["tried"]:
        return
    _BUDGET["spent"] += seconds
    if _BUDGET["spent"] < _BUDGET["next"]:
        return
    _BUDGET["next"] = _BUDGET["spent"] + LOAD_AFTER_S
    if numba_disabled() or not _jit.numba_installed():
        _STATE["tried"] = True
        return
    marker = _marker_path()
    if marker is not None and marker.exists():
        kernel()  # from numba's cache
    elif marker is None or not _spawn_background(marker):
        kernel()  # nowhere to leave a marker (or no way to start a process): compile here


def _cache_dir() -> Path:
    """Where the marker goes (:func:`poise._jit.cache_dir`)."""
    return _jit.cache_dir()


def _sources():
    """The source files of the compiled analytic kernel (this file and the modules it compiles)."""
    return [__file__, _kernels_levels.__file__, _kernels_linear.__file__, _kernels_empty.__file__]


def _marker_path():
    """``<cache dir>/kernel-<key>.ready`` keyed by this file's source and the numba, numpy and
    Python versions (:func:`poise._jit.marker_path`); ``None`` where it cannot be written."""
    return _jit.marker_path("kernel", _sources())


def _write_marker() -> None:
    try:
        m = _marker_path()
        if m is not None:
            m.write_text("compiled\n")
    except OSError:
        pass


def _spawn_background(marker: Path) -> bool:
    """Start ``python -m poise.boundary._kernels`` detached (:func:`poise._jit.spawn_background`)."""
    return _jit.spawn_background(marker, "poise.boundary._kernels")


def _compile():
    # error_model="numpy": a float division by zero gives inf or nan (which every kernel's checks
    # reject: the point is not converged) instead of raising from compiled code, and no branch
    # per division
    if numba_disabled():
        return None
    try:
        import numba
    except Exception:  # not installed, or not for this numpy: the numpy route is used
        return None
    _jit.purge_stale_cache("boundary", _sources())  # (numba misses changes in the other files)
    global _solve4, _newton_into, _newton_jit, _CONTINUE, _ENCODE, _SAG, _DENSE, _OUTER, _POLISH, _LEVELS, _LINEAR
    for cache in (True, False):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # (numba's own warnings, e.g. an unwritable cache)
                _solve4 = numba.njit(cache=cache, nogil=True, error_model="numpy")(_solve4_py)
                _newton_into = numba.njit(cache=cache, nogil=True, error_model="numpy")(_sss_newton_into)
                fn = numba.njit(cache=cache, nogil=True, error_model="numpy")(_sss_newton)
                _newton_jit = fn
                cont = numba.njit(cache=cache, nogil=True, error_model="numpy")(_sss_continue)
                enc = numba.njit(cache=cache, nogil=True, error_model="numpy")(_sss_encode)
                levels = _compile_levels(numba.njit(cache=cache, nogil=True, error_model="numpy"))
                linear = _compile_linear(numba.njit(cache=cache, nogil=True, error_model="numpy"))
                sag, dense = _kernels_levels._sss_sag, _kernels_levels._sss_dense_nodes
                outer = _kernels_levels._outer_lines  # (a helper of the levels: compiled above)
                polish = numba.njit(cache=cache, nogil=True, error_model="numpy")(_sss_polish)
                e = np.eye(3)
                args = (np.zeros((3, 3)), e, e[[1, 2, 0]], e[[2, 0, 1]], np.ones(3))
                fn(*args, np.zeros(1), np.ones((1, 4)), 1, 1e-13, True, np.zeros(0, dtype=np.int64))
                cont(*args, 0.0, np.ones(4), np.zeros(4), np.full(1, 0.1), 1, 1e-13, 0)
                enc(np.ones((1, 3, 3)), *args[1:], np.zeros((1, 3)), np.zeros(1))
                sag(np.zeros((2, 2)), np.array([0.0, 0.1]), np.zeros(1))
                dense(np.array([0.0, 0.1]), np.ones((2, 4)), np.ones((2, 4)), np.array([2], dtype=np.int64),
                      np.zeros(1), np.zeros((1, 4)), np.zeros((1, 4)), np.zeros(1, dtype=np.int64))
                outer(np.zeros((2, 2)), np.array([0.0, 0.1]), np.zeros((2, 2)))
                polish(*args, np.ones((3, 1)), np.ones((3, 3, 1)), 1, np.zeros((3, 1)), np.zeros((3, 3, 1)))
                _warm_levels(levels)
                _warm_linear(linear)
            _CONTINUE = cont
            _ENCODE = enc
            _SAG = sag
            _DENSE = dense
            _OUTER = outer
            _POLISH = polish
            _LEVELS = levels
            _LINEAR = linear
            return fn
        except Exception:
            continue
    _solve4 = _solve4_py
    _newton_into = _sss_newton_into
    _newton_jit = _sss_newton
    _CONTINUE = None
    _ENCODE = None
    _SAG = None
    _DENSE = None
    _OUTER = None
    _POLISH = None
    _LEVELS = None
    _LINEAR = None
    for mod in (_kernels_levels, _kernels_linear, _kernels_empty):  # (the plain functions again)
        for name, fn in mod.PY_HELPERS.items():
            setattr(mod, name, fn)
    return None


def _compile_linear(jit):
    """``(linear_closed, corner, ssi_end_derivative, empty_proof, linear_front, tame_margins3)`` of :mod:`._kernels_linear`
    compiled by ``jit`` (its helpers rebound first, as in :func:`_compile_levels`)."""
    lv = _kernels_linear
    for mod in (lv, _kernels_empty):
        for name, fn in mod.PY_HELPERS.items():
            setattr(mod, name, jit(fn))
    # (_linear_front calls _linear_closed and _corner: helpers, compiled above)
    return (lv._linear_closed, lv._corner, jit(lv._ssi_end_derivative), jit(lv._empty_proof), jit(lv._linear_front),
            jit(lv._tame_margins3))


def linear_outputs(corners: bool = False):
    """Fresh output arrays of :func:`._kernels_linear._linear_closed`:
    ``(kind, ijk, theta, pts, frc, dual, phi)``; with ``corners`` that of
    :func:`._kernels_linear._linear_front` too: ``(..., corner)``."""
    n = _kernels_linear.MAX_PIECES
    out = (np.empty(n, dtype=np.int64), np.empty((n, 3), dtype=np.int64), np.empty(n), np.empty((n, 2, 2)),
           np.empty((n, 2, 3, 3)), np.empty((n, 4)), np.empty((n, 3)))
    return out + (np.empty((n, 2, 12)),) if corners else out


def _warm_linear(linear):
    """Compile :func:`_compile_linear`'s kernels for the argument types ``assemble`` passes."""
    closed, corner, ssi_end, empty, front, margins = linear
    X = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    N = np.array([[0.0, 0.0, 1.0]] * 3)
    S = np.array([[1.0, 0.0, 0.0]] * 3)
    T = np.array([[0.0, 1.0, 0.0]] * 3)
    mu = np.full(3, 0.5)
    closed(X, N, S, T, mu, np.array([0, 1, 2], dtype=np.int64), *linear_outputs())
    corner(X, N, S, T, mu, N[0].copy(), np.ones((2, 3, 3))[0], 0, 1, 2, np.zeros(3), np.zeros(4), np.zeros(3))
    ssi_end(X, N, S, T, mu, 0.1, 0, 1, 2, np.zeros(3), np.zeros(4))
    empty(X, N, S, T, mu, np.zeros(4))
    front(X, N, S, T, mu, N[0].copy(), np.array([0, 1, 2], dtype=np.int64), *linear_outputs(corners=True))
    for a in (X, N, mu):
        a.setflags(write=False)  # (a Contacts' arrays, as assemble._check_input passes them: read-only)
    margins(X, N, mu, np.empty(3))


def _compile_levels(jit):
    """The functions of :mod:`._kernels_levels` compiled by ``jit``: its helpers first, rebound in
    that module (so that the functions calling them are typed against the compiled ones), then
    ``(coarse_guess, to_dense, assemble_arc, merge_arc, to_dense_graded, coarse_counts, split_guess,
    split_merge, merge_arc_sag, refine_nodes, raw_layout, raw_region)``."""
    lv = _kernels_levels
    for name, fn in lv.PY_HELPERS.items():
        setattr(lv, name, jit(fn))
    return (jit(lv._coarse_guess), jit(lv._to_dense), jit(lv._assemble_arc), lv._merge_arc,
            lv._to_dense_graded, lv._coarse_counts,  # (helpers: compiled above)
            jit(lv._split_guess), jit(lv._split_merge), jit(lv._merge_arc_sag), jit(lv._refine_nodes), lv._raw_layout,
            jit(lv._raw_region))


def _warm_levels(levels):
    """Compile :func:`_compile_levels`' functions for the argument types the arc tracer passes."""
    (coarse_guess, to_dense, assemble_arc, merge_arc, to_dense_graded, coarse_counts, split_guess, split_merge,
     merge_arc_sag, refine_nodes, raw_layout, raw_region) = levels
    T, Y, D = np.array([0.0, 0.5]), np.ones((2, 4)), np.ones((2, 4))
    XY, F = np.array([[0.0, 0.0], [0.1, 0.0]]), np.ones((2, 3, 3))
    tc, yc = np.empty(2), np.empty((2, 4))
    coarse_guess(T, Y, D, 3, tc, yc)
    u = np.ones((3, 3, 2))
    X = np.eye(3)
    to_dense(X, T, Y, XY, D, tc, yc, np.ones((2, 4)), np.ones((3, 2)), u[0], u[1], u[2], 1e-3, 100)
    to_dense_graded(X, T, Y, XY, D, tc, yc, np.ones((2, 4)), np.ones((3, 2)), u[0], u[1], u[2], 1e-3, 100, 1.05, True)
    coarse_counts(X, T, XY, tc, np.ones((3, 2)), u[0], u[1], u[2], 1e-3, 100, 1.05, np.empty(3),
                  np.empty(3, dtype=np.int64))
    tn, gs = np.empty(3), np.empty((3, 4))
    split_guess(T, Y, D, tc, yc, np.ones((2, 4)), np.zeros(1, dtype=np.int64), 4, tn, gs)
    ok = np.ones(3, dtype=np.bool_)
    split_merge(tc, yc, np.ones((2, 4)), np.ones((3, 2)), u[0], u[1], u[2], tn, gs, gs, np.ones((3, 3)), u[0][:, :1].repeat(3, 1),
                u[0][:, :1].repeat(3, 1), u[0][:, :1].repeat(3, 1), ok)
    assemble_arc(X, T, Y, XY, F, D, tc, yc, np.ones((2, 4)), np.ones((3, 2)), u[0], u[1], u[2])
    merge_arc(X, T, Y, XY, F, D, np.zeros(2, dtype=np.int64), np.array([0.1, 0.2]), yc, np.ones((2, 4)),
              np.ones((3, 2)), u[0], u[1], u[2])
    merge_arc_sag(X, T, Y, XY, F, D, np.ones(1), np.zeros(2, dtype=np.int64), np.array([0.1, 0.2]), yc,
                  np.ones((2, 4)), np.ones((3, 2)), u[0], u[1], u[2])
    refine_nodes(T, Y, D, np.ones(1), np.zeros(1, dtype=np.int64), 1e-3)
    raw_layout(XY.copy(), T, np.array([0, 1]), 1.0, 0.0, 0.0, np.empty((1, 2)), np.empty((2, 2)), np.empty(2),
               np.empty((2, 2)))
    N = np.eye(3)
    N.setflags(write=False)  # (a Contacts' normals, as _region_raw passes them: read-only)
    raw_region(XY.copy(), T, np.ones((3, 3, 3)), np.array([2, 6], dtype=np.int64), N, 1.0, 0.0, 0.0, np.empty((1, 2)), np.empty((2, 2)),
               np.empty(2), np.empty((2, 2)), np.empty(2), np.empty((2, 3, 3)), np.empty((1, 3, 3)),
               np.empty(2, dtype=np.int64), np.empty((1, 2)), np.empty((2, 2)))


_ENCODE = None


def encoder():
    """The compiled :func:`_sss_encode`, or ``None`` (whenever :func:`active` is ``None``)."""
    return _ENCODE if _STATE["kernel"] is not None else None


def _sss_encode(F, N, S, T, mu, phi, err):
    """The compact SSS encoding of forces ``F`` (n, 3, 3) and how well it rebuilds them, point by
    point (the arithmetic of ``poise.region._encode_forces`` and ``_sss_decode``): each contact's
    cone angle ``phi_i = atan2(f_i . t_i, f_i . s_i)`` into ``phi`` (n, 3), and into ``err`` (n,)
    the largest difference between ``F`` and the forces rebuilt from ``phi`` (``u_i(phi_i)``,
    ``lambda`` from ``sum_i lambda_i u_i = e_z`` by Cramer's rule and one refinement step; ``inf``
    where the cone matrix is singular)."""
    u = np.empty((3, 3))
    cr = np.empty((3, 3))
    lam = np.empty(3)
    res = np.empty(3)
    for p in range(F.shape[0]):
        for i in range(3):
            fs = F[p, i, 0] * S[i, 0] + F[p, i, 1] * S[i, 1] + F[p, i, 2] * S[i, 2]
            ft = F[p, i, 0] * T[i, 0] + F[p, i, 1] * T[i, 1] + F[p, i, 2] * T[i, 2]
            phi[p, i] = math.atan2(ft, fs)
            r = math.sqrt(fs * fs + ft * ft)  # cos and sin of that angle, without evaluating them
            if r > 0.0:
                c = fs / r
                s_ = ft / r
            else:
                c = 1.0
                s_ = 0.0
            for j in range(3):
                u[i, j] = N[i, j] + mu[i] * S[i, j] * c + mu[i] * T[i, j] * s_
        for i in range(3):
            j = (i + 1) % 3
            k = (i + 2) % 3
            cr[i, 0] = u[j, 1] * u[k, 2] - u[j, 2] * u[k, 1]
            cr[i, 1] = u[j, 2] * u[k, 0] - u[j, 0] * u[k, 2]
            cr[i, 2] = u[j, 0] * u[k, 1] - u[j, 1] * u[k, 0]
        det = u[0, 0] * cr[0, 0] + u[0, 1] * cr[0, 1] + u[0, 2] * cr[0, 2]
        if not (det != 0.0 and math.isfinite(det)):
            err[p] = math.inf
            continue
        for i in range(3):
            lam[i] = cr[i, 2] / det
        for j in range(3):
            res[j] = lam[0] * u[0, j] + lam[1] * u[1, j] + lam[2] * u[2, j]
        res[2] -= 1.0
        for i in range(3):
            lam[i] -= (cr[i, 0] * res[0] + cr[i, 1] * res[1] + cr[i, 2] * res[2]) / det
        worst = 0.0
        for i in range(3):
            for j in range(3):
                d = abs(lam[i] * u[i, j] - F[p, i, j])
                if not d <= worst:
                    worst = d if d == d else math.inf
        err[p] = worst


_SAG = None
_DENSE = None
_OUTER = None
_POLISH = None
_LEVELS = None


_LINEAR = None


def linear_kernel():
    """The compiled :func:`._kernels_linear._linear_closed`, or ``None`` (whenever :func:`active` is
    ``None``)."""
    return _LINEAR[0] if _LINEAR is not None and _STATE["kernel"] is not None else None


def front_kernel():
    """The compiled :func:`._kernels_linear._linear_front`, or ``None`` (whenever :func:`active` is ``None``)."""
    return _LINEAR[4] if _LINEAR is not None and _STATE["kernel"] is not None else None


def margins_kernel():
    """The compiled :func:`._kernels_linear._tame_margins3`, or ``None`` (whenever :func:`active` is ``None``)."""
    return _LINEAR[5] if _LINEAR is not None and _STATE["kernel"] is not None else None


def corner_kernel():
    """The compiled :func:`._kernels_linear._corner`, or ``None`` (whenever :func:`active` is ``None``)."""
    return _LINEAR[1] if _LINEAR is not None and _STATE["kernel"] is not None else None


def ssi_end_kernel():
    """The compiled :func:`._kernels_linear._ssi_end_derivative`, or ``None`` (whenever :func:`active`
    is ``None``)."""
    return _LINEAR[2] if _LINEAR is not None and _STATE["kernel"] is not None else None


def empty_kernel():
    """The compiled :func:`._kernels_linear._empty_proof`, or ``None`` (whenever :func:`active` is
    ``None``)."""
    return _LINEAR[3] if _LINEAR is not None and _STATE["kernel"] is not None else None


def levels_kernel():
    """The compiled ``(coarse_guess, to_dense, assemble_arc, merge_arc, to_dense_graded, coarse_counts,
    split_guess, split_merge, merge_arc_sag, refine_nodes, raw_layout, raw_region)`` of
    :mod:`._kernels_levels`, or
    ``None`` (whenever :func:`active` is ``None``)."""
    return _LEVELS if _STATE["kernel"] is not None else None


def polish_kernel():
    """The compiled :func:`_sss_polish`, or ``None`` (whenever :func:`active` is ``None``)."""
    return _POLISH if _STATE["kernel"] is not None else None


def outer_kernel():
    """The compiled :func:`_outer_lines`, or ``None`` (whenever :func:`active` is ``None``)."""
    return _OUTER if _STATE["kernel"] is not None else None


def sag_kernel():
    """The compiled :func:`_sss_sag`, or ``None`` (whenever :func:`active` is ``None``)."""
    return _SAG if _STATE["kernel"] is not None else None


def dense_kernel():
    """The compiled :func:`_sss_dense_nodes`, or ``None`` (whenever :func:`active` is ``None``)."""
    return _DENSE if _STATE["kernel"] is not None else None


def _sss_polish(X, N, S, T, mu, lam, u, iters, lam_out, u_out):
    """Gauss-Newton on the forces ``lambda_i u_i(phi_i)`` so that eq. 4a-4b hold to round-off,
    point by point (``poise.boundary._sss_newton._polish_primal_np``, the same steps): ``lam``
    (3, m) and ``u`` (3 components, 3 contacts, m) in, the polished pair into ``lam_out`` and
    ``u_out``. Each step is the minimum-norm one, ``J^T (J J^T)^-1 r`` over ``(lambda, phi)``
    (four residuals, six unknowns); a singular ``J J^T`` leaves nan (the caller drops the point)."""
    m = lam.shape[1]
    phi = np.empty(3)
    lm = np.empty(3)
    U = np.empty((3, 3))
    dU = np.empty((3, 3))
    g = np.empty(3)
    dg = np.empty(3)
    J = np.empty((4, 6))
    r = np.empty(4)
    A = np.empty((4, 5))
    for p in range(m):
        for i in range(3):
            ut = u[0, i, p] * T[i, 0] + u[1, i, p] * T[i, 1] + u[2, i, p] * T[i, 2]
            us = u[0, i, p] * S[i, 0] + u[1, i, p] * S[i, 1] + u[2, i, p] * S[i, 2]
            phi[i] = math.atan2(ut, us)
            lm[i] = lam[i, p]
        for it in range(iters + 1):
            for i in range(3):
                c = math.cos(phi[i])
                s_ = math.sin(phi[i])
                for q in range(3):
                    U[i, q] = N[i, q] + mu[i] * (c * S[i, q] + s_ * T[i, q])
                    dU[i, q] = mu[i] * (-s_ * S[i, q] + c * T[i, q])
                g[i] = X[i, 0] * U[i, 1] - X[i, 1] * U[i, 0]
                dg[i] = X[i, 0] * dU[i, 1] - X[i, 1] * dU[i, 0]
            if it == iters:
                break
            for q in range(3):
                r[q] = lm[0] * U[0, q] + lm[1] * U[1, q] + lm[2] * U[2, q]
            r[3] = lm[0] * g[0] + lm[1] * g[1] + lm[2] * g[2]
            r[2] -= 1.0
            for i in range(3):
                for q in range(3):
                    J[q, i] = U[i, q]
                    J[q, 3 + i] = lm[i] * dU[i, q]
                J[3, i] = g[i]
                J[3, 3 + i] = lm[i] * dg[i]
            for a in range(4):
                for b in range(4):
                    acc = 0.0
                    for c6 in range(6):
                        acc += J[a, c6] * J[b, c6]
                    A[a, b] = acc
                A[a, 4] = r[a]
            if not _solve4(A):
                for i in range(3):
                    lm[i] = math.nan
                    phi[i] = math.nan
                continue
            for c6 in range(6):
                st = J[0, c6] * A[0, 4] + J[1, c6] * A[1, 4] + J[2, c6] * A[2, 4] + J[3, c6] * A[3, 4]
                if c6 < 3:
                    lm[c6] -= st
                else:
                    phi[c6 - 3] -= st
        for i in range(3):
            lam_out[i, p] = lm[i]
            for q in range(3):
                u_out[q, i, p] = U[i, q]


def continuation():
    """The compiled :func:`_sss_continue`, or ``None`` (whenever :func:`kernel` is ``None``)."""
    return _CONTINUE if _STATE["kernel"] is not None else None


def _sss_continue(X, N, S, T, mu, t0, y0, d0, theta, iters, ftol, max_halvings):
    """Sequential continuation of the SSS dual state from ``(t0, y0)`` (slope ``d0``) through the
    normals ``theta`` (m,), in order: each node is reached from the last accepted state by tangent
    predictor steps (``y + h dy/dtheta``) and plain Newton (:func:`_sss_newton`), a step that does
    not converge to ``ftol`` with positive forces being halved (at most ``max_halvings`` times in a
    row; a converged step lets the next one double).

    Every accepted state is a KKT point of the convex dual with ``lambda > 0``, hence *the* support
    point of its normal: the path only supplies first guesses, it cannot pick a wrong branch.

    Returns ``(y, ok, lam, u, dy, pres)`` as :func:`_sss_newton`, for the nodes ``theta``; after
    the first node that cannot be reached every later one has ``ok`` False.
    """
    m = theta.shape[0]
    y_out = np.empty((m, 4))
    ok_out = np.zeros(m, dtype=np.bool_)
    lam_out = np.full((3, m), np.nan)
    u_out = np.full((3, 3, m), np.nan)
    dy_out = np.full((m, 4), np.nan)
    pres = np.full(m, np.inf)
    y = y0.copy()
    d = d0.copy()
    t = t0
    th1 = np.empty(1)
    g1 = np.empty((1, 4))
    nolink = np.zeros(0, dtype=np.int64)
    # one point per Newton call: its outputs and work arrays allocated once, here
    yy, ok, lam, u, dy, pr = np.empty((1, 4)), np.zeros(1, dtype=np.bool_), np.empty((3, 1)), np.empty((3, 3, 1)), \
        np.empty((1, 4)), np.empty(1)
    mats = (np.empty((4, 4)), np.empty((3, 3)), np.empty((3, 3)), np.empty((4, 5)))
    vecs = np.empty((12, 4))
    for j in range(m):
        tj = theta[j]
        h = tj - t
        fails = 0
        reached = False
        while fails <= max_halvings:
            tt = t + h
            if (h > 0.0 and tt > tj) or (h < 0.0 and tt < tj) or h == 0.0:
                tt = tj
            th1[0] = tt
            for r in range(4):
                g1[0, r] = y[r] + (tt - t) * d[r]
            dy[0, 0] = dy[0, 1] = dy[0, 2] = dy[0, 3] = np.nan
            _newton_into(X, N, S, T, mu, th1, g1, iters, ftol, True, nolink, yy, ok, lam, u, dy, pr, mats, vecs)
            good = ok[0]
            for r in range(4):
                good = good and math.isfinite(dy[0, r])
            if not good:
                h *= 0.5
                fails += 1
                continue
            fails = 0
            for r in range(4):
                y[r] = yy[0, r]
                d[r] = dy[0, r]
            t = tt
            if tt == tj:
                for r in range(4):
                    y_out[j, r] = y[r]
                    dy_out[j, r] = d[r]
                ok_out[j] = True
                for k in range(3):
                    lam_out[k, j] = lam[k, 0]
                    for c in range(3):
                        u_out[c, k, j] = u[c, k, 0]
                pres[j] = pr[0]
                reached = True
                break
            h = 2.0 * h
        if not reached:
            for jj in range(j, m):
                y_out[jj, 0] = y_out[jj, 1] = y_out[jj, 2] = y_out[jj, 3] = np.nan
            break
    return y_out, ok_out, lam_out, u_out, dy_out, pres


def _sss_newton(X, N, S, T, mu, theta, y0, iters, ftol, slopes, link):
    """Newton on the SSS dual system at fixed normals, one point at a time.

    Parameters
    ----------
    X, N, S, T : ndarray, shape (3, 3)
        Contact points (scaled), normals and tangents, one row per contact.
    mu : ndarray, shape (3,)
    theta : ndarray, shape (n,)
        Normal angles [rad].
    y0 : ndarray, shape (n, 4)
        Starting states ``(a_x, a_y, a_z, b)``.
    iters : int
        Most Newton steps per point.
    ftol : float
        A point has converged when ``max |F| <= max(ftol, 1e-16 / min_k |c_k,t|)``.
    slopes : bool
        Also return ``dy/dtheta`` at the final states.
    link : ndarray of int64, shape (n,) or (0,)
        Where ``link[i] >= 1`` (and point ``i - 1`` converged), point ``i``'s guess is corrected by
        the error point ``i - 1``'s guess turned out to have (its converged state minus its
        guess); with ``link[i] >= 2`` (and ``i - 2`` converged) by the linear extrapolation of the
        last two errors, ``2 e_{i-1} - e_{i-2}``. For consecutive points of one interval of the
        dense level, whose cubic guesses err smoothly along the interval: most then converge in
        one Newton step instead of two. With a link a point stops at ``ftol / 100`` (or the
        relaxed level), and is accepted at ``ftol`` as always. Empty: the guesses as given.

    Returns
    -------
    y : ndarray, shape (n, 4)
    ok : ndarray of bool, shape (n,)
        ``max |F| <= ftol``, with positive finite force magnitudes (eq. 14) and no vanishing
        dual. (Points that stopped on the relaxed test are not ``ok``: the caller's fallback
        polishes their forces.)
    lam : ndarray, shape (3, n)
        Force magnitudes, ``sum_k lam_k u_k,z = 1``.
    u : ndarray, shape (3, 3, n)
        Generators ``u[component, contact, point]``.
    dy : ndarray, shape (n, 4)
        ``dy/dtheta`` (``nan`` unless ``slopes``).
    pres : ndarray, shape (n,)
        Largest residual of eq. 4a-4b (force balance, vertical torque) at the forces ``lam u``.
    """
    n = theta.shape[0]
    y_out = np.empty((n, 4))
    ok_out = np.zeros(n, dtype=np.bool_)
    lam_out = np.empty((3, n))
    u_out = np.empty((3, 3, n))
    dy_out = np.full((n, 4), np.nan)
    pres = np.empty(n)
    _newton_into(X, N, S, T, mu, theta, y0, iters, ftol, slopes, link, y_out, ok_out, lam_out, u_out, dy_out, pres,
                 (np.empty((4, 4)), np.empty((3, 3)), np.empty((3, 3)), np.empty((4, 5))), np.empty((12, 4)))
    return y_out, ok_out, lam_out, u_out, dy_out, pres


def _sss_newton_into(X, N, S, T, mu, theta, y0, iters, ftol, slopes, link, y_out, ok_out, lam_out, u_out, dy_out, pres,
                     mats, vecs):
    """:func:`_sss_newton` into given outputs (``dy_out`` is written only where a slope is found:
    the caller fills it with nan first), with given work arrays: ``mats`` the (4, 4), (3, 3), (3, 3),
    (4, 5) matrices, ``vecs`` (12, 4) the vectors (so that :func:`_sss_continue`, one point per
    call, allocates them once, not at every call)."""
    n = theta.shape[0]
    J, U, W, A = mats  # U[k] = u_k; W[k] = d F_3 / d c_k; A: augmented system for the solves
    F = vecs[0]
    Ft = vecs[1]
    G = vecs[2]  # torque rows g_k = x_k u_k,y - y_k u_k,x (the vectors: the first 3 or 4 entries of a row)
    P = vecs[3]
    Q = vecs[4]
    IC = vecs[5]  # 1 / |c_k,t|
    # per contact: torque rows of n, s, t (d c / d b = (-y, x, 0) gives the b-terms of c . v)
    GN = vecs[6]
    GS = vecs[7]
    GT = vecs[8]
    for k in range(3):
        GN[k] = X[k, 0] * N[k, 1] - X[k, 1] * N[k, 0]
        GS[k] = X[k, 0] * S[k, 1] - X[k, 1] * S[k, 0]
        GT[k] = X[k, 0] * T[k, 1] - X[k, 1] * T[k, 0]
    WN = vecs[9]
    WS = vecs[10]
    WT = vecs[11]
    # with linked guesses a point stops only at 1 % of ftol (accepted at ftol as ever): one step
    # from a corrected guess often lands just under ftol, where the second step of an unlinked
    # point would have gone on to round-off; the answers stay as accurate as before
    stop_tol = ftol * 0.01 if link.shape[0] > 0 else ftol
    for i in range(n):
        st = math.sin(theta[i])
        ct = math.cos(theta[i])
        # c_k = a + x_k x m, m = (sin, -cos, -b): the theta part w_k = x_k x (sin, -cos, 0)
        for k in range(3):
            x0, x1, x2 = X[k, 0], X[k, 1], X[k, 2]
            w0, w1, w2 = x2 * ct, x2 * st, -x0 * ct - x1 * st
            WN[k] = w0 * N[k, 0] + w1 * N[k, 1] + w2 * N[k, 2]
            WS[k] = w0 * S[k, 0] + w1 * S[k, 1] + w2 * S[k, 2]
            WT[k] = w0 * T[k, 0] + w1 * T[k, 1] + w2 * T[k, 2]
        a0, a1, a2, b = y0[i, 0], y0[i, 1], y0[i, 2], y0[i, 3]
        if link.shape[0] > 0 and link[i] >= 1 and ok_out[i - 1]:
            e0 = y_out[i - 1, 0] - y0[i - 1, 0]
            e1 = y_out[i - 1, 1] - y0[i - 1, 1]
            e2 = y_out[i - 1, 2] - y0[i - 1, 2]
            e3 = y_out[i - 1, 3] - y0[i - 1, 3]
            if link[i] >= 2 and ok_out[i - 2]:
                e0 += e0 - (y_out[i - 2, 0] - y0[i - 2, 0])
                e1 += e1 - (y_out[i - 2, 1] - y0[i - 2, 1])
                e2 += e2 - (y_out[i - 2, 2] - y0[i - 2, 2])
                e3 += e3 - (y_out[i - 2, 3] - y0[i - 2, 3])
            a0 += e0
            a1 += e1
            a2 += e2
            b += e3
        conv = False
        ctmin = 0.0
        res = np.inf
        for it in range(iters + 1):
            # -- evaluate F and J at (a, b) --------------------------------------------------
            ctmin = np.inf
            for k in range(3):
                cn = a0 * N[k, 0] + a1 * N[k, 1] + a2 * N[k, 2] + WN[k] + b * GN[k]
                cs = a0 * S[k, 0] + a1 * S[k, 1] + a2 * S[k, 2] + WS[k] + b * GS[k]
                cq = a0 * T[k, 0] + a1 * T[k, 1] + a2 * T[k, 2] + WT[k] + b * GT[k]
                ctn = math.sqrt(cs * cs + cq * cq)
                ctmin = min(ctmin, ctn)
                ic = 1.0 / ctn
                p = cs * ic
                q = cq * ic
                P[k], Q[k], IC[k] = p, q, ic
                mk = mu[k]
                F[k] = cn - mk * ctn
                for c in range(3):
                    U[k, c] = N[k, c] - mk * (p * S[k, c] + q * T[k, c])
                G[k] = GN[k] - mk * (p * GS[k] + q * GT[k])
                J[k, 0], J[k, 1], J[k, 2], J[k, 3] = U[k, 0], U[k, 1], U[k, 2], G[k]
            # eq. 9: det of the columns q_k = (u_x, u_y, g)_k; cofactor K_k = q_{k+1} x q_{k+2}
            kx = U[1, 1] * G[2] - G[1] * U[2, 1]
            ky = G[1] * U[2, 0] - U[1, 0] * G[2]
            kg = U[1, 0] * U[2, 1] - U[1, 1] * U[2, 0]
            F[3] = U[0, 0] * kx + U[0, 1] * ky + G[0] * kg
            res = max(abs(F[0]), abs(F[1]), abs(F[2]), abs(F[3]))
            conv = res <= max(stop_tol, 1e-16 / ctmin)
            stop = conv or it == iters or not math.isfinite(res)
            if stop and not slopes:
                break  # (the last row of J is needed only for a step or the slopes)
            for k in range(3):
                k1 = (k + 1) % 3
                k2 = (k + 2) % 3
                kx = U[k1, 1] * G[k2] - G[k1] * U[k2, 1]
                ky = G[k1] * U[k2, 0] - U[k1, 0] * G[k2]
                kg = U[k1, 0] * U[k2, 1] - U[k1, 1] * U[k2, 0]
                # d q_k / d p = -mu (s_x, s_y, x s_y - y s_x), the same with t for q
                mk = mu[k]
                dp = -mk * (kx * S[k, 0] + ky * S[k, 1] + kg * GS[k])
                dq = -mk * (kx * T[k, 0] + ky * T[k, 1] + kg * GT[k])
                beta = (dp * Q[k] - dq * P[k]) * IC[k]
                for c in range(3):
                    W[k, c] = beta * (Q[k] * S[k, c] - P[k] * T[k, c])
            J[3, 0] = W[0, 0] + W[1, 0] + W[2, 0]
            J[3, 1] = W[0, 1] + W[1, 1] + W[2, 1]
            J[3, 2] = W[0, 2] + W[1, 2] + W[2, 2]
            # d c_k / d b = (-y_k, x_k, 0)
            J[3, 3] = W[0, 1] * X[0, 0] - W[0, 0] * X[0, 1]
            J[3, 3] += W[1, 1] * X[1, 0] - W[1, 0] * X[1, 1]
            J[3, 3] += W[2, 1] * X[2, 0] - W[2, 0] * X[2, 1]
            if stop:
                break
            # -- Newton step: J s = F --------------------------------------------------------
            for r in range(4):
                for c in range(4):
                    A[r, c] = J[r, c]
                A[r, 4] = F[r]
            if not _solve4(A):
                break
            a0 -= A[0, 4]
            a1 -= A[1, 4]
            a2 -= A[2, 4]
            b -= A[3, 4]
        y_out[i, 0], y_out[i, 1], y_out[i, 2], y_out[i, 3] = a0, a1, a2, b
        # -- eq. 14: the null vector of the rows (u_x), (u_y), (g) over the contacts -----------
        l0 = U[1, 0] * U[2, 1] - U[2, 0] * U[1, 1]
        l1 = U[2, 0] * U[0, 1] - U[0, 0] * U[2, 1]
        l2 = U[0, 0] * U[1, 1] - U[1, 0] * U[0, 1]
        nrm = l0 * l0 + l1 * l1 + l2 * l2
        ref = (U[0, 0] ** 2 + U[1, 0] ** 2 + U[2, 0] ** 2) * (U[0, 1] ** 2 + U[1, 1] ** 2 + U[2, 1] ** 2)
        if nrm < 1e-6 * ref:  # rows u_x, u_y nearly parallel: use the row of torques too
            # r1 x r2 and r2 x r0 with r0 = u_x, r1 = u_y, r2 = g
            b0 = U[1, 1] * G[2] - U[2, 1] * G[1]
            b1 = U[2, 1] * G[0] - U[0, 1] * G[2]
            b2 = U[0, 1] * G[1] - U[1, 1] * G[0]
            c0 = G[1] * U[2, 0] - G[2] * U[1, 0]
            c1 = G[2] * U[0, 0] - G[0] * U[2, 0]
            c2 = G[0] * U[1, 0] - G[1] * U[0, 0]
            nb = b0 * b0 + b1 * b1 + b2 * b2
            nc = c0 * c0 + c1 * c1 + c2 * c2
            if nb > nrm and nb >= nc:
                l0, l1, l2 = b0, b1, b2
            elif nc > nrm:
                l0, l1, l2 = c0, c1, c2
        scale = l0 * U[0, 2] + l1 * U[1, 2] + l2 * U[2, 2]
        l0, l1, l2 = l0 / scale, l1 / scale, l2 / scale
        lam_out[0, i], lam_out[1, i], lam_out[2, i] = l0, l1, l2
        # eq. 4a-4b at these forces: force balance (unit weight) and the vertical torque
        pres[i] = max(
            abs(l0 * U[0, 0] + l1 * U[1, 0] + l2 * U[2, 0]),
            abs(l0 * U[0, 1] + l1 * U[1, 1] + l2 * U[2, 1]),
            abs(l0 * U[0, 2] + l1 * U[1, 2] + l2 * U[2, 2] - 1.0),
            abs(l0 * G[0] + l1 * G[1] + l2 * G[2]),
        )
        for c in range(3):
            for k in range(3):
                u_out[c, k, i] = U[k, c]
        fin = math.isfinite(l0) and math.isfinite(l1) and math.isfinite(l2)
        ok_out[i] = res <= ftol and fin and l0 > 0 and l1 > 0 and l2 > 0 and ctmin > 1e-10
        if slopes:
            # dy/dtheta = -J^-1 dF/dtheta, with d c_k / dtheta = x_k x (cos, sin, 0)
            Ft[3] = 0.0
            for k in range(3):
                x0, x1, x2 = X[k, 0], X[k, 1], X[k, 2]
                dx, dyy, dz = -x2 * st, x2 * ct, x0 * st - x1 * ct  # x_k x (cos, sin, 0)
                Ft[k] = U[k, 0] * dx + U[k, 1] * dyy + U[k, 2] * dz
                Ft[3] += W[k, 0] * dx + W[k, 1] * dyy + W[k, 2] * dz
            for r in range(4):
                for c in range(4):
                    A[r, c] = J[r, c]
                A[r, 4] = Ft[r]
            if _solve4(A):
                for r in range(4):
                    dy_out[i, r] = -A[r, 4]


_solve4 = _solve4_py
_newton_into = _sss_newton_into
_newton_jit = _sss_newton
_CONTINUE = None


def _main(argv) -> int:
    """The background compile: compile (and so cache) the kernel, then leave the marker."""
    return _jit.background_main(argv[0] if argv else _marker_path(), lambda: _compile() is not None)


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
