"""``poise region SCENE``: the feasible CoM region, as a table, JSON and/or a picture."""

from __future__ import annotations

import math
import sys

from ._common import add_scene_arguments, check_tol, fmt_xy, load, scene_path

NAME = "region"
HELP = "compute the feasible CoM region of a stance (certified inner/outer polygons, typed boundary)"

_MOTION_TEXT = {"two-contact": "tip-over", "SSI": "roll + slide", "SSS": "all slide"}


def add_arguments(parser) -> None:
    add_scene_arguments(parser)
    parser.add_argument("--tol", type=float, default=1e-6,
                        help="numeric: relative area gap between inner and outer polygons; analytic: curve "
                        "sampling tolerance relative to the region's size (default 1e-6)")
    parser.add_argument("--method", choices=["auto", "numeric", "analytic"], default="auto",
                        help="auto (default): the analytic boundary for tame three-contact stances, else numeric")
    parser.add_argument("--json", metavar="OUT", default=None, help="write the result as JSON to OUT, or '-' for stdout")
    parser.add_argument("--plot", metavar="OUT", default=None, help="draw the region to OUT (.png, .svg or .pdf; needs poise[plot])")
    parser.add_argument("--force", action="store_true", help="replace output files that already exist")
    add_load_arguments(parser)


def run(args) -> int:
    from .. import region
    from .._io import Progress, check_outputs, emit_json
    from ..errors import InputError, NotTameError

    check_tol(args.tol)
    inputs = [scene_path(args)]
    if args.plot == "-":
        raise InputError("--plot needs a file name (.png, .svg or .pdf)")
    check_outputs({"--json": args.json, "--plot": args.plot}, force=args.force, inputs=inputs)
    contacts = with_contact_options(load(args), args)
    progress = Progress(f"region {args.scene}")
    try:
        reg = region(contacts, tol=args.tol, method=args.method, on_progress=progress, **load_options(args))
    except NotTameError as exc:
        raise InputError(f"{exc} On the command line: --method numeric (or auto).") from None
    finally:
        progress.done()
    if args.json is not None:
        emit_json(reg.to_json(indent=1), args.json, force=args.force, inputs=inputs)
    if args.plot is not None:
        from ..plot import plot_region, save_figure

        ax = plot_region(reg)
        save_figure(ax, args.plot)
    if args.json != "-":
        sys.stdout.write(summary(reg, args.scene))
        if getattr(args, "acceleration", None) is not None:
            h = "" if args.com_height is None else f" at CoM height {args.com_height:g} m"
            sys.stdout.write(f"under CoM acceleration {tuple(args.acceleration)} m/s^2{h}\n")
        if args.plot is not None:
            sys.stdout.write(f"wrote {args.plot}\n")
        if args.json not in (None, "-"):
            sys.stdout.write(f"wrote {args.json}\n")
    return 0


def add_load_arguments(parser) -> None:
    """``--acceleration AX AY AZ --com-height H`` (poise.loads) and the contact-model options
    ``--max-normal-force T --torsional E`` (the same for every contact), shared with ``poise check``."""
    parser.add_argument("--acceleration", nargs=3, type=float, default=None, metavar=("AX", "AY", "AZ"),
                        help="the CoM's acceleration [m/s^2] (world frame, z up); the contacts must supply m (a - g)")
    parser.add_argument("--com-height", type=float, default=None, metavar="H",
                        help="the CoM's height [m, world z]; required when the acceleration has a horizontal part")
    parser.add_argument("--max-normal-force", type=float, default=None, metavar="T",
                        help="limit every contact's normal force to T times the weight (actuation limits)")
    parser.add_argument("--torsional", type=float, default=None, metavar="E",
                        help="soft-finger contacts: torsional length E [m], |(f_t, tau_n / E)| <= mu f_n")


def load_options(args) -> dict:
    """The keyword arguments of poise.region / poise.equilibrium from :func:`add_load_arguments`."""
    from ..errors import InputError

    out = {}
    acc = getattr(args, "acceleration", None)
    h = getattr(args, "com_height", None)
    if acc is not None:
        if not all(math.isfinite(v) for v in acc):
            raise InputError(f"--acceleration must be three finite numbers [m/s^2], got {acc}")
        out["acceleration"] = list(acc)
    if h is not None:
        if not math.isfinite(h):
            raise InputError(f"--com-height must be a finite number [m], got {h!r}")
        out["com_height"] = h
    return out


def with_contact_options(contacts, args):
    """The scene's contacts with ``--max-normal-force`` / ``--torsional`` applied (validated by Contacts)."""
    from .. import Contacts

    t = getattr(args, "max_normal_force", None)
    e = getattr(args, "torsional", None)
    if t is None and e is None:
        return contacts
    extras = contacts._extras()
    if t is not None:
        extras["max_normal_force"] = t
    if e is not None:
        extras["torsional"] = e
    return Contacts(contacts.points, contacts.normals, contacts.mu, name=contacts.name, **extras)


def summary(reg, name: str) -> str:
    """A human-readable table of a region (millimetres)."""
    c = reg.contacts
    lines = [f"scene {name}: {c.k} contacts, mu = {', '.join(f'{m:g}' for m in c.mu)}"]
    tame = c.is_tame
    lines.append(
        f"tame: {'undefined' if tame is None else ('yes' if tame else 'no')}; quasi-flat: "
        + ", ".join(f"x{i + 1} {'yes' if q else 'no'}" for i, q in enumerate(c.quasi_flat))
    )
    if c.has_force_limits:
        lines.append("normal force limits (x weight): " + ", ".join(f"{t:g}" for t in c.max_normal_force))
    if c.has_torsion:
        lines.append("soft fingers, torsional length [m]: " + ", ".join(f"{e:g}" for e in c.torsional))
    lines.append(f"status: {reg.status}   method: {reg.method}")
    if reg.status == "empty":
        lines.append("no CoM position can be held still by these contacts")
        return "\n".join(lines) + "\n"
    lines.append(
        f"area: {reg.area * 1e6:.6g} mm^2   gap (outer/inner - 1): {reg.gap:.2e}   "
        f"hausdorff: {reg.hausdorff * 1e3:.3g} mm   solves: {reg.n_solves}"
    )
    if len(reg.unbounded_directions):
        dirs = ", ".join(f"({d[0]:+.3f}, {d[1]:+.3f})" for d in reg.unbounded_directions)
        lines.append(f"UNBOUNDED in direction(s) {dirs}; polygons clipped to the box {reg.box.tolist()} m")
    if reg.pieces:
        lines.append("")
        lines.append("boundary, counter-clockwise (mm):")
        lines.append(f"  {'type':<12}{'contacts':<10}{'motion at onset':<36}{'from':<22}{'to':<22}")
        for p in reg.pieces:
            motion = "; ".join(f"{k} {','.join(f'x{i + 1}' for i in v)}" for k, v in p.motion.items() if v)
            lines.append(
                f"  {p.type:<12}{','.join(f'x{i + 1}' for i in p.contacts):<10}"
                f"{(_MOTION_TEXT.get(p.type, '') + ': ' + motion):<36}{fmt_xy(p.points[0]):<22}{fmt_xy(p.points[-1]):<22}"
            )
    elif reg.vertices:
        lines.append("")
        lines.append("boundary runs by contact state, counter-clockwise (mm):")

        def names(ix):
            return ",".join(f"x{i + 1}" for i in ix) or "-"

        runs = _runs(reg.vertices)
        w = max([6] + [len(names(getattr(r[0], key))) + 2 for r in runs for key in ("lift", "slide", "stick")])
        lines.append(f"  {'lift':<{w}}{'slide':<{w}}{'stick':<{w}}{'points':>7}  {'from':<22}{'to':<22}")
        for run in runs:
            first, last = run[0], run[-1]
            lines.append(
                f"  {names(first.lift):<{w}}{names(first.slide):<{w}}{names(first.stick):<{w}}{len(run):>7}  "
                f"{fmt_xy(first.xy):<22}{fmt_xy(last.xy):<22}"
            )
    return "\n".join(line.rstrip() for line in lines) + "\n"


def _runs(vertices):
    runs = []
    for v in vertices:
        key = (v.lift, v.slide, v.stick)
        if runs and (runs[-1][0].lift, runs[-1][0].slide, runs[-1][0].stick) == key:
            runs[-1].append(v)
        else:
            runs.append([v])
    if len(runs) > 1:
        a, b = runs[0][0], runs[-1][0]
        if (a.lift, a.slide, a.stick) == (b.lift, b.slide, b.stick):
            runs[0] = runs.pop() + runs[0]
    return runs
