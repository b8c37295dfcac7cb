"""SSS sliding directions: the simulator against three predictions (issue 15, item 5).

For every ray of the virtual experiment that crosses an SSS piece of a tripod's region and is seen
with all three feet sliding, the angle between each foot's simulated slip direction (at the first
moving 1 mm step) and

* ``friction``: "against the friction force": minus the tangential part of the witness force at
  the predicted crossing (what ``RayResult.direction_errors`` measures);
* ``twist``: the slip of the onset twist (``poise.onset_twist``) at the crossing: the exact one
  where it exists, else the nearest kinematic twist (feet on their plates, directions in least
  squares);
* ``dynamic``: the rigid-body onset from rest at the simulated CoM (``poise.sim.sliding_onsets_all3``:
  Newton-Euler with Coulomb friction locked against the slip, the simulated body's mass and
  inertia), the root nearest the simulated motion;

and, from the same trial re-run with its history recorded, the simulator's own friction force
(the tangential contact force averaged over the checks from the first at which the largest slip
passes 10 % of its final value, zero-force checks included):

* ``sim_friction``: the angle between the simulated slip and minus that mean friction force (0 for
  Coulomb's law: friction opposes the slip);
* ``friction_vs_sim_friction``: the angle between the predicted friction direction and minus that
  mean friction force;
* ``zero_force``: the fraction of those checks at which the foot's normal force is zero.

Also printed per stance: the onset twist's status and residual at each SSS crossing.

Run::

    PYTHONPATH=src python benchmarks/onset_directions.py [--rays 24] [--json out.json]

The stances: the paper's experiment at mu 0.26 and 0.35, the motivational tripod, and the random
tame tripods of ``benchmarks/results/experiment.json`` (their stored contacts).
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np

import poise
from poise.sim import experiment, simulate, sliding_onsets_all3
from poise.sim.mujoco_model import body_inertia
from poise.sim.predict import predict_along_ray

HERE = pathlib.Path(__file__).resolve().parent


def _tangent_unit(v, n):
    t = v - (v @ n) * n
    nt = np.linalg.norm(t)
    return t / nt if nt > 0 else None


def _angle(a, b):
    return float(np.degrees(np.arccos(np.clip(a @ b, -1.0, 1.0))))


def stances():
    yield "paper-experiment mu 0.26", poise.scene("paper-experiment")
    yield "paper-experiment mu 0.35", poise.scene("paper-experiment", mu=0.35)
    yield "motivational", poise.scene("motivational")
    path = HERE / "results" / "experiment.json"
    if path.exists():
        data = json.loads(path.read_text())
        for entry in data.get("random", []):
            c = entry["contacts"]
            yield f"random seed {entry['seed']}", poise.Contacts(c["points"], c["normals"], c["mu"])


def analyse(name, contacts, rays):
    region = poise.region(contacts)
    res = experiment(contacts, rays=rays, region=region)
    out = []
    for r in res.rays:
        if r.predicted_type != "SSS":
            continue
        seen = r.seen_motion
        row = {"stance": name, "ray_deg": float(np.degrees(r.angle)), "seen": seen, "twist_status": r.twist_status}
        if sorted(seen["slide"]) != [0, 1, 2]:
            row["note"] = "not all three seen sliding"
            out.append(row)
            continue
        feet = r.grid_trial.feet
        sim = {i: feet[i].direction for i in range(3)}
        fr = {i: _angle(sim[i], d) for i, d in r.predicted_sliding_directions.items()}
        twist = predict_along_ray(region, res.start, r.direction)["twist"]
        xi = twist.twist if twist.twist is not None else twist.nearest
        tw = {}
        if xi is not None:
            vel = twist.velocity_at(contacts.points, nearest=twist.twist is None)
            for i in range(3):
                d = _tangent_unit(vel[i], contacts.normals[i])
                if d is not None:
                    tw[i] = _angle(sim[i], d)
        mass, com, inertia = body_inertia(contacts, r.grid_xy)
        roots = sliding_onsets_all3(contacts, r.grid_xy, mass=mass, com=com, inertia=inertia)
        dyn = None
        for root in roots:
            xi = root["twist"]
            v, w = xi[:3], xi[3:] / contacts.scale
            c3 = np.array([r.grid_xy[0], r.grid_xy[1], com[2]])
            ang = {}
            for i in range(3):
                d = _tangent_unit(v + np.cross(w, contacts.points[i] - c3), contacts.normals[i])
                ang[i] = _angle(sim[i], d) if d is not None else 180.0
            if dyn is None or max(ang.values()) < max(dyn.values()):
                dyn = ang
        trial = simulate(contacts, r.grid_xy, record=True)
        h = trial.history
        total = np.linalg.norm(h["slip"], axis=2).max(axis=1)
        sel = total > 0.1 * total[-1]
        simf, fvs, zero = {}, {}, {}
        for i in range(3):
            n = contacts.normals[i]
            fn = h["forces"][sel, i] @ n
            ft = (h["forces"][sel, i] - fn[:, None] * n).mean(axis=0)
            if np.linalg.norm(ft) == 0:
                continue
            simf[i] = _angle(sim[i], -ft / np.linalg.norm(ft))
            if i in r.predicted_sliding_directions:
                fvs[i] = _angle(r.predicted_sliding_directions[i], -ft / np.linalg.norm(ft))
            zero[i] = float((fn <= 1e-9).mean())
        row.update(
            friction=fr, twist=tw, dynamic=dyn, n_dynamic_roots=len(roots),
            sim_friction=simf, friction_vs_sim_friction=fvs, zero_force=zero,
        )
        out.append(row)
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rays", type=int, default=24)
    ap.add_argument("--json", default=None)
    args = ap.parse_args(argv)
    rows = []
    t0 = time.perf_counter()
    for name, c in stances():
        got = analyse(name, c, args.rays)
        rows += got
        for row in got:
            if "friction" not in row:
                print(f"{name:26s} {row['ray_deg']:6.1f}  {row.get('note', '')}")
                continue

            def fmt(d):
                return "-" if d is None else " ".join(f"{d[i]:5.1f}" for i in sorted(d))

            print(
                f"{name:26s} {row['ray_deg']:6.1f}  twist {row['twist_status']:<12s} friction [{fmt(row['friction'])}]  "
                f"twist [{fmt(row['twist'])}]  dynamic [{fmt(row['dynamic'])}] ({row['n_dynamic_roots']} roots)  "
                f"sim slip vs sim friction [{fmt(row['sim_friction'])}]  predicted vs sim friction "
                f"[{fmt(row['friction_vs_sim_friction'])}]"
            )
    print()
    for key in ("friction", "twist", "dynamic", "sim_friction", "friction_vs_sim_friction"):
        vals = [v for row in rows if row.get(key) for v in row[key].values()]
        if vals:
            a = np.array(vals)
            print(
                f"{key:24s}: {len(a)} foot directions, median {np.median(a):.1f} deg, 90th pct "
                f"{np.percentile(a, 90):.1f} deg, max {a.max():.1f} deg"
            )
    print(f"total {time.perf_counter() - t0:.0f} s")
    if args.json:
        pathlib.Path(args.json).write_text(json.dumps(rows, indent=1, default=float))


if __name__ == "__main__":
    main()
