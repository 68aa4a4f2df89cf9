"""Two figures of vibroshear.reproduce that vibroshear.plot does not draw: the study's
Fig. 3b (mu against 2 pi f d/V on linear axes at one amplitude, filled for weakening and
open for superlubric points) and c(p) with mu0(p) (the fitted c of mu = c/u per pressure
and the f = 0 reference's mu per pressure, for monodisperse spheres and, given a file of
them, polydisperse ones).
"""

import numpy as np

from .reproduce_data import PHASE, fit_selection, reference_row
from .reproduce_stats import fit_c_over_u

# Fig. 3b's symbols by measured phase: (marker, filled).
PHASE_SYMBOLS = {PHASE["weakening"]: ("o", True), PHASE["superlubric"]: ("o", False),
                 PHASE["no_weakening"]: ("s", True), PHASE["undetermined"]: ("D", False)}
PHASE_WORDS = {PHASE["weakening"]: "weakening (filled)", PHASE["superlubric"]: "superlubric (open)",
               PHASE["no_weakening"]: "no weakening", PHASE["undetermined"]: "undetermined"}


def fig_mu_vs_omega(pts, colours, amplitude=1.0):
    """Fig. 3b: mu against 2 pi f d/V (linear axes) at A/d = amplitude, per pressure, the
    f = 0 reference at 0; symbols by the measured phase (filled weakening, open
    superlubric)."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from . import plot as pr

    fig, ax = plt.subplots(figsize=(6.4, 4.3))
    w = 2 * np.pi * pts["f"]
    at = pts.valid & np.isfinite(pts["mu"]) & (pts.reference | np.isclose(pts["A"], amplitude))
    phase = pts.phase if pts.phase is not None else pts.phase_predicted
    phase = np.where(pts.reference, PHASE["no_weakening"], phase)
    by_p = []
    for p in pts.pressures():
        rows = at & (pts["p"] == p)
        if not rows.any():
            continue
        for ph, (marker, filled) in PHASE_SYMBOLS.items():
            r = np.flatnonzero(rows & (phase == ph))
            if not len(r):
                continue
            err = np.where(np.isfinite(pts["mu_err"][r]), pts["mu_err"][r], 0.0)
            ax.errorbar(w[r], pts["mu"][r], yerr=err, fmt=marker, color=colours[p], mec=colours[p],
                        mfc=colours[p] if filled else "white", ms=5, mew=1.0, elinewidth=0.8, zorder=3,
                        gid="phase:%d" % ph)
        order = np.flatnonzero(rows)[np.argsort(w[rows])]
        ax.plot(w[order], pts["mu"][order], color=colours[p], lw=0.6, alpha=0.5, zorder=2)
        by_p.append(Line2D([], [], ls="none", marker="o", ms=6, color=colours[p], label=pr.p_label(p)))
    flags = pr.flag_overlays(ax, pts, at & ~pts.reference, w, pts["mu"], branches=(pts["mu_dense"], pts["mu_dilated"]))
    ax.axhline(pr.MU_SUPERLUBRIC, color="#cc3311", lw=1.0, ls=":", zorder=1, label=r"$\mu = 0.01$ (superlubric)")
    present = set(int(v) for v in phase[at])
    keys = [Line2D([], [], ls="none", marker=m, ms=5.5, color="0.3", mfc="0.3" if filled else "white",
                   label=PHASE_WORDS[ph]) for ph, (m, filled) in PHASE_SYMBOLS.items() if ph in present]
    ax.set_xlim(left=-1.0)
    ax.set_ylim(bottom=-0.005)
    ax.set_xlabel(r"$2\pi f\,d/V$")
    ax.set_ylabel(r"macroscopic friction $\mu$")
    ax.set_title(pr.a_label(amplitude) + r"; $f = 0$: the reference $\mu_0$", fontsize=10, loc="left")
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + by_p + keys + flags + pr.error_handles(pts, at), loc="upper left",
              bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    if not at.any():
        pr.no_data(ax)
    return fig


def c_per_pressure(pts, rules):
    """(p, fit) of claim 4's fit mu = c/u at each pressure with enough points."""
    sel = fit_selection(pts, rules)
    out = []
    for p in pts.pressures():
        s = sel & (pts["p"] == p)
        if s.sum() >= rules.fit_min_points:
            out.append((float(p), fit_c_over_u(pts["u"][s], pts["mu"][s], pts["mu_err"][s])))
    return out


def mu0_per_pressure(pts):
    """(p, mu0, error, replicas) of each pressure's f = 0 reference point."""
    out = []
    for p in pts.pressures():
        row = reference_row(pts, p)
        if row is not None and np.isfinite(pts["mu"][row]):
            out.append((float(p), float(pts["mu"][row]), float(pts["mu_err"][row]), int(pts.n_finished[row])))
    return out


def fig_c_and_mu0(pts, rules, poly=()):
    """c(p) (left) and mu0(p) (right) for the monodisperse grid `pts` and, beside them, the
    polydisperse points of `poly`, a list of (name, vibroshear.points.Points): one file is
    "polydisperse", several are "polydisperse, NAME" each."""
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from . import plot as pr

    fig, (ax_c, ax_m) = plt.subplots(1, 2, figsize=(9.6, 3.9))
    sets = [("monodisperse", pts, "#1b4f8a", "o", 1.0)]
    styles = (("#c0392b", "s"), ("#e67e22", "D"), ("#7d3c98", "^"))
    for k, (label, data) in enumerate(poly):
        colour, marker = styles[k % len(styles)]
        name = "polydisperse" if len(poly) == 1 else "polydisperse, %s" % label
        sets.append((name, data, colour, marker, 1.08 ** (k + 1)))  # drawn beside: p x 1.08, 1.17, ...
    c_handles, m_handles = [], []
    no_fit = []
    for k, (name, data, colour, marker, shift) in enumerate(sets):
        per_p = c_per_pressure(data, rules)
        if not per_p and k > 0:  # a polydisperse set (the first is the grid's)
            no_fit.append((name, colour))
        if per_p:
            x = np.array([p for p, _ in per_p]) * shift
            ax_c.errorbar(x, [f["c"] for _, f in per_p], yerr=[f["err"] for _, f in per_p], fmt=marker, color=colour,
                          ms=5.5, elinewidth=0.9, capsize=2.5, gid="c:" + name, label="%s (%d pressures)"
                          % (name, len(per_p)))
        mu0 = mu0_per_pressure(data)
        if mu0:
            x = np.array([r[0] for r in mu0]) * shift
            ax_m.errorbar(x, [r[1] for r in mu0], yerr=[r[2] for r in mu0], fmt=marker, color=colour, ms=5.5,
                          elinewidth=0.9, capsize=2.5, gid="mu0:" + name, label=name)
            for text in pr.error_statement([r[3] for r in mu0], "%s bars" % name):
                m_handles.append(Line2D([], [], ls="none", marker="|", ms=9, color=colour, label=pr.wrap(text, 40)))
    for k, (name, colour) in enumerate(no_fit):
        ax_c.text(0.03, 0.95 - 0.13 * k, "%s: too few weakened points\nwith $\\Gamma > %s$ for a fit of $c$"
                  % (name, pr.fmt_num(rules.fit_gamma_min)), transform=ax_c.transAxes, ha="left", va="top",
                  fontsize=8, color=colour)
    ax_c.axhline(rules.c_claim, color="black", lw=1.0, ls="--", label="study: $c = %s$" % pr.fmt_num(rules.c_claim))
    if np.isfinite(getattr(pts, "fit_c", np.nan)):
        ax_c.axhspan(pts.fit_c - pts.fit_c_err, pts.fit_c + pts.fit_c_err, color="0.6", alpha=0.3, lw=0,
                     label="every pressure: $c = %s$" % pr.fmt_pm(pts.fit_c, pts.fit_c_err))
    c_handles.append(Line2D([], [], ls="none", marker="|", ms=9, color="0.3", label=pr.wrap(
        "bars: the fit's error of c, scaled by sqrt(chi^2/dof) (claim 4); its points' errors: "
        + "; ".join(t.split(": ", 1)[1] for t in pr.error_statement(pts.n_finished[fit_selection(pts, rules)])), 44)))
    ax_m.axhline(rules.mu0_claim, color="black", lw=1.0, ls="--",
                 label="study: $\\mu_0 = %s$ (for $\\epsilon$, $p \\gg 5$)" % pr.fmt_num(rules.mu0_claim))
    for ax, ylabel, extra in ((ax_c, r"$c$ of $\mu = c/u$ ($\Gamma > %s$)" % pr.fmt_num(rules.fit_gamma_min), c_handles),
                              (ax_m, r"$\mu_0$ ($f = 0$)", m_handles)):
        ax.set_xscale("log")
        ax.set_xlabel(pr.P_LABEL)
        ax.set_ylabel(ylabel)
        handles, _ = ax.get_legend_handles_labels()
        ax.legend(handles=handles + extra, loc="upper center", bbox_to_anchor=(0.5, -0.2), fontsize=7.5)
    fig.tight_layout(w_pad=2.0)
    return fig
