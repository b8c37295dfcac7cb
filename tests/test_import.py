"""``import poise`` stays light: no optional extra and no scipy until a computation needs them."""

import json
import subprocess
import sys

HEAVY = ("scipy", "numba", "mujoco", "pinocchio", "dask", "distributed", "pyarrow", "matplotlib", "plotly",
         "trimesh", "clarabel", "highspy", "tqdm")


def test_import_poise_loads_no_heavy_package():
    code = ("import json, sys, poise; "
            "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    loaded = set(json.loads(out))
    assert not loaded & set(HEAVY), f"import poise loaded {sorted(loaded & set(HEAVY))}"


def _loaded_after(call: str) -> set:
    code = (f"import json, sys, poise; {call}; "
            "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    return set(json.loads(out))


def test_first_computation_loads_what_it_needs():
    # the paper's tripod needs conic solves at tol 1e-3 (its closed-form start does not close it)
    loaded = _loaded_after("r = poise.region(poise.scene('paper-experiment'), method='numeric', tol=1e-3); "
                           "assert r.n_solves > 0")
    assert {"clarabel", "scipy"} <= loaded


def test_a_region_the_closed_form_start_closes_needs_no_conic_solver():
    # flat ground: every support-polygon edge is certified in closed form, so Clarabel is not imported
    loaded = _loaded_after("r = poise.region(poise.scene('flat-tripod'), method='numeric', tol=1e-3); "
                           "assert r.n_solves == 0 and r.status == 'bounded'")
    assert "clarabel" not in loaded


def test_the_command_line_job_loads_no_scipy():
    # `poise region paper-experiment` (the quickstart) builds the scene and its analytic region: with
    # no conic program, nothing needs scipy (its import alone would cost 0.2-0.4 s of every call)
    loaded = _loaded_after("r = poise.region(poise.scene('paper-experiment')); "
                           "assert r.method == 'analytic' and r.n_solves == 0")
    assert "scipy" not in loaded and "clarabel" not in loaded
