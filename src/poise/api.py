"""The public entry point :func:`region`: chooses the analytic boundary (Theorem 1) or the certified
numeric region (:func:`poise.projection.project`) for a stance."""

from __future__ import annotations

from .contacts import Contacts
from .errors import InputError
from .projection import project
from .region import Region

__all__ = ["region"]


def region(contacts: Contacts, *, tol: float = 1e-6, method: str = "auto", **kwargs) -> Region:
    """The feasible CoM region ``R~`` of a stance: where the CoM may be for the body to stand still.

    Parameters
    ----------
    contacts : Contacts
    tol : float, optional
        Relative area gap between the certified inner and outer polygons (numeric method), or the
        distance tolerance of the sampled curves relative to the region's size (analytic method).
    method : {"auto", "numeric", "analytic"}
        ``"numeric"``: certified iterative projection with exact cones (any k). ``"analytic"``:
        the paper's Theorem 1 boundary with typed pieces (tame three-contact arrangements only;
        raises :class:`~poise.errors.NotTameError` otherwise). ``"auto"`` (default): analytic for
        tame three-contact arrangements, numeric otherwise.
    **kwargs
        Passed to :func:`project` (numeric) or :func:`poise.boundary.analytic_region`.

    Returns
    -------
    Region
    """
    if method not in ("auto", "numeric", "analytic"):
        raise InputError(f"method must be 'auto', 'numeric' or 'analytic', got {method!r}")
    if not isinstance(contacts, Contacts):
        raise InputError(f"contacts must be a poise.Contacts, got {type(contacts).__name__}")
    numeric_only = sorted(set(kwargs) & _NUMERIC_ONLY)
    if method == "auto":
        method = "analytic" if (contacts.k == 3 and contacts.is_tame and not numeric_only) else "numeric"
    if method == "analytic":
        if numeric_only:
            raise InputError(f"option(s) {numeric_only} belong to method='numeric', not to the analytic boundary")
        from .boundary import analytic_region

        kwargs.pop("on_progress", None)  # the analytic boundary is computed in one go
        return analytic_region(contacts, tol=tol, **kwargs)
    return project(contacts, tol=tol, **kwargs)


#: Options of :func:`project` that the analytic method does not take (they select numeric).
_NUMERIC_ONLY = {"cone", "sides", "box", "max_solves", "solver", "tol_lift", "tol_slide"}
