"""Tests of poise.view (issue 4): the self-contained 3D HTML view, and that it renders in a browser.

The browser test opens the file in headless Chromium (Debian package ``chromium``) with every
host name unresolvable, so it also proves that the page needs no network.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import tempfile

import numpy as np
import pytest

go = pytest.importorskip("plotly.graph_objects")

import poise  # noqa: E402
from poise.errors import InputError  # noqa: E402
from poise.region import BoundaryPiece, Region  # noqa: E402
from poise.view import DIV_ID, view_figure, view_html  # noqa: E402

CHROMIUM = "/usr/bin/chromium"
#: Chromium's own time budget for loading and drawing the page (virtual time) [ms].
VIRTUAL_TIME_MS = 8000
#: A picture counts as drawn when at least this fraction of its pixels is not background.
MIN_INK = 0.05


def _experiment():
    return poise.scene("paper-experiment")


def _region_with_pieces(c):
    """The numeric region of ``c`` with made-up typed pieces (to test the labels, not the maths)."""
    r = poise.region(c, tol=1e-3)
    n = len(r.inner)
    pieces = (
        BoundaryPiece(
            "two-contact",
            (0, 1),
            {"lift": [2], "roll": [0, 1], "slide": []},
            {},
            r.inner[: n // 3 + 1],
            np.zeros((n // 3 + 1, 3, 3)),
        ),
        BoundaryPiece(
            "SSI",
            (0, 1, 2),
            {"lift": [], "roll": [0], "slide": [1, 2]},
            {},
            r.inner[n // 3 : n // 2 + 1],
            np.zeros((n // 2 + 1 - n // 3, 3, 3)),
        ),
        BoundaryPiece(
            "SSS",
            (0, 1, 2),
            {"lift": [], "roll": [], "slide": [0, 1, 2]},
            {},
            r.inner[n // 2 :],
            np.zeros((n - n // 2, 3, 3)),
        ),
    )
    return Region(status=r.status, inner=r.inner, outer=r.outer, contacts=c, pieces=pieces, method="analytic")


def _external_refs(html: str) -> list[str]:
    """URLs and external loads in the page outside the embedded plotly.js bundle."""
    import plotly.offline

    bundle = plotly.offline.get_plotlyjs()
    assert bundle in html, "plotly.js is not embedded"
    rest = html.replace(bundle, "")
    refs = re.findall(r"https?://[^\s\"'<>)]+", rest)
    refs += re.findall(r"<script[^>]*\bsrc\s*=", rest, flags=re.I)
    refs += re.findall(r"<link[^>]*\bhref\s*=", rest, flags=re.I)
    refs += re.findall(r"@import", rest)
    return refs


def test_view_html_is_one_self_contained_file(tmp_path):
    c = _experiment()
    r = _region_with_pieces(c)
    out = view_html(c, tmp_path / "view.html", region=r, com=[0.0, 0.0])
    assert [p.name for p in tmp_path.iterdir()] == ["view.html"]
    html = out.read_text(encoding="utf-8")
    assert f'id="{DIV_ID}"' in html
    assert _external_refs(html) == []
    assert "<title>" in html


def test_view_figure_content_matches_the_stance_and_region():
    c = _experiment()
    r = _region_with_pieces(c)
    fig = view_figure(c, region=r, com=[0.0, 0.0])
    f = 1000.0  # millimetres
    surfaces = [t for t in fig.data if t.type == "surface"]
    assert len(surfaces) == c.k
    for i, s in enumerate(surfaces):
        # the apex of each cone is its contact, and every surface point lies on the cone's boundary
        xyz = np.stack([np.asarray(s.x), np.asarray(s.y), np.asarray(s.z)], axis=-1) / f
        np.testing.assert_allclose(xyz[0], np.broadcast_to(c.points[i], xyz[0].shape), atol=1e-12)
        d = xyz[1:].reshape(-1, 3) - c.points[i]
        along = d @ c.normals[i]
        across = np.linalg.norm(d - along[:, None] * c.normals[i], axis=1)
        np.testing.assert_allclose(across, c.mu[i] * along, rtol=1e-9)
    contacts = [t for t in fig.data if t.type == "scatter3d" and t.name and t.name.startswith("contacts")][0]
    np.testing.assert_allclose(np.column_stack([contacts.x, contacts.y, contacts.z]) / f, c.points)
    for i, text in enumerate(contacts.hovertext):
        assert f"<b>x{i + 1}</b>" in text
        assert f"mu = {c.mu[i]:.4g}" in text
        assert ("quasi-flat: yes" in text) == bool(c.quasi_flat[i])
    assert "lifts at two-contact (x1x2)" in contacts.hovertext[2]
    assert "slides at SSI" in contacts.hovertext[1] and "rolls at SSI" in contacts.hovertext[0]
    meshes = {t.name: t for t in fig.data if t.type == "mesh3d"}
    prism = meshes["feasible region's prism R"]
    xy = np.unique(np.round(np.column_stack([prism.x, prism.y]) / f, 12), axis=0)
    np.testing.assert_allclose(xy, np.unique(np.round(r.inner, 12), axis=0))
    support = meshes["support prism"]
    xy = np.unique(np.round(np.column_stack([support.x, support.y]) / f, 12), axis=0)
    np.testing.assert_allclose(xy, np.unique(np.round(c.support_polygon, 12), axis=0))
    assert "base plane Δ" in meshes
    names = {t.name for t in fig.data}
    assert {"CoM in equilibrium", "terrain patches"} <= names
    assert any(n and n.startswith("SSI") for n in names) and any(n and n.startswith("SSS") for n in names)


def test_view_every_builtin_scene_and_no_base_plane_for_four_contacts():
    for name in poise.list_scenes():
        c = poise.scene(name)
        fig = view_figure(c, tol=1e-3)
        names = [t.name for t in fig.data]
        assert ("base plane Δ" in names) == (c.base_plane is not None), name
        assert sum(t.type == "surface" for t in fig.data) == c.k, name
    four = poise.Contacts([[0, 0, 0], [1, 0, 0], [1, 1, 0.2], [0, 1, 0.1]], [[0, 0, 1]] * 4, mu=0.5)
    fig = view_figure(four, show_region=False)
    assert "base plane Δ" not in [t.name for t in fig.data]
    assert "feasible region's prism R" not in [t.name for t in fig.data]


def test_view_html_errors(tmp_path):
    c = _experiment()
    with pytest.raises(InputError, match=r"\.html"):
        view_html(c, tmp_path / "view.png", show_region=False)
    with pytest.raises(InputError, match="does not exist"):
        view_html(c, tmp_path / "no" / "view.html", show_region=False)
    with pytest.raises(InputError, match="Contacts"):
        view_figure("not contacts")
    assert list(tmp_path.iterdir()) == []


def test_view_command(tmp_path, capsys):
    from poise.commands import view as cmd

    assert cmd.NAME == "view" and cmd.HELP
    scene = tmp_path / "s.json"
    c = _experiment()
    scene.write_text(
        json.dumps(
            {
                "name": "s",
                "mu": 0.3,
                "contacts": [{"position": p.tolist(), "normal": n.tolist()} for p, n in zip(c.points, c.normals)],
            }
        )
    )
    parser = argparse.ArgumentParser()
    cmd.add_arguments(parser)
    out = tmp_path / "v.html"
    assert cmd.run(parser.parse_args([str(scene), "--html", str(out), "--tol", "1e-3"])) == 0
    assert out.is_file() and str(out) in capsys.readouterr().out
    with pytest.raises(InputError, match="mu"):
        cmd.run(parser.parse_args([str(scene), "--html", str(out), "--mu", "-1"]))
    with pytest.raises(InputError, match="already exists"):
        cmd.run(parser.parse_args([str(scene), "--html", str(out), "--tol", "1e-3"]))
    assert cmd.run(parser.parse_args([str(scene), "--html", str(out), "--tol", "1e-3", "--force"])) == 0
    with pytest.raises(InputError, match=r"\.html"):
        cmd.run(parser.parse_args([str(scene), "--html", str(scene), "--force"]))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.json", "v.html"]


# -- the browser test ----------------------------------------------------------------------------

# Collects uncaught errors and console.error calls from the moment the page starts, and writes
# them into the DOM after the plot has had time to draw, where --dump-dom shows them.
_COLLECTOR = """<script>
window.__poiseErrors = [];
window.addEventListener('error', function (e) { window.__poiseErrors.push('error: ' + e.message); });
window.addEventListener('unhandledrejection', function (e) { window.__poiseErrors.push('rejection: ' + e.reason); });
(function () { var orig = console.error; console.error = function () {
  window.__poiseErrors.push('console.error: ' + Array.prototype.join.call(arguments, ' '));
  return orig.apply(console, arguments); }; })();
window.addEventListener('load', function () { setTimeout(function () {
  var d = document.getElementById('DIV_ID');
  var pre = document.createElement('pre'); pre.id = 'poise-js-errors';
  pre.textContent = JSON.stringify(window.__poiseErrors);
  var info = document.createElement('pre'); info.id = 'poise-plot-info';
  info.textContent = JSON.stringify({
    plotly: !!(d && d.classList.contains('js-plotly-plot')),
    traces: d && d.data ? d.data.length : 0,
    canvases: d ? d.querySelectorAll('canvas').length : 0,
    webgl_message: document.body.innerText.indexOf('WebGL is not supported') >= 0});
  document.body.appendChild(pre); document.body.appendChild(info); }, 2000); });
</script>""".replace("DIV_ID", DIV_ID)


def _chromium(html_path, png_path):
    """Load a page in headless Chromium with no network; return the DOM after scripts ran."""
    user_dir = tempfile.mkdtemp(prefix="poise-chromium-")
    try:
        cmd = [
            CHROMIUM,
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            f"--user-data-dir={user_dir}",
            # software WebGL for plotly's 3D scene, without a GPU
            "--enable-unsafe-swiftshader",
            "--use-angle=swiftshader",
            # every host name fails to resolve: the page must not need the network
            "--host-resolver-rules=MAP * ~NOTFOUND",
            "--window-size=1200,900",
            "--hide-scrollbars",
            f"--virtual-time-budget={VIRTUAL_TIME_MS}",
            f"--screenshot={png_path}",
            "--dump-dom",
            html_path.as_uri(),
        ]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    finally:
        shutil.rmtree(user_dir, ignore_errors=True)
    return proc


def _dumped(dom: str, element_id: str):
    m = re.search(rf'<pre id="{element_id}">(.*?)</pre>', dom, flags=re.S)
    assert m, f"{element_id} missing from the DOM: the page's scripts did not run"
    import html as _html

    return json.loads(_html.unescape(m.group(1)))


def _ink(png_path) -> float:
    import matplotlib.image

    img = matplotlib.image.imread(png_path)[..., :3]
    background = img[0, 0]
    return float((np.abs(img - background).max(axis=-1) > 0.02).mean())


@pytest.mark.browser
def test_html_renders_offline_in_headless_chromium(tmp_path):
    if not os.path.exists(CHROMIUM):
        pytest.skip(f"{CHROMIUM} is missing: install Debian's chromium (apt-get install -y chromium) to run this test")
    pytest.importorskip("matplotlib")
    c = _experiment()
    page = view_html(c, tmp_path / "view.html", region=_region_with_pieces(c))
    html = page.read_text(encoding="utf-8")
    probe = tmp_path / "probe.html"
    probe.write_text(html.replace("<head>", "<head>" + _COLLECTOR, 1), encoding="utf-8")
    png = tmp_path / "shot.png"
    proc = _chromium(probe, png)
    assert proc.returncode == 0, proc.stderr[-2000:]
    errors = _dumped(proc.stdout, "poise-js-errors")
    info = _dumped(proc.stdout, "poise-plot-info")
    assert errors == []
    assert info["plotly"] and not info["webgl_message"]
    assert info["traces"] == len(view_figure(c, region=_region_with_pieces(c)).data)
    assert info["canvases"] >= 1  # the WebGL scene
    assert png.read_bytes().startswith(b"\x89PNG")
    assert _ink(png) > MIN_INK

    # The probe can fail: the same page with plotly's entry point broken reports the error and
    # draws nothing.
    broken = tmp_path / "broken.html"
    # (the page's own call is the last "Plotly.newPlot(": older plotly.js bundles contain the text too)
    head, sep, tail = probe.read_text(encoding="utf-8").rpartition("Plotly.newPlot(")
    assert sep
    broken.write_text(head + "Plotly.noSuchFunction(" + tail, encoding="utf-8")
    png2 = tmp_path / "broken.png"
    proc = _chromium(broken, png2)
    errors = _dumped(proc.stdout, "poise-js-errors")
    assert errors and any("noSuchFunction" in e for e in errors)
    assert not _dumped(proc.stdout, "poise-plot-info")["plotly"]
    assert _ink(png2) < MIN_INK
