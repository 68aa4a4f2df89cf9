"""The figures of vibroshear.reproduce: the study's Figs. 2c to 5 as we read them, drawn
from the file by vibroshear.plot's functions.
"""

import os

import numpy as np

from .reproduce_data import series_keys, series_rows
from .reproduce_rules import fmt

FIGURES = {
    "fig2c_sigma_H": "Fig. 2c: sigma_H/H_bar against Gamma, every pressure and amplitude; Gamma = 0.1, 1.5, 10 marked",
    "fig2c_H_histograms": "Fig. 2c: H/d histograms of one series at the points nearest Gamma = 0.1, 1.5, 10, 100",
    "fig3a_mu_over_mu0": "Fig. 3a: mu/mu0 against Gamma per pressure; Gamma = 0.1 and 0.2 marked",
    "fig3b_mu_vs_u": "Fig. 3b: mu against u with mu = 0.1/u and mu = 0.01 (the collapse)",
    "fig4_energy_penalty": "Fig. 4: energy penalty eps against u per pressure",
    "fig5_phase_diagram": "Fig. 5: measured phases at A/d = 1 in the (p, 2 pi f d/V) plane with eqs. 2, 3 and u = 10",
}
HISTOGRAM_GAMMAS = (0.1, 1.5, 10.0, 100.0)


def histogram_series(pts, rules):
    """The series whose histograms stand for Fig. 2c: at A/d = phase_amplitude if there is
    one, the pressure whose series reaches the largest Gamma (most bifurcation)."""
    keys = series_keys(pts)
    if not keys:
        return None
    at_a = [k for k in keys if np.isclose(k[1], rules.phase_amplitude)] or keys
    return max(at_a, key=lambda k: (pts["Gamma"][series_rows(pts, *k)].max(), -k[0]))


def figure_makers(pts, rules):
    """name -> function making the figure, from vibroshear.plot."""
    from . import plot as pr

    colours = pr.pressure_colours(pts.pressures())
    marks_2c = ((rules.gamma_onset, r"$\Gamma = %s$" % pr.fmt_num(rules.gamma_onset), "--", "right"),
                (rules.gamma_peak, r"$%s$" % pr.fmt_num(rules.gamma_peak), ":", "center"),
                (rules.gamma_rise, r"$%s$" % pr.fmt_num(rules.gamma_rise), "-.", "left"))
    makers = {
        "fig2c_sigma_H": lambda: pr.fig_vs_gamma(pts, colours, "sigma_H_over_H", "sigma_H_over_H_err",
                                                 r"relative gap fluctuation $\sigma_H / \bar{H}$",
                                                 reference_value=pr.reference_sigma(pts), marks=marks_2c),
        "fig3a_mu_over_mu0": lambda: pr.fig_vs_gamma(pts, colours, "mu_over_mu0", "mu_over_mu0_err",
                                                     r"friction ratio $\mu / \mu_0$", hline=1.0),
        "fig3b_mu_vs_u": lambda: pr.fig_mu_vs_u(pts, colours),
        "fig4_energy_penalty": lambda: pr.fig_energy_penalty(pts, colours, rules.eps_claim),
        "fig5_phase_diagram": lambda: pr.fig_phase_diagram(pts, amplitudes=[rules.phase_amplitude]),
    }
    chosen = histogram_series(pts, rules)
    if chosen is not None and pts.hist is not None:
        makers["fig2c_H_histograms"] = lambda: pr.fig_histograms_at_gamma(pts, colours, chosen[0], chosen[1],
                                                                          HISTOGRAM_GAMMAS)
    return makers


def write_figures(pts, rules, out, dpi, pdf):
    """Draws the figures into `out`; returns (written paths, notes on figures not made)."""
    from . import plot as pr
    import matplotlib
    import matplotlib.pyplot as plt

    matplotlib.use("Agg")  # files only, no window

    os.makedirs(out, exist_ok=True)
    pr.setup_style()
    written, notes = [], []
    makers = figure_makers(pts, rules)
    for name in FIGURES:
        if name not in makers:
            notes.append("%s.png not made: no H histograms of a vibrated series in the file" % name)
            continue
        fig = makers[name]()
        written += pr.save_figure(fig, out, name, dpi, pdf)
        plt.close(fig)
    if not np.any(np.isclose(pts["A"][pts.valid & ~pts.reference], rules.phase_amplitude)):
        notes.append("fig5_phase_diagram.png: no finished point at A/d = %s (the panel is empty)"
                     % fmt(rules.phase_amplitude))
    return written, notes
