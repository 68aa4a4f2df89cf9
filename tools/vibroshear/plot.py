"""Make every figure of a vibroshear results file.

    vibroshear-plot RESULTS.h5 --out DIR [--pdf] [--dpi N]
    python3 -m vibroshear.plot RESULTS.h5 --out DIR       (the same)

Every figure but the histograms shows state points (/points of the file: one row
per (p, f, A), its replicas combined, error bars mu_err, which include the spread
between replicas); a file written before /points existed has one replica per point.

Figures (all quantities in the study's units: d = rho_p = V = 1):

  mu_vs_u.png             mu against u = 2 pi f A / V (log-log), with mu = 0.1/u,
                          the superlubric threshold mu = 0.01, the fit mu = c/u of
                          /summary and each pressure's mu0 (short dashed line at left)
  mu_ratio_vs_gamma.png   mu/mu0 against Gamma (log x), Gamma = 0.1 and 0.2 marked
  sigmaH_vs_gamma.png     sigma_H / H_bar against Gamma (log x)
  H_vs_gamma.png          H_bar/d against Gamma (log x), both branches' H_bar at bistable
                          points
  phase_diagram.png       measured phases in the (p/(rho V^2), 2 pi f d/V) plane with
                          the boundaries predicted by eqs. 2 and 3, one panel per
                          amplitude A/d (the boundaries depend on A, so a point can only
                          be read against the lines of its own amplitude); a point whose
                          interval straddles a boundary is "undetermined" (diamond), a
                          point none of whose replicas finished is a grey cross
  H_histograms.png        H/d histograms of single jobs: per pressure the reference
                          point and the point with the largest Gamma, each by its
                          replica 0 (or its first replica that finished)
  energy_penalty_vs_u.png the energy penalty eps of eq. 1 against u (symmetric-log y:
                          eps < 0 is a net saving), eps = 50 (the study's value at the
                          superlubric limit) marked, superlubric points ringed

The figures are drawn by vibroshear.plot_figures and vibroshear.plot_phase_diagram in
the look of vibroshear.plot_style; their functions are names of this module too.
vibroshear.reproduce draws the study's figures with them (and fig_histograms_at_gamma:
one series' histograms at chosen Gamma); the data they draw come from vibroshear.points.

Points without a finished replica are left out of the other figures (and counted);
drifting points (a finished replica drifts) are drawn with hollow markers. In every
figure that draws points, a bistable point (/points/bistable: its replicas ended on two
branches, dense and dilated; docs/model.md §3.3) is ringed, with both branches' values
where the figure's quantity has them (mu_dense, mu_dilated; H_dense, H_dilated), and a
point whose peak overlap passed scene.max_overlap (/points/overlap_exceeded; in a file
without it, /points/max_overlap against the config's bound) carries a small cross. Each
legend says what the error bars are: the combined error of R replicas (docs/model.md §4),
or one run's error, a lower bound (runs differing only in seed scatter 2 to 13 times
more at rest: docs/validation.md), or both, counted, in a file that mixes them.
"""

import argparse
import os
import sys

import numpy as np

import matplotlib
import matplotlib.pyplot as plt

from . import results as vr  # the one reader of results files
# The figures, their look and the data they show (vibroshear.points), as names of this
# module for the callers that draw one figure.
from .plot_figures import (EPS_CLAIM, GAMMA_MARKS_EQS, amplitude_title, at_amplitudes,  # noqa: F401
                           branch_ratio, draw_histogram, fig_energy_penalty, fig_histograms,
                           fig_histograms_at_gamma, fig_mu_vs_u, fig_vs_gamma, gamma_lines, vibrated_text)
from .plot_phase_diagram import fig_phase_diagram, phase_marker_size  # noqa: F401
from .plot_style import (AMPLITUDE_MARKERS, BISTABLE_STYLE, BRANCH_STYLE, COMBINED_ERROR,  # noqa: F401
                         FAILED_STYLE, ONE_RUN_ERROR, OVERLAP_STYLE, error_handles, error_statement,
                         flag_overlays, GAMMA_INDEPENDENT, GAMMA_ONSET,
                         MU_SUPERLUBRIC, NONE, P_LABEL, PHASE_LABEL, PHASE_STYLE, PHASES, REFERENCE_DASHES,
                         REGION_ALPHA, STATUS, U_SUPERLUBRIC, UNDETERMINED, UNDETERMINED_STYLE, a_label,
                         amplitude_handles, amplitude_markers, bistable_label, draw_by_pressure, errorbar_points, fmt_num,
                         fmt_pm, log_limits, no_data, no_minor_labels, overlap_label, p_label, pressure_colours,
                         reference_marks, save_figure, setup_style, side_legend, status_handles, wrap)
from .points import (Points, energy_penalty_err, histogram_density, histogram_rows_near_gamma,  # noqa: F401
                     histogram_selection, read, reference_sigma)

ResultsError = vr.ResultsError
predicted_phase = vr.predicted_phase


# ----------------------------------------------------------------------------------
# The command
# ----------------------------------------------------------------------------------

def report(res, name):
    """What the figures hold: points, jobs, what failed or drifts."""
    jobs = res.jobs
    job_failed = np.flatnonzero(jobs.code("status") == STATUS["failed"])
    replicas = np.unique(res.n_replicas)
    each = ("%d replica(s) each" % replicas[0]) if len(replicas) == 1 else \
        "%d to %d replicas each" % (replicas.min(), replicas.max())
    print("%s: %d state point(s), %d job(s) (%s)" % (name, res.n, jobs.n, each))
    shown = ", ".join("%s (%s)" % (jobs["id_hex"][i], jobs["status_reason"][i] or "no reason")
                      for i in job_failed[:6])
    if len(job_failed) > 6:
        shown += ", and %d more" % (len(job_failed) - 6)
    lost = int((~res.valid).sum())
    print("%d job(s) failed%s" % (len(job_failed), (": " + shown) if len(job_failed) else ""))
    print("%d failed point(s) (no replica finished): left out of the figures, a grey cross in "
          "the phase diagram" % lost)
    drifting = int(res.drifting.sum())
    if drifting:
        print("%d drifting point(s) (a finished replica drifts) drawn with hollow markers"
              % drifting)
    if res.bistable.any():
        print("%d bistable point(s) (replicas on two branches) ringed, with both branches' values"
              % int(res.bistable.sum()))
    if res.overlap_exceeded.any():
        print("%d point(s) whose peak overlap passed scene.max_overlap (%g d) marked with a cross"
              % (int(res.overlap_exceeded.sum()), res.max_overlap_bound))
    if res.phase is not None:
        undetermined = int((res.valid & (res.phase == UNDETERMINED)).sum())
        if undetermined:
            print("%d point(s) of undetermined phase (the interval of mu straddles a boundary)"
                  % undetermined)


def main(argv=None):
    matplotlib.use("Agg")  # files only, no window
    parser = argparse.ArgumentParser(
        description="Make every figure of a vibroshear results file.")
    parser.add_argument("results", help="results file (HDF5) written by vibroshear sweep")
    parser.add_argument("--out", default=".", help="directory for the figures (made if absent)")
    parser.add_argument("--pdf", action="store_true", help="also write each figure as PDF")
    parser.add_argument("--dpi", type=int, default=300, help="PNG resolution (default 300)")
    args = parser.parse_args(argv)

    try:
        res = read(args.results)
    except ResultsError as exc:
        print("vibroshear-plot: error: %s" % exc, file=sys.stderr)
        return 2

    os.makedirs(args.out, exist_ok=True)
    setup_style()
    report(res, args.results)
    colours = pressure_colours(res.pressures())

    figures = [
        ("mu_vs_u", lambda: fig_mu_vs_u(res, colours)),
        ("mu_ratio_vs_gamma", lambda: fig_vs_gamma(
            res, colours, "mu_over_mu0", "mu_over_mu0_err", r"friction ratio $\mu / \mu_0$",
            hline=1.0, branches=(branch_ratio(res, "mu_dense"), branch_ratio(res, "mu_dilated")))),
        ("sigmaH_vs_gamma", lambda: fig_vs_gamma(
            res, colours, "sigma_H_over_H", "sigma_H_over_H_err",
            r"relative gap fluctuation $\sigma_H / \bar{H}$",
            reference_value=reference_sigma(res))),
        ("H_vs_gamma", lambda: fig_vs_gamma(
            res, colours, "H_mean", "H_err", r"mean gap $\bar{H}/d$",
            branches=(res["H_dense"], res["H_dilated"]))),
        ("phase_diagram", lambda: fig_phase_diagram(res)),
        ("energy_penalty_vs_u", lambda: fig_energy_penalty(res, colours)),
    ]
    if res.hist is not None:
        figures.append(("H_histograms", lambda: fig_histograms(res, colours)))
    else:
        print("H_histograms.png not made: %s has no /jobs/H_histogram" % args.results)

    written = []
    for name, make in figures:
        fig = make()
        written += save_figure(fig, args.out, name, args.dpi, args.pdf)
        plt.close(fig)
    print("wrote:")
    for path in written:
        print("  " + path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
