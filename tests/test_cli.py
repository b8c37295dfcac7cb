"""The command line: exit codes, JSON output, and never overwriting what a user wrote."""

import json
import subprocess
import sys

import pytest

from poise.cli import main

REGION_KEYS = {"status", "tame", "quasi_flat", "support_polygon", "inner", "outer", "area", "gap", "hausdorff",
               "unbounded_directions", "vertices"}


def run(args, capsys):
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


def test_region_json_to_stdout_is_clean(capsys):
    code, out, err = run(["region", "paper-experiment", "--method", "numeric", "--tol", "1e-5", "--json", "-"], capsys)
    assert code == 0
    data = json.loads(out)
    assert REGION_KEYS <= set(data)
    assert data["status"] == "bounded" and data["tame"] is True and data["quasi_flat"] == [True, True, False]
    assert data["gap"] <= 1e-5
    for v in data["vertices"]:
        assert set(v) == {"xy", "lift", "slide", "stick"}
        assert sorted(v["lift"] + v["slide"] + v["stick"]) == [0, 1, 2]


def test_region_table_and_file_output(tmp_path, capsys):
    out_file = tmp_path / "r.json"
    code, out, _ = run(["region", "flat-tripod", "--json", str(out_file)], capsys)
    assert code == 0 and "status: bounded" in out and out_file.exists()
    # an existing file is never replaced without --force
    before = out_file.read_text()
    code, _, err = run(["region", "flat-tripod", "--mu", "0.9", "--json", str(out_file)], capsys)
    assert code == 2 and "already exists" in err and out_file.read_text() == before
    code, _, _ = run(["region", "flat-tripod", "--mu", "0.9", "--json", str(out_file), "--force"], capsys)
    assert code == 0


def test_output_never_replaces_the_input_scene(tmp_path, capsys):
    import poise
    from poise.scenes import scene_to_dict

    f = tmp_path / "s.json"
    f.write_text(json.dumps(scene_to_dict(poise.scene("flat-tripod"))))
    before = f.read_text()
    code, _, err = run(["region", str(f), "--json", str(f), "--force"], capsys)
    assert code == 2 and "input file" in err and f.read_text() == before


def test_check(capsys):
    code, out, _ = run(["check", "paper-experiment", "--com", "0", "0", "--json", "-"], capsys)
    data = json.loads(out)
    assert code == 0 and data["feasible"] is True and len(data["forces"]) == 3
    assert set(data["residual"]) == {"force", "torque", "cone"}
    code, out, _ = run(["check", "paper-experiment", "--com", "1", "1"], capsys)
    assert code == 0 and "NOT feasible" in out


def test_check_margin_nearest_center(capsys):
    # issue 12 item 6: the same numbers as the library's, in --json and in the text
    import numpy as np

    import poise

    com = [0.01, 0.0]
    code, out, _ = run(["check", "paper-experiment", "--com", *map(str, com), "--json", "-"], capsys)
    data = json.loads(out)
    assert code == 0 and {"margin", "nearest", "center"} <= set(data)
    reg = poise.region(poise.scene("paper-experiment"), tol=1e-6)
    assert data["margin"]["value"] == float(reg.margin(com)) > 0
    lower, upper = reg.margin_bounds(com)
    assert data["margin"]["lower"] <= data["margin"]["value"] <= data["margin"]["upper"]
    near = reg.nearest(com)
    assert data["nearest"]["type"] == near.type and data["nearest"]["onset"] == near.onset
    np.testing.assert_array_equal(data["nearest"]["point"], near.point)
    xy, radius = reg.center()
    np.testing.assert_allclose(data["center"]["xy"], xy, atol=1e-12)
    assert data["center"]["radius"] == pytest.approx(radius, abs=1e-12)
    code, text, _ = run(["check", "paper-experiment", "--com", *map(str, com)], capsys)
    assert f"margin: {data['margin']['value'] * 1000:+.3f} mm" in text
    assert f"onset: {near.onset}" in text and f"{near.type} piece {near.piece}" in text
    assert f"deepest CoM: ({xy[0]:.6f}, {xy[1]:.6f}) m" in text
    # outside: a negative margin; a numeric scene: the piece of its traced typed boundary (issue 15)
    code, out, _ = run(["check", "quadruped-rough", "--com", "1", "0", "--json", "-"], capsys)
    data = json.loads(out)
    assert data["feasible"] is False and data["margin"]["value"] < 0
    import poise

    pieces = poise.region(poise.scene("quadruped-rough")).pieces
    assert data["nearest"]["type"] == pieces[data["nearest"]["piece"]].type
    assert data["nearest"]["onset"] in ("lift", "roll", "slide")


@pytest.mark.parametrize(
    "args, fragment",
    [
        (["region", "no-such-scene"], "unknown scene"),
        (["region", "paper-experiment", "--tol", "-1"], "--tol must be a positive"),
        (["region", "paper-experiment", "--mu", "0"], "--mu must be a positive"),
        (["check", "paper-experiment", "--com", "nan", "0"], "--com must be two finite"),
        (["check", "paper-experiment", "--com", "0", "0", "--tol", "0"], "--tol must be a positive"),
        (["region", "paper-experiment", "--json", "/no/such/folder/x.json"], "does not exist"),
    ],
)
def test_bad_input_exits_2_with_one_line(args, fragment, capsys):
    code, out, err = run(args, capsys)
    assert code == 2 and fragment in err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_scenes_lists_builtins(capsys):
    code, out, _ = run(["scenes"], capsys)
    assert code == 0 and "paper-experiment" in out


def test_console_script_runs():
    res = subprocess.run([sys.executable, "-m", "poise.cli", "region", "flat-tripod", "--json", "-"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and json.loads(res.stdout)["status"] == "bounded"


@pytest.mark.parametrize(
    "name, content, fragment",
    [
        ("tab.yaml", "mu: 0.5\ncontacts:\n\t- position: [0, 0, 0]\n", "not valid YAML"),
        ("latin.json", b'{"name": "caf\xe9", "mu": 0.5, "contacts": []}', "not UTF-8"),
        ("dup.json", '{"mu": 0.5, "mu": 0.6, "contacts": [{"position": [0, 0, 0], "normal": [0, 0, 1]}]}', "given twice"),
        ("dup.yaml", "mu: 0.5\nmu: 0.6\ncontacts:\n  - {position: [0, 0, 0], normal: [0, 0, 1]}\n", "given twice"),
    ],
)
def test_bad_scene_files_exit_2_with_one_line(tmp_path, capsys, name, content, fragment):
    f = tmp_path / name
    f.write_bytes(content if isinstance(content, bytes) else content.encode())
    code, _, err = run(["region", str(f)], capsys)
    assert code == 2 and fragment in err and len(err.strip().splitlines()) == 1


def test_outputs_are_checked_before_any_work(tmp_path, capsys):
    j = tmp_path / "r.json"
    code, _, err = run(["region", "flat-tripod", "--json", str(j), "--plot", str(tmp_path / "r.txt")], capsys)
    assert code == 2 and "picture must end in" in err and not j.exists()
    same = tmp_path / "same.png"
    code, _, err = run(["region", "flat-tripod", "--json", str(same), "--plot", str(same)], capsys)
    assert code == 2 and "same file" in err and not same.exists()
    code, _, err = run(["region", str(tmp_path)], capsys)
    assert code == 2 and "is a folder" in err


def test_json_output_has_ordinary_permissions(tmp_path, capsys):
    import os
    import stat

    out = tmp_path / "r.json"
    assert run(["region", "flat-tripod", "--json", str(out)], capsys)[0] == 0
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~umask


def test_warnings_are_one_line(capsys, monkeypatch):
    import poise.projection as proj

    # a solve cap far below what tol 1e-9 needs: the region stops short, with the documented warning
    monkeypatch.setattr(proj, "default_max_solves", lambda tol: 40)
    code, _, err = run(["region", "hexapod-rough", "--method", "numeric", "--tol", "1e-9"], capsys)
    lines = [ln for ln in err.splitlines() if "warning" in ln]
    assert code == 0 and len(lines) == 1 and lines[0].startswith("poise region: warning:")


def test_not_tame_analytic_points_to_the_numeric_method(capsys):
    code, _, err = run(["region", "chimney", "--method", "analytic"], capsys)
    assert code == 2 and "--method numeric" in err


def test_installed_console_script():
    import shutil

    exe = shutil.which("poise")
    if exe is None:
        pytest.skip("the poise console script is not on PATH (not installed with pip)")
    res = subprocess.run([exe, "check", "flat-tripod", "--com", "0.1", "0.1", "--json", "-"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0 and json.loads(res.stdout)["feasible"] is True


def test_check_queries_of_an_empty_region():
    import numpy as np

    import poise
    from poise.commands.check import describe_queries, region_queries
    from poise.region import Region

    empty = Region("empty", np.zeros((0, 2)), np.zeros((0, 2)), poise.scene("flat-tripod"))
    q = region_queries(empty, [0.0, 0.0])
    assert q["margin"] is None and q["nearest"] is None and q["center"] is None
    assert "empty" in describe_queries(q)[0]


@pytest.mark.parametrize("com", [(-0.01, -0.012), (0.02, 0.0)])
def test_check_required_friction_is_the_threshold_of_exact_point_tests(com, capsys):
    """``required_friction`` in ``check --json``: the CoM holds at 1.0001 s mu and not at 0.9999 s mu
    (exact point tests, independent of how the factor was found)."""
    import poise

    code, out, _ = run(["check", "paper-experiment", "--com", *map(str, com), "--json", "-"], capsys)
    assert code == 0
    rf = json.loads(out)["required_friction"]
    assert rf["finite"] and rf["factor"] > 0
    c = poise.scene("paper-experiment")
    assert rf["mu"] == pytest.approx((rf["factor"] * c.mu).tolist(), rel=1e-12)
    assert poise.equilibrium(c.with_mu(c.mu * rf["factor"] * 1.0001), com).feasible
    assert not poise.equilibrium(c.with_mu(c.mu * rf["factor"] * 0.9999), com).feasible
