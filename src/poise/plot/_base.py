"""Styles and geometry shared by poise.plot's pictures (private; see :mod:`poise.plot`)."""

from __future__ import annotations

import numpy as np

from .. import _polygon
from ..errors import InputError, MissingExtraError

#: How each boundary type of Theorem 1 is drawn (paper, Fig. 3) and the motion it starts (Sec. 4.3).
PIECE_STYLES = {
    "two-contact": {
        "color": "#0B4F8A",
        "linewidth": 4.2,
        "linestyle": "-",
        "solid_capstyle": "butt",
        "label": "two-contact segment (thick): tip-over, one contact lifts, two roll",
    },
    "SSI": {
        "color": "#D55E00",
        "linewidth": 2.4,
        "linestyle": (0, (5, 2.5)),
        "label": "SSI segment (dashed): one contact rolls, two slide",
    },
    "SSS": {
        "color": "#009E73",
        "linewidth": 2.4,
        "linestyle": "-",
        "label": "SSS curve (solid): all three contacts slide",
    },
}

#: The paper figures :func:`figure` draws, with what they show.
FIGURES = {
    "fig2": "the motivational example's friction cones at mu = 0.7 (3D) and 0.5, 0.4, 0.2 (top view)",
    "fig3": "the motivational example's region at mu = 0.5, 0.4, 0.2, 0.1, boundary by type",
    "fig5": "the experiment's region at mu = 0.26, and the band mu = 0.26 (1 +- 0.13) with measured CoMs",
    "friction-map": "the required friction factor over the support polygon, iso-lines at s = 1 and 1 +- 0.13",
}

_REGION_FILL = "#8CC5EC"
_REGION_EDGE = "#2B6C9E"
_OUTER_EDGE = "#5A7FA0"
_SUPPORT_EDGE = "#444444"
_BAND_FILL = "#D6C4EB"
_CONE_COLORS = ("#E69F00", "#CC79A7", "#8C6D31", "#7F7F7F", "#B07AA1", "#9C755F")
_MODE_COLORS = {"two-contact": "#0B4F8A", "SSI": "#D55E00", "SSS": "#009E73"}
# Words an experiment may use for the motion it saw, mapped to the boundary type that predicts it.
_MODE_ALIASES = {
    "two-contact": "two-contact",
    "two_contact": "two-contact",
    "tip": "two-contact",
    "tip-over": "two-contact",
    "tipover": "two-contact",
    "tip_over": "two-contact",
    "lift": "two-contact",
    "ssi": "SSI",
    "roll": "SSI",
    "roll-slide": "SSI",
    "sss": "SSS",
    "slide": "SSS",
    "slide-all": "SSS",
}
_SAVE_FORMATS = {".png": "png", ".svg": "svg", ".pdf": "pdf"}


def _require_matplotlib():
    try:
        import matplotlib  # noqa: F401
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise MissingExtraError("poise.plot needs matplotlib, which is not installed: pip install poise[plot]") from exc


# -- geometry of the pictures ------------------------------------------------------------------


def cone_generators(contacts, i: int, n: int = 181) -> np.ndarray:
    """Generators ``u_i(phi) = n_i + mu_i (cos(phi) s_i + sin(phi) t_i)`` of cone ``i`` (paper eq. 6).

    Parameters
    ----------
    contacts : Contacts
    i : int
        0-based contact.
    n : int
        Number of angles ``phi`` in ``[0, 2 pi]`` (the last equals the first).

    Returns
    -------
    ndarray, shape (n, 3)
        Generators with unit normal component (``u . n_i = 1``) [-].
    """
    phi = np.linspace(0.0, 2 * np.pi, n)
    s, t, nrm, mu = contacts.tangent_s[i], contacts.tangent_t[i], contacts.normals[i], contacts.mu[i]
    return nrm[None, :] + mu * (np.cos(phi)[:, None] * s[None, :] + np.sin(phi)[:, None] * t[None, :])


def cone_top_view(contacts, i: int, height: float, n: int = 181) -> dict:
    """The horizontal projection of friction cone ``i`` placed at its contact (paper Fig. 2(b)-(d)).

    The projection ``x~_i + P C_i`` of a cone is unbounded: the whole plane when the vertical ``e``
    lies inside the cone (quasi-flat), else a wedge with its apex at ``x~_i``. What is drawn is the
    cone cut by the horizontal plane ``height`` above the contact (an ellipse, seen from above) and
    its convex hull with the apex; the wedge's two edges are returned as rays.

    Parameters
    ----------
    contacts : Contacts
    i : int
        0-based contact.
    height : float
        Height of the cut above the contact [m]. Cones with a generator at or below horizontal
        (steep contacts) are cut by a sphere of radius ``height`` instead.
    n : int
        Samples of the cone's rim.

    Returns
    -------
    dict
        ``"shape"``: ndarray (m, 2), the truncated projection, counter-clockwise [m];
        ``"cap"``: ndarray (n, 2), the cut's rim (ellipse) [m];
        ``"rays"``: ndarray (r, 2) of unit directions of the wedge's edges (``r = 0`` when the
        projection is the whole plane, ``r = 2`` for a wedge) [-];
        ``"whole_plane"``: bool, the projection covers the plane;
        ``"quasi_flat"``: bool.
    """
    apex = contacts.points[i, :2]
    u = cone_generators(contacts, i, n)
    uz = u[:, 2]
    quasi = bool(contacts.quasi_flat[i])
    if (uz > 1e-9 * np.linalg.norm(u, axis=1)).all():
        cap = apex + height * u[:, :2] / uz[:, None]
    else:
        # A generator at or below horizontal: no bounded horizontal cut, use a sphere.
        cap = apex + height * u[:, :2] / np.linalg.norm(u, axis=1)[:, None]
    shape = _polygon.convex_hull(np.vstack([apex[None, :], cap]))
    ph = u[:, :2]
    lengths = np.linalg.norm(ph, axis=1)
    whole = quasi or bool(_polygon.contains(_polygon.convex_hull(ph), np.zeros((1, 2)), tol=0.0)[0])
    whole = whole and len(_polygon.convex_hull(ph)) >= 3
    rays = np.zeros((0, 2))
    if not whole and (lengths > 0).any():
        d = ph[lengths > 0] / lengths[lengths > 0, None]
        mid = d.mean(axis=0)
        if np.linalg.norm(mid) < 1e-12:
            mid = d[0]
        base = np.arctan2(mid[1], mid[0])
        rel = (np.arctan2(d[:, 1], d[:, 0]) - base + np.pi) % (2 * np.pi) - np.pi
        lo, hi = base + rel.min(), base + rel.max()
        rays = np.array([[np.cos(lo), np.sin(lo)], [np.cos(hi), np.sin(hi)]])
    return {"shape": shape, "cap": cap, "rays": rays, "whole_plane": bool(whole), "quasi_flat": quasi}


def _unit_factor(unit: str, span: float) -> tuple[float, str]:
    """Display factor and name of a unit; ``"auto"`` is mm for pictures up to 2 m across [m]."""
    if unit == "auto":
        unit = "mm" if span <= 2.0 else "m"
    if unit == "mm":
        return 1000.0, "mm"
    if unit == "m":
        return 1.0, "m"
    if unit == "cm":
        return 100.0, "cm"
    raise InputError(f"unit must be 'auto', 'm', 'cm' or 'mm', got {unit!r}")


def clip_to_box(poly: np.ndarray, lo, hi) -> np.ndarray:
    """A convex counter-clockwise polygon clipped to the box ``lo <= p <= hi`` (Sutherland-Hodgman).

    Used to draw unbounded regions (already clipped by :func:`poise.region` to a large box) in a
    window around the stance. Returns shape (m, 2), ``(0, 2)`` when nothing is left.
    """
    out = np.asarray(poly, dtype=float).reshape(-1, 2)
    lo = np.asarray(lo, dtype=float)
    hi = np.asarray(hi, dtype=float)
    for axis, bound, keep_below in ((0, hi[0], True), (0, lo[0], False), (1, hi[1], True), (1, lo[1], False)):
        if len(out) == 0:
            break
        inside = out[:, axis] <= bound if keep_below else out[:, axis] >= bound
        nxt = np.roll(out, -1, axis=0)
        nxt_in = np.roll(inside, -1)
        pts = []
        for p, q, pin, qin in zip(out, nxt, inside, nxt_in):
            if pin:
                pts.append(p)
            if pin != qin:
                t = (bound - p[axis]) / (q[axis] - p[axis])
                pts.append(p + t * (q - p))
        out = np.array(pts).reshape(-1, 2)
    return out


def _closed(poly: np.ndarray) -> np.ndarray:
    return np.vstack([poly, poly[:1]]) if len(poly) else poly


def _fill_region(ax, poly: np.ndarray, *, facecolor: str, label: str) -> None:
    """The region's inner polygon ``poly`` (already in plot units) as a filled patch."""
    from matplotlib.patches import Polygon as PolygonPatch

    ax.add_patch(
        PolygonPatch(poly, closed=True, facecolor=facecolor, edgecolor="none", alpha=0.75, zorder=1.0, label=label, gid="region")
    )
