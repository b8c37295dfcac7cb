"""How fast this machine is, measured in the same run as a benchmark (so figures can be compared across
machines by ratio, not by absolute time).

    python benchmarks/machine.py          # prints the three figures

Three fixed workloads, each the median of several short batches (wall time, ``time.perf_counter``):

- ``python_loop_ns``: one iteration of ``for i in range(n): s += i`` (the interpreter's speed; the
  numeric region's glue and every numpy route are interpreter-bound);
- ``numpy_call_ns``: one ``a + a`` on a 3-vector (numpy's per-call floor, which bounds the numpy-only
  analytic route);
- ``clarabel_solve_ms``: building and solving, with Clarabel's own API, one fixed second-order cone
  program of the size of a tripod's support problem (9 force variables, 6 balance rows, three
  3-dimensional cones): the cost of one conic solve, the unit the numeric region's speed is usually
  quoted in.

The workloads do not depend on poise, so a change to poise never moves them.
"""

from __future__ import annotations

import statistics
import time

import numpy as np


def _median_batches(fn, batches: int = 7) -> float:
    return statistics.median(fn() for _ in range(batches))


def _python_loop_ns(n: int = 200_000) -> float:
    def one():
        t = time.perf_counter()
        s = 0
        for i in range(n):
            s += i
        return (time.perf_counter() - t) / n * 1e9

    return _median_batches(one)


def _numpy_call_ns(n: int = 20_000) -> float:
    a = np.ones(3)

    def one():
        t = time.perf_counter()
        for _ in range(n):
            a + a
        return (time.perf_counter() - t) / n * 1e9

    return _median_batches(one)


def _clarabel_problem():
    """A fixed tripod-sized support problem: max ``d . x`` over forces in three Lorentz cones balancing
    a unit weight, written in force variables as Clarabel's standard form ``min q.x, A x + s = b``."""
    import scipy.sparse as sp

    rng = np.random.default_rng(0)
    feet = rng.uniform(-1, 1, (3, 3)) * [1, 1, 0.2]
    # force balance (3 rows) and the torque rows about the origin (3 rows) with a free CoM height term
    rows = np.zeros((6, 9))
    for i in range(3):
        rows[0:3, 3 * i : 3 * i + 3] = np.eye(3)
        px, py, pz = feet[i]
        rows[3:6, 3 * i : 3 * i + 3] = [[0, -pz, py], [pz, 0, -px], [-py, px, 0]]
    b_eq = np.array([0, 0, 1.0, 0.3, -0.2, 0])
    mu = 0.6
    # each force f in the cone mu f_z >= |f_xy|:  s = (mu f_z, f_x, f_y) in SOC(3)
    cone_rows = np.zeros((9, 9))
    for i in range(3):
        cone_rows[3 * i, 3 * i + 2] = -mu
        cone_rows[3 * i + 1, 3 * i] = -1.0
        cone_rows[3 * i + 2, 3 * i + 1] = -1.0
    A = sp.csc_matrix(np.vstack([rows, cone_rows]))
    b = np.concatenate([b_eq, np.zeros(9)])
    q = rng.uniform(-1, 1, 9)
    return sp.csc_matrix((9, 9)), q, A, b


def _clarabel_solve_ms(n: int = 20) -> float | None:
    try:
        import clarabel
    except ImportError:
        return None
    P, q, A, b = _clarabel_problem()
    cones = [clarabel.ZeroConeT(6)] + [clarabel.SecondOrderConeT(3)] * 3
    settings = clarabel.DefaultSettings()
    settings.verbose = False

    def one():
        t = time.perf_counter()
        for _ in range(n):
            clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
        return (time.perf_counter() - t) / n * 1e3

    return _median_batches(one, batches=5)


def machine_speed() -> dict:
    """The three figures (see the module's docstring), rounded for the reports."""
    clar = _clarabel_solve_ms()
    return {
        "python_loop_ns": round(_python_loop_ns(), 1),
        "numpy_call_ns": round(_numpy_call_ns(), 1),
        "clarabel_solve_ms": None if clar is None else round(clar, 4),
    }


def describe(speed: dict) -> str:
    """One markdown sentence for a results file."""
    clar = speed.get("clarabel_solve_ms")
    return (
        f"Machine speed in this run (`benchmarks/machine.py`): a Python loop iteration "
        f"{speed['python_loop_ns']:.0f} ns, a numpy 3-vector add {speed['numpy_call_ns']:.0f} ns"
        + (f", one Clarabel solve of a tripod-sized cone program {clar:.3f} ms." if clar is not None else ".")
    )


if __name__ == "__main__":
    print(describe(machine_speed()))
