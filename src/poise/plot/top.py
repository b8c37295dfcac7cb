"""The top view of a stance and its region: :func:`plot_stance`, :func:`plot_region` (see :mod:`poise.plot`)."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ._base import (
    _CONE_COLORS,
    _OUTER_EDGE,
    _REGION_EDGE,
    _REGION_FILL,
    _SUPPORT_EDGE,
    PIECE_STYLES,
    _closed,
    _fill_region,
    _require_matplotlib,
    _unit_factor,
    clip_to_box,
    cone_top_view,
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
    from ..equilibrium import equilibrium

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
