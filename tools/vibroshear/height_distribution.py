"""How the plane separation H is distributed over the runs of one state point, in
vibroshear and in LAMMPS: for states whose H swings (an intermittent gas), where one
mean of H hides what differs.

    vibroshear-height-distribution RESULTS.h5 [...] SERIES.txt[.gz] [...] \\
        [--point p,f,A] [--select KEY=VALUE] [--collapsed H] [--csv FILE] [--png FILE]

Inputs, told apart by their ending:
  *.h5            vibroshear results files with time series (output.time_series, the
                  default): every finished job at the state point is one run.
  *.txt, *.txt.gz LAMMPS window series kept by tools/lammps/reference.sh (SERIES_DIR):
                  lammps_<law>_mup<mu_p>_p<p>_f<f>_A<A>[_dt<DTFRAC>][_dilated][_H0<h>]_seed<seed>.txt, columns
                  step, H, mu every 50 steps; the name gives the state point and the time
                  step (dt = t_c/DTFRAC, t_c of the linear law at e_n = 0.9, k_n = 1e4 p).

The vibroshear files must share their scene (all of it but scene.dt_fraction), the LAMMPS
series their law and mu_p; a warning says when vibroshear's scene.friction is not
LAMMPS's mu_p. The runs form ensembles by program and time step (vibroshear: its dt_fraction; LAMMPS:
1/DTFRAC). For every run: the samples, the mean, standard deviation and largest H, the
fraction of the window collapsed (H below --collapsed, default 20 d: the dense layer of
3150 spheres is 13.5 to 16.5 d), the mean H outside the collapsed state, the excursions
per 10 d/V (an excursion begins where H rises above --collapsed + --band, default 5 d,
after a collapse: the vibrating plane alone moves H by +-A), and the 90 % and 99 % quantiles. For
every ensemble: the mean and standard error (between runs) of the run means and of the
collapsed fraction, and the quantiles of all its samples pooled.

An intermittent gas's window means are a poor ensemble: each window holds a few
excursions, whose peaks range over a factor of ten, so the means of a few short runs
scatter far more than their number suggests. The honest error of the mean H comes from
the excursions themselves (regenerative cycles): a cycle runs from the start of one
excursion to the next, the collapsed layer between them forgets the cycle before, and
over the complete cycles of all runs of an ensemble mean H = sum Y_k / sum T_k (Y_k the
integral of H over cycle k, T_k its length) with the standard error
sqrt(var(Y_k - mean_H T_k) / n) / mean(T_k) (the ratio estimator's; n cycles). The same
cycles give the mean and standard error of the excursions' peaks. Two ensembles are
then compared by those: "agree" when their difference is at most 2 combined standard
errors (the first ensemble against each other one).

vibroshear's samples are averages over its sample interval (run.sample_interval); LAMMPS's
over 50 steps. Quantiles of H and the largest H depend a little on that, means and the
collapsed fraction hardly.

--point p,f,A: the state point (required when a results file holds more than one
vibrated point); --select KEY=VALUE keeps only the vibroshear jobs whose /jobs column KEY
equals VALUE (as compare_ensembles.py). Output: Markdown on stdout; --csv one row per run;
--png the survival function P(H > h) of each ensemble and the series of two of its runs: of
its longest windows, the one with the lowest mean H and the one with the highest.
"""
import argparse
import csv
import gzip
import math
import os
import re
import sys

import numpy as np

from . import results as vr  # the one reader of results files
from .compare_ensembles import InputError, matches, md_table, parse_selection

SERIES_NAME = re.compile(r"lammps_(?P<law>[a-z]+)_mup(?P<mup>[0-9.eE+-]+)_p(?P<p>[0-9.eE+-]+)_f(?P<f>[0-9.eE+-]+)"
                         r"_A(?P<A>[0-9.eE+-]+?)(?:_dt(?P<dt>[0-9]+))?(?P<dilated>_dilated)?(?:_H0(?P<h0>[0-9.]+?))?"
                         r"_seed(?P<seed>[0-9]+)\.txt(?:\.gz)?$")


def lammps_dt(p, dtfrac, en=0.9):
    """shear_vib.in's time step: t_c/dtfrac of the linear law, k_n = 1e4 p, m_eff = m/2."""
    meff = math.pi / 12.0
    lne = math.log(en)
    zeta = -lne / math.sqrt(math.pi ** 2 + lne ** 2)
    w0 = math.sqrt(1e4 * p / meff)
    return math.pi / (w0 * math.sqrt(1.0 - zeta * zeta)) / dtfrac


def parse_point(text):
    try:
        p, f, A = (float(x) for x in text.split(","))
    except ValueError:
        raise InputError(f"--point must be p,f,A (three numbers), got '{text}'")
    return p, f, A


def same(a, b):
    return abs(a - b) <= 1e-9 * max(1.0, abs(a), abs(b))


def same_setting(what, kind, seen, path, setting):
    """Refuses a file whose setting (a dict) differs from the first file's of its kind."""
    if kind not in seen:
        seen[kind] = (path, setting)
        return
    first, ref = seen[kind]
    for key in sorted(set(ref) | set(setting)):
        if ref.get(key) != setting.get(key):
            raise InputError(f"{path} and {first} differ in {what} {key}: {setting.get(key)} against "
                             f"{ref.get(key)}; one ensemble is one scene: compare them separately")


def read_vibroshear(path, point, select, runs, seen):
    try:
        res = vr.load(path)
    except (vr.ResultsError, OSError) as e:
        raise InputError(f"{path}: {e}")
    # Files at different time steps form their ensembles; anything else must be the same scene.
    scene = {k: v for k, v in ((res.config or {}).get("scene") or {}).items() if k != "dt_fraction"}
    same_setting("scene.", "vibroshear", seen, path, scene)
    jobs = res.jobs
    keep = np.asarray(jobs.codes["status"]) != vr.STATUS_CODES["failed"]
    keep &= np.asarray(jobs["f"]) > 0  # the f = 0 references are dense, never a gas
    for key, value in select.items():
        if key not in jobs:
            raise InputError(f"{path}: --select {key}: /jobs has no column {key}")
        keep &= matches(jobs[key], value)
    rows = np.flatnonzero(keep)
    points = sorted({(float(jobs["p"][i]), float(jobs["f"][i]), float(jobs["A"][i])) for i in rows})
    if point is None:
        if len(points) > 1:
            raise InputError(f"{path} holds {len(points)} vibrated state points: choose one with --point p,f,A "
                             f"(" + "; ".join(f"{p:g},{f:g},{A:g}" for p, f, A in points) + ")")
        point = points[0] if points else None
    if point is None:
        raise InputError(f"{path}: no finished vibrated job")
    rows = [i for i in rows if all(same(float(jobs[c][i]), v) for c, v in zip(("p", "f", "A"), point))]
    if not rows:
        raise InputError(f"{path}: no finished job at p={point[0]:g} f={point[1]:g} A={point[2]:g}")
    if not res.has_series():
        raise InputError(f"{path}: no time series (the sweep ran with output.time_series false)")
    for i in rows:
        s = res.series(int(i))
        dtf = float(jobs["dt_fraction"][i]) if "dt_fraction" in jobs else 0.02
        replica = int(jobs["replica"][i]) if "replica" in jobs else 0
        runs.append({"program": "vibroshear", "dt_fraction": dtf, "file": os.path.basename(path),
                     "run": f"{os.path.basename(path)} r{replica}", "t": np.asarray(s["t"], float),
                     "H": np.asarray(s["H"], float)})
    return point


def read_lammps(path, point, runs, seen):
    m = SERIES_NAME.search(os.path.basename(path))
    if not m:
        raise InputError(f"{path}: not a reference.sh series name (lammps_<law>_mup<mu_p>_p<p>_f<f>_A<A>"
                         f"[_dt<DTFRAC>][_dilated][_H0<h>]_seed<seed>.txt[.gz])")
    same_setting("the LAMMPS", "lammps", seen, path, {"law": m["law"], "mu_p": float(m["mup"]),
                                                      "start": "dilated" if m["dilated"] else "dense",
                                                      "H0": float(m["h0"] or 26)})
    here = (float(m["p"]), float(m["f"]), float(m["A"]))
    if point is not None and not all(same(a, b) for a, b in zip(here, point)):
        raise InputError(f"{path} is at p={here[0]:g} f={here[1]:g} A={here[2]:g}, not at the state point "
                         f"p={point[0]:g} f={point[1]:g} A={point[2]:g}")
    dtfrac = int(m["dt"] or 50)
    opener = gzip.open if path.endswith(".gz") else open
    try:
        with opener(path, "rt") as fh:
            data = np.loadtxt(fh, comments="#", ndmin=2)
    except (OSError, ValueError) as e:
        raise InputError(f"{path}: cannot read its series ({e})")
    if data.shape[1] < 2 or len(data) < 2:
        raise InputError(f"{path}: expected columns step, H, mu and at least two rows")
    dt = lammps_dt(here[0], dtfrac)
    runs.append({"program": "LAMMPS", "dt_fraction": 1.0 / dtfrac, "file": os.path.basename(path),
                 "run": f"{m['law']} seed {m['seed']}", "t": data[:, 0] * dt, "H": data[:, 1]})
    return here


def run_stats(r, collapsed, band):
    H, t = r["H"], r["t"]
    low = H < collapsed
    span = float(t[-1] - t[0]) + float(np.median(np.diff(t)))
    ups = len(rises(H, collapsed, band))
    return {"samples": len(H), "window": span, "H_mean": float(H.mean()), "H_sd": float(H.std()),
            "H_max": float(H.max()), "collapsed": float(low.mean()),
            "H_excursion": float(H[~low].mean()) if (~low).any() else float("nan"),
            "excursions_per_10": 10.0 * ups / span, "H_p90": float(np.quantile(H, 0.9)),
            "H_p99": float(np.quantile(H, 0.99))}


def rises(H, collapsed, band):
    """Where the excursions begin: the samples at which H first exceeds collapsed + band
    after having been below collapsed (a trigger with hysteresis, so that the plane's
    own vibration, which moves H by +-A about the threshold, starts no excursion)."""
    out, low = [], False
    for k, h in enumerate(H):
        if h < collapsed:
            low = True
        elif low and h > collapsed + band:
            out.append(k)
            low = False
    return np.array(out, dtype=np.int64)


def cycles(r, collapsed, band=0.0):
    """The complete regenerative cycles of a run: (integral of H, length, peak H) from each
    rise (above collapsed + band, after a collapse below collapsed) to the next."""
    H, t = r["H"], r["t"]
    ups = rises(H, collapsed, band)
    step = float(np.median(np.diff(t)))
    return [(float(H[a:b].sum()) * step, (b - a) * step, float(H[a:b].max())) for a, b in zip(ups[:-1], ups[1:])]


def regenerative(cs):
    """mean H over cycles, its standard error, the mean peak and its standard error, the
    mean cycle length, the number of cycles (nan where fewer than 2)."""
    n = len(cs)
    if n < 2:
        return {"n": n, "H": float("nan"), "H_se": float("nan"), "peak": float("nan"), "peak_se": float("nan"),
                "length": float("nan")}
    Y, T, P = (np.array([c[j] for c in cs]) for j in range(3))
    m = Y.sum() / T.sum()
    return {"n": n, "H": float(m), "H_se": float(np.sqrt(np.var(Y - m * T, ddof=1) / n) / T.mean()),
            "peak": float(P.mean()), "peak_se": float(P.std(ddof=1) / math.sqrt(n)), "length": float(T.mean())}


def verdict(a, b, key):
    comb = math.hypot(a[key + "_se"], b[key + "_se"])
    if not math.isfinite(comb) or comb == 0:
        return "n/a", float("nan")
    sig = abs(a[key] - b[key]) / comb
    return ("agree" if sig <= 2.0 else "DIFFER"), sig


def mean_se(x):
    x = np.asarray([v for v in x if math.isfinite(v)], float)
    if len(x) == 0:
        return float("nan"), float("nan")
    return float(x.mean()), (float(x.std(ddof=1) / math.sqrt(len(x))) if len(x) > 1 else float("nan"))


def label(program, dtf):
    return f"{program} t_c/{1.0 / dtf:.0f}" if abs(1.0 / dtf - round(1.0 / dtf)) < 1e-6 else f"{program} dt={dtf:g} t_c"


def g(x, d=3):
    return "-" if not math.isfinite(x) else f"{x:.{d}f}"


def pm(m, se, d=3):
    return g(m, d) if not math.isfinite(se) else f"{m:.{d}f} +- {se:.{d}f}"


def drawn_runs(rs):
    """The two runs whose series are drawn: of the longest windows (within 1 % of the
    longest), the one with the lowest mean H and the one with the highest."""
    span = [len(r["t"]) * float(np.median(np.diff(r["t"]))) for r in rs]
    longest = [r for r, w in zip(rs, span) if w >= 0.99 * max(span)]
    low = min(longest, key=lambda r: float(r["H"].mean()))
    high = max(longest, key=lambda r: float(r["H"].mean()))
    return [low] if high is low else [low, high]


def plot(path, groups):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 5.5), gridspec_kw={"width_ratios": [1, 1.6]})
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for c, (name, rs) in zip(colors, groups):
        H = np.sort(np.concatenate([r["H"] for r in rs]))
        surv = 1.0 - np.arange(len(H)) / len(H)
        a.step(H, surv, where="post", color=c, label=f"{name} ({len(rs)} runs)")
        for j, r in enumerate(drawn_runs(rs)):
            b.plot(r["t"], r["H"], color=c, lw=0.6, alpha=1.0 if j == 0 else 0.6,
                   label=f"{name}: {r['run']}")
    a.set_yscale("log")
    a.set_xlabel("H / d")
    a.set_ylabel("P(H > h), all samples pooled")
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    b.set_xlabel("t V / d (window)")
    b.set_ylabel("H / d")
    b.legend(fontsize=7, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.13))
    b.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("files", nargs="+", help="vibroshear .h5 files and LAMMPS series .txt[.gz] files")
    ap.add_argument("--point", help="the state point p,f,A")
    ap.add_argument("--select", metavar="KEY=VALUE", action="append", default=[],
                    help="keep only the vibroshear jobs whose /jobs column KEY equals VALUE (repeatable)")
    ap.add_argument("--collapsed", type=float, default=20.0, help="H/d below which the layer counts as collapsed")
    ap.add_argument("--band", type=float, default=5.0,
                    help="an excursion begins where H exceeds --collapsed by this much after a collapse (d; "
                         "more than the vibration's 2 A)")
    ap.add_argument("--csv", metavar="FILE", help="also write one row per run")
    ap.add_argument("--png", metavar="FILE", help="also draw the distributions and two series of each ensemble (of its longest windows, the lowest and the highest mean H)")
    args = ap.parse_args(argv)
    runs = []
    try:
        if not args.collapsed > 0:
            raise InputError(f"--collapsed must be a positive height, got {args.collapsed:g}")
        if not args.band >= 0:
            raise InputError(f"--band must be a height of at least 0, got {args.band:g}")
        point = parse_point(args.point) if args.point else None
        select = parse_selection(args.select)
        seen = {}
        h5s = [f for f in args.files if f.endswith((".h5", ".hdf5"))]
        txts = [f for f in args.files if f.endswith((".txt", ".txt.gz"))]
        other = [f for f in args.files if f not in h5s and f not in txts]
        if other:
            raise InputError(f"cannot tell what {', '.join(other)} is: give vibroshear .h5 or LAMMPS series .txt[.gz]")
        for f in h5s:
            if not os.path.isfile(f):
                raise InputError(f"results file {f} does not exist")
            point = read_vibroshear(f, point, select, runs, seen)
        for f in txts:
            if not os.path.isfile(f):
                raise InputError(f"series file {f} does not exist")
            point = read_lammps(f, point, runs, seen)
    except InputError as e:
        print(f"height_distribution: {e}", file=sys.stderr)
        return 2

    if "vibroshear" in seen and "lammps" in seen:
        vf = float(seen["vibroshear"][1].get("friction", 0.0))
        lf = seen["lammps"][1]["mu_p"]
        if abs(vf - lf) > 1e-12:
            print(f"height_distribution: warning: vibroshear's scene.friction is {vf:g}, LAMMPS's mu_p {lf:g}",
                  file=sys.stderr)
    keys = sorted({(r["program"], r["dt_fraction"]) for r in runs}, key=lambda k: (k[0] != "vibroshear", -k[1]))
    groups = [(label(*k), [r for r in runs if (r["program"], r["dt_fraction"]) == k]) for k in keys]
    for r in runs:
        r.update(run_stats(r, args.collapsed, args.band))
    print(f"## H at p = {point[0]:g}, f = {point[1]:g}, A = {point[2]:g}: ensembles "
          f"(collapsed: H < {args.collapsed:g} d)\n")
    rows, regen = [], []
    for name, rs in groups:
        H = np.concatenate([r["H"] for r in rs])
        regen.append((name, regenerative([c for r in rs for c in cycles(r, args.collapsed, args.band)])))
        rows.append([name, str(len(rs)), g(float(np.mean([r["window"] for r in rs])), 1),
                     pm(*mean_se([r["H_mean"] for r in rs]), 1), pm(*mean_se([r["collapsed"] for r in rs]), 3),
                     pm(*mean_se([r["H_excursion"] for r in rs]), 1), pm(*mean_se([r["excursions_per_10"] for r in rs]), 2),
                     g(float(np.quantile(H, 0.5)), 1), g(float(np.quantile(H, 0.9)), 1),
                     g(float(np.quantile(H, 0.99)), 1), g(float(H.max()), 1)])
    print(md_table(["ensemble", "runs", "window d/V", "mean H (se between runs)", "collapsed fraction", "H outside collapse",
                    "excursions per 10 d/V", "median H", "90 %", "99 %", "max"], rows))
    print("\n(Errors between runs: honest only over many runs, each much longer than the excursions; "
          "the cycles below give the error of the mean H from the excursions themselves.)")
    print("\n## The excursions as regenerative cycles (complete cycles of all runs pooled)\n")
    rows = []
    for j, (name, c) in enumerate(regen):
        row = [name, str(c["n"]), g(c["length"], 1), pm(c["H"], c["H_se"], 1), pm(c["peak"], c["peak_se"], 1)]
        if j == 0:
            row += ["-", "-"]
        else:
            vH, sH = verdict(regen[0][1], c, "H")
            vP, sP = verdict(regen[0][1], c, "peak")
            row += [f"{g(sH, 1)}, {vH}", f"{g(sP, 1)}, {vP}"]
        rows.append(row)
    print(md_table(["ensemble", "cycles", "mean cycle d/V", "mean H (cycles)", "mean peak H",
                    f"H against {regen[0][0]}: sigmas", "peak: sigmas"], rows))
    print("\n## Runs\n")
    rows = [[name, r["run"], str(r["samples"]), g(r["window"], 1), g(r["H_mean"], 1), g(r["H_sd"], 1),
             g(r["collapsed"]), g(r["H_excursion"], 1), g(r["excursions_per_10"], 2), g(r["H_p90"], 1),
             g(r["H_p99"], 1), g(r["H_max"], 1)] for name, rs in groups for r in rs]
    print(md_table(["ensemble", "run", "samples", "window d/V", "mean H", "sd H", "collapsed", "H outside collapse",
                    "excursions per 10 d/V", "90 %", "99 %", "max"], rows))
    if args.csv:
        cols = ["samples", "window", "H_mean", "H_sd", "collapsed", "H_excursion", "excursions_per_10",
                "H_p90", "H_p99", "H_max"]
        with open(args.csv, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["ensemble", "program", "dt_fraction", "file", "run", "p", "f", "A"] + cols)
            for name, rs in groups:
                for r in rs:
                    w.writerow([name, r["program"], f"{r['dt_fraction']:.6g}", r["file"], r["run"],
                                *(f"{x:g}" for x in point)] + [f"{r[c]:.6g}" for c in cols])
    if args.png:
        plot(args.png, groups)
    return 0


if __name__ == "__main__":
    sys.exit(main())
