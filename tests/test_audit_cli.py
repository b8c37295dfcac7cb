"""Audit: the command line on bad input (a clear one-line error, exit code 2, nothing written)."""

import warnings

import pytest

from poise.cli import main


@pytest.mark.parametrize("command", [
    ["region", "quadruped-rough"],
    ["check", "flat-tripod", "--com", "0.1", "0.1"],
    ["view", "flat-tripod", "--html", "{tmp}/v.html"],
    ["figure", "fig3", "--out", "{tmp}/f.png"],
])
@pytest.mark.parametrize("tol", ["1e-300", "1e-15"])
def test_tolerance_finer_than_double_precision_is_refused(command, tol, tmp_path, capsys):
    # a numeric region asked for a relative area gap of 1e-15 kept solving for minutes
    # (default_max_solves(1e-15) is 2.5e8): refused up front instead
    args = [a.replace("{tmp}", str(tmp_path)) for a in command] + ["--tol", tol]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "--tol" in err and "1e-12" in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == []


def test_view_com_not_finite_says_which_option(tmp_path, capsys):
    out = tmp_path / "v.html"
    assert main(["view", "flat-tripod", "--html", str(out), "--com", "nan", "0"]) == 2
    err = capsys.readouterr().err
    assert "--com must be two finite numbers" in err
    assert not out.exists()


def test_region_api_refuses_tolerance_finer_than_double_precision():
    # poise.region(tol=1e-15) on a numeric stance ran for minutes (default_max_solves(1e-15) = 2.5e8,
    # the stall rule does not fire): it refuses a tolerance below what double precision certifies
    import poise

    c = poise.scene("quadruped-rough")
    # max_solves only keeps this test short on the current code; the refusal must come first
    with warnings.catch_warnings(), pytest.raises(poise.InputError, match="tol"):
        warnings.simplefilter("ignore", poise.PoiseWarning)  # "below the double-precision floor, refining to ..."
        poise.region(c, tol=1e-15, method="numeric", max_solves=500)


def test_region_unknown_keyword_is_an_input_error():
    # an unknown keyword reached project() and raised its TypeError
    import poise

    with pytest.raises(poise.InputError, match="colour"):
        poise.region(poise.scene("quadruped-rough"), colour="red")
