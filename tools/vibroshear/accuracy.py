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
import os
import sys

import numpy as np

# The analysis (accuracy_ladders) and the figures (accuracy_figures), as names of this
# module too; here the tables and the command line.
from .accuracy_figures import (LABEL_OFFSETS, LADDER_STYLES, draw, figure, log_range,  # noqa: F401
                               setup_style)
from .accuracy_ladders import (AXES, AXIS_NAMES, ERROR_SIGMAS, OBSERVABLES, RULES, Ladder,  # noqa: F401
                               ResultsError, analyse, cheapest, fmt_axis, fmt_g, fmt_pm, make_row,
                               state_key, state_label, states_of)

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
# The command line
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
