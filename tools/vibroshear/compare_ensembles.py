"""Compare vibroshear and LAMMPS as ensembles of independent runs.

    vibroshear-compare-ensembles RESULTS.h5 [...] LAMMPS.jsonl [...] [--csv FILE] [--runs]

Inputs, told apart by their ending:
  *.h5     vibroshear results files. Every row of /jobs whose status is not `failed`
           is one run; rows at the same (p, f, A) across all given files form that
           state point's ensemble (replicas of one file, or files whose sweeps differ
           only in `seed`). A job id met twice (the same file given twice) counts once.
           When a file has /points, its own mu_err (and mu_spread, n_replicas) is shown.
           The runs of one state point must share the numerical settings (/jobs
           columns particles, wall_nx, wall_ny, stiffness, k_n, dt_fraction, production):
           a file whose sweep made one of them an axis (an accuracy ladder) is refused
           unless --select KEY=VALUE keeps one value, e.g. --select dt_fraction=0.02.
  *.jsonl  LAMMPS runs, one JSON line each (tools/lammps/reference.sh, ensemble.sh):
           keys p, f, A, mu, mu_err, H, seed (transient, window, wall_seconds if present).
           A seed met twice at the same state point and windows counts once.
At f = 0 the amplitude is irrelevant (the plane is at rest): such runs are the state
point (p, 0, A = 0) whatever A they carry (vibroshear's f = 0 reference job has A = 0).

For every state point present on both sides: the number of runs R, the ensemble mean,
standard deviation (ddof 1) and standard error sd/sqrt(R) of mu and of H; the difference
vibroshear - LAMMPS, the combined standard error sqrt(se1^2 + se2^2) and the difference
in combined sigmas. Verdict "agree" when |diff| <= 2 combined standard errors, else
"DIFFER" (a disagreement to report, not to explain away). With fewer than 2 runs on a
side no standard error exists and the verdict is "n/a".

A third table sets each side's spread between runs against its single-run error bars
(vibroshear's bootstrap mu_err, LAMMPS's batch-means mu_err): a ratio well above 1 says
one run's error bar does not cover the spread between independent runs.

--select KEY=VALUE (repeatable): keep only the vibroshear runs whose /jobs column KEY
equals VALUE (relative tolerance 1e-9); an unknown column, or a value no run has, is an
error. The LAMMPS runs run the study's k_n = 1e4 p d and N = 3150 (reference.sh) and
the time step each JSON line names, dt = t_c/dtfrac (DTFRAC, default 50; a line without
the key is 50): the LAMMPS runs of one state point must share it, --lammps-dtfrac N keeps
only those at N, and a note says where vibroshear's dt_fraction is not 1/dtfrac.

Where H varies between the runs of either side by more than 10 % of its mean, a note says
the state is intermittent and points to vibroshear.height_distribution: a few windows of a
gas that collapses and rises again sample its mean H poorly, however small their standard
error looks.

Output: Markdown tables on stdout; --csv FILE writes one row per state point with every
number. --runs also lists the individual runs. --fail-on-differ: exit 1 if any DIFFER.
"""
import argparse
import csv
import json
import math
import os
import sys

import numpy as np

from . import results as vr  # the one reader of results files
from .text_table import md_table  # noqa: F401 (also used as compare_ensembles.md_table)

SIGMAS = 2.0  # the agreement bound, in combined standard errors; fixed on purpose
# H's spread between runs (sd/mean) above which a state point is flagged as intermittent.
# In results/validation's comparisons: dense and steady flows 0.1 to 1.5 %, p = 10, f = 0.5
# (partly dilated) 6 and 10 %, the frictional gases 14 to 47 %, and at p = 1, f = 0.3
# LAMMPS's runs 76 % (one of four dilated to 56 d).
SWINGING_H = 0.1
STATUS_FAILED = 2
# The numerical settings the runs of one state point must share (when /jobs has them).
SETTINGS = ("particles", "wall_nx", "wall_ny", "stiffness", "k_n", "dt_fraction", "production")


class InputError(Exception):
    pass


def key_of(p, f, A):
    # At f = 0 the plane is at rest whatever A: vibroshear's reference job has A = 0,
    # a LAMMPS run at f = 0 may carry any A. Both are the state point (p, 0, 0).
    if float(f) == 0.0:
        A = 0.0
    return (float(f"{p:.10g}"), float(f"{f:.10g}"), float(f"{A:.10g}"))


def fmt_num(x):
    return f"{x:g}"


def matches(column, value):
    """Where a numeric column equals a --select value (relative tolerance 1e-9)."""
    return np.isclose(np.asarray(column).astype(float), value, rtol=1e-9, atol=0.0)


def parse_selection(items):
    """["KEY=VALUE", ...] -> {KEY: float VALUE}."""
    sel = {}
    for item in items or []:
        key, eq, value = item.partition("=")
        if not eq or not key:
            raise InputError(f"--select {item!r}: expected KEY=VALUE, e.g. --select dt_fraction=0.02")
        try:
            sel[key] = float(value)
        except ValueError:
            raise InputError(f"--select {item!r}: the value {value!r} is not a number")
    return sel


def read_vibroshear(path, runs, points, notes, select=None, matched=None):
    if not os.path.isfile(path):
        raise InputError(f"vibroshear results file {path} does not exist")
    try:
        res = vr.load(path)  # the one reader of results files
    except vr.ResultsError as e:
        raise InputError(str(e))
    jobs = res.jobs
    need = ["p", "f", "A", "mu", "mu_err", "H_mean", "status"]
    missing = [n for n in need if n not in jobs.stored]
    if missing:
        raise InputError(f"{path}: /jobs lacks the dataset(s) {', '.join('/jobs/' + n for n in missing)}")
    col = {n: (jobs.code(n) if n == "status" else np.asarray(jobs[n])) for n in need}
    n = jobs.n
    opt = {}
    for name in ("id", "replica", "wall_time", "transient", "window") + SETTINGS:
        if name in jobs.stored and np.shape(jobs[name]) == (n,):
            opt[name] = np.asarray(jobs[name])
    select = select or {}
    for key in select:
        if key not in jobs.stored or np.shape(jobs[key]) != (n,):
            raise InputError(f"{path}: --select {key}=...: /jobs has no column {key!r} "
                             f"(its columns: {', '.join(sorted(jobs.stored))})")
        opt.setdefault(key, np.asarray(jobs[key]))
    keep = np.ones(n, dtype=bool)
    for key, value in select.items():
        hit = matches(opt[key], value)
        if matched is not None and hit.any():
            matched.add(key)
        keep &= hit
    seed = res.config.get("seed") if isinstance(res.config, dict) else None
    failed = 0
    for i in range(n):
        if not keep[i]:
            continue
        if int(col["status"][i]) == STATUS_FAILED:
            failed += 1
            continue
        k = key_of(col["p"][i], col["f"][i], col["A"][i])
        ident = int(opt["id"][i]) if "id" in opt else (path, i)
        runs.setdefault(k, {})
        if ident in runs[k]:
            notes.append(f"{path}: job {ident:016x} at p={k[0]:g} f={k[1]:g} A={k[2]:g} was already read "
                         f"from another file; counted once")
            continue
        runs[k][ident] = {
            "file": path, "row": i, "seed": seed,
            "replica": int(opt["replica"][i]) if "replica" in opt else None,
            "mu": float(col["mu"][i]), "mu_err": float(col["mu_err"][i]), "H": float(col["H_mean"][i]),
            "status": int(col["status"][i]),
            "wall_seconds": float(opt["wall_time"][i]) if "wall_time" in opt else float("nan"),
            "transient": float(opt["transient"][i]) if "transient" in opt else float("nan"),
            "window": float(opt["window"][i]) if "window" in opt else float("nan"),
            "settings": {x: float(opt[x][i]) for x in SETTINGS if x in opt},
        }
    if failed:
        notes.append(f"{path}: {failed} failed job(s) left out")
    if not res.legacy:  # the file has /points
        pts = res.points
        pneed = ["p", "f", "A", "mu", "mu_err"]
        pmiss = [x for x in pneed if x not in pts.stored]
        if pmiss:
            raise InputError(f"{path}: /points lacks the dataset(s) {', '.join('/points/' + x for x in pmiss)}")
        pc = {x: np.asarray(pts[x]) for x in pneed}
        for x in ("mu_spread", "n_replicas"):
            if x in pts.stored:
                pc[x] = np.asarray(pts[x])
        pkeep = np.ones(len(pc["p"]), dtype=bool)
        for key, value in select.items():
            if key in pts.stored and np.shape(pts[key]) == pc["p"].shape:
                pkeep &= matches(pts[key], value)
            else:  # /points without the setting: its rows cannot be told apart
                pkeep[:] = False
        for i in range(len(pc["p"])):
            if not pkeep[i]:
                continue
            k = key_of(pc["p"][i], pc["f"][i], pc["A"][i])
            points.setdefault(k, []).append({
                "file": path, "mu": float(pc["mu"][i]), "mu_err": float(pc["mu_err"][i]),
                "mu_spread": float(pc["mu_spread"][i]) if "mu_spread" in pc else float("nan"),
                "n_replicas": int(pc["n_replicas"][i]) if "n_replicas" in pc else -1,
            })


def check_settings(runs):
    """Refuses a state point whose vibroshear runs differ in a numerical setting."""
    for k, rs in sorted(runs.items()):
        for x in SETTINGS:
            values = sorted({r["settings"][x] for r in rs.values() if x in r["settings"]})
            if len(values) > 1:
                files = sorted({os.path.basename(r["file"]) for r in rs.values()})
                raise InputError(
                    f"the vibroshear runs at p={k[0]:g} f={k[1]:g} A={k[2]:g} ({', '.join(files)}) differ in "
                    f"{x}: {', '.join(f'{v:g}' for v in values)}; an ensemble is one setting: keep one with "
                    f"--select {x}=VALUE")


def check_lammps_settings(runs):
    """Refuses a state point whose LAMMPS runs differ in their time step."""
    for k, rs in sorted(runs.items()):
        values = sorted({r["dtfrac"] for r in rs.values()})
        if len(values) > 1:
            files = sorted({os.path.basename(r["file"]) for r in rs.values()})
            raise InputError(
                f"the LAMMPS runs at p={k[0]:g} f={k[1]:g} A={k[2]:g} ({', '.join(files)}) differ in dtfrac: "
                f"{', '.join(map(str, values))}; an ensemble is one setting: keep one with --lammps-dtfrac N")


def read_lammps(path, runs, notes, dtfrac=None):
    if not os.path.isfile(path):
        raise InputError(f"LAMMPS runs file {path} does not exist")
    with open(path) as fh:
        for lineno, line in enumerate(fh, 1):
            line = line.strip()
            if not line:
                continue
            try:
                r = json.loads(line)
            except ValueError as e:
                raise InputError(f"{path}:{lineno}: not a JSON line ({e})")
            if not isinstance(r, dict):
                raise InputError(f"{path}:{lineno}: expected a JSON object")
            missing = [x for x in ("p", "f", "A", "mu", "mu_err", "H", "seed") if x not in r]
            if missing:
                raise InputError(f"{path}:{lineno}: lacks the key(s) {', '.join(missing)}")
            try:
                step = int(r.get("dtfrac", 50))
            except (TypeError, ValueError):
                raise InputError(f"{path}:{lineno}: dtfrac must be an integer, got {r.get('dtfrac')!r}")
            if dtfrac is not None and step != dtfrac:
                continue
            k = key_of(r["p"], r["f"], r["A"])
            ident = (int(r["seed"]), r.get("transient"), r.get("window"), step)
            runs.setdefault(k, {})
            if ident in runs[k]:
                notes.append(f"{path}:{lineno}: seed {r['seed']} at p={k[0]:g} f={k[1]:g} A={k[2]:g} "
                             f"(same windows) met again; counted once")
                continue
            runs[k][ident] = {
                "file": path, "row": lineno, "seed": int(r["seed"]), "replica": None,
                "mu": float(r["mu"]), "mu_err": float(r["mu_err"]), "H": float(r["H"]), "status": 0,
                "wall_seconds": float(r.get("wall_seconds", float("nan"))),
                "transient": float(r.get("transient", float("nan"))),
                "window": float(r.get("window", float("nan"))),
                "dtfrac": step,
            }


def ensemble(rs, field):
    x = np.array([r[field] for r in rs], dtype=float)
    n = len(x)
    mean = float(x.mean()) if n else float("nan")
    sd = float(x.std(ddof=1)) if n >= 2 else float("nan")
    se = sd / math.sqrt(n) if n >= 2 else float("nan")
    return n, mean, sd, se


def compare(a, b):
    """a, b: (n, mean, sd, se). Returns diff, combined se, sigmas, verdict."""
    diff = a[1] - b[1]
    comb = math.sqrt(a[3] ** 2 + b[3] ** 2) if (a[0] >= 2 and b[0] >= 2) else float("nan")
    if not math.isfinite(comb):
        return diff, comb, float("nan"), "n/a"
    sig = abs(diff) / comb if comb > 0 else (0.0 if diff == 0 else float("inf"))
    return diff, comb, sig, ("agree" if abs(diff) <= SIGMAS * comb else "DIFFER")


def windows(rs):
    tw = sorted({(r["transient"], r["window"]) for r in rs})
    return "; ".join(sorted({f"{t:.4g}+{w:.4g}" for t, w in tw}))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("files", nargs="+", help="vibroshear .h5 files and LAMMPS .jsonl files")
    ap.add_argument("--csv", metavar="FILE", help="also write the comparison as CSV")
    ap.add_argument("--runs", action="store_true", help="also list the individual runs")
    ap.add_argument("--png", metavar="FILE", help="also draw every run's mu and the ensemble means +- 2 se")
    ap.add_argument("--fail-on-differ", action="store_true", help="exit 1 when a state point differs")
    ap.add_argument("--select", metavar="KEY=VALUE", action="append",
                    help="keep only the vibroshear runs whose /jobs column KEY equals VALUE (repeatable)")
    ap.add_argument("--lammps-dtfrac", metavar="N", type=int,
                    help="keep only the LAMMPS runs at dt = t_c/N (their JSON lines' dtfrac; 50 when absent)")
    args = ap.parse_args(argv)

    vs_runs, lmp_runs, points, notes = {}, {}, {}, []
    try:
        h5s = [f for f in args.files if f.endswith((".h5", ".hdf5"))]
        jls = [f for f in args.files if f.endswith((".jsonl", ".json"))]
        other = [f for f in args.files if f not in h5s and f not in jls]
        if other:
            raise InputError(f"cannot tell what {', '.join(other)} is: give vibroshear .h5 or LAMMPS .jsonl files")
        if not h5s:
            raise InputError("no vibroshear results file (.h5) given")
        if not jls:
            raise InputError("no LAMMPS runs file (.jsonl) given")
        select, matched = parse_selection(args.select), set()
        for f in h5s:
            read_vibroshear(f, vs_runs, points, notes, select, matched)
        for key in select:
            if key not in matched:
                raise InputError(f"--select {key}={select[key]:g}: no vibroshear run has {key} = {select[key]:g}")
        vs_runs = {k: rs for k, rs in vs_runs.items() if rs}
        if select and not vs_runs:
            raise InputError("no vibroshear run has " + " and ".join(f"{x} = {v:g}" for x, v in select.items()))
        check_settings(vs_runs)
        if select:
            notes.append("vibroshear runs selected by " + ", ".join(f"{x} = {v:g}" for x, v in select.items()))
        for f in jls:
            read_lammps(f, lmp_runs, notes, args.lammps_dtfrac)
        lmp_runs = {k: rs for k, rs in lmp_runs.items() if rs}
        if args.lammps_dtfrac is not None and not lmp_runs:
            raise InputError(f"--lammps-dtfrac {args.lammps_dtfrac}: no LAMMPS run has dtfrac {args.lammps_dtfrac}")
        check_lammps_settings(lmp_runs)
    except InputError as e:
        print(f"compare_ensembles: {e}", file=sys.stderr)
        return 2

    both = sorted(set(vs_runs) & set(lmp_runs))
    only_vs = sorted(set(vs_runs) - set(lmp_runs))
    only_lmp = sorted(set(lmp_runs) - set(vs_runs))
    if not both:
        print("compare_ensembles: no state point (p, f, A) is present on both sides", file=sys.stderr)
        return 2

    def g(x, d=4):
        return "-" if not math.isfinite(x) else f"{x:.{d}f}"

    mu_rows, h_rows, err_rows, time_rows, csv_rows = [], [], [], [], []
    any_differ = False
    for k in both:
        vr, lr = list(vs_runs[k].values()), list(lmp_runs[k].values())
        vmu, lmu = ensemble(vr, "mu"), ensemble(lr, "mu")
        vH, lH = ensemble(vr, "H"), ensemble(lr, "H")
        dmu, cmu, smu, vermu = compare(vmu, lmu)
        dH, cH, sH, verH = compare(vH, lH)
        any_differ |= "DIFFER" in (vermu, verH)
        pts = points.get(k, [])
        pts_err = ", ".join(g(q["mu_err"]) for q in pts) if pts else "-"
        pkey = [fmt_num(k[0]), fmt_num(k[1]), fmt_num(k[2])]
        mu_rows.append(pkey + [
            str(vmu[0]), g(vmu[1]), g(vmu[2]), g(vmu[3]), pts_err,
            str(lmu[0]), g(lmu[1]), g(lmu[2]), g(lmu[3]),
            f"{dmu:+.4f}", g(cmu), g(smu, 1), vermu])
        h_rows.append(pkey + [
            str(vH[0]), g(vH[1], 3), g(vH[2], 3), g(vH[3], 3),
            str(lH[0]), g(lH[1], 3), g(lH[2], 3), g(lH[3], 3),
            f"{dH:+.3f}", g(cH, 3), g(sH, 1), verH])
        v1 = float(np.mean([r["mu_err"] for r in vr]))
        l1 = float(np.mean([r["mu_err"] for r in lr]))
        err_rows.append(pkey + [g(v1), g(vmu[2]), g(vmu[2] / v1, 1) if v1 > 0 else "-",
                                g(l1), g(lmu[2]), g(lmu[2] / l1, 1) if l1 > 0 else "-"])
        vdrift = sum(1 for r in vr if r["status"] == 1)
        vwall = float(np.nansum([r["wall_seconds"] for r in vr]))
        lwall = float(np.nansum([r["wall_seconds"] for r in lr]))
        time_rows.append(pkey + [str(vmu[0]), g(vwall, 0), g(vwall / vmu[0], 0), str(lmu[0]), g(lwall, 0),
                                 g(lwall / lmu[0], 0), g((lwall / lmu[0]) / (vwall / vmu[0]), 1) if vwall > 0 else "-"])
        csv_rows.append({
            "p": k[0], "f": k[1], "A": k[2],
            "vs_windows": windows(vr), "vs_n": vmu[0], "vs_drifting": vdrift,
            "vs_mu": vmu[1], "vs_mu_sd": vmu[2], "vs_mu_se": vmu[3], "vs_mu_err_single_mean": v1,
            "vs_points_mu_err": ";".join(f"{q['mu_err']:.6g}" for q in pts),
            "vs_points_mu_spread": ";".join(f"{q['mu_spread']:.6g}" for q in pts),
            "vs_points_n_replicas": ";".join(str(q["n_replicas"]) for q in pts),
            "vs_H": vH[1], "vs_H_sd": vH[2], "vs_H_se": vH[3], "vs_wall_seconds": vwall,
            "lmp_windows": windows(lr), "lmp_dtfrac": lr[0]["dtfrac"], "lmp_n": lmu[0],
            "lmp_mu": lmu[1], "lmp_mu_sd": lmu[2], "lmp_mu_se": lmu[3], "lmp_mu_err_single_mean": l1,
            "lmp_H": lH[1], "lmp_H_sd": lH[2], "lmp_H_se": lH[3], "lmp_wall_seconds": lwall,
            "mu_diff": dmu, "mu_combined_se": cmu, "mu_diff_sigmas": smu, "mu_verdict": vermu,
            "H_diff": dH, "H_combined_se": cH, "H_diff_sigmas": sH, "H_verdict": verH,
        })
        if windows(vr) != windows(lr):
            notes.append(f"p={k[0]:g} f={k[1]:g} A={k[2]:g}: the windows (transient+window) differ: "
                         f"vibroshear {windows(vr)}, LAMMPS {windows(lr)}")
        ldt = lr[0]["dtfrac"]
        vdt = sorted({r["settings"]["dt_fraction"] for r in vr if "dt_fraction" in r["settings"]})
        if vdt and abs(vdt[0] * ldt - 1.0) > 1e-9:
            notes.append(f"p={k[0]:g} f={k[1]:g} A={k[2]:g}: the time steps differ: vibroshear dt = t_c * "
                         f"{vdt[0]:g}, LAMMPS dt = t_c / {ldt}")
        if vdrift:
            notes.append(f"p={k[0]:g} f={k[1]:g} A={k[2]:g}: {vdrift} of vibroshear's {vmu[0]} runs flagged drifting (kept)")
        swings = [f"{side} {sd / mean:.0%}" for side, (n, mean, sd, _) in (("vibroshear", vH), ("LAMMPS", lH))
                  if n >= 2 and mean > 0 and sd / mean > SWINGING_H]
        if swings:
            notes.append(f"p={k[0]:g} f={k[1]:g} A={k[2]:g}: H varies between runs by {', '.join(swings)} of its "
                         f"mean (sd/mean): an intermittent state, whose window means a few runs sample poorly; "
                         f"compare the runs' series with vibroshear-height-distribution before trusting the H verdict")

    print(f"## mu: vibroshear (vs) against LAMMPS (lmp), ensembles of independent runs\n")
    print(md_table(["p", "f", "A", "vs R", "vs mu", "vs sd", "vs se", "vs /points mu_err",
                    "lmp R", "lmp mu", "lmp sd", "lmp se", "diff", "comb. se", "|diff|/se", "verdict"], mu_rows))
    print(f"\n## H/d: the same runs\n")
    print(md_table(["p", "f", "A", "vs R", "vs H", "vs sd", "vs se", "lmp R", "lmp H", "lmp sd", "lmp se",
                    "diff", "comb. se", "|diff|/se", "verdict"], h_rows))
    print(f"\n## Single-run error bars against the spread between runs (mu)\n")
    print(md_table(["p", "f", "A", "vs mean single-run err", "vs sd between runs", "ratio",
                    "lmp mean single-run err", "lmp sd between runs", "ratio"], err_rows))
    print(f"\n## Machine time (wall seconds: vibroshear /jobs/wall_time, LAMMPS wall_seconds)\n")
    print(md_table(["p", "f", "A", "vs R", "vs total s", "vs s per run", "lmp R", "lmp total s", "lmp s per run",
                    "lmp/vs per run"], time_rows))
    print(f"\nVerdict: \"agree\" when |diff| <= {SIGMAS:g} combined standard errors "
          f"sqrt(se_vs^2 + se_lmp^2), se = sd/sqrt(R).")
    if args.runs:
        print("\n## Runs\n")
        rows = []
        for k in both:
            for side, rs in (("vibroshear", vs_runs[k]), ("lammps", lmp_runs[k])):
                for r in rs.values():
                    rows.append([fmt_num(k[0]), fmt_num(k[1]), fmt_num(k[2]), side, os.path.basename(r["file"]),
                                 "-" if r["seed"] is None else str(r["seed"]),
                                 "-" if r["replica"] is None else str(r["replica"]),
                                 g(r["mu"]), g(r["mu_err"]), g(r["H"], 3),
                                 {0: "ok", 1: "drifting"}.get(r["status"], str(r["status"])),
                                 g(r["wall_seconds"], 1)])
        print(md_table(["p", "f", "A", "program", "file", "seed", "replica", "mu", "mu_err (single run)", "H",
                        "status", "wall s"], rows))
    if only_vs or only_lmp:
        print("\n## State points run by one program only (no comparison)\n")
        rows = []
        for side, keys, runs in (("vibroshear", only_vs, vs_runs), ("lammps", only_lmp, lmp_runs)):
            for k in keys:
                rs = list(runs[k].values())
                m, hh = ensemble(rs, "mu"), ensemble(rs, "H")
                rows.append([fmt_num(k[0]), fmt_num(k[1]), fmt_num(k[2]), side, str(m[0]), g(m[1]), g(m[2]), g(m[3]),
                             g(hh[1], 3), g(hh[2], 3), str(sum(1 for r in rs if r["status"] == 1))])
        print(md_table(["p", "f", "A", "program", "R", "mu", "sd", "se", "H", "H sd", "drifting"], rows))
    for k in only_vs:
        notes.append(f"p={k[0]:g} f={k[1]:g} A={k[2]:g}: only in the vibroshear files ({len(vs_runs[k])} runs)")
    for k in only_lmp:
        notes.append(f"p={k[0]:g} f={k[1]:g} A={k[2]:g}: only in the LAMMPS files ({len(lmp_runs[k])} runs)")
    if notes:
        print("\nNotes:\n" + "\n".join(f"- {n}" for n in notes))
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(csv_rows[0].keys()))
            w.writeheader()
            for r in csv_rows:
                w.writerow({c: (f"{v:.6g}" if isinstance(v, float) else v) for c, v in r.items()})
    if args.png:
        plot(args.png, both, vs_runs, lmp_runs)
    return 1 if (args.fail_on_differ and any_differ) else 0


def plot(path, both, vs_runs, lmp_runs):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(max(5.0, 1.1 * len(both) + 2.0), 4.0))
    sides = (("vibroshear", vs_runs, -0.15, "tab:blue"), ("LAMMPS", lmp_runs, 0.15, "tab:orange"))
    for side, runs, dx, colour in sides:
        for i, k in enumerate(both):
            mus = np.array([r["mu"] for r in runs[k].values()])
            n, m, sd, se = ensemble(list(runs[k].values()), "mu")
            ax.plot(np.full(len(mus), i + dx), mus, "o", ms=3.5, mfc="none", color=colour,
                    label=f"{side}: runs" if i == 0 else None)
            if n >= 2:
                ax.errorbar([i + dx + 0.06], [m], yerr=[2 * se], fmt="s", ms=5, color=colour, capsize=3,
                            label=f"{side}: mean +- 2 se" if i == 0 else None)
    ax.set_xticks(range(len(both)))
    ax.set_xticklabels([f"p={k[0]:g}\nf={k[1]:g}" + (f"\nA={k[2]:g}" if k[1] != 0 else "") for k in both], fontsize=8)
    ax.set_yscale("log")
    ax.set_ylabel("mu")
    ax.set_title("mu of independent runs, vibroshear against LAMMPS", fontsize=10)
    ax.grid(True, which="both", axis="y", alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


if __name__ == "__main__":
    sys.exit(main())
