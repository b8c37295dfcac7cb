"""Audit: the numeric region's polygons against the exact point test (poise.equilibrium)."""

import warnings

import numpy as np
import pytest

import poise

# Eleven nearly collinear contacts along a 75 m line (a seeded draw of the audit's generator): the
# forces have no a-priori bound (Region.certified is False) and the gap stalls at 0.12.
LINE_POINTS = [[12.163418060702009, -30.46668090465228, -7.348219020677451], [-4.847141883805584, 12.141021753960649, 2.9282771597898445], [-2.597441854240063, 6.5060192500746155, 1.569178300608988], [-13.23929487961699, 33.16151547824602, 7.998182501315285], [-2.117295796279204, 5.303359539516366, 1.2791102924379512], [3.4866568075380755, -8.733306526516266, -2.1063748395976973], [11.538382200437846, -28.901103995285688, -6.970619514587921], [11.239033742630319, -28.151301762506492, -6.789775678722494], [-4.579958574027932, 11.471786830852666, 2.7668653236496366], [12.968206683089, -32.48249907357492, -7.834411589137336], [-8.285168426448715, 20.752520501193484, 5.005273278132333]]
LINE_NORMALS = [[0.17879909633242308, -0.7934830914824813, 0.5817348766251795], [-0.6868898455029546, 0.6808737119110919, 0.2541521760153527], [-0.45424309145304104, 0.6997873329704191, 0.5513264935420137], [0.1107324795098221, 0.9062375864438874, 0.40800950344074643], [-0.9372920022327014, -0.03007606736670533, 0.3472450614801703], [-0.8278807984936377, -0.18501513266947597, 0.5295118357211981], [-0.9340252804244892, 0.03345447655729516, 0.3556368562540049], [0.0, 0.0, 1.0], [-0.05893284889483584, -0.011227968912231356, 0.9981988038638618], [0.30836615448936755, -0.535628167371241, 0.7861378893578183], [-0.02631747052499435, -0.009828272845088125, 0.9996053200128783]]
LINE_MU = [0.21096714597322236, 0.4111273197137536, 0.931345503876735, 0.26077092241628214, 0.3308440038890349, 0.21247602827474438, 0.4575359636189803, 0.04673991418496068, 0.3100895060031548, 0.6527574755876847, 0.03279500210407767]


@pytest.mark.xfail(strict=True, reason="projection (not the audit's files): an uncertified region's outer polygon "
                   "excludes CoMs that poise.equilibrium accepts, up to 1e-3 of the stance size beyond it "
                   "(documented accuracy of uncertified lines: about 1e-10)")
def test_uncertified_outer_polygon_contains_what_the_point_test_accepts():
    c = poise.Contacts(LINE_POINTS, LINE_NORMALS, LINE_MU)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", poise.PoiseWarning)
        r = poise.region(c)
    assert r.status == "bounded"
    centre = r.inner.mean(axis=0)
    push = (r.outer - centre) / np.linalg.norm(r.outer - centre, axis=1, keepdims=True)
    beyond = r.outer + push * 1e-4 * c.scale  # every such point is outside the outer polygon
    assert not np.asarray(poise.equilibrium(c, beyond).feasible).any()
