"""Arguments and output shared by several subcommands (private)."""

from __future__ import annotations

import math

from ..api import check_tol as _check_tol


def check_tol(tol) -> None:
    """Refuse a ``--tol`` that is not a finite number of at least :data:`poise.api.MIN_TOL`."""
    _check_tol(tol, "--tol")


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
