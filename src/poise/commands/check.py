"""``poise check SCENE --com X Y``: the exact equilibrium test at one CoM position."""

from __future__ import annotations

import json
import math
import sys

from ._common import add_scene_arguments, load, scene_path
from .region import add_load_arguments, load_options, with_contact_options

NAME = "check"
HELP = "test whether the body can stand still with its CoM at (X, Y), with the contact forces that prove it"


def add_arguments(parser) -> None:
    add_scene_arguments(parser)
    parser.add_argument("--com", nargs=2, type=float, required=True, metavar=("X", "Y"), help="CoM position [m]")
    parser.add_argument("--weight", type=float, default=1.0, help="the body's weight [N] the forces are scaled to (default 1)")
    parser.add_argument("--json", metavar="OUT", default=None, help="write the result as JSON to OUT, or '-' for stdout")
    parser.add_argument("--force", action="store_true", help="replace an output file that already exists")
    add_load_arguments(parser)


def run(args) -> int:
    from .. import equilibrium
    from .._io import check_outputs, emit_json
    from ..errors import InputError

    if not all(math.isfinite(v) for v in args.com):
        raise InputError(f"--com must be two finite numbers, got {args.com}")
    inputs = [scene_path(args)]
    check_outputs({"--json": args.json}, force=args.force, inputs=inputs)
    contacts = with_contact_options(load(args), args)
    res = equilibrium(contacts, args.com, weight=args.weight, **load_options(args))
    if args.json is not None:
        emit_json(json.dumps(res.to_dict(), indent=1), args.json, force=args.force, inputs=inputs)
    if args.json != "-":
        x, y = args.com
        out = [f"CoM ({x:g}, {y:g}) m on {args.scene}: {'FEASIBLE' if res.feasible else 'NOT feasible'}"]
        if res.feasible:
            out.append(f"witness forces [N] for weight {args.weight:g} N (x, y, z):")
            for i, f in enumerate(res.forces):
                out.append(f"  x{i + 1}: ({f[0]:+.6f}, {f[1]:+.6f}, {f[2]:+.6f})")
            r = res.residual
            out.append(f"residuals: force {r['force']:.1e} N, torque {r['torque']:.1e} N m, cone {r['cone']:.1e} N")
        else:
            out.append("no contact forces inside the friction cones balance the weight there")
        sys.stdout.write("\n".join(out) + "\n")
    return 0
