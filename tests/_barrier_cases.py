"""Shared cases of the barrier kernel's tests (tests/test_barrier_kernel.py,
tests/test_barrier_shared_start.py): the module's functions by their compiled names, to run them as
Python, and the support programs of wide stances."""

import numpy as np

from poise import _barrier_kernel as bk
from poise._oracle import _oracle
from poise.testing import random_wide_stance

#: The compiled helpers' names in poise._barrier_kernel and their Python functions (monkeypatched in
#: to run the module as Python: the oracle the compiled code must stay in step with).
PY_FUNCS = {"_objj": bk._objective, "_solve_nj": bk._solve_n, "_dgj": bk._dual_g, "_bvj": bk._barrier_value,
            "_fsj": bk._feasible, "_sysj": bk._system, "_recj": bk._recover, "_bj": bk._barrier,
            "_p1j": bk._phase1, "_lsj": bk._line_min, "_t0j": bk._start_weight,
            "_solve_2j": bk._solve_2, "_frcj": bk._forces}


def wide_newtons(seed: int):
    """The batched Newton solvers (their per-contact blocks) of wide stances: k = 4, 8, 12, three
    each, from ``numpy.random.default_rng([seed, k, i])`` (stances without one are skipped)."""
    for k in (4, 8, 12):
        for i in range(3):
            nw = _oracle(random_wide_stance(np.random.default_rng([seed, k, i]), k), "exact", 16).newton
            if nw is not None:
                yield nw


def c_rows(nw, theta: float) -> np.ndarray:
    """The support program's objective rows ``c`` (k, 3) for the direction of angle ``theta`` [rad]."""
    d = np.array([np.cos(theta), np.sin(theta)])
    return np.ascontiguousarray(np.tensordot(d, nw.psi_blocks, axes=([0], [1])))
