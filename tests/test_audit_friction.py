"""Audit: the friction query (poise.required_friction) against poise.equilibrium."""

import numpy as np

import poise
from poise import _dual, friction
from poise.equilibrium import _plain, _rhs

# Nine nearly collinear contacts of a 2 mm stance (a seeded draw of the audit's generator): the
# contacts are not collinear to Contacts' test, but with unbounded friction the linear program
# "is any friction enough" is too ill-conditioned for HiGHS to decide at this CoM.
SLIVER_POINTS = [[-0.03676139053633479, 0.01977068613247363, 2.9016018795628524e-05], [-0.036119373336209196, 0.01895084658334558, -3.5331973467781728e-06], [-0.036697619556870044, 0.01968925221211057, 2.5782938952934808e-05], [-0.03655654961118185, 0.01950910950441703, 1.8630929161910687e-05], [-0.03531630566043818, 0.017925349683450626, -4.424743343865043e-05], [-0.03613790290724161, 0.018974508362408164, -2.5937849617064285e-06], [-0.03514026308442987, 0.017700547812712557, -5.3172497714383533e-05], [-0.035273917356917185, 0.017871220907795922, -4.639645168014658e-05], [-0.03657660912996152, 0.019534724986537872, 1.9647905979520602e-05]]
SLIVER_NORMALS = [[-0.0450382978184875, -0.5273874997076236, 0.8484303017229844], [0.2044543710163769, 0.18527099546687933, 0.9611831606988386], [-0.47844092297239443, 0.7926212685707615, 0.377949477886397], [0.0, -0.0, 1.0], [-0.14237716001057937, -0.3120450019290446, 0.9393384166946567], [0.0, -0.0, 1.0], [-0.002772721052879735, 0.018432490993973503, 0.9998262625545101], [0.0, -0.0, 1.0], [0.35240756391057, 0.634520733912317, 0.68788977833225]]
SLIVER_MU = [0.21431495679462612, 0.12026913137884697, 1.7979553433141275, 1.3779395410663224, 0.07498019017030777, 4.500514115081324, 0.013457974230564941, 2.8518245120347654, 0.01830293780753716]
SLIVER_COM = [-0.036400204408555556, 0.020219746138973354]


def _sliver() -> poise.Contacts:
    return poise.Contacts(SLIVER_POINTS, SLIVER_NORMALS, SLIVER_MU)


def test_undecided_linear_program_is_not_a_frictionless_witness():
    c = _sliver()
    com = np.array(SLIVER_COM)
    # independent facts: the point test says infeasible, and a Farkas certificate at zero friction
    # proves that friction factors below its bound do not suffice
    assert not bool(poise.equilibrium(c, com).feasible)
    data = _plain(c)
    b = _rhs((com[None] - data.center[:2]) / data.length)
    status, _v, y = _dual.point_tests(data.a[0][None], np.zeros(1, dtype=np.int64), b, np.zeros((1, c.k)))
    assert status[0] == _dual.INFEASIBLE
    certified_lower = float(friction._certificate_bound(data.a[0], y, c.mu)[0])
    assert certified_lower > 0
    lo, hi = poise.required_friction(c, com, bounds=True)
    assert lo >= certified_lower and hi >= lo
    assert (hi <= 1) == bool(poise.equilibrium(c, com).feasible)
    if np.isfinite(hi):  # a finite upper end is a witness's: the scaled friction must suffice
        # (to the conic solver's accuracy: on this 2 mm sliver, with internal forces of 30 times the
        # weight, its answers at s * mu are not monotone in s, and hi itself differs by 3 % between
        # the compiled and the numpy point-test routes; seen feasible from hi (1 + 0.1) on)
        assert bool(poise.equilibrium(c.with_mu(c.mu * hi * 1.5), com).feasible)
