#!/usr/bin/python3
"""The structure of the layer at rest (f = 0) beside its mu0, from the snapshots of two sweeps.

    /usr/bin/python3 results/structure/make.py [--f0 structure_f0.h5] [--dispersed dispersity_f0.h5]
        [--boxes boxes_p100.h5] [--ladder ladder_p100.h5] [--dispersed-boxes dispersity_boxes_p100.h5]
        [--out DIR]

--f0: the results file of structure_f0.json (the grid's f = 0 references, the same runs
bit for bit, with snapshots at 0, 150 and 299.9 d/V of production); --boxes: that of
boxes_p100.json (p = 100 in the study's box, N = 3150, and in a wider and thicker one,
N = 7300, snapshots at 0, 100, 200, 299, 299.5, 300 d/V). Each file's snapshots are in
FILE.snapshots/. --dispersed: that of dispersity_f0.json (the grid's scene with
diameters uniform in [0.8, 1.2] d, 2 runs at p = 1 and 100). Writes into --out (default:
this directory) structure_f0.md (a row per run: its mu, and vibroshear.snapshot_structure's
measures over its frames; then per pressure), structure_f0.csv (the slab profiles),
f0_p*.png (a pressure's runs), dispersity_f0.md, .csv and .png, boxes_p100.md,
boxes_p100.csv and boxes_p100.png. --ladder: that of ladder_p100.json (p = 100, N = 800,
1600 and 3150 in the boxes of the N ladder, replica 0 of its runs) -> ladder_p100.md,
.csv, .png. --dispersed-boxes: that of dispersity_boxes_p100.json (unequal spheres at
p = 100, N = 800, 1600 and 7300, 2 runs each; with --dispersed's two N = 3150 runs at
p = 100 beside them) -> dispersity_boxes_p100.md, .csv, .png. Either is left out when
its file is not given.
"""

import argparse
import csv
import glob
import os
import sys

import numpy as np
import h5py

HERE = os.path.dirname(os.path.abspath(__file__))
TOOLS = os.path.join(os.path.dirname(os.path.dirname(HERE)), "tools")
sys.path.insert(0, TOOLS)
from vibroshear import snapshot_structure as ss  # noqa: E402


def jobs(path):
    with h5py.File(path, "r") as f:
        j = f["jobs"]
        return [dict(p=float(j["p"][k]), replica=int(j["replica"][k]), particles=int(j["particles"][k]),
                     mu=float(j["mu"][k]), mu_err=float(j["mu_err"][k]), H=float(j["H_mean"][k]))
                for k in range(len(j["mu"]))]


def snapshot_of(folder, job, with_settings):
    name = "p%g_f0_A0_r%d" % (job["p"], job["replica"])
    pattern = os.path.join(folder, name + ("_N%d_*.xyz" % job["particles"] if with_settings else ".xyz"))
    found = sorted(glob.glob(pattern))
    if len(found) != 1:
        raise SystemExit("make.py: expected one snapshot %s, found %d (the snapshots are written by the sweep "
                         "of the config beside the results file: results/structure/README.md)" % (pattern, len(found)))
    return found[0]


def row(job, s, second="replica"):
    """A table row: p, the job's `second` field (or fields, a tuple), then the measures."""
    band = s["z90"] - s["z10"]
    keys = second if isinstance(second, tuple) else (second,)
    return ("| %g | %s | %.4f +- %.4f | %.2f | %.3f | %.3f | %.2f to %.2f | %.2f | %.2f | %.3f | %.3f |"
            % (job["p"], " | ".join("%d" % job[k] for k in keys), job["mu"], job["mu_err"], s["H"], s["q6bar"],
               s["solid_fraction"], s["z10"], s["z90"], band, s["shear_extent"], s["slip_bottom"], s["slip_top"]))


def measure(path, order, with_settings, label, second="replica", keep=lambda j: True):
    """Every run of a results file (those `keep` keeps), in `order`, measured over all its
    snapshot frames: the runs, their (summary, profiles), labels and table rows."""
    runs = sorted((j for j in jobs(path) if keep(j)), key=order)
    results = [ss.analyse(snapshot_of(path + ".snapshots", job, with_settings), frames="all") for job in runs]
    return runs, results, [label(j) for j in runs], [row(j, s, second) for j, (s, _) in zip(runs, results)]


def write(out, name, lines, results, labels, figure=True):
    with open(os.path.join(out, name + ".md"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    write_profiles(os.path.join(out, name + ".csv"), results, labels)
    if figure:
        ss.plot(results, labels, os.path.join(out, name + ".png"))
    print("\n".join(lines))


HEADER = ("| p | run | mu0 (its own error) | H/d | q6bar | crystal-like | shear from z10 to z90 (d) | band (d) "
          "| shear extent | slip bottom | slip top |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|")


def write_profiles(path, results, labels):
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["run", "z", "n", "vx_over_V_1d", "q6bar_1d"])
        for (_, prof), label in zip(results, labels):
            for k in range(len(prof["z"])):
                w.writerow([label, "%.3f" % prof["z"][k], "%.5g" % prof["n"][k], "%.5g" % prof["vx_1d"][k],
                            "%.5g" % prof["q6bar_1d"][k]])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--f0", default=os.path.join(HERE, "structure_f0.h5"))
    ap.add_argument("--boxes", default=os.path.join(HERE, "boxes_p100.h5"))
    ap.add_argument("--dispersed", default=os.path.join(HERE, "dispersity_f0.h5"),
                    help="results file of dispersity_f0.json ('' to leave it out)")
    ap.add_argument("--ladder", default="", help="results file of ladder_p100.json")
    ap.add_argument("--dispersed-boxes", default="", help="results file of dispersity_boxes_p100.json "
                    "(its N = 3150 runs are --dispersed's at p = 100)")
    ap.add_argument("--out", default=HERE)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)

    by_point = lambda j: (j["p"], j["replica"])  # noqa: E731

    # The grid's references.
    runs, results, labels, rows = measure(args.f0, by_point, False, lambda j: "p%g r%d" % (j["p"], j["replica"]))
    lines = [HEADER] + rows
    mu = np.array([j["mu"] for j in runs])
    crystal = np.array([s["solid_fraction"] for s, _ in results])
    band = np.array([s["z90"] - s["z10"] for s, _ in results])
    lines += ["", "Per pressure (mean and the runs' standard deviation):", "",
              "| p | runs | mu0 | crystal-like | band (d) |", "|---|---|---|---|---|"]
    for p in sorted(set(j["p"] for j in runs)):
        at = np.array([j["p"] == p for j in runs])
        lines.append("| %g | %d | %.4f +- %.4f | %.3f +- %.3f | %.2f +- %.2f |"
                     % (p, at.sum(), mu[at].mean(), mu[at].std(ddof=1), crystal[at].mean(), crystal[at].std(ddof=1),
                        band[at].mean(), band[at].std(ddof=1)))
    # Correlations within a pressure (each quantity less its pressure's mean, pooled), as
    # mu0 and the band both change with p.
    ps = np.array([j["p"] for j in runs])

    def within(x):
        return x - np.array([x[ps == p].mean() for p in ps])

    r_crystal = np.corrcoef(within(mu), within(crystal))[0, 1]
    r_band = np.corrcoef(within(mu), within(band))[0, 1]
    lines += ["", "Within a pressure (deviations from each pressure's mean, pooled over the %d runs): the "
              "correlation of mu0 with the crystal-like fraction %.2f, with the band's width %.2f; across "
              "all runs (the pressure included) %.2f and %.2f."
              % (len(runs), r_crystal, r_band, np.corrcoef(mu, crystal)[0, 1], np.corrcoef(mu, band)[0, 1])]
    write(args.out, "structure_f0", lines, results, labels, figure=False)
    for p in sorted(set(j["p"] for j in runs)):
        sel = [(r, "run %d: mu0 %.3f" % (j["replica"], j["mu"])) for r, j in zip(results, runs) if j["p"] == p]
        ss.plot([r for r, _ in sel], [lab for _, lab in sel], os.path.join(args.out, "f0_p%g.png" % p))

    # The same scene with size dispersity (not crystallising).
    if args.dispersed:
        _, results, labels, rows = measure(args.dispersed, by_point, False,
                                           lambda j: "p = %g run %d: mu0 %.3f" % (j["p"], j["replica"], j["mu"]))
        write(args.out, "dispersity_f0", [HEADER] + rows, results, labels)

    # One run per box at p = 100: the study's box and the thick one; the N ladder's
    # boxes (replica 0 of each).
    def one_per_box(path, name):
        _, results, labels, rows = measure(path, lambda j: j["particles"], True,
                                           lambda j: "N = %d: mu0 %.3f" % (j["particles"], j["mu"]), second="particles")
        write(args.out, name, [HEADER.replace("| p | run |", "| p | N |")] + rows, results, labels)

    one_per_box(args.boxes, "boxes_p100")
    if args.ladder:
        one_per_box(args.ladder, "ladder_p100")

    # Unequal spheres in four boxes at p = 100: N = 3150 from --dispersed, the others
    # from their own sweep.
    if args.dispersed_boxes:
        by_box = lambda j: (j["particles"], j["replica"])  # noqa: E731
        label = lambda j: "N = %d run %d: mu0 %.3f" % (j["particles"], j["replica"], j["mu"])  # noqa: E731
        both = ("particles", "replica")
        parts = [measure(args.dispersed_boxes, by_box, True, label, second=both)]
        if args.dispersed:
            parts.append(measure(args.dispersed, by_box, False, label, second=both, keep=lambda j: j["p"] == 100))
        # (run, (summary, profiles), label, row) of every run, in box order.
        entries = sorted((e for part in parts for e in zip(*part)), key=lambda e: by_box(e[0]))
        runs, results, labels, rows = (list(x) for x in zip(*entries))
        lines = [HEADER.replace("| p | run |", "| p | N | run |").replace("|---|", "|---|---|", 1)] + rows
        lines += ["", "Per box (the mean of its runs, and each run's mu0):", "", "| N | H/d | mu0 | crystal-like |", "|---|---|---|---|"]
        for n in sorted(set(j["particles"] for j in runs)):
            at = [k for k, j in enumerate(runs) if j["particles"] == n]
            mu = [runs[k]["mu"] for k in at]
            lines.append("| %d | %.2f | %.4f (%s) | %.3f |" % (n, np.mean([results[k][0]["H"] for k in at]), np.mean(mu),
                                                            ", ".join("%.4f" % m for m in mu),
                                                            np.mean([results[k][0]["solid_fraction"] for k in at])))
        write(args.out, "dispersity_boxes_p100", lines, results, labels)


if __name__ == "__main__":
    main()
