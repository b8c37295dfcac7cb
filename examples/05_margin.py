"""How close a CoM is to failing and how it would fail: the margin over the paper's tripod region,
the deepest CoM, and one CoM's nearest boundary point with the motion that starts there.

Draws the analytic region of ``paper-experiment`` with its typed boundary (two-contact segments:
tip-over; SSI: roll and slide; SSS: all slide), a heat map and contour lines of the margin
(``Region.margin``, signed distance [mm], positive inside), the deepest CoM with its largest disc
(``Region.center``), and for one CoM the nearest boundary point, its piece and onset motion
(``Region.nearest``). With ``--save`` it writes docs/images/margin.png (or the path in
``POISE_MARGIN_PNG``); without, it prints the figures only (as the tests run it).

Run: python examples/05_margin.py [--save]
"""

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import poise  # noqa: E402

OUT = Path(os.environ.get("POISE_MARGIN_PNG", Path(__file__).resolve().parents[1] / "docs" / "images" / "margin.png"))
COLORS = {"two-contact": "tab:blue", "SSI": "tab:orange", "SSS": "tab:red"}
ONSET = {"lift": "tip-over (a contact lifts)", "roll": "roll and slide", "slide": "all contacts slide"}
MM = 1000.0

stance = poise.scene("paper-experiment")
region = poise.region(stance, tol=1e-6)
xy, radius = center = region.center()
com = np.array([-0.010, -0.012])  # a CoM to ask about
near = region.nearest(com)

print(region)
print(f"deepest CoM ({xy[0] * MM:.2f}, {xy[1] * MM:.2f}) mm, margin {radius * MM:.2f} mm "
      f"(certified <= {center.radius_upper * MM:.2f} mm)")
print(f"CoM ({com[0] * MM:.1f}, {com[1] * MM:.1f}) mm: margin {near.margin * MM:.2f} mm; nearest boundary point "
      f"({near.point[0] * MM:.2f}, {near.point[1] * MM:.2f}) mm on the {near.type} piece: onset {near.onset}, "
      f"motion {near.motion}")

# the margin on a grid over the stance (a million points per second or so)
pts = stance.points[:, :2]
lo = np.minimum(region.outer.min(axis=0), pts.min(axis=0))
hi = np.maximum(region.outer.max(axis=0), pts.max(axis=0))
pad = 0.08 * (hi - lo)
gx, gy = np.meshgrid(np.linspace(lo[0] - pad[0], hi[0] + pad[0], 600), np.linspace(lo[1] - pad[1], hi[1] + pad[1], 400))
m = region.margin(np.stack([gx, gy], axis=-1))

fig, ax = plt.subplots(figsize=(8.0, 5.4), layout="constrained")
vmax = 1.2 * radius * MM
hm = ax.pcolormesh(gx * MM, gy * MM, np.clip(m * MM, -vmax, vmax), cmap="RdBu", vmin=-vmax, vmax=vmax,
                   shading="auto")
fig.colorbar(hm, ax=ax, label="margin [mm] (positive: feasible)", extend="min", shrink=0.8)
cs = ax.contour(gx * MM, gy * MM, m * MM, levels=[-30, -20, -10, 10, 20, 30], colors="k", linewidths=0.5, alpha=0.6)
ax.clabel(cs, fmt="%g mm", fontsize=7)
seen = set()
for piece in region.pieces:
    p = piece.points * MM
    onset = {"two-contact": "lift", "SSI": "roll", "SSS": "slide"}[piece.type]
    label = None if piece.type in seen else f"{piece.type}: {ONSET[onset]}"
    seen.add(piece.type)
    ax.plot(p[:, 0], p[:, 1], color=COLORS[piece.type], lw=3, solid_capstyle="round", label=label)
ax.add_patch(plt.Circle(xy * MM, radius * MM, fill=False, ls="--", lw=1.5, color="k"))
ax.plot(*(xy * MM), "k*", ms=13, label=f"deepest CoM, margin {radius * MM:.1f} mm (its disc dashed)")
ax.plot(*(com * MM), "o", color="purple", ms=7, label=f"a CoM, margin {near.margin * MM:.1f} mm")
ax.annotate("", xy=near.point * MM, xytext=com * MM, arrowprops={"arrowstyle": "->", "color": "purple", "lw": 1.8})
ax.plot(*(near.point * MM), "s", color="purple", ms=6,
        label=f"its nearest boundary point: {near.type}, onset '{near.onset}'")
ax.plot(pts[:, 0] * MM, pts[:, 1] * MM, "k^", ms=8, label="contacts")
for i, p in enumerate(pts * MM):
    ax.annotate(f"x{i + 1}", p, textcoords="offset points", xytext=(6, 4))
ax.set_xlim(gx.min() * MM, gx.max() * MM)
ax.set_ylim(gy.min() * MM, gy.max() * MM)
ax.set_aspect("equal")
ax.set_xlabel("CoM x [mm]")
ax.set_ylabel("CoM y [mm]")
ax.set_title(f"paper-experiment (mu = {stance.mu[0]:g}): margin, deepest CoM, nearest failure", fontsize=10)
fig.legend(loc="outside lower center", ncol=2, fontsize=7.5, frameon=False)
if "--save" in sys.argv[1:] or "POISE_MARGIN_PNG" in os.environ:
    OUT.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT, dpi=130)
    print(f"wrote {OUT}")
plt.close(fig)
