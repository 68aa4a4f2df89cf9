"""Render one vibroshear snapshot (extended XYZ) as a 3D perspective picture.

    vibroshear-render-snapshot SNAP.xyz --out SNAP.png [--frame K] [--dpi N]

The snapshot (a job's trajectory, one frame per snapshot time; results_schema/README.md,
"Snapshots") holds, per sphere, its species (Si grain, Ti shearing plane on top, B
vibrating plane at the bottom; files of older versions: grain, top, bottom), position,
radius and velocity, in units of d; each frame's comment line carries the periodic box
(Lattice, Origin), the time and p, f, A. --frame picks the frame (default: the last). The
picture shows the periodic box with the grains and both planes in three colours,
each sphere drawn as a disc sized to its diameter at its depth in the perspective
view and darkened with distance from the viewer.
"""

import argparse
import math
import os
import sys

import numpy as np

import matplotlib
import matplotlib.ticker
import matplotlib.pyplot as plt
from matplotlib.lines import Line2D
from mpl_toolkits.mplot3d import proj3d

# The reader of the snapshot files (vibroshear.snapshots); its names are names of this module too.
from .snapshots import (SPECIES_ROLE, SnapshotError, parse_comment, parse_frame,  # noqa: F401
                        parse_properties, read_frames, read_snapshot)

SPECIES_COLOUR = {
    "grain": "#e0b04a",   # sand
    "top": "#c8372d",     # shearing plane
    "bottom": "#2f6fb5",  # vibrating plane
}
SPECIES_LABEL = {
    "grain": "grains",
    "top": "shearing plane (moves at $V$ along $x$)",
    "bottom": "vibrating plane, $z_b = A \\sin(2\\pi f t)$",
}
def fmt_num(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return str(text)
    if v == 0:
        return "0"
    e = int(math.floor(math.log10(abs(v))))
    if -2 <= e <= 3:
        return "%.3g" % v
    return "%.2g\\times10^{%d}" % (v / 10.0 ** e, e)


def render(snap, out, dpi=300, elev=16.0, azim=-62.0):
    species, pos, radius = snap["species"], snap["pos"].copy(), snap["radius"]
    if snap["box"] is not None:
        Lx, Ly, _ = snap["box"]
        pos[:, 0] = np.mod(pos[:, 0], Lx)  # periodic in x and y: show the primary image
        pos[:, 1] = np.mod(pos[:, 1], Ly)
    else:
        Lx = pos[:, 0].max() + 0.5
        Ly = pos[:, 1].max() + 0.5
    x0, x1 = 0.0, Lx
    y0, y1 = 0.0, Ly
    z0 = float((pos[:, 2] - radius).min())
    z1 = float((pos[:, 2] + radius).max())

    top = species == "top"
    z_arrow = float(z1 + 1.0) if top.any() else None
    z_hi = z1 + 1.5 if top.any() else z1  # room for the arrow of the shearing velocity

    plt.rcParams.update({"font.size": 10, "axes.labelsize": 11, "legend.fontsize": 8.5})
    fig = plt.figure(figsize=(7.2, 4.3))
    ax = fig.add_subplot(projection="3d")
    ax.set_proj_type("persp", focal_length=1.6)
    ax.view_init(elev=elev, azim=azim)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_zlim(z0, z_hi)
    ax.set_box_aspect((x1 - x0, y1 - y0, z_hi - z0), zoom=0.95)  # room for the axis labels
    ax.xaxis.set_major_locator(matplotlib.ticker.MultipleLocator(5))
    ax.yaxis.set_major_locator(matplotlib.ticker.MultipleLocator(5))
    ax.zaxis.set_major_locator(matplotlib.ticker.MaxNLocator(5, integer=True))
    ax.set_xlabel("$x/d$ (flow)", labelpad=6)
    ax.set_ylabel("$y/d$", labelpad=4)
    ax.set_zlabel("$z/d$", labelpad=4)
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.pane.set_facecolor((1, 1, 1, 0))
        axis.pane.set_edgecolor((1, 1, 1, 0))
    ax.grid(False)

    # Size each marker to its sphere: project the centre and a point one radius away
    # along the screen's horizontal and vertical directions.
    fig.canvas.draw()
    M = ax.get_proj()
    a, e = math.radians(azim), math.radians(elev)
    towards_viewer = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.array([-math.sin(a), math.cos(a), 0.0])
    up = np.cross(towards_viewer, right)

    def to_pixels(p):
        xs, ys, _ = proj3d.proj_transform(p[:, 0], p[:, 1], p[:, 2], M)
        return ax.transData.transform(np.column_stack([xs, ys]))

    centre = to_pixels(pos)
    r_px = np.maximum(
        np.hypot(*(to_pixels(pos + radius[:, None] * right) - centre).T),
        np.hypot(*(to_pixels(pos + radius[:, None] * up) - centre).T))
    r_pt = r_px * 72.0 / fig.dpi
    sizes = (2.0 * r_pt) ** 2

    # Depth shading: darker with distance from the viewer.
    depth = pos @ towards_viewer
    span = depth.max() - depth.min()
    near = (depth - depth.min()) / span if span > 0 else np.ones_like(depth)
    shade = 0.5 + 0.5 * near
    base = np.array([matplotlib.colors.to_rgb(SPECIES_COLOUR[s]) for s in species])
    face = base * shade[:, None]
    edge = base * (0.45 * shade)[:, None]
    ax.computed_zorder = False  # drawing order set here: back of the box, spheres, front
    ax.scatter(pos[:, 0], pos[:, 1], pos[:, 2], s=sizes, c=face, edgecolors=edge,
               linewidths=0.25, depthshade=False, marker="o", alpha=1.0, zorder=2)

    # The periodic box: an edge is in front of the spheres when one of its two faces
    # faces the viewer.
    lims = ((x0, x1), (y0, y1), (z0, z1))
    for along in range(3):
        fixed = [k for k in range(3) if k != along]
        for i in (0, 1):
            for j in (0, 1):
                seg = np.zeros((2, 3))
                seg[:, along] = lims[along]
                seg[:, fixed[0]] = lims[fixed[0]][i]
                seg[:, fixed[1]] = lims[fixed[1]][j]
                front = ((2 * i - 1) * towards_viewer[fixed[0]] > 0
                         or (2 * j - 1) * towards_viewer[fixed[1]] > 0)
                ax.plot(seg[:, 0], seg[:, 1], seg[:, 2], color="0.35" if front else "0.6",
                        lw=0.8, ls=(0, (4, 2.5)), zorder=3 if front else 1)

    # Direction of the shearing plane's motion, above the back edge of the box.
    if z_arrow is not None:
        ax.quiver(x0 + 0.1 * Lx, y1, z_arrow, 0.3 * Lx, 0, 0, color="black",
                  arrow_length_ratio=0.2, lw=1.4, zorder=4)
        ax.text(x0 + 0.42 * Lx, y1, z_arrow, "  $V$", color="black", fontsize=11,
                va="center", zorder=4)

    info = snap["info"]
    parts = []
    if "Time" in info:
        parts.append("$t = %s\\ d/V$" % fmt_num(info["Time"]))
    if "p" in info:
        parts.append("$p/(\\rho V^2) = %s$" % fmt_num(info["p"]))
    if "f" in info:
        parts.append("$f d/V = %s$" % fmt_num(info["f"]))
    if "A" in info:
        parts.append("$A/d = %s$" % fmt_num(info["A"]))
    counts = {s: int((species == s).sum()) for s in SPECIES_COLOUR}
    if parts:  # above the axes, clear of the arrow of V
        fig.suptitle(",  ".join(parts), fontsize=10, y=0.99)
    handles = [Line2D([], [], ls="none", marker="o", ms=8, mfc=SPECIES_COLOUR[s],
                      mec="0.25", mew=0.5, label="%s (%d)" % (SPECIES_LABEL[s], counts[s]))
               for s in ("top", "grain", "bottom") if counts[s]]
    # Below the 3D axes, outside them: it covers neither the planes nor the axis labels.
    fig.legend(handles=handles, loc="lower center", ncol=len(handles), frameon=False,
               bbox_to_anchor=(0.5, -0.04), handletextpad=0.3, columnspacing=1.2)
    fig.subplots_adjust(left=0.02, right=0.95, bottom=0.16, top=0.93)
    fig.savefig(out, dpi=dpi, bbox_inches="tight", pad_inches=0.15)
    plt.close(fig)


def main(argv=None):
    matplotlib.use("Agg")  # files only, no window
    parser = argparse.ArgumentParser(description="Render a vibroshear snapshot to PNG.")
    parser.add_argument("snapshot", help="extended XYZ snapshot")
    parser.add_argument("--out", help="PNG to write (default: SNAPSHOT with .png)")
    parser.add_argument("--frame", type=int, default=-1, help="frame of the trajectory (default: the last)")
    parser.add_argument("--dpi", type=int, default=300)
    parser.add_argument("--elev", type=float, default=16.0, help="view elevation, degrees")
    parser.add_argument("--azim", type=float, default=-62.0, help="view azimuth, degrees")
    args = parser.parse_args(argv)
    out = args.out or os.path.splitext(args.snapshot)[0] + ".png"
    try:
        snap = read_snapshot(args.snapshot, args.frame)
    except SnapshotError as exc:
        print("render_snapshot: error: %s: %s" % (args.snapshot, exc), file=sys.stderr)
        return 2
    render(snap, out, dpi=args.dpi, elev=args.elev, azim=args.azim)
    print("wrote %s (%d spheres)" % (out, len(snap["species"])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
