"""Helpers for testing code that uses poise: random stances and region comparisons.

These are public so that users can test their own planners the way poise tests itself.
"""

from __future__ import annotations

import numpy as np

from . import _polygon
from .contacts import Contacts

__all__ = [
    "random_tame_tripod",
    "random_stance",
    "random_wide_stance",
    "random_wide_tripod",
    "WIDE",
    "assert_regions_close",
]


def _tilted(rng: np.random.Generator, max_tilt: float) -> np.ndarray:
    """A unit vector within ``max_tilt`` [rad] of vertical, uniformly random azimuth."""
    tilt = rng.uniform(0, max_tilt)
    az = rng.uniform(0, 2 * np.pi)
    return np.array([np.sin(tilt) * np.cos(az), np.sin(tilt) * np.sin(az), np.cos(tilt)])


def random_tame_tripod(
    rng: np.random.Generator,
    *,
    mu_range=(0.1, 1.0),
    max_tilt: float = np.deg2rad(40),
    height_spread: float = 0.3,
    size: float = 1.0,
    min_margin: float = 0.0,
    max_tries: int = 10_000,
) -> Contacts:
    """A random tame three-contact arrangement (rejection sampling).

    Parameters
    ----------
    rng : numpy.random.Generator
    mu_range : (float, float)
        Per-contact friction drawn uniformly from this range.
    max_tilt : float
        Largest angle of a normal from vertical [rad].
    height_spread : float
        Contact heights are drawn from ``size * U(-height_spread, height_spread)`` [m].
    size : float
        Horizontal size of the triangle [m].
    min_margin : float
        Smallest tameness margin accepted [rad] (see :func:`poise.tame_margins`).

    Returns
    -------
    Contacts
        ``is_tame`` is True and the contacts are not collinear. The triangle's smallest angle is at
        least 15 degrees.
    """
    for _ in range(max_tries):
        xy = rng.uniform(-0.5, 0.5, size=(3, 2)) * size
        # avoid slivers: smallest angle >= 15 deg
        ang = []
        for i in range(3):
            a, b = xy[(i + 1) % 3] - xy[i], xy[(i + 2) % 3] - xy[i]
            c = a @ b / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-300)
            ang.append(np.arccos(np.clip(c, -1, 1)))
        if min(ang) < np.deg2rad(15):
            continue
        z = rng.uniform(-height_spread, height_spread, size=3) * size
        normals = np.array([_tilted(rng, max_tilt) for _ in range(3)])
        mu = rng.uniform(*mu_range, size=3)
        c = Contacts(np.column_stack([xy, z]), normals, mu)
        m = c.tame_margins
        if m is not None and (m > min_margin).all():
            return c
    raise RuntimeError("no tame arrangement found; widen the parameters")


def random_stance(
    rng: np.random.Generator,
    k: int,
    *,
    mu_range=(0.3, 0.9),
    max_tilt: float = np.deg2rad(25),
    height_spread: float = 0.1,
    size: float = 1.0,
) -> Contacts:
    """A random k-contact stance on uneven ground: feet around an ellipse, bumpy heights, tilted normals.

    Models quadruped (k = 4) and hexapod (k = 6) stances; no tameness is enforced.
    """
    phase = rng.uniform(0, 2 * np.pi) + np.arange(k) * 2 * np.pi / k + rng.normal(0, 0.15, k)
    radii = size * 0.5 * rng.uniform(0.8, 1.2, size=k)
    xy = np.column_stack([radii * np.cos(phase), 0.7 * radii * np.sin(phase)])
    z = rng.uniform(-height_spread, height_spread, size=k) * size
    normals = np.array([_tilted(rng, max_tilt) for _ in range(k)])
    mu = rng.uniform(*mu_range, size=k)
    return Contacts(np.column_stack([xy, z]), normals, mu)


#: The wide distribution of issue 11 (see :func:`random_wide_stance`): per-contact friction range,
#: largest tilt of a normal from vertical [rad], range of the square's side [m] (drawn log-uniform),
#: largest distance of the square's centre from the origin [m].
WIDE = {
    "mu_range": (0.08, 0.9),
    "max_tilt": float(np.deg2rad(45.0)),
    "side_range": (0.05, 3.0),
    "max_offset": 3.0,
}


def _cap_normal(rng: np.random.Generator, max_tilt: float) -> np.ndarray:
    """A unit vector uniform on the spherical cap within ``max_tilt`` [rad] of vertical (uniform by
    area: ``cos(tilt)`` uniform in ``[cos(max_tilt), 1]``, azimuth uniform)."""
    cz = rng.uniform(np.cos(max_tilt), 1.0)
    az = rng.uniform(0, 2 * np.pi)
    r = np.sqrt(max(0.0, 1.0 - cz * cz))
    return np.array([r * np.cos(az), r * np.sin(az), cz])


def _min_angle(xy: np.ndarray) -> float:
    """Smallest angle of the triangle ``xy`` (3, 2) [rad]."""
    ang = []
    for i in range(3):
        a, b = xy[(i + 1) % 3] - xy[i], xy[(i + 2) % 3] - xy[i]
        c = a @ b / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-300)
        ang.append(np.arccos(np.clip(c, -1, 1)))
    return float(min(ang))


def random_wide_stance(
    rng: np.random.Generator,
    k: int,
    *,
    tame: bool | None = None,
    mu_range=WIDE["mu_range"],
    max_tilt: float = WIDE["max_tilt"],
    side_range=WIDE["side_range"],
    max_offset: float = WIDE["max_offset"],
    min_angle: float = np.deg2rad(1.0),
    max_tries: int = 100_000,
) -> Contacts:
    """A random k-contact stance from the wide benchmark distribution of issue 11 (rejection sampling).

    One draw:

    - the side ``s`` of a square, log-uniform in ``side_range`` (default 5 cm to 3 m);
    - the square's centre uniform (by area) in the disc of radius ``max_offset`` [m] around the
      origin (default 3 m);
    - the feet's horizontal positions uniform in the square, their heights uniform in ``[0, s/2]``;
    - per contact, ``mu`` uniform in ``mu_range`` (default 0.08 to 0.9) and a normal uniform by area
      on the cap of directions within ``max_tilt`` of vertical (default 45 degrees).

    A draw is rejected (and drawn again) when every contact is quasi-flat (then ``P~ ⊆ R~`` and the
    question is easy, Prop. 3.1), when the contacts are collinear, when two coincide, when, for
    ``k = 3``, the triangle's smallest angle is below ``min_angle``, and when ``tame`` is given and
    :attr:`Contacts.is_tame` differs from it.

    Parameters
    ----------
    rng : numpy.random.Generator
        The only source of randomness: the same generator state gives the same stance.
    k : int
        Number of contacts, ``k >= 3``.
    tame : bool or None, optional
        ``True``: keep tame arrangements only (the analytic set); ``False``: non-tame only;
        ``None`` (default): either.
    mu_range : (float, float)
        Per-contact friction coefficient range (uniform).
    max_tilt : float
        Largest angle of a normal from vertical [rad].
    side_range : (float, float)
        Range of the square's side [m], drawn log-uniform.
    max_offset : float
        Largest distance of the square's centre from the origin [m].
    min_angle : float
        Smallest triangle angle accepted for ``k = 3`` [rad] (default 1 degree: only near-collinear
        slivers are rejected).
    max_tries : int
        Draws before giving up.

    Returns
    -------
    Contacts
        ``name`` records the side: ``"wide k=<k> s=<s> m"``.

    Raises
    ------
    InputError
        ``k < 3`` or empty ranges.
    RuntimeError
        No acceptable draw in ``max_tries``.

    Examples
    --------
    >>> import numpy as np
    >>> from poise.testing import random_wide_stance
    >>> c = random_wide_stance(np.random.default_rng(1), 6)
    >>> c.k, bool(c.quasi_flat.all())
    (6, False)
    """
    from .errors import InputError

    k = int(k)
    if k < 3:
        raise InputError(f"k must be >= 3 for a wide stance, got {k}")
    lo, hi = (float(v) for v in side_range)
    if not 0 < lo <= hi:
        raise InputError(f"side_range must be (lo, hi) with 0 < lo <= hi [m], got {side_range!r}")
    mlo, mhi = (float(v) for v in mu_range)
    if not 0 < mlo <= mhi:
        raise InputError(f"mu_range must be (lo, hi) with 0 < lo <= hi, got {mu_range!r}")
    for _ in range(max_tries):
        s = float(np.exp(rng.uniform(np.log(lo), np.log(hi))))
        rad = max_offset * np.sqrt(rng.uniform())
        ang = rng.uniform(0, 2 * np.pi)
        centre = rad * np.array([np.cos(ang), np.sin(ang)])
        xy = centre + rng.uniform(-0.5, 0.5, size=(k, 2)) * s
        z = rng.uniform(0.0, 0.5 * s, size=k)
        normals = np.array([_cap_normal(rng, max_tilt) for _ in range(k)])
        mu = rng.uniform(mlo, mhi, size=k)
        if k == 3 and _min_angle(xy) < min_angle:
            continue
        try:
            c = Contacts(np.column_stack([xy, z]), normals, mu, name=f"wide k={k} s={s:.9g} m")
        except InputError:
            continue
        if c.is_collinear or c.quasi_flat.all():
            continue
        if tame is not None and bool(c.is_tame) != bool(tame):
            continue
        return c
    raise RuntimeError(f"no acceptable wide stance in {max_tries} draws; widen the parameters")


def random_wide_tripod(rng: np.random.Generator, *, tame: bool | None = True, **kwargs) -> Contacts:
    """A random tripod of the wide distribution (:func:`random_wide_stance` with ``k = 3``); tame by
    default (the analytic set of issue 11).

    Examples
    --------
    >>> import numpy as np
    >>> from poise.testing import random_wide_tripod
    >>> c = random_wide_tripod(np.random.default_rng(0))
    >>> c.k, bool(c.is_tame)
    (3, True)
    """
    return random_wide_stance(rng, 3, tame=tame, **kwargs)


def assert_regions_close(a, b, tol: float) -> None:
    """Assert that two regions agree to within ``tol`` [m] (Hausdorff distance of their inner polygons
    plus both regions' own uncertainty), and have the same status.

    Raises
    ------
    AssertionError
    """
    if a.status != b.status:
        raise AssertionError(f"status differs: {a.status!r} vs {b.status!r}")
    if a.status == "empty":
        return
    slack = tol + a.hausdorff + b.hausdorff
    d1 = _polygon.distance_to_polygon(b.outer, a.inner).max() if len(a.inner) else 0.0
    d2 = _polygon.distance_to_polygon(a.outer, b.inner).max() if len(b.inner) else 0.0
    d = max(float(d1), float(d2))
    if d > slack:
        raise AssertionError(f"regions differ by {d:.3g} m, more than {slack:.3g} m (tol {tol:.3g} + own gaps)")
