"""The region of a real quadruped verified in MuJoCo: a Unitree Go2 (example-robot-data's URDF) with its
joints locked, its four feet on uneven plates tilted 12-20 deg (mu = 0.3), and a 5 kg payload moved
along rays until the robot tips or slips.

Stances: the four feet, and each support tripod of a crawl (one foot lifted 6 cm, its leg bent).
The robot is one rigid body with Pinocchio's composite mass, CoM and inertia; its feet are the
URDF's convex collision meshes, touching the plates at their lowest vertex along each plate's
normal (see `poise.sim.robot_experiment`). For each ray: at rest at 0.97 and moving at 1.03 of the
predicted distance, the critical CoM by bisection to 0.1 mm, and the feet that lift or slide at the
onset against the prediction at the crossing (the numeric region's support-point labels for four
feet, the analytic pieces for tripods).

Two controls follow the study: the same rays with point feet (1 mm spheres whose lowest points are
the same contacts: what the rounded, rolling feet change), and the slip rays again with a stiffer
contact (impedance 0.999 instead of 0.99: what MuJoCo's contact model changes).

Run: python examples/09_go2_experiment.py [--quick] [--save]
  --quick  two stances, one ray each, bracket 0.5 mm (a few seconds; also the mode under pytest)
  --save   writes benchmarks/results/robot_experiment.json and docs/images/go2_experiment.png
"""

import json
import sys
import time
from pathlib import Path

import numpy as np

from poise.sim import robot_experiment as rx

ROOT = Path(__file__).resolve().parents[1]
PIECE_COLORS = {"SSI": "tab:blue", "SSS": "tab:orange"}


def table(results):
    lines = [
        "| stance | region | rays | at rest at 0.97 | moving at 1.03 | critical-CoM error median / max [mm] "
        "| within 1 mm | onset match (active set) | match or junction neighbour | onset match (twist) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for res in results:
        s = res.summary
        n = s["rays"]
        lines.append(
            f"| {s['stance']} | {s['region_method']} | {n} | {100 * s['rest_inside'] / n:.0f} % "
            f"| {100 * s['moved_outside'] / n:.0f} % | {s['median_abs_error'] * 1e3:.2f} / {s['max_abs_error'] * 1e3:.2f} "
            f"| {s['within_bound']}/{n} | {100 * s['motion_match'] / n:.0f} % | {100 * s['motion_match_or_neighbour'] / n:.0f} % "
            f"| {100 * s['motion_match_twist'] / n:.0f} % |"
        )
    return "\n".join(lines)


def main(quick=False, save=False):
    t0 = time.perf_counter()
    stances = [None, "RL_foot"] if quick else None
    rays = 1 if quick else 12
    refine_tol = 5e-4 if quick else 1e-4

    def progress(i, n, ray):
        d = ray.to_dict()
        print(f"  ray {np.degrees(ray.angle):5.1f} deg: predicted {ray.predicted_distance * 1e3:6.1f} mm "
              f"({ray.predicted['type']}), error {ray.error * 1e3:+.2f} mm, seen {d['seen_motion']}, "
              f"{'match' if ray.match else 'MISMATCH'} (active set), {'match' if ray.match_twist else 'MISMATCH'} (twist)")

    results = []
    for lift in [None, *rx.GO2_FEET] if stances is None else stances:
        st = rx.robot_stance("go2", "standing", rx.GO2_PLATES, lift=lift)
        print(f"{st.name}: robot {st.body.mass:.3f} kg, CoM {np.round(st.body.com, 4).tolist()} m, feet {list(st.feet)}")
        results.append(rx.robot_experiment(st, rays=rays, refine_tol=refine_tol, progress=progress))
    elapsed = time.perf_counter() - t0
    print(table(results))
    print(f"{sum(r.summary['trials'] for r in results)} trials in {elapsed:.1f} s")
    controls = {} if quick else run_controls(results, rays)
    if save:
        out = ROOT / "benchmarks" / "results" / "robot_experiment.json"
        doc = {
            "command": "python examples/09_go2_experiment.py --save",
            "robot": "go2 (example-robot-data), joints locked, standing configuration with legs bent onto the plates",
            "plates": rx.GO2_PLATES,
            "elapsed_s": elapsed,
            "table": table(results),
            "stances": [r.to_dict() for r in results],
            "controls": controls,
        }
        out.write_text(json.dumps(doc, indent=1))
        print(f"wrote {out}")
        draw(results)


def run_controls(results, rays):
    """Point feet on every ray; a stiffer contact on the rays predicted to slip."""
    t0 = time.perf_counter()
    diffs, point_rows = [], []
    for res in results:
        ctl = rx.robot_experiment(res.stance, rays=rays, sim_options={"feet": "point"})
        point_rows.append(ctl)
        diffs.extend((a.critical_distance - b.critical_distance, a.match == b.match) for a, b in zip(res.rays, ctl.rays))
    d = np.abs([x for x, _ in diffs]) * 1e3
    print("point-foot control (1 mm spheres at the same contacts):")
    print(table(point_rows))
    print(f"  |critical(mesh feet) - critical(point feet)|: median {np.median(d):.3f} mm, max {d.max():.3f} mm; "
          f"same onset verdict on {sum(same for _, same in diffs)}/{len(diffs)} rays")
    stiff = []
    for res in results:
        for ray in res.rays:
            if not ray.predicted["motion"]["slide"]:
                continue
            one = rx.robot_experiment(res.stance, rays=1, first_angle=ray.angle, sim_options={"impedance": 0.999})
            stiff.append({"stance": res.stance.name, "ray_deg": float(np.degrees(ray.angle)), "error_d099": ray.error,
                          "error_d0999": one.rays[0].error, "match_d099": ray.match, "match_d0999": one.rays[0].match})
    print("slip rays with a stiffer contact (impedance 0.999 instead of 0.99), error [mm]:")
    for row in stiff:
        print(f"  {row['stance']:14s} {row['ray_deg']:5.0f} deg: {row['error_d099'] * 1e3:+7.2f} -> {row['error_d0999'] * 1e3:+7.2f}")
    elapsed = time.perf_counter() - t0
    print(f"controls in {elapsed:.1f} s")
    return {
        "point_feet": {"table": table(point_rows), "summaries": [r.summary for r in point_rows],
                       "mesh_minus_point_mm": {"median": float(np.median(d)), "max": float(d.max())},
                       "same_onset_verdict": int(sum(same for _, same in diffs)), "rays": len(diffs)},
        "stiff_contact_slip_rays": stiff,
        "elapsed_s": elapsed,
    }


def draw(results):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 3, figsize=(15, 9.5))
    for ax, res in zip(axes.flat, results):
        st, reg = res.stance, res.region
        sp = st.contacts.support_polygon
        ax.fill(*np.vstack([sp, sp[:1]]).T, color="0.9", label="support polygon")
        poly = np.vstack([reg.inner, reg.inner[:1]])
        ax.plot(*poly.T, "k-", lw=1.5, label=f"predicted region ({reg.method})")
        for piece in getattr(reg, "pieces", ()):
            if piece.type != "two-contact":
                ax.plot(*np.asarray(piece.points).T, lw=3, alpha=0.6, color=PIECE_COLORS.get(piece.type, "tab:purple"))
        ax.plot(*st.contacts.points[:, :2].T, "ks", ms=7)
        for p, name in zip(st.contacts.points, st.feet):
            ax.annotate(name.replace("_foot", ""), p[:2], textcoords="offset points", xytext=(5, 5), fontsize=9)
        ax.plot(*st.body.com[:2], "b+", ms=10, mew=2, label="robot's own CoM")
        for ray in res.rays:
            u = np.array([np.cos(ray.angle), np.sin(ray.angle)])
            crit = res.start + ray.critical_distance * u
            ax.plot(*np.array([res.start, crit]).T, color="0.6", lw=0.7)
            ax.plot(*crit, "o", ms=7, mfc="tab:green" if ray.match_twist else "tab:red", mec="k")
        for kind, col in PIECE_COLORS.items():
            ax.plot([], [], lw=3, alpha=0.6, color=col, label=f"{kind} piece (tripods)")
        ax.plot([], [], "o", mfc="tab:green", mec="k", label="critical CoM, onset as predicted (onset twist)")
        ax.plot([], [], "o", mfc="tab:red", mec="k", label="critical CoM, other onset")
        s = res.summary
        ax.set_title(f"{st.name}: error median {s['median_abs_error'] * 1e3:.2f} mm, max {s['max_abs_error'] * 1e3:.2f} mm\n"
                     f"onset match {s['motion_match_twist']}/{s['rays']} (active set alone {s['motion_match']})", fontsize=10)
        ax.set_aspect("equal")
        ax.set_xlim(-0.32, 0.28)
        ax.set_ylim(-0.27, 0.27)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    axes.flat[0].legend(fontsize=7, loc="center", framealpha=0.9)
    bx = axes.flat[-1] if len(results) < 6 else None
    if bx is not None:
        for j, res in enumerate(results):
            err = np.array([r.error for r in res.rays]) * 1e3
            col = ["tab:green" if r.match_twist else "tab:red" for r in res.rays]
            bx.scatter(np.full(len(err), j) + np.linspace(-0.2, 0.2, len(err)), err, c=col, edgecolors="k", s=30)
        bx.axhspan(-1, 1, color="tab:blue", alpha=0.1, label="stated bound, 1 mm")
        bx.axhline(0, color="k", lw=0.7)
        bx.set_xticks(range(len(results)), [r.stance.name.replace("_foot", "") for r in results])
        bx.set_ylabel("critical - predicted distance along the ray [mm]")
        bx.set_title("critical CoM error per ray (red: onset not the predicted one)", fontsize=10)
        bx.legend(fontsize=8)
    fig.suptitle("Go2 (URDF masses, locked joints, mesh feet) on plates tilted 12-20 deg, mu 0.3: MuJoCo vs poise", fontsize=12)
    fig.tight_layout()
    out = ROOT / "docs" / "images" / "go2_experiment.png"
    fig.savefig(out, dpi=100)
    print(f"wrote {out}")


if __name__ == "__main__":
    args = sys.argv[1:]
    # under pytest (tests/test_examples.py runs every example as __main__) the quick mode is used
    main(quick="--quick" in args or "pytest" in sys.modules, save="--save" in args)
