"""``poise figure fig2|fig3|fig5|friction-map``: the paper's figures from the built-in scenes."""

from __future__ import annotations

from ._common import check_tol

NAME = "figure"
HELP = "draw the paper's Fig. 2, 3 or 5, or a friction map, from the built-in scenes (PNG, SVG or PDF)"

_DESCRIPTION = """\
Draw one of the paper's figures:
  fig2  the motivational example's friction cones at mu = 0.7 (3D) and 0.5, 0.4, 0.2 (top view)
  fig3  the motivational example's region at mu = 0.5, 0.4, 0.2, 0.1, boundary by type
  fig5  the experiment (paper-experiment): the region at mu = 0.26 and the band
        mu = 0.26 (1 +- 0.13), with measured critical CoM positions from --csv
  friction-map  the required friction factor s* (poise.required_friction) over the
        support polygon (default scene: motivational), with iso-lines at s* = 1 (the
        region at the scene's mu), s* = 0.87 and 1.13 (the regions at mu (1 -+ 0.13))
        and Fig. 3's mu' / mu

The --csv file has a header row with columns x, y (the CoM position in metres) and an
optional mode column (what was seen: two-contact/tip-over, SSI/roll, SSS/slide, or any text);
other columns are ignored and lines starting with # are comments. `poise experiment --csv`
writes it."""


def add_arguments(parser) -> None:
    import argparse

    parser.description = _DESCRIPTION
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument("name", choices=["fig2", "fig3", "fig5", "friction-map"], help="which figure")
    parser.add_argument(
        "--out",
        metavar="FILE",
        default=None,
        help="output file, .png, .svg or .pdf (default: NAME.png in the current directory)",
    )
    parser.add_argument(
        "--csv",
        metavar="MEASURED.csv",
        default=None,
        help="fig5 only: measured critical CoM positions to overlay (columns x, y[, mode], metres)",
    )
    parser.add_argument(
        "--csv-label",
        metavar="TEXT",
        default="measured critical CoM",
        help="legend text of the CSV's points (default 'measured critical CoM')",
    )
    parser.add_argument(
        "--scene",
        metavar="SCENE",
        default=None,
        help="draw the same figure for another scene (built-in name or JSON/YAML file)",
    )
    parser.add_argument("--tol", type=float, default=1e-5, help="relative area gap of the regions (default 1e-5)")
    parser.add_argument("--force", action="store_true", help="replace the output file if it already exists")


def run(args) -> int:
    from pathlib import Path

    from .._io import check_output_path
    from ..plot import figure, format_for

    check_tol(args.tol)
    out = args.out if args.out is not None else f"{args.name}.png"
    format_for(out)  # a bad suffix is an error before any work
    inputs = [Path(p) for p in (args.scene, args.csv) if p is not None and Path(p).exists()]
    check_output_path(out, force=args.force, inputs=inputs)
    figure(args.name, out=out, csv=args.csv, scene=args.scene, tol=args.tol, csv_label=args.csv_label)
    print(f"wrote {out}")
    return 0
