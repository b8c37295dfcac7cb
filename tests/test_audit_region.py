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


# Five nearly collinear contacts, 0.31 m, 1.9 km from the origin (a seeded draw of the audit's
# generator): poise.equilibrium raised SolverError on its region's inner vertices.
FAR_LINE_POINTS = [[-1768.2518679616564, -780.039497702112, -0.06876831911840615], [-1768.3319145168582, -780.105539755754, -0.03658673908892217], [-1768.549139419491, -780.2847613495891, 0.05074633485216791], [-1768.3249435732112, -780.0997888289401, -0.03938891132742562], [-1768.2374522061787, -780.0276035468747, -0.07456253120929697]]
FAR_LINE_NORMALS = [[0.8464479241959693, 0.37396817463651216, 0.37904315847060166], [0.0, 0.0, 1.0], [0.2816473067040894, 0.6379935565491159, 0.7166861352280666], [0.08964723822028861, -0.05172175798282625, 0.9946296961335113], [0.17065239087958392, 0.11571020762448289, 0.9785136224593813]]
FAR_LINE_MU = [4.167071605562142, 0.6311372736439085, 0.9094700232465445, 0.33118502478971334, 0.015487443214498846]

# Ten contacts, 6.8 m (a seeded draw): 15 of the region's inner vertices, whose witness forces
# balance to 5e-15, are rejected by poise.equilibrium (all accepted 1e-9 of the size inside).
TEN_POINTS = [[-1.8411950176819403, 1.3917011402054953, 0.5473705000291239], [1.0312450148519383, 3.1743374949183796, -2.6492756423467525], [-2.8112202399324357, -3.0353035822591683, -3.4002742932067576], [0.27480073788260606, -2.6834525066509114, 2.465891023905571], [-3.8324001052883365, -1.0066335465595055, -0.21511388382613372], [-2.2756617810965034, -1.15675995142067, -2.225382417598373], [-1.7514462336414414, 3.426847056251309, -0.6649018363105327], [-0.916256514058824, 0.8924892786223105, 1.3177024407467997], [1.2866723858818363, -3.3334832030412036, 0.6574997409882184], [1.89395386145566, 2.3727717304398843, 0.710737664244432]]
TEN_NORMALS = [[-0.09327357648041505, 0.941981978869333, 0.3224437802407848], [-0.001553950275325768, -0.008483221622276214, 0.9999628094031544], [-0.0, -0.0, 1.0], [-0.30420662888171374, -0.7333118278339432, 0.6080395464961671], [-0.0, -0.0, 1.0], [-0.07791025303942518, -0.14005382305211014, 0.9870739177588581], [0.35536255114971094, 0.7915833635726578, 0.49710485388433556], [-0.40023993709749683, 0.3836423238770645, 0.8322418879643091], [-0.8019798278995416, 0.3962806135638823, 0.446978781325976], [-0.5491021180827844, 0.5323616718168831, 0.6442654067209671]]
TEN_MU = [0.8169939743984957, 0.042000243548337986, 0.024444440185991873, 1.0501666359443704, 0.6380829840025304, 0.14416459689006256, 0.02339541747587811, 0.6183900666870735, 1.057080529633238, 0.027699778957733085]


def _quiet_region(c):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", poise.PoiseWarning)
        return poise.region(c)


def test_point_test_decides_the_inner_vertices_of_a_far_line_stance():
    # a far, nearly collinear stance (an uncertified region): the point test raised SolverError
    # ("status failed even after a retry") on its inner vertices. It now decides every one and
    # accepts nearly all (3-4 of 604-608, depending on the route, are left rejected where the conic
    # solvers find no answer near them, although the region's own witnesses balance them)
    c = poise.Contacts(FAR_LINE_POINTS, FAR_LINE_NORMALS, FAR_LINE_MU)
    r = _quiet_region(c)
    ok = np.asarray(poise.equilibrium(c, r.inner).feasible)
    assert ok.mean() >= 0.95, f"{(~ok).sum()} of {len(ok)} rejected"


def test_point_test_accepts_the_inner_vertices_of_a_ten_contact_stance():
    # inner vertices whose own witness forces balance to 5e-15 were rejected (boundary witnesses
    # answered by Clarabel to 1e-9 only: fixed by the witness polish)
    from poise.equilibrium import _residuals

    c = poise.Contacts(TEN_POINTS, TEN_NORMALS, TEN_MU)
    r = _quiet_region(c)
    for v in r.vertices:  # independent: the witnesses balance and lie in their cones
        res = _residuals(c, v.forces, v.xy, 1.0)
        assert max(res["force"], res["torque"] / c.scale, res["cone"]) <= 1e-12
    assert np.asarray(poise.equilibrium(c, r.vertices.xy).feasible).all()
