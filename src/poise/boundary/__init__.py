"""The analytic boundary of Theorem 1 for tame three-contact arrangements.

``analytic_region(contacts)`` returns a :class:`poise.Region` whose boundary is made of typed pieces:
two-contact segments (Prop. 2.2, :mod:`.planar`; the CoM crossing it starts a tip-over), SSI
segments (eq. 7, 8, :mod:`.ssi`; one contact rolls, two slide) and SSS curves (eq. 9-11, 14,
:mod:`.sss`; all three slide), assembled counter-clockwise in :mod:`.assemble`.
"""

from ._sss_newton import FALLBACKS as _FALLBACKS
from .assemble import analytic_region, boundary_pieces
from .planar import PlanarRegion, planar_two_contact, two_contact_segment
from .ssi import ssi_segments
from .sss import sss_curve_beta, sss_equations, sss_lambdas

__all__ = [
    "analytic_region",
    "fallback_counts",
    "load_kernel",
    "boundary_pieces",
    "planar_two_contact",
    "PlanarRegion",
    "two_contact_segment",
    "ssi_segments",
    "sss_curve_beta",
    "sss_equations",
    "sss_lambdas",
]


def fallback_counts(reset: bool = False) -> dict[str, int]:
    """How often each fallback of the analytic route ran in this process (for benchmarks).

    Keys: ``coarse_level_failed`` (an arc's batched coarse level did not converge; the arc was
    refined from its end states instead), ``refine_level`` (a refinement level beyond the two
    batched ones), ``damped_newton`` / ``damped_newton_points`` (calls of the damped numpy Newton
    on points the plain steps did not converge, and their number), ``march`` (sequential
    continuation through an interval), ``march_conic_seed`` (a conic program re-seeding a stalled
    continuation), ``rough_steps`` (numpy route: points whose forces held eq. 4a-4b only to more
    than round-off, given up to two more Newton steps first), ``polish_forces`` (forces polished
    onto eq. 4a-4b, where those steps did not suffice), ``loop_conic_seed`` (the single SSS loop of
    a boundary without linear pieces, seeded by a conic program: expected there),
    ``coarse_continuation`` (an arc's coarse nodes did not all converge from the cubic of its end
    states), with ``coarse_refill`` (rounds that guessed the missing nodes again from their converged
    neighbours) and ``coarse_walk`` (arcs where some were still walked node by node),
    ``dense_continuation`` (dense points reached by continuation from their coarse node),
    ``refine_continuation`` (points of a refinement level reached by continuation from their
    interval's start), ``loop_seed_damped`` (the single loop's seed needed the damped Newton),
    ``more_plain_steps`` (points given more compiled Newton steps); and one count that is no
    fallback: ``coarse_split`` (rounds that added coarse nodes where the dense counts of neighbouring
    intervals jump, before the dense level is placed).

    Parameters
    ----------
    reset : bool
        Set every count back to zero after reading.

    Returns
    -------
    dict of str to int
    """
    out = dict(_FALLBACKS)
    if reset:
        _FALLBACKS.clear()
    return out


def load_kernel() -> bool:
    """Load the compiled SSS kernel now (numba, the ``fast`` extra), compiling it if it is not
    cached yet (several seconds, once per install), instead of when the process has done enough
    analytic work for it to pay (about 0.2 s; see ``docs/conventions.md``).

    Returns
    -------
    bool
        Whether the compiled kernel is in use (False without numba or with ``POISE_NUMBA=0``).
    """
    from . import _kernels

    return _kernels.kernel() is not None
