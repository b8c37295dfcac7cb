"""Shared reference answers for the point-test tests.

:func:`general_route_feasible` runs poise's general route alone (Clarabel with the friction-reserve
program and the witness polish, no dedicated route) on many CoMs of one stance: the oracle the
dedicated route's tests compare with.
"""

import numpy as np

from poise.equilibrium import _general_tests


def general_route_feasible(contacts, coms) -> np.ndarray:
    """The general route's verdicts at ``coms`` (n, 2) [m] on ``contacts``.

    Parameters
    ----------
    contacts : poise.Contacts
    coms : array_like, shape (n, 2)

    Returns
    -------
    ndarray of bool, shape (n,)
    """
    coms = np.asarray(coms, dtype=float)
    n = len(coms)
    feas = np.zeros(n, dtype=bool)
    res = {key: np.full(n, np.nan) for key in ("force", "torque", "cone")}
    _general_tests(contacts, coms, feas, np.full((n, contacts.k, 3), np.nan), res, np.full(n, "", dtype=object),
                   np.arange(n))
    return feas
