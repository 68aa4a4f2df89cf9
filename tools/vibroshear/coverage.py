"""How honest a state point's error bars are, from an ensemble of its replicas.

For every state point of the files with at least 4 finished replicas, and for each of mu,
H_bar and sigma_H/H_bar, it reports:

- the spread of the replicas' values (sd, n - 1) against the median of their one-run
  errors (/jobs ..._err: the error a lone run reports);
- how often one run's 95 % interval holds the mean of the others (every run in turn);
- how often the combined interval of R = 2 and R = 4 replicas (the sweep's rule,
  combine_runs: sqrt(max(spread^2, mean err^2) / R) times Student's t with R - 1 degrees
  of freedom) holds the mean of the remaining replicas, over every choice of the R.

The remaining replicas' mean has an error of its own, so with few replicas these are
descriptive figures, not a test: an interval that holds the others' mean in 95 % of
draws is honest.

    python3 -m vibroshear.coverage FILE.h5 [FILE.h5 ...] [--min-replicas 4] [--markdown]
"""

import argparse
import itertools
import math
import sys

import numpy as np

from . import results as vr
from .text_table import md_table

QUANTITIES = (
    ("mu", "mu", "mu_err", "mu_ci_low", "mu_ci_high"),
    ("H_bar", "H_mean", "H_err", None, None),
    ("sigma_H/H_bar", "sigma_H_over_H", "sigma_H_over_H_err", None, None),
)


def _t_quantile(dof, confidence=0.95):
    """Student's t quantile; scipy when present, else a table of the few dof used."""
    try:
        from scipy import stats

        return float(stats.t.ppf(0.5 + confidence / 2, dof))
    except ImportError:  # pragma: no cover - Debian's python3-scipy is installed with the rest
        table = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365}
        if confidence != 0.95 or dof not in table:
            raise
        return table[dof]


def combined_interval(values, errors, confidence=0.95):
    """The sweep's combined interval of R runs (combine_runs, sweep/stats/statistics.hpp)."""
    values = np.asarray(values, float)
    errors = np.asarray(errors, float)
    r = len(values)
    mean = float(values.mean())
    per_run = max(float(values.var(ddof=1)), float(np.mean(errors**2)))
    half = _t_quantile(r - 1, confidence) * math.sqrt(per_run / r)
    return mean - half, mean + half


def point_coverage(values, errors, lows=None, highs=None, confidence=0.95, sizes=(2, 4)):
    """The figures of one quantity at one point: a dict (see the module's text)."""
    values = np.asarray(values, float)
    errors = np.asarray(errors, float)
    n = len(values)
    z = _t_quantile(10**9, confidence)  # the normal quantile
    out = {
        "n": n,
        "mean": float(values.mean()),
        "spread": float(values.std(ddof=1)),
        "median_err": float(np.median(errors)),
    }
    out["ratio"] = out["spread"] / out["median_err"] if out["median_err"] > 0 else math.nan
    hits = 0
    for i in range(n):
        others = float(np.delete(values, i).mean())
        lo = lows[i] if lows is not None else values[i] - z * errors[i]
        hi = highs[i] if highs is not None else values[i] + z * errors[i]
        hits += lo <= others <= hi
    out["single"] = hits / n
    for r in sizes:
        if n - r < 1:
            out["R%d" % r] = (0, 0)
            continue
        held = total = 0
        for chosen in itertools.combinations(range(n), r):
            rest = np.delete(values, chosen).mean()
            lo, hi = combined_interval(values[list(chosen)], errors[list(chosen)], confidence)
            held += lo <= rest <= hi
            total += 1
        out["R%d" % r] = (held, total)
    return out


def coverage(paths, min_replicas=4):
    """Rows (dicts) for every point with at least min_replicas finished replicas."""
    rows = []
    for path in paths:
        res = vr.load(path)
        jobs, points = res.jobs, res.points
        status = jobs.code("status") if "status" in jobs else None
        for row in range(len(points["p"])):
            replicas = [j for j in res.replicas_of(row) if status is None or status[j] != 2]
            if len(replicas) < min_replicas:
                continue
            for name, value, error, low, high in QUANTITIES:
                if value not in jobs or error not in jobs:
                    continue
                v = np.asarray(jobs[value])[replicas]
                e = np.asarray(jobs[error])[replicas]
                lo = np.asarray(jobs[low])[replicas] if low and low in jobs else None
                hi = np.asarray(jobs[high])[replicas] if high and high in jobs else None
                ok = np.isfinite(v) & np.isfinite(e)
                if ok.sum() < min_replicas:
                    continue
                c = point_coverage(v[ok], e[ok], lo[ok] if lo is not None else None, hi[ok] if hi is not None else None)
                c.update(
                    file=path,
                    quantity=name,
                    p=float(points["p"][row]),
                    f=float(points["f"][row]),
                    A=float(points["A"][row]),
                    Gamma=float(points["Gamma"][row]),
                )
                rows.append(c)
    return rows


def frac(t):
    """A count of held choices (held, total) as "held/total (percent)", "-" for none."""
    return "%d/%d (%.0f %%)" % (t[0], t[1], 100 * t[0] / t[1]) if t[1] else "-"


def markdown(rows):
    header = ["p", "f", "A", "Gamma", "quantity", "n", "mean", "spread", "median one-run error", "spread / error",
              "one run covers the others", "R = 2 covers the rest", "R = 4 covers the rest"]

    cells = [["%g" % r["p"], "%.4g" % r["f"], "%g" % r["A"], "%.3g" % r["Gamma"], r["quantity"], "%d" % r["n"],
              "%.5g" % r["mean"], "%.3g" % r["spread"], "%.3g" % r["median_err"], "%.2f" % r["ratio"],
              "%.0f %%" % (100 * r["single"]), frac(r["R2"]), frac(r["R4"])] for r in rows]
    return md_table(header, cells)


def pooled(rows):
    """The figures of every point pooled, one row per quantity: points, the median of
    spread / error, one run's coverage over all runs, and R replicas' over all choices."""
    out = []
    for name in dict.fromkeys(r["quantity"] for r in rows):
        sel = [r for r in rows if r["quantity"] == name]
        runs = sum(r["n"] for r in sel)
        ratios = [r["ratio"] for r in sel if math.isfinite(r["ratio"])]
        out.append({"quantity": name, "points": len(sel), "runs": runs,
                    "median_ratio": float(np.median(ratios)) if ratios else math.nan,
                    "single": sum(r["single"] * r["n"] for r in sel) / runs,
                    "R2": tuple(map(sum, zip(*(r["R2"] for r in sel)))),
                    "R4": tuple(map(sum, zip(*(r["R4"] for r in sel))))})
    return out


def pooled_markdown(table):
    header = ["quantity", "points", "runs", "median spread / error", "one run covers the others",
              "R = 2 covers the rest", "R = 4 covers the rest"]

    cells = [[r["quantity"], "%d" % r["points"], "%d" % r["runs"], "%.2f" % r["median_ratio"],
              "%.0f %%" % (100 * r["single"]), frac(r["R2"]), frac(r["R4"])] for r in table]
    return md_table(header, cells)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="vibroshear-coverage", description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+", help="results files (HDF5) whose points have replicas")
    ap.add_argument("--min-replicas", type=int, default=4, help="points with at least this many finished replicas")
    ap.add_argument("--pooled", action="store_true",
                    help="one row per quantity, every point pooled, instead of one row per point and quantity")
    args = ap.parse_args(argv)
    if args.min_replicas < 3:
        ap.error("--min-replicas %d: at least 3 (one run against the mean of at least two others)" % args.min_replicas)
    try:
        rows = coverage(args.files, args.min_replicas)
    except (OSError, vr.ResultsError) as e:
        print("vibroshear-coverage: %s" % e, file=sys.stderr)
        return 2
    if not rows:
        print("vibroshear-coverage: no point has %d finished replicas" % args.min_replicas, file=sys.stderr)
        return 2
    print(pooled_markdown(pooled(rows)) if args.pooled else markdown(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
