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


def test_first_computation_loads_what_it_needs():
    code = ("import json, sys, poise; poise.region(poise.scene('flat-tripod'), method='numeric', tol=1e-3); "
            "print(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert {"clarabel", "scipy"} <= set(json.loads(out))
