"""What a layer does, from its snapshots: layering, order and the velocity profile.

    vibroshear-snapshot-structure SNAP.xyz [MORE.xyz ...] [--frames SPEC]
        [--bin B] [--cutoff RC] [--solid Q] [--csv OUT.csv] [--out OUT.png] [--labels A,B]

Each SNAP.xyz is a job's trajectory (`output.snapshots`; results_schema/README.md,
"Snapshots"). Over the chosen frames (--frames: "last" (default), "all", or frame numbers
"0,3,-1") the tool measures, per file:

- the layer: its grains N, the planes' distance H (mean z of the shearing plane's spheres
  minus the vibrating plane's, d);
- order: the Lechner-Dellago averaged bond order q6bar of every grain (Steinhardt's q6 of
  its bonds to the grains within --cutoff, default 1.3 d, the first minimum of g(r) of a
  dense packing, averaged over the grain and its neighbours; a perfect fcc crystal gives
  0.575, hcp 0.485, a dense liquid or a random packing 0.2 to 0.3), the mean, and the
  fraction of grains above --solid (default 0.4: crystal-like);
- the velocity profile v_x(z)/V of the grains in slabs of --bin (default 0.1 d) above the
  vibrating plane's sphere centres; from it the slip at each plane (the mean v_x/V of the
  grains within 1 d of the lowest grain, and 1 - that within 1 d of the highest), and
  where the grains' own shear is (z10 and z90, where the profile, smoothed over 1 d,
  first crosses 10 % and 90 % of the way from the lowest grains' v_x to the highest's;
  their distance over the grains' height h, the shear extent, is 0.8 (1 - 1 d/h) for a
  uniform shear (the end speeds are means over 1 d) and small for a localised band);
- the layering: the centre density n(z) d^3 in the same slabs (peaks one diameter apart
  where the grains stack in layers).

Prints one Markdown table row per file; --csv writes the slab profiles (file, z, n, v_x/V,
q6bar, grains in the slab, and v_x/V and q6bar over the 1 d around the slab); --out draws
n(z) and the 1 d means of v_x/V and q6bar (three panels, one line per file). Needs
numpy, scipy and matplotlib (Debian python3-numpy, python3-scipy, python3-matplotlib).
"""

import argparse
import csv
import math
import os
import sys

import numpy as np

from .snapshots import SnapshotError, parse_frame, read_frames  # the snapshot reader

L = 6  # the bond order's degree


class StructureError(Exception):
    pass


def spherical_harmonics(l, theta, phi):
    """Y_l^m(theta, phi) for m = 0..l (theta polar, phi azimuth), columns by m."""
    from scipy.special import sph_harm
    m = np.arange(l + 1)
    return sph_harm(m[None, :], l, phi[:, None], theta[:, None])


def bond_pairs(pos, box, cutoff):
    """The pairs (i, j), i < j, of points closer than cutoff, periodic in x and y, with
    their minimum-image separations r_j - r_i."""
    from scipy.spatial import cKDTree
    Lx, Ly = box
    if cutoff >= 0.5 * min(Lx, Ly):
        raise StructureError("--cutoff %g d is not below half the box (%g x %g d)" % (cutoff, Lx, Ly))
    p = pos.copy()
    p[:, 0] = np.mod(p[:, 0], Lx)
    p[:, 1] = np.mod(p[:, 1], Ly)
    z0, z1 = p[:, 2].min(), p[:, 2].max()
    p[:, 2] -= z0
    Lz = (z1 - z0) + 4.0 * cutoff + 1.0  # not periodic in z: a box taller than the layer
    p[:, 0] = np.minimum(p[:, 0], np.nextafter(Lx, 0))  # mod can round up to L
    p[:, 1] = np.minimum(p[:, 1], np.nextafter(Ly, 0))
    tree = cKDTree(p, boxsize=[Lx, Ly, Lz])
    pairs = tree.query_pairs(cutoff, output_type="ndarray")
    if len(pairs) == 0:
        return pairs.reshape(0, 2), np.zeros((0, 3))
    d = p[pairs[:, 1]] - p[pairs[:, 0]]
    d[:, 0] -= Lx * np.round(d[:, 0] / Lx)
    d[:, 1] -= Ly * np.round(d[:, 1] / Ly)
    return pairs, d


def averaged_q6(pos, box, cutoff):
    """Each point's Lechner-Dellago q6bar (0 for a point without neighbours) and its
    number of neighbours."""
    n = len(pos)
    pairs, d = bond_pairs(pos, box, cutoff)
    r = np.linalg.norm(d, axis=1)
    theta = np.arccos(np.clip(d[:, 2] / np.maximum(r, 1e-300), -1.0, 1.0))
    phi = np.arctan2(d[:, 1], d[:, 0])
    y = spherical_harmonics(L, theta, phi)           # bond i -> j
    # The bond j -> i is the inverse direction: Y_l^m(pi - theta, phi + pi) = (-1)^l Y_l^m.
    q = np.zeros((n, L + 1), dtype=complex)
    count = np.zeros(n)
    np.add.at(q, pairs[:, 0], y)
    np.add.at(q, pairs[:, 1], y * (-1) ** L)
    np.add.at(count, pairs[:, 0], 1)
    np.add.at(count, pairs[:, 1], 1)
    has = count > 0
    q[has] /= count[has, None]
    # Averaged over the point and its neighbours.
    qbar = q.copy()
    np.add.at(qbar, pairs[:, 0], q[pairs[:, 1]])
    np.add.at(qbar, pairs[:, 1], q[pairs[:, 0]])
    qbar /= (count + 1.0)[:, None]
    # Sum over m = -l..l: |q_{l,-m}| = |q_{l,m}|.
    weight = np.full(L + 1, 2.0)
    weight[0] = 1.0
    power = (np.abs(qbar) ** 2 * weight[None, :]).sum(axis=1)
    q6bar = np.sqrt(4.0 * math.pi / (2 * L + 1) * power)
    q6bar[~has] = 0.0
    return q6bar, count


def choose_frames(spec, count):
    if spec == "last":
        return [count - 1]
    if spec == "all":
        return list(range(count))
    chosen = []
    for tok in spec.split(","):
        try:
            k = int(tok)
        except ValueError:
            raise StructureError("--frames %r: expected last, all or frame numbers such as 0,3,-1" % spec)
        if not -count <= k < count:
            raise StructureError("--frames %r: no frame %d (the file has %d)" % (spec, k, count))
        chosen.append(k % count)
    return sorted(set(chosen))


def crossing(z, v, level):
    """The first z where v, rising, reaches level (linear between slabs); nan if never."""
    above = np.nonzero(v >= level)[0]
    if len(above) == 0:
        return float("nan")
    k = above[0]
    if k == 0:
        return float(z[0])
    z0, z1, v0, v1 = z[k - 1], z[k], v[k - 1], v[k]
    return float(z0 + (level - v0) * (z1 - z0) / (v1 - v0)) if v1 != v0 else float(z1)


def analyse(path, frames="last", bin_width=0.1, cutoff=1.3, solid=0.4):
    """The structure of one trajectory over its chosen frames: a summary dict and the
    slab profiles (z, n, v_x/V, q6bar, grains)."""
    if not bin_width > 0:
        raise StructureError("--bin must be positive, got %g" % bin_width)
    raw = read_frames(path)
    chosen = choose_frames(frames, len(raw))
    summary = dict(file=path, frames=len(chosen))
    z_all, vx_all, q_all, H, N = [], [], [], [], None
    for k in chosen:
        snap = parse_frame(raw[k], len(raw))
        if snap["box"] is None:
            raise StructureError("frame %d has no Lattice (the periodic box)" % k)
        if snap["velo"] is None:
            raise StructureError("frame %d has no velocities (Properties without velo)" % k)
        roles = snap["species"]
        grain, top, bottom = roles == "grain", roles == "top", roles == "bottom"
        if not grain.any() or not top.any() or not bottom.any():
            raise StructureError("frame %d: needs grains and both planes' spheres" % k)
        zb = snap["pos"][bottom, 2].mean()
        zt = snap["pos"][top, 2].mean()
        vtop = snap["velo"][top, 0].mean()
        if not vtop > 0:
            raise StructureError("frame %d: the shearing plane's v_x is %g, not positive" % (k, vtop))
        pos = snap["pos"][grain]
        q6bar, _ = averaged_q6(pos, snap["box"][:2], cutoff)
        z_all.append(pos[:, 2] - zb)
        vx_all.append(snap["velo"][grain, 0] / vtop)
        q_all.append(q6bar)
        H.append(zt - zb)
        N = int(grain.sum())
        summary["box"] = snap["box"][:2]
    z = np.concatenate(z_all)
    vx = np.concatenate(vx_all)
    q = np.concatenate(q_all)
    Hm = float(np.mean(H))
    Lx, Ly = summary["box"]
    edges = np.arange(0.0, Hm + bin_width, bin_width)
    which = np.clip(np.digitize(z, edges) - 1, 0, len(edges) - 2)
    slabs = len(edges) - 1
    counts = np.bincount(which, minlength=slabs).astype(float)
    vsum = np.bincount(which, weights=vx, minlength=slabs)
    qsum = np.bincount(which, weights=q, minlength=slabs)
    with np.errstate(invalid="ignore", divide="ignore"):
        v_profile = vsum / counts
        q_profile = qsum / counts
    centres = 0.5 * (edges[:-1] + edges[1:])
    density = counts / (len(chosen) * Lx * Ly * bin_width)
    # The profile smoothed over 1 d (slabs with grains only), for the shear's extent.
    width = max(1, int(round(1.0 / bin_width)))
    kernel = np.ones(width)
    vs = np.convolve(np.nan_to_num(vsum), kernel, "same")
    cs = np.convolve(counts, kernel, "same")
    with np.errstate(invalid="ignore", divide="ignore"):
        smooth = vs / cs
    keep = cs > 0
    lo, hi = z.min(), z.max()
    v_bottom = float(vx[z < lo + 1.0].mean())
    v_top = float(vx[z > hi - 1.0].mean())
    z10 = crossing(centres[keep], smooth[keep], v_bottom + 0.1 * (v_top - v_bottom))
    z90 = crossing(centres[keep], smooth[keep], v_bottom + 0.9 * (v_top - v_bottom))
    summary.update(
        N=N, H=Hm,
        q6bar=float(q.mean()), solid_fraction=float((q > solid).mean()),
        slip_bottom=v_bottom, slip_top=1.0 - v_top, grain_height=float(hi - lo),
        z10=z10, z90=z90, shear_extent=float((z90 - z10) / (hi - lo)) if hi > lo else float("nan"))
    qs = np.convolve(qsum, kernel, "same")
    with np.errstate(invalid="ignore", divide="ignore"):
        q_smooth = qs / cs
    profiles = dict(z=centres, n=density, vx=v_profile, q6bar=q_profile, grains=counts / len(chosen),
                    vx_1d=smooth, q6bar_1d=q_smooth, grains_1d=cs / len(chosen))
    return summary, profiles


def plot(results, labels, out):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 3, figsize=(11, 4.2), sharey=True)
    for (summary, prof), label in zip(results, labels):
        have = prof["grains_1d"] > 0
        line, = axes[0].plot(prof["n"], prof["z"], lw=0.8, label=label)
        axes[1].plot(prof["vx_1d"][have], prof["z"][have], lw=1.2, color=line.get_color())
        axes[2].plot(prof["q6bar_1d"][have], prof["z"][have], lw=1.2, color=line.get_color())
        for ax in axes:
            ax.axhline(summary["H"], color=line.get_color(), lw=0.6, ls=":")
    axes[0].set_xlabel("centre density $n(z)\\,d^3$")
    axes[0].set_ylabel("height above the vibrating plane's sphere centres, $z/d$")
    axes[1].set_xlabel("$v_x(z)/V$ (mean over 1 $d$)")
    axes[1].set_xlim(-0.05, 1.05)
    axes[2].set_xlabel("bond order $\\bar q_6$, mean over 1 $d$ (fcc 0.575, hcp 0.485)")
    axes[2].set_xlim(0.0, 0.6)
    axes[0].legend(fontsize=8, loc="upper right")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.suptitle("layering, velocity profile and order (dotted: the shearing plane's sphere centres)", fontsize=10)
    fig.tight_layout()
    fig.savefig(out, dpi=150)
    plt.close(fig)


def fmt(v, digits=3):
    return "nan" if not np.isfinite(v) else ("%.*f" % (digits, v))


def main(argv=None):
    parser = argparse.ArgumentParser(description="Layering, order and velocity profile of vibroshear snapshots.")
    parser.add_argument("snapshots", nargs="+", help="extended XYZ trajectories (output.snapshots)")
    parser.add_argument("--frames", default="last", help='"last" (default), "all", or frame numbers such as 0,3,-1')
    parser.add_argument("--bin", type=float, default=0.1, help="slab thickness of the profiles, d (default 0.1)")
    parser.add_argument("--cutoff", type=float, default=1.3, help="bond length for q6, d (default 1.3)")
    parser.add_argument("--solid", type=float, default=0.4, help="q6bar above which a grain counts as crystal-like (default 0.4)")
    parser.add_argument("--csv", help="write the slab profiles here")
    parser.add_argument("--out", help="draw the profiles here (PNG)")
    parser.add_argument("--labels", help="comma-separated labels of the files for the figure (default: their names)")
    args = parser.parse_args(argv)
    labels = args.labels.split(",") if args.labels else [os.path.basename(s) for s in args.snapshots]
    if len(labels) != len(args.snapshots):
        print("snapshot_structure: error: --labels has %d labels for %d files" % (len(labels), len(args.snapshots)),
              file=sys.stderr)
        return 2
    results = []
    for path in args.snapshots:
        try:
            results.append(analyse(path, args.frames, args.bin, args.cutoff, args.solid))
        except (SnapshotError, StructureError) as exc:
            print("snapshot_structure: error: %s: %s" % (path, exc), file=sys.stderr)
            return 2
    print("| file | frames | N | H/d | q6bar | crystal-like (q6bar > %g) | slip bottom | slip top | z10/d | z90/d | shear extent |"
          % args.solid)
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for (s, _), label in zip(results, labels):
        print("| %s | %d | %d | %s | %s | %s | %s | %s | %s | %s | %s |" % (
            label, s["frames"], s["N"], fmt(s["H"], 2), fmt(s["q6bar"]), fmt(s["solid_fraction"]),
            fmt(s["slip_bottom"]), fmt(s["slip_top"]), fmt(s["z10"], 2), fmt(s["z90"], 2), fmt(s["shear_extent"], 2)))
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["file", "z", "n", "vx_over_V", "q6bar", "grains", "vx_over_V_1d", "q6bar_1d"])
            for (s, prof), label in zip(results, labels):
                for k in range(len(prof["z"])):
                    w.writerow([label, "%.4f" % prof["z"][k], "%.6g" % prof["n"][k], "%.6g" % prof["vx"][k],
                                "%.6g" % prof["q6bar"][k], "%.6g" % prof["grains"][k], "%.6g" % prof["vx_1d"][k],
                                "%.6g" % prof["q6bar_1d"][k]])
        print("wrote %s" % args.csv)
    if args.out:
        plot(results, labels, args.out)
        print("wrote %s" % args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
