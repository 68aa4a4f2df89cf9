"""What accuracy costs in time: the accuracy-cost front of numerical settings.

    vibroshear-accuracy FILE.h5 [FILE.h5 ...] [--tolerance T]
        [--rule relative|errors|both] [--out DIR] [--csv TABLE.csv] [--dpi N]

Each FILE is the results file of a sweep whose numerical settings are sweep axes
(`scene.stiffness`, `scene.dt_fraction`, `scene.particles`, `run.production` given
as a list or space; /points then has a row per state point and setting). Several
files may be given, typically one ladder each (configs/accuracy_*.json): every file
is analysed on its own and the answers are put side by side.

The reference. In each file and at each state point (p, f, A) the reference is the
most accurate setting the file holds: the largest stiffness k_n/(p d), the smallest
dt_fraction, the largest N and the longest production window, each among the values
of that axis (an axis that does not vary is held where it is). A file whose settings
are the full product of its axes (which is what a sweep expands) always holds it.
Files whose references differ (ladders that vary one axis each from a common base)
are each compared with their own reference; the tool says whether they share it.

For each state point and setting it reports, per observable (mu, H_mean,
sigma_H_over_H, with the errors of /points, which come from the spread between
replicas), the value and its error (H_mean of a smaller layer in its smaller box,
the particles ladder, is compared at the reference's grains per wall area:
H_bar (nx ny / (nx ny)_ref) (N_ref / N), column H_scale of the CSV; sigma_H/H_bar is
compared as it is, its change with N being the finite-size effect itself), |x - x_ref|, that difference in combined errors
sqrt(err^2 + err_ref^2), the steps and the CPU time (the sum of the replicas'
wall_time: one job runs on one core, so these are seconds of one core; on a shared
machine they include the time the job waited for it), and a verdict:

  relative   |x - x_ref| <= T |x_ref|           (T = --tolerance, default 0.05)
  errors     |x - x_ref| <= 2 sqrt(err^2 + err_ref^2)
  both       both of them (the default rule is relative)

A setting outside T |x_ref| but within 2 combined errors is "unresolved": these
replicas cannot tell whether it is within T. Both checks are always in the table and the CSV; --rule picks the one used for the
verdict and for "cheapest setting within tolerance" (the setting of least CPU time
whose verdict holds, per state point and observable, and for all three together).
The errors rule alone passes anything whose error bars are wide: read it with the
error bars of the second row of the figures.

Writes (DIR = --out, default .):
  accuracy.md                the Markdown tables (also printed)
  accuracy.csv               one row per file, state point and setting (or --csv)
  accuracy_mu.png, accuracy_H_mean.png, accuracy_sigma_H.png
      the front, one column per state point: top |x - x_ref| (bar: combined error),
      bottom x's error bar, both against CPU time, log-log, one marker per setting
      ladder, T |x_ref| as a dashed line; a failed setting (no replica finished) is
      named in the panel; the reference's CPU time is a dotted vertical line.

Exit status 0, or 2 with a message naming the file when a file cannot be used (no
/points, no setting axis that varies, no row at the most accurate setting).
"""

import argparse
import csv
import math
import os
import sys

import numpy as np

from . import results as vr  # the one reader of results files

ResultsError = vr.ResultsError

# The setting axes, the direction that is more accurate (+1: larger), and their labels.
AXES = [
    ("stiffness", +1, "k_n/(p d)"),
    ("dt_fraction", -1, "dt/t_c"),
    ("particles", +1, "N"),
    ("production", +1, "window (d/V)"),
]
AXIS_NAMES = [a[0] for a in AXES]
OBSERVABLES = [
    # column, error column, file suffix, label, short name
    ("mu", "mu_err", "mu", r"$\mu$", "mu"),
    ("H_mean", "H_err", "H_mean", r"$\bar{H}/d$", "H_mean"),
    ("sigma_H_over_H", "sigma_H_over_H_err", "sigma_H", r"$\sigma_H/\bar{H}$", "sigma_H/H"),
]
RULES = ("relative", "errors", "both")
LABEL_OFFSETS = [(4, 3), (4, -9), (-4, 3), (-4, -9), (4, 8), (-4, 8)]
ERROR_SIGMAS = 2.0

LADDER_STYLES = [
    dict(marker="o", color="#4477aa"), dict(marker="s", color="#ee7733"),
    dict(marker="^", color="#228833"), dict(marker="D", color="#aa3377"),
    dict(marker="v", color="#66ccee"), dict(marker="P", color="#bbbbbb"),
]


# ----------------------------------------------------------------------------------
# Formatting
# ----------------------------------------------------------------------------------

def fmt_g(v, digits=3):
    if v is None or not np.isfinite(v):
        return "nan"
    return "%.*g" % (digits, v)


def fmt_pm(value, err):
    """value +- err, err to two significant digits and value to the same place."""
    if not np.isfinite(value):
        return "n/a"
    if not (np.isfinite(err) and err > 0):
        return "%.4g" % value
    digits = vr.error_decimals(err)
    return "%.*f ± %.*f" % (digits, value, digits, err)


def fmt_axis(name, value):
    """One setting as short text: k=1e3, dt=t_c/20, N=400, T=50."""
    if name == "stiffness":
        e = math.log10(value) if value > 0 else float("nan")
        if np.isfinite(e) and abs(e - round(e)) < 1e-9:
            return "k=1e%d" % round(e)
        return "k=%.3g" % value
    if name == "dt_fraction":
        inv = 1.0 / value
        if abs(inv - round(inv)) < 1e-6:
            return "dt=t_c/%d" % round(inv)
        return "dt=%.3gt_c" % value
    if name == "particles":
        return "N=%d" % int(value)
    if name == "production":
        return "T=%g" % value
    return "%s=%g" % (name, value)


def state_label(p, f, A, gamma=None, tex=False):
    if f == 0:
        text = "p = %g, f = 0" % p
    else:
        text = "p = %g, f = %g, A = %g" % (p, f, A)
        if gamma is not None and np.isfinite(gamma):
            text += (r", $\Gamma$ = %.2g" if tex else ", Gamma = %.2g") % gamma
    return text


# ----------------------------------------------------------------------------------
# Reading and analysing
# ----------------------------------------------------------------------------------

class Ladder:
    """One results file: its /points with their settings, its varying axes."""

    def __init__(self, path):
        self.path = path
        self.name = os.path.basename(path)
        res = vr.load(path)
        if res.legacy:
            raise ResultsError(
                "%s: group /points is missing (a file written before /points existed): "
                "the accuracy study needs the state points with their replicas combined"
                % path)
        pts = res.points
        missing = [a for a in AXIS_NAMES if a not in pts]
        if missing:
            raise ResultsError(
                "%s: /points has no setting columns (%s missing): written before the "
                "numerical settings were sweep axes" % (path, ", ".join("/points/" + m for m in missing)))
        self.res = res
        self.points = pts
        self.n = pts.n
        self.values = {a: np.asarray(pts[a], dtype=float) for a in AXIS_NAMES}
        self.varying = [a for a in AXIS_NAMES if len(np.unique(self.values[a])) > 1]
        if not self.varying:
            held = ", ".join("%s = %g" % (a, self.values[a][0]) for a in AXIS_NAMES) \
                if self.n else "no points"
            raise ResultsError(
                "%s: no setting axis varies (%s): an accuracy study needs a ladder, "
                "give scene.stiffness, scene.dt_fraction, scene.particles or run.production "
                "a list or a space" % (path, held))
        self.ladder = " x ".join(self.varying)

    def setting(self, row):
        return tuple(float(self.values[a][row]) for a in AXIS_NAMES)

    def label(self, row):
        return ", ".join(fmt_axis(a, self.values[a][row]) for a in self.varying)


def state_key(p, f, A):
    return tuple(float("%.12g" % v) for v in (p, f, A))


def analyse(paths, tolerance, rule):
    """All rows of all files, with their reference and verdicts (a list of dicts), and
    the ladders."""
    if tolerance <= 0:
        raise ValueError("--tolerance must be positive, not %g" % tolerance)
    if rule not in RULES:
        raise ValueError("--rule is one of %s, not %r" % (", ".join(RULES), rule))
    ladders = [Ladder(p) for p in paths]
    rows = []
    for li, lad in enumerate(ladders):
        pts = lad.points
        keys = [state_key(pts["p"][i], pts["f"][i], pts["A"][i]) for i in range(lad.n)]
        for key in sorted(set(keys), key=lambda k: (k[0], k[1] != 0, k[1], k[2])):
            idx = [i for i in range(lad.n) if keys[i] == key]
            best = []
            for name, sign, _ in AXES:
                vals = lad.values[name][idx]
                best.append(float(vals.max() if sign > 0 else vals.min()))
            best = tuple(best)
            ref = [i for i in idx if lad.setting(i) == best]
            if not ref:
                raise ResultsError(
                    "%s: state point %s has no row at the most accurate setting (%s): "
                    "the settings are not a full product" % (
                        lad.path, state_label(*key),
                        ", ".join(fmt_axis(a, v) for a, v in zip(AXIS_NAMES, best))))
            r0 = ref[0]
            for i in idx:
                rows.append(make_row(lad, li, i, r0, key, tolerance, rule))
    return ladders, rows


def make_row(lad, li, i, r0, key, tolerance, rule):
    pts = lad.points
    n_rep = int(pts["n_replicas"][i])
    steps = float(pts.column("steps")[i])
    row = dict(
        file=lad.name, ladder=lad.ladder, ladder_index=li, state=key,
        p=key[0], f=key[1], A=key[2], Gamma=float(pts.column("Gamma")[i]),
        setting=lad.label(i), reference=int(i == r0), reference_setting=lad.label(r0),
        n_replicas=n_rep, n_finished=int(pts.column("n_finished", n_rep)[i]),
        status=str(pts["status"][i]) if "status" in pts else "",
        steps=steps, particle_steps=steps * lad.values["particles"][i],
        cpu=float(pts.column("wall_time")[i]),
        cpu_ref=float(pts.column("wall_time")[r0]),
        wall_nx=int(pts.column("wall_nx", -1)[i]), wall_ny=int(pts.column("wall_ny", -1)[i]),
        auto_stiffness=int(pts.column("auto_stiffness", 0)[i]),
    )
    for a in AXIS_NAMES:
        row[a] = float(lad.values[a][i])
    # H grows with the layer's grains per wall area: a smaller N in a smaller box is
    # compared at the reference's grains per area, H (nx ny / (nx ny)_ref) (N_ref / N).
    nw = float(pts.column("wall_nx", 1)[i]) * float(pts.column("wall_ny", 1)[i])
    nw_ref = float(pts.column("wall_nx", 1)[r0]) * float(pts.column("wall_ny", 1)[r0])
    h_scale = (nw / nw_ref) * (lad.values["particles"][r0] / lad.values["particles"][i])
    row["H_scale"] = float(h_scale)
    for col, ecol, _, _, _ in OBSERVABLES:
        x, e = float(pts.column(col)[i]), float(pts.column(ecol)[i])
        xr, er = float(pts.column(col)[r0]), float(pts.column(ecol)[r0])
        if col == "H_mean":
            x, e = x * h_scale, e * h_scale
        d = abs(x - xr)
        comb = math.hypot(e, er) if (np.isfinite(e) and np.isfinite(er)) else float("nan")
        if i == r0:
            comb = 0.0
        finite = np.isfinite(x) and np.isfinite(xr)
        rel_ok = bool(finite and d <= tolerance * abs(xr))
        err_ok = bool(finite and (d == 0 or (np.isfinite(comb) and d <= ERROR_SIGMAS * comb)))
        within = {"relative": rel_ok, "errors": err_ok, "both": rel_ok and err_ok}[rule]
        with np.errstate(divide="ignore", invalid="ignore"):
            rel = d / abs(xr) if finite and xr != 0 else float("nan")
            sig = d / comb if finite and comb > 0 else (0.0 if i == r0 else float("nan"))
        if not finite:
            verdict = "failed"
        elif within:
            verdict = "yes"
        elif err_ok and not rel_ok:
            verdict = "unresolved"   # beyond T, but within the noise: the data cannot tell
        else:
            verdict = "no"
        row[col] = dict(x=x, err=e, ref=xr, ref_err=er, diff=d if finite else float("nan"),
                        rel=rel, comb=comb, sigmas=sig, rel_ok=rel_ok, err_ok=err_ok,
                        within=bool(within), finite=bool(finite), verdict=verdict)
    return row


def cheapest(rows, state, observables):
    """The row of least CPU time at `state` whose verdict holds for every observable
    in `observables`, or None; rows from every file."""
    cands = [r for r in rows if r["state"] == state
             and all(r[o]["within"] for o in observables) and np.isfinite(r["cpu"])]
    if not cands:
        return None
    return min(cands, key=lambda r: (r["cpu"], r["particle_steps"]))


def states_of(rows):
    seen = []
    for r in rows:
        if r["state"] not in seen:
            seen.append(r["state"])
    return sorted(seen, key=lambda k: (k[0], k[1] != 0, k[1], k[2]))


# ----------------------------------------------------------------------------------
# Output: Markdown, CSV, answers
# ----------------------------------------------------------------------------------

def markdown(ladders, rows, tolerance, rule):
    out = []
    out.append("Accuracy against cost: tolerance T = %g, rule %s (%s). "
               "Errors are /points errors (spread between replicas); Δ = |x - x_ref| and, in "
               "brackets, in combined errors; CPU: the replicas' wall_time summed, seconds of one core."
               % (tolerance, rule, {
                   "relative": "|x - x_ref| <= T |x_ref|",
                   "errors": "|x - x_ref| <= %g combined errors" % ERROR_SIGMAS,
                   "both": "|x - x_ref| <= T |x_ref| and <= %g combined errors" % ERROR_SIGMAS}[rule])
               + " ok?: yes; **no** (outside the rule and beyond %g combined errors: a real "
               "departure); unresolved (beyond T |x_ref| but within %g combined errors: these "
               "replicas cannot tell)." % (ERROR_SIGMAS, ERROR_SIGMAS))
    out.append("")
    for state in states_of(rows):
        for li, lad in enumerate(ladders):
            sel = [r for r in rows if r["state"] == state and r["ladder_index"] == li]
            if not sel:
                continue
            sel.sort(key=lambda r: r["cpu"])
            out.append("### %s: %s ladder (%s; reference %s)" % (
                state_label(*state, gamma=sel[0]["Gamma"]), lad.ladder, lad.name,
                sel[0]["reference_setting"]))
            out.append("")
            head = ["setting", "R", "particle-steps", "CPU (s)"]
            for _, _, _, _, short in OBSERVABLES:
                head += [short, "Δ (σ)", "ok?"]
            out.append("| " + " | ".join(head) + " |")
            out.append("|" + "---|" * len(head))
            for r in sel:
                cells = [r["setting"] + (" (ref)" if r["reference"] else ""),
                         "%d/%d" % (r["n_finished"], r["n_replicas"]),
                         "%.3g" % r["particle_steps"], "%.3g" % r["cpu"]]
                for col, _, _, _, _ in OBSERVABLES:
                    o = r[col]
                    cells.append(fmt_pm(o["x"], o["err"]))
                    if r["reference"]:
                        cells += ["-", "ref"]
                    elif not o["finite"]:
                        cells += ["n/a", "**failed**"]
                    else:
                        cells.append("%s (%.1f)" % (fmt_g(o["diff"], 2), o["sigmas"])
                                     if np.isfinite(o["sigmas"]) else fmt_g(o["diff"], 2))
                        cells.append({"yes": "yes", "no": "**no**",
                                      "unresolved": "unresolved"}[o["verdict"]])
                out.append("| " + " | ".join(cells) + " |")
            out.append("")
    return "\n".join(out)


def answers(rows, tolerance, rule):
    lines = ["Cheapest setting within tolerance (T = %g, rule %s), per state point:" % (tolerance, rule)]
    for state in states_of(rows):
        sel = [r for r in rows if r["state"] == state]
        lines.append("  %s" % state_label(*state, gamma=sel[0]["Gamma"]))
        groups = [([o[0]], o[4]) for o in OBSERVABLES] + [([o[0] for o in OBSERVABLES], "all three")]
        for obs, name in groups:
            best = cheapest(rows, state, obs)
            if best is None:
                lines.append("    %-10s none (not even a reference finished)" % name)
                continue
            ratio = best["cpu"] / best["cpu_ref"] if best["cpu_ref"] > 0 else float("nan")
            what = "%s (%s ladder, %s)" % (best["setting"], best["ladder"], best["file"])
            if best["reference"]:
                what += ", the reference itself: nothing cheaper is within tolerance"
            line = "    %-10s %s: %.3g s of one core, %.2f x its reference's %.3g s" % (
                name, what, best["cpu"], ratio, best["cpu_ref"])
            if len(obs) == 1 and rule != "errors":
                o = best[obs[0]]
                if np.isfinite(o["ref_err"]) and o["ref_err"] > tolerance * abs(o["ref"]):
                    line += ("  [the reference's own error is %.0f %% of it, more than T: "
                             "these replicas cannot resolve T]"
                             % (100 * o["ref_err"] / abs(o["ref"])))
            lines.append(line)
    return "\n".join(lines)


def shared_reference_note(ladders, rows):
    """Whether the ladders' references are the same setting (per state point)."""
    notes = []
    for state in states_of(rows):
        refs = {}
        for r in rows:
            if r["state"] == state and r["reference"]:
                refs[r["file"]] = tuple(r[a] for a in AXIS_NAMES)
        if len(refs) > 1:
            same = len(set(refs.values())) == 1
            notes.append("%s: %d ladders, %s" % (
                state_label(*state), len(refs),
                "sharing one reference setting" if same else
                "references differ (each ladder is compared with its own): " + "; ".join(
                    "%s %s" % (f, ", ".join(fmt_axis(a, v) for a, v in zip(AXIS_NAMES, s)))
                    for f, s in refs.items())))
    return notes


CSV_HEAD = ["file", "ladder", "p", "f", "A", "Gamma", "reference", "setting",
            "stiffness", "auto_stiffness", "dt_fraction", "particles", "wall_nx", "wall_ny",
            "production", "n_replicas", "n_finished", "status", "steps", "particle_steps",
            "cpu_seconds", "H_scale"]


def write_csv(path, rows, rule):
    head = list(CSV_HEAD)
    for col, _, _, _, _ in OBSERVABLES:
        head += [col, col + "_err", col + "_ref", col + "_ref_err", col + "_abs_diff",
                 col + "_rel_diff", col + "_diff_sigmas", col + "_within_relative",
                 col + "_within_errors", col + "_within", col + "_verdict"]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["# rule for *_within: %s" % rule])
        w.writerow(head)
        for r in rows:
            line = [r["file"], r["ladder"], r["p"], r["f"], r["A"], "%.6g" % r["Gamma"],
                    r["reference"], r["setting"], r["stiffness"], r["auto_stiffness"],
                    r["dt_fraction"], int(r["particles"]), r["wall_nx"], r["wall_ny"],
                    r["production"], r["n_replicas"], r["n_finished"], r["status"],
                    int(r["steps"]), "%.6g" % r["particle_steps"], "%.2f" % r["cpu"],
                    "%.6g" % r["H_scale"]]
            for col, _, _, _, _ in OBSERVABLES:
                o = r[col]
                line += ["%.6g" % o["x"], "%.6g" % o["err"], "%.6g" % o["ref"],
                         "%.6g" % o["ref_err"], "%.6g" % o["diff"], "%.6g" % o["rel"],
                         "%.4g" % o["sigmas"], int(o["rel_ok"]), int(o["err_ok"]),
                         int(o["within"]), o["verdict"]]
            w.writerow(line)


# ----------------------------------------------------------------------------------
# Figures
# ----------------------------------------------------------------------------------

def setup_style(plt):
    plt.rcParams.update({
        "font.size": 9.5, "axes.labelsize": 10, "axes.titlesize": 9.5,
        "legend.fontsize": 8, "xtick.labelsize": 8.5, "ytick.labelsize": 8.5,
        "xtick.direction": "in", "ytick.direction": "in", "xtick.top": True,
        "ytick.right": True, "legend.framealpha": 0.9, "legend.edgecolor": "0.8",
        "lines.markersize": 5.5, "errorbar.capsize": 2, "savefig.bbox": "tight",
        "savefig.pad_inches": 0.04, "mathtext.fontset": "dejavusans",
    })


def log_range(values, pad=1.8, decades=1.0):
    v = np.asarray([x for x in values if np.isfinite(x) and x > 0], dtype=float)
    if not v.size:
        return 1e-3, 1.0
    lo, hi = v.min() / pad, v.max() * pad
    if hi / lo < 10 ** decades:
        mid = math.sqrt(lo * hi)
        lo, hi = mid / 10 ** (decades / 2), mid * 10 ** (decades / 2)
    return lo, hi


def figure(plt, ladders, rows, obs, tolerance, rule):
    col, ecol, _, label, short = obs
    states = states_of(rows)
    k = len(states)
    fig, axes = plt.subplots(2, k, figsize=(4.3 * k + 0.6, 6.6), squeeze=False,
                             sharex="col")
    handles = {}
    for c, state in enumerate(states):
        sel = [r for r in rows if r["state"] == state]
        top, bottom = axes[0][c], axes[1][c]
        cpus = [r["cpu"] for r in sel if np.isfinite(r[col]["x"])]
        xlo, xhi = log_range(cpus, pad=1.6, decades=1.0)
        refs = [r for r in sel if r["reference"]]
        tol_values = sorted({tolerance * abs(r[col]["ref"]) for r in refs
                             if np.isfinite(r[col]["ref"])})
        # ranges of the two rows
        diffs = [r[col]["diff"] for r in sel if not r["reference"]]
        combs = [r[col]["comb"] for r in sel if not r["reference"]]
        errs = [r[col]["err"] for r in sel]
        tlo, thi = log_range(diffs + [d + c_ for d, c_ in zip(diffs, combs)] + tol_values,
                             pad=2.0, decades=2.0)
        blo, bhi = log_range(errs + tol_values, pad=2.0, decades=2.0)
        failed = []
        for r in sel:
            lad = ladders[r["ladder_index"]]
            style = LADDER_STYLES[sorted({l.ladder for l in ladders}).index(lad.ladder)
                                  % len(LADDER_STYLES)]
            o = r[col]
            if not np.isfinite(o["x"]):
                failed.append(r["setting"])
                continue
            hollow = r["status"] == "drifting"
            kw = dict(marker=style["marker"], color=style["color"], ls="none", zorder=3,
                      mfc="white" if hollow else style["color"], mec=style["color"])
            if r["reference"]:
                top.axvline(r["cpu"], color=style["color"], ls=":", lw=1.0, zorder=1)
                bottom.errorbar([r["cpu"]], [o["err"]], **dict(kw, ms=10, mew=2.0))
                bottom.annotate("ref", (r["cpu"], o["err"]), xytext=(6, -10),
                                textcoords="offset points", fontsize=7, color="0.3")
                top.annotate("ref " + r["setting"], (r["cpu"], 1), xycoords=("data", "axes fraction"),
                             xytext=(-3, -4), textcoords="offset points", fontsize=6.5,
                             color=style["color"], rotation=90, ha="right", va="top")
            else:
                d, cm = o["diff"], o["comb"]
                if d > 0:
                    lower = min(cm, d - tlo * 1.05) if np.isfinite(cm) else 0
                    upper = cm if np.isfinite(cm) else 0
                    top.errorbar([r["cpu"]], [d], yerr=[[max(lower, 0)], [upper]], **kw)
                else:
                    top.errorbar([r["cpu"]], [tlo * 1.3], marker="v", ls="none",
                                 color=style["color"], zorder=3)
                dx, dy = LABEL_OFFSETS[r["ladder_index"] % len(LABEL_OFFSETS)]
                top.annotate(r["setting"], (r["cpu"], max(d, tlo * 1.3)), xytext=(dx, dy),
                             textcoords="offset points", fontsize=6.5, color=style["color"],
                             ha="left" if dx > 0 else "right")
                bottom.errorbar([r["cpu"]], [o["err"]], **kw)
            handles.setdefault(lad.ladder, plt.Line2D([], [], ls="none", marker=style["marker"],
                                                      color=style["color"], label=lad.ladder + " ladder"))
        # one line: T |x_ref| of the ladders' references (their median when several; each
        # ladder's verdicts use its own)
        lines = [float(np.median(tol_values))] if tol_values else []
        for t in lines:
            for ax in (top, bottom):
                ax.axhline(t, color="#cc3311", ls="--", lw=1.0, zorder=2)
            top.annotate("T |x$_{ref}$|", (xlo, t), xytext=(3, 2),
                         textcoords="offset points", fontsize=7, color="#cc3311")
        for ax, (lo, hi) in ((top, (tlo, thi)), (bottom, (blo, bhi))):
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlim(xlo, xhi)
            ax.set_ylim(lo, hi)
            ax.grid(True, which="major", color="0.92", lw=0.6)
        title = state_label(*state, gamma=sel[0]["Gamma"], tex=True)
        if failed:
            title += "\nfailed (no replica finished): " + ", ".join(failed)
        top.set_title(title)
        bottom.set_xlabel("CPU time (s of one core, replicas summed)")
        if c == 0:
            top.set_ylabel("|%s - reference|" % label)
            bottom.set_ylabel("error bar of %s" % label)
    fig.suptitle("%s against cost: top, distance from the reference (bar: combined error; "
                 "\u25bc at the bottom: equal to it)\nbottom, the error bar itself. "
                 "Tolerance T = %g (%s rule)" % (short, tolerance, rule), fontsize=9)
    fig.legend(handles=list(handles.values()) + [
        plt.Line2D([], [], color="#cc3311", ls="--", label="tolerance T |x_ref| (median of the references)"),
        plt.Line2D([], [], color="0.4", ls=":", label="reference's CPU time"),
        plt.Line2D([], [], color="0.4", marker="o", mfc="white", ls="none",
                   label="hollow: a replica drifts"),
        plt.Line2D([], [], color="0.5", marker="o", ms=9, mew=2.0, ls="none",
                   label="reference (large)")],
        loc="lower center", ncol=min(6, len(handles) + 3), bbox_to_anchor=(0.5, 0.0),
        frameon=False)
    fig.tight_layout(rect=(0, 0.05, 1, 0.97), h_pad=0.6)
    from matplotlib.ticker import NullFormatter
    for ax in fig.axes:
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_minor_formatter(NullFormatter())
    return fig


def draw(ladders, rows, tolerance, rule, out, dpi):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    setup_style(plt)
    written = []
    for obs in OBSERVABLES:
        fig = figure(plt, ladders, rows, obs, tolerance, rule)
        path = os.path.join(out, "accuracy_%s.png" % obs[2])
        fig.savefig(path, dpi=dpi)
        plt.close(fig)
        written.append(path)
    return written


# ----------------------------------------------------------------------------------

def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Accuracy against cost of the numerical settings of one or more "
                    "vibroshear results files (settings as sweep axes).")
    parser.add_argument("results", nargs="+", help="results files (HDF5), a ladder each")
    parser.add_argument("--tolerance", type=float, default=0.05,
                        help="relative tolerance T (default 0.05)")
    parser.add_argument("--rule", choices=RULES, default="relative",
                        help="verdict: relative (|x - x_ref| <= T |x_ref|, the default), errors "
                             "(within 2 combined errors) or both")
    parser.add_argument("--out", default=".", help="directory for the figures, accuracy.md and "
                                                    "accuracy.csv (made if absent)")
    parser.add_argument("--csv", help="the CSV table (default DIR/accuracy.csv)")
    parser.add_argument("--dpi", type=int, default=150, help="PNG resolution (default 150)")
    parser.add_argument("--no-figures", action="store_true", help="tables only")
    args = parser.parse_args(argv)

    try:
        ladders, rows = analyse(args.results, args.tolerance, args.rule)
    except ResultsError as exc:
        print("accuracy: error: %s" % exc, file=sys.stderr)
        return 2
    except ValueError as exc:
        print("accuracy: error: %s" % exc, file=sys.stderr)
        return 2

    os.makedirs(args.out, exist_ok=True)
    for lad in ladders:
        axes = "; ".join("%s: %s" % (a, ", ".join(fmt_g(v, 4) for v in np.unique(lad.values[a])))
                         for a in lad.varying)
        print("%s: %d rows of /points, setting axes that vary: %s" % (lad.path, lad.n, axes))
    for note in shared_reference_note(ladders, rows):
        print(note)
    print("reference: per file and state point, the most accurate setting it holds "
          "(largest stiffness, smallest dt_fraction, largest N, longest window)")
    print()
    text = markdown(ladders, rows, args.tolerance, args.rule)
    print(text)
    ans = answers(rows, args.tolerance, args.rule)
    print(ans)
    with open(os.path.join(args.out, "accuracy.md"), "w") as fh:
        fh.write(text + "\n\n```\n" + ans + "\n```\n")
    csv_path = args.csv or os.path.join(args.out, "accuracy.csv")
    write_csv(csv_path, rows, args.rule)
    written = [os.path.join(args.out, "accuracy.md"), csv_path]
    if not args.no_figures:
        written += draw(ladders, rows, args.tolerance, args.rule, args.out, args.dpi)
    print("wrote:")
    for path in written:
        print("  " + path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
