"""Does the picture hold beyond the study's scene? A variant sweep (a bigger box, other
spheres) against the base sweep, pressure by pressure, at one amplitude.

    vibroshear-generality BASE.h5 [MORE.h5 ...] --vs VARIANT.h5 [MORE.h5 ...] [--amplitude 1]
                          [--sigmas 2] [--markdown]

BASE files are joined into one grid (vibroshear.load_many: the study's scene, as the
shards of configs/paper_adaptive.json), and so are the VARIANT files (one variant's
sweeps: its shards, or a grid run in stages); the two sides are read apart, since their
scenes or run settings differ. For each pressure both have, at A/d = --amplitude:

- mu0: the f = 0 reference's mu and error; moves when the two differ by more than
  --sigmas combined errors;
- c: the fit mu = c/u over the points with Gamma > 0.2, measured phase weakening and
  mu > 0.01 (as claim 4 of vibroshear.reproduce: its error scaled by sqrt(chi^2/dof)
  when that exceeds 1); moves as mu0;
- the weakening onset (in Gamma) and the superlubric onset u* (in u) from each file's
  /boundaries: closed brackets (bracketed, zone, capped), half-open ones (none: the onset
  beyond the range), or none (open, or no point of known side); moves when the two
  intervals are disjoint, holds when they overlap, cannot tell without both. A file
  written without /boundaries gives the onset brackets of vibroshear.reproduce's claims 3
  and 5 instead, read from its points' phases (marked "(points)").
"""

import argparse
import math
import sys

import numpy as np

from . import results as vr
from .points import Points
from .reproduce_boundaries import fmt_onset, onset_interval_of
from .reproduce_data import PHASE, fit_selection, phase_state, reference_row, series_rows
from .reproduce_rules import Rules, fmt, fmt_pm, onset_interval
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


def onset_from_points(pts, p, A, boundary, rules):
    """The onset bracket of claim 3 (weakening, in Gamma) or 5 (superlubric, in u) of
    vibroshear.reproduce at (p, A), from the points' phases: (lo, hi), lo 0 or hi inf where
    it lies beyond the range; None without points or phases."""
    if pts.phase is None:
        return None
    key = "Gamma" if boundary == "weakening" else "u"
    rows = series_rows(pts, p, A, by=key)
    if not len(rows):
        return None
    past = [PHASE["weakening"], PHASE["superlubric"]] if boundary == "weakening" else [PHASE["superlubric"]]
    lo, hi = onset_interval(pts[key][rows], phase_state(pts.phase[rows], past),
                            rules.persist if boundary == "weakening" else None)
    return None if (lo <= 0 and math.isinf(hi)) else (lo, hi)


def onset_of(res, p, A, boundary, pts=None, rules=None):
    """The onset interval at (p, A) from /boundaries, or from the points' phases when the
    file has no /boundaries; with the source ("boundaries" or "points")."""
    b = res.boundaries
    if b is None:
        return (onset_from_points(pts, p, A, boundary, rules or Rules()), "points") if pts is not None else (None, "")
    for r in range(b.n):
        if float(b["p"][r]) == p and float(b["A"][r]) == A and str(b["boundary"][r]) == boundary:
            return onset_interval_of(b, r, boundary), "boundaries"
    return None, "boundaries"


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
            row[key], row[key + "_from"] = onset_of(base, p, amplitude, boundary, pb, rules)
            row[key + "_vs"], row[key + "_vs_from"] = onset_of(variant, p, amplitude, boundary, pv, rules)
            row[key + "_verdict"] = interval_verdict(row[key], row[key + "_vs"])
        rows.append(row)
    return rows


def _pm(x):
    return "—" if x is None else fmt_pm(x[0], x[1])


def _onset(row, key):
    text = fmt_onset(row[key])
    return text + " (points)" if row[key] is not None and row[key + "_from"] == "points" else text


def _z(v, z):
    return v if not math.isfinite(z) else "%s (%+.1f)" % (v, z)


def print_rows(rows, markdown=False, out=None):
    head = ("p", "mu0 base", "mu0 variant", "mu0", "c base", "c variant", "c",
            "weakening Gamma base", "variant", "weakening", "u* base", "variant", "u*")
    lines = []
    for r in rows:
        lines.append((fmt(r["p"]), _pm(r["mu0"]), _pm(r["mu0_vs"]), _z(r["mu0_verdict"], r["mu0_z"]),
                      _pm(r["c"]), _pm(r["c_vs"]), _z(r["c_verdict"], r["c_z"]),
                      _onset(r, "weakening"), _onset(r, "weakening_vs"), r["weakening_verdict"],
                      _onset(r, "u_star"), _onset(r, "u_star_vs"), r["u_star_verdict"]))
    print_table(head, lines, markdown, out)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="vibroshear-generality",
                                 description="A variant sweep against the base sweep, pressure by pressure: do mu0, "
                                             "c, the weakening onset and u* move beyond their errors?")
    ap.add_argument("base", nargs="+", metavar="BASE.h5", help="results files of the base scene (joined)")
    ap.add_argument("--vs", required=True, nargs="+", metavar="VARIANT.h5",
                    help="results files of the variant (joined)")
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
        variant = vr.load_many(args.vs)
    except (vr.ResultsError, OSError) as exc:
        print("vibroshear-generality: %s" % exc, file=sys.stderr)
        return 1
    rows = compare(base, variant, args.amplitude, args.sigmas)
    if not rows:
        print("vibroshear-generality: no pressure in both %s and %s" % (" + ".join(args.base), " + ".join(args.vs)),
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
