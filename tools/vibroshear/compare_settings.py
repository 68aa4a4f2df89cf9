"""Numerical settings against a reference, as ensembles of independent vibroshear runs.

    vibroshear-compare-settings REF.h5 [...] --vs FILE.h5 [...] [--ref-setting KEY=VALUE ...]
                                [--tolerance T] [--csv OUT.csv]

REF files: the reference runs (typically the study's settings); --vs files: runs at other
settings (the setting axes of a sweep, e.g. scene.dt_fraction = [0.05, 0.1]). Every /jobs
row that did not fail is one run; runs are grouped by state point (p, f, A) and by their
numerical settings (dt_fraction, stiffness, particles, production, and k_n, the normal
stiffness the run used: with "stiffness": "auto" runs of different overlap_margin differ
only there), so seeds and replicas of one setting form its ensemble, across files (a job
id met twice counts once). At f = 0 the amplitude is irrelevant (A is taken as 0).
--ref-setting KEY=VALUE keeps only the reference runs with that setting (repeatable; a
file with a setting axis can then be its own reference: FILE.h5 --ref-setting
dt_fraction=0.05 --vs FILE.h5).

For each state point, each setting of the --vs files beside the reference's: R, the mean
and the standard error sd/sqrt(R) of mu, H_mean and sigma_H_over_H; the difference from
the reference in combined standard errors sqrt(se^2 + se_ref^2) and relative to the
reference; the mean CPU seconds per run (/jobs/wall_time) and its ratio to the
reference's. Verdict per observable: "ok" when |diff| <= 2 combined errors or within
T |x_ref| (T = --tolerance, default 0.05); else "DIFFERS". With fewer than 2 runs on a
side there is no standard error ("n/a").
"""
import argparse
import csv
import math
import sys

import numpy as np

# The state-point key, ensemble statistics, combined-error comparison and Markdown table
# of the vibroshear-against-LAMMPS comparison, so that both tools count alike.
from . import compare_ensembles as ce
from . import results as vr  # the one reader of results files

OBS = ("mu", "H_mean", "sigma_H_over_H")
SETTINGS = ("dt_fraction", "stiffness", "particles", "production", "k_n")


def runs(paths):
    seen, out = set(), []
    for path in paths:
        j = vr.load(path).jobs
        missing = [k for k in ("id", "p", "f", "A", "wall_time", "status") + OBS if k not in j.stored]
        if missing:
            raise vr.ResultsError("%s: %s %s missing" % (path, ", ".join("/jobs/" + k for k in missing),
                                                           "is" if len(missing) == 1 else "are"))
        status = j.code("status")  # the status enum: ok, drifting, failed
        col = {k: j[k] for k in ("id", "p", "f", "A", "wall_time") + OBS + SETTINGS if k in j.stored}
        for r in range(len(status)):
            if int(status[r]) == ce.STATUS_FAILED or int(col["id"][r]) in seen:
                continue
            seen.add(int(col["id"][r]))
            point = ce.key_of(col["p"][r], col["f"][r], col["A"][r])
            setting = tuple(float(col[k][r]) if k in col else math.nan for k in SETTINGS)
            out.append({"point": point, "setting": setting, "wall": float(col["wall_time"][r]), "id": int(col["id"][r]),
                        **{k: float(col[k][r]) for k in OBS}})
    return out


def parse_ref_settings(items):
    """--ref-setting KEY=VALUE items as {key: float}; ValueError naming a bad one."""
    out = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or key not in SETTINGS:
            raise ValueError("--ref-setting %r: give KEY=VALUE with KEY one of %s" % (item, ", ".join(SETTINGS)))
        try:
            out[key] = float(value)
        except ValueError:
            raise ValueError("--ref-setting %r: %r is not a number" % (item, value)) from None
    return out


def matches(setting, wanted):
    """Whether a run's setting tuple has every wanted value (relative 1e-9)."""
    for key, value in wanted.items():
        have = setting[SETTINGS.index(key)]
        if not (math.isfinite(have) and abs(have - value) <= 1e-9 * max(abs(value), 1e-300)):
            return False
    return True


def ensemble(rows):
    e = {"R": len(rows), "wall": float(np.mean([r["wall"] for r in rows]))}
    for k in OBS:
        e[k] = ce.ensemble(rows, k)  # (n, mean, sd, se)
    return e


def label(setting):
    parts = []
    for k, v in zip(SETTINGS, setting):
        if not math.isnan(v):
            parts.append(f"{k}={v:g}")
    return " ".join(parts)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="vibroshear-compare-settings", description=__doc__.splitlines()[0],
                                 epilog="Verdict per observable: ok within 2 combined standard errors or --tolerance "
                                        "relative, else DIFFERS; n/a with fewer than 2 runs on a side.")
    ap.add_argument("ref", nargs="+", metavar="REF.h5", help="results files of the reference runs")
    ap.add_argument("--vs", nargs="+", required=True, metavar="FILE.h5",
                    help="results files of the runs at other settings, each setting compared with the reference")
    ap.add_argument("--ref-setting", action="append", default=[], metavar="KEY=VALUE",
                    help="keep only the reference runs with this setting (%s; repeatable)" % ", ".join(SETTINGS))
    ap.add_argument("--tolerance", type=float, default=0.05,
                    help="a difference within this fraction of the reference's value is ok (0.05)")
    ap.add_argument("--csv", metavar="OUT.csv", help="also write the table as CSV")
    a = ap.parse_args(argv)
    try:
        wanted = parse_ref_settings(a.ref_setting)
    except ValueError as e:
        ap.error(str(e))
    try:
        ref, other = runs(a.ref), runs(a.vs)
    except vr.ResultsError as e:
        print(f"vibroshear-compare-settings: error: {e}", file=sys.stderr)
        return 2
    if wanted:
        ref = [r for r in ref if matches(r["setting"], wanted)]
        if not ref:
            print("vibroshear-compare-settings: no reference run has %s"
                  % ", ".join("%s = %g" % kv for kv in wanted.items()), file=sys.stderr)
            return 2
        # A run of the reference is not compared with itself.
        ids = {r["id"] for r in ref}
        other = [r for r in other if r["id"] not in ids]
    points = sorted({r["point"] for r in ref} & {r["point"] for r in other})
    if not points:
        print("vibroshear-compare-settings: no state point in both the reference and the --vs files", file=sys.stderr)
        return 2
    table = []
    for pt in points:
        e0 = ensemble([r for r in ref if r["point"] == pt])
        for s in sorted({r["setting"] for r in other if r["point"] == pt}):
            e = ensemble([r for r in other if r["point"] == pt and r["setting"] == s])
            row = {"p": pt[0], "f": pt[1], "A": pt[2], "setting": label(s), "R": e["R"], "R_ref": e0["R"],
                   "cpu_s": e["wall"], "cpu_ref_s": e0["wall"], "speedup": e0["wall"] / e["wall"]}
            for k in OBS:
                diff, _, sig, agree = ce.compare(e[k], e0[k])
                rel = abs(diff) / abs(e0[k][1]) if e0[k][1] != 0 else math.nan
                if agree == "n/a":
                    verdict = "n/a"
                else:
                    verdict = "ok" if (agree == "agree" or rel <= a.tolerance) else "DIFFERS"
                row.update({k: e[k][1], k + "_se": e[k][3], k + "_ref": e0[k][1], k + "_ref_se": e0[k][3],
                            k + "_sigmas": sig, k + "_rel": rel, k + "_verdict": verdict})
            table.append(row)
    print(f"Settings against the reference, ensembles of independent runs; verdict ok: within 2 combined "
          f"standard errors or {a.tolerance:g} relative.\n")
    columns = ["p", "f", "A", "setting", "R (ref)"]
    for k in OBS:
        columns += [k, f"{k} ref", "diff (sigmas, rel.)"]
    columns += ["CPU s/run (ref)", "speed-up"]
    lines = []
    for r in table:
        cells = [f"{r['p']:g}", f"{r['f']:g}", f"{r['A']:g}", r["setting"], f"{r['R']} ({r['R_ref']})"]
        for k in OBS:
            cells += [f"{r[k]:.4g} +- {r[k + '_se']:.2g}", f"{r[k + '_ref']:.4g} +- {r[k + '_ref_se']:.2g}",
                      f"{r[k + '_sigmas']:.1f}, {100 * r[k + '_rel']:.1f} % {r[k + '_verdict']}"]
        cells += [f"{r['cpu_s']:.0f} ({r['cpu_ref_s']:.0f})", f"{r['speedup']:.2f}"]
        lines.append(cells)
    print(ce.md_table(columns, lines))
    if a.csv:
        with open(a.csv, "w", newline="") as out:
            w = csv.DictWriter(out, fieldnames=list(table[0].keys()))
            w.writeheader()
            w.writerows(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
