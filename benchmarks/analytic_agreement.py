"""Agreement of the analytic boundary (issue 3) with the certified numerical region, as figures.

    python benchmarks/analytic_agreement.py        # the tests' 300 seeded arrangements, about a minute

Runs the same sweep and the same comparison as ``tests/test_boundary_assemble.py`` (240 random tame
tripods, 20 nearly collinear, 20 with a mu at a quasi-flat threshold, 20 at the tame limit) and
prints what the tests only assert: the largest equilibrium residual (eq. 1) and cone violation at
analytic points, the largest Hausdorff distance as a fraction of its bound (the numerical gap plus
the sampling tolerance), and the numerical labels checked against the piece types.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))

from test_boundary_assemble import NUM_TOL, SWEEP, compare_to_numeric  # noqa: E402

import poise  # noqa: E402
from poise.boundary import _kernels, analytic_region  # noqa: E402
from poise.errors import SolverError  # noqa: E402


def _residuals(c, r):
    """Largest force and torque residual (relative: unit weight, stance size) and cone excess."""
    worst_f = worst_t = worst_cone = 0.0
    for p in r.pieces:
        f = p.forces
        worst_f = max(worst_f, float(np.abs(f.sum(axis=1) - [0, 0, 1.0]).max()))
        tau = np.cross(c.points[None], f).sum(axis=1)
        want = np.column_stack([p.points[:, 1], -p.points[:, 0], np.zeros(len(p.points))])
        worst_t = max(worst_t, float(np.abs(tau - want).max()) / c.scale)
        fn = np.einsum("pij,ij->pi", f, c.normals)
        ft = np.linalg.norm(f - fn[..., None] * c.normals, axis=-1)
        worst_cone = max(worst_cone, float(np.maximum(ft - c.mu * fn, -fn).max()))
    return worst_f, worst_t, worst_cone


def main() -> int:
    t0 = time.perf_counter()
    kinds: dict[str, int] = {}
    worst = {"force": 0.0, "torque": 0.0, "cone": 0.0, "hausdorff/bound": 0.0}
    checked = bad = skipped = points = 0
    for kind, c in SWEEP:
        kinds[kind] = kinds.get(kind, 0) + 1
        ra = analytic_region(c, tol=1e-7)
        rf, rt, rc = _residuals(c, ra)
        worst["force"] = max(worst["force"], rf)
        worst["torque"] = max(worst["torque"], rt)
        worst["cone"] = max(worst["cone"], rc)
        points += sum(len(p.points) for p in ra.pieces or ())
        try:
            rn = poise.region(c, method="numeric", tol=NUM_TOL)
        except SolverError:
            skipped += 1
            continue
        haus, bound, n_checked, n_bad = compare_to_numeric(c, ra, rn, tol=1e-7)
        if bound > 0:
            worst["hausdorff/bound"] = max(worst["hausdorff/bound"], haus / bound)
        checked += n_checked
        bad += n_bad
    route = "numba kernel" if _kernels.kernel() is not None else "numpy only"
    print(f"{len(SWEEP)} arrangements {kinds}, analytic route: {route}")
    print(f"analytic boundary points: {points}")
    print(f"largest force residual (eq. 1, unit weight): {worst['force']:.2e}")
    print(f"largest torque residual (eq. 1, / stance size): {worst['torque']:.2e}")
    print(f"largest cone excess (|f_t| - mu f_n, or -f_n): {worst['cone']:.2e}")
    print(f"largest Hausdorff distance / its bound: {worst['hausdorff/bound']:.3f}")
    print(f"numerical labels checked against piece types: {checked}, mismatches: {bad}")
    print(f"numerical regions the conic solver could not certify (skipped): {skipped}")
    print(f"({time.perf_counter() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
