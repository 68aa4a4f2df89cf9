"""Check a vibroshear results file against the study's claims, claim by claim.

    vibroshear-reproduce RESULTS.h5 [MORE.h5 ...] [--out DIR] [--report FILE]
                         [--series FILE.h5] [--snapshots DIR] [--polydisperse FILE.h5 ...]
                         [--against OTHER.h5 ...]
                         [--pdf] [--dpi N] [--no-figures] [--RULE VALUE ...]
    python3 -m vibroshear.reproduce ...          (the same)

Several files are joined into one grid (vibroshear.load_many): sweeps of the
same scene and run settings over different grids, as the study's grid run in stages,
one pressure per sweep. Files of different settings, or holding the same state point,
are refused.

Writes a markdown report (standard output, or --report FILE) that puts each claim of
the study ("Superlubricity in granular shear flows under external vibrations", a LAMMPS
DEM study) beside what the file measured, with error bars, the rule used and a plain
verdict: **agrees**, **disagrees** or **cannot tell** (with why: pressures missing,
errors too large, the grid does not reach the claimed value...). It works on a partial
grid (some pressures, failed or missing jobs): what the data cannot decide is
"cannot tell", never a guess. The claims:

  1. mu0 (f = 0): falls with p (the study's SI), and 0.2 at p >> 5 (the value the study
     takes for eps there): two parts;
  2. sigma_H/H_bar against Gamma (Fig. 2c): onset near Gamma = 0.1 against the floor at
     rest of the effectively unvibrated runs, peak near 1.5 with an abrupt fall after it,
     a rise again above Gamma = 10 with a bimodal H distribution;
  3. weakening from Gamma = 0.1 (eq. 2; Fig. 4), from the file's measured phases;
  4. mu = c/u with c = 0.1 above Gamma = 0.2 (eq. 3), the same at every pressure, and
     where mu rises again with u;
  5. superlubricity (mu < 0.01) for u > max(10, eq. 3);
  6. energy penalty eps (eq. 1) of about 50 at the superlubric limit for p >> 5, as the
     bracket of eps across each series' onset;
  7. the phase diagram at A/d = 1 (Fig. 5): measured against predicted phases.

With --against OTHER.h5, a table after the summary gives each claim's verdict on the
other file (another run of the grid: the lone-run grid against the adaptive one, say)
beside this one's, and how it changed. After the claims, the phase boundaries the sweep found (/boundaries; reproduce_boundaries):
each (p, A)'s weakening and superlubric bracket with its status, and whether each onset
moves with p (weakening in Gamma, superlubricity in u).

The claims the study makes at its own amplitude (2, 3 and 7: Figs. 2c, 4, 5) are judged
at A/d = 1 (their verdict) and over every amplitude. Each section says what its numbers
are; the report starts with the command that regenerates it.

Every rule and threshold is a field of `Rules` (the one place), printed in the
report, and each can be changed on the command line (--mu0-band 0.03, ...).

The parts: reproduce_rules (Rules, the verdicts, numbers in text), reproduce_stats
(chi^2, the fits, the dip test), reproduce_data (the state points and their series),
the claims in reproduce_friction (1, 3, 4), reproduce_gap (2) and reproduce_phases
(5, 6, 7), the boundaries found in reproduce_boundaries, the figures in reproduce_figures (the list), reproduce_series_figures (Figs.
2a, 2b) and reproduce_study_figures (Fig. 3b, c and mu0 per pressure); this module puts the report together and is the command
line. Every name of the parts is a name of this module too.

Figures, numbered and drawn as the study's (reproduce_figures.FIGURES, which --help
and the report print), then extras named extra_...:

  fig2a_H_series.png       Fig. 2a: H(t)/d of single runs at p = 1, A/d = 1, f d/V = 0,
                           0.1, 0.2, 1 (from the files with /jobs/series: --series FILE.h5)
  fig2b_snapshots.png      Fig. 2b: side views of the layer at f d/V = 0 and 0.2 (p = 1,
                           A/d = 1; --snapshots DIR, or FILE.h5.snapshots/ next to a file)
  fig2c_sigma_H.png        Fig. 2c: sigma_H/H_bar against Gamma at A/d = 1
  fig3a_mu_vs_u.png        Fig. 3a: mu against u with mu = 0.1/u and mu = 0.01
  fig3b_mu_vs_omega.png    Fig. 3b: mu against 2 pi f d/V (linear) at A/d = 1, filled
                           weakening, open superlubric
  fig4_mu_over_mu0.png     Fig. 4: mu/mu0 against Gamma at A/d = 1
  fig5_phase_diagram.png   Fig. 5: the phases at A/d = 1 in the (p, 2 pi f d/V) plane
  c_and_mu0_vs_p.png       c of mu = c/u and mu0 per pressure, monodisperse and (with
                           --polydisperse FILE.h5, repeatable) polydisperse
  extra_sigma_H_every_amplitude.png, extra_mu_over_mu0_every_amplitude.png,
  extra_H_histograms.png, extra_energy_penalty.png: every amplitude, claim 2's H
                           histograms, eps against u

Every legend says what the error bars are: the combined error of R replicas, or one run's
error (a lower bound), or both for a grid that mixes them. State points are the file's
/points (replicas combined, mu_err includes their spread); the H histograms are per job
(/jobs/H_histogram, every finished replica).
"""

import argparse
import dataclasses
import os
import shlex
import sys

import numpy as np

from . import results as vr  # the one reader of results files
from .reproduce_data import (PHASE, STUDY_PRESSURES, describe_point, fit_selection, load_points,  # noqa: F401
                             phase_rule_text, phase_state, pressure_coverage, reference_row, series_keys,
                             series_rows, varying_settings)
from .reproduce_figures import (FIGURES, HISTOGRAM_GAMMAS, Context, figure_list, figure_makers,  # noqa: F401
                                histogram_series, write_figures)
from .reproduce_series_figures import (fig_h_series, fig_snapshots, find_series, find_snapshots,  # noqa: F401
                                       snapshot_folders)
from .reproduce_study_figures import c_per_pressure, fig_c_and_mu0, fig_mu_vs_omega, mu0_per_pressure  # noqa: F401
from .reproduce_friction import (amplitude_parts, claim_collapse, claim_mu0, claim_weakening,  # noqa: F401
                                 falls_verdict, independence_verdict, mu0_table, mu_rises,
                                 pressure_coverage_from, rises_part, widest_pair)
from .reproduce_gap import (MAD_SCALE, bimodality_part, claim_sigma_h, drop_after_peak,  # noqa: F401
                            histogram_tests, peak_verdict, rise_above, series_parts, sigma_floor, sigma_peak,
                            sigma_state)
from .reproduce_boundaries import (boundaries_section, movement, movement_text,  # noqa: F401
                                   onset_interval_of)
from .reproduce_phases import (PHASE_ROWS, claim_energy, claim_phase_diagram, claim_superlubric,  # noqa: F401
                               eps_bracket_verdict, listed, superlubric_brackets, superlubric_onsets)
from .points import energy_penalty_err  # noqa: F401
from .reproduce_rules import (AGREES, BEFORE, CANNOT, DISAGREES, PAST, UNSURE, Rules, Section,  # noqa: F401
                              Verdict, band_verdict, fmt, fmt_interval, fmt_list, fmt_pm, interval_verdict,
                              onset_interval, rule, rules_table, tally, worst)
from .reproduce_stats import bimodality, chi2_sf, fit_c_over_u, sarle_coefficient, weighted_line  # noqa: F401

CLAIMS = [claim_mu0, claim_sigma_h, claim_weakening, claim_collapse, claim_superlubric,
          claim_energy, claim_phase_diagram]


# ----------------------------------------------------------------------------------
# The report
# ----------------------------------------------------------------------------------

def overview(pts, path):
    res = pts.results
    jobs = res.jobs
    status = jobs.code("status")
    coverage, missing = pressure_coverage(pts)
    parts = res.parts
    planned = []
    for part in parts:
        grid = (part.config or {}).get("grid", {}) if isinstance(part.config, dict) else {}
        p_axis = grid.get("pressure")
        if isinstance(p_axis, list):
            planned += [v for v in p_axis if v not in planned]
        elif p_axis is not None:
            planned = None
            break
    lines = ["# Reproduction of the study's claims", ""]
    for part in parts:
        lines.append("- File: `%s` (vibroshear %s, commit %s, written %s; %d points, %d jobs)" % (
            part.path, part.attrs.get("version", "?"), part.attrs.get("git_commit", "?"),
            part.attrs.get("created", "?"), part.points.n, part.jobs.n))
    lines += ["- %d state points (%d with a finished replica), %d jobs: %d ok, %d drifting, %d failed" % (
                 pts.n, int(pts.valid.sum()), jobs.n, int(np.sum(status == 0)), int(np.sum(status == 1)),
                 int(np.sum(status == 2))),
             "- %s" % coverage]
    if planned:
        lines.append("- The %s plan%s p = %s" % ("file's config" if len(parts) == 1 else "files' configs",
                                                "s" if len(parts) == 1 else "", fmt_list(sorted(planned))))
    if missing:
        lines.append("- **Partial grid**: what needs the missing pressures is 'cannot tell' or judged on "
                     "the pressures present, as each verdict says.")
    return lines


def change_word(now, before):
    """How a verdict changed from another file's (`before`) to this one's (`now`)."""
    if now == before:
        return "the same" if now != CANNOT else "the same (cannot tell)"
    if before == CANNOT:
        return "decidable now"
    if now == CANNOT:
        return "no longer decidable"
    return "moves"


def against_lines(sections, other_sections, other_label):
    """The report's table of each claim's verdict here against another file's."""
    out = ["## Against %s" % other_label, "",
           "Each claim's verdict on this file beside its verdict on %s (the same rules); parts as in the "
           "summary." % other_label, "",
           "| claim | this file | %s | change |" % other_label, "|---|---|---|---|"]
    for s, o in zip(sections, other_sections):
        change = change_word(s.verdict.word, o.verdict.word)
        parts = [change_word(v.word, ov.word) for (_, v), (_, ov) in zip(s.parts, o.parts)]
        if parts and any(p != parts[0] for p in parts) or (parts and parts[0] != change):
            change += " (%s)" % "; ".join("%s: %s" % (label, c) for (label, _), c in zip(s.parts, parts))
        out.append("| %d. %s | %s | %s | %s |" % (s.number, s.title, s.verdict_cell(), o.verdict_cell(), change))
    return out + [""]


def build_report(pts, path, rules, figures=None, notes=(), command=None, against=None):
    """The Markdown report and its sections; `against` (label, Points) adds the table of
    each claim's verdict here beside that file's."""
    sections = [claim(pts, rules) for claim in CLAIMS]
    out = overview(pts, path)
    if command:
        out.append("- Regenerate this report and its figures (from the repository's root): `%s`" % command)
    out += ["", "## Summary", "", "| claim | verdict | measured |", "|---|---|---|"]
    for s in sections:
        out.append("| %d. %s | %s | %s |" % (s.number, s.title, s.verdict_cell(), s.short or "—"))
    out.append("")
    if against is not None:
        label, other = against
        out += against_lines(sections, [claim(other, rules) for claim in CLAIMS], label)
    for s in sections:
        out.append(s.markdown())
    out += boundaries_section(pts.results, rules)
    out += ["## Figures", "", "Numbered as the study's figures (our reading of them, not its captions), then the "
            "extras. Every legend says what its error bars are: the combined error of R replicas (docs/model.md §4), "
            "or one run's error, a lower bound (runs differing only in seed scatter 2 to 13 times more at rest), or both, "
            "counted.", ""]
    for name, text in FIGURES.items():
        made = figures is not None and any(os.path.basename(f) == name + ".png" for f in figures)
        out.append("- `%s.png`%s: %s" % (name, "" if made or figures is None else " (not made)", text))
    out += ["- %s" % n for n in notes]
    out += ["", "## Rules", "", "Every threshold above, set in `Rules` of vibroshear.reproduce and changeable on "
            "its command line (`--name-with-dashes VALUE`):", "", rules_table(rules), ""]
    return "\n".join(out) + "\n", sections


def parse_args(argv):
    parser = argparse.ArgumentParser(description="Check a vibroshear results file against the study's claims.",
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog="figures (into --out):\n" + "\n".join("  " + t for t in figure_list()))
    parser.add_argument("results", nargs="+",
                        help="results file (HDF5) written by vibroshear sweep; several are joined into one grid")
    parser.add_argument("--out", default=".", help="directory for the figures (made if absent; default .)")
    parser.add_argument("--report", help="write the markdown report here instead of standard output")
    parser.add_argument("--pdf", action="store_true", help="also write each figure as PDF")
    parser.add_argument("--dpi", type=int, default=200, help="PNG resolution (default 200)")
    parser.add_argument("--no-figures", action="store_true", help="the report only")
    parser.add_argument("--against", nargs="+", metavar="FILE.h5",
                        help="another results file (or several, joined): each claim's verdict there beside this "
                             "file's, and how it changed (the same, moves, decidable now, no longer decidable)")
    parser.add_argument("--series", action="append", default=[], metavar="FILE.h5",
                        help="a results file with time series (and snapshots next to it) for Figs. 2a and 2b, not "
                             "joined into the grid judged (repeatable); the files judged are searched too")
    parser.add_argument("--snapshots", action="append", default=[], metavar="DIR",
                        help="a sweep's snapshot folder for Fig. 2b (repeatable; default: FILE.h5.snapshots/ next "
                             "to each file given)")
    parser.add_argument("--polydisperse", action="append", default=[], metavar="FILE.h5",
                        help="a results file of polydisperse runs (e.g. results/structure/dispersity_f0.h5): its "
                             "mu0 (and c, where it has vibrated points) beside the grid's in c_and_mu0_vs_p.png "
                             "(repeatable: each file its own symbols, named by its file name)")
    group = parser.add_argument_group("rules (every threshold of the verdicts)")
    for f in dataclasses.fields(Rules):
        group.add_argument("--" + f.name.replace("_", "-"), type=type(f.default), default=f.default,
                           metavar="X", help="%s (default %s)" % (f.metadata["help"].replace("%", "%%"), f.default))
    args = parser.parse_args(argv)
    rules = Rules(**{f.name: getattr(args, f.name) for f in dataclasses.fields(Rules)})
    return args, rules


def figure_context(args):
    """The series files, snapshot folders and polydisperse points of the command line."""
    from .points import Points

    series = [vr.load(path) for path in args.series]
    folders = snapshot_folders(list(args.series) + list(args.results), args.snapshots)
    poly = [(os.path.basename(path), Points(vr.load(path))) for path in args.polydisperse]
    return Context(series, folders, poly)


def main(argv=None):
    args, rules = parse_args(argv)
    try:
        pts = load_points(args.results, rules)
    except vr.ResultsError as exc:
        print("reproduce: error: %s" % exc, file=sys.stderr)
        return 2
    against = None
    if args.against:
        try:
            against = ("`%s`" % " + ".join(args.against), load_points(args.against, rules))
        except vr.ResultsError as exc:
            print("reproduce: error: %s" % exc, file=sys.stderr)
            return 2
    figures, notes = None, []
    if not args.no_figures:
        try:
            context = figure_context(args)
        except vr.ResultsError as exc:
            print("reproduce: error: %s" % exc, file=sys.stderr)
            return 2
        figures, notes = write_figures(pts, rules, args.out, args.dpi, args.pdf, context)
    command = "PYTHONPATH=tools python3 -m vibroshear.reproduce " + " ".join(
        shlex.quote(a) for a in (sys.argv[1:] if argv is None else argv))
    text, _ = build_report(pts, " + ".join(args.results), rules, figures, notes, command, against)
    if args.report:
        with open(args.report, "w") as fh:
            fh.write(text)
        print("wrote %s" % args.report, file=sys.stderr)
    else:
        sys.stdout.write(text)
    for f in figures or []:
        print("wrote %s" % f, file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
