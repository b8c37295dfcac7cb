"""Audit (round 2): the URDF adapter's arguments (needs Pinocchio; example-robot-data for go2)."""

import numpy as np
import pytest

import poise

pin = pytest.importorskip("pinocchio")
from poise import robots  # noqa: E402

ONE_LINK = "<robot name='massless'><link name='a'/></robot>"


@pytest.mark.parametrize("max_offset", [float("nan"), -0.01, "far"])
def test_max_offset_must_be_a_length_or_none(max_offset):
    # NaN compared False with every offset and let any foot through; a negative bound was reported
    # as a foot "more than max_offset = -1 m" from the ground
    from poise.terrain import HeightMap

    try:
        robots.load_robot("go2")
    except poise.PoiseError as exc:
        pytest.skip(f"go2 not available: {exc}")
    hm = HeightMap(np.zeros((40, 40)), 0.05, origin=(-1, -1))
    with pytest.raises(poise.InputError, match="max_offset"):
        robots.stance("go2", "standing", ["FL_foot", "FR_foot", "RL_foot", "RR_foot"], hm, mu=0.6, max_offset=max_offset)


def test_a_massless_robot_is_refused_instead_of_a_nan_centre_of_mass(tmp_path):
    # Pinocchio's centre of mass of a robot without inertia is NaN: the stance came back with com NaN
    urdf = tmp_path / "massless.urdf"
    urdf.write_text(ONE_LINK)
    with pytest.raises(poise.InputError, match="mass"):
        robots.stance(str(urdf), np.array([0, 0, 0, 0, 0, 0, 1.0]), ["a"], mu=0.5)
