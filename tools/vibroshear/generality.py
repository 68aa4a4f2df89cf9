"""Does the picture hold beyond the study's scene? A variant sweep (a bigger box, other
spheres) against the base sweep, pressure by pressure, at one amplitude.

    vibroshear-generality BASE.h5 [MORE.h5 ...] --vs VARIANT.h5 [--amplitude 1] [--sigmas 2]
                          [--markdown]

BASE files are joined into one grid (vibroshear.load_many: the study's scene, as the
shards of configs/paper_adaptive.json); the variant is read on its own (its scene
differs). For each pressure both have, at A/d = --amplitude:

- mu0: the f = 0 reference's mu and error; moves when the two differ by more than
  --sigmas combined errors;
- c: the fit mu = c/u over the points with Gamma > 0.2, measured phase weakening and
  mu > 0.01 (as claim 4 of vibroshear.reproduce: its error scaled by sqrt(chi^2/dof)
  when that exceeds 1); moves as mu0;
- the weakening onset (in Gamma) and the superlubric onset u* (in u) from each file's
  /boundaries: closed brackets (bracketed, zone, capped), half-open ones (none: the onset
  beyond the range), or none (open, or no point of known side); moves when the two
  intervals are disjoint, holds when they overlap, cannot tell without both.
"""

import argparse
import math
import sys

import numpy as np

from . import results as vr
from .points import Points
from .reproduce_boundaries import fmt_onset, onset_interval_of
from .reproduce_data import fit_selection, reference_row
from .reproduce_rules import Rules, fmt, fmt_pm
from .reproduce_stats import fit_c_over_u
from .text_table import print_table

MOVES, HOLDS, CANNOT = "moves", "holds", "cannot tell"


def mu0_of(pts, p):
    row = reference_row(pts, p)
    if row is None or not np.isfinite(pts["mu"][row]):
        return None
    return float(pts["mu"][row]), float(pts["mu_err"][row])


def c_of(pts, p, A, rules):
    sel = fit_selection(pts, rules) & (pts["p"] == p) & (pts["A"] == A)
    if sel.sum() < rules.fit_min_points:
        return None
    fit = fit_c_over_u(pts["u"][sel], pts["mu"][sel], pts["mu_err"][sel])
    return fit["c"], fit["err"], int(sel.sum())


def onset_of(res, p, A, boundary):
    b = res.boundaries
    if b is None:
        return None
    for r in range(b.n):
        if float(b["p"][r]) == p and float(b["A"][r]) == A and str(b["boundary"][r]) == boundary:
            return onset_interval_of(b, r, boundary)
    return None


def value_verdict(a, b, sigmas):
    """Two (value, error, ...) against each other: (verdict, difference in combined errors)."""
    if a is None or b is None:
        return CANNOT, math.nan
    comb = math.hypot(a[1], b[1])
    if not comb > 0:
        return CANNOT, math.nan
    z = (b[0] - a[0]) / comb
    return (MOVES if abs(z) > sigmas else HOLDS), z


def interval_verdict(a, b):
    if a is None or b is None:
        return CANNOT
    return MOVES if (a[1] < b[0] or b[1] < a[0]) else HOLDS


def compare(base, variant, amplitude=1.0, sigmas=2.0, rules=None):
    """One dict per pressure both files have: the four quantities of each and verdicts."""
    rules = rules or Rules()
    pb, pv = Points(base), Points(variant)
    rows = []
    for p in sorted(set(float(x) for x in pb.pressures()) & set(float(x) for x in pv.pressures())):
        row = {"p": p}
        row["mu0"], row["mu0_vs"] = mu0_of(pb, p), mu0_of(pv, p)
        row["mu0_verdict"], row["mu0_z"] = value_verdict(row["mu0"], row["mu0_vs"], sigmas)
        row["c"], row["c_vs"] = c_of(pb, p, amplitude, rules), c_of(pv, p, amplitude, rules)
        row["c_verdict"], row["c_z"] = value_verdict(row["c"], row["c_vs"], sigmas)
        for key, boundary in (("weakening", "weakening"), ("u_star", "superlubric")):
            row[key] = onset_of(base, p, amplitude, boundary)
            row[key + "_vs"] = onset_of(variant, p, amplitude, boundary)
            row[key + "_verdict"] = interval_verdict(row[key], row[key + "_vs"])
        rows.append(row)
    return rows


def _pm(x):
    return "—" if x is None else fmt_pm(x[0], x[1])


def _z(v, z):
    return v if not math.isfinite(z) else "%s (%+.1f)" % (v, z)


def print_rows(rows, markdown=False, out=None):
    head = ("p", "mu0 base", "mu0 variant", "mu0", "c base", "c variant", "c",
            "weakening Gamma base", "variant", "weakening", "u* base", "variant", "u*")
    lines = []
    for r in rows:
        lines.append((fmt(r["p"]), _pm(r["mu0"]), _pm(r["mu0_vs"]), _z(r["mu0_verdict"], r["mu0_z"]),
                      _pm(r["c"]), _pm(r["c_vs"]), _z(r["c_verdict"], r["c_z"]),
                      fmt_onset(r["weakening"]), fmt_onset(r["weakening_vs"]), r["weakening_verdict"],
                      fmt_onset(r["u_star"]), fmt_onset(r["u_star_vs"]), r["u_star_verdict"]))
    print_table(head, lines, markdown, out)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="vibroshear-generality",
                                 description="A variant sweep against the base sweep, pressure by pressure: do mu0, "
                                             "c, the weakening onset and u* move beyond their errors?")
    ap.add_argument("base", nargs="+", metavar="BASE.h5", help="results files of the base scene (joined)")
    ap.add_argument("--vs", required=True, metavar="VARIANT.h5", help="results file of the variant")
    ap.add_argument("--amplitude", type=float, default=1.0, help="the amplitude A/d compared (1)")
    ap.add_argument("--sigmas", type=float, default=2.0,
                    help="mu0 and c move when they differ by more than this many combined errors (2)")
    ap.add_argument("--markdown", action="store_true", help="the table as Markdown")
    args = ap.parse_args(argv)
    if not args.amplitude > 0:
        ap.error("--amplitude must be > 0, got %r" % args.amplitude)
    if not args.sigmas > 0:
        ap.error("--sigmas must be > 0, got %r" % args.sigmas)
    try:
        base = vr.load_many(args.base)
        variant = vr.load(args.vs)
    except (vr.ResultsError, OSError) as exc:
        print("vibroshear-generality: %s" % exc, file=sys.stderr)
        return 1
    rows = compare(base, variant, args.amplitude, args.sigmas)
    if not rows:
        print("vibroshear-generality: no pressure in both %s and %s" % (" + ".join(args.base), args.vs),
              file=sys.stderr)
        return 2
    print_rows(rows, args.markdown)
    counts = {}
    for r in rows:
        for key in ("mu0", "c", "weakening", "u_star"):
            counts.setdefault(key, {}).setdefault(r[key + "_verdict"], 0)
            counts[key][r[key + "_verdict"]] += 1
    print()
    names = {"mu0": "mu0", "c": "c", "weakening": "weakening onset", "u_star": "u*"}
    for key, c in counts.items():
        print(("- " if args.markdown else "") + "%s: %s over %d pressure%s" % (
            names[key], ", ".join("%s %d" % (v, c[v]) for v in (HOLDS, MOVES, CANNOT) if v in c), len(rows),
            "" if len(rows) == 1 else "s"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
