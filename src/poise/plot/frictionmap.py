"""The friction map: a heat map of the required friction factor over the support polygon.

For every CoM position ``c`` on a grid, :func:`poise.required_friction` gives ``s*(c)``, the smallest
factor such that ``c`` is in equilibrium with friction ``s* mu_i``. The region ``R~`` at the scaled
friction ``s mu`` is exactly the sublevel set ``{c : s*(c) <= s}``, so one map holds every region of
the paper's Fig. 3 sequence: its iso-line ``s = 1`` is the boundary of ``R~`` at the scene's
``mu``; ``s = 0.87`` and ``s = 1.13`` bound the regions at ``mu (1 - 0.13)`` and ``mu (1 + 0.13)``
(Fig. 5's band); Fig. 3's values ``mu' = 0.4, 0.2, 0.1`` are the iso-lines ``s = mu' / mu``.
"""

from __future__ import annotations

import numpy as np

from .. import _polygon
from ..errors import InputError
from ._base import _SUPPORT_EDGE, _closed, _require_matplotlib, _unit_factor

__all__ = ["friction_map", "BAND"]

#: Relative spread of the band drawn around ``s = 1`` (the experiment's measured friction, Sec. 5).
BAND = 0.13
#: Fig. 3's friction values; their iso-lines are drawn where they fall below the scene's mu.
FIG3_MUS = (0.4, 0.2, 0.1)
#: Colours saturate at this factor (larger ``s*``, and ``inf``, drawn as "more than this").
S_TOP = 2.0


def friction_grid(contacts, resolution: int = 81, *, pad: float = 0.06, rtol: float = 1e-3):
    """``s*`` on a grid over the support polygon's bounding box (padded by ``pad`` of its size).

    Returns
    -------
    x, y : ndarray, shape (resolution,)
        Grid coordinates [m].
    s : ndarray, shape (resolution, resolution)
        ``s*`` at ``(x[j], y[i])`` in ``s[i, j]``; ``inf`` where no friction suffices.
    """
    poly = contacts.support_polygon
    lo, hi = poly.min(axis=0), poly.max(axis=0)
    span = float((hi - lo).max())
    if span <= 0:
        raise InputError("the friction map needs contacts that span an area (the support polygon is a point)")
    lo, hi = lo - pad * span, hi + pad * span
    x = np.linspace(lo[0], hi[0], resolution)
    y = np.linspace(lo[1], hi[1], resolution)
    pts = np.stack(np.meshgrid(x, y), axis=-1).reshape(-1, 2)
    from ..friction import required_friction

    s = required_friction(contacts, pts, rtol=rtol)
    return x, y, np.asarray(s).reshape(resolution, resolution)


def _region_boundary(contacts, level: float):
    """The inner polygon of the region at friction ``level * mu`` (None if empty or unbounded)."""
    from ..api import region

    try:
        r = region(contacts.with_mu(contacts.mu * level), tol=1e-5)
    except Exception:  # a picture should not fail on one line: leave it out
        return None
    if r.status != "bounded" or len(r.inner) < 3:
        return None
    return r.inner


def friction_map(contacts, ax=None, *, resolution: int = 81, unit: str = "auto", rtol: float = 1e-3, grid=None):
    """Draw the friction map of a stance (see the module notes) on ``ax``.

    Parameters
    ----------
    contacts : Contacts
    ax : matplotlib.axes.Axes, optional
        Default: a new figure's axes (built without pyplot).
    resolution : int
        Grid points per side (at least 8).
    unit : {"auto", "m", "cm", "mm"}
    rtol : float
        Relative accuracy of each ``s*`` (1e-3: below what a picture shows; the iso-lines are
        interpolated between grid points anyway).
    grid : tuple, optional
        A precomputed :func:`friction_grid` ``(x, y, s)``.

    Returns
    -------
    matplotlib.axes.Axes
    """
    _require_matplotlib()
    import matplotlib as mpl

    if int(resolution) < 8:
        raise InputError(f"resolution must be at least 8 grid points per side, got {resolution!r}")
    if ax is None:
        from matplotlib.figure import Figure

        ax = Figure(figsize=(7.5, 6.2), layout="constrained").subplots()
    x, y, s = grid if grid is not None else friction_grid(contacts, int(resolution), rtol=rtol)
    poly = contacts.support_polygon
    f, uname = _unit_factor(unit, float(np.ptp(poly, axis=0).max()))
    shown = np.ma.masked_invalid(np.where(np.isinf(s), np.nan, s))
    cmap = mpl.colormaps["viridis"].with_extremes(over="#F2E6D0", bad="#D9D9D9")
    mesh = ax.pcolormesh(x * f, y * f, shown, cmap=cmap, vmin=0.0, vmax=S_TOP, shading="nearest", rasterized=True)
    cbar = ax.figure.colorbar(mesh, ax=ax, extend="max", shrink=0.9)
    cbar.set_label(r"required friction factor $s^* = \mu_{needed} / \mu$ (grey: no friction suffices)")
    mu = contacts.mu
    uniform = bool(np.allclose(mu, mu[0]))
    mu_text = f"{mu[0]:.3g}" if uniform else "the scene's"
    # The iso-lines {s* = s} are the boundaries of the regions at friction s mu: drawn exactly
    # from poise.region (s* jumps across the support polygon's edges, where grid contours would
    # only show the grid's staircase).
    lines = [(1.0, dict(color="black", lw=2.2, ls="-"),
              rf"$s^*$ = 1: boundary of $\tilde R$ at $\mu$ = {mu_text}"),
             (1 - BAND, dict(color="#C2185B", lw=1.4, ls="--"),
              rf"$s^*$ = {1 - BAND:g}, {1 + BAND:g}: $\tilde R$ at $\mu$ (1 $\pm$ {BAND:g}) (Fig. 5's band)"),
             (1 + BAND, dict(color="#C2185B", lw=1.4, ls="--"), None)]
    if uniform:
        seq = [m for m in FIG3_MUS if m < mu[0] * (1 - BAND)]
        for j, m in enumerate(seq):
            lines.append((m / mu[0], dict(color="white", lw=0.9, ls="-"),
                          None if j else r"$s^* = \mu'/\mu$: $\tilde R$ at Fig. 3's $\mu'$ = " + ", ".join(f"{v:g}" for v in seq)))
    from matplotlib import patheffects

    halo = [patheffects.Stroke(linewidth=2.2, foreground="#333333"), patheffects.Normal()]
    handles = []
    for level, style, label in lines:
        boundary = _region_boundary(contacts, level)
        if boundary is None:
            continue
        bb = _closed(boundary) * f
        line, = ax.plot(bb[:, 0], bb[:, 1], zorder=3, **style)
        if style["color"] == "white":
            line.set_path_effects(halo)
        if label:
            handle = mpl.lines.Line2D([], [], label=label, **style)
            if style["color"] == "white":
                handle.set_path_effects(halo)
            handles.append(handle)
    pp = _closed(poly) * f
    ax.plot(pp[:, 0], pp[:, 1], color=_SUPPORT_EDGE, lw=1.0, ls=":", zorder=3)
    handles.append(mpl.lines.Line2D([], [], color=_SUPPORT_EDGE, lw=1.0, ls=":", label=r"support polygon $\tilde P$"))
    pts = contacts.points[:, :2] * f
    ax.scatter(pts[:, 0], pts[:, 1], s=40, color="white", edgecolor="black", zorder=4)
    for i, p in enumerate(pts):
        ax.annotate(f"{i + 1}", p, xytext=(4, 4), textcoords="offset points", fontsize=9, color="black", zorder=5)
    ax.set_xlabel(f"x [{uname}]")
    ax.set_ylabel(f"y [{uname}]")
    ax.set_aspect("equal")
    inside = _polygon.contains(poly, np.stack(np.meshgrid(x, y), axis=-1).reshape(-1, 2), tol=1e-12)
    fin = s.ravel()[inside & np.isfinite(s.ravel())]
    if fin.size:
        ax.set_title(f"{contacts.name or 'stance'}: required friction; inside the support polygon "
                     f"$s^*$ ranges {fin.min():.3g} .. {fin.max():.3g}", fontsize=10)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.0, -0.1), fontsize=8, frameon=False, ncol=1)
    return ax
