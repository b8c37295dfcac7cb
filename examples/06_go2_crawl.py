"""A Unitree Go2 standing on wet rubble (mu = 0.3): the region of each support tripod of a crawl gait, the four-foot
region, and the CoM's margin along the gait.

The robot's URDF comes from example-robot-data and its kinematics from Pinocchio (the `robots`
extra). The rubble is a height map (smooth bumps of a few cm and a 4 cm step under the front feet);
each leg is bent (a few Gauss-Newton steps on its three joints) until its foot touches the ground,
and `poise.robots.stance` then reads the contacts, with the terrain's normals, and the CoM.

A crawl lifts one leg at a time (RL, FL, RR, FR): before each lift the CoM shifts, on four feet,
into the region of the tripod that stays down (analytic, with typed boundary pieces); during the
lift it rests there. The CoM's margin is its signed distance to the boundary of the region of the
feet on the ground at that moment (positive inside).

Run: python examples/06_go2_crawl.py [--save]   (--save writes docs/images/go2_crawl.png)
"""

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

import poise
from poise import _polygon

FEET = ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]
CRAWL = ["RL_foot", "FL_foot", "RR_foot", "FR_foot"]  # the swing order of a crawl
FOOT_RADIUS = 0.023  # the Go2's foot frame is the centre of its spherical foot
MU = 0.3  # wet rock


def rubble(seed=0):
    """Smooth random bumps (about +-2 cm) and a 4 cm step under the front feet, on a 2 cm grid."""
    rng = np.random.default_rng(seed)
    xs = np.arange(-0.8, 0.8 + 1e-9, 0.02)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    h = np.zeros_like(X)
    for cx, cy, r, a in zip(rng.uniform(-0.6, 0.6, 25), rng.uniform(-0.6, 0.6, 25), rng.uniform(0.05, 0.1, 25),
                            rng.uniform(-0.03, 0.03, 25)):
        h += a * np.exp(-((X - cx) ** 2 + (Y - cy) ** 2) / r**2)
    h += 0.04 / (1 + np.exp(-(X - 0.08) / 0.01))  # a smoothed step at x = 8 cm
    return poise.terrain.HeightMap(h, 0.02, origin=(-0.8, -0.8))


def touch_down(robot, q, terrain, iterations=20):
    """Bend each leg (its own three joints, base fixed) until its foot rests on the terrain."""
    model = robot.model
    data = model.createData()
    q = q.copy()
    for _ in range(iterations):
        pin.framesForwardKinematics(model, data, q)
        step = np.zeros(model.nv)
        for foot in FEET:
            fid = model.getFrameId(foot)
            p = data.oMf[fid].translation
            target = terrain.height(p[None, :2])[0] + FOOT_RADIUS
            jac = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)[2]  # the z row
            leg = np.flatnonzero(np.abs(jac[6:]) > 1e-9) + 6  # this leg's joints
            j = jac[leg]
            step[leg] += j * (target - p[2]) / (j @ j + 1e-6)
        q = pin.integrate(model, q, step)
    return q


def margin(region, xy):
    """Signed distance from CoM positions to the region's boundary [m], positive inside."""
    xy = np.atleast_2d(xy)
    d = _polygon.boundary_distance(region.inner, xy)
    return np.where(region.contains(xy), d, -d)


def centroid(poly):
    """Area centroid of a polygon, counter-clockwise, shape (2,) [m]."""
    x, y = poly.T
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (3 * cross.sum())


def main(save=False):
    terrain = rubble()
    robot = poise.robots.load_robot("go2")
    q = touch_down(robot, robot.references["standing"], terrain)
    st = poise.robots.stance(robot, q, FEET, terrain, mu=MU)
    print(f"Go2 on rubble: mass {st.mass:.2f} kg, CoM {np.round(st.com, 3).tolist()} m, "
          f"feet moved onto the ground by at most {np.abs(st.offsets).max() * 1e3:.2f} mm")
    tilt = np.degrees(np.arccos(st.contacts.normals[:, 2]))
    print("ground under the feet: z =", np.round(st.contacts.points[:, 2], 3).tolist(), "m, tilt",
          np.round(tilt, 1).tolist(), "deg")

    four = poise.region(st.contacts)
    print(f"four feet ({four.method}): area {four.area * 1e4:.1f} cm^2, margin of the CoM {margin(four, st.com_xy)[0] * 1e3:.1f} mm")
    tripods = {}
    for swing in CRAWL:
        keep = [i for i, f in enumerate(FEET) if f != swing]
        c = poise.Contacts(st.contacts.points[keep], st.contacts.normals[keep], st.contacts.mu[keep], name=f"no {swing}")
        reg = poise.region(c)  # tame tripods: the analytic boundary with typed pieces
        tripods[swing] = reg
        kinds = {}
        for piece in reg.pieces:
            kinds[piece.type] = kinds.get(piece.type, 0) + 1
        print(f"  lift {swing}: {reg.method} region, area {reg.area * 1e4:.1f} cm^2, pieces {kinds}")

    # the CoM path: shift on four feet to the centroid of the next tripod's region, then hold
    # there while the leg swings
    path, support = [st.com_xy], []
    for swing in CRAWL:
        target = centroid(tripods[swing].inner)
        seg = np.linspace(path[-1], target, 21)[1:]
        path.extend(seg)
        support.extend([four] * len(seg))
        path.extend([target] * 10)
        support.extend([tripods[swing]] * 10)
    path = np.array(path[1:])
    margins = np.array([margin(reg, p)[0] for reg, p in zip(support, path)])
    print(f"CoM margin along the gait: min {margins.min() * 1e3:.1f} mm, median {np.median(margins) * 1e3:.1f} mm "
          f"({'always inside' if (margins > 0).all() else 'LEAVES the region'})")
    for swing in CRAWL:
        held = [m for reg, m in zip(support, margins) if reg is tripods[swing]]
        print(f"  while {swing} swings: margin {held[0] * 1e3:.1f} mm")
    if save:
        draw(terrain, st, four, tripods, path, margins, support)


def draw(terrain, st, four, tripods, path, margins, support):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5.2), gridspec_kw={"width_ratios": [1.25, 1]})
    ext = terrain.extent
    ax.imshow(terrain.heights.T * 100, origin="lower", extent=[*ext[0], *ext[1]], cmap="gist_earth", alpha=0.55)
    colors = {"RL_foot": "tab:blue", "FL_foot": "tab:orange", "RR_foot": "tab:green", "FR_foot": "tab:red"}
    poly = np.vstack([four.inner, four.inner[:1]])
    ax.fill(*four.inner.T, color="0.6", alpha=0.5, label="four feet")
    ax.plot(*poly.T, color="0.3", lw=1)
    for swing, reg in tripods.items():
        p = np.vstack([reg.inner, reg.inner[:1]])
        ax.plot(*p.T, color=colors[swing], lw=2, label=f"tripod while {swing} swings")
    ax.plot(*path.T, color="k", lw=1, ls="--")
    sc = ax.scatter(*path.T, c=margins * 1e3, cmap="viridis", s=12, zorder=5)
    fig.colorbar(sc, ax=ax, label="CoM margin [mm]", shrink=0.8)
    ax.plot(*st.contacts.points[:, :2].T, "ko", ms=6)
    ax.set_xlim(-0.35, 0.3)
    ax.set_ylim(-0.3, 0.3)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("Go2 on rubble (height map shaded): feasible CoM regions")
    ax.legend(loc="lower left", fontsize=8)
    bx.plot(np.arange(len(margins)), margins * 1e3, "k-")
    for swing, reg in tripods.items():
        idx = [i for i, r in enumerate(support) if r is reg]
        bx.axvspan(idx[0] - 0.5, idx[-1] + 0.5, color=colors[swing], alpha=0.25, label=f"{swing} swings")
    bx.axhline(0, color="r", lw=0.8)
    bx.set_xlabel("gait step")
    bx.set_ylabel("margin of the CoM [mm]")
    bx.set_title("signed distance to the current support's region")
    bx.legend(fontsize=8)
    fig.tight_layout()
    out = Path(__file__).resolve().parents[1] / "docs" / "images" / "go2_crawl.png"
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main(save="--save" in sys.argv[1:])
