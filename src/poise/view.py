"""An interactive 3D view of a stance and its feasible CoM region, as one HTML file (``poise[plot]``).

:func:`view_html` writes a single self-contained HTML file (plotly, with plotly.js embedded): it
opens offline in any browser, can be mailed or attached to a report, and needs no server. It
shows the terrain patch under each contact, the contacts, their friction cones (surfaces), the
base plane ``Delta`` (three contacts), the support prism (the vertical prism over the support
polygon) and the feasible region's prism (the region ``R`` is a vertical prism over ``R~``,
Prop. 2.1), its top edge drawn by boundary type when the region has analytic pieces. Hovering
over a contact or its cone gives the contact's data: position, normal, ``mu``, whether it is
quasi-flat, its tameness margin, and what it does at the boundary (lifts, rolls, slides).

:func:`view_figure` returns the same picture as a ``plotly.graph_objects.Figure`` (for notebooks).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .errors import InputError, MissingExtraError

__all__ = ["view_html", "view_figure"]

#: The HTML element id of the plot in files written by :func:`view_html`.
DIV_ID = "poise-view"

_PIECE_LINES = {
    "two-contact": {
        "color": "#0B4F8A",
        "width": 9,
        "dash": "solid",
        "name": "two-contact segment: tip-over (one contact lifts)",
    },
    "SSI": {"color": "#D55E00", "width": 6, "dash": "dash", "name": "SSI segment: one contact rolls, two slide"},
    "SSS": {"color": "#009E73", "width": 6, "dash": "solid", "name": "SSS curve: all three slide"},
}
_CONE_COLORS = ("#E69F00", "#CC79A7", "#8C6D31", "#7F7F7F", "#B07AA1", "#9C755F")


def _require_plotly():
    try:
        import plotly.graph_objects as go
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise MissingExtraError("poise.view needs plotly, which is not installed: pip install poise[plot]") from exc
    return go


def _html_escape(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _fmt(v, f: float = 1.0, digits: int = 4) -> str:
    return "(" + ", ".join(f"{x * f:.{digits}g}" for x in v) + ")"


def _contact_labels(region, k: int) -> list[str]:
    """Per contact, what it does where the CoM crosses the boundary (Sec. 4.3), as hover text."""
    out = [[] for _ in range(k)]
    if region is None:
        return ["" for _ in range(k)]
    if region.pieces:
        verbs = {"lift": "lifts", "roll": "rolls", "slide": "slides"}
        for piece in region.pieces:
            others = "".join(f"x{j + 1}" for j in piece.contacts)
            where = f"{piece.type} ({others})"
            for key, verb in verbs.items():
                for i in piece.motion.get(key, []):
                    if 0 <= int(i) < k:
                        out[int(i)].append(f"{verb} at {where}")
        return ["<br>".join(dict.fromkeys(lines)) for lines in out]
    if region.vertices:
        n = len(region.vertices)
        counts = np.zeros((k, 3), dtype=int)
        for v in region.vertices:
            for col, group in enumerate((v.lift, v.slide, v.stick)):
                for i in group:
                    counts[int(i), col] += 1
        return [
            f"at the {n} support points of R~: lifts at {c[0]}, slides at {c[1]}, sticks or rolls at {c[2]}"
            for c in counts
        ]
    return ["" for _ in range(k)]


def _prism_mesh(go, poly: np.ndarray, z0: float, z1: float, f: float, caps: bool = True, **kw):
    """A vertical prism over a convex counter-clockwise polygon, as one Mesh3d (walls, and caps)."""
    n = len(poly)
    x = np.concatenate([poly[:, 0], poly[:, 0]]) * f
    y = np.concatenate([poly[:, 1], poly[:, 1]]) * f
    z = np.concatenate([np.full(n, z0), np.full(n, z1)]) * f
    i, j, kk = [], [], []
    for a in range(n):
        b = (a + 1) % n
        i += [a, b]
        j += [b, n + b]
        kk += [n + a, n + a]
    for a in range(1, n - 1) if caps else ():  # caps: fans (the polygon is convex)
        i += [0, n]
        j += [a, n + a]
        kk += [a + 1, n + a + 1]
    return go.Mesh3d(x=x, y=y, z=z, i=i, j=j, k=kk, flatshading=True, **kw)


def _outline(go, poly: np.ndarray, z: float, f: float, **kw):
    p = np.vstack([poly, poly[:1]])
    return go.Scatter3d(x=p[:, 0] * f, y=p[:, 1] * f, z=np.full(len(p), z * f), mode="lines", **kw)


def view_figure(
    contacts,
    *,
    region=None,
    com=None,
    show_region: bool = True,
    cone_height: float | None = None,
    unit: str = "auto",
    tol: float = 1e-5,
):
    """The 3D view as a plotly figure (see :func:`view_html` for what it shows and the parameters).

    Returns
    -------
    plotly.graph_objects.Figure
    """
    go = _require_plotly()
    from .contacts import Contacts

    if not isinstance(contacts, Contacts):
        raise InputError(f"contacts must be a poise.Contacts, got {type(contacts).__name__}")
    if unit == "auto":
        unit = "mm" if contacts.scale <= 2.0 else "m"
    factors = {"m": 1.0, "cm": 100.0, "mm": 1000.0}
    if unit not in factors:
        raise InputError(f"unit must be 'auto', 'm', 'cm' or 'mm', got {unit!r}")
    f = factors[unit]
    scale = contacts.scale
    h = 0.3 * scale if cone_height is None else float(cone_height)
    if not (np.isfinite(h) and h > 0):
        raise InputError(f"cone_height must be a positive number of metres, got {cone_height!r}")
    if region is None and show_region:
        from .api import region as compute_region

        region = compute_region(contacts, tol=tol)
    if not show_region:
        region = None
    pts, nrm, mu, k = contacts.points, contacts.normals, contacts.mu, contacts.k
    qf = contacts.quasi_flat
    margins = contacts.tame_margins
    motion = _contact_labels(region, k)
    z_lo = float(pts[:, 2].min()) - 0.08 * scale
    z_hi = float(pts[:, 2].max()) + 0.45 * scale

    def hover(i: int) -> str:
        lines = [
            f"<b>x{i + 1}</b>",
            f"position [{unit}]: {_fmt(pts[i], f)}",
            f"normal: {_fmt(nrm[i], 1.0, 3)} ({np.degrees(np.arccos(np.clip(nrm[i, 2], -1, 1))):.1f} deg from vertical)",
            f"mu = {mu[i]:.4g} (cone half-angle {np.degrees(np.arctan(mu[i])):.1f} deg)",
            f"quasi-flat: {'yes' if qf[i] else 'no'}",
        ]
        if margins is not None:
            lines.append(f"tame margin: {np.degrees(margins[i]):.1f} deg")
        if motion[i]:
            lines.append(motion[i])
        return "<br>".join(lines)

    traces = []
    # terrain patches: discs orthogonal to each normal
    ang = np.linspace(0, 2 * np.pi, 33)[:-1]
    for i in range(k):
        s, t = contacts.tangent_s[i], contacts.tangent_t[i]
        rad = 0.1 * scale
        ring = pts[i] + rad * (np.cos(ang)[:, None] * s + np.sin(ang)[:, None] * t) - 0.002 * scale * nrm[i]
        verts = np.vstack([pts[i] - 0.002 * scale * nrm[i], ring]) * f
        m = len(ring)
        traces.append(
            go.Mesh3d(
                x=verts[:, 0],
                y=verts[:, 1],
                z=verts[:, 2],
                i=[0] * m,
                j=list(range(1, m + 1)),
                k=[(a % m) + 1 for a in range(1, m + 1)],
                color="#C8B99A",
                opacity=0.8,
                flatshading=True,
                name="terrain patches",
                legendgroup="terrain",
                showlegend=i == 0,
                hovertext=f"terrain under x{i + 1}, normal {_fmt(nrm[i], 1.0, 3)}",
                hoverinfo="text",
            )
        )
    # friction cones as surfaces: x_i + r u_i(phi), r in [0, h] (u . n = 1, so cut h along the normal)
    phi = np.linspace(0, 2 * np.pi, 49)
    r = np.linspace(0, h, 8)
    for i in range(k):
        u = nrm[i][None, :] + mu[i] * (
            np.cos(phi)[:, None] * contacts.tangent_s[i] + np.sin(phi)[:, None] * contacts.tangent_t[i]
        )
        surf = (pts[i][None, None, :] + r[:, None, None] * u[None, :, :]) * f
        color = _CONE_COLORS[i % len(_CONE_COLORS)]
        text = np.full(surf.shape[:2], hover(i), dtype=object)
        traces.append(
            go.Surface(
                x=surf[..., 0],
                y=surf[..., 1],
                z=surf[..., 2],
                colorscale=[[0, color], [1, color]],
                showscale=False,
                opacity=0.5,
                name=f"friction cone C{i + 1}",
                legendgroup="cones",
                showlegend=True,
                text=text,
                hoverinfo="text",
                hidesurface=False,
            )
        )
    # contacts, and their names just above the drawn cones (where no surface hides them)
    traces.append(
        go.Scatter3d(
            x=pts[:, 0] * f,
            y=pts[:, 1] * f,
            z=pts[:, 2] * f,
            mode="markers",
            marker={
                "size": 6,
                "color": ["black" if q else "white" for q in qf],
                "line": {"color": "black", "width": 2},
            },
            hovertext=[hover(i) for i in range(k)],
            hoverinfo="text",
            name="contacts (filled: quasi-flat)",
        )
    )
    tags = (pts + 1.25 * h * nrm) * f
    traces.append(
        go.Scatter3d(
            x=tags[:, 0],
            y=tags[:, 1],
            z=tags[:, 2],
            mode="text",
            text=[f"<b>x{i + 1}</b>" for i in range(k)],
            textfont={"size": 16, "color": "black"},
            hovertext=[hover(i) for i in range(k)],
            hoverinfo="text",
            name="contact names",
            showlegend=False,
        )
    )
    # base plane (k = 3): the triangle of the contacts, enlarged about its centroid
    bp = contacts.base_plane
    if bp is not None:
        nu = bp[0]
        centre = pts.mean(axis=0)
        tri = (centre + 1.25 * (pts - centre)) * f
        traces.append(
            go.Mesh3d(
                x=tri[:, 0],
                y=tri[:, 1],
                z=tri[:, 2],
                i=[0],
                j=[1],
                k=[2],
                color="#6BAED6",
                opacity=0.22,
                name="base plane Δ",
                showlegend=True,
                hovertext=f"base plane Δ through x1, x2, x3<br>normal ν = {_fmt(nu, 1.0, 3)}<br>"
                f"tame: {'yes' if contacts.is_tame else 'no'}",
                hoverinfo="text",
            )
        )
    # support prism
    sp = contacts.support_polygon
    if len(sp) >= 3:
        traces.append(
            _prism_mesh(
                go,
                sp,
                z_lo,
                z_hi,
                f,
                color="#888888",
                opacity=0.06,
                name="support prism",
                legendgroup="support",
                showlegend=True,
                hoverinfo="name",
            )
        )
        for z, show in ((z_lo, False), (z_hi, False)):
            traces.append(
                _outline(
                    go,
                    sp,
                    z,
                    f,
                    line={"color": "#555555", "width": 3},
                    legendgroup="support",
                    showlegend=show,
                    name="support prism",
                    hoverinfo="skip",
                )
            )
        for v in sp:
            traces.append(
                go.Scatter3d(
                    x=[v[0] * f] * 2,
                    y=[v[1] * f] * 2,
                    z=[z_lo * f, z_hi * f],
                    mode="lines",
                    line={"color": "#555555", "width": 2},
                    legendgroup="support",
                    showlegend=False,
                    hoverinfo="skip",
                )
            )
    # the feasible region's prism (an unbounded one in a window around the stance)
    if region is not None and region.status == "unbounded":
        from .plot import clip_to_box

        lo, hi = pts[:, :2].min(axis=0), pts[:, :2].max(axis=0)
        pad = float((hi - lo).max())
        inner = clip_to_box(region.inner, lo - pad, hi + pad)
    elif region is not None:
        inner = region.inner
    if region is not None and len(inner) >= 3:
        info = (
            f"feasible CoM region R (a vertical prism)<br>area of R~: {region.area * f * f:.4g} {unit}²"
            f"<br>status: {region.status}, method: {region.method}"
        )
        traces.append(
            _prism_mesh(
                go,
                inner,
                z_lo,
                z_hi,
                f,
                caps=False,
                color="#3A8FD0",
                opacity=0.12,
                name="feasible region's prism R",
                legendgroup="region",
                showlegend=True,
                hovertext=info,
                hoverinfo="text",
            )
        )
        # its cross-section R~, solid on top, where the boundary is drawn by type
        m = len(inner)
        traces.append(
            go.Mesh3d(
                x=inner[:, 0] * f,
                y=inner[:, 1] * f,
                z=np.full(m, z_hi * f),
                i=[0] * (m - 2),
                j=list(range(1, m - 1)),
                k=list(range(2, m)),
                color="#3A8FD0",
                opacity=0.45,
                flatshading=True,
                name="R~ (top of the prism)",
                legendgroup="region",
                showlegend=False,
                hovertext=info,
                hoverinfo="text",
            )
        )
        if region.pieces:
            shown = set()
            for piece in region.pieces:
                style = _PIECE_LINES.get(
                    piece.type, {"color": "black", "width": 4, "dash": "solid", "name": piece.type}
                )
                p = np.asarray(piece.points, dtype=float)
                if len(p) == 0:
                    continue
                traces.append(
                    go.Scatter3d(
                        x=p[:, 0] * f,
                        y=p[:, 1] * f,
                        z=np.full(len(p), z_hi * f),
                        mode="lines",
                        line={"color": style["color"], "width": style["width"], "dash": style["dash"]},
                        name=style["name"],
                        legendgroup=piece.type,
                        showlegend=piece.type not in shown,
                        hovertext=f"{piece.type} piece, contacts {', '.join(f'x{j + 1}' for j in piece.contacts)}",
                        hoverinfo="text",
                    )
                )
                shown.add(piece.type)
        else:
            traces.append(
                _outline(
                    go, inner, z_hi, f, line={"color": "#1F5F99", "width": 5}, name="boundary of R~", hoverinfo="skip"
                )
            )
        traces.append(
            _outline(
                go,
                inner,
                z_lo,
                f,
                line={"color": "#1F5F99", "width": 3},
                showlegend=False,
                hoverinfo="skip",
                legendgroup="region",
            )
        )
    # centre of mass
    if com is not None:
        c = np.asarray(com, dtype=float).reshape(-1)
        if c.shape == (2,):
            c = np.array([c[0], c[1], float(pts[:, 2].max()) + 0.5 * scale])
        if c.shape != (3,) or not np.isfinite(c).all():
            raise InputError(f"com must be finite with shape (2,) or (3,) [m], got shape {np.shape(com)}")
        from .equilibrium import equilibrium

        ok = bool(equilibrium(contacts, c[:2]).feasible)
        traces.append(
            go.Scatter3d(
                x=[c[0] * f, c[0] * f],
                y=[c[1] * f, c[1] * f],
                z=[c[2] * f, z_lo * f],
                mode="lines+markers",
                marker={
                    "size": [10, 3],
                    "color": "#2CA02C" if ok else "#D62728",
                    "line": {"color": "black", "width": 1},
                },
                line={"color": "#2CA02C" if ok else "#D62728", "width": 3, "dash": "dot"},
                name="CoM " + ("in equilibrium" if ok else "not in equilibrium"),
                hovertext=f"CoM {_fmt(c, f)} {unit}: {'in' if ok else 'not in'} equilibrium",
                hoverinfo="text",
            )
        )

    title = contacts.name or "stance"
    mu_txt = f"μ = {mu[0]:.3g}" if np.allclose(mu, mu[0]) else "μ = " + ", ".join(f"{m:.3g}" for m in mu)
    tame = contacts.is_tame
    subtitle = f"{k} contacts, {mu_txt}, tame: {'-' if tame is None else ('yes' if tame else 'no')}"
    if region is not None:
        if region.status == "unbounded":
            subtitle += "; R~ unbounded (drawn clipped near the stance)"
        else:
            subtitle += f"; R~ {region.status}, area {region.area * f * f:.4g} {unit}²"
    fig = go.Figure(data=traces)
    fig.update_layout(
        title={"text": f"{title}<br><sup>{subtitle}</sup>", "x": 0.02},
        scene={
            "aspectmode": "data",
            "xaxis": {"title": {"text": f"x [{unit}]"}},
            "yaxis": {"title": {"text": f"y [{unit}]"}},
            "zaxis": {"title": {"text": f"z [{unit}]"}},
            "camera": {"eye": {"x": 0.62, "y": -1.55, "z": 1.5}, "center": {"x": 0.05, "y": 0.0, "z": -0.1}},
        },
        legend={"x": 0.01, "y": 0.9, "yanchor": "top", "bgcolor": "rgba(255,255,255,0.75)"},
        margin={"l": 0, "r": 0, "t": 60, "b": 0},
        hoverlabel={"align": "left"},
        template="plotly_white",
    )
    return fig


def view_html(
    contacts,
    path,
    *,
    region=None,
    com=None,
    show_region: bool = True,
    cone_height: float | None = None,
    unit: str = "auto",
    tol: float = 1e-5,
) -> Path:
    """Write an interactive 3D view of a stance and its region to one self-contained HTML file.

    plotly.js is embedded in the file (about 4.5 MB), so it opens offline, with no network and no
    server. Drag to turn, scroll to zoom, hover for each contact's data, click legend entries to
    hide parts.

    Parameters
    ----------
    contacts : Contacts
    path : str or os.PathLike
        The ``.html`` file to write (replaced if it exists).
    region : Region, optional
        The region to show; computed with :func:`poise.region` (``tol``) when omitted.
    com : array_like, shape (2,) or (3,), optional
        A CoM to mark [m], green when in equilibrium (:func:`poise.equilibrium`), red when not;
        a horizontal position is drawn at half the stance's size above the highest contact.
    show_region : bool
        ``False`` draws the stance only (no region computed).
    cone_height : float, optional
        How far along its normal each drawn cone reaches [m]; default 0.3 of the stance's size.
    unit : {"auto", "m", "cm", "mm"}
        Axis unit; ``"auto"`` is millimetres for stances up to 2 m across.
    tol : float
        Tolerance for computing the region when ``region`` is omitted.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    InputError
        A path not ending in ``.html``/``.htm``, a missing directory, or bad options.
    MissingExtraError
        plotly is not installed (``pip install poise[plot]``).
    """
    go = _require_plotly()
    del go
    path = Path(os.fspath(path))
    if path.suffix.lower() not in (".html", ".htm"):
        raise InputError(f"the 3D view is an HTML file: give a path ending in .html, got {str(path)!r}")
    if path.is_dir():
        raise InputError(f"{str(path)!r} is a directory: give a file name ending in .html")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"directory {str(parent)!r} does not exist: create it first, or write elsewhere")
    fig = view_figure(
        contacts, region=region, com=com, show_region=show_region, cone_height=cone_height, unit=unit, tol=tol
    )
    html = fig.to_html(
        include_plotlyjs=True,
        include_mathjax=False,
        full_html=True,
        div_id=DIV_ID,
        config={"displaylogo": False, "responsive": True},
        default_height="100vh",
    )
    # The page holds only the plot: no body margin, so no scroll bars around it.
    html = html.replace(
        "<head>",
        "<head><title>"
        + _html_escape(contacts.name or "poise view")
        + "</title><style>html, body {margin: 0; padding: 0;}</style>",
        1,
    )
    path.write_text(html, encoding="utf-8")
    return path
