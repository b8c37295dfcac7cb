"""The per-stance set-up of the numeric region (force model, exact oracle, Newton blocks, the
rounding-collinear pre-test) against independent computations: explicit per-contact sums of
forces and moments, the SVD's distance to the best-fit line, the program's own rows."""

import numpy as np
import pytest

import poise
from poise._conic import ForceModel, soc_rows
from poise._oracle import _ExactOracle
from poise._region_build import _clearly_off_a_line
from poise.testing import random_stance, random_wide_stance


def _stances():
    out = []
    for k in (2, 3, 4, 6, 9, 12):
        for i in range(4):
            out.append(random_wide_stance(np.random.default_rng([11, k, i]), k) if k >= 3
                       else random_stance(np.random.default_rng([11, k, i]), k))
    c = out[5]
    # the extended models: soft fingers and force limits (the general code's branch)
    out.append(poise.Contacts(c.points, c.normals, c.mu, torsional=0.02))
    out.append(poise.Contacts(c.points, c.normals, c.mu, max_normal_force=0.8))
    # far from the origin, tiny and huge
    out.append(poise.Contacts(c.points + 1e5, c.normals, c.mu))
    out.append(poise.Contacts(c.points * 1e-4, c.normals, c.mu))
    out.append(poise.Contacts(c.points * 1e4, c.normals, c.mu))
    return out


STANCES = _stances()


@pytest.mark.parametrize("c", STANCES, ids=range(len(STANCES)))
def test_force_model_rows_are_sums_of_forces_and_moments(c):
    """For random decision variables: ``to_force`` gives each contact's world force
    ``s a + t b + n c`` (the contact's own frame), ``force_rows`` their sum, ``torque_rows`` the sum
    of the moments ``p_i x f_i`` about the centroid (normalized positions; plus ``tau_i n_i`` for
    soft fingers), ``psi`` eq. 5's ``(-tau_y, tau_x)``; computed here contact by contact."""
    m = ForceModel(c, "exact")
    rng = np.random.default_rng(3)
    p = (c.points - c.points.mean(axis=0)) / c.scale
    for _ in range(3):
        v = rng.normal(size=m.nvar)
        f = [v[3 * i] * c.tangent_s[i] + v[3 * i + 1] * c.tangent_t[i] + v[3 * i + 2] * c.normals[i]
             for i in range(c.k)]
        tau = sum(np.cross(p[i], f[i]) for i in range(c.k))
        for j, i in enumerate(m.soft):
            tau = tau + v[3 * c.k + j] * m.soft_length[j] * c.normals[i]
        np.testing.assert_allclose((m.to_force @ v).reshape(c.k, 3), f, atol=1e-13)
        np.testing.assert_allclose(m.force_rows @ v, sum(f), atol=1e-13)
        np.testing.assert_allclose(m.torque_rows @ v, tau, atol=1e-12)
        np.testing.assert_allclose(m.psi @ v, [-tau[1], tau[0]], atol=1e-12)
    assert m.to_force.flags.c_contiguous and m.force_rows.flags.c_contiguous


@pytest.mark.parametrize("c", STANCES, ids=range(len(STANCES)))
def test_exact_oracle_rows_built_when_asked(c):
    """The program's rows, built when first asked, are the balance rows, then the cone rows of
    :func:`soc_rows`, then the limit rows; their count was known before (the multipliers' width)."""
    box = np.array([c.points[:, :2].min(axis=0) - 1, c.points[:, :2].max(axis=0) + 1])
    for o in (_ExactOracle(c), _ExactOracle(c, box=box)):
        assert o._ab is None
        n_rows = o._n_rows
        m = o.model
        assert o.a.shape == (n_rows, m.nvar) and o.b.shape == (n_rows,)
        np.testing.assert_array_equal(o.a[: o.m], m.balance)
        np.testing.assert_array_equal(o.a[o.m : o.m + o._n_soc], soc_rows(m))
        np.testing.assert_array_equal(o.b[: o.m], m.target)
        if len(m.limited):
            np.testing.assert_array_equal(o.a[-len(m.limited):], m.limit_rows)
        assert len(o._cones) == 1 + c.k + (o.box is not None) + (len(m.limited) > 0)


@pytest.mark.parametrize("c", [s for s in STANCES if s.point_contact_model and s.k >= 3], ids=str)
def test_newton_blocks_are_the_rows_columns(c):
    o = _ExactOracle(c)
    nw, m = o.newton, o.model
    for i in range(c.k):
        np.testing.assert_array_equal(nw.bal_blocks[i], m.balance[:, 3 * i : 3 * i + 3])
        np.testing.assert_array_equal(nw.psi_blocks[i], m.psi[:, 3 * i : 3 * i + 3])
    assert nw.bal_blocks.flags.c_contiguous and nw.psi_blocks.flags.c_contiguous


def _svd_off(rel):
    _, _, vt = np.linalg.svd(rel, full_matrices=False)
    return float(np.linalg.norm(rel - np.outer(rel @ vt[0], vt[0]), axis=1).max())


def test_clearly_off_a_line_agrees_with_the_svd():
    """Whenever the closed-form test says the points are farther than ``dist`` from their best-fit
    line, the SVD's farthest point is; and it does say so for points well off any line (else the
    warning's SVD would always run)."""
    rng = np.random.default_rng(8)
    said = 0
    for trial in range(600):
        k = int(rng.integers(3, 13))
        direction = rng.normal(size=3)
        off = 10.0 ** rng.uniform(-17, 0)
        pts = np.outer(rng.normal(size=k), direction) * 10.0 ** rng.uniform(-3, 3) + off * rng.normal(size=(k, 3))
        pts = pts + rng.choice([0.0, 1e5]) * rng.normal(size=3)
        rel = pts - pts.mean(axis=0)
        dist = 10.0 ** rng.uniform(-15, -6)
        if _clearly_off_a_line(rel, dist):
            said += 1
            assert _svd_off(rel) > dist, trial
    assert said > 100
    assert not _clearly_off_a_line(np.zeros((4, 3)), 1e-12)
    line = np.outer(np.arange(5.0) - 2.0, [1.0, 2.0, 3.0])
    assert not _clearly_off_a_line(line, 1e-12)
