"""The compiled front of the analytic route (issue 11: the per-stance fixed cost):
:func:`poise.boundary._kernels_linear._linear_front` computes the linear pieces and, in the same call,
the SSS end state at both ends of every two-contact segment. Those corner states are the ones the
separate corner kernel gives (bit for bit), the plain-float ones of ``assemble._corner_state_py``
(to round-off), and they solve the four SSS equations (eq. 9-14) at their normals."""

from __future__ import annotations

import numpy as np
import pytest

import poise
from poise.boundary import _kernels
from poise.boundary import assemble as A
from poise.boundary import sss as S
from poise.testing import random_tame_tripod, random_wide_tripod

needs_numba = pytest.mark.skipif(_kernels.kernel() is None, reason="needs numba (the 'fast' extra)")


def _geometry(c):
    x0 = c.points.mean(axis=0)
    return S.Geometry((c.points - x0) / c.scale, c.normals, c.tangent_s, c.tangent_t, c.mu)


def _order(c):
    P = c.points
    turn = (P[1, 0] - P[0, 0]) * (P[2, 1] - P[0, 1]) - (P[1, 1] - P[0, 1]) * (P[2, 0] - P[0, 0])
    return [0, 1, 2] if turn > 0 else [0, 2, 1]


@needs_numba
def test_front_corner_states_are_the_corner_kernels_and_solve_the_sss_equations():
    assert _kernels.front_kernel() is not None
    rng = np.random.default_rng(1121)
    cs = [random_tame_tripod(rng) for _ in range(50)] + [random_wide_tripod(rng) for _ in range(50)]
    cs.append(poise.scene("paper-experiment"))
    n_corner = n_none = 0
    for c in cs:
        geom = _geometry(c)
        lin, _ = A._linear_pieces(geom, _order(c))
        for p in lin:
            if p.kind != "two-contact":
                assert p.corners is None
                continue
            assert p.corners is not None
            alone = A._Linear(p.kind, p.i, p.j, p.k, p.theta, p.points, p.forces, p.dual)  # (no corners: the kernel)
            for end in (0, 1):
                a = A._corner_state(geom, p, end)
                b = A._corner_state(geom, alone, end)
                ref = A._corner_state_py(geom, p, end)
                assert (a is None) == (b is None) == (ref is None)
                if a is None:
                    n_none += 1
                    continue
                n_corner += 1
                for x, y in zip(a, b):
                    np.testing.assert_array_equal(x, y)
                assert np.allclose(a[0], ref[0], rtol=0, atol=1e-12)
                assert np.allclose(a[1], ref[1], rtol=1e-10, atol=1e-10)
                assert a[2] == pytest.approx(ref[2], abs=1e-12)
                # independently: the dual state solves the SSS equations at that normal
                assert np.abs(S._eval(geom, np.array([a[2]]), np.asarray(a[1])[None, :])[0]).max() <= 1e-8
    assert n_corner > 30 and n_none > 10


@needs_numba
def test_compiled_tame_margins_are_the_plain_float_ones_and_the_librarys():
    """``_kernels_linear._tame_margins3`` (compiled) gives ``assemble._tame_margins3``'s margins
    bit for bit, and both are ``Contacts.tame_margins`` (Definition 2, the library's general
    definition) to round-off; collinear contacts give none."""
    from poise.contacts import Contacts

    fast = _kernels.margins_kernel()
    assert fast is not None
    rng = np.random.default_rng(1122)
    cs = [random_tame_tripod(rng) for _ in range(40)] + [random_wide_tripod(rng) for _ in range(40)]
    for _ in range(20):  # steep normals: some margins negative
        n = rng.normal(size=(3, 3))
        n[:, 2] = np.abs(n[:, 2])
        cs.append(Contacts(rng.normal(size=(3, 3)), n, mu=rng.uniform(0.1, 1.0, 3)))
    signs = set()
    for c in cs:
        out = np.empty(3)
        assert fast(c.points, c.normals, c.mu, out)
        ref = A._tame_margins3(c.points, c.normals, c.mu)
        assert out.tolist() == ref
        np.testing.assert_allclose(out, c.tame_margins, rtol=0, atol=1e-12)
        signs |= {bool(m > 0) for m in ref}
    assert signs == {True, False}
    line = Contacts([[0, 0, 0], [1, 1, 0], [2, 2, 0]], [[0, 0, 1]] * 3, mu=0.5)
    assert not fast(line.points, line.normals, line.mu, np.empty(3))
    assert A._tame_margins3(line.points, line.normals, line.mu) is None
