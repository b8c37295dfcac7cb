"""The Go2 experiment's model against independent computations (Pinocchio, MuJoCo's own readings), and one ray."""

import numpy as np
import pytest

pytest.importorskip("mujoco")
pin = pytest.importorskip("pinocchio")

import mujoco  # noqa: E402

import poise  # noqa: E402
from poise.sim import robot_experiment as rx  # noqa: E402


@pytest.fixture(scope="module")
def four():
    return rx.robot_stance("go2", "standing", rx.GO2_PLATES)


@pytest.fixture(scope="module")
def tripod():
    return rx.robot_stance("go2", "standing", rx.GO2_PLATES, lift="RL_foot")


def _compiled(stance, **kw):
    model = mujoco.MjModel.from_xml_string(rx.build_robot_xml(stance, **kw))
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def test_locked_body_is_pinocchios_composite(four):
    """Mass, CoM and centroidal inertia equal Pinocchio's centerOfMass and ccrba at the locked q."""
    robot = poise.robots.load_robot("go2")
    model, data = robot.model, robot.model.createData()
    q = four.body.q
    com = pin.centerOfMass(model, data, q)
    pin.ccrba(model, data, q, np.zeros(model.nv))
    assert four.body.mass == pytest.approx(pin.computeTotalMass(model), rel=1e-12)
    np.testing.assert_allclose(four.body.com, com, atol=1e-12)
    np.testing.assert_allclose(four.body.inertia, data.Ig.inertia, atol=1e-12)


def test_mujoco_model_mass_com_inertia(four):
    """The compiled MJCF (no payload) carries the robot's mass, CoM and inertia tensor."""
    model, data = _compiled(four, payload_mass=0.0)
    b = model.body("robot").id
    assert model.body_subtreemass[b] == pytest.approx(four.body.mass, rel=1e-9)
    np.testing.assert_allclose(data.subtree_com[b], four.body.com, atol=1e-9)
    rot = data.ximat[b].reshape(3, 3)
    # (MuJoCo diagonalizes the full inertia; before 3.3 that leaves ~3e-8 kg m^2 on a 0.5 kg m^2 tensor)
    inertia = np.asarray(four.body.inertia)
    np.testing.assert_allclose(rot @ np.diag(model.body_inertia[b]) @ rot.T, inertia, rtol=0,
                               atol=1e-6 * np.abs(inertia).max())


def test_payload_puts_the_whole_com_where_asked(four):
    target = np.array([0.05, -0.04])
    model, data = _compiled(four, com_xy=target, payload_mass=5.0)
    b = model.body("robot").id
    assert model.body_subtreemass[b] == pytest.approx(four.body.mass + 5.0, rel=1e-9)
    np.testing.assert_allclose(data.subtree_com[b, :2], target, atol=1e-9)


def test_feet_are_the_urdf_meshes_and_touch_at_their_lowest_vertex(four):
    """MuJoCo's foot meshes (recentred by its compiler) sit where Pinocchio puts the URDF's meshes; each
    plate passes through the mesh's lowest point along its normal, and nothing of the mesh is below it."""
    model, data = _compiled(four)
    c = four.contacts
    for j in range(c.k):
        g = model.geom(f"foot{j}").id
        mid = model.geom_dataid[g]
        a, n = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
        world = model.mesh_vert[a : a + n] @ data.geom_xmat[g].reshape(3, 3).T + data.geom_xpos[g]
        ours = four.body.foot_vertices(j)
        assert len(world) == len(ours)
        nearest = np.linalg.norm(world[:, None] - ours[None], axis=2).min(axis=1)
        assert nearest.max() < 1e-6
        height = (world - c.points[j]) @ c.normals[j]
        assert height.min() == pytest.approx(0.0, abs=1e-6)
        # the foot is round, not a point: the mesh's vertices are 15-30 mm from the frame origin
        radius = np.linalg.norm(ours - four.body.foot_poses[j][:3, 3], axis=1)
        assert 0.015 < radius.min() < radius.max() < 0.03


def test_settled_contacts_read_back_from_mujoco(four):
    """After gravity is on, MuJoCo's own contacts (Contacts.from_mujoco) are the predicted stance's."""
    model, data = _compiled(four)
    for _ in range(400):
        mujoco.mj_step(model, data)
    seen = poise.Contacts.from_mujoco(model, data)
    assert seen.k == 4
    c = four.contacts
    for p, n in zip(c.points, c.normals):
        i = int(np.argmin(np.linalg.norm(seen.points - p, axis=1)))
        assert np.linalg.norm(seen.points[i] - p) < 2e-4  # soft penetration and a 2-3 mm faceted hull
        assert seen.normals[i] @ n > 1 - 1e-9
    np.testing.assert_allclose(np.sort(seen.mu), np.sort(c.mu))


def test_lifted_foot_is_off_and_moves_the_mass(four, tripod):
    assert tripod.feet == ("FL_foot", "FR_foot", "RR_foot")
    i = four.feet.index("RL_foot")
    rise = tripod.body.foot_poses[i][2, 3] - four.body.foot_poses[i][2, 3]
    assert rise == pytest.approx(0.06, abs=1e-6)
    assert not np.allclose(tripod.body.com, four.body.com)  # the leg's mass moved with it
    assert tripod.body.mass == pytest.approx(four.body.mass)


def test_numeric_crossing_labels_on_a_tip_over_edge():
    """High friction: the four-foot region is the support polygon and crossing an edge between two
    feet lifts the two others (computed from the hull, not from the labels)."""
    plates = {f: dict(v, mu=1.0) for f, v in rx.GO2_PLATES.items()}
    st = rx.robot_stance("go2", "standing", plates)
    reg = poise.region(st.contacts)
    hull = poise.contacts.support_polygon(st.contacts)
    start = reg.inner.mean(axis=0)
    xy = st.contacts.points[:, :2]
    for a in range(len(hull)):
        mid = 0.5 * (hull[a] + hull[(a + 1) % len(hull)])
        u = (mid - start) / np.linalg.norm(mid - start)
        pred = rx.predict_crossing(reg, start, u)
        on_edge = [int(np.argmin(np.linalg.norm(xy - hull[b], axis=1))) for b in (a, (a + 1) % len(hull))]
        assert pred["distance"] == pytest.approx(np.linalg.norm(mid - start), abs=1e-6)
        assert pred["motion"]["lift"] == sorted(set(range(4)) - set(on_edge))
        assert pred["motion"]["slide"] == []


def test_one_tipping_ray(tripod):
    """A tripod ray: at rest at 0.97, moving at 1.03, the critical CoM within the stated 1 mm, the foot
    off the edge lifting."""
    res = rx.robot_experiment(tripod, rays=1, first_angle=np.radians(30.0), refine_tol=5e-4)
    (ray,) = res.rays
    assert ray.predicted["type"] == "two-contact"
    assert ray.rest_inside.at_rest and ray.moved_outside.moved
    assert abs(ray.error) < 1e-3
    assert ray.match
    assert ray.onset.motion["lift"] and not ray.onset.motion["slide"]


def test_bad_inputs(four):
    with pytest.raises(poise.InputError, match="unknown simulation options"):
        rx.simulate_robot(four, [0.0, 0.0], gravity=3)
    with pytest.raises(poise.InputError, match="payload_mass"):
        rx.simulate_robot(four, [0.0, 0.0], payload_mass=0.0)
    with pytest.raises(poise.InputError, match="lift must be one of"):
        rx.robot_stance("go2", "standing", rx.GO2_PLATES, lift="nose")
    with pytest.raises(poise.InputError, match="rays"):
        rx.robot_experiment(four, rays=0)


def test_resting_forces_carry_the_weight_and_point_feet_sit_on_the_contacts(four):
    """At rest MuJoCo's contact forces sum to the weight (robot and payload); the point-foot control's
    spheres have their lowest points at the stance's contacts."""
    reg = poise.region(four.contacts)
    com = reg.inner.mean(axis=0)
    for feet in ("mesh", "point"):
        trial = rx.simulate_robot(four, com, feet=feet, watch_time=0.05)
        assert trial.at_rest
        weight = (four.body.mass + rx.SIM_DEFAULTS["payload_mass"]) * 9.81
        assert trial.weight == pytest.approx(weight, rel=1e-9)
        np.testing.assert_allclose(trial.forces.sum(axis=0), [0.0, 0.0, weight], atol=1e-3 * weight)
        assert np.nanmax(trial.friction_use) <= 1 + 1e-6
    model, data = _compiled(four, feet="point", point_radius=0.002)
    for j in range(four.contacts.k):
        g = model.geom(f"foot{j}").id
        assert model.geom_size[g, 0] == pytest.approx(0.002)
        bottom = data.geom_xpos[g] - 0.002 * four.contacts.normals[j]
        np.testing.assert_allclose(bottom, four.contacts.points[j], atol=1e-9)
    with pytest.raises(poise.InputError, match="feet must be"):
        rx.build_robot_xml(four, feet="ball")
