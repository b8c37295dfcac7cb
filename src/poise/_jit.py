"""The optional numba compiler, shared by the compiled kernels (private).

``POISE_NUMBA=0`` (or ``false``, ``no``, ``off``) keeps every route on numpy. A kernel is compiled
with numba's on-disk cache first and without it if that fails (an unwritable or stale cache); if
both fail, or numba is missing or unusable with this numpy, the caller's numpy route is used.

**When the kernels are loaded** (start-up, issue 11). Importing numba takes 0.3-0.5 s and
compiling the kernels of a fresh install takes several seconds each -- far more than one point
test (about 1 ms on the numpy route) or one numeric region. So no user call waits for a compile:

- the hot paths ask :func:`lazy`, which keeps them on numpy until the process has used
  :data:`LOAD_AFTER_S` of CPU time since its first request (a one-off command never imports
  numba);
- then, when a marker file says a previous process compiled the kernels of :data:`KERNEL_MODULES`
  (same sources, numba, numpy and Python), each is loaded from numba's cache when first needed (a
  fraction of a second);
- otherwise one detached background process (``python -m poise._kernel_build``) compiles and caches them
  all and leaves the marker, while this process carries on with numpy and looks again after every
  further :data:`LOAD_AFTER_S`. Where no marker can be written (no writable cache directory), the
  kernels are compiled in the foreground, as before.

A module's ``kernel()`` (and :func:`load_all`, public as :func:`poise.load_kernels`) loads or
compiles at once: tests, benchmarks and batch workers call it to use the compiled route from the
first call. The analytic boundary's kernel (:mod:`poise.boundary._kernels`) follows the same policy
with its own budget (analytic work time) and marker.

numba's cache goes to the package's ``__pycache__`` where that is writable, else to numba's
user-wide cache directory (``~/.cache/numba``, or ``NUMBA_CACHE_DIR``); poise's markers go to
``POISE_CACHE_DIR``, else ``$XDG_CACHE_HOME/poise``, else ``~/.cache/poise``.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

#: CPU seconds a process spends after its first request for a compiled kernel before loading one pays.
LOAD_AFTER_S = 0.2
#: Seconds after which a background compile that left no marker is presumed dead (and retried).
STALE_LOCK_S = 600.0
#: The modules whose kernels :func:`lazy` loads (each has ``_STATE`` and ``kernel()``; the margin
#: module also ``hausdorff_kernel()``).
KERNEL_MODULES = ("poise._dual_kernel", "poise._margin_kernel", "poise._newton_kernel", "poise._hull_kernel",
                  "poise._coarse_kernel", "poise._barrier_kernel", "poise._polygon_kernel",
                  "poise._post_kernel", "poise._start_kernel")

_LAZY = {"t0": None, "next": LOAD_AFTER_S, "ready": False}


def numba_disabled() -> bool:
    """Whether ``POISE_NUMBA`` asks for numpy only."""
    return os.environ.get("POISE_NUMBA", "1").strip().lower() in ("0", "false", "no", "off")


def numba_installed() -> bool:
    """Whether numba can be found (without importing it)."""
    return importlib.util.find_spec("numba") is not None


def compile_kernel(build):
    """``build(numba, cache)`` (compiles and warms up a kernel, returns it) with the cache, then
    without it; ``None`` when numba is disabled, missing, or both attempts fail."""
    if numba_disabled():
        return None
    try:
        import numba
    except Exception:  # not installed, or not for this numpy: the numpy route is used
        return None
    purge_stale_cache("kernels", _sources())
    for cache in (True, False):
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                return build(numba, cache)
        except Exception:
            continue
    return None


# -- when to load (see the module's docstring) ----------------------------------------------------


def cache_dir() -> Path:
    """Where poise leaves its markers: ``POISE_CACHE_DIR``, else ``$XDG_CACHE_HOME/poise``, else
    ``~/.cache/poise``."""
    env = os.environ.get("POISE_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "poise"


def sources_key(sources) -> str:
    """A key of the bytes of the files ``sources`` and the numba, numpy and Python versions."""
    import numpy as np

    try:
        from importlib.metadata import version

        nb = version("numba")
    except Exception:
        nb = "?"
    key = hashlib.sha1()
    for src in sources:
        key.update(Path(src).read_bytes())
    key.update(f"{nb} {np.__version__} {sys.version}".encode())
    return key.hexdigest()[:16]


#: The groups of kernel sources :func:`purge_stale_cache` has checked in this process.
_PURGE_CHECKED: set = set()


def purge_stale_cache(group: str, sources) -> int:
    """Delete numba's cached kernels of the files ``sources`` where any of them changed since they
    were cached; once per process and group. Returns how many cache files were deleted.

    numba keys a cached function by the stamp of its own file only: a kernel that calls a compiled
    function of another file (the coarse kernel calls the Newton kernel's, the analytic kernel its
    levels' and linear pieces') keeps the callee it was compiled with after that file changes (a
    ``git pull`` or an edit in a source checkout; ``pip install`` rewrites every file). So the
    key of all of a group's sources (:func:`sources_key`) is kept next to numba's cache files, in
    ``__pycache__/poise-<group>.key``; where it differs, the group's ``.nbi`` / ``.nbc`` files are
    deleted before anything is compiled, and every kernel of the group is compiled from the
    current sources. (Where ``__pycache__`` cannot be written numba caches in its user-wide
    directory, which this does not reach.)

    Parameters
    ----------
    group : str
        Name of the group of kernel modules (``"kernels"``: :data:`KERNEL_MODULES`; ``"boundary"``:
        the analytic boundary's).
    sources : sequence of str or Path
        The group's source files.
    """
    if group in _PURGE_CHECKED:
        return 0
    _PURGE_CHECKED.add(group)
    paths = [Path(src) for src in sources]
    try:
        key = sources_key(paths)
    except OSError:
        return 0
    stamp = paths[0].parent / "__pycache__" / f"poise-{group}.key"
    try:
        if stamp.read_text().strip() == key:
            return 0
    except OSError:
        pass
    gone = 0
    for p in paths:
        for f in (p.parent / "__pycache__").glob(p.stem + ".*.nb[ic]"):
            try:
                f.unlink()
                gone += 1
            except OSError:
                pass
    try:
        stamp.parent.mkdir(exist_ok=True)
        stamp.write_text(key + "\n")
    except OSError:
        pass
    return gone


def marker_path(prefix: str, sources) -> Path | None:
    """``<cache dir>/<prefix>-<key>.ready``, keyed by the bytes of the files ``sources`` and the
    numba, numpy and Python versions; ``None`` where the directory cannot be made or written."""
    key = sources_key(sources)
    d = cache_dir()
    try:
        d.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None
    if not os.access(d, os.W_OK):
        return None
    return d / f"{prefix}-{key}.ready"


def spawn_background(marker: Path, module: str) -> bool:
    """Start ``python -m <module> <marker>`` detached, unless one is already running (a fresh lock
    file next to the marker). Returns whether the compile is under way."""
    lock = marker.with_suffix(".lock")
    try:
        if lock.exists() and time.time() - lock.stat().st_mtime < STALE_LOCK_S:
            return True
        lock.write_text(str(os.getpid()))
        src = str(Path(__file__).resolve().parents[1])  # the directory holding the poise package
        env = dict(os.environ)
        env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        subprocess.Popen(
            [sys.executable, "-m", module, str(marker)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            close_fds=True,
            start_new_session=True,
            env=env,
        )
        return True
    except OSError:
        return False


def background_main(marker, compile_all) -> int:
    """The body of a background compile: ``compile_all()`` (true if it compiled), then the marker
    ``marker`` (a path, or ``None``) is left and its lock removed."""
    marker = Path(marker) if marker else None
    ok = False
    try:
        ok = bool(compile_all())
        if ok and marker is not None:
            marker.write_text("compiled\n")
    finally:
        if marker is not None:
            try:
                marker.with_suffix(".lock").unlink()
            except OSError:
                pass
    return 0 if ok else 1


#: Modules whose names the kernels of :data:`KERNEL_MODULES` take at compile time (constants,
#: helpers): a change there is a change of the compiled code too (:func:`purge_stale_cache`).
KERNEL_INPUTS = ("poise._polygon", "poise._oracle")


def _sources():
    return [importlib.util.find_spec(m).origin for m in KERNEL_MODULES + KERNEL_INPUTS]


def _marker():
    return marker_path("kernels", _sources())


def ready() -> bool:
    """Whether the hot paths may load their compiled kernels now (see the module's docstring)."""
    if _LAZY["ready"]:
        return True
    now = time.process_time()
    if _LAZY["t0"] is None:
        _LAZY["t0"] = now
    spent = now - _LAZY["t0"]
    if spent < _LAZY["next"]:
        return False
    _LAZY["next"] = spent + LOAD_AFTER_S
    if numba_disabled() or not numba_installed():
        _LAZY["ready"] = True  # (each kernel() then returns None at once)
        return True
    marker = _marker()
    if marker is None or marker.exists() or not spawn_background(marker, "poise._kernel_build"):
        _LAZY["ready"] = True  # cached (or nowhere to leave a marker: compile here)
    return _LAZY["ready"]


def load_once(state: dict, compile_fn, key: str = "kernel"):
    """``state[key]``, set by ``compile_fn()`` the first time (a module's ``kernel()``: load or
    compile now)."""
    if not state["tried"]:
        state["tried"] = True
        state[key] = compile_fn()
    return state[key]


def lazy(state: dict, load, key: str = "kernel"):
    """For the hot paths: ``state[key]`` if ``load()`` (a module's ``kernel()``) ran already, else
    ``load()`` once :func:`ready`, else ``None`` (the numpy route)."""
    if state["tried"]:
        return state[key]
    return load() if ready() else None


def load_all() -> bool:
    """Load (from numba's cache) or compile every kernel of :data:`KERNEL_MODULES` now, and leave
    the marker; true if all of them are compiled."""
    ok = True
    for name in KERNEL_MODULES:
        mod = importlib.import_module(name)
        ok &= mod.kernel() is not None
        if hasattr(mod, "hausdorff_kernel"):
            ok &= mod.hausdorff_kernel() is not None
    _LAZY["ready"] = True
    if ok:
        _exercise()
        try:
            m = _marker()
            if m is not None:
                m.write_text("compiled\n")
        except OSError:
            pass
    return ok


def _exercise() -> None:
    """Run the hot paths once on small built-in stances, so that numba compiles (and caches) the
    argument types they really pass (read-only arrays, the batch shapes), not only the warm-up's:
    a later process then loads every signature it needs from the cache."""
    import numpy as np

    from . import scenes
    from .api import region
    from .batch import hausdorff_nested
    from .equilibrium import equilibrium

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            tri = scenes.scene("paper-experiment")
            equilibrium(tri, [0.0, 0.0])
            grid = np.stack(np.meshgrid(np.linspace(-0.3, 0.3, 8), np.linspace(-0.3, 0.3, 8)), -1).reshape(-1, 2)
            equilibrium(tri, grid)
            quad = scenes.scene("quadruped-rough")
            equilibrium(quad, [0.0, 0.0])
            equilibrium(quad, grid)
            r = region(quad, method="numeric", tol=1e-4)
            r.margin(grid)
            hausdorff_nested(r.inner, r.outer)
    except Exception:  # (a warm-up only: whatever fails here fails again, with its message, in use)
        pass
