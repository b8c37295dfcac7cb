"""Saving, the measurement CSV and the paper's figures (see :mod:`poise.plot`)."""

from __future__ import annotations

import csv as _csv
import os
from pathlib import Path

import numpy as np

from .. import _polygon
from ..errors import InputError
from ._base import (
    _BAND_FILL,
    _CONE_COLORS,
    _MODE_ALIASES,
    _MODE_COLORS,
    _REGION_EDGE,
    _REGION_FILL,
    _SAVE_FORMATS,
    FIGURES,
    PIECE_STYLES,
    _closed,
    _fill_region,
    _require_matplotlib,
    _unit_factor,
    cone_generators,
    cone_top_view,
)
from .top import _unique_handles, plot_region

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
    - ``"friction-map"``: the required friction factor ``s*`` (:func:`poise.required_friction`)
      as a heat map over the support polygon, iso-lines at ``s* = 1`` (the region at the scene's
      ``mu``), ``0.87`` and ``1.13`` (the band ``mu (1 -+ 0.13)``) and Fig. 3's ``mu' / mu``
      (:func:`poise.plot.frictionmap.friction_map`); default scene ``"motivational"``.
    - ``"fig5"`` (paper Fig. 5): the experiment ``paper-experiment``. (a) ``R~`` at ``mu = 0.26``
      with the contacts and cone projections; (b) the band between ``R~`` at
      ``mu = 0.26 (1 - 0.13)`` and at ``mu = 0.26 (1 + 0.13)`` (the measured friction's standard
      deviation), with measured critical CoM positions overlaid from ``csv``. The CSV has a
      header row with columns ``x, y`` in metres and an optional ``mode`` column (see
      :func:`read_measurements`); ``poise experiment --csv`` writes it.

    Parameters
    ----------
    name : {"fig2", "fig3", "fig5", "friction-map"}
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
    from .. import scenes as _scenes

    # check the options before any work
    if name == "fig2":
        mus = _panel_mus(mu, (0.7, 0.5, 0.4, 0.2))
    elif name == "fig3":
        mus = _panel_mus(mu, (0.5, 0.4, 0.2, 0.1))
    elif mu is not None and name == "friction-map":
        raise InputError("the friction map takes the scene's own mu; scale it with a scene file instead")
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
    elif name == "friction-map":
        from .frictionmap import friction_map

        fig = _new_figure(7.5, 7.4)
        friction_map(contacts, fig.subplots())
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
    from ..api import region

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
