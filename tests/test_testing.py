"""The random stances of :mod:`poise.testing`: the wide distribution of issue 11."""

import numpy as np
import pytest
from scipy import stats

from poise.errors import InputError
from poise.testing import WIDE, random_wide_stance, random_wide_tripod


def _side(c):
    return float(c.name.split("s=")[1].split()[0])


@pytest.fixture(scope="module")
def hexapods():
    rng = np.random.default_rng(123)
    return [random_wide_stance(rng, 6) for _ in range(300)]


def test_same_seed_same_stance_and_different_seeds_differ():
    a = random_wide_stance(np.random.default_rng(5), 8)
    b = random_wide_stance(np.random.default_rng(5), 8)
    c = random_wide_stance(np.random.default_rng(6), 8)
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.normals, b.normals)
    np.testing.assert_array_equal(a.mu, b.mu)
    assert not np.array_equal(a.points, c.points)
    t1 = random_wide_tripod(np.random.default_rng([3, 7]))
    t2 = random_wide_tripod(np.random.default_rng([3, 7]))
    np.testing.assert_array_equal(t1.points, t2.points)


def test_friction_is_uniform_in_its_range(hexapods):
    mu = np.concatenate([c.mu for c in hexapods])
    lo, hi = WIDE["mu_range"]
    assert mu.min() >= lo and mu.max() <= hi
    assert stats.kstest(mu, stats.uniform(lo, hi - lo).cdf).pvalue > 1e-3


def test_normals_are_uniform_on_the_45_degree_cap(hexapods):
    n = np.concatenate([c.normals for c in hexapods])
    cz = n[:, 2]
    c45 = np.cos(WIDE["max_tilt"])
    assert cz.min() >= c45 - 1e-12
    # uniform by area on the cap: cos(tilt) uniform on [cos 45, 1], azimuth uniform
    assert stats.kstest(cz, stats.uniform(c45, 1 - c45).cdf).pvalue > 1e-3
    az = np.arctan2(n[:, 1], n[:, 0])
    assert stats.kstest(az, stats.uniform(-np.pi, 2 * np.pi).cdf).pvalue > 1e-3


def test_feet_fill_a_log_uniform_square_within_3_m(hexapods):
    s = np.array([_side(c) for c in hexapods])
    lo, hi = WIDE["side_range"]
    assert s.min() >= lo and s.max() <= hi
    assert stats.kstest(np.log(s), stats.uniform(np.log(lo), np.log(hi / lo)).cdf).pvalue > 1e-3
    for c, si in zip(hexapods, s * (1 + 1e-8)):  # (the name keeps 9 digits of the side)
        p = c.points
        assert np.ptp(p[:, 0]) <= si and np.ptp(p[:, 1]) <= si
        assert p[:, 2].min() >= 0 and p[:, 2].max() <= si / 2
        # the square's centre is within max_offset of the origin: so is the feet's bounding-box centre
        # up to half the square's diagonal
        centre = 0.5 * (p[:, :2].max(0) + p[:, :2].min(0))
        assert np.linalg.norm(centre) <= WIDE["max_offset"] + si / np.sqrt(2)
    # far stances occur: some are more than 2 m away
    assert max(np.linalg.norm(c.points[:, :2].mean(0)) for c in hexapods) > 2.0


def test_never_all_quasi_flat_and_tripods_are_tame():
    rng = np.random.default_rng(99)
    for _ in range(50):
        c = random_wide_tripod(rng)
        assert c.k == 3 and c.is_tame
        assert not c.quasi_flat.all()
    nt = random_wide_tripod(rng, tame=False)
    assert nt.is_tame is False
    for k in (4, 12):
        c = random_wide_stance(rng, k)
        assert c.k == k and not c.quasi_flat.all()


def test_bad_arguments_are_input_errors():
    rng = np.random.default_rng(0)
    with pytest.raises(InputError, match="k must be"):
        random_wide_stance(rng, 2)
    with pytest.raises(InputError, match="side_range"):
        random_wide_stance(rng, 4, side_range=(1.0, 0.5))
    with pytest.raises(InputError, match="mu_range"):
        random_wide_stance(rng, 4, mu_range=(0.0, 0.5))
