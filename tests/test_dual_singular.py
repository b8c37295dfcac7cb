"""The point tests' numpy route where ``A A^T`` is exactly singular in floating point.

Five contacts collinear up to the rounding of their coordinates, 912 km from the origin (fuzz.py's
stance 26 of seed 20261217, a 6 mm sliver): the balance rows' Gram matrix is singular to the last
bit, and numpy's batched solve raised ``LinAlgError`` out of ``poise.equilibrium`` for every CoM on
the numpy route (without numba, or with ``POISE_NUMBA=0``), where the compiled kernel starts from
``b``. Checked here: the start's rule problem by problem, no exception, and the answers against
Clarabel (the general route) and against the compiled kernel.
"""

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from _oracles import general_route_feasible

import poise
from poise import _dual
from poise.equilibrium import _plain, _rhs

POINTS = [[-411951.52612032584, -814092.0660342749, -5.605050573964072],
          [-411951.5262491227, -814092.0662587301, -5.605784084932951],
          [-411951.5285073802, -814092.0701942118, -5.618645086411584],
          [-411951.5272344486, -814092.0679758646, -5.611395614128403],
          [-411951.5248426418, -814092.0638076457, -5.597774035997184]]
NORMALS = [[0.5599761497659163, -0.35442489728073207, 0.7488722880978321],
           [-0.8850851045376095, -0.2831429519113114, 0.3693973829206124],
           [0.06114089828698197, -0.012150149279318175, 0.9980551910736957],
           [0.7069708170976958, -0.0048873358693707685, 0.7072258321924593],
           [0.6289761835672774, 0.46551520561385734, 0.6226431994709576]]
MU = [0.019824035606359387, 0.4465537241589765, 1.712217062926216, 0.02685374935015273, 0.07693637030625308]


def _sliver():
    return poise.Contacts(np.array(POINTS), np.array(NORMALS), np.array(MU))


def _coms(c, n=30, seed=3):
    """CoMs on the sliver's line (its contacts' positions and points between and beyond them) and
    CoMs off it by 1e-6 to 1e-3 of the stance size on both sides. The sliver is about 1e-10 m
    wide (the coordinates' rounding) and 6 mm long: on the line, feasibility is decided by
    rounding, and routes may differ there; 1e-6 of the size off it is 50 times that width, where
    every CoM is infeasible by far more than any route's tolerance. Returns ``(coms, off)``."""
    rng = np.random.default_rng(seed)
    xy = c.points[:, :2]
    a, b = xy[np.argmin(xy[:, 0])], xy[np.argmax(xy[:, 0])]
    along = a + rng.uniform(-0.2, 1.2, n)[:, None] * (b - a)
    side = np.array([-(b - a)[1], (b - a)[0]]) / np.linalg.norm(b - a)
    dist = c.scale * 10.0 ** rng.uniform(-6, -3, n) * rng.choice([-1.0, 1.0], n)
    coms = np.vstack([xy, along, along + dist[:, None] * side])
    off = np.arange(len(coms)) >= len(xy) + n
    return coms, off


def test_the_gram_matrix_is_singular_there():
    # the premise: numpy's solve refuses this stance's A A^T
    data = _plain(_sliver())
    a = data.a[0]
    with pytest.raises(np.linalg.LinAlgError):
        np.linalg.solve(a @ a.T, np.ones(6))


def test_least_norm_dual_is_solved_problem_by_problem():
    rng = np.random.default_rng(0)
    good = rng.normal(size=(4, 6, 9))
    bad = good[1].copy()
    bad[5] = 0.0  # a zero row: A A^T exactly singular
    a = np.stack([good[0], bad, good[2], good[3]])
    b = rng.normal(size=(4, 6))
    y = _dual.least_norm_dual(a, b)
    for j in (0, 2, 3):
        assert np.allclose(a[j] @ a[j].T @ y[j], b[j], rtol=0, atol=1e-10 * np.abs(b[j]).max())
    assert np.array_equal(y[1], b[1])  # the compiled kernel's start where singular
    # all regular: the batched solve itself
    assert np.array_equal(_dual.least_norm_dual(good, b), np.linalg.solve(good @ np.swapaxes(good, 1, 2),
                                                                           b[..., None])[..., 0])


def _has_numba():
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def test_numpy_point_tests_on_the_sliver_decide_and_agree_off_it():
    c = _sliver()
    coms, off = _coms(c)
    data = _plain(c)
    n = len(coms)
    b = _rhs((coms - data.center[:2]) / data.length)
    m = np.broadcast_to(c.mu, (n, c.k))
    which = np.zeros(n, dtype=np.int64)
    status, v, y = _dual.point_tests(data.a, which, b, m, compiled=False)  # (raised LinAlgError)
    assert set(np.unique(status)) <= {_dual.FEASIBLE, _dual.INFEASIBLE, _dual.UNKNOWN}
    # off the sliver: every CoM infeasible (Clarabel), and a decided answer says so, with a Farkas
    # certificate of its own (checked by _farkas on the same rows)
    assert not general_route_feasible(c, coms[off]).any()
    assert (status[off] != _dual.FEASIBLE).all()
    no = status == _dual.INFEASIBLE
    assert no[off].mean() > 0.5
    assert _dual._farkas(data.a[which[no]], b[no], y[no], m[no]).all()
    # feasible answers (on the line) balance the weight: eq. 1 in the normalized frame
    yes = status == _dual.FEASIBLE
    if yes.any():
        f = v[yes].reshape(int(yes.sum()), -1)
        assert np.abs(np.einsum("rj,nj->nr", data.a[0], f) - b[yes]).max() <= 1e-9
    if _has_numba():
        s2, _, _ = _dual.point_tests(data.a, which, b, m, compiled=True)
        assert (s2[off] != _dual.FEASIBLE).all()


def test_equilibrium_without_numba_answers_on_the_sliver():
    # the user's call, on the numpy route: no exception; off the sliver the answers are Clarabel's
    code = ("import numpy as np, poise, json, sys\n"
            "sys.path.insert(0, %r)\n"
            "import test_dual_singular as T\n"
            "c = T._sliver(); r = poise.equilibrium(c, T._coms(c)[0])\n"
            "print(json.dumps([bool(x) for x in r.feasible]))\n") % os.path.dirname(os.path.abspath(__file__))
    env = dict(os.environ, POISE_NUMBA="0")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr[-2000:]
    got = np.array(json.loads(out.stdout.strip().splitlines()[-1]))
    c = _sliver()
    coms, off = _coms(c)
    assert len(got) == len(coms)
    assert not got[off].any() and not general_route_feasible(c, coms[off]).any()
