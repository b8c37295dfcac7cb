"""A Talos humanoid with its soles on two tilted plates: feet with area, four corner contacts each.

The two plates form a shallow V (each rolled 12 deg toward the middle, the right one also pitched
6 deg) and are one triangle mesh (`poise.terrain.Mesh`). Talos stands in its SRDF's half-sitting
configuration with each ankle turned (a few Gauss-Newton steps on its pitch and roll joints) so that
its sole lies flat on its plate; `poise.robots.stance` then places the robot on the plates and turns
each 0.2 m x 0.1 m sole into its four corners, which is exact for a flat rigid sole with Coulomb
friction. Two point feet at the sole centres would only hold the CoM on the segment between them.

Run: python examples/07_talos_plates.py [--save]   (--save writes docs/images/talos_plates.png)
"""

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

import poise
from poise import _polygon

SOLES = ["left_sole_link", "right_sole_link"]
ANKLES = {"left_sole_link": ("leg_left_5_joint", "leg_left_6_joint"), "right_sole_link": ("leg_right_5_joint", "leg_right_6_joint")}
HALF_SOLE = (0.1, 0.05)  # half length, half width [m]
MU = 0.5


def rot(axis, deg):
    c, s = np.cos(np.radians(deg)), np.sin(np.radians(deg))
    if axis == "x":
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def plates():
    """Two plates through z = 0 at y = +-0.085, normals tilted toward the middle."""
    verts, faces = [], []
    for side, r in ((1, rot("x", 12)), (-1, rot("x", -12) @ rot("y", 6))):
        n = r[:, 2]
        y0 = side * 0.085
        xy = np.array([[-0.4, y0 - 0.2], [0.4, y0 - 0.2], [0.4, y0 + 0.2], [-0.4, y0 + 0.2]])
        z = -(n[0] * xy[:, 0] + n[1] * (xy[:, 1] - y0)) / n[2]
        base = len(verts) * 4
        verts.append(np.column_stack([xy, z]))
        faces += [[base, base + 1, base + 2], [base, base + 2, base + 3]]
    return poise.terrain.Mesh(np.vstack(verts), np.array(faces))


def align_soles(robot, q, terrain, iterations=30):
    """Turn each ankle (pitch, roll) until its sole's normal is the plate's normal under it."""
    model = robot.model
    data = model.createData()
    q = q.copy()
    for _ in range(iterations):
        pin.framesForwardKinematics(model, data, q)
        step = np.zeros(model.nv)
        for sole in SOLES:
            fid = model.getFrameId(sole)
            z = data.oMf[fid].rotation[:, 2]
            n = terrain.normal(data.oMf[fid].translation[None, :2])[0]
            err = np.cross(z, n)  # the rotation that takes z onto n, to first order
            jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[3:]
            cols = [model.joints[model.getJointId(j)].idx_v for j in ANKLES[sole]]
            step[cols] = np.linalg.lstsq(jac[:, cols], err, rcond=None)[0]
        q = pin.integrate(model, q, step)
    return q


def margin(region, xy):
    d = _polygon.boundary_distance(region.inner, np.atleast_2d(xy))[0]
    return d if region.contains(xy) else -d


def main(save=False):
    terrain = plates()
    robot = poise.robots.load_robot("talos")
    q = align_soles(robot, robot.references["half_sitting"], terrain)
    st = poise.robots.stance(robot, q, SOLES, terrain, mu=MU, soles=HALF_SOLE)
    tilt = np.degrees(np.arccos(st.contacts.normals[::4, 2]))
    print(f"Talos: mass {st.mass:.1f} kg, CoM {np.round(st.com, 3).tolist()} m; plates tilted {np.round(tilt, 1).tolist()} deg; "
          f"soles moved onto the plates by at most {np.abs(st.offsets).max() * 1e3:.1f} mm")
    reg = poise.region(st.contacts)  # eight corner contacts: the certified numeric method
    print(f"two soles (8 corners, {reg.method}): area {reg.area * 1e4:.1f} cm^2, gap {reg.gap:.1e}, "
          f"support polygon {_polygon.area(st.contacts.support_polygon) * 1e4:.1f} cm^2")
    print(f"CoM margin: {margin(reg, st.com_xy) * 1e3:.1f} mm")
    centres = st.contacts.points.reshape(2, 4, 3).mean(axis=1)
    points = poise.Contacts(centres, st.contacts.normals[::4], MU)
    preg = poise.region(points)
    print(f"two point feet at the sole centres: status {preg.status}, area {preg.area * 1e4:.3f} cm^2")
    for label, xy in (("CoM", st.com_xy), ("CoM + 5 cm forward", st.com_xy + [0.05, 0.0]),
                      ("CoM + 12 cm forward", st.com_xy + [0.12, 0.0])):
        print(f"  {label:>20}: soles {'hold' if reg.contains(xy) else 'do not hold'}, "
              f"point feet {'hold' if preg.contains(xy) else 'do not hold'}")
    if save:
        import matplotlib

        matplotlib.use("Agg")
        from poise.plot import plot_region, save_figure

        ax = plot_region(reg, com=st.com_xy, title="Talos, soles on two tilted plates (mu = 0.5)")
        out = Path(__file__).resolve().parents[1] / "docs" / "images" / "talos_plates.png"
        save_figure(ax, out)
        print(f"wrote {out}")


if __name__ == "__main__":
    main(save="--save" in sys.argv[1:])
