"""``poise check SCENE --com X Y``: the exact equilibrium test at one CoM position, with the
margin there, the nearest boundary piece and the motion that starts on it, the friction the CoM
needs, and the deepest CoM."""

from __future__ import annotations

import json
import math
import sys

from ._common import add_scene_arguments, check_tol, load, scene_path
from .region import add_load_arguments, load_options, with_contact_options

NAME = "check"
HELP = "test whether the body can stand still with its CoM at (X, Y), with the contact forces that prove it"


def add_arguments(parser) -> None:
    add_scene_arguments(parser)
    parser.add_argument("--com", nargs=2, type=float, required=True, metavar=("X", "Y"), help="CoM position [m]")
    parser.add_argument("--weight", type=float, default=1.0, help="the body's weight [N] the forces are scaled to (default 1)")
    parser.add_argument("--tol", type=float, default=1e-6,
                        help="sampling tolerance of the region the margin is measured on (default 1e-6)")
    parser.add_argument("--json", metavar="OUT", default=None, help="write the result as JSON to OUT, or '-' for stdout")
    parser.add_argument("--force", action="store_true", help="replace an output file that already exists")
    add_load_arguments(parser)


def run(args) -> int:
    from .. import equilibrium, region, required_friction
    from .._io import check_outputs, emit_json
    from ..errors import InputError

    if not all(math.isfinite(v) for v in args.com):
        raise InputError(f"--com must be two finite numbers, got {args.com}")
    check_tol(args.tol)
    inputs = [scene_path(args)]
    check_outputs({"--json": args.json}, force=args.force, inputs=inputs)
    contacts = with_contact_options(load(args), args)
    options = load_options(args)
    res = equilibrium(contacts, args.com, weight=args.weight, **options)
    queries = region_queries(region(contacts, tol=args.tol, **options), args.com)
    if any(v is not None for v in options.values()):
        queries["required_friction"] = None  # defined for the static stance only
    else:
        s = float(required_friction(contacts, args.com))
        queries["required_friction"] = {"factor": _num(s), "finite": math.isfinite(s),
                                        "mu": [_num(s * m) for m in contacts.mu]}
    if args.json is not None:
        data = res.to_dict()
        data.update(queries)
        emit_json(json.dumps(data, indent=1), args.json, force=args.force, inputs=inputs)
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
        out.extend(describe_queries(queries))
        rf = queries["required_friction"]
        if rf is not None:
            out.append("required friction: no friction coefficients suffice here" if not rf["finite"] else
                       f"required friction: {rf['factor']:.6g} x the scene's mu "
                       f"(mu = {', '.join(f'{m:.4g}' for m in rf['mu'])})")
        sys.stdout.write("\n".join(out) + "\n")
    return 0


def region_queries(reg, com) -> dict:
    """The ``margin``, ``nearest`` and ``center`` entries of ``poise check --json`` (None where the
    region is empty). Other entries (``required_friction``) go beside them."""
    if reg.is_empty:
        return {"margin": None, "nearest": None, "center": None, "region_status": reg.status}
    lower, upper = reg.margin_bounds(com)
    m = float(reg.margin(com))
    nearest = reg.nearest(com, trace="full").to_dict()  # (the text names the piece by its index)
    return {
        "margin": {"value": _num(m), "lower": _num(lower), "upper": _num(upper), "method": reg.method,
                   "exact_to": _num(reg.tol) if reg.method == "analytic" else None},
        "nearest": nearest,
        "center": reg.center().to_dict(),
        "region_status": reg.status,
    }


def describe_queries(q: dict) -> list[str]:
    """The text lines for :func:`region_queries`."""
    if q["margin"] is None:
        return [f"the region is {q['region_status']}: no margin, nearest boundary or deepest CoM"]
    m, n, c = q["margin"], q["nearest"], q["center"]
    mm = 1000.0
    side = "inside" if (m["value"] or 0) > 0 else "outside"
    lines = [f"margin: {_mm(m['value'])} mm ({side}; certified between {_mm(m['lower'])} and {_mm(m['upper'])} mm)"]
    moving = ", ".join(f"{key} {[c_ + 1 for c_ in n['motion'][key]]}" for key in ("lift", "roll", "slide")
                       if n["motion"][key])
    kind = f"{n['type']} piece {n['piece']}" if n["type"] is not None else "inner polygon edge"
    lines.append(f"nearest boundary: ({n['point'][0]:.6f}, {n['point'][1]:.6f}) m on the {kind}; "
                 f"onset: {n['onset']} ({moving or 'no labels'})")
    if c["xy"][0] is None:
        lines.append("deepest CoM: none (the region holds discs of any radius)" if c["radius"] is None
                     else "deepest CoM: none")
    else:
        radius = "unbounded" if c["radius"] is None else f"{c['radius'] * mm:.3f} mm"
        upper = "" if c["radius_upper"] is None else f" (certified <= {c['radius_upper'] * mm:.3f} mm)"
        lines.append(f"deepest CoM: ({c['xy'][0]:.6f}, {c['xy'][1]:.6f}) m, margin {radius}{upper}")
    return lines


def _num(v):
    v = float(v)
    return v if math.isfinite(v) else None


def _mm(v):
    return "-inf" if v is None else f"{v * 1000.0:+.3f}"
