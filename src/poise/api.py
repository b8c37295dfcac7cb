"""The public entry point :func:`region`: chooses the analytic boundary (Theorem 1) or the certified
numeric region (:func:`poise.projection.project`) for a stance."""

from __future__ import annotations

from .contacts import Contacts
from .errors import InputError
from .projection import project
from .region import Region

__all__ = ["region", "MIN_TOL"]

#: The smallest ``tol`` accepted: below it double precision cannot certify the gap, and the numeric
#: region would keep asking support queries without end (a relative area gap of 1e-15 ran for
#: minutes on quadruped-rough, where 1e-12 takes about a second).
MIN_TOL = 1e-12


def region(contacts: Contacts, *, tol: float = 1e-6, method: str = "auto", acceleration=None, com_height=None,
           disturbances=None, gravity: float | None = None, **kwargs) -> Region:
    """The feasible CoM region ``R~`` of a stance: where the CoM may be for the body to stand still.

    Parameters
    ----------
    contacts : Contacts
        Point contacts; force limits (``max_normal_force``) and soft fingers (``torsional``) are
        exact in the numeric method, which ``"auto"`` then picks.
    tol : float, optional
        Relative area gap between the certified inner and outer polygons (numeric method), or the
        distance tolerance of the sampled curves relative to the region's size (analytic method).
    method : {"auto", "numeric", "analytic"}
        ``"numeric"``: certified iterative projection with exact cones (any k). ``"analytic"``:
        the paper's Theorem 1 boundary with typed pieces (tame three-contact arrangements of point
        contacts only; raises :class:`~poise.errors.NotTameError` for other arrangements and
        :class:`~poise.errors.InputError` for force limits or soft fingers). ``"auto"`` (default):
        analytic for tame three-contact arrangements of point contacts, numeric otherwise.
    acceleration : array_like, shape (3,), optional
        The CoM's acceleration ``a`` [m/s^2] (world frame): the contacts must supply ``m (a - g)``.
    com_height : float, optional
        The CoM's height [m, world z]; required when the effective gravity ``g - a`` (or a
        disturbance) is not vertical. The result is then the set of horizontal CoM positions at that
        height: the oblique cross-section of the feasible cylinder along ``g - a``.
    disturbances : array_like, shape (m, 3), optional
        Forces at the CoM in units of the weight. The region is where equilibrium holds against
        every force in their convex hull: the intersection of the vertices' regions (inner polygons
        intersected inside, outer ones outside; ``pieces`` and ``vertices`` are then empty).
    gravity : float, optional
        ``g0`` [m/s^2], default :data:`poise.loads.STANDARD_GRAVITY` (9.81).
    **kwargs
        Passed to :func:`project` (numeric) or :func:`poise.boundary.analytic_region`.

    Returns
    -------
    Region
        In world coordinates, with the world's contacts; forces for unit weight.

    Examples
    --------
    >>> import poise
    >>> flat = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.5)
    >>> r = poise.region(flat, acceleration=[1.0, 0, 0], com_height=0.5)
    >>> r.method, [p.type for p in r.pieces]
    ('analytic', ['two-contact', 'two-contact', 'two-contact'])
    """
    if method not in ("auto", "numeric", "analytic"):
        raise InputError(f"method must be 'auto', 'numeric' or 'analytic', got {method!r}")
    check_tol(tol)
    unknown = sorted(set(kwargs) - _OPTIONS)
    if unknown:
        raise InputError(f"unknown option(s) {unknown} of poise.region; it takes tol, method, acceleration, com_height, "
                         f"disturbances, gravity and the numeric method's {sorted(_OPTIONS)}")
    if not isinstance(contacts, Contacts):
        raise InputError(f"contacts must be a poise.Contacts, got {type(contacts).__name__}")
    if acceleration is None and disturbances is None and com_height is None and gravity is None:
        return _static_region(contacts, tol=tol, method=method, **kwargs)
    from .loads import STANDARD_GRAVITY, region_under_loads

    return region_under_loads(contacts, _static_region, acceleration=acceleration, com_height=com_height,
                              disturbances=disturbances, gravity=STANDARD_GRAVITY if gravity is None else gravity,
                              tol=tol, method=method, **kwargs)


def _static_region(contacts: Contacts, *, tol: float, method: str, **kwargs) -> Region:
    """:func:`region` under gravity alone (the paper's problem); also each turned load's region."""
    numeric_only = sorted(set(kwargs) & _NUMERIC_ONLY)
    plain = contacts.point_contact_model
    if method == "auto":
        method = "analytic" if (contacts.k == 3 and contacts.is_tame and not numeric_only and plain) else "numeric"
    if method == "analytic":
        if numeric_only:
            raise InputError(f"option(s) {numeric_only} belong to method='numeric', not to the analytic boundary")
        if not plain:
            raise InputError(_NOT_ANALYTIC)
        from .boundary import analytic_region

        kwargs.pop("on_progress", None)  # the analytic boundary is computed in one go
        return analytic_region(contacts, tol=tol, **kwargs)
    return project(contacts, tol=tol, **kwargs)


#: Options of :func:`project` that the analytic method does not take (they select numeric).
_NUMERIC_ONLY = {"cone", "sides", "box", "max_solves", "solver", "tol_lift", "tol_slide"}
#: Every keyword option :func:`region` passes on.
_OPTIONS = _NUMERIC_ONLY | {"on_progress"}


def check_tol(tol, name: str = "tol") -> None:
    """Refuse a ``tol`` that is not a finite number of at least :data:`MIN_TOL` (InputError)."""
    import math
    import numbers

    if isinstance(tol, bool) or not isinstance(tol, numbers.Real) or not (math.isfinite(tol) and tol > 0):
        raise InputError(f"{name} must be a positive number, got {tol!r}")
    if tol < MIN_TOL:
        raise InputError(f"{name} {tol!r} is below {MIN_TOL:g}, finer than double precision can certify; "
                         f"give a tolerance of at least {MIN_TOL:g} (the default is 1e-6)")


_NOT_ANALYTIC = (
    "the analytic boundary (Theorem 1) does not apply to contacts with force limits (max_normal_force) or "
    "soft fingers (torsional > 0): it is the paper's point-contact model; use method='numeric' (or 'auto'), "
    "which is exact for them"
)
