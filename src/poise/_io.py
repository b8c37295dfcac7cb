"""Writing outputs safely (private): never over a file the user did not ask to replace."""

from __future__ import annotations

import os
import stat
import sys
import tempfile
from pathlib import Path

from .errors import InputError


def check_output_path(path, *, force: bool = False, inputs=()) -> Path:
    """Validate an output path before any work is done.

    Refuses to write over one of the command's input files (whatever ``force`` says), over an
    existing file unless ``force``, or into a folder that does not exist.
    """
    out = Path(path)
    for inp in inputs:
        try:
            if inp is not None and Path(inp).exists() and out.exists() and out.resolve() == Path(inp).resolve():
                raise InputError(f"refusing to write the output over the input file {str(inp)!r}; choose another name")
        except OSError:
            pass
    if out.is_dir():
        raise InputError(f"{str(out)!r} is a folder; give a file name")
    if out.exists() and not force and not _is_stream(out):
        raise InputError(f"{str(out)!r} already exists; choose another name or pass --force to replace it")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise InputError(f"folder {str(parent)!r} does not exist; create it first")
    return out


PICTURE_SUFFIXES = (".png", ".svg", ".pdf")


def check_outputs(outputs: dict, *, force: bool, inputs=()) -> None:
    """Check every output path of a command before any work: each one new (or ``force``), none
    over an input, no two the same, pictures with a known suffix. ``outputs`` maps option names
    (``"--json"``) to paths; ``None`` and ``"-"`` (stdout) are skipped."""
    seen: dict = {}
    for option, path in outputs.items():
        if path in (None, "-"):
            continue
        if option in ("--plot", "--out") and Path(path).suffix.lower() not in PICTURE_SUFFIXES:
            raise InputError(f"{option} {path}: a picture must end in {', '.join(PICTURE_SUFFIXES)}")
        key = str(Path(path).resolve())
        if key in seen:
            raise InputError(f"{seen[key]} and {option} name the same file {str(path)!r}; give two names")
        seen[key] = option
        check_output_path(path, force=force, inputs=inputs)


def _is_stream(path: Path) -> bool:
    """Whether ``path`` exists and is not a regular file or a folder: a FIFO, a device
    (``/dev/stdout``, ``/dev/null``) or a socket. Writing goes into it; nothing stored is replaced."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return False
    return not (stat.S_ISREG(mode) or stat.S_ISDIR(mode))


def _cannot_write(path, exc: OSError) -> InputError:
    return InputError(f"cannot write {str(path)!r}: {exc.strerror or exc}; choose another place")


def write_text_atomic(path, text: str) -> None:
    """Write a whole file or nothing: a temporary file in the same folder, then a rename.

    A FIFO or a device that exists (``/dev/stdout``, a named pipe) is written into directly: a
    rename would replace it by a regular file. A place where nothing can be written raises
    :class:`poise.InputError` naming the path.
    """
    out = Path(path)
    if _is_stream(out):
        try:
            with open(out, "w") as fh:
                fh.write(text)
        except OSError as exc:
            raise _cannot_write(out, exc) from None
        return
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent if str(out.parent) else ".")
    except OSError as exc:
        raise _cannot_write(out, exc) from None
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        # mkstemp creates the file private (0600); give it the permissions a plain open() would
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, out)
    except BaseException as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise _cannot_write(out, exc) from None
        raise


def emit_json(text: str, target, *, force: bool = False, inputs=()) -> None:
    """Write JSON to stdout (``target == "-"``) or to a file."""
    if target == "-":
        sys.stdout.write(text + "\n")
        sys.stdout.flush()
        return
    check_output_path(target, force=force, inputs=inputs)
    write_text_atomic(target, text + "\n")


class Progress:
    """One updating line on stderr while a long computation runs (only on a terminal)."""

    def __init__(self, label: str):
        self.label = label
        self.active = sys.stderr.isatty()
        self.shown = False

    def show(self, text: str) -> None:
        if self.active:
            sys.stderr.write(f"\r{self.label}: {text}      ")
            sys.stderr.flush()
            self.shown = True

    def __call__(self, n_solves: int, gap: float) -> None:
        self.show(f"{n_solves} support queries, gap {gap:.2e}")

    def done(self) -> None:
        if self.shown:
            sys.stderr.write("\r" + " " * 88 + "\r")
            sys.stderr.flush()
