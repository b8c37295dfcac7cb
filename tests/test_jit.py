"""When the compiled kernels are loaded (poise._jit): no user call waits for a compile.

Each check runs in a fresh interpreter with its own marker directory, since the test session
itself loads every kernel up front (conftest)."""


import pytest
from _subprocess import run_module, run_py

from poise import _jit

needs_numba = pytest.mark.skipif(_jit.numba_disabled() or not _jit.numba_installed(), reason="numba missing or disabled")


_STUB_SPAWN = (
    "from poise import _jit\n"
    "spawned = []\n"
    "_jit.spawn_background = lambda marker, module: spawned.append((marker.name, module)) or True\n"
)


def test_short_work_stays_on_numpy_and_never_imports_numba(tmp_path):
    """A one-off command (a few point tests, a numeric region, a margin query) stays on the numpy
    routes: numba is not imported and no background compile starts."""
    code = (
        "import sys, numpy as np, poise\n"
        "from poise import _dual_kernel, _newton_kernel\n"
        "c = poise.scene('paper-experiment')\n"
        "poise.equilibrium(c, [0.0, 0.0]); poise.equilibrium(c, np.zeros((50, 2)))\n"
        "r = poise.region(poise.scene('quadruped-rough'), tol=1e-2)\n"
        "r.margin(np.zeros((5, 2)))\n"
        "import time; from poise import _jit\n"
        "print(_dual_kernel._STATE['tried'], _newton_kernel._STATE['tried'], 'numba' in sys.modules,\n"
        "      time.process_time() - _jit._LAZY['t0'])\n"
    )
    *flags, spent = run_py(code, tmp_path).split()
    assert flags == ["False", "False", "False"]  # whatever the machine: the call never waits for numba
    locks = list((tmp_path / "cache").glob("*.lock")) if (tmp_path / "cache").exists() else []
    if float(spent) < _jit.LOAD_AFTER_S:
        # (the work took less CPU than the threshold from its first request on: no background
        # compile ever started; on a slow or loaded machine the same work may pass the threshold,
        # and then one background compile may start, as designed)
        assert not locks
    else:
        assert len(locks) <= 1


@needs_numba
def test_enough_work_starts_one_background_compile_then_loads_from_the_marked_cache(tmp_path):
    """Past LOAD_AFTER_S without a marker: one background compile is started (stubbed here) and the
    call still answers on numpy; once the marker is there, the next look loads the kernel."""
    code = _STUB_SPAWN + (
        "import numpy as np, poise\n"
        "from poise import _dual_kernel\n"
        "c = poise.scene('paper-experiment')\n"
        "_jit._LAZY['next'] = 0.0\n"
        "a = poise.equilibrium(c, np.zeros((40, 2)))\n"
        "print(len(spawned), spawned[0][1], _dual_kernel._STATE['tried'], bool(a.feasible.all()))\n"
        "_jit._marker().write_text('compiled')\n"
        "_jit._LAZY['next'] = 0.0\n"
        "b = poise.equilibrium(c, np.zeros((40, 2)))\n"
        "print(_dual_kernel._STATE['kernel'] is not None, bool((a.feasible == b.feasible).all()))\n"
    )
    assert run_py(code, tmp_path).split() == ["1", "poise._kernel_build", "False", "True", "True", "True"]


@needs_numba
def test_without_a_writable_marker_directory_the_kernel_is_compiled_here(tmp_path):
    blocker = tmp_path / "not-a-dir"
    blocker.write_text("")
    code = _STUB_SPAWN + (
        "import numpy as np, poise\n"
        "from poise import _dual_kernel\n"
        "_jit._LAZY['next'] = 0.0\n"
        "poise.equilibrium(poise.scene('paper-experiment'), np.zeros((40, 2)))\n"
        "print(len(spawned), _dual_kernel._STATE['kernel'] is not None)\n"
    )
    assert run_py(code, tmp_path, POISE_CACHE_DIR=str(blocker / "sub")).split() == ["0", "True"]


def test_poise_numba_0_is_respected_when_work_accumulates(tmp_path):
    code = _STUB_SPAWN + (
        "import sys, numpy as np, poise\n"
        "from poise import _dual_kernel\n"
        "_jit._LAZY['next'] = 0.0\n"
        "poise.equilibrium(poise.scene('paper-experiment'), np.zeros((40, 2)))\n"
        "print(len(spawned), _dual_kernel._STATE['kernel'] is None, 'numba' in sys.modules)\n"
    )
    assert run_py(code, tmp_path, POISE_NUMBA="0").split() == ["0", "True", "False"]


@needs_numba
def test_background_entry_point_compiles_every_kernel_and_leaves_the_marker(tmp_path):
    marker = tmp_path / "kernels-test.ready"
    marker.with_suffix(".lock").write_text("1")
    run_module("poise._kernel_build", marker)
    assert marker.read_text().strip() == "compiled"
    assert not marker.with_suffix(".lock").exists()


@needs_numba
def test_load_kernels_loads_every_kernel(tmp_path):
    code = (
        "import poise\n"
        "from poise import _dual_kernel, _hull_kernel, _margin_kernel, _newton_kernel\n"
        "from poise.boundary import _kernels\n"
        "ok = poise.load_kernels()\n"
        "mods = (_dual_kernel, _hull_kernel, _margin_kernel, _newton_kernel)\n"
        "print(ok, all(m._STATE['kernel'] is not None for m in mods), _kernels.active() is not None,\n"
        "      _margin_kernel._HAUSDORFF['kernel'] is not None)\n"
    )
    assert run_py(code, tmp_path).split() == ["True", "True", "True", "True"]
