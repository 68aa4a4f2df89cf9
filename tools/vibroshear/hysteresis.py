"""The hysteresis near the superlubric onset: runs started dense against runs started
dilated or kicked (run.start), branch by branch.

Each file is one sweep (its runs share a start: /points/start); every vibrated point's
runs are cut into stays on the dense or the dilated branch from H(t), as
vibroshear.branches does (H smoothed over whole vibration periods, a band around H* =
`threshold` times the H_bar of the pressure's f = 0 reference, the files' references
weighted by their inverse squared errors, one H* for every start). Per pressure and u, and
per start, it reports:

- the runs, and on which branch they end;
- the share of window time on the dilated branch;
- mu, H_bar and sigma_H/H_bar on each branch (over the samples on it, pooled over the runs,
  leaving out those within half a smoothing window of a switch; sigma_H is the spread of
  the unsmoothed H about the branch's mean);
- the switches, and the time of each run's first switch (from the window's start).

Both branches live at a u where some run, of either start, stays on each with its smoothed
H beyond the band on that branch's side for at least `min_stay` d/V in one stay (a stay
the window cuts counts with its time so far), the stay's mean H on its branch's side of H*
(a layer that settles inside the band keeps the label it came in with, and is not a second
branch; nor is the time it keeps that label). Per pressure: that range of u,
and each branch's mean residence time, estimated as the time spent on the branch over the
number of times it was left (all runs of the pressure's points in the range; a branch never
left has only a lower bound: the time spent).

    vibroshear-hysteresis DENSE.h5 DILATED.h5 [MORE.h5 ...] [--smooth 5] [--band 0.1]
                          [--threshold 1.5] [--min-stay 50] [--markdown] [--figure OUT.png]
                          [--series-figure OUT.png --p P --u U]

--series-figure draws, at one point (p, the u nearest U), H(t) of every run of every file
with the band around H*, and a side view of the layer from each file's snapshots
(FILE.h5.snapshots/, the last frame of its first replica's file) when it has them.
"""

import argparse
import math
import sys

import numpy as np

from . import results as vr
from .branches import DENSE, DILATED, NAMES, band_edges, classified, reference_H, reference_points, smoothed, stays
from .text_table import print_table


def run_record(series, f, H_star, smooth=5.0, band=0.1):
    """One run's branches from its series (dict of t, H, mu): the stays, the branch it ends
    on, the dilated share, the time of its first switch (NaN: none), and per branch the
    samples' count, sums of mu, H and H^2 (for pooled means and spreads)."""
    H = np.asarray(series["H"], dtype=float)
    mu = np.asarray(series["mu"], dtype=float)
    t, b, window = classified(series, f, H_star, smooth, band)
    s = stays(t, b)
    Hs = smoothed(t, H, window)
    down, up = band_edges(H_star, band)
    step = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    # A stay holds its branch when its mean H lies on that branch's side of H*: a layer
    # that settles inside the band keeps the label it entered with, and is not a branch.
    # Its clear time is the time its smoothed H spends beyond the band on its side: what
    # says the branch lived, not the label kept inside the band.
    for stay in s:
        inside = (t >= stay["start"]) & (t < stay["start"] + stay["length"])
        h = float(H[inside].mean()) if np.any(inside) else math.nan
        stay["H_mean"] = h
        stay["holds"] = bool(h > H_star) if stay["branch"] == DILATED else bool(h < H_star)
        beyond = Hs[inside] > up if stay["branch"] == DILATED else Hs[inside] < down
        stay["clear"] = float(np.count_nonzero(beyond)) * step
    rec = {"stays": s, "end": s[-1]["branch"] if s else None,
           "dilated_share": float(np.mean(b == DILATED)) if len(b) else math.nan,
           "first_switch": float(s[1]["start"] - t[0]) if len(s) > 1 else math.nan,
           "switches": max(0, len(s) - 1)}
    # The branch statistics leave out the samples within half a smoothing window of a
    # switch: the smoothed H crosses the band there a little before or after H itself.
    clear = np.ones(len(t), dtype=bool)
    for stay in s[1:]:
        clear &= np.abs(t - stay["start"]) >= window / 2
    for code, name in NAMES.items():
        sel = (b == code) & clear
        rec["n_" + name] = int(np.count_nonzero(sel))
        rec["mu_sum_" + name] = float(np.sum(mu[sel]))
        rec["H_sum_" + name] = float(np.sum(H[sel]))
        rec["H2_sum_" + name] = float(np.sum(H[sel] ** 2))
    return rec


def pooled(records, name):
    """mu, H_bar and sigma_H/H_bar over the samples on branch `name` of all records."""
    n = sum(r["n_" + name] for r in records)
    if n == 0:
        return math.nan, math.nan, math.nan
    mu = sum(r["mu_sum_" + name] for r in records) / n
    H = sum(r["H_sum_" + name] for r in records) / n
    var = max(0.0, sum(r["H2_sum_" + name] for r in records) / n - H * H)
    return mu, H, math.sqrt(var) / H if H > 0 else math.nan


def longest(records, code):
    """The longest clear time (smoothed H beyond the band on the branch's side) of a stay on
    a branch among the records (cut by the window or not) that holds the branch (its mean H
    on the branch's side of H*)."""
    lengths = [s["clear"] for r in records for s in r["stays"] if s["branch"] == code and s["holds"]]
    return max(lengths) if lengths else 0.0


def point_row(p, A, f, u, start, records, H_star):
    row = {"p": p, "A": A, "f": f, "u": u, "start": start, "runs": len(records), "H_star": H_star,
           "end_dense": sum(r["end"] == DENSE for r in records),
           "end_dilated": sum(r["end"] == DILATED for r in records),
           "dilated_share": float(np.mean([r["dilated_share"] for r in records])),
           "switches": sum(r["switches"] for r in records),
           "first_switch": [r["first_switch"] for r in records if math.isfinite(r["first_switch"])],
           "records": records}
    for code, name in NAMES.items():
        row["mu_" + name], row["H_" + name], row["sH_" + name] = pooled(records, name)
        row["longest_" + name] = longest(records, code)
    return row


def residence(records, code):
    """(time on the branch, times it was left) over the records: its mean residence time is
    their ratio (an exponential stay's estimate with the window's cuts counted)."""
    time = sum(s["length"] for r in records for s in r["stays"] if s["branch"] == code)
    exits = sum(1 for r in records for s in r["stays"][:-1] if s["branch"] == code)
    return time, exits


def pressure_summary(rows, min_stay):
    """Per pressure: the u where both branches live (a stay with at least min_stay d/V
    beyond the band on each, over both starts), and each branch's residence estimate over
    the runs there."""
    out = []
    for p in sorted(set(r["p"] for r in rows)):
        at_p = [r for r in rows if r["p"] == p]
        both = []
        for u in sorted(set(r["u"] for r in at_p)):
            recs = [rec for r in at_p if r["u"] == u for rec in r["records"]]
            if longest(recs, DENSE) >= min_stay and longest(recs, DILATED) >= min_stay:
                both.append(u)
        recs = [rec for r in at_p if r["u"] in both for rec in r["records"]]
        summary = {"p": p, "both": both, "u_all": sorted(set(r["u"] for r in at_p)), "runs": len(recs)}
        for code, name in NAMES.items():
            summary["time_" + name], summary["exits_" + name] = residence(recs, code)
        out.append(summary)
    return out


def pooled_references(results):
    """Each pressure's f = 0 H_bar over the files' own references, weighted by the inverse
    square of their errors: one H* for every start, so that a point's runs from different
    starts are cut at the same height. A reference whose H drifts (a start that falls from a
    dilute gas within its window) has a wide error and weighs little; with an error that is
    not finite and positive the plain mean is taken."""
    per_file = [reference_points(res) for res in results]
    out = {}
    for p in sorted(set().union(*per_file)):
        H = np.array([r[p][0] for r in per_file if p in r])
        err = np.array([r[p][1] for r in per_file if p in r])
        if np.all(np.isfinite(err) & (err > 0)):
            out[p] = float(np.sum(H / err**2) / np.sum(1.0 / err**2))
        else:
            out[p] = float(np.mean(H))
    return out


def rows_of(res, smooth=5.0, band=0.1, threshold=1.5, refs=None):
    """point_row for every vibrated point of a results file with time series; refs: each
    pressure's f = 0 H_bar (default the file's own, reference_H)."""
    pts = res.points
    refs = reference_H(res) if refs is None else refs
    starts = pts.column("start", "dense")
    rows = []
    for i in range(pts.n):
        if pts["f"][i] <= 0 or pts["p"][i] not in refs:
            continue
        star = threshold * refs[pts["p"][i]]
        f = float(pts["f"][i])
        records = [run_record(res.series(j), f, star, smooth, band) for j in res.finished_replicas_of(i)]
        if records:
            rows.append(point_row(float(pts["p"][i]), float(pts["A"][i]), f, float(pts["u"][i]), str(starts[i]),
                                  records, star))
    return rows


def tail_rows(res, tail):
    """Per vibrated point of a results file with time series: each finished run's H_bar,
    sigma_H/H_bar and mu over the last `tail` d/V of its window (a start's landing or a
    branch it leaves early left out), in replica order."""
    pts = res.points
    starts = pts.column("start", "dense")
    rows = []
    for i in range(pts.n):
        if pts["f"][i] <= 0:
            continue
        H_bar, sH, mu = [], [], []
        for j in res.finished_replicas_of(i):
            series = res.series(j)
            t = np.asarray(series["t"], dtype=float)
            sel = t >= t[-1] - tail
            H = np.asarray(series["H"], dtype=float)[sel]
            H_bar.append(float(H.mean()))
            sH.append(float(H.std() / H.mean()))
            mu.append(float(np.mean(np.asarray(series["mu"], dtype=float)[sel])))
        if H_bar:
            rows.append({"p": float(pts["p"][i]), "u": float(pts["u"][i]), "start": str(starts[i]),
                         "H": H_bar, "sH": sH, "mu": mu})
    return rows


def print_tail(rows, tail, markdown=False, out=None):
    head = ("p", "u", "start", "runs", "H_bar / d, last %g d/V" % tail, "sigma_H/H_bar", "mu")
    lines = []
    for r in sorted(rows, key=lambda r: (r["p"], r["u"], r["start"])):
        lines.append(("%g" % r["p"], "%.3g" % r["u"], r["start"], "%d" % len(r["H"]),
                      ", ".join("%.1f" % x for x in r["H"]), ", ".join("%.3f" % x for x in r["sH"]),
                      ", ".join("%.4f" % x for x in r["mu"])))
    print_table(head, lines, markdown, out)


def _f(x, spec):
    return "-" if x is None or not math.isfinite(x) else spec % x


def print_rows(rows, markdown=False, out=None):
    head = ("p", "u", "start", "runs", "end dense / dilated", "dilated share", "mu dense", "mu dilated",
            "H dense", "H dilated", "sigma_H/H dense", "sigma_H/H dilated", "switches", "first switch (d/V)")
    lines = []
    for r in sorted(rows, key=lambda r: (r["p"], r["u"], r["start"])):
        first = ", ".join("%.0f" % x for x in sorted(r["first_switch"])) or "-"
        lines.append(("%g" % r["p"], "%.3g" % r["u"], r["start"], "%d" % r["runs"],
                      "%d / %d" % (r["end_dense"], r["end_dilated"]), "%.2f" % r["dilated_share"],
                      _f(r["mu_dense"], "%.4f"), _f(r["mu_dilated"], "%.4f"), _f(r["H_dense"], "%.1f"),
                      _f(r["H_dilated"], "%.1f"), _f(r["sH_dense"], "%.3f"), _f(r["sH_dilated"], "%.3f"),
                      "%d" % r["switches"], first))
    print_table(head, lines, markdown, out)


def summary_lines(summaries, min_stay):
    lines = []
    for s in summaries:
        if s["both"]:
            where = "both branches live (a stay %g d/V or more beyond the band on each) at u = %s (of %s)" % (
                min_stay, ", ".join("%.3g" % u for u in s["both"]), ", ".join("%.3g" % u for u in s["u_all"]))
            parts = []
            for name in ("dense", "dilated"):
                time, exits = s["time_" + name], s["exits_" + name]
                parts.append("%s left %d times in %.0f d/V (mean stay %s)" % (
                    name, exits, time, "%.0f d/V" % (time / exits) if exits else "over %.0f d/V" % time))
            where += "; over their %d runs: %s" % (s["runs"], "; ".join(parts))
        else:
            where = "no u with a stay %g d/V or more beyond the band on both branches (u = %s)" % (
                min_stay, ", ".join("%.3g" % u for u in s["u_all"]))
        lines.append("p = %g: %s" % (s["p"], where))
    return lines


# How each start's runs are drawn in figure(): line, marker, filled.
START_STYLE = {"dense": ("-", "o", True), "dilated": ("--", "s", False), "kicked": (":", "^", False)}
# The colour of each start's H(t) in series_figure().
START_COLOUR = {"dense": "#0077bb", "dilated": "#cc3311", "kicked": "#009988"}


def figure(rows, path):
    """mu and H_bar on each branch against u, one column per pressure; filled circles:
    runs started dense, open squares: started dilated, open triangles: kicked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ps = sorted(set(r["p"] for r in rows))
    fig, axes = plt.subplots(2, len(ps), figsize=(max(7.0, 3.6 * len(ps)), 6.2), squeeze=False, sharex="col")
    colour = {"dense": "#0077bb", "dilated": "#cc3311"}
    for k, p in enumerate(ps):
        at_p = [r for r in rows if r["p"] == p]
        for start, (ls, marker, filled) in START_STYLE.items():
            sel = sorted((r for r in at_p if r["start"] == start), key=lambda r: r["u"])
            if not sel:
                continue
            for name in ("dense", "dilated"):
                u = [r["u"] for r in sel]
                for ax, key in ((axes[0][k], "mu_"), (axes[1][k], "H_")):
                    ax.plot(u, [r[key + name] for r in sel], ls=ls, lw=0.8,
                            marker=marker, ms=5, color=colour[name],
                            mfc=colour[name] if filled else "white",
                            label="%s branch, started %s" % (name, start))
        axes[0][k].set_title("p = %g" % p)
        axes[0][k].set_xscale("log")
        axes[0][k].set_yscale("log")
        axes[1][k].set_xscale("log")
        axes[1][k].set_xlabel("u = 2 pi f A / V")
    axes[0][0].set_ylabel("mu on the branch")
    axes[1][0].set_ylabel("H_bar / d on the branch")
    handles, labels = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.08, 1, 1))
    fig.savefig(path, dpi=150)
    plt.close(fig)


def series_figure(results, p, u, path, band=0.1, threshold=1.5, refs=None):
    """H(t) of every run at (p, the u nearest `u`) of each Results, and their snapshots;
    refs as rows_of's (default pooled over `results`). Returns the u drawn, or raises
    ValueError saying why nothing can be drawn."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from .reproduce_series_figures import draw_side_view, find_snapshots
    from .snapshots import read_snapshot

    colour = START_COLOUR
    picked = []   # (res, point row, start, H*)
    refs = pooled_references(results) if refs is None else refs
    for res in results:
        pts = res.points
        rows = [i for i in range(pts.n) if pts["f"][i] > 0 and math.isclose(float(pts["p"][i]), p, rel_tol=1e-9)]
        if not rows or p not in refs:
            continue
        best = min(rows, key=lambda i: abs(math.log(float(pts["u"][i]) / u)))
        picked.append((res, best, str(pts.column("start", "dense")[best]), threshold * refs[p]))
    if not picked:
        raise ValueError("no vibrated point at p = %g with an f = 0 reference in the files" % p)
    u_drawn = float(picked[0][0].points["u"][picked[0][1]])
    snaps = []
    for res, i, start, _ in picked:
        found = find_snapshots([res.path + ".snapshots"], float(res.points["p"][i]), float(res.points["f"][i]),
                               float(res.points["A"][i]))
        if found:
            snaps.append((start, found[0][0], found[0][1]))
    fig = plt.figure(figsize=(9.0, 6.8 if snaps else 3.8))
    grid = fig.add_gridspec(2 if snaps else 1, max(1, len(snaps)), height_ratios=[1.0, 1.1] if snaps else [1.0])
    ax = fig.add_subplot(grid[0, :])
    for res, i, start, star in picked:
        for k, j in enumerate(res.finished_replicas_of(i)):
            s = res.series(j)
            ax.plot(s["t"], s["H"], lw=0.5, color=colour.get(start, "0.4"), alpha=0.85 - 0.15 * (k % 3),
                    label="started %s (%d runs)" % (start, len(res.finished_replicas_of(i))) if k == 0 else None)
            if k == 0:
                ax.axhspan(star / (1 + band), star * (1 + band), color="0.85", zorder=0)
    ax.set_xlabel("t V/d (window)")
    ax.set_ylabel("H / d")
    ax.set_title("p = %g, u = %.3g: H(t) of every run; grey: the band around H* = %g x the f = 0 H_bar (+- %g %%)"
                 % (p, u_drawn, threshold, 100 * band), fontsize=9)
    ax.legend(fontsize=8, frameon=False)
    for k, (start, replica, snap_path) in enumerate(snaps):
        sax = fig.add_subplot(grid[1, k])
        gap = draw_side_view(sax, read_snapshot(snap_path))
        sax.set_title(("started %s, replica %d, last snapshot: gap %.1f d" if len(snaps) < 3 else
                       "%s, replica %d: gap %.1f d") % (start, replica, gap), fontsize=8.5)
        sax.set_xlabel("x / d")
        sax.set_ylabel("z / d")
    fig.tight_layout()
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return u_drawn


def main(argv=None):
    ap = argparse.ArgumentParser(prog="vibroshear-hysteresis",
                                 description="Runs started dense against runs started dilated or kicked: per pressure and u, "
                                             "on which branch they end, each branch's mu, H_bar and sigma_H/H_bar, "
                                             "where both branches live and how long they last (docs/model.md §3.3).")
    ap.add_argument("files", nargs="+", help="results files with time series (output.time_series true), one start each")
    ap.add_argument("--smooth", type=float, default=5.0, help="running mean of H over this many d/V, at least a period (5)")
    ap.add_argument("--band", type=float, default=0.1, help="hysteresis band around H*, relative (0.1)")
    ap.add_argument("--threshold", type=float, default=1.5,
                    help="H* is this times the H_bar of the pressure's f = 0 reference (1.5)")
    ap.add_argument("--min-stay", type=float, default=50.0,
                    help="a branch lives at a u when some run stays on it this many d/V (50)")
    ap.add_argument("--tail", type=float, metavar="T",
                    help="also list each run's H_bar, sigma_H/H_bar and mu over the last T d/V of its window")
    ap.add_argument("--markdown", action="store_true", help="the table as Markdown")
    ap.add_argument("--figure", metavar="OUT.png", help="also draw mu and H_bar per branch against u")
    ap.add_argument("--series-figure", metavar="OUT.png",
                    help="also draw H(t) of every run at one point (--p, --u) and the layer's snapshots")
    ap.add_argument("--p", type=float, help="the pressure of --series-figure")
    ap.add_argument("--u", type=float, help="the u of --series-figure (the point nearest it)")
    args = ap.parse_args(argv)
    for name in ("smooth", "band", "min_stay"):
        if not getattr(args, name) >= 0:
            ap.error("--%s must be >= 0, got %r" % (name.replace("_", "-"), getattr(args, name)))
    if not args.threshold > 0:
        ap.error("--threshold must be > 0, got %r" % args.threshold)
    if args.tail is not None and not args.tail > 0:
        ap.error("--tail must be > 0 d/V, got %r" % args.tail)
    if args.series_figure and not (args.p is not None and args.p > 0 and args.u is not None and args.u > 0):
        ap.error("--series-figure needs --p and --u, both > 0 (got --p %r, --u %r)" % (args.p, args.u))
    rows, loaded = [], []
    try:
        loaded = [vr.load(path) for path in args.files]
        refs = pooled_references(loaded)
        for res in loaded:
            rows += rows_of(res, args.smooth, args.band, args.threshold, refs)
    except (vr.ResultsError, OSError) as exc:
        print("vibroshear-hysteresis: %s" % exc, file=sys.stderr)
        return 1
    if not rows:
        print("vibroshear-hysteresis: no vibrated point with finished runs and an f = 0 reference in %s"
              % ", ".join(args.files), file=sys.stderr)
        return 2
    print_rows(rows, args.markdown)
    print()
    for line in summary_lines(pressure_summary(rows, args.min_stay), args.min_stay):
        print(("- " if args.markdown else "") + line)
    if args.tail is not None:
        print()
        print("Each run over the last %g d/V of its window:" % args.tail)
        print()
        print_tail([r for res in loaded for r in tail_rows(res, args.tail)], args.tail, args.markdown)
    if args.figure:
        figure(rows, args.figure)
        print("wrote %s" % args.figure, file=sys.stderr)
    if args.series_figure:
        try:
            u = series_figure(loaded, args.p, args.u, args.series_figure, args.band, args.threshold, refs)
        except (ValueError, vr.ResultsError) as exc:
            print("vibroshear-hysteresis: --series-figure: %s" % exc, file=sys.stderr)
            return 2
        print("wrote %s (p = %g, u = %.3g)" % (args.series_figure, args.p, u), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
