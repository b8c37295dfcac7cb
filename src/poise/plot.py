"""Pictures of a stance and its feasible CoM region, seen from above (matplotlib, ``poise[plot]``).

The last step of the pipeline contacts -> forces -> wrench conditions -> region -> picture:

- :func:`plot_region`: the top view of one region ``R~`` -- shaded, the support polygon ``P~``, the
  contacts, the boundary drawn by type as in the paper's Fig. 3 (two-contact segments thick, SSI
  segments dashed, SSS curves solid, with the motion each one starts), the horizontal projections
  of the friction cones as in Fig. 2(b)-(d), and a CoM with its equilibrium status.
- :func:`plot_stance`: the same without a region (contacts, support polygon, cones).
- :func:`figure`: the paper's Figs. 2, 3 and 5 from the built-in scenes.
- :func:`save_figure`: PNG, SVG or PDF by the file's suffix.

matplotlib is imported inside the functions, so ``import poise.plot`` works without it. No
function here calls ``plt.show()`` or changes matplotlib's global state; :func:`figure` builds
its figures without pyplot, so it also runs in scripts and servers without a display.
"""

from __future__ import annotations

import csv as _csv
import os
from pathlib import Path

import numpy as np

from . import _polygon
from .errors import InputError, MissingExtraError

__all__ = [
    "plot_region",
    "plot_stance",
    "figure",
    "save_figure",
    "read_measurements",
    "format_for",
    "cone_top_view",
    "cone_generators",
    "PIECE_STYLES",
    "FIGURES",
]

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


# -- the top view ------------------------------------------------------------------------------


def plot_stance(
    contacts,
    ax=None,
    *,
    show_cones: bool = True,
    show_labels: bool = True,
    cone_height: float | None = None,
    unit: str = "auto",
    legend: bool = True,
    extent=None,
):
    """Top view of a stance: support polygon, contacts and the friction cones' projections.

    Parameters
    ----------
    contacts : Contacts
    ax : matplotlib.axes.Axes, optional
        Axes to draw in; a new figure's axes when omitted.
    show_cones : bool
        Draw the horizontal projection of each friction cone (see :func:`cone_top_view`).
    show_labels : bool
        Label the contacts ``x1 .. xk``.
    cone_height : float, optional
        Height above each contact at which the drawn cones are cut [m]; default ``0.25`` of the
        stance's size (:attr:`Contacts.scale`).
    unit : {"auto", "m", "cm", "mm"}
        Axis unit; ``"auto"`` is millimetres for pictures up to 2 m across, else metres.
    legend : bool
        Add a legend outside the axes, on the right.
    extent : array_like, shape (2, 2), optional
        ``[[xmin, ymin], [xmax, ymax]]`` to show [m]; default fits the stance, cones and region.

    Returns
    -------
    matplotlib.axes.Axes
    """
    return plot_region(
        None,
        ax,
        contacts=contacts,
        show_cones=show_cones,
        show_labels=show_labels,
        cone_height=cone_height,
        unit=unit,
        legend=legend,
        extent=extent,
    )


def plot_region(
    region,
    ax=None,
    *,
    com=None,
    show_cones: bool = True,
    show_labels: bool = True,
    show_outer: bool | None = None,
    show_support: bool = True,
    contacts=None,
    cone_height: float | None = None,
    unit: str = "auto",
    legend: bool = True,
    extent=None,
    fill: str = _REGION_FILL,
    region_label: str | None = None,
    title: str | None = None,
):
    """Top view of a feasible CoM region ``R~`` (paper Figs. 2 and 3).

    Draws, from back to front: the horizontal projections of the friction cones (Fig. 2(b)-(d);
    a quasi-flat contact's cone projects onto the whole plane, a steeper one onto a wedge with its
    apex at the contact, drawn with dotted edges), the shaded region (its certified inner polygon;
    the outer polygon as a thin line where the two are visibly apart), the support polygon ``P~``,
    the boundary by type when ``region.pieces`` is non-empty (Theorem 1; two-contact segments
    thick, SSI segments dashed, SSS curves solid, each labelled in the legend with the motion it
    starts, Sec. 4.3), the contacts (filled: quasi-flat; open: not) and a CoM with its equilibrium
    status from :func:`poise.equilibrium`.

    Parameters
    ----------
    region : Region or None
        The region to draw; ``None`` draws only the stance (then ``contacts`` is required).
    ax : matplotlib.axes.Axes, optional
        Axes to draw in; a new figure's axes (pyplot) when omitted.
    com : array_like, shape (2,) or (n, 2), optional
        Horizontal CoM position(s) [m] to mark, green when in equilibrium, red when not.
    show_cones : bool
        Draw the friction cones' horizontal projections.
    show_labels : bool
        Label the contacts ``x1 .. xk``.
    show_outer : bool, optional
        Draw the outer polygon; by default only when it is visibly apart from the inner one
        (Hausdorff distance above 0.3 % of the picture's size).
    show_support : bool
        Draw the support polygon.
    contacts : Contacts, optional
        The stance; default ``region.contacts``.
    cone_height : float, optional
        Height above each contact at which the drawn cones are cut [m]; default ``0.25`` of the
        stance's size.
    unit : {"auto", "m", "cm", "mm"}
        Axis unit; ``"auto"`` is millimetres for pictures up to 2 m across, else metres. Inputs
        (``com``, ``extent``) are always in metres.
    legend : bool
        Add a legend outside the axes, on the right, so that it covers nothing.
    extent : array_like, shape (2, 2), optional
        ``[[xmin, ymin], [xmax, ymax]]`` to show [m]; default fits everything drawn.
    fill : str
        Colour of the region.
    region_label : str, optional
        Legend text of the region (default names ``R~`` and its ``mu``).
    title : str, optional
        Axes title.

    Returns
    -------
    matplotlib.axes.Axes
        With equal aspect. Every artist carries a ``gid`` so scripts and tests can find it:
        ``"region"``, ``"outer"``, ``"boundary"``, ``"piece-two-contact"``, ``"piece-SSI"``,
        ``"piece-SSS"``, ``"support-polygon"``, ``"cone-<i>"``, ``"cone-wedge-<i>"``,
        ``"cone-ray-<i>"``, ``"contact-<i>"``, ``"contact-label-<i>"``, ``"com"``,
        ``"region-empty"``, ``"region-unbounded"`` (``<i>`` the 0-based contact). An unbounded
        region is drawn clipped to a window of about three stance sizes.

    Raises
    ------
    InputError
        ``region`` and ``contacts`` both missing, a bad ``unit``, or ``com`` of the wrong shape.
    MissingExtraError
        matplotlib is not installed (``pip install poise[plot]``).

    Examples
    --------
    >>> import matplotlib
    >>> matplotlib.use("Agg")
    >>> import poise
    >>> from poise.plot import plot_stance
    >>> c = poise.Contacts([[0, 0, 0], [0.2, 0, 0], [0.1, 0.17, 0.02]], [[0, 0, 1]] * 3, mu=0.5)
    >>> ax = plot_stance(c)
    >>> ax.get_xlabel()
    'x [mm]'
    """
    _require_matplotlib()
    from matplotlib.patches import Polygon as PolygonPatch

    if contacts is None:
        if region is None:
            raise InputError("plot_region needs a region, or contacts= to draw the stance alone")
        contacts = region.contacts
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(7.5, 5.5))
    _unit_factor(unit, 0.0)  # validate before drawing anything
    pts = contacts.points[:, :2]
    support = contacts.support_polygon
    k = contacts.k
    height = 0.25 * contacts.scale if cone_height is None else float(cone_height)
    if not (np.isfinite(height) and height > 0):
        raise InputError(f"cone_height must be a positive number of metres, got {cone_height!r}")

    # -- extent: everything drawn, in metres, before the unbounded wedges are added
    cones = [cone_top_view(contacts, i, height) for i in range(k)] if show_cones else []
    boxes = [pts, support]
    unbounded = region is not None and region.status == "unbounded"
    if region is not None and len(region.inner) and not unbounded:
        boxes.append(region.inner)
        if len(region.outer):
            boxes.append(region.outer)
    for cv in cones:
        boxes.append(cv["cap"])
    com_arr = None
    if com is not None:
        com_arr = np.asarray(com, dtype=float)
        if com_arr.shape == (2,):
            com_arr = com_arr[None, :]
        if com_arr.ndim != 2 or com_arr.shape[1] != 2 or not np.isfinite(com_arr).all():
            raise InputError(f"com must be finite with shape (2,) or (n, 2) [m], got shape {np.shape(com)}")
        boxes.append(com_arr)
    if extent is None:
        allp = np.vstack(boxes)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        span = float(max((hi - lo).max(), 1e-3 * contacts.scale, 1e-9))
        pad = (1.0 if unbounded else 0.1) * span  # an unbounded region: a window around the stance
        lo, hi = lo - pad, hi + pad
    else:
        ext = np.asarray(extent, dtype=float)
        if ext.shape != (2, 2) or not np.isfinite(ext).all() or (ext[1] <= ext[0]).any():
            raise InputError(f"extent must be [[xmin, ymin], [xmax, ymax]] with min < max [m], got {extent!r}")
        lo, hi = ext[0], ext[1]
    diag = float(np.linalg.norm(hi - lo))
    f, unit_name = _unit_factor(unit, float((hi - lo).max()))

    # -- cones (behind everything); many overlapping wedges are shaded lighter
    wedge_alpha = 0.07 * min(1.0, 3.0 / max(k, 1))
    for i, cv in enumerate(cones):
        color = _CONE_COLORS[i % len(_CONE_COLORS)]
        apex = pts[i]
        if not cv["whole_plane"] and len(cv["rays"]) == 2:
            r0, r1 = cv["rays"]
            a0, a1 = np.arctan2(r0[1], r0[0]), np.arctan2(r1[1], r1[0])
            if a1 < a0:
                a1 += 2 * np.pi
            arc = np.linspace(a0, a1, 64)
            wedge = np.vstack([apex, apex + 3 * diag * np.column_stack([np.cos(arc), np.sin(arc)])])
            ax.add_patch(
                PolygonPatch(
                    wedge * f,
                    closed=True,
                    facecolor=color,
                    edgecolor="none",
                    alpha=wedge_alpha,
                    zorder=0.5,
                    gid=f"cone-wedge-{i}",
                )
            )
            for j, r in enumerate((r0, r1)):
                seg = np.array([apex, apex + 3 * diag * r]) * f
                ax.plot(
                    seg[:, 0],
                    seg[:, 1],
                    color=color,
                    linestyle=":",
                    linewidth=1.3,
                    zorder=0.6,
                    gid=f"cone-ray-{i}",
                    label="_edge of a cone's projection (wedge)" if j else "_nolegend_",
                )
        ax.add_patch(
            PolygonPatch(
                cv["shape"] * f,
                closed=True,
                facecolor=color,
                edgecolor=color,
                alpha=0.22,
                linewidth=0.8,
                zorder=0.7,
                gid=f"cone-{i}",
            )
        )
        ax.plot(
            _closed(cv["cap"])[:, 0] * f,
            _closed(cv["cap"])[:, 1] * f,
            color=color,
            linewidth=1.0,
            zorder=0.75,
            gid=f"cone-{i}",
        )

    # -- the region
    mu_text = _mu_text(contacts.mu)
    if region is not None:
        status = region.status
        if unbounded:  # draw the part in the window (margin so no clipped edge shows)
            win_lo, win_hi = lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo)
            region = _clipped_region(region, win_lo, win_hi)
        label = region_label if region_label is not None else rf"feasible CoM region $\tilde{{R}}$ ({mu_text})"
        if status in ("bounded", "unbounded") and len(region.inner) >= 3:
            _fill_region(ax, region.inner * f, facecolor=fill, label=label)
        elif len(region.inner):  # degenerate: a segment or a point
            p = _closed(region.inner) * f if len(region.inner) > 2 else region.inner * f
            ax.plot(
                p[:, 0],
                p[:, 1],
                color=_REGION_EDGE,
                linewidth=3,
                marker="o",
                markersize=4,
                zorder=1.0,
                label=label + " (degenerate)",
                gid="region",
            )
        if status == "empty":
            ax.text(
                0.5,
                0.5,
                r"$\tilde{R}$ is empty: no CoM position balances",
                transform=ax.transAxes,
                ha="center",
                va="center",
                fontsize=10,
                color="#A00000",
                zorder=6,
                gid="region-empty",
            )
        if status == "unbounded":
            ax.text(
                0.02,
                0.02,
                r"$\tilde{R}$ is unbounded (drawn clipped)",
                transform=ax.transAxes,
                ha="left",
                va="bottom",
                fontsize=8,
                color="#A00000",
                zorder=6,
                gid="region-unbounded",
            )
        if len(region.outer) >= 3 and len(region.inner) >= 1:
            if show_outer is None:
                h = region.hausdorff
                draw_outer = bool(np.isfinite(h) and h > 3e-3 * max(float((hi - lo).max()), 1e-300))
            else:
                draw_outer = bool(show_outer)
            if draw_outer:
                o = _closed(region.outer) * f
                ax.plot(
                    o[:, 0],
                    o[:, 1],
                    color=_OUTER_EDGE,
                    linewidth=0.7,
                    linestyle="-",
                    zorder=1.1,
                    label=r"certified outer bound of $\tilde{R}$",
                    gid="outer",
                )

    # -- support polygon
    if show_support and len(support) >= 2:
        sp = _closed(support) * f if len(support) > 2 else support * f
        ax.plot(
            sp[:, 0],
            sp[:, 1],
            color=_SUPPORT_EDGE,
            linewidth=1.0,
            zorder=2.0,
            label=r"support polygon $\tilde{P}$",
            gid="support-polygon",
        )

    # -- boundary by type (Theorem 1), or the plain boundary
    if region is not None and len(region.inner) >= 3:
        if region.pieces:
            seen = set()
            for piece in region.pieces:
                style = dict(
                    PIECE_STYLES.get(
                        piece.type, {"color": "k", "linewidth": 1.5, "linestyle": "-", "label": piece.type}
                    )
                )
                lbl = style.pop("label")
                p = np.asarray(piece.points, dtype=float) * f
                if len(p) == 0:
                    continue
                ax.plot(
                    p[:, 0],
                    p[:, 1],
                    zorder=3.0 if piece.type != "two-contact" else 2.9,
                    label=lbl if piece.type not in seen else "_nolegend_",
                    gid=f"piece-{piece.type}",
                    **style,
                )
                seen.add(piece.type)
        else:
            b = _closed(region.inner) * f
            ax.plot(
                b[:, 0],
                b[:, 1],
                color=_REGION_EDGE,
                linewidth=1.6,
                zorder=3.0,
                label=r"boundary of $\tilde{R}$",
                gid="boundary",
            )

    # -- contacts
    qf = contacts.quasi_flat
    for i in range(k):
        face = "black" if qf[i] else "white"
        lbl = (
            "contact, quasi-flat (its cone projects onto the whole plane)"
            if qf[i]
            else "contact, not quasi-flat (its cone projects onto a wedge)"
        )
        first = i == int(np.flatnonzero(qf == qf[i])[0])
        ax.plot(
            pts[i, 0] * f,
            pts[i, 1] * f,
            marker="o",
            markersize=7,
            markerfacecolor=face,
            markeredgecolor="black",
            markeredgewidth=1.4,
            linestyle="none",
            zorder=5,
            label=lbl if first else "_nolegend_",
            gid=f"contact-{i}",
        )
    if show_labels:
        _label_contacts(ax, pts, f, lo, hi)

    # -- centre of mass
    if com_arr is not None:
        _draw_com(ax, contacts, com_arr, f)

    ax.set_xlim(lo[0] * f, hi[0] * f)
    ax.set_ylim(lo[1] * f, hi[1] * f)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel(f"x [{unit_name}]")
    ax.set_ylabel(f"y [{unit_name}]")
    ax.grid(True, color="#DDDDDD", linewidth=0.6, zorder=-1)
    ax.set_axisbelow(True)
    if title is not None:
        ax.set_title(title)
    if legend:
        ax.legend(**_legend_kwargs(ax))
    return ax


def _clipped_region(region, lo, hi):
    from dataclasses import replace

    return replace(region, inner=clip_to_box(region.inner, lo, hi), outer=clip_to_box(region.outer, lo, hi))


def _mu_text(mu: np.ndarray) -> str:
    if np.allclose(mu, mu[0]):
        return rf"$\mu$ = {mu[0]:.3g}"
    return r"$\mu$ = " + ", ".join(f"{m:.3g}" for m in mu)


def _legend_kwargs(ax) -> dict:
    handles, labels = _unique_handles([ax])
    return {
        "handles": handles,
        "labels": labels,
        "loc": "upper left",
        "bbox_to_anchor": (1.02, 1.0),
        "borderaxespad": 0.0,
        "fontsize": 8,
        "frameon": False,
    }


# Legend entries in reading order: what is feasible, its boundary by type, then the stance, then data.
_LEGEND_ORDER = (
    "region",
    "band",
    "outer",
    "boundary",
    "piece-two-contact",
    "piece-SSI",
    "piece-SSS",
    "support-polygon",
    "contact",
    "cone",
    "measured",
    "com",
)


def _legend_rank(handle) -> int:
    gid = handle.get_gid() or ""
    for rank, key in enumerate(_LEGEND_ORDER):
        if gid == key or gid.startswith(key + "-"):
            return rank
    return len(_LEGEND_ORDER)


def _unique_handles(axes):
    """Legend handles of several axes, each label once, in a reading order that explains the picture."""
    found: dict = {}
    for ax in axes:
        h, lab = ax.get_legend_handles_labels()
        for hh, ll in zip(h, lab):
            if ll and not ll.startswith("_") and ll not in found:
                found[ll] = hh
    items = sorted(found.items(), key=lambda item: _legend_rank(item[1]))  # stable: keeps drawing order
    return [hh for _, hh in items], [ll for ll, _ in items]


def _label_contacts(ax, pts: np.ndarray, f: float, lo: np.ndarray, hi: np.ndarray) -> None:
    import matplotlib.patheffects as pe

    centre = pts.mean(axis=0)
    span = float((hi - lo).max())
    for i, p in enumerate(pts):
        d = p - centre
        nd = np.linalg.norm(d)
        d = d / nd if nd > 1e-12 * span else np.array([0.0, 1.0])
        q = p + 0.045 * span * d
        ax.text(
            q[0] * f,
            q[1] * f,
            rf"$x_{{{i + 1}}}$",
            ha="center",
            va="center",
            fontsize=12,
            zorder=6,
            gid=f"contact-label-{i}",
            path_effects=[pe.withStroke(linewidth=3, foreground="white")],
        )


def _draw_com(ax, contacts, com_arr: np.ndarray, f: float) -> None:
    from .equilibrium import equilibrium

    results = [equilibrium(contacts, c) for c in com_arr]
    for c, res in zip(com_arr, results):
        ok = bool(res.feasible)
        ax.plot(
            c[0] * f,
            c[1] * f,
            marker="o" if ok else "X",
            markersize=10,
            markerfacecolor="#2CA02C" if ok else "#D62728",
            markeredgecolor="black",
            linestyle="none",
            zorder=7,
            gid="com",
            label="CoM in equilibrium" if ok else "CoM not in equilibrium (no balancing forces)",
        )


# -- saving ------------------------------------------------------------------------------------


def format_for(path) -> str:
    """The picture format a file name asks for: ``"png"``, ``"svg"`` or ``"pdf"`` (any case).

    Raises
    ------
    InputError
        Any other suffix.
    """
    p = Path(os.fspath(path))
    fmt = _SAVE_FORMATS.get(p.suffix.lower())
    if fmt is None:
        raise InputError(
            f"cannot tell the picture format from {str(p)!r} (suffix {p.suffix!r}): "
            "use a file name ending in .png, .svg or .pdf"
        )
    return fmt


def save_figure(fig_or_ax, path) -> Path:
    """Save a matplotlib figure as PNG, SVG or PDF, chosen by the file's suffix.

    Writes exactly the file asked for (replacing it if it exists) and nothing else. The SVG and
    PDF carry no creation date, so the same picture gives the same file.

    Parameters
    ----------
    fig_or_ax : matplotlib.figure.Figure or matplotlib.axes.Axes
        The figure, or any of its axes.
    path : str or os.PathLike
        Output file; its suffix (``.png``, ``.svg`` or ``.pdf``, any case) picks the format.

    Returns
    -------
    pathlib.Path
        The path written.

    Raises
    ------
    InputError
        Another suffix, a missing directory, a path that is a directory, or an object that is not
        a matplotlib figure or axes.
    """
    _require_matplotlib()
    fig = getattr(fig_or_ax, "figure", None) if not hasattr(fig_or_ax, "savefig") else fig_or_ax
    if fig is None or not hasattr(fig, "savefig"):
        raise InputError(f"save_figure needs a matplotlib Figure or Axes, got {type(fig_or_ax).__name__}")
    path = Path(os.fspath(path))
    fmt = format_for(path)
    if path.is_dir():
        raise InputError(f"{str(path)!r} is a directory: give a file name ending in .png, .svg or .pdf")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"directory {str(parent)!r} does not exist: create it first, or write elsewhere")
    metadata = {"png": {"Software": None}, "svg": {"Date": None}, "pdf": {"CreationDate": None}}[fmt]
    import matplotlib

    # A fixed salt makes SVG element ids, and so the file, the same for the same picture.
    with matplotlib.rc_context({"svg.hashsalt": "poise"}):
        fig.savefig(path, format=fmt, dpi=150 if fmt == "png" else None, bbox_inches="tight", metadata=metadata)
    return path


# -- measurements (the virtual experiment's CSV) -------------------------------------------------


def read_measurements(path):
    """Read measured critical CoM positions from a CSV file (the format Fig. 5 overlays).

    Format: comma-separated text with a header row naming the columns. ``x`` and ``y`` are the
    horizontal CoM position in metres (world frame of the scene) and are required; ``mode`` is
    optional free text saying what was seen when the stance stopped balancing -- the boundary
    type (``two-contact``, ``SSI``, ``SSS``) or the motion (``tip-over``/``lift``, ``roll``,
    ``slide``) or anything else, for grouping in the legend. Other columns are ignored, lines
    starting with ``#`` are comments, and an empty ``mode`` cell counts as no mode. Example::

        # critical CoM positions, metres
        x,y,mode
        0.0421,0.0113,two-contact
        0.0650,0.0802,SSS

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    xy : ndarray, shape (n, 2)
        Positions [m].
    mode : list of str, length n
        The ``mode`` column (``""`` where missing or when the column is absent).

    Raises
    ------
    InputError
        Missing file, no ``x``/``y`` column, or a value that is not a finite number.
    """
    path = Path(os.fspath(path))
    if not path.is_file():
        raise InputError(f"measurement CSV {str(path)!r} does not exist")
    with open(path, newline="", encoding="utf-8") as fh:
        lines = [ln for ln in fh if ln.strip() and not ln.lstrip().startswith("#")]
    reader = _csv.DictReader(lines, skipinitialspace=True)
    fields = {(name or "").strip().lower(): name for name in (reader.fieldnames or [])}
    if "x" not in fields or "y" not in fields:
        raise InputError(
            f"measurement CSV {str(path)!r} needs a header row with columns x, y [m] (and optionally mode); "
            f"got columns {list(reader.fieldnames or [])}"
        )
    xy, modes = [], []
    for row_no, row in enumerate(reader, start=2):
        try:
            x = float(row[fields["x"]])
            y = float(row[fields["y"]])
        except (TypeError, ValueError) as exc:
            raise InputError(f"{str(path)!r}, data row {row_no - 1}: x and y must be numbers [m], got {row!r}") from exc
        if not (np.isfinite(x) and np.isfinite(y)):
            raise InputError(f"{str(path)!r}, data row {row_no - 1}: x and y must be finite, got {x!r}, {y!r}")
        xy.append((x, y))
        modes.append((row.get(fields["mode"]) or "").strip() if "mode" in fields else "")
    return np.array(xy, dtype=float).reshape(-1, 2), modes


def _plot_measurements(ax, xy: np.ndarray, modes: list, f: float, label: str = "measured critical CoM") -> None:
    label_base = label
    groups: dict = {}
    for p, m in zip(xy, modes):
        groups.setdefault(m, []).append(p)
    extra = iter(("#444444", "#9467BD", "#8C564B", "#E377C2", "#17BECF", "#BCBD22"))
    known = ("two-contact", "SSI", "SSS")

    def rank(m):
        kind = _MODE_ALIASES.get(m.lower(), m)
        return known.index(kind) if kind in known else len(known)

    for m in sorted(groups, key=rank):  # stable: unknown modes keep their order in the file
        ps = np.array(groups[m]) * f
        kind = _MODE_ALIASES.get(m.lower(), m)
        color = _MODE_COLORS.get(kind) or next(extra, "#444444")
        label = label_base + (f" ({m})" if m else "")
        ax.plot(
            ps[:, 0],
            ps[:, 1],
            marker="x",
            markersize=7,
            markeredgewidth=1.8,
            color=color,
            linestyle="none",
            zorder=8,
            label=label,
            gid="measured",
        )


# -- the paper's figures -------------------------------------------------------------------------


def figure(
    name: str, *, out=None, csv=None, scene=None, mu=None, tol: float = 1e-5, csv_label: str = "measured critical CoM"
):
    """One of the paper's figures, computed from a built-in scene.

    - ``"fig2"`` (paper Fig. 2): the motivational example. (a) the stance in 3D with its
      friction cones at ``mu = 0.7``; (b)-(d) the cones' horizontal projections, seen from above,
      at ``mu = 0.5, 0.4, 0.2``.
    - ``"fig3"`` (paper Fig. 3): the motivational example's region ``R~`` at
      ``mu = 0.5, 0.4, 0.2, 0.1``, the boundary drawn by type.
    - ``"fig5"`` (paper Fig. 5): the experiment ``paper-experiment``. (a) ``R~`` at ``mu = 0.26``
      with the contacts and cone projections; (b) the band between ``R~`` at
      ``mu = 0.26 (1 - 0.13)`` and at ``mu = 0.26 (1 + 0.13)`` (the measured friction's standard
      deviation), with measured critical CoM positions overlaid from ``csv``. The CSV has a
      header row with columns ``x, y`` in metres and an optional ``mode`` column (see
      :func:`read_measurements`); ``poise experiment --csv`` writes it.

    Parameters
    ----------
    name : {"fig2", "fig3", "fig5"}
    out : str or os.PathLike, optional
        Also save the figure there (PNG, SVG or PDF by suffix, see :func:`save_figure`).
    csv : str or os.PathLike, optional
        Measured critical CoM positions to overlay on ``fig5`` (an error for the other figures).
    scene : str or os.PathLike, optional
        Another scene (name or JSON path) to draw the same figure for; default ``"motivational"``
        for ``fig2``/``fig3`` and ``"paper-experiment"`` for ``fig5``.
    mu : float or sequence of float, optional
        Other friction values: one per panel for ``fig2``/``fig3`` (4 values), the nominal value
        for ``fig5`` (default: the scene's ``mu``).
    tol : float
        Requested relative area gap of the regions (:func:`poise.region`); ``1e-5`` is far below
        what a picture can show (about ``5e-6`` of the region's size).
    csv_label : str
        Legend text of the CSV's points (say ``"simulated critical CoM"`` for the virtual
        experiment's output); each ``mode`` is added in brackets.

    Returns
    -------
    matplotlib.figure.Figure
        Built without pyplot (no global state; close it by dropping it).

    Raises
    ------
    InputError
        An unknown figure name, a ``csv`` for a figure other than ``fig5``, wrong ``mu``, or an
        unknown scene.
    MissingExtraError
        matplotlib is not installed (``pip install poise[plot]``).
    """
    _require_matplotlib()
    if name not in FIGURES:
        raise InputError(f"unknown figure {name!r}: choose one of {', '.join(FIGURES)}")
    if csv is not None and name != "fig5":
        raise InputError(f"--csv measurements are overlaid on fig5 only, not on {name}")
    from . import scenes as _scenes

    # check the options before any work
    if name == "fig2":
        mus = _panel_mus(mu, (0.7, 0.5, 0.4, 0.2))
    elif name == "fig3":
        mus = _panel_mus(mu, (0.5, 0.4, 0.2, 0.1))
    elif mu is not None:
        try:
            nominal = float(mu)
        except (TypeError, ValueError):
            nominal = float("nan")
        if not (np.isfinite(nominal) and nominal > 0):
            raise InputError(f"mu for fig5 must be one positive number, got {mu!r}")
    measured = read_measurements(csv) if csv is not None else None
    default_scene = "paper-experiment" if name == "fig5" else "motivational"
    contacts = _scenes.scene(default_scene if scene is None else scene)
    if name == "fig2":
        fig = _fig2(contacts, mus, tol)
    elif name == "fig3":
        fig = _fig3(contacts, mus, tol)
    else:
        if mu is None:
            nominal = float(np.mean(contacts.mu))
        fig = _fig5(contacts, nominal, 0.13, measured, tol, csv_label)
    if out is not None:
        save_figure(fig, out)
    return fig


def _panel_mus(mu, default):
    if mu is None:
        return tuple(default)
    vals = np.atleast_1d(np.asarray(mu, dtype=float))
    if vals.shape != (len(default),) or not np.isfinite(vals).all() or (vals <= 0).any():
        raise InputError(f"mu must be {len(default)} positive numbers, one per panel, got {mu!r}")
    return tuple(float(v) for v in vals)


def _region(contacts, tol):
    from .api import region

    return region(contacts, tol=tol)


def _new_figure(width: float, height: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def _quasi_text(contacts) -> str:
    qf = np.flatnonzero(contacts.quasi_flat)
    if len(qf) == contacts.k:
        return "all contacts quasi-flat"
    if len(qf) == 0:
        return "no contact quasi-flat"
    return "quasi-flat: " + ", ".join(f"$x_{i + 1}$" for i in qf)


def _common_extent(contacts_list, regions, height):
    boxes = []
    for c in contacts_list:
        boxes.append(c.points[:, :2])
        if height:
            boxes.extend(cone_top_view(c, i, height)["cap"] for i in range(c.k))
    unbounded = False
    for r in regions:
        if r is not None and r.status == "unbounded":
            unbounded = True
        elif r is not None and len(r.inner):
            boxes.append(r.inner)
    allp = np.vstack(boxes)
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = (1.0 if unbounded else 0.1) * float((hi - lo).max())
    return np.array([lo - pad, hi + pad])


def _figure_legend(fig, axes, ncol=2):
    handles, labels = _unique_handles(axes)
    fig.legend(handles, labels, loc="outside lower center", ncols=ncol, fontsize=8.5, frameon=False)


def _fig2(contacts, mus, tol):
    fig = _new_figure(11.0, 9.4)
    c0 = contacts.with_mu(mus[0])
    ax3 = fig.add_subplot(2, 2, 1, projection="3d")
    _draw_3d(ax3, c0)
    ax3.set_title(f"(a) $\\mu$ = {mus[0]:g} — {_quasi_text(c0)}", fontsize=10)
    height = 0.25 * contacts.scale
    cs = [contacts.with_mu(m) for m in mus[1:]]
    extent = _common_extent(cs, [], height)
    axes = []
    for j, (c, m) in enumerate(zip(cs, mus[1:])):
        ax = fig.add_subplot(2, 2, j + 2)
        plot_region(None, ax, contacts=c, show_cones=True, legend=False, extent=extent, cone_height=height)
        ax.set_title(f"({'bcd'[j]}) $\\mu$ = {m:g} — {_quasi_text(c)}", fontsize=10)
        axes.append(ax)
    handles, labels = _unique_handles(axes)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    handles += [
        Patch(facecolor=_CONE_COLORS[0], alpha=0.3, edgecolor=_CONE_COLORS[0]),
        Line2D([], [], color="#555555", linestyle=":", linewidth=1.3),
    ]
    labels += [
        f"friction cone cut {height * 1000:.0f} mm above its contact, seen from above",
        "edges of a cone's projection (a wedge, when not quasi-flat)",
    ]
    fig.legend(handles, labels, loc="outside lower center", ncols=2, fontsize=8.5, frameon=False)
    fig.suptitle("Fig. 2: horizontal projections of the friction cones as $\\mu$ decreases", fontsize=12)
    return fig


def _draw_3d(ax, contacts) -> None:
    """The stance in 3D: contacts, friction cones (cut at 0.25 of the stance's size), base plane."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    f = 1000.0 if contacts.scale <= 2.0 else 1.0
    unit = "mm" if f == 1000.0 else "m"
    pts = contacts.points
    height = 0.25 * contacts.scale
    drawn = [pts]
    for i in range(contacts.k):
        color = _CONE_COLORS[i % len(_CONE_COLORS)]
        u = cone_generators(contacts, i, 49)
        r = np.linspace(0, height, 6)
        # Cut by the horizontal plane `height` above the contact, as in the top views (a sphere
        # for a cone that reaches the horizontal).
        if (u[:, 2] > 1e-9).all():
            u = u / u[:, 2:3]
        else:
            u = u / np.linalg.norm(u, axis=1, keepdims=True)
        pts3 = pts[i][None, None, :] + r[:, None, None] * u[None, :, :]
        drawn.append(pts3[-1])
        ax.plot_surface(
            pts3[..., 0] * f, pts3[..., 1] * f, pts3[..., 2] * f, color=color, alpha=0.35, linewidth=0, shade=True
        )
        # a terrain patch under the contact
        patch = _terrain_patch(contacts, i, 0.12 * contacts.scale)
        ax.add_collection3d(
            Poly3DCollection([patch * f], facecolor="#B8A88A", edgecolor="#6B5B3E", alpha=0.6, linewidth=0.5)
        )
        ax.scatter(*(pts[i] * f), color="black", s=25, depthshade=False)
        ax.text(*(pts[i] * f + np.array([0, 0, -0.09 * contacts.scale * f])), f"$x_{i + 1}$", fontsize=11, ha="center")
    if contacts.k >= 3:
        tri = _polygon.convex_hull(pts[:, :2])
        idx = [int(np.argmin(np.linalg.norm(pts[:, :2] - v, axis=1))) for v in tri]
        ax.add_collection3d(
            Poly3DCollection([pts[idx] * f], facecolor="#9ECAE1", edgecolor="#3182BD", alpha=0.25, linewidth=1.0)
        )
    allp = np.vstack(drawn) * f
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    ax.set_box_aspect(np.maximum(hi - lo, 1e-9 * f), zoom=1.15)
    ax.set_xlabel(f"x [{unit}]", fontsize=8)
    ax.set_ylabel(f"y [{unit}]", fontsize=8)
    ax.set_zlabel(f"z [{unit}]", fontsize=8)
    ax.tick_params(labelsize=7)
    ax.view_init(elev=24, azim=-62)


def _terrain_patch(contacts, i: int, half: float) -> np.ndarray:
    """A square of terrain under contact ``i``, orthogonal to its normal, shape (4, 3) [m]."""
    s, t = contacts.tangent_s[i], contacts.tangent_t[i]
    p = contacts.points[i]
    return np.array([p + half * (a * s + b * t) for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1))])


def _fig3(contacts, mus, tol):
    fig = _new_figure(10.5, 10.0)
    cs = [contacts.with_mu(m) for m in mus]
    regions = [_region(c, tol) for c in cs]
    extent = _common_extent(cs[:1], regions, 0.0)
    grid = fig.subplots(2, 2, sharex=True, sharey=True)
    axes = list(grid.ravel())
    for j, (ax, c, r, m) in enumerate(zip(axes, cs, regions, mus)):
        plot_region(
            r,
            ax,
            show_cones=False,
            legend=False,
            extent=extent,
            region_label=r"feasible CoM region $\tilde{R}$ (shaded)",
        )
        ax.set_title(f"({'abcd'[j]}) $\\mu$ = {m:g} — {_quasi_text(c)}", fontsize=10)
    for ax in axes:
        ax.label_outer()
    _figure_legend(fig, axes)
    fig.suptitle(r"Fig. 3: the region $\tilde{R}$ and its boundary by type as $\mu$ decreases", fontsize=12)
    return fig


def _fig5(contacts, nominal, spread, measured, tol, csv_label="measured critical CoM"):
    from matplotlib.patches import PathPatch
    from matplotlib.path import Path as MplPath

    fig = _new_figure(13.0, 6.6)
    c_nom = contacts.with_mu(nominal)
    lo_mu, hi_mu = nominal * (1 - spread), nominal * (1 + spread)
    r_nom = _region(c_nom, tol)
    r_lo = _region(contacts.with_mu(lo_mu), tol)
    r_hi = _region(contacts.with_mu(hi_mu), tol)
    height = 0.25 * contacts.scale
    boxes = [r_nom, r_hi]
    extent = _common_extent([c_nom], boxes, 0.0)
    if measured is not None and len(measured[0]):
        allp = np.vstack([extent, measured[0]])
        lo_, hi_ = allp.min(axis=0), allp.max(axis=0)
        extent = np.array(
            [
                np.minimum(extent[0], lo_ - 0.03 * (hi_ - lo_).max()),
                np.maximum(extent[1], hi_ + 0.03 * (hi_ - lo_).max()),
            ]
        )
    f, _ = _unit_factor("auto", float((extent[1] - extent[0]).max()))

    ax_a = fig.add_subplot(1, 2, 1)
    plot_region(r_nom, ax_a, show_cones=True, legend=False, extent=extent, cone_height=height)
    ax_a.set_title(f"(a) $\\mu$ = {nominal:.3g}: " + r"$\tilde{R}$ and the cones' projections", fontsize=10)

    ax_b = fig.add_subplot(1, 2, 2)
    plot_region(None, ax_b, contacts=c_nom, show_cones=False, legend=False, extent=extent)
    band_label = (
        rf"$\tilde{{R}}$ between $\mu$ = {lo_mu:.3g} and {hi_mu:.3g} "
        rf"($\bar\mu \pm$ {spread * 100:.0f}%)"
    )
    if len(r_hi.inner) >= 3:
        outer = _closed(r_hi.inner) * f
        verts = [outer]
        codes = [MplPath.MOVETO] + [MplPath.LINETO] * (len(outer) - 2) + [MplPath.CLOSEPOLY]
        if len(r_lo.inner) >= 3:
            hole = _closed(r_lo.inner[::-1]) * f
            verts.append(hole)
            codes += [MplPath.MOVETO] + [MplPath.LINETO] * (len(hole) - 2) + [MplPath.CLOSEPOLY]
        ax_b.add_patch(
            PathPatch(
                MplPath(np.vstack(verts), codes),
                facecolor=_BAND_FILL,
                edgecolor="none",
                alpha=0.9,
                zorder=1.0,
                label=band_label,
                gid="band",
            )
        )
    if len(r_lo.inner) >= 3:
        _fill_region(
            ax_b,
            r_lo.inner * f,
            facecolor=_REGION_FILL,
            label=rf"$\tilde{{R}}$ at $\mu$ = {lo_mu:.3g} (feasible for every $\mu$ in the band)",
        )
    for r in (r_lo, r_hi):
        _draw_boundary(ax_b, r, f, thin=True)
    if measured is not None and len(measured[0]):
        _plot_measurements(ax_b, measured[0], measured[1], f, csv_label)
    ax_b.set_title(
        f"(b) $\\mu$ = {nominal:.3g} $\\pm$ {spread * 100:.0f}%"
        + (f": {csv_label} positions" if measured is not None else ""),
        fontsize=10,
    )
    _figure_legend(fig, [ax_a, ax_b], ncol=3)
    fig.suptitle(f"Fig. 5: the experiment ({contacts.name or 'scene'})", fontsize=12)
    return fig


def _draw_boundary(ax, region, f: float, *, thin: bool = False) -> None:
    if len(region.inner) < 3:
        return
    scale = 0.6 if thin else 1.0
    if region.pieces:
        for piece in region.pieces:
            style = dict(
                PIECE_STYLES.get(piece.type, {"color": "k", "linewidth": 1.5, "linestyle": "-", "label": piece.type})
            )
            lbl = style.pop("label")
            style["linewidth"] = style["linewidth"] * scale
            p = np.asarray(piece.points, dtype=float) * f
            if len(p):
                ax.plot(p[:, 0], p[:, 1], zorder=3.0, label=lbl, gid=f"piece-{piece.type}", **style)
    else:
        b = _closed(region.inner) * f
        ax.plot(
            b[:, 0],
            b[:, 1],
            color=_REGION_EDGE,
            linewidth=1.6 * scale,
            zorder=3.0,
            label=r"boundary of $\tilde{R}$",
            gid="boundary",
        )
