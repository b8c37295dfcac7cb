"""Arguments and output shared by several subcommands (private)."""

from __future__ import annotations

import math


def add_scene_arguments(parser) -> None:
    parser.add_argument("scene", metavar="SCENE", help="a built-in scene name (see `poise scenes`) or a .json/.yaml scene file")
    parser.add_argument("--mu", type=float, default=None, metavar="MU",
                        help="override every contact's friction coefficient (e.g. 0.26 for paper-experiment)")


def load(args):
    from .. import scene
    from ..errors import InputError

    if args.mu is not None and not (math.isfinite(args.mu) and args.mu > 0):
        raise InputError(f"--mu must be a positive number, got {args.mu!r}")
    return scene(args.scene, mu=args.mu)


def scene_path(args):
    """The scene argument if it names a file (so outputs never overwrite it)."""
    from pathlib import Path

    p = Path(args.scene)
    return p if p.exists() else None


def fmt_xy(p, unit: float = 1000.0) -> str:
    return f"({p[0] * unit:8.2f}, {p[1] * unit:8.2f})"


def add_load_arguments(parser) -> None:
    """``--acceleration AX AY AZ --com-height H`` (poise.loads): the effective gravity g - a."""
    parser.add_argument("--acceleration", nargs=3, type=float, default=None, metavar=("AX", "AY", "AZ"),
                        help="the CoM's acceleration [m/s^2] (world frame, z up); the contacts must supply m (a - g)")
    parser.add_argument("--com-height", type=float, default=None, metavar="H",
                        help="the CoM's height [m, world z]; required when the acceleration has a horizontal part")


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
