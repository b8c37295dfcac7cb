"""numba's cache misses changes in a kernel's callees' files: poise._jit.purge_stale_cache deletes a
group's cached kernels when any of the group's sources changed (a key kept in ``__pycache__``)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from poise import _jit


@pytest.fixture
def tree(tmp_path, monkeypatch):
    monkeypatch.setattr(_jit, "_PURGE_CHECKED", set())
    (tmp_path / "__pycache__").mkdir()
    for name in ("a", "b", "c"):
        (tmp_path / f"{name}.py").write_text(f"x = {name!r}\n")
    return tmp_path


def _caches(d: Path):
    """numba-style cache files of a.py and b.py (index and data), one of c.py, and bytecode."""
    pc = d / "__pycache__"
    files = [pc / "a.f-12.py311.nbi", pc / "a.f-12.py311.1.nbc", pc / "b.g-3.py311.nbi",
             pc / "b.g-3.py311.2.nbc"]
    keep = [pc / "c.h-7.py311.nbi", pc / "a.cpython-311.pyc", pc / "ab.f-1.py311.nbi"]
    for f in files + keep:
        f.write_bytes(b"cached")
    return files, keep


def test_changed_sources_purge_their_groups_cache_once(tree, monkeypatch):
    src = [tree / "a.py", tree / "b.py"]
    files, keep = _caches(tree)
    # first sight of this group here: no key yet, so nothing cached can be trusted
    assert _jit.purge_stale_cache("g", src) == len(files)
    assert not any(f.exists() for f in files) and all(f.exists() for f in keep)
    stamp = tree / "__pycache__" / "poise-g.key"
    assert stamp.read_text().strip() == _jit.sources_key(src)
    # once per process and group
    files, keep = _caches(tree)
    assert _jit.purge_stale_cache("g", src) == 0 and all(f.exists() for f in files)
    # a new process, the same sources: the cache is kept
    monkeypatch.setattr(_jit, "_PURGE_CHECKED", set())
    assert _jit.purge_stale_cache("g", src) == 0 and all(f.exists() for f in files + keep)
    # a new process after one source changed (the callee's file): every file of the group goes
    monkeypatch.setattr(_jit, "_PURGE_CHECKED", set())
    (tree / "b.py").write_text("x = 'changed'\n")
    assert _jit.purge_stale_cache("g", src) == len(files)
    assert not any(f.exists() for f in files) and all(f.exists() for f in keep)
    assert stamp.read_text().strip() == _jit.sources_key(src) != ""


def test_sources_that_cannot_be_read_purge_nothing(tree):
    src = [tree / "a.py", tree / "missing.py"]  # (a source that cannot be read: no key, no purge)
    files, keep = _caches(tree)
    assert _jit.purge_stale_cache("h", src) == 0 and all(f.exists() for f in files + keep)


def test_the_hot_paths_kernels_check_their_group_before_they_compile(monkeypatch):
    # every kernel of KERNEL_MODULES compiles through compile_kernel, which asks for the check
    # with all of the group's sources (and the modules they take constants from)
    pytest.importorskip("numba")
    monkeypatch.setenv("POISE_NUMBA", "1")  # (the suite may run with POISE_NUMBA=0: this is about compiling)
    seen = []
    monkeypatch.setattr(_jit, "purge_stale_cache", lambda group, sources: seen.append((group, list(sources))) or 0)
    assert _jit.compile_kernel(lambda numba, cache: "built") == "built"
    groups = dict(seen)
    assert set(groups["kernels"]) == set(_jit._sources())
    names = {Path(s).stem for s in groups["kernels"]}
    assert {m.rsplit(".", 1)[1] for m in _jit.KERNEL_MODULES} <= names


def test_the_analytic_kernel_checks_its_group_before_it_compiles():
    # in a process of its own (a failed compile resets the module's kernels): the check is asked
    # for with the four files the kernel is compiled from, before numba's first compile
    pytest.importorskip("numba")
    code = ("import json, numba\n"
            "from poise import _jit\n"
            "from poise.boundary import _kernels\n"
            "calls = []\n"
            "_jit.purge_stale_cache = lambda group, sources: calls.append((group, sorted(sources))) or 0\n"
            "def refuse(*a, **kw):\n"
            "    calls.append(('njit', []))\n"
            "    raise RuntimeError('no compile in this test')\n"
            "numba.njit = refuse\n"
            "assert _kernels._compile() is None\n"
            "print(json.dumps(calls))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=dict(os.environ, POISE_NUMBA="1"))
    assert out.returncode == 0, out.stderr[-2000:]
    calls = json.loads(out.stdout.strip().splitlines()[-1])
    assert calls[0][0] == "boundary" and calls[1][0] == "njit"
    assert {Path(s).stem for s in calls[0][1]} == {"_kernels", "_kernels_levels", "_kernels_linear", "_kernels_empty"}


CALLEE = "import numba\n\n\n@numba.njit(cache=True)\ndef g():\n    return {}\n"
CALLER = "import numba\nfrom stale_b import g\n\n\n@numba.njit(cache=True)\ndef f():\n    return g() + 10\n"


def test_a_callers_cached_kernel_follows_its_callees_new_source(tmp_path):
    # the case this is for: f (file a) calls the compiled g (file b) and is cached with it; after
    # g's file changes, numba alone may load f's cached copy with the old g; with the check first,
    # f is compiled again and calls the new g
    pytest.importorskip("numba")
    (tmp_path / "stale_a.py").write_text(CALLER)
    (tmp_path / "stale_b.py").write_text(CALLEE.format(1))
    code = ("import sys; sys.path.insert(0, %r)\n"
            "from poise import _jit\n"
            "_jit.purge_stale_cache('t', [%r, %r])\n"
            "import stale_a; print(stale_a.f())\n") % (str(tmp_path), str(tmp_path / "stale_a.py"),
                                                       str(tmp_path / "stale_b.py"))

    def run():
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        assert out.returncode == 0, out.stderr[-2000:]
        return int(out.stdout.strip().splitlines()[-1])

    assert run() == 11
    assert any((tmp_path / "__pycache__").glob("stale_a.f-*.nbi"))  # f is cached
    (tmp_path / "stale_b.py").write_text(CALLEE.format(2))
    assert run() == 12
