"""A shorter production window against the longer one of the same runs.

    vibroshear-compare-windows LONG.h5 [...] --vs SHORT.h5 [...]
        [--tolerance T] [--csv OUT.csv] [--markdown OUT.md] [--worst N]

LONG files: a sweep's results; SHORT files: `vibroshear rewindow` of them (the same jobs
over a later or shorter window of their own runs: the runs a longer transient and a
shorter window would have made, on the same trajectories). Every /jobs row of SHORT is
paired with the row of LONG of the same seed and state point (the same run); rows
without a partner, and failed ones, are left out and counted; a run two SHORT files hold
(the f = 0 reference of a pressure split in parts) is counted once.

Per pair and observable x (mu, H_mean, sigma_H_over_H): d = x_short - x_long, d relative
to |x_long|, and z = d / err_short, the distance in the short window's own error (mu:
mu_run_err, the run's error widened for drift; H: H_err; sigma_H/H_bar: its error). The
short window is a part of the long one, so d is not the difference of two independent
runs: for steady, uncorrelated windows var(d) = err_short^2 (1 - q), q the share of the
long window the short one covers when it is its start (skip 0), and err_short^2 +
err_long^2 - 2 q' err_long^2 with the overlap q' in general; the tool gives, per group,
the fraction of pairs with |z| <= 1 and |z| <= 2 beside what honest error bars would give
(normal d with that variance). Fewer than expected: the short window's error bars are too
small for the change the window makes (slow modes, drift), the honest error of a mean over
it is larger than its bootstrap.

Groups: each pressure, for the vibrated jobs (f > 0) and the f = 0 references apart, and
all together; in a sweep with setting axes (an accuracy ladder: N, k_n, dt that vary among
the pairs), each pressure and setting apart. "within T": |d| <= T |x_long| (T =
--tolerance, default 0.05). The cost is the steps, sum(short) / sum(long) (transient
included).
"""
import argparse
import csv
import math
import sys

import numpy as np

from . import compare_ensembles as ce  # its status code and Markdown table, so the tools count alike
from . import results as vr  # the one reader of results files

OBS = (("mu", "mu_run_err"), ("H_mean", "H_err"), ("sigma_H_over_H", "sigma_H_over_H_err"))
# The setting axes a sweep may vary (/jobs column, its name in the tables).
SETTINGS = (("particles", "N"), ("stiffness", "k_n/(p d)"), ("dt_fraction", "dt/t_c"))


def rows_of(path):
    res = vr.load(path)
    j = res.jobs
    need = ("seed", "p", "f", "A", "status", "steps", "window", "transient") + tuple(n for pair in OBS for n in pair)
    missing = [k for k in need if k not in j.stored]
    if missing:
        raise vr.ResultsError("%s: %s %s missing" % (path, ", ".join("/jobs/" + k for k in missing),
                                                       "is" if len(missing) == 1 else "are"))
    cols = {k: np.asarray(j.code(k) if k == "status" else j[k]) for k in need}
    for name, _ in SETTINGS:  # tables from before the setting axes lack them
        cols[name] = (np.asarray(j[name], dtype=float) if name in j.stored
                      else np.full(len(cols["seed"]), np.nan))
    derived = res.attrs.get("derived_from", "")
    n = len(cols["seed"])
    out = []
    for r in range(n):
        out.append({k: (v[r].item() if hasattr(v[r], "item") else v[r]) for k, v in cols.items()})
    return out, derived


def normal_within(k, sd):
    """P(|N(0, sd^2)| <= k) for sd > 0."""
    return math.erf(k / (sd * math.sqrt(2.0))) if sd > 0 else 1.0


def pair_rows(long_paths, short_paths):
    long_by = {}
    for path in long_paths:
        rows, _ = rows_of(path)
        for r in rows:
            long_by[(int(r["seed"]), r["p"], r["f"], r["A"])] = r
    pairs, unpaired, failed, repeated = [], 0, 0, 0
    seen = set()
    for path in short_paths:
        rows, derived = rows_of(path)
        if not derived:
            print(f"compare_windows: {path} has no root attribute derived_from: it is not a "
                  "`vibroshear rewindow` file, so its runs are not those of the long files", file=sys.stderr)
            sys.exit(1)
        for r in rows:
            key = (int(r["seed"]), r["p"], r["f"], r["A"])
            if key in seen:  # the same run in two files (a reference both parts of a split pressure hold)
                repeated += 1
                continue
            seen.add(key)
            partner = long_by.get(key)
            if partner is None:
                unpaired += 1
            elif int(r["status"]) == ce.STATUS_FAILED or int(partner["status"]) == ce.STATUS_FAILED:
                failed += 1
            else:
                pairs.append((partner, r))
    return pairs, unpaired, failed, repeated


def overlap_share(lo, so):
    """The expected var(d) / err_short^2 for windows [skip, skip + w] inside [0, W] (steady,
    uncorrelated on the scale of the windows): var(mean_s - mean_L) with err^2 ~ 1/length."""
    W, w, skip = lo["window"], so["window"], so["transient"] - lo["transient"]
    if not (W > 0 and w > 0):
        return math.nan
    overlap = max(0.0, min(skip + w, W) - max(skip, 0.0))
    # var(s) = 1/w, var(L) = 1/W, cov(s, L) = overlap / (w W)  (in units of sigma^2 tau)
    var = 1.0 / w + 1.0 / W - 2.0 * overlap / (w * W)
    return var * w  # relative to var(s) = 1/w


def summarise(group, tol):
    res = {"jobs": len(group)}
    for name, err in OBS:
        d, rel, z, expect1, expect2 = [], [], [], [], []
        for lo, so in group:
            x, y, e = lo[name], so[name], so[err]
            if not (np.isfinite(x) and np.isfinite(y)):
                continue
            d.append(y - x)
            rel.append((y - x) / abs(x) if x != 0 else math.inf)
            z.append((y - x) / e if e > 0 else math.inf)
            sd = math.sqrt(max(overlap_share(lo, so), 0.0))
            expect1.append(normal_within(1.0, sd))
            expect2.append(normal_within(2.0, sd))
        rel, z = np.abs(np.array(rel)), np.abs(np.array(z))
        n = len(z)
        res[name] = {
            "n": n,
            "median_rel": float(np.median(rel)) if n else math.nan,
            "p90_rel": float(np.quantile(rel, 0.9)) if n else math.nan,
            "within_T": float(np.mean(rel <= tol)) if n else math.nan,
            "z1": float(np.mean(z <= 1.0)) if n else math.nan,
            "z2": float(np.mean(z <= 2.0)) if n else math.nan,
            "z1_expected": float(np.mean(expect1)) if n else math.nan,
            "z2_expected": float(np.mean(expect2)) if n else math.nan,
        }
    steps_long = sum(lo["steps"] for lo, _ in group)
    steps_short = sum(so["steps"] for _, so in group)
    res["cost"] = steps_short / steps_long if steps_long > 0 else math.nan
    return res


def pct(x):
    return "n/a" if not np.isfinite(x) else f"{100.0 * x:.0f} %"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("long", nargs="+", help="results files of the sweeps (the long windows)")
    ap.add_argument("--vs", nargs="+", required=True, help="their `vibroshear rewindow` files")
    ap.add_argument("--tolerance", type=float, default=0.05, help="relative tolerance T (default 0.05)")
    ap.add_argument("--csv", help="write one row per group and observable")
    ap.add_argument("--markdown", help="write the tables as Markdown")
    ap.add_argument("--worst", type=int, default=8, help="list the N pairs farthest apart in mu (default 8)")
    a = ap.parse_args(argv)
    if not (a.tolerance > 0):
        ap.error(f"--tolerance {a.tolerance} must be > 0")

    try:
        pairs, unpaired, failed, repeated = pair_rows(a.long, a.vs)
    except vr.ResultsError as e:
        print(f"compare_windows: error: {e}", file=sys.stderr)
        return 2
    if not pairs:
        print("compare_windows: no pairs: the --vs files hold no run of the long files "
              f"({unpaired} rows without a partner)", file=sys.stderr)
        return 1
    windows = sorted({(round(so["transient"] - lo["transient"], 3), round(so["window"], 1), round(lo["window"], 1))
                      for lo, so in pairs})
    varying = [(c, name) for c, name in SETTINGS
               if len({lo[c] for lo, _ in pairs if not math.isnan(lo[c])}) > 1]

    def setting(lo):
        return tuple(lo[c] for c, _ in varying)

    groups = {}
    for lo, so in pairs:
        kind = "references (f = 0)" if lo["f"] == 0 else "vibrated"
        groups.setdefault((lo["p"], setting(lo), kind), []).append((lo, so))
        groups.setdefault(("all", (), kind), []).append((lo, so))
    order = sorted((k for k in groups if k[0] != "all"), key=lambda k: (k[2], k[0], k[1])) + \
        sorted((k for k in groups if k[0] == "all"), key=lambda k: k[2])

    def label(key):
        p, values, kind = key
        parts = [f"{p} {kind}" if p == "all" else f"{p:g}"]
        parts += [f"{name} = {v:g}" for (_, name), v in zip(varying, values)]
        return ", ".join(parts + ([] if p == "all" else [kind]))

    lines = [f"{len(pairs)} runs paired ({unpaired} without a partner, {failed} failed on a side left out"
             + (f", {repeated} held by a second file counted once" if repeated else "") + f"); T = {a.tolerance:g}."]
    # The windows as (skip, short window, long window): one line is the common case.
    lines.append("Windows (skip, short, long; d/V, as run, whole periods): " +
                 ", ".join(f"({s:g}, {w:g}, {W:g})" for s, w, W in windows[:6]) +
                 (f" and {len(windows) - 6} more" if len(windows) > 6 else ""))
    lines.append("")
    header = [", ".join(["p"] + [name for _, name in varying])] + ["jobs", "cost (steps)"] + [f"{n}: median, 90th percentile of abs(d)/x; within T; abs(z) <= 1 (honest); abs(z) <= 2 (honest)"
                                            for n, _ in OBS]
    table, csv_rows = [], []
    for key in order:
        s = summarise(groups[key], a.tolerance)
        cells = [label(key), str(s["jobs"]), f"{s['cost']:.2f}"]
        for name, _ in OBS:
            o = s[name]
            cells.append(f"{pct(o['median_rel'])}, {pct(o['p90_rel'])}; {pct(o['within_T'])}; "
                         f"{pct(o['z1'])} ({pct(o['z1_expected'])}); {pct(o['z2'])} ({pct(o['z2_expected'])})")
            csv_rows.append({"p": key[0], "kind": key[2],
                             **{c: v for (c, _), v in zip(varying, key[1] or ("",) * len(varying))},
                             "observable": name, "jobs": o["n"], "cost": s["cost"],
                             **{k: o[k] for k in ("median_rel", "p90_rel", "within_T", "z1", "z1_expected", "z2",
                                                  "z2_expected")}})
        table.append(cells)
    lines.append(ce.md_table(header, table))
    if a.worst > 0:
        lines.append("")
        lines.append(f"The {a.worst} runs farthest apart in mu, in the short window's errors:")
        lines.append("")
        far = sorted(pairs, key=lambda q: -abs((q[1]["mu"] - q[0]["mu"]) / q[1]["mu_run_err"])
                     if q[1]["mu_run_err"] > 0 else math.inf)
        rows = [[f"{lo['p']:g}", f"{lo['f']:.4g}", f"{lo['A']:g}"] + [f"{lo[c]:g}" for c, _ in varying] +
                [f"{lo['mu']:.4f}",
                 f"{so['mu']:.4f} +- {so['mu_run_err']:.4f}", f"{(so['mu'] - lo['mu']) / so['mu_run_err']:+.1f}",
                 f"{lo['H_mean']:.2f}, {so['H_mean']:.2f}"] for lo, so in far[:a.worst]]
        lines.append(ce.md_table(["p", "f", "A"] + [name for _, name in varying] + ["mu (long)", "mu (short) +- err", "z", "H_mean long, short"], rows))
    text = "\n".join(lines)
    print(text)
    if a.markdown:
        with open(a.markdown, "w") as f:
            f.write(text + "\n")
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(csv_rows[0].keys()))
            w.writeheader()
            w.writerows(csv_rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
