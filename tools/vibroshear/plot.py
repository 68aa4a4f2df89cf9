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

vibroshear.reproduce draws the study's figures with these functions (and
fig_histograms_at_gamma: one series' histograms at chosen Gamma); the data they draw
come from vibroshear.points.

Points without a finished replica are left out of the other figures (and counted);
drifting points (a finished replica drifts) are drawn with hollow markers.
"""

import argparse
import math
import os
import sys

import numpy as np

import matplotlib
import matplotlib.pyplot as plt
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from matplotlib.transforms import blended_transform_factory

from . import results as vr  # the one reader of results files
# The data the figures show (vibroshear.points), here too under their old names.
from .points import (Points, energy_penalty_err, histogram_density, histogram_rows_near_gamma,  # noqa: F401
                     histogram_selection, read, reference_sigma)

PHASES = vr.PHASE_CODES          # none -1, no_weakening 0, weakening 1, superlubric 2, undetermined 3
NONE, UNDETERMINED = PHASES["none"], PHASES["undetermined"]
PHASE_LABEL = {0: "no weakening", 1: "weakening", 2: "superlubric ($\\mu < 0.01$)",
               3: "undetermined (straddles a boundary)"}
PHASE_STYLE = {0: dict(marker="o", color="#4477aa"),
               1: dict(marker="s", color="#ee7733"),
               2: dict(marker="*", color="#cc3311")}
UNDETERMINED_STYLE = dict(marker="D", color="#6f4e9e")
FAILED_STYLE = dict(marker="x", color="0.55")
REGION_ALPHA = {0: 0.09, 1: 0.10, 2: 0.16}  # tint of the predicted regions, phase diagram
STATUS = vr.STATUS_CODES
AMPLITUDE_MARKERS = ["o", "s", "^", "D", "v", "P", "X", "<", ">", "h"]

GAMMA_ONSET = vr.GAMMA_ONSET            # eq. 2
GAMMA_INDEPENDENT = vr.GAMMA_INDEPENDENT  # eq. 3
MU_SUPERLUBRIC = 0.01
U_SUPERLUBRIC = vr.U_SUPERLUBRIC

P_LABEL = r"$p/(\rho V^2)$"

ResultsError = vr.ResultsError
predicted_phase = vr.predicted_phase


# ----------------------------------------------------------------------------------
# Formatting
# ----------------------------------------------------------------------------------

def fmt_num(v):
    """A number as mathtext without the dollars: 0.3, 10^{-3}, 3\\times10^{-4}."""
    if not np.isfinite(v):
        return "nan"
    if v == 0:
        return "0"
    e = int(math.floor(math.log10(abs(v)) + 1e-9))
    if -2 <= e <= 3:
        text = "%.*f" % (max(0, 2 - e), v)
        return text.rstrip("0").rstrip(".") if "." in text else text
    m = v / 10.0 ** e
    if abs(abs(m) - 1) < 5e-3:
        return "%s10^{%d}" % ("-" if m < 0 else "", e)
    return "%.2g\\times10^{%d}" % (m, e)


def fmt_pm(value, err):
    """value +- err, err to two significant digits and value to the same place."""
    if not (np.isfinite(err) and err > 0):
        return "%.3g" % value
    digits = vr.error_decimals(err)
    return "%.*f \\pm %.*f" % (digits, value, digits, err)


def p_label(p):
    return "$p/(\\rho V^2) = %s$" % fmt_num(p)


def a_label(A):
    return "$A/d = %s$" % fmt_num(A)


def pressure_colours(pressures):
    cmap = plt.get_cmap("viridis")
    k = len(pressures)
    pos = [0.45] if k == 1 else np.linspace(0.0, 0.85, k)
    return {p: cmap(x) for p, x in zip(pressures, pos)}


def no_minor_labels(fig):
    """Log axes with a short range label their minor ticks, which then collide."""
    from matplotlib.ticker import NullFormatter

    for ax in fig.axes:
        if ax.get_xscale() == "log":
            ax.xaxis.set_minor_formatter(NullFormatter())
        if ax.get_yscale() == "log":
            ax.yaxis.set_minor_formatter(NullFormatter())


def setup_style():
    plt.rcParams.update({
        "font.size": 10,
        "axes.labelsize": 11,
        "axes.titlesize": 11,
        "legend.fontsize": 8.5,
        "xtick.labelsize": 9.5,
        "ytick.labelsize": 9.5,
        "xtick.direction": "in",
        "ytick.direction": "in",
        "xtick.top": True,
        "ytick.right": True,
        "legend.frameon": True,
        "legend.framealpha": 0.9,
        "legend.edgecolor": "0.8",
        "lines.markersize": 5,
        "errorbar.capsize": 2,
        "savefig.bbox": "tight",
        "savefig.pad_inches": 0.03,
        "mathtext.fontset": "dejavusans",
    })


def log_limits(values, pad=1.6):
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values) & (values > 0)]
    if values.size == 0:
        return 0.1, 10.0
    lo, hi = values.min() / pad, values.max() * pad
    if hi / lo < 100:  # at least two decades, so that two labelled ticks show
        mid = math.sqrt(lo * hi)
        lo, hi = mid / 10, mid * 10
    return lo, hi


def no_data(ax, text="no jobs to show"):
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center",
            fontsize=11, color="0.4")


def errorbar_points(ax, x, y, yerr, colour, marker, hollow, zorder=3):
    """Points with error bars; hollow markers where `hollow` (drifting jobs)."""
    yerr = np.where(np.isfinite(yerr) & (yerr > 0), yerr, 0.0)
    for mask, face in ((~hollow, colour), (hollow, "white")):
        if not mask.any():
            continue
        ax.errorbar(x[mask], y[mask], yerr=yerr[mask], fmt=marker, color=colour,
                    mfc=face, mec=colour, mew=1.0, elinewidth=0.9, ms=5, zorder=zorder)


def status_handles(res, sel):
    handles = []
    replicas = res.n_replicas[sel & res.valid]
    if replicas.size and replicas.max() > 1:
        what = ("%d per point" % replicas.max()) if replicas.min() == replicas.max() else \
            "%d to %d per point" % (replicas.min(), replicas.max())
        handles.append(Line2D([], [], ls="none", marker="|", ms=9, mew=1.0, color="0.3",
                              label="bars: standard error, replicas combined (%s)" % what))
    if (res.drifting & sel).any():
        handles.append(Line2D([], [], ls="none", marker="o", mfc="white", mec="0.3",
                              label="hollow: drifting (not steady)"))
    return handles


# ----------------------------------------------------------------------------------
# Figures
# ----------------------------------------------------------------------------------

def amplitude_markers(res):
    amps = res.amplitudes()
    return {A: AMPLITUDE_MARKERS[i % len(AMPLITUDE_MARKERS)] for i, A in enumerate(amps)}


def amplitude_handles(markers):
    if len(markers) < 2:
        return []
    return [Line2D([], [], ls="none", marker=m, color="0.35", label=a_label(A))
            for A, m in markers.items()]


def draw_by_pressure(ax, res, sel, xname, yname, errname, colours, markers):
    """Points coloured by pressure, marker by amplitude; returns the pressure legend."""
    handles = []
    for p in res.pressures():
        rows = sel & (res["p"] == p)
        if not rows.any():
            continue
        for A, m in markers.items():
            r = rows & (res["A"] == A)
            if r.any():
                errorbar_points(ax, res[xname][r], res[yname][r], res[errname][r], colours[p],
                                m, res.drifting[r])
        handles.append(Line2D([], [], ls="none", marker="o", ms=6, color=colours[p],
                              label=p_label(p)))
    return handles


REFERENCE_DASHES = (0, (2.5, 1.2))


def reference_marks(ax, values, colours, length):
    """A short dashed mark at the left edge, at each pressure's reference value (the
    f = 0 jobs have no place on the x axis); returns whether any was drawn."""
    trans = blended_transform_factory(ax.transAxes, ax.transData)
    for p, v in values.items():
        ax.plot([0.0, length], [v, v], transform=trans, color=colours[p], lw=2.0,
                ls=REFERENCE_DASHES, zorder=4, clip_on=False)
    return bool(values)


def side_legend(ax, by_p, reference_label, markers, res, sel):
    """The legend right of the axes: the plotted lines, the pressures, the reference
    marks (if reference_label), the amplitudes and the status markers."""
    handles, _ = ax.get_legend_handles_labels()
    extra = list(by_p)
    if reference_label:
        extra.append(Line2D([], [], color="0.3", lw=2.0, ls=REFERENCE_DASHES, label=reference_label))
    extra += amplitude_handles(markers) + status_handles(res, sel)
    ax.legend(handles=handles + extra, loc="upper left", bbox_to_anchor=(1.02, 1.0),
              borderaxespad=0.0)


def fig_mu_vs_u(res, colours):
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    u, mu = res["u"], res["mu"]
    sel = res.valid & ~res.reference & np.isfinite(u) & (u > 0) & np.isfinite(mu)
    hidden = sel & ~(mu > 0)
    sel = sel & (mu > 0)
    markers = amplitude_markers(res)
    ax.set_xscale("log")
    ax.set_yscale("log")
    xlo, xhi = log_limits(u[sel]) if sel.any() else (0.01, 100.0)
    xlo /= 2.5  # room at the left for the mu0 marks
    mu0s = {p: res.mu0_of(p)[0] for p in res.pressures()}
    yvals = list(mu[sel]) + [v for v in mu0s.values() if np.isfinite(v) and v > 0]
    yvals += [MU_SUPERLUBRIC]
    ylo, yhi = log_limits(yvals, pad=2.0)
    xs = np.geomspace(xlo, xhi, 200)
    ax.plot(xs, 0.1 / xs, color="black", lw=1.2, zorder=2, label=r"$\mu = 0.1/u$")
    if np.isfinite(res.fit_c) and res.fit_c > 0:
        ax.plot(xs, res.fit_c / xs, color="0.45", lw=1.2, ls="-.", zorder=2,
                label=r"fit $\mu = c/u$ ($\Gamma > %s$), $c = %s$"
                % (fmt_num(res.fit_gamma_min), fmt_pm(res.fit_c, res.fit_c_err)))
    ax.axhline(MU_SUPERLUBRIC, color="#cc3311", lw=1.0, ls=":", zorder=1,
               label=r"$\mu = 0.01$ (superlubric)")
    by_p = draw_by_pressure(ax, res, sel, "u", "mu", "mu_err", colours, markers)
    # Reference jobs (u = 0) have no place on a log axis: a short dashed mark at left.
    have_mu0 = reference_marks(ax, {p: m0 for p, m0 in mu0s.items() if np.isfinite(m0) and m0 > 0},
                               colours, 0.07)
    ax.set_xlim(xlo, xhi)
    ax.set_ylim(ylo, yhi)
    ax.set_xlabel(r"velocity amplitude $u = 2\pi f A / V$")
    ax.set_ylabel(r"macroscopic friction $\mu$")
    side_legend(ax, by_p, r"$\mu_0$ ($f = 0$), dashes at left" if have_mu0 else None, markers, res, sel)
    if hidden.any():
        ax.text(0.98, 0.02, "%d job(s) with $\\mu \\leq 0$ not shown" % hidden.sum(),
                transform=ax.transAxes, ha="right", va="bottom", fontsize=8.5, color="0.3")
    if not sel.any():
        no_data(ax)
    return fig


# The Gamma marks of the mu/mu0 figure: (Gamma, label, line style, label side).
GAMMA_MARKS_EQS = ((GAMMA_ONSET, r"$\Gamma = 0.1$ (eq. 2)", "--", "right"),
                   (GAMMA_INDEPENDENT, r"$\Gamma = 0.2$ (eq. 3)", ":", "left"))


def gamma_lines(ax, marks=GAMMA_MARKS_EQS):
    """Vertical lines at the Gamma of `marks`, labelled above the axes."""
    for g, text, style, side in marks:
        ax.axvline(g, color="0.35", lw=0.9, ls=style, zorder=1)
        ax.text(g, 1.01, text, transform=blended_transform_factory(ax.transData, ax.transAxes),
                ha=side, va="bottom", fontsize=8.5, color="0.25")


def fig_vs_gamma(res, colours, yname, errname, ylabel, reference_value=None, hline=None,
                 marks=GAMMA_MARKS_EQS):
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    g, y = res["Gamma"], res[yname]
    sel = res.valid & ~res.reference & np.isfinite(g) & (g > 0) & np.isfinite(y)
    markers = amplitude_markers(res)
    ax.set_xscale("log")
    xlo, xhi = log_limits(list(g[sel]) + [m[0] for m in marks])
    if hline is not None:
        ax.axhline(hline, color="0.6", lw=0.8, zorder=1)
    gamma_lines(ax, marks)
    by_p = draw_by_pressure(ax, res, sel, "Gamma", yname, errname, colours, markers)
    have_ref = False
    if reference_value is not None:
        values = {p: reference_value(p) for p in res.pressures()}
        have_ref = reference_marks(ax, {p: v for p, v in values.items() if np.isfinite(v)}, colours, 0.06)
        xlo /= 2.5
    ax.set_xlim(xlo, xhi)
    ax.set_xlabel(r"vibration intensity $\Gamma = \rho_p d A (2\pi f)^2 / p$")
    ax.set_ylabel(ylabel)
    side_legend(ax, by_p, r"reference ($f = 0$), dashes at left" if have_ref else None, markers, res, sel)
    if not sel.any():
        no_data(ax)
    return fig


def phase_marker_size(marker):
    return 8 if marker == "*" else 5.5


def fig_phase_diagram(res, amplitudes=None):
    """One panel per amplitude A/d (only those of `amplitudes` when given)."""
    p, f, A = res["p"], res["f"], res["A"]
    w = 2 * np.pi * f
    drawable = ~res.reference & np.isfinite(p) & (p > 0) & (w > 0) & (A > 0)
    if amplitudes is not None:
        drawable &= np.isin(A, np.asarray(amplitudes, dtype=float))
    sel = res.valid & drawable
    failed = ~res.valid & drawable
    amps = np.unique(A[sel | failed])
    k = max(1, len(amps))
    ncol = min(k, 3)
    nrow = int(math.ceil(k / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(max(4.4, 3.3 * ncol + 0.4), 3.1 * nrow + 0.5),
                             sharex=True, sharey=True, squeeze=False)
    xlo, xhi = log_limits(p[sel | failed], pad=2.0)
    ylo, yhi = log_limits(w[sel | failed], pad=2.5)
    xs = np.geomspace(xlo, xhi, 200)
    measured = res.phase if res.phase is not None else res.phase_predicted
    determined = (measured >= 0) & (measured <= 2)
    # A measured phase that differs from eqs. 2-3 is ringed; an undetermined one
    # cannot differ.
    mismatch = (sel & determined & (measured != res.phase_predicted)
                if res.phase is not None else sel & False)
    undetermined = sel & (measured == UNDETERMINED)
    line_eq2 = dict(color="black", lw=1.1, ls="--")
    line_eq3 = dict(color="black", lw=1.1, ls=":")
    line_sl = dict(color="#cc3311", lw=1.3, ls="-")
    for idx in range(nrow * ncol):
        ax = axes[idx // ncol][idx % ncol]
        ax.set_xscale("log")
        ax.set_yscale("log")
        if idx >= len(amps):
            if len(amps):
                ax.set_visible(False)
            else:
                no_data(ax)
            continue
        a = amps[idx]
        y2 = np.sqrt(GAMMA_ONSET * xs / a)
        y3 = np.sqrt(GAMMA_INDEPENDENT * xs / a)
        ysl = np.maximum(U_SUPERLUBRIC, np.sqrt(GAMMA_INDEPENDENT * a * xs)) / a
        # Predicted regions, lightly tinted in the colours of the phases.
        for ph, (a_lo, a_hi) in enumerate(((ylo / 10 + 0 * xs, y2), (y2, ysl), (ysl, yhi * 10 + 0 * xs))):
            ax.fill_between(xs, a_lo, a_hi, color=PHASE_STYLE[ph]["color"], alpha=REGION_ALPHA[ph],
                            lw=0)
        ax.plot(xs, y2, **line_eq2)
        ax.plot(xs, y3, **line_eq3)
        ax.plot(xs, ysl, **line_sl)
        if ysl.min() > yhi:
            ax.text(0.5, 0.98, "superlubric line above ($2\\pi f d/V \\geq %s$)"
                    % fmt_num(float("%.2g" % ysl.min())), transform=ax.transAxes,
                    ha="center", va="top", fontsize=7.5, color=line_sl["color"])
        rows = sel & (A == a)
        styles = list(PHASE_STYLE.items()) + [(UNDETERMINED, UNDETERMINED_STYLE)]
        for ph, style in styles:
            for hollow in (False, True):
                r = rows & (measured == ph) & (res.drifting == hollow)
                if r.any():
                    ax.plot(p[r], w[r], ls="none", marker=style["marker"],
                            ms=phase_marker_size(style["marker"]), mec=style["color"],
                            mfc="white" if hollow else style["color"], mew=1.0, zorder=4,
                            gid="phase:%d" % ph)
        r = failed & (A == a)
        if r.any():
            ax.plot(p[r], w[r], ls="none", ms=6, mew=1.2, zorder=4, gid="failed", **FAILED_STYLE)
        r = rows & mismatch
        if r.any():
            ax.plot(p[r], w[r], ls="none", marker="o", ms=11, mfc="none", mec="black",
                    mew=1.0, zorder=5, gid="mismatch")
        ax.set_title(a_label(a), fontsize=10)
        ax.set_xlim(xlo, xhi)
        ax.set_ylim(ylo, yhi)
        if idx // ncol == nrow - 1 or idx + ncol >= len(amps):
            ax.set_xlabel(P_LABEL)
            ax.tick_params(labelbottom=True)
        if idx % ncol == 0:
            ax.set_ylabel(r"$2\pi f\,d/V$")
    handles = [Line2D([], [], ls="none", marker=s["marker"], color=s["color"],
                      ms=phase_marker_size(s["marker"]), label="measured: " + PHASE_LABEL[ph])
               for ph, s in PHASE_STYLE.items()]
    if undetermined.any():
        handles.append(Line2D([], [], ls="none", marker=UNDETERMINED_STYLE["marker"],
                              color=UNDETERMINED_STYLE["color"], ms=5.5,
                              label="measured: " + PHASE_LABEL[UNDETERMINED]))
    handles.append(Line2D([], [], ls="none", marker="o", ms=11, mfc="none", mec="black",
                          label="measured phase $\\neq$ predicted"))
    if failed.any():
        handles.append(Line2D([], [], ls="none", ms=6, mew=1.2,
                              label="failed: no replica finished (no phase)", **FAILED_STYLE))
    handles += status_handles(res, sel)
    predicted = [Patch(color=PHASE_STYLE[ph]["color"], alpha=2.5 * REGION_ALPHA[ph], lw=0,
                       label="tint: predicted " + PHASE_LABEL[ph].split(" (")[0])
                 for ph in PHASE_STYLE]
    predicted += [Line2D([], [], label=r"eq. 2: $\Gamma = 0.1$, $2\pi f = \sqrt{0.1\,p/A}$",
                         **line_eq2),
                  Line2D([], [], label=r"eq. 3: $\Gamma = 0.2$, $2\pi f = \sqrt{0.2\,p/A}$",
                         **line_eq3),
                  Line2D([], [], label=r"superlubric: $u > \max(10,\ \mathrm{eq.\ 3})$",
                         **line_sl)]
    fig.tight_layout()
    if ncol > 1:
        fig.legend(handles=handles, loc="upper left", bbox_to_anchor=(0.01, 0.0), fontsize=8.5)
        fig.legend(handles=predicted, loc="upper right", bbox_to_anchor=(0.99, 0.0),
                   fontsize=8.5)
    else:
        fig.legend(handles=handles + predicted, loc="upper center", bbox_to_anchor=(0.5, 0.0),
                   fontsize=8.5)
    return fig


def draw_histogram(ax, res, row, colour, text):
    """Job `row`'s H/d histogram as a density in `ax` (grey for colour None), with
    `text` and the replica / drifting notes at the top left; returns whether drawn."""
    drawn = histogram_density(res, row)
    ax.set_ylim(bottom=0)
    ax.set_xlabel(r"$H/d$")
    if drawn is None:
        no_data(ax, "no job" if row is None or res.hist is None else "no histogram")
        return False
    edges, density = drawn
    if colour is None:
        ax.stairs(density, edges, fill=True, color="0.78")
        ax.stairs(density, edges, color="0.3", lw=0.9)
    else:
        ax.stairs(density, edges, fill=True, color=colour, alpha=0.25)
        ax.stairs(density, edges, color=colour, lw=1.2)
    jobs = res.jobs
    replicas = res.n_replicas[jobs["point"][row]]
    if replicas > 1:
        text += "\nreplica %d of %d" % (jobs["replica"][row] + 1, replicas)
    if jobs.code("status")[row] == STATUS["drifting"]:
        text += "\n(drifting)"
    ax.set_ylim(0, density.max() * 1.45)
    ax.text(0.03, 0.96, text, transform=ax.transAxes, ha="left", va="top",
            fontsize=8, linespacing=1.3)
    return True


def vibrated_text(jobs, row):
    return "$\\Gamma = %s$\n$f d/V = %s$, $A/d = %s$" % (
        fmt_num(float("%.3g" % jobs["Gamma"][row])), fmt_num(jobs["f"][row]),
        fmt_num(jobs["A"][row]))


def fig_histograms(res, colours):
    """Top row: the reference point of each pressure; bottom row: its largest-Gamma
    point; each drawn from one job (replica 0 of the point). Each panel has its own H/d range: the reference distribution is far narrower than
    a strongly vibrated one, and a shared axis would reduce one of them to a spike."""
    chosen = histogram_selection(res)
    k = max(1, len(chosen))
    fig, axes = plt.subplots(2, k, figsize=(2.9 * k + 0.6, 4.9), squeeze=False)
    for col in range(k):
        if not chosen:
            no_data(axes[0][0])
            axes[1][0].set_visible(False)
            break
        p, ref, top = chosen[col]
        axes[0][col].set_title(p_label(p), fontsize=10)
        draw_histogram(axes[0][col], res, ref, None, "reference, $f = 0$")
        draw_histogram(axes[1][col], res, top, colours[p],
                       vibrated_text(res.jobs, top) if top is not None else "")
        if col == 0:
            axes[0][col].set_ylabel("probability density")
            axes[1][col].set_ylabel("probability density")
    fig.tight_layout(h_pad=0.8, w_pad=0.6)
    return fig


def fig_histograms_at_gamma(res, colours, p, A, gammas):
    """H/d histograms of one series (p, A) at the points nearest the Gamma of `gammas`,
    left to right, after the series' reference point (f = 0): how the distribution
    widens and splits in two as Gamma grows."""
    chosen = histogram_rows_near_gamma(res, p, A, gammas)
    ref = np.flatnonzero(res.valid & res.reference & (res["p"] == p))
    k = len(chosen) + 1
    fig, axes = plt.subplots(1, k, figsize=(2.35 * k + 0.4, 2.9), squeeze=False)
    axes = axes[0]
    draw_histogram(axes[0], res, res.histogram_job(ref[0]) if len(ref) else None, None,
                   "reference, $f = 0$")
    for ax, (want, row) in zip(axes[1:], chosen):
        draw_histogram(ax, res, row, colours.get(p), vibrated_text(res.jobs, row)
                       if row is not None else "")
    axes[0].set_ylabel("probability density")
    fig.suptitle("%s, %s" % (p_label(p), a_label(A)), fontsize=10)
    fig.tight_layout(w_pad=0.5)
    return fig


EPS_CLAIM = 50.0  # the study's energy penalty at the superlubric limit, p >> 5


def fig_energy_penalty(res, colours, claim=EPS_CLAIM):
    """eps of eq. 1 against u (log x, symmetric-log y: eps < 0 is a net saving), per
    pressure, with eps = 0 and the study's eps = `claim` at the superlubric limit;
    superlubric points (measured) ringed."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    u, eps = res["u"], res["energy_penalty"]
    sel = res.valid & ~res.reference & np.isfinite(u) & (u > 0) & np.isfinite(eps)
    markers = amplitude_markers(res)
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=1.0, linscale=0.6)
    ax.axhline(0.0, color="0.6", lw=0.8, zorder=1)
    ax.axhline(claim, color="black", lw=1.0, ls="--", zorder=1,
               label=r"$\epsilon = %s$ (study, superlubric limit, $p \gg 5$)" % fmt_num(claim))
    ax.axvline(U_SUPERLUBRIC, color="#cc3311", lw=1.0, ls=":", zorder=1,
               label=r"$u = %s$" % fmt_num(U_SUPERLUBRIC))
    handles = draw_by_pressure(ax, res, sel, "u", "energy_penalty", "energy_penalty_err",
                               colours, markers)
    if res.phase is not None:
        sl = sel & (res.phase == PHASES["superlubric"])
        if sl.any():
            ax.plot(u[sl], eps[sl], ls="none", marker="o", ms=10, mfc="none", mec="#cc3311",
                    mew=0.9, zorder=5, gid="superlubric")
            handles.append(Line2D([], [], ls="none", marker="o", ms=10, mfc="none",
                                  mec="#cc3311", label=r"measured superlubric ($\mu < 0.01$)"))
    xlo, xhi = log_limits(u[sel]) if sel.any() else (0.01, 100.0)
    ax.set_xlim(xlo, xhi)
    ax.set_xlabel(r"velocity amplitude $u = 2\pi f A / V$")
    ax.set_ylabel(r"energy penalty $\epsilon$ (eq. 1)")
    side_legend(ax, handles, None, markers, res, sel)
    if not sel.any():
        no_data(ax)
    return fig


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
    if res.phase is not None:
        undetermined = int((res.valid & (res.phase == UNDETERMINED)).sum())
        if undetermined:
            print("%d point(s) of undetermined phase (the interval of mu straddles a boundary)"
                  % undetermined)


def save_figure(fig, out, name, dpi, pdf=False):
    """Writes fig as out/name.png (and out/name.pdf); returns the paths written."""
    no_minor_labels(fig)
    paths = [os.path.join(out, name + ".png")]
    fig.savefig(paths[0], dpi=dpi)
    if pdf:
        paths.append(os.path.join(out, name + ".pdf"))
        fig.savefig(paths[1])
    return paths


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
        print("plot_results: error: %s" % exc, file=sys.stderr)
        return 2

    os.makedirs(args.out, exist_ok=True)
    setup_style()
    report(res, args.results)
    colours = pressure_colours(res.pressures())

    figures = [
        ("mu_vs_u", lambda: fig_mu_vs_u(res, colours)),
        ("mu_ratio_vs_gamma", lambda: fig_vs_gamma(
            res, colours, "mu_over_mu0", "mu_over_mu0_err", r"friction ratio $\mu / \mu_0$",
            hline=1.0)),
        ("sigmaH_vs_gamma", lambda: fig_vs_gamma(
            res, colours, "sigma_H_over_H", "sigma_H_over_H_err",
            r"relative gap fluctuation $\sigma_H / \bar{H}$",
            reference_value=reference_sigma(res))),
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
