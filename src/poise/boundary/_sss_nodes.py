"""Where the SSS trace of :mod:`._sss_trace` puts its points: the counts per interval from the sag's
quadratic decay, the node densities and graded fractions of the dense level, its Hermite guesses,
the intervals whose counts jump, and a refinement level's new normals (numpy; the compiled twins
are in :mod:`._kernels_levels`). No Newton solve happens here.

Split out of :mod:`._sss_trace` (behaviour unchanged); :mod:`._sss_trace` re-exports every name.
"""

from __future__ import annotations

import math

import numpy as np

from . import _kernels, _kernels_levels
from ._sss_local import _hermite, _hermite_coeffs


def _counts(sag, tol_abs, lo, hi, margin=1.25):
    """New intervals per interval from the sag's quadratic decay, clipped to ``[lo, hi]``.

    With a margin of 25 % by default: near an arc's end the curvature changes within an interval
    and the decay is slower than quadratic; a margin of 5 % on evenly spaced points left intervals
    above the tolerance on most wide stances (another refinement level each, which costs more than
    the 10 % more points). The dense level spreads its points by the curvature instead
    (:func:`_node_density_np`) and so gets by with :data:`_DENSE_MARGIN`."""
    with np.errstate(all="ignore"):
        want = np.ceil(np.sqrt(np.maximum(sag, 0) / tol_abs) * margin)
    return np.clip(np.where(np.isfinite(want), want, hi), lo, hi).astype(int)


#: Ratio of the dense counts of two neighbouring coarse intervals above which both get
#: :data:`_SPLIT` - 1 more coarse nodes before the dense level is placed (:func:`_uneven`).
_UNEVEN = 1.5


#: Dense count below which an interval is never split (its points are few: a refinement level
#: there costs less than the extra coarse nodes).
_UNEVEN_MIN = 16


def _uneven(nsub):
    """The coarse intervals (indices into ``nsub`` (m,)) whose dense count differs from a
    neighbour's by more than a factor :data:`_UNEVEN` (both intervals of such a pair, when the
    larger count is at least :data:`_UNEVEN_MIN`), or None.

    The dense level spreads an interval's points by a density linear between its ends
    (:func:`_node_density_np`); where the curvature peaks inside an interval or at a node (a dual
    ``c_k`` nearly vanishing: the contact almost stops sliding and its force turns fast) the counts
    of neighbouring intervals jump, the linear density puts too few points at the peak and blocks
    of a few hundred intervals end 1-10 % over the tolerance (a further refinement level nearly
    doubles the points there; issue 11's slowest stances)."""
    if len(nsub) < 2 or nsub.max() < _UNEVEN_MIN:
        # (no pair can qualify: the common case, without the pairwise arrays)
        return None
    a, b = nsub[:-1], nsub[1:]
    hi = np.maximum(a, b)
    big = (hi >= _UNEVEN_MIN) & (hi > _UNEVEN * np.minimum(a, b))
    if not big.any():
        return None
    sel = np.zeros(len(nsub), dtype=bool)
    sel[:-1] |= big
    sel[1:] |= big
    return np.flatnonzero(sel)


def _count_one(sag, tol_abs, lo, hi):
    """:func:`_counts` of one interval, on plain floats."""
    want = math.sqrt(max(sag, 0.0) / tol_abs) * 1.25 if sag == sag else math.inf
    if not math.isfinite(want):
        return int(hi)
    return int(min(max(math.ceil(want), lo), hi))


def _links(rep):
    """Per dense point, how many points right before it lie in the same coarse interval (0, 1 or
    2): the compiled Newton corrects its cubic guess by their guesses' errors (``link`` of
    :func:`._kernels._sss_newton`)."""
    link = np.zeros(len(rep), dtype=np.int64)
    if len(rep) > 1:
        same = rep[1:] == rep[:-1]
        link[1:] = same
        link[2:] += same[1:] & same[:-1]
    return link


def _dense_nodes(Tn, Yn, Dn, nsub):
    """:func:`_dense_nodes_np`, in one compiled pass when the kernel is loaded."""
    fast = _kernels.dense_kernel()
    if fast is None:
        return _dense_nodes_np(Tn, Yn, Dn, nsub)
    n = int(nsub.sum()) - 1
    tn, guess, dn, rep = np.empty(n), np.empty((n, 4)), np.empty((n, 4)), np.empty(n, dtype=np.int64)
    fast(Tn, Yn, Dn, np.ascontiguousarray(nsub, dtype=np.int64), tn, guess, dn, rep)
    return tn, guess, dn, rep


#: (see :data:`._kernels_levels.END_RATIO`)
_END_RATIO = _kernels_levels.END_RATIO


def _node_density_np(Tn, sag):
    """Point densities (m + 1,) at the coarse nodes ``Tn`` (m + 1,) from their intervals' sags
    ``sag`` (m,): see :func:`._kernels_levels._node_density` (the same arithmetic, compiled there).

    The sag of an interval turning by ``h`` on a curve of radius of curvature ``rho`` is about
    ``rho h^2 / 4``; points ``h ~ 1 / sqrt(rho)`` apart give every interval the same sag, so the
    density wanted is ``sqrt(sag) / h`` (per radian, up to a constant): the geometric mean of the
    two intervals' at an inner node, the geometric extrapolation at the arc's ends (within a
    factor :data:`_END_RATIO` of the end interval's), all ones where that is undefined."""
    m = len(sag)
    wn = np.ones(m + 1)
    if m < 2:
        return wn
    with np.errstate(all="ignore"):
        w = np.sqrt(sag) / (Tn[1:] - Tn[:-1])
    if not ((sag > 0).all() and (w > 0).all() and np.isfinite(w).all()):
        return wn
    wn[1:-1] = np.sqrt(w[:-1] * w[1:])
    e0 = w[0] * w[0] / wn[1]
    e1 = w[-1] * w[-1] / wn[-2]
    wn[0] = min(max(e0, w[0] / _END_RATIO), w[0] * _END_RATIO)
    wn[-1] = min(max(e1, w[-1] / _END_RATIO), w[-1] * _END_RATIO)
    return wn


def _graded_fracs(f, a, b):
    """:func:`._kernels_levels._graded_frac` on arrays: the fraction ``s`` of an interval below
    which the share ``f`` of its points lies, for a density ``a (1 - s) + b s``."""
    with np.errstate(all="ignore"):
        s = f * (a + b) / (a + np.sqrt(a * a + (b - a) * (a + b) * f))
    return np.where(a == b, f, s)


def _dense_nodes_np(Tn, Yn, Dn, nsub, wn=None):
    """The dense level's points: interval ``q`` of the coarse nodes ``Tn`` (m + 1,) (states ``Yn``,
    slopes ``Dn``, (m + 1, 4)) gets the fractions ``0, 1/nsub_q, ..., (nsub_q - 1)/nsub_q`` of its
    length, the arc's start excluded; with node densities ``wn`` (m + 1,) (:func:`_node_density_np`)
    those fractions are spread by the density running linearly from ``wn[q]`` to ``wn[q + 1]``
    (:func:`_graded_fracs`). Returns ``(tn (n,), guess (n, 4), dn (n, 4), rep (n,))``: the
    normals, their Hermite guesses, the coarse node's slope at fraction 0 (else nan: the re-solved
    coarse nodes keep their slopes for any further level's Hermite guesses), and each point's
    interval."""
    m = len(nsub)
    total = int(nsub.sum())
    rep = np.repeat(np.arange(m), nsub)
    start = np.cumsum(nsub) - nsub
    frac = (np.arange(total) - start[rep]) / nsub[rep]
    if wn is not None:
        frac = _graded_fracs(frac, wn[:-1][rep], wn[1:][rep])
    rep, frac = rep[1:], frac[1:]
    h = Tn[1:] - Tn[:-1]
    tn = Tn[rep] + frac * h[rep]
    coef = _hermite_coeffs(h, Yn[:-1], Yn[1:], Dn[:-1], Dn[1:])
    dn = np.full((len(tn), 4), np.nan)
    node = np.flatnonzero(frac == 0)
    dn[node] = Dn[rep[node]]
    # _horner(coef[rep], frac), each power's coefficients gathered as a contiguous (n, 4) block
    # (the same products and sums; on the strided slices of (n, 4, 4) they cost twice as much)
    cp = np.take(np.ascontiguousarray(coef.transpose(1, 0, 2)), rep, axis=1)
    s = frac[:, None]
    guess = cp[3] * s
    guess += cp[2]
    guess *= s
    guess += cp[1]
    guess *= s
    guess += cp[0]
    return tn, guess, dn, rep


def _refine_nodes_np(T, Y, D, SAG, ia, tol_abs):
    """The new normals of one level of :func:`_refine_levels` in the intervals ``ia`` of the arc
    ``T, Y, D`` (slopes nan where unknown) with bounds ``SAG``: each gets as many parts as its sag's
    quadratic decay asks for (:func:`_counts`: 25 % margin, within [2, 48]; at most 8 where a slope
    at either end is unknown), the Hermite cubic of its ends as the guesses (linear where a slope is
    unknown). Returns ``(tn, guess, rep, nsub)``, ``rep`` the index into ``ia`` of each new point's
    interval (compiled: :func:`._kernels_levels._refine_nodes`)."""
    ta, tb = T[ia], T[ia + 1]
    ya, yb = Y[ia], Y[ia + 1]
    da, db = D[ia], D[ia + 1]
    known = ~(np.isnan(da).any(1) | np.isnan(db).any(1))
    # Hermite guesses (both derivatives known) support long strides; linear ones do not
    nsub = np.minimum(_counts(SAG[ia], tol_abs, 2, 48), np.where(known, 48, 8))
    rep = np.repeat(np.arange(len(ia)), nsub - 1)
    offs = np.cumsum(nsub - 1) - (nsub - 1)
    frac = (np.arange(len(rep)) - offs[rep] + 1) / nsub[rep]
    tn = ta[rep] + frac * (tb - ta)[rep]
    # guesses: Hermite where both derivatives are known, else linear
    herm_ok = known[rep]
    guess = ya[rep] + frac[:, None] * (yb - ya)[rep]
    if herm_ok.any():
        r_ = rep[herm_ok]
        guess[herm_ok] = _hermite(ta[r_], tb[r_], ya[r_], yb[r_], da[r_], db[r_], tn[herm_ok])
    return tn, guess, rep, nsub
