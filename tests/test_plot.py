"""Tests of poise.plot (issue 4): the top view, the paper's figures, saving, the measurement CSV.

Everything renders headless with Agg. Regions are computed with a coarse ``tol`` (1e-3): the
pictures, not the numbers, are under test here.
"""

from __future__ import annotations

import argparse

import numpy as np
import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402

import poise  # noqa: E402
from poise import plot  # noqa: E402
from poise.errors import InputError  # noqa: E402
from poise.region import BoundaryPiece, Region  # noqa: E402

#: Coarse region tolerance for pictures (relative area gap).
TOL = 1e-3
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
PDF_MAGIC = b"%PDF-"


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def motivational():
    """The paper's motivational example (Figs. 2, 3)."""
    assert "motivational" in poise.list_scenes()
    return "motivational"


@pytest.fixture(scope="module")
def experiment():
    """The paper's experiment (Sec. 5, Fig. 5)."""
    assert "paper-experiment" in poise.list_scenes()
    return "paper-experiment"


@pytest.fixture(scope="module")
def all_scenes():
    return list(poise.list_scenes())


def _labels(ax_or_fig):
    legends = ax_or_fig.legends if hasattr(ax_or_fig, "legends") and ax_or_fig.legends else []
    if not legends and hasattr(ax_or_fig, "get_legend") and ax_or_fig.get_legend() is not None:
        legends = [ax_or_fig.get_legend()]
    return [t.get_text() for lg in legends for t in lg.get_texts()]


def _gids(ax):
    return [a.get_gid() for a in ax.get_children() if a.get_gid()]


def _handmade_region():
    """A flat tripod region with one boundary piece of each type (shapes made up, not computed)."""
    c = poise.Contacts([[0, 0, 0], [0.3, 0, 0], [0.15, 0.26, 0]], [[0, 0, 1]] * 3, mu=0.5)
    inner = np.array([[0.0, 0.0], [0.3, 0.0], [0.2, 0.12], [0.1, 0.12]])
    arc = np.column_stack([np.linspace(0.2, 0.1, 9), 0.12 + 0.01 * np.sin(np.linspace(0, np.pi, 9))])
    pieces = (
        BoundaryPiece(
            "two-contact", (0, 1), {"lift": [2], "roll": [0, 1], "slide": []}, {}, inner[[0, 1]], np.zeros((2, 3, 3))
        ),
        BoundaryPiece(
            "SSI", (0, 1, 2), {"lift": [], "roll": [0], "slide": [1, 2]}, {}, inner[[1, 2]], np.zeros((2, 3, 3))
        ),
        BoundaryPiece("SSS", (0, 1, 2), {"lift": [], "roll": [], "slide": [0, 1, 2]}, {}, arc, np.zeros((9, 3, 3))),
        BoundaryPiece(
            "two-contact", (0, 2), {"lift": [1], "roll": [0, 2], "slide": []}, {}, inner[[3, 0]], np.zeros((2, 3, 3))
        ),
    )
    outer = inner * 1.0
    return Region(status="bounded", inner=inner, outer=outer, contacts=c, pieces=pieces, method="analytic")


# -- cone projections: checked against the closed form and against random cone members -----------


def test_flat_cone_projects_onto_whole_plane_and_cap_is_circle():
    c = poise.Contacts([[0.1, 0.2, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.4)
    cv = plot.cone_top_view(c, 0, 0.5)
    assert cv["whole_plane"] and cv["quasi_flat"]
    assert cv["rays"].shape == (0, 2)
    r = np.linalg.norm(cv["cap"] - [0.1, 0.2], axis=1)
    np.testing.assert_allclose(r, 0.4 * 0.5, rtol=1e-12)


@pytest.mark.parametrize("tilt_deg, mu", [(30.0, 0.26), (50.0, 0.5), (25.0, 0.2)])
def test_tilted_cone_projects_onto_wedge_of_closed_form_width(tilt_deg, mu):
    rng = np.random.default_rng(4)
    az = rng.uniform(0, 2 * np.pi)
    th = np.deg2rad(tilt_deg)
    n = [np.sin(th) * np.cos(az), np.sin(th) * np.sin(az), np.cos(th)]
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0.1]], [n, [0, 0, 1], [0, 0, 1]], mu=mu)
    assert not c.quasi_flat[0]
    cv = plot.cone_top_view(c, 0, 0.3, n=2001)
    assert not cv["whole_plane"] and cv["rays"].shape == (2, 2)
    # A cone of half-angle a whose axis is th from vertical projects onto a wedge of half-angle b,
    # sin(b) = sin(a) / sin(th), centred on the axis' azimuth.
    half = np.arcsin(np.sin(np.arctan(mu)) / np.sin(th))
    width = np.arccos(np.clip(cv["rays"][0] @ cv["rays"][1], -1, 1))
    assert width == pytest.approx(2 * half, abs=1e-4)
    mid = cv["rays"].sum(axis=0)
    assert np.arctan2(mid[1], mid[0]) == pytest.approx(np.angle(np.exp(1j * az)), abs=1e-4)
    # Random members of the cone project into the wedge (both cross products have the right sign).
    s, t = c.tangent_s[0], c.tangent_t[0]
    rad = mu * np.sqrt(rng.uniform(0, 1, 500))
    ang = rng.uniform(0, 2 * np.pi, 500)
    forces = np.asarray(n)[None, :] + rad[:, None] * (np.cos(ang)[:, None] * s + np.sin(ang)[:, None] * t)
    p = forces[:, :2]
    r0, r1 = cv["rays"]
    if r0[0] * r1[1] - r0[1] * r1[0] < 0:
        r0, r1 = r1, r0
    assert (r0[0] * p[:, 1] - r0[1] * p[:, 0] >= -1e-9).all()
    assert (p[:, 0] * r1[1] - p[:, 1] * r1[0] >= -1e-9).all()


# -- the top view ---------------------------------------------------------------------------------


def test_plot_region_draws_pieces_by_type_with_motion_in_legend():
    r = _handmade_region()
    ax = plot.plot_region(r)
    gids = _gids(ax)
    for gid in (
        "region",
        "support-polygon",
        "piece-two-contact",
        "piece-SSI",
        "piece-SSS",
        "contact-0",
        "contact-label-2",
        "cone-0",
    ):
        assert gid in gids, gid
    lines = {
        g: [a for a in ax.get_lines() if a.get_gid() == g] for g in ("piece-two-contact", "piece-SSI", "piece-SSS")
    }
    assert len(lines["piece-two-contact"]) == 2
    thick = lines["piece-two-contact"][0].get_linewidth()
    assert thick > lines["piece-SSI"][0].get_linewidth() and thick > lines["piece-SSS"][0].get_linewidth()
    assert lines["piece-SSI"][0].get_linestyle() == "--"
    assert lines["piece-SSS"][0].get_linestyle() == "-"
    np.testing.assert_allclose(lines["piece-SSS"][0].get_xydata(), r.pieces[2].points * 1000)
    text = " ".join(_labels(ax))
    for words in ("thick", "tip-over", "dashed", "one contact rolls, two slide", "solid", "all three contacts slide"):
        assert words in text, words
    assert ax.get_aspect() == 1.0
    assert ax.get_xlabel() == "x [mm]"
    # flat contacts with mu = 0.5: every cone covers the plane, so no wedge rays are drawn
    assert "cone-ray-0" not in gids


def test_plot_region_plain_boundary_and_outer_only_when_visible():
    r = _handmade_region()
    plain = Region(status="bounded", inner=r.inner, outer=r.outer, contacts=r.contacts)
    ax = plot.plot_region(plain, show_cones=False)
    gids = _gids(ax)
    assert "boundary" in gids and "outer" not in gids and not any(g.startswith("piece-") for g in gids)
    assert not any(g.startswith("cone-") for g in gids)
    wider = Region(
        status="bounded", inner=r.inner, outer=(r.inner - r.inner.mean(0)) * 1.2 + r.inner.mean(0), contacts=r.contacts
    )
    ax2 = plot.plot_region(wider, unit="m")
    assert "outer" in _gids(ax2) and ax2.get_xlabel() == "x [m]"


def test_plot_region_empty_and_errors():
    c = poise.Contacts([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 0, 1]] * 3, mu=0.5)
    empty = Region(status="empty", inner=np.zeros((0, 2)), outer=np.zeros((0, 2)), contacts=c)
    ax = plot.plot_region(empty)
    assert "region-empty" in _gids(ax)
    with pytest.raises(InputError, match="unit"):
        plot.plot_region(empty, unit="furlong")
    with pytest.raises(InputError, match="com"):
        plot.plot_region(empty, com=[1, 2, 3])
    with pytest.raises(InputError, match="contacts"):
        plot.plot_region(None)


def test_every_builtin_scene_top_view_with_com_status(all_scenes):
    for name in all_scenes:
        c = poise.scene(name)
        r = poise.region(c, tol=TOL)
        inside = r.inner.mean(axis=0) if len(r.inner) else c.points[:, :2].mean(axis=0)
        far = c.points[:, :2].mean(axis=0) + np.array([30.0, 20.0]) * c.scale
        fig, ax = plt.subplots()
        out = plot.plot_region(r, ax, com=[inside, far])
        assert out is ax
        coms = [a for a in ax.get_lines() if a.get_gid() == "com"]
        assert len(coms) == 2
        expected = poise.equilibrium(c, np.array([inside, far])).feasible
        assert [("not" not in a.get_label()) for a in coms] == [bool(v) for v in expected], name
        if len(r.inner) >= 3 and r.status == "bounded":
            assert not expected[1], name  # far outside a bounded region
        n_contacts = sum(1 for g in _gids(ax) if g.startswith("contact-label-"))
        assert n_contacts == c.k, name
        if r.pieces:
            assert any(g.startswith("piece-") for g in _gids(ax)), name


def test_clip_to_box_matches_point_membership():
    from poise import _polygon

    rng = np.random.default_rng(7)
    for _ in range(20):
        poly = _polygon.convex_hull(rng.normal(size=(12, 2)))
        lo = rng.uniform(-1.5, 0.0, 2)
        hi = lo + rng.uniform(0.2, 2.5, 2)
        clipped = plot.clip_to_box(poly, lo, hi)
        pts = rng.uniform(-3, 3, size=(2000, 2))
        want = _polygon.contains(poly, pts) & (pts >= lo).all(axis=1) & (pts <= hi).all(axis=1)
        got = _polygon.contains(clipped, pts) if len(clipped) >= 3 else np.zeros(len(pts), bool)
        assert (want == got).mean() > 0.998  # points on the boundary may go either way
    square = np.array([[-2.0, -2.0], [2.0, -2.0], [2.0, 2.0], [-2.0, 2.0]])
    assert _polygon.area(plot.clip_to_box(square, [-1, 0], [1, 3])) == pytest.approx(4.0)
    assert plot.clip_to_box(square, [3, 3], [4, 4]).shape == (0, 2)


def test_unbounded_region_is_drawn_in_a_window_around_the_stance():
    c = poise.Contacts([[0, 0, 0], [0.3, 0, 0], [0.15, 0.26, 0]], [[0, 0, 1]] * 3, mu=0.5)
    big = np.array([[-3.0, -3.0], [3.0, -3.0], [3.0, 3.0], [-3.0, 3.0]])
    r = Region(status="unbounded", inner=big, outer=big, contacts=c, box=np.array([[-3.0, -3.0], [3.0, 3.0]]))
    ax = plot.plot_region(r)
    assert "region-unbounded" in _gids(ax)
    x0, x1 = ax.get_xlim()
    assert (x1 - x0) / 1000 < 5 * 0.3  # a window of a few stance sizes, not the 6 m box
    patch = [p for p in ax.patches if p.get_gid() == "region"][0]
    xy = patch.get_xy() / 1000
    assert xy[:, 0].min() >= x0 / 1000 - 0.1 and xy[:, 0].max() <= x1 / 1000 + 0.1


# -- saving -----------------------------------------------------------------------------------------


def test_save_figure_formats_by_suffix_and_touches_nothing_else(tmp_path):
    ax = plot.plot_region(_handmade_region())
    (tmp_path / "keep.txt").write_text("untouched")
    for name, check in (
        ("a.png", lambda b: b.startswith(PNG_MAGIC)),
        ("b.PDF", lambda b: b.startswith(PDF_MAGIC)),
        ("c.svg", lambda b: b"<svg" in b[:2000]),
    ):
        path = plot.save_figure(ax, tmp_path / name)
        assert check(path.read_bytes()), name
    # overwriting the requested output is fine
    plot.save_figure(ax.figure, tmp_path / "a.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "b.PDF", "c.svg", "keep.txt"]
    assert (tmp_path / "keep.txt").read_text() == "untouched"
    for bad in ("d.jpg", "e", "f.png.txt"):
        with pytest.raises(InputError, match=r"\.png, \.svg or \.pdf"):
            plot.save_figure(ax, tmp_path / bad)
    with pytest.raises(InputError, match="does not exist"):
        plot.save_figure(ax, tmp_path / "missing" / "g.png")
    with pytest.raises(InputError, match="Figure or Axes"):
        plot.save_figure("not a figure", tmp_path / "h.png")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png", "b.PDF", "c.svg", "keep.txt"]


def test_svg_and_pdf_are_reproducible(tmp_path):
    ax = plot.plot_region(_handmade_region())
    for suffix in (".svg", ".pdf"):
        a = plot.save_figure(ax, tmp_path / f"one{suffix}").read_bytes()
        b = plot.save_figure(ax, tmp_path / f"two{suffix}").read_bytes()
        assert a == b, suffix


# -- the measurement CSV ----------------------------------------------------------------------------


def test_read_measurements(tmp_path):
    p = tmp_path / "m.csv"
    p.write_text("# critical CoMs\nray, x , y,mode,extra\n0,0.01,0.02,two-contact,7\n1,-0.03,0.04,,8\n")
    xy, mode = plot.read_measurements(p)
    np.testing.assert_allclose(xy, [[0.01, 0.02], [-0.03, 0.04]])
    assert mode == ["two-contact", ""]
    p.write_text("x,y\n1,2\n")
    xy, mode = plot.read_measurements(p)
    assert xy.shape == (1, 2) and mode == [""]
    p.write_text("a,b\n1,2\n")
    with pytest.raises(InputError, match="columns x, y"):
        plot.read_measurements(p)
    p.write_text("x,y\n1,banana\n")
    with pytest.raises(InputError, match="numbers"):
        plot.read_measurements(p)
    with pytest.raises(InputError, match="does not exist"):
        plot.read_measurements(tmp_path / "nope.csv")


# -- the paper's figures ----------------------------------------------------------------------------


def _measured_csv(path, region, n=12, seed=5):
    """Points near the boundary of a region along rays from its centroid, with made-up modes."""
    rng = np.random.default_rng(seed)
    centre = region.inner.mean(axis=0)
    rows = ["x,y,mode"]
    modes = ("two-contact", "SSI", "SSS", "slide")
    for j, a in enumerate(np.linspace(0, 2 * np.pi, n, endpoint=False)):
        d = np.array([np.cos(a), np.sin(a)])
        t = np.linspace(0, 2 * region.contacts.scale, 4001)
        inside = region.contains(centre + t[:, None] * d)
        p = centre + t[inside].max() * d * (1 + 0.01 * rng.standard_normal())
        rows.append(f"{p[0]:.6f},{p[1]:.6f},{modes[j % len(modes)]}")
    path.write_text("\n".join(rows) + "\n")
    return n


def test_fig2_panels_every_scene(all_scenes, motivational, tmp_path):
    fig = plot.figure("fig2", scene=motivational, tol=TOL, out=tmp_path / "fig2.png")
    assert (tmp_path / "fig2.png").read_bytes().startswith(PNG_MAGIC)
    assert any("friction cone" in t for t in _labels(fig))
    for name in all_scenes:
        fig = plot.figure("fig2", scene=name, tol=TOL)
        axes = fig.axes
        assert len(axes) == 4 and axes[0].name == "3d"
        for ax, mu in zip(axes, (0.7, 0.5, 0.4, 0.2)):
            assert f"= {mu:g}" in ax.get_title()
        c = poise.scene(name)
        for ax, mu in zip(axes[1:], (0.5, 0.4, 0.2)):
            cm = c.with_mu(mu)
            gids = _gids(ax)
            assert sum(g.startswith("cone-") and g[5:].isdigit() for g in set(gids)) == c.k, name
            # wedge edges are drawn exactly for the contacts that are not quasi-flat
            rays = {int(g.split("-")[-1]) for g in gids if g.startswith("cone-ray-")}
            assert rays == set(np.flatnonzero(~cm.quasi_flat).tolist()), name


def test_fig3_panels_every_scene(all_scenes, motivational, tmp_path):
    for name in all_scenes:
        fig = plot.figure("fig3", scene=name, tol=TOL)
        assert len(fig.axes) == 4
        c = poise.scene(name)
        for ax, mu in zip(fig.axes, (0.5, 0.4, 0.2, 0.1)):
            assert f"= {mu:g}" in ax.get_title()
            r = poise.region(c.with_mu(mu), tol=TOL)
            gids = _gids(ax)
            if r.pieces:
                assert {f"piece-{p.type}" for p in r.pieces} <= set(gids), name
            elif len(r.inner) >= 3:
                assert "boundary" in gids, name
        labels = _labels(fig)
        assert any("support polygon" in t for t in labels), name
    plot.figure("fig3", scene=motivational, tol=TOL, out=tmp_path / "fig3.svg")
    assert b"<svg" in (tmp_path / "fig3.svg").read_bytes()[:2000]


def test_fig5_with_measurements_every_scene(tmp_path, all_scenes, experiment):
    for name in all_scenes:
        c = poise.scene(name)
        r = poise.region(c, tol=TOL)
        if len(r.inner) < 3:
            fig = plot.figure("fig5", scene=name, tol=TOL)
            assert len(fig.axes) == 2
            continue
        csv = tmp_path / f"{abs(hash(name))}.csv"
        n = _measured_csv(csv, r)
        fig = plot.figure("fig5", scene=name, csv=csv, tol=TOL)
        ax_a, ax_b = fig.axes
        measured = [a for a in ax_b.get_lines() if a.get_gid() == "measured"]
        assert sum(len(a.get_xdata()) for a in measured) == n, name
        assert len(measured) == 4  # one group per mode
        assert "band" in _gids(ax_b), name
        labels = " ".join(_labels(fig))
        assert "measured critical CoM" in labels and "13%" in labels, name
    fig = plot.figure("fig5", scene=experiment, tol=TOL, out=tmp_path / "fig5.pdf")
    assert (tmp_path / "fig5.pdf").read_bytes().startswith(PDF_MAGIC)
    assert fig.axes[0].get_xlabel() == "x [mm]"


def test_fig5_band_is_drawn_between_the_two_regions(experiment):
    """Render fig5 and read pixels: the band colour exactly where mu_lo's region ends and mu_hi's goes on."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import to_rgb

    from poise import _polygon

    c = poise.scene(experiment)
    fig = plot.figure("fig5", scene=experiment, tol=TOL)
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    buf = np.asarray(canvas.buffer_rgba())[..., :3].astype(float)
    ax = fig.axes[1]
    lo = poise.region(c.with_mu(0.26 * 0.87), tol=TOL)
    hi = poise.region(c.with_mu(0.26 * 1.13), tol=TOL)
    assert lo.area < hi.area

    def blend(color, alpha):
        return 255 * (alpha * np.array(to_rgb(color)) + (1 - alpha))

    band_rgb, region_rgb = blend(plot._BAND_FILL, 0.9), blend(plot._REGION_FILL, 0.75)
    rng = np.random.default_rng(1)
    pts = rng.uniform(hi.inner.min(0), hi.inner.max(0), size=(3000, 2))
    margin = 0.004 * c.scale  # keep clear of the boundary lines
    far = (_polygon.boundary_distance(hi.inner, pts) > margin) & (_polygon.boundary_distance(lo.inner, pts) > margin)
    in_band = far & hi.contains(pts) & ~lo.contains(pts, polygon="outer")
    in_lo = far & lo.contains(pts)
    assert in_band.sum() > 20 and in_lo.sum() > 20
    for sel, want, other in ((in_band, band_rgb, region_rgb), (in_lo, region_rgb, band_rgb)):
        xy = ax.transData.transform(pts[sel] * 1000)
        rgb = buf[(buf.shape[0] - xy[:, 1]).astype(int), xy[:, 0].astype(int)]
        near = np.linalg.norm(rgb - want, axis=1) < np.linalg.norm(rgb - other, axis=1)
        assert near.mean() > 0.95, near.mean()


def test_figure_errors(tmp_path):
    with pytest.raises(InputError, match="unknown figure"):
        plot.figure("fig4")
    with pytest.raises(InputError, match="fig5 only"):
        plot.figure("fig3", csv=tmp_path / "m.csv")
    with pytest.raises(InputError, match="4 positive numbers"):
        plot.figure("fig3", mu=[0.5, 0.1])


# -- the command line ---------------------------------------------------------------------------------


def _cli(module, argv):
    parser = argparse.ArgumentParser(prog=f"poise {module.NAME}")
    module.add_arguments(parser)
    return module.run(parser.parse_args(argv))


def test_figure_command(tmp_path, motivational, capsys):
    from poise.commands import figure as cmd

    assert cmd.NAME == "figure" and cmd.HELP
    out = tmp_path / "f.png"
    assert _cli(cmd, ["fig3", "--scene", motivational, "--out", str(out), "--tol", str(TOL)]) == 0
    assert out.read_bytes().startswith(PNG_MAGIC)
    assert str(out) in capsys.readouterr().out
    # an existing file is replaced only with --force
    with pytest.raises(InputError, match="already exists"):
        _cli(cmd, ["fig3", "--scene", motivational, "--out", str(out), "--tol", str(TOL)])
    before = out.stat().st_mtime_ns
    assert _cli(cmd, ["fig3", "--scene", motivational, "--out", str(out), "--tol", str(TOL), "--force"]) == 0
    assert out.stat().st_mtime_ns >= before and out.read_bytes().startswith(PNG_MAGIC)
    with pytest.raises(InputError, match=r"\.png, \.svg or \.pdf"):
        _cli(cmd, ["fig3", "--scene", motivational, "--out", str(tmp_path / "f.gif"), "--tol", str(TOL)])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png"]
    with pytest.raises(SystemExit):
        _cli(cmd, ["fig9"])


# -- the friction map (issue 12, item 3) ---------------------------------------------------------


def test_friction_map_grid_matches_point_tests():
    """The grid is required_friction on its points; s* <= 1 exactly where the point test holds."""
    from poise.plot.frictionmap import friction_grid

    c = poise.scene("paper-experiment")
    x, y, s = friction_grid(c, 9)
    pts = np.stack(np.meshgrid(x, y), axis=-1).reshape(-1, 2)
    feas = poise.equilibrium(c, pts).feasible.reshape(9, 9)
    clear = np.abs(s - 1) > 1e-3
    assert ((s <= 1) == feas)[clear].all()
    assert np.isinf(s).any() and (s[np.isfinite(s)] >= 0).all()


def test_friction_map_draws_the_iso_lines(tmp_path):
    from poise.plot.frictionmap import friction_map

    c = poise.scene("motivational")
    ax = friction_map(c, resolution=10)
    labels = [h.get_label() for h in ax.get_legend().legend_handles]
    assert any("= 1: boundary" in t for t in labels) and any("0.87, 1.13" in t for t in labels)
    assert any("Fig. 3" in t for t in labels)
    out = tmp_path / "fm.png"
    plot.save_figure(ax.figure, out)
    assert out.read_bytes()[:8] == PNG_MAGIC


def test_friction_map_from_the_cli(tmp_path, monkeypatch):
    import importlib

    fm = importlib.import_module("poise.plot.frictionmap")
    real = fm.friction_grid
    monkeypatch.setattr(fm, "friction_grid", lambda c, resolution=81, **kw: real(c, 8, rtol=1e-3))
    from poise import cli

    out = tmp_path / "f.png"
    assert cli.main(["figure", "friction-map", "--scene", "paper-experiment", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == PNG_MAGIC
    with pytest.raises(InputError):
        plot.figure("friction-map", mu=0.3)
