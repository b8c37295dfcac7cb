"""The quadruped of the robot experiment: a URDF robot with locked joints, its foot meshes, its MuJoCo model.

Model choice: one rigid body, not MuJoCo's URDF compiler
-------------------------------------------------------
With every joint locked the robot *is* one rigid body; its dynamics are fixed by its total mass,
CoM and inertia tensor (the composite of the URDF's link inertias at the locked configuration,
computed by Pinocchio) and by the geometry of the bodies that touch the ground (the feet). So the
MJCF composed here (:func:`build_robot_xml`) has one free body carrying Pinocchio's composite
inertia, the four feet's URDF collision meshes at their forward-kinematics poses, and the payload
as a welded child body. This is exact for locked joints, whereas the alternative, compiling the
URDF with MuJoCo and locking the joints there, is not: MuJoCo locks joints with soft constraints
(equality constraints or stiff joints), so the legs would flex under load and move the CoM by an
amount the comparison would have to subtract; it would also have to fuse 13 bodies and drop the
URDF's ``.dae`` visual meshes, which MuJoCo cannot read. The test suite checks the composite:
the MuJoCo model's mass, CoM and inertia equal Pinocchio's (``pin.ccrba``'s centroidal inertia).

The feet: the URDF's convex collision meshes
--------------------------------------------
The Go2's foot collision geometry (``foot_convex.stl``) is a convex hull close to a sphere of
radius 23 mm, but not one: a least-squares sphere misses its lower vertices by up to 1.6 mm and
its centre sits 1.5-2.5 mm behind the foot frame. The feet are therefore not replaced by spheres:
MuJoCo collides the meshes themselves with the plates (infinite planes, one explicit contact pair
per foot and plate, so a foot touches only its own plate), and poise's contact point is the
point of the same hull MuJoCo touches first: the hull's vertex lowest along the plate's normal,
``p_i = argmin_v n_i . v`` (:func:`foot_contact`). Its normal is the plate's.

What the rounded foot does to the comparison: the statics at rest are those of the point ``p_i``,
so the predicted boundary is the one of the resting configuration. Once the body turns by an
angle ``theta``, a rolling foot's contact moves along its plate by about ``r theta`` (``r`` about
23 mm), which a point foot does not do; this enters only after the onset: when the body is
detected moving (a displacement of ``move_tol`` = 1 mm at a lever of 0.15-0.4 m, ``theta`` of a
few mrad) a rolling foot's contact has moved about 0.1 mm, below the 0.2 mm at which a foot is
labelled as sliding. Rolling therefore leaves the critical CoM and the onset labels unchanged to
first order; the rolling contact does shift the support outward once the body tips (a rocking
foot), which slows the tipping but cannot stop it, the CoM being 10 times higher than ``r``.
The soft contacts tilt the body at rest by micro-radians; the CoM shift that causes is measured on
every trial (``com_shift``).
"""


from __future__ import annotations

import math
import struct
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..contacts import Contacts
from ..errors import InputError, MissingExtraError

__all__ = [
    "GO2_FEET",
    "GO2_PLATES",
    "SIM_DEFAULTS",
    "LockedRobot",
    "RobotStance",
    "RobotTrial",
    "locked_robot",
    "bend_legs",
    "foot_contact",
    "robot_stance",
    "payload_position",
    "build_robot_xml",
    "simulate_robot",
]

GRAVITY = 9.81

#: The Go2's foot frames, in the order of the stance's contacts.
GO2_FEET = ("FL_foot", "FR_foot", "RL_foot", "RR_foot")

#: The default uneven plates under the Go2's feet: per foot, its height change from the standing
#: configuration [m], its plate's tilt [deg] and the tilt's downhill azimuth [deg], and ``mu``.
GO2_PLATES = {
    "FL_foot": {"dz": 0.030, "tilt": 12.0, "azimuth": 30.0, "mu": 0.3},
    "FR_foot": {"dz": -0.010, "tilt": 15.0, "azimuth": -60.0, "mu": 0.3},
    "RL_foot": {"dz": 0.000, "tilt": 17.0, "azimuth": 150.0, "mu": 0.3},
    "RR_foot": {"dz": 0.015, "tilt": 20.0, "azimuth": 250.0, "mu": 0.3},
}

#: Simulation defaults of :func:`simulate_robot` (documented there).
SIM_DEFAULTS = {
    "payload_mass": 5.0,
    "payload_height": 0.08,
    "timestep": 0.0005,
    "timeconst": 0.004,
    "impedance": 0.99,
    "impratio": 100.0,
    "settle_time": 0.25,
    "watch_time": 0.75,
    "move_tol": 1e-3,
    "label_fraction": 0.2,
    "feet": "mesh",
    "point_radius": 0.001,
}


def _mujoco():
    try:
        import mujoco
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MissingExtraError("the robot experiment needs MuJoCo: pip install poise[sim]") from exc
    return mujoco


def _pinocchio():
    try:
        import pinocchio
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise MissingExtraError("the robot experiment needs Pinocchio: pip install poise[robots]") from exc
    return pinocchio


# -- the locked robot -------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class LockedRobot:
    """A URDF robot with every joint locked: one rigid body.

    Attributes
    ----------
    name : str
    q : ndarray, shape (nq,)
        The locked configuration (Pinocchio's order).
    mass : float
        Total mass [kg].
    com : ndarray, shape (3,)
        CoM, world frame [m].
    inertia : ndarray, shape (3, 3)
        Composite inertia tensor about the CoM, world axes [kg m^2].
    feet : tuple of str
        Foot frame names.
    foot_poses : ndarray, shape (n_feet, 4, 4)
        World pose of each foot's collision geometry (the frame's pose times the URDF collision
        origin).
    foot_mesh : tuple of ndarray
        Per foot, the collision mesh's vertices in its own frame, shape (m, 3) [m].
    foot_mesh_files : tuple of str
        The mesh files (STL).
    """

    name: str
    q: np.ndarray
    mass: float
    com: np.ndarray
    inertia: np.ndarray
    feet: tuple
    foot_poses: np.ndarray
    foot_mesh: tuple
    foot_mesh_files: tuple

    def foot_vertices(self, i: int) -> np.ndarray:
        """Foot ``i``'s hull vertices in the world frame, shape (m, 3) [m]."""
        T = self.foot_poses[i]
        return self.foot_mesh[i] @ T[:3, :3].T + T[:3, 3]


def _read_stl(path: str) -> np.ndarray:
    """The distinct vertices of an STL file (binary or ASCII), shape (m, 3)."""
    raw = Path(path).read_bytes()
    if len(raw) >= 84:
        (n,) = struct.unpack("<I", raw[80:84])
        if 84 + 50 * n == len(raw):
            rec = np.frombuffer(raw, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]), count=n, offset=84)
            return np.unique(rec["v"].reshape(-1, 3).astype(float), axis=0)
    words = raw.decode("ascii", errors="replace").split()
    verts = [[float(words[i + 1]), float(words[i + 2]), float(words[i + 3])] for i, w in enumerate(words) if w == "vertex"]
    if not verts:
        raise InputError(f"{path}: not an STL mesh (neither binary nor ASCII STL)")
    return np.unique(np.array(verts), axis=0)


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def _foot_collisions(urdf: Path, links, package_root: Path):
    """Per link: (4x4 collision origin in the link frame, mesh file, scale) from the URDF."""
    root = ET.parse(urdf).getroot()
    out = []
    for name in links:
        link = root.find(f"./link[@name='{name}']")
        mesh = None if link is None else link.find("./collision/geometry/mesh")
        if mesh is None:
            raise InputError(f"{urdf.name}: link {name!r} has no collision mesh; the robot experiment needs the feet's geometry")
        org = link.find("./collision/origin")
        T = np.eye(4)
        if org is not None:
            T[:3, :3] = _rpy(*[float(v) for v in org.get("rpy", "0 0 0").split()])
            T[:3, 3] = [float(v) for v in org.get("xyz", "0 0 0").split()]
        fname = mesh.get("filename", "")
        if fname.startswith("package://"):
            rest = fname[len("package://"):]
            pkg, _, sub = rest.partition("/")
            # example-robot-data's package root is the parent of its robots folder
            path = package_root.parent / sub if pkg == "example-robot-data" else package_root / rest
        else:
            path = (urdf.parent / fname).resolve()
        if not path.is_file():
            raise InputError(f"{urdf.name}: the collision mesh of {name!r} ({fname}) is not at {path}")
        scale = np.array([float(v) for v in mesh.get("scale", "1 1 1").split()])
        out.append((T, str(path), scale))
    return out


def locked_robot(robot="go2", q="standing", feet=GO2_FEET) -> LockedRobot:
    """The robot as one rigid body at configuration ``q``: Pinocchio's composite inertia and the feet's meshes.

    Parameters
    ----------
    robot : str, path-like or poise.robots.Robot
        An example-robot-data name (``"go2"``) or a URDF path.
    q : array_like of shape (nq,) or str
        The locked configuration, or an SRDF reference name.
    feet : sequence of str
        Foot frames; each must be (the frame of) a link with a collision mesh.

    Returns
    -------
    LockedRobot
    """
    pin = _pinocchio()
    from .. import robots

    rob = robots.load_robot(robot)
    qv = rob.configuration(q)
    model = rob.model
    data = model.createData()
    pin.forwardKinematics(model, data, qv)
    pin.updateFramePlacements(model, data)
    total = pin.Inertia.Zero()
    for j in range(1, model.njoints):  # eq.: composite rigid body of the locked links
        total += data.oMi[j].act(model.inertias[j])
    feet = tuple(feet)
    links = []
    for f in feet:
        if not model.existFrame(f):
            raise InputError(f"robot {rob.name!r} has no frame {f!r}")
        links.append(f)
    try:
        package_root = robots._robots_folder()
    except MissingExtraError:
        package_root = rob.urdf.parent
    cols = _foot_collisions(rob.urdf, links, package_root)
    poses, meshes, files = [], [], []
    for f, (T, path, scale) in zip(feet, cols):
        M = data.oMf[model.getFrameId(f)]
        W = np.eye(4)
        W[:3, :3], W[:3, 3] = M.rotation, M.translation
        poses.append(W @ T)
        meshes.append(_read_stl(path) * scale)
        files.append(path)
    com = np.array(total.lever, dtype=float)
    inertia = np.array(total.inertia, dtype=float)
    return LockedRobot(rob.name, qv, float(total.mass), com, inertia, feet, np.array(poses), tuple(meshes), tuple(files))


def bend_legs(robot, q, feet, dz, *, iterations: int = 30) -> np.ndarray:
    """Move each foot frame vertically by ``dz`` (base fixed) with a few Gauss-Newton steps on its leg's joints.

    Parameters
    ----------
    robot : str or poise.robots.Robot
    q : array_like or str
        The starting configuration.
    feet : sequence of str
    dz : array_like, shape (len(feet),)
        Height change of each foot frame [m].

    Returns
    -------
    ndarray, shape (nq,)
    """
    pin = _pinocchio()
    from .. import robots

    rob = robots.load_robot(robot)
    model = rob.model
    data = model.createData()
    q = rob.configuration(q).copy()
    pin.framesForwardKinematics(model, data, q)
    ids = [model.getFrameId(f) for f in feet]
    target = np.array([data.oMf[i].translation[2] for i in ids]) + np.asarray(dz, dtype=float)
    for _ in range(iterations):
        pin.framesForwardKinematics(model, data, q)
        step = np.zeros(model.nv)
        for fid, zt in zip(ids, target):
            jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[2]
            leg = np.flatnonzero(np.abs(jac[6:]) > 1e-9) + 6
            j = jac[leg]
            step[leg] += j * (zt - data.oMf[fid].translation[2]) / (j @ j + 1e-9)
        q = pin.integrate(model, q, step)
    pin.framesForwardKinematics(model, data, q)
    miss = np.abs([data.oMf[i].translation[2] - zt for i, zt in zip(ids, target)]).max()
    if miss > 1e-6:
        raise InputError(f"the legs cannot move the feet by dz = {np.round(dz, 4).tolist()} m (off by {miss:.2g} m)")
    return q


def foot_contact(vertices: np.ndarray, normal) -> np.ndarray:
    """The point of a convex foot that first touches a plate with this normal: its lowest vertex along it.

    Parameters
    ----------
    vertices : ndarray, shape (m, 3)
        The foot's hull vertices, world frame [m].
    normal : array_like, shape (3,)
        The plate's unit normal (out of the plate).

    Returns
    -------
    ndarray, shape (3,)
    """
    n = np.asarray(normal, dtype=float)
    return np.asarray(vertices, dtype=float)[int(np.argmin(vertices @ n))].copy()


def _plate_normal(tilt_deg: float, azimuth_deg: float) -> np.ndarray:
    """Unit normal of a plate tilted by ``tilt`` and sloping down toward ``azimuth`` (from +x, ccw)."""
    t, a = math.radians(tilt_deg), math.radians(azimuth_deg)
    return np.array([math.sin(t) * math.cos(a), math.sin(t) * math.sin(a), math.cos(t)])


@dataclass(frozen=True, eq=False)
class RobotStance:
    """A locked robot on its plates: the bodies simulated and the stance poise predicts for.

    Attributes
    ----------
    name : str
        E.g. ``"four feet"`` or ``"lift RL_foot"``.
    body : LockedRobot
    feet : tuple of str
        The feet on the ground, in the order of ``contacts``.
    foot_index : tuple of int
        Their indices in ``body.feet``.
    contacts : Contacts
        Contact points (:func:`foot_contact`), the plates' normals, ``mu``.
    """

    name: str
    body: LockedRobot
    feet: tuple
    foot_index: tuple
    contacts: Contacts


def robot_stance(robot="go2", q="standing", plates=None, *, lift=None, lift_height: float = 0.06) -> RobotStance:
    """The robot with legs bent onto uneven plates, optionally one foot lifted (a crawl's support tripod).

    Parameters
    ----------
    robot : str
    q : array_like or str
        The configuration the legs are bent from.
    plates : dict, optional
        ``{foot: {"dz", "tilt", "azimuth", "mu"}}`` (see :data:`GO2_PLATES`, the default).
    lift : str, optional
        A foot to lift off its plate by ``lift_height`` [m] (its leg bends; the mass moves with it).

    Returns
    -------
    RobotStance
    """
    plates = dict(GO2_PLATES if plates is None else plates)
    feet = tuple(plates)
    if lift is not None and lift not in plates:
        raise InputError(f"lift must be one of the feet {list(feet)}, got {lift!r}")
    dz = np.array([float(plates[f]["dz"]) + (lift_height if f == lift else 0.0) for f in feet])
    qb = bend_legs(robot, q, feet, dz)
    body = locked_robot(robot, qb, feet)
    keep = tuple(i for i, f in enumerate(feet) if f != lift)
    normals = np.array([_plate_normal(plates[feet[i]]["tilt"], plates[feet[i]]["azimuth"]) for i in keep])
    points = np.array([foot_contact(body.foot_vertices(i), n) for i, n in zip(keep, normals)])
    mu = np.array([float(plates[feet[i]]["mu"]) for i in keep])
    name = "four feet" if lift is None else f"lift {lift}"
    contacts = Contacts(points, normals, mu, name=f"{body.name} {name}")
    return RobotStance(name, body, tuple(feet[i] for i in keep), keep, contacts)


# -- the MuJoCo model -------------------------------------------------------------------------


def _fmt(v) -> str:
    return " ".join(f"{float(x):.12g}" for x in np.atleast_1d(v))


def _quat(R: np.ndarray) -> np.ndarray:
    """Rotation matrix -> unit quaternion (w, x, y, z), MuJoCo's order."""
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(R).as_quat()
    return np.array([w, x, y, z])


def payload_position(stance: RobotStance, com_xy, *, payload_mass: float, payload_height: float) -> np.ndarray:
    """Where the payload goes for the whole CoM to be at ``com_xy`` (the lever of the tripod's slider) [m], (3,)."""
    b = stance.body
    total = b.mass + payload_mass
    xy = b.com[:2] + (total / payload_mass) * (np.asarray(com_xy, dtype=float) - b.com[:2])
    return np.array([xy[0], xy[1], b.com[2] + payload_height])


def build_robot_xml(
    stance: RobotStance,
    com_xy=None,
    *,
    payload_mass: float = SIM_DEFAULTS["payload_mass"],
    payload_height: float = SIM_DEFAULTS["payload_height"],
    timestep: float = SIM_DEFAULTS["timestep"],
    timeconst: float = SIM_DEFAULTS["timeconst"],
    impedance: float = SIM_DEFAULTS["impedance"],
    impratio: float = SIM_DEFAULTS["impratio"],
    feet: str = SIM_DEFAULTS["feet"],
    point_radius: float = SIM_DEFAULTS["point_radius"],
) -> str:
    """The MJCF of a trial: the locked robot (body ``robot``), its foot meshes, the payload, the plates.

    Parameters
    ----------
    stance : RobotStance
    com_xy : array_like, shape (2,), optional
        The whole CoM's horizontal position [m]; default the robot's own (payload above it).
    payload_mass : float
        [kg]; 0 for no payload (the robot alone).
    payload_height : float
        Height of the payload above the robot's CoM [m].
    feet : {"mesh", "point"}
        ``"mesh"``: the URDF's foot meshes. ``"point"`` (a control): a sphere of ``point_radius``
        [m] per foot whose lowest point is the contact point ``p_i``, so the feet are nearly points
        at the same contacts and the rounded feet's rolling is gone.

    Returns
    -------
    str
        MJCF. Geoms ``foot{i}`` / ``plate{i}`` for the stance's contacts ``i``; the payload is body
        ``payload``, a child of ``robot`` without joints (welded).
    """
    b = stance.body
    c = stance.contacts
    inertia = b.inertia
    lines = [
        f'<mujoco model="poise-{b.name}">',
        '  <compiler angle="radian" inertiafromgeom="false"/>',
        f'  <option timestep="{timestep:.12g}" gravity="0 0 {-GRAVITY}" cone="elliptic" impratio="{impratio:.12g}"',
        '          solver="Newton" iterations="100" tolerance="1e-12" integrator="Euler"/>',
        "  <asset>",
    ]
    for i in stance.foot_index if feet == "mesh" else ():
        lines.append(f'    <mesh name="foot_mesh{i}" file="{b.foot_mesh_files[i]}"/>')
    lines.append("  </asset>")
    lines.append("  <worldbody>")
    for j in range(c.k):
        lines.append(
            f'    <geom name="plate{j}" type="plane" size="0.08 0.08 0.01" pos="{_fmt(c.points[j])}"'
            f' zaxis="{_fmt(c.normals[j])}" contype="0" conaffinity="0" rgba="0.6 0.6 0.65 1"/>'
        )
    lines.append('    <body name="robot" pos="0 0 0">')
    lines.append("      <freejoint/>")
    full = f"{inertia[0, 0]:.12g} {inertia[1, 1]:.12g} {inertia[2, 2]:.12g} {inertia[0, 1]:.12g} {inertia[0, 2]:.12g} {inertia[1, 2]:.12g}"
    lines.append(f'      <inertial pos="{_fmt(b.com)}" mass="{b.mass:.12g}" fullinertia="{full}"/>')
    lines.append(
        f'      <geom name="trunk" type="box" size="0.19 0.047 0.045" pos="{_fmt(b.com + [0, 0, 0.02])}"'
        ' contype="0" conaffinity="0" rgba="0.3 0.3 0.35 1"/>'
    )
    if feet not in ("mesh", "point"):
        raise InputError(f"feet must be 'mesh' (the URDF's foot meshes) or 'point', got {feet!r}")
    for j, i in enumerate(stance.foot_index):
        T = b.foot_poses[i]
        if feet == "point":
            center = c.points[j] + point_radius * c.normals[j]
            lines.append(
                f'      <geom name="foot{j}" type="sphere" size="{point_radius:.12g}" pos="{_fmt(center)}"'
                ' contype="0" conaffinity="0" rgba="0.15 0.15 0.15 1"/>'
            )
            continue
        lines.append(
            f'      <geom name="foot{j}" type="mesh" mesh="foot_mesh{i}" pos="{_fmt(T[:3, 3])}" quat="{_fmt(_quat(T[:3, :3]))}"'
            ' contype="0" conaffinity="0" rgba="0.15 0.15 0.15 1"/>'
        )
    if payload_mass > 0:
        xy = b.com[:2] if com_xy is None else com_xy
        p = payload_position(stance, xy, payload_mass=payload_mass, payload_height=payload_height)
        rad = 0.04
        lines.append(f'      <body name="payload" pos="{_fmt(p)}">')
        lines.append(f'        <inertial pos="0 0 0" mass="{payload_mass:.12g}" diaginertia="{_fmt([0.4 * payload_mass * rad**2] * 3)}"/>')
        lines.append(f'        <geom type="sphere" size="{rad}" contype="0" conaffinity="0" rgba="0.75 0.3 0.2 1"/>')
        lines.append(
            f'        <geom type="capsule" size="0.006" fromto="0 0 0 {_fmt(b.com - p)}" contype="0" conaffinity="0" rgba="0.5 0.5 0.5 1"/>'
        )
        lines.append("      </body>")
    lines.append("    </body>")
    lines.append("  </worldbody>")
    lines.append("  <contact>")
    solref = f"{timeconst:.12g} 1"
    solimp = f"{impedance:.12g} {impedance:.12g} 0.001 0.5 2"
    for j in range(c.k):
        mu = c.mu[j]
        lines.append(
            f'    <pair geom1="plate{j}" geom2="foot{j}" condim="3" friction="{mu:.12g} {mu:.12g} 0 0 0"'
            f' solref="{solref}" solimp="{solimp}"/>'
        )
    lines.append("  </contact>")
    lines.append("</mujoco>")
    return "\n".join(lines)


@dataclass(frozen=True, eq=False)
class RobotTrial:
    """One trial of :func:`simulate_robot`.

    Attributes
    ----------
    at_rest : bool
        No foot's contact point moved more than ``move_tol``.
    motion : dict
        ``{"lift": [...], "slide": [...], "stay": [...]}``: contact indices (0-based, the stance's
        order) at the onset.
    gap, slip : ndarray, shape (k,)
        Normal and tangential displacement of each foot's material contact point at the onset (or
        the end) [m].
    slip_directions : ndarray, shape (k, 3)
        Unit tangential displacement directions (zeros for feet that did not slide).
    onset_time : float
        [s], ``nan`` at rest.
    com_shift : ndarray, shape (2,)
        Horizontal CoM after settling minus the requested one [m].
    com_xy : ndarray, shape (2,)
    forces : ndarray, shape (k, 3)
        Contact force on each foot at the end of settling (or at the onset if earlier), world
        frame [N].
    weight : float
        The robot's and the payload's weight [N].
    friction_use : ndarray, shape (k,)
        ``|f_t| / (mu f_n)`` of ``forces`` per foot (1: at the friction limit, sliding or about
        to; ``nan`` for an unloaded foot).
    """

    at_rest: bool
    motion: dict
    gap: np.ndarray
    slip: np.ndarray
    slip_directions: np.ndarray
    onset_time: float
    com_shift: np.ndarray
    com_xy: np.ndarray
    forces: np.ndarray | None = None
    weight: float = float("nan")
    friction_use: np.ndarray | None = None

    @property
    def moved(self) -> bool:
        return not self.at_rest


def simulate_robot(stance: RobotStance, com_xy, **options) -> RobotTrial:
    """Stand the locked robot on its plates with the whole CoM at ``com_xy`` and watch it.

    Gravity is ramped smoothly from zero over ``settle_time`` (quasi-static loading), then held for
    ``watch_time``. Each foot's material contact point (the body point at ``p_i`` at the start) is
    watched every 4 steps; the body moved once one of them moved ``move_tol`` along or off its
    plate; a foot is then labelled ``lift`` (off its plate by more than ``label_fraction *
    move_tol``), else ``slide`` (along it by more than that), else ``stay`` (stuck or rolling).

    Parameters
    ----------
    stance : RobotStance
    com_xy : array_like, shape (2,)
        The whole CoM's horizontal position [m].
    **options
        ``payload_mass`` [kg] (5), ``payload_height`` [m] (0.08), ``timestep`` [s] (5e-4),
        ``timeconst`` [s] (4e-3), ``impedance`` (0.99), ``impratio`` (100), ``settle_time`` [s]
        (0.25), ``watch_time`` [s] (0.75), ``move_tol`` [m] (1e-3), ``label_fraction`` (0.2),
        ``feet`` (``"mesh"``, or ``"point"``: see :func:`build_robot_xml`), ``point_radius`` [m]
        (1e-3).

    Returns
    -------
    RobotTrial
    """
    mujoco = _mujoco()
    unknown = set(options) - set(SIM_DEFAULTS)
    if unknown:
        raise InputError(f"unknown simulation options {sorted(unknown)}; known: {sorted(SIM_DEFAULTS)}")
    o = {**SIM_DEFAULTS, **options}
    if not o["payload_mass"] > 0:
        raise InputError(f"payload_mass must be > 0 [kg] to move the CoM, got {o['payload_mass']!r}")
    com = np.asarray(com_xy, dtype=float)
    if com.shape != (2,) or not np.isfinite(com).all():
        raise InputError(f"com_xy must be two finite numbers [m], got {com_xy!r}")
    xml = build_robot_xml(
        stance,
        com,
        **{
            key: o[key]
            for key in ("payload_mass", "payload_height", "timestep", "timeconst", "impedance", "impratio", "feet", "point_radius")
        },
    )
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    body = model.body("robot").id
    c = stance.contacts
    pts0, nrm, k = np.array(c.points), np.array(c.normals), c.k

    def displacements():
        d = data.xpos[body] + pts0 @ data.xmat[body].reshape(3, 3).T - pts0
        gap = np.einsum("ij,ij->i", d, nrm)
        return gap, d - gap[:, None] * nrm

    n_settle = max(1, int(round(o["settle_time"] / o["timestep"])))
    total = n_settle + max(1, int(round(o["watch_time"] / o["timestep"])))
    model.opt.gravity[:] = 0.0
    mujoco.mj_forward(model, data)
    moved, onset = False, float("nan")
    gap, tang = np.zeros(k), np.zeros((k, 3))
    com_shift = np.zeros(2)
    forces = np.zeros((k, 3))
    for step in range(total):
        if step < n_settle:
            s = (step + 1) / n_settle
            model.opt.gravity[2] = -GRAVITY * 0.5 * (1 - math.cos(math.pi * s))
        mujoco.mj_step(model, data)
        if step == n_settle - 1:
            com_shift = data.subtree_com[body, :2] - com
            forces = _foot_forces(mujoco, model, data, k)
        if (step + 1) % 4 == 0 or step == total - 1:
            gap, tang = displacements()
            if max(gap.max(), np.linalg.norm(tang, axis=1).max()) > o["move_tol"]:
                moved, onset = True, float(data.time)
                if step < n_settle - 1:
                    com_shift = data.subtree_com[body, :2] - com
                    forces = _foot_forces(mujoco, model, data, k)
                break
    slip = np.linalg.norm(tang, axis=1)
    tol = o["label_fraction"] * o["move_tol"]
    motion = {"lift": [], "slide": [], "stay": []}
    dirs = np.zeros((k, 3))
    for i in range(k):
        kind = "lift" if moved and gap[i] > tol else "slide" if moved and slip[i] > tol else "stay"
        motion[kind].append(i)
        if kind == "slide":
            dirs[i] = tang[i] / slip[i]
    weight = float(model.body_subtreemass[body]) * GRAVITY
    fn = np.einsum("ij,ij->i", forces, nrm)
    ft = np.linalg.norm(forces - fn[:, None] * nrm, axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        use = np.where(fn > 1e-6 * weight, ft / (c.mu * fn), np.nan)
    shift = np.asarray(com_shift, float).copy()
    return RobotTrial(not moved, motion, gap, slip, dirs, onset, shift, com, forces, weight, use)


def _foot_forces(mujoco, model, data, k: int) -> np.ndarray:
    """Contact force on each foot ``foot{j}`` from its plate, world frame [N], shape (k, 3)."""
    out = np.zeros((k, 3))
    wrench = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        mujoco.mj_contactForce(model, data, i, wrench)
        frame = np.asarray(con.frame).reshape(3, 3)  # rows: normal from geom1 (the plate) to geom2 (the foot)
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(con.geom2)) or ""
        if name.startswith("foot"):
            out[int(name[4:])] += frame.T @ wrench[:3]
        else:
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(con.geom1)) or ""
            if name.startswith("foot"):
                out[int(name[4:])] -= frame.T @ wrench[:3]
    return out
