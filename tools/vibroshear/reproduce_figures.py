"""The figures of vibroshear.reproduce: the study's Figs. 2a to 5 numbered and drawn as the
study's, c(p) and mu0(p), and extras (named extra_..., not the study's figures), drawn
by vibroshear.plot's functions and those of reproduce_series_figures and
reproduce_study_figures. FIGURES is the one list: the report and --help print it.
"""

import os

import numpy as np

from .reproduce_data import series_keys, series_rows
from .reproduce_rules import fmt

# name -> what it shows. The study's figures first, then the extras.
FIGURES = {
    "fig2a_H_series": "Fig. 2a: the gap H(t)/d of single runs at p = 1, A/d = 1, f d/V = 0, 0.1, 0.2 and 1 (every "
                      "replica with a time series, from the files given that hold /jobs/series)",
    "fig2b_snapshots": "Fig. 2b: side views (x-z) of the layer at the end of the window at f d/V = 0 and 0.2 "
                       "(p = 1, A/d = 1), every replica's snapshot (--snapshots DIR, or FILE.h5.snapshots/)",
    "fig2c_sigma_H": "Fig. 2c: sigma_H/H_bar against Gamma at A/d = 1 per pressure; Gamma = 0.1, 1.5, 10 marked",
    "fig3a_mu_vs_u": "Fig. 3a: mu against u, every pressure and amplitude, with mu = 0.1/u, mu = 0.01 and the fit "
                     "mu = c/u",
    "fig3b_mu_vs_omega": "Fig. 3b: mu against 2 pi f d/V (linear axes) at A/d = 1 per pressure; filled: weakening, "
                         "open: superlubric (measured phase)",
    "fig4_mu_over_mu0": "Fig. 4: mu/mu0 against Gamma at A/d = 1 per pressure; Gamma = 0.1 and 0.2 marked",
    "fig5_phase_diagram": "Fig. 5: measured phases at A/d = 1 in the (p, 2 pi f d/V) plane with eqs. 2, 3 and "
                          "u = 10",
    "c_and_mu0_vs_p": "c of mu = c/u per pressure (claim 4's fit) and mu0 per pressure, monodisperse and, with "
                      "--polydisperse FILE.h5, polydisperse spheres beside them",
    "extra_sigma_H_every_amplitude": "extra: sigma_H/H_bar against Gamma, every pressure and amplitude",
    "extra_mu_over_mu0_every_amplitude": "extra: mu/mu0 against Gamma, every pressure and amplitude",
    "extra_H_histograms": "extra: H/d histograms of one series at the points nearest Gamma = 0.1, 1.5, 10, 100 "
                          "(claim 2's bifurcation)",
    "extra_energy_penalty": "extra: the energy penalty eps (eq. 1) against u per pressure, eps = 50 marked",
}
HISTOGRAM_GAMMAS = (0.1, 1.5, 10.0, 100.0)


def figure_list():
    """The figure list as the report and --help print it, one line a figure."""
    return ["%s.png: %s" % (name, text) for name, text in FIGURES.items()]


class Context:
    """What the figures beyond the grid need: `series` (loaded results files that may hold
    time series, in the order searched), `snapshot_folders`, `poly` (files of
    polydisperse runs: a list of (name, their points))."""

    def __init__(self, series=(), snapshot_folders=(), poly=()):
        self.series, self.snapshot_folders, self.poly = list(series), list(snapshot_folders), list(poly)


def histogram_series(pts, rules):
    """The series whose histograms stand for claim 2's bifurcation: at A/d =
    phase_amplitude if there is one, the pressure whose series reaches the largest Gamma."""
    keys = series_keys(pts)
    if not keys:
        return None
    at_a = [k for k in keys if np.isclose(k[1], rules.phase_amplitude)] or keys
    return max(at_a, key=lambda k: (pts["Gamma"][series_rows(pts, *k)].max(), -k[0]))


def figure_makers(pts, rules, context=None):
    """name -> function making the figure (a figure, or (figure or None, notes))."""
    from . import plot as pr
    from . import reproduce_series_figures as sf
    from .reproduce_study_figures import fig_c_and_mu0, fig_mu_vs_omega

    context = context or Context()
    colours = pr.pressure_colours(pts.pressures())
    A0 = [rules.phase_amplitude]
    marks_2c = ((rules.gamma_onset, r"$\Gamma = %s$" % pr.fmt_num(rules.gamma_onset), "--", "right"),
                (rules.gamma_peak, r"$%s$" % pr.fmt_num(rules.gamma_peak), ":", "center"),
                (rules.gamma_rise, r"$%s$" % pr.fmt_num(rules.gamma_rise), "-.", "left"))
    ratio = (pr.branch_ratio(pts, "mu_dense"), pr.branch_ratio(pts, "mu_dilated"))

    def sigma(amplitudes):
        return pr.fig_vs_gamma(pts, colours, "sigma_H_over_H", "sigma_H_over_H_err",
                               r"relative gap fluctuation $\sigma_H / \bar{H}$", reference_value=pr.reference_sigma(pts),
                               marks=marks_2c, amplitudes=amplitudes)

    def mu_ratio(amplitudes):
        return pr.fig_vs_gamma(pts, colours, "mu_over_mu0", "mu_over_mu0_err", r"friction ratio $\mu / \mu_0$",
                               hline=1.0, amplitudes=amplitudes, branches=ratio)

    sources = context.series + [part for part in pts.results.parts if part not in context.series]
    makers = {
        "fig2a_H_series": lambda: sf.fig_h_series(sources, A=rules.phase_amplitude),
        "fig2b_snapshots": lambda: sf.fig_snapshots(context.snapshot_folders, sf.snapshot_branches(sources),
                                                    A=rules.phase_amplitude),
        "fig2c_sigma_H": lambda: sigma(A0),
        "fig3a_mu_vs_u": lambda: pr.fig_mu_vs_u(pts, colours),
        "fig3b_mu_vs_omega": lambda: fig_mu_vs_omega(pts, colours, rules.phase_amplitude),
        "fig4_mu_over_mu0": lambda: mu_ratio(A0),
        "fig5_phase_diagram": lambda: pr.fig_phase_diagram(pts, amplitudes=A0),
        "c_and_mu0_vs_p": lambda: fig_c_and_mu0(pts, rules, context.poly),
        "extra_sigma_H_every_amplitude": lambda: sigma(None),
        "extra_mu_over_mu0_every_amplitude": lambda: mu_ratio(None),
        "extra_energy_penalty": lambda: pr.fig_energy_penalty(pts, colours, rules.eps_claim),
    }
    chosen = histogram_series(pts, rules)
    if chosen is not None and pts.hist is not None:
        makers["extra_H_histograms"] = lambda: pr.fig_histograms_at_gamma(pts, colours, chosen[0], chosen[1],
                                                                          HISTOGRAM_GAMMAS)
    return makers


def write_figures(pts, rules, out, dpi, pdf, context=None):
    """Draws the figures into `out`; returns (written paths, notes on figures not made or
    drawn in part)."""
    from . import plot as pr
    import matplotlib
    import matplotlib.pyplot as plt

    matplotlib.use("Agg")  # files only, no window

    os.makedirs(out, exist_ok=True)
    pr.setup_style()
    written, notes = [], []
    makers = figure_makers(pts, rules, context)
    for name in FIGURES:
        if name not in makers:
            notes.append("%s.png not made: no H histograms of a vibrated series in the file" % name)
            continue
        fig = makers[name]()
        if isinstance(fig, tuple):
            fig, more = fig
            notes += more
            if fig is None:
                notes.append("%s.png not made" % name)
                continue
        written += pr.save_figure(fig, out, name, dpi, pdf)
        plt.close(fig)
    if not np.any(np.isclose(pts["A"][pts.valid & ~pts.reference], rules.phase_amplitude)):
        notes.append("fig2c, fig3b, fig4 and fig5: no finished point at A/d = %s (their panels are empty)"
                     % fmt(rules.phase_amplitude))
    return written, notes
