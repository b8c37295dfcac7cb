"""Typed boundary pieces for any number of contacts (the paper's first open direction).

Theorem 1 types the boundary of a tame tripod's region ``R~``; for ``k > 3`` contacts the paper
notes that "the same three types of curves ... together with new types of curves associated with
higher number of contacts" appear. This module finds them for any bounded region, with the support
function ``h(d) = max d . (x, y)`` over all balancing forces (MATH.md, "Numerics for any k"):

* every boundary point ``p(theta)`` maximizes ``d(theta) . p`` and carries forces whose contact
  states (lift: zero force; roll: nonzero force inside its cone; slide: on the cone's boundary) are
  its **active set**. A **piece** is a maximal arc of the boundary with one active set;
* three kinds of ``theta``-sets appear: an interval over which ``p`` moves (a **curved** piece, e.g.
  SSS), an interval over which ``p`` stays put (a **corner**, not a piece), and a single ``theta``
  where the maximizer is a whole segment (a **linear** piece, e.g. two-contact or SSI);
* answers are Clarabel's (:class:`poise._oracle._ExactOracle`), then made exact by Newton steps on
  the dual equations of their active set (:class:`poise._newton.NewtonSolver`, verified: primal
  forces in their cones, dual in the dual cones with a margin); curved pieces are traced by that
  continuation, seeded by interpolation, until the chord-to-curve sag is below ``tol``;
* a junction between two curved pieces is located by bisection in ``theta`` between two verified
  answers of different active sets, down to :data:`THETA_TOL`;
* a linear piece is detected as a chord whose normal's support query lands on the chord with an
  active set of its own; its ends are replaced by the closed forms where they exist: Prop. 2.2 for
  two rolling contacts (any pair, the others lifted; :mod:`poise.boundary.planar`) and eq. 7-8 for
  one rolling and two sliding contacts (any triple, the others lifted; :mod:`poise.boundary.ssi`).

Piece types are named by the numbers of rolling and sliding contacts (``R<r>S<s>``), except the
paper's three: ``R2S0`` is ``two-contact``, ``R1S2`` is ``SSI``, ``R0S3`` is ``SSS`` (see
docs/conventions.md, "Typed pieces for any k"). The region's polygons (its certificate) are not
touched: pieces are an additional description of the same boundary.
"""

from __future__ import annotations

import numpy as np

from ._piece_focus import _Focus
from ._piece_trace import THETA_TOL, PieceTrace, _Stop, _trace, _Tracer, piece_type
from .contacts import Contacts
from .errors import InputError
from .region import Region

__all__ = ["typed_pieces", "trace_pieces", "trace_window", "PieceTrace", "piece_type", "THETA_TOL"]


def trace_pieces(obj, *, tol: float = 1e-7, max_solves: int = 20000) -> PieceTrace:
    """Typed boundary pieces of a bounded region of any number of contacts, with provenance.

    Parameters
    ----------
    obj : Region or Contacts
        A region (its ``contacts`` are used; its polygons are not changed) or a stance.
    tol : float
        Largest chord-to-curve distance along curved pieces, relative to the region's size.
    max_solves : int
        Safety cap on Clarabel solves.

    Returns
    -------
    PieceTrace
        Empty pieces when the region is not bounded (empty, unbounded or degenerate).

    Raises
    ------
    InputError
        ``obj`` is neither, or bad options.
    """
    if isinstance(obj, Region):
        contacts = obj.contacts
        if obj.status != "bounded":
            return PieceTrace((), (), (), (), 0, 0)
    elif isinstance(obj, Contacts):
        contacts = obj
    else:
        raise InputError(f"expected a poise.Region or poise.Contacts, got {type(obj).__name__}")
    if not (isinstance(tol, (float, int)) and not isinstance(tol, bool) and np.isfinite(tol) and 0 < tol < 1):
        raise InputError(f"tol must be a number in (0, 1) (a relative chord error such as 1e-7), got {tol!r}")
    if not (isinstance(max_solves, (int, np.integer)) and not isinstance(max_solves, bool) and max_solves >= 64):
        raise InputError(f"max_solves must be an integer >= 64, got {max_solves!r}")
    if contacts.k < 3 or contacts.is_collinear:
        return PieceTrace((), (), (), (), 0, 0)
    tr = _Tracer(contacts, float(tol), int(max_solves))
    try:
        return _trace(tr)
    except _Stop:
        return PieceTrace((), (), (), (), tr.n_solves, tr.n_newton)


def typed_pieces(obj, *, tol: float = 1e-7, max_solves: int = 20000) -> tuple:
    """Typed boundary pieces of a bounded region of any number of contacts.

    Parameters
    ----------
    obj : Region or Contacts
        A region of any method (its polygons are not changed) or a stance.
    tol : float
        Largest chord-to-curve distance along curved pieces, relative to the region's size.
    max_solves : int
        Safety cap on Clarabel solves.

    Returns
    -------
    tuple of BoundaryPiece
        Counter-clockwise, as :attr:`poise.Region.pieces` (``()`` when the region is not
        bounded). ``type`` names the active set (:func:`piece_type`), ``contacts`` the contacts
        with nonzero force, ``motion`` the onset motion ``{lift, roll, slide}``,
        ``sliding_directions`` the unit direction each sliding contact starts to slide in
        (against its friction force, at the piece's middle point), ``points`` (n, 2) [m],
        ``forces`` (n, k, 3) for unit weight, ``normals`` (n, 2) the outward normals.

    Examples
    --------
    >>> import poise
    >>> from poise.pieces import typed_pieces
    >>> flat = poise.Contacts([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 0, 1]] * 4, mu=0.5)
    >>> [p.type for p in typed_pieces(flat)]
    ['two-contact', 'two-contact', 'two-contact', 'two-contact']
    """
    return trace_pieces(obj, tol=tol, max_solves=max_solves).pieces


def trace_window(region: Region, windows, *, point=None, tol: float = 1e-7, max_solves: int = 20000,
                 _inside=None, _floor=True) -> PieceTrace:
    """Typed pieces of the stretches of a bounded region's boundary whose outward normals lie in
    given angle windows: the tracer of :func:`trace_pieces`, started from samples in each window
    only (what :meth:`poise.Region.nearest` needs near one point, at a fraction of the cost).

    Parameters
    ----------
    region : Region
        A bounded region (its ``contacts`` are traced; its polygons set the size the tolerances
        are relative to, as the full trace's first samples do).
    windows : sequence of (float, float)
        Angle intervals ``(t0, t1)`` of the outward normal [rad], ``t0 < t1 <= t0 + 2 pi``.
    point : array_like, shape (2,), optional
        A CoM position [m]: trace only what can hold the boundary point nearest to it (intervals
        of normals that provably cannot are not refined, see ``_piece_focus._Focus``); the
        pieces are then fragments around that point.
    tol, max_solves
        As in :func:`trace_pieces`.

    Returns
    -------
    PieceTrace
        The pieces of each window in turn, counter-clockwise within it; a window's first and last
        pieces end at its ends (they are parts of the full trace's pieces, with their types and
        motions). Empty when the region is not bounded or the tracer stopped (a failed solve).
    """
    if not isinstance(region, Region):
        raise InputError(f"expected a poise.Region, got {type(region).__name__}")
    contacts = region.contacts
    if region.status != "bounded" or contacts.k < 3 or contacts.is_collinear:
        return PieceTrace((), (), (), (), 0, 0)
    wins = [(float(a), float(b)) for a, b in windows]
    if any(not (np.isfinite(a) and np.isfinite(b) and a < b <= a + 2 * np.pi + 1e-12) for a, b in wins):
        raise InputError(f"windows must be angle intervals (t0, t1) with t0 < t1 <= t0 + 2 pi [rad], got {wins}")
    tr = _Tracer(contacts, float(tol), int(max_solves))
    poly = np.asarray(region.outer if len(region.outer) else region.inner, dtype=float)
    size = float(np.ptp(poly, axis=0).max()) / float(tr.model.norm.length)
    if point is not None:
        xy = np.asarray(point, dtype=float)
        if _inside is None:  # (Region.nearest knows it already)
            _inside = bool(float(region.margin(xy)) > 0)
        tr.focus = _Focus(tr.model.norm.xy_from_world(xy), tol * size + 1e-12, _inside, floor=_floor)
    out = [[], [], [], []]
    try:
        for a, b in wins:
            got = _trace(tr, window=(a, b), size=size)
            for acc, part in zip(out, (got.pieces, got.linear, got.closed_form, got.exact)):
                acc.extend(part)
    except _Stop:
        return PieceTrace((), (), (), (), tr.n_solves, tr.n_newton)
    return PieceTrace(*(tuple(x) for x in out), tr.n_solves, tr.n_newton)
