"""Contacts.from_mujoco and com_from_mujoco against hand-built MuJoCo scenes whose contacts are known."""

import numpy as np
import pytest

import poise
from poise.errors import InputError

mujoco = pytest.importorskip("mujoco")

HX, HY, HZ = 0.2, 0.1, 0.05
DEPTH = 1e-4  # how far the box is pressed into the ground: MuJoCo reports a contact only on touch


def _rot_x(angle):
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _quat_x(angle):
    return f"{np.cos(angle / 2)} {np.sin(angle / 2)} 0 0"


def _box_on_ground(tilt=0.0, *, ground="plane", box_first=False, condim=3, box_mu=0.7, ground_mu=0.3):
    """A free box resting (pressed DEPTH deep) on a ground tilted by ``tilt`` about x."""
    r = _rot_x(tilt)
    centre = r @ np.array([0.0, 0.0, HZ - DEPTH])
    ground_geom = (
        f'<geom name="ground" type="plane" size="2 2 0.1" quat="{_quat_x(tilt)}" friction="{ground_mu} 0.005 0.0001" condim="{condim}"/>'
        if ground == "plane"
        # a static body (no joint: welded to the world), so that its place in the file sets the geom order
        else f'<body name="terrain" pos="{" ".join(map(str, r @ [0, 0, -0.1]))}" quat="{_quat_x(tilt)}">'
        f'<geom name="ground" type="box" size="1 1 0.1" friction="{ground_mu} 0.005 0.0001" condim="{condim}"/></body>'
    )
    box = (
        f'<body name="box" pos="{" ".join(map(str, centre))}" quat="{_quat_x(tilt)}"><freejoint/>'
        f'<geom name="boxgeom" type="box" size="{HX} {HY} {HZ}" mass="2" friction="{box_mu} 0.005 0.0001" condim="{condim}"/></body>'
    )
    body = box + ground_geom if box_first else ground_geom + box
    xml = f"<mujoco><worldbody>{body}</worldbody></mujoco>"
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data, r


def _corners(r):
    local = np.array([[sx * HX, sy * HY, 0.0] for sx in (1, -1) for sy in (1, -1)])
    return local @ r.T


def _match(points, expected, tol):
    """Each expected point has a distinct computed point within tol."""
    assert len(points) == len(expected)
    used = set()
    for e in expected:
        d = np.linalg.norm(points - e, axis=1)
        j = int(np.argmin(d))
        assert d[j] < tol and j not in used
        used.add(j)


@pytest.mark.parametrize("tilt_deg", [0.0, 15.0, -25.0])
@pytest.mark.parametrize("ground", ["plane", "box"])
def test_a_box_on_tilted_ground_gives_its_four_corners(tilt_deg, ground):
    model, data, r = _box_on_ground(np.radians(tilt_deg), ground=ground)
    c = poise.Contacts.from_mujoco(model, data)
    # MuJoCo places the point midway through the penetration: within DEPTH of the corner
    _match(c.points, _corners(r), tol=2 * DEPTH)
    assert np.allclose(c.normals, r[:, 2], atol=1e-9)  # the ground's normal, up into the box
    assert np.allclose(c.mu, 0.7)  # MuJoCo's pair friction: the larger of the two geoms'


@pytest.mark.parametrize("box_first", [False, True])
def test_normal_points_into_the_robot_whichever_geom_is_first(box_first):
    model, data, r = _box_on_ground(np.radians(10.0), ground="box", box_first=box_first)
    box = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "boxgeom")
    firsts = {int(data.contact[i].geom[0]) == box for i in range(data.ncon)}
    c = poise.Contacts.from_mujoco(model, data)
    assert np.allclose(c.normals, r[:, 2], atol=1e-9)
    # both orders occur across the parametrization: record which one this case exercised
    assert len(firsts) == 1


def test_both_pair_orders_are_exercised():
    orders = set()
    for box_first in (False, True):
        model, data, _ = _box_on_ground(0.0, ground="box", box_first=box_first)
        box = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "boxgeom")
        orders |= {int(data.contact[i].geom[0]) == box for i in range(data.ncon)}
    assert orders == {True, False}


def test_merge_distance_merges_contacts_into_their_mean():
    model, data, r = _box_on_ground(0.0)
    c = poise.Contacts.from_mujoco(model, data, merge_distance=1.0)
    assert c.k == 1 and np.allclose(c.points[0, :2], 0.0, atol=1e-12)
    # the short edge (2 HY = 0.2 m) merges, the long one (0.4 m) does not
    c2 = poise.Contacts.from_mujoco(model, data, merge_distance=0.25)
    assert c2.k == 2 and np.allclose(np.sort(c2.points[:, 0]), [-HX, HX], atol=2 * DEPTH)


def test_body_filter_and_errors():
    # two free boxes stacked on the floor: the box-box contact is between two robot bodies
    xml = f"""<mujoco><worldbody>
      <geom name="floor" type="plane" size="2 2 0.1"/>
      <body name="low" pos="0 0 {HZ - DEPTH}"><freejoint/><geom type="box" size="{HX} {HY} {HZ}"/></body>
      <body name="high" pos="0 0 {3 * HZ - 3 * DEPTH}"><freejoint/><geom type="box" size="0.05 0.05 {HZ}"/></body>
    </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    with pytest.raises(InputError, match="both of the robot"):
        poise.Contacts.from_mujoco(model, data)
    # the upper box alone is a robot standing on the lower one: four corners at z = 2 HZ
    c = poise.Contacts.from_mujoco(model, data, bodies="high")
    assert c.k == 4 and np.allclose(c.points[:, 2], 2 * HZ - 2 * DEPTH, atol=2 * DEPTH)
    assert np.allclose(np.abs(c.points[:, :2]), 0.05, atol=1e-9)
    with pytest.raises(InputError, match="no body named 'nope'"):
        poise.Contacts.from_mujoco(model, data, bodies=["nope"])


def test_no_contact_and_frictionless_contact_are_errors():
    model, data, _ = _box_on_ground(0.0)
    data.qpos[2] = 1.0  # lift the box into the air
    mujoco.mj_forward(model, data)
    with pytest.raises(InputError, match="no active contact"):
        poise.Contacts.from_mujoco(model, data)
    model, data, _ = _box_on_ground(0.0, condim=1)
    with pytest.raises(InputError, match="frictionless"):
        poise.Contacts.from_mujoco(model, data)


def test_com_from_mujoco_is_the_subtree_mass_centre():
    xml = """<mujoco><worldbody>
      <body name="base" pos="0.1 0.2 0.5"><freejoint/>
        <geom type="sphere" size="0.05" mass="3"/>
        <body name="leg" pos="0.3 0 -0.2"><joint type="hinge" axis="0 1 0"/>
          <geom type="sphere" size="0.02" mass="1" pos="0 0.1 0"/></body>
      </body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    com, mass = poise.com_from_mujoco(model, data, "base")
    expected = (3 * np.array([0.1, 0.2, 0.5]) + 1 * np.array([0.4, 0.3, 0.3])) / 4
    assert mass == pytest.approx(4.0) and np.allclose(com, expected, atol=1e-12)
    leg = poise.com_from_mujoco(model, data, "leg")
    assert leg.mass == pytest.approx(1.0) and np.allclose(leg.com, [0.4, 0.3, 0.3])


def test_a_robot_is_its_whole_kinematic_tree():
    """With bodies given, the robot is their tree: two legs of one body touching is an error, the
    feet on the floor are the stance."""
    xml = """<mujoco><worldbody>
      <geom name="floor" type="plane" size="2 2 0.1"/>
      <body name="base" pos="0 0 0.3"><freejoint/><geom type="box" size="0.1 0.1 0.02"/>
        <body name="leg1" pos="0.05 0 0"><joint type="hinge" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.15" size="0.015"/>
          <geom type="sphere" pos="0 0 -0.2" size="0.0201"/></body>
        <body name="leg2" pos="-0.05 0 0"><joint type="hinge" axis="0 1 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.15" size="0.015"/>
          <geom type="sphere" pos="0 0 -0.2" size="0.0201"/></body>
      </body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qpos[2] = 0.2 + 0.0201 - 0.0001  # feet pressed 0.1 mm into the floor
    mujoco.mj_forward(model, data)
    c = poise.Contacts.from_mujoco(model, data, bodies=["leg1", "leg2"])
    assert c.k == 2 and np.allclose(np.sort(c.points[:, 0]), [-0.05, 0.05], atol=1e-9)
    assert np.allclose(c.normals, [0, 0, 1])
    # swing the legs together until they touch: a contact inside the robot
    data.qpos[7], data.qpos[8] = 0.3, -0.3
    mujoco.mj_forward(model, data)
    pairs = {(int(model.geom_bodyid[data.contact[i].geom[0]]), int(model.geom_bodyid[data.contact[i].geom[1]]))
             for i in range(data.ncon)}
    assert any(0 not in p for p in pairs)  # the legs do collide in MuJoCo
    with pytest.raises(InputError, match="both of the robot"):
        poise.Contacts.from_mujoco(model, data, bodies=["leg1"])


def test_a_ball_on_a_height_field_ramp_gets_the_ramp_normal():
    """The normal of a contact with a MuJoCo height field, against the ramp's slope measured
    independently with MuJoCo's ray cast (mj_ray) from above."""
    n = 11
    ramp = np.add.outer(0.4 * np.linspace(0, 1, n), 0.6 * np.linspace(0, 1, n))  # a plane over the grid
    if tuple(int(p) for p in mujoco.__version__.split(".")[:2]) < (3, 3):
        pytest.skip("MuJoCo before 3.3 has no MJCF elevation attribute and reports a sphere on a height field as several contacts with their own normals (seen with 3.2.0)")
    xml = f"""<mujoco><asset><hfield name="h" nrow="{n}" ncol="{n}" size="1 1 0.2 0.1"
      elevation="{' '.join(map(str, ramp.ravel()))}"/></asset>
      <worldbody><geom type="hfield" hfield="h"/>
      <body name="ball" pos="0 0 1"><freejoint/><geom type="sphere" size="0.05"/></body></worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)

    def height(x, y):
        dist = mujoco.mj_ray(model, data, np.array([x, y, 2.0]), np.array([0.0, 0.0, -1.0]), None, 1,
                             model.body("ball").id, np.zeros(1, np.int32))
        return 2.0 - dist

    x, y, e = 0.3, 0.2, 1e-2
    hx = (height(x + e, y) - height(x - e, y)) / (2 * e)
    hy = (height(x, y + e) - height(x, y - e)) / (2 * e)
    normal = np.array([-hx, -hy, 1.0]) / np.linalg.norm([-hx, -hy, 1.0])
    assert abs(hx) > 0.01 and abs(hy) > 0.01  # a genuinely tilted ramp
    ground = np.array([x, y, height(x, y)])
    data.qpos[:3] = ground + (0.05 - DEPTH) * normal
    mujoco.mj_forward(model, data)
    c = poise.Contacts.from_mujoco(model, data)
    assert c.k == 1
    assert np.allclose(c.normals[0], normal, atol=1e-5)  # the ray heights are float32 data: 1e-5
    assert np.allclose(c.points[0], ground, atol=2 * DEPTH)
