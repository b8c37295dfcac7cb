"""``poise view SCENE --html OUT.html``: an interactive 3D view that opens offline in a browser."""

from __future__ import annotations

from ._common import check_tol

NAME = "view"
HELP = "write an interactive 3D view of a scene and its region to one self-contained HTML file"


def add_arguments(parser) -> None:
    parser.description = (
        "Write one HTML file (plotly, with plotly.js embedded: no network needed to open it) showing the "
        "terrain patches, contacts, friction cones, base plane, support prism and the feasible region's "
        "prism; hover over a contact or cone for its data."
    )
    parser.add_argument("scene", help="built-in scene name (see `poise scenes`) or a JSON/YAML scene file")
    parser.add_argument("--html", metavar="OUT.html", required=True, help="the HTML file to write")
    parser.add_argument("--mu", type=float, default=None, help="override every contact's friction coefficient")
    parser.add_argument(
        "--com",
        type=float,
        nargs=2,
        metavar=("X", "Y"),
        default=None,
        help="mark a CoM position [m] with its equilibrium status",
    )
    parser.add_argument("--tol", type=float, default=1e-5, help="relative area gap of the region (default 1e-5)")
    parser.add_argument("--no-region", action="store_true", help="draw the stance only, without the region")
    parser.add_argument("--force", action="store_true", help="replace the output file if it already exists")


def run(args) -> int:
    import math
    from pathlib import Path

    from .._io import check_output_path
    from ..errors import InputError
    from ..scenes import scene
    from ..view import view_html

    check_tol(args.tol)
    if args.mu is not None and not (math.isfinite(args.mu) and args.mu > 0):
        raise InputError(f"--mu must be a positive number, got {args.mu!r}")
    if args.com is not None and not all(math.isfinite(v) for v in args.com):
        raise InputError(f"--com must be two finite numbers [m], got {list(args.com)}")
    if Path(args.html).suffix.lower() not in (".html", ".htm"):
        raise InputError(f"--html needs a file name ending in .html, got {args.html!r}")
    inputs = [Path(args.scene)] if Path(args.scene).exists() else []
    check_output_path(args.html, force=args.force, inputs=inputs)
    contacts = scene(args.scene, mu=args.mu)
    view_html(contacts, args.html, com=args.com, show_region=not args.no_region, tol=args.tol)
    print(f"wrote {args.html}")
    return 0
