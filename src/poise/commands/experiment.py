"""``poise experiment [SCENE]``: the paper's Sec. 5 experiment re-run in the MuJoCo simulator."""

from __future__ import annotations

import math
import sys

NAME = "experiment"
HELP = (
    "re-run the paper's experiment in the MuJoCo simulator and compare it with the predicted region (needs poise[sim])"
)

_DESCRIPTION = """\
Re-run the paper's Sec. 5 experiment in software. A rigid tripod (7.9 kg, of which a 4.2 kg slider
moves the CoM) stands on plates oriented by the scene's contact normals, with elliptic Coulomb
friction cones (MuJoCo). Along RAYS rays from a point inside the predicted region, the CoM is moved
outward on a STEP grid until a foot moves (found by bisection; each trial starts afresh), then the
critical CoM is refined by bisection. Each ray is compared with poise's predicted boundary:
distance, and the onset motion of the boundary piece crossed (tip-over: one foot lifts; SSI: one
foot rolls, two slide; SSS: three slide).

Output on stdout: a table, one ray per line (mm; contacts x1, x2, x3), and a summary. --csv writes
x, y, mode (metres; mode = the boundary type of the motion seen) plus extra columns; that file is
what `poise figure fig5 --csv` overlays."""


def add_arguments(parser) -> None:
    import argparse

    parser.description = _DESCRIPTION
    parser.formatter_class = argparse.RawDescriptionHelpFormatter
    parser.add_argument(
        "scene",
        metavar="SCENE",
        nargs="?",
        default="paper-experiment",
        help="a built-in scene name or a .json/.yaml scene file (default: paper-experiment)",
    )
    parser.add_argument(
        "--scene",
        dest="scene_option",
        metavar="SCENE",
        default=None,
        help="the scene, as an option (any number of contacts: e.g. quadruped-rough, hexapod-rough)",
    )
    parser.add_argument(
        "--mu", type=float, default=None, metavar="MU", help="override every contact's friction coefficient"
    )
    parser.add_argument(
        "--rays", type=int, default=24, help="number of rays, evenly spaced (default 24: every 15 degrees)"
    )
    parser.add_argument("--step", type=float, default=0.001, help="the CoM's step along a ray [m] (default 0.001)")
    parser.add_argument(
        "--csv", metavar="OUT", default=None, help="write the critical CoM positions as CSV (x, y, mode, ...; metres)"
    )
    parser.add_argument("--json", metavar="OUT", default=None, help="write every ray's result as JSON ('-' for stdout)")
    parser.add_argument(
        "--plot",
        metavar="OUT",
        default=None,
        help="draw the paper's Fig. 5 for the scene with the simulated critical CoM positions "
        "(.png/.svg/.pdf; needs poise[plot])",
    )
    parser.add_argument("--force", action="store_true", help="replace output files that already exist")


def run(args) -> int:
    from .._io import check_output_path, emit_json, write_text_atomic
    from ..errors import InputError
    from ._common import load, scene_path

    if getattr(args, "scene_option", None) is not None:
        if args.scene not in ("paper-experiment", args.scene_option):
            raise InputError(f"two scenes given: {args.scene!r} and --scene {args.scene_option!r}; give one")
        args.scene = args.scene_option
    if args.rays < 1:
        raise InputError(f"--rays must be a positive integer, got {args.rays!r}")
    if not (math.isfinite(args.step) and args.step > 0):
        raise InputError(f"--step must be a positive length in metres, got {args.step!r}")
    inputs = [scene_path(args)]
    for out in (args.csv, args.json, args.plot):
        if out not in (None, "-"):
            check_output_path(out, force=args.force, inputs=inputs)
    if args.csv == "-" or args.plot == "-":
        raise InputError("--csv and --plot need a file name")
    contacts = load(args)

    from ..sim import experiment, format_table, write_csv
    from ..sim.mujoco_model import _mujoco

    _mujoco()  # fail early, with the install hint, before computing the region
    progress = _Progress(args.scene, args.rays)
    import warnings

    from ..errors import PoiseWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PoiseWarning)
        try:
            result = experiment(contacts, rays=args.rays, step=args.step, progress=progress)
        finally:
            progress.done()
    for w in caught:  # one line each on stderr, stdout stays the table
        sys.stderr.write(f"poise experiment: warning: {w.message}\n")
    if args.csv is not None:
        import io

        buf = io.StringIO()
        write_csv(result, buf)
        write_text_atomic(args.csv, buf.getvalue())
    if args.json is not None:
        import json

        emit_json(json.dumps(result.to_dict(), indent=1), args.json, force=args.force, inputs=inputs)
    plotted = None
    if args.plot is not None:
        plotted = _plot(result, args)
    if args.json != "-":
        sys.stdout.write(
            f"scene {args.scene}: {contacts.k} contacts, mu = {', '.join(f'{m:g}' for m in contacts.mu)}; "
            f"predicted region: {result.region.method}, rays from ({result.start[0] * 1e3:.2f}, "
            f"{result.start[1] * 1e3:.2f}) mm\n"
        )
        sys.stdout.write(format_table(result))
        for out in (args.csv, args.json):
            if out not in (None, "-"):
                sys.stdout.write(f"wrote {out}\n")
        if plotted:
            sys.stdout.write(f"wrote {plotted}\n")
    return 0


def _plot(result, args):
    """Draw with poise.plot: the paper's Fig. 5 for the scene with the simulated critical CoM
    positions overlaid (the same CSV `poise figure fig5 --csv` reads). If the plotting module is
    not there, say so on stderr and go on: the table and CSV are the results."""
    import os
    import tempfile

    try:
        from ..plot import figure
    except ImportError as exc:  # the plotting module or matplotlib is missing
        sys.stderr.write(f"poise experiment: --plot skipped ({exc}); install poise[plot]\n")
        return None
    from ..sim import write_csv

    fd, tmp = tempfile.mkstemp(prefix="poise-experiment-", suffix=".csv")
    os.close(fd)
    try:
        write_csv(result, tmp)
        mu = args.mu if args.mu is not None else None
        figure("fig5", out=args.plot, csv=tmp, scene=args.scene, mu=mu)
    except ImportError as exc:
        sys.stderr.write(f"poise experiment: --plot skipped ({exc}); install poise[plot]\n")
        return None
    finally:
        os.unlink(tmp)
    return args.plot


class _Progress:
    """Ray-by-ray progress on stderr, on a terminal only (stdout stays clean)."""

    def __init__(self, label: str, rays: int):
        from .._io import Progress

        self.line = Progress(f"experiment {label}")
        self.line.show(f"region and ray 1/{rays} ...")

    def __call__(self, index: int, rays: int, ray) -> None:
        self.line.show(f"ray {index + 1}/{rays} done ({ray.n_trials} trials, error {ray.error * 1e3:+.3f} mm)")

    def done(self) -> None:
        self.line.done()
