"""Cost of the adapters (issue 13): robot stances, terrain queries, reading a MuJoCo simulation.

Each line gives the median, 90th percentile and maximum over repeated calls, and a baseline timed in
the same run (a MuJoCo step), since the machine is shared and timings are noisy.

Run: python benchmarks/bench_adapters.py   (needs the robots, terrain and sim extras)
"""

import time

import mujoco
import numpy as np
import trimesh

import poise
import poise.robots as robots

FEET = ["FL_foot", "FR_foot", "RL_foot", "RR_foot"]


def stats(f, n):
    t = []
    for _ in range(n):
        a = time.perf_counter()
        f()
        t.append(time.perf_counter() - a)
    t = np.array(t) * 1e3
    return f"median {np.median(t):.3f} ms, p90 {np.percentile(t, 90):.3f} ms, max {t.max():.3f} ms (n={n})"


def main():
    a = time.perf_counter()
    robots.load_robot("go2")
    print(f"go2 first load (URDF parse, cached after): {(time.perf_counter() - a) * 1e3:.1f} ms")
    print("stance go2, no terrain:", stats(lambda: robots.stance("go2", "standing", FEET, mu=0.6), 50))
    rng = np.random.default_rng(0)
    xs = np.arange(-0.8, 0.8 + 1e-9, 0.02)
    X, Y = np.meshgrid(xs, xs, indexing="ij")
    hm = poise.terrain.HeightMap(0.02 * np.sin(9 * X) * np.cos(7 * Y), 0.02, (-0.8, -0.8))
    print("stance go2 on an 81x81 height map:",
          stats(lambda: robots.stance("go2", "standing", FEET, hm, mu=0.6, max_offset=None), 50))
    pts = rng.uniform(-0.7, 0.7, (10000, 2))
    print("HeightMap (bicubic) query, 4 points:", stats(lambda: hm.query(pts[:4]), 200))
    print("HeightMap (bicubic) query, 10000 points:", stats(lambda: hm.query(pts), 20))
    sphere = trimesh.creation.icosphere(subdivisions=5)
    mesh = poise.terrain.Mesh(sphere.vertices, sphere.faces)
    print(f"Mesh ({len(sphere.faces)} faces) query, 4 points:", stats(lambda: mesh.query(pts[:4] * 0.5), 50))
    xml = """<mujoco><worldbody><geom type="plane" size="2 2 0.1"/>
      <body name="box" pos="0 0 0.0499"><freejoint/><geom type="box" size="0.2 0.1 0.05"/></body>
      </worldbody></mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    print(f"from_mujoco, {data.ncon} contacts:", stats(lambda: poise.Contacts.from_mujoco(model, data), 200))
    print("baseline mj_step, same run:", stats(lambda: mujoco.mj_step(model, data), 200))


if __name__ == "__main__":
    main()
