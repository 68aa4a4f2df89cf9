"""The figures of vibroshear.plot against u and Gamma (mu, mu/mu0, sigma_H/H_bar, the
energy penalty) and the H/d histograms of single jobs; the phase diagram is
vibroshear.plot_phase_diagram's. Each function returns a matplotlib figure.
"""

import numpy as np

import matplotlib.pyplot as plt
from matplotlib.lines import Line2D
from matplotlib.transforms import blended_transform_factory

from .plot_style import (GAMMA_INDEPENDENT, GAMMA_ONSET, MU_SUPERLUBRIC, PHASES, STATUS, U_SUPERLUBRIC,
                         a_label, amplitude_markers, draw_by_pressure, flag_overlays, fmt_num, fmt_pm, log_limits,
                         no_data, p_label, reference_marks, side_legend)
from .points import histogram_density, histogram_rows_near_gamma, histogram_selection  # the data


def at_amplitudes(res, amplitudes):
    """The points at the amplitudes of `amplitudes` (all when None)."""
    if amplitudes is None:
        return np.ones(res.n, dtype=bool)
    return np.isin(res["A"], np.asarray(amplitudes, dtype=float))


def amplitude_title(ax, amplitudes):
    # pad: above the labels that gamma_lines writes just over the axes
    if amplitudes is not None and len(amplitudes) == 1:
        ax.set_title(a_label(amplitudes[0]), fontsize=10, loc="left", pad=16)


def branch_ratio(res, name):
    """A branch's mean mu over its pressure's mu0 (NaN but at bistable points)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return res[name] / res["mu0"]


def fig_mu_vs_u(res, colours, amplitudes=None):
    """mu against u (log-log) with mu = 0.1/u, mu = 0.01, the fit mu = c/u and each
    pressure's mu0; every amplitude, or those of `amplitudes`."""
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    u, mu = res["u"], res["mu"]
    sel = res.valid & ~res.reference & np.isfinite(u) & (u > 0) & np.isfinite(mu) & at_amplitudes(res, amplitudes)
    hidden = sel & ~(mu > 0)
    sel = sel & (mu > 0)
    markers = amplitude_markers(res)
    if amplitudes is not None:
        markers = {A: m for A, m in markers.items() if np.isin(A, amplitudes)}
        if len(markers) == 1:
            markers = {A: "o" for A in markers}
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
    flags = flag_overlays(ax, res, sel, u, mu, branches=(res["mu_dense"], res["mu_dilated"]))
    # Reference jobs (u = 0) have no place on a log axis: a short dashed mark at left.
    have_mu0 = reference_marks(ax, {p: m0 for p, m0 in mu0s.items() if np.isfinite(m0) and m0 > 0},
                               colours, 0.07)
    ax.set_xlim(xlo, xhi)
    ax.set_ylim(ylo, yhi)
    ax.set_xlabel(r"velocity amplitude $u = 2\pi f A / V$")
    ax.set_ylabel(r"macroscopic friction $\mu$")
    side_legend(ax, by_p, r"$\mu_0$ ($f = 0$), dashes at left" if have_mu0 else None, markers, res, sel, flags)
    amplitude_title(ax, amplitudes)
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
                 marks=GAMMA_MARKS_EQS, amplitudes=None, branches=None, yscale=None):
    """Column `yname` (error `errname`) against Gamma (log x), per pressure; every
    amplitude or those of `amplitudes`; `branches`: the (dense, dilated) values drawn
    at bistable points."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    g, y = res["Gamma"], res[yname]
    sel = res.valid & ~res.reference & np.isfinite(g) & (g > 0) & np.isfinite(y) & at_amplitudes(res, amplitudes)
    markers = amplitude_markers(res)
    if amplitudes is not None:
        markers = {A: m for A, m in markers.items() if np.isin(A, amplitudes)}
        if len(markers) == 1:
            markers = {A: "o" for A in markers}
    if yscale:
        ax.set_yscale(yscale)
    ax.set_xscale("log")
    xlo, xhi = log_limits(list(g[sel]) + [m[0] for m in marks])
    if hline is not None:
        ax.axhline(hline, color="0.6", lw=0.8, zorder=1)
    gamma_lines(ax, marks)
    by_p = draw_by_pressure(ax, res, sel, "Gamma", yname, errname, colours, markers)
    flags = flag_overlays(ax, res, sel, g, y, branches=branches)
    have_ref = False
    if reference_value is not None:
        values = {p: reference_value(p) for p in res.pressures()}
        have_ref = reference_marks(ax, {p: v for p, v in values.items() if np.isfinite(v)}, colours, 0.06)
        xlo /= 2.5
    ax.set_xlim(xlo, xhi)
    ax.set_xlabel(r"vibration intensity $\Gamma = \rho_p d A (2\pi f)^2 / p$")
    ax.set_ylabel(ylabel)
    side_legend(ax, by_p, r"reference ($f = 0$), dashes at left" if have_ref else None, markers, res, sel,
                flags)
    amplitude_title(ax, amplitudes)
    if not sel.any():
        no_data(ax)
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
    flags = flag_overlays(ax, res, sel, u, eps)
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
    side_legend(ax, handles, None, markers, res, sel, flags)
    if not sel.any():
        no_data(ax)
    return fig
