"""Figure: typed boundary pieces of the quadruped (mu 0.3) and hexapod scenes, with the simulated
critical CoM positions of `poise experiment` overlaid (docs/images/pieces.png).

    PYTHONPATH=src python benchmarks/pieces_figure.py
"""

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import poise  # noqa: E402
from poise.pieces import typed_pieces  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
COLORS = {"two-contact": "tab:blue", "SSI": "tab:green", "SSS": "tab:red", "R0S4": "tab:purple", "R0S5": "tab:orange"}


def panel(ax, contacts, title, exp_json):
    reg = poise.region(contacts)
    pieces = typed_pieces(reg)
    sp = contacts.support_polygon
    ax.fill(sp[:, 0], sp[:, 1], color="0.92", zorder=0, label="support polygon")
    seen = set()
    for p in pieces:
        lab = p.type if p.type not in seen else None
        seen.add(p.type)
        ax.plot(p.points[:, 0], p.points[:, 1], color=COLORS.get(p.type, "k"), lw=2.5, label=lab)
        ax.plot(*p.points[[0, -1]].T, "k.", ms=4)
    ax.plot(contacts.points[:, 0], contacts.points[:, 1], "k^", ms=7)
    for i, x in enumerate(contacts.points):
        ax.annotate(f"x{i + 1}", x[:2], textcoords="offset points", xytext=(4, 4), fontsize=8)
    if exp_json.exists():
        d = json.loads(exp_json.read_text())
        crit = np.array([r["critical_xy"] for r in d["rays"]])
        # the onset motion as predicted: the pieces' active sets, the zero-force feet moved by the
        # onset twist (poise.onset_twist), both read with the simulator's marker rule
        ok = np.array([r.get("match_twist", r["match"]) for r in d["rays"]])
        ax.plot(crit[ok, 0], crit[ok, 1], "o", mfc="none", mec="k", ms=7, label="simulated, motion matches")
        if (~ok).any():
            ax.plot(crit[~ok, 0], crit[~ok, 1], "x", color="k", ms=7, label="simulated, motion differs")
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=3)


def main():
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    q = poise.scene("quadruped-rough")
    q = poise.Contacts(q.points, q.normals, 0.3)
    panel(axes[0], q, "quadruped-rough, mu 0.3", ROOT / "benchmarks/results/experiment_quadruped_mu0.3.json")
    panel(axes[1], poise.scene("hexapod-rough"), "hexapod-rough", ROOT / "benchmarks/results/experiment_hexapod.json")
    out = ROOT / "docs/images/pieces.png"
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
