"""Which branch a run is on over its window, and how long it stays there.

Near the superlubric onset a layer lives on either of two branches: dense (H_bar close to
the sheared layer's) or dilated (a gas, H several times larger), and a run may pass from
one to the other within its window (docs/model.md §3.3). From each job's time series H(t)
(the sweep run with output.time_series true) this module:

- smooths H over whole vibration periods (a running mean over the least whole number of
  periods 1/f that spans `smooth` d/V; near the window's ends the first or last full
  span), so that the forced oscillation does not count as a switch;
- classifies every sample with a band around a threshold H*: dilated above H* (1 + band),
  dense below H* / (1 + band), otherwise as the sample before (the first samples in the
  band take the side of H* they are on);
- cuts the window into stays on one branch: their branch, start and length; the first and
  the last stay are censored (they began before the window or end with it, so their
  length is a lower bound).

H* is, for a bistable point (/points/bistable), the geometric mean of its branches'
H_dense and H_dilated; for any other point `threshold` times the H_bar of the pressure's
f = 0 reference (default 1.5: a layer 50 % thicker than at rest), or an absolute
`--H-star`. Per point it reports the share of window time on the dilated branch (the mean of
its runs' shares), mu and H_bar averaged over the samples on each branch, the switches, the
longest completed stay on each branch and the longest censored one (a lower bound on how
long a branch lasts).

    python3 -m vibroshear.branches FILE.h5 [FILE.h5 ...] [--all] [--smooth 5] [--band 0.1]
                                   [--threshold 1.5 | --H-star H] [--markdown]
"""

import argparse
import math
import sys

import numpy as np

from . import results as vr
from .text_table import print_table

DENSE, DILATED = 0, 1
NAMES = {DENSE: "dense", DILATED: "dilated"}


def smoothed(t, H, window):
    """Running mean of H over `window` (in the units of t): centred, and near the ends the
    first or last full window, so that every mean spans the same whole periods."""
    t = np.asarray(t, dtype=float)
    H = np.asarray(H, dtype=float)
    if len(t) < 2 or window <= 0:
        return H.copy()
    step = float(np.median(np.diff(t)))
    n = max(1, int(round(window / step)))
    if n <= 1:
        return H.copy()
    n = min(n, len(H))
    csum = np.concatenate(([0.0], np.cumsum(H)))
    lo = np.clip(np.arange(len(H)) - n // 2, 0, len(H) - n)
    return (csum[lo + n] - csum[lo]) / n


def band_edges(H_star, band):
    """The hysteresis band around H*: (lower, upper) edges, H* / (1 + band) and H* (1 + band)."""
    return H_star / (1.0 + band), H_star * (1.0 + band)


def classify(H_smooth, H_star, band):
    """Branch of every sample: DILATED above H* (1 + band), DENSE below H* / (1 + band), the
    previous sample's in between (the first ones: the side of H* they are on)."""
    down, up = band_edges(H_star, band)
    out = np.empty(len(H_smooth), dtype=np.int8)
    state = None
    for i, h in enumerate(H_smooth):
        if h > up:
            state = DILATED
        elif h < down:
            state = DENSE
        elif state is None:
            state = DILATED if h > H_star else DENSE
        out[i] = state
    return out


def stays(t, branch):
    """The window cut into stays: list of dicts branch, start, length, censored (the first and
    the last stay run past the window's edge). A sample stands for the interval up to the next."""
    t = np.asarray(t, dtype=float)
    if len(t) == 0:
        return []
    step = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    edges = np.flatnonzero(np.diff(branch)) + 1
    starts = np.concatenate(([0], edges))
    ends = np.concatenate((edges, [len(t)]))
    out = []
    for k, (a, b) in enumerate(zip(starts, ends)):
        end_time = t[b] if b < len(t) else t[-1] + step
        out.append({"branch": int(branch[a]), "start": float(t[a]), "length": float(end_time - t[a]),
                    "censored": k == 0 or k == len(starts) - 1})
    return out


def classified(series, f, H_star, smooth=5.0, band=0.1):
    """A job's sample times, the branch of each sample (DENSE, DILATED) from its H(t)
    smoothed over the least whole number of periods 1/f that spans `smooth` d/V (`smooth`
    itself at f = 0), and that window."""
    t = np.asarray(series["t"], dtype=float)
    window = max(1, math.ceil(smooth * f - 1e-9)) / f if f > 0 else smooth
    return t, classify(smoothed(t, series["H"], window), H_star, band), window


def job_branches(series, f, H_star, smooth=5.0, band=0.1):
    """One job's stays and per-branch means from its series (dict of t, H, mu)."""
    H, mu = series["H"], series["mu"]
    t, b, _ = classified(series, f, H_star, smooth, band)
    out = {"stays": stays(t, b), "samples": len(t), "dilated_share": float(np.mean(b == DILATED)) if len(b) else math.nan}
    for code, name in NAMES.items():
        sel = b == code
        out["mu_" + name] = float(np.mean(mu[sel])) if np.any(sel) else math.nan
        out["H_" + name] = float(np.mean(H[sel])) if np.any(sel) else math.nan
        out["n_" + name] = int(np.count_nonzero(sel))
    return out


def reference_points(res):
    """Each pressure's f = 0 reference: (H_bar, its error), the mean over its replicas."""
    pts = res.points
    out = {}
    for p in sorted(set(pts["p"].tolist())):
        sel = (pts["p"] == p) & (pts["f"] == 0)
        if np.any(sel):
            err = pts["H_err"][sel]
            err = err[np.isfinite(err)]
            out[p] = (float(np.nanmean(pts["H_mean"][sel])), float(err.mean()) if err.size else math.nan)
    return out


def reference_H(res):
    """H_bar of each pressure's f = 0 reference point (mean over its replicas)."""
    return {p: h for p, (h, _) in reference_points(res).items()}


def point_rows(res, all_points=False, smooth=5.0, band=0.1, threshold=1.5, H_star=None):
    """One dict per point analysed: the bistable ones (all vibrated ones with all_points)."""
    pts = res.points
    bistable = pts.column("bistable", 0).astype(bool)
    H_dense, H_dilated = pts.column("H_dense"), pts.column("H_dilated")
    refs = reference_H(res)
    rows = []
    for i in range(pts.n):
        if pts["f"][i] <= 0 or not (all_points or bistable[i]):
            continue
        if H_star is not None:
            star, rule = float(H_star), "given"
        elif bistable[i] and np.isfinite(H_dense[i]) and np.isfinite(H_dilated[i]):
            star, rule = math.sqrt(H_dense[i] * H_dilated[i]), "branches"
        elif pts["p"][i] in refs:
            star, rule = threshold * refs[pts["p"][i]], "reference"
        else:
            continue
        per_job = [job_branches(res.series(j), float(pts["f"][i]), star, smooth, band)
                   for j in res.finished_replicas_of(i)]
        if not per_job:
            continue
        all_stays = [s for pj in per_job for s in pj["stays"]]
        row = {"p": float(pts["p"][i]), "f": float(pts["f"][i]), "A": float(pts["A"][i]),
               "bistable": bool(bistable[i]), "H_star": star, "rule": rule, "runs": len(per_job),
               "switches": sum(len(pj["stays"]) - 1 for pj in per_job),
               "dilated_share": float(np.mean([pj["dilated_share"] for pj in per_job]))}
        for code, name in NAMES.items():
            n = np.array([pj["n_" + name] for pj in per_job], dtype=float)
            for q in ("mu", "H"):
                v = np.array([pj[q + "_" + name] for pj in per_job])
                ok = n > 0
                row[q + "_" + name] = float(np.sum(v[ok] * n[ok]) / np.sum(n[ok])) if np.any(ok) else math.nan
            done = [s["length"] for s in all_stays if s["branch"] == code and not s["censored"]]
            cut = [s["length"] for s in all_stays if s["branch"] == code and s["censored"]]
            row["longest_" + name] = max(done) if done else math.nan
            row["censored_" + name] = max(cut) if cut else math.nan
        rows.append(row)
    return rows


def _fmt(x, spec="%.3g"):
    return "-" if x is None or (isinstance(x, float) and not np.isfinite(x)) else spec % x


def print_rows(rows, markdown=False, out=None):
    head = ("p", "f", "A", "bistable", "H* (rule)", "runs", "switches", "dilated share",
            "mu dense", "mu dilated", "H dense", "H dilated",
            "longest stay dense (censored)", "longest stay dilated (censored)")
    lines = []
    for r in rows:
        lines.append(("%g" % r["p"], "%.4g" % r["f"], "%g" % r["A"], "yes" if r["bistable"] else "no",
                      "%.3g (%s)" % (r["H_star"], r["rule"]), "%d" % r["runs"], "%d" % r["switches"],
                      "%.2f" % r["dilated_share"], _fmt(r["mu_dense"], "%.4f"), _fmt(r["mu_dilated"], "%.4f"),
                      _fmt(r["H_dense"], "%.1f"), _fmt(r["H_dilated"], "%.1f"),
                      "%s (%s)" % (_fmt(r["longest_dense"], "%.0f"), _fmt(r["censored_dense"], "%.0f")),
                      "%s (%s)" % (_fmt(r["longest_dilated"], "%.0f"), _fmt(r["censored_dilated"], "%.0f"))))
    print_table(head, lines, markdown, out)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="vibroshear-branches",
                                 description="Which branch (dense or dilated) each run is on over its window, "
                                             "how often it switches and how long it stays (docs/model.md §3.3).")
    ap.add_argument("files", nargs="+", help="results files with time series (output.time_series true)")
    ap.add_argument("--all", action="store_true", help="every vibrated point, not only the bistable ones")
    ap.add_argument("--smooth", type=float, default=5.0, help="running mean of H over this many d/V, at least a period (5)")
    ap.add_argument("--band", type=float, default=0.1, help="hysteresis band around H*, relative (0.1)")
    ap.add_argument("--threshold", type=float, default=1.5,
                    help="H* for a point that is not bistable: this times the f = 0 reference's H_bar (1.5)")
    ap.add_argument("--H-star", type=float, default=None, help="H* in d for every point")
    ap.add_argument("--markdown", action="store_true", help="the table as Markdown")
    args = ap.parse_args(argv)
    for name in ("smooth", "band", "threshold"):
        if not getattr(args, name) >= 0:
            ap.error("--%s must be >= 0, got %r" % (name, getattr(args, name)))
    if args.H_star is not None and not args.H_star > 0:
        ap.error("--H-star must be > 0, got %r" % args.H_star)
    rows = []
    for path in args.files:
        try:
            res = vr.load(path)
            rows += point_rows(res, args.all, args.smooth, args.band, args.threshold, args.H_star)
        except (vr.ResultsError, OSError) as exc:
            print("vibroshear-branches: %s" % exc, file=sys.stderr)
            return 1
    if not rows:
        print("vibroshear-branches: no %s point with finished runs in %s"
              % ("vibrated" if args.all else "bistable", ", ".join(args.files)), file=sys.stderr)
        return 2
    print_rows(rows, args.markdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())
