"""What the issue's LAMMPS kick does to a dense layer: the vibrating plane raised by DZ in
one step (reset_timestep under fix move: lammps_reset_kick.in). From a snapshot's frame
(the last, or --frame K): the grains the raised plane's spheres then overlap, the largest overlap, the
elastic energy of those overlaps at k_n = STIFFNESS p d (linear law, the study's 1e4),
and, for comparison, the layer's kinetic energy in the frame. The speed a grain leaves
such an overlap with is about delta sqrt(k_n / m) (the plane infinitely heavy).

    PYTHONPATH=tools /usr/bin/python3 results/validation/hysteresis/jump_overlaps.py SNAPSHOT.xyz DZ [--frame K] [--stiffness 1e4]

DZ "reset": the jump of LAMMPS's reset, the plane from where it is in the frame back to its
height at phase 0, z = 0.
"""
import argparse
import math

import numpy as np

from vibroshear.snapshots import read_snapshot


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("snapshot")
    ap.add_argument("dz", help="how far the vibrating plane jumps up, d, or 'reset' (back to z = 0)")
    ap.add_argument("--frame", type=int, default=-1, help="the frame (default the last)")
    ap.add_argument("--stiffness", type=float, default=1e4, help="k_n / (p d) (1e4)")
    args = ap.parse_args()
    s = read_snapshot(args.snapshot, frame=args.frame)
    p = float(s["info"]["p"])
    Lx, Ly = s["box"][0], s["box"][1]
    g = s["species"] == "grain"
    b = s["species"] == "bottom"
    pos, radius = s["pos"], s["radius"]
    walls = pos[b].copy()
    dz = -walls[:, 2].mean() if args.dz == "reset" else float(args.dz)
    walls[:, 2] += dz
    k = args.stiffness * p
    overlaps = []
    for i in np.flatnonzero(g):
        d = walls - pos[i]
        d[:, 0] -= Lx * np.round(d[:, 0] / Lx)
        d[:, 1] -= Ly * np.round(d[:, 1] / Ly)
        gap = np.sqrt((d * d).sum(axis=1)) - (radius[i] + 0.5)
        overlaps.extend(-gap[gap < 0])
    overlaps = np.array(overlaps)
    m = math.pi / 6
    kinetic = 0.5 * (s["masses"][g] * (s["velo"][g] ** 2).sum(axis=1)).sum() if s["velo"] is not None else math.nan
    elastic = 0.5 * k * (overlaps ** 2).sum()
    print("%s: plane raised by %.3f d at p = %g, k_n = %g p d: %d grain-plane overlaps, largest %.3f d, %d above 0.3 d;"
          % (args.snapshot, dz, p, args.stiffness, len(overlaps), overlaps.max() if len(overlaps) else 0.0,
             int((overlaps > 0.3).sum())))
    print("  their elastic energy %.4g rho_p V^2 d^3, %.3g times the layer's kinetic energy (%.4g); a grain leaves "
          "the largest at about %.0f V" % (elastic, elastic / kinetic, kinetic,
                                          (overlaps.max() if len(overlaps) else 0.0) * math.sqrt(k / m)))


if __name__ == "__main__":
    main()
