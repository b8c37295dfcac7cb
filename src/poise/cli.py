"""The ``poise`` command line.

Subcommands are modules of :mod:`poise.commands`, each with ``NAME``, ``HELP``,
``add_arguments(parser)`` and ``run(args) -> int``. Exit status: 0 on success, 2 on bad input
(one clear line on stderr, no traceback), 1 on any other failure.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
import warnings

from . import __version__
from .errors import InputError, MissingExtraError, PoiseError, PoiseWarning

__all__ = ["main", "build_parser"]


def _commands():
    from . import commands

    mods = []
    for info in pkgutil.iter_modules(commands.__path__):
        if info.name.startswith("_"):
            continue
        mods.append(importlib.import_module(f"{commands.__name__}.{info.name}"))
    order = {"region": 0, "check": 1, "scenes": 2, "figure": 3, "view": 4, "experiment": 5, "stance": 6, "batch": 7}
    return sorted(mods, key=lambda m: (order.get(m.NAME, 99), m.NAME))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="poise",
        description="Where may the center of mass be, for this stance on this frictional, uneven terrain, "
        "so that the robot can stand still?",
    )
    parser.add_argument("--version", action="version", version=f"poise {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for mod in _commands():
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def _stdout_failed() -> bool:
    """Whether stdout cannot take more output; if so, it is pointed at the null device so that the
    interpreter's final flush does not fail again."""
    import os

    try:
        sys.stdout.flush()
        return False
    except OSError:
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            os.close(devnull)
        except (OSError, ValueError, AttributeError):
            pass
        return True


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help(sys.stderr)
        return 2
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", PoiseWarning)
            code = int(args._run(args) or 0)
        for w in caught:
            if issubclass(w.category, PoiseWarning):
                print(f"poise {args.command}: warning: {w.message}", file=sys.stderr)
            else:
                warnings.showwarning(w.message, w.category, w.filename, w.lineno)
        return code
    except (InputError, MissingExtraError) as exc:
        print(f"poise {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except PoiseError as exc:
        print(f"poise {args.command}: failed: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"poise {args.command}: interrupted", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return 1
    except OSError as exc:  # the environment, not a bug: a full disk or stdout, a place that cannot be written
        where = f"{str(exc.filename)!r}: " if exc.filename else ("stdout: " if _stdout_failed() else "")
        print(f"poise {args.command}: failed: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except Exception as exc:  # a bug: say so in one line, keep the details for a report
        print(
            f"poise {args.command}: internal error: {type(exc).__name__}: {exc} "
            "(please report it with the scene; run with POISE_DEBUG=1 for the traceback)",
            file=sys.stderr,
        )
        import os

        if os.environ.get("POISE_DEBUG"):
            raise
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
