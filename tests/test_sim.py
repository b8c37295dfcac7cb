"""The virtual experiment (issue 5): MuJoCo trials judged against geometry and poise's region.

Small and quick: a handful of 1.25 s trials (about 0.15 s each) and an experiment with three
rays on a coarse grid.
"""

import io
import sys

import numpy as np
import pytest

import poise
from poise.errors import InputError, MissingExtraError

pytest.importorskip("mujoco")

from poise._polygon import centroid as _polygon_centroid  # noqa: E402
from poise.sim import experiment, simulate, write_csv  # noqa: E402
from poise.sim.experiment import (  # noqa: E402
    predict_along_ray,
    sliding_onset,
    sliding_onset_distance,
    sliding_onsets_all3,
)
from poise.sim.mujoco_model import body_inertia  # noqa: E402

#: Creep at rest must stay this far below the motion threshold: a slipping foot is then never
#: mistaken for creep (the measured creep is about 1 um in 1 s, 1e-3 of the 1 mm threshold).
CREEP_FRACTION = 0.01


def flat_triangle(mu=0.6, edge=0.165):
    """An equilateral tripod on horizontal ground (region = support polygon, Prop. 3.1)."""
    r = edge / np.sqrt(3)
    ang = np.deg2rad([210.0, 330.0, 90.0])
    pts = np.column_stack([r * np.cos(ang), r * np.sin(ang), np.zeros(3)])
    return poise.Contacts(pts, [[0, 0, 1]] * 3, mu)


@pytest.fixture(scope="module")
def paper_region(paper):
    return poise.region(paper)


def test_well_inside_stays_at_rest_with_negligible_creep():
    c = flat_triangle()
    r = simulate(c, [0.0, 0.0])
    assert r.at_rest and np.isnan(r.onset_time)
    assert r.motion == {"lift": [], "slide": [], "stay": [0, 1, 2]}
    assert r.creep < CREEP_FRACTION * r.params["move_tol"]
    assert 0 < r.penetration < 1e-5  # soft contacts sink, by micrometres
    # the contact forces carry the weight (eq. 4a) and, at the centroid, equally
    forces = np.array([f.force for f in r.feet])
    weight = r.params["total_mass"] * 9.81
    np.testing.assert_allclose(forces.sum(axis=0), [0, 0, weight], atol=1e-3 * weight)
    np.testing.assert_allclose(forces[:, 2], weight / 3, rtol=1e-3)
    assert np.linalg.norm(r.com_shift) < 1e-5


def test_beyond_a_two_contact_edge_the_far_foot_lifts():
    c = flat_triangle()
    # the edge x1 x2 is the line y = -r/2; 5 mm beyond it the tripod tips over that edge
    y_edge = c.points[0, 1]
    r = simulate(c, [0.0, y_edge - 0.005])
    assert r.moved
    assert r.motion["lift"] == [2] and r.motion["stay"] == [0, 1] and r.motion["slide"] == []
    assert r.feet[2].gap > 0.2e-3
    # 5 mm inside the edge it stands
    assert simulate(c, [0.0, y_edge + 0.005]).at_rest


def test_critical_com_on_a_two_contact_edge_is_the_edge():
    """Independent geometry: the tip-over line is the support polygon's edge (Theorem 1, item 1)."""
    c = flat_triangle()
    y_edge = c.points[0, 1]
    lo, hi = y_edge + 2e-3, y_edge - 2e-3  # at rest, moving
    while lo - hi > 4e-5:
        mid = 0.5 * (lo + hi)
        if simulate(c, [0.0, mid], watch_time=1.0).at_rest:
            lo = mid
        else:
            hi = mid
    assert abs(0.5 * (lo + hi) - y_edge) < 5e-5


def test_beyond_an_sss_part_the_feet_slide(paper, paper_region):
    # the ray toward x3 crosses an SSS curve of the paper's region
    start = _polygon_centroid(paper_region.inner)
    u = np.array([0.0, 1.0])
    pred = predict_along_ray(paper_region, start, u)
    assert pred["type"] == "SSS"
    moving = simulate(paper, start + 1.05 * pred["distance"] * u)
    assert moving.moved and moving.motion["lift"] == [] and moving.motion["slide"] == [0, 1, 2]
    for foot in moving.feet:  # sliding feet stay on their plates and slide along them
        assert abs(foot.gap) < 1e-4
        assert np.linalg.norm(foot.direction) == pytest.approx(1.0)
    resting = simulate(paper, start + 0.95 * pred["distance"] * u)
    assert resting.at_rest
    assert resting.creep < CREEP_FRACTION * resting.params["move_tol"]


def test_creep_grows_with_mujoco_default_softness(paper, paper_region):
    """The creep is the soft-contact model's, not noise: MuJoCo's default softness creeps far more."""
    start = _polygon_centroid(paper_region.inner)
    u = np.array([0.0, 1.0])
    com = start + 0.9 * predict_along_ray(paper_region, start, u)["distance"] * u
    stiff = simulate(paper, com, watch_time=0.5)
    soft = simulate(paper, com, watch_time=0.5, timeconst=0.02, impedance=0.9, impratio=1.0)
    assert stiff.at_rest
    assert soft.creep > 20 * stiff.creep


def test_experiment_few_rays(paper, paper_region, tmp_path):
    # rays toward x1 (two-contact edge x2 x3 ... ), toward x3 (SSS) and along -y (edge x1 x2)
    res = experiment(paper, rays=3, first_angle=np.pi / 2, step=0.005, refine_tol=2e-4, region=paper_region)
    assert len(res.rays) == 3
    s = res.summary
    assert s["rest_inside"] == 3 and s["moved_outside"] == 3
    for ray in res.rays:
        assert abs(ray.error) < 1e-3
        assert ray.critical_width <= 2e-4
        assert ray.grid_distance >= ray.critical_distance - ray.critical_width
        assert ray.grid_distance == pytest.approx(round(ray.grid_distance / 0.005) * 0.005)
        assert ray.match
    path = tmp_path / "exp.csv"
    write_csv(res, path)
    lines = path.read_text().splitlines()
    assert lines[0].startswith("x,y,mode,")
    assert len(lines) == 4
    x, y, mode = lines[1].split(",")[:3]
    np.testing.assert_allclose([float(x), float(y)], res.rays[0].critical_xy, atol=1e-8)
    assert mode == res.rays[0].seen_type
    try:  # the Fig. 5 overlay reads the same file
        from poise.plot import read_measurements
    except ImportError:
        return
    xy, modes = read_measurements(path)
    np.testing.assert_allclose(xy, [r.critical_xy for r in res.rays], atol=1e-8)
    assert modes == [r.seen_type for r in res.rays]


def test_sliding_onset_inside_ssi_on_the_tilted_plate(paper, paper_region):
    """The rigid-body check: an SSI ray of the paper's scene has a Coulomb-consistent sliding onset
    just inside the weak-stability boundary; deep inside there is none."""
    start = _polygon_centroid(paper_region.inner)
    u = np.array([-1.0, 0.0])
    pred = predict_along_ray(paper_region, start, u)
    assert pred["type"] == "SSI"
    d = sliding_onset_distance(paper, start, u)
    assert 0.99 * pred["distance"] < d < pred["distance"]
    mass, com, inertia = body_inertia(paper, start)
    assert sliding_onset(paper, start, mass=mass, com=com, inertia=inertia) == []
    beyond = start + 1.002 * d * u
    modes = sliding_onset(paper, beyond, mass=mass, com=com, inertia=inertia)
    assert [m["fixed"] for m in modes] == [0]


def test_all_three_sliding_onset_starts_at_the_sss_boundary(paper, paper_region):
    """Independent rigid-body search: on the SSS ray no all-sliding onset is consistent just inside
    the predicted boundary and one is just outside (where the simulator also starts sliding)."""
    start = _polygon_centroid(paper_region.inner)
    u = np.array([0.0, 1.0])
    rho = predict_along_ray(paper_region, start, u)["distance"]
    mass, com, inertia = body_inertia(paper, start)
    assert sliding_onsets_all3(paper, start + 0.995 * rho * u, mass=mass, com=com, inertia=inertia) == []
    onsets = sliding_onsets_all3(paper, start + 1.005 * rho * u, mass=mass, com=com, inertia=inertia)
    assert len(onsets) >= 1 and all(o["alpha"] > 0 for o in onsets)
    weight = np.array([0.0, 0.0, mass * 9.81])
    for o in onsets:  # Coulomb at each contact: on the cone boundary
        for i, f in enumerate(o["forces"]):
            n = paper.normals[i]
            fn = f @ n
            assert fn > 0 and np.linalg.norm(f - fn * n) == pytest.approx(paper.mu[i] * fn, rel=1e-6)
        assert np.linalg.norm(o["forces"].sum(axis=0)) < 1.1 * np.linalg.norm(weight)


def test_command_line(tmp_path, capsys):
    from poise.cli import main

    out = tmp_path / "exp.csv"
    code = main(["experiment", "paper-experiment", "--rays", "1", "--step", "0.005", "--csv", str(out)])
    assert code == 0
    captured = capsys.readouterr()
    assert "ray" in captured.out and "motion matches" in captured.out
    assert captured.err == ""  # progress only on a terminal
    assert out.read_text().startswith("x,y,mode")
    assert main(["experiment", "--rays", "0"]) == 2


def test_input_errors():
    c = flat_triangle()
    with pytest.raises(InputError, match="com_xy"):
        simulate(c, [0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="watch_time"):
        simulate(c, [0.0, 0.0], watch_time=0)
    with pytest.raises(InputError, match="bracket"):
        experiment(c, rays=1, bracket=(1.1, 1.2))


def test_missing_mujoco_says_which_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "mujoco", None)
    with pytest.raises(MissingExtraError, match=r"pip install poise\[sim\]"):
        simulate(flat_triangle(), [0.0, 0.0])


def test_csv_to_file_object(paper, paper_region):
    res = experiment(paper, rays=1, step=0.01, refine_tol=1e-3, region=paper_region, first_angle=-np.pi / 2)
    buf = io.StringIO()
    write_csv(res, buf)
    header = buf.getvalue().splitlines()[0].split(",")
    assert header[:3] == ["x", "y", "mode"] and "predicted_distance" in header


def test_experiment_types_numeric_regions_any_k():
    """A four-foot stance (numeric region): the experiment types its boundary with poise.pieces and
    compares the ray with the piece it crosses (issue 15)."""
    c = poise.scene("quadruped-rough")
    res = experiment(c, rays=1, first_angle=0.3)
    assert res.region.method == "numeric" and res.region.pieces
    r = res.rays[0]
    assert r.predicted_type in {p.type for p in res.region.pieces}
    assert r.rest_inside.at_rest and r.moved_outside.moved
    assert abs(r.error) <= 1e-3
    assert r.match and r.match_loaded and r.dragged == ()


def test_experiment_onset_twist_decides_the_unloaded_foot():
    """quadruped-rough at mu 0.3, the ray at 240 degrees crosses an SSI piece with foot x1 at zero
    force: the active set says it lifts, the simulator's marker sees it slide. The onset twist
    lifts it at a shallow angle (normal speed below the markers' threshold of the largest
    displacement rate), so the twist's prediction, read with the simulator's own rule, is a slide."""
    c = poise.scene("quadruped-rough", mu=0.3)
    res = experiment(c, rays=1, first_angle=np.radians(240.0))
    r = res.rays[0]
    assert r.predicted_type == "SSI" and r.predicted_motion["lift"] == [0]
    assert r.twist_status in ("unique", "inconsistent")
    assert r.twist_motion["lift"] == [0]  # kinematically it leaves its plate ...
    assert r.twist_seen_motion["slide"] == [0, 1, 2]  # ... too slowly for the marker to call it a lift
    foot = r.grid_trial.feet[0]
    label = r.grid_trial.params["label_fraction"] * r.grid_trial.params["move_tol"]
    assert 0 < foot.gap < label < foot.slip  # what the simulator measured: a small gap, a long slip
    assert r.match_twist and not r.match
    s = res.summary
    assert s["motion_match_twist"] == 1 and s["motion_match"] == 0
