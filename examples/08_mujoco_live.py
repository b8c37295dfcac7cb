"""A MuJoCo scene stepped to rest, with its region and the CoM's margin read live from the simulation.

A rigid four-legged table (legs of different lengths, sphere feet, elliptic Coulomb cones,
mu = 0.5) is dropped on four blocks of different heights and tilts and stepped until it rests. `poise.Contacts.from_mujoco`
reads the simulation's active contacts (normals out of the blocks into the feet), and
`poise.com_from_mujoco` the table's subtree CoM. A payload then slides slowly along the table
(a position-controlled slide joint), moving the CoM; the CoM's margin (its signed distance to the
boundary of the region of the current contacts) is printed as it goes, and the feet watched: while
the CoM is inside the region of the resting contacts the table stays down, and once it leaves
that region the table tips.

Run: python examples/08_mujoco_live.py [--save]   (--save writes docs/images/mujoco_live.png)
"""

import sys
from pathlib import Path

import mujoco
import numpy as np

import poise
from poise import _polygon

MU = 0.5
FEET = [(0.25, 0.15), (-0.25, 0.15), (-0.25, -0.15), (0.25, -0.15)]
LEGS = [0.2, 0.23, 0.17, 0.21]  # leg lengths [m]: the four blocks' tops are at different heights
TILTS = [(8.0, -5.0), (-6.0, 0.0), (0.0, 10.0), (-4.0, -7.0)]  # each block's tilt about x, then y [deg]
RADIUS = 0.02
HEIGHT = 0.32  # of the table's top when it rests level [m]


def quat(rx, ry):
    """MuJoCo quaternion (w, x, y, z) of a rotation about x by rx, then about y by ry [deg]."""
    a, b = np.radians(rx) / 2, np.radians(ry) / 2
    qx = np.array([np.cos(a), np.sin(a), 0, 0])
    qy = np.array([np.cos(b), 0, np.sin(b), 0])
    w1, x1, y1, z1 = qy
    w2, x2, y2, z2 = qx
    return [w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2]


def build():
    blocks = ""
    for i, ((x, y), leg, (rx, ry)) in enumerate(zip(FEET, LEGS, TILTS)):
        q = quat(rx, ry)
        w, v = q[0], np.array(q[1:])
        normal = np.array([0, 0, 1.0]) + 2 * w * np.cross(v, [0, 0, 1.0]) + 2 * np.cross(v, np.cross(v, [0, 0, 1.0]))
        # each block's top face touches its foot's sphere when the table rests level
        centre = np.array([x, y, HEIGHT - leg]) - (RADIUS + 0.05) * normal
        blocks += (f'<body name="block{i}" pos="{" ".join(map(str, centre))}" quat="{" ".join(map(str, q))}">'
                   f'<geom type="box" size="0.12 0.12 0.05" rgba="0.6 0.55 0.5 1"/></body>')
    legs = "".join(
        f'<geom type="capsule" fromto="{x} {y} 0 {x} {y} {-leg}" size="0.012" contype="0" conaffinity="0" mass="0.2"/>'
        f'<geom name="foot{i}" type="sphere" pos="{x} {y} {-leg}" size="{RADIUS}" mass="0.1"/>'
        for i, ((x, y), leg) in enumerate(zip(FEET, LEGS))
    )
    xml = f"""<mujoco>
      <option timestep="0.001" cone="elliptic" impratio="10"/>
      <default><geom friction="{MU} 0.005 0.0001" condim="3" solref="0.004 1"/></default>
      <worldbody>{blocks}
        <body name="table" pos="0 0 {HEIGHT + 0.002}"><freejoint/>
          <geom type="box" size="0.3 0.18 0.02" mass="4" contype="0" conaffinity="0"/>{legs}
          <body name="payload" pos="0 0 0.06"><joint name="slide" type="slide" axis="1 0 0" range="-0.6 0.6"/>
            <geom type="box" size="0.05 0.05 0.04" mass="6" contype="0" conaffinity="0" rgba="0.8 0.2 0.2 1"/></body>
        </body>
      </worldbody>
      <actuator><position joint="slide" kp="4000" kv="200"/></actuator>
    </mujoco>"""
    return mujoco.MjModel.from_xml_string(xml)


def margin(region, xy):
    d = _polygon.boundary_distance(region.inner, np.atleast_2d(xy))[0]
    return d if region.contains(xy) else -d


def main(save=False):
    model = build()
    data = mujoco.MjData(model)
    while data.time < 1.5:  # drop and settle
        mujoco.mj_step(model, data)
    speed = np.abs(data.qvel[:6]).max()
    contacts = poise.Contacts.from_mujoco(model, data, bodies="table", name="table at rest")
    com, mass = poise.com_from_mujoco(model, data, "table")
    reg = poise.region(contacts)
    print(f"at rest after {data.time:.1f} s (speed {speed:.1e}): {contacts.k} contacts, mu {contacts.mu.tolist()}, "
          f"tilts {np.round(np.degrees(np.arccos(contacts.normals[:, 2])), 1).tolist()} deg")
    print(f"region ({reg.method}): area {reg.area * 1e4:.1f} cm^2; CoM {np.round(com, 3).tolist()} m, "
          f"mass {mass:.2f} kg, margin {margin(reg, com[:2]) * 1e3:.1f} mm")

    # slide the payload slowly toward +x and watch the margin and the feet
    rest_z = data.xpos[model.body("table").id][2]
    log, regions, last_points = [], [reg], contacts.points
    print("margin: to the region of the contacts at rest; live: to the region of the current contacts")
    print(f"{'t [s]':>6} {'payload [m]':>11} {'CoM x [mm]':>10} {'margin [mm]':>11} {'live [mm]':>11} {'contacts':>8} {'table rise [mm]':>15}")
    while data.time < 7.0:
        data.ctrl[0] = min(0.55, 0.1 * (data.time - 1.5))
        mujoco.mj_step(model, data)
        if round(data.time * 1000) % 250:
            continue
        com, _ = poise.com_from_mujoco(model, data, "table")
        rise = (data.xpos[model.body("table").id][2] - rest_z) * 1e3
        try:
            c = poise.Contacts.from_mujoco(model, data, bodies="table")
        except poise.InputError:
            c = None
        if c is not None and (c.k != len(last_points) or np.abs(c.points - last_points).max() > 1e-3):
            reg, last_points = poise.region(c), c.points  # the contacts moved: a new region
            regions.append(reg)
        m = margin(regions[0], com[:2])
        live = margin(reg, com[:2]) if c is not None else float("nan")
        log.append((data.time, data.qpos[7], com[0], m, live, 0 if c is None else c.k, rise))
        print(f"{data.time:6.2f} {data.qpos[7]:11.3f} {com[0] * 1e3:10.1f} {m * 1e3:11.1f} {live * 1e3:11.1f} "
              f"{log[-1][5]:8d} {rise:15.1f}")
    log = np.array(log)
    ok = log[:, 3] > 0
    tipped = log[:, 6] > 1.0
    print(f"while the CoM is inside the resting region the table rose at most {log[ok, 6].max():.2f} mm; "
          + (f"it tipped (rose > 1 mm) at t = {log[tipped, 0][0]:.2f} s, the CoM {-log[tipped, 3][0] * 1e3:.1f} mm outside"
             if tipped.any() else "it never tipped"))
    if save:
        draw(regions[0], log)


def draw(reg, log):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from poise.plot import plot_region, save_figure

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5))
    plot_region(reg, ax=ax, legend=False, title="MuJoCo table at rest: region from data.contact")
    ax.plot(log[:, 2] * 1e3, np.zeros(len(log)), "k.", ms=4)
    bx.plot(log[:, 0], log[:, 3] * 1e3, "b-", label="CoM margin, region at rest [mm]")
    bx.plot(log[:, 0], log[:, 4] * 1e3, "c--", label="CoM margin, live contacts [mm]")
    bx.plot(log[:, 0], log[:, 6], "r-", label="table rise [mm]")
    bx.set_ylim(-120, 200)
    bx.axhline(0, color="k", lw=0.6)
    bx.set_xlabel("simulated time [s]")
    bx.set_title("the payload slides toward +x")
    bx.legend()
    fig.tight_layout()
    out = Path(__file__).resolve().parents[1] / "docs" / "images" / "mujoco_live.png"
    save_figure(fig, out)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(save="--save" in sys.argv[1:])
